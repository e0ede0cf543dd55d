//! Tests of the solver: thread determinism, input errors, pressure paths, time-step API.

use super::*;

/// Runs a fully jointed 8k-triangle plate hit by a violent velocity field (joints soften and
/// break) on `threads` threads.
fn run(threads: usize) -> (Vec<[f64; 2]>, Vec<bool>, usize) {
    let model = crate::bench::jointed_square((4.0f64 / 8000.0).sqrt()).unwrap();
    let mut s = SolidSolver::new(&model).unwrap();
    assert!(!s.serial, "the test must exercise the parallel path");
    s.set_threads(threads).unwrap();
    let v: Vec<[f64; 2]> = s
        .reference_positions()
        .iter()
        .map(|&[x, y]| {
            [
                20.0 * (17.0 * y).sin() * (5.0 * x).cos(),
                20.0 * (13.0 * x).cos(),
            ]
        })
        .collect();
    s.set_velocities(&v).unwrap();
    s.advance(800).unwrap();
    let a = s.apertures();
    (s.positions(), a.broken, s.n_broken())
}

#[test]
fn results_are_bit_identical_with_1_and_2_threads() {
    let (x1, b1, n1) = run(1);
    let (x2, b2, n2) = run(2);
    assert!(
        n1 > 0,
        "no joint broke: the test does not reach the softening branch"
    );
    assert_eq!(n1, n2);
    assert_eq!(b1, b2);
    for (p, q) in x1.iter().zip(&x2) {
        assert_eq!(p[0].to_bits(), q[0].to_bits());
        assert_eq!(p[1].to_bits(), q[1].to_bits());
    }
}

#[test]
fn fluid_stiffness_shortens_the_critical_step() {
    let model = crate::bench::jointed_square(0.2).unwrap();
    let mut s = SolidSolver::new(&model).unwrap();
    let n = model.network.n_nodes();
    let base = s.critical_step().dt;
    assert_eq!(s.critical_step_with(&vec![0.0; n]).unwrap(), base);
    // DESIGN §7: K_w l/δ = 2.2e9 × 0.2 / 5e-5 = 8.8e12 N/m, far stiffer than the joints.
    let stiff = s.critical_step_with(&vec![8.8e12; n]).unwrap();
    assert!(stiff < 0.5 * base, "{stiff} vs {base}");
    assert!(s.critical_step_with(&vec![-1.0; n]).is_err());
    assert!(s.set_dt(2.0 * base).is_err());
    s.set_dt(0.5 * stiff).unwrap();
    assert_eq!(s.dt(), 0.5 * stiff);
}

#[test]
fn wrong_pressure_length_is_an_error_not_a_panic() {
    let model = crate::bench::jointed_square(0.2).unwrap();
    let mut s = SolidSolver::new(&model).unwrap();
    let n = model.network.n_nodes();
    assert!(s.set_pressure(&vec![0.0; n + 1]).is_err());
    assert!(s.set_pressure(&vec![f64::NAN; n]).is_err());
    let a = s.apertures();
    assert_eq!(a.start.len(), model.network.n_edges());
    assert!(
        a.start.iter().chain(&a.end).all(|&v| v == 0.0),
        "intact joints have zero aperture"
    );
}

const CRACK: &str = r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
size_near = 0.02
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 1000.0
[[fractures]]
from = [0.3, 0.5]
to = [0.7, 0.5]
PRESSURE
[[wells]]
points = [[0.1, 0.1], [0.1, 0.3]]
aperture = 0.02
"#;

