//! Cohesive joints: Munjiza's combined single and smeared crack model (paper §2.4, eqs. 5–8;
//! DESIGN §5).
//!
//! A 4-node joint sits between the faces A (nodes a0, a1 of triangle 0) and B (b0, b1 of
//! triangle 1). The midline runs from m₀ = (x_a0 + x_b0)/2 to m₁ = (x_a1 + x_b1)/2; its unit
//! direction is e, its length h, and n = (e_y, −e_x) points from A into B. At the three
//! integration points (ends and middle, Simpson weights h/6, 2h/3, h/6) the separation
//! δ = x_B − x_A gives the opening o = δ·n (> 0 = separation) and the slip s = δ·e.
//!
//! Law at a point (h₀ = the joint's initial length, p = normal penalty, p_t = tangential, Pa):
//! - peak opening o_p = 2 h₀ f_t / p, peak slip s_p = 2 h₀ f_s / p_t;
//! - Mohr–Coulomb strength f_s = c + σ_n tan φ (eq. 5) and residual f_r = σ_n tan φ_r (eq. 6),
//!   σ_n ≥ 0 the compressive normal stress;
//! - softening ranges from the fracture energies (eq. 8): o_r − o_p = G_I / (f_t I_z) and
//!   s_r − s_p = G_II / ((f_s − f_r) I_z) with I_z = ∫₀¹ z(D) dD ≈ 0.3863, so the softening
//!   branch dissipates exactly G_I (G_II);
//! - damage D = √(D_o² + D_s²), D_o = (o − o_p)/(o_r − o_p) for o > o_p, D_s likewise for |s|
//!   (eq. 7); z(D) = [1 − (a+b−1)/(a+b) · exp(D (a + c b)/((a+b)(1−a−b)))]·[a(1−D) + b(1−D)^c]
//!   with a = 0.63, b = 1.8, c = 6.0;
//! - normal stress: o < 0 → σ = 2 o f_t / o_p (penalty); o ≥ 0 → σ = z(D) f_t g(min(o/o_p, 1))
//!   with g(r) = 2r − r² (so σ = (2o/o_p − (o/o_p)²) f_t before the peak and z(D) f_t after it);
//! - shear stress: τ = sign(s) g(min(|s|/s_p, 1)) (f_r + z(D)(f_s − f_r)) (pre-peak curve g f_s,
//!   after the peak f_r + z(D)(f_s − f_r));
//! - a joint breaks when D ≥ 1 at 2 of its 3 points. A broken joint carries no tension; in
//!   compression (contact mode "joints") it keeps the normal penalty and Coulomb friction with
//!   the residual angle, τ = clamp((p_t/h₀)(s − s_pl), ±f_r), s_pl being a per-point plastic
//!   slip.
//!
//! Sign convention: σ > 0 is tension. The joint pulls B back towards A by −(σ n + τ e) per unit
//! length and pushes A by the opposite.

use fdem_scene::scene::Joints as JointSettings;

/// Munjiza's softening constants.
pub const Z_A: f64 = 0.63;
pub const Z_B: f64 = 1.8;
pub const Z_C: f64 = 6.0;

/// The softening curve z(D), D ∈ [0, 1]: z(0) = 1, z(1) = 0.
#[inline]
pub fn z(d: f64) -> f64 {
    let d = d.clamp(0.0, 1.0);
    let (a, b, c) = (Z_A, Z_B, Z_C);
    let e = (d * (a + c * b) / ((a + b) * (1.0 - a - b))).exp();
    let u = 1.0 - d;
    (1.0 - (a + b - 1.0) / (a + b) * e) * (a * u + b * u.powi(6))
}

/// I_z = ∫₀¹ z(D) dD by composite Simpson (2000 intervals; ≈ 0.3863).
pub fn z_integral() -> f64 {
    let n = 2000;
    let h = 1.0 / n as f64;
    let mut s = z(0.0) + z(1.0);
    for i in 1..n {
        s += if i % 2 == 1 { 4.0 } else { 2.0 } * z(i as f64 * h);
    }
    s * h / 3.0
}

