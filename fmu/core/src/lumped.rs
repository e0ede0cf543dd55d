//! The lumped fluid FMU's model (`lumped.fmu`): an independent, deliberately simple fluid
//! behind the same interface as the network model — one uniform pressure in the whole wetted
//! network, the standard model of the toughness-dominated regime, where viscous pressure losses
//! along the fracture are negligible against the pressure needed to open it.
//!
//! Wetted network W: the open edges (broken, or wells) connected to an injection's node(s)
//! through open edges. Its volume per unit thickness is V = Σ_{e∈W} L_e (â_s + â_e)/2 (m²) from
//! the inputs, with â = max(a, δ₀) (δ₀ = `fluid.initial_aperture`, the residual hydraulic
//! aperture of a closed fracture, as in the network model); before any edge at the injection
//! opens, V is the injection node's share of its edges at δ₀ (as the network model's cell). The fluid is compressible with bulk modulus K_w: with M the volume the fluid
//! would take at zero pressure, mass conservation gives
//!   p = K_w (M / V − 1),  clipped at p ≥ 0 (an under-filled fracture holds no pressure),
//!   M(t) = M₀ + ∫ Q dt,
//! where Q is the sum of the `[[injection]]` rates started by t and M₀ the wetted volume at the
//! first doStep (the fracture starts filled at zero pressure). A prescribed-pressure injection
//! holds p at its value instead (the last started one in file order). Each doStep integrates
//! M exactly over [t, t + h] (rates are piecewise constant) and evaluates p with the inputs in
//! force (the solid's apertures at the window end under Gauss–Seidel coupling).
//!
//! Outputs: `pressure` = p on the nodes of W and 0 elsewhere, `injection_pressure` = p,
//! `injected_volume` = ∫ Q dt, `wetted_length` = Σ_{e∈W} L_e. It shares the fluid FMU's
//! variable table (DESIGN §7), not its solver: nothing of `fdem-fluid` is used.

use crate::fluid::{
    VARS, VR_APERTURE_END, VR_APERTURE_START, VR_BROKEN, VR_EDGE_LENGTH, VR_INJECTED_VOLUME,
    VR_INJECTION_PRESSURE, VR_PRESSURE, VR_WETTED_LENGTH,
};
use crate::vars::Var;
use crate::{Inputs, Model};
use fdem_scene::network::EdgeKind;
use fdem_scene::Network;

/// The evolving state.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LumpedState {
    /// Fluid volume at zero pressure, m² (`None` before the first doStep).
    fluid_volume: Option<f64>,
    /// Volume injected since the start, m².
    injected: f64,
    /// Uniform pressure of the wetted network, Pa.
    pressure: f64,
    /// Nodes of the wetted network (for the pressure array).
    wet_nodes: Vec<u32>,
    wetted_length: f64,
}

/// One `[[injection]]` resolved to network nodes.
struct Source {
    nodes: Vec<u32>,
    rate: Option<f64>,
    pressure: Option<f64>,
    start: f64,
}

pub struct LumpedModel {
    network: Network,
    bulk_modulus: f64,
    /// Residual aperture δ₀, m.
    floor: f64,
    /// Volume of the injection nodes before any edge at them opens, m²: half of each edge at
    /// them at δ₀ and rest length (as the network model's injection cell).
    seed_volume: f64,
    sources: Vec<Source>,
    state: LumpedState,
    pressure: Vec<f64>,
}

impl LumpedModel {
    /// Wetted nodes and edges from the injections' nodes through open edges.
    fn wetted(&self, broken: &[bool]) -> (Vec<u32>, Vec<u32>) {
        let net = &self.network;
        let open = |e: usize| broken[e] || matches!(net.edge_kind[e], EdgeKind::Well { .. });
        let mut adj: Vec<Vec<u32>> = vec![vec![]; net.n_nodes()];
        for (e, &[a, b]) in net.edge_nodes.iter().enumerate() {
            if open(e) {
                adj[a as usize].push(e as u32);
                adj[b as usize].push(e as u32);
            }
        }
        let mut node_seen = vec![false; net.n_nodes()];
        let mut edge_seen = vec![false; net.n_edges()];
        let mut stack: Vec<u32> = self.sources.iter().flat_map(|s| s.nodes.clone()).collect();
        let (mut nodes, mut edges) = (vec![], vec![]);
        while let Some(n) = stack.pop() {
            if std::mem::replace(&mut node_seen[n as usize], true) {
                continue;
            }
            nodes.push(n);
            for &e in &adj[n as usize] {
                if !std::mem::replace(&mut edge_seen[e as usize], true) {
                    edges.push(e);
                    let [a, b] = net.edge_nodes[e as usize];
                    stack.push(if a == n { b } else { a });
                }
            }
        }
        // Sorted: sums and outputs must not depend on the traversal order.
        nodes.sort_unstable();
        edges.sort_unstable();
        (nodes, edges)
    }

    fn refresh_pressure(&mut self) {
        self.pressure.fill(0.0);
        for &n in &self.state.wet_nodes {
            self.pressure[n as usize] = self.state.pressure;
        }
    }
}

impl Model for LumpedModel {
    const ID: &'static str = "lumped";
    const TOKEN: &'static str = "{fdem-lumped-fmu-3.0-v1}";
    const DESCRIPTION: &'static str =
        "Lumped uniform-pressure fluid (toughness-dominated regime): apertures in, one pressure for the wetted network out";
    type State = LumpedState;

