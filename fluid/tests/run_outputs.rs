//! A fluid-only run of flow1d (what `fdem-fluid` does) writes readable profiles and VTU: the CSV
//! has one row per node and output time, the JSON one snapshot per output time with finite
//! pressures, the last VTU carries the same pressures as the JSON (VTU floats round-trip).
use fdem_fluid::run::{run_rigid, RunOptions};
use fdem_fluid::FluidSolver;
use fdem_scene::vtu::read_vtu;
use fdem_scene::Model;

#[test]
fn flow1d_run_writes_profiles_and_vtu() {
    let scenes = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut loaded = fdem_scene::load(scenes.join("flow1d.toml")).unwrap();
    loaded.scene.mesh.size = 0.1;
    loaded.scene.output.interval = 1.2e-3; // outputs at 0, 1.2 ms, 2.4 ms
    let model = Model::build(loaded).unwrap();
    let mut solver = FluidSolver::new(&model).unwrap();
    let out = std::env::temp_dir().join(format!("fdem-fluid-run-{}", std::process::id()));
    let summary = run_rigid(
        &model,
        &mut solver,
        &RunOptions {
            windows: 8,
            out_dir: out.clone(),
            progress: false,
        },
    )
    .unwrap();
    let n = model.network.n_nodes();
    assert_eq!(summary.snapshots.len(), 3);
    assert!((summary.snapshots[1].t - 1.2e-3).abs() < 1e-15);
    let csv = std::fs::read_to_string(out.join("profiles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 3 * n);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("profiles.json")).unwrap()).unwrap();
    let snaps = json["snapshots"].as_array().unwrap();
    assert_eq!(snaps.len(), 3);
    let last: Vec<f64> = snaps[2]["pressure"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(last.len(), n);
    assert!(last.iter().all(|p| p.is_finite() && *p >= 0.0 && *p <= 1e7));
    assert!(
        last.iter().any(|&p| p > 1e6),
        "the fracture must be pressurised"
    );
    let vtu = read_vtu(&out.join("fluid_0002.vtu")).unwrap();
    assert_eq!(vtu.point_data["pressure"].1, last);
    assert_eq!(vtu.cell_data["wet"].1.len(), model.network.n_edges());
    assert!(out.join("fluid.pvd").is_file());
    std::fs::remove_dir_all(&out).ok();
}
