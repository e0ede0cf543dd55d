//! [`LogReader`] (a whole valid log) and [`info`] (a summary of any log, damaged or not).

use super::json::{Diagnostics, Event, EventKind, Residual, Timing};
use super::proto::FieldArray;
use super::scan::{scan, Msg, Scan};
use super::{
    file_err, Topic, DIAGNOSTICS_TOPIC, EVENT_TOPIC, METADATA_NAME, RESIDUAL_TOPIC, TIMING_TOPIC,
};
use fdem_scene::{Error, Result};
use serde_json::{json, Value};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A decoded message.
#[derive(Debug, Clone)]
pub(crate) enum Decoded {
    Field(Topic, FieldArray),
    Event(Event),
    Residual(Residual),
    Diagnostics(Diagnostics),
    Timing(Timing),
}

impl Decoded {
    /// The window the message content names.
    pub fn window(&self) -> u64 {
        match self {
            Decoded::Field(_, f) => f.window,
            Decoded::Event(e) => e.window,
            Decoded::Residual(r) => r.window,
            Decoded::Diagnostics(d) => d.window,
            Decoded::Timing(t) => t.window,
        }
    }
}

/// Decodes a message by its channel's topic.
pub(crate) fn decode(s: &Scan, m: &Msg) -> std::result::Result<Decoded, String> {
    let topic = s
        .channels
        .get(&m.channel_id)
        .map(|c| c.topic.as_str())
        .ok_or_else(|| format!("message on unknown channel {}", m.channel_id))?;
    fn js<T: serde::de::DeserializeOwned>(topic: &str, d: &[u8]) -> std::result::Result<T, String> {
        serde_json::from_slice(d).map_err(|e| format!("{topic}: not a valid JSON message: {e}"))
    }
    if let Some(t) = Topic::from_name(topic) {
        let f = FieldArray::decode_bytes(&m.data).map_err(|e| format!("{topic}: {e}"))?;
        return Ok(Decoded::Field(t, f));
    }
    Ok(match topic {
        EVENT_TOPIC => Decoded::Event(js(topic, &m.data)?),
        RESIDUAL_TOPIC => Decoded::Residual(js(topic, &m.data)?),
        DIAGNOSTICS_TOPIC => Decoded::Diagnostics(js(topic, &m.data)?),
        TIMING_TOPIC => Decoded::Timing(js(topic, &m.data)?),
        other => return Err(format!("unknown topic `{other}`")),
    })
}

/// Number of complete windows among the first `n` messages: windows 0, 1, … whose
/// end-of-window marker (event kind `window`) was read, in order.
pub(crate) fn complete_windows(s: &Scan, n: usize) -> u64 {
    let Some(ev) = s
        .channels
        .values()
        .find(|c| c.topic == EVENT_TOPIC)
        .map(|c| c.id)
    else {
        return 0;
    };
    let mut k = 0;
    for m in s.messages[..n].iter().filter(|m| m.channel_id == ev) {
        if let Ok(e) = serde_json::from_slice::<Event>(&m.data) {
            if e.kind == EventKind::Window {
                if e.window != k {
                    break;
                }
                k += 1;
            }
        }
    }
    k
}

/// The `fdem` metadata record (empty when absent).
pub(crate) fn fdem_metadata(s: &Scan) -> BTreeMap<String, String> {
    s.metadata
        .iter()
        .find(|m| m.name == METADATA_NAME)
        .map(|m| m.metadata.clone())
        .unwrap_or_default()
}

pub(crate) fn read_file(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// One window of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct Window {
    pub index: u64,
    pub t0: f64,
    pub t1: f64,
    /// Iterations logged (1 for explicit coupling).
    pub iterations: u32,
    /// Per topic, the dense array of the window's last iteration (iteration 0 for explicit
    /// coupling); see [`LogReader::field`] for the other iterations.
    pub fields: BTreeMap<Topic, Vec<f64>>,
    /// Events in log order, the end-of-window marker (kind `window`) last.
    pub events: Vec<Event>,
    pub residuals: Vec<Residual>,
    pub diagnostics: Option<Diagnostics>,
    pub timing: Option<Timing>,
    /// The end-of-window marker was read.
    pub complete: bool,
}