    fn variables() -> &'static [Var] {
        VARS
    }

    fn build(scene: &std::path::Path) -> Result<Self, String> {
        let model = fdem_scene::Model::load(scene).map_err(|e| e.to_string())?;
        let s = &model.scene.scene;
        let fluid = s
            .fluid
            .as_ref()
            .ok_or_else(|| format!("{}: the scene has no [fluid] section", scene.display()))?;
        let net = model.network;
        let mut sources = vec![];
        for (i, inj) in s.injection.iter().enumerate() {
            let nodes: Vec<u32> = match (inj.hole, inj.well, inj.point) {
                (Some(h), _, _) => (0..net.n_nodes() as u32)
                    .filter(|&n| net.node_hole[n as usize] == Some(h as u32))
                    .collect(),
                (None, Some(w), None) => net
                    .edge_kind
                    .iter()
                    .zip(&net.edge_nodes)
                    .filter(|(k, _)| matches!(k, EdgeKind::Well { well } if *well as usize == w))
                    .flat_map(|(_, e)| *e)
                    .collect(),
                (None, _, Some(p)) => net.nearest_node(p).map(|(n, _)| n).into_iter().collect(),
                (None, None, None) => vec![],
            };
            if nodes.is_empty() {
                return Err(format!(
                    "{}: injection[{i}] reaches no hydraulic node",
                    scene.display()
                ));
            }
            sources.push(Source {
                nodes,
                rate: inj.rate,
                pressure: inj.pressure,
                start: inj.start,
            });
        }
        if sources.is_empty() {
            return Err(format!(
                "{}: a lumped fluid needs an [[injection]]",
                scene.display()
            ));
        }
        let n_nodes = net.n_nodes();
        let d0 = fluid.initial_aperture;
        let mut at_source = vec![false; n_nodes];
        for s in &sources {
            for &n in &s.nodes {
                at_source[n as usize] = true;
            }
        }
        let seed_volume = net
            .edge_nodes
            .iter()
            .zip(&net.edge_length)
            .map(|(&[a, b], &l)| {
                (at_source[a as usize] as u8 + at_source[b as usize] as u8) as f64 * 0.5 * d0 * l
            })
            .sum();
        Ok(LumpedModel {
            network: net,
            bulk_modulus: fluid.bulk_modulus,
            floor: d0,
            seed_volume,
            sources,
            state: LumpedState {
                fluid_volume: None,
                injected: 0.0,
                pressure: 0.0,
                wet_nodes: vec![],
                wetted_length: 0.0,
            },
            pressure: vec![0.0; n_nodes],
        })
    }

    fn sizes(&self) -> (u64, u64) {
        (self.network.n_edges() as u64, self.network.n_nodes() as u64)
    }

    fn do_step(&mut self, inputs: &Inputs, t: f64, h: f64) -> Result<(), String> {
        let (a0, a1, len, broken) = (
            inputs.f64(VR_APERTURE_START),
            inputs.f64(VR_APERTURE_END),
            inputs.f64(VR_EDGE_LENGTH),
            inputs.bool(VR_BROKEN),
        );
        let ne = self.network.n_edges();
        if a0.len() != ne || a1.len() != ne || len.len() != ne || broken.len() != ne {
            return Err(format!(
                "the aperture inputs must be set before doStep ({ne} values each)"
            ));
        }
        let (nodes, edges) = self.wetted(broken);
        let mut volume = 0.0;
        let mut length = 0.0;
        for &e in &edges {
            let e = e as usize;
            volume += len[e] * 0.5 * (a0[e].max(self.floor) + a1[e].max(self.floor));
            length += len[e];
        }
        if volume <= 0.0 {
            volume = self.seed_volume;
        }
        if !(volume > 0.0) {
            return Err(format!(
                "the wetted network has no volume (V = {volume:e} m²): the injection must sit on an open fracture, a joint or a well"
            ));
        }
        let t1 = t + h;
        // Exact integral of the piecewise-constant rates over [t, t + h].
        let dq: f64 = self
            .sources
            .iter()
            .filter_map(|s| {
                s.rate
                    .map(|q| q * ((t1 - s.start).max(0.0) - (t - s.start).max(0.0)))
            })
            .sum();
        let st = &mut self.state;
        st.injected += dq;
        let m = st.fluid_volume.unwrap_or(volume) + dq;
        st.fluid_volume = Some(m);
        let held = self
            .sources
            .iter()
            .filter(|s| s.start <= t1)
            .filter_map(|s| s.pressure)
            .last();
        st.pressure = match held {
            Some(p) => p,
            None => (self.bulk_modulus * (m / volume - 1.0)).max(0.0),
        };
        if !st.pressure.is_finite() {
            return Err(format!(
                "pressure {} Pa at t = {t1:e} s (fluid volume {m:e} m², wetted volume {volume:e} m²)",
                st.pressure
            ));
        }
        st.wet_nodes = nodes;
        st.wetted_length = length;
        self.refresh_pressure();
        Ok(())
    }

    fn get_f64(&mut self, vr: u32, _inputs: &Inputs, out: &mut [f64]) -> Result<(), String> {
        match vr {
            VR_PRESSURE => out.copy_from_slice(&self.pressure),
            VR_INJECTION_PRESSURE => out[0] = self.state.pressure,
            VR_INJECTED_VOLUME => out[0] = self.state.injected,
            VR_WETTED_LENGTH => out[0] = self.state.wetted_length,
            _ => return Err(format!("no Float64 output {vr}")),
        }
        Ok(())
    }

    fn state(&self) -> LumpedState {
        self.state.clone()
    }

    fn set_state(
        &mut self,
        s: &LumpedState,
        _inputs: &Inputs,
        _before: &Inputs,
    ) -> Result<(), String> {
        if s.wet_nodes
            .iter()
            .any(|&n| n as usize >= self.network.n_nodes())
        {
            return Err("lumped state: a state of a different network".into());
        }
        self.state = s.clone();
        self.refresh_pressure();
        Ok(())
    }
}
