//! Contact mode "full" (issue 5): `contact-rest`, `contact-slide`, `contact-impact`,
//! `contact-fragment`. Each loads `scenes/contact_*.toml` (its header states the setting and
//! the tolerance) and compares with a closed-form prediction.

use super::{load, solver};
use fdem_scene::geometry::{centroid, signed_area as tri_area};
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::{Model, Result};

/// FDEM nodes (model ids) of the triangles whose centroid satisfies `inside`.
fn nodes_where(model: &Model, inside: impl Fn([f64; 2]) -> bool) -> Vec<u32> {
    let d = &model.disc;
    let mut out: Vec<u32> = d
        .triangles
        .iter()
        .filter(|t| inside(centroid(&t.map(|n| d.nodes[n as usize]))))
        .flatten()
        .copied()
        .collect();
    out.sort_unstable();
    out.dedup();
    out
}

/// Mass-weighted mean of `v` over `nodes`.
fn mean(nodes: &[u32], mass: &[f64], v: &[[f64; 2]]) -> [f64; 2] {
    let (mut m, mut s) = (0.0, [0.0; 2]);
    for &n in nodes {
        let (mi, vi) = (mass[n as usize], v[n as usize]);
        m += mi;
        s[0] += mi * vi[0];
        s[1] += mi * vi[1];
    }
    [s[0] / m, s[1] / m]
}

/// `contact-rest`: the interface overlap at rest equals W / (p Σ k_e) within 2%, and never
/// exceeds twice it.
pub fn run_rest(opts: &CaseOptions) -> Result<Report> {
    let model = load(opts, "contact_rest")?;
    let (res, wall) = timed(|| rest(&model, opts));
    let (measured, predicted, max_ratio) = res?;
    let row = Row::new()
        .param("scene", "contact_rest")
        .param("predicted_overlap_m", predicted)
        .param("measured_overlap_m", measured)
        .error("overlap_rel", (measured - predicted).abs() / predicted)
        .tolerance("overlap_rel", 0.02)
        .error("max_overlap_over_static", max_ratio)
        .tolerance("max_overlap_over_static", 2.0)
        .wall(wall);
    Ok(Report::new("contact-rest", vec![row], true))
}

/// Runs the rest case; returns (final weighted overlap, predicted overlap, max overlap /
/// predicted), overlaps in m.
fn rest(model: &Model, opts: &CaseOptions) -> Result<(f64, f64, f64)> {
    let scene = &model.scene.scene;
    let solid = scene
        .solid
        .as_ref()
        .ok_or_else(|| model.scene.error("solid", "missing"))?;
    let p = scene.contact.penalty * solid.young;
    let d = &model.disc;
    let tri_pts = |t: u32| d.triangles[t as usize].map(|n| d.nodes[n as usize]);
    // Interface joints (the preset fracture) and their weights k_e = Σ 3L²/(2A).
    let mut edges = vec![];
    let mut k_sum = 0.0;
    for (j, f) in d.joints.fracture.iter().enumerate() {
        if f.is_none() {
            continue;
        }
        let [a0, a1, _, _] = d.joints.nodes[j];
        let (pa, pb) = (d.nodes[a0 as usize], d.nodes[a1 as usize]);
        let l2 = (pa[0] - pb[0]).powi(2) + (pa[1] - pb[1]).powi(2);
        let k: f64 = d.joints.triangles[j]
            .iter()
            .map(|&t| 3.0 * l2 / (2.0 * tri_area(&tri_pts(t))))
            .sum();
        k_sum += k;
        edges.push((j, k));
    }
    let top_area: f64 = (0..d.triangles.len() as u32)
        .map(tri_pts)
        .filter(|p| centroid(p)[1] > 0.1)
        .map(|p| tri_area(&p))
        .sum();
    let weight = solid.density * solid.gravity[1].abs() * top_area;
    let predicted = weight / (p * k_sum);
    // k-weighted mean overlap (−opening) of the interface edges.
    let overlap = |x: &[[f64; 2]]| {
        let mut s = 0.0;
        for &(j, k) in &edges {
            let [a0, a1, b0, b1] = d.joints.nodes[j];
            let e = [
                x[a1 as usize][0] - x[a0 as usize][0],
                x[a1 as usize][1] - x[a0 as usize][1],
            ];
            let len = e[0].hypot(e[1]);
            let n = [e[1] / len, -e[0] / len];
            let o = |a: u32, b: u32| {
                (x[b as usize][0] - x[a as usize][0]) * n[0]
                    + (x[b as usize][1] - x[a as usize][1]) * n[1]
            };
            s += k * -0.5 * (o(a0, b0) + o(a1, b1));
        }
        s / k_sum
    };
    let mut s = solver(model, opts)?;
    let steps = (scene.time.end / s.dt()).ceil() as u64;
    let mut max_overlap = 0.0f64;
    let mut done = 0;
    while done < steps {
        let k = 20.min(steps - done);
        s.advance(k)?;
        done += k;
        max_overlap = max_overlap.max(overlap(&s.positions()));
    }
    Ok((overlap(&s.positions()), predicted, max_overlap / predicted))
}

