//! `fdem bench solid`: throughput of the explicit step on an intact, fully jointed mesh, in
//! triangle-steps/s and joint-steps/s, for several sizes and thread counts. Release builds only
//! give meaningful numbers; timing is never asserted.

use crate::SolidSolver;
use fdem_scene::report::{Case, CaseOptions, Report, Row};
use fdem_scene::{Model, Result};

pub fn cases() -> Vec<Case> {
    vec![Case {
        name: "solid",
        about: "solid: triangle-steps/s on intact fully jointed meshes (5k–500k triangles, 1 and all threads)",
        run,
    }]
}

/// A fully jointed unit square meshed at edge length `h`.
pub fn jointed_square(h: f64) -> Result<Model> {
    let text = format!(
        r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = {h}
max_triangles = 5000000
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 1.0
[joints]
tensile_strength = 1.0e6
cohesion = 2.0e6
friction_angle = 30.0
GI = 50.0
GII = 200.0
"#
    );
    Model::build(fdem_scene::parse("bench.toml", text)?)
}

/// Edge length that gives about `n` triangles on the unit square (measured on this mesher).
fn size_for(n: f64) -> f64 {
    (4.0 / n).sqrt()
}

/// The benchmark solver on `threads` threads, with a small smooth velocity field so the joints
/// work in their elastic range.
pub fn prepare(model: &Model, threads: usize) -> Result<SolidSolver> {
    let mut s = SolidSolver::new(model)?;
    s.set_threads(threads)?;
    let v: Vec<[f64; 2]> = s
        .reference_positions()
        .iter()
        .map(|&[x, y]| [1e-4 * (3.0 * y).sin(), 1e-4 * (2.0 * x).cos()])
        .collect();
    s.set_velocities(&v)?;
    Ok(s)
}

/// Steps per second of `s` over `steps` steps after a warm-up.
pub fn throughput(s: &mut SolidSolver, steps: u64) -> Result<f64> {
    s.advance(5)?;
    let t = std::time::Instant::now();
    s.advance(steps)?;
    Ok(steps as f64 / t.elapsed().as_secs_f64())
}

fn run(opts: &CaseOptions) -> Result<Report> {
    let sizes: Vec<f64> = match std::env::var("FDEM_BENCH_SIZES") {
        Ok(v) => v.split(',').filter_map(|s| s.trim().parse().ok()).collect(),
        Err(_) => vec![5e3, 2e4, 8e4, 3.2e5, 5e5],
    };
    let all = if opts.threads == 0 {
        rayon::current_num_threads()
    } else {
        opts.threads
    };
    let mut threads = vec![1];
    if all > 1 {
        threads.push(all);
    }
    let mut rows = vec![];
    for n in sizes {
        let (model, mesh_s) = fdem_scene::report::timed(|| jointed_square(size_for(n)));
        let model = model?;
        for &th in &threads {
            let mut s = prepare(&model, th)?;
            let nt = s.n_triangles();
            let steps = ((4e7 / nt as f64) as u64).clamp(20, 5000);
            let (rate, wall) = fdem_scene::report::timed(|| throughput(&mut s, steps));
            let rate = rate?;
            rows.push(
                Row::new()
                    .param("n_triangles", nt)
                    .param("n_joints", s.n_joints())
                    .param("n_nodes", s.n_nodes())
                    .param("threads", th)
                    .param("steps", steps)
                    .metric("triangle_steps_per_s", rate * nt as f64)
                    .metric("joint_steps_per_s", rate * s.n_joints() as f64)
                    .metric("steps_per_s", rate)
                    .metric("mesh_s", mesh_s)
                    .wall(wall),
            );
        }
    }
    Ok(Report::new("solid", rows, true))
}
