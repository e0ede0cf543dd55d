//! The coupled run end to end, through the `fdem` executable: determinism across runs and
//! thread counts, replay of both participants, detection of a perturbed participant, a run
//! killed with SIGKILL and recovered, and the external-process fluid against the in-process one.

mod common;

use common::{fdem, implicit_scene, json, ok, replay, root, scene, summary, tmp, FDEM};
use std::path::Path;
use std::process::Command;

fn run(dir: &Path, extra: &[&str]) {
    ok(&common::run_scene(&scene(), dir, extra));
}

#[test]
fn coupled_run_is_deterministic_across_runs_and_threads() {
    let (a, b, c) = (tmp("det-a"), tmp("det-b"), tmp("det-c"));
    run(&a, &["--max-steps", "1500", "--threads", "1"]);
    run(&b, &["--max-steps", "1500", "--threads", "1"]);
    run(&c, &["--max-steps", "1500", "--threads", "2"]);
    let log = |d: &Path| std::fs::read(d.join("coupling.mcap")).unwrap();
    let (la, lb, lc) = (log(&a), log(&b), log(&c));
    assert!(
        la.len() > 10_000,
        "log suspiciously small: {} bytes",
        la.len()
    );
    assert!(la == lb, "two identical runs wrote different logs");
    assert!(la == lc, "1 and 2 threads wrote different logs");
    let (sa, sc) = (summary(&a), summary(&c));
    for key in [
        "steps",
        "time",
        "broken_joints",
        "injected_volume",
        "fracture_tips",
        "fractures",
        "exchange_change",
    ] {
        assert_eq!(
            sa[key], sc[key],
            "summary {key} differs between thread counts"
        );
    }
    assert_eq!(sa["steps"], 1500);
    assert_eq!(sa["stopped_by_max_steps"], true);
    // The joints broke: the run exercised the coupling, not just an idle solid.
    assert!(
        sa["broken_joints"].as_u64().unwrap() > 5,
        "{}",
        sa["broken_joints"]
    );
    for f in ["solid.pvd", "network.json", "network_00000.png"] {
        assert!(a.join(f).exists(), "{f} missing");
    }
}

#[test]
fn both_participants_replay_bit_identically_and_a_perturbed_one_is_caught() {
    let dir = tmp("replay");
    run(&dir, &["--max-steps", "1500"]);
    let log = dir.join("coupling.mcap");
    for who in ["solid", "fluid"] {
        let (ok, r) = replay(&log, who, &[]);
        assert!(ok, "{who} replay: {r:#}");
        assert_eq!(r["windows"], 300, "{r:#}");
        assert!(r["first_mismatch"].is_null());
    }
    // A perturbed fluid: the same scene plus a pressure condition at a far node of the strip
    // that starts at t*. Until then it changes nothing, so the replay must agree exactly up to
    // the window in which t* falls and report that window first.
    let info = json(ok(&fdem(&["log", "info", log.to_str().unwrap()])));
    assert!(info.to_string().contains("/fluid/pressure"), "{info:#}");
    let text = std::fs::read_to_string(scene()).unwrap();
    let t_star = 2.0e-4;
    let perturbed = dir.join("perturbed.toml");
    let text = text.replacen(
        "[time]",
        &format!(
            "[[injection]]\npoint = [0.3, 0.0]\npressure = 1.0e6\nstart = {t_star:e}\n\n[time]"
        ),
        1,
    );
    std::fs::write(&perturbed, text).unwrap();
    let (ok, r) = replay(&log, "fluid", &["--scene", perturbed.to_str().unwrap()]);
    assert!(!ok, "the perturbed fluid replayed as identical: {r:#}");
    let w = r["first_mismatch"]["window"]
        .as_u64()
        .expect("a mismatch window");
    assert_eq!(r["first_mismatch"]["variable"], "/fluid/pressure");
    // The window in which t* falls, from the log's own times.
    let windows = fdem_coupler::log::LogReader::open(&log).unwrap().windows();
    let expected = windows
        .iter()
        .find(|x| x.t1 >= t_star)
        .map(|x| x.index)
        .unwrap();
    assert_eq!(w, expected, "{r:#}");
}