/// Material constants of the joint law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLaw {
    /// Tensile strength f_t, Pa.
    pub ft: f64,
    /// Cohesion c, Pa.
    pub cohesion: f64,
    pub tan_phi: f64,
    pub tan_phi_r: f64,
    /// Fracture energies, J/m².
    pub gi: f64,
    pub gii: f64,
    /// Normal and tangential penalty, Pa.
    pub p: f64,
    pub pt: f64,
    /// ∫₀¹ z dD.
    pub iz: f64,
    /// Opening softening range o_r − o_p = G_I / (f_t I_z), m (0 for a contact-only law).
    pub dro: f64,
    /// 1/(4 f_t), 1/Pa (0 for a contact-only law).
    pub inv_4ft: f64,
    /// 1/(4 c), 1/Pa (0 without cohesion).
    pub inv_4c: f64,
    /// What a broken joint carries in compression.
    pub contact: bool,
    /// `[joints] flow = "softening"`: joints past their peak are open to the fluid too.
    pub flow_softening: bool,
    /// tan ψ of the shear dilation (0 = none).
    pub tan_psi: f64,
    /// Largest dilation, m (∞ = no limit).
    pub dilation_max: f64,
    /// `[joints] dilation_mode = "mechanical"`: the dilation acts on the broken joints'
    /// contact ([`broken_point`]) instead of on the aperture alone.
    pub dilation_mechanical: bool,
}

impl JointLaw {
    pub fn new(j: &JointSettings, young: f64, contact: bool) -> JointLaw {
        let rad = |deg: f64| deg.to_radians().tan();
        JointLaw {
            ft: j.tensile_strength,
            cohesion: j.cohesion,
            tan_phi: rad(j.friction_angle),
            tan_phi_r: rad(j.residual_friction_angle.unwrap_or(j.friction_angle)),
            gi: j.gi,
            gii: j.gii,
            p: j.normal_penalty * young,
            pt: j.shear_penalty * young,
            iz: z_integral(),
            dro: 0.0,
            inv_4ft: 0.0,
            inv_4c: 0.0,
            contact,
            flow_softening: j.flow == fdem_scene::scene::JointFlow::Softening,
            tan_psi: rad(j.dilation_angle),
            dilation_max: j.dilation_limit.unwrap_or(f64::INFINITY),
            dilation_mechanical: j.dilation_mode == fdem_scene::scene::DilationMode::Mechanical,
        }
        .with_range()
    }

    fn with_range(mut self) -> Self {
        if self.ft > 0.0 {
            self.dro = self.gi / (self.ft * self.iz);
            self.inv_4ft = 0.25 / self.ft;
        }
        if self.cohesion > 0.0 {
            self.inv_4c = 0.25 / self.cohesion;
        }
        self
    }

    /// Preset-fracture joints without `[joints]`: a penalty and friction for contact only.
    pub fn contact_only(young: f64, penalty: f64, friction_deg: f64, contact: bool) -> JointLaw {
        let t = friction_deg.to_radians().tan();
        JointLaw {
            ft: 0.0,
            cohesion: 0.0,
            tan_phi: t,
            tan_phi_r: t,
            gi: 0.0,
            gii: 0.0,
            p: penalty * young,
            pt: penalty * young,
            iz: z_integral(),
            dro: 0.0,
            inv_4ft: 0.0,
            inv_4c: 0.0,
            contact,
            flow_softening: false,
            tan_psi: 0.0,
            dilation_max: f64::INFINITY,
            dilation_mechanical: false,
        }
    }

    /// Open to the fluid (DESIGN §5: broken joints; with `flow_softening` also joints whose
    /// damage is positive at 2 of their 3 points, i.e. softening past the peak).
    #[inline]
    pub fn open_to_flow(&self, broken: bool, damage: &[f64; 3]) -> bool {
        broken || (self.flow_softening && damage.iter().filter(|&&d| d > 0.0).count() >= 2)
    }

    /// Peak opening o_p = 2 h f_t / p, m.
    pub fn peak_opening(&self, h: f64) -> f64 {
        2.0 * h * self.ft / self.p
    }

    /// Opening softening range o_r − o_p = G_I/(f_t I_z), m.
    pub fn opening_range(&self) -> f64 {
        self.dro
    }

    /// Shear dilation at a slip `s` (m, either sense): tan ψ |s|, at most the limit, m.
    /// Sliding rough faces ride on their asperities and hold a void open. Hydraulic mode: the
    /// aperture adds it and the mechanics does not see it; mechanical mode: the faces of a
    /// broken joint touch once their opening falls below it ([`broken_point`]).
    #[inline]
    pub fn dilation(&self, s: f64) -> f64 {
        (self.tan_psi * s.abs()).min(self.dilation_max)
    }

