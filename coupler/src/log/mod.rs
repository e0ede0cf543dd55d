//! The coupling log: one MCAP file per run (DESIGN §9, format described in `docs/log.md`).
//!
//! - [`LogWriter`] writes the exchanged arrays (protobuf `fdem.v1.FieldArray`, sparse-exact),
//!   the coupling events, residuals, diagnostics and timing (JSON), the scene and network as
//!   attachments and the run settings as metadata. Every window ends with a `window` event and
//!   a finished zstd chunk flushed to the OS, so a killed run leaves a log that
//!   [`recover`] turns into a valid one holding every complete window.
//! - [`LogReader`] reads a whole valid log; [`info`], [`doctor`] and [`recover`] back the
//!   `fdem log info|doctor|recover` commands and never panic on damaged files.
//!
//! Everything but the `/timing` messages is byte-reproducible: two runs with identical inputs
//! and [`WriterOptions::timing`] off write identical files.

mod doctor;
mod json;
mod proto;
mod reader;
mod recover;
mod scan;
mod writer;

pub use doctor::{doctor, DoctorReport};
pub use json::{Diagnostics, Event, EventKind, Residual, Timing};
pub use proto::{encode_field, file_descriptor_set, FieldArray, FIELD_ARRAY_SCHEMA};
pub use reader::{info, LogReader, Window};
pub use recover::{recover, RecoverReport};
pub use writer::{LogWriter, WriterOptions};

use fdem_scene::{Error, Result};
use std::path::Path;

/// Topic of the coupling events (JSON, [`Event`]).
pub const EVENT_TOPIC: &str = "/coupling/event";
/// Topic of the coupling residuals (JSON, [`Residual`]).
pub const RESIDUAL_TOPIC: &str = "/coupling/residual";
/// Topic of the per-window diagnostics (JSON, [`Diagnostics`]).
pub const DIAGNOSTICS_TOPIC: &str = "/coupling/diagnostics";
/// Topic of the wall-clock timing (JSON, [`Timing`]); the only non-deterministic topic.
pub const TIMING_TOPIC: &str = "/timing";
/// Name of the metadata record holding the run settings.
pub const METADATA_NAME: &str = "fdem";
/// Attachment holding the scene file.
pub const SCENE_ATTACHMENT: &str = "scene.toml";
/// Attachment holding the network topology (`fdem network`, docs/network.md).
pub const NETWORK_ATTACHMENT: &str = "network.json";
/// Value of the `log_format` metadata key.
pub const LOG_FORMAT: &str = "fdem.log.v1";

/// An exchanged array: one topic per variable and direction (DESIGN §7). The logged values are
/// the ones delivered to the other participant in that window.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Topic {
    /// `aperture_start`, solid → fluid, n_edges, m.
    ApertureStart,
    /// `aperture_end`, solid → fluid, n_edges, m.
    ApertureEnd,
    /// `edge_length`, solid → fluid, n_edges, m.
    EdgeLength,
    /// `broken`, solid → fluid, n_edges, values 0.0 / 1.0.
    Broken,
    /// `pressure`, fluid → solid, n_nodes, Pa.
    Pressure,
    /// The pressure the solid received in an implicit iteration (the accelerated guess, not a
    /// fluid output), coupler → solid, n_nodes, Pa. Only implicit-coupling logs have it.
    PressureIn,
}

impl Topic {
    /// Every array topic, in channel order.
    pub const ALL: [Topic; 6] = [
        Topic::ApertureStart,
        Topic::ApertureEnd,
        Topic::EdgeLength,
        Topic::Broken,
        Topic::Pressure,
        Topic::PressureIn,
    ];

    /// The MCAP topic name (a public contract, see docs/log.md).
    pub fn name(&self) -> &'static str {
        match self {
            Topic::ApertureStart => "/solid/aperture_start",
            Topic::ApertureEnd => "/solid/aperture_end",
            Topic::EdgeLength => "/solid/edge_length",
            Topic::Broken => "/solid/broken",
            Topic::Pressure => "/fluid/pressure",
            Topic::PressureIn => "/solid/pressure_in",
        }
    }

    /// The topic with this MCAP topic name.
    pub fn from_name(name: &str) -> Option<Topic> {
        Topic::ALL.into_iter().find(|t| t.name() == name)
    }

    /// The coupling-interface variable name (DESIGN §7).
    pub fn variable(&self) -> &'static str {
        match self {
            Topic::ApertureStart => "aperture_start",
            Topic::ApertureEnd => "aperture_end",
            Topic::EdgeLength => "edge_length",
            Topic::Broken => "broken",
            Topic::Pressure | Topic::PressureIn => "pressure",
        }
    }

    /// Unit of the values.
    pub fn unit(&self) -> &'static str {
        match self {
            Topic::ApertureStart | Topic::ApertureEnd | Topic::EdgeLength => "m",
            Topic::Broken => "1",
            Topic::Pressure | Topic::PressureIn => "Pa",
        }
    }

    /// The network size the array has: `n_edges` or `n_nodes`.
    pub fn size_key(&self) -> &'static str {
        match self {
            Topic::Pressure | Topic::PressureIn => "n_nodes",
            _ => "n_edges",
        }
    }

    /// The participant that delivers the values.
    pub fn from_participant(&self) -> &'static str {
        match self {
            Topic::Pressure => "fluid",
            Topic::PressureIn => "coupler",
            _ => "solid",
        }
    }

    /// The participant that receives the values.
    pub fn to_participant(&self) -> &'static str {
        match self {
            Topic::Pressure | Topic::PressureIn => "solid",
            _ => "fluid",
        }
    }
}

/// Simulated time in integer nanoseconds, the log_time and publish_time of every message.
pub fn time_ns(t: f64) -> Result<u64> {
    let ns = (t * 1e9).round();
    if !ns.is_finite() || ns < 0.0 || ns >= u64::MAX as f64 {
        return Err(Error::Other(format!(
            "coupling log: simulated time {t} s cannot be a log time (it must be finite and >= 0)"
        )));
    }
    Ok(ns as u64)
}

/// An error about a log file: "FILE: message".
pub(crate) fn file_err(path: &Path, msg: impl std::fmt::Display) -> Error {
    Error::Other(format!("{}: {msg}", path.display()))
}
