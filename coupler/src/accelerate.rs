//! Accelerations of the implicit coupling's fixed-point iteration on the pressure
//! (DESIGN §7): P = H(P), where H runs the solid with P and the fluid with the solid's new
//! apertures over one window. Each iteration gives H(P_k); the acceleration proposes P_{k+1}.
//!
//! - constant under-relaxation: P_{k+1} = P_k + ω r_k, r_k = H(P_k) − P_k;
//! - Aitken's dynamic relaxation: ω_k = −ω_{k−1} r_{k−1}·(r_k − r_{k−1}) / |r_k − r_{k−1}|²;
//! - IQN-ILS (Degroote et al. 2009): with the differences of residuals V and of outputs W
//!   (this window's iterations first, then those kept from up to `reuse` past windows),
//!   solve min |V α + r_k| by a QR factorisation and set P_{k+1} = H(P_k) + W α. Columns that
//!   are (nearly) linearly dependent are filtered out of the QR (|R_ii| < ε |R|), which keeps
//!   the least-squares problem well conditioned when windows are reused.
//!
//! When an IQN-ILS residual grows from one iteration to the next, the secant model no longer
//! describes H (a joint broke inside the window, or the reused columns belong to a network
//! that has changed since): all columns are dropped and the iteration goes on from a
//! relaxation step (a restart, counted in `resets`); after two restarts in one window Aitken
//! relaxation finishes that window.
//!
//! Every proposal is bounded to 0 ≤ P ≤ 2 max H (gauge pressure of a fluid that cannot pull,
//! and at most twice the largest pressure the fluid answered with in this window: a guess
//! extrapolated far above every physical response over-opens and breaks the solid), and a node
//! the fluid answered dry is bisected inside its bracket (crate::bracket): secants through a
//! dry answer say nothing about the wet side where the fixed point lies.

use crate::bracket::Brackets;
use fdem_scene::scene::Acceleration;

/// Filtering threshold of the QR (relative to the largest |R_ii|).
const QR_EPS: f64 = 1e-10;

/// State of the acceleration across iterations and windows.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Accelerator {
    kind: Acceleration,
    omega0: f64,
    reuse: usize,
    omega: f64,
    last_r: Option<Vec<f64>>,
    last_h: Option<Vec<f64>>,
    /// Difference columns of this window (newest last).
    v: Vec<Vec<f64>>,
    w: Vec<Vec<f64>>,
    /// Columns kept from past windows (newest window first).
    past: Vec<(Vec<Vec<f64>>, Vec<Vec<f64>>)>,
    /// Twice the largest pressure the fluid answered with in this window, Pa.
    cap: f64,
    /// IQN-ILS restarts (columns dropped because the residual grew), over the whole run.
    #[serde(default)]
    pub resets: u64,
    /// Restarts in the current window.
    #[serde(default)]
    window_resets: u32,
    /// Per-node brackets of this window's fixed point where the fluid answered dry.
    #[serde(default)]
    pub brackets: Brackets,
}

impl Accelerator {
    pub fn new(kind: Acceleration, relaxation: f64, reuse: usize) -> Accelerator {
        Accelerator {
            kind,
            omega0: relaxation,
            reuse,
            omega: relaxation,
            last_r: None,
            last_h: None,
            v: vec![],
            w: vec![],
            past: vec![],
            cap: 0.0,
            resets: 0,
            window_resets: 0,
            brackets: Brackets::default(),
        }
    }

    pub fn kind(&self) -> Acceleration {
        self.kind
    }

    /// Forgets this window's secant pairs (a window run again shorter: they are not reused).
    /// Restarts and reused columns dropped during the longer attempt stay dropped.
    pub fn drop_window(&mut self) {
        self.v.clear();
        self.w.clear();
    }

    /// Starts a window (keeps IQN-ILS columns of the last one for reuse).
    pub fn start_window(&mut self) {
        if !self.v.is_empty() && self.reuse > 0 {
            let v = std::mem::take(&mut self.v);
            let w = std::mem::take(&mut self.w);
            self.past.insert(0, (v, w));
            self.past.truncate(self.reuse);
        }
        self.v.clear();
        self.w.clear();
        self.last_r = None;
        self.last_h = None;
        self.omega = self.omega0;
        self.cap = 0.0;
        self.window_resets = 0;
        self.brackets.clear();
    }

