//! `lame` and `kirsch`: a circular hole in a large plate, pressurised or under in-situ stress.

use super::{load, plot, polar, solver};
use fdem_plot::{Series, Style};
use fdem_scene::geometry::centroid;
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::{Error, Result};

const RELAX_TOL: f64 = 1e-6;
const MAX_STEPS: u64 = 400_000;

/// Lamé: σ_rr = −P a²/r², σ_θθ = P a²/r² (infinite plate, plane strain).
pub fn run_lame(opts: &CaseOptions) -> Result<Report> {
    let model = load(opts, "lame")?;
    let hole = model
        .scene
        .scene
        .domain
        .holes
        .first()
        .ok_or_else(|| Error::Other("lame.toml: needs one hole".into()))?
        .clone();
    let p = model
        .scene
        .scene
        .boundary
        .iter()
        .find_map(|b| b.pressure)
        .ok_or_else(|| Error::Other("lame.toml: needs a hole pressure".into()))?;
    let (res, wall) = timed(|| -> Result<_> {
        let mut s = solver(&model, opts)?;
        let (steps, ratio) = s.relax(RELAX_TOL, MAX_STEPS)?;
        Ok((
            s.element_stress(),
            triangle_points(&model),
            (0..model.mesh.triangles.len())
                .map(|t| model.mesh.area(t))
                .collect::<Vec<f64>>(),
            steps,
            ratio,
        ))
    });
    let (stress, tri_pts, area, steps, ratio) = res?;
    let a = hole.radius;
    let c = hole.center;
    let lame = |x: [f64; 2]| {
        let (dx, dy) = (x[0] - c[0], x[1] - c[1]);
        let r = dx.hypot(dy);
        polar_to_cartesian(-p * a * a / (r * r), p * a * a / (r * r), 0.0, dy.atan2(dx))
    };
    let mut rows = vec![];
    let mut worst = (0.0f64, 0.0f64);
    let mut ring = vec![];
    for k in 0..6 {
        let r = a * (1.5 + 0.5 * k as f64);
        let (mut num, mut ana, mut w) = ([0.0; 2], [0.0; 2], 0.0);
        for t in 0..stress.len() {
            let cen = centroid(&tri_pts[t]);
            let (dx, dy) = (cen[0] - c[0], cen[1] - c[1]);
            if (dx.hypot(dy) - r).abs() > RING * r {
                continue;
            }
            let th = dy.atan2(dx);
            let (rr, tt, _) = polar(&stress[t], th);
            let (arr, att, _) = polar(&element_average(&tri_pts[t], lame), th);
            num[0] += area[t] * rr;
            num[1] += area[t] * tt;
            ana[0] += area[t] * arr;
            ana[1] += area[t] * att;
            w += area[t];
        }
        if w == 0.0 {
            return Err(Error::Other(format!(
                "lame: no triangle centroid near r = {r}"
            )));
        }
        let e_rr = (num[0] - ana[0]).abs() / ana[0].abs();
        let e_tt = (num[1] - ana[1]).abs() / ana[1].abs();
        worst = (worst.0.max(e_rr), worst.1.max(e_tt));
        ring.push((r / a, num[0] / w / p, num[1] / w / p));
        rows.push(
            Row::new()
                .param("r_over_a", (r / a * 100.0).round() / 100.0)
                .error("srr_rel", e_rr)
                .error("stt_rel", e_tt)
                .tolerance("srr_rel", 0.03)
                .tolerance("stt_rel", 0.03)
                .wall(wall),
        );
    }
    rows.insert(
        0,
        Row::new()
            .param("n_triangles", stress.len())
            .param("steps", steps)
            .param("residual", ratio)
            .error("srr_rel_max", worst.0)
            .error("stt_rel_max", worst.1)
            .tolerance("srr_rel_max", 0.03)
            .tolerance("stt_rel_max", 0.03)
            .wall(wall),
    );
    let mut report = Report::new("lame", rows, ratio < 10.0 * RELAX_TOL);
    let curve = |sign: f64| {
        (0..=60)
            .map(|i| 1.2 + 3.0 * i as f64 / 60.0)
            .map(|r| (r, sign / (r * r)))
            .collect::<Vec<_>>()
    };
    let series = vec![
        Series::new("σ_θθ/P Lamé", curve(1.0), Style::Line, 1),
        Series::new("σ_rr/P Lamé", curve(-1.0), Style::Line, 2),
        Series::new(
            "σ_θθ/P FDEM (ring means)",
            ring.iter().map(|r| (r.0, r.2)).collect(),
            Style::Points,
            1,
        ),
        Series::new(
            "σ_rr/P FDEM (ring means)",
            ring.iter().map(|r| (r.0, r.1)).collect(),
            Style::Points,
            2,
        ),
    ];
    report.files.extend(plot(
        opts,
        "lame",
        "lame: pressurised hole",
        "r / a",
        "stress / P",
        series,
    ));
    Ok(report)
}

