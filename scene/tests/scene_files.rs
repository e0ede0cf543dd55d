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

#[test]
fn bad_scenes_give_one_clear_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    files.sort();
    assert!(files.len() >= 12);
    for path in files {
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .next()
            .unwrap()
            .strip_prefix("# expect: ")
            .expect("expect line");
        let err = match fdem_scene::load(&path) {
            Ok(_) => panic!(
                "{}: accepted, expected an error containing {expect:?}",
                path.display()
            ),
            Err(e) => e.to_string(),
        };
        assert!(
            err.starts_with(&path.display().to_string()),
            "message must name the file: {err}"
        );
        assert!(
            err.contains(expect),
            "{}:\n  got      {err:?}\n  expected {expect:?}",
            path.display()
        );
        assert_eq!(err.lines().count(), 1, "one line: {err:?}");
    }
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
