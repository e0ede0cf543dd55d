//! One co-simulation instance with safe calls: each non-OK status becomes an error that names
//! the function and carries what the FMU logged.

use crate::unpack::Fmu;
use fdem_fmu::types::*;
use std::ffi::{c_char, CStr, CString};
use std::sync::{Arc, Mutex};

/// Messages the FMU logged through the callback since they were last taken.
#[derive(Default)]
struct Log(Mutex<Vec<String>>);

unsafe extern "C" fn log_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: the FMU passes NUL-terminated strings valid for the call.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the `Log` boxed by `Instance::new`, alive while the instance is.
    let log = unsafe { &*(env as *const Log) };
    let line = format!(
        "[{}] {}: {}",
        status_name(status),
        text(category),
        text(message)
    );
    if let Ok(mut v) = log.0.lock() {
        v.push(line);
    }
}

fn status_name(s: fmi3Status) -> &'static str {
    match s {
        OK => "OK",
        WARNING => "Warning",
        DISCARD => "Discard",
        ERROR => "Error",
        FATAL => "Fatal",
        _ => "unknown status",
    }
}

/// An instantiated co-simulation FMU. Calls are not thread-safe on one instance (`&mut self`);
/// an instance may move between threads (FMI 3.0 allows calls from any one thread at a time).
pub struct Instance {
    fmu: Arc<Fmu>,
    ptr: fmi3Instance,
    log: Box<Log>,
    /// The one saved FMU state (reused by [`Instance::save_state`]).
    saved: fmi3FMUState,
    initialised: bool,
    /// A fatal status or failed call left the instance unusable: only freeing it is allowed.
    failed: bool,
}

// SAFETY: the instance pointer is only used through `&mut self`, one call at a time.
unsafe impl Send for Instance {}

impl Instance {
    /// Instantiates the FMU for co-simulation (not visible, logging on).
    pub fn new(fmu: Arc<Fmu>, name: &str) -> Result<Instance, String> {
        let md = &fmu.description;
        let cname = CString::new(name).map_err(|_| "instance name contains NUL".to_string())?;
        let token = CString::new(md.instantiation_token.as_str())
            .map_err(|_| "instantiation token contains NUL".to_string())?;
        let resources = CString::new(fmu.resource_path()?)
            .map_err(|_| "resource path contains NUL".to_string())?;
        let log = Box::new(Log::default());
        let env = &*log as *const Log as fmi3InstanceEnvironment;
        // SAFETY: every pointer argument is valid for the call; the callback and its `env`
        // outlive the instance (both are owned by it and freed after fmi3FreeInstance).
        let ptr = unsafe {
            (fmu.binding.instantiate_co_simulation)(
                cname.as_ptr(),
                token.as_ptr(),
                resources.as_ptr(),
                false,
                true,
                false,
                false,
                std::ptr::null(),
                0,
                env,
                Some(log_message),
                None,
            )
        };
        let inst = Instance {
            fmu,
            ptr,
            log,
            saved: std::ptr::null_mut(),
            initialised: false,
            failed: false,
        };
        if ptr.is_null() {
            return Err(format!(
                "{}: fmi3InstantiateCoSimulation failed{}",
                inst.fmu.origin.display(),
                inst.messages()
            ));
        }
        Ok(inst)
    }

    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// The FMU's log lines since the last call, as " — FMU log: …" (empty when none).
    fn messages(&self) -> String {
        let lines = self
            .log
            .0
            .lock()
            .map(|mut v| std::mem::take(&mut *v))
            .unwrap_or_default();
        if lines.is_empty() {
            String::new()
        } else {
            format!(" — FMU log: {}", lines.join(" | "))
        }
    }

    /// OK and Warning pass; anything else is an error naming `what` (Fatal also ends the
    /// instance's use).
    fn check(&mut self, what: &str, status: fmi3Status) -> Result<(), String> {
        if status == OK || status == WARNING {
            // Warnings and infos are not errors; drop them so a later error shows its own.
            self.messages();
            return Ok(());
        }
        if status != DISCARD {
            self.failed = true;
        }
        Err(format!(
            "{}: {what} returned {}{}",
            self.fmu.origin.display(),
            status_name(status),
            self.messages()
        ))
    }

    fn usable(&self, what: &str) -> Result<(), String> {
        if self.failed {
            Err(format!(
                "{}: {what}: the instance failed before and cannot be used",
                self.fmu.origin.display()
            ))
        } else {
            Ok(())
        }
    }

    pub fn set_string(&mut self, vr: u32, value: &str) -> Result<(), String> {
        self.usable("fmi3SetString")?;
        let v = CString::new(value).map_err(|_| format!("string value {value:?} contains NUL"))?;
        let p = [v.as_ptr()];
        // SAFETY: one value reference, one string, both valid for the call.
        let s = unsafe { (self.fmu.binding.set_string)(self.ptr, &vr, 1, p.as_ptr(), 1) };
        self.check("fmi3SetString", s)
    }

