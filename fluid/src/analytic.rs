//! The series solution of paper §5.1 (DESIGN §6): a fracture of length L and constant aperture a,
//! p(0, t) = p₀, no flow at x = L, p(x, 0) = 0, saturated. With D = K_w a² / (12 μ), m²/s:
//!
//! p/p₀ = 1 − (4/π) Σ_{n≥0} 1/(2n+1) · exp(−(2n+1)² π² D t / (4 L²)) · sin((2n+1) π x / (2L)).
//!
//! (The paper's eq. 20 lost its factor 4 and signs in extraction; this is the standard form.)

/// Diffusivity D = K_w a² / (12 μ), m²/s.
pub fn diffusivity(bulk_modulus: f64, aperture: f64, viscosity: f64) -> f64 {
    bulk_modulus * aperture * aperture / (12.0 * viscosity)
}

/// p/p₀ at distance x (m) from the pressurised end at time t > 0 (s). Terms are summed until
/// they fall below 1e-17 (at most 100 000).
pub fn pressure_ratio(x: f64, t: f64, length: f64, diffusivity: f64) -> f64 {
    if t <= 0.0 {
        return if x <= 0.0 { 1.0 } else { 0.0 };
    }
    let pi = std::f64::consts::PI;
    let tau = pi * pi * diffusivity * t / (4.0 * length * length);
    let mut sum = 0.0;
    for n in 0..100_000u32 {
        let k = f64::from(2 * n + 1);
        let decay = (-k * k * tau).exp();
        if decay / k < 1e-17 {
            break;
        }
        sum += decay / k * (k * pi * x / (2.0 * length)).sin();
    }
    1.0 - 4.0 / pi * sum
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent check: the early-time solution of a semi-infinite fracture, erfc(x / (2√(Dt))),
    /// agrees with the series near the pressurised end while the far end is still undisturbed.
    #[test]
    fn matches_semi_infinite_erfc_at_early_time() {
        let (d, l, t): (f64, f64, f64) = (150.0, 1.0, 1e-4);
        for x in [0.0, 0.05, 0.1, 0.2] {
            let erfc = erfc(x / (2.0 * (d * t).sqrt()));
            let s = pressure_ratio(x, t, l, d);
            assert!(
                (s - erfc).abs() < 1e-6,
                "x = {x}: series {s} vs erfc {erfc}"
            );
        }
        // Long times: the whole fracture reaches p0.
        assert!((pressure_ratio(1.0, 1.0, l, d) - 1.0).abs() < 1e-12);
    }

    /// erfc by its continued-fraction-free Abramowitz–Stegun 7.1.26 form is too coarse (1e-7);
    /// use the Taylor series of erf for small arguments and the asymptotic series otherwise.
    fn erfc(x: f64) -> f64 {
        if x < 3.0 {
            // erf(x) = 2/√π Σ (−1)^n x^(2n+1) / (n! (2n+1))
            let mut term = x;
            let mut sum = x;
            for n in 1..200 {
                term *= -x * x / n as f64;
                sum += term / (2 * n + 1) as f64;
            }
            1.0 - 2.0 / std::f64::consts::PI.sqrt() * sum
        } else {
            let mut s = 1.0;
            let mut term = 1.0;
            for n in 1..10 {
                term *= -((2 * n - 1) as f64) / (2.0 * x * x);
                s += term;
            }
            (-x * x).exp() / (x * std::f64::consts::PI.sqrt()) * s
        }
    }
}
