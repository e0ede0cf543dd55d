//! VTU + PVD output of the solid (DESIGN §10): triangles with displacement, velocity, stress,
//! principal stresses and directions; joints as line cells with damage, opening, slip, pressure
//! and the broken flag. Points and triangles are written in the solver's internal (spatially
//! sorted) order; the fields `node_id` and `triangle_id` give the model's ids. Joint cells are in
//! the model's joint order (= hydraulic edge order).

use crate::joint::end_separation;
use crate::solver::SolidSolver;
use crate::triangle::principal;
use fdem_scene::vtu::{write_vtu, Cells, Field, Pvd};
use fdem_scene::Result;
use std::path::{Path, PathBuf};

/// A time series in one folder: `solid_NNNNN.vtu`, `joints_NNNNN.vtu`, `solid.pvd`.
pub struct Writer {
    dir: PathBuf,
    pvd: Pvd,
    count: usize,
}

/// What a [`Writer`] has written: the number of outputs and the `.pvd` entries.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Progress {
    pub count: usize,
    pub pvd: Pvd,
}

impl Writer {
    pub fn new(dir: &Path) -> Result<Writer> {
        std::fs::create_dir_all(dir).map_err(|e| fdem_scene::Error::io(dir, e))?;
        Ok(Writer {
            dir: dir.to_path_buf(),
            pvd: Pvd::default(),
            count: 0,
        })
    }

    /// The files written so far (for a restart file).
    pub fn progress(&self) -> Progress {
        Progress {
            count: self.count,
            pvd: self.pvd.clone(),
        }
    }

    /// A writer into `dir` that continues after the files of `p` (a restarted run): the next
    /// output gets the next number and `solid.pvd` keeps the earlier entries.
    pub fn resume(dir: &Path, p: Progress) -> Result<Writer> {
        let mut w = Writer::new(dir)?;
        w.count = p.count;
        w.pvd = p.pvd;
        Ok(w)
    }

    /// Writes the current state; returns the files written.
    pub fn write(&mut self, s: &SolidSolver) -> Result<Vec<PathBuf>> {
        let k = self.count;
        self.count += 1;
        let tri_name = format!("solid_{k:05}.vtu");
        let joint_name = format!("joints_{k:05}.vtu");
        let disp = s.displacement_internal();
        let stress = s.element_stress_internal();
        let perm = s.permutation();
        let node_id: Vec<f64> = perm.node_order.iter().map(|&k| k as f64).collect();
        let tri_id: Vec<f64> = perm.tri_order.iter().map(|&k| k as f64).collect();
        let mut flat = Vec::with_capacity(3 * stress.len());
        let (mut s1, mut s2) = (
            Vec::with_capacity(stress.len()),
            Vec::with_capacity(stress.len()),
        );
        let (mut d1, mut d2) = (
            Vec::with_capacity(stress.len()),
            Vec::with_capacity(stress.len()),
        );
        for st in &stress {
            flat.extend_from_slice(st);
            let (a, b, th) = principal(st);
            s1.push(a);
            s2.push(b);
            d1.push([th.cos(), th.sin()]);
            d2.push([-th.sin(), th.cos()]);
        }
        let tri_path = self.dir.join(&tri_name);
        write_vtu(
            &tri_path,
            &s.x,
            Cells::Triangles(&s.triangles.nodes),
            &[
                Field::vector("displacement", &disp),
                Field::vector("velocity", &s.v),
                Field::scalar("node_id", &node_id),
            ],
            &[
                Field::scalar("triangle_id", &tri_id),
                Field::components("stress", 3, flat),
                Field::scalar("s1", &s1),
                Field::scalar("s2", &s2),
                Field::vector("dir1", &d1),
                Field::vector("dir2", &d2),
            ],
        )?;
        // Joints as line cells in the discretisation's joint order (= hydraulic edge order).
        let j = &s.joints;
        let order = s.joint_order();
        let n = j.len();
        let mut lines = vec![[0u32; 2]; n];
        let (mut damage, mut broken, mut opening) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut slip, mut pressure) = (vec![0.0; n], vec![0.0; n]);
        for k in 0..n {
            let i = order[k] as usize;
            lines[i] = [j.nodes[k][0], j.nodes[k][1]];
            damage[i] = j.damage[k].iter().cloned().fold(0.0, f64::max);
            broken[i] = j.broken[k] as u8 as f64;
            let (o, sl) = end_separation(&j.nodes[k].map(|q| s.x[q as usize]));
            opening[i] = 0.5 * (o[0] + o[1]) + j.offset[k][0];
            slip[i] = 0.5 * (sl[0] + sl[1]) + j.offset[k][1];
            pressure[i] = 0.5 * (j.pressure[k][0] + j.pressure[k][1]);
        }
        let joint_path = self.dir.join(&joint_name);
        write_vtu(
            &joint_path,
            &s.x,
            Cells::Lines(&lines),
            &[],
            &[
                Field::scalar("damage", &damage),
                Field::scalar("broken", &broken),
                Field::scalar("opening", &opening),
                Field::scalar("slip", &slip),
                Field::scalar("pressure", &pressure),
            ],
        )?;
        self.pvd.push(s.time(), 0, tri_name);
        self.pvd.push(s.time(), 1, joint_name);
        let pvd_path = self.dir.join("solid.pvd");
        self.pvd.write(&pvd_path)?;
        Ok(vec![tri_path, joint_path, pvd_path])
    }
}