/// Half-width of the rings of `lame`, as a fraction of r.
const RING: f64 = 0.1;

/// Reference vertex coordinates of every triangle of the model.
fn triangle_points(m: &fdem_scene::Model) -> Vec<[[f64; 2]; 3]> {
    m.disc
        .triangles
        .iter()
        .map(|n| n.map(|k| m.disc.nodes[k as usize]))
        .collect()
}

/// Average of a stress field over a triangle (edge-midpoint rule, exact for quadratics): what a
/// constant-strain element approximates.
fn element_average(p: &[[f64; 2]; 3], f: impl Fn([f64; 2]) -> [f64; 3]) -> [f64; 3] {
    let mut s = [0.0; 3];
    for k in 0..3 {
        let (a, b) = (p[k], p[(k + 1) % 3]);
        let v = f([0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])]);
        for i in 0..3 {
            s[i] += v[i] / 3.0;
        }
    }
    s
}

/// Cartesian [σxx, σyy, σxy] from polar components at angle θ.
fn polar_to_cartesian(rr: f64, tt: f64, rt: f64, th: f64) -> [f64; 3] {
    let (c, s) = (th.cos(), th.sin());
    [
        rr * c * c + tt * s * s - 2.0 * rt * c * s,
        rr * s * s + tt * c * c + 2.0 * rt * c * s,
        (rr - tt) * c * s + rt * (c * c - s * s),
    ]
}

/// Kirsch: polar stresses (σ_rr, σ_θθ, σ_rθ) around a traction-free hole of radius a under
/// far-field σxx, σyy (plane strain), θ from x.
pub fn kirsch(sxx: f64, syy: f64, a: f64, r: f64, theta: f64) -> (f64, f64, f64) {
    let (p0, s0) = (0.5 * (sxx + syy), 0.5 * (sxx - syy));
    let q = a * a / (r * r);
    let (c2, s2) = ((2.0 * theta).cos(), (2.0 * theta).sin());
    (
        p0 * (1.0 - q) + s0 * (1.0 - 4.0 * q + 3.0 * q * q) * c2,
        p0 * (1.0 + q) - s0 * (1.0 + 3.0 * q * q) * c2,
        -s0 * (1.0 + 2.0 * q - 3.0 * q * q) * s2,
    )
}

/// Kirsch hoop stress σ_θθ.
pub fn kirsch_hoop(sxx: f64, syy: f64, a: f64, r: f64, theta: f64) -> f64 {
    kirsch(sxx, syy, a, r, theta).1
}

