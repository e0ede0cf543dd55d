//! Contact mode "full" (issue 5): the four verification cases run as tests. Tolerances are
//! those of the cases (stated in scenes/contact_*.toml), except where noted.

use fdem_solid::verify::{contact, test_options};

fn error(report: &fdem_scene::report::Report, row: usize, key: &str) -> f64 {
    report.rows[row].errors.as_ref().unwrap()[key]
        .as_f64()
        .unwrap()
}

#[test]
fn block_resting_on_a_block_reaches_the_predicted_overlap() {
    let r = contact::run_rest(&test_options(2)).unwrap();
    assert!(r.passed, "{}", serde_json::to_string(&r).unwrap());
    assert!(error(&r, 0, "overlap_rel") <= 0.02);
    assert!(error(&r, 0, "max_overlap_over_static") <= 2.0);
}

#[test]
fn head_on_impact_conserves_momentum_and_energy() {
    let r = contact::run_impact(&test_options(2)).unwrap();
    assert!(r.passed, "{}", serde_json::to_string(&r).unwrap());
    assert!(error(&r, 0, "momentum_rel") <= 1e-12);
    assert!(error(&r, 0, "energy_rel") <= 0.02);
}

#[test]
fn block_on_a_tilted_plane_sticks_below_phi_and_slides_above() {
    let r = contact::run_slide(&test_options(2)).unwrap();
    // θ = φ − 3°: sticks.
    assert!(
        error(&r, 0, "final_speed_m_per_s") <= 1e-3,
        "{}",
        serde_json::to_string(&r).unwrap()
    );
    // θ = φ + 3°: slides; μ from the block's momentum balance within 2% of tan φ (the issue's
    // target), and at the end every touching pair slides.
    assert!(
        r.passed && error(&r, 1, "mu_rel") <= 0.02,
        "{}",
        serde_json::to_string(&r).unwrap()
    );
    let params = &r.rows[1].params;
    assert_eq!(
        params["sliding_pairs_at_end"], params["touching_pairs_at_end"],
        "{params:?}"
    );
}

#[test]
fn falling_fragment_is_caught() {
    let r = contact::run_fragment(&test_options(2)).unwrap();
    assert!(r.passed, "{}", serde_json::to_string(&r).unwrap());
}

#[test]
fn contact_runs_are_bit_identical_with_1_and_2_threads() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenes");
    let model = fdem_scene::Model::load(root.join("contact_impact.toml")).unwrap();
    let run = |threads: usize| {
        let mut s = fdem_solid::SolidSolver::new(&model).unwrap();
        s.set_threads(threads).unwrap();
        s.advance(400).unwrap();
        s.positions()
    };
    let (a, b) = (run(1), run(2));
    assert!(a
        .iter()
        .zip(&b)
        .all(|(p, q)| p[0].to_bits() == q[0].to_bits() && p[1].to_bits() == q[1].to_bits()));
}
