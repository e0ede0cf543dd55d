//! `tension` and `shear`: one joint row (scenes/joint_bar.msh) loaded to complete failure under
//! displacement control; the peak stress and the dissipated energy against the joint law's
//! strength and fracture energy.

use super::{load, plot, solver};
use crate::boundary::FIX_X;
use crate::boundary::FIX_Y;
use crate::SolidSolver;
use fdem_plot::{Series, Style};
use fdem_scene::report::{timed, CaseOptions, Report, Row};
use fdem_scene::{Error, Model, Result};

/// Loading speed of `tension` (top side, y), m/s, reached after a smooth ramp.
const V_TENSION: f64 = 1e-3;
/// Ramp duration, s (≈ 20 P-wave transits of the bar): keeps the start-up wave below 0.1% of f_t.
const RAMP: f64 = 1e-3;
/// Slip speed of `shear`, m/s. The shear box prescribes x everywhere, so no x dynamics arise.
const V_SHEAR: f64 = 1e-2;

struct Bar {
    model: Model,
    width: f64,
    y_line: f64,
    ft: f64,
    cohesion: f64,
    tan_phi: f64,
    tan_phi_r: f64,
    gi: f64,
    gii: f64,
}

fn bar(opts: &CaseOptions, name: &str) -> Result<Bar> {
    let model = load(opts, name)?;
    let sc = &model.scene.scene;
    let j = sc
        .joints
        .clone()
        .ok_or_else(|| Error::Other(format!("{name}.toml: needs [joints]")))?;
    if model.disc.joints.is_empty() {
        return Err(Error::Other(format!("{name}.toml: the mesh has no joints")));
    }
    let v0 = model.disc.joints.vertices[0][0];
    let rad = |d: f64| d.to_radians().tan();
    Ok(Bar {
        width: sc.domain.width,
        y_line: model.mesh.points[v0 as usize][1],
        ft: j.tensile_strength,
        cohesion: j.cohesion,
        tan_phi: rad(j.friction_angle),
        tan_phi_r: rad(j.residual_friction_angle.unwrap_or(j.friction_angle)),
        gi: j.gi,
        gii: j.gii,
        model,
    })
}

