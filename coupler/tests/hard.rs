//! The hard cases of the coupling (scenes/hard/, docs/coupling.md "Hard cases"), through the
//! `fdem` executable: a stiff fluid with a tiny initial aperture, long sync windows (10, 100,
//! 1000 solid steps), a fracture that closes under in-situ stress and reopens, a fracture that
//! reaches the boundary, a step of the well pressure, and slivers from the mesher.
//!
//! Every run either finishes with finite arrays in every logged window or stops with one
//! error that names a cure, leaving a valid log that ends with the `diverged` event — never
//! NaN or garbage. Where implicit coupling is accurate today it is held to within 1 % of the
//! k = 1 explicit reference in the injected volume (a smooth integral of the whole run).

mod common;

use common::{edited_scene, fdem, replay, root, summary, tmp};
use fdem_coupler::log::{EventKind, LogReader};
use std::path::{Path, PathBuf};

fn hard(name: &str) -> PathBuf {
    root().join("scenes/hard").join(format!("{name}.toml"))
}

/// The scene with implicit coupling (Aitken, the default acceleration).
fn implicit(scene: &Path, dir: &Path) -> PathBuf {
    edited_scene(
        scene,
        dir,
        "implicit.toml",
        &[(
            "[coupling]\nscheme = \"gauss-seidel\"\nsync_steps",
            "[coupling]\nscheme = \"implicit\"\nsync_steps",
        )],
    )
}

/// What a run gave: `Some(injected volume)` when it finished, `None` when it stopped with a
/// diagnosis. Asserts the no-garbage rule either way.
fn run(scene: &Path, out: &Path, extra: &[&str]) -> Option<f64> {
    run_full(scene, out, extra).0
}

/// [`run`] and the run's stderr.
fn run_full(scene: &Path, out: &Path, extra: &[&str]) -> (Option<f64>, String) {
    let o = common::run_scene(scene, out, extra);
    let err = String::from_utf8_lossy(&o.stderr);
    let log = out.join("coupling.mcap");
    let what = format!("{} {extra:?}", scene.display());
    match o.status.code() {
        Some(0) => {
            let r = LogReader::open(&log).unwrap_or_else(|e| panic!("{what}: log: {e}"));
            for w in r.windows() {
                for (t, v) in &w.fields {
                    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                        panic!("{what}: window {} {t:?}[{i}] = {}", w.index, v[i]);
                    }
                }
            }
            (summary(out)["injected_volume"].as_f64(), err.into_owned())
        }
        Some(2) => {
            let lines: Vec<&str> = err.lines().filter(|l| l.starts_with("error:")).collect();
            assert_eq!(lines.len(), 1, "{what}: {err}");
            assert!(
                lines[0].to_lowercase().contains("cure"),
                "{what}: no cure named: {err}"
            );
            assert!(
                !out.join("summary.json").exists(),
                "{what}: summary of a failed run"
            );
            let doctor = fdem(&["log", "doctor", log.to_str().unwrap()]);
            assert!(
                doctor.status.success(),
                "{what}: the log of the failed run is damaged"
            );
            let r = LogReader::open(&log).unwrap();
            let last = r
                .windows()
                .last()
                .and_then(|w| w.events.iter().rev().nth(1).cloned());
            assert_eq!(last.map(|e| e.kind), Some(EventKind::Diverged), "{what}");
            (None, err.into_owned())
        }
        c => panic!("{what}: exit {c:?}: {err}"),
    }
}

/// Explicit and implicit coupling at the scene's window both keep the rule; implicit (and
/// the explicit run, for information) against the k = 1 reference.
fn case(name: &str, implicit_tol: Option<f64>) {
    let dir = tmp(&format!("hard-{name}"));
    let scene = hard(name);
    let explicit = run(&scene, &dir.join("gs"), &[]);
    let imp = run(&implicit(&scene, &dir), &dir.join("imp"), &[]);
    if let Some(tol) = implicit_tol {
        let reference = run(&scene, &dir.join("ref"), &["--sync-steps", "1"])
            .unwrap_or_else(|| panic!("{name}: the k = 1 reference stopped"));
        let imp = imp.unwrap_or_else(|| panic!("{name}: implicit coupling stopped"));
        let rel = (imp - reference).abs() / reference;
        eprintln!(
            "{name}: injected volume k=1 {reference:.6e}, implicit {imp:.6e} ({rel:.2e}), explicit {:?}",
            explicit
        );
        assert!(
            rel <= tol,
            "{name}: implicit {rel:.3e} from the k = 1 reference (tol {tol})"
        );
    }
}