/// `contact-slide`: at θ = φ − 3° the block sticks (undamped); at θ = φ + 3° it slides under
/// the scene's mass damping ξ, and the friction coefficient from its momentum balance,
/// μ = tan θ − (a + ξ v̄)/(g cos θ), equals tan φ within 2%.
pub fn run_slide(opts: &CaseOptions) -> Result<Report> {
    let base = load(opts, "contact_slide")?;
    let phi = base.scene.scene.contact.friction_angle;
    let tan_phi = phi.to_radians().tan();
    let g = 9.81;
    let mut rows = vec![];
    for dtheta in [-3.0, 3.0] {
        let theta = (phi + dtheta).to_radians();
        let mut scene = base.scene.clone();
        if let Some(solid) = scene.scene.solid.as_mut() {
            solid.gravity = [g * theta.sin(), -g * theta.cos()];
        }
        let model = Model::build(scene)?;
        let sticks = dtheta < 0.0;
        let (res, wall) = timed(|| slide(&model, opts, sticks));
        let m = res?;
        let mut row = Row::new()
            .param("theta_deg", phi + dtheta)
            .param("phi_deg", phi)
            .param("mass_damping_per_s", m.damping)
            .param("sliding_pairs_at_end", m.sliding)
            .param("touching_pairs_at_end", m.touching);
        if sticks {
            row = row
                .param("expected", "stick")
                .error("final_speed_m_per_s", m.final_speed)
                .tolerance("final_speed_m_per_s", 1e-3);
        } else {
            // Momentum balance of the block along the plane: M a = W sin θ − F − ξ M v̄ (the mass
            // damping acts on every node, −ξ m_i v_i, so on the block it is exactly −ξ M v̄).
            let mu = theta.tan() - (m.accel + m.damping * m.mean_velocity) / (g * theta.cos());
            let drive = g * (theta.sin() - theta.cos() * tan_phi);
            row = row
                .param("expected", "slide")
                .param("measured_accel", m.accel)
                .param("measured_mean_velocity", m.mean_velocity)
                .param("expected_terminal_velocity", drive / m.damping)
                .param("measured_mu", mu)
                .error("mu_rel", (mu - tan_phi).abs() / tan_phi)
                .tolerance("mu_rel", 0.02);
        }
        rows.push(row.wall(wall));
    }
    Ok(Report::new("contact-slide", rows, true))
}

/// What one slide run measured.
struct SlideRun {
    /// Acceleration of the block along the plane, least-squares over the second half, m/s².
    accel: f64,
    /// Mean velocity of the block along the plane over the second half, m/s.
    mean_velocity: f64,
    /// Speed of the block at the end, m/s.
    final_speed: f64,
    /// Mass damping during the measurement, 1/s.
    damping: f64,
    /// Contact pairs touching / sliding at the end.
    touching: usize,
    sliding: usize,
}

