//! Explicit coupling schemes over sync windows of k solid steps (DESIGN §7).
//!
//! - **Gauss–Seidel**: the solid advances with the pressure of the last window, then the fluid
//!   advances with the solid's new apertures (k = 1 is the paper's step-by-step staggering).
//! - **Jacobi**: both advance from the last window's values (concurrently, on two threads).
//!
//! Window 0 is the initial state: both participants' outputs before any step. The exchange
//! holds, after each window, the latest outputs of both sides; the log records them (see
//! `docs/coupling.md` for which window's values each participant received).

use crate::accelerate::{residual, Accelerator};
use crate::participant::{Diagnostics, Exchange, Participant, Role, Window};
use crate::window_check::{Verdict, WindowCheck};
use crate::window_control::WindowControl;
use fdem_scene::scene::{Coupling, CouplingScheme, Interpolation};
use fdem_scene::{Error, Result};
use std::time::Instant;

/// Wall time spent per part of a run, s.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
pub struct WallTimes {
    /// Solid steps and the choice of its step (the coupled critical step).
    pub solid_s: f64,
    pub fluid_s: f64,
    /// Copying arrays between the participants (get/set), s.
    pub exchange_s: f64,
    pub logging_s: f64,
    pub output_s: f64,
    /// The explicit window checks' extra passes (`window_check.rs`), s.
    #[serde(default)]
    pub check_s: f64,
}

/// The coupled pair and the state of the windows.
pub struct Coupler {
    pub solid: Box<dyn Participant>,
    /// `None` for scenes without `[fluid]` (the solid runs alone, with its scene loads).
    pub fluid: Option<Box<dyn Participant>>,
    pub scheme: CouplingScheme,
    /// Solid steps per window (k ≥ 1).
    pub sync_steps: u64,
    /// Latest outputs of both participants.
    pub ex: Exchange,
    /// Index of the last completed window (0 = the initial state).
    pub window: u64,
    pub time: f64,
    pub steps: u64,
    pub wall: WallTimes,
    /// Bulk modulus of the fluid, Pa (bounds a credible pressure).
    bulk_modulus: f64,
    monitor: PressureMonitor,
    /// Settings and state of the implicit scheme.
    pub implicit: Implicit,
    /// Explicit schemes: the window checks (`window_check.rs`).
    pub check: WindowCheck,
    /// Adaptive window lengths (`window_control.rs`; off: every window has `sync_steps`).
    pub control: WindowControl,
    /// The last error came from the window check's verdict (never retried shorter).
    check_verdict: bool,
}

/// What a restarted run needs of the coupler after a window: the exchange, the clock, the wall
/// times so far, the divergence monitor and the acceleration's history (IQN-ILS reuses past
/// windows' columns).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct CouplerState {
    ex: Exchange,
    window: u64,
    /// s.
    time: f64,
    steps: u64,
    wall: WallTimes,
    monitor: PressureMonitor,
    acc: Accelerator,
    iterations_total: u64,
    #[serde(default)]
    check: WindowCheck,
    #[serde(default)]
    control: WindowControl,
}

/// The implicit scheme: iterate a window until the relative pressure residual
/// |H(P) − P| / max(|H(P)|, |P|) is below `tolerance` (DESIGN §7, `accelerate.rs`).
pub struct Implicit {
    pub acc: Accelerator,
    pub max_iterations: u32,
    pub tolerance: f64,
    /// Keep every iteration's exchange of the last window in `iterations` (for the log).
    pub record: bool,
    pub iterations: Vec<Iteration>,
    /// Iterations summed over the run.
    pub total: u64,
    /// The pressure the solid sees inside the window: held, or ramped from the window's start.
    pub interpolation: Interpolation,
    /// The last window ended without converging (adaptive windows run it again shorter).
    pub unconverged: bool,
}

/// One iteration of an implicit window: the pressure the solid received, the outputs of both
/// participants, and the residual.
#[derive(Debug, Clone)]
pub struct Iteration {
    pub index: u32,
    pub pressure_in: Vec<f64>,
    pub outputs: Exchange,
    pub residual: f64,
}