    /// The dilation the aperture (`SolidSolver::apertures_into`) adds to a joint end's
    /// opening: tan ψ |s| of the slip since the initial mesh in hydraulic mode, none in
    /// mechanical mode (there the opening holds it already).
    #[inline]
    pub fn hydraulic_dilation(&self, s: f64) -> f64 {
        if self.dilation_mechanical {
            0.0
        } else {
            self.dilation(s)
        }
    }
}

/// Stress at one integration point of an intact joint: (σ, τ, D), with `op` = o_p and `dro` =
/// o_r − o_p (see [`intact_point_k`], which the kernel calls with precomputed stiffnesses).
pub fn intact_point(law: &JointLaw, h0: f64, op: f64, dro: f64, o: f64, s: f64) -> (f64, f64, f64) {
    debug_assert!((dro - law.dro).abs() <= 1e-12 * dro.abs());
    intact_point_k(law, law.p / h0, law.pt / h0, op, o, s)
}

/// [`intact_point`] with k_n = p/h₀ and k_t = p_t/h₀ (Pa/m) given. The pre-peak branches are
/// written without divisions by o_p and s_p: with r = o/o_p, f_t (2r − r²) = k_n o − k_n² o²/(4 f_t)
/// (since o_p = 2 f_t/k_n), and likewise f_s (2r − r²) = k_t |s| − k_t² s²/(4 f_s).
#[inline(always)]
pub fn intact_point_k(
    law: &JointLaw,
    kn: f64,
    kt: f64,
    op: f64,
    o: f64,
    s: f64,
) -> (f64, f64, f64) {
    let sigma_c = if o < 0.0 { kn * o } else { 0.0 };
    let sn = -sigma_c;
    let fs = law.cohesion + sn * law.tan_phi;
    let fr = sn * law.tan_phi_r;
    let abs_s = s.abs();
    let past_o = o > op;
    let past_s = kt * abs_s > 2.0 * fs;
    if !past_o && !past_s {
        let sigma = if o < 0.0 {
            sigma_c
        } else {
            kn * o - kn * kn * o * o * law.inv_4ft
        };
        // 1/(4 f_s): precomputed for the cohesion alone (no compression).
        let inv_4fs = if sn == 0.0 { law.inv_4c } else { 0.25 / fs };
        let tau = if fs > 0.0 {
            s * (kt - kt * kt * abs_s * inv_4fs)
        } else {
            0.0
        };
        return (sigma, tau, 0.0);
    }
    let sp = 2.0 * fs / kt;
    let d_o = if past_o { (o - op) / law.dro } else { 0.0 };
    let d_s = if past_s {
        (abs_s - sp) * (fs - fr).max(1e-9 * law.ft) * law.iz / law.gii
    } else {
        0.0
    };
    let d = (d_o * d_o + d_s * d_s).sqrt();
    let zd = z(d);
    let g = |r: f64| {
        let r = r.min(1.0);
        2.0 * r - r * r
    };
    let sigma = if o < 0.0 {
        sigma_c
    } else {
        zd * law.ft * g(o / op)
    };
    let tau = if sp > 0.0 {
        s.signum() * g(abs_s / sp) * (fr + zd * (fs - fr))
    } else {
        0.0
    };
    (sigma, tau, d)
}

/// Stress at one point of a broken joint (σ ≤ 0, friction); updates the plastic slip `s_pl`.
/// `k_n` = p/h₀ and `k_t` = p_t/h₀, Pa/m. With mechanical dilation the faces touch below the
/// opening tan ψ |s_pl − s_break| (`s_break` = the plastic slip when the joint broke), from
/// the plastic slip of the step before (explicit, like the rest of the law).
#[inline(always)]
pub fn broken_point(
    law: &JointLaw,
    k_n: f64,
    k_t: f64,
    o: f64,
    s: f64,
    s_break: f64,
    s_pl: &mut f64,
) -> (f64, f64) {
    let o = if law.dilation_mechanical {
        o - law.dilation(*s_pl - s_break)
    } else {
        o
    };
    if o >= 0.0 || !law.contact {
        *s_pl = s;
        return (0.0, 0.0);
    }
    let sigma = k_n * o;
    let fr = -sigma * law.tan_phi_r;
    let trial = k_t * (s - *s_pl);
    if trial.abs() > fr {
        let t = trial.signum() * fr;
        *s_pl = s - t / k_t;
        (sigma, t)
    } else {
        (sigma, trial)
    }
}

