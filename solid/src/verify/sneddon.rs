//! `sneddon`: a pressurised preset crack; opening against w(s) = 4(1−ν²)p/E · √(L²/4 − s²).

use super::{load, plot, solver};
use fdem_plot::{Series, Style};
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::{Error, Result};

const RELAX_TOL: f64 = 1e-6;
const MAX_STEPS: u64 = 400_000;

pub fn run(opts: &CaseOptions) -> Result<Report> {
    let model = load(opts, "sneddon")?;
    let sc = &model.scene.scene;
    let frac = sc
        .fractures
        .first()
        .ok_or_else(|| Error::Other("sneddon.toml: needs one fracture".into()))?
        .clone();
    let solid = sc
        .solid
        .clone()
        .ok_or_else(|| Error::Other("sneddon.toml: needs [solid]".into()))?;
    let (res, wall) = timed(|| -> Result<_> {
        let mut s = solver(&model, opts)?;
        let (steps, ratio) = s.relax(RELAX_TOL, MAX_STEPS)?;
        Ok((s.apertures(), steps, ratio))
    });
    let (ap, steps, ratio) = res?;
    let (c, d) = (frac.from, frac.to);
    let len = (d[0] - c[0]).hypot(d[1] - c[1]);
    let mid = [0.5 * (c[0] + d[0]), 0.5 * (c[1] + d[1])];
    // Opening per mesh vertex: mean over the crack joints ending there.
    let mut sum: std::collections::BTreeMap<u32, (f64, u32)> = Default::default();
    let mut n_elems = 0;
    for (j, f) in model.disc.joints.fracture.iter().enumerate() {
        if f.is_none() {
            continue;
        }
        n_elems += 1;
        let v = model.disc.joints.vertices[j];
        for (k, w) in [(v[0], ap.start[j]), (v[1], ap.end[j])] {
            let e = sum.entry(k).or_insert((0.0, 0));
            e.0 += w;
            e.1 += 1;
        }
    }
    let coef = 4.0 * (1.0 - solid.poisson * solid.poisson) * frac.pressure / solid.young;
    let (mut max_rel, mut l2n, mut l2d, mut count) = (0.0f64, 0.0, 0.0, 0);
    let mut profile = vec![];
    for (&v, &(w, n)) in &sum {
        let p = model.mesh.points[v as usize];
        let s = (p[0] - mid[0]).hypot(p[1] - mid[1]);
        let w = w / n as f64;
        let an = coef * (0.25 * len * len - s * s).max(0.0).sqrt();
        let signed = if (p[0] - mid[0]) * (d[0] - c[0]) + (p[1] - mid[1]) * (d[1] - c[1]) < 0.0 {
            -s
        } else {
            s
        };
        profile.push((signed, w, an));
        if s <= 0.4 * len {
            max_rel = max_rel.max((w - an).abs() / an);
            l2n += (w - an).powi(2);
            l2d += an * an;
            count += 1;
        }
    }
    let rows = vec![Row::new()
        .param("n_triangles", model.disc.triangles.len())
        .param("elements_along_crack", n_elems)
        .param("points_compared", count)
        .param("steps", steps)
        .param("residual", ratio)
        .error("max_rel", max_rel)
        .error("l2_rel", (l2n / l2d).sqrt())
        .tolerance("max_rel", 0.03)
        .wall(wall)];
    let mut report = Report::new("sneddon", rows, n_elems >= 40 && ratio < 10.0 * RELAX_TOL);
    profile.sort_by(|a, b| a.0.total_cmp(&b.0));
    let fine: Vec<(f64, f64)> = (0..=200)
        .map(|i| {
            let s = -0.5 * len + len * i as f64 / 200.0;
            (
                s / len,
                coef * (0.25 * len * len - s * s).max(0.0).sqrt() * 1e6,
            )
        })
        .collect();
    let series = vec![
        Series::new("Sneddon 4(1−ν²)p/E √(L²/4 − s²)", fine, Style::Line, 1),
        Series::new(
            "FDEM (vertex openings)",
            profile.iter().map(|p| (p.0 / len, p.1 * 1e6)).collect(),
            Style::Points,
            0,
        ),
    ];
    report.files.extend(plot(
        opts,
        "sneddon",
        "sneddon: pressurised crack, 60 elements",
        "s / L",
        "opening (µm)",
        series,
    ));
    Ok(report)
}

#[cfg(test)]
mod tests {
    #[test]
    fn sneddon_opening_within_3_percent_over_middle_80_percent() {
        let r = super::run(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }
}