impl Implicit {
    pub fn from_scene(c: &Coupling) -> Implicit {
        Implicit {
            acc: Accelerator::new(c.acceleration, c.relaxation, c.reuse),
            max_iterations: c.max_iterations.max(1),
            tolerance: c.tolerance,
            record: false,
            iterations: vec![],
            total: 0,
            interpolation: c.interpolation,
            unconverged: false,
        }
    }
}

impl Coupler {
    /// Couples `solid` and `fluid` and gathers the initial outputs (window 0).
    pub fn new(
        mut solid: Box<dyn Participant>,
        mut fluid: Option<Box<dyn Participant>>,
        scheme: CouplingScheme,
        sync_steps: u64,
        sizes: (usize, usize),
        bulk_modulus: f64,
    ) -> Result<Coupler> {
        if sync_steps == 0 {
            return Err(Error::Other(
                "coupling.sync_steps must be at least 1".into(),
            ));
        }
        check_role(solid.as_ref(), Role::Solid)?;
        let mut ex = Exchange::sized(sizes.0, sizes.1);
        solid.get_outputs(&mut ex)?;
        if let Some(f) = fluid.as_mut() {
            check_role(f.as_ref(), Role::Fluid)?;
            f.get_outputs(&mut ex)?;
        }
        Ok(Coupler {
            solid,
            fluid,
            scheme,
            sync_steps,
            ex,
            window: 0,
            time: 0.0,
            steps: 0,
            wall: WallTimes::default(),
            bulk_modulus,
            monitor: PressureMonitor::default(),
            implicit: Implicit::from_scene(&Coupling::default()),
            check: WindowCheck::from_scene(&Coupling::default()),
            control: WindowControl::default(),
            check_verdict: false,
        })
    }

    /// Takes the scene's settings of the implicit scheme and of the explicit window check.
    pub fn configure(&mut self, coupling: &Coupling) {
        self.implicit = Implicit::from_scene(coupling);
        self.check = WindowCheck::from_scene(coupling);
        // Without a fluid there is no exchange to follow: fixed windows.
        let change = if self.fluid.is_some() {
            coupling.window_change
        } else {
            0.0
        };
        self.control = WindowControl::new(change);
    }

    /// The first participant (the solid, then the fluid) without the capability `can`.
    pub fn lacking(&self, can: impl Fn(&dyn Participant) -> bool) -> Option<&dyn Participant> {
        std::iter::once(&self.solid)
            .chain(self.fluid.as_ref())
            .map(|p| p.as_ref())
            .find(|&p| !can(p))
    }

    /// The window that would come next with at most `max_steps` solid steps (the last window
    /// of a run may be shorter than k; adaptive windows are at most k). Asks the solid for its
    /// step.
    pub fn next_window(&mut self, max_steps: u64) -> Result<Window> {
        let t = Instant::now();
        let dt = self.solid.step(&self.ex)?;
        self.wall.solid_s += t.elapsed().as_secs_f64();
        let dt = dt.ok_or_else(|| {
            Error::Other(format!(
                "{}: gives no time step (a solid participant must)",
                self.solid.label()
            ))
        })?;
        let steps = self.control.steps(self.sync_steps).min(max_steps).max(1);
        let t1 = Window::end(self.time, dt, steps);
        Ok(Window {
            index: self.window + 1,
            iteration: 0,
            t0: self.time,
            t1,
            steps,
            dt,
            rerun: self.scheme == CouplingScheme::Implicit || self.control.can_reject(steps),
            keep_breaks: self.scheme == CouplingScheme::Implicit,
        })
    }

    /// Like [`Coupler::next_window`], shortened so the window ends at the first step at or past
    /// `end` s (a run's end, a comparison time).
    pub fn next_window_until(&mut self, end: f64, max_steps: u64) -> Result<Window> {
        let w = self.next_window(max_steps)?;
        let left = ((end - w.t0) / w.dt).ceil().max(1.0) as u64;
        if left < w.steps {
            self.next_window(left)
        } else {
            Ok(w)
        }
    }