#[test]
fn network_pressure_loads_like_the_scene_fracture_pressure_and_wells_report_their_aperture() {
    let with = crate::verify::inline("a", &CRACK.replace("PRESSURE", "pressure = 2.0e6")).unwrap();
    let without = crate::verify::inline("b", &CRACK.replace("PRESSURE", "")).unwrap();
    let mut a = SolidSolver::new(&with).unwrap();
    let mut b = SolidSolver::new(&without).unwrap();
    let mut p = vec![0.0; without.network.n_nodes()];
    for (j, f) in without.disc.joints.fracture.iter().enumerate() {
        if f.is_some() {
            for v in without.disc.joints.vertices[j] {
                let node = without
                    .network
                    .node_vertex
                    .iter()
                    .position(|&w| w == v)
                    .unwrap();
                p[node] = 2.0e6;
            }
        }
    }
    b.set_pressure(&p).unwrap();
    a.advance(300).unwrap();
    b.advance(300).unwrap();
    assert_eq!(a.positions(), b.positions());
    let ap = a.apertures();
    let nj = with.disc.joints.len();
    assert_eq!(ap.start.len(), with.network.n_edges());
    assert!(
        ap.start[..nj].iter().any(|&w| w > 0.0),
        "the pressurised crack must open"
    );
    assert!(
        ap.broken[..nj].iter().all(|&b| b),
        "preset joints are broken"
    );
    assert!(nj < ap.start.len());
    for e in nj..ap.start.len() {
        assert_eq!((ap.start[e], ap.end[e], ap.broken[e]), (0.02, 0.02, true));
    }
}

const HOLE: &str = r#"
[domain]
origin = [-1.0, -1.0]
width = 2.0
height = 2.0
[[domain.holes]]
center = [0.0, 0.0]
radius = 0.1
[mesh]
size = 0.2
size_near = 0.03
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 1000.0
LOAD
"#;

#[test]
fn fluid_pressure_on_a_hole_loads_like_a_boundary_pressure() {
    let p = 5.0e6;
    let by_boundary = crate::verify::inline(
        "a",
        &HOLE.replace("LOAD", "[[boundary]]\nedge = \"hole:0\"\npressure = 5.0e6"),
    )
    .unwrap();
    let fluid = "[fluid]\nbulk_modulus = 2.0e9\nviscosity = 1.0e-3\ninitial_aperture = 1.0e-5\n[[injection]]\nhole = 0\npressure = 5.0e6";
    let by_fluid = crate::verify::inline("b", &HOLE.replace("LOAD", fluid)).unwrap();
    let mut a = SolidSolver::new(&by_boundary).unwrap();
    let mut b = SolidSolver::new(&by_fluid).unwrap();
    let n = by_fluid.network.n_nodes();
    assert!(n > 0 && by_fluid.network.node_hole.iter().all(|h| *h == Some(0)));
    b.set_pressure(&vec![p; n]).unwrap();
    a.advance(200).unwrap();
    b.advance(200).unwrap();
    assert_eq!(a.positions(), b.positions());
}

#[test]
fn a_preset_crack_under_compression_stays_closed_on_its_penalty() {
    // Compression σyy = −10 MPa across a horizontal preset crack, relaxed from zero stress: the
    // broken joints carry it through their normal penalty (contact mode "joints"), so the faces
    // interpenetrate only by about σ h₀ / p and report zero aperture.
    let text = r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
size_near = 0.03
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
damping = 3000.0
[[fractures]]
from = [0.2, 0.5]
to = [0.8, 0.5]
[insitu]
syy = -10.0e6
init = "relax"
"#;
    let model = crate::verify::inline("closed", text).unwrap();
    let s = SolidSolver::new(&model).unwrap();
    let a = s.apertures();
    assert!(
        a.start.iter().chain(&a.end).all(|&w| w == 0.0),
        "closed crack must have zero aperture"
    );
    let p = s.joint_law.p;
    for k in 0..s.joints.len() {
        let x = s.joints.nodes[k].map(|q| s.x[q as usize]);
        let (o, _) = crate::joint::end_separation(&x);
        let limit = 3.0 * 10.0e6 * s.joints.h0[k] / p;
        assert!(
            o.iter().all(|&o| o <= 0.0 && o > -limit),
            "opening {o:?} vs −{limit}"
        ); // 0 at the tips (one node)
    }
}

