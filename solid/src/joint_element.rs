//! The joint elements as a structure of arrays and their force kernel (law in [`crate::joint`]),
//! including the fluid-pressure loading of broken joint faces (paper eqs. 16–18).

use crate::joint::{broken_point, frame, intact_point_k, JointLaw};

/// Joint data, one entry per joint of the discretisation (same index).
#[derive(Debug, Clone, Default)]
pub struct JointElements {
    /// FDEM nodes [a0, a1, b0, b1] (face A = triangle 0, face B = triangle 1).
    pub nodes: Vec<[u32; 4]>,
    /// Initial length h₀, m.
    pub h0: Vec<f64>,
    /// Peak opening o_p = 2 h₀ f_t / p, m.
    pub op: Vec<f64>,
    /// Fluid pressure at the two ends (vertices v0, v1), Pa.
    pub pressure: Vec<[f64; 2]>,
    /// Broken (preset or failed).
    pub broken: Vec<bool>,
    /// Largest damage D reached at each integration point (end 0, middle, end 1).
    pub damage: Vec<[f64; 3]>,
    /// Plastic slip of the friction law of broken joints, m.
    pub slip_pl: Vec<[f64; 3]>,
    /// Plastic slip when the joint broke (preset joints: at the start), m: the mechanical
    /// dilation grows with the plastic slip since then.
    pub slip_break: Vec<[f64; 3]>,
    /// In-situ offsets [opening, slip] added to the measured separation, m: with them the joint
    /// carries the in-situ traction σ₀·n at zero relative displacement (prestress
    /// initialisation); zero otherwise.
    pub offset: Vec<[f64; 2]>,
    /// Some offset is non-zero (else the kernel skips reading them).
    pub has_offset: bool,
}

impl JointElements {
    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// Mutable per-joint state passed to the kernel.
pub struct JointState<'a> {
    pub broken: &'a mut bool,
    pub damage: &'a mut [f64; 3],
    pub slip_pl: &'a mut [f64; 3],
    pub slip_break: &'a mut [f64; 3],
}

/// Forces of one joint on its nodes [a0, a1, b0, b1], N per unit thickness, including the
/// pressure load when open to the fluid ([`JointLaw::open_to_flow`]: broken, or softening with
/// `[joints] flow = "softening"`; `pressure` is read only then; `offset` = the in-situ offsets, if
/// any). Updates damage, plastic slip and the broken flag (D ≥ 1 at 2 of
/// the 3 points).
#[inline(always)]
pub fn joint_forces(
    law: &JointLaw,
    h0: f64,
    op: f64,
    pressure: &[f64; 2],
    offset: Option<&[f64; 2]>,
    x: &[[f64; 2]; 4],
    st: JointState,
) -> [[f64; 2]; 4] {
    let offset = offset.copied().unwrap_or([0.0; 2]);
    let (e, n, h) = frame(x);
    let d0 = [x[2][0] - x[0][0], x[2][1] - x[0][1]];
    let d1 = [x[3][0] - x[1][0], x[3][1] - x[1][1]];
    let dm = [0.5 * (d0[0] + d1[0]), 0.5 * (d0[1] + d1[1])];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    let o = [
        dot(d0, n) + offset[0],
        dot(dm, n) + offset[0],
        dot(d1, n) + offset[0],
    ];
    let s = [
        dot(d0, e) + offset[1],
        dot(dm, e) + offset[1],
        dot(d1, e) + offset[1],
    ];
    let mut sig = [0.0; 3];
    let mut tau = [0.0; 3];
    if *st.broken {
        let ih = 1.0 / h0;
        let (kn, kt) = (law.p * ih, law.pt * ih);
        for k in 0..3 {
            (sig[k], tau[k]) = broken_point(
                law,
                kn,
                kt,
                o[k],
                s[k],
                st.slip_break[k],
                &mut st.slip_pl[k],
            );
        }
    } else {
        let ih = 1.0 / h0;
        let (kn, kt) = (law.p * ih, law.pt * ih);
        let mut failed = 0;
        for k in 0..3 {
            let (a, b, d) = intact_point_k(law, kn, kt, op, o[k], s[k]);
            sig[k] = a;
            tau[k] = b;
            if d > 0.0 && d > st.damage[k] {
                st.damage[k] = d.min(1.0);
            }
            failed += (d >= 1.0) as u32;
        }
        if failed >= 2 {
            *st.broken = true;
            st.slip_pl.copy_from_slice(&s);
            st.slip_break.copy_from_slice(&s);
        }
    }
    // Traction on B at each point: −(σ n + τ e); nodal weights h/6 (end) + h/3 (middle).
    let t = |k: usize| {
        [
            -(sig[k] * n[0] + tau[k] * e[0]),
            -(sig[k] * n[1] + tau[k] * e[1]),
        ]
    };
    let (t0, tm, t1) = (t(0), t(1), t(2));
    let (w_end, w_mid) = (h / 6.0, h / 3.0);
    let fb0 = [w_end * t0[0] + w_mid * tm[0], w_end * t0[1] + w_mid * tm[1]];
    let fb1 = [w_end * t1[0] + w_mid * tm[0], w_end * t1[1] + w_mid * tm[1]];
    let mut f = [[-fb0[0], -fb0[1]], [-fb1[0], -fb1[1]], fb0, fb1];
    if (pressure[0] != 0.0 || pressure[1] != 0.0) && law.open_to_flow(*st.broken, st.damage) {
        add_pressure_load(&mut f, x, *pressure, [o[0].max(0.0), o[2].max(0.0)], e);
    }
    f
}

