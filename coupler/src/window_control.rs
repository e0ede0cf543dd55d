//! Adaptive sync windows (`coupling.window_change`): the window length follows the change of the
//! exchange, so a run takes short windows where the fracture fills and opens (after a step of
//! the well pressure, while joints break) and long ones, up to `coupling.sync_steps`, where it
//! is steady.
//!
//! Held inputs make a window first order in its length: the solid sees one pressure over the
//! whole window (its end value in implicit coupling, its start value in explicit staggering)
//! while the fracture opens under it, and the fluid sees the apertures only at the window's
//! ends. The change of a window is the larger of the relative changes of the exchanged
//! pressure and of the apertures, c = |x_w − x_{w−1}|₂ / max(|x_w|₂, |x_{w−1}|₂); the pressure
//! alone is not enough — on `scenes/hard/fixed_path.toml` the well holds it while the fracture
//! fills, and windows sized on it alone were 10 % off where apertures and pressure together
//! give 0.2 % (docs/coupling.md, "Adaptive windows"). After each window the next one gets
//! `SAFETY × target / c` times its steps, at most `GROWTH` times the last wish (and no more than
//! its own length right after a rejection), between 1 and `sync_steps` solid steps (a controller on the rate of change, as reservoir simulators pick
//! their steps from a target pressure change). The first window of a run is one solid step:
//! the step of the well pressure at t = 0 is the sharpest change a run sees. A window that
//! changed more than `REJECT` times the target (a joint burst, a fracture reopening, a step of
//! the well pressure inside a long window) is rejected: both participants return to its start
//! and it is run again with the shorter length (the participants' re-run contract; without it,
//! an FMU lacking fmi3GetFMUState, windows only shrink after the fact). A window of more than
//! one step that fails — an implicit window that does not converge, or a participant's pass
//! that returns an error, where the participants can still return to its start (in-process
//! ones; not FMUs or external processes, which end at an error) — is run again a quarter as
//! long. The coupler's own divergence checks after an accepted window and the window check's
//! verdict stop the run as with fixed windows. Rejected attempts count in the implicit
//! iteration totals (and IQN-ILS restarts) of the summary: they are work done.
//!
//! The lengths depend only on the exchanged arrays, so a run and its restart, at any thread
//! count, take the same windows; `fdem replay` reads them from the log.

use crate::participant::Exchange;

/// Fraction of the target the next window aims at (room for a change that speeds up).
pub const SAFETY: f64 = 0.9;
/// Largest growth of the window from one window to the next.
pub const GROWTH: f64 = 2.0;
/// A window whose change exceeds this many targets is run again, shorter.
pub const REJECT: f64 = 2.0;

/// The controller's settings, its wish for the next window and the run's record.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindowControl {
    /// Target relative change of the exchange per window, the larger of the pressure's and the
    /// apertures' (dimensionless; 0 = fixed windows of `sync_steps`).
    pub target: f64,
    /// Whether a window that changed too much is run again (the participants can re-run).
    #[serde(default)]
    pub reject: bool,
    /// Solid steps wished for the next window (0 before the first one: one step).
    wish: u64,
    /// Largest |p_w|₂ so far, Pa: a change is measured against at least 1 % of it, so a network
    /// refilling from near zero does not ask for one-step windows.
    p_norm_max: f64,
    /// Largest aperture norm so far, m (the same for the apertures).
    w_norm_max: f64,
    /// Windows advanced under the controller, their solid steps, the shortest and the longest.
    pub windows: u64,
    pub steps: u64,
    pub shortest: u64,
    pub longest: u64,
    /// Windows run again shorter, and the solid steps those first attempts took.
    #[serde(default)]
    pub rejected: u64,
    #[serde(default)]
    pub rejected_steps: u64,
    /// Of the rejected windows, those that failed.
    #[serde(default)]
    pub failed: u64,
    /// The window being judged is a re-run of a rejected one: the next may not be longer.
    #[serde(default)]
    after_reject: bool,
}

impl WindowControl {
    pub fn new(target: f64) -> WindowControl {
        WindowControl {
            target,
            reject: true,
            ..Default::default()
        }
    }

    /// Continues a saved controller's wish and record under this one's target (a restarted
    /// run takes the windows the uninterrupted one would).
    pub fn resume(&mut self, saved: WindowControl) {
        *self = WindowControl {
            target: self.target,
            reject: self.reject,
            ..saved
        };
    }