#[test]
fn close_reopen() {
    case("close_reopen", Some(0.01));
}

/// With element viscosity (docs/coupling.md, "Hard cases") the k = 1 references of slivers and
/// well_step repeat within 0.6 % when the step changes by 10 %, and implicit coupling at the
/// scene's window (k = 5) lands within 1 % of them.
#[test]
fn slivers_and_well_step_implicit_within_one_percent() {
    case("slivers", Some(0.01));
    case("well_step", Some(0.01));
}

/// On a path that cannot change (no joint can break) the window error is the coupling's
/// alone: implicit k = 5 is +0.23 % from the k = 1 reference, +0.44 % with the inputs ramped
/// across the window (`coupling.interpolation = "linear"`), which takes fewer iterations
/// (docs/coupling.md, "Window error on a fixed path").
#[test]
fn fixed_path_implicit_within_one_percent_with_held_and_ramped_inputs() {
    let dir = tmp("hard-fixed-path");
    let scene = hard("fixed_path");
    let edit = |name: &str, to: &str| {
        edited_scene(
            &scene,
            &dir,
            name,
            &[(
                "[coupling]\nscheme = \"gauss-seidel\"\nsync_steps",
                &format!("[coupling]\nscheme = \"implicit\"\n{to}sync_steps"),
            )],
        )
    };
    let reference = run(&scene, &dir.join("ref"), &["--sync-steps", "1"]).expect("reference");
    let per_window = |out: &Path| summary(out)["iterations_per_window"].as_f64().unwrap();
    let held = dir.join("held");
    let ramped = dir.join("ramped");
    for (out, v) in [
        (&held, run(&edit("held.toml", ""), &held, &[])),
        (
            &ramped,
            run(
                &edit("ramped.toml", "interpolation = \"linear\"\n"),
                &ramped,
                &[],
            ),
        ),
    ] {
        let v = v.unwrap_or_else(|| panic!("{}: implicit coupling stopped", out.display()));
        let rel = (v - reference).abs() / reference;
        eprintln!(
            "fixed_path {}: {v:.6e} vs k = 1 {reference:.6e} ({rel:.2e}), {} iterations/window",
            out.display(),
            per_window(out)
        );
        assert!(
            rel <= 0.01,
            "{}: {rel:.3e} from the reference",
            out.display()
        );
    }
    assert!(per_window(&ramped) < per_window(&held));
    // The ramp uses the last window's logged outputs: both participants replay bit for bit.
    for who in ["solid", "fluid"] {
        let (ok, r) = replay(&ramped.join("coupling.mcap"), who, &[]);
        assert!(ok, "{who} replay of the ramped run: {r:#}");
    }
}

