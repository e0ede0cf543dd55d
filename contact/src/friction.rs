//! Coulomb friction on the accumulated tangential slip of each contacting pair.
//!
//! Each pair keeps a slip vector u (m): every step it grows by the relative tangential velocity
//! of the two triangles at the contact point times dt; the friction force is −k_t u, and when
//! |k_t u| exceeds μ|N| the slip is cut back to the cone (sliding). A pair that stops overlapping
//! forgets its slip. The state follows the detector's sorted pair list across re-detections.

/// Accumulated slip of one pair, m.
pub type PairSlip = [f64; 2];

/// Slip per candidate pair, aligned with [`crate::Detector::pairs`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FrictionState {
    pub pairs: Vec<[u32; 2]>,
    pub slip: Vec<PairSlip>,
}

impl FrictionState {
    /// Re-aligns the state with a new sorted pair list, keeping the slip of pairs that remain.
    pub fn realign(&mut self, pairs: &[[u32; 2]]) {
        let mut slip = Vec::with_capacity(pairs.len());
        let mut k = 0;
        for p in pairs {
            while k < self.pairs.len() && self.pairs[k] < *p {
                k += 1;
            }
            slip.push(if k < self.pairs.len() && self.pairs[k] == *p {
                self.slip[k]
            } else {
                [0.0; 2]
            });
        }
        self.pairs = pairs.to_vec();
        self.slip = slip;
    }
}
