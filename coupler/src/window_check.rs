//! The explicit window check: a bounded but wrong explicit staggering, caught as it runs.
//!
//! An explicit window hands the solid the pressure of the last window, p_{w−1}, and ends with
//! the fluid's answer p_w to the solid's apertures. Every `coupling.check_every` windows the
//! coupler re-runs the window once with p_w — the first iteration an implicit scheme would
//! take — and the relative change of the fluid's answer, d = |p′_w − p_w|₂ / max(|p′_w|₂,
//! |p_w|₂), is the window's **defect**: how far its exchanged pressure is from being consistent
//! with the solid's motion over the window. A staggering that rings or lags (a stiff fluid, a
//! window longer than the fluid's time scale) keeps a defect of order one over many windows; a
//! right one has a defect that shrinks with the window and jumps only for a few windows at a
//! transient (a step of the well pressure, a burst of breaking joints). So the check falls on
//! the window that completes every `coupling.check_every` solid steps (every window when the
//! window is longer), and checks in a row above `coupling.check_tolerance` that cover
//! [`CHECK_STRIKES`] × `check_every` solid steps stop the run (three checks, or fewer when each
//! window is longer than `check_every`): a defect that lasted that long is not a transient. The
//! defaults (100 steps, 0.1) were set from the hard cases (docs/coupling.md, "The explicit
//! window check"). The window is then run a third time from its start exactly as it first ran
//! (nothing the check broke is kept), so a checked run gives the results of an unchecked one
//! bit for bit (`scheme.rs`).

use fdem_scene::scene::{Coupling, CHECK_STRIKES};

/// The defect of a re-run that failed or answered non-finite pressures: 2, the largest that
/// two finite answers can differ by in this measure (|p − q| ≤ |p| + |q| ≤ 2 max(|p|, |q|)).
pub const FAILED: f64 = 2.0;

/// Settings and record of the window checks of a run.
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct WindowCheck {
    /// Solid steps between checks (0 = none).
    pub every: u64,
    pub tolerance: f64,
    /// Checks above the tolerance in a row, ending with the last one, and the solid steps they
    /// cover (each at least `every`).
    pub strikes: u32,
    #[serde(default)]
    pub strike_steps: u64,
    /// Checks made (skipped ones, at a pressure near zero, not counted).
    pub count: u64,
    /// Largest defect seen, and the window of it.
    pub max: Option<(f64, u64)>,
    /// Defect of the last check, and its window.
    pub last: Option<(f64, u64)>,
    /// Largest |p_w|₂ of a checked window so far, Pa (the scale of the near-zero skip).
    p_norm_max: f64,
}

/// What a check concluded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Verdict {
    /// The defect was not measured (the pressure is near zero: a filling network).
    Skipped,
    Within,
    /// Above the tolerance, but fewer than [`CHECK_STRIKES`] in a row.
    Strike,
    /// [`CHECK_STRIKES`] in a row: the run must stop.
    Stop,
}

impl WindowCheck {
    pub fn new(every: u64, tolerance: f64) -> WindowCheck {
        WindowCheck {
            every,
            tolerance,
            ..WindowCheck::default()
        }
    }

    /// The settings of the scene's `[coupling]`.
    pub fn from_scene(c: &Coupling) -> WindowCheck {
        WindowCheck::new(c.check_every, c.check_tolerance)
    }

    /// The log's note for window `index`: its defect if it was checked.
    pub fn note(&self, index: u64) -> String {
        match self.last {
            Some((d, at)) if at == index => format!(
                "window check: defect {d:.4e} ({} in a row above {}, over {} of the {} solid steps that stop the run)",
                self.strikes,
                self.tolerance,
                self.strike_steps,
                u64::from(CHECK_STRIKES) * self.every
            ),
            _ => String::new(),
        }
    }

    /// Continues the record of a restarted run (the settings stay this run's).
    pub fn resume(&mut self, saved: WindowCheck) {
        *self = WindowCheck {
            every: self.every,
            tolerance: self.tolerance,
            ..saved
        };
    }

    /// Whether the window from solid step `from` to step `to` is checked: it completes a
    /// multiple of `every` steps.
    pub fn due(&self, from: u64, to: u64) -> bool {
        self.every > 0 && to / self.every > from / self.every
    }

