//! The generic implementations behind the exported fmi3* functions: lifecycle state machine,
//! logging, get/set by value reference with nValues checked, FMU state. Every entry point
//! runs inside `catch_unwind`: no panic crosses the C ABI (a caught panic is logged, the
//! instance is marked failed and the call returns fmi3Error).

use crate::types::*;
use crate::vars::{table, Causality, Dim, Kind, Var, VR_N_EDGES, VR_N_NODES, VR_SCENE, VR_TIME};
use crate::{Inputs, Model};
use std::ffi::{CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

/// The FMI 3.0 co-simulation lifecycle (no event mode, no reconfiguration).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Lifecycle {
    Instantiated,
    Configuration,
    Initialization,
    Step,
    Terminated,
    /// A call failed inside the model or panicked: only get/set FMU state, getters, reset and
    /// free are allowed.
    Failed,
}

const MAGIC: u64 = 0x4644_454d_464d_5533; // "FDEMFMU3"

/// One FMU instance.
pub struct Instance<M: Model> {
    magic: u64,
    name: String,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
    logging_on: bool,
    pub state: Lifecycle,
    resources: Option<PathBuf>,
    pub n_edges: u64,
    pub n_nodes: u64,
    scene: CString,
    pub time: f64,
    pub inputs: Inputs,
    pub model: Option<M>,
    vars: Vec<Var>,
}

/// A saved FMU state (fmi3GetFMUState): the lifecycle, the parameters, the inputs and the
/// model's state.
#[derive(Clone, serde::Serialize, serde::Deserialize)]
pub struct Saved<S> {
    pub lifecycle: Lifecycle,
    pub time: f64,
    pub n_edges: u64,
    pub n_nodes: u64,
    pub scene: String,
    pub inputs: Inputs,
    pub model: Option<S>,
}

/// The serialised format: magic, format version, then JSON (exact floats).
pub const STATE_MAGIC: &[u8; 8] = b"FDEMFMUS";
pub const STATE_VERSION: u32 = 1;

#[derive(serde::Serialize, serde::Deserialize)]
struct Envelope<S> {
    model_identifier: String,
    instantiation_token: String,
    saved: Saved<S>,
}

/// `n` values of all-zero bytes (0.0, false) from a fallible, lazily zeroed allocation; `None`
/// when the memory cannot be had.
fn zeroed<T: Copy>(n: usize) -> Option<Vec<T>> {
    if n == 0 {
        return Some(Vec::new());
    }
    let layout = std::alloc::Layout::array::<T>(n).ok()?;
    // SAFETY: a non-zero size layout; a non-null result is an allocation of the global
    // allocator with exactly this layout, all zero bytes, which are valid f64 and bool values.
    let p = unsafe { std::alloc::alloc_zeroed(layout) } as *mut T;
    if p.is_null() {
        return None;
    }
    Some(unsafe { Vec::from_raw_parts(p, n, n) })
}