pub fn run_kirsch(opts: &CaseOptions) -> Result<Report> {
    let model = load(opts, "kirsch")?;
    let sc = &model.scene.scene;
    let hole = sc
        .domain
        .holes
        .first()
        .ok_or_else(|| Error::Other("kirsch.toml: needs one hole".into()))?
        .clone();
    let ins = sc
        .insitu
        .clone()
        .ok_or_else(|| Error::Other("kirsch.toml: needs [insitu]".into()))?;
    let wall_tris: Vec<usize> = model
        .disc
        .faces
        .get("hole:0")
        .map(|f| f.iter().map(|f| f.triangle as usize).collect())
        .unwrap_or_default();
    let (res, wall) = timed(|| -> Result<_> {
        let mut s = solver(&model, opts)?;
        let (steps, ratio) = s.relax(RELAX_TOL, MAX_STEPS)?;
        Ok((s.element_stress(), triangle_points(&model), steps, ratio))
    });
    let (stress, tri_pts, steps, ratio) = res?;
    let (a, c) = (hole.radius, hole.center);
    let field = |x: [f64; 2]| {
        let (dx, dy) = (x[0] - c[0], x[1] - c[1]);
        let th = dy.atan2(dx);
        let (rr, tt, rt) = kirsch(ins.sxx, ins.syy, a, dx.hypot(dy), th);
        polar_to_cartesian(rr, tt, rt, th)
    };
    let wall_hoop = |th: f64| kirsch_hoop(ins.sxx, ins.syy, a, a, th);
    let scale = wall_hoop(0.0)
        .abs()
        .max(wall_hoop(std::f64::consts::FRAC_PI_2).abs());
    // Wall triangles: their hoop stress against the closed form at the wall (r = a) at the
    // centroid's angle (the asserted "hoop stress at the wall"), and, for information, against
    // the closed form averaged over the triangle.
    let (mut err_wall, mut err_elem, mut peak) = (0.0f64, 0.0f64, (0.0f64, 0.0f64));
    for &t in &wall_tris {
        let cen = centroid(&tri_pts[t]);
        let th = (cen[1] - c[1]).atan2(cen[0] - c[0]);
        let (_, tt, _) = polar(&stress[t], th);
        let (_, avg, _) = polar(&element_average(&tri_pts[t], field), th);
        err_wall = err_wall.max((tt - wall_hoop(th)).abs() / scale);
        err_elem = err_elem.max((tt - avg).abs() / scale);
        if tt.abs() > peak.0.abs() {
            peak = (tt, wall_hoop(th));
        }
    }
    let rows = vec![Row::new()
        .param("n_triangles", stress.len())
        .param("n_wall_triangles", wall_tris.len())
        .param("steps", steps)
        .param("residual", ratio)
        .param("peak_hoop_numerical", peak.0)
        .param("peak_hoop_closed_form", peak.1)
        .error("hoop_wall_rel", err_wall)
        .error("peak_rel", (peak.0 - peak.1).abs() / peak.1.abs())
        .error("hoop_element_average_rel", err_elem)
        .tolerance("hoop_wall_rel", 0.05)
        .tolerance("peak_rel", 0.05)
        .wall(wall)];
    Ok(Report::new(
        "kirsch",
        rows,
        !wall_tris.is_empty() && ratio < 10.0 * RELAX_TOL,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lame_ring_stresses_within_3_percent() {
        let r = run_lame(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }

    #[test]
    fn kirsch_wall_hoop_stress_within_5_percent() {
        let r = run_kirsch(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }

    #[test]
    fn kirsch_formula_gives_the_textbook_wall_values() {
        // Uniaxial compression S in x: −3S... at θ = 90° is 3× the far field, +S at θ = 0.
        let s = -1.0;
        assert!(
            (kirsch_hoop(s, 0.0, 1.0, 1.0, std::f64::consts::FRAC_PI_2) - 3.0 * s).abs() < 1e-12
        );
        assert!((kirsch_hoop(s, 0.0, 1.0, 1.0, 0.0) + s).abs() < 1e-12);
        assert!((kirsch_hoop(s, 0.0, 1.0, 1e6, 0.3) - s * 0.3f64.sin().powi(2)).abs() < 1e-9);
    }
}
