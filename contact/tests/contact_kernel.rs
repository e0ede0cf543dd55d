//! Contact detection and forces against brute force and hand-derived values.

use fdem_contact::nbs::brute_force_pairs;
use fdem_contact::{contact_forces, pair_force, ContactLaw, Detector, FrictionState};

/// A small deterministic pseudo-random generator (xorshift), so the test needs no crate.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Loose triangles of varied sizes scattered over a 10 × 10 region.
fn soup(n: usize, seed: u64) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let mut r = Rng(seed);
    let mut x = vec![];
    let mut t = vec![];
    for i in 0..n {
        let c = [10.0 * r.next(), 10.0 * r.next()];
        let s = 0.05 + 0.2 * r.next();
        let a = std::f64::consts::TAU * r.next();
        for k in 0..3 {
            let ang = a + k as f64 * std::f64::consts::TAU / 3.0;
            x.push([c[0] + s * ang.cos(), c[1] + s * ang.sin()]);
        }
        t.push([3 * i as u32, 3 * i as u32 + 1, 3 * i as u32 + 2]);
    }
    (x, t)
}

#[test]
fn binning_finds_exactly_the_brute_force_pairs() {
    for (n, seed) in [(50, 1), (800, 7), (3000, 42)] {
        let (x, t) = soup(n, seed);
        let active: Vec<u32> = (0..n as u32)
            .filter(|i| !(i + 2).is_multiple_of(5))
            .collect();
        let exclude = |a: u32, b: u32| (a + b).is_multiple_of(11);
        let mut d = Detector::new(0.02);
        assert!(d.update(&x, &t, &active, exclude));
        let reference = brute_force_pairs(&x, &t, &active, 0.02, exclude);
        assert_eq!(d.pairs, reference, "n = {n}");
        // Same positions: no re-detection. A move of 0.4 × buffer: still none; 0.6 ×: re-detect.
        assert!(!d.update(&x, &t, &active, exclude));
        let mut y = x.clone();
        y[0][0] += 0.4 * 0.02;
        assert!(!d.update(&y, &t, &active, exclude));
        y[0][0] += 0.2 * 0.02;
        assert!(d.update(&y, &t, &active, exclude));
        assert_eq!(d.detections, 2);
    }
}

#[test]
fn detection_is_independent_of_thread_count() {
    let (x, t) = soup(5000, 3);
    let active: Vec<u32> = (0..5000).collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut d = Detector::new(0.01);
            d.update(&x, &t, &active, |_, _| false);
            d.pairs
        })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn a_restored_detector_redetects_after_the_same_motion_and_finds_the_same_pairs() {
    let (mut x, t) = soup(800, 5);
    let active: Vec<u32> = (0..800).collect();
    let mut d = Detector::new(0.01);
    assert!(d.update(&x, &t, &active, |_, _| false));
    let mut restored = Detector::new(0.01);
    restored.set_state(&d.state());
    // Less than half the buffer since the detection: neither re-detects.
    x[17][0] += 0.004;
    assert!(!d.update(&x, &t, &active, |_, _| false));
    assert!(!restored.update(&x, &t, &active, |_, _| false));
    // More: both re-detect, with the same result.
    x[17][0] += 0.002;
    assert!(d.update(&x, &t, &active, |_, _| false));
    assert!(restored.update(&x, &t, &active, |_, _| false));
    assert_eq!(d.state(), restored.state());
}

/// Two unit squares, each cut into two triangles, the top one pushed down by `d` into the bottom one.
fn squares(d: f64) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let x = vec![
        [0.0, -1.0],
        [1.0, -1.0],
        [1.0, 0.0],
        [0.0, 0.0],
        [0.0, -d],
        [1.0, -d],
        [1.0, 1.0 - d],
        [0.0, 1.0 - d],
    ];
    let t = vec![[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]];
    (x, t)
}

#[test]
fn flat_overlap_force_matches_the_penalty_prediction() {
    // Each interface triangle (area A = 1/2, interface edge L = 1) sees a potential that rises
    // as 3δ/(2A/L)·... = 3δ per unit depth near its edge, so each role contributes p·d·3L²/(2A)
    // = 3 p d: the total normal force is 6 p d to first order in d.
    let p = 1.0e9;
    for d in [1e-5, 1e-4] {
        let (x, t) = squares(d);
        let mut total = [0.0, 0.0];
        let mut sum = [0.0, 0.0];
        for a in 0..2 {
            for b in 2..4 {
                if let Some(pf) = pair_force(&x, t[a], t[b], p) {
                    total[0] += pf.on_a[0];
                    total[1] += pf.on_a[1];
                    for f in pf.f {
                        sum[0] += f[0];
                        sum[1] += f[1];
                    }
                }
            }
        }
        let expected = 6.0 * p * d;
        // The bottom square is pushed down (−y), by 6 p d within O(d) (tolerance 5 d relative).
        assert!(
            ((-total[1]) - expected).abs() <= 5.0 * d * expected,
            "d = {d}: {total:?} vs {expected}"
        );
        assert!(
            total[0].abs() < 1e-9 * expected,
            "no sideways force: {total:?}"
        );
        assert!(
            sum[0].abs() <= 1e-12 * expected && sum[1].abs() <= 1e-12 * expected,
            "momentum: {sum:?}"
        );
    }
}

#[test]
fn separated_triangles_feel_nothing() {
    let (x, t) = squares(-1e-6);
    for a in 0..2 {
        for b in 2..4 {
            assert!(pair_force(&x, t[a], t[b], 1e9).is_none());
        }
    }
}

#[test]
fn friction_sticks_then_slides_at_the_coulomb_limit() {
    let (x, t) = squares(1e-4);
    let mut det = Detector::new(0.01);
    det.update(&x, &t, &[0, 1, 2, 3], |a, b| (a < 2) == (b < 2));
    let mut state = FrictionState::default();
    state.realign(&det.pairs);
    let law = ContactLaw {
        penalty: 1e9,
        friction: 0.5,
        shear_stiffness: 1e9,
    };
    // The top square moves right at 1 m/s; after a short time the friction on it is −k u, later
    // it saturates at μ N (slip limit μN/k ≈ 3e-4 m, reached after ≈ 300 steps of 1 µs).
    let mut v = vec![[0.0; 2]; 8];
    for n in &mut v[4..] {
        n[0] = 1.0;
    }
    let mut friction_x = vec![];
    for _ in 0..400 {
        let mut f = vec![[0.0; 2]; 8];
        contact_forces(&x, &v, 1e-6, &t, &det, &mut state, &law, &mut f);
        let top: f64 = f[4..].iter().map(|f| f[0]).sum();
        let normal: f64 = f[4..].iter().map(|f| f[1]).sum();
        friction_x.push((top, normal));
        let total: [f64; 2] = f.iter().fold([0.0, 0.0], |s, f| [s[0] + f[0], s[1] + f[1]]);
        assert!(
            total[0].abs() < 1e-6 && total[1].abs() < 1e-6,
            "momentum conserved: {total:?}"
        );
    }
    let (f1, n1) = friction_x[0];
    assert!(
        f1 < 0.0 && f1.abs() < 0.5 * n1,
        "sticking: friction opposes the motion below μN: {f1} vs {n1}"
    );
    let (f_last, n_last) = *friction_x.last().unwrap();
    assert!(
        ((-f_last) - 0.5 * n_last).abs() < 1e-6 * n_last,
        "sliding at μN: {f_last} vs {}",
        0.5 * n_last
    );
}