fn c_str(p: fmi3String) -> Option<String> {
    if p.is_null() {
        None
    } else {
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// Resource folder from the resourcePath argument (FMI 3: an absolute path, normally with a
/// trailing separator; also accepted without it and as a `file://` URI).
fn resource_dir(p: Option<String>) -> Option<PathBuf> {
    let s = p?;
    let s = s.strip_prefix("file://").unwrap_or(&s);
    if s.is_empty() {
        None
    } else {
        Some(PathBuf::from(s))
    }
}

impl<M: Model> Instance<M> {
    pub fn log(&self, status: fmi3Status, msg: &str) {
        if status < ERROR && !self.logging_on {
            return;
        }
        let category = match status {
            OK => "logInfo",
            WARNING => "logStatusWarning",
            _ => "logStatusError",
        };
        if let Some(cb) = self.logger {
            let msg = CString::new(msg.replace('\0', " ")).unwrap_or_default();
            let cat = CString::new(category).unwrap_or_default();
            unsafe { cb(self.env, status, cat.as_ptr(), msg.as_ptr()) };
        }
    }

    fn error(&self, msg: impl AsRef<str>) -> fmi3Status {
        self.log(ERROR, &format!("{}: {}", self.name, msg.as_ref()));
        ERROR
    }

    fn var(&self, vr: u32) -> Option<&Var> {
        self.vars
            .binary_search_by_key(&vr, |v| v.vr)
            .ok()
            .map(|i| &self.vars[i])
    }

    fn count(&self, v: &Var) -> usize {
        match v.dim {
            Dim::Scalar => 1,
            Dim::Edges => self.n_edges as usize,
            Dim::Nodes => self.n_nodes as usize,
        }
    }

    /// Input arrays at their start values (zeros / false), sized by the structural parameters.
    /// Sizes no memory can hold are an error (an infallible allocation would abort the host).
    fn reset_inputs(&mut self) -> Result<(), String> {
        let mut inputs = Inputs::default();
        for v in self.vars.iter().filter(|v| v.causality == Causality::Input) {
            let n = self.count(v);
            let none = || {
                format!(
                    "cannot allocate {n} values for input {} (n_edges = {}, n_nodes = {}): set the structural parameters to the scene's sizes",
                    v.name, self.n_edges, self.n_nodes
                )
            };
            match v.kind {
                Kind::Float64 => {
                    inputs.f64.insert(v.vr, zeroed(n).ok_or_else(none)?);
                }
                Kind::Boolean => {
                    inputs.bool.insert(v.vr, zeroed(n).ok_or_else(none)?);
                }
                _ => {}
            }
        }
        self.inputs = inputs;
        Ok(())
    }

    /// The scene file: absolute, or relative to the resources.
    fn scene_path(&self) -> Result<PathBuf, String> {
        let s = self.scene.to_string_lossy().into_owned();
        if s.is_empty() {
            return Err("the parameter scene is empty: set it to a scene file".into());
        }
        let p = PathBuf::from(&s);
        if p.is_absolute() {
            return Ok(p);
        }
        match &self.resources {
            Some(r) => Ok(r.join(p)),
            None => Err(format!(
                "scene = \"{s}\" is relative but the FMU was instantiated without a resource path (resourcePath = NULL): give an absolute scene path"
            )),
        }
    }

    /// Builds the model (at the latest when it is first needed in initialization mode).
    fn ensure_model(&mut self) -> Result<(), String> {
        if self.model.is_some() {
            return Ok(());
        }
        let path = self.scene_path()?;
        if !path.is_file() {
            return Err(format!("scene file {} not found", path.display()));
        }
        let m = M::build(&path)?;
        let (ne, nn) = m.sizes();
        if (ne, nn) != (self.n_edges, self.n_nodes) {
            return Err(format!(
                "the structural parameters say n_edges = {}, n_nodes = {}, but the scene {} has {ne} edges and {nn} nodes: set them to the scene's sizes (fdem network SCENE)",
                self.n_edges,
                self.n_nodes,
                path.display()
            ));
        }
        self.model = Some(m);
        Ok(())
    }

    fn saved(&self) -> Saved<M::State> {
        Saved {
            lifecycle: self.state,
            time: self.time,
            n_edges: self.n_edges,
            n_nodes: self.n_nodes,
            scene: self.scene.to_string_lossy().into_owned(),
            inputs: self.inputs.clone(),
            model: self.model.as_ref().map(|m| m.state()),
        }
    }

    fn restore(&mut self, s: &Saved<M::State>) -> Result<(), String> {
        let scene = CString::new(s.scene.clone()).map_err(|e| e.to_string())?;
        if scene != self.scene || s.n_edges != self.n_edges || s.n_nodes != self.n_nodes {
            self.model = None;
        }
        self.scene = scene;
        self.n_edges = s.n_edges;
        self.n_nodes = s.n_nodes;
        let before = std::mem::replace(&mut self.inputs, s.inputs.clone());
        if let Some(ms) = &s.model {
            self.ensure_model()?;
            if let Some(m) = self.model.as_mut() {
                m.set_state(ms, &self.inputs, &before)?;
            }
        } else {
            self.model = None;
        }
        self.time = s.time;
        self.state = s.lifecycle;
        Ok(())
    }
}

/// Runs `f` on the instance, catching panics.
fn with<M: Model>(
    instance: fmi3Instance,
    f: impl FnOnce(&mut Instance<M>) -> fmi3Status,
) -> fmi3Status {
    if instance.is_null() {
        return ERROR;
    }
    let inst = unsafe { &mut *(instance as *mut Instance<M>) };
    if inst.magic != MAGIC {
        return ERROR;
    }
    match catch_unwind(AssertUnwindSafe(|| f(&mut *inst))) {
        Ok(s) => s,
        Err(p) => {
            let what = p
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| p.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            inst.state = Lifecycle::Failed;
            let _ = catch_unwind(AssertUnwindSafe(|| {
                inst.log(
                    ERROR,
                    &format!("{}: internal error (panic): {what}", inst.name),
                )
            }));
            ERROR
        }
    }
}

fn state_in<M: Model>(inst: &Instance<M>, call: &str, ok: &[Lifecycle]) -> Result<(), fmi3Status> {
    if ok.contains(&inst.state) {
        Ok(())
    } else {
        Err(inst.error(format!(
            "{call} is not allowed in state {:?} (allowed: {ok:?})",
            inst.state
        )))
    }
}

pub fn get_version() -> *const fmi3Char {
    c"3.0".as_ptr()
}

pub fn no_instance(
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
    msg: &str,
) -> fmi3Instance {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        if let Some(cb) = logger {
            let m = CString::new(msg).unwrap_or_default();
            unsafe { cb(env, ERROR, c"logStatusError".as_ptr(), m.as_ptr()) };
        }
    }));
    std::ptr::null_mut()
}

