//! Net inflow of every cell from the edge flows (paper eqs. 10–12), shared by both schemes.

/// Sets `q[c]` to the net flow into cell c, m²/s, over the wet edges: for edge [a, b],
/// q_{b→a} = ½ (f(s_a) + f(s_b)) · k · (p_b − p_a + ρ g (y_b − y_a)) enters a and leaves b.
/// Sequential in edge order, so the sums are bit-reproducible.
#[inline]
pub fn net_inflow(
    q: &mut [f64],
    wet_edges: &[u32],
    edge_cells: &[[u32; 2]],
    k: &[f64],
    head: &[f64],
    fs: &[f64],
    p: &[f64],
) {
    q.fill(0.0);
    for &e in wet_edges {
        let e = e as usize;
        let [a, b] = edge_cells[e];
        let (a, b) = (a as usize, b as usize);
        let flow = 0.5 * (fs[a] + fs[b]) * k[e] * (p[b] - p[a] + head[e]);
        q[a] += flow;
        q[b] -= flow;
    }
}
