//! Verification `flow1d` (paper §5.1, DESIGN §6, §11): unsteady flow in one rigid fracture
//! against the series solution of [`crate::analytic`], for h = 0.1, 0.05, 0.02 m, both schemes,
//! at t = 0.6 ms and 2.4 ms; plus the implicit scheme at 100× the explicit critical step.
//!
//! Errors over the fracture's network nodes: `l2_rel` = ‖p − p_a‖₂ / ‖p_a‖₂ and
//! `max_rel` = max |p − p_a| / p₀ (fractions). The scene is `scenes/flow1d.toml`; the h sweep
//! overrides `mesh.size` and rebuilds the model.

use crate::analytic;
use crate::rigid::rigid_apertures;
use crate::solver::FluidSolver;
use fdem_plot::{save_png, Plot, Series, Style};
use fdem_scene::report::{CaseOptions, Report, Row};
use fdem_scene::scene::FluidScheme;
use fdem_scene::{Error, Model, Result};
use std::path::Path;
use std::time::Instant;

/// Mesh sizes of the paper, m.
pub const SIZES: [f64; 3] = [0.1, 0.05, 0.02];
/// Comparison times of the paper, s.
pub const TIMES: [f64; 2] = [0.6e-3, 2.4e-3];
/// Tolerance on `l2_rel` at h = 0.02 m (the target).
pub const L2_TOL: f64 = 0.01;
/// Implicit step of the accuracy rows, as a multiple of the explicit critical step.
pub const IMPLICIT_DT_FACTOR: f64 = 10.0;
/// Implicit step of the stability row, as a multiple of the explicit critical step.
pub const STIFF_DT_FACTOR: f64 = 100.0;

/// A plotted curve: label, palette colour, points.
type Curve = (String, usize, Vec<(f64, f64)>);

/// Runs per setting; the smallest wall time is reported.
pub const REPEATS: usize = 3;

/// One scheme/size/step setting of the flow1d problem.
#[derive(Debug, Clone, Copy)]
pub struct Setting {
    pub scheme: FluidScheme,
    pub h: f64,
    /// Implicit: step as a multiple of the explicit critical step (ignored for explicit).
    pub dt_factor: f64,
}

/// What one run measured at one comparison time.
#[derive(Debug, Clone)]
pub struct Sample {
    pub t: f64,
    pub l2_rel: f64,
    pub max_rel: f64,
    /// Wall time from the start of the run to this time, s.
    pub wall_s: f64,
    /// (x, p/p₀) numerical, sorted by x.
    pub profile: Vec<(f64, f64)>,
    pub steps: u64,
    /// Smallest and largest pressure at this time, Pa.
    pub p_range: (f64, f64),
}

/// The flow1d model at mesh size `h`.
pub fn model(scenes_dir: &Path, h: f64) -> Result<Model> {
    let path = scenes_dir.join("flow1d.toml");
    let mut loaded = fdem_scene::load(&path)?;
    loaded.scene.mesh.size = h;
    Model::build(loaded)
}

/// Geometry of the problem read from the scene: (p₀, L, a, D).
fn problem(model: &Model) -> Result<(f64, f64, f64, f64)> {
    let s = &model.scene.scene;
    let bad = |m: &str| {
        Error::Other(format!(
            "{}: not a flow1d scene: {m}",
            model.scene.path.display()
        ))
    };
    let f = s.fluid.as_ref().ok_or_else(|| bad("no [fluid]"))?;
    let frac = s.fractures.first().ok_or_else(|| bad("no fracture"))?;
    let p0 = s
        .injection
        .first()
        .and_then(|i| i.pressure)
        .ok_or_else(|| bad("no pressure injection"))?;
    let l = (frac.to[0] - frac.from[0]).hypot(frac.to[1] - frac.from[1]);
    let a = if frac.aperture > 0.0 {
        frac.aperture
    } else {
        f.initial_aperture
    };
    Ok((
        p0,
        l,
        a,
        analytic::diffusivity(f.bulk_modulus, a, f.viscosity),
    ))
}

