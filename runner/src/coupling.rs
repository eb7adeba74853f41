//! Which FMU output feeds which input: the connections of the SSP system
//! structure `ssp/ThreeFmu/SystemStructure.ssd`, compiled in. That file is the
//! one place they are written; the runner's master, the benchmarks, the
//! conformance closed loops and the Python master (`shaketable.cosim`) all
//! read it. Without a specimen FMU, the connections that touch the specimen
//! are left out (the two-FMU system `ssp/ShakingTableDob` has exactly the
//! others, which `tests/python/test_ssp.py` checks).
//!
//! The order of the file is kept: it is the order in which the controller's
//! inputs are set and the plant's outputs recorded.

use anyhow::{anyhow, bail, Result};
use std::sync::OnceLock;

/// The system structure the connections are read from.
pub const SSD: &str = include_str!("../../ssp/ThreeFmu/SystemStructure.ssd");

/// An element of the system, by its name in the SSD.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Side {
    Plant,
    Controller,
    Specimen,
}

impl Side {
    pub fn name(self) -> &'static str {
        match self {
            Side::Plant => "plant",
            Side::Controller => "controller",
            Side::Specimen => "specimen",
        }
    }

    fn from_name(s: &str) -> Option<Side> {
        [Side::Plant, Side::Controller, Side::Specimen].into_iter().find(|x| x.name() == s)
    }
}

/// `from.output → to.input`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Connection {
    pub from: Side,
    pub output: String,
    pub to: Side,
    pub input: String,
}

/// Parses the `ssd:Connection` elements of a system structure, in file order.
pub fn parse(ssd: &str) -> Result<Vec<Connection>> {
    let doc = roxmltree::Document::parse(ssd).map_err(|e| anyhow!("coupling::parse: the SSD is not XML: {e}"))?;
    let mut out = Vec::new();
    for c in doc.descendants().filter(|n| n.has_tag_name("Connection")) {
        let attr = |name: &str| {
            c.attribute(name).ok_or_else(|| anyhow!("coupling::parse: a Connection has no {name} attribute"))
        };
        let side = |name: &str| -> Result<Side> {
            let v = attr(name)?;
            Side::from_name(v)
                .ok_or_else(|| anyhow!("coupling::parse: {name} = {v:?} is no plant, controller or specimen"))
        };
        out.push(Connection {
            from: side("startElement")?,
            output: attr("startConnector")?.to_owned(),
            to: side("endElement")?,
            input: attr("endConnector")?.to_owned(),
        });
    }
    if out.is_empty() {
        bail!("coupling::parse: the SSD declares no connections");
    }
    Ok(out)
}

/// Every connection of [`SSD`], parsed once.
pub fn all() -> Result<&'static [Connection]> {
    static ALL: OnceLock<Result<Vec<Connection>, String>> = OnceLock::new();
    match ALL.get_or_init(|| parse(SSD).map_err(|e| e.to_string())) {
        Ok(v) => Ok(v),
        Err(e) => bail!("{e}"),
    }
}

/// (output, input) of the connections from `from` to `to`, in file order.
pub fn between(from: Side, to: Side) -> Result<Vec<(&'static str, &'static str)>> {
    Ok(all()?.iter().filter(|c| c.from == from && c.to == to).map(|c| (c.output.as_str(), c.input.as_str())).collect())
}

/// (plant output, controller input) of the sensor connections, in file order.
pub fn sensors() -> Result<Vec<(&'static str, &'static str)>> {
    between(Side::Plant, Side::Controller)
}

/// The controller output the plant takes, and its plant input (the valve command).
pub fn command() -> Result<(&'static str, &'static str)> {
    match between(Side::Controller, Side::Plant)?[..] {
        [c] => Ok(c),
        ref cs => bail!("coupling::command: {} controller → plant connections, the master takes exactly 1", cs.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ssd_declares_the_closed_loop_and_the_specimen() {
        let name = |c: &Connection| format!("{}.{}->{}.{}", c.from.name(), c.output, c.to.name(), c.input);
        let got: Vec<String> = all().unwrap().iter().map(name).collect();
        assert_eq!(
            got,
            [
                "plant.table_displacement->specimen.table_displacement",
                "plant.table_velocity->specimen.table_velocity",
                "plant.table_acceleration->specimen.table_acceleration",
                "specimen.base_force->plant.specimen_force_external",
                "plant.piston_displacement->controller.piston_displacement",
                "plant.table_acceleration_sensor->controller.table_acceleration",
                "plant.cylinder_pressure->controller.cylinder_pressure",
                "plant.specimen_force_sensor->controller.specimen_force_measured",
                "controller.valve_command->plant.valve_command",
            ]
        );
        assert_eq!(command().unwrap(), ("valve_command", "valve_command"));
    }

    #[test]
    fn a_connection_to_an_unknown_element_is_refused_by_name() {
        let ssd = r#"<s><Connection startElement="plant" startConnector="a" endElement="pump" endConnector="b"/></s>"#;
        let e = parse(ssd).unwrap_err().to_string();
        assert!(e.contains("endElement = \"pump\""), "{e}");
        assert!(parse("<s/>").unwrap_err().to_string().contains("no connections"));
    }
}