pub fn instantiate<M: Model>(
    name: fmi3String,
    token: fmi3String,
    resource_path: fmi3String,
    logging_on: fmi3Boolean,
    event_mode_used: fmi3Boolean,
    env: fmi3InstanceEnvironment,
    logger: fmi3LogMessageCallback,
) -> fmi3Instance {
    let r = catch_unwind(AssertUnwindSafe(|| {
        let token = c_str(token);
        if token.as_deref() != Some(M::TOKEN) {
            return no_instance(
                env,
                logger,
                &format!(
                    "fmi3InstantiateCoSimulation: instantiation token {token:?} is not this FMU's ({})",
                    M::TOKEN
                ),
            );
        }
        if event_mode_used {
            return no_instance(
                env,
                logger,
                "fmi3InstantiateCoSimulation: eventModeUsed = true, but this FMU has no event mode",
            );
        }
        let mut inst = Instance::<M> {
            magic: MAGIC,
            name: c_str(name).unwrap_or_else(|| M::ID.to_string()),
            env,
            logger,
            logging_on,
            state: Lifecycle::Instantiated,
            resources: resource_dir(c_str(resource_path)),
            n_edges: 0,
            n_nodes: 0,
            scene: CString::default(),
            time: 0.0,
            inputs: Inputs::default(),
            model: None,
            vars: table::<M>(),
        };
        start_values(&mut inst);
        if inst.resources.is_none() {
            inst.log(
                WARNING,
                &format!(
                    "{}: no resource path: the scene parameter must be an absolute path",
                    inst.name
                ),
            );
        }
        Box::into_raw(Box::new(inst)) as fmi3Instance
    }));
    r.unwrap_or(std::ptr::null_mut())
}

/// Start values of the parameters: those of the packaged modelDescription.xml (its sizes and
/// scene, read from `resources/fdem_fmu.json`, written by `fdem fmu`), else 0 / empty.
fn start_values<M: Model>(inst: &mut Instance<M>) {
    let (mut ne, mut nn, mut scene) = (0, 0, String::new());
    if let Some(r) = &inst.resources {
        if let Ok(text) = std::fs::read_to_string(r.join(crate::package::START_FILE)) {
            if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
                ne = v["n_edges"].as_u64().unwrap_or(0);
                nn = v["n_nodes"].as_u64().unwrap_or(0);
                scene = v["scene"].as_str().unwrap_or("").to_string();
            }
        }
    }
    inst.n_edges = ne;
    inst.n_nodes = nn;
    inst.scene = CString::new(scene).unwrap_or_default();
    inst.time = 0.0;
    inst.model = None;
    if let Err(e) = inst.reset_inputs() {
        // Sizes of a damaged start file: start from zero sizes.
        inst.log(WARNING, &format!("{}: {e}", inst.name));
        inst.n_edges = 0;
        inst.n_nodes = 0;
        inst.inputs = Inputs::default();
    }
}