/// Adaptive windows (`coupling.window_change`, coupler/src/window_control.rs; docs/coupling.md,
/// "Adaptive windows"): with `--sync-steps 1000` on the fixed path, fixed windows are first
/// order in their length (implicit +8.8 % from the k = 1 reference, measured), and windows that
/// follow the exchange's change (target 0.01) bring implicit and Gauss–Seidel back within 1 %
/// (measured +0.20 % and +0.10 %); Gauss–Seidel at k = 1000 is −1.57 % on long_window (whose
/// answer depends on which joints break) and −0.80 % on stiff_fluid, where fixed windows stop
/// at the window check. The controlled logs, with windows run again shorter, replay bit for bit
/// (the windows' lengths come from the log).
#[test]
fn adaptive_windows_make_1000_step_windows_accurate() {
    let dir = tmp("hard-adaptive");
    let k1000 = ["--sync-steps", "1000"];
    let edit = |scene: &Path, name: &str, scheme: &str, change: f64| {
        edited_scene(
            scene,
            &dir,
            name,
            &[(
                "[coupling]\nscheme = \"gauss-seidel\"\nsync_steps",
                &format!("[coupling]\nscheme = \"{scheme}\"\nwindow_change = {change}\nsync_steps"),
            )],
        )
    };
    let fixed = hard("fixed_path");
    let reference = run(&fixed, &dir.join("ref"), &["--sync-steps", "1"]).expect("reference");
    let off = |v: f64, r: f64| (v - r).abs() / r;
    let held = run(
        &edit(&fixed, "fixed.toml", "implicit", 0.0),
        &dir.join("fixed"),
        &k1000,
    )
    .expect("implicit k = 1000 finishes");
    assert!(
        off(held, reference) > 0.03,
        "fixed 1000-step windows are first order: {:.3e}",
        off(held, reference)
    );
    for scheme in ["implicit", "gauss-seidel"] {
        let out = dir.join(format!("adaptive-{scheme}"));
        let v = run(
            &edit(&fixed, &format!("{scheme}.toml"), scheme, 0.01),
            &out,
            &k1000,
        )
        .unwrap_or_else(|| panic!("{scheme}: adaptive windows stopped"));
        let s = summary(&out);
        eprintln!(
            "fixed_path {scheme} adaptive: {v:.6e} vs {reference:.6e} ({:.2e}); {}",
            off(v, reference),
            s["window_control"]
        );
        assert!(
            off(v, reference) <= 0.01,
            "{scheme}: {:.3e}",
            off(v, reference)
        );
        let wc = &s["window_control"];
        assert_eq!(wc["shortest"], 1);
        assert!(wc["longest"].as_u64().unwrap() > 100, "{wc}");
        for who in ["solid", "fluid"] {
            let (ok, r) = replay(&out.join("coupling.mcap"), who, &[]);
            assert!(ok, "{who} replay of the adaptive {scheme} run: {r:#}");
        }
    }
    // Where joints break the answers scatter with the window sequence (long_window: Gauss–Seidel
    // k = 5 is −2.0 % off its k = 1 reference), so long_window is held to 2 %; stiff_fluid,
    // whose fixed 5-step windows are 43 % off (stopped by the window check), to 1 %.
    for (name, tol) in [("long_window", 0.02), ("stiff_fluid", 0.01)] {
        let scene = hard(name);
        let reference = run(
            &scene,
            &dir.join(format!("{name}-ref")),
            &["--sync-steps", "1"],
        )
        .expect("reference");
        let out = dir.join(name);
        let v = run(
            &edit(&scene, &format!("{name}.toml"), "gauss-seidel", 0.01),
            &out,
            &k1000,
        )
        .unwrap_or_else(|| panic!("{name}: adaptive windows stopped"));
        eprintln!(
            "{name} adaptive: {v:.6e} vs {reference:.6e} ({:.2e}); {}",
            off(v, reference),
            summary(&out)["window_control"]
        );
        assert!(
            off(v, reference) <= tol,
            "{name}: {:.3e}",
            off(v, reference)
        );
    }
}

/// The explicit window check (coupler/src/window_check.rs; docs/coupling.md, "The explicit
/// window check"). Checked at every window and never stopped, to_boundary (joints breaking up to the boundary, an
/// implicit fluid) logs the arrays of the unchecked run bit for bit. With the defaults (every
/// 100 solid steps, tolerance 0.1, three in a row) the check stops the two bounded wrong
/// staggerings of the hard cases — stiff_fluid at its k = 5 (43 % off the k = 1 answer) and
/// long_window at k = 1000 (89 % off) — while stiff_fluid's k = 1 run finishes.
#[test]
fn window_check_changes_nothing_and_stops_bounded_wrong_staggering() {
    let dir = tmp("hard-window-check");
    let scene = hard("to_boundary");
    let every = |n: &str| {
        edited_scene(
            &scene,
            &dir,
            &format!("every{n}.toml"),
            &[(
                "[coupling]\n",
                &format!("[coupling]\ncheck_every = {n}\ncheck_tolerance = 1e9\n"),
            )],
        )
    };
    let (on, off) = (dir.join("on"), dir.join("off"));
    run(&every("5"), &on, &[]).expect("the checked run finishes");
    run(&every("0"), &off, &[]).expect("the unchecked run finishes");
    let checks = &summary(&on)["window_check"];
    let windows = summary(&on)["windows"].as_u64().unwrap();
    assert!(
        checks["count"].as_u64().unwrap() > windows / 2,
        "{checks} in {windows} windows"
    );
    assert!(summary(&off)["window_check"].is_null());
    let (a, b) = (
        LogReader::open(&on.join("coupling.mcap"))
            .unwrap()
            .windows(),
        LogReader::open(&off.join("coupling.mcap"))
            .unwrap()
            .windows(),
    );
    assert_eq!(a.len(), b.len());
    for (x, y) in a.iter().zip(&b) {
        assert_eq!(x.fields, y.fields, "window {}", x.index);
        assert_eq!(x.diagnostics, y.diagnostics, "window {}", x.index);
    }
    let noted = a
        .iter()
        .filter(|w| {
            w.events
                .iter()
                .any(|e| e.detail.starts_with("window check"))
        })
        .count();
    assert_eq!(noted as u64, checks["count"].as_u64().unwrap());

    for (name, k) in [("stiff_fluid", "5"), ("long_window", "1000")] {
        let (v, err) = run_full(
            &hard(name),
            &dir.join(format!("{name}{k}")),
            &["--sync-steps", k],
        );
        assert!(
            v.is_none() && err.contains("window checks in a row"),
            "{name} at k = {k}: {v:?} {err}"
        );
    }
    run(
        &hard("stiff_fluid"),
        &dir.join("stiff1"),
        &["--sync-steps", "1"],
    )
    .expect("stiff_fluid at k = 1 finishes");
}

