//! Potential-function contact force between two triangles (Munjiza; paper eqs. 3–4).
//!
//! Each triangle carries a potential φ that is 0 on its boundary and 1 at its centroid: in the
//! sub-triangle (T_k, T_k+1, G) formed by edge k and the centroid G, φ(P) = 3·A(T_k, T_k+1, P)/A.
//! The force on a contactor c from a target t is f_c = −p ∫_{β_c ∩ β_t} grad φ_t dA; by the
//! divergence theorem, and because φ_t = 0 on the target's boundary, this is
//! f_c = −p ∫_{∂β_c ∩ β_t} φ_t n_c dΓ: an integral of the target's potential along the
//! contactor's edges inside the target, pushing along the contactor's inward normal. The target
//! receives the opposite force at the same points (distributed to its nodes by barycentric
//! weights), so momentum is conserved pair by pair. The pair force is the sum of both roles
//! (c on t and t on c). φ is linear on each piece, so the integrals are exact (Simpson).

/// Forces of one contacting pair on its six nodes, N per unit thickness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairForce {
    /// Nodes of triangle a, then of triangle b.
    pub nodes: [u32; 6],
    pub f: [[f64; 2]; 6],
    /// Resultant force on triangle a, N.
    pub on_a: [f64; 2],
    /// Point of application of the resultant (force-weighted), m.
    pub point: [f64; 2],
}

fn sub(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    [a[0] - b[0], a[1] - b[1]]
}
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn lerp(a: [f64; 2], b: [f64; 2], s: f64) -> [f64; 2] {
    [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])]
}

/// Barycentric coordinates of p in triangle t (area2 = twice its signed area).
pub(crate) fn barycentric(t: &[[f64; 2]; 3], area2: f64, p: [f64; 2]) -> [f64; 3] {
    let l0 = cross(sub(t[1], p), sub(t[2], p)) / area2;
    let l1 = cross(sub(t[2], p), sub(t[0], p)) / area2;
    [l0, l1, 1.0 - l0 - l1]
}

/// Accumulates the force the target's potential exerts on the contactor's edges.
/// `fc`, `ft`: node forces of contactor and target; `moment`: Σ f and Σ |f|·x for the point.
fn one_way(
    c: &[[f64; 2]; 3],
    t: &[[f64; 2]; 3],
    penalty: f64,
    fc: &mut [[f64; 2]; 3],
    ft: &mut [[f64; 2]; 3],
    acc: &mut [f64; 3],
) {
    let area2 = cross(sub(t[1], t[0]), sub(t[2], t[0]));
    if area2 <= 0.0 {
        return;
    }
    let g = [
        (t[0][0] + t[1][0] + t[2][0]) / 3.0,
        (t[0][1] + t[1][1] + t[2][1]) / 3.0,
    ];
    for e in 0..3 {
        let (p1, p2) = (c[e], c[(e + 1) % 3]);
        let d = sub(p2, p1);
        let len = d[0].hypot(d[1]);
        if len == 0.0 {
            continue;
        }
        // Outward normal of a counter-clockwise contactor.
        let n = [d[1] / len, -d[0] / len];
        for k in 0..3 {
            let s = [t[k], t[(k + 1) % 3], g];
            // Clip the edge to the sub-triangle: keep cross(s_b − s_a, P − s_a) ≥ 0 on its 3 sides.
            let (mut s0, mut s1) = (0.0f64, 1.0f64);
            for m in 0..3 {
                let (a, b) = (s[m], s[(m + 1) % 3]);
                let g0 = cross(sub(b, a), sub(p1, a));
                let g1 = cross(sub(b, a), sub(p2, a));
                if g0 < 0.0 && g1 < 0.0 {
                    s1 = -1.0;
                    break;
                }
                if g0 < 0.0 {
                    s0 = s0.max(g0 / (g0 - g1));
                } else if g1 < 0.0 {
                    s1 = s1.min(g0 / (g0 - g1));
                }
            }
            if s1 <= s0 {
                continue;
            }
            // φ_t on this piece (linear): φ = 3 A(T_k, T_k+1, P) / A.
            let phi = |q: [f64; 2]| 3.0 * cross(sub(s[1], s[0]), sub(q, s[0])) / area2;
            let (q0, q1) = (lerp(p1, p2, s0), lerp(p1, p2, s1));
            let qm = lerp(q0, q1, 0.5);
            let (f0, f1, fm) = (phi(q0).max(0.0), phi(q1).max(0.0), phi(qm).max(0.0));
            let w = len * (s1 - s0) / 6.0;
            // Magnitude density −p φ along n; integrate φ × (shape function) by Simpson.
            let sm = 0.5 * (s0 + s1);
            let int_phi = w * (f0 + 4.0 * fm + f1);
            let int_phi_s = w * (f0 * s0 + 4.0 * fm * sm + f1 * s1);
            let mag = [int_phi - int_phi_s, int_phi_s];
            for (slot, m) in [e, (e + 1) % 3].into_iter().zip(mag) {
                fc[slot][0] -= penalty * m * n[0];
                fc[slot][1] -= penalty * m * n[1];
            }
            // Reaction on the target at the same points, by its barycentric weights.
            let (b0, b1, bm) = (
                barycentric(t, area2, q0),
                barycentric(t, area2, q1),
                barycentric(t, area2, qm),
            );
            for j in 0..3 {
                let m = w * (f0 * b0[j] + 4.0 * fm * bm[j] + f1 * b1[j]);
                ft[j][0] += penalty * m * n[0];
                ft[j][1] += penalty * m * n[1];
            }
            let total = penalty * int_phi;
            acc[0] += total;
            acc[1] += total * qm[0];
            acc[2] += total * qm[1];
        }
    }
}

/// The contact force between triangles `a` and `b` (node indices into `x`, counter-clockwise),
/// or `None` when they do not overlap. `penalty` p_n in Pa.
pub fn pair_force(x: &[[f64; 2]], a: [u32; 3], b: [u32; 3], penalty: f64) -> Option<PairForce> {
    let ta = a.map(|i| x[i as usize]);
    let tb = b.map(|i| x[i as usize]);
    let bbox = |t: &[[f64; 2]; 3]| {
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for p in t {
            for k in 0..2 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        (lo, hi)
    };
    let ((la, ha), (lb, hb)) = (bbox(&ta), bbox(&tb));
    if la[0] > hb[0] || lb[0] > ha[0] || la[1] > hb[1] || lb[1] > ha[1] {
        return None;
    }
    let mut fa = [[0.0; 2]; 3];
    let mut fb = [[0.0; 2]; 3];
    let mut acc = [0.0; 3];
    one_way(&ta, &tb, penalty, &mut fa, &mut fb, &mut acc);
    one_way(&tb, &ta, penalty, &mut fb, &mut fa, &mut acc);
    if acc[0] == 0.0 {
        return None;
    }
    let on_a = [
        fa[0][0] + fa[1][0] + fa[2][0],
        fa[0][1] + fa[1][1] + fa[2][1],
    ];
    Some(PairForce {
        nodes: [a[0], a[1], a[2], b[0], b[1], b[2]],
        f: [fa[0], fa[1], fa[2], fb[0], fb[1], fb[2]],
        on_a,
        point: [acc[1] / acc[0], acc[2] / acc[0]],
    })
}
