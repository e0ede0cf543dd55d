//! `fdem check` on every case of the bad-input corpus `tests/bad/` (docs/reliability.md): exit
//! code 2 (an error, not 101 = a panic), one `error: ` line on stderr naming the file and
//! containing the case's expected message (its first line `# expect: ...`, or `<name>.expect`).

use std::path::{Path, PathBuf};
use std::process::Command;

fn cases() -> Vec<(PathBuf, String)> {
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
            let sidecar = PathBuf::from(format!("{}.expect", path.display()));
            let expect = if sidecar.is_file() {
                std::fs::read_to_string(&sidecar)
                    .unwrap()
                    .trim()
                    .to_string()
            } else {
                String::from_utf8_lossy(&std::fs::read(&path).unwrap())
                    .lines()
                    .next()
                    .and_then(|l| l.strip_prefix("# expect: "))
                    .unwrap_or_else(|| panic!("{}: no expect line", path.display()))
                    .to_string()
            };
            (path, expect)
        })
        .collect()
}

#[test]
fn fdem_check_refuses_every_bad_input_with_one_clear_error() {
    let cases = cases();
    assert!(cases.len() >= 30, "the corpus has {} cases", cases.len());
    let mut failures = vec![];
    for (path, expect) in &cases {
        let out = Command::new(env!("CARGO_BIN_EXE_fdem"))
            .arg("check")
            .arg(path)
            // A limit far above any case, so the memory case does not depend on the machine.
            .env_remove("FDEM_MAX_MEMORY")
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        let code = out.status.code();
        let lines: Vec<&str> = stderr.lines().collect();
        let ok = code == Some(2)
            && lines.len() == 1
            && lines[0].starts_with("error: ")
            && lines[0].contains(expect.as_str())
            && lines[0].contains("tests/bad/");
        if !ok {
            failures.push(format!(
                "{}: exit {code:?}, stderr {stderr:?}; expected exit 2 and one line containing {expect:?}",
                path.display()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

#[test]
fn max_memory_flag_refuses_a_scene_up_front() {
    let dir = std::env::temp_dir().join(format!("fdem-maxmem-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("fine.toml");
    // About 9e5 triangles at 2 mm: under mesh.max_triangles, over a 1 GB limit.
    std::fs::write(
        &scene,
        "[domain]\nwidth = 1.0\nheight = 1.0\n[mesh]\nsize = 0.002\n",
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_fdem"))
        .args(["--max-memory", "1", "check"])
        .arg(&scene)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("fine.toml")
            && stderr.contains("mesh.size")
            && stderr.contains("more than the 1.0 GB allowed by --max-memory"),
        "{stderr}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