/// Runs one setting to every time of `times` and compares with the series solution.
pub fn run(model: &Model, setting: Setting, times: &[f64]) -> Result<Vec<Sample>> {
    let (p0, l, _a, d) = problem(model)?;
    let from = model.scene.scene.fractures[0].from;
    let start = Instant::now();
    let mut solver = FluidSolver::new(model)?;
    let ap = rigid_apertures(model);
    solver.set_apertures(&ap.start, &ap.end, &ap.length, &ap.broken)?;
    let critical = solver.critical_step();
    let opts = solver.options_mut();
    opts.scheme = setting.scheme;
    if setting.scheme == FluidScheme::Implicit {
        opts.dt = setting.dt_factor * critical;
    }
    let net = solver.network().clone();
    let wet = solver.edge_wet().to_vec();
    // The fracture's nodes: ends of wet edges.
    let mut on_fracture = vec![false; net.n_nodes()];
    for (e, ends) in net.edge_nodes.iter().enumerate() {
        if wet[e] {
            on_fracture[ends[0] as usize] = true;
            on_fracture[ends[1] as usize] = true;
        }
    }
    let mut out = vec![];
    let (mut t, mut steps) = (0.0, 0);
    for &tt in times {
        steps += solver.advance(t, tt)?.steps;
        t = tt;
        let wall = start.elapsed().as_secs_f64();
        let p = solver.pressure();
        let (mut se, mut sa, mut emax) = (0.0, 0.0, 0.0f64);
        let mut profile = vec![];
        let mut range = (f64::INFINITY, f64::NEG_INFINITY);
        for i in (0..net.n_nodes()).filter(|&i| on_fracture[i]) {
            let q = net.node_xy[i];
            let x = (q[0] - from[0]).hypot(q[1] - from[1]);
            let pa = p0 * analytic::pressure_ratio(x, t, l, d);
            se += (p[i] - pa).powi(2);
            sa += pa * pa;
            emax = emax.max((p[i] - pa).abs() / p0);
            profile.push((x, p[i] / p0));
            range = (range.0.min(p[i]), range.1.max(p[i]));
        }
        profile.sort_by(|a, b| a.0.total_cmp(&b.0));
        let l2 = if se.is_finite() {
            (se / sa).sqrt()
        } else {
            f64::NAN
        };
        out.push(Sample {
            t,
            l2_rel: l2,
            max_rel: emax,
            wall_s: wall,
            profile,
            steps,
            p_range: range,
        });
    }
    Ok(out)
}

fn scheme_name(s: FluidScheme) -> &'static str {
    match s {
        FluidScheme::Explicit => "explicit",
        FluidScheme::Implicit => "implicit",
    }
}

