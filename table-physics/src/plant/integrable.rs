//! The refusal of parameters too stiff to integrate, naming the parameters
//! that set the fastest rate.

use super::PlantConfig;
use crate::model::LinearModel;
use crate::params::PlantParams;
use crate::specimen::Specimen;

/// Largest ‖A‖·h the scaling-and-squaring exponential is asked to handle:
/// about 50 squarings. Table 1 gives about 1e7 at 0.2 ms.
const MAX_SCALED_NORM: f64 = 1e15;

/// Refuses parameter combinations so stiff (or so large) that the matrix
/// exponential of one internal step would overflow or take unbounded time,
/// naming the parameters that set the offending entry.
pub(super) fn check_integrable(cfg: &PlantConfig, m: &LinearModel, h: f64) -> Result<(), String> {
    let too_stiff = |m: &LinearModel| {
        let norm = largest_entry(m).0;
        !(norm.is_finite() && norm * h * (crate::model::N as f64) <= MAX_SCALED_NORM)
    };
    if !too_stiff(m) {
        return Ok(());
    }
    let (norm, entry) = largest_entry(m);
    // The parameters that set the rate: those whose typical value alone
    // (Table 1, the paper's 6.6 Hz specimen) makes the plant integrable;
    // failing that, those the offending entry depends on.
    let mut culprits: Vec<String> = parameters(cfg)
        .iter()
        .filter(|p| !too_stiff(&LinearModel::new(&p.typical.params, &p.typical.specimen)))
        .map(|p| p.show())
        .collect();
    if culprits.is_empty() {
        culprits = parameters(cfg)
            .iter()
            .filter(|p| {
                let x = entry(&LinearModel::new(&p.doubled.params, &p.doubled.specimen));
                x != entry(m) && !((x - entry(m)).abs() <= 1e-12 * entry(m).abs())
            })
            .map(|p| p.show())
            .collect();
    }
    Err(format!(
        "{} give the plant a rate of {norm:e} 1/s (the largest entry of its system matrix), too stiff to \
         integrate at the {h} s internal step",
        if culprits.is_empty() { "the parameters".to_owned() } else { culprits.join(" and ") }
    ))
}

/// The largest |entry| of the system matrix and input vectors, and a
/// function that reads the same entry of another model.
fn largest_entry(m: &LinearModel) -> (f64, impl Fn(&LinearModel) -> f64) {
    use crate::model::N;
    let (mut best, mut at) = (0.0f64, (0usize, 0usize));
    for i in 0..N {
        for (j, x) in (0..N).map(|j| m.a[(i, j)]).chain([m.b_v[i], m.b_f[i]]).enumerate() {
            if !(x.abs() <= best) {
                (best, at) = (x.abs(), (i, j));
            }
        }
    }
    let read = move |m: &LinearModel| match at.1 {
        j if j < N => m.a[(at.0, j)],
        j if j == N => m.b_v[at.0],
        _ => m.b_f[at.0],
    };
    (best, read)
}

/// A parameter the linear model depends on, with two variations of the
/// configuration: it doubled, and it at its typical value.
struct Parameter {
    name: &'static str,
    value: f64,
    unit: &'static str,
    typical_value: f64,
    doubled: PlantConfig,
    typical: PlantConfig,
}

impl Parameter {
    fn show(&self) -> String {
        format!("{} = {:e} {} (typical {:e})", self.name, self.value, self.unit, self.typical_value)
    }
}

/// Each parameter the linear model depends on, named as the FMU variable.
fn parameters(cfg: &PlantConfig) -> Vec<Parameter> {
    type Field = fn(&mut PlantParams) -> &mut f64;
    const TABLE: [(&str, &str, Field); 11] = [
        ("K_sv", "m3/(s.V)", |p| &mut p.k_sv),
        ("omega_sv", "rad/s", |p| &mut p.omega_sv),
        ("zeta_sv", "", |p| &mut p.zeta_sv),
        ("C_al", "m3/(Pa.s)", |p| &mut p.c_al),
        ("A_a", "m2", |p| &mut p.a_a),
        ("K_a", "m3/Pa", |p| &mut p.k_a),
        ("M_t", "kg", |p| &mut p.m_t),
        ("M_a", "kg", |p| &mut p.m_a),
        ("C_af", "N.s/m", |p| &mut p.c_af),
        ("C_j", "N.s/m", |p| &mut p.c_j),
        ("K_j", "N/m", |p| &mut p.k_j),
    ];
    let mut out = Vec::new();
    let mut vary = |name, unit, typical_value: f64, slot: &dyn Fn(&mut PlantConfig) -> Option<&mut f64>| {
        let (mut doubled, mut typical) = (*cfg, *cfg);
        let Some(x) = slot(&mut doubled) else { return };
        let value = *x;
        *x = 2.0 * value;
        if let Some(y) = slot(&mut typical) {
            *y = typical_value;
        }
        out.push(Parameter { name, value, unit, typical_value, doubled, typical });
    };
    for (name, unit, field) in TABLE {
        let typical = *field(&mut crate::TABLE1.clone());
        vary(name, unit, typical, &|c| Some(field(&mut c.params)));
    }
    let six = crate::SPECIMEN_6_6HZ;
    for (name, unit, typical) in [("M_b", "kg", six.m_b), ("K_b", "N/m", six.k_b), ("C_b", "N.s/m", six.c_b)] {
        vary(name, unit, typical, &|c| match &mut c.specimen {
            Specimen::Linear { m_b, k_b, c_b }
            | Specimen::BoucWen { m_b, k_b, c_b, .. }
            | Specimen::EnergyDegrading { m_b, k_b, c_b, .. } => Some(match name {
                "M_b" => m_b,
                "K_b" => k_b,
                _ => c_b,
            }),
            Specimen::Degrading { m_b, .. } if name == "M_b" => Some(m_b),
            Specimen::Degrading { c_b, .. } if name == "C_b" => Some(c_b),
            _ => None,
        });
    }
    out
}
