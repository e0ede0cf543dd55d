//! The work behind each `fdem` subcommand.

use fdem_scene::report::{Case, CaseOptions, Report};
use fdem_scene::vtu::{write_vtu, Cells, Field};
use fdem_scene::{Error, Model, Quality, Result};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Options shared by `fdem verify` and `fdem bench`.
#[derive(clap::Args, Debug, Clone)]
pub struct CaseArgs {
    /// Folder of the shipped scenes.
    #[arg(long, default_value = "scenes")]
    pub scenes: PathBuf,
    /// Folder for plots and files the cases write.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
    /// Threads for parallel solvers (0 = all cores).
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// `fdem verify`: also write DIR/verification.md and DIR/img/verify_<case>.png (error
    /// against wall time) for the cases run.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// `fdem bench coupling-curve`: this scene instead of the case's two (KGD, §6.1).
    #[arg(long, value_name = "SCENE")]
    pub scene: Option<PathBuf>,
    /// `fdem bench coupling-curve`: the k = 1 reference's length in solid steps (the other
    /// runs go to its simulated time).
    #[arg(long, value_name = "N")]
    pub steps: Option<u64>,
    /// `fdem bench coupling-curve`: the sync windows to sweep (comma-separated solid steps).
    #[arg(long, value_name = "K,K,…", value_delimiter = ',')]
    pub windows: Option<Vec<u64>>,
    /// `fdem bench coupling-curve`: the schemes to sweep (comma-separated: gauss-seidel, jacobi,
    /// implicit+constant, implicit+aitken, implicit+iqn-ils, gauss-seidel+adaptive —
    /// Gauss–Seidel with adaptive windows of at most k steps; default all).
    #[arg(long, value_name = "S,S,…", value_delimiter = ',')]
    pub schemes: Option<Vec<String>>,
}

/// The cases that take `--scene`, `--steps`, `--windows` and `--schemes`.
const SCENE_CASES: [&str; 1] = [crate::curve::CASE];

fn write_json(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Other(e.to_string()))?;
    std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
}

fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// `fdem mesh`: `mesh.vtu` (triangles with joint-zone flag and area), `features.vtu` (tagged
/// edges as line cells) and `quality.json`.
pub fn mesh(scene: &Path, out: &Path) -> Result<ExitCode> {
    let model = Model::load(scene)?;
    create_dir(out)?;
    let m = &model.mesh;
    let quality = Quality::of(m, model.scene.scene.mesh.min_angle);
    let area: Vec<f64> = (0..m.triangles.len()).map(|t| m.area(t)).collect();
    let zone: Vec<f64> = model.disc.in_zone.iter().map(|&z| z as u8 as f64).collect();
    write_vtu(
        &out.join("mesh.vtu"),
        &m.points,
        Cells::Triangles(&m.triangles),
        &[],
        &[
            Field::scalar("area", &area),
            Field::scalar("joint_zone", &zone),
        ],
    )?;
    let (lines, kinds) = feature_lines(m);
    write_vtu(
        &out.join("features.vtu"),
        &m.points,
        Cells::Lines(&lines),
        &[],
        &[Field::scalar("kind", &kinds)],
    )?;
    let summary = serde_json::json!({
        "scene": scene,
        "quality": quality,
        "fdem": {
            "n_nodes": model.disc.n_nodes(),
            "n_joints": model.disc.joints.len(),
            "n_preset_broken": model.disc.joints.fracture.iter().filter(|f| f.is_some()).count(),
        },
        "network": { "n_nodes": model.network.n_nodes(), "n_edges": model.network.n_edges() },
    });
    write_json(&out.join("quality.json"), &summary)?;
    let red = fdem_plot::RGBColor(220, 30, 30);
    let blue = fdem_plot::RGBColor(30, 60, 220);
    let fractures: Vec<[u32; 2]> = m.fractures.iter().flatten().copied().collect();
    let wells: Vec<[u32; 2]> = m.wells.iter().flatten().copied().collect();
    if let Err(e) = fdem_plot::save_mesh_png(
        &m.points,
        &m.triangles,
        &[(&fractures, red), (&wells, blue)],
        &out.join("mesh.png"),
        1600,
    ) {
        eprintln!("warning: {e}");
    }
    eprintln!(
        "{}: {} triangles, {} vertices, min angle {:.1}°, edges {:.3e}–{:.3e} m; {} FDEM nodes, {} joints; wrote {}",
        scene.display(),
        quality.n_triangles,
        quality.n_vertices,
        quality.min_angle_deg,
        quality.min_edge,
        quality.max_edge,
        model.disc.n_nodes(),
        model.disc.joints.len(),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// Tagged edges as line cells; kind: 0 outer boundary, 1 hole, 2 fracture, 3 well.
fn feature_lines(m: &fdem_scene::Mesh) -> (Vec<[u32; 2]>, Vec<f64>) {
    let mut lines = vec![];
    let mut kinds = vec![];
    let groups: [(f64, Vec<&Vec<[u32; 2]>>); 4] = [
        (0.0, m.boundaries.values().collect()),
        (1.0, m.holes.iter().collect()),
        (2.0, m.fractures.iter().collect()),
        (3.0, m.wells.iter().collect()),
    ];
    for (kind, gs) in groups {
        for e in gs.into_iter().flatten() {
            lines.push(*e);
            kinds.push(kind);
        }
    }
    (lines, kinds)
}

/// `fdem network`: the topology JSON.
pub fn network(scene: &Path, out: &Path) -> Result<ExitCode> {
    let model = Model::load(scene)?;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        create_dir(dir)?;
    }
    write_json(out, &model.network.to_json())?;
    eprintln!(
        "{}: {} hydraulic nodes, {} hydraulic edges; wrote {}",
        scene.display(),
        model.network.n_nodes(),
        model.network.n_edges(),
        out.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `fdem paths`: the tip paths of finished runs side by side — a table on stdout (length, end
/// and largest deviation, chord angle, start of growth per tip) and, with `out`, one PNG.
pub fn paths(dirs: &[std::path::PathBuf], out: Option<&Path>) -> Result<ExitCode> {
    let mut runs = vec![];
    for d in dirs {
        // The folder as given: with the usual …/NAME/out layouts a last component alone would
        // name every run "out".
        runs.push((d.display().to_string(), crate::paths::read_report(d)?));
    }
    println!("| run | fracture | tip | length, m | end deviation, m | largest deviation, m | chord angle | growth starts |");
    println!("|---|---|---|---|---|---|---|---|");
    for (name, r) in &runs {
        for t in &r.tips {
            println!(
                "| {name} | {} | ({:.3}, {:.3}) | {:.3} | {:+.3} | {:+.3} | {:+.1}° | {} |",
                t.fracture,
                t.tip[0],
                t.tip[1],
                t.length,
                t.end_deviation,
                t.max_deviation,
                t.chord_angle_deg,
                t.start
                    .map(|e| format!("step {}, t = {:.4e} s", e.step, e.time))
                    .unwrap_or_else(|| "–".into())
            );
        }
    }
    if let Some(png) = out {
        if runs.iter().all(|(_, r)| r.tips.is_empty()) {
            eprintln!(
                "fdem paths: no fracture tips in these runs (their scenes have no preset fractures with free ends): no {}",
                png.display()
            );
            return Ok(ExitCode::SUCCESS);
        }
        if let Some(dir) = png.parent().filter(|d| !d.as_os_str().is_empty()) {
            create_dir(dir)?;
        }
        crate::paths::compare_png(&runs, png)?;
        eprintln!("wrote {}", png.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `fdem fmu`: solid.fmu, fluid.fmu and lumped.fmu with the scene in their resources. The FMU libraries
/// (`libsolid.so`, `libfluid.so`) are looked up beside the fdem executable.
pub fn fmu(scene: &Path, out: &Path) -> Result<ExitCode> {
    let exe = std::env::current_exe().map_err(|e| fdem_scene::Error::Other(e.to_string()))?;
    let lib_dir = exe.parent().unwrap_or(Path::new("."));
    for f in fdem_fmu::package::build_fmus(scene, out, lib_dir)? {
        eprintln!("wrote {}", f.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// `fdem check`: parse, validate, mesh and discretise; report counts.
pub fn check(scene: &Path) -> Result<ExitCode> {
    let model = Model::load(scene)?;
    let q = Quality::of(&model.mesh, model.scene.scene.mesh.min_angle);
    if q.min_area <= 0.0 {
        return Err(Error::Other(format!(
            "{}: the mesh has an inverted or degenerate triangle",
            scene.display()
        )));
    }
    println!(
        "{}: ok — {} triangles (min angle {:.1}°), {} FDEM nodes, {} joints, network {} nodes / {} edges",
        scene.display(),
        q.n_triangles,
        q.min_angle_deg,
        model.disc.n_nodes(),
        model.disc.joints.len(),
        model.network.n_nodes(),
        model.network.n_edges()
    );
    Ok(ExitCode::SUCCESS)
}

/// `fdem verify` / `fdem bench`: run one case or all, print text or JSON. Exit 1 when a
/// verification fails.
pub fn run_cases(
    cases: &[Case],
    name: Option<String>,
    list: bool,
    json: bool,
    args: &CaseArgs,
) -> Result<ExitCode> {
    if list || name.is_none() {
        for c in cases {
            println!("{:<20} {}", c.name, c.about);
        }
        return Ok(ExitCode::SUCCESS);
    }
    let name = name.unwrap_or_default();
    // `all`, one name, or a comma-separated list.
    let selected: Vec<&Case> = if name == "all" {
        cases.iter().collect()
    } else {
        name.split(',')
            .map(|n| {
                cases.iter().find(|c| c.name == n.trim()).ok_or_else(|| {
                    let names: Vec<&str> = cases.iter().map(|c| c.name).collect();
                    Error::Other(format!("unknown case '{n}'; known: {}", names.join(", ")))
                })
            })
            .collect::<Result<_>>()?
    };
    let takes_scene = args.scene.is_some()
        || args.steps.is_some()
        || args.windows.is_some()
        || args.schemes.is_some();
    if let Some(c) = selected
        .iter()
        .find(|c| takes_scene && !SCENE_CASES.contains(&c.name))
    {
        return Err(Error::Other(format!(
            "--scene, --steps, --windows and --schemes are options of {} only, not of '{}'",
            SCENE_CASES.join(", "),
            c.name
        )));
    }
    let opts = CaseOptions {
        scenes_dir: args.scenes.clone(),
        out_dir: args.out.clone(),
        threads: args.threads,
        scene: args.scene.clone(),
        steps: args.steps,
        windows: args.windows.clone(),
        schemes: args.schemes.clone(),
    };
    create_dir(&opts.out_dir)?;
    let mut reports: Vec<Report> = vec![];
    for c in selected {
        eprintln!("running {} …", c.name);
        reports.push((c.run)(&opts)?);
    }
    if let Some(dir) = &args.report {
        let command = format!(
            "fdem verify {name} --threads {} --report {}",
            args.threads,
            dir.display()
        );
        for f in crate::verify_report::write(dir, &reports, args.threads, &command)? {
            eprintln!("wrote {}", f.display());
        }
    }
    let all_passed = reports.iter().all(|r| r.passed);
    if json {
        let text = if reports.len() == 1 {
            serde_json::to_string_pretty(&reports[0])
        } else {
            serde_json::to_string_pretty(&reports)
        };
        println!("{}", text.map_err(|e| Error::Other(e.to_string()))?);
    } else {
        for r in &reports {
            print_report(r);
        }
    }
    Ok(if all_passed {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

fn print_report(r: &Report) {
    println!("{}: {}", r.case, if r.passed { "passed" } else { "FAILED" });
    for row in &r.rows {
        let fmt = |m: &serde_json::Map<String, serde_json::Value>| {
            m.iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(" ")
        };
        let values = row
            .errors
            .as_ref()
            .or(row.metrics.as_ref())
            .map(fmt)
            .unwrap_or_default();
        let tol = if row.tolerance.is_empty() {
            String::new()
        } else {
            format!("  (tol {})", fmt(&row.tolerance))
        };
        println!(
            "  {}  {}{}  wall {:.3} s",
            fmt(&row.params),
            values,
            tol,
            row.wall_s
        );
    }
    for n in &r.notes {
        println!("  note: {n}");
    }
    for f in &r.files {
        println!("  wrote {f}");
    }
}

/// `fdem run`: prints the summary's key figures on stderr.
pub fn run(opts: &crate::run::RunOptions) -> Result<ExitCode> {
    let s = crate::run::run(opts)?;
    eprintln!(
        "{}: {} windows{}, {} solid steps to t = {:.4e} s in {:.2} s (solid {:.2} s, fluid {:.2} s, exchange {:.2} s, log {:.2} s, output {:.2} s{}){}; {} broken joints; injection pressure {} Pa; wrote {}",
        s.scene.display(),
        s.windows,
        match &s.window_control {
            Some(c) => format!(
                " (adaptive: {:.1} solid steps per window, {}–{})",
                c["mean_steps"].as_f64().unwrap_or(0.0),
                c["shortest"],
                c["longest"]
            ),
            None => String::new(),
        },
        s.steps,
        s.time,
        s.wall_s,
        s.wall_split.solid_s,
        s.wall_split.fluid_s,
        s.wall_split.exchange_s,
        s.wall_split.logging_s,
        s.wall_split.output_s,
        match &s.window_check {
            Some(c) if c.count > 0 => format!(
                ", window checks {:.2} s: {} of them, largest defect {:.3}",
                s.wall_split.check_s,
                c.count,
                c.max.map_or(0.0, |m| m.0)
            ),
            _ => String::new(),
        },
        if s.stopped_by_interrupt {
            " (interrupted)"
        } else if s.stopped_by_max_steps {
            " (stopped by --max-steps)"
        } else {
            ""
        },
        s.broken_joints.unwrap_or(0),
        s.injection_pressure.map(|p| format!("{p:.4e}")).unwrap_or_else(|| "–".into()),
        s.out.join("summary.json").display(),
    );
    // 128 + SIGINT, as a shell reports a run stopped by Ctrl-C.
    Ok(if s.stopped_by_interrupt {
        ExitCode::from(130)
    } else {
        ExitCode::SUCCESS
    })
}

/// `fdem replay`: the JSON report on stdout; exit 1 when the outputs differ.
pub fn replay(opts: &crate::replay::ReplayOptions) -> Result<ExitCode> {
    let r = crate::replay::replay(opts)?;
    let text = serde_json::to_string_pretty(&r).map_err(|e| Error::Other(e.to_string()))?;
    println!("{text}");
    Ok(if r.ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

fn print_json(v: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| Error::Other(e.to_string()))?;
    println!("{text}");
    Ok(())
}

/// `fdem log info`.
pub fn log_info(log: &Path) -> Result<ExitCode> {
    print_json(&crate::log::info(log)?)?;
    Ok(ExitCode::SUCCESS)
}

/// `fdem log doctor`: exit 1 on a damaged log.
pub fn log_doctor(log: &Path) -> Result<ExitCode> {
    let r = crate::log::doctor(log)?;
    print_json(&r)?;
    Ok(if r.ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    })
}

/// `fdem log recover`.
pub fn log_recover(log: &Path, out: &Path) -> Result<ExitCode> {
    print_json(&crate::log::recover(log, out)?)?;
    Ok(ExitCode::SUCCESS)
}