    /// Aitken's step: ω from the last two residuals and the step actually taken between
    /// them, ω_k = −s·(r_k − r_{k−1}) / |r_k − r_{k−1}|² with s = P_k − P_{k−1} (= ω_{k−1} r_{k−1}
    /// unless a bound or a bracket changed the last proposal), then relaxation.
    fn aitken(&mut self, p: &[f64], r: &[f64]) -> Vec<f64> {
        if let (Some(r0), Some(h0)) = (&self.last_r, &self.last_h) {
            let (mut num, mut den) = (0.0, 0.0);
            for (((a, b), h), x) in r.iter().zip(r0).zip(h0).zip(p) {
                let d = a - b;
                num += (x - (h - b)) * d;
                den += d * d;
            }
            if den > 0.0 {
                self.omega = (-num / den).clamp(-2.0, 2.0);
            }
        }
        relax(p, r, self.omega)
    }

    /// The next input given the current input `p` and output `h` = H(p).
    pub fn propose(&mut self, p: &[f64], h: &[f64]) -> Vec<f64> {
        let r: Vec<f64> = h.iter().zip(p).map(|(a, b)| a - b).collect();
        let mut next = match self.kind {
            Acceleration::Constant => relax(p, &r, self.omega0),
            Acceleration::Aitken => self.aitken(p, &r),
            // After a second restart in one window the quasi-Newton model keeps failing here
            // (a joint breaks at every other guess): Aitken finishes the window.
            Acceleration::IqnIls if self.window_resets >= 2 => self.aitken(p, &r),
            Acceleration::IqnIls => {
                if self
                    .last_r
                    .as_ref()
                    .is_some_and(|r0| dot(&r, &r) > dot(r0, r0))
                {
                    // The residual grew: the secant model no longer describes H (a joint broke
                    // in this window, or reused columns are stale). Drop every column and
                    // start again from a relaxation step.
                    self.v.clear();
                    self.w.clear();
                    self.past.clear();
                    self.resets += 1;
                    self.window_resets += 1;
                } else if let (Some(r0), Some(h0)) = (&self.last_r, &self.last_h) {
                    self.v.push(r.iter().zip(r0).map(|(a, b)| a - b).collect());
                    self.w.push(h.iter().zip(h0).map(|(a, b)| a - b).collect());
                }
                match self.least_squares(&r) {
                    Some(alpha) => {
                        let cols = self.columns();
                        let mut x = h.to_vec();
                        for (a, (_, w)) in alpha.iter().zip(cols) {
                            for (xi, wi) in x.iter_mut().zip(w) {
                                *xi += a * wi;
                            }
                        }
                        x
                    }
                    None => relax(p, &r, self.omega0),
                }
            }
        };
        self.brackets.safeguard(p, h, &mut next);
        self.cap = h.iter().fold(self.cap, |m, &x| m.max(2.0 * x));
        let cap = self.cap;
        let mut next: Vec<f64> = next.into_iter().map(|x| x.clamp(0.0, cap)).collect();
        if next == p && r.iter().any(|&x| x != 0.0) {
            // The bounds (or a quasi-Newton step from stale columns) gave back the same guess:
            // it would repeat forever. Relax towards the output instead.
            next = relax(p, &r, self.omega0)
                .into_iter()
                .map(|x| x.clamp(0.0, cap))
                .collect();
        }
        self.last_r = Some(r);
        self.last_h = Some(h.to_vec());
        next
    }

    /// (V column, W column) pairs: this window's newest first, then past windows'.
    fn columns(&self) -> Vec<(&Vec<f64>, &Vec<f64>)> {
        let mut c: Vec<(&Vec<f64>, &Vec<f64>)> = self.v.iter().zip(&self.w).rev().collect();
        for (v, w) in &self.past {
            c.extend(v.iter().zip(w).rev());
        }
        c
    }