/// With `[joints] flow = "softening"`, a re-run of an implicit window keeps open to flow every
/// joint that is open now (softening past its peak or broken), as it keeps the broken ones: the
/// set the fluid flows through only grows from one iteration to the next.
#[test]
fn a_re_run_keeps_the_joints_that_opened_to_flow_by_softening() {
    let model = crate::bench::jointed_square((4.0f64 / 2000.0).sqrt()).unwrap();
    let mut s = SolidSolver::new(&model).unwrap();
    s.joint_law.flow_softening = true;
    let start = s.snapshot();
    let v: Vec<[f64; 2]> = s
        .reference_positions()
        .iter()
        .map(|&[x, y]| [5.0 * (17.0 * y).sin(), 5.0 * (13.0 * x).cos()])
        .collect();
    s.set_velocities(&v).unwrap();
    let open = |s: &SolidSolver| -> Vec<bool> {
        (0..s.joints.broken.len())
            .map(|k| {
                s.joint_law
                    .open_to_flow(s.joints.broken[k], &s.joints.damage[k])
            })
            .collect()
    };
    let softening = |s: &SolidSolver| {
        open(s)
            .iter()
            .zip(&s.joints.broken)
            .filter(|(o, b)| **o && !**b)
            .count()
    };
    let mut steps = 0;
    while softening(&s) == 0 && steps < 2000 {
        s.advance(10).unwrap();
        steps += 10;
    }
    let now = open(&s);
    let n_soft = softening(&s);
    assert!(n_soft > 0, "no joint softened in {steps} steps");
    s.restore_keeping_breaks(&start);
    assert_eq!(open(&s), now, "{n_soft} softening joints");
    s.restore(&start);
    assert!(open(&s).iter().filter(|&&o| o).count() < now.iter().filter(|&&o| o).count());
}

/// `advance_ramp` is the constant-pressure steps when the two ends agree (bit for bit), and
/// otherwise step k of n loads the faces with from + (k/n)(to − from) — the same as setting
/// that pressure before each single step — and leaves `to` in force.
#[test]
fn ramped_pressure_is_the_stepwise_interpolation_and_equal_ends_change_nothing() {
    let model = crate::verify::inline("r", &CRACK.replace("PRESSURE", "")).unwrap();
    let n = model.network.n_nodes();
    let to: Vec<f64> = (0..n).map(|i| 1.0e6 + 1.0e4 * i as f64).collect();
    let from: Vec<f64> = to.iter().map(|p| 0.25 * p).collect();
    let fresh = || {
        let mut s = SolidSolver::new(&model).unwrap();
        s.set_pressure(&to).unwrap();
        s
    };
    let (mut held, mut same) = (fresh(), fresh());
    held.advance(40).unwrap();
    same.advance_ramp(40, &to).unwrap();
    assert_eq!(held.positions(), same.positions());

    let (mut ramp, mut manual) = (fresh(), fresh());
    ramp.advance_ramp(40, &from).unwrap();
    for k in 0..40 {
        let s = k as f64 / 40.0;
        let p: Vec<f64> = from
            .iter()
            .zip(&to)
            .map(|(&a, &b)| a + s * (b - a))
            .collect();
        manual.set_pressure(&p).unwrap();
        manual.step().unwrap();
    }
    manual.set_pressure(&to).unwrap();
    // The single steps form the monitoring sums at every step; positions do not depend on that.
    assert_eq!(ramp.positions(), manual.positions());
    assert_ne!(
        ramp.positions(),
        held.positions(),
        "the ramp must load differently"
    );
    assert_eq!(ramp.pressure(), &to[..]);
    assert!(ramp.advance_ramp(1, &from[1..]).is_err());
}

