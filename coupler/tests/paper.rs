//! The paper's cases in short (docs/paper-cases.md has the full-size runs): each test runs a
//! coarsened copy of a shipped scene through `fdem run` and asserts the paper's qualitative
//! finding from the fracture paths in summary.json (`coupler/src/paths.rs`); the path
//! measurement itself is checked on a fracture that cuts to a free edge.

mod common;
use common::{edited_scene, fdem, ok, root, summary, tmp};
use serde_json::Value;

/// Runs `scene` (a shipped scene with text replacements applied) and returns summary.json.
fn run(name: &str, scene: &str, replace: &[(&str, &str)]) -> Value {
    summary(&run_to(name, scene, replace))
}

/// As [`run`], returning the output folder.
fn run_to(name: &str, scene: &str, replace: &[(&str, &str)]) -> std::path::PathBuf {
    let dir = tmp(&format!("paper-{name}"));
    let s = edited_scene(&root().join(scene), &dir, &format!("{name}.toml"), replace);
    let out = dir.join("out");
    ok(&fdem(&[
        "run",
        s.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]));
    out
}

fn tips(s: &Value) -> &Vec<Value> {
    s["fractures"]["tips"].as_array().unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap()
}

#[test]
fn a_fracture_cutting_to_a_free_edge_is_traced_to_it() {
    // hard/to_boundary: preset crack x ∈ [−0.05, 0.05] on y = 0, joints in a strip running to
    // the free right edge only, so the crack reaches x = 0.5 without cutting the body in two.
    let out = run_to("to-boundary", "scenes/hard/to_boundary.toml", &[]);
    let s = summary(&out);
    let t = tips(&s);
    assert_eq!(t.len(), 2, "two tips of one preset fracture");
    let right = t.iter().find(|t| f(&t["tip"][0]) > 0.0).unwrap();
    assert!(
        right["start"]["step"].as_u64().is_some(),
        "the right tip grew"
    );
    assert!(
        right["boundary"]["step"].as_u64().is_some(),
        "and reached the edge"
    );
    let end = right["points"].as_array().unwrap().last().unwrap();
    assert!(
        (f(&end[0]) - 0.5).abs() < 1e-9,
        "path ends on x = 0.5: {end}"
    );
    // Straight growth along y = 0: joints only in the triangles of the band |y| ≤ 0.03 m, whose
    // edges reach up to one element (0.02 m) beyond it.
    assert!(
        f(&right["max_deviation"]).abs() <= 0.03 + 0.02,
        "max deviation {}",
        right["max_deviation"]
    );
    assert!(
        f(&right["length"]) >= 0.45 - 0.02,
        "arc length {}",
        right["length"]
    );
    // The strip ends at x = −0.4 inside the body: not cut (loose fragments of the strip do not
    // count: every piece but the largest is far below 5 % of the area).
    assert!(s["fractures"]["cut"].is_null());
    let pieces = s["fractures"]["pieces"].as_array().unwrap();
    assert!(f(&pieces[0]) > 0.9, "pieces {pieces:?}");
    assert!(
        pieces.get(1).is_none_or(|p| f(p) < 0.05),
        "pieces {pieces:?}"
    );
    let start = &s["fractures"]["propagation_start"];
    assert!(f(&start["step"]) >= 1.0 && f(&start["time"]) > 0.0);

    // `fdem paths` tabulates the same tips and draws them; a folder without a run is refused
    // by name.
    let png = tmp("paper-paths").join("paths.png");
    let table = ok(&fdem(&[
        "paths",
        out.to_str().unwrap(),
        "--out",
        png.to_str().unwrap(),
    ]))
    .stdout
    .clone();
    let table = String::from_utf8(table).unwrap();
    let rows: Vec<Vec<&str>> = table
        .lines()
        .filter(|l| l.starts_with(&format!("| {} |", out.display())))
        .map(|l| l.split('|').map(str::trim).collect())
        .collect();
    assert_eq!(rows.len(), 2, "{table}");
    // | run | fracture | tip | length | …: the right tip's row carries its length.
    let tip = format!("({:.3}, {:.3})", f(&right["tip"][0]), f(&right["tip"][1]));
    let row = rows
        .iter()
        .find(|r| r[3] == tip)
        .expect("the right tip's row");
    assert_eq!(row[4], format!("{:.3}", f(&right["length"])), "{table}");
    assert!(std::fs::metadata(&png).unwrap().len() > 1000);
    let missing = fdem(&["paths", png.parent().unwrap().to_str().unwrap()]);
    assert_eq!(missing.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&missing.stderr).contains("summary.json"));
}