pub fn free_instance<M: Model>(instance: fmi3Instance) {
    if instance.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let inst = unsafe { Box::from_raw(instance as *mut Instance<M>) };
        if inst.magic == MAGIC {
            drop(inst);
        } else {
            std::mem::forget(inst);
        }
    }));
}

pub fn set_debug_logging<M: Model>(
    instance: fmi3Instance,
    on: fmi3Boolean,
    _n: size_t,
    _categories: *const fmi3String,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        inst.logging_on = on;
        OK
    })
}

pub fn unsupported<M: Model>(instance: fmi3Instance, what: &str) -> fmi3Status {
    with::<M>(instance, |inst| {
        inst.error(format!("{what}: not supported by this FMU"))
    })
}

/// A lifecycle call: allowed in the states `ok`; `f` does the work and the transition (its
/// error is logged as "{call}: {e}" and returned as fmi3Error).
fn lifecycle<M: Model>(
    instance: fmi3Instance,
    call: &str,
    ok: &[Lifecycle],
    f: impl FnOnce(&mut Instance<M>) -> Result<(), String>,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        if let Err(s) = state_in(inst, call, ok) {
            return s;
        }
        match f(inst) {
            Ok(()) => OK,
            Err(e) => inst.error(format!("{call}: {e}")),
        }
    })
}

pub fn enter_initialization_mode<M: Model>(instance: fmi3Instance, start: f64) -> fmi3Status {
    let ok = [Lifecycle::Instantiated];
    lifecycle::<M>(instance, "fmi3EnterInitializationMode", &ok, |inst| {
        if !start.is_finite() {
            return Err(format!("startTime = {start} must be finite"));
        }
        inst.time = start;
        inst.state = Lifecycle::Initialization;
        // Inputs set while Instantiated (their start values, FMI 3.0 §3.2.4) are kept; they
        // were sized when the structural parameters last changed.
        inst.ensure_model()
            .inspect_err(|_| inst.state = Lifecycle::Instantiated)
    })
}

pub fn exit_initialization_mode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    let ok = [Lifecycle::Initialization];
    lifecycle::<M>(instance, "fmi3ExitInitializationMode", &ok, |inst| {
        inst.ensure_model()?;
        inst.state = Lifecycle::Step;
        Ok(())
    })
}

pub fn enter_configuration_mode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    let ok = [Lifecycle::Instantiated];
    lifecycle::<M>(instance, "fmi3EnterConfigurationMode", &ok, |inst| {
        inst.state = Lifecycle::Configuration;
        Ok(())
    })
}

pub fn exit_configuration_mode<M: Model>(instance: fmi3Instance) -> fmi3Status {
    let ok = [Lifecycle::Configuration];
    lifecycle::<M>(instance, "fmi3ExitConfigurationMode", &ok, |inst| {
        inst.reset_inputs()?;
        inst.state = Lifecycle::Instantiated;
        Ok(())
    })
}

pub fn terminate<M: Model>(instance: fmi3Instance) -> fmi3Status {
    let ok = [
        Lifecycle::Step,
        Lifecycle::Initialization,
        Lifecycle::Failed,
    ];
    lifecycle::<M>(instance, "fmi3Terminate", &ok, |inst| {
        inst.state = Lifecycle::Terminated;
        Ok(())
    })
}

pub fn reset<M: Model>(instance: fmi3Instance) -> fmi3Status {
    with::<M>(instance, |inst| {
        start_values(inst);
        inst.state = Lifecycle::Instantiated;
        OK
    })
}

