//! Boundary conditions (`[[boundary]]`, DESIGN §3): fixed displacement components, dead
//! tractions, pressures on named boundaries (including `hole:N`), the in-situ boundary tractions
//! σ₀·n, and the fluid pressure on pressurised hole walls.
//!
//! Faces are oriented with their triangle on the left, so the outward normal times length is
//! (t_y, −t_x) for the edge vector t. A traction [tx, ty] (Pa) is a dead load t·l₀/2 per end. A
//! pressure p (Pa, positive pushes on the surface) is a follower load −p n l distributed like
//! paper eqs. 17–18: p_i l/3 + p_j l/6 and p_i l/6 + p_j l/3 at the two ends, from the current
//! edge. A face's pressure is the `[[boundary]] pressure` plus the fluid pressure at its
//! hydraulic nodes (holes with an `[[injection]]`).

use fdem_scene::discretisation::Face;
use fdem_scene::{Model, Result};

/// Bit of [`Boundary::fixed`] for the x (y) component.
pub const FIX_X: u8 = 1;
pub const FIX_Y: u8 = 2;
pub const FIX_XY: u8 = FIX_X | FIX_Y;

/// A face loaded by pressure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PressureFace {
    pub nodes: [u32; 2],
    /// Constant pressure from `[[boundary]] pressure`, Pa.
    pub pressure: f64,
    /// Hydraulic (network) node at each end, or `u32::MAX`.
    pub net: [u32; 2],
}

/// Assembled boundary conditions.
#[derive(Debug, Clone, Default)]
pub struct Boundary {
    /// Per FDEM node: fixed components (bits [`FIX_X`], [`FIX_Y`]).
    pub fixed: Vec<u8>,
    /// Dead loads per node (tractions, in-situ tractions), N per unit thickness.
    pub dead: Vec<[f64; 2]>,
    pub pressure_faces: Vec<PressureFace>,
    /// The nodes the pressure faces touch, sorted.
    pub touched: Vec<u32>,
}

impl Boundary {
    /// Builds the conditions of `model`. `insitu` = far-field stress [sxx, syy, sxy] applied as
    /// tractions σ₀·n on the outer boundaries that carry no explicit traction or pressure.
    /// `disc` = the discretisation the solver works on (the model's, possibly renumbered).
    pub fn build(
        model: &Model,
        disc: &fdem_scene::Discretisation,
        insitu: Option<[f64; 3]>,
    ) -> Result<Boundary> {
        let scene = &model.scene.scene;
        let n = disc.n_nodes();
        let mut b = Boundary {
            fixed: vec![0; n],
            dead: vec![[0.0; 2]; n],
            ..Default::default()
        };
        let faces_of = |i: usize, name: &str| -> Result<&Vec<Face>> {
            disc.faces.get(name).ok_or_else(|| {
                let known: Vec<&str> = disc.faces.keys().map(|k| k.as_str()).collect();
                model.scene.error(
                    &format!("boundary[{i}].edge"),
                    format!(
                        "the mesh has no boundary '{name}' (known: {})",
                        known.join(", ")
                    ),
                )
            })
        };
        let mut net_of_vertex = vec![u32::MAX; model.mesh.points.len()];
        for (i, &v) in model.network.node_vertex.iter().enumerate() {
            net_of_vertex[v as usize] = i as u32;
        }
        let mut explicit_load: std::collections::BTreeSet<&str> = Default::default();
        let mut hole_pressure: std::collections::BTreeMap<String, f64> = Default::default();
        for (i, bc) in scene.boundary.iter().enumerate() {
            let faces = faces_of(i, &bc.edge)?;
            let mask = ((bc.fix_x as u8) * FIX_X) | ((bc.fix_y as u8) * FIX_Y);
            for f in faces {
                for &nd in &f.nodes {
                    b.fixed[nd as usize] |= mask;
                }
            }
            if let Some(t) = bc.traction {
                explicit_load.insert(&bc.edge);
                for f in faces {
                    add_dead_traction(&mut b.dead, &disc.nodes, f, t);
                }
            }
            if let Some(p) = bc.pressure {
                explicit_load.insert(&bc.edge);
                *hole_pressure.entry(bc.edge.clone()).or_default() += p;
            }
        }
        if let Some(s) = insitu {
            for (name, faces) in &disc.faces {
                if name.starts_with("hole:") || explicit_load.contains(name.as_str()) {
                    continue;
                }
                for f in faces {
                    let t = [f.nodes[0], f.nodes[1]].map(|k| disc.nodes[k as usize]);
                    let (ex, ey) = (t[1][0] - t[0][0], t[1][1] - t[0][1]);
                    let l = ex.hypot(ey);
                    let nrm = [ey / l, -ex / l];
                    add_dead_traction(
                        &mut b.dead,
                        &disc.nodes,
                        f,
                        [s[0] * nrm[0] + s[2] * nrm[1], s[2] * nrm[0] + s[1] * nrm[1]],
                    );
                }
            }
        }
        for (name, faces) in &disc.faces {
            let p = hole_pressure.get(name).copied().unwrap_or(0.0);
            for f in faces {
                let net = f.vertices.map(|v| {
                    let id = net_of_vertex[v as usize];
                    if id != u32::MAX && model.network.node_hole[id as usize].is_some() {
                        id
                    } else {
                        u32::MAX
                    }
                });
                if p != 0.0 || net.iter().any(|&k| k != u32::MAX) {
                    b.pressure_faces.push(PressureFace {
                        nodes: f.nodes,
                        pressure: p,
                        net,
                    });
                }
            }
        }
        b.touched = b.pressure_faces.iter().flat_map(|f| f.nodes).collect();
        b.touched.sort_unstable();
        b.touched.dedup();
        Ok(b)
    }

    /// Adds the follower pressure loads at positions `x` to `out` (which the caller zeroed at
    /// [`Self::touched`]); `fluid` = pressures at the network nodes, Pa.
    pub fn add_pressure_loads(&self, x: &[[f64; 2]], fluid: &[f64], out: &mut [[f64; 2]]) {
        for f in &self.pressure_faces {
            let p = [0, 1].map(|k| {
                f.pressure
                    + if f.net[k] == u32::MAX {
                        0.0
                    } else {
                        fluid[f.net[k] as usize]
                    }
            });
            let (a, b) = (x[f.nodes[0] as usize], x[f.nodes[1] as usize]);
            let nl = [b[1] - a[1], -(b[0] - a[0])];
            let (w0, w1) = (p[0] / 3.0 + p[1] / 6.0, p[0] / 6.0 + p[1] / 3.0);
            let (i, j) = (f.nodes[0] as usize, f.nodes[1] as usize);
            out[i][0] -= nl[0] * w0;
            out[i][1] -= nl[1] * w0;
            out[j][0] -= nl[0] * w1;
            out[j][1] -= nl[1] * w1;
        }
    }
}

fn add_dead_traction(dead: &mut [[f64; 2]], x0: &[[f64; 2]], f: &Face, t: [f64; 2]) {
    let (a, b) = (x0[f.nodes[0] as usize], x0[f.nodes[1] as usize]);
    let half = 0.5 * (b[0] - a[0]).hypot(b[1] - a[1]);
    for &nd in &f.nodes {
        dead[nd as usize][0] += t[0] * half;
        dead[nd as usize][1] += t[1] * half;
    }
}
