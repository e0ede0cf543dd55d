//! One step of contact forces: normal potential forces plus friction, scattered to nodes.

use crate::potential::{barycentric, pair_force, PairForce};
use crate::{ContactLaw, Detector, FrictionState};
use rayon::prelude::*;

/// What one evaluation found.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactStats {
    /// Candidate pairs examined.
    pub candidates: usize,
    /// Pairs that overlap.
    pub touching: usize,
    /// Pairs sliding (friction at the Coulomb limit).
    pub sliding: usize,
}

/// Barycentric weights of `p` in the triangle with corners `t`.
fn weights(t: [[f64; 2]; 3], p: [f64; 2]) -> [f64; 3] {
    let area2 =
        (t[1][0] - t[0][0]) * (t[2][1] - t[0][1]) - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]);
    barycentric(&t, area2, p)
}

/// Adds the contact forces of every candidate pair of `detector` to `forces` (N per unit
/// thickness). `x`, `v`: node positions (m) and velocities (m/s); `dt`: the step (s) over which
/// slip accumulates. `friction` must be aligned with `detector.pairs` (see
/// [`FrictionState::realign`]). Pairs are evaluated in parallel and scattered in pair order, so
/// the result does not depend on the thread count.
#[allow(clippy::too_many_arguments)]
pub fn contact_forces(
    x: &[[f64; 2]],
    v: &[[f64; 2]],
    dt: f64,
    triangles: &[[u32; 3]],
    detector: &Detector,
    friction: &mut FrictionState,
    law: &ContactLaw,
    forces: &mut [[f64; 2]],
) -> ContactStats {
    debug_assert_eq!(friction.pairs.len(), detector.pairs.len());
    // Only touching pairs produce a result; rayon's collect keeps them in pair order.
    let results: Vec<(PairForce, bool)> = detector
        .pairs
        .par_iter()
        .zip(friction.slip.par_iter_mut())
        .filter_map(|(&[a, b], slip)| {
            let (ta, tb) = (triangles[a as usize], triangles[b as usize]);
            // A pair that does not overlap this step keeps its slip while it stays a candidate
            // (within the buffer): penalty contact chatters at overlaps of ~1e-10 m, and
            // forgetting the slip at every chatter would let a sticking block creep.
            let mut pf = pair_force(x, ta, tb, law.penalty)?;
            let mut sliding = false;
            let n_mag = pf.on_a[0].hypot(pf.on_a[1]);
            if law.friction > 0.0 && law.shear_stiffness > 0.0 && n_mag > 0.0 {
                let nn = [pf.on_a[0] / n_mag, pf.on_a[1] / n_mag];
                let (wa, wb) = (
                    weights(ta.map(|i| x[i as usize]), pf.point),
                    weights(tb.map(|i| x[i as usize]), pf.point),
                );
                let vel = |t: [u32; 3], w: [f64; 3]| {
                    let mut s = [0.0; 2];
                    for k in 0..3 {
                        s[0] += w[k] * v[t[k] as usize][0];
                        s[1] += w[k] * v[t[k] as usize][1];
                    }
                    s
                };
                let (va, vb) = (vel(ta, wa), vel(tb, wb));
                let rel = [va[0] - vb[0], va[1] - vb[1]];
                let tangent = [-nn[1], nn[0]];
                // Mobilisation m ∈ [−1, 1] along the current tangent: the friction is m μ |N|.
                // It grows by k_t Δs / (μ |N|) with the tangential slip Δs of the step, so that
                // a sliding pair delivers exactly μ|N| even while |N| fluctuates.
                let cap = law.friction * n_mag;
                let m0 = slip[0] * tangent[0] + slip[1] * tangent[1];
                let ds = dt * (rel[0] * tangent[0] + rel[1] * tangent[1]);
                let mut m = m0 + law.shear_stiffness * ds / cap;
                if m.abs() > 1.0 {
                    m = m.signum();
                    sliding = true;
                }
                *slip = [m * tangent[0], m * tangent[1]];
                let ft = [-cap * slip[0], -cap * slip[1]];
                for k in 0..3 {
                    pf.f[k][0] += wa[k] * ft[0];
                    pf.f[k][1] += wa[k] * ft[1];
                    pf.f[3 + k][0] -= wb[k] * ft[0];
                    pf.f[3 + k][1] -= wb[k] * ft[1];
                }
            }
            Some((pf, sliding))
        })
        .collect();
    let mut stats = ContactStats {
        candidates: detector.pairs.len(),
        ..Default::default()
    };
    for (pf, sliding) in results {
        stats.touching += 1;
        stats.sliding += sliding as usize;
        for k in 0..6 {
            let f = &mut forces[pf.nodes[k] as usize];
            f[0] += pf.f[k][0];
            f[1] += pf.f[k][1];
        }
    }
    stats
}