    /// α minimising |V α + r| over the filtered columns (0 for dropped ones); `None` without
    /// usable columns.
    fn least_squares(&self, r: &[f64]) -> Option<Vec<f64>> {
        let cols = self.columns();
        if cols.is_empty() {
            return None;
        }
        // Modified Gram–Schmidt with filtering: Q (kept columns), R (upper triangular).
        let mut q: Vec<Vec<f64>> = vec![];
        let mut rmat: Vec<Vec<f64>> = vec![]; // rmat[j] = column j of R over kept rows
        let mut kept: Vec<usize> = vec![];
        let mut rmax = 0.0f64;
        for (j, (v, _)) in cols.iter().enumerate() {
            let mut u = (*v).clone();
            let mut col = vec![0.0; q.len()];
            for (i, qi) in q.iter().enumerate() {
                let d = dot(qi, &u);
                col[i] = d;
                for (a, b) in u.iter_mut().zip(qi) {
                    *a -= d * b;
                }
            }
            let norm = dot(&u, &u).sqrt();
            rmax = rmax.max(norm);
            if norm <= QR_EPS * rmax || norm == 0.0 {
                continue;
            }
            for a in u.iter_mut() {
                *a /= norm;
            }
            col.push(norm);
            q.push(u);
            rmat.push(col);
            kept.push(j);
        }
        if kept.is_empty() {
            return None;
        }
        // R β = −Qᵀ r, back substitution.
        let m = kept.len();
        let rhs: Vec<f64> = q.iter().map(|qi| -dot(qi, r)).collect();
        let mut beta = vec![0.0; m];
        for i in (0..m).rev() {
            let mut s = rhs[i];
            for k in i + 1..m {
                s -= rmat[k][i] * beta[k];
            }
            beta[i] = s / rmat[i][i];
        }
        let mut alpha = vec![0.0; cols.len()];
        for (b, &j) in beta.iter().zip(&kept) {
            alpha[j] = *b;
        }
        Some(alpha)
    }
}