/// Joint geometry at the current positions: (e, n, h) of the midline.
#[inline(always)]
pub fn frame(x: &[[f64; 2]; 4]) -> ([f64; 2], [f64; 2], f64) {
    let ex = 0.5 * (x[1][0] + x[3][0] - x[0][0] - x[2][0]);
    let ey = 0.5 * (x[1][1] + x[3][1] - x[0][1] - x[2][1]);
    let h = (ex * ex + ey * ey).sqrt();
    let ih = 1.0 / h;
    let (ex, ey) = (ex * ih, ey * ih);
    ([ex, ey], [ey, -ex], h)
}

/// Opening and slip at the two ends (node pairs a0–b0 and a1–b1) of a joint, m.
#[inline(always)]
pub fn end_separation(x: &[[f64; 2]; 4]) -> ([f64; 2], [f64; 2]) {
    let (e, n, _) = frame(x);
    let d0 = [x[2][0] - x[0][0], x[2][1] - x[0][1]];
    let d1 = [x[3][0] - x[1][0], x[3][1] - x[1][1]];
    let dot = |a: [f64; 2], b: [f64; 2]| a[0] * b[0] + a[1] * b[1];
    ([dot(d0, n), dot(d1, n)], [dot(d0, e), dot(d1, e)])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_is_one_at_zero_and_zero_at_one_and_integrates_to_0_3863() {
        assert!((z(0.0) - 1.0).abs() < 1e-14);
        assert!(z(1.0).abs() < 1e-14);
        let iz = z_integral();
        assert!((iz - 0.3863).abs() < 5e-4, "I_z = {iz}");
    }

    fn law() -> JointLaw {
        let j = JointSettings {
            zones: vec![],
            tensile_strength: 1e6,
            cohesion: 2e6,
            friction_angle: 30.0,
            residual_friction_angle: Some(20.0),
            gi: 50.0,
            gii: 200.0,
            normal_penalty: 10.0,
            shear_penalty: 10.0,
            flow: Default::default(),
            dilation_angle: 0.0,
            dilation_limit: None,
            dilation_mode: Default::default(),
        };
        JointLaw::new(&j, 1e10, true)
    }

    #[test]
    fn dilation_grows_as_tan_psi_times_slip_up_to_the_limit() {
        let mut l = law();
        assert_eq!(l.dilation(1e-3), 0.0, "no dilation by default");
        l.tan_psi = 10f64.to_radians().tan();
        let d = l.dilation(-2e-4);
        assert!(
            (d - 2e-4 * 0.176_326_98).abs() < 1e-12,
            "tan 10° × 0.2 mm, got {d}"
        );
        l.dilation_max = 3e-5;
        assert_eq!(l.dilation(2e-4), 3e-5, "capped at the limit");
        assert!(
            (l.dilation(1e-4) - 1.763_27e-5).abs() < 1e-9,
            "below the limit"
        );
    }

    #[test]
    fn normal_law_peaks_at_ft_and_softening_dissipates_gi() {
        let l = law();
        let h = 0.01;
        let op = l.peak_opening(h);
        let dro = l.opening_range();
        let (s_peak, _, _) = intact_point(&l, h, op, dro, op, 0.0);
        assert!((s_peak - l.ft).abs() < 1e-9 * l.ft);
        // ∫ σ do over the softening branch by the trapezoid rule.
        let n = 20000;
        let mut w = 0.0;
        for i in 0..n {
            let (o0, o1) = (
                op + dro * i as f64 / n as f64,
                op + dro * (i + 1) as f64 / n as f64,
            );
            let s0 = intact_point(&l, h, op, dro, o0, 0.0).0;
            let s1 = intact_point(&l, h, op, dro, o1, 0.0).0;
            w += 0.5 * (s0 + s1) * (o1 - o0);
        }
        assert!(
            (w - l.gi).abs() < 1e-3 * l.gi,
            "dissipated {w} vs GI {}",
            l.gi
        );
        let (s_end, _, d) = intact_point(&l, h, op, dro, op + dro, 0.0);
        assert!(s_end.abs() < 1e-9 && (d - 1.0).abs() < 1e-12);
    }

    #[test]
    fn shear_strength_follows_mohr_coulomb() {
        let l = law();
        let h = 0.01;
        let op = l.peak_opening(h);
        let dro = l.opening_range();
        let sigma_n = 3e6; // compressive
        let o = -sigma_n * op / (2.0 * l.ft);
        let fs = l.cohesion + sigma_n * l.tan_phi;
        let sp = 2.0 * h * fs / l.pt;
        let (sig, tau, d) = intact_point(&l, h, op, dro, o, sp);
        assert!((sig + sigma_n).abs() < 1e-6 * sigma_n);
        assert!((tau - fs).abs() < 1e-9 * fs && d == 0.0);
        let (_, tau_neg, _) = intact_point(&l, h, op, dro, o, -sp);
        assert_eq!(tau_neg, -tau);
    }

    /// Mechanical mode: the faces touch below the opening tan ψ |s_pl − s_break|, and the
    /// aperture adds nothing (the opening holds the dilation).
    #[test]
    fn mechanical_dilation_moves_the_contact_by_tan_psi_times_the_plastic_slip() {
        let mut l = law();
        l.tan_psi = 10f64.to_radians().tan();
        l.dilation_mechanical = true;
        let (kn, kt) = (l.p / 0.01, l.pt / 0.01);
        let (s_break, s_pl0) = (2e-4, 1.2e-3);
        let d = l.tan_psi * (s_pl0 - s_break);
        // Opening half the dilation, no shear trial: pressed by k_n (o − d).
        let mut spl = s_pl0;
        let (sig, tau) = broken_point(&l, kn, kt, 0.5 * d, s_pl0, s_break, &mut spl);
        assert!(
            (sig - kn * (-0.5 * d)).abs() < 1e-9 * kn * d && tau == 0.0,
            "σ = {sig:e}, τ = {tau:e}, want {:e}, 0",
            -0.5 * kn * d
        );
        // Opened past the dilation: free, and the slip follows.
        let mut spl = s_pl0;
        assert_eq!(
            broken_point(&l, kn, kt, 1.01 * d, 3e-3, s_break, &mut spl),
            (0.0, 0.0)
        );
        assert_eq!(spl, 3e-3);
        // Hydraulic mode would see the same opening shut, and add the dilation to the aperture.
        l.dilation_mechanical = false;
        let mut spl = s_pl0;
        assert_eq!(
            broken_point(&l, kn, kt, 0.5 * d, s_pl0, s_break, &mut spl),
            (0.0, 0.0)
        );
        assert_eq!(l.hydraulic_dilation(1e-3), l.tan_psi * 1e-3);
        l.dilation_mechanical = true;
        assert_eq!(l.hydraulic_dilation(1e-3), 0.0);
    }

    #[test]
    fn broken_joint_has_no_tension_and_coulomb_friction() {
        let l = law();
        let (kn, kt) = (l.p / 0.01, l.pt / 0.01);
        let mut spl = 0.0;
        assert_eq!(
            broken_point(&l, kn, kt, 1e-5, 1e-3, 0.0, &mut spl),
            (0.0, 0.0)
        );
        let (sig, tau) = broken_point(&l, kn, kt, -1e-6, 2e-3, 0.0, &mut spl);
        assert!(sig < 0.0 && (tau - (-sig) * l.tan_phi_r).abs() < 1e-9 * tau.abs());
    }

    #[test]
    fn mixed_mode_damage_combines_opening_and_slip_as_eq_7() {
        let l = law();
        let h = 0.01;
        let op = l.peak_opening(h);
        // Tension side: σ_n = 0, so f_s = c and f_r = 0.
        let fs = l.cohesion;
        let sp = 2.0 * h * fs / l.pt;
        let drs = l.gii / (fs * l.iz);
        // D_o = 0.6, D_s = 0.8 → D = 1: no normal stress, shear at the residual (0 in tension).
        let (sig, tau, d) = intact_point(&l, h, op, l.dro, op + 0.6 * l.dro, sp + 0.8 * drs);
        assert!(
            (d - 1.0).abs() < 1e-9 && sig.abs() < 1e-6 && tau.abs() < 1e-6,
            "{sig} {tau} {d}"
        );
        // D_o = 0.3, D_s = 0.4 → D = 0.5: both stresses scaled by the same z(0.5).
        let (sig, tau, d) = intact_point(&l, h, op, l.dro, op + 0.3 * l.dro, sp + 0.4 * drs);
        assert!((d - 0.5).abs() < 1e-9);
        assert!((sig - z(0.5) * l.ft).abs() < 1e-6 * l.ft);
        assert!((tau - z(0.5) * fs).abs() < 1e-6 * fs);
    }
}
