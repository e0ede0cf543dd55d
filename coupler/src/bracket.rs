//! Per-node brackets of the implicit coupling's fixed point where the fluid answers dry
//! (bounded updates, DESIGN §7).
//!
//! The fluid answers a guess P that opens a node beyond what it fills with no pressure at all
//! (the p ≥ 0 clip: H = 0). Such a "dry" answer says the guess is too high but nothing about
//! the slope of H on the wet side, where the fixed point lies, and secants through it
//! (Aitken's ω, a quasi-Newton column) point far off. A stiff fluid in a thin new fracture makes
//! exactly that pair: H of order 10⁸ Pa for a guess a little low, 0 for one a little high, and
//! Aitken crawls down as 4·10⁸/n (hard/stiff_fluid, docs/coupling.md).
//!
//! Node by node, the residual r = H(P) − P falls as the guess rises wherever the iteration can
//! converge at all (H′ < 1: more pressure opens the fracture and the fluid answers with less).
//! So within one window the largest guess seen with r > 0 lies below the node's fixed point
//! and the smallest with r < 0 above it. Where that upper end answered dry, a node that answered
//! dry again, or whose proposal leaves the bracket, is bisected; once the upper end is wet the
//! acceleration's secants are sound again and the bracket stays out of their way (a regula-falsi
//! replacement there slowed the accelerations' last iterations on close_reopen and well_step
//! until they missed the tolerance: measured).
//!
//! Brackets only hold while the other nodes stay nearly where they were (the solid couples
//! neighbours). An end is dropped when a later guess contradicts it (a "below" guess above an
//! "above" one, or a higher guess with no smaller residual) and after [`AGE`] iterations.

/// Iterations after which a bracket end is forgotten: the other nodes have moved since, and
/// an end kept for ever can hold a node at a point that is no longer its fixed point.
const AGE: u32 = 6;

/// One end of a bracket: the guess P (Pa), its residual r = H(P) − P (Pa), the window's
/// iteration that gave it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
struct End {
    p: f64,
    r: f64,
    it: u32,
}

/// A node's bracket within one window.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct Bracket {
    /// The largest guess with r > 0 (below the fixed point).
    lo: Option<End>,
    /// The smallest guess with r < 0 (above it), and whether the fluid's answer there was dry.
    hi: Option<(End, bool)>,
}

impl Bracket {
    /// Records guess `p` with residual `r` (`dry`: the fluid answered 0 to a positive guess).
    fn record(&mut self, p: f64, r: f64, dry: bool, it: u32) {
        let end = End { p, r, it };
        if r > 0.0 {
            if self.lo.is_none_or(|e| p > e.p) {
                // A higher guess with no smaller residual: H is not falling here as the
                // bracket assumes (other nodes moved), so the upper end is stale.
                if self.lo.is_some_and(|e| r >= e.r) {
                    self.hi = None;
                }
                self.lo = Some(end);
            }
            if self.hi.is_some_and(|(e, _)| e.p <= p) {
                self.hi = None;
            }
        } else if r < 0.0 {
            if self.hi.is_none_or(|(e, _)| p < e.p) {
                if self.hi.is_some_and(|(e, _)| r <= e.r) {
                    self.lo = None;
                }
                self.hi = Some((end, dry));
            }
            if self.lo.is_some_and(|e| e.p >= p) {
                self.lo = None;
            }
        }
    }

    fn forget_older_than(&mut self, it: u32) {
        if self.lo.is_some_and(|e| e.it + AGE < it) {
            self.lo = None;
        }
        if self.hi.is_some_and(|(e, _)| e.it + AGE < it) {
            self.hi = None;
        }
    }
}

/// The brackets of every node of the exchange vector.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Brackets {
    nodes: Vec<Bracket>,
    /// Iterations recorded in this window.
    it: u32,
    /// Proposals replaced by a bisection, over the whole run.
    pub replaced: u64,
}

impl Brackets {
    /// Forgets every bracket (a new window: its fixed point is another).
    pub fn clear(&mut self) {
        self.nodes.clear();
        self.it = 0;
    }

    /// Records the iteration (guess `p`, answer `h`) and bisects the entries of the
    /// acceleration's proposal `next` whose node is bracketed below a dry answer and either
    /// answered dry again or is proposed outside its bracket.
    pub fn safeguard(&mut self, p: &[f64], h: &[f64], next: &mut [f64]) {
        if self.nodes.len() != p.len() {
            // Keeps the allocation from window to window (`clear` empties it).
            self.nodes.clear();
            self.nodes.resize(p.len(), Bracket::default());
        }
        let it = self.it;
        self.it += 1;
        for (((b, &pi), &answer), x) in self.nodes.iter_mut().zip(p).zip(h).zip(next) {
            b.forget_older_than(it);
            let dry = answer == 0.0 && pi > 0.0;
            b.record(pi, answer - pi, dry, it);
            let (Some(lo), Some((up, true))) = (b.lo, b.hi) else {
                continue;
            };
            if dry || *x <= lo.p || *x >= up.p {
                *x = 0.5 * (lo.p + up.p);
                self.replaced += 1;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_dry_answer_above_a_wet_one_is_bisected() {
        let mut b = Brackets::default();
        let mut next = [8.0];
        b.safeguard(&[2.0], &[9.0], &mut next); // wet, r = 7 > 0: below
        assert_eq!(next, [8.0], "one end only: nothing to bound by");
        let mut next = [0.0];
        b.safeguard(&[8.0], &[0.0], &mut next); // dry: above
        assert_eq!(next, [5.0]);
        assert_eq!(b.replaced, 1);
    }

    #[test]
    fn a_wet_bracket_leaves_the_proposal_alone() {
        // H(p) = 10 − p: guesses 2 (r = 6) and 8 (r = −6, wet) bracket 5; the acceleration's
        // proposal stands even outside.
        let mut b = Brackets::default();
        let mut next = [0.0];
        b.safeguard(&[2.0], &[8.0], &mut next);
        let mut next = [20.0];
        b.safeguard(&[8.0], &[2.0], &mut next);
        assert_eq!(next, [20.0]);
        assert_eq!(b.replaced, 0);
    }

    #[test]
    fn contradicted_and_old_ends_are_dropped() {
        let mut b = Brackets::default();
        let mut next = [0.0];
        b.safeguard(&[5.0], &[6.0], &mut next); // below at 5
        b.safeguard(&[4.0], &[0.0], &mut next); // "above" at 4 < 5: the other nodes moved
        assert_eq!(b.nodes[0].lo, None);
        assert_eq!(b.nodes[0].hi.map(|(e, dry)| (e.p, dry)), Some((4.0, true)));
        b.safeguard(&[1.0], &[3.0], &mut next); // below at 1
        assert!(b.nodes[0].lo.is_some() && b.nodes[0].hi.is_some());
        for _ in 0..AGE {
            b.safeguard(&[0.0], &[0.0], &mut next); // r = 0: records nothing
        }
        assert!(
            b.nodes[0].hi.is_none(),
            "the end from iteration 1 outlived AGE"
        );
        assert!(b.nodes[0].lo.is_some());
    }
}
