//! Helpers of the tests that run the `fdem` executable (`run.rs`, `checkpoint.rs`, `hard.rs`,
//! `paper.rs`, …).
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const FDEM: &str = env!("CARGO_BIN_EXE_fdem");

pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

pub fn scene() -> PathBuf {
    root().join("scenes/coupled_small.toml")
}

pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fdem-run-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn fdem(args: &[&str]) -> Output {
    let out = Command::new(FDEM).args(args).output().expect("run fdem");
    out
}

pub fn ok(out: &Output) -> &Output {
    assert!(
        out.status.success(),
        "fdem failed: {}\n{}",
        String::from_utf8_lossy(&out.stderr),
        String::from_utf8_lossy(&out.stdout)
    );
    out
}

/// `fdem run SCENE --out OUT --quiet --no-timing EXTRA…` (not checked: see [`ok`]).
pub fn run_scene(scene: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "run",
        scene.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--no-timing",
    ];
    args.extend_from_slice(extra);
    fdem(&args)
}

/// `out/summary.json` of a finished run.
pub fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap()
}

/// Writes `dir/name` with the text of `scene` after each `(from, to)` replacement (first
/// occurrence; a `from` the scene lacks fails the test, so an edited scene cannot drift away
/// from the test unnoticed).
pub fn edited_scene(scene: &Path, dir: &Path, name: &str, replace: &[(&str, &str)]) -> PathBuf {
    let mut text = std::fs::read_to_string(scene).unwrap();
    for (from, to) in replace {
        assert!(
            text.contains(from),
            "{}: no `{from}` to replace",
            scene.display()
        );
        text = text.replacen(from, to, 1);
    }
    let s = dir.join(name);
    std::fs::write(&s, text).unwrap();
    s
}

pub fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// coupled_small with implicit coupling and the given acceleration.
pub fn implicit_scene(dir: &Path, acc: &str) -> PathBuf {
    edited_scene(
        &scene(),
        dir,
        &format!("implicit_{acc}.toml"),
        &[(
            "scheme = \"gauss-seidel\"",
            &format!("scheme = \"implicit\"\nacceleration = \"{acc}\"\nmax_iterations = 60"),
        )],
    )
}

/// `fdem replay LOG --participant WHO [extra]`: (exit success, the JSON report).
pub fn replay(log: &Path, who: &str, extra: &[&str]) -> (bool, serde_json::Value) {
    let mut args = vec!["replay", log.to_str().unwrap(), "--participant", who];
    args.extend_from_slice(extra);
    let out = fdem(&args);
    (out.status.success(), json(&out))
}