    /// Advances one window with the scheme. On error the state is that of the failure (the
    /// run stops; nothing is written from it).
    ///
    /// With adaptive windows (`window_control.rs`) a window that changed too much is run
    /// again from its start, shorter: `w` is then the window taken.
    pub fn advance(&mut self, w: &mut Window) -> Result<()> {
        let start = self
            .control
            .active()
            .then(|| (self.ex.clone(), self.check.clone()));
        let mut redo = 0;
        loop {
            let done = self.advance_scheme(w, redo);
            let Some((ex0, check0)) = &start else {
                done?;
                break;
            };
            let steps = match done {
                // A window that failed — an implicit one that did not converge, or a pass
                // that blew up in participants that can still return to the window's start —
                // is run again a quarter as long, down to one solid step.
                Err(e) => {
                    // A window check's verdict is not a failure of the window: a checked run
                    // takes the windows of an unchecked one.
                    let retry = self.control.can_reject(w.steps)
                        && !self.check_verdict
                        && (self.implicit.unconverged || self.lacking(|p| p.recovers()).is_none());
                    if !retry {
                        return Err(e);
                    }
                    self.control.failed(w.steps)
                }
                Ok(()) => match self.control.judge(w.steps, self.sync_steps, ex0, &self.ex) {
                    Some(steps) => steps,
                    None => break,
                },
            };
            // Back to the window's start; the participants restore theirs on the re-run (an
            // iteration > 0; its first pass keeps no joint the longer attempt broke).
            self.ex.clone_from(ex0);
            self.check.clone_from(check0);
            redo += 1;
            *w = Window {
                t1: Window::end(w.t0, w.dt, steps),
                steps,
                ..*w
            };
        }
        self.window = w.index;
        self.time = w.t1;
        self.steps += w.steps;
        self.check(w)
    }

    /// The scheme's passes over window `w`; `redo` > 0 for a window run again shorter.
    fn advance_scheme(&mut self, w: &Window, redo: u32) -> Result<()> {
        self.check_verdict = false;
        let coupled = self.fluid.is_some();
        let implicit = self.scheme == CouplingScheme::Implicit;
        let ctx = |e: Error, who: &str| {
            let msg = e.to_string();
            let hint = match (coupled && !msg.contains("Cure:"), implicit) {
                (false, _) => String::new(),
                (true, false) => " (coupled run: if the exchange is what blows up, the cure is a smaller coupling.sync_steps, fluid.scheme = \"implicit\", or coupling.scheme = \"implicit\")".to_string(),
                (true, true) => " (implicit coupling: if a re-run of the window is what blows up, the cure is a smaller coupling.sync_steps or fluid.scheme = \"implicit\")".to_string(),
            };
            Error::Other(format!(
                "window {} (t = {:.6e} … {:.6e} s), {who}: {msg}{hint}",
                w.index, w.t0, w.t1
            ))
        };
        match (self.scheme, self.fluid.is_some()) {
            (_, false) => {
                self.solid_inputs(&ctx)?;
                let t = Instant::now();
                self.solid.advance(w).map_err(|e| ctx(e, "solid"))?;
                self.wall.solid_s += t.elapsed().as_secs_f64();
                let t = Instant::now();
                self.solid
                    .get_outputs(&mut self.ex)
                    .map_err(|e| ctx(e, "solid"))?;
                self.wall.exchange_s += t.elapsed().as_secs_f64();
            }
            (CouplingScheme::Implicit, true) => self.advance_implicit(w, redo, &ctx)?,
            (_, true) => {
                // A re-run of a rejected window restores the start (iterations 1, 2 are the
                // window check's passes).
                let w = &Window {
                    iteration: if redo > 0 { 2 + redo } else { 0 },
                    keep_breaks: false,
                    ..*w
                };
                if self.check.due(self.steps, self.steps + w.steps) {
                    let before = self.ex.clone();
                    let first = Window { rerun: true, ..*w };
                    self.explicit_pass(&first, &ctx)?;
                    self.check_window(&first, before, &ctx)?;
                } else {
                    self.explicit_pass(w, &ctx)?;
                }
            }
        }
        Ok(())
    }

