//! Constant-strain triangles with a finite-strain St Venant–Kirchhoff law (DESIGN §5).
//!
//! Per triangle, with reference edge matrix D₀ = [X₁−X₀, X₂−X₀] and current D = [x₁−x₀, x₂−x₀],
//! the deformation gradient is F = D D₀⁻¹, the Green strain E = (FᵀF − I)/2 and the second
//! Piola–Kirchhoff stress S = λ tr(E) I + 2μ E + S₀ (S₀ = prestress, the in-situ state). A rigid
//! motion leaves E = 0, so a rigid rotation makes no stress; for small strain S → the plane-strain
//! linear-elastic stress. The nodal internal forces are f = −A₀ P ∇₀N with P = F S. The optional
//! element viscous stress σ_v = η sym(Ḟ F⁻¹) (Cauchy, η in Pa·s) is added as P_v = J σ_v F⁻ᵀ.
//! Stresses are tension-positive; the Cauchy stress is σ = P Fᵀ / J.

use crate::material::Elastic;

/// Triangle data, structure of arrays (index = triangle id of the discretisation).
#[derive(Debug, Clone, Default)]
pub struct Triangles {
    /// FDEM nodes, counter-clockwise.
    pub nodes: Vec<[u32; 3]>,
    /// D₀⁻¹ row-major [a, b, c, d] = [[a, b], [c, d]], 1/m.
    pub inv: Vec<[f64; 4]>,
    /// Reference area A₀, m².
    pub area: Vec<f64>,
    /// Prestress S₀ = [sxx, syy, sxy], Pa (tension positive).
    pub prestress: Vec<[f64; 3]>,
}

impl Triangles {
    /// Builds the reference data from node coordinates. Returns the index of the first triangle
    /// with non-positive area as the error.
    pub fn new(nodes: &[[u32; 3]], x0: &[[f64; 2]]) -> Result<Triangles, usize> {
        let mut t = Triangles {
            nodes: nodes.to_vec(),
            ..Default::default()
        };
        t.inv.reserve(nodes.len());
        for (i, n) in nodes.iter().enumerate() {
            let [p0, p1, p2] = n.map(|k| x0[k as usize]);
            let (a, c) = (p1[0] - p0[0], p1[1] - p0[1]);
            let (b, d) = (p2[0] - p0[0], p2[1] - p0[1]);
            let det = a * d - b * c;
            if !(det > 0.0) {
                return Err(i);
            }
            t.inv.push([d / det, -b / det, -c / det, a / det]);
            t.area.push(0.5 * det);
        }
        t.prestress = vec![[0.0; 3]; nodes.len()];
        Ok(t)
    }

    pub fn len(&self) -> usize {
        self.nodes.len()
    }
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }
}

/// Material constants the kernel needs.
#[derive(Debug, Clone, Copy)]
pub struct TriangleLaw {
    pub lambda: f64,
    pub mu: f64,
    /// Element viscosity η, Pa·s (0 = off).
    pub viscosity: f64,
}

impl TriangleLaw {
    pub fn new(m: &Elastic, viscosity: f64) -> Self {
        TriangleLaw {
            lambda: m.lambda,
            mu: m.mu,
            viscosity,
        }
    }
}

/// Deformation gradient F (row-major) of triangle `t` at positions `x`.
#[inline(always)]
pub fn deformation_gradient(inv: &[f64; 4], p: &[[f64; 2]; 3]) -> [f64; 4] {
    let (d00, d10) = (p[1][0] - p[0][0], p[1][1] - p[0][1]);
    let (d01, d11) = (p[2][0] - p[0][0], p[2][1] - p[0][1]);
    [
        d00 * inv[0] + d01 * inv[2],
        d00 * inv[1] + d01 * inv[3],
        d10 * inv[0] + d11 * inv[2],
        d10 * inv[1] + d11 * inv[3],
    ]
}

/// Second Piola–Kirchhoff stress [Sxx, Syy, Sxy] for F, plus prestress.
#[inline(always)]
pub fn pk2(law: &TriangleLaw, f: &[f64; 4], s0: &[f64; 3]) -> [f64; 3] {
    let exx = 0.5 * (f[0] * f[0] + f[2] * f[2] - 1.0);
    let eyy = 0.5 * (f[1] * f[1] + f[3] * f[3] - 1.0);
    let exy = 0.5 * (f[0] * f[1] + f[2] * f[3]);
    let tr = law.lambda * (exx + eyy);
    [
        tr + 2.0 * law.mu * exx + s0[0],
        tr + 2.0 * law.mu * eyy + s0[1],
        2.0 * law.mu * exy + s0[2],
    ]
}

/// Cauchy stress [σxx, σyy, σxy] from F and S: σ = F S Fᵀ / J.
#[inline]
pub fn cauchy(f: &[f64; 4], s: &[f64; 3]) -> [f64; 3] {
    let j = f[0] * f[3] - f[1] * f[2];
    // P = F S
    let p00 = f[0] * s[0] + f[1] * s[2];
    let p01 = f[0] * s[2] + f[1] * s[1];
    let p10 = f[2] * s[0] + f[3] * s[2];
    let p11 = f[2] * s[2] + f[3] * s[1];
    [
        (p00 * f[0] + p01 * f[1]) / j,
        (p10 * f[2] + p11 * f[3]) / j,
        (p00 * f[2] + p01 * f[3]) / j,
    ]
}

/// Strain energy density of the St Venant–Kirchhoff law (without prestress), J/m³.
#[inline]
pub fn energy_density(law: &TriangleLaw, f: &[f64; 4]) -> f64 {
    let exx = 0.5 * (f[0] * f[0] + f[2] * f[2] - 1.0);
    let eyy = 0.5 * (f[1] * f[1] + f[3] * f[3] - 1.0);
    let exy = 0.5 * (f[0] * f[1] + f[2] * f[3]);
    0.5 * law.lambda * (exx + eyy).powi(2) + law.mu * (exx * exx + eyy * eyy + 2.0 * exy * exy)
}