/// Validation 2 on a coarser mesh (0.75 → 1 mm at the fractures, 1.9 → 4 mm away). With the
/// mesher's spacing rule, 1.5 mm at the fractures turns model I's paths 11–19° off the preset
/// direction (the path follows mesh edges; 1 mm gives 4.5°).
fn validation2(model: u32) -> Value {
    run(
        &format!("validation2-{model}"),
        &format!("scenes/validation2_model{model}.toml"),
        &[
            ("size = 0.0019", "size = 0.004"),
            ("size_near = 0.00075", "size_near = 0.001"),
        ],
    )
}

/// Angle of a tip's path end from the x axis, degrees in [0, 90] (0 = along x, 90 = along y),
/// from the chord of its last `tail` m.
fn end_angle_from_x(tip: &Value, tail: f64) -> f64 {
    let pts = tip["points"].as_array().unwrap();
    let s = tip["s"].as_array().unwrap();
    let end = pts.len() - 1;
    let total = f(&s[end]);
    let k = (0..end)
        .rev()
        .find(|&k| total - f(&s[k]) >= tail)
        .unwrap_or(0);
    let (dx, dy) = (
        f(&pts[end][0]) - f(&pts[k][0]),
        f(&pts[end][1]) - f(&pts[k][1]),
    );
    dy.abs().atan2(dx.abs()).to_degrees()
}

#[test]
fn validation2_model1_follows_the_preset_direction_and_cuts_the_sample_and_model2_turns_toward_y_later(
) {
    let one = validation2(1);
    let two = validation2(2);
    for (name, s) in [("model I", &one), ("model II", &two)] {
        let t = tips(s);
        assert_eq!(t.len(), 2, "{name}: the two preset tips");
        for tip in t {
            assert!(!tip["start"].is_null(), "{name}: tip {} grew", tip["tip"]);
            assert!(
                !tip["boundary"].is_null(),
                "{name}: tip {} reached the edge",
                tip["tip"]
            );
        }
        assert!(
            !s["fractures"]["cut"].is_null(),
            "{name}: the sample is cut"
        );
    }
    // Model I: along the preset 30° (the chord from the tip to the edge within 10°).
    for tip in tips(&one) {
        let a = f(&tip["chord_angle_deg"]);
        assert!(
            a.abs() < 10.0,
            "model I tip {}: chord {a}° off the preset direction",
            tip["tip"]
        );
    }
    // Model II: both turn toward y (σ_H): to the left of the growth direction (counter-
    // clockwise from 30° and from 210°), by more than 10°, and end steeper than 45°.
    for tip in tips(&two) {
        let a = f(&tip["chord_angle_deg"]);
        assert!(a > 10.0, "model II tip {}: chord {a}°", tip["tip"]);
        let end = end_angle_from_x(tip, 0.01);
        assert!(
            end > 45.0,
            "model II tip {}: last 10 mm at {end}° from x",
            tip["tip"]
        );
    }
    // Confinement makes initiation and the cut later (the paper: steps 3000 → 4000, 12000 →
    // 15000).
    let time = |s: &Value, k: &str| f(&s["fractures"][k]["time"]);
    assert!(time(&two, "propagation_start") > time(&one, "propagation_start"));
    assert!(time(&two, "cut") > time(&one, "cut"));
}

/// How far a tip's path end moved away from x = 0 (the middle of the well, between the two
/// fractures of §6.1), m: positive = away from the other fracture.
fn outward(tip: &Value) -> f64 {
    let x0 = f(&tip["tip"][0]);
    let end = tip["points"].as_array().unwrap().last().unwrap();
    x0.signum() * (f(&end[0]) - x0)
}