    /// One window of the explicit scheme (Gauss–Seidel or Jacobi).
    fn explicit_pass(&mut self, w: &Window, ctx: &dyn Fn(Error, &str) -> Error) -> Result<()> {
        if self.scheme == CouplingScheme::Jacobi {
            self.jacobi(w, ctx)
        } else {
            self.solid_inputs(ctx)?;
            self.staggered(w, ctx)
        }
    }

    /// The window check after an explicit window's first pass `w` (`window_check.rs`): a
    /// re-run with the window's end pressure measures its defect, and a third pass from the
    /// start with the inputs of the first (`before`) gives back the window's results bit for bit.
    fn check_window(
        &mut self,
        w: &Window,
        before: Exchange,
        ctx: &dyn Fn(Error, &str) -> Error,
    ) -> Result<()> {
        let (wall, t) = (self.wall, Instant::now());
        let first = self.ex.clone();
        let again = Window {
            iteration: w.iteration.max(1),
            ..*w
        };
        // A re-run that fails (the solid diverging under p_w, the fluid refusing the apertures)
        // is a strike, not the end of a run that may be right.
        let rerun = self
            .solid_inputs(ctx)
            .and_then(|()| self.staggered(&again, ctx));
        let answer = rerun.is_ok().then_some(self.ex.pressure.as_slice());
        let verdict = self.check.record(w.index, w.steps, &first.pressure, answer);
        let defect = self.check.last.map_or(0.0, |(d, _)| d);
        self.ex = before;
        self.explicit_pass(
            &Window {
                iteration: 2,
                ..again
            },
            ctx,
        )?;
        self.wall = wall;
        self.wall.check_s += t.elapsed().as_secs_f64();
        if let Some(what) = first_difference(&first, &self.ex) {
            self.check_verdict = true;
            return Err(Error::Other(format!(
                "window {} (t = {:.6e} … {:.6e} s): the window check's re-run from the window's start did not reproduce its first pass ({what}): a participant does not return to its saved state exactly (an FMU's fmi3SetFMUState, an external participant's repeat of a window). Cure: coupling.check_every = 0",
                w.index, w.t0, w.t1
            )));
        }
        if verdict == Verdict::Stop {
            self.check_verdict = true;
            let mut cures = vec![];
            if self.sync_steps > 1 {
                cures.push(format!(
                    "a smaller coupling.sync_steps (now {})",
                    self.sync_steps
                ));
            }
            if self.sync_steps > 1 && !self.control.active() {
                cures.push("coupling.window_change = 0.01 (adaptive windows)".into());
            }
            if self.control.active() {
                cures.push(format!(
                    "a smaller coupling.window_change (now {})",
                    self.control.target
                ));
            }
            if self.scheme == CouplingScheme::Jacobi {
                cures.push("coupling.scheme = \"gauss-seidel\" (Jacobi lags both sides)".into());
            }
            cures.push("coupling.scheme = \"implicit\"".into());
            let now = match &rerun {
                Ok(()) => format!(
                    "now {defect:.3}: re-run with its own end pressure, the window's fluid pressure changes by {:.1} %",
                    100.0 * defect
                ),
                Err(e) => format!("now the re-run with its own end pressure failed: {e}"),
            };
            return Err(Error::Other(format!(
                "window {} (t = {:.6e} … {:.6e} s): the explicit coupling is wrong though bounded: {} window checks in a row, over {} solid steps, found a defect above coupling.check_tolerance = {} ({now}). Cure: {} (coupling.check_every = 0 runs on unchecked)",
                w.index,
                w.t0,
                w.t1,
                self.check.strikes,
                self.check.strike_steps,
                self.check.tolerance,
                cures.join(", or ")
            )));
        }
        Ok(())
    }