/// A whole, valid log in memory (it refuses a damaged one: use [`super::recover`] first).
pub struct LogReader {
    path: PathBuf,
    scan: Scan,
    decoded: Vec<Decoded>,
}

impl LogReader {
    /// Reads and checks the log (framing, CRCs, every message decodes).
    pub fn open(path: &Path) -> Result<LogReader> {
        let buf = read_file(path)?;
        let scan = scan(&buf);
        if let Some(p) = scan.problems.first() {
            let more = match scan.problems.len() {
                1 => String::new(),
                n => format!(" (and {} more problems)", n - 1),
            };
            return Err(file_err(
                path,
                format!(
                    "not a complete coupling log: {p}{more}; `fdem log doctor` lists the \
                     problems, `fdem log recover` keeps the complete windows"
                ),
            ));
        }
        let mut decoded = Vec::with_capacity(scan.messages.len());
        for (i, m) in scan.messages.iter().enumerate() {
            decoded
                .push(decode(&scan, m).map_err(|e| file_err(path, format!("message {i}: {e}")))?);
        }
        Ok(LogReader {
            path: path.to_path_buf(),
            scan,
            decoded,
        })
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Every window in order, complete or not.
    pub fn windows(&self) -> Vec<Window> {
        let mut out: Vec<Window> = Vec::new();
        let mut last: BTreeMap<(u64, Topic), &FieldArray> = BTreeMap::new();
        let mut slot: BTreeMap<u64, usize> = BTreeMap::new();
        for d in &self.decoded {
            let w = d.window();
            let i = *slot.entry(w).or_insert_with(|| {
                out.push(Window {
                    index: w,
                    t0: f64::NAN,
                    t1: f64::NAN,
                    iterations: 0,
                    fields: BTreeMap::new(),
                    events: Vec::new(),
                    residuals: Vec::new(),
                    diagnostics: None,
                    timing: None,
                    complete: false,
                });
                out.len() - 1
            });
            let win = &mut out[i];
            let mut times = |t0: f64, t1: f64, it: u32| {
                if win.t0.is_nan() {
                    win.t0 = t0;
                    win.t1 = t1;
                }
                win.iterations = win.iterations.max(it + 1);
            };
            match d {
                Decoded::Field(t, f) => {
                    times(f.t0, f.t1, f.iteration);
                    let e = last.entry((w, *t)).or_insert(f);
                    if f.iteration >= e.iteration {
                        *e = f;
                    }
                }
                Decoded::Event(e) => {
                    times(e.t0, e.t1, e.iteration);
                    if e.kind == EventKind::Window {
                        win.complete = true;
                    }
                    win.events.push(e.clone());
                }
                Decoded::Residual(r) => {
                    win.iterations = win.iterations.max(r.iteration + 1);
                    win.residuals.push(r.clone());
                }
                Decoded::Diagnostics(d) => win.diagnostics = Some(d.clone()),
                Decoded::Timing(t) => win.timing = Some(t.clone()),
            }
        }
        for ((w, t), f) in last {
            // Every message decoded at open(); to_dense can only fail on a damaged array,
            // which open() would have refused... unless it is inconsistent: leave it out.
            if let Ok(v) = f.to_dense() {
                out[slot[&w]].fields.insert(t, v);
            }
        }
        out.sort_by_key(|w| w.index);
        out
    }

    /// The dense array of `topic` in `window`, iteration `iteration` (the last one logged if
    /// the iteration was logged more than once).
    pub fn field(&self, topic: Topic, window: u64, iteration: u32) -> Option<Vec<f64>> {
        self.decoded
            .iter()
            .rev()
            .find_map(|d| match d {
                Decoded::Field(t, f)
                    if *t == topic && f.window == window && f.iteration == iteration =>
                {
                    Some(f)
                }
                _ => None,
            })
            .and_then(|f| f.to_dense().ok())
    }

    /// An attachment's bytes (`scene.toml`, `network.json`).
    pub fn attachment(&self, name: &str) -> Option<Vec<u8>> {
        self.scan
            .attachments
            .iter()
            .find(|a| a.name == name)
            .map(|a| a.data.clone())
    }

    /// The `fdem` metadata record.
    pub fn metadata(&self) -> BTreeMap<String, String> {
        fdem_metadata(&self.scan)
    }

    /// Number of messages per topic.
    pub fn message_counts(&self) -> BTreeMap<String, u64> {
        topic_counts(&self.scan, self.scan.messages.len())
    }
}

fn topic_counts(s: &Scan, n: usize) -> BTreeMap<String, u64> {
    let mut counts: BTreeMap<String, u64> = BTreeMap::new();
    for c in s.channels.values() {
        counts.entry(c.topic.clone()).or_default();
    }
    for m in &s.messages[..n] {
        if let Some(c) = s.channels.get(&m.channel_id) {
            *counts.entry(c.topic.clone()).or_default() += 1;
        }
    }
    counts
}

/// A summary of a log as JSON: topics (schema, message count), windows, times, attachments,
/// metadata, chunks, compression, size. Works on damaged logs too (it then describes what is
/// readable and lists the problems).
pub fn info(path: &Path) -> Result<Value> {
    let buf = read_file(path)?;
    let s = scan(&buf);
    let counts = topic_counts(&s, s.messages.len());
    let topics: Vec<Value> = s
        .channels
        .values()
        .map(|c| {
            let schema = s.schemas.get(&c.schema_id);
            json!({
                "topic": c.topic,
                "messages": counts.get(&c.topic).copied().unwrap_or(0),
                "schema": schema.map(|x| x.name.clone()),
                "schema_encoding": schema.map(|x| x.encoding.clone()),
                "message_encoding": c.message_encoding,
                "metadata": c.metadata,
            })
        })
        .collect();
    let times = s.messages.iter().map(|m| m.log_time);
    let (first, last) = (times.clone().min(), times.max());
    let compression: BTreeSet<&str> = s.chunks.iter().map(|c| c.compression.as_str()).collect();
    let metadata: BTreeMap<&str, &BTreeMap<String, String>> = s
        .metadata
        .iter()
        .map(|m| (m.name.as_str(), &m.metadata))
        .collect();
    Ok(json!({
        "file": path.display().to_string(),
        "file_size": s.file_size,
        "ok": s.problems.is_empty(),
        "problems": s.problems,
        "library": s.header.as_ref().map(|h| h.library.clone()),
        "profile": s.header.as_ref().map(|h| h.profile.clone()),
        "windows": complete_windows(&s, s.messages.len()),
        "messages": s.messages.len(),
        "first_time_ns": first,
        "last_time_ns": last,
        "first_time_s": first.map(|t| t as f64 * 1e-9),
        "last_time_s": last.map(|t| t as f64 * 1e-9),
        "topics": topics,
        "attachments": s.attachments.iter().map(|a| json!({
            "name": a.name, "media_type": a.media_type, "size": a.data.len(),
        })).collect::<Vec<_>>(),
        "metadata": metadata,
        "chunks": s.chunks.len(),
        "chunk_compressed_bytes": s.chunks.iter().map(|c| c.compressed_size).sum::<u64>(),
        "chunk_uncompressed_bytes": s.chunks.iter().map(|c| c.uncompressed_size).sum::<u64>(),
        "compression": compression.into_iter().collect::<Vec<_>>().join(","),
        "summary": s.footer.is_some_and(|f| f.summary_start != 0),
    }))
}
