//! The constitutive pieces of the fracture-network flow (paper §3), as small pure functions.
//!
//! Units: apertures and lengths in m, pressures in Pa, viscosity in Pa·s, flow rates per unit
//! thickness in m²/s. Pressures are gauge pressures, ≥ 0 (no suction).

use fdem_scene::scene::Fluid;

/// Physical constants of the fluid, read from the scene's `[fluid]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Bulk modulus K_w, Pa.
    pub bulk_modulus: f64,
    /// Dynamic viscosity μ, Pa·s.
    pub viscosity: f64,
    /// Density ρ, kg/m³.
    pub density: f64,
    /// Gravitational acceleration g acting in −y, m/s² (0 = no gravity term).
    pub gravity: f64,
    /// Aperture floor δ₀, m: every aperture below it (including 0 and negative values) is
    /// raised to it.
    pub initial_aperture: f64,
    /// Initial saturation of the network nodes, and of nodes that join the wet network later.
    pub initial_saturation: f64,
}

impl Params {
    pub fn from_scene(f: &Fluid) -> Params {
        Params {
            bulk_modulus: f.bulk_modulus,
            viscosity: f.viscosity,
            density: f.density,
            gravity: f.gravity,
            initial_aperture: f.initial_aperture,
            initial_saturation: f.initial_saturation,
        }
    }

    /// Hydrostatic head difference ρ g (y_j − y_i), Pa, that drives flow from j to i (paper
    /// eq. 10; gravity acts in −y, so fluid runs from high y to low y).
    #[inline]
    pub fn gravity_head(&self, y_i: f64, y_j: f64) -> f64 {
        self.density * self.gravity * (y_j - y_i)
    }

    /// Permeability factor k = δ³ / (12 μ l), m²/(Pa·s), of an edge of length `l` with end
    /// apertures δ_i, δ_j (each floored at δ₀). With it, the flow from j to i is
    /// q = f̄ k (p_j − p_i + ρ g (y_j − y_i)) (paper eqs. 10–12).
    #[inline]
    pub fn conductance(&self, delta_i: f64, delta_j: f64, l: f64) -> f64 {
        let (a, b) = (
            delta_i.max(self.initial_aperture),
            delta_j.max(self.initial_aperture),
        );
        equivalent_aperture_cubed(a, b) / (12.0 * self.viscosity * l)
    }
}

/// δ³ of the equivalent aperture of a linearly varying aperture between δ_i and δ_j (paper
/// eq. 19, δ = δ_m [16 r² / (1 + r)⁴]^{1/3} with δ_m = (δ_i + δ_j)/2 and r = δ_i/δ_j), in the
/// equivalent closed form δ³ = 2 δ_i² δ_j² / (δ_i + δ_j), m³. Arguments must be > 0.
#[inline]
pub fn equivalent_aperture_cubed(delta_i: f64, delta_j: f64) -> f64 {
    2.0 * delta_i * delta_i * delta_j * delta_j / (delta_i + delta_j)
}

/// Relative permeability of a partly saturated node, f(s) = s² (3 − 2 s) (paper eq. 12), for
/// s in [0, 1].
#[inline]
pub fn saturation_factor(s: f64) -> f64 {
    s * s * (3.0 - 2.0 * s)
}

/// Splits the fill `m` of a node into saturation and pressure (paper eqs. 13–14 joined at s = 1).
///
/// `m` is the fluid content of a node as a fraction of its volume, measured at zero pressure:
/// m = s for an unsaturated node (p = 0), m = 1 + p / K_w for a saturated one. Eq. 13 updates s
/// and eq. 14 updates p with the same increment Q Δt / V − ΔV / V_m, so one update of m covers
/// both and the switch between them is continuous: an unsaturated node that overfills turns
/// the excess into pressure, a saturated node whose pressure would fall below 0 desaturates.
/// Returns (s, p).
#[inline]
pub fn split_fill(m: f64, bulk_modulus: f64) -> (f64, f64) {
    if m >= 1.0 {
        (1.0, bulk_modulus * (m - 1.0))
    } else {
        (m.max(0.0), 0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equivalent_aperture_matches_iwai_form() {
        // Paper eq. 19 in its original form against the closed form used here.
        for (a, b) in [(1e-4, 1e-4), (3e-5, 1e-4), (1e-3, 2e-6)] {
            let dm: f64 = 0.5 * (a + b);
            let r: f64 = a / b;
            let iwai = dm * (16.0 * r * r / (1.0 + r).powi(4)).cbrt();
            let ours = equivalent_aperture_cubed(a, b).cbrt();
            assert!((iwai - ours).abs() <= 1e-12 * ours, "{iwai} vs {ours}");
        }
        // Equal apertures give the aperture itself.
        assert!((equivalent_aperture_cubed(2e-5, 2e-5).cbrt() - 2e-5).abs() < 1e-18);
    }

    #[test]
    fn saturation_factor_ends_and_fill_split() {
        assert_eq!(saturation_factor(0.0), 0.0);
        assert_eq!(saturation_factor(1.0), 1.0);
        assert!((saturation_factor(0.5) - 0.5).abs() < 1e-15);
        assert_eq!(split_fill(0.25, 2e9), (0.25, 0.0));
        assert_eq!(split_fill(-0.1, 2e9), (0.0, 0.0));
        let (s, p) = split_fill(1.0 + 1e-3, 2e9);
        assert_eq!(s, 1.0);
        assert!((p - 2e6).abs() < 1e-3);
    }
}
