//! Benchmarks of the coupler (`fdem bench`): the cost of running the participants as FMUs,
//! and an external fluid model (lumped.fmu) swapped in for the network model.

use crate::backend::Backend;
use crate::log::{LogReader, Topic};
use crate::run::{run, RunOptions, RunSummary};
use fdem_plot::{save_png, Plot, Series, Style};
use fdem_scene::report::{Case, CaseOptions, Report, Row};
use fdem_scene::{Error, Model, Result};
use std::path::{Path, PathBuf};

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "fmu-overhead",
            about: "§6.1 scene, 1000 solid steps at k = 1 and k = 10: coupling-loop time with solid.fmu + fluid.fmu against in-process (best of 3, interleaved)",
            run: fmu_overhead,
        },
        Case {
            name: "lumped-vs-network",
            about: "kgd_toughness: the lumped uniform-pressure fluid FMU against the network flow model (injection pressure, wetted length, inlet aperture over time)",
            run: lumped_vs_network,
        },
    ]
}

/// The FMUs of `scene` in `dir` (built from the libraries beside the fdem executable).
fn package(scene: &Path, dir: &Path) -> Result<f64> {
    let exe = std::env::current_exe().map_err(|e| Error::Other(e.to_string()))?;
    let lib_dir = exe.parent().unwrap_or(Path::new("."));
    let t = std::time::Instant::now();
    fdem_fmu::package::build_fmus(scene, dir, lib_dir)?;
    Ok(t.elapsed().as_secs_f64())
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
    let package_s = package(&scene, &dir.join("fmus"))?;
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

const COMPARE_SCENE: &str = "kgd_toughness.toml";

/// One fluid model's history: per window (t1, injection pressure, wetted length, inlet
/// aperture).
struct History {
    t: Vec<f64>,
    p: Vec<f64>,
    wetted: Vec<f64>,
    w0: Vec<f64>,
}

/// Reads a run's history from its log; the inlet aperture is the largest aperture at the
/// injection node (the fracture mouth).
fn history(log: &Path, model: &Model) -> Result<History> {
    let reader = LogReader::open(log)?;
    let inlet = model
        .scene
        .scene
        .injection
        .first()
        .and_then(|i| i.point)
        .and_then(|p| model.network.nearest_node(p))
        .map(|(n, _)| n)
        .ok_or_else(|| {
            Error::Other(format!(
                "{}: no point injection to compare at",
                model.scene.path.display()
            ))
        })?;
    let ends: Vec<(usize, bool)> = model
        .network
        .edge_nodes
        .iter()
        .enumerate()
        .filter_map(|(e, &[a, b])| (a == inlet || b == inlet).then_some((e, a == inlet)))
        .collect();
    let mut h = History {
        t: vec![],
        p: vec![],
        wetted: vec![],
        w0: vec![],
    };
    for w in reader
        .windows()
        .iter()
        .filter(|w| w.complete && w.index > 0)
    {
        let (Some(d), Some(a0), Some(a1)) = (
            &w.diagnostics,
            w.fields.get(&Topic::ApertureStart),
            w.fields.get(&Topic::ApertureEnd),
        ) else {
            continue;
        };
        h.t.push(w.t1);
        h.p.push(d.injection_pressure.unwrap_or(0.0));
        h.wetted.push(d.wetted_length.unwrap_or(0.0));
        h.w0.push(
            ends.iter()
                .map(|&(e, first)| if first { a0[e] } else { a1[e] })
                .fold(0.0, f64::max),
        );
    }
    Ok(h)
}

/// The value of `v` at the first window ending at or after `t`.
fn at(h: &History, v: &[f64], t: f64) -> f64 {
    let i =
        h.t.iter()
            .position(|&x| x >= t)
            .unwrap_or(h.t.len().saturating_sub(1));
    v.get(i).copied().unwrap_or(f64::NAN)
}

fn lumped_vs_network(opts: &CaseOptions) -> Result<Report> {
    compare_fluids(
        &opts.scenes_dir.join(COMPARE_SCENE),
        &opts.out_dir,
        opts.threads,
    )
}

/// Runs `scene` with the network fluid (in-process) and with lumped.fmu; rows at one third,
/// two thirds and the end of the run with both models' values and their relative difference.
pub fn compare_fluids(scene: &Path, out: &Path, threads: usize) -> Result<Report> {
    let model = Model::load(scene)?;
    let name = model.scene.name();
    let dir = out.join(format!("lumped-vs-network-{name}"));
    package(scene, &dir.join("fmus"))?;
    let base = RunOptions {
        scene: scene.to_path_buf(),
        threads,
        quiet: true,
        no_timing: true,
        output_every: Some(u64::MAX),
        ..Default::default()
    };
    let mut wall = vec![];
    let mut runs = vec![];
    for (label, fluid) in [
        ("network", Backend::InProcess),
        ("lumped", Backend::Fmu(dir.join("fmus/lumped.fmu"))),
    ] {
        let o = RunOptions {
            out: Some(dir.join(label)),
            fluid,
            ..base.clone()
        };
        let s = run(&o)?;
        wall.push(s.wall_s);
        runs.push(history(&dir.join(label).join("coupling.mcap"), &model)?);
    }
    let (net, lum) = (&runs[0], &runs[1]);
    let end = net.t.last().copied().unwrap_or(0.0);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
    let mut rows = vec![];
    for t in [end / 3.0, 2.0 * end / 3.0, end] {
        let (pn, pl) = (at(net, &net.p, t), at(lum, &lum.p, t));
        let (ln, ll) = (at(net, &net.wetted, t), at(lum, &lum.wetted, t));
        let (wn, wl) = (at(net, &net.w0, t), at(lum, &lum.w0, t));
        rows.push(
            Row::new()
                .param("scene", name.as_str())
                .param("t", t)
                .metric("p_network", pn)
                .metric("p_lumped", pl)
                .metric("p_rel_diff", rel(pl, pn))
                .metric("wetted_network", ln)
                .metric("wetted_lumped", ll)
                .metric("wetted_rel_diff", rel(ll, ln))
                .metric("w0_network", wn)
                .metric("w0_lumped", wl)
                .metric("w0_rel_diff", rel(wl, wn))
                .wall(wall[0] + wall[1]),
        );
    }
    let mut files = vec![];
    let series = |f: &dyn Fn(&History) -> Vec<f64>, scale: f64| {
        [(net, "network model", 0), (lum, "lumped (lumped.fmu)", 1)]
            .into_iter()
            .map(|(h, l, c)| {
                let pts = h.t.iter().zip(f(h)).map(|(&t, v)| (t, v * scale)).collect();
                Series::new(l, pts, Style::Line, c)
            })
            .collect::<Vec<_>>()
    };
    for (what, y, f, scale) in [
        (
            "pressure",
            "injection pressure, MPa",
            (&|h: &History| h.p.clone()) as &dyn Fn(&History) -> Vec<f64>,
            1e-6,
        ),
        (
            "wetted",
            "wetted length, m",
            &|h: &History| h.wetted.clone(),
            1.0,
        ),
        (
            "aperture",
            "inlet aperture, mm",
            &|h: &History| h.w0.clone(),
            1e3,
        ),
    ] {
        let plot = Plot {
            title: format!("{name}: lumped vs network fluid — {what}"),
            x_label: "t, s".into(),
            y_label: y.into(),
            series: series(f, scale),
            ..Default::default()
        };
        let path: PathBuf = out.join(format!("lumped_vs_network_{what}.png"));
        save_png(&plot, &path, (800, 500)).map_err(Error::Other)?;
        files.push(path.display().to_string());
    }
    let mut r = Report::new("lumped-vs-network", rows, true);
    r.files = files;
    Ok(r)
}