fn relax(p: &[f64], r: &[f64], omega: f64) -> Vec<f64> {
    p.iter().zip(r).map(|(a, b)| a + omega * b).collect()
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Relative residual |H(p) − p| / max(|H(p)|, |p|) (0 when both vanish). The larger norm
/// keeps it finite (≤ 1 for p, H ≥ 0) when the fluid answers a guess with no pressure at all —
/// a fracture opened by the guess beyond what the fluid fills.
pub fn residual(p: &[f64], h: &[f64]) -> f64 {
    let (mut num, mut hh, mut pp) = (0.0, 0.0, 0.0);
    for (a, b) in h.iter().zip(p) {
        num += (a - b) * (a - b);
        hh += a * a;
        pp += b * b;
    }
    let den: f64 = hh.max(pp);
    if num == 0.0 {
        0.0
    } else {
        (num / den.max(f64::MIN_POSITIVE)).sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A linear contraction H(p) = A p + b with a known fixed point.
    fn h(p: &[f64]) -> Vec<f64> {
        vec![
            0.5 * p[0] + 0.2 * p[1] + 1.0,
            0.1 * p[0] + 0.6 * p[1] + 2.0,
            0.1 * p[2] + 3.0,
        ]
    }

    /// One window of fixed-point iteration on `h` from `p`: (iterations, the last input);
    /// `max` iterations when it did not converge to 1e-12.
    fn solve(
        acc: &mut Accelerator,
        h: &dyn Fn(&[f64]) -> Vec<f64>,
        mut p: Vec<f64>,
        max: usize,
    ) -> (usize, Vec<f64>) {
        acc.start_window();
        for k in 0..max {
            let out = h(&p);
            if residual(&p, &out) < 1e-12 {
                return (k, p);
            }
            p = acc.propose(&p, &out);
        }
        (max, p)
    }

    fn iterate(kind: Acceleration) -> (usize, Vec<f64>) {
        solve(&mut Accelerator::new(kind, 0.3, 0), &h, vec![0.0; 3], 2000)
    }

    #[test]
    fn every_acceleration_finds_the_fixed_point_and_iqn_is_fastest() {
        // Fixed point of p = A p + b: solve (I − A) p = b by hand.
        // [0.5 −0.2; −0.1 0.4] [x y] = [1 2] → det = 0.18, x = (0.4·1 + 0.2·2)/0.18,
        // y = (0.5·2 + 0.1·1)/0.18; z = 3/0.9.
        let exact = [0.8 / 0.18, 1.1 / 0.18, 3.0 / 0.9];
        let mut counts = vec![];
        for kind in [
            Acceleration::Constant,
            Acceleration::Aitken,
            Acceleration::IqnIls,
        ] {
            let (k, p) = iterate(kind);
            assert!(k < 2000, "{kind:?} did not converge");
            for (a, b) in p.iter().zip(exact) {
                assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{kind:?}: {p:?}");
            }
            counts.push(k);
        }
        // IQN-ILS on a 3-dimensional linear map converges in at most n + 1 secant steps.
        assert!(counts[2] <= 5, "IQN-ILS took {} iterations", counts[2]);
        assert!(counts[2] < counts[0] && counts[1] < counts[0], "{counts:?}");
    }

    #[test]
    fn iqn_ils_restarts_when_reused_columns_belong_to_another_map() {
        // Window 1 converges on H₁(p) = 0.9 p + 1; window 2 iterates H₂(p) = −0.9 p + 10
        // (a network that changed between the windows). The reused columns describe H₁, the
        // first quasi-Newton step from them makes the residual grow, the columns are dropped,
        // and the iteration still reaches H₂'s fixed point 10/1.9.
        let h1 = |p: &[f64]| p.iter().map(|x| 0.9 * x + 1.0).collect::<Vec<_>>();
        let h2 = |p: &[f64]| p.iter().map(|x| -0.9 * x + 10.0).collect::<Vec<_>>();
        let mut acc = Accelerator::new(Acceleration::IqnIls, 0.5, 4);
        let (k1, p1) = solve(&mut acc, &h1, vec![0.0; 2], 100);
        assert!(
            k1 < 100 && (p1[0] - 10.0).abs() < 1e-9,
            "window 1: {k1}, {p1:?}"
        );
        assert_eq!(acc.resets, 0);
        let (k2, p2) = solve(&mut acc, &h2, vec![p1[0]; 2], 100);
        assert!(k2 < 100, "window 2 did not converge: {p2:?}");
        assert!((p2[0] - 10.0 / 1.9).abs() < 1e-9, "{p2:?}");
        assert!(acc.resets >= 1, "no restart");
    }

    #[test]
    fn iqn_ils_hands_the_window_to_aitken_after_two_restarts() {
        // Residuals 1, 2, 4 (two growths: two restarts), then 3.5: the next step is Aitken's,
        // ω = −s (r − r₀) / (r − r₀)² = −1 · (−0.5) / 0.25 = 2 → 3 + 2 · 3.5 = 10, and no
        // quasi-Newton column is kept.
        let mut acc = Accelerator::new(Acceleration::IqnIls, 0.5, 0);
        acc.start_window();
        for (p, h) in [(0.0, 1.0), (1.0, 3.0), (2.0, 6.0)] {
            acc.propose(&[p], &[h]);
        }
        assert_eq!(acc.resets, 2);
        assert_eq!(acc.propose(&[3.0], &[6.5]), vec![10.0]);
        assert!(acc.v.is_empty());
        // A new window starts with the quasi-Newton model again.
        acc.start_window();
        assert_eq!(acc.window_resets, 0);
    }

    #[test]
    fn every_acceleration_converges_on_a_stiff_node_that_answers_dry() {
        // A stiff fluid in a thin fracture: node 0 answers H = max(0, 400 − 20 p₀ + p₁), steep
        // and wet just below its fixed point, dry just above; node 1 is a mild neighbour. With
        // the brackets Aitken takes 23 iterations and IQN-ILS 8; without them (the safeguard
        // disabled, measured) 38 and 50.
        let h = |p: &[f64]| {
            vec![
                (400.0 - 20.0 * p[0] + p[1]).max(0.0),
                0.5 * p[1] + 0.05 * p[0] + 10.0,
            ]
        };
        for kind in [Acceleration::Aitken, Acceleration::IqnIls] {
            let mut acc = Accelerator::new(kind, 0.5, 0);
            let (k, p) = solve(&mut acc, &h, vec![0.0, 0.0], 200);
            let out = h(&p);
            assert!(k < 30, "{kind:?}: {k} iterations, p = {p:?}");
            assert!(acc.brackets.replaced > 0, "{kind:?}: no bisection");
            assert!(residual(&p, &out) < 1e-12, "{kind:?}: {p:?}");
        }
    }

    #[test]
    fn proposals_are_bounded_to_non_negative_pressure() {
        let mut acc = Accelerator::new(Acceleration::Constant, 1.0, 0);
        acc.start_window();
        let next = acc.propose(&[1.0, 1.0], &[-5.0, 2.0]);
        assert_eq!(next, vec![0.0, 2.0]);
    }
}
