//! `fdem bench contact`: detection and force time versus the number of boundary triangles.

use crate::{contact_forces, ContactLaw, Detector, FrictionState};
use fdem_scene::report::{timed, Case, CaseOptions, Report, Row};

/// Benchmark cases of this crate.
pub fn bench_cases() -> Vec<Case> {
    vec![Case {
        name: "contact",
        about: "NBS detection and contact force time per step vs N (1k–500k triangles)",
        run,
    }]
}

/// A lattice of separate triangles (no shared nodes): squares of side h split into two, each
/// triangle shrunk by 2 % about its centroid and then pushed 1 % of h toward its neighbour, so
/// neighbours overlap slightly and every triangle has contact work to do.
pub fn lattice(n_triangles: usize) -> (Vec<[f64; 2]>, Vec<[u32; 3]>) {
    let side = ((n_triangles / 2) as f64).sqrt().ceil() as usize;
    let h = 1.0;
    let mut x = vec![];
    let mut t = vec![];
    for j in 0..side {
        for i in 0..side {
            let (x0, y0) = (i as f64 * h, j as f64 * h);
            let quads = [
                [[x0, y0], [x0 + h, y0], [x0 + h, y0 + h]],
                [[x0, y0], [x0 + h, y0 + h], [x0, y0 + h]],
            ];
            for (k, q) in quads.iter().enumerate() {
                if t.len() == n_triangles {
                    break;
                }
                let c = [
                    (q[0][0] + q[1][0] + q[2][0]) / 3.0,
                    (q[0][1] + q[1][1] + q[2][1]) / 3.0,
                ];
                let shift = if k == 0 { 0.01 * h } else { -0.01 * h };
                let base = x.len() as u32;
                for p in q {
                    x.push([
                        c[0] + 0.98 * (p[0] - c[0]) - shift,
                        c[1] + 0.98 * (p[1] - c[1]) + shift,
                    ]);
                }
                t.push([base, base + 1, base + 2]);
            }
        }
    }
    (x, t)
}

fn run(opts: &CaseOptions) -> fdem_scene::Result<Report> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads)
        .build()
        .map_err(|e| fdem_scene::Error::Other(e.to_string()))?;
    let mut rows = vec![];
    for n in [1_000usize, 10_000, 100_000, 500_000] {
        let (x, t) = lattice(n);
        let active: Vec<u32> = (0..t.len() as u32).collect();
        let reps = (2_000_000 / n).clamp(3, 200);
        let row = pool.install(|| {
            let mut det = Detector::new(0.05);
            let (_, detect_s) = timed(|| {
                for _ in 0..reps {
                    det.detections = 0;
                    det.update(&x, &t, &active, |_, _| false);
                }
            });
            let mut state = FrictionState::default();
            state.realign(&det.pairs);
            let law = ContactLaw {
                penalty: 1e10,
                friction: 0.5,
                shear_stiffness: 1e10,
            };
            let v = vec![[0.0; 2]; x.len()];
            let mut f = vec![[0.0; 2]; x.len()];
            let mut touching = 0;
            let (_, force_s) = timed(|| {
                for _ in 0..reps {
                    touching =
                        contact_forces(&x, &v, 1e-6, &t, &det, &mut state, &law, &mut f).touching;
                }
            });
            let (detect, force) = (detect_s / reps as f64, force_s / reps as f64);
            Row::new()
                .param("n_triangles", n)
                .param("threads", rayon::current_num_threads())
                .metric("detect_s", detect)
                .metric("detect_ns_per_triangle", 1e9 * detect / n as f64)
                .metric("force_s", force)
                .metric("force_ns_per_triangle", 1e9 * force / n as f64)
                .metric("candidate_pairs", det.pairs.len() as f64)
                .metric("touching_pairs", touching as f64)
                .wall(detect_s + force_s)
        });
        rows.push(row);
    }
    Ok(Report::new("contact", rows, true))
}
