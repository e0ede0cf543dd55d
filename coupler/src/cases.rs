//! The registry of `fdem verify` and `fdem bench` cases, collected from the solver crates.

use fdem_scene::report::Case;

/// Verification cases, in `--list` order.
pub fn verify() -> Vec<Case> {
    let mut cases = Vec::new();
    cases.extend(fdem_fluid::verify_cases());
    cases.extend(fdem_solid::verify_cases());
    cases.extend(crate::kgd::verify_cases());
    cases
}

/// Benchmark cases, in `--list` order.
pub fn bench() -> Vec<Case> {
    let mut cases = Vec::new();
    cases.extend(fdem_fluid::bench_cases());
    cases.extend(fdem_solid::bench_cases());
    cases.extend(fdem_contact::bench_cases());
    cases.extend(crate::bench::cases());
    cases
}
