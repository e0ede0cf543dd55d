//! Deterministic force assembly: every element writes its nodal forces into its own slots, and
//! every node sums its slots in a fixed (ascending) order. No two threads ever add into the
//! same number, so results are bit-identical for any thread count.

/// CSR map node → the force slots that act on it.
#[derive(Debug, Clone, Default)]
pub struct Gather {
    pub offsets: Vec<u32>,
    pub slots: Vec<u32>,
}

impl Gather {
    /// `slot_nodes[s]` = the node slot `s` acts on.
    pub fn new(n_nodes: usize, slot_nodes: impl Iterator<Item = u32> + Clone) -> Gather {
        let mut offsets = vec![0u32; n_nodes + 1];
        for nd in slot_nodes.clone() {
            offsets[nd as usize + 1] += 1;
        }
        for i in 0..n_nodes {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut slots = vec![0u32; offsets[n_nodes] as usize];
        for (s, nd) in slot_nodes.enumerate() {
            slots[fill[nd as usize] as usize] = s as u32;
            fill[nd as usize] += 1;
        }
        Gather { offsets, slots }
    }

    /// Slots of node `i`.
    #[inline(always)]
    pub fn of(&self, i: usize) -> &[u32] {
        &self.slots[self.offsets[i] as usize..self.offsets[i + 1] as usize]
    }
}