/// Nodes of the faces of boundary group `name`.
fn boundary_nodes(model: &Model, name: &str) -> Vec<u32> {
    let mut v: Vec<u32> = model
        .disc
        .faces
        .get(name)
        .into_iter()
        .flatten()
        .flat_map(|f| f.nodes)
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// The model's nodes above / below the joint line (by the centroids of their triangles).
fn halves(model: &Model, y_line: f64) -> (Vec<u32>, Vec<u32>) {
    let d = &model.disc;
    let mut above = vec![false; d.n_nodes()];
    for n in &d.triangles {
        let yc = n.iter().map(|&k| d.nodes[k as usize][1]).sum::<f64>() / 3.0;
        if yc > y_line {
            for &k in n {
                above[k as usize] = true;
            }
        }
    }
    let up = (0..d.n_nodes() as u32)
        .filter(|&i| above[i as usize])
        .collect();
    let down = (0..d.n_nodes() as u32)
        .filter(|&i| !above[i as usize])
        .collect();
    (up, down)
}

fn ramp(t: f64) -> f64 {
    if t >= RAMP {
        1.0
    } else {
        let u = t / RAMP;
        u * u * (3.0 - 2.0 * u)
    }
}

/// What a failure test measured.
#[derive(Default)]
struct Failure {
    peak: f64,
    dissipated: f64,
    steps: u64,
    all_broken: bool,
    curve: Vec<(f64, f64)>,
}

pub fn run_tension(opts: &CaseOptions) -> Result<Report> {
    let b = bar(opts, "tension")?;
    let (res, wall) = timed(|| tension(&b, opts));
    let f = res?;
    let law = crate::joint::JointLaw::new(
        b.model.scene.scene.joints.as_ref().unwrap(),
        b.model.scene.scene.solid.as_ref().unwrap().young,
        true,
    );
    let h = b.width / b.model.disc.joints.len() as f64;
    let pre_peak = 2.0 / 3.0 * b.ft * law.peak_opening(h);
    let g = f.dissipated - pre_peak;
    let rows = vec![Row::new()
        .param("loading_rate_m_per_s", V_TENSION)
        .param("ramp_s", RAMP)
        .param("steps", f.steps)
        .param("peak_stress", f.peak)
        .param("dissipated_per_area", g)
        .param("pre_peak_work_per_area", pre_peak)
        .error("peak_rel", (f.peak - b.ft).abs() / b.ft)
        .error("energy_rel", (g - b.gi).abs() / b.gi)
        .tolerance("peak_rel", 0.02)
        .tolerance("energy_rel", 0.03)
        .wall(wall)];
    let mut report = Report::new("tension", rows, f.all_broken);
    let curve: Vec<(f64, f64)> = f.curve.iter().map(|&(u, s)| (u * 1e6, s * 1e-6)).collect();
    let umax = curve.last().map(|p| p.0).unwrap_or(1.0);
    let series = vec![
        Series::new("FDEM: reaction / width", curve, Style::Line, 0),
        Series::new(
            "f_t",
            vec![(0.0, b.ft * 1e-6), (umax, b.ft * 1e-6)],
            Style::Line,
            1,
        ),
    ];
    report.files.extend(plot(
        opts,
        "tension",
        "tension: one joint row pulled to failure",
        "top displacement (µm)",
        "stress (MPa)",
        series,
    ));
    Ok(report)
}

fn tension(b: &Bar, opts: &CaseOptions) -> Result<Failure> {
    let mut s = solver(&b.model, opts)?;
    let top = boundary_nodes(&b.model, "top");
    let expected_end = (b.ft / s.material.young * b.model.scene.scene.domain.height
        + s.joint_law.opening_range())
        / V_TENSION;
    let max_steps = (2.0 * (expected_end + RAMP) / s.dt()) as u64;
    let dt = s.dt();
    let mut f = Failure::default();
    let mut u = 0.0;
    let mut after_break = 0u64;
    while f.steps < max_steps {
        let v = V_TENSION * ramp(s.time());
        s.prescribe_velocity(&top, FIX_Y, [0.0, v]);
        s.step()?;
        f.steps += 1;
        u += v * dt;
        let reaction = -s.internal_force_on(&top)[1];
        let sigma = reaction / b.width;
        f.peak = f.peak.max(sigma);
        f.dissipated += reaction * v * dt / b.width;
        if f.steps % 200 == 0 {
            f.curve.push((u, sigma));
        }
        if s.n_broken() == s.joints.len() {
            after_break += 1;
            if after_break > 2000 {
                f.all_broken = true;
                break;
            }
        }
    }
    // Energy still stored in the bar (strain + kinetic) was not dissipated.
    f.dissipated -= (s.strain_energy() + s.kinetic_energy()) / b.width;
    Ok(f)
}

pub fn run_shear(opts: &CaseOptions) -> Result<Report> {
    let b = bar(opts, "shear")?;
    let sigma_n = b
        .model
        .scene
        .scene
        .boundary
        .iter()
        .find(|bc| bc.edge == "top")
        .and_then(|bc| bc.traction)
        .map(|t| -t[1])
        .ok_or_else(|| Error::Other("shear.toml: needs a traction on the top".into()))?;
    let (res, wall) = timed(|| shear(&b, sigma_n, opts));
    let f = res?.0;
    let fs = b.cohesion + sigma_n * b.tan_phi;
    let rows = vec![Row::new()
        .param("loading_rate_m_per_s", V_SHEAR)
        .param("normal_stress", sigma_n)
        .param("steps", f.steps)
        .param("peak_stress", f.peak)
        .param("shear_strength", fs)
        .param("residual_strength", sigma_n * b.tan_phi_r)
        .param("dissipated_per_area", f.dissipated)
        .error("peak_rel", (f.peak - fs).abs() / fs)
        .error("energy_rel", (f.dissipated - b.gii).abs() / b.gii)
        .tolerance("peak_rel", 0.02)
        .tolerance("energy_rel", 0.03)
        .wall(wall)];
    let mut report = Report::new("shear", rows, f.all_broken);
    let curve: Vec<(f64, f64)> = f.curve.iter().map(|&(u, s)| (u * 1e6, s * 1e-6)).collect();
    let umax = curve.last().map(|p| p.0).unwrap_or(1.0);
    let fr = sigma_n * b.tan_phi_r;
    let series = vec![
        Series::new("FDEM: shear reaction / width", curve, Style::Line, 0),
        Series::new(
            "f_s = c + σn tan φ",
            vec![(0.0, fs * 1e-6), (umax, fs * 1e-6)],
            Style::Line,
            1,
        ),
        Series::new(
            "f_r = σn tan φr",
            vec![(0.0, fr * 1e-6), (umax, fr * 1e-6)],
            Style::Line,
            2,
        ),
    ];
    report.files.extend(plot(
        opts,
        "shear",
        "shear: one joint row sheared to failure (σn = 1 MPa)",
        "slip (µm)",
        "shear stress (MPa)",
        series,
    ));
    Ok(report)
}

/// The shear box run to failure: the failure record, the solver at the end and the slip
/// imposed (upper half against lower half), m.
fn shear(b: &Bar, sigma_n: f64, opts: &CaseOptions) -> Result<(Failure, SolidSolver, f64)> {
    let mut s = solver(&b.model, opts)?;
    let (up, down) = halves(&b.model, b.y_line);
    s.prescribe_velocity(&down, FIX_X, [0.0, 0.0]);
    s.prescribe_velocity(&up, FIX_X, [0.0, 0.0]);
    // Settle the normal compression first, by dynamic relaxation near critical damping of the
    // bar's first axial mode (ω₁ ≈ π c_p / 2H).
    let xi = s.damping;
    let omega1 =
        std::f64::consts::PI * s.material.wave_speed() / (2.0 * b.model.scene.scene.domain.height);
    s.damping = (2.0 * omega1).min(0.5 / s.dt());
    let rr = s.relax(1e-8, 200_000)?;
    s.damping = xi;
    if std::env::var("FDEM_DEBUG").is_ok() {
        for j in 0..s.joints.len() {
            let p = s.joints.nodes[j].map(|k| s.x[k as usize]);
            let (o, sl) = crate::joint::end_separation(&p);
            eprintln!(
                "relax {rr:?} joint {j}: o {o:?} s {sl:?} sigma {:?}",
                [
                    o[0] * s.joint_law.p / s.joints.h0[j],
                    o[1] * s.joint_law.p / s.joints.h0[j]
                ]
            );
        }
    }
    let fr = sigma_n * b.tan_phi_r;
    let fs = b.cohesion + sigma_n * b.tan_phi;
    let sp = 2.0 * (b.width / s.joints.len() as f64) * fs / s.joint_law.pt;
    let range = sp + b.gii / ((fs - fr) * s.joint_law.iz);
    let max_steps = (2.0 * range / V_SHEAR / s.dt()) as u64;
    s.prescribe_velocity(&up, FIX_X, [V_SHEAR, 0.0]);
    let dt = s.dt();
    let mut f = Failure::default();
    let mut slip = 0.0;
    let mut after_break = 0u64;
    while f.steps < max_steps {
        s.step()?;
        f.steps += 1;
        slip += V_SHEAR * dt;
        let tau = -s.internal_force_on(&up)[0] / b.width;
        f.peak = f.peak.max(tau);
        if slip > sp {
            f.dissipated += (tau - fr) * V_SHEAR * dt;
        }
        if f.steps % 200 == 0 {
            f.curve.push((slip, tau));
        }
        if s.n_broken() == s.joints.len() {
            after_break += 1;
            if after_break > 2000 {
                f.all_broken = true;
                break;
            }
        }
    }
    Ok((f, s, slip))
}

#[cfg(test)]
mod tests {
    /// Mean y of the nodes `ids`, m.
    fn mean_y(s: &crate::SolidSolver, ids: &[u32]) -> f64 {
        ids.iter().map(|&k| s.x[k as usize][1]).sum::<f64>() / ids.len() as f64
    }
    #[test]
    fn tension_peak_within_2_percent_and_energy_within_3_percent_of_gi() {
        let r = super::run_tension(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }

    /// A broken joint sliding shut under compression passes the fluid through its dilation
    /// alone: tan ψ times the slip the shear box imposes (not read back from the joints).
    #[test]
    fn sliding_broken_joints_dilate_by_tan_psi_times_the_imposed_slip() {
        let opts = super::super::test_options(0);
        let mut b = super::bar(&opts, "shear").unwrap();
        let psi = 10.0_f64;
        b.model.scene.scene.joints.as_mut().unwrap().dilation_angle = psi;
        let sigma_n = 1e6;
        let (f, s, slip) = super::shear(&b, sigma_n, &opts).unwrap();
        assert!(f.all_broken);
        let a = s.apertures();
        let want = psi.to_radians().tan() * slip;
        let nj = s.joints.len();
        assert!(a.broken.iter().filter(|&&x| x).count() == nj);
        for (j, (&a0, &a1)) in a.start.iter().zip(&a.end).enumerate() {
            for v in [a0, a1] {
                assert!(
                    (v - want).abs() < 1e-3 * want,
                    "joint edge {j}: aperture {v:e} m, tan ψ × slip = {want:e} m"
                );
            }
        }
    }

    /// The shear box with mechanical dilation of angle `psi` (degrees), sheared under 1 MPa
    /// until its row of joints has broken.
    fn broken_mechanical_box(psi: f64) -> (super::Bar, crate::SolidSolver) {
        let opts = super::super::test_options(0);
        let mut b = super::bar(&opts, "shear").unwrap();
        let j = b.model.scene.scene.joints.as_mut().unwrap();
        j.dilation_angle = psi;
        j.dilation_mode = fdem_scene::scene::DilationMode::Mechanical;
        let (f, s, _) = super::shear(&b, 1e6, &opts).unwrap();
        assert!(f.all_broken);
        (b, s)
    }

    /// Mechanical dilation: sliding on under a constant normal traction, the broken row lifts
    /// the box's top by tan ψ times the slip imposed (measured at the top's nodes, not read
    /// back from the joints), and the fluid sees that opening.
    #[test]
    fn mechanical_dilation_lifts_the_sheared_box_by_tan_psi_times_the_slip() {
        let psi = 10.0_f64;
        let (b, mut s) = broken_mechanical_box(psi);
        // Slide on by 0.1 mm, well past the break (the friction has rebuilt).
        let top = super::boundary_nodes(&b.model, "top");
        let y0 = mean_y(&s, &top);
        let n = (1e-4 / (super::V_SHEAR * s.dt())).ceil() as u64;
        for _ in 0..n {
            s.step().unwrap();
        }
        let rise = mean_y(&s, &top) - y0;
        let want = psi.to_radians().tan() * super::V_SHEAR * s.dt() * n as f64;
        // 1 %: the lightly damped bar (ξ = 20 1/s) still rings from the break (its top was
        // 2e-8 and 7e-8 m off after 20 µm and 0.1 mm), as large as the joints' penalty
        // compression σ_n h₀/p = 1e-7 m.
        assert!(
            (rise - want).abs() < 1e-2 * want,
            "rise {rise:e} m, tan ψ × slip {want:e} m"
        );
        let a = s.apertures();
        for (j, (&a0, &a1)) in a.start.iter().zip(&a.end).enumerate() {
            for v in [a0, a1] {
                assert!(
                    v > rise,
                    "joint edge {j}: aperture {v:e} m, rise {rise:e} m"
                );
            }
        }
    }

    /// The mechanical dilation's state (the plastic slip at each joint's break) goes through a
    /// snapshot, as in a checkpoint: restored into a fresh solver, the box slides on bit for
    /// bit as the one it came from.
    #[test]
    fn mechanical_dilation_state_survives_a_snapshot_into_a_fresh_solver() {
        use crate::boundary::FIX_X;
        let (b, mut s) = broken_mechanical_box(10.0);
        let text = serde_json::to_string(&s.snapshot()).unwrap();
        let mut fresh = super::solver(&b.model, &super::super::test_options(0)).unwrap();
        let (up, down) = super::halves(&b.model, b.y_line);
        fresh.prescribe_velocity(&down, FIX_X, [0.0, 0.0]);
        fresh.prescribe_velocity(&up, FIX_X, [super::V_SHEAR, 0.0]);
        let snap = serde_json::from_str(&text).unwrap();
        fresh.check_snapshot(&snap).unwrap();
        fresh.restore(&snap);
        for _ in 0..2000 {
            s.step().unwrap();
            fresh.step().unwrap();
        }
        assert!(s.x == fresh.x, "positions differ after the restore");
    }

    #[test]
    fn shear_peak_within_2_percent_and_energy_within_3_percent_of_gii() {
        let r = super::run_shear(&super::super::test_options(0)).unwrap();
        eprintln!("{}", serde_json::to_string(&r).unwrap());
        assert!(r.passed, "{}", serde_json::to_string_pretty(&r).unwrap());
    }
}