    pub fn active(&self) -> bool {
        self.target > 0.0
    }

    /// Whether a window of `steps` solid steps may be rejected and run again shorter.
    pub fn can_reject(&self, steps: u64) -> bool {
        self.active() && self.reject && steps > 1
    }

    /// Solid steps of the next window, at most `max` (`coupling.sync_steps`).
    pub fn steps(&self, max: u64) -> u64 {
        if self.active() {
            self.wish.clamp(1, max.max(1))
        } else {
            max
        }
    }

    /// Judges a window of `steps` solid steps whose exchange went from `before` to `after`:
    /// `Some(n)` — run it again with n < `steps` solid steps (the change exceeded `REJECT`
    /// targets); `None` — accepted, and the wish for the next one is set (at most `max` steps).
    /// The change is the larger of the pressure's and the apertures'.
    pub fn judge(
        &mut self,
        steps: u64,
        max: u64,
        before: &Exchange,
        after: &Exchange,
    ) -> Option<u64> {
        if !self.active() {
            return None;
        }
        let (dp, p) = relative(&before.pressure, &after.pressure);
        let (dw0, w0) = relative(&before.aperture_start, &after.aperture_start);
        let (dw1, w1) = relative(&before.aperture_end, &after.aperture_end);
        let p_norm_max = self.p_norm_max.max(p);
        let w_norm_max = self.w_norm_max.max(w0.max(w1));
        let dp = dp / p.max(0.01 * p_norm_max).max(f64::MIN_POSITIVE);
        let dw = (dw0 * dw0 + dw1 * dw1).sqrt()
            / (w0 * w0 + w1 * w1)
                .sqrt()
                .max(0.01 * w_norm_max)
                .max(f64::MIN_POSITIVE);
        let change = dp.max(dw);
        let ratio = if change > 0.0 {
            SAFETY * self.target / change
        } else {
            f64::INFINITY
        };
        if self.can_reject(steps) && change > REJECT * self.target {
            self.rejected += 1;
            self.rejected_steps += steps;
            self.after_reject = true;
            return Some(((steps as f64 * ratio).floor() as u64).clamp(1, steps - 1));
        }
        (self.p_norm_max, self.w_norm_max) = (p_norm_max, w_norm_max);
        // The growth is capped against the wish, not the window taken: a window cut short by the
        // run's end or an output time does not shorten the ones after it. Right after a
        // rejection the window does not grow (the change that rejected it may not be over).
        let cap = if std::mem::take(&mut self.after_reject) {
            steps as f64
        } else {
            GROWTH * self.wish.max(1) as f64
        };
        let grown = (steps as f64 * ratio).min(cap);
        self.wish = (grown.floor() as u64).clamp(1, max.max(1));
        self.windows += 1;
        self.steps += steps;
        self.shortest = if self.windows == 1 {
            steps
        } else {
            self.shortest.min(steps)
        };
        self.longest = self.longest.max(steps);
        None
    }

    /// A window of `steps` > 1 solid steps that failed (an implicit window that did not
    /// converge, a participant that blew up): the steps to run it again with (a quarter).
    pub fn failed(&mut self, steps: u64) -> u64 {
        self.rejected += 1;
        self.failed += 1;
        self.rejected_steps += steps;
        self.after_reject = true;
        (steps / 4).max(1)
    }

    /// The record for summary.json (`None` when windows are fixed).
    pub fn report(&self) -> Option<serde_json::Value> {
        self.active().then(|| {
            serde_json::json!({
                "target": self.target,
                "windows": self.windows,
                "mean_steps": if self.windows > 0 { self.steps as f64 / self.windows as f64 } else { 0.0 },
                "shortest": self.shortest,
                "longest": self.longest,
                "rejected": self.rejected,
                "rejected_steps": self.rejected_steps,
                "failed": self.failed,
            })
        })
    }
}

