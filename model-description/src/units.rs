//! The units a variable table may use, with their SI base-unit exponents.
//!
//! Each entry becomes a `<Unit name=..><BaseUnit kg=.. m=.. .../></Unit>` in
//! `UnitDefinitions` (FMI 2.0 §2.2.2): value in SI = `factor` × value in the unit.
//! A table that names a unit missing here is refused by [`crate::xml::to_xml`], so
//! a typo cannot slip into an FMU as an undefined unit.

/// One unit: its name as written in the table and its FMI 2.0 `BaseUnit`.
///
/// Exponents are those of the SI base units (kg, m, s, A, K, mol, cd) plus `rad`,
/// which FMI 2.0 adds so that rad/s and Hz stay distinguishable.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UnitDef {
    /// The unit name, e.g. `"m/s2"`.
    pub name: &'static str,
    /// Exponent of kilogram.
    pub kg: i32,
    /// Exponent of metre.
    pub m: i32,
    /// Exponent of second.
    pub s: i32,
    /// Exponent of ampere.
    pub a: i32,
    /// Exponent of kelvin.
    pub k: i32,
    /// Exponent of mole.
    pub mol: i32,
    /// Exponent of candela.
    pub cd: i32,
    /// Exponent of radian.
    pub rad: i32,
    /// Value in base units = `factor` × value in this unit (1 for coherent SI units).
    pub factor: f64,
}

/// A coherent SI unit (factor 1) from its exponents, in the order kg, m, s, A, rad.
const fn si(name: &'static str, kg: i32, m: i32, s: i32, a: i32, rad: i32) -> UnitDef {
    UnitDef { name, kg, m, s, a, k: 0, mol: 0, cd: 0, rad, factor: 1.0 }
}

/// Every unit the project's tables may use. Volt is kg·m²·s⁻³·A⁻¹, pascal kg·m⁻¹·s⁻².
pub const UNITS: &[UnitDef] = &[
    //        name          kg   m   s   A  rad
    si("1", 0, 0, 0, 0, 0),
    si("m", 0, 1, 0, 0, 0),
    si("m/s", 0, 1, -1, 0, 0),
    si("m/s2", 0, 1, -2, 0, 0),
    si("m/s3", 0, 1, -3, 0, 0),
    si("m2", 0, 2, 0, 0, 0),
    si("m3", 0, 3, 0, 0, 0),
    si("m3/s", 0, 3, -1, 0, 0),
    si("m3/Pa", -1, 4, 2, 0, 0),
    si("m3/(Pa.s)", -1, 4, 1, 0, 0),
    si("m3/(s.V)", -1, 1, 2, 1, 0),
    si("m/V", -1, -1, 3, 1, 0),
    si("s", 0, 0, 1, 0, 0),
    si("1/s", 0, 0, -1, 0, 0),
    si("1/s2", 0, 0, -2, 0, 0),
    si("Hz", 0, 0, -1, 0, 0),
    si("rad", 0, 0, 0, 0, 1),
    si("rad/s", 0, 0, -1, 0, 1),
    si("kg", 1, 0, 0, 0, 0),
    si("N", 1, 1, -2, 0, 0),
    si("N/m", 1, 0, -2, 0, 0),
    si("N.s/m", 1, 0, -1, 0, 0),
    si("J", 1, 2, -2, 0, 0),
    si("Pa", 1, -1, -2, 0, 0),
    si("Pa/m", 1, -2, -2, 0, 0),
    si("A", 0, 0, 0, 1, 0),
    si("V", 1, 2, -3, -1, 0),
    si("V/m", 1, 1, -3, -1, 0),
    si("V.s/m", 1, 1, -2, -1, 0),
    si("V.s2/m", 1, 1, -1, -1, 0),
    si("V/Pa", 0, 3, -1, -1, 0),
    si("V/N", 0, 1, -1, -1, 0),
];

/// The unit called `name`, if [`UNITS`] defines it.
pub fn unit(name: &str) -> Option<&'static UnitDef> {
    UNITS.iter().find(|u| u.name == name)
}

