//! Coulomb friction on the accumulated tangential slip of each contacting pair.
//!
//! Each pair keeps a mobilisation m (a vector along the contact tangent, |m| ≤ 1): every step it
//! grows by k_t Δs / (μ|N|), Δs being the relative tangential slip of the two triangles at the
//! contact point over the step; the friction force is −m μ|N|, and |m| is capped at 1
//! (sliding). In sticking this is an elastic slip spring of stiffness k_t; in sliding the force
//! is exactly μ|N| even while |N| fluctuates (a slip spring stored in metres would lag behind a
//! rising normal force and slide below μ|N|, measured 3–60% low on a vibrating block). A pair keeps its slip while
//! it stays a candidate (within the detection buffer), even through steps without overlap:
//! penalty contact chatters at overlaps of ~1e-10 m and must not lose its friction each time.
//! A pair that leaves the candidate list forgets its slip. The state follows the detector's
//! sorted pair list across re-detections.

/// Friction mobilisation of one pair (a vector along the tangent, |m| ≤ 1), –.
pub type PairSlip = [f64; 2];

/// Slip per candidate pair, aligned with [`crate::Detector::pairs`].
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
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