pub fn do_step<M: Model>(
    instance: fmi3Instance,
    t: f64,
    h: f64,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        for p in [event_handling_needed, terminate_simulation, early_return] {
            if !p.is_null() {
                unsafe { *p = false };
            }
        }
        if !last_successful_time.is_null() {
            unsafe { *last_successful_time = inst.time };
        }
        if let Err(s) = state_in(inst, "fmi3DoStep", &[Lifecycle::Step]) {
            return s;
        }
        if !(t.is_finite() && h.is_finite() && h > 0.0) {
            return inst.error(format!(
                "fmi3DoStep: currentCommunicationPoint = {t}, communicationStepSize = {h}: need finite values and a step > 0"
            ));
        }
        if t != inst.time {
            return inst.error(format!(
                "fmi3DoStep: currentCommunicationPoint = {t:e} s is not the FMU's time {:e} s",
                inst.time
            ));
        }
        let Some(m) = inst.model.as_mut() else {
            return inst.error("fmi3DoStep: no model (initialization failed)");
        };
        match m.do_step(&inst.inputs, t, h) {
            Ok(()) => {
                inst.time = t + h;
                if !last_successful_time.is_null() {
                    unsafe { *last_successful_time = inst.time };
                }
                OK
            }
            Err(e) => {
                inst.state = Lifecycle::Failed;
                inst.error(format!("fmi3DoStep at t = {t:e} s, h = {h:e} s: {e}"))
            }
        }
    })
}

/// A value type of get/set.
pub trait Value: Copy + Default + 'static {
    const KIND: Kind;
    fn from_f64(_x: f64) -> Self {
        Self::default()
    }
    fn from_u64(_x: u64) -> Self {
        Self::default()
    }
    fn to_u64(self) -> u64 {
        0
    }
    fn input(_inputs: &Inputs, _vr: u32) -> &[Self] {
        &[]
    }
    fn set_input(_inputs: &mut Inputs, _vr: u32, _v: &[Self]) -> Result<(), String> {
        Err("not an input type".into())
    }
    fn get_model<M: Model>(
        m: &mut M,
        vr: u32,
        inputs: &Inputs,
        out: &mut [Self],
    ) -> Result<(), String>;
}
impl Value for f64 {
    const KIND: Kind = Kind::Float64;
    fn from_f64(x: f64) -> Self {
        x
    }
    fn input(inputs: &Inputs, vr: u32) -> &[Self] {
        inputs.f64(vr)
    }
    fn set_input(inputs: &mut Inputs, vr: u32, v: &[Self]) -> Result<(), String> {
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(format!("element {i} = {} is not finite", v[i]));
        }
        // Reuse the buffer: inputs of 10⁵ edges are set every window.
        let slot = inputs.f64.entry(vr).or_default();
        slot.clear();
        slot.extend_from_slice(v);
        Ok(())
    }
    fn get_model<M: Model>(
        m: &mut M,
        vr: u32,
        inputs: &Inputs,
        out: &mut [Self],
    ) -> Result<(), String> {
        m.get_f64(vr, inputs, out)
    }
}
impl Value for u64 {
    const KIND: Kind = Kind::UInt64;
    fn from_u64(x: u64) -> Self {
        x
    }
    fn to_u64(self) -> u64 {
        self
    }
    fn get_model<M: Model>(
        m: &mut M,
        vr: u32,
        _inputs: &Inputs,
        out: &mut [Self],
    ) -> Result<(), String> {
        m.get_u64(vr, out)
    }
}
impl Value for bool {
    const KIND: Kind = Kind::Boolean;
    fn input(inputs: &Inputs, vr: u32) -> &[Self] {
        inputs.bool(vr)
    }
    fn set_input(inputs: &mut Inputs, vr: u32, v: &[Self]) -> Result<(), String> {
        let slot = inputs.bool.entry(vr).or_default();
        slot.clear();
        slot.extend_from_slice(v);
        Ok(())
    }
    fn get_model<M: Model>(
        m: &mut M,
        vr: u32,
        _inputs: &Inputs,
        out: &mut [Self],
    ) -> Result<(), String> {
        m.get_bool(vr, out)
    }
}

