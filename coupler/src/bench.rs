//! Benchmarks of the coupler (`fdem bench`): the cost of running the participants as FMUs,
//! and an external fluid model (lumped.fmu) swapped in for the network model.

use crate::backend::Backend;
use crate::kgd::{closed_form::Fracture, Problem};
use crate::log::{LogReader, Topic};
use crate::participant::Exchange;
use crate::run::{run, RunOptions, RunSummary};
use fdem_plot::{save_png, Plot, Series, Style};
use fdem_scene::report::{Case, CaseOptions, Report, Row};
use fdem_scene::{Error, Model, Result};
use std::path::{Path, PathBuf};

pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "fmu-overhead",
            about: "§6.1 scene (with fluid_bound = \"vertex\"), 1000 solid steps at k = 1 and k = 10: coupling-loop time with solid.fmu + fluid.fmu against in-process (best of 3, interleaved)",
            run: fmu_overhead,
        },
        Case {
            name: "lumped-vs-network",
            about: "kgd_toughness: the lumped uniform-pressure fluid FMU against the network flow model (injection pressure, wetted length, inlet aperture over time)",
            run: lumped_vs_network,
        },
        Case {
            name: crate::curve::CASE,
            about: "speed versus error of the coupling on a KGD scene and the §6.1 scene: every scheme (Gauss–Seidel, Jacobi, implicit with each acceleration) and sync window against the k = 1 Gauss–Seidel reference [--scene S] [--steps N] [--windows K,…] [--schemes S,…]",
            run: crate::curve::run_case,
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
/// Sync windows: every step (the worst case for the exchange, and the scene's own) and k = 10.
const SYNC: [u64; 2] = [1, 10];
const REPEATS: usize = 3;

/// Time in the coupling loop: solid, fluid and the exchange between them (no log, no output).
fn loop_s(s: &RunSummary) -> f64 {
    s.wall_split.solid_s + s.wall_split.fluid_s + s.wall_split.exchange_s
}

/// A copy of `scene` in `dir` with the vertex bound on the fluid's stiffening of the faces:
/// the §6.1 scene's `fluid_bound = "faces"` holds only at one step per window
/// (docs/coupling.md), and both windows are timed at the same steps.
fn vertex_scene(scene: &Path, dir: &Path) -> Result<PathBuf> {
    let text = std::fs::read_to_string(scene).map_err(|e| Error::io(scene, e))?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let out = dir.join(scene.file_name().unwrap_or_default());
    let text = text.replace("fluid_bound = \"faces\"", "fluid_bound = \"vertex\"");
    std::fs::write(&out, text).map_err(|e| Error::io(&out, e))?;
    Ok(out)
}

fn fmu_overhead(opts: &CaseOptions) -> Result<Report> {
    let dir = opts.out_dir.join("fmu-overhead");
    let scene = vertex_scene(&opts.scenes_dir.join(SCENE), &dir)?;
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

/// One fluid model's history: per logged window, t1 and the fracture measured as the KGD
/// verification does ([`Problem::fracture`]: half-length, inlet aperture, inlet net pressure).
struct History {
    t: Vec<f64>,
    f: Vec<Fracture>,
}

fn history(log: &Path, model: &Model, problem: &Problem) -> Result<History> {
    let reader = LogReader::open(log)?;
    let mut h = History {
        t: vec![],
        f: vec![],
    };
    for w in reader
        .windows()
        .iter()
        .filter(|w| w.complete && w.index > 0)
    {
        let get = |t: Topic| w.fields.get(&t).cloned().unwrap_or_default();
        let ex = Exchange {
            aperture_start: get(Topic::ApertureStart),
            aperture_end: get(Topic::ApertureEnd),
            edge_length: get(Topic::EdgeLength),
            broken: get(Topic::Broken).iter().map(|&b| b != 0.0).collect(),
            pressure: get(Topic::Pressure),
        };
        h.t.push(w.t1);
        h.f.push(problem.fracture(&model.network, &ex));
    }
    Ok(h)
}

/// The fracture at the first window ending at or after `t`.
fn at(h: &History, t: f64) -> Fracture {
    let i =
        h.t.iter()
            .position(|&x| x >= t)
            .unwrap_or(h.t.len().saturating_sub(1));
    h.f.get(i).copied().unwrap_or(Fracture {
        l: f64::NAN,
        w0: f64::NAN,
        p0: f64::NAN,
    })
}

fn lumped_vs_network(opts: &CaseOptions) -> Result<Report> {
    compare_fluids(
        &opts.scenes_dir.join(COMPARE_SCENE),
        &opts.out_dir,
        opts.threads,
    )
}

/// Runs a KGD scene with the network fluid (in-process) and with lumped.fmu; rows at one
/// third, two thirds and the end of the run with both models' L, w₀, p₀ (net), the closed
/// form of the toughness regime, and the models' relative differences; one PNG per quantity.
pub fn compare_fluids(scene: &Path, out: &Path, threads: usize) -> Result<Report> {
    let model = Model::load(scene)?;
    let problem = Problem::of(&model)?;
    let name = model.scene.name();
    // The runs (logs of 10⁵ windows) go to a scratch folder; only the plots to `out`.
    let dir = std::env::temp_dir().join(format!(
        "fdem-lumped-vs-network-{name}-{}",
        std::process::id()
    ));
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
        runs.push(history(
            &dir.join(label).join("coupling.mcap"),
            &model,
            &problem,
        )?);
    }
    let (net, lum) = (&runs[0], &runs[1]);
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs().max(f64::MIN_POSITIVE);
    let mut rows = vec![];
    for t in [problem.end / 3.0, 2.0 * problem.end / 3.0, problem.end] {
        let (n, l) = (at(net, t), at(lum, t));
        let e = problem.groups.toughness(t);
        let mut row = Row::new().param("scene", name.as_str()).param("t", t);
        for (q, a, b, x) in [
            ("L", n.l, l.l, e.l),
            ("w0", n.w0, l.w0, e.w0),
            ("p0", n.p0, l.p0, e.p0),
        ] {
            row = row
                .metric(&format!("{q}_network"), a)
                .metric(&format!("{q}_lumped"), b)
                .metric(&format!("{q}_closed_form"), x)
                .metric(&format!("{q}_lumped_vs_network"), rel(b, a));
        }
        rows.push(
            row.metric("wall_network_s", wall[0])
                .metric("wall_lumped_s", wall[1])
                .wall(wall[0] + wall[1]),
        );
    }
    let mut files = vec![];
    // 400 evenly spaced samples: a point per window (10⁵ at k = 1) would draw each joint
    // break's pressure drop as a vertical line.
    let times: Vec<f64> = (1..=400).map(|i| problem.end * i as f64 / 400.0).collect();
    let quantities: [(&str, &str, fn(&Fracture) -> f64); 3] = [
        ("half_length", "half-length L, m", |f| f.l),
        ("inlet_aperture", "inlet aperture w0, mm", |f| f.w0 * 1e3),
        ("inlet_pressure", "inlet net pressure p0, MPa", |f| {
            f.p0 * 1e-6
        }),
    ];
    for (what, y, get) in quantities {
        let mut series: Vec<Series> = [
            (net, "network model (in-process)", 0),
            (lum, "lumped.fmu", 1),
        ]
        .into_iter()
        .map(|(h, l, c)| {
            let pts = times.iter().map(|&t| (t, get(&at(h, t)))).collect();
            Series::new(l, pts, Style::Line, c)
        })
        .collect();
        let exact = times
            .iter()
            .filter(|&&t| t > 0.05 * problem.end)
            .map(|&t| (t, get(&problem.groups.toughness(t))))
            .collect();
        series.push(Series::new(
            "KGD toughness closed form",
            exact,
            Style::Line,
            2,
        ));
        let plot = Plot {
            title: format!("{name}: lumped vs network fluid"),
            x_label: "t, s".into(),
            y_label: y.into(),
            series,
            ..Default::default()
        };
        let path: PathBuf = out.join(format!("lumped_vs_network_{what}.png"));
        save_png(&plot, &path, (800, 500)).map_err(Error::Other)?;
        files.push(path.display().to_string());
    }
    let _ = std::fs::remove_dir_all(&dir);
    let mut r = Report::new("lumped-vs-network", rows, true);
    r.files = files;
    Ok(r)
}
