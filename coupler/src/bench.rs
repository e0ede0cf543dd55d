//! Benchmarks of the coupler (`fdem bench`): the cost of running the participants as FMUs.

use crate::backend::Backend;
use crate::run::{run, RunOptions, RunSummary};
use fdem_scene::report::{Case, CaseOptions, Report, Row};
use fdem_scene::{Error, Result};

pub fn cases() -> Vec<Case> {
    vec![Case {
        name: "fmu-overhead",
        about: "§6.1 scene, 1000 solid steps at k = 1 and k = 10: coupling-loop time with solid.fmu + fluid.fmu against in-process (best of 3, interleaved)",
        run: fmu_overhead,
    }]
}

const SCENE: &str = "simulfrac_one_well_iso.toml";
const STEPS: u64 = 1000;
/// Sync windows: every step (the worst case for the exchange) and the scene's own k.
const SYNC: [u64; 2] = [1, 10];
const REPEATS: usize = 3;

/// Time in the coupling loop: solid, fluid and the exchange between them (no log, no output).
fn loop_s(s: &RunSummary) -> f64 {
    s.wall_split.solid_s + s.wall_split.fluid_s + s.wall_split.exchange_s
}

fn fmu_overhead(opts: &CaseOptions) -> Result<Report> {
    let scene = opts.scenes_dir.join(SCENE);
    let dir = opts.out_dir.join("fmu-overhead");
    let exe = std::env::current_exe().map_err(|e| Error::Other(e.to_string()))?;
    let lib_dir = exe.parent().unwrap_or(std::path::Path::new("."));
    let t = std::time::Instant::now();
    fdem_fmu::package::build_fmus(&scene, &dir.join("fmus"), lib_dir)?;
    let package_s = t.elapsed().as_secs_f64();
    let mut rows = vec![];
    let mut all_identical = true;
    for k in SYNC {
        let base = RunOptions {
            scene: scene.clone(),
            max_steps: Some(STEPS),
            sync_steps: Some(k),
            output_every: Some(u64::MAX),
            threads: opts.threads,
            quiet: true,
            no_log: true,
            ..Default::default()
        };
        let with_fmus = RunOptions {
            out: Some(dir.join("fmu")),
            solid: Backend::Fmu(dir.join("fmus/solid.fmu")),
            fluid: Backend::Fmu(dir.join("fmus/fluid.fmu")),
            ..base.clone()
        };
        let in_process = RunOptions {
            out: Some(dir.join("lib")),
            ..base
        };
        let (mut lib, mut fmu) = (f64::INFINITY, f64::INFINITY);
        let mut identical = true;
        for _ in 0..REPEATS {
            let a = run(&in_process)?;
            let b = run(&with_fmus)?;
            lib = lib.min(loop_s(&a));
            fmu = fmu.min(loop_s(&b));
            identical &= a.time.to_bits() == b.time.to_bits()
                && a.broken_joints == b.broken_joints
                && a.kinetic_energy.map(f64::to_bits) == b.kinetic_energy.map(f64::to_bits)
                && a.injected_volume.map(f64::to_bits) == b.injected_volume.map(f64::to_bits);
        }
        all_identical &= identical;
        rows.push(
            Row::new()
                .param("scene", SCENE)
                .param("steps", STEPS)
                .param("sync_steps", k)
                .param("threads", opts.threads as u64)
                .metric("in_process_loop_s", lib)
                .metric("fmu_loop_s", fmu)
                .metric("overhead", fmu / lib - 1.0)
                .metric("package_s", package_s)
                .metric("identical", identical as u8 as f64)
                .wall(lib + fmu),
        );
    }
    Ok(Report::new("fmu-overhead", rows, all_identical))
}