    /// Enters and exits initialisation mode at `start_time`, s (inputs set before or after
    /// are both allowed by fdem FMUs; this host sets them before each step).
    pub fn initialise(&mut self, start_time: f64) -> Result<(), String> {
        self.usable("fmi3EnterInitializationMode")?;
        // SAFETY: plain values.
        let s = unsafe {
            (self.fmu.binding.enter_initialization_mode)(
                self.ptr, false, 0.0, start_time, false, 0.0,
            )
        };
        self.check("fmi3EnterInitializationMode", s)?;
        // SAFETY: plain values.
        let s = unsafe { (self.fmu.binding.exit_initialization_mode)(self.ptr) };
        self.check("fmi3ExitInitializationMode", s)?;
        self.initialised = true;
        Ok(())
    }

    /// fmi3DoStep from `t` by `h`, s (no event handling, no early return).
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), String> {
        self.usable("fmi3DoStep")?;
        let (mut event, mut terminate, mut early) = (false, false, false);
        let mut last = 0.0;
        // SAFETY: the out-pointers are valid locals.
        let s = unsafe {
            (self.fmu.binding.do_step)(
                self.ptr,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        self.check("fmi3DoStep", s)?;
        if terminate {
            self.failed = true;
            return Err(format!(
                "{}: fmi3DoStep at t = {t:e} s asked to terminate the simulation{}",
                self.fmu.origin.display(),
                self.messages()
            ));
        }
        Ok(())
    }

    /// Reads the array (or scalar) `vr` into `out`, whose length is its element count.
    pub fn get_f64(&mut self, vr: u32, out: &mut [f64]) -> Result<(), String> {
        self.usable("fmi3GetFloat64")?;
        // SAFETY: `out` has `out.len()` writable elements.
        let s = unsafe {
            (self.fmu.binding.get_float64)(self.ptr, &vr, 1, out.as_mut_ptr(), out.len())
        };
        self.check("fmi3GetFloat64", s)
    }

    pub fn set_f64(&mut self, vr: u32, values: &[f64]) -> Result<(), String> {
        self.usable("fmi3SetFloat64")?;
        // SAFETY: `values` has `values.len()` readable elements.
        let s = unsafe {
            (self.fmu.binding.set_float64)(self.ptr, &vr, 1, values.as_ptr(), values.len())
        };
        self.check("fmi3SetFloat64", s)
    }

    pub fn get_u64(&mut self, vr: u32, out: &mut [u64]) -> Result<(), String> {
        self.usable("fmi3GetUInt64")?;
        // SAFETY: as in `get_f64`.
        let s =
            unsafe { (self.fmu.binding.get_uint64)(self.ptr, &vr, 1, out.as_mut_ptr(), out.len()) };
        self.check("fmi3GetUInt64", s)
    }

    pub fn get_bool(&mut self, vr: u32, out: &mut [bool]) -> Result<(), String> {
        self.usable("fmi3GetBoolean")?;
        // SAFETY: as in `get_f64` (fmi3Boolean is C bool, the layout of Rust bool).
        let s = unsafe {
            (self.fmu.binding.get_boolean)(self.ptr, &vr, 1, out.as_mut_ptr(), out.len())
        };
        self.check("fmi3GetBoolean", s)
    }

    pub fn set_bool(&mut self, vr: u32, values: &[bool]) -> Result<(), String> {
        self.usable("fmi3SetBoolean")?;
        // SAFETY: as in `set_f64`.
        let s = unsafe {
            (self.fmu.binding.set_boolean)(self.ptr, &vr, 1, values.as_ptr(), values.len())
        };
        self.check("fmi3SetBoolean", s)
    }

    /// Saves the FMU state (fmi3GetFMUState into the one slot, overwriting a previous save).
    pub fn save_state(&mut self) -> Result<(), String> {
        self.usable("fmi3GetFMUState")?;
        if !self.fmu.description.can_get_and_set_fmu_state {
            return Err(format!(
                "{}: the FMU cannot get and set its state (canGetAndSetFMUState is not true), which implicit coupling needs",
                self.fmu.origin.display()
            ));
        }
        let mut st = self.saved;
        // SAFETY: `st` is null or a state this instance returned before.
        let s = unsafe { (self.fmu.binding.get_fmu_state)(self.ptr, &mut st) };
        self.check("fmi3GetFMUState", s)?;
        self.saved = st;
        Ok(())
    }

    /// Returns to the saved state.
    pub fn restore_state(&mut self) -> Result<(), String> {
        self.usable("fmi3SetFMUState")?;
        if self.saved.is_null() {
            return Err(format!(
                "{}: no FMU state was saved to return to",
                self.fmu.origin.display()
            ));
        }
        // SAFETY: `saved` is a state of this instance.
        let s = unsafe { (self.fmu.binding.set_fmu_state)(self.ptr, self.saved) };
        self.check("fmi3SetFMUState", s)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: the pointers are this instance's; after a failure only freeing is called.
        unsafe {
            if !self.saved.is_null() {
                (self.fmu.binding.free_fmu_state)(self.ptr, &mut self.saved);
            }
            if self.initialised && !self.failed {
                (self.fmu.binding.terminate)(self.ptr);
            }
            (self.fmu.binding.free_instance)(self.ptr);
        }
    }
}
