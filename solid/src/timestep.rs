//! Critical time step of the explicit central-difference scheme (DESIGN §5).
//!
//! The scheme is stable for Δt ≤ 2/ω_max, ω_max² the largest eigenvalue of M⁻¹K. This module
//! bounds it from above, so Δt_crit = 2/ω_bound is safe:
//! - triangles: by the element eigenvalue theorem, λ_max(M⁻¹K_t) ≤ max_e λ_max(M_e⁻¹K_e) with the
//!   element's lumped mass ρA/3 per node; for a constant-strain triangle K_e = A Bᵀ D B (plane
//!   strain D) and the non-zero eigenvalues of BᵀDB are those of the 3×3 matrix D^½ B Bᵀ D^½,
//!   computed in closed form. For an equilateral triangle of edge h this gives ω_max ≈ 2.8 c_p/h;
//! - joints (in their linear penalty range: normal p/h₀, tangential p_t/h₀ per unit area, with the
//!   Simpson weights): Gershgorin row sums over the node masses;
//! - the two add (Weyl's inequality on M^-½ (K_t + K_j) M^-½);
//! - a second bound is Gershgorin's theorem on the assembled system (triangle and joint rows
//!   together, maxᵢ Σⱼ |K_ij| / m_i), tighter on graded meshes where a node's mass averages over
//!   its elements. The smaller bound is used.
//!
//! Element viscosity of damping ratio ζ at ω_max shortens the step to Δt_crit (√(1+ζ²) − ζ).

use crate::joint::JointLaw;
use crate::material::Elastic;
use crate::triangle::Triangles;

/// The estimate and where it comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CriticalStep {
    /// Δt_crit, s.
    pub dt: f64,
    /// The Gershgorin bound on ω_max, rad/s.
    pub omega_max: f64,
    /// The node that limits it.
    pub node: u32,
    /// Δt limit of the triangles alone (joints ignored), s.
    pub dt_triangles: f64,
}

/// Bounds ω_max and returns Δt_crit. `joints` = the nodes [a0, a1, b0, b1] of the joints whose
/// penalty can act (intact joints, and broken ones when contact is on); `x0` = initial node
/// positions; `zeta` = element viscous damping ratio at ω_max.
pub fn critical_step(
    mat: &Elastic,
    tri: &Triangles,
    mass: &[f64],
    joints: &[[u32; 4]],
    x0: &[[f64; 2]],
    law: Option<&JointLaw>,
    zeta: f64,
) -> CriticalStep {
    let n = mass.len();
    // Bound 1: per-element eigenvalues (triangles) plus joint Gershgorin rows.
    let mut w2_elem = 0.0f64;
    for t in 0..tri.len() {
        w2_elem = w2_elem.max(triangle_omega2(mat, &tri.inv[t]));
    }
    // Bound 2: Gershgorin rows of the assembled triangle stiffness; both bounds share the joint rows.
    let mut tri_row = vec![[0.0f64; 2]; n];
    let (l2m, lam, mu) = (mat.p_modulus(), mat.lambda, mat.mu);
    for t in 0..tri.len() {
        let inv = tri.inv[t];
        let (g1, g2) = ([inv[0], inv[1]], [inv[2], inv[3]]);
        let g = [[-g1[0] - g2[0], -g1[1] - g2[1]], g1, g2];
        let a = tri.area[t];
        for i in 0..3 {
            let ni = tri.nodes[t][i] as usize;
            for j in 0..3 {
                let (bx, by, cx, cy) = (g[i][0], g[i][1], g[j][0], g[j][1]);
                tri_row[ni][0] += (a * (l2m * bx * cx + mu * by * cy)).abs()
                    + (a * (lam * bx * cy + mu * by * cx)).abs();
                tri_row[ni][1] += (a * (lam * by * cx + mu * bx * cy)).abs()
                    + (a * (l2m * by * cy + mu * bx * cx)).abs();
            }
        }
    }
    let mut joint_row = vec![[0.0f64; 2]; n];
    if let Some(law) = law {
        for nodes in joints {
            let p = nodes.map(|k| x0[k as usize]);
            let (ex, ey) = (p[1][0] - p[0][0], p[1][1] - p[0][1]);
            let h = ex.hypot(ey);
            let (ex, ey) = (ex / h, ey / h);
            let (nx, ny) = (ey, -ex);
            // Per unit relative displacement the joint acts like p n nᵀ + p_t e eᵀ with the end
            // weights 1/3 and 1/6 on the four nodes: every node row sums to the block's row sum.
            let bx =
                (law.p * nx * nx + law.pt * ex * ex).abs() + ((law.p - law.pt) * nx * ny).abs();
            let by =
                (law.p * ny * ny + law.pt * ey * ey).abs() + ((law.p - law.pt) * nx * ny).abs();
            for &k in nodes {
                joint_row[k as usize][0] += bx;
                joint_row[k as usize][1] += by;
            }
        }
    }
    let (mut w2_gersh, mut w2_tri_gersh, mut w2_joint, mut node) = (0.0f64, 0.0f64, 0.0f64, 0u32);
    for i in 0..n {
        let m = mass[i];
        let all = (tri_row[i][0] + joint_row[i][0]).max(tri_row[i][1] + joint_row[i][1]) / m;
        if all > w2_gersh {
            w2_gersh = all;
            node = i as u32;
        }
        w2_tri_gersh = w2_tri_gersh.max(tri_row[i][0].max(tri_row[i][1]) / m);
        w2_joint = w2_joint.max(joint_row[i][0].max(joint_row[i][1]) / m);
    }
    let w2_tri = w2_elem.min(w2_tri_gersh);
    let w2 = (w2_elem + w2_joint).min(w2_gersh);
    let omega = w2.sqrt();
    let viscous = (1.0 + zeta * zeta).sqrt() - zeta;
    CriticalStep {
        dt: 2.0 / omega * viscous,
        omega_max: omega,
        node,
        dt_triangles: 2.0 / w2_tri.sqrt() * viscous,
    }
}

