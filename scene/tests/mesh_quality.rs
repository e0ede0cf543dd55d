//! Built-in mesher: quality, sizes, tagged edges, holes, determinism.

use fdem_scene::{parse, Model, Quality};

const PLATE: &str = r#"
[domain]
width = 2.0
height = 1.0
[[domain.holes]]
center = [0.6, 0.5]
radius = 0.15
[mesh]
size = 0.1
size_near = 0.02
grading = 0.3
min_angle = 25.0
[[fractures]]
from = [0.75, 0.5]
to = [1.5, 0.8]
[[wells]]
points = [[1.2, 0.1], [1.2, 0.9]]
"#;

fn model(text: &str) -> Model {
    Model::build(parse("plate.toml", text.to_string()).unwrap()).unwrap()
}

#[test]
fn quality_sizes_and_area() {
    let m = model(PLATE);
    let q = Quality::of(&m.mesh, 25.0);
    // spade's refinement leaves no angle below the limit except where its minimum-area guard
    // stops it; allow at most 0.5 % of triangles and never below 15°.
    assert!(q.fraction_below_min_angle <= 0.005, "{q:?}");
    assert!(q.min_angle_deg >= 15.0, "{q:?}");
    assert!(q.min_area > 0.0, "all triangles counter-clockwise: {q:?}");
    assert!(q.max_edge <= 1.6 * 0.1, "far-field size honoured: {q:?}");
    // Total area = rectangle − hole polygon (its chords lie inside the circle).
    let area: f64 = (0..m.mesh.triangles.len()).map(|t| m.mesh.area(t)).sum();
    let hole = std::f64::consts::PI * 0.15f64.powi(2);
    assert!(area < 2.0 - hole + 1e-3 && area > 2.0 - hole, "area {area}");
    // Graded: edges on the fracture are near size_near.
    let f = &m.mesh.fractures[0];
    let len = |e: &[u32; 2]| {
        let (a, b) = (m.mesh.points[e[0] as usize], m.mesh.points[e[1] as usize]);
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    let total: f64 = f.iter().map(len).sum();
    let expected = (0.75f64 - 1.5).hypot(0.3);
    assert!(
        (total - expected).abs() < 1e-9,
        "fracture edges cover the segment: {total} vs {expected}"
    );
    assert!(
        f.iter().all(|e| len(e) <= 1.3 * 0.02),
        "fracture edges at size_near"
    );
    // The fracture chain runs from `from` to `to`.
    assert_eq!(m.mesh.points[f[0][0] as usize], [0.75, 0.5]);
    assert_eq!(m.mesh.points[f.last().unwrap()[1] as usize], [1.5, 0.8]);
    for w in f.windows(2) {
        assert_eq!(w[0][1], w[1][0]);
    }
    // The well crosses the fracture: the crossing is a vertex of both.
    let well_vertices: Vec<u32> = m.mesh.wells[0].iter().flatten().copied().collect();
    assert!(
        f.iter().flatten().any(|v| well_vertices.contains(v)),
        "crossing shared"
    );
}

#[test]
fn holes_are_empty_and_bounded() {
    let m = model(PLATE);
    for t in 0..m.mesh.triangles.len() {
        let p = m.mesh.triangles[t].map(|v| m.mesh.points[v as usize]);
        let c = [
            (p[0][0] + p[1][0] + p[2][0]) / 3.0,
            (p[0][1] + p[1][1] + p[2][1]) / 3.0,
        ];
        assert!(
            (c[0] - 0.6).hypot(c[1] - 0.5) > 0.14,
            "triangle {t} inside the hole"
        );
    }
    let hole = &m.mesh.holes[0];
    assert!(hole.len() >= 12);
    for w in hole.windows(2) {
        assert_eq!(w[0][1], w[1][0], "hole edges chained");
    }
    // Outer sides: bottom runs in +x with the domain on its left.
    let bottom = &m.mesh.boundaries["bottom"];
    for e in bottom {
        let (a, b) = (m.mesh.points[e[0] as usize], m.mesh.points[e[1] as usize]);
        assert!(b[0] > a[0] && a[1] == 0.0 && b[1] == 0.0);
    }
    let len: f64 = ["bottom", "right", "top", "left"]
        .iter()
        .flat_map(|s| m.mesh.boundaries[*s].iter())
        .map(|e| {
            let (a, b) = (m.mesh.points[e[0] as usize], m.mesh.points[e[1] as usize]);
            (a[0] - b[0]).hypot(a[1] - b[1])
        })
        .sum();
    assert!((len - 6.0).abs() < 1e-9, "perimeter {len}");
}

#[test]
fn meshing_is_deterministic() {
    let a = model(PLATE);
    let b = model(PLATE);
    assert_eq!(a.mesh.hash(), b.mesh.hash());
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.disc, b.disc);
    assert_eq!(a.network, b.network);
}

