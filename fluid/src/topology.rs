//! Cells: the pressure unknowns of the fluid solver, and their adjacency.
//!
//! Every hydraulic node is its own cell, except the nodes on the boundary of a pressurised hole
//! (`Network::node_hole`): a borehole is one reservoir of uniform pressure, so all nodes of a
//! hole share one cell, which also stores the hole's own volume (π r² per unit thickness).
//! Cells are numbered in increasing node order, a hole's cell at its first node. Edges whose two
//! ends fall into the same cell carry no flow.

use fdem_scene::Network;

/// Node → cell map and the cell–edge incidence (CSR).
#[derive(Debug, Clone, Default)]
pub struct Topology {
    pub n_cells: usize,
    /// Cell of each network node.
    pub cell_of_node: Vec<u32>,
    /// End cells of each edge (`[a, b]` in the edge's node order).
    pub edge_cells: Vec<[u32; 2]>,
    /// Vertical coordinate of each cell, m (mean y of its nodes), for the gravity term.
    pub cell_y: Vec<f64>,
    /// The hole a cell stands for, if any.
    pub cell_hole: Vec<Option<u32>>,
    /// CSR: edges incident to cell c are `inc_edges[inc_offsets[c]..inc_offsets[c+1]]`.
    pub inc_offsets: Vec<u32>,
    pub inc_edges: Vec<u32>,
}

impl Topology {
    pub fn build(net: &Network) -> Topology {
        let n = net.n_nodes();
        let mut cell_of_node = vec![0u32; n];
        let mut hole_cell: Vec<(u32, u32)> = vec![];
        let mut cell_hole = vec![];
        let mut y_sum: Vec<(f64, u32)> = vec![];
        for i in 0..n {
            let c = match net.node_hole[i] {
                Some(h) => match hole_cell.iter().find(|(hh, _)| *hh == h) {
                    Some(&(_, c)) => c,
                    None => {
                        let c = cell_hole.len() as u32;
                        hole_cell.push((h, c));
                        cell_hole.push(Some(h));
                        y_sum.push((0.0, 0));
                        c
                    }
                },
                None => {
                    cell_hole.push(None);
                    y_sum.push((0.0, 0));
                    (cell_hole.len() - 1) as u32
                }
            };
            cell_of_node[i] = c;
            y_sum[c as usize].0 += net.node_xy[i][1];
            y_sum[c as usize].1 += 1;
        }
        let n_cells = cell_hole.len();
        let cell_y = y_sum
            .iter()
            .map(|(s, k)| s / f64::from((*k).max(1)))
            .collect();
        let edge_cells: Vec<[u32; 2]> = net
            .edge_nodes
            .iter()
            .map(|e| [cell_of_node[e[0] as usize], cell_of_node[e[1] as usize]])
            .collect();
        let mut inc_offsets = vec![0u32; n_cells + 1];
        for e in &edge_cells {
            if e[0] != e[1] {
                inc_offsets[e[0] as usize + 1] += 1;
                inc_offsets[e[1] as usize + 1] += 1;
            }
        }
        for c in 0..n_cells {
            inc_offsets[c + 1] += inc_offsets[c];
        }
        let mut fill = inc_offsets.clone();
        let mut inc_edges = vec![0u32; inc_offsets[n_cells] as usize];
        for (k, e) in edge_cells.iter().enumerate() {
            if e[0] != e[1] {
                for c in e {
                    inc_edges[fill[*c as usize] as usize] = k as u32;
                    fill[*c as usize] += 1;
                }
            }
        }
        Topology {
            n_cells,
            cell_of_node,
            edge_cells,
            cell_y,
            cell_hole,
            inc_offsets,
            inc_edges,
        }
    }

    /// Edges incident to cell `c`.
    #[inline]
    pub fn edges_of(&self, c: usize) -> &[u32] {
        &self.inc_edges[self.inc_offsets[c] as usize..self.inc_offsets[c + 1] as usize]
    }

    /// The other end of edge `e` seen from cell `c`.
    #[inline]
    pub fn other(&self, e: usize, c: u32) -> u32 {
        let [a, b] = self.edge_cells[e];
        if a == c {
            b
        } else {
            a
        }
    }
}
