//! Elastic constants of the rock in plane strain.

use fdem_scene::scene::Solid;

/// Isotropic linear elastic constants, plane strain (ε_zz = 0), per unit thickness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elastic {
    /// Density ρ, kg/m³.
    pub density: f64,
    /// Young's modulus E, Pa.
    pub young: f64,
    /// Poisson's ratio ν, –.
    pub poisson: f64,
    /// First Lamé constant λ = Eν/((1+ν)(1−2ν)), Pa.
    pub lambda: f64,
    /// Shear modulus μ = E/(2(1+ν)), Pa.
    pub mu: f64,
}

impl Elastic {
    pub fn new(density: f64, young: f64, poisson: f64) -> Elastic {
        let lambda = young * poisson / ((1.0 + poisson) * (1.0 - 2.0 * poisson));
        let mu = young / (2.0 * (1.0 + poisson));
        Elastic {
            density,
            young,
            poisson,
            lambda,
            mu,
        }
    }

    pub fn from_scene(s: &Solid) -> Elastic {
        Elastic::new(s.density, s.young, s.poisson)
    }

    /// P-wave modulus λ + 2μ, Pa.
    pub fn p_modulus(&self) -> f64 {
        self.lambda + 2.0 * self.mu
    }

    /// P-wave speed √((λ+2μ)/ρ), m/s.
    pub fn wave_speed(&self) -> f64 {
        (self.p_modulus() / self.density).sqrt()
    }

    /// Plane-strain modulus E' = E/(1−ν²), Pa.
    pub fn plane_strain_modulus(&self) -> f64 {
        self.young / (1.0 - self.poisson * self.poisson)
    }
}