/// Implicit accuracy is not held on these (only the no-garbage rule): to_boundary's reference
/// itself moves 2.2 % with a 10 % change of the step, and long_window at k = 5 is 2.9 % off
/// (explicit 2.0 %): the window's own time error, which implicit iteration does not remove
/// (docs/coupling.md).
#[test]
fn boundary_and_long_window_never_give_garbage() {
    case("to_boundary", None);
    case("long_window", None);
}

/// stiff_fluid (K_w × 100, δ₀ ÷ 100): implicit coupling finishes — at k = 1 with the default
/// 20 iterations, at the scene's k = 5 with 50 — since a node the fluid answers with no
/// pressure at all is bisected inside its bracket (coupler/src/bracket.rs; before, Aitken
/// crawled down from such an answer and stopped at window 34 663 of k = 1). Its k = 1 explicit
/// reference rings (docs/coupling.md) and is not converged in the step: it moves −4.5 % and
/// +2.2 % when `dt_safety` goes from 0.5 to 0.8 and 0.4 (measured). The implicit answers are
/// held to that spread of the reference widened by 1 % on each side.
#[test]
fn stiff_fluid_implicit_finishes_within_the_spread_of_its_reference() {
    let dir = tmp("hard-stiff-implicit");
    let scene = hard("stiff_fluid");
    let mut refs = vec![];
    for safety in ["0.8", "0.5", "0.4"] {
        let edited = edited_scene(
            &scene,
            &dir,
            &format!("ref{safety}.toml"),
            &[(
                "dt = \"auto\"\n",
                &format!("dt = \"auto\"\ndt_safety = {safety}\n"),
            )],
        );
        let v = run(
            &edited,
            &dir.join(format!("ref{safety}")),
            &["--sync-steps", "1"],
        )
        .unwrap_or_else(|| panic!("the k = 1 reference at dt_safety {safety} stopped"));
        refs.push(v);
    }
    let lo = refs.iter().cloned().fold(f64::INFINITY, f64::min) * 0.99;
    let hi = refs.iter().cloned().fold(0.0, f64::max) * 1.01;
    for (k, iterations) in [("1", "20"), ("5", "50")] {
        let edited = edited_scene(
            &scene,
            &dir,
            &format!("imp{k}.toml"),
            &[(
                "[coupling]\nscheme = \"gauss-seidel\"\nsync_steps",
                &format!(
                    "[coupling]\nscheme = \"implicit\"\nmax_iterations = {iterations}\nsync_steps"
                ),
            )],
        );
        let out = dir.join(format!("imp{k}"));
        let v = run(&edited, &out, &["--sync-steps", k])
            .unwrap_or_else(|| panic!("implicit k = {k} stopped"));
        eprintln!(
            "stiff_fluid implicit k = {k}: {v:.6e}, references {refs:?}, {} per window",
            summary(&out)["iterations_per_window"]
        );
        assert!(
            (lo..=hi).contains(&v),
            "implicit k = {k}: {v:.6e} outside the references' spread {lo:.6e} … {hi:.6e}"
        );
    }
}

