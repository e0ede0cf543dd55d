//! The `fdem-solid` executable on a small pressurised-crack scene: it runs, writes a readable
//! VTU/PVD series with the documented fields, and reports bad input as an error, not a panic.

use std::process::Command;

const SCENE: &str = r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
size_near = 0.03
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 2000.0
[[fractures]]
from = [0.3, 0.5]
to = [0.7, 0.5]
[time]
steps = 300
"#;

#[test]
fn runs_a_scene_and_writes_vtu_with_the_documented_fields() {
    let dir = std::env::temp_dir().join(format!("fdem-solid-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("crack.toml");
    std::fs::write(&scene, SCENE).unwrap();
    let out = dir.join("out");
    let status = Command::new(env!("CARGO_BIN_EXE_fdem-solid"))
        .args([
            scene.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--fracture-pressure",
            "1e6",
            "--quiet",
            "--threads",
            "1",
        ])
        .status()
        .unwrap();
    assert!(status.success());
    assert!(out.join("solid.pvd").is_file() && out.join("summary.json").is_file());
    let tri = fdem_scene::vtu::read_vtu(&out.join("solid_00001.vtu")).unwrap();
    for f in ["displacement", "velocity", "node_id"] {
        assert!(tri.point_data.contains_key(f), "missing point field {f}");
    }
    for f in ["stress", "s1", "s2", "dir1", "dir2", "triangle_id"] {
        assert!(tri.cell_data.contains_key(f), "missing cell field {f}");
    }
    let joints = fdem_scene::vtu::read_vtu(&out.join("joints_00001.vtu")).unwrap();
    let opening = &joints.cell_data["opening"].1;
    assert!(
        opening.iter().any(|&o| o > 0.0),
        "the pressurised crack must open"
    );
    assert!(joints.cell_data["broken"].1.iter().all(|&b| b == 1.0));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_missing_scene_is_an_error_message() {
    let out = Command::new(env!("CARGO_BIN_EXE_fdem-solid"))
        .arg("/nonexistent/scene.toml")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("error") && !err.contains("panicked"), "{err}");
}
