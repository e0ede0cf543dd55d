//! Construction of the solver from a scene: materials, renumbering, joints, loads, in-situ
//! initialisation, critical time step.

use super::*;

impl SolidSolver {
    /// Builds the solver of a model's `[solid]`, `[joints]`, `[[boundary]]`, `[insitu]` and
    /// `[contact]` sections. In-situ relaxation (`insitu.init = "relax"`) runs here.
    pub fn new(model: &Model) -> Result<SolidSolver> {
        let scene = &model.scene.scene;
        let solid = scene.solid.as_ref().ok_or_else(|| {
            model
                .scene
                .error("solid", "the solid solver needs a [solid] section")
        })?;
        let material = Elastic::from_scene(solid);
        let (renumbered, perm) = crate::ordering::renumber(&model.disc);
        let disc = &renumbered;
        let x0 = disc.nodes.clone();
        let triangles = Triangles::new(&disc.triangles, &x0).map_err(|t| {
            Error::Other(format!(
                "{}: triangle {t} is inverted or degenerate (zero area)",
                model.scene.path.display()
            ))
        })?;
        let mut mass = vec![0.0; x0.len()];
        for (t, n) in triangles.nodes.iter().enumerate() {
            for &k in n {
                mass[k as usize] += material.density * triangles.area[t] / 3.0;
            }
        }
        let mut warnings = vec![];
        let contact = match scene.contact.mode {
            ContactMode::None => false,
            ContactMode::Joints => true,
            // Broken joints carry nothing: the potential contact acts on their faces instead.
            ContactMode::Full => false,
        };
        let joint_law = match &scene.joints {
            Some(j) => JointLaw::new(j, material.young, contact),
            None => JointLaw::contact_only(
                material.young,
                scene.contact.penalty.max(1e-12),
                scene.contact.friction_angle,
                contact,
            ),
        };

        let nj = disc.joints.len();
        // Joints are processed in the order of their first node (memory locality of the node
        // reads and of the force gather); `joint_order[k]` = the discretisation's joint id of
        // internal joint k. Every joint-indexed input and output uses the discretisation's ids.
        let mut joint_order: Vec<u32> = (0..nj as u32).collect();
        joint_order.sort_by_key(|&j| {
            let n = disc.joints.nodes[j as usize];
            (n[0].min(n[2]), j)
        });
        let mut joint_index = vec![0u32; nj];
        for (k, &j) in joint_order.iter().enumerate() {
            joint_index[j as usize] = k as u32;
        }
        let mut joints = JointElements {
            nodes: joint_order
                .iter()
                .map(|&j| disc.joints.nodes[j as usize])
                .collect(),
            pressure: vec![[0.0; 2]; nj],
            broken: joint_order
                .iter()
                .map(|&j| disc.joints.fracture[j as usize].is_some())
                .collect(),
            damage: vec![[0.0; 3]; nj],
            slip_pl: vec![[0.0; 3]; nj],
            ..Default::default()
        };
        for n in &joints.nodes {
            let (a, b) = (x0[n[0] as usize], x0[n[1] as usize]);
            let h = (b[0] - a[0]).hypot(b[1] - a[1]);
            joints.h0.push(h);
            joints.op.push(joint_law.peak_opening(h));
        }
        for j in 0..nj {
            if joints.broken[j] {
                joints.damage[j] = [1.0; 3];
            }
        }

        let mut net_of_vertex = vec![u32::MAX; model.mesh.points.len()];
        for (i, &v) in model.network.node_vertex.iter().enumerate() {
            net_of_vertex[v as usize] = i as u32;
        }
        let node_net: Vec<u32> = disc
            .node_vertex
            .iter()
            .map(|&v| net_of_vertex[v as usize])
            .collect();
        let joint_net: Vec<[u32; 2]> = joint_order
            .iter()
            .map(|&j| disc.joints.vertices[j as usize].map(|k| net_of_vertex[k as usize]))
            .collect();
        let mut well_aperture = vec![];
        let mut well_length = vec![];
        for (e, kind) in model.network.edge_kind.iter().enumerate() {
            if let EdgeKind::Well { well } = kind {
                well_aperture.push(scene.wells[*well as usize].aperture);
                well_length.push(model.network.edge_length[e]);
            }
        }

        let insitu = scene.insitu.as_ref().map(|s| [s.sxx, s.syy, s.sxy]);
        let mut triangles = triangles;
        if let (Some(s), Some(i)) = (insitu, scene.insitu.as_ref()) {
            if i.init == InSituInit::Prestress {
                triangles.prestress.iter_mut().for_each(|p| *p = s);
            }
        }
        joints.offset = vec![[0.0; 2]; nj];
        if let (Some(s0), Some(InSituInit::Prestress)) =
            (insitu, scene.insitu.as_ref().map(|i| i.init))
        {
            let mut over = 0;
            for j in 0..nj {
                let p = joints.nodes[j].map(|k| x0[k as usize]);
                let (e, n, _) = frame(&p);
                let (off, exceeded) =
                    insitu_offset(&joint_law, joints.h0[j], joints.broken[j], e, n, s0);
                joints.offset[j] = off;
                over += exceeded as usize;
                if joints.broken[j] {
                    // Friction carries the in-situ shear (capped at the residual strength).
                    let t = [s0[0] * n[0] + s0[2] * n[1], s0[2] * n[0] + s0[1] * n[1]];
                    let (sigma, tau) = (t[0] * n[0] + t[1] * n[1], t[0] * e[0] + t[1] * e[1]);
                    let cap = (-sigma).max(0.0) * joint_law.tan_phi_r;
                    let tau = tau.clamp(-cap, cap);
                    joints.slip_pl[j] = [-tau * joints.h0[j] / joint_law.pt; 3];
                }
            }
            joints.has_offset = joints.offset.iter().any(|o| o[0] != 0.0 || o[1] != 0.0);
            if over > 0 {
                warnings.push(format!("{over} joint(s) cannot carry the in-situ traction σ₀·n (it exceeds their strength): they start at their peak and may fail at once"));
            }
        }
        // Preset joints dilate from their initial plastic slip (the in-situ one, or 0).
        joints.slip_break = joints.slip_pl.clone();
        let mut boundary = Boundary::build(model, disc, insitu)?;
        // Gravity is a dead load m g (it stays when follower loads are refreshed).
        if solid.gravity != [0.0; 2] {
            for (d, m) in boundary.dead.iter_mut().zip(&mass) {
                d[0] += m * solid.gravity[0];
                d[1] += m * solid.gravity[1];
            }
        }
        let mut contact = (scene.contact.mode == ContactMode::Full).then(|| {
            let law = fdem_contact::ContactLaw {
                penalty: scene.contact.penalty * material.young,
                friction: scene.contact.friction_angle.to_radians().tan(),
                shear_stiffness: scene.contact.shear_penalty * material.young,
            };
            Box::new(crate::contact::FullContact::new(
                disc,
                &joint_order,
                law,
                scene.contact.buffer,
            ))
        });

        let slot_nodes = triangles
            .nodes
            .iter()
            .flatten()
            .chain(joints.nodes.iter().flatten())
            .copied();
        let gather = Gather::new(x0.len(), slot_nodes);
        let n_slots = 3 * triangles.len() + 4 * joints.len();

        // Element viscosity: damping ratio `viscous` at the highest frequency, η = ζ·2(λ+2μ)/ω_max.
        // Joints whose penalty can act: intact ones, and broken ones when contact is on.
        let stiff: Vec<[u32; 4]> = (0..nj)
            .filter(|&j| !joints.broken[j] || joint_law.contact)
            .map(|j| joints.nodes[j])
            .collect();
        let zeta = solid.viscous;
        let mut critical = critical_step(
            &material,
            &triangles,
            &mass,
            &stiff,
            &x0,
            Some(&joint_law),
            zeta,
        );
        if let Some(c) = &contact {
            // λ_max(K_elements + K_contact) ≤ λ_elements + λ_contact.
            let omega2 = critical.omega_max.powi(2) + c.omega2(disc, &mass);
            critical.omega_max = omega2.sqrt();
            // With the element viscosity's factor, as in `critical_step` (stable for
            // ω Δt ≤ 2 (√(1 + ζ²) − ζ)).
            let viscous = (1.0 + zeta * zeta).sqrt() - zeta;
            critical.dt = critical.dt.min(2.0 / critical.omega_max * viscous);
        }
        let viscosity = if zeta > 0.0 {
            zeta * 2.0 * material.p_modulus() / critical.omega_max
        } else {
            0.0
        };
        let triangle_law = TriangleLaw::new(&material, viscosity);

        let dt = match solid.dt {
            TimeStep::Auto(_) => solid.dt_safety * critical.dt,
            TimeStep::Fixed(dt) => {
                if dt > critical.dt {
                    return Err(model.scene.error(
                        "solid.dt",
                        format!(
                            "dt = {dt:e} s exceeds the critical time step {:e} s estimated from the element sizes, E = {:e} Pa, ρ = {} kg/m³ and the joint penalty (limiting node {}); the explicit scheme would diverge. Use dt = \"auto\" or dt ≤ {:e} s",
                            critical.dt, material.young, material.density, critical.node, critical.dt
                        ),
                    ));
                }
                dt
            }
        };
        if solid.damping * dt >= 1.0 {
            return Err(model.scene.error(
                "solid.damping",
                format!("ξ·Δt = {} ≥ 1: the damping is too strong for the time step {dt:e} s; lower solid.damping below {:e} 1/s", solid.damping * dt, 1.0 / dt),
            ));
        }

        let n = x0.len();
        let ext = boundary.dead.clone();
        // With full contact any node may be loaded by a contact force.
        let mut loaded: Vec<u32> = (0..n as u32)
            .filter(|&i| contact.is_some() || ext[i as usize] != [0.0; 2])
            .chain(boundary.touched.iter().copied())
            .collect();
        loaded.sort_unstable();
        loaded.dedup();
        let loaded_start: Vec<u32> = (0..n.div_ceil(NODE_CHUNK) + 1)
            .map(|c| loaded.partition_point(|&i| (i as usize) < c * NODE_CHUNK) as u32)
            .collect();
        let inv_mass: Vec<f64> = mass.iter().map(|&m| 1.0 / m).collect();
        let mut net_inv_mass = vec![0.0f64; model.network.n_nodes()];
        for (i, &net) in node_net.iter().enumerate() {
            if net != u32::MAX {
                let m = &mut net_inv_mass[net as usize];
                *m = m.max(inv_mass[i]);
            }
        }
        // Ends without a network node go to a last, unused row.
        let n_net = model.network.n_nodes();
        let net_joint_ends = Gather::new(
            n_net + 1,
            joint_net
                .iter()
                .flatten()
                .map(|&k| if k == u32::MAX { n_net as u32 } else { k }),
        );
        let serial = triangles.len() + joints.len() < SERIAL_BELOW;
        let mut s = SolidSolver {
            material,
            triangle_law,
            joint_law,
            tri_flags: vec![0; triangles.len().div_ceil(TRI_CHUNK)],
            triangles,
            joints,
            v: vec![[0.0; 2]; n],
            x_ref: x0.clone(),
            x: x0,
            mass,
            boundary,
            fixed_velocity: vec![[0.0; 2]; n],
            ext,
            loaded,
            loaded_start,
            inv_mass,
            slot_force: vec![[0.0; 2]; n_slots],
            gather,
            partials: vec![[0.0; 4]; n.div_ceil(NODE_CHUNK)],
            pressure: vec![0.0; model.network.n_nodes()],
            net_joint_ends,
            joint_net,
            net_inv_mass,
            node_net,
            zeta,
            joint_order,
            joint_index,
            perm,
            well_aperture,
            well_length,
            damping: solid.damping,
            dt,
            critical,
            time: 0.0,
            steps: 0,
            last: [0.0; 4],
            monitor: Monitor::default(),
            pool: None,
            serial,
            warnings,
            contact: contact.take(),
        };
        if let Some(c) = s.contact.as_mut() {
            c.refresh(&s.joints, &s.triangles.nodes);
        }
        // Initial velocities: the nodes of the triangles whose centroid lies in a region (so
        // coincident nodes on a fracture go with their own side; later entries win).
        for iv in &solid.initial_velocity {
            for tri in &s.triangles.nodes {
                let p = tri.map(|n| s.x[n as usize]);
                let c = fdem_scene::geometry::centroid(&p);
                if fdem_scene::mesh::point_in_polygon(c, &iv.region) {
                    for &n in tri {
                        s.v[n as usize] = iv.velocity;
                    }
                }
            }
        }

        // Solid-only runs: the preset fractures' prescribed pressures.
        if scene.fluid.is_none() && scene.fractures.iter().any(|f| f.pressure != 0.0) {
            for (i, f) in scene.fractures.iter().enumerate() {
                if !f.pressure.is_finite() {
                    return Err(model.scene.error(
                        &format!("fractures[{i}].pressure"),
                        format!("must be finite, got {}", f.pressure),
                    ));
                }
            }
            let mut p = vec![0.0; model.network.n_nodes()];
            for (j, f) in disc.joints.fracture.iter().enumerate() {
                if let Some(f) = f {
                    for &k in &s.joint_net[s.joint_index[j] as usize] {
                        p[k as usize] = scene.fractures[*f as usize].pressure;
                    }
                }
            }
            s.set_pressure(&p)?;
        }

        // In-situ relaxation: from zero stress under the σ₀·n tractions, damped near critically
        // for the slowest mode (ξ = 2ω₁, ω₁ = π c_s / 2L), to a residual of 1e-6.
        if scene
            .insitu
            .as_ref()
            .is_some_and(|i| i.init == InSituInit::Relax)
        {
            let extent = scene.domain.width.max(scene.domain.height);
            let cs = (s.material.mu / s.material.density).sqrt();
            let omega1 = std::f64::consts::PI * cs / (2.0 * extent);
            let saved = s.damping;
            s.damping = (2.0 * omega1).min(0.5 / s.dt);
            let max_steps = (40.0 * extent / (cs * s.dt)).ceil() as u64;
            s.relax(1e-6, max_steps)?;
            s.damping = saved;
            s.v.iter_mut().for_each(|v| *v = [0.0; 2]);
            s.x_ref = s.x.clone();
            s.time = 0.0;
            s.steps = 0;
        }
        Ok(s)
    }
}
