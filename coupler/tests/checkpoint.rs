//! Checkpoint / restart through the `fdem` executable: a run killed with SIGKILL at a random
//! point and resumed from its checkpoint gives the same log, fields and summary, byte for byte,
//! as the uninterrupted run (Gauss–Seidel, Jacobi and implicit IQN-ILS coupling, and a solid in
//! contact mode "full"); damaged, foreign or missing checkpoints, a changed scene and runs that
//! cannot be checkpointed are refused with one clear error.
//!
//! The kill point is drawn from a seed printed by the test; rerun one with
//! `FDEM_KILL_SEED=<seed> cargo test -p fdem-coupler --test checkpoint`.

mod common;

use common::{fdem, implicit_scene, ok, root, scene, tmp, FDEM};
use std::path::Path;
use std::process::Command;

/// Windows between checkpoints in these tests.
const EVERY: &str = "25";

fn seed() -> u64 {
    match std::env::var("FDEM_KILL_SEED") {
        Ok(s) => s.parse().expect("FDEM_KILL_SEED must be an integer"),
        Err(_) => std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap()
            .as_nanos() as u64,
    }
}

/// A draw in [0, 1) from `seed` (splitmix64).
fn uniform(seed: u64) -> f64 {
    let mut z = seed.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) as f64 / (u64::MAX as f64 + 1.0)
}

fn run_args(scene: &Path, out: &Path, extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-timing",
        "--threads",
        "1",
        "--checkpoint-every",
        EVERY,
    ]
    .map(String::from)
    .to_vec();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// The window a checkpoint file continues after.
fn checkpoint_window(dir: &Path) -> u64 {
    let text = std::fs::read_to_string(dir.join("checkpoint.json")).unwrap();
    let body = text.split_once('\n').unwrap().1;
    let v: serde_json::Value = serde_json::from_str(body).unwrap();
    v["window"].as_u64().unwrap()
}

/// summary.json without what may differ between the two runs: wall times, the thread count
/// and the folder names.
fn summary(dir: &Path, as_dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .unwrap()
        .replace(dir.to_str().unwrap(), as_dir.to_str().unwrap());
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("wall_split");
    o["settings"].as_object_mut().unwrap().remove("threads");
    v
}

/// How the run in `dir/cut` is stopped.
#[derive(Clone, Copy, PartialEq)]
enum Stop {
    /// SIGKILL: it continues from its last periodic checkpoint.
    Kill,
    /// SIGINT (Ctrl-C): it ends after its window with outputs, a checkpoint of that window and
    /// summary.json, exit code 130.
    Interrupt,
}

/// Runs `scene` whole into `dir/whole`, and again into `dir/cut` stopped by `stop` once its
/// log has reached a random fraction of the whole run's log (and a checkpoint exists), then
/// resumed with 2 threads. Asserts that the logs, every field and index file and the summaries
/// are identical. Returns (window resumed from, windows of the run).
fn kill_and_resume(dir: &Path, scene: &Path, extra: &[&str], seed: u64) -> (u64, u64) {
    stop_and_resume(dir, scene, extra, seed, Stop::Kill)
}

