//! Closed forms of the plane-strain (KGD) hydraulic fracture (DESIGN §11): a straight fracture
//! of half-length L(t) driven by a point injection of total rate Q₀ (m²/s, both wings), no
//! in-situ stress, no leak-off, incompressible Newtonian fluid.
//!
//! Material groups (DESIGN §11): E' = E/(1 − ν²), K' = 4√(2/π)·K_Ic with K_Ic = √(E'G_I),
//! μ' = 12μ. Regime number: the dimensionless toughness K_m = K'/(E'³μ'Q₀)^{1/4}
//! (Detournay 2004): K_m ≳ 4 toughness-dominated, K_m ≲ 0.5 viscosity-dominated.

use std::f64::consts::PI;

/// The groups the closed forms depend on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Groups {
    /// Plane-strain modulus E', Pa.
    pub e_prime: f64,
    /// Fracture toughness K_Ic = √(E' G_I), Pa·√m.
    pub k_ic: f64,
    /// μ' = 12 μ, Pa·s.
    pub mu_prime: f64,
    /// Total injection rate Q₀, m²/s.
    pub q0: f64,
}

/// Half-length L (m), inlet aperture w₀ (m) and inlet net pressure p₀ (Pa) at one time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fracture {
    pub l: f64,
    pub w0: f64,
    pub p0: f64,
}

impl Groups {
    /// From E (Pa), ν, G_I (J/m²), μ (Pa·s) and Q₀ (m²/s).
    pub fn new(young: f64, poisson: f64, g_i: f64, viscosity: f64, q0: f64) -> Groups {
        let e_prime = young / (1.0 - poisson * poisson);
        Groups {
            e_prime,
            k_ic: (e_prime * g_i).sqrt(),
            mu_prime: 12.0 * viscosity,
            q0,
        }
    }

    /// K' = 4√(2/π) K_Ic, Pa·√m.
    pub fn k_prime(&self) -> f64 {
        4.0 * (2.0 / PI).sqrt() * self.k_ic
    }

    /// Dimensionless toughness K_m = K'/(E'³ μ' Q₀)^{1/4} (independent of t).
    pub fn k_m(&self) -> f64 {
        self.k_prime() / (self.e_prime.powi(3) * self.mu_prime * self.q0).powf(0.25)
    }

    /// Toughness-dominated solution (K_m → ∞): L = 0.9324 (E'Q₀t/K')^{2/3} (the 0.9324 is
    /// 2/π^{2/3}), w₀ = π^{-1/3}(K'/E')^{2/3}(Q₀t)^{1/3}, p = K_Ic/√(πL) (uniform).
    pub fn toughness(&self, t: f64) -> Fracture {
        let (e, k) = (self.e_prime, self.k_prime());
        let l = 2.0 / PI.powf(2.0 / 3.0) * (e * self.q0 * t / k).powf(2.0 / 3.0);
        Fracture {
            l,
            w0: PI.powf(-1.0 / 3.0) * (k / e).powf(2.0 / 3.0) * (self.q0 * t).powf(1.0 / 3.0),
            p0: self.k_ic / (PI * l).sqrt(),
        }
    }

    /// Viscosity-dominated solution (K_m → 0): L = 0.616 (E'Q₀³t⁴/μ')^{1/6},
    /// w₀ = 1.134 (μ'Q₀³t²/E')^{1/6}, p₀ = 0.545 (E'²μ'/t)^{1/3}.
    pub fn viscosity(&self, t: f64) -> Fracture {
        let (e, m, q) = (self.e_prime, self.mu_prime, self.q0);
        Fracture {
            l: 0.616 * (e * q.powi(3) * t.powi(4) / m).powf(1.0 / 6.0),
            w0: 1.134 * (m * q.powi(3) * t * t / e).powf(1.0 / 6.0),
            p0: 0.545 * (e * e * m / t).powf(1.0 / 3.0),
        }
    }
}

