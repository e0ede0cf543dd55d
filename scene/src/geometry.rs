//! Small planar geometry helpers shared by the mesher, the discretisation and the solvers.

/// Centroid of a triangle, m.
pub fn centroid(p: &[[f64; 2]; 3]) -> [f64; 2] {
    [
        (p[0][0] + p[1][0] + p[2][0]) / 3.0,
        (p[0][1] + p[1][1] + p[2][1]) / 3.0,
    ]
}

/// Signed area of a triangle, m² (> 0 for counter-clockwise corners).
pub fn signed_area(p: &[[f64; 2]; 3]) -> f64 {
    0.5 * ((p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[2][0] - p[0][0]) * (p[1][1] - p[0][1]))
}