#[test]
fn paper_scene_counts_near_the_paper() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let m = Model::load(dir.join("validation2_model1.toml")).unwrap();
    let n = m.mesh.triangles.len() as f64;
    assert!(
        (n - 11502.0).abs() / 11502.0 < 0.05,
        "validation 2: {n} triangles vs the paper's 11502"
    );
}

/// A scaled-down §6.1 layout: a joint zone meshed at `zone_size`, one well joining two preset
/// fractures, graded to `size` outside.
const ZONE: &str = r#"
[domain]
origin = [-10.0, -10.0]
width = 20.0
height = 20.0
[mesh]
size = 1.0
size_near = 0.1
grading = 0.15
zone_size = 0.14
[solid]
density = 2600.0
young = 30.0e9
poisson = 0.35
[joints]
zones = [[[-2.5, -2.5], [2.5, -2.5], [2.5, 2.5], [-2.5, 2.5]]]
tensile_strength = 0.3e6
cohesion = 1.0e6
friction_angle = 32.0
GI = 1.0
GII = 10.0
[[fractures]]
from = [-1.25, -0.5]
to = [-1.25, 0.5]
[[fractures]]
from = [1.25, -0.5]
to = [1.25, 0.5]
[[wells]]
points = [[-1.25, 0.0], [1.25, 0.0]]
"#;

#[test]
fn smallest_edge_is_a_fraction_of_the_local_size() {
    let m = model(ZONE);
    let q = Quality::of(&m.mesh, 25.0);
    // The explicit solid's step follows the shortest edge. Before the mesher's spacing rule the
    // centroids of neighbouring faces landed on top of each other and the angle refinement
    // filled those spots with edges of 0.24 size_near (0.09 size_near on the §6.1 scene); no
    // inserted point is now closer than 0.55 h to another, so 0.5 size_near must hold.
    assert!(q.min_edge >= 0.5 * 0.1, "{q:?}");
    assert_eq!(q.fraction_below_min_angle, 0.0, "{q:?}");
    // Triangle count of an equilateral-ish mesh at that size field: 10 350 (±10 %).
    assert!(
        (9300..11400).contains(&q.n_triangles),
        "{} triangles",
        q.n_triangles
    );
    // Fractures and the well keep their even division at size_near: nothing split them.
    let len = |e: &[u32; 2]| {
        let (a, b) = (m.mesh.points[e[0] as usize], m.mesh.points[e[1] as usize]);
        (a[0] - b[0]).hypot(a[1] - b[1])
    };
    for chain in m.mesh.fractures.iter().chain(&m.mesh.wells) {
        let total: f64 = chain.iter().map(len).sum();
        let step = total / chain.len() as f64;
        assert!((step - 0.1).abs() < 1e-9, "step {step}");
        assert!(chain.iter().all(|e| (len(e) - step).abs() < 1e-9));
    }
    assert_eq!(m.mesh.fractures[0].len(), 10);
    assert_eq!(m.mesh.wells[0].len(), 25);
}

#[test]
fn graded_zone_mesh_is_deterministic() {
    let a = model(ZONE);
    let b = model(ZONE);
    assert_eq!(a.mesh, b.mesh);
    assert_eq!(a.mesh.hash(), b.mesh.hash());
}
