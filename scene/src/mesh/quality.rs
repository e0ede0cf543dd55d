//! Mesh quality statistics reported by `fdem mesh` and checked by the tests.

use super::Mesh;
use serde::Serialize;

/// Summary of a mesh: counts, angles (degrees), edge lengths (m) and areas (m²).
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct Quality {
    pub n_vertices: usize,
    pub n_triangles: usize,
    pub min_angle_deg: f64,
    pub max_angle_deg: f64,
    /// Fraction of triangles whose smallest angle is below the requested minimum.
    pub fraction_below_min_angle: f64,
    pub min_edge: f64,
    pub max_edge: f64,
    pub mean_edge: f64,
    pub min_area: f64,
    pub max_area: f64,
    /// SHA-256 of coordinates and connectivity (equal hashes = identical meshes).
    pub hash: String,
}

impl Quality {
    /// Statistics of `mesh`; `min_angle` is the angle the mesher was asked for, degrees.
    pub fn of(mesh: &Mesh, min_angle: f64) -> Quality {
        let mut q = Quality {
            n_vertices: mesh.points.len(),
            n_triangles: mesh.triangles.len(),
            min_angle_deg: f64::INFINITY,
            max_angle_deg: 0.0,
            fraction_below_min_angle: 0.0,
            min_edge: f64::INFINITY,
            max_edge: 0.0,
            mean_edge: 0.0,
            min_area: f64::INFINITY,
            max_area: 0.0,
            hash: mesh.hash(),
        };
        let mut below = 0usize;
        let mut sum_edge = 0.0;
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let p = tri.map(|v| mesh.points[v as usize]);
            let len = |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).hypot(a[1] - b[1]);
            let l = [len(p[1], p[2]), len(p[2], p[0]), len(p[0], p[1])];
            let mut tri_min = f64::INFINITY;
            for k in 0..3 {
                let (a, b, c) = (l[k], l[(k + 1) % 3], l[(k + 2) % 3]);
                let cos = ((b * b + c * c - a * a) / (2.0 * b * c)).clamp(-1.0, 1.0);
                let ang = cos.acos().to_degrees();
                tri_min = tri_min.min(ang);
                q.max_angle_deg = q.max_angle_deg.max(ang);
                q.min_edge = q.min_edge.min(a);
                q.max_edge = q.max_edge.max(a);
                sum_edge += a;
            }
            q.min_angle_deg = q.min_angle_deg.min(tri_min);
            if tri_min < min_angle - 1e-9 {
                below += 1;
            }
            let area = mesh.area(t);
            q.min_area = q.min_area.min(area);
            q.max_area = q.max_area.max(area);
        }
        let n = mesh.triangles.len().max(1) as f64;
        q.fraction_below_min_angle = below as f64 / n;
        q.mean_edge = sum_edge / (3.0 * n);
        q
    }
}
