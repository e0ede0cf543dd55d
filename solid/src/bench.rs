//! `fdem bench solid`.
pub fn cases() -> Vec<fdem_scene::report::Case> {
    vec![]
}
