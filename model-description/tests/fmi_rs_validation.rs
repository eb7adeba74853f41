//! The generated XML passes fmi-rs's port of the FMI project's fmusim checks.

mod common;
use common::*;
use fmi_rs::model_description::fmi2::ModelDescription;
use model_description::{guid::guid, xml::to_xml};

#[test]
fn sample_has_no_validation_errors() {
    let text = to_xml(&SAMPLE, &guid(&SAMPLE)).unwrap();
    let md = ModelDescription::from_string(&text).expect("fmi-rs reads it");
    let problems: Vec<String> = md.validate().into_iter().map(|p| p.message).collect();
    assert!(problems.is_empty(), "{problems:#?}");
}