/// Selective mass scaling keeps the coupled critical step at `f` × the solid's own however
/// stiff the fluid (DESIGN §7's 8.8e12 N/m), and a stiffness of zero gives every node its own
/// mass back (the same steps, bit for bit, as a solver never scaled).
#[test]
fn mass_scaling_keeps_the_step_and_undoes_itself() {
    let model = crate::bench::jointed_square(0.2).unwrap();
    let mut s = SolidSolver::new(&model).unwrap();
    let n = model.network.n_nodes();
    let base = s.critical_step().dt;
    let stiff = vec![8.8e12; n];
    let unscaled = s.critical_step_with(&stiff).unwrap();
    assert!(unscaled < 0.5 * base, "{unscaled} vs {base}");
    s.scale_face_masses(&stiff, 0.7).unwrap();
    let scaled = s.critical_step_with(&stiff).unwrap();
    assert!(
        (scaled / base - 0.7).abs() < 1e-9 * 0.7 || scaled > 0.7 * base,
        "{scaled} vs 0.7 × {base}"
    );
    assert!(scaled < base);
    assert!(s.scale_face_masses(&stiff, 1.0).is_err());
    assert!(s.scale_face_masses(&stiff[1..], 0.7).is_err());

    s.scale_face_masses(&vec![0.0; n], 0.7).unwrap();
    assert_eq!(s.critical_step_with(&stiff).unwrap(), unscaled);
    let mut fresh = SolidSolver::new(&model).unwrap();
    let v: Vec<[f64; 2]> = s
        .reference_positions()
        .iter()
        .map(|&[x, y]| [y, -x])
        .collect();
    for t in [&mut s, &mut fresh] {
        t.set_velocities(&v).unwrap();
        t.advance(50).unwrap();
    }
    assert_eq!(s.positions(), fresh.positions());
}

