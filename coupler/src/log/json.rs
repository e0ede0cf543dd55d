//! The JSON messages of the log (`jsonschema` schemas, `json` message encoding).
//!
//! Non-finite numbers are written as `null` (JSON has no NaN) and read back as NaN (`None` for
//! the optional diagnostics).

use serde::{Deserialize, Serialize};

/// What happened in the coupling loop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EventKind {
    /// End-of-window marker, written by `LogWriter::end_window` only: every message of the
    /// window precedes it, so the window is complete.
    Window,
    /// Both participants were checkpointed (implicit coupling).
    Checkpoint,
    /// An iteration of the window was done and not yet accepted.
    Iteration,
    /// The window was accepted (converged, or explicit coupling).
    Accept,
    /// Divergence was detected (the detail says what and the cure).
    Diverged,
    /// The run ended (written in its last window).
    End,
}

impl EventKind {
    pub fn name(&self) -> &'static str {
        match self {
            EventKind::Window => "window",
            EventKind::Checkpoint => "checkpoint",
            EventKind::Iteration => "iteration",
            EventKind::Accept => "accept",
            EventKind::Diverged => "diverged",
            EventKind::End => "end",
        }
    }
}

/// `/coupling/event`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Event {
    pub window: u64,
    pub iteration: u32,
    #[serde(with = "nan_as_null")]
    pub t0: f64,
    #[serde(with = "nan_as_null")]
    pub t1: f64,
    pub kind: EventKind,
    #[serde(default)]
    pub detail: String,
}

/// `/coupling/residual`: relative residuals of an iteration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Residual {
    pub window: u64,
    pub iteration: u32,
    #[serde(with = "nan_as_null")]
    pub pressure_rel: f64,
    #[serde(with = "nan_as_null")]
    pub aperture_rel: f64,
}

/// `/coupling/diagnostics`: scalar diagnostics of a window; any of them may be unknown.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Diagnostics {
    pub window: u64,
    #[serde(with = "nan_as_null")]
    pub t1: f64,
    #[serde(default)]
    pub broken: Option<u64>,
    /// Pa.
    #[serde(default, with = "opt_finite")]
    pub injection_pressure: Option<f64>,
    /// m² (per unit thickness).
    #[serde(default, with = "opt_finite")]
    pub injected_volume: Option<f64>,
    /// m.
    #[serde(default, with = "opt_finite")]
    pub wetted_length: Option<f64>,
    /// J (per unit thickness).
    #[serde(default, with = "opt_finite")]
    pub kinetic_energy: Option<f64>,
}

/// `/timing`: wall-clock seconds spent in a window (not reproducible).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Timing {
    pub window: u64,
    #[serde(with = "nan_as_null")]
    pub solid_s: f64,
    #[serde(with = "nan_as_null")]
    pub fluid_s: f64,
    #[serde(with = "nan_as_null")]
    pub exchange_s: f64,
    #[serde(with = "nan_as_null")]
    pub logging_s: f64,
}

mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}

mod opt_finite {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        match v {
            Some(x) if x.is_finite() => s.serialize_f64(*x),
            _ => s.serialize_none(),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<f64>::deserialize(d)
    }
}

/// JSON schema of [`Event`] (schema name `fdem.v1.Event`).
pub(crate) const EVENT_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"fdem.v1.Event","description":"A coupling event. kind window is the end-of-window marker: every message of the window precedes it.","type":"object","properties":{"window":{"type":"integer","minimum":0},"iteration":{"type":"integer","minimum":0},"t0":{"type":["number","null"],"description":"window start, s"},"t1":{"type":["number","null"],"description":"window end, s"},"kind":{"type":"string","enum":["window","checkpoint","iteration","accept","diverged","end"]},"detail":{"type":"string"}},"required":["window","iteration","t0","t1","kind","detail"]}"#;

/// JSON schema of [`Residual`] (schema name `fdem.v1.Residual`).
pub(crate) const RESIDUAL_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"fdem.v1.Residual","description":"Relative coupling residuals of one iteration (null when not finite).","type":"object","properties":{"window":{"type":"integer","minimum":0},"iteration":{"type":"integer","minimum":0},"pressure_rel":{"type":["number","null"]},"aperture_rel":{"type":["number","null"]}},"required":["window","iteration","pressure_rel","aperture_rel"]}"#;

/// JSON schema of [`Diagnostics`] (schema name `fdem.v1.Diagnostics`).
pub(crate) const DIAGNOSTICS_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"fdem.v1.Diagnostics","description":"Scalar diagnostics at the end of a window (null when unknown).","type":"object","properties":{"window":{"type":"integer","minimum":0},"t1":{"type":["number","null"],"description":"s"},"broken":{"type":["integer","null"],"description":"broken joints"},"injection_pressure":{"type":["number","null"],"description":"Pa"},"injected_volume":{"type":["number","null"],"description":"m^2 per unit thickness"},"wetted_length":{"type":["number","null"],"description":"m"},"kinetic_energy":{"type":["number","null"],"description":"J per unit thickness"}},"required":["window","t1"]}"#;

/// JSON schema of [`Timing`] (schema name `fdem.v1.Timing`).
pub(crate) const TIMING_SCHEMA: &str = r#"{"$schema":"https://json-schema.org/draft/2020-12/schema","title":"fdem.v1.Timing","description":"Wall-clock seconds spent in one window; the only non-reproducible content of the log.","type":"object","properties":{"window":{"type":"integer","minimum":0},"solid_s":{"type":["number","null"]},"fluid_s":{"type":["number","null"]},"exchange_s":{"type":["number","null"]},"logging_s":{"type":["number","null"]}},"required":["window","solid_s","fluid_s","exchange_s","logging_s"]}"#;