/// Paper eqs. 16–18 on both faces of a broken joint with end pressures p_i (v0), p_j (v1):
/// normal nodal forces p_i l/3 + p_j l/6 and p_i l/6 + p_j l/3 pushing the faces apart (l = the
/// face's current length, normal from its current edge), and the shear (p_i − p_j) δ/4 on each
/// of the four nodes along e (v0 → v1), δ = the mean mechanical aperture.
#[inline]
pub fn add_pressure_load(
    f: &mut [[f64; 2]; 4],
    x: &[[f64; 2]; 4],
    p: [f64; 2],
    aperture: [f64; 2],
    e: [f64; 2],
) {
    let shear = (p[0] - p[1]) * 0.5 * (aperture[0] + aperture[1]) / 4.0;
    for (face, sign) in [(0usize, -1.0f64), (2usize, 1.0f64)] {
        let t = [x[face + 1][0] - x[face][0], x[face + 1][1] - x[face][1]];
        // Unnormalised normal times length: (t_y, −t_x) = n l.
        let nl = [t[1], -t[0]];
        let f0 = p[0] / 3.0 + p[1] / 6.0;
        let f1 = p[0] / 6.0 + p[1] / 3.0;
        f[face][0] += sign * nl[0] * f0 + shear * e[0];
        f[face][1] += sign * nl[1] * f0 + shear * e[1];
        f[face + 1][0] += sign * nl[0] * f1 + shear * e[0];
        f[face + 1][1] += sign * nl[1] * f1 + shear * e[1];
    }
}

/// The in-situ offsets [opening, slip] of a joint of initial length `h0` with unit direction e and
/// normal n, so that the law gives the traction σ₀·n (σ = n·σ₀·n, τ = e·σ₀·n) at zero relative
/// displacement. Returns the offsets and whether the traction exceeds the joint's strength (then
/// the offsets are clamped at the peak).
pub fn insitu_offset(
    law: &JointLaw,
    h0: f64,
    broken: bool,
    e: [f64; 2],
    n: [f64; 2],
    s0: [f64; 3],
) -> ([f64; 2], bool) {
    let t = [s0[0] * n[0] + s0[2] * n[1], s0[2] * n[0] + s0[1] * n[1]];
    let sigma = t[0] * n[0] + t[1] * n[1];
    let tau = t[0] * e[0] + t[1] * e[1];
    let sn = (-sigma).max(0.0);
    let mut over = false;
    if broken {
        // Penalty in compression; the friction part is set through the plastic slip.
        let o = if sigma < 0.0 { sigma * h0 / law.p } else { 0.0 };
        over = sigma > 0.0 || tau.abs() > sn * law.tan_phi_r;
        return ([o, 0.0], over);
    }
    let op = law.peak_opening(h0);
    let o = if sigma <= 0.0 {
        sigma * op / (2.0 * law.ft)
    } else {
        let q = (sigma / law.ft).min(1.0);
        over |= sigma >= law.ft;
        (1.0 - (1.0 - q).sqrt()) * op
    };
    let fs = law.cohesion + sn * law.tan_phi;
    let s = if fs > 0.0 {
        let sp = 2.0 * h0 * fs / law.pt;
        let q = (tau.abs() / fs).min(1.0);
        over |= tau.abs() >= fs;
        tau.signum() * (1.0 - (1.0 - q).sqrt()) * sp
    } else {
        over |= tau != 0.0;
        0.0
    };
    ([o, s], over)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pressure_load_matches_paper_eqs_16_to_18() {
        // A horizontal broken joint of length 2 opened by 1e-3: face A above (nodes a0, a1), B below.
        let x = [[0.0, 0.0005], [2.0, 0.0005], [0.0, -0.0005], [2.0, -0.0005]];
        let (e, n, _) = frame(&x);
        assert_eq!(n, [0.0, -1.0]);
        let (pi, pj) = (3.0e6, 1.0e6);
        let aperture = [1e-3, 1e-3];
        let mut f = [[0.0; 2]; 4];
        add_pressure_load(&mut f, &x, [pi, pj], aperture, e);
        let l = 2.0;
        // Normal: A pushed up (+y), B down, p_i l/3 + p_j l/6 at the v0 end, p_i l/6 + p_j l/3 at v1.
        assert!((f[0][1] - (pi * l / 3.0 + pj * l / 6.0)).abs() < 1e-6);
        assert!((f[1][1] - (pi * l / 6.0 + pj * l / 3.0)).abs() < 1e-6);
        assert!((f[2][1] + (pi * l / 3.0 + pj * l / 6.0)).abs() < 1e-6);
        // Total normal force per face (eq. 16): (p_i + p_j)/2 · l.
        assert!((f[0][1] + f[1][1] - 0.5 * (pi + pj) * l).abs() < 1e-6);
        // Shear (p_i − p_j) δ/4 per node along the flow (v0 → v1 = +x), (p_i − p_j) δ/2 per face.
        for k in 0..4 {
            assert!((f[k][0] - (pi - pj) * 1e-3 / 4.0).abs() < 1e-9, "{f:?}");
        }
    }
}