#[test]
fn one_well_fractures_grow_away_from_each_other() {
    // §6.1 isotropic on a mesh of 0.5 m at the fractures (0.15 m in the shipped scene) and 0.6 m
    // in the zone, to half the shipped end time: all four tips have grown (≈ 1.7 m) and
    // turned away from the other fracture. At this size the first joints each path takes
    // decide most of its direction (the anisotropic scene gives the same paths here), so the
    // anisotropic comparison is left to the finer runs of docs/paper-cases.md.
    let s = run(
        "one-well",
        "scenes/simulfrac_one_well_iso.toml",
        &[
            ("size_near = 0.15", "size_near = 0.5"),
            ("zone_size = 0.218", "zone_size = 0.6"),
            ("end = 0.1\n", "end = 0.05\n"),
        ],
    );
    let t = tips(&s);
    assert_eq!(t.len(), 4, "two tips per preset fracture");
    for tip in t {
        assert!(
            f(&tip["length"]) > 1.0,
            "tip {} grew {} m",
            tip["tip"],
            tip["length"]
        );
        let away = outward(tip);
        assert!(
            away > 0.1,
            "tip {}: moved {away} m away from the other fracture",
            tip["tip"]
        );
        // The length-against-time record ends at the path's length, in time order.
        let growth = tip["growth"].as_array().unwrap();
        let last = growth.last().unwrap();
        assert_eq!(f(&last[1]), f(&tip["length"]), "tip {}", tip["tip"]);
        assert!(growth.windows(2).all(|g| f(&g[0][0]) < f(&g[1][0])));
    }
    // Paths of four segments, each joint 0.44 m long breaking in ≈ 1 ms: too coarse for a tip
    // speed over four segments (`paths::SPEED_SEGMENTS`), so none is given.
    assert!(s["tip_speed"].is_null(), "{}", s["tip_speed"]);
}

/// §6.2 on a mesh of 0.2 m at the fractures (0.06 m in the shipped scene) and a 0.25 m zone, to
/// 0.03 s ≡ 0.15 s unscaled (the shipped 0.02 s is where the full-size tips start to branch; on
/// this mesh growth starts later, at ≈ 15 ms). Wells at y = −2 m (fractures at x = −2.75 and
/// 1.25 m) and y = +2 m (x = −1.25 and 2.75 m): each fracture has a tip growing toward the
/// other well (into the strip between the wells, where the fractures of the two wells overlap)
/// and one growing away from it. The paper: the near fractures of different wells turn toward
/// each other; fractures of the same well grow apart. The wells are uncased here, as in the
/// coarse runs of docs/paper-cases.md: at 0.2 m their joints do not break, and with cased
/// wells one tip growing away ends 0.046 m from its start line, under this test's 0.05 m.
#[test]
fn two_wells_fractures_turn_toward_the_other_wells_and_away_from_their_own() {
    let s = run(
        "two-wells",
        "scenes/simulfrac_two_wells.toml",
        &[
            ("size_near = 0.06", "size_near = 0.2"),
            ("zone_size = 0.1\n", "zone_size = 0.25\n"),
            ("end = 0.02\n", "end = 0.03\n"),
            (
                "aperture = 0.01\ncased = true",
                "aperture = 0.01\ncased = false",
            ),
            (
                "aperture = 0.01\ncased = true",
                "aperture = 0.01\ncased = false",
            ),
        ],
    );
    let t = tips(&s);
    assert_eq!(t.len(), 8, "two tips per preset fracture");
    let sibling = |x0: f64, well_y: f64| {
        if well_y < 0.0 {
            if x0 < 0.0 {
                1.25
            } else {
                -2.75
            }
        } else if x0 < 0.0 {
            2.75
        } else {
            -1.25
        }
    };
    for tip in t {
        let (x0, y0) = (f(&tip["tip"][0]), f(&tip["tip"][1]));
        let grows_up = f(&tip["direction"][1]) > 0.0;
        let well_y = if y0 < 0.0 { -2.0 } else { 2.0 };
        let end = tip["points"].as_array().unwrap().last().unwrap();
        let dx = f(&end[0]) - x0;
        assert!(
            f(&tip["length"]) > 1.0,
            "tip ({x0}, {y0}) grew {} m",
            tip["length"]
        );
        if grows_up == (well_y < 0.0) {
            // Into the strip between the wells: toward the fractures of the other well, which
            // lie toward the middle x = 0 of the pattern for the outer fractures (x = ±2.75:
            // both of the other well's fractures are on that side) and are each other for the
            // inner pair (x = ±1.25, 2.5 m apart).
            assert!(
                -x0.signum() * dx > 0.1,
                "tip ({x0}, {y0}) between the wells moved {dx} m in x (toward x = 0 expected)"
            );
        } else {
            // Away from the other well: away from the same well's other fracture (4 m apart).
            let away = (x0 - sibling(x0, well_y)).signum() * dx;
            assert!(
                away > 0.05,
                "tip ({x0}, {y0}) moved {away} m away from its well's other fracture"
            );
        }
    }
}
