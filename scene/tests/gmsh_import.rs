//! Gmsh 4.1 import of a small hand-written file: nodes, triangles, physical groups.

use fdem_scene::{parse, Model};

/// Unit square, 4 triangles around the centre (node 5); physical curves: bottom (1), left (2),
/// fracture:0 (3, the diagonal 1–5 inside); physical surface "joints" (4). Node tags start at 1
/// and the triangles are written clockwise on purpose (the importer must reorient them).
const MSH: &str = r#"$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
4
1 1 "bottom"
1 2 "left"
1 3 "fracture:0"
2 4 "joints"
$EndPhysicalNames
$Entities
0 3 1 0
1 0 0 0 1 0 0 1 1 0
2 0 0 0 0 1 0 1 2 0
3 0 0 0 0.5 0.5 0 1 3 0
1 0 0 0 1 1 0 1 4 0
$EndEntities
$Nodes
2 5 1 5
0 1 0 4
1
2
3
4
0 0 0
1 0 0
1 1 0
0 1 0
2 1 0 1
5
0.5 0.5 0
$EndNodes
$Elements
4 7 1 7
1 1 1 1
1 1 2
1 2 1 1
2 4 1
1 3 1 1
3 1 5
2 1 2 4
4 1 5 2
5 2 5 3
6 3 5 4
7 4 5 1
$EndElements
"#;

#[test]
fn gmsh_file_maps_physical_groups() {
    let dir = std::env::temp_dir().join(format!("fdem-gmsh-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("square.msh"), MSH).unwrap();
    let text = "[domain]\nwidth = 1.0\nheight = 1.0\n[mesh]\nfile = \"square.msh\"\n[solid]\ndensity = 1\nyoung = 1\npoisson = 0.2\n[joints]\ntensile_strength = 1\ncohesion = 1\nfriction_angle = 30\nGI = 1\nGII = 1\n";
    let scene = parse(dir.join("s.toml"), text.to_string()).unwrap();
    let m = Model::build(scene).unwrap();
    assert_eq!(m.mesh.points.len(), 5);
    assert_eq!(m.mesh.points[4], [0.5, 0.5]);
    assert_eq!(m.mesh.triangles.len(), 4);
    for t in 0..4 {
        assert!(
            m.mesh.area(t) > 0.0,
            "triangle {t} reoriented counter-clockwise"
        );
    }
    assert_eq!(m.mesh.boundaries["bottom"], vec![[0, 1]]);
    assert_eq!(
        m.mesh.boundaries["left"],
        vec![[3, 0]],
        "oriented with the domain on its left"
    );
    assert_eq!(m.mesh.fractures.len(), 1);
    assert_eq!(m.mesh.fractures[0].len(), 1);
    assert_eq!(m.mesh.joint_zone, Some(vec![true; 4]));
    assert_eq!(m.disc.joints.len(), 4);
    assert_eq!(
        m.disc
            .joints
            .fracture
            .iter()
            .filter(|f| f.is_some())
            .count(),
        1
    );
    assert_eq!(m.network.n_nodes(), 5);

    // A broken file gives a clear error naming it.
    std::fs::write(
        dir.join("bad.msh"),
        "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\ngarbage",
    )
    .unwrap();
    let bad = parse(dir.join("s.toml"), text.replace("square.msh", "bad.msh")).unwrap();
    let err = Model::build(bad).unwrap_err().to_string();
    assert!(err.contains("bad.msh") && err.contains("Gmsh"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