/// Runs one inclination. `sticks`: the block is placed gently (10 ms under strong mass damping
/// settles the bounce on the contact springs; gravity applied at once would make the normal
/// force oscillate and the block creep during the low phases), then the damping is removed
/// and it must stay put. Otherwise the whole run keeps the scene's mass damping (it suppresses
/// the friction-induced vibration of the sliding elastic block, docs/contact.md) and the
/// motion is measured over the second half.
fn slide(model: &Model, opts: &CaseOptions, sticks: bool) -> Result<SlideRun> {
    let block = nodes_where(model, |c| c[1] > 0.05);
    let mut s = solver(model, opts)?;
    let mass = s.masses();
    if sticks {
        s.damping = 2000.0;
        s.advance((0.01 / s.dt()).ceil() as u64)?;
        s.damping = 0.0;
    }
    let steps = (model.scene.scene.time.end / s.dt()).ceil() as u64;
    let chunk = (steps / 200).max(1);
    let mut samples = vec![];
    let mut done = 0;
    while done < steps {
        let k = chunk.min(steps - done);
        s.advance(k)?;
        done += k;
        samples.push((s.time(), mean(&block, &mass, &s.velocities())[0]));
    }
    // Least-squares line v_x(t) over the second half (after the start-up transient).
    let half = &samples[samples.len() / 2..];
    let n = half.len() as f64;
    let (st, sv) = half.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mt, mv) = (st / n, sv / n);
    let (num, den) = half.iter().fold((0.0, 0.0), |a, p| {
        (a.0 + (p.0 - mt) * (p.1 - mv), a.1 + (p.0 - mt).powi(2))
    });
    let v_end = mean(&block, &mass, &s.velocities());
    let stats = s.contact.as_ref().map(|c| c.last).unwrap_or_default();
    Ok(SlideRun {
        accel: num / den,
        mean_velocity: mv,
        final_speed: v_end[0].hypot(v_end[1]),
        damping: s.damping,
        touching: stats.touching,
        sliding: stats.sliding,
    })
}

/// `contact-impact`: momentum stays zero to round-off; energy after separation within 2%.
pub fn run_impact(opts: &CaseOptions) -> Result<Report> {
    let model = load(opts, "contact_impact")?;
    let (res, wall) = timed(|| impact(&model, opts));
    let (momentum, energy_rel, rebound) = res?;
    let row = Row::new()
        .param("scene", "contact_impact")
        .param("rebound_velocity_left_block", rebound)
        .error("momentum_rel", momentum)
        .tolerance("momentum_rel", 1e-12)
        .error("energy_rel", energy_rel)
        .tolerance("energy_rel", 0.02)
        .wall(wall);
    // The blocks must have bounced apart (the left one moves left at the end).
    Ok(Report::new("contact-impact", vec![row], rebound < 0.0))
}

fn impact(model: &Model, opts: &CaseOptions) -> Result<(f64, f64, f64)> {
    let left = nodes_where(model, |c| c[0] < 0.1);
    let mut s = solver(model, opts)?;
    let mass = s.masses();
    let total_mass: f64 = mass.iter().sum();
    let v0 = s.velocities();
    let e0: f64 = mass
        .iter()
        .zip(&v0)
        .map(|(m, v)| 0.5 * m * (v[0] * v[0] + v[1] * v[1]))
        .sum();
    let scale = total_mass * 1.0;
    let momentum = |v: &[[f64; 2]]| {
        mass.iter()
            .zip(v)
            .fold([0.0; 2], |a, (m, v)| [a[0] + m * v[0], a[1] + m * v[1]])
    };
    let p0 = momentum(&v0);
    let steps = (model.scene.scene.time.end / s.dt()).ceil() as u64;
    let mut worst = p0[0].hypot(p0[1]) / scale;
    let mut done = 0;
    while done < steps {
        let k = 10.min(steps - done);
        s.advance(k)?;
        done += k;
        let p = momentum(&s.velocities());
        worst = worst.max(p[0].hypot(p[1]) / scale);
    }
    // Leapfrog energy: strain energy at x_n, ½ m v_{n−½}·v_{n+½}.
    let se = s.strain_energy();
    let before = s.velocities();
    s.step()?;
    let after = s.velocities();
    let ke: f64 = (0..mass.len())
        .map(|i| 0.5 * mass[i] * (before[i][0] * after[i][0] + before[i][1] * after[i][1]))
        .sum();
    let rebound = mean(&left, &mass, &after)[0];
    Ok((worst, ((ke + se) - e0).abs() / e0, rebound))
}