/// Looks up the value references, checks their type and that nValues is their summed element
/// count.
fn resolve<M: Model>(
    inst: &Instance<M>,
    call: &str,
    kind: Kind,
    vrs: *const fmi3ValueReference,
    n_vr: usize,
    n_values: usize,
) -> Result<Vec<(Var, usize)>, fmi3Status> {
    if n_vr > 0 && vrs.is_null() {
        return Err(inst.error(format!("{call}: valueReferences is NULL")));
    }
    let vrs = if n_vr == 0 {
        &[][..]
    } else {
        unsafe { std::slice::from_raw_parts(vrs, n_vr) }
    };
    let mut out = Vec::with_capacity(n_vr);
    let mut total = 0usize;
    for &vr in vrs {
        let Some(v) = inst.var(vr) else {
            return Err(inst.error(format!("{call}: no variable has value reference {vr}")));
        };
        if v.kind != kind {
            return Err(inst.error(format!(
                "{call}: variable {} (value reference {vr}) is {:?}, not {kind:?}",
                v.name, v.kind
            )));
        }
        let n = inst.count(v);
        total += n;
        out.push((*v, n));
    }
    if total != n_values {
        return Err(inst.error(format!(
            "{call}: nValues = {n_values}, but the {n_vr} value reference(s) have {total} elements"
        )));
    }
    Ok(out)
}

const MODEL_STATES: &[Lifecycle] = &[
    Lifecycle::Initialization,
    Lifecycle::Step,
    Lifecycle::Terminated,
    Lifecycle::Failed,
];

pub fn get<M: Model, T: Value>(
    instance: fmi3Instance,
    call: &str,
    vrs: *const fmi3ValueReference,
    n_vr: size_t,
    values: *mut T,
    n_values: size_t,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        let vars = match resolve(inst, call, T::KIND, vrs, n_vr, n_values) {
            Ok(v) => v,
            Err(s) => return s,
        };
        if n_values > 0 && values.is_null() {
            return inst.error(format!("{call}: values is NULL"));
        }
        let out = if n_values == 0 {
            &mut [][..]
        } else {
            unsafe { std::slice::from_raw_parts_mut(values, n_values) }
        };
        let mut at = 0;
        for (v, n) in vars {
            let dst = &mut out[at..at + n];
            at += n;
            let r: Result<(), String> = match (v.vr, v.causality) {
                (VR_TIME, _) => {
                    dst[0] = T::from_f64(inst.time);
                    Ok(())
                }
                (VR_N_EDGES, _) => {
                    dst[0] = T::from_u64(inst.n_edges);
                    Ok(())
                }
                (VR_N_NODES, _) => {
                    dst[0] = T::from_u64(inst.n_nodes);
                    Ok(())
                }
                (_, Causality::Input) => {
                    let src = T::input(&inst.inputs, v.vr);
                    if src.len() == dst.len() {
                        dst.copy_from_slice(src);
                        Ok(())
                    } else {
                        Err("input not sized (set the structural parameters first)".into())
                    }
                }
                _ => {
                    if !MODEL_STATES.contains(&inst.state) {
                        return inst.error(format!(
                            "{call}: {} is available from initialization mode on (state {:?})",
                            v.name, inst.state
                        ));
                    }
                    if let Err(e) = inst.ensure_model() {
                        return inst.error(format!("{call}: {e}"));
                    }
                    match inst.model.as_mut() {
                        Some(m) => T::get_model(m, v.vr, &inst.inputs, dst),
                        None => Err("no model".into()),
                    }
                }
            };
            if let Err(e) = r {
                return inst.error(format!("{call}: {}: {e}", v.name));
            }
        }
        OK
    })
}

