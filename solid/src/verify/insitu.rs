//! `insitu`: after in-situ initialisation the element stresses equal the prescribed state within
//! 1%, on a free plate loaded by the in-situ boundary tractions σ₀·n:
//! - `prestress` on a fully jointed plate: the triangles start at σ₀ and every joint at the offset
//!   that makes it carry σ₀·n, so the state is in equilibrium from the start;
//! - `relax` (dynamic relaxation from zero stress) on a plain continuum plate;
//! - `relax` on the fully jointed plate is reported without a tolerance: the joints' penalty
//!   compliance (h/p per joint, p = 10E) depends on their orientation, so the relaxed element
//!   stresses scatter by several percent around σ₀ — an FDEM property, cured by prestress.

use super::{inline, solver};
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::Result;

const S0: [f64; 3] = [-10.0e6, -4.0e6, 2.0e6];

fn scene(init: &str, jointed: bool) -> String {
    let joints = if jointed {
        "[joints]\ntensile_strength = 1.0e6\ncohesion = 2.0e6\nfriction_angle = 30.0\nGI = 50.0\nGII = 200.0\n"
    } else {
        ""
    };
    format!(
        r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 3000.0
{joints}[insitu]
sxx = {}
syy = {}
sxy = {}
init = "{init}"
"#,
        S0[0], S0[1], S0[2]
    )
}

/// Max over elements of max_k |σ_k − σ₀_k| / max_k |σ₀_k| after initialisation (and, for
/// prestress, after relaxing the joints into equilibrium).
pub(crate) fn error(init: &str, jointed: bool, opts: &CaseOptions) -> Result<(f64, usize, u64)> {
    let model = inline(&format!("insitu-{init}"), &scene(init, jointed))?;
    let mut s = solver(&model, opts)?;
    let (steps, _) = s.relax(1e-7, 30_000)?;
    let scale = S0.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = s
        .element_stress()
        .iter()
        .map(|st| (0..3).map(|k| (st[k] - S0[k]).abs()).fold(0.0, f64::max))
        .fold(0.0, f64::max)
        / scale;
    Ok((err, s.joints.len(), steps))
}

pub fn run(opts: &CaseOptions) -> Result<Report> {
    let mut rows = vec![];
    for (init, jointed, asserted) in [
        ("prestress", true, true),
        ("relax", false, true),
        ("relax", true, false),
    ] {
        let (res, wall) = timed(|| error(init, jointed, opts));
        let (err, nj, steps) = res?;
        let row = Row::new()
            .param("init", init)
            .param("n_joints", nj)
            .param("relaxation_steps", steps)
            .error("stress_rel", err)
            .wall(wall);
        rows.push(if asserted {
            row.tolerance("stress_rel", 0.01)
        } else {
            row
        });
    }
    Ok(Report::new("insitu", rows, true))
}

#[cfg(test)]
mod tests {
    #[test]
    fn insitu_element_stresses_within_1_percent() {
        let r = super::run(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }
}