    /// Jacobi: both participants advance from the last window's values, on two threads.
    fn jacobi(&mut self, w: &Window, ctx: &dyn Fn(Error, &str) -> Error) -> Result<()> {
        self.solid_inputs(ctx)?;
        let Some(fluid) = self.fluid.as_mut() else {
            return Ok(());
        };
        let t = Instant::now();
        fluid.set_inputs(&self.ex).map_err(|e| ctx(e, "fluid"))?;
        self.wall.exchange_s += t.elapsed().as_secs_f64();
        let solid = &mut self.solid;
        let ((rs, ts), (rf, tf)) = std::thread::scope(|s| {
            let h = s.spawn(|| timed(|| fluid.advance(w)));
            let a = timed(|| solid.advance(w));
            let b = h
                .join()
                .unwrap_or_else(|_| (Err(Error::Other("the fluid thread panicked".into())), 0.0));
            (a, b)
        });
        self.wall.solid_s += ts;
        self.wall.fluid_s += tf;
        rs.map_err(|e| ctx(e, "solid"))?;
        rf.map_err(|e| ctx(e, "fluid"))?;
        let t = Instant::now();
        self.solid
            .get_outputs(&mut self.ex)
            .map_err(|e| ctx(e, "solid"))?;
        fluid
            .get_outputs(&mut self.ex)
            .map_err(|e| ctx(e, "fluid"))?;
        self.wall.exchange_s += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Hands the current pressure to the solid.
    fn solid_inputs(&mut self, ctx: &dyn Fn(Error, &str) -> Error) -> Result<()> {
        let t = Instant::now();
        self.solid
            .set_inputs(&self.ex)
            .map_err(|e| ctx(e, "solid"))?;
        self.wall.exchange_s += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// One Gauss–Seidel pass over the window: the solid (inputs already set), then the fluid
    /// with the solid's new apertures. Leaves both outputs in the exchange.
    fn staggered(&mut self, w: &Window, ctx: &dyn Fn(Error, &str) -> Error) -> Result<()> {
        let Some(fluid) = self.fluid.as_mut() else {
            return Ok(());
        };
        let t = Instant::now();
        self.solid.advance(w).map_err(|e| ctx(e, "solid"))?;
        self.wall.solid_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        self.solid
            .get_outputs(&mut self.ex)
            .map_err(|e| ctx(e, "solid"))?;
        fluid.set_inputs(&self.ex).map_err(|e| ctx(e, "fluid"))?;
        self.wall.exchange_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        fluid.advance(w).map_err(|e| ctx(e, "fluid"))?;
        self.wall.fluid_s += t.elapsed().as_secs_f64();
        let t = Instant::now();
        fluid
            .get_outputs(&mut self.ex)
            .map_err(|e| ctx(e, "fluid"))?;
        self.wall.exchange_s += t.elapsed().as_secs_f64();
        Ok(())
    }

    /// Iterates the window to convergence: the solid with the pressure guess, then the fluid
    /// with the solid's apertures; the acceleration proposes the next guess. Each re-run starts
    /// from the window's start state (the participants' `advance` contract).
    fn advance_implicit(
        &mut self,
        w: &Window,
        redo: u32,
        ctx: &dyn Fn(Error, &str) -> Error,
    ) -> Result<()> {
        if self.fluid.is_none() {
            return Ok(());
        }
        self.implicit.unconverged = false;
        if redo > 0 {
            // The longer attempt's secant pairs belong to another window's map.
            self.implicit.acc.drop_window();
        }
        self.implicit.acc.start_window();
        self.implicit.iterations.clear();
        let mut p_in = self.ex.pressure.clone();
        // The window's start values: both participants' converged outputs of the last window.
        let start = (self.implicit.interpolation == Interpolation::Linear).then(|| self.ex.clone());
        let mut last = f64::NAN;
        for it in 0..self.implicit.max_iterations {
            // A re-run shorter window's passes all restore (iterations after the longer
            // attempt's), its first keeping none of the joints that attempt broke.
            let wi = Window {
                iteration: if redo > 0 {
                    redo.saturating_mul(self.implicit.max_iterations)
                        .saturating_add(it)
                } else {
                    it
                },
                rerun: true,
                keep_breaks: redo == 0 || it > 0,
                ..*w
            };
            self.ex.pressure.clone_from(&p_in);
            self.solid_inputs(ctx)?;
            if let (Some(s), Some(fluid)) = (&start, self.fluid.as_mut()) {
                self.solid
                    .set_inputs_start(s)
                    .map_err(|e| ctx(e, "solid"))?;
                fluid.set_inputs_start(s).map_err(|e| ctx(e, "fluid"))?;
            }
            self.staggered(&wi, ctx)?;
            let r = residual(&p_in, &self.ex.pressure);
            last = r;
            let imp = &mut self.implicit;
            imp.total += 1;
            if imp.record {
                imp.iterations.push(Iteration {
                    index: it,
                    pressure_in: p_in.clone(),
                    outputs: self.ex.clone(),
                    residual: r,
                });
            }
            if !r.is_finite() {
                break;
            }
            if r <= imp.tolerance {
                return Ok(());
            }
            p_in = imp.acc.propose(&p_in, &self.ex.pressure);
        }
        self.implicit.unconverged = true;
        let imp = &self.implicit;
        // Suggest the other acceleration: IQN-ILS where relaxation stalls, Aitken where the
        // quasi-Newton model keeps breaking down.
        let other = match imp.acc.kind() {
            fdem_scene::scene::Acceleration::IqnIls => "aitken",
            _ => "iqn-ils",
        };
        // A one-step window has no smaller one (adaptive windows end their retries there).
        let (shorter, one) = if w.steps > 1 {
            ("a smaller coupling.sync_steps, ", "")
        } else {
            ("", " over one solid step")
        };
        Err(Error::Other(format!(
            "window {} (t = {:.6e} … {:.6e} s): the implicit coupling did not converge in {} iterations{one} (relative pressure residual {:.3e}, tolerance {:e}). Cure: {shorter}more coupling.max_iterations, or coupling.acceleration = \"{other}\"",
            w.index,
            w.t0,
            w.t1,
            imp.max_iterations,
            last,
            imp.tolerance
        )))
    }

    /// The coupler's own state after a window (for a restart file; the participants' states
    /// are saved by themselves).
    pub fn save_state(&self) -> CouplerState {
        CouplerState {
            ex: self.ex.clone(),
            window: self.window,
            time: self.time,
            steps: self.steps,
            wall: self.wall,
            monitor: self.monitor.clone(),
            acc: self.implicit.acc.clone(),
            iterations_total: self.implicit.total,
            check: self.check.clone(),
            control: self.control.clone(),
        }
    }

    /// Returns to a state from [`Self::save_state`] of a coupler of the same scene.
    pub fn load_state(&mut self, s: CouplerState) -> Result<()> {
        let sizes = |e: &Exchange| {
            [
                e.aperture_start.len(),
                e.aperture_end.len(),
                e.edge_length.len(),
                e.broken.len(),
                e.pressure.len(),
            ]
        };
        if sizes(&s.ex) != sizes(&self.ex) {
            return Err(Error::Other(format!(
                "the saved exchange has arrays of sizes {:?}, the scene's network {:?}",
                sizes(&s.ex),
                sizes(&self.ex)
            )));
        }
        self.ex = s.ex;
        self.window = s.window;
        self.time = s.time;
        self.steps = s.steps;
        self.wall = s.wall;
        self.monitor = s.monitor;
        self.implicit.acc = s.acc;
        self.implicit.total = s.iterations_total;
        self.check.resume(s.check);
        self.control.resume(s.control);
        Ok(())
    }

    /// Diagnostics of both participants.
    pub fn diagnostics(&self) -> Diagnostics {
        let d = self.solid.diagnostics();
        match &self.fluid {
            Some(f) => d.merge(f.diagnostics()),
            None => d,
        }
    }

    /// Divergence of the coupling: non-finite exchanged values, an incredible pressure, or a
    /// pressure change that grows geometrically window after window (the signature of an
    /// unstable explicit staggering).
    fn check(&mut self, w: &Window) -> Result<()> {
        let cure = "Cure: a smaller coupling.sync_steps, fluid.scheme = \"implicit\", or coupling.scheme = \"implicit\"";
        let ex = &self.ex;
        // Non-finite apertures and lengths are refused by the fluid's input checks (and the
        // solid stops on non-finite positions itself); the pressure is checked here.
        if self.fluid.is_none() {
            return Ok(());
        }
        if let Some(i) = ex.pressure.iter().position(|v| !v.is_finite()) {
            return Err(Error::Other(format!(
                "window {} (t = {:.6e} s): the coupling diverged: pressure[{i}] = {}. {cure}",
                w.index, w.t1, ex.pressure[i]
            )));
        }
        let pmax = ex.pressure.iter().fold(0.0f64, |m, &p| m.max(p.abs()));
        if pmax > 100.0 * self.bulk_modulus {
            return Err(Error::Other(format!(
                "window {} (t = {:.6e} s): the coupling diverged: pressure {pmax:.3e} Pa exceeds 100 × the fluid bulk modulus. {cure}",
                w.index, w.t1
            )));
        }
        if self.monitor.update(&ex.pressure, pmax) {
            return Err(Error::Other(format!(
                "window {} (t = {:.6e} s): the coupling diverged: the pressure change doubled in each of the last {} windows (an unstable explicit staggering). {cure}",
                w.index,
                w.t1,
                PressureMonitor::WINDOWS
            )));
        }
        Ok(())
    }

    /// The largest median, over 100 recorded windows, of the exchange change
    /// |p_w − p_{w−1}|₂ / |p_w|₂ (see `PressureMonitor`); `None` before 100 windows with
    /// pressure were recorded.
    pub fn exchange_change_max(&self) -> Option<f64> {
        self.monitor.rel_change_median_max
    }

    /// Ends both participants.
    pub fn finish(&mut self) -> Result<()> {
        self.solid.finish()?;
        if let Some(f) = self.fluid.as_mut() {
            f.finish()?;
        }
        Ok(())
    }
}

fn check_role(p: &dyn Participant, role: Role) -> Result<()> {
    if p.role() != role {
        return Err(Error::Other(format!(
            "{} is a {} participant, but the {} was expected",
            p.label(),
            p.role().name(),
            role.name()
        )));
    }
    Ok(())
}

/// The first exchanged value that differs between `a` and `b`, named (`None`: identical).
fn first_difference(a: &Exchange, b: &Exchange) -> Option<String> {
    let f64s = [
        ("aperture_start", &a.aperture_start, &b.aperture_start),
        ("aperture_end", &a.aperture_end, &b.aperture_end),
        ("edge_length", &a.edge_length, &b.edge_length),
        ("pressure", &a.pressure, &b.pressure),
    ];
    for (name, x, y) in f64s {
        if let Some(i) = (0..x.len().max(y.len())).find(|&i| x.get(i) != y.get(i)) {
            return Some(format!("{name}[{i}]: {:?} then {:?}", x.get(i), y.get(i)));
        }
    }
    let (x, y) = (&a.broken, &b.broken);
    (0..x.len().max(y.len()))
        .find(|&i| x.get(i) != y.get(i))
        .map(|i| format!("broken[{i}]: {:?} then {:?}", x.get(i), y.get(i)))
}

fn timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64())
}

