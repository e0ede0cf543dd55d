//! `energy`: undamped elastic vibration conserves the total energy (kinetic + strain) within 1%
//! over 10⁴ steps; plus checks of the critical time step estimate.

use super::{inline, solver};
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::Result;

/// A free 1 m × 0.5 m plate, no damping, E = 10 GPa, ν = 0.25, ρ = 2500 kg/m³.
pub(crate) const SCENE: &str = r#"
[domain]
width = 1.0
height = 0.5
[mesh]
size = 0.05
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
"#;

pub const STEPS: u64 = 10_000;

/// Runs the vibration; returns (max |E − E₀|/E₀, E₀, steps, periods of the slowest excited mode).
pub(crate) fn vibrate(opts: &CaseOptions) -> Result<(f64, f64, usize)> {
    let model = inline("energy", SCENE)?;
    let mut s = solver(&model, opts)?;
    // A smooth, momentum-free initial velocity: bending and stretching of the plate.
    let v0 = 0.1;
    for i in 0..s.n_nodes() {
        let [x, y] = s.x_ref[i];
        let (sx, sy) = (
            (std::f64::consts::PI * x).sin(),
            (2.0 * std::f64::consts::PI * y).cos(),
        );
        s.v[i] = [v0 * (x - 0.5) * sy, v0 * sx * (y - 0.25) * 4.0];
    }
    // Remove the net momentum so the plate does not drift.
    let m: f64 = s.mass.iter().sum();
    let p = s
        .mass
        .iter()
        .zip(&s.v)
        .fold([0.0; 2], |a, (mi, v)| [a[0] + mi * v[0], a[1] + mi * v[1]]);
    s.v.iter_mut()
        .for_each(|v| *v = [v[0] - p[0] / m, v[1] - p[1] / m]);
    // Leapfrog energy at step n: strain energy at x_n and ½ m v_{n−½}·v_{n+½}.
    let mut e0 = None;
    let mut worst = 0.0f64;
    let mut prev = s.v.clone();
    for _ in 0..STEPS {
        let se = s.strain_energy();
        prev.copy_from_slice(&s.v);
        s.step()?;
        let ke: f64 = (0..s.n_nodes())
            .map(|i| 0.5 * s.mass[i] * (prev[i][0] * s.v[i][0] + prev[i][1] * s.v[i][1]))
            .sum();
        let e = se + ke;
        let e0 = *e0.get_or_insert(e);
        worst = worst.max((e - e0).abs() / e0);
    }
    Ok((worst, e0.unwrap_or(0.0), s.triangles.len()))
}

pub fn run(opts: &CaseOptions) -> Result<Report> {
    let (res, wall) = timed(|| vibrate(opts));
    let (err, e0, nt) = res?;
    let rows = vec![Row::new()
        .param("steps", STEPS)
        .param("n_triangles", nt)
        .param("initial_energy_J", e0)
        .error("energy_drift_rel", err)
        .tolerance("energy_drift_rel", 0.01)
        .wall(wall)];
    Ok(Report::new("energy", rows, true))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_vibration_conserves_energy_within_1_percent() {
        let r = run(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }

    /// Runs a jointed plate with a kick at Δt = factor × the estimate; true = it stayed bounded.
    fn stable_at(factor: f64) -> bool {
        let model = inline("dt", super::super::patch::JOINTED).unwrap();
        let mut s = crate::SolidSolver::new(&model).unwrap();
        let dt = factor * s.critical_step().dt;
        s.force_dt(dt);
        s.damping = 0.0;
        for i in 0..s.n_nodes() {
            s.v[i] = [
                1e-3 * ((i * 7919) % 13) as f64 / 13.0,
                -1e-3 * ((i * 104729) % 11) as f64 / 11.0,
            ];
        }
        s.advance(3000).is_ok() && s.kinetic_energy() < 1.0
    }

    #[test]
    fn element_viscosity_damps_vibration_and_shortens_the_step() {
        let plain = inline("plain", SCENE).unwrap();
        let text = format!("{}\nviscous = 0.2\n", SCENE.trim_end());
        let viscous = inline("viscous", &text).unwrap();
        let a = crate::SolidSolver::new(&plain).unwrap();
        let mut b = crate::SolidSolver::new(&viscous).unwrap();
        let ratio = b.critical_step().dt / a.critical_step().dt;
        assert!(
            (ratio - ((1.0f64 + 0.04).sqrt() - 0.2)).abs() < 1e-12,
            "{ratio}"
        );
        let v: Vec<[f64; 2]> = b
            .reference_positions()
            .iter()
            .map(|&[x, y]| [0.1 * (9.0 * y).sin(), 0.1 * (7.0 * x).cos()])
            .collect();
        b.set_velocities(&v).unwrap();
        b.advance(1).unwrap();
        let e0 = b.kinetic_energy() + b.strain_energy();
        b.advance(4000).unwrap();
        let e1 = b.kinetic_energy() + b.strain_energy();
        assert!(
            e1 < 0.9 * e0,
            "viscous damping removed too little energy: {e0} → {e1}"
        );
    }

    #[test]
    fn divergence_is_an_error_that_names_the_cure() {
        let model = inline("dt", super::super::patch::JOINTED).unwrap();
        let mut s = crate::SolidSolver::new(&model).unwrap();
        let dt = 4.0 * s.critical_step().dt;
        s.force_dt(dt);
        let v: Vec<[f64; 2]> = (0..s.n_nodes())
            .map(|i| [1e-3 * ((i * 7919) % 13) as f64, 0.0])
            .collect();
        s.set_velocities(&v).unwrap();
        let msg = s
            .advance(5000)
            .err()
            .expect("4× the critical step must diverge")
            .to_string();
        assert!(
            msg.contains("diverged") && msg.contains("solid.dt"),
            "{msg}"
        );
    }

    #[test]
    fn critical_step_estimate_is_safe_and_not_far_off() {
        assert!(stable_at(0.99), "unstable below the estimate");
        assert!(
            !stable_at(4.0),
            "still stable at 4× the estimate: the estimate is too conservative"
        );
    }

    #[test]
    fn a_scene_dt_above_the_critical_step_is_a_clear_error() {
        let text = format!("{}\ndt = 1.0e-3\n", SCENE.trim_end());
        let model = inline("bad-dt", &text).unwrap();
        let msg = crate::SolidSolver::new(&model)
            .err()
            .expect("dt = 1 ms must be rejected")
            .to_string();
        assert!(
            msg.contains("solid.dt") && msg.contains("critical time step"),
            "{msg}"
        );
    }
}
