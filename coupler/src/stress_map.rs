//! Maps of the solid's stress: the most compressive principal stress σ₁ (compression
//! positive, the rock-mechanics "maximum principal stress" of the paper's figures) over the
//! triangles, the open fractures in black, and optionally σ₁'s direction as ticks.

use crate::participant::Exchange;
use fdem_scene::{Model, Result};
use std::path::Path;

/// Ticks across the view's width (one per bin, at the lowest-numbered triangle in it).
const TICKS_ACROSS: usize = 24;

/// σ₁ = −(smallest eigenvalue) of a tension-positive stress [σxx, σyy, σxy], Pa, and the unit
/// direction of that principal axis.
pub fn most_compressive(s: [f64; 3]) -> (f64, [f64; 2]) {
    let [xx, yy, xy] = s;
    let c = 0.5 * (xx + yy);
    let r = (0.25 * (xx - yy) * (xx - yy) + xy * xy).sqrt();
    // Axis of the smaller eigenvalue: angle θ with tan 2θ = 2σxy/(σxx − σyy), plus 90°.
    let theta = 0.5 * (2.0 * xy).atan2(xx - yy) + std::f64::consts::FRAC_PI_2;
    (-(c - r), [theta.cos(), theta.sin()])
}

/// Writes the σ₁ map of `stress` (one entry per mesh triangle) to `path`.
pub fn stress_png(
    model: &Model,
    context: &[([f64; 2], [f64; 2])],
    stress: &[[f64; 3]],
    ex: &Exchange,
    t: f64,
    path: &Path,
) -> Result<()> {
    let mesh = &model.mesh;
    let out = &model.scene.scene.output;
    let n = mesh.triangles.len().min(stress.len());
    let corners: Vec<[[f64; 2]; 3]> = (0..n)
        .map(|i| mesh.triangles[i].map(|v| mesh.points[v as usize]))
        .collect();
    let centroids: Vec<[f64; 2]> = corners
        .iter()
        .map(|p| {
            [
                (p[0][0] + p[1][0] + p[2][0]) / 3.0,
                (p[0][1] + p[1][1] + p[2][1]) / 3.0,
            ]
        })
        .collect();
    let principal: Vec<(f64, [f64; 2])> =
        stress[..n].iter().map(|&s| most_compressive(s)).collect();
    let cells: Vec<([[f64; 2]; 3], f64)> = corners
        .iter()
        .zip(&principal)
        .map(|(&c, &(s1, _))| (c, s1))
        .collect();
    let [[x0, y0], [x1, y1]] = out.view.unwrap_or_else(|| {
        let d = &model.scene.scene.domain;
        [d.origin, [d.origin[0] + d.width, d.origin[1] + d.height]]
    });
    let in_view = |c: [f64; 2]| c[0] >= x0 && c[0] <= x1 && c[1] >= y0 && c[1] <= y1;
    // Colour range: the 1st–99th percentile in view, so the tip singularities do not wash the
    // map out.
    let mut visible: Vec<f64> = (0..n)
        .filter(|&i| in_view(centroids[i]))
        .map(|i| cells[i].1)
        .filter(|v| v.is_finite())
        .collect();
    visible.sort_by(f64::total_cmp);
    let range = (!visible.is_empty()).then(|| {
        let q = |f: f64| visible[((visible.len() - 1) as f64 * f).round() as usize];
        (q(0.01), q(0.99))
    });
    let net = &model.network;
    let overlay: Vec<([f64; 2], [f64; 2])> = net
        .edge_nodes
        .iter()
        .enumerate()
        .filter(|&(e, _)| ex.broken[e])
        .map(|(_, &[a, b])| (net.node_xy[a as usize], net.node_xy[b as usize]))
        .collect();
    let mut ticks = vec![];
    if out.stress_directions {
        let bin = (x1 - x0) / TICKS_ACROSS as f64;
        let mut taken = std::collections::BTreeSet::new();
        for (i, &c) in centroids.iter().enumerate() {
            if !in_view(c) {
                continue;
            }
            let key = (((c[0] - x0) / bin) as i64, ((c[1] - y0) / bin) as i64);
            if taken.insert(key) {
                let d = principal[i].1;
                let h = 0.4 * bin;
                ticks.push((c, [h * d[0], h * d[1]]));
            }
        }
    }
    let title = format!(
        "{} — t = {t:.4e} s, most compressive principal stress",
        model.scene.name()
    );
    let map = fdem_plot::Map {
        title: &title,
        value_label: "σ₁, Pa (compr. +)",
        view: out.view,
        range,
        context,
        cells: &cells,
        overlay: &overlay,
        ticks: &ticks,
        ..Default::default()
    };
    fdem_plot::save_map_png(&map, path, 1000).map_err(fdem_scene::Error::Other)
}

#[cfg(test)]
mod tests {
    use super::most_compressive;

    #[test]
    fn principal_stress_of_a_rotated_state() {
        // σ₁ = 3 (compression) along 30°, σ₃ = 1 along 120°, tension positive: −3 and −1.
        let th = 30f64.to_radians();
        let (c, s) = (th.cos(), th.sin());
        let (a, b) = (-3.0, -1.0);
        let xx = a * c * c + b * s * s;
        let yy = a * s * s + b * c * c;
        let xy = (a - b) * s * c;
        let (p, d) = most_compressive([xx, yy, xy]);
        assert!((p - 3.0).abs() < 1e-12, "σ₁ = {p}");
        // The axis (either sign) is 30°.
        assert!((d[0] * c + d[1] * s).abs() > 1.0 - 1e-12, "direction {d:?}");
    }
}