/// Fixed windows of 10, 100 and 1000 steps never give garbage (implicit finishes +1.2, +9.1 and
/// −85 % off: a converged window is self-consistent and its time error is not seen). With adaptive
/// windows (`coupling.window_change = 0.01`, sync_steps the longest window) implicit coupling
/// is within 1 % of the k = 1 reference at every one of them (measured +0.52, +0.58, +0.58 %;
/// fixed k = 5 is −2.86 %).
#[test]
fn long_windows_of_10_100_1000_steps_never_give_garbage_and_adaptive_implicit_is_accurate() {
    let dir = tmp("hard-windows");
    let scene = hard("long_window");
    let imp = implicit(&scene, &dir);
    let adaptive = edited_scene(
        &scene,
        &dir,
        "adaptive.toml",
        &[(
            "[coupling]\nscheme = \"gauss-seidel\"\nsync_steps",
            "[coupling]\nscheme = \"implicit\"\nwindow_change = 0.01\nsync_steps",
        )],
    );
    let reference = run(&scene, &dir.join("ref"), &["--sync-steps", "1"]).expect("reference");
    for k in ["10", "100", "1000"] {
        run(&scene, &dir.join(format!("gs{k}")), &["--sync-steps", k]);
        run(&imp, &dir.join(format!("imp{k}")), &["--sync-steps", k]);
        let v = run(
            &adaptive,
            &dir.join(format!("adaptive{k}")),
            &["--sync-steps", k],
        )
        .unwrap_or_else(|| panic!("adaptive implicit k = {k} stopped"));
        let rel = (v - reference).abs() / reference;
        assert!(
            rel <= 0.01,
            "adaptive implicit k = {k}: {rel:.3e} from the reference"
        );
    }
}

/// summary.json's `exchange_change` (the staggered step's interface residual, median over 100
/// windows, its largest value in the run) grows with the window: on well_step 0.018 at k = 1
/// and 0.25 at k = 5 (docs/coupling.md: a diagnostic, not a stop rule).
#[test]
fn exchange_change_grows_with_the_window() {
    let dir = tmp("hard-exchange-change");
    let scene = hard("well_step");
    let change = |k: &str| {
        let out = dir.join(format!("k{k}"));
        run(&scene, &out, &["--sync-steps", k]).expect("well_step finishes");
        summary(&out)["exchange_change"].as_f64().unwrap()
    };
    let (one, five) = (change("1"), change("5"));
    assert!(one.is_finite() && one > 0.0, "k = 1: {one}");
    assert!(five > 5.0 * one, "k = 1: {one}, k = 5: {five}");
}

/// `[solid] fluid_bound = "faces"` (the fluid's stiffening of the faces bounded per FDEM node,
/// docs/coupling.md) where it is allowed, Gauss–Seidel at k = 1: every hard case finishes in
/// fewer solid steps than with the vertex bound and injects the same volume within 1.5 %
/// (measured: 19–26 % fewer steps; volumes within 0.06 % except stiff_fluid −1.14 %,
/// to_boundary +1.11 % and well_step −0.57 %, runs whose answers move with the step). With
/// windows of 5 steps the run is refused, naming the field and the cure.
#[test]
fn faces_bound_at_one_step_per_window_finishes_every_hard_case_in_fewer_steps() {
    let dir = tmp("hard-faces");
    let k1 = ["--sync-steps", "1"];
    for name in [
        "close_reopen",
        "fixed_path",
        "long_window",
        "slivers",
        "stiff_fluid",
        "to_boundary",
        "well_step",
    ] {
        let scene = hard(name);
        let faces = edited_scene(
            &scene,
            &dir,
            &format!("{name}.toml"),
            &[
                ("[solid]\n", "[solid]\nfluid_bound = \"faces\"\n"),
                ("sync_steps = 5", "sync_steps = 1"),
            ],
        );
        let (vo, fo) = (dir.join(format!("{name}-vertex")), dir.join(name));
        let vertex = run(&scene, &vo, &k1).unwrap_or_else(|| panic!("{name}: vertex stopped"));
        let v = run(&faces, &fo, &[]).unwrap_or_else(|| panic!("{name}: faces bound stopped"));
        let steps = |out: &Path| summary(out)["steps"].as_u64().unwrap();
        let rel = (v - vertex) / vertex;
        eprintln!(
            "{name}: faces {} steps, vertex {} steps; injected volume {rel:+.2e}",
            steps(&fo),
            steps(&vo)
        );
        assert!(steps(&fo) < steps(&vo), "{name}: no fewer steps");
        assert!(
            rel.abs() <= 0.015,
            "{name}: {rel:+.3e} from the vertex-bound run"
        );
    }
    let o = common::run_scene(
        &dir.join("well_step.toml"),
        &dir.join("k5"),
        &["--sync-steps", "5"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("solid.fluid_bound") && err.contains("sync_steps = 5") && err.contains("Cure"),
        "{err}"
    );
}
