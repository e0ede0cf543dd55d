//! The registry of `fdem verify` and `fdem bench` cases, collected from the solver crates.

use fdem_scene::report::Case;

/// Verification cases, in `--list` order.
pub fn verify() -> Vec<Case> {
    let cases = Vec::new();
    cases
}

/// Benchmark cases, in `--list` order.
pub fn bench() -> Vec<Case> {
    let cases = Vec::new();
    cases
}
