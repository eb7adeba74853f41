//! The FMUs' variable tables and the FMI 2.0 model description derived from them.
//!
//! - [`table`]: the types a variable table is written in.
//! - [`rows`]: the row builders and [`variable_table!`], which declares a variable once.
//! - [`units`]: the unit definitions (SI exponents) the tables may use.
//! - [`xml`]: `modelDescription.xml` written from a table, and parsed back.
//! - [`xml3`]: the FMI 3.0 `modelDescription.xml` from the same table.
//! - [`guid`]: the GUID, a hash of the table.

pub mod guid;
pub mod rows;
pub mod table;
pub mod units;
pub mod xml;
pub mod xml3;

pub use rows::*;
pub use table::*;