/// The fluid's part of ω² on a crack across a unit square opened by 1 mm, as (the per-FDEM-node
/// bound, the vertex bound 2 k_f / m, λ_max(M⁻¹ K_f)), K_f assembled independently of the
/// bounds' algebra: the nodal forces per unit pressure of each network node from
/// [`SolidSolver::internal_forces`] (the face loads of eqs. 16–18 as the solver applies them)
/// and the derivatives of each node's fluid volume V_i = Σ ¼ (w_start + w_end) l by finite
/// differences of the apertures the solver reports; λ_max by power iteration.
fn face_bounds(joints: &str) -> (f64, f64, f64) {
    use crate::coupled_step::{ExchangeView, StepRule};
    let text = format!(
        r#"
[domain]
width = 1.0
height = 1.0
[mesh]
size = 0.1
size_near = 0.05
[solid]
density = 2500.0
young = 10.0e9
poisson = 0.25
[[fractures]]
from = [0.0, 0.5]
to = [1.0, 0.5]
{joints}
"#
    );
    let model = crate::verify::inline("open", &text).unwrap();
    let mut s = SolidSolver::new(&model).unwrap();
    // The block above the crack moves up rigidly by 1 mm (no element strains).
    let w = 1e-3;
    let mut moved = std::collections::BTreeSet::new();
    for t in &s.triangles.nodes {
        let cy: f64 = t.iter().map(|&q| s.x_ref[q as usize][1]).sum::<f64>() / 3.0;
        if cy > 0.5 {
            moved.extend(t.iter().copied());
        }
    }
    for &q in &moved {
        s.x[q as usize][1] += w;
    }
    let net = &model.network;
    let (kw, d0) = (2.2e9, 5e-5);
    let rule = StepRule {
        fixed_dt: None,
        safety: 1.0,
        fluid: Some((kw, d0)),
        mass_scaling: 0.0,
        bound: Default::default(),
    };
    let a = s.apertures();
    let pressure: Vec<f64> = (0..net.n_nodes() as u32)
        .map(|i| {
            let wet = net
                .edge_nodes
                .iter()
                .enumerate()
                .any(|(e, ends)| a.broken[e] && ends.contains(&i));
            if wet {
                1e6
            } else {
                0.0
            }
        })
        .collect();
    let view = ExchangeView {
        aperture_start: &a.start,
        aperture_end: &a.end,
        edge_length: &a.length,
        broken: &a.broken,
        pressure: &pressure,
    };
    let faces = rule.face_stiffening(net, &view);
    assert!(faces.wet.len() >= 15, "{} wet edges", faces.wet.len());
    let w_solid2 = s.critical_step().omega_max.powi(2);
    let omega2 = |dt: f64| (2.0 / dt).powi(2) - w_solid2;
    let bound = omega2(s.critical_step_faces(&faces.c, &faces.wet).unwrap());
    let vertex = omega2(s.critical_step_with(&faces.k).unwrap());

    let volumes = |s: &SolidSolver| -> Vec<f64> {
        let a = s.apertures();
        let mut v = vec![0.0; net.n_nodes()];
        for (e, &[i, j]) in net.edge_nodes.iter().enumerate() {
            if a.broken[e] && pressure[i as usize] > 0.0 && pressure[j as usize] > 0.0 {
                let ve = 0.5 * (a.start[e].max(d0) + a.end[e].max(d0)) * a.length[e];
                v[i as usize] += 0.5 * ve;
                v[j as usize] += 0.5 * ve;
            }
        }
        v
    };
    let v0 = volumes(&s);
    let wet: Vec<usize> = (0..net.n_nodes()).filter(|&i| v0[i] > 0.0).collect();
    let dofs: Vec<(usize, usize)> = s
        .joints
        .nodes
        .iter()
        .zip(&s.joints.broken)
        .filter(|(_, &b)| b)
        .flat_map(|(n, _)| n.iter().flat_map(|&q| [(q as usize, 0), (q as usize, 1)]))
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .collect();
    // g[r][d] = ∂V_i/∂x_d by central differences (V is linear in x above the floor δ₀).
    let h = 1e-7;
    let mut g = vec![vec![0.0; dofs.len()]; wet.len()];
    for (d, &(q, c)) in dofs.iter().enumerate() {
        let x0 = s.x[q][c];
        s.x[q][c] = x0 + h;
        let vp = volumes(&s);
        s.x[q][c] = x0 - h;
        let vm = volumes(&s);
        s.x[q][c] = x0;
        for (r, &i) in wet.iter().enumerate() {
            g[r][d] = (vp[i] - vm[i]) / (2.0 * h);
        }
    }
    // f[r][d] = ∂F_d/∂p_i: the internal forces with p_i = 1 MPa minus those without, per Pa.
    let internal = |s: &mut SolidSolver, p: &[f64]| -> Vec<[f64; 2]> {
        s.set_pressure(p).unwrap();
        let f = s.internal_forces();
        let mut by_internal = vec![[0.0; 2]; f.len()];
        for (d, v) in f.into_iter().enumerate() {
            by_internal[s.perm.node_index[d] as usize] = v;
        }
        by_internal
    };
    let zero = vec![0.0; net.n_nodes()];
    let base = internal(&mut s, &zero);
    let mut f = vec![vec![0.0; dofs.len()]; wet.len()];
    for (r, &i) in wet.iter().enumerate() {
        let mut p = zero.clone();
        p[i] = 1e6;
        let loaded = internal(&mut s, &p);
        for (d, &(q, c)) in dofs.iter().enumerate() {
            f[r][d] = (loaded[q][c] - base[q][c]) / 1e6;
        }
    }
    // Power iteration on M⁻¹ K_f, K_f = Σ_i (K_w / V_i) f_i g_iᵀ.
    let mut x: Vec<f64> = (0..dofs.len()).map(|d| 1.0 + (d % 7) as f64).collect();
    let mut lambda = 0.0;
    for _ in 0..1000 {
        let mut y = vec![0.0; dofs.len()];
        for (r, &i) in wet.iter().enumerate() {
            let gx: f64 = g[r].iter().zip(&x).map(|(a, b)| a * b).sum();
            for d in 0..dofs.len() {
                y[d] += kw / v0[i] * f[r][d] * gx;
            }
        }
        for (d, &(q, _)) in dofs.iter().enumerate() {
            y[d] *= s.inv_mass[q];
        }
        let norm = y.iter().map(|v| v * v).sum::<f64>().sqrt();
        let xn = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        lambda = norm / xn;
        x = y.iter().map(|v| v / norm).collect();
    }
    (bound, vertex, lambda)
}