/// A display unit of a unit (FMI 2.0 §2.2.2 `DisplayUnit`): value shown =
/// `factor` × value in the unit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisplayUnit {
    /// The unit it displays, as in [`UNITS`].
    pub unit: &'static str,
    /// Its name, e.g. `"mm"`.
    pub name: &'static str,
    pub factor: f64,
}

/// Standard gravity [m/s²], for accelerations shown in g.
pub const STANDARD_GRAVITY: f64 = 9.80665;

/// The units test engineers read: table and piston motion in mm and mm/s,
/// accelerations in g, pressure in bar, forces in kN, angular frequencies in
/// Hz. Each is the default `displayUnit` of every variable of its unit; the
/// values the FMUs exchange stay SI.
pub const DISPLAY_UNITS: &[DisplayUnit] = &[
    DisplayUnit { unit: "m", name: "mm", factor: 1e3 },
    DisplayUnit { unit: "m/s", name: "mm/s", factor: 1e3 },
    DisplayUnit { unit: "m/s2", name: "g", factor: 1.0 / STANDARD_GRAVITY },
    DisplayUnit { unit: "Pa", name: "bar", factor: 1e-5 },
    DisplayUnit { unit: "N", name: "kN", factor: 1e-3 },
    DisplayUnit { unit: "rad/s", name: "Hz", factor: 1.0 / (2.0 * std::f64::consts::PI) },
];

/// The display unit of unit `name`, if it has one.
pub fn display_unit(name: &str) -> Option<&'static DisplayUnit> {
    DISPLAY_UNITS.iter().find(|d| d.unit == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_units_belong_to_defined_units_once() {
        for (i, d) in DISPLAY_UNITS.iter().enumerate() {
            assert!(unit(d.unit).is_some(), "{} displays an undefined unit {}", d.name, d.unit);
            assert!(DISPLAY_UNITS[..i].iter().all(|e| e.unit != d.unit), "{} has two display units", d.unit);
            assert!(d.factor.is_finite() && d.factor > 0.0);
        }
        // 1 bar = 1e5 Pa; 1 g = 9.80665 m/s²; 2π rad/s = 1 Hz.
        assert_eq!(display_unit("Pa").unwrap().factor * 1e5, 1.0);
        assert!((display_unit("m/s2").unwrap().factor * STANDARD_GRAVITY - 1.0).abs() < 1e-15);
        assert!((display_unit("rad/s").unwrap().factor * 2.0 * std::f64::consts::PI - 1.0).abs() < 1e-15);
    }

    #[test]
    fn names_are_unique() {
        for (i, u) in UNITS.iter().enumerate() {
            assert!(UNITS[..i].iter().all(|v| v.name != u.name), "{} twice", u.name);
        }
    }

    /// Derived units must agree with their definitions, e.g. V/Pa = V ÷ Pa.
    #[test]
    fn quotients_are_consistent() {
        let exps = |n: &str| {
            let u = unit(n).unwrap();
            [u.kg, u.m, u.s, u.a, u.rad]
        };
        let div = |a: [i32; 5], b: [i32; 5]| std::array::from_fn::<i32, 5, _>(|i| a[i] - b[i]);
        let mul = |a: [i32; 5], b: [i32; 5]| std::array::from_fn::<i32, 5, _>(|i| a[i] + b[i]);
        assert_eq!(exps("V/Pa"), div(exps("V"), exps("Pa")));
        assert_eq!(exps("V/m"), div(exps("V"), exps("m")));
        assert_eq!(exps("V/N"), div(exps("V"), exps("N")));
        assert_eq!(exps("V.s/m"), div(exps("V"), exps("m/s")));
        assert_eq!(exps("V.s2/m"), div(exps("V"), exps("m/s2")));
        assert_eq!(exps("m3/Pa"), div(exps("m3"), exps("Pa")));
        assert_eq!(exps("m3/(Pa.s)"), div(exps("m3/s"), exps("Pa")));
        assert_eq!(exps("m3/(s.V)"), div(exps("m3/s"), exps("V")));
        assert_eq!(exps("m/V"), div(exps("m"), exps("V")));
        assert_eq!(exps("N"), mul(exps("Pa"), exps("m2")));
        assert_eq!(exps("N.s/m"), div(exps("N"), exps("m/s")));
        assert_eq!(exps("Pa/m"), div(exps("Pa"), exps("m")));
    }
}
