//! `fdem bench coupling-curve` on tiny cases (coupled_small, 200 solid steps, windows 1, 2, 5;
//! the KGD scene's coarse mesh, 600 steps, windows 1 and 20; six schemes): the structure of its report and
//! files, never its timing.

mod common;

use common::{fdem, json, ok, root, tmp};
use std::path::Path;

const SCHEMES: [&str; 6] = [
    "gauss-seidel",
    "jacobi",
    "implicit+constant",
    "implicit+aitken",
    "implicit+iqn-ils",
    "gauss-seidel+adaptive",
];

/// Runs the bench on `scene`; checks the report and the files; returns the report.
fn curve(scene: &str, steps: &str, windows: &str, quantities: &[&str]) -> serde_json::Value {
    let dir = tmp(&format!("curve-{scene}"));
    let path = root().join("scenes").join(format!("{scene}.toml"));
    let out = fdem(&[
        "bench",
        "coupling-curve",
        "--scene",
        path.to_str().unwrap(),
        "--steps",
        steps,
        "--windows",
        windows,
        "--threads",
        "1",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    let r = json(ok(&out));
    assert_eq!(r["case"], "coupling-curve");
    assert_eq!(r["passed"], true, "{r:#}");
    let rows = r["rows"].as_array().unwrap();
    let ks: Vec<u64> = windows.split(',').map(|k| k.parse().unwrap()).collect();
    for scheme in SCHEMES {
        let mine: Vec<&serde_json::Value> = rows
            .iter()
            .filter(|x| x["params"]["scheme"] == scheme)
            .collect();
        assert!(!mine.is_empty(), "{scene}: no row for {scheme}");
        // A sweep goes up in k from k = 1, and only a stop or an error above the bound ends it
        // before the last window.
        let got: Vec<u64> = mine
            .iter()
            .map(|x| x["params"]["k"].as_u64().unwrap())
            .collect();
        assert_eq!(got[..], ks[..got.len()], "{scene} {scheme}");
        for (i, x) in mine.iter().enumerate() {
            let m = &x["metrics"];
            let stopped = m["stopped"].as_f64() == Some(1.0);
            let error = m["error"].as_f64();
            if !stopped {
                for q in quantities {
                    for e in [format!("{q}_rel"), format!("{q}_end_rel")] {
                        let v = m[&e].as_f64();
                        assert!(
                            v.is_some_and(|v| v.is_finite() && v >= 0.0),
                            "{scene} {scheme}: {e} = {v:?}"
                        );
                    }
                }
                assert!(error.is_some_and(f64::is_finite), "{scene} {scheme}: {m}");
                assert!(
                    m["t_end"].as_f64().unwrap() >= x["params"]["t"].as_f64().unwrap(),
                    "{scene} {scheme}: ended before the reference's time"
                );
            }
            if i + 1 < mine.len() {
                assert!(!stopped && error.unwrap() <= 0.5, "{scene} {scheme}: {m}");
            }
            let implicit = scheme.starts_with("implicit");
            assert_eq!(
                m["iterations_per_window"].as_f64().is_some(),
                implicit,
                "{scene} {scheme}"
            );
            if implicit {
                assert!(m["iterations_per_window"].as_f64().unwrap() >= 1.0);
            }
        }
    }
    // The k = 1 Gauss–Seidel row is the reference run again: zero error in every quantity; so
    // is the adaptive row at k = 1 (windows of at most one step).
    let gs1 = rows
        .iter()
        .find(|x| x["params"]["scheme"] == "gauss-seidel" && x["params"]["k"] == 1)
        .unwrap();
    let adaptive1 = rows
        .iter()
        .find(|x| x["params"]["scheme"] == "gauss-seidel+adaptive" && x["params"]["k"] == 1)
        .unwrap();
    assert_eq!(
        adaptive1["metrics"]["error"].as_f64(),
        Some(0.0),
        "{adaptive1}"
    );
    assert_eq!(gs1["metrics"]["error"].as_f64(), Some(0.0), "{gs1}");
    assert_eq!(gs1["metrics"]["end_error"].as_f64(), Some(0.0), "{gs1}");
    for q in quantities {
        assert_eq!(
            gs1["metrics"][&format!("{q}_rel")].as_f64(),
            Some(0.0),
            "{q}"
        );
    }
    // The files: the plot, the tables and the per-scheme summary with a largest stable window
    // that is one of the swept windows (or none).
    let base = dir.join(format!("coupling_curve_{scene}"));
    for ext in ["png", "md"] {
        let f = base.with_extension(ext);
        assert!(std::fs::metadata(&f).unwrap().len() > 0, "{}", f.display());
    }
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(base.with_extension("json")).unwrap()).unwrap();
    let schemes = summary["schemes"].as_array().unwrap();
    assert_eq!(schemes.len(), SCHEMES.len());
    for s in schemes {
        let k = &s["largest_stable_k"];
        assert!(
            k.is_null() || ks.contains(&k.as_u64().unwrap()),
            "{scene}: {s}"
        );
    }
    let gs = schemes
        .iter()
        .find(|s| s["scheme"] == "gauss-seidel")
        .unwrap();
    assert!(gs["largest_stable_k"].as_u64().is_some(), "{gs}");
    let md = std::fs::read_to_string(base.with_extension("md")).unwrap();
    for scheme in SCHEMES {
        assert!(
            md.contains(&format!("| {scheme} |")),
            "{scheme} not in the table"
        );
    }
    let _ = std::fs::remove_dir_all(Path::new(&dir));
    r
}

#[test]
fn coupled_small_rows_for_every_scheme_and_a_zero_error_reference() {
    curve(
        "coupled_small",
        "200",
        "1,2,5",
        &[
            "injection_pressure",
            "injected_volume",
            "wetted_length",
            "broken_joints",
        ],
    );
}

#[test]
fn kgd_scene_is_measured_by_length_aperture_and_pressure() {
    let r = curve("kgd_toughness", "600", "1,20", &["L", "w0", "p0"]);
    let gs1 = &r["rows"][0]["metrics"];
    // The notch (0.0625 m) is open and pressurised at the reference's end.
    assert!(gs1["L"].as_f64().unwrap() >= 0.06, "{gs1}");
    assert!(gs1["w0"].as_f64().unwrap() > 0.0, "{gs1}");
}

#[test]
fn scene_options_belong_to_the_curve_only() {
    let out = fdem(&["bench", "fmu-overhead", "--steps", "10"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("coupling-curve"), "{err}");
}

#[test]
fn schemes_option_sweeps_only_those() {
    let dir = tmp("curve-schemes");
    let path = root().join("scenes/coupled_small.toml");
    let out = fdem(&[
        "bench",
        "coupling-curve",
        "--scene",
        path.to_str().unwrap(),
        "--steps",
        "100",
        "--windows",
        "1,5",
        "--schemes",
        "jacobi,implicit+iqn-ils",
        "--out",
        dir.to_str().unwrap(),
        "--json",
    ]);
    let r = json(ok(&out));
    let schemes: std::collections::BTreeSet<String> = r["rows"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["params"]["scheme"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(
        schemes.into_iter().collect::<Vec<_>>(),
        ["implicit+iqn-ils", "jacobi"]
    );
    let bad = fdem(&["bench", "coupling-curve", "--schemes", "explicit"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("unknown scheme"));
}