/// λ_max(M_e⁻¹ K_e) of a constant-strain triangle, (rad/s)²: (3/ρ) λ_max(D^½ B Bᵀ D^½).
pub fn triangle_omega2(mat: &Elastic, inv: &[f64; 4]) -> f64 {
    let g1 = [inv[0], inv[1]];
    let g2 = [inv[2], inv[3]];
    let g = [[-g1[0] - g2[0], -g1[1] - g2[1]], g1, g2];
    let (mut xx, mut yy, mut xy) = (0.0, 0.0, 0.0);
    for k in 0..3 {
        xx += g[k][0] * g[k][0];
        yy += g[k][1] * g[k][1];
        xy += g[k][0] * g[k][1];
    }
    // B Bᵀ in Voigt order (xx, yy, xy with engineering shear).
    let bbt = [[xx, 0.0, xy], [0.0, yy, xy], [xy, xy, xx + yy]];
    // D^½ of plane-strain D = [[a, b, 0], [b, a, 0], [0, 0, μ]]: upper block eigenvalues a ± b.
    let (a, b) = (mat.p_modulus(), mat.lambda);
    let (sp, sm) = ((a + b).sqrt(), (a - b).sqrt());
    let r = [
        [0.5 * (sp + sm), 0.5 * (sp - sm), 0.0],
        [0.5 * (sp - sm), 0.5 * (sp + sm), 0.0],
        [0.0, 0.0, mat.mu.sqrt()],
    ];
    let mut m = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            let mut s = 0.0;
            for k in 0..3 {
                for l in 0..3 {
                    s += r[i][k] * bbt[k][l] * r[l][j];
                }
            }
            m[i][j] = s;
        }
    }
    3.0 / mat.density * sym3_max_eigenvalue(&m)
}

/// Largest eigenvalue of a symmetric 3×3 matrix (trigonometric closed form).
pub fn sym3_max_eigenvalue(a: &[[f64; 3]; 3]) -> f64 {
    let p1 = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
    let q = (a[0][0] + a[1][1] + a[2][2]) / 3.0;
    if p1 == 0.0 {
        return a[0][0].max(a[1][1]).max(a[2][2]);
    }
    let p2 = (a[0][0] - q).powi(2) + (a[1][1] - q).powi(2) + (a[2][2] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let mut b = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            b[i][j] = (a[i][j] - if i == j { q } else { 0.0 }) / p;
        }
    }
    let det = b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1])
        - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0])
        + b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]);
    let r = (det / 2.0).clamp(-1.0, 1.0);
    q + 2.0 * p * (r.acos() / 3.0).cos()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sym3_eigenvalue_matches_a_diagonalised_matrix() {
        // Q diag(1, 4, 9) Qᵀ with a rotation Q about z by 0.3 rad.
        let (c, s) = (0.3f64.cos(), 0.3f64.sin());
        let a = [
            [c * c * 1.0 + s * s * 4.0, c * s * (1.0 - 4.0), 0.0],
            [c * s * (1.0 - 4.0), s * s * 1.0 + c * c * 4.0, 0.0],
            [0.0, 0.0, 9.0],
        ];
        assert!((sym3_max_eigenvalue(&a) - 9.0).abs() < 1e-12);
        let b = [[2.0, 1.0, 0.0], [1.0, 2.0, 1.0], [0.0, 1.0, 2.0]];
        assert!((sym3_max_eigenvalue(&b) - (2.0 + 2f64.sqrt())).abs() < 1e-12);
    }

    #[test]
    fn triangle_bound_is_above_the_one_dimensional_wave_limit() {
        // Equilateral triangle of edge h: ω_max must exceed 2 c_p / h (1D bar limit) and stay
        // within a small factor of it.
        let m = Elastic::new(2500.0, 10e9, 0.25);
        let h = 0.01;
        let x0 = [[0.0, 0.0], [h, 0.0], [0.5 * h, 0.5 * 3f64.sqrt() * h]];
        let t = Triangles::new(&[[0, 1, 2]], &x0).unwrap();
        let w = triangle_omega2(&m, &t.inv[0]).sqrt();
        let ratio = w * h / m.wave_speed();
        assert!(ratio > 2.0 && ratio < 4.0, "ω h / c_p = {ratio}");
    }
}