#[test]
fn a_killed_run_leaves_a_log_that_recovers_and_replays() {
    let dir = tmp("kill");
    let s = scene();
    let mut child = Command::new(FDEM)
        .args([
            "run",
            s.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "--quiet",
            // One step per window: many small windows, a run of several seconds.
            "--sync-steps",
            "1",
        ])
        .spawn()
        .unwrap();
    let log = dir.join("coupling.mcap");
    // Kill once ~100 KB of windows are on disk after the attachments (the run takes seconds).
    let t0 = std::time::Instant::now();
    let size = || std::fs::metadata(&log).map(|m| m.len()).unwrap_or(0);
    let mut start = 0;
    while start == 0 || size() < start + 100_000 {
        if start == 0 {
            start = size();
        }
        assert!(t0.elapsed().as_secs() < 120, "the run wrote no log");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before the kill"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let doctor = fdem(&["log", "doctor", log.to_str().unwrap()]);
    assert!(!doctor.status.success(), "doctor passed a truncated log");
    let fixed = dir.join("fixed.mcap");
    let rec = json(ok(&fdem(&[
        "log",
        "recover",
        log.to_str().unwrap(),
        "--out",
        fixed.to_str().unwrap(),
    ])));
    ok(&fdem(&["log", "doctor", fixed.to_str().unwrap()]));
    let kept = fdem_coupler::log::LogReader::open(&fixed)
        .unwrap()
        .windows();
    assert!(kept.len() > 50, "{rec:#}");
    assert!(kept.iter().all(|w| w.complete));
    for who in ["solid", "fluid"] {
        let (ok, r) = replay(&fixed, who, &["--scene", s.to_str().unwrap()]);
        assert!(ok, "{who} replay of the recovered log: {r:#}");
        assert_eq!(
            r["windows"].as_u64().unwrap() + 1,
            kept.len() as u64,
            "{r:#}"
        );
    }
}

#[test]
fn external_fluid_process_reproduces_the_in_process_run() {
    let fluid_bin = Path::new(FDEM).with_file_name("fdem-fluid");
    assert!(
        fluid_bin.exists(),
        "{} not built (cargo test --workspace builds it)",
        fluid_bin.display()
    );
    let (a, b) = (tmp("ext-a"), tmp("ext-b"));
    run(&a, &["--max-steps", "600"]);
    let cmd = format!("{} --serve", fluid_bin.display());
    run(&b, &["--max-steps", "600", "--fluid-exec", &cmd]);
    let la = std::fs::read(a.join("coupling.mcap")).unwrap();
    let lb = std::fs::read(b.join("coupling.mcap")).unwrap();
    // The log is the record of the exchange: the same exchange gives the same bytes (the
    // participants' labels are in summary.json only); every window's arrays are identical.
    assert!(la == lb, "the logs differ");
    let wa = fdem_coupler::log::LogReader::open(&a.join("coupling.mcap"))
        .unwrap()
        .windows();
    let wb = fdem_coupler::log::LogReader::open(&b.join("coupling.mcap"))
        .unwrap()
        .windows();
    assert_eq!(wa.len(), wb.len());
    assert!(wa.len() > 100);
    for (x, y) in wa.iter().zip(&wb) {
        assert_eq!(x.t1.to_bits(), y.t1.to_bits(), "window {}", x.index);
        for (topic, v) in &x.fields {
            let u = &y.fields[topic];
            let same = v.iter().zip(u).all(|(p, q)| p.to_bits() == q.to_bits());
            assert!(same && v.len() == u.len(), "window {} {topic:?}", x.index);
        }
    }
    assert!(la.len() > 1000 && lb.len() > 1000);
}

#[test]
fn bad_run_arguments_give_one_clear_error() {
    let out = fdem(&["run", "no/such/scene.toml"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no/such/scene.toml"), "{err}");
    let dir = tmp("bad");
    let s = root().join("scenes/lame.toml");
    let out = fdem(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--fluid-exec",
        "true",
    ]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("[fluid]"), "{err}");
    let out = fdem(&["replay", "no/such.mcap", "--participant", "fluid"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no/such.mcap"));
}

#[test]
fn an_unstable_coupling_stops_with_a_diagnosis_and_a_valid_log() {
    // A fast injection rate into the thin notch of coupled_small with 5-step windows: the
    // explicit staggering chatters and the pressure runs away.
    let dir = tmp("diverge");
    let text = std::fs::read_to_string(scene())
        .unwrap()
        .replace("pressure = 3.0e6", "rate = 1.0e-3")
        .replace("viscosity = 1.0e-5", "viscosity = 1.0e-3");
    let s = dir.join("unstable.toml");
    std::fs::write(&s, text).unwrap();
    let out = fdem(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(!out.status.success(), "the unstable run succeeded");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("diverged"), "{err}");
    assert!(
        err.contains("sync_steps") && err.contains("implicit"),
        "{err}"
    );
    assert!(
        !dir.join("summary.json").exists(),
        "a failed run wrote a summary"
    );
    let log = dir.join("coupling.mcap");
    ok(&fdem(&["log", "doctor", log.to_str().unwrap()]));
    let windows = fdem_coupler::log::LogReader::open(&log).unwrap().windows();
    let last = windows.last().unwrap();
    assert!(
        last.events
            .iter()
            .any(|e| e.kind == fdem_coupler::log::EventKind::Diverged),
        "no diverged event in the last window"
    );
}

#[test]
fn implicit_coupling_converges_with_every_acceleration_to_the_same_answer() {
    let dir = tmp("implicit");
    let mut results = vec![];
    for acc in ["constant", "aitken", "iqn-ils"] {
        let s = implicit_scene(&dir, acc);
        let out = dir.join(acc);
        ok(&fdem(&[
            "run",
            s.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--max-steps",
            "1500",
            "--quiet",
            "--no-timing",
        ]));
        let summary = summary(&out);
        let per_window = summary["iterations_per_window"].as_f64().unwrap();
        let windows = fdem_coupler::log::LogReader::open(&out.join("coupling.mcap"))
            .unwrap()
            .windows();
        let last = windows.last().unwrap();
        // Every iteration's residual is logged; the accepted one is below the tolerance.
        assert!(last.residuals.last().unwrap().pressure_rel <= 1e-6, "{acc}");
        let p = last.fields[&fdem_coupler::log::Topic::Pressure].clone();
        let a = last.fields[&fdem_coupler::log::Topic::ApertureStart].clone();
        results.push((acc, per_window, p, a, summary["broken_joints"].clone()));
    }
    // The accelerations reach the same fixed point (to about the tolerance).
    let (_, _, p0, a0, b0) = &results[0];
    let rel = |x: &[f64], y: &[f64]| {
        let d: f64 = x.iter().zip(y).map(|(a, b)| (a - b) * (a - b)).sum();
        let n: f64 = y.iter().map(|b| b * b).sum();
        (d / n.max(f64::MIN_POSITIVE)).sqrt()
    };
    for (acc, _, p, a, b) in &results[1..] {
        assert!(
            rel(p, p0) < 1e-4,
            "{acc}: pressure differs by {}",
            rel(p, p0)
        );
        assert!(
            rel(a, a0) < 1e-4,
            "{acc}: aperture differs by {}",
            rel(a, a0)
        );
        assert_eq!(b, b0, "{acc}");
    }
    // Aitken and IQN-ILS need fewer iterations than constant relaxation (ω = 0.5).
    let it: Vec<f64> = results.iter().map(|r| r.1).collect();
    assert!(
        it[1] < it[0] && it[2] < it[0],
        "iterations per window {it:?}"
    );
    // Both participants replay an implicit log bit for bit, iteration by iteration (the log
    // holds the pressure guess each solid iteration received).
    let log = dir.join("iqn-ils").join("coupling.mcap");
    for who in ["solid", "fluid"] {
        let (ok, r) = replay(&log, who, &[]);
        assert!(ok, "{who} replay of an implicit log: {r:#}");
        assert_eq!(r["windows"], 300, "{r:#}");
    }
    let info = json(ok(&fdem(&["log", "info", log.to_str().unwrap()])));
    assert!(info.to_string().contains("/coupling/residual"), "{info:#}");
}

#[test]
fn jacobi_runs_deterministically_and_replays() {
    let dir = tmp("jacobi");
    let text = std::fs::read_to_string(scene()).unwrap().replacen(
        "scheme = \"gauss-seidel\"",
        // Jacobi at k = 5 is 8.6 % off the k = 1 answer here: the window check would stop it.
        // It checks, never stopping, so the check's re-runs are under test too.
        "scheme = \"jacobi\"\ncheck_tolerance = 1e9",
        1,
    );
    let s = dir.join("jacobi.toml");
    std::fs::write(&s, text).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    for (d, threads) in [(&a, "1"), (&b, "2")] {
        ok(&fdem(&[
            "run",
            s.to_str().unwrap(),
            "--out",
            d.to_str().unwrap(),
            "--max-steps",
            "1500",
            "--threads",
            threads,
            "--quiet",
            "--no-timing",
        ]));
    }
    let log = a.join("coupling.mcap");
    assert!(std::fs::read(&log).unwrap() == std::fs::read(b.join("coupling.mcap")).unwrap());
    for who in ["solid", "fluid"] {
        let (ok, r) = replay(&log, who, &[]);
        assert!(ok, "{who} replay of a Jacobi log: {r:#}");
        assert_eq!(r["scheme"], "Jacobi");
    }
}

/// Adaptive windows (`coupling.window_change`): the lengths follow the exchange, so 1 and 2
/// threads take the same windows and write the same log; a scene without a fluid has no
/// exchange to follow and keeps fixed windows of `sync_steps`.
#[test]
fn adaptive_windows_are_deterministic_and_fixed_without_a_fluid() {
    let dir = tmp("adaptive-run");
    let edit = |scene: &Path, name: &str, from: &str, to: &str| {
        common::edited_scene(scene, &dir, name, &[(from, to)])
    };
    let go = |scene: &Path, out: &Path, extra: &[&str]| {
        ok(&common::run_scene(scene, out, extra));
        summary(out)
    };
    let s = edit(
        &scene(),
        "adaptive.toml",
        "scheme = \"gauss-seidel\"",
        "scheme = \"gauss-seidel\"\nwindow_change = 0.01",
    );
    let (a, b) = (dir.join("t1"), dir.join("t2"));
    let long = ["--max-steps", "1500", "--sync-steps", "100", "--threads"];
    let sa = go(&s, &a, &[&long[..], &["1"]].concat());
    go(&s, &b, &[&long[..], &["2"]].concat());
    let log = |d: &Path| std::fs::read(d.join("coupling.mcap")).unwrap();
    assert!(log(&a) == log(&b), "1 and 2 threads took different windows");
    let wc = &sa["window_control"];
    assert_eq!(wc["shortest"], 1, "{wc}");
    assert!(wc["windows"].as_u64().unwrap() < 1500, "{wc}");

    // Solid only: fixed windows, no controller in the summary.
    let solid = edit(
        &root().join("scenes/contact_impact.toml"),
        "solid.toml",
        "[time]",
        "[coupling]\nwindow_change = 0.01\n\n[time]",
    );
    let sm = go(
        &solid,
        &dir.join("solid"),
        &["--no-log", "--max-steps", "200", "--sync-steps", "10"],
    );
    assert_eq!(sm["windows"], 20, "{sm}");
    assert!(sm["window_control"].is_null(), "{sm}");
}