/// |b − a|₂ and max(|a|₂, |b|₂).
fn relative(a: &[f64], b: &[f64]) -> (f64, f64) {
    let (mut d2, mut a2, mut b2) = (0.0f64, 0.0f64, 0.0f64);
    for (x, y) in a.iter().zip(b) {
        d2 += (y - x) * (y - x);
        a2 += x * x;
        b2 += y * y;
    }
    (d2.sqrt(), a2.sqrt().max(b2.sqrt()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exchange with these pressures and one edge of aperture `w` at both ends.
    fn ex(p: &[f64], w: f64) -> Exchange {
        Exchange {
            aperture_start: vec![w],
            aperture_end: vec![w],
            pressure: p.to_vec(),
            ..Default::default()
        }
    }

    #[test]
    fn fixed_windows_when_off() {
        let mut c = WindowControl::new(0.0);
        assert_eq!(c.steps(100), 100);
        c.judge(100, 100, &ex(&[0.0], 0.0), &ex(&[1.0], 1.0));
        assert_eq!(c.steps(100), 100);
        assert_eq!(c.report(), None);
    }

    #[test]
    fn starts_at_one_step_doubles_while_steady_and_shrinks_on_a_change() {
        let mut c = WindowControl::new(0.01);
        assert_eq!(c.steps(1000), 1, "the first window is one step");
        // A steady exchange: the window doubles each time up to sync_steps.
        let p = ex(&[1.0e6, 2.0e6], 1e-4);
        let mut taken = vec![];
        for _ in 0..12 {
            let n = c.steps(1000);
            taken.push(n);
            c.judge(n, 1000, &p, &p);
        }
        assert_eq!(taken, [1, 2, 4, 8, 16, 32, 64, 128, 256, 512, 1000, 1000]);
        // The pressure up by 10 % over a 1000-step window, a change of 0.1 / 1.1 > 2 targets:
        // the window is run again with 0.9 × 0.01 / (0.1 / 1.1) of its steps.
        let q = ex(&[1.1e6, 2.2e6], 1e-4);
        assert_eq!(c.judge(1000, 1000, &p, &q), Some(99));
        assert_eq!(c.steps(1000), 1000, "a rejection leaves the wish alone");
        // The shorter window changed by half the target (in the apertures this time): accepted,
        // and, right after a rejection, the next is no longer; the one after grows by 1.8,
        // below the cap of 2 × the wish.
        let r = ex(&[1.0e6, 2.0e6], 1.005e-4);
        assert_eq!(c.judge(99, 1000, &p, &r), None);
        assert_eq!(c.steps(1000), 99);
        assert_eq!(c.judge(99, 1000, &p, &r), None);
        let expect = (99.0 * SAFETY * 0.01 / (0.005 / 1.005)).floor() as u64;
        assert_eq!(c.steps(1000), expect);
        assert_eq!((c.windows, c.shortest, c.longest), (14, 1, 1000));
        assert_eq!((c.rejected, c.rejected_steps), (1, 1000));
        // Without re-runs the same window is accepted and the next one is short.
        let mut c = WindowControl::new(0.01);
        c.reject = false;
        while c.steps(1000) < 1000 {
            c.judge(c.steps(1000), 1000, &p, &p);
        }
        assert_eq!(c.judge(1000, 1000, &p, &q), None);
        assert_eq!(c.steps(1000), 99);
    }

    #[test]
    fn a_change_near_zero_is_measured_against_the_run_scale() {
        let mut c = WindowControl::new(0.05);
        c.judge(1, 100, &ex(&[0.0, 0.0], 0.0), &ex(&[1.0e6, 0.0], 1e-4));
        assert_eq!(c.steps(100), 1, "the fill from zero is a full change");
        // A refill at 1e-9 of the scale changing by 100 %, a closed fracture's apertures at
        // 1e-6 of theirs: measured against 1 % of the scales, they are no change.
        for _ in 0..8 {
            let n = c.steps(100);
            c.judge(n, 100, &ex(&[1.0e-3, 0.0], 1e-10), &ex(&[0.0, 1.0e-3], 0.0));
        }
        assert_eq!(c.steps(100), 100);
    }

    #[test]
    fn a_window_cut_short_does_not_shorten_the_next() {
        let mut c = WindowControl::new(0.1);
        let p = ex(&[1.0], 1.0);
        for _ in 0..10 {
            let n = c.steps(64);
            c.judge(n, 64, &p, &p);
        }
        assert_eq!(c.steps(64), 64);
        c.judge(3, 64, &p, &p);
        assert_eq!(c.steps(64), 64);
    }

    #[test]
    fn a_restart_keeps_the_wish_under_the_scene_target() {
        let mut c = WindowControl::new(0.02);
        let p = ex(&[1.0], 1.0);
        for _ in 0..4 {
            let n = c.steps(100);
            c.judge(n, 100, &p, &p);
        }
        let mut resumed = WindowControl::new(0.02);
        resumed.resume(c.clone());
        assert_eq!(resumed, c);
        assert_eq!(resumed.steps(100), 16);
    }
}