/// Least-squares slope of log(err) against log(h): the observed order of convergence.
pub fn observed_order(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| p.1 > 0.0)
        .map(|p| (p.0.ln(), p.1.ln()))
        .collect();
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// `fdem verify flow1d`.
pub fn flow1d(opts: &CaseOptions) -> Result<Report> {
    let mut rows = vec![];
    let mut extra_ok = true;
    let mut profiles: Vec<Curve> = vec![];
    // Error against wall time: one curve per (scheme, step factor, time), one point per h.
    let mut speed: Vec<Curve> = vec![];
    let mut models = vec![];
    for &h in &SIZES {
        models.push(model(&opts.scenes_dir, h)?);
    }
    let (p0, l, _, d) = problem(&models[0])?;
    let mut settings: Vec<Setting> = vec![];
    for scheme in [FluidScheme::Explicit, FluidScheme::Implicit] {
        for &h in &SIZES {
            settings.push(Setting {
                scheme,
                h,
                dt_factor: IMPLICIT_DT_FACTOR,
            });
        }
    }
    settings.push(Setting {
        scheme: FluidScheme::Implicit,
        h: 0.02,
        dt_factor: STIFF_DT_FACTOR,
    });
    let safety = models[0]
        .scene
        .scene
        .fluid
        .as_ref()
        .map(|f| f.safety)
        .unwrap_or(0.5);
    for s in &settings {
        let m = &models[SIZES.iter().position(|&h| h == s.h).unwrap_or(0)];
        // Best of REPEATS runs for the wall times (results are bit-identical between runs).
        let mut samples = run(m, *s, &TIMES)?;
        for _ in 1..REPEATS {
            for (a, b) in samples.iter_mut().zip(run(m, *s, &TIMES)?) {
                a.wall_s = a.wall_s.min(b.wall_s);
            }
        }
        let stiff = s.dt_factor == STIFF_DT_FACTOR && s.scheme == FluidScheme::Implicit;
        for smp in &samples {
            let mut row = Row::new()
                .param("scheme", scheme_name(s.scheme))
                .param("h", s.h)
                .param("t", smp.t)
                .param(
                    "dt_over_critical",
                    if s.scheme == FluidScheme::Explicit {
                        safety
                    } else {
                        s.dt_factor
                    },
                )
                .error("l2_rel", smp.l2_rel)
                .error("max_rel", smp.max_rel)
                .metric("steps", smp.steps as f64)
                .wall(smp.wall_s);
            if s.h == 0.02 && !stiff {
                row = row.tolerance("l2_rel", L2_TOL);
            }
            if stiff {
                // Stable: finite, within the discrete maximum principle [0, p0].
                let ok = smp.p_range.0 >= 0.0
                    && smp.p_range.1 <= p0 * (1.0 + 1e-9)
                    && smp.l2_rel.is_finite();
                extra_ok &= ok;
                row = row.metric("stable", ok as u8 as f64);
            }
            rows.push(row);
        }
        let label = format!(
            "{} h={}{}",
            scheme_name(s.scheme),
            s.h,
            if stiff { " dt=100×crit" } else { "" }
        );
        let dt_label = if s.scheme == FluidScheme::Explicit {
            String::new()
        } else {
            format!(" dt={}×crit", s.dt_factor)
        };
        for smp in &samples {
            if s.scheme == FluidScheme::Explicit || s.h == 0.02 {
                let color = profiles.len();
                profiles.push((
                    format!("{label} t={} ms", smp.t * 1e3),
                    color,
                    smp.profile.clone(),
                ));
            }
            let key = format!("{}{dt_label} t={} ms", scheme_name(s.scheme), smp.t * 1e3);
            match speed.iter_mut().find(|x| x.0 == key) {
                Some(x) => x.2.push((smp.wall_s, smp.l2_rel)),
                None => {
                    let color = speed.len();
                    speed.push((key, color, vec![(smp.wall_s, smp.l2_rel)]));
                }
            }
        }
    }
    // Error falls with h, per scheme and time; the observed order (least-squares slope over the
    // three sizes) is attached as metrics to that series' h = 0.02 m row.
    let get = |r: &Row, k: &str| r.params.get(k).and_then(|v| v.as_f64());
    for scheme in [FluidScheme::Explicit, FluidScheme::Implicit] {
        for &t in &TIMES {
            let in_series = |r: &Row| {
                r.params.get("scheme").and_then(|v| v.as_str()) == Some(scheme_name(scheme))
                    && get(r, "t") == Some(t)
                    && get(r, "dt_over_critical") != Some(STIFF_DT_FACTOR)
            };
            let pts: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| in_series(r))
                .map(|r| {
                    let e = r
                        .errors
                        .as_ref()
                        .and_then(|e| e.get("l2_rel"))
                        .and_then(|v| v.as_f64());
                    (get(r, "h").unwrap_or(0.0), e.unwrap_or(f64::NAN))
                })
                .collect();
            let falls = pts.windows(2).all(|w| w[1].1 < w[0].1);
            extra_ok &= falls;
            let order = observed_order(&pts);
            if let Some(r) = rows
                .iter_mut()
                .find(|r| in_series(r) && get(r, "h") == Some(0.02))
            {
                *r = std::mem::take(r)
                    .metric("observed_order", order)
                    .metric("error_falls_with_h", falls as u8 as f64);
            }
        }
    }
    let mut report = Report::new("flow1d", rows, extra_ok);
    report.files = plots(&opts.out_dir, &profiles, &speed, l, d)?;
    Ok(report)
}

/// The two PNGs: profiles against the series solution (like the paper's Fig. 13) and error
/// against wall time.
fn plots(dir: &Path, profiles: &[Curve], speed: &[Curve], l: f64, d: f64) -> Result<Vec<String>> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    let mut files = vec![];
    let mut p = Plot {
        title: "flow1d: pressure along the fracture vs series solution".into(),
        x_label: "x (m)".into(),
        y_label: "p / p0".into(),
        ..Default::default()
    };
    for (ti, &t) in TIMES.iter().enumerate() {
        let pts = (0..=200).map(|i| {
            let x = l * i as f64 / 200.0;
            (x, analytic::pressure_ratio(x, t, l, d))
        });
        p.series.push(Series::new(
            format!("analytical t={} ms", t * 1e3),
            pts.collect(),
            Style::Line,
            ti,
        ));
    }
    for (label, color, pts) in profiles {
        p.series.push(Series::new(
            label.clone(),
            pts.clone(),
            Style::Points,
            2 + color,
        ));
    }
    let path = dir.join("flow1d_profiles.png");
    save_png(&p, &path, (1100, 700)).map_err(Error::Other)?;
    files.push(path.display().to_string());
    let mut e = Plot {
        title: "flow1d: L2 relative error vs wall time".into(),
        x_label: "wall time (s)".into(),
        y_label: "L2 relative error".into(),
        log_x: true,
        log_y: true,
        ..Default::default()
    };
    for (label, color, pts) in speed {
        e.series.push(Series::new(
            label.clone(),
            pts.clone(),
            Style::LinePoints,
            *color,
        ));
    }
    let path = dir.join("flow1d_error_vs_wall.png");
    save_png(&e, &path, (1000, 650)).map_err(Error::Other)?;
    files.push(path.display().to_string());
    Ok(files)
}