    /// Records the defect of window `index` of `steps` solid steps between the pressure it
    /// ended with, `p`, and the fluid's answer `p_check` after the re-run with it (`None`: the
    /// re-run failed, a strike).
    pub fn record(
        &mut self,
        index: u64,
        steps: u64,
        p: &[f64],
        p_check: Option<&[f64]>,
    ) -> Verdict {
        let a = p.iter().map(|v| v * v).sum::<f64>().sqrt();
        // The scale of the skip is the run's own pressure: a wild re-run must not raise it.
        self.p_norm_max = self.p_norm_max.max(a);
        // A network filling from a pressure near zero gives ratios near 1 (as the monitor's
        // exchange change skips them). Skipped checks leave the count of strikes as it is.
        if a == 0.0 || a < 0.01 * self.p_norm_max {
            return Verdict::Skipped;
        }
        let d = match p_check {
            Some(q) => {
                let (mut d2, mut b2) = (0.0f64, 0.0f64);
                for (x, y) in p.iter().zip(q) {
                    d2 += (x - y) * (x - y);
                    b2 += y * y;
                }
                let d = d2.sqrt() / a.max(b2.sqrt());
                if d.is_finite() {
                    d
                } else {
                    FAILED
                }
            }
            None => FAILED,
        };
        self.count += 1;
        self.last = Some((d, index));
        if self.max.is_none_or(|(m, _)| d > m) {
            self.max = Some((d, index));
        }
        if d > self.tolerance {
            self.strikes += 1;
            self.strike_steps += steps.max(self.every);
            if self.strike_steps >= u64::from(CHECK_STRIKES) * self.every {
                Verdict::Stop
            } else {
                Verdict::Strike
            }
        } else {
            self.strikes = 0;
            self.strike_steps = 0;
            Verdict::Within
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Verdict, WindowCheck};

    #[test]
    fn checks_fall_on_the_window_that_completes_every_nth_step() {
        let c = WindowCheck::new(100, 0.1);
        // Windows of 5 steps: windows 20, 40, 60 (index w spans steps 5(w − 1) … 5w).
        let due: Vec<u64> = (1..=60).filter(|&w| c.due(5 * (w - 1), 5 * w)).collect();
        assert_eq!(due, vec![20, 40, 60]);
        // Windows longer than the spacing: every one.
        assert!((1..10).all(|w| c.due(1000 * (w - 1), 1000 * w)));
        assert!(!(1..60).any(|w| WindowCheck::new(0, 0.1).due(w - 1, w)));
    }

    #[test]
    fn three_defects_in_a_row_stop_and_one_within_resets_the_count() {
        let mut c = WindowCheck::new(1, 0.1);
        let p = [1.0e6, 2.0e6];
        let off = [1.3e6, 2.6e6]; // defect 0.3 / 1.3 = 0.23
        let near = [1.01e6, 2.02e6];
        let nan = [f64::NAN, 2.0e6];
        assert_eq!(c.record(1, 1, &p, Some(&off)), Verdict::Strike);
        assert_eq!(c.record(2, 1, &p, Some(&off)), Verdict::Strike);
        assert_eq!(c.record(3, 1, &p, Some(&near)), Verdict::Within);
        assert_eq!(c.record(4, 1, &p, Some(&off)), Verdict::Strike);
        assert_eq!(c.record(5, 1, &p, Some(&nan)), Verdict::Strike);
        assert_eq!(c.record(6, 1, &p, None), Verdict::Stop);
        let (m, at) = c.max.unwrap();
        assert!(m == super::FAILED && at == 5, "{m} at {at}");
        assert_eq!(c.count, 6);
    }

    #[test]
    fn windows_longer_than_the_spacing_stop_sooner() {
        // Three checks cover 300 solid steps at every = 100: windows of 150 steps need two,
        // windows of 300 steps one.
        let (p, off) = ([1.0e6], [2.0e6]);
        let mut c = WindowCheck::new(100, 0.1);
        assert_eq!(c.record(1, 150, &p, Some(&off)), Verdict::Strike);
        assert_eq!(c.record(2, 150, &p, Some(&off)), Verdict::Stop);
        let mut c = WindowCheck::new(100, 0.1);
        assert_eq!(c.record(1, 300, &p, Some(&off)), Verdict::Stop);
        let mut c = WindowCheck::new(100, 0.1);
        for w in 1..3 {
            assert_eq!(c.record(w, 5, &p, Some(&off)), Verdict::Strike);
        }
        assert_eq!(c.record(3, 5, &p, Some(&off)), Verdict::Stop);
    }

    #[test]
    fn a_pressure_near_zero_is_not_checked() {
        let mut c = WindowCheck::new(1, 0.1);
        assert_eq!(
            c.record(1, 1, &[0.0, 0.0], Some(&[0.0, 0.0])),
            Verdict::Skipped
        );
        // A wild re-run does not raise the scale of the skip.
        assert_eq!(
            c.record(2, 1, &[1e6, 1e6], Some(&[1e9, 1e9])),
            Verdict::Strike
        );
        assert_eq!(
            c.record(3, 1, &[1e5, 1e5], Some(&[1e5, 1e5])),
            Verdict::Within
        );
        assert_eq!(
            c.record(4, 1, &[1.0, 0.0], Some(&[0.0, 1.0])),
            Verdict::Skipped
        );
        assert_eq!(c.count, 2);
    }
}
