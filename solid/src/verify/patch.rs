//! `patch`: a uniform strain is reproduced exactly by the triangles (patch test, on a plain
//! continuum mesh: in a jointed zone a uniform strain also needs the joints' penalty
//! deformation, so it is not an exact discrete state there), and a rigid rotation by 90° makes no
//! stress and no force on a fully jointed mesh.

use super::{inline, solver};
use crate::boundary::FIX_XY;
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::{Model, Result};

/// A 1 m × 1 m square, E = 10 GPa, ν = 0.25: the plain continuum of the patch test.
pub(crate) const SCENE: &str = r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 2000.0
"#;

/// The same square, fully jointed, for the rotation test.
pub(crate) const JOINTED: &str = r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
[joints]
tensile_strength = 1.0e6
cohesion = 2.0e6
friction_angle = 30.0
GI = 50.0
GII = 200.0
"#;

/// Displacement gradient of the patch test (small, so joints stay far below their strength).
const G: [[f64; 2]; 2] = [[1.0e-5, 2.0e-5], [-0.5e-5, -3.0e-5]];

fn affine(p: [f64; 2]) -> [f64; 2] {
    [
        p[0] + G[0][0] * p[0] + G[0][1] * p[1],
        p[1] + G[1][0] * p[0] + G[1][1] * p[1],
    ]
}

fn boundary_nodes(model: &Model) -> Vec<u32> {
    let mut v: Vec<u32> = model
        .disc
        .faces
        .values()
        .flatten()
        .flat_map(|f| f.nodes)
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The measured errors: (interior force / force scale, stress error / stress scale after an
/// imposed uniform strain, the same after relaxing a perturbed interior, max stress / E and max
/// nodal force / (E h) after a rigid 90° rotation).
pub(crate) fn measure(opts: &CaseOptions) -> Result<([f64; 4], usize)> {
    let model = inline("patch", SCENE)?;
    let mut s = solver(&model, opts)?;
    let bnd = boundary_nodes(&model);
    let mut on_boundary = vec![false; s.n_nodes()];
    bnd.iter().for_each(|&n| on_boundary[n as usize] = true);
    let young = s.material.young;
    // Exact plane-strain St Venant–Kirchhoff stress of F = I + G (Cauchy).
    let f = [1.0 + G[0][0], G[0][1], G[1][0], 1.0 + G[1][1]];
    let expected =
        crate::triangle::cauchy(&f, &crate::triangle::pk2(&s.triangle_law, &f, &[0.0; 3]));
    let scale = expected.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let stress_err = |s: &crate::SolidSolver| {
        s.element_stress()
            .iter()
            .map(|st| {
                (0..3)
                    .map(|k| (st[k] - expected[k]).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
            / scale
    };

    // 1. Impose the affine field everywhere: interior nodes must be in equilibrium.
    for i in 0..s.n_nodes() {
        s.x[i] = affine(s.x_ref[i]);
    }
    let forces = s.internal_forces();
    let h = 0.1;
    let force_scale = scale * h;
    let interior = (0..s.n_nodes())
        .filter(|&i| !on_boundary[i])
        .map(|i| forces[i][0].hypot(forces[i][1]))
        .fold(0.0, f64::max);
    let e_static = stress_err(&s);

    // 2. Fix the boundary there, perturb the interior, relax: the uniform state must come back.
    s.prescribe_velocity(&bnd, FIX_XY, [0.0, 0.0]);
    let mut x = s.positions();
    for i in 0..x.len() {
        if !on_boundary[i] {
            let k = i as f64;
            x[i][0] += 1e-6 * (k * 0.7).sin();
            x[i][1] += 1e-6 * (k * 1.3).cos();
        }
    }
    s.set_positions(&x)?;
    s.relax(1e-12, 200_000)?;
    let e_relaxed = stress_err(&s);

    // 3. Rigid rotation by 90° about (0.3, −0.2) plus a translation, fully jointed mesh.
    let jointed = inline("patch-jointed", JOINTED)?;
    let mut r = solver(&jointed, opts)?;
    for i in 0..r.n_nodes() {
        let p = r.x_ref[i];
        r.x[i] = [0.3 - (p[1] + 0.2) + 5.0, -0.2 + (p[0] - 0.3) - 1.0];
    }
    let rot_forces = r.internal_forces();
    let rot_stress = r
        .element_stress()
        .iter()
        .flatten()
        .fold(0.0f64, |m, v| m.max(v.abs()))
        / young;
    let rot_force = rot_forces
        .iter()
        .map(|f| f[0].hypot(f[1]))
        .fold(0.0, f64::max)
        / (young * h);
    Ok((
        [
            interior / force_scale,
            e_static,
            e_relaxed,
            rot_stress.max(rot_force),
        ],
        r.joints.len(),
    ))
}

pub fn run(opts: &CaseOptions) -> Result<Report> {
    let (res, wall) = timed(|| measure(opts));
    let ([force, stat, relaxed, rot], n_joints) = res?;
    let rows = vec![
        Row::new()
            .param("test", "uniform strain imposed (continuum)")
            .error("interior_force_rel", force)
            .error("stress_rel", stat)
            .tolerance("interior_force_rel", 1e-9)
            .tolerance("stress_rel", 1e-9)
            .wall(wall),
        Row::new()
            .param("test", "perturbed interior relaxed")
            .error("stress_rel", relaxed)
            .tolerance("stress_rel", 1e-6)
            .wall(wall),
        Row::new()
            .param("test", "rigid rotation by 90° (fully jointed)")
            .param("n_joints", n_joints)
            .error("stress_over_E", rot)
            .tolerance("stress_over_E", 1e-12)
            .wall(wall),
    ];
    Ok(Report::new("patch", rows, true))
}

#[cfg(test)]
mod tests {
    #[test]
    fn uniform_strain_is_exact_and_rotation_is_stress_free() {
        let r = super::run(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }
}
