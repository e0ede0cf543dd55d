//! Ties the exported signatures to the official FMI 3.0 headers (vendored in `fmu/core/c/`,
//! BSD-2-Clause, see `c/LICENSE.txt`): writes the Rust signatures back as C prototypes after
//! `#include "fmi3Functions.h"` — a C compiler rejects a prototype that conflicts with the
//! header's declaration — adds `_Static_assert`s that every C type has the Rust type's size, and
//! checks that every function type of the header is exported. Needs a C compiler (`cc`).

use std::path::Path;
use std::process::Command;

/// Converts a Rust type of [`crate::types`] (as `stringify!` prints it) to C.
fn c_type(rust: &str) -> String {
    let t: String = rust.split_whitespace().collect::<Vec<_>>().join(" ");
    if let Some(inner) = t
        .strip_prefix("*const")
        .or_else(|| t.strip_prefix("* const"))
    {
        format!("const {}*", c_type(inner.trim()))
    } else if let Some(inner) = t.strip_prefix("*mut").or_else(|| t.strip_prefix("* mut")) {
        format!("{}*", c_type(inner.trim()))
    } else if t == "()" {
        "void".into()
    } else {
        t
    }
}

/// The C translation unit of the check.
pub fn c_source(prototypes: &[(&str, &str, &[(&str, &str)])]) -> String {
    let mut s = String::from("#include <stdbool.h>\n#include \"fmi3Functions.h\"\n\n");
    for (name, size) in crate::types::SIZES {
        s += &format!("_Static_assert(sizeof({name}) == {size}, \"size of {name}\");\n");
    }
    for (name, ret, args) in prototypes {
        let args: Vec<String> = args
            .iter()
            .map(|(a, t)| format!("{} {a}", c_type(t)))
            .collect();
        let args = if args.is_empty() {
            "void".to_string()
        } else {
            args.join(", ")
        };
        s += &format!("{} {name}({args});\n", c_type(ret));
        // And the header's own function type.
        s += &format!("static {name}TYPE* const check_{name} = {name};\n");
    }
    s
}

/// Runs the check; `Err` carries the compiler's output or the missing functions.
pub fn check(prototypes: &[(&str, &str, &[(&str, &str)])]) -> Result<(), String> {
    let headers = Path::new(env!("CARGO_MANIFEST_DIR")).join("c");
    let types = std::fs::read_to_string(headers.join("fmi3FunctionTypes.h"))
        .map_err(|e| format!("fmi3FunctionTypes.h: {e}"))?;
    let mut missing = vec![];
    for word in types.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
        if let Some(f) = word.strip_suffix("TYPE") {
            if f.starts_with("fmi3")
                && !prototypes.iter().any(|p| p.0 == f)
                && !missing.contains(&f)
            {
                missing.push(f);
            }
        }
    }
    if !missing.is_empty() {
        return Err(format!("not exported: {}", missing.join(", ")));
    }
    let dir = std::env::temp_dir().join(format!("fdem-fmu-header-check-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let c = dir.join("check.c");
    std::fs::write(&c, c_source(prototypes)).map_err(|e| e.to_string())?;
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let out = Command::new(&cc)
        .args([
            "-std=c11",
            "-Wall",
            "-Werror",
            "-Wno-unused-const-variable",
            "-fsyntax-only",
        ])
        .arg("-I")
        .arg(&headers)
        .arg(&c)
        .output()
        .map_err(|e| format!("{cc}: {e} (the header check needs a C compiler)"))?;
    let _ = std::fs::remove_dir_all(&dir);
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "the exported signatures do not match the FMI 3.0 headers:\n{}",
            String::from_utf8_lossy(&out.stderr)
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rust_types_become_c_types() {
        assert_eq!(
            c_type("*const fmi3ValueReference"),
            "const fmi3ValueReference*"
        );
        assert_eq!(c_type("* mut fmi3FMUState"), "fmi3FMUState*");
        assert_eq!(c_type("()"), "void");
    }

    #[test]
    fn a_wrong_signature_is_rejected() {
        let bad: &[(&str, &str, &[(&str, &str)])] = &[(
            "fmi3Terminate",
            "fmi3Status",
            &[("instance", "fmi3Float64")],
        )];
        let src = c_source(bad);
        let dir = std::env::temp_dir().join(format!("fdem-fmu-bad-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("bad.c"), src).unwrap();
        let out = Command::new("cc")
            .args(["-std=c11", "-fsyntax-only", "-I"])
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("c"))
            .arg(dir.join("bad.c"))
            .output()
            .unwrap();
        let _ = std::fs::remove_dir_all(&dir);
        assert!(
            !out.status.success(),
            "a conflicting prototype must not compile"
        );
    }
}