/// The per-FDEM-node bound on the fluid's stiffening of the faces (DESIGN §7) holds
/// (≥ λ_max(M⁻¹ K_f)) and is not far above it, on a continuum mesh — where one FDEM node per
/// side carries both edges of a crack vertex, so it is about the vertex bound 2 k_f / m — and on
/// a mesh jointed everywhere (every triangle its own nodes, as in the §6.1 scenes), where each
/// face node carries one edge and the bound is half the vertex bound or less (measured: 0.42, and
/// 1.17 × λ_max; on the continuum 1.02 × the vertex bound and 1.53 × λ_max).
#[test]
fn the_face_bound_holds_and_lies_well_below_the_vertex_bound_where_every_triangle_has_its_nodes() {
    let (bound, vertex, lambda) = face_bounds("");
    eprintln!("continuum: bound {bound:e}, vertex {vertex:e}, λ_max {lambda:e}");
    assert!(
        lambda > 0.0 && bound >= lambda,
        "{bound:e} < λ_max {lambda:e}"
    );
    assert!(bound < 3.0 * lambda, "{bound:e} far above λ_max {lambda:e}");
    assert!(
        bound < 1.2 * vertex && bound > 0.8 * vertex,
        "{bound:e} vs {vertex:e}"
    );

    let joints = "[joints]\nzones = [[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]]\ntensile_strength = 1.0e6\ncohesion = 2.0e6\nfriction_angle = 30.0\nGI = 10.0\nGII = 50.0\n";
    let (bound, vertex, lambda) = face_bounds(joints);
    eprintln!("jointed: bound {bound:e}, vertex {vertex:e}, λ_max {lambda:e}");
    assert!(
        lambda > 0.0 && bound >= lambda,
        "{bound:e} < λ_max {lambda:e}"
    );
    assert!(bound < 3.0 * lambda, "{bound:e} far above λ_max {lambda:e}");
    assert!(bound < 0.75 * vertex, "{bound:e} vs {vertex:e}");
}

/// `set_pressure` rewrites only the joint ends whose network node changed: after any sequence
/// of pressures the joints carry what a fresh solver given the last one carries.
#[test]
fn set_pressure_after_other_pressures_loads_the_joints_like_a_fresh_solver() {
    let model = crate::bench::jointed_square(0.2).unwrap();
    let n = model.network.n_nodes();
    let mut a = SolidSolver::new(&model).unwrap();
    let first: Vec<f64> = (0..n).map(|i| 1e5 * (i % 5) as f64).collect();
    let last: Vec<f64> = (0..n)
        .map(|i| {
            if i % 3 == 0 {
                first[i]
            } else {
                2e5 * (i % 7) as f64
            }
        })
        .collect();
    a.set_pressure(&first).unwrap();
    a.set_pressure(&last).unwrap();
    let mut b = SolidSolver::new(&model).unwrap();
    b.set_pressure(&last).unwrap();
    assert!(a.joints.pressure.iter().any(|p| p[0] != 0.0 || p[1] != 0.0));
    for (k, (pa, pb)) in a.joints.pressure.iter().zip(&b.joints.pressure).enumerate() {
        let want = a.joint_net[k].map(|q| if q == u32::MAX { 0.0 } else { last[q as usize] });
        assert_eq!(pa.map(f64::to_bits), pb.map(f64::to_bits), "joint {k}");
        assert_eq!(pa.map(f64::to_bits), want.map(f64::to_bits), "joint {k}");
    }
}
