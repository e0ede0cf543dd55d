//! Line segments coloured by a value (fracture networks coloured by pressure) over grey
//! context lines (domain outline, holes), with a title and a colour bar (drawn by `map`).

use plotters::prelude::RGBColor;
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
/// the context's bounding box, or of `view` (`[[x0, y0], [x1, y1]]`, m) when given. Errors are
/// text: a plot must not stop a run.
#[allow(clippy::too_many_arguments)]
pub fn save_segments_png(
    context: &[([f64; 2], [f64; 2])],
    segments: &[Segment],
    range: Option<(f64, f64)>,
    view: Option<[[f64; 2]; 2]>,
    title: &str,
    value_label: &str,
    path: &Path,
    width: u32,
) -> Result<(), String> {
    let map = crate::map::Map {
        title,
        value_label,
        view,
        range,
        context,
        segments,
        ..Default::default()
    };
    crate::map::save_map_png(&map, path, width)
}
