//! The `fdem-fluid` executable: runs flow1d and writes its files (exit 0); a scene without
//! `[fluid]` exits with code 2 and a message naming the file and the section.
use std::process::Command;

#[test]
fn fdem_fluid_runs_flow1d_and_rejects_a_scene_without_fluid() {
    let exe = env!("CARGO_BIN_EXE_fdem-fluid");
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let out = std::env::temp_dir().join(format!("fdem-fluid-cli-{}", std::process::id()));
    let st = Command::new(exe)
        .arg(scenes.join("flow1d.toml"))
        .args(["--windows", "4", "--scheme", "implicit", "--quiet", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        st.status.success(),
        "{}",
        String::from_utf8_lossy(&st.stderr)
    );
    for f in [
        "profiles.csv",
        "profiles.json",
        "fluid.pvd",
        "fluid_0001.vtu",
    ] {
        assert!(out.join(f).is_file(), "missing {f}");
    }
    let bad = out.join("nofluid.toml");
    std::fs::write(
        &bad,
        "[domain]\nwidth = 1.0\nheight = 1.0\n[time]\nend = 1.0\n",
    )
    .unwrap();
    let st = Command::new(exe).arg(&bad).arg("--quiet").output().unwrap();
    assert_eq!(st.status.code(), Some(2));
    let msg = String::from_utf8_lossy(&st.stderr);
    assert!(
        msg.contains("nofluid.toml") && msg.contains("[fluid]"),
        "{msg}"
    );
    std::fs::remove_dir_all(&out).ok();
}
