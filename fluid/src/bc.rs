//! Hydraulic boundary conditions (`[[injection]]`) resolved to cells.
//!
//! Targets: `point` → the nearest network node; `hole` → the hole's cell (all its nodes, see
//! [`crate::topology`]); `well` → every node of that well; `well` + `point` → the node of that
//! well nearest the point. A prescribed pressure holds the cell's pressure (and saturation 1)
//! from `start` on; a rate (m²/s, positive = injection) is added to the cell's net inflow from
//! `start` on, split equally over the target's cells when it has several. Where a pressure and
//! a rate hit the same cell, the pressure wins; several rates add; of several pressures the
//! last in file order wins.

use crate::topology::Topology;
use fdem_scene::network::EdgeKind;
use fdem_scene::scene::Injection;
use fdem_scene::{Error, Network, Result};

/// What a boundary condition prescribes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BcKind {
    /// Pressure, Pa.
    Pressure(f64),
    /// Injection rate into the cell, m²/s.
    Rate(f64),
}

/// One condition on one cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CellBc {
    pub cell: u32,
    pub kind: BcKind,
    /// Start time, s.
    pub start: f64,
}

/// All conditions, in injection order.
#[derive(Debug, Clone, Default)]
pub struct Bcs {
    pub list: Vec<CellBc>,
}

impl Bcs {
    /// Resolves the scene's injections on the network.
    pub fn resolve(injections: &[Injection], net: &Network, topo: &Topology) -> Result<Bcs> {
        let mut list = vec![];
        for (i, inj) in injections.iter().enumerate() {
            let field = |k: &str| format!("injection[{i}].{k}");
            let nodes: Vec<u32> = if let Some(h) = inj.hole {
                let nodes: Vec<u32> = (0..net.n_nodes() as u32)
                    .filter(|&n| net.node_hole[n as usize] == Some(h as u32))
                    .collect();
                if nodes.is_empty() {
                    return Err(Error::Other(format!(
                        "{}: hole {h} has no hydraulic nodes",
                        field("hole")
                    )));
                }
                vec![nodes[0]]
            } else if let Some(w) = inj.well {
                let mut nodes: Vec<u32> = net
                    .edge_kind
                    .iter()
                    .zip(&net.edge_nodes)
                    .filter(|(k, _)| matches!(k, EdgeKind::Well { well } if *well as usize == w))
                    .flat_map(|(_, e)| *e)
                    .collect();
                nodes.sort_unstable();
                nodes.dedup();
                if nodes.is_empty() {
                    return Err(Error::Other(format!(
                        "{}: well {w} has no hydraulic nodes",
                        field("well")
                    )));
                }
                match inj.point {
                    Some(p) => {
                        let d = |n: u32| {
                            let q = net.node_xy[n as usize];
                            (q[0] - p[0]).hypot(q[1] - p[1])
                        };
                        let best = nodes
                            .iter()
                            .copied()
                            .min_by(|a, b| d(*a).total_cmp(&d(*b)).then(a.cmp(b)));
                        best.into_iter().collect()
                    }
                    None => nodes,
                }
            } else if let Some(p) = inj.point {
                match net.nearest_node(p) {
                    Some((n, _)) => vec![n],
                    None => {
                        return Err(Error::Other(format!(
                            "{}: the hydraulic network is empty (no fracture, joint or well to inject into)",
                            field("point")
                        )))
                    }
                }
            } else {
                return Err(Error::Other(format!(
                    "injection[{i}]: no target (hole, well or point)"
                )));
            };
            let mut cells: Vec<u32> = nodes
                .iter()
                .map(|&n| topo.cell_of_node[n as usize])
                .collect();
            cells.dedup();
            let kind = match (inj.pressure, inj.rate) {
                (Some(p), _) => BcKind::Pressure(p),
                (None, Some(q)) => BcKind::Rate(q / cells.len() as f64),
                (None, None) => {
                    return Err(Error::Other(format!(
                        "injection[{i}]: give rate or pressure"
                    )))
                }
            };
            list.extend(cells.into_iter().map(|cell| CellBc {
                cell,
                kind,
                start: inj.start,
            }));
        }
        Ok(Bcs { list })
    }

    /// Cells that carry any condition (the roots of the wet network).
    pub fn cells(&self) -> impl Iterator<Item = u32> + '_ {
        self.list.iter().map(|b| b.cell)
    }

    /// Fills `fixed` (prescribed pressure or NaN) and `source` (m²/s) per cell for time `t`.
    pub fn apply(&self, t: f64, fixed: &mut [f64], source: &mut [f64]) {
        fixed.fill(f64::NAN);
        source.fill(0.0);
        for b in self.list.iter().filter(|b| t >= b.start) {
            match b.kind {
                BcKind::Pressure(p) => fixed[b.cell as usize] = p,
                BcKind::Rate(q) => source[b.cell as usize] += q,
            }
        }
    }

    /// The largest prescribed pressure, Pa (0 without pressure conditions).
    pub fn max_pressure(&self) -> f64 {
        self.list
            .iter()
            .filter_map(|b| match b.kind {
                BcKind::Pressure(p) => Some(p),
                BcKind::Rate(_) => None,
            })
            .fold(0.0, f64::max)
    }
}
