//! Scene parsing: every shipped scene loads; every file of the bad corpus is rejected with the
//! message its first line (`# expect: ...`) states.

use std::path::Path;

#[test]
fn shipped_scenes_parse() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let loaded = fdem_scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            let text = std::fs::read_to_string(&path).unwrap();
            assert!(
                text.starts_with("# "),
                "{}: scenes start with a header comment",
                path.display()
            );
            assert!(loaded.scene.domain.width > 0.0);
            n += 1;
        }
    }
    assert!(n >= 8, "expected the shipped scenes, found {n}");
}

/// The bad-input corpus `tests/bad/` (docs/reliability.md): every case is a scene file whose
/// first line is `# expect: <substring>` (or, for files that cannot carry a comment — empty,
/// binary — a `<name>.expect` file beside it). Meshes the cases refer to live in `tests/bad/msh/`.
fn bad_cases() -> Vec<(std::path::PathBuf, String)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file() && p.extension().is_none_or(|e| e != "expect"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|path| {
            let sidecar = path.with_file_name(format!(
                "{}.expect",
                path.file_name().unwrap().to_string_lossy()
            ));
            let expect = if sidecar.is_file() {
                std::fs::read_to_string(&sidecar)
                    .unwrap()
                    .trim()
                    .to_string()
            } else {
                let bytes = std::fs::read(&path).unwrap();
                String::from_utf8_lossy(&bytes)
                    .lines()
                    .next()
                    .and_then(|l| l.strip_prefix("# expect: "))
                    .unwrap_or_else(|| panic!("{}: no expect line or .expect file", path.display()))
                    .to_string()
            };
            (path, expect)
        })
        .collect()
}

/// What `fdem check` does short of printing: load, build the model, check the mesh quality.
fn check(path: &Path) -> Result<(), String> {
    let model = fdem_scene::Model::load(path).map_err(|e| e.to_string())?;
    let q = fdem_scene::Quality::of(&model.mesh, model.scene.scene.mesh.min_angle);
    if q.min_area <= 0.0 {
        return Err(format!("{}: degenerate triangle", path.display()));
    }
    Ok(())
}

#[test]
fn bad_scenes_give_one_clear_message() {
    let cases = bad_cases();
    assert!(cases.len() >= 30, "the corpus has {} cases", cases.len());
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad");
    let mut failures = vec![];
    for (path, expect) in cases {
        let result = std::panic::catch_unwind(|| check(&path));
        let err = match result {
            Err(_) => {
                failures.push(format!("{}: panicked", path.display()));
                continue;
            }
            Ok(Ok(())) => {
                failures.push(format!(
                    "{}: accepted, expected an error containing {expect:?}",
                    path.display()
                ));
                continue;
            }
            Ok(Err(e)) => e,
        };
        // The message names the scene, or the mesh file the scene refers to.
        let names_file = err.starts_with(&path.display().to_string())
            || err.starts_with(&dir.join("msh").display().to_string());
        if !names_file || !err.contains(&expect) || err.lines().count() != 1 {
            failures.push(format!(
                "{}:\n  got      {err:?}\n  expected {expect:?} (one line, naming the file)",
                path.display()
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn defaults_are_documented_values() {
    let s = fdem_scene::parse("mem.toml", "[domain]\nwidth = 2.0\nheight = 1.0\n".into())
        .unwrap()
        .scene;
    assert_eq!(s.mesh.min_angle, 25.0);
    assert_eq!(s.mesh.grading, 0.3);
    assert_eq!(s.mesh_size(), 0.1);
    assert_eq!(s.contact.mode, fdem_scene::scene::ContactMode::Joints);
    assert_eq!(s.coupling.sync_steps, 10);
    assert!(s.fluid.is_none() && s.solid.is_none() && s.joints.is_none());
}

#[test]
fn every_scene_field_is_documented() {
    let doc =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/scene.md"))
            .unwrap();
    let src = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("src/scene.rs"))
        .unwrap();
    // Every `pub name:` field of the schema appears as `name` (or its serde rename) in the doc.
    let mut rename = None;
    for line in src.lines().map(str::trim) {
        if let Some(r) = line.strip_prefix("#[serde(rename = \"") {
            rename = r.split('"').next().map(str::to_string);
            continue;
        }
        if let Some(rest) = line.strip_prefix("pub ") {
            if let Some((name, _)) = rest.split_once(':') {
                if !name.contains(' ') && !name.contains('(') {
                    let key = rename.take().unwrap_or(name.to_string());
                    let documented = [
                        format!("`{key}`"),
                        format!("[{key}]"),
                        format!("[[{key}]]"),
                        format!("[domain.{key}]]"),
                    ]
                    .iter()
                    .any(|k| doc.contains(k.as_str()));
                    assert!(documented, "docs/scene.md does not document `{key}`");
                }
            }
        }
        if !line.starts_with("#[") && !line.starts_with("///") {
            rename = None;
        }
    }
}