/// Watches max |p_w − p_{w−1}|: growth by 2× in each of `WINDOWS` windows in a row while the
/// change is above 10% of the pressure scale is a divergence (a physical transient does not
/// double its increment for that long at that size).
///
/// It also keeps the **exchange change** of each window, |p_w − p_{w−1}|₂ / |p_w|₂
/// (dimensionless): in an explicit scheme the solid ran the window with p_{w−1} while the fluid
/// ended it at p_w, so it is the staggered step's interface residual plus the physical change
/// over the window's steps; in a converged implicit run only the latter. Windows whose pressure
/// norm is below 1 % of the largest so far are skipped (a filling or refilling network would
/// report ratios near 1 from a pressure near 0). The largest median over `CHANGE_WINDOWS`
/// recorded windows is the run's figure.
#[derive(Debug, Default, Clone, serde::Serialize, serde::Deserialize)]
struct PressureMonitor {
    last: Vec<f64>,
    /// max |p_w − p_{w−1}| of the last window, Pa.
    last_change: f64,
    growing: u32,
    /// Exchange changes of the last `CHANGE_WINDOWS` recorded windows (ring buffer).
    #[serde(default)]
    rel_changes: Vec<f64>,
    /// Slot of `rel_changes` the next change goes to.
    #[serde(default)]
    next: usize,
    /// Largest |p_w|₂ so far, Pa (the scale of the 1 % skip).
    #[serde(default)]
    p_norm_max: f64,
    /// Largest median of a full `rel_changes` over the run (`None` until it first fills).
    #[serde(default)]
    rel_change_median_max: Option<f64>,
}