/// Length of the cohesive zone ahead of a crack tip, m: Hillerborg's characteristic length
/// l_ch = E' G_I / f_t². A softening law's zone at a long crack is 0.7–1 l_ch (linear
/// softening); the Dugdale estimate (π/8) l_ch, for a zone at constant stress f_t, is 2.5×
/// shorter and underestimates it (the zones measured in `kgd_toughness` are ≈ l_ch).
pub fn cohesive_zone(e_prime: f64, g_i: f64, f_t: f64) -> f64 {
    e_prime * g_i / (f_t * f_t)
}

/// Rayleigh-wave speed, m/s (Viktorov's approximation c_R ≈ c_s (0.862 + 1.14ν)/(1 + ν)).
pub fn rayleigh_speed(young: f64, poisson: f64, density: f64) -> f64 {
    let c_s = (young / (2.0 * (1.0 + poisson)) / density).sqrt();
    c_s * (0.862 + 1.14 * poisson) / (1.0 + poisson)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn groups() -> Groups {
        Groups::new(20e9, 0.25, 46.875, 4e-8, 5e-3)
    }

    #[test]
    fn toughness_volume_balances_the_injection_and_the_pressure_the_opening() {
        let g = groups();
        for t in [0.01, 0.033, 1.0] {
            let f = g.toughness(t);
            // Elliptical opening under uniform pressure: w₀ = 4pL/E', volume π w₀ L / 2 = Q₀t.
            let vol = PI * f.w0 * f.l / 2.0;
            assert!((vol / (g.q0 * t) - 1.0).abs() < 1e-4, "{vol}");
            let w_elastic = 4.0 * f.p0 * f.l / g.e_prime;
            assert!((w_elastic / f.w0 - 1.0).abs() < 1e-4);
        }
    }

    #[test]
    fn toughness_solution_scales_as_t_to_the_two_thirds() {
        let g = groups();
        let (a, b) = (g.toughness(1.0), g.toughness(8.0));
        assert!((b.l / a.l - 4.0).abs() < 1e-12);
        assert!((b.w0 / a.w0 - 2.0).abs() < 1e-12);
        assert!((b.p0 / a.p0 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn viscosity_solution_holds_about_the_injected_volume() {
        // The M-vertex opening is not elliptical: ∫ w dx = 2 L w₀ ∫₀¹ Ω/Ω(0) dξ with the
        // integral ≈ 0.716 from the coefficients; it must lie between a (1 − ξ)^{2/3} profile
        // (0.6) and an ellipse (π/4).
        let g = Groups::new(20e9, 0.25, 1.0, 0.1, 1e-4);
        let f = g.viscosity(10.0);
        let shape = g.q0 * 10.0 / (2.0 * f.l * f.w0);
        assert!(shape > 0.6 && shape < PI / 4.0, "{shape}");
        // Scaling: L ∝ t^{2/3}, w₀ ∝ t^{1/3}, p₀ ∝ t^{-1/3}.
        let h = g.viscosity(80.0);
        assert!((h.l / f.l - 4.0).abs() < 1e-12 && (h.w0 / f.w0 - 2.0).abs() < 1e-12);
        assert!((h.p0 / f.p0 - 0.5).abs() < 1e-12);
    }

    #[test]
    fn regime_number_and_material_groups() {
        let g = groups();
        assert!((g.e_prime - 20e9 / 0.9375).abs() < 1.0);
        assert!((g.k_ic - 1e6).abs() < 1.0);
        // K_m ∝ (μ'Q₀)^{-1/4}: ×16 the viscosity halves it.
        let v = Groups::new(20e9, 0.25, 46.875, 16.0 * 4e-8, 5e-3);
        assert!((g.k_m() / v.k_m() - 2.0).abs() < 1e-12);
        assert!(g.k_m() > 4.0, "{}", g.k_m());
        assert!((cohesive_zone(g.e_prime, 46.875, 4.0e6) - 0.0625).abs() < 1e-4);
    }
}