/// `contact-fragment`: the roof fragment drops 2√(r² − 0.08²) within 1%, comes to rest, and no
/// fragment node goes into the floor by more than a quarter of the smallest element edge (its
/// corners land on the curved floor: a point contact, whose penalty overlap is far larger than
/// a flat contact's).
pub fn run_fragment(opts: &CaseOptions) -> Result<Report> {
    let model = load(opts, "contact_fragment")?;
    let (res, wall) = timed(|| fragment(&model, opts));
    let (drop, expected, penetration, ke_ratio) = res?;
    let row = Row::new()
        .param("expected_drop_m", expected)
        .param("measured_drop_m", drop)
        .error("drop_rel", (drop - expected).abs() / expected)
        .tolerance("drop_rel", 0.01)
        .error("penetration_over_edge", penetration)
        .tolerance("penetration_over_edge", 0.25)
        .error("final_kinetic_over_released", ke_ratio)
        .tolerance("final_kinetic_over_released", 1e-3)
        .wall(wall);
    Ok(Report::new("contact-fragment", vec![row], true))
}

fn fragment(model: &Model, opts: &CaseOptions) -> Result<(f64, f64, f64, f64)> {
    let scene = &model.scene.scene;
    let hole = &scene.domain.holes[0];
    let (c, r) = (hole.center, hole.radius);
    let frag = nodes_where(model, |p| {
        p[0] > 0.42 && p[0] < 0.58 && p[1] > 0.6 && p[1] < 0.8
    });
    let half_width = 0.08;
    let expected = 2.0 * (r * r - half_width * half_width).sqrt();
    let h_min = crate::contact::smallest_edge(&model.disc);
    // The hole wall without the fragment's own faces (its arc is part of hole:0).
    let wall: Vec<[u32; 2]> = model.disc.faces["hole:0"]
        .iter()
        .map(|f| f.nodes)
        .filter(|f| !f.iter().any(|n| frag.binary_search(n).is_ok()))
        .collect();
    let mut s = solver(model, opts)?;
    let mass = s.masses();
    let m_frag: f64 = frag.iter().map(|&n| mass[n as usize]).sum();
    let x0 = s.positions();
    let y0 = mean(&frag, &mass, &x0)[1];
    let steps = (scene.time.end / s.dt()).ceil() as u64;
    let mut worst = 0.0f64;
    let mut done = 0;
    while done < steps {
        let k = 50.min(steps - done);
        s.advance(k)?;
        done += k;
        // Below the hole's centre no fragment node may be inside the rock of the (deformed)
        // floor: its depth on the rock side of the nearest hole-wall face.
        let x = s.positions();
        for &n in &frag {
            let p = x[n as usize];
            if p[1] < c[1] {
                worst = worst.max(depth_behind(&x, &wall, p));
            }
        }
    }
    let x = s.positions();
    let v = s.velocities();
    let drop = y0 - mean(&frag, &mass, &x)[1];
    let ke: f64 = frag
        .iter()
        .map(|&n| 0.5 * mass[n as usize] * (v[n as usize][0].powi(2) + v[n as usize][1].powi(2)))
        .sum();
    let released = m_frag * scene.solid.as_ref().map_or(9.81, |s| s.gravity[1].abs()) * expected;
    Ok((drop, expected, worst.max(0.0) / h_min, ke / released))
}

/// How far `p` lies on the rock side of the wall faces `wall` (node pairs with the rock on their
/// left), measured to the face it projects onto; 0 when it is on the open side of all of them.
fn depth_behind(x: &[[f64; 2]], wall: &[[u32; 2]], p: [f64; 2]) -> f64 {
    let mut best: Option<(f64, f64)> = None; // (distance to the face, signed depth)
    for f in wall {
        let (a, b) = (x[f[0] as usize], x[f[1] as usize]);
        let e = [b[0] - a[0], b[1] - a[1]];
        let l2 = e[0] * e[0] + e[1] * e[1];
        let t = ((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / l2;
        if !(0.0..=1.0).contains(&t) {
            continue;
        }
        let depth = (e[0] * (p[1] - a[1]) - e[1] * (p[0] - a[0])) / l2.sqrt();
        if best.is_none_or(|(d, _)| depth.abs() < d) {
            best = Some((depth.abs(), depth));
        }
    }
    best.map_or(0.0, |(_, d)| d.max(0.0))
}
