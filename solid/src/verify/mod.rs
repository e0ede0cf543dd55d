//! The `fdem verify` cases of the solid (DESIGN §11). Each case loads its scene from
//! `CaseOptions::scenes_dir` (or builds a small inline scene), runs the solver, compares with a
//! closed form and returns rows with errors (relative, fractions) and tolerances.

pub mod cohesive;
pub mod contact;
pub mod energy;
pub mod hole;
pub mod insitu;
pub mod patch;
pub mod sneddon;

use crate::SolidSolver;
use fdem_scene::report::{Case, CaseOptions};
use fdem_scene::{Model, Result};

/// All solid verification cases, in `--list` order.
pub fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "patch",
            about: "solid: uniform strain reproduced exactly; rigid 90° rotation makes no stress",
            run: patch::run,
        },
        Case {
            name: "lame",
            about: "solid: pressurised hole, σ_rr and σ_θθ at r = 1.5a…4a vs Lamé (3%)",
            run: hole::run_lame,
        },
        Case {
            name: "kirsch",
            about: "solid: hole under in-situ stress, wall hoop stress vs Kirsch (5%)",
            run: hole::run_kirsch,
        },
        Case {
            name: "sneddon",
            about: "solid: pressurised preset crack, opening vs Sneddon over the middle 80% (3%)",
            run: sneddon::run,
        },
        Case {
            name: "tension",
            about: "solid: joint row pulled to failure, peak = f_t (2%), energy = G_I (3%)",
            run: cohesive::run_tension,
        },
        Case {
            name: "shear",
            about: "solid: joint row sheared to failure, peak = f_s (2%), energy = G_II (3%)",
            run: cohesive::run_shear,
        },
        Case {
            name: "insitu",
            about: "solid: in-situ initialisation (prestress, relax): element stresses within 1%",
            run: insitu::run,
        },
        Case {
            name: "contact-rest",
            about: "contact: block resting on a block under gravity, overlap vs the penalty prediction (2%)",
            run: contact::run_rest,
        },
        Case {
            name: "contact-slide",
            about: "contact: block on a tilted plane sticks below φ and slides above it, μ within 2%",
            run: contact::run_slide,
        },
        Case {
            name: "contact-impact",
            about: "contact: head-on impact, momentum to round-off and energy within 2%",
            run: contact::run_impact,
        },
        Case {
            name: "contact-fragment",
            about: "contact: a roof fragment falls along broken joints and is caught (drop within 1%)",
            run: contact::run_fragment,
        },
        Case {
            name: "energy",
            about: "solid: undamped elastic vibration conserves energy within 1% over 1e4 steps",
            run: energy::run,
        },
    ]
}

/// Loads `scenes_dir/NAME.toml`.
pub(crate) fn load(opts: &CaseOptions, name: &str) -> Result<Model> {
    Model::load(opts.scenes_dir.join(format!("{name}.toml")))
}

/// Builds a solid-only model from scene text (inline verification scenes).
pub(crate) fn inline(name: &str, text: &str) -> Result<Model> {
    Model::build(fdem_scene::parse(format!("{name}.toml"), text.to_string())?)
}

/// A solver on `opts.threads` threads.
pub(crate) fn solver(model: &Model, opts: &CaseOptions) -> Result<SolidSolver> {
    let mut s = SolidSolver::new(model)?;
    s.set_threads(opts.threads)?;
    Ok(s)
}

/// Polar components (σ_rr, σ_θθ, σ_rθ) of a Cauchy stress at angle θ.
pub(crate) fn polar(s: &[f64; 3], theta: f64) -> (f64, f64, f64) {
    let (c, n) = (theta.cos(), theta.sin());
    let rr = s[0] * c * c + s[1] * n * n + 2.0 * s[2] * c * n;
    let tt = s[0] * n * n + s[1] * c * c - 2.0 * s[2] * c * n;
    let rt = (s[1] - s[0]) * c * n + s[2] * (c * c - n * n);
    (rr, tt, rt)
}

/// Options for running the cases from tests: the repository's `scenes/`, a temporary output
/// folder, `threads` threads.
pub fn test_options(threads: usize) -> CaseOptions {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    CaseOptions {
        scenes_dir: root.join("scenes"),
        out_dir: std::env::temp_dir().join("fdem-solid-tests"),
        threads,
        scene: None,
        steps: None,
        windows: None,
        schemes: None,
    }
}

/// Writes `out_dir/solid_NAME.png`; returns the path written (a plot that cannot be drawn is
/// reported on stderr and skipped: it must not fail a verification).
pub(crate) fn plot(
    opts: &CaseOptions,
    name: &str,
    title: &str,
    x: &str,
    y: &str,
    series: Vec<fdem_plot::Series>,
) -> Option<String> {
    let path = opts.out_dir.join(format!("solid_{name}.png"));
    if let Err(e) = std::fs::create_dir_all(&opts.out_dir) {
        eprintln!("fdem-solid: cannot create {}: {e}", opts.out_dir.display());
        return None;
    }
    let p = fdem_plot::Plot {
        title: title.into(),
        x_label: x.into(),
        y_label: y.into(),
        series,
        ..Default::default()
    };
    match fdem_plot::save_png(&p, &path, (800, 500)) {
        Ok(()) => Some(path.display().to_string()),
        Err(e) => {
            eprintln!("fdem-solid: plot skipped: {e}");
            None
        }
    }
}