fn stop_and_resume(dir: &Path, scene: &Path, extra: &[&str], seed: u64, stop: Stop) -> (u64, u64) {
    let (whole, cut) = (dir.join("whole"), dir.join("cut"));
    ok(&Command::new(FDEM)
        .args(run_args(scene, &whole, extra))
        .output()
        .unwrap());
    let log_name = "coupling.mcap";
    let full = std::fs::metadata(whole.join(log_name)).unwrap().len();
    // Not too close to the end: the run must still be going when the poll sees the target.
    let target = (full as f64 * (0.05 + 0.85 * uniform(seed))) as u64;
    let signal = if stop == Stop::Kill {
        "SIGKILL"
    } else {
        "SIGINT"
    };
    println!("kill seed = {seed}: {signal} once the log has {target} of {full} bytes");

    let mut child = Command::new(FDEM)
        .args(run_args(scene, &cut, extra))
        .spawn()
        .unwrap();
    let size = || std::fs::metadata(cut.join(log_name)).map_or(0, |m| m.len());
    let t0 = std::time::Instant::now();
    while size() < target || !cut.join("checkpoint.json").exists() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "seed {seed}: the run ended before the kill"
        );
        assert!(t0.elapsed().as_secs() < 120, "seed {seed}: no progress");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    if stop == Stop::Kill {
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
    } else {
        ok(&Command::new("kill")
            .args(["-INT", &child.id().to_string()])
            .output()
            .unwrap());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(130), "seed {seed}: exit after SIGINT");
        let text = std::fs::read_to_string(cut.join("summary.json")).unwrap();
        let s: serde_json::Value = serde_json::from_str(&text).unwrap();
        assert_eq!(s["stopped_by_interrupt"], true, "seed {seed}");
        let whole_s = summary(&whole, &whole);
        assert!(
            s["windows"].as_u64() < whole_s["windows"].as_u64(),
            "seed {seed}: interrupted at window {} of {}",
            s["windows"],
            whole_s["windows"]
        );
        assert_eq!(
            s["windows"].as_u64(),
            Some(checkpoint_window(&cut)),
            "seed {seed}: the checkpoint is of the interrupted window"
        );
        assert!(
            !s["fractures"]["tips"].as_array().unwrap().is_empty(),
            "seed {seed}: fracture paths in the interrupted summary"
        );
    }
    let from = checkpoint_window(&cut);
    let killed_at = size();
    ok(&fdem(&[
        "run",
        "--resume",
        cut.to_str().unwrap(),
        "--quiet",
        "--threads",
        "2",
    ]));

    let (a, b) = (
        std::fs::read(whole.join(log_name)).unwrap(),
        std::fs::read(cut.join(log_name)).unwrap(),
    );
    let first_diff = a.iter().zip(&b).position(|(x, y)| x != y);
    assert!(
        a == b,
        "seed {seed}: killed at {killed_at} log bytes, resumed after window {from}: the logs \
         differ ({} vs {} bytes, first difference at byte {first_diff:?})",
        a.len(),
        b.len()
    );
    let mut compared = 0;
    for entry in std::fs::read_dir(&whole).unwrap() {
        let name = entry.unwrap().file_name();
        let name = name.to_str().unwrap();
        if matches!(name, "summary.json" | "checkpoint.json" | "coupling.mcap") {
            continue;
        }
        let same = std::fs::read(whole.join(name)).ok() == std::fs::read(cut.join(name)).ok();
        assert!(
            same,
            "seed {seed}: {name} differs after the resume (from window {from})"
        );
        compared += 1;
    }
    assert!(compared >= 5, "only {compared} output files compared");
    assert_eq!(
        summary(&whole, &whole),
        summary(&cut, &whole),
        "seed {seed}: summaries differ"
    );
    let windows = summary(&whole, &whole)["windows"].as_u64().unwrap();
    println!(
        "resumed after window {from} of {windows}; log ({} bytes) and {compared} output files identical",
        a.len()
    );
    (from, windows)
}

#[test]
fn a_run_killed_at_a_random_point_resumes_bit_identically() {
    let dir = tmp("ckpt-gs");
    let (from, windows) = kill_and_resume(&dir, &scene(), &[], seed());
    assert!(from > 0 && from < windows, "{from} of {windows}");
}

/// Ctrl-C ends a run with its summary and a checkpoint of the window it stopped at; resumed,
/// it gives the uninterrupted run byte for byte.
#[test]
fn an_interrupted_run_writes_its_summary_and_resumes_bit_identically() {
    let dir = tmp("ckpt-int");
    let (from, windows) = stop_and_resume(&dir, &scene(), &[], seed(), Stop::Interrupt);
    assert!(from > 0 && from < windows, "{from} of {windows}");
}