pub fn set<M: Model, T: Value>(
    instance: fmi3Instance,
    call: &str,
    vrs: *const fmi3ValueReference,
    n_vr: size_t,
    values: *const T,
    n_values: size_t,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        let vars = match resolve(inst, call, T::KIND, vrs, n_vr, n_values) {
            Ok(v) => v,
            Err(s) => return s,
        };
        if n_values > 0 && values.is_null() {
            return inst.error(format!("{call}: values is NULL"));
        }
        let src = if n_values == 0 {
            &[][..]
        } else {
            unsafe { std::slice::from_raw_parts(values, n_values) }
        };
        // Check every variable first: a refused call changes nothing.
        for (v, _) in &vars {
            let ok: &[Lifecycle] = match v.causality {
                Causality::StructuralParameter => {
                    &[Lifecycle::Instantiated, Lifecycle::Configuration]
                }
                // Inputs have start values, which a master may set before initialisation.
                Causality::Input => &[
                    Lifecycle::Instantiated,
                    Lifecycle::Initialization,
                    Lifecycle::Step,
                ],
                _ => {
                    return inst.error(format!(
                        "{call}: {} is {:?} and cannot be set",
                        v.name, v.causality
                    ))
                }
            };
            if !ok.contains(&inst.state) {
                return inst.error(format!(
                    "{call}: {} cannot be set in state {:?} (allowed: {ok:?})",
                    v.name, inst.state
                ));
            }
        }
        let mut at = 0;
        for (v, n) in vars {
            let s = &src[at..at + n];
            at += n;
            match v.causality {
                Causality::StructuralParameter => {
                    let x = s[0].to_u64();
                    // Network indices are 32-bit: no scene has more edges or nodes.
                    if x > u64::from(u32::MAX) {
                        return inst.error(format!(
                            "{call}: {} = {x} exceeds 2^32 − 1 (network sizes are 32-bit)",
                            v.name
                        ));
                    }
                    let old = (inst.n_edges, inst.n_nodes);
                    if v.vr == VR_N_EDGES {
                        inst.n_edges = x;
                    } else {
                        inst.n_nodes = x;
                    }
                    inst.model = None;
                    if let Err(e) = inst.reset_inputs() {
                        (inst.n_edges, inst.n_nodes) = old;
                        let _ = inst.reset_inputs();
                        return inst.error(format!("{call}: {e}"));
                    }
                }
                _ => {
                    if let Err(e) = T::set_input(&mut inst.inputs, v.vr, s) {
                        return inst.error(format!("{call}: {}: {e}", v.name));
                    }
                }
            }
        }
        OK
    })
}

pub fn get_string<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vr: size_t,
    values: *mut fmi3String,
    n_values: size_t,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        let vars = match resolve(inst, "fmi3GetString", Kind::String, vrs, n_vr, n_values) {
            Ok(v) => v,
            Err(s) => return s,
        };
        if n_values > 0 && values.is_null() {
            return inst.error("fmi3GetString: values is NULL");
        }
        for (i, (v, _)) in vars.iter().enumerate() {
            debug_assert_eq!(v.vr, VR_SCENE);
            // Owned by the instance: valid until the scene is set again or the instance freed.
            unsafe { *values.add(i) = inst.scene.as_ptr() };
        }
        OK
    })
}

pub fn set_string<M: Model>(
    instance: fmi3Instance,
    vrs: *const fmi3ValueReference,
    n_vr: size_t,
    values: *const fmi3String,
    n_values: size_t,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        let vars = match resolve(inst, "fmi3SetString", Kind::String, vrs, n_vr, n_values) {
            Ok(v) => v,
            Err(s) => return s,
        };
        if let Err(s) = state_in(
            inst,
            "fmi3SetString (scene)",
            &[
                Lifecycle::Instantiated,
                Lifecycle::Configuration,
                Lifecycle::Initialization,
            ],
        ) {
            return s;
        }
        if n_values > 0 && values.is_null() {
            return inst.error("fmi3SetString: values is NULL");
        }
        for i in 0..vars.len() {
            let Some(s) = c_str(unsafe { *values.add(i) }) else {
                return inst.error("fmi3SetString: scene is NULL");
            };
            inst.scene = CString::new(s).unwrap_or_default();
            inst.model = None;
        }
        if inst.state == Lifecycle::Initialization {
            if let Err(e) = inst.ensure_model() {
                return inst.error(format!("fmi3SetString: scene: {e}"));
            }
        }
        OK
    })
}

pub fn get_fmu_state<M: Model>(instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    with::<M>(instance, |inst| {
        if state.is_null() {
            return inst.error("fmi3GetFMUState: FMUState is NULL");
        }
        let saved = inst.saved();
        let p = unsafe { *state };
        if p.is_null() {
            unsafe { *state = Box::into_raw(Box::new(saved)) as fmi3FMUState };
        } else {
            unsafe { *(p as *mut Saved<M::State>) = saved };
        }
        OK
    })
}

