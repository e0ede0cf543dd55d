//! Line segments coloured by a value (fracture networks coloured by pressure) over grey
//! context lines (domain outline, holes), with a title and a colour bar.

use plotters::prelude::*;
use std::path::Path;

/// A segment from `a` to `b` (m) carrying `value`.
#[derive(Debug, Clone, Copy)]
pub struct Segment {
    pub a: [f64; 2],
    pub b: [f64; 2],
    pub value: f64,
}

/// The colour of `t` in [0, 1] on a perceptually ordered map (dark blue → yellow, close to
/// viridis at five stops).
pub fn colormap(t: f64) -> RGBColor {
    const STOPS: [(f64, [f64; 3]); 5] = [
        (0.0, [68.0, 1.0, 84.0]),
        (0.25, [59.0, 82.0, 139.0]),
        (0.5, [33.0, 145.0, 140.0]),
        (0.75, [94.0, 201.0, 98.0]),
        (1.0, [253.0, 231.0, 37.0]),
    ];
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let k = STOPS.iter().position(|s| s.0 >= t).unwrap_or(4).max(1);
    let (t0, c0) = STOPS[k - 1];
    let (t1, c1) = STOPS[k];
    let f = (t - t0) / (t1 - t0);
    let c = |i: usize| (c0[i] + f * (c1[i] - c0[i])).round() as u8;
    RGBColor(c(0), c(1), c(2))
}

/// Draws `context` lines in grey and `segments` coloured by value (range `[lo, hi]`, or the
/// segments' own range when `None`) to a PNG `width` pixels wide, keeping the aspect ratio of
/// the context's bounding box. Errors are text: a plot must not stop a run.
pub fn save_segments_png(
    context: &[([f64; 2], [f64; 2])],
    segments: &[Segment],
    range: Option<(f64, f64)>,
    title: &str,
    value_label: &str,
    path: &Path,
    width: u32,
) -> Result<(), String> {
    crate::ensure_font();
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for (a, b) in context
        .iter()
        .copied()
        .chain(segments.iter().map(|s| (s.a, s.b)))
    {
        for p in [a, b] {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
    }
    if !(x0 < x1 && y0 < y1) {
        return Err(format!("{}: nothing to draw", path.display()));
    }
    let (lo, hi) = range.unwrap_or_else(|| {
        segments.iter().fold((f64::MAX, f64::MIN), |(l, h), s| {
            (l.min(s.value), h.max(s.value))
        })
    });
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else {
        (lo.min(0.0), lo.max(0.0) + 1.0)
    };
    let (margin, bar_w, title_h) = (12u32, 110u32, 40u32);
    let plot_w = width.saturating_sub(2 * margin + bar_w).max(100);
    let scale = plot_w as f64 / (x1 - x0);
    let plot_h = ((y1 - y0) * scale).ceil() as u32;
    let height = plot_h + 2 * margin + title_h;
    let e = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    root.draw(&Text::new(
        title.to_string(),
        (margin as i32, 10),
        ("sans-serif", 20).into_font(),
    ))
    .map_err(|x| e(&x))?;
    let top = (margin + title_h) as i32;
    let px = |p: [f64; 2]| {
        (
            margin as i32 + ((p[0] - x0) * scale) as i32,
            top + plot_h as i32 - ((p[1] - y0) * scale) as i32,
        )
    };
    let grey = RGBColor(150, 150, 150);
    for &(a, b) in context {
        root.draw(&PathElement::new(vec![px(a), px(b)], grey.stroke_width(1)))
            .map_err(|x| e(&x))?;
    }
    for s in segments {
        let c = colormap((s.value - lo) / (hi - lo));
        root.draw(&PathElement::new(vec![px(s.a), px(s.b)], c.stroke_width(3)))
            .map_err(|x| e(&x))?;
    }
    // Colour bar.
    let bx = (margin + plot_w + 20) as i32;
    let bh = plot_h.clamp(60, 400) as i32;
    for k in 0..bh {
        let t = 1.0 - k as f64 / (bh - 1) as f64;
        root.draw(&Rectangle::new(
            [(bx, top + k), (bx + 18, top + k + 1)],
            colormap(t).filled(),
        ))
        .map_err(|x| e(&x))?;
    }
    let font = ("sans-serif", 13).into_font();
    for (t, y) in [
        (hi, top),
        (0.5 * (lo + hi), top + bh / 2),
        (lo, top + bh - 12),
    ] {
        root.draw(&Text::new(format!("{t:.3e}"), (bx + 22, y), font.clone()))
            .map_err(|x| e(&x))?;
    }
    root.draw(&Text::new(
        value_label.to_string(),
        (bx - 4, top + bh + 8),
        font,
    ))
    .map_err(|x| e(&x))?;
    root.present().map_err(|x| e(&x))
}