#[test]
fn implicit_jacobi_adaptive_and_full_contact_runs_resume_bit_identically() {
    let dir = tmp("ckpt-schemes");
    let jacobi = dir.join("jacobi.toml");
    std::fs::write(
        &jacobi,
        std::fs::read_to_string(scene()).unwrap().replacen(
            "scheme = \"gauss-seidel\"",
            // Jacobi at k = 5 is 8.6 % off the k = 1 answer here: the window check would stop it.
            // It checks, never stopping, so the check's re-runs are under test too.
            "scheme = \"jacobi\"\ncheck_tolerance = 1e9",
            1,
        ),
    )
    .unwrap();
    // Adaptive windows (coupling.window_change): the controller's wish is in the checkpoint.
    let adaptive = common::edited_scene(
        &scene(),
        &dir,
        "adaptive.toml",
        &[(
            "scheme = \"gauss-seidel\"",
            "scheme = \"gauss-seidel\"\nwindow_change = 0.01",
        )],
    );
    let seed = seed();
    let steps = ["--max-steps", "1500"];
    let long = ["--max-steps", "1500", "--sync-steps", "100"];
    // Solid only, contact mode "full": the detector and friction state are in the checkpoint.
    let contact = ["--max-steps", "2000", "--sync-steps", "2"];
    let cases = [
        (implicit_scene(&dir, "iqn-ils"), &steps[..]),
        (jacobi, &steps[..]),
        (adaptive, &long[..]),
        (root().join("scenes/contact_impact.toml"), &contact[..]),
    ];
    for (k, (s, extra)) in cases.iter().enumerate() {
        let sub = dir.join(format!("case{k}"));
        kill_and_resume(&sub, s, extra, seed.wrapping_add(k as u64));
    }
}

fn fails_with(args: &[&str], expected: &[&str]) {
    let out = fdem(args);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded: {err}");
    for e in expected {
        assert!(err.contains(e), "{args:?}: `{e}` not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_checkpoints_a_changed_scene_and_uncheckpointable_runs_are_refused() {
    let dir = tmp("ckpt-bad");
    let s = dir.join("scene.toml");
    std::fs::copy(scene(), &s).unwrap();
    let out = dir.join("out");
    let o = out.to_str().unwrap();
    let resume = ["run", "--resume", o, "--quiet"];
    fails_with(&resume, &["checkpoint.json", "no checkpoint"]);
    ok(&Command::new(FDEM)
        .args(run_args(&s, &out, &["--max-steps", "500"]))
        .output()
        .unwrap());
    let cp = out.join("checkpoint.json");
    let good = std::fs::read(&cp).unwrap();

    // A flipped digit in the body still parses: the checksum catches it.
    let mut bad = good.clone();
    let i = bad.len() / 2
        + bad[bad.len() / 2..]
            .iter()
            .position(u8::is_ascii_digit)
            .unwrap();
    bad[i] = if bad[i] == b'7' { b'8' } else { b'7' };
    std::fs::write(&cp, &bad).unwrap();
    fails_with(&resume, &["checkpoint.json", "damaged"]);
    std::fs::write(&cp, &good[..good.len() / 3]).unwrap();
    fails_with(&resume, &["checkpoint.json", "damaged"]);
    let text = String::from_utf8(good.clone()).unwrap();
    std::fs::write(
        &cp,
        text.replacen("fdem-checkpoint 1 ", "fdem-checkpoint 99 ", 1),
    )
    .unwrap();
    fails_with(&resume, &["checkpoint.json", "format 99"]);
    std::fs::write(&cp, "not a checkpoint").unwrap();
    fails_with(&resume, &["checkpoint.json", "not a checkpoint"]);

    // The scene edited after the start (even a comment) is refused.
    std::fs::write(&cp, &good).unwrap();
    let mut scene_text = std::fs::read_to_string(&s).unwrap();
    scene_text.push_str("# edited\n");
    std::fs::write(&s, &scene_text).unwrap();
    fails_with(&resume, &["scene.toml", "scene file changed"]);
    // Restored, it resumes.
    std::fs::copy(scene(), &s).unwrap();
    ok(&fdem(&resume));

    // The log lost the windows the checkpoint counts on.
    std::fs::write(&cp, &good).unwrap();
    let log = out.join("coupling.mcap");
    let bytes = std::fs::read(&log).unwrap();
    std::fs::write(&log, &bytes[..bytes.len() / 4]).unwrap();
    fails_with(&resume, &["coupling.mcap", "complete windows"]);

    // Runs whose state a restart file cannot hold.
    let every = ["--checkpoint-every", "10", "--quiet"];
    let ss = s.to_str().unwrap();
    let ext = [&["run", ss, "--out", o, "--fluid-exec", "true"][..], &every].concat();
    fails_with(&ext, &["--fluid-exec"]);
    fails_with(
        &[&["run", ss, "--out", o, "--checkpoint-every", "0"][..]].concat(),
        &["at least 1"],
    );
    // --resume takes the settings from the checkpoint.
    fails_with(
        &["run", "--resume", o, "--max-steps", "5"],
        &["--max-steps"],
    );
}