impl PressureMonitor {
    const WINDOWS: u32 = 8;
    /// Windows of the exchange change's running median.
    const CHANGE_WINDOWS: usize = 100;

    fn update(&mut self, p: &[f64], pmax: f64) -> bool {
        if self.last.len() != p.len() {
            self.last = p.to_vec();
            return false;
        }
        let (mut change, mut d2, mut p2) = (0.0f64, 0.0, 0.0);
        for (a, b) in p.iter().zip(&self.last) {
            change = change.max((a - b).abs());
            d2 += (a - b) * (a - b);
            p2 += a * a;
        }
        let norm = p2.sqrt();
        self.p_norm_max = self.p_norm_max.max(norm);
        if norm > 0.01 * self.p_norm_max && norm > 0.0 {
            self.record_change(d2.sqrt() / norm);
        }
        self.last.copy_from_slice(p);
        let grows = change > 2.0 * self.last_change && change > 0.1 * pmax;
        self.growing = if grows { self.growing + 1 } else { 0 };
        self.last_change = change;
        self.growing >= Self::WINDOWS
    }

    fn record_change(&mut self, a: f64) {
        let n = Self::CHANGE_WINDOWS;
        if self.rel_changes.len() < n {
            self.rel_changes.push(a);
        } else {
            self.rel_changes[self.next] = a;
        }
        self.next = (self.next + 1) % n;
        if self.rel_changes.len() == n {
            let mut sorted = self.rel_changes.clone();
            sorted.sort_by(f64::total_cmp);
            let median = 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
            self.rel_change_median_max =
                Some(self.rel_change_median_max.map_or(median, |m| m.max(median)));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::PressureMonitor;

    #[test]
    fn exchange_change_is_the_largest_running_median_over_full_buffers() {
        let mut m = PressureMonitor::default();
        for v in 1..PressureMonitor::CHANGE_WINDOWS {
            m.record_change(v as f64);
        }
        assert_eq!(m.rel_change_median_max, None, "99 windows: no median yet");
        m.record_change(100.0);
        assert_eq!(m.rel_change_median_max, Some(50.5));
        // The ring wraps: 100 zeros bring the running median to 0, the maximum stays.
        for _ in 0..100 {
            m.record_change(0.0);
        }
        assert_eq!(m.rel_change_median_max, Some(50.5));
        assert!(m.rel_changes.iter().all(|&v| v == 0.0));
    }

    #[test]
    fn a_pressure_near_zero_is_not_a_change() {
        // A network refilling from 1e-6 of its pressure scale would report a ratio near 1.
        let mut m = PressureMonitor::default();
        m.update(&[1e6, 1e6], 1e6);
        m.update(&[1.1e6, 1e6], 1.1e6);
        m.update(&[1.0, 0.0], 1.0);
        assert_eq!(m.rel_changes.len(), 1, "{:?}", m.rel_changes);
    }
}