/// Internal nodal forces of one triangle, N per unit thickness (the force the element exerts on
/// its nodes). Returns the forces and J = det F (J ≤ 0 = inverted element).
#[inline(always)]
pub fn forces<const VISCOUS: bool>(
    law: &TriangleLaw,
    inv: &[f64; 4],
    area: f64,
    s0: &[f64; 3],
    p: &[[f64; 2]; 3],
    v: &[[f64; 2]; 3],
) -> ([[f64; 2]; 3], f64) {
    let f = deformation_gradient(inv, p);
    let s = pk2(law, &f, s0);
    // P = F S (first Piola–Kirchhoff).
    let mut p00 = f[0] * s[0] + f[1] * s[2];
    let mut p01 = f[0] * s[2] + f[1] * s[1];
    let mut p10 = f[2] * s[0] + f[3] * s[2];
    let mut p11 = f[2] * s[2] + f[3] * s[1];
    let j = f[0] * f[3] - f[1] * f[2];
    if VISCOUS {
        // Ḟ from velocities; L = Ḟ F⁻¹; σ_v = η sym(L); P_v = J σ_v F⁻ᵀ.
        let fd = deformation_gradient(inv, v);
        let ij = 1.0 / j;
        let fi = [f[3] * ij, -f[1] * ij, -f[2] * ij, f[0] * ij];
        let l00 = fd[0] * fi[0] + fd[1] * fi[2];
        let l01 = fd[0] * fi[1] + fd[1] * fi[3];
        let l10 = fd[2] * fi[0] + fd[3] * fi[2];
        let l11 = fd[2] * fi[1] + fd[3] * fi[3];
        let eta = law.viscosity;
        let (sxx, syy, sxy) = (eta * l00, eta * l11, 0.5 * eta * (l01 + l10));
        // J σ F⁻ᵀ: (F⁻ᵀ)_{ij} = fi_{ji}
        p00 += j * (sxx * fi[0] + sxy * fi[1]);
        p01 += j * (sxx * fi[2] + sxy * fi[3]);
        p10 += j * (sxy * fi[0] + syy * fi[1]);
        p11 += j * (sxy * fi[2] + syy * fi[3]);
    }
    // H = −A₀ P D₀⁻ᵀ; columns are the forces on nodes 1 and 2.
    let h00 = -area * (p00 * inv[0] + p01 * inv[1]);
    let h01 = -area * (p00 * inv[2] + p01 * inv[3]);
    let h10 = -area * (p10 * inv[0] + p11 * inv[1]);
    let h11 = -area * (p10 * inv[2] + p11 * inv[3]);
    ([[-h00 - h01, -h10 - h11], [h00, h10], [h01, h11]], j)
}

/// Principal stresses (σ₁ ≥ σ₂) and the angle of σ₁ from x, rad.
pub fn principal(s: &[f64; 3]) -> (f64, f64, f64) {
    let c = 0.5 * (s[0] + s[1]);
    let r = (0.25 * (s[0] - s[1]).powi(2) + s[2] * s[2]).sqrt();
    (c + r, c - r, 0.5 * (2.0 * s[2]).atan2(s[0] - s[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> TriangleLaw {
        TriangleLaw::new(&Elastic::new(2500.0, 10e9, 0.25), 0.0)
    }

    #[test]
    fn rigid_rotation_by_90_degrees_makes_no_stress_or_force() {
        let x0 = [[0.0, 0.0], [1.0, 0.2], [0.3, 0.9]];
        let t = Triangles::new(&[[0, 1, 2]], &x0).unwrap();
        let rot = x0.map(|p| [-p[1] + 5.0, p[0] - 2.0]);
        let (f, j) = forces::<false>(
            &law(),
            &t.inv[0],
            t.area[0],
            &[0.0; 3],
            &rot,
            &[[0.0; 2]; 3],
        );
        assert!((j - 1.0).abs() < 1e-14);
        for n in f {
            assert!(n[0].abs() < 1e-3 && n[1].abs() < 1e-3, "{f:?}"); // 1e-3 N against E·A ~ 1e10 N
        }
        let s = cauchy(
            &deformation_gradient(&t.inv[0], &rot),
            &pk2(&law(), &deformation_gradient(&t.inv[0], &rot), &[0.0; 3]),
        );
        assert!(s.iter().all(|v| v.abs() < 1e-3), "{s:?}");
    }

    #[test]
    fn small_strain_matches_plane_strain_hooke() {
        let m = Elastic::new(2500.0, 10e9, 0.25);
        let x0 = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]];
        let t = Triangles::new(&[[0, 1, 2]], &x0).unwrap();
        let (exx, eyy, gxy) = (1e-6, -2e-6, 3e-6);
        let x = x0.map(|p| {
            [
                p[0] + exx * p[0] + 0.5 * gxy * p[1],
                p[1] + eyy * p[1] + 0.5 * gxy * p[0],
            ]
        });
        let f = deformation_gradient(&t.inv[0], &x);
        let s = cauchy(&f, &pk2(&law(), &f, &[0.0; 3]));
        let hooke = [
            m.p_modulus() * exx + m.lambda * eyy,
            m.lambda * exx + m.p_modulus() * eyy,
            m.mu * gxy,
        ];
        for k in 0..3 {
            assert!((s[k] - hooke[k]).abs() < 1e-5 * 3e4, "{s:?} vs {hooke:?}");
        }
    }
}