pub fn set_fmu_state<M: Model>(instance: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    with::<M>(instance, |inst| {
        if state.is_null() {
            return inst.error("fmi3SetFMUState: FMUState is NULL");
        }
        let saved = unsafe { &*(state as *const Saved<M::State>) }.clone();
        match inst.restore(&saved) {
            Ok(()) => OK,
            Err(e) => inst.error(format!("fmi3SetFMUState: {e}")),
        }
    })
}

pub fn free_fmu_state<M: Model>(instance: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    with::<M>(instance, |_| {
        if !state.is_null() {
            let p = unsafe { *state };
            if !p.is_null() {
                drop(unsafe { Box::from_raw(p as *mut Saved<M::State>) });
            }
            unsafe { *state = std::ptr::null_mut() };
        }
        OK
    })
}

fn encode<M: Model>(inst: &Instance<M>, state: fmi3FMUState) -> Result<Vec<u8>, String> {
    if state.is_null() {
        return Err("FMUState is NULL".into());
    }
    if let Some(m) = &inst.model {
        m.serializable()?;
    }
    let saved = unsafe { &*(state as *const Saved<M::State>) };
    let env = Envelope {
        model_identifier: M::ID.to_string(),
        instantiation_token: M::TOKEN.to_string(),
        saved: saved.clone(),
    };
    let mut out = STATE_MAGIC.to_vec();
    out.extend_from_slice(&STATE_VERSION.to_le_bytes());
    serde_json::to_writer(&mut out, &env).map_err(|e| e.to_string())?;
    Ok(out)
}

pub fn serialized_size<M: Model>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    size: *mut size_t,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        if size.is_null() {
            return inst.error("fmi3SerializedFMUStateSize: size is NULL");
        }
        match encode(inst, state) {
            Ok(b) => {
                unsafe { *size = b.len() };
                OK
            }
            Err(e) => inst.error(format!("fmi3SerializedFMUStateSize: {e}")),
        }
    })
}

pub fn serialize<M: Model>(
    instance: fmi3Instance,
    state: fmi3FMUState,
    bytes: *mut fmi3Byte,
    size: size_t,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        match encode(inst, state) {
        Ok(b) if b.len() == size && !bytes.is_null() => {
            unsafe { std::ptr::copy_nonoverlapping(b.as_ptr(), bytes, size) };
            OK
        }
        Ok(b) => inst.error(format!(
            "fmi3SerializeFMUState: size = {size}, but the state needs {} bytes (fmi3SerializedFMUStateSize)",
            b.len()
        )),
        Err(e) => inst.error(format!("fmi3SerializeFMUState: {e}")),
    }
    })
}

pub fn deserialize<M: Model>(
    instance: fmi3Instance,
    bytes: *const fmi3Byte,
    size: size_t,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    with::<M>(instance, |inst| {
        if bytes.is_null() || state.is_null() {
            return inst.error("fmi3DeserializeFMUState: NULL argument");
        }
        let b = unsafe { std::slice::from_raw_parts(bytes, size) };
        if b.len() < 12 || &b[..8] != STATE_MAGIC {
            return inst.error("fmi3DeserializeFMUState: not an fdem FMU state");
        }
        let version = u32::from_le_bytes([b[8], b[9], b[10], b[11]]);
        if version != STATE_VERSION {
            return inst.error(format!(
                "fmi3DeserializeFMUState: state format version {version}, this FMU reads version {STATE_VERSION}"
            ));
        }
        let env: Envelope<M::State> = match serde_json::from_slice(&b[12..]) {
            Ok(e) => e,
            Err(e) => return inst.error(format!("fmi3DeserializeFMUState: {e}")),
        };
        if env.model_identifier != M::ID || env.instantiation_token != M::TOKEN {
            return inst.error(format!(
                "fmi3DeserializeFMUState: a state of FMU {} ({}), not of {}",
                env.model_identifier,
                env.instantiation_token,
                M::ID
            ));
        }
        let p = unsafe { *state };
        if p.is_null() {
            unsafe { *state = Box::into_raw(Box::new(env.saved)) as fmi3FMUState };
        } else {
            unsafe { *(p as *mut Saved<M::State>) = env.saved };
        }
        OK
    })
}
