//! [`LogWriter`]: writes the coupling log window by window.

use super::json::{
    Diagnostics, Event, EventKind, Residual, Timing, DIAGNOSTICS_SCHEMA, EVENT_SCHEMA,
    RESIDUAL_SCHEMA, TIMING_SCHEMA,
};
use super::proto::{encode_field, file_descriptor_set, FIELD_ARRAY_SCHEMA};
use super::reader::{complete_windows, read_file};
use super::recover::rewrite;
use super::scan::scan;
use super::{
    file_err, time_ns, Topic, DIAGNOSTICS_TOPIC, EVENT_TOPIC, LOG_FORMAT, METADATA_NAME,
    NETWORK_ATTACHMENT, RESIDUAL_TOPIC, SCENE_ATTACHMENT, TIMING_TOPIC,
};
use fdem_scene::{Error, Result};
use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, McapError, WriteOptions, Writer};
use prost::Message as _;
use std::borrow::Cow;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

/// Options of a [`LogWriter`].
#[derive(Debug, Clone)]
pub struct WriterOptions {
    /// Write the `/timing` topic (wall-clock times: the only non-reproducible content). Turn it
    /// off to get byte-identical logs from identical runs.
    pub timing: bool,
    /// zstd level of the chunks (default 1; negative levels are zstd's fast levels).
    pub compression_level: i32,
    /// Extra string pairs for the `fdem` metadata record, e.g. `scheme`, `sync_steps`,
    /// `n_nodes`, `n_edges` (the writer adds `version`, `log_format`, `compression_level` and
    /// `timing` itself; passing one of those is an error).
    pub metadata: Vec<(String, String)>,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            timing: true,
            compression_level: 1,
            metadata: Vec::new(),
        }
    }
}

/// Metadata keys the writer fills itself.
pub(crate) const RESERVED_KEYS: [&str; 4] =
    ["version", "log_format", "compression_level", "timing"];

/// The file the mcap writer writes to: a buffered file that counts its bytes. It cannot seek
/// (the writer runs with seeking disabled, so every chunk is written whole, in one piece).
pub(crate) struct Sink {
    out: BufWriter<File>,
    pos: u64,
    counter: Arc<AtomicU64>,
}

impl Sink {
    pub(crate) fn create(path: &Path) -> Result<(Sink, Arc<AtomicU64>)> {
        let file = File::create(path).map_err(|e| Error::io(path, e))?;
        let counter = Arc::new(AtomicU64::new(0));
        let sink = Sink {
            out: BufWriter::with_capacity(1 << 16, file),
            pos: 0,
            counter: counter.clone(),
        };
        Ok((sink, counter))
    }

    /// Flushes the buffer to the OS and, with `sync`, asks it to put the file on disk.
    pub(crate) fn close(mut self, sync: bool) -> io::Result<()> {
        self.out.flush()?;
        if sync {
            self.out.get_ref().sync_all()?;
        }
        Ok(())
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.out.write(buf)?;
        self.pos += n as u64;
        self.counter.store(self.pos, Ordering::Relaxed);
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

impl Seek for Sink {
    fn seek(&mut self, pos: SeekFrom) -> io::Result<u64> {
        match pos {
            SeekFrom::Current(0) => Ok(self.pos),
            _ => Err(io::Error::new(
                io::ErrorKind::Unsupported,
                "the coupling log is written sequentially",
            )),
        }
    }

    fn stream_position(&mut self) -> io::Result<u64> {
        Ok(self.pos)
    }
}

/// The library string of the MCAP header.
pub(crate) fn library() -> String {
    format!(
        "fdem-coupler/{} {}",
        env!("CARGO_PKG_VERSION"),
        mcap::LIBRARY_IDENTIFIER
    )
}

/// The mcap writer options of every fdem log: zstd chunks compressed on the calling thread
/// (deterministic), one chunk per window (no size-triggered chunks), chunks written whole,
/// no message indexes (a window's chunk is read whole anyway).
pub(crate) fn mcap_options(level: i32, profile: &str, library: &str) -> WriteOptions {
    WriteOptions::new()
        .compression(Some(Compression::Zstd))
        // The crate takes the level as u32 and casts it back to i32 for zstd.
        .compression_level(level as u32)
        .compression_threads(0)
        .chunk_size(None)
        .disable_seeking(true)
        .emit_message_indexes(false)
        .profile(profile)
        .library(library)
}

pub(crate) fn mcap_err(path: &Path, e: McapError) -> Error {
    match e {
        McapError::Io(io) => Error::io(path, io),
        other => file_err(path, format!("writing the coupling log: {other}")),
    }
}

struct ChannelIds {
    fields: [u16; Topic::ALL.len()],
    event: u16,
    residual: u16,
    diagnostics: u16,
    timing: Option<u16>,
}

fn register_channels(w: &mut Writer<Sink>, timing: bool) -> mcap::McapResult<ChannelIds> {
    let fa = w.add_schema(FIELD_ARRAY_SCHEMA, "protobuf", &file_descriptor_set())?;
    let ev = w.add_schema("fdem.v1.Event", "jsonschema", EVENT_SCHEMA.as_bytes())?;
    let re = w.add_schema("fdem.v1.Residual", "jsonschema", RESIDUAL_SCHEMA.as_bytes())?;
    let di = w.add_schema(
        "fdem.v1.Diagnostics",
        "jsonschema",
        DIAGNOSTICS_SCHEMA.as_bytes(),
    )?;
    let ti = if timing {
        Some(w.add_schema("fdem.v1.Timing", "jsonschema", TIMING_SCHEMA.as_bytes())?)
    } else {
        None
    };
    let mut fields = [0u16; Topic::ALL.len()];
    for (slot, topic) in fields.iter_mut().zip(Topic::ALL) {
        let meta: BTreeMap<String, String> = [
            ("variable", topic.variable()),
            ("unit", topic.unit()),
            ("size", topic.size_key()),
            ("from", topic.from_participant()),
            ("to", topic.to_participant()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
        *slot = w.add_channel(fa, topic.name(), "protobuf", &meta)?;
    }
    let none = BTreeMap::new();
    Ok(ChannelIds {
        fields,
        event: w.add_channel(ev, EVENT_TOPIC, "json", &none)?,
        residual: w.add_channel(re, RESIDUAL_TOPIC, "json", &none)?,
        diagnostics: w.add_channel(di, DIAGNOSTICS_TOPIC, "json", &none)?,
        timing: match ti {
            Some(ti) => Some(w.add_channel(ti, TIMING_TOPIC, "json", &none)?),
            None => None,
        },
    })
}

struct OpenWindow {
    index: u64,
    t0: f64,
    t1: f64,
    /// Messages of the window so far, /timing excluded.
    messages: u64,
    max_iteration: u32,
}

/// Writes one coupling log (see the module docs and docs/log.md).
///
/// Windows are numbered 0, 1, 2, … and written one at a time: the first `field`, `broken` or
/// `event` call of a window opens it (and fixes its t0, t1), `residual` and `diagnostics` need
/// it open, [`end_window`](Self::end_window) closes it, and `timing` may name the open window or
/// the one just closed.
pub struct LogWriter {
    path: PathBuf,
    w: Option<Writer<Sink>>,
    ids: ChannelIds,
    counter: Arc<AtomicU64>,
    buf: Vec<u8>,
    next_window: u64,
    open: Option<OpenWindow>,
    last_closed: Option<(u64, f64)>,
}

impl LogWriter {
    /// Creates the log at `path` with the scene and network attachments and the `fdem`
    /// metadata record, and flushes them.
    pub fn create(
        path: &Path,
        opts: WriterOptions,
        scene_toml: &[u8],
        network_json: &[u8],
    ) -> Result<LogWriter> {
        let mut meta = BTreeMap::new();
        meta.insert("version".to_string(), env!("CARGO_PKG_VERSION").to_string());
        meta.insert("log_format".to_string(), LOG_FORMAT.to_string());
        meta.insert(
            "compression_level".to_string(),
            opts.compression_level.to_string(),
        );
        meta.insert("timing".to_string(), opts.timing.to_string());
        for (k, v) in &opts.metadata {
            if RESERVED_KEYS.contains(&k.as_str()) {
                return Err(file_err(
                    path,
                    format!("metadata key `{k}` is written by the log writer itself"),
                ));
            }
            if meta.insert(k.clone(), v.clone()).is_some() {
                return Err(file_err(path, format!("metadata key `{k}` given twice")));
            }
        }
        let (sink, counter) = Sink::create(path)?;
        let e = |e| mcap_err(path, e);
        let mut w = mcap_options(opts.compression_level, "", &library())
            .create(sink)
            .map_err(e)?;
        for (name, media_type, data) in [
            (SCENE_ATTACHMENT, "application/toml", scene_toml),
            (NETWORK_ATTACHMENT, "application/json", network_json),
        ] {
            w.attach(&Attachment {
                log_time: 0,
                create_time: 0,
                name: name.to_string(),
                media_type: media_type.to_string(),
                data: Cow::Borrowed(data),
            })
            .map_err(e)?;
        }
        w.write_metadata(&Metadata {
            name: METADATA_NAME.to_string(),
            metadata: meta,
        })
        .map_err(e)?;
        let ids = register_channels(&mut w, opts.timing).map_err(e)?;
        w.flush().map_err(e)?;
        Ok(LogWriter {
            path: path.to_path_buf(),
            w: Some(w),
            ids,
            counter,
            buf: Vec::new(),
            next_window: 0,
            open: None,
            last_closed: None,
        })
    }

    /// Continues the log at `path` after its window `windows − 1` (`fdem run --resume`): keeps
    /// its attachments, metadata and windows `0..windows`, rewritten byte for byte as the run's
    /// writer wrote them (into a temporary file renamed over `path`, so a failure leaves the
    /// old log), and returns a writer in the state the run's writer had after that window.
    /// Windows the killed run wrote after it are dropped: the resumed run writes them again.
    pub fn resume(path: &Path, windows: u64) -> Result<LogWriter> {
        let buf = read_file(path)?;
        let s = scan(&buf);
        let complete = complete_windows(&s, s.prefix().messages);
        if complete < windows {
            return Err(file_err(
                path,
                format!(
                    "the log holds {complete} complete windows but the checkpoint continues \
                     after window {}: it is not the log of this checkpoint",
                    windows.saturating_sub(1)
                ),
            ));
        }
        let channel = |topic: &str| s.channels.values().find(|c| c.topic == topic).map(|c| c.id);
        let required = |topic: &str| {
            channel(topic).ok_or_else(|| file_err(path, format!("the log has no channel {topic}")))
        };
        let mut fields = [0u16; Topic::ALL.len()];
        for (slot, topic) in fields.iter_mut().zip(Topic::ALL) {
            *slot = required(topic.name())?;
        }
        let ids = ChannelIds {
            fields,
            event: required(EVENT_TOPIC)?,
            residual: required(RESIDUAL_TOPIC)?,
            diagnostics: required(DIAGNOSTICS_TOPIC)?,
            timing: channel(TIMING_TOPIC),
        };
        let mut tmp = path.as_os_str().to_owned();
        tmp.push(".resume");
        let tmp = PathBuf::from(tmp);
        let (w, counter, _) = rewrite(&s, windows, &tmp)?;
        let mut log = LogWriter {
            path: tmp.clone(),
            w: Some(w),
            ids,
            counter,
            buf: Vec::new(),
            next_window: windows,
            open: None,
            last_closed: None,
        };
        log.sync()?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))?;
        log.path = path.to_path_buf();
        Ok(log)
    }

    /// Puts the windows closed so far on disk (fsync), e.g. before a checkpoint that counts on
    /// them.
    pub fn sync(&self) -> Result<()> {
        File::open(&self.path)
            .and_then(|f| f.sync_data())
            .map_err(|e| Error::io(&self.path, e))
    }

    /// The log file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Logs the values of `topic` delivered in `window` (iteration `iteration`).
    pub fn field(
        &mut self,
        topic: Topic,
        window: u64,
        iteration: u32,
        t0: f64,
        t1: f64,
        values: &[f64],
    ) -> Result<()> {
        self.enter(window, iteration, t0, t1)?;
        let fa = encode_field(window, iteration, t0, t1, values);
        self.buf.clear();
        fa.encode(&mut self.buf)
            .map_err(|e| file_err(&self.path, format!("encoding {}: {e}", topic.name())))?;
        let ch = self.ids.fields[topic as usize];
        self.write(ch, window, t1, true)
    }

    /// Logs the broken flags as `/solid/broken` (values 0.0 / 1.0).
    pub fn broken(
        &mut self,
        window: u64,
        iteration: u32,
        t0: f64,
        t1: f64,
        broken: &[bool],
    ) -> Result<()> {
        let values: Vec<f64> = broken.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
        self.field(Topic::Broken, window, iteration, t0, t1, &values)
    }

    /// Logs a coupling event. Kind `window` is reserved to [`end_window`](Self::end_window).
    pub fn event(&mut self, ev: &Event) -> Result<()> {
        if ev.kind == EventKind::Window {
            return Err(file_err(
                &self.path,
                "event kind `window` is the end-of-window marker: call end_window()",
            ));
        }
        self.enter(ev.window, ev.iteration, ev.t0, ev.t1)?;
        self.json(self.ids.event, ev.window, ev.t1, ev, true)
    }

    /// Logs the residuals of an iteration of the open window.
    pub fn residual(&mut self, r: &Residual) -> Result<()> {
        let t1 = self.open_t1(r.window, "residual")?;
        if let Some(o) = &mut self.open {
            o.max_iteration = o.max_iteration.max(r.iteration);
        }
        self.json(self.ids.residual, r.window, t1, r, true)
    }

    /// Logs the diagnostics of the open window.
    pub fn diagnostics(&mut self, d: &Diagnostics) -> Result<()> {
        let t1 = self.open_t1(d.window, "diagnostics")?;
        self.json(self.ids.diagnostics, d.window, t1, d, true)
    }

    /// Logs the wall-clock timing of the open window or of the window just closed; does nothing
    /// when the writer was created with `timing: false`.
    pub fn timing(&mut self, t: &Timing) -> Result<()> {
        let Some(ch) = self.ids.timing else {
            return Ok(());
        };
        let t1 = match (&self.open, self.last_closed) {
            (Some(o), _) if o.index == t.window => o.t1,
            (_, Some((i, t1))) if i == t.window => t1,
            _ => {
                return Err(file_err(
                    &self.path,
                    format!(
                        "timing of window {} must be written while it is open or right after \
                         its end_window()",
                        t.window
                    ),
                ))
            }
        };
        self.json(ch, t.window, t1, t, false)
    }

    /// Closes the open window: writes its `window` event (the end-of-window marker), finishes
    /// the chunk and flushes it to the OS, so the window survives the process being killed.
    pub fn end_window(&mut self) -> Result<()> {
        let Some(o) = self.open.take() else {
            return Err(file_err(
                &self.path,
                format!(
                    "end_window() without an open window (nothing was written for window {})",
                    self.next_window
                ),
            ));
        };
        let marker = Event {
            window: o.index,
            iteration: o.max_iteration,
            t0: o.t0,
            t1: o.t1,
            kind: EventKind::Window,
            detail: format!("{} messages", o.messages),
        };
        self.json(self.ids.event, o.index, o.t1, &marker, false)?;
        let path = self.path.clone();
        self.writer()?.flush().map_err(|e| mcap_err(&path, e))?;
        self.last_closed = Some((o.index, o.t1));
        self.next_window = o.index + 1;
        Ok(())
    }

    /// Bytes written to the file so far (after `end_window` they have all reached the OS).
    pub fn bytes_written(&self) -> u64 {
        self.counter.load(Ordering::Relaxed)
    }

    /// Windows closed so far.
    pub fn windows_written(&self) -> u64 {
        self.next_window
    }

    /// Closes an open window, writes the summary and footer, and syncs the file.
    pub fn finish(mut self) -> Result<()> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<()> {
        if self.w.is_none() {
            return Ok(());
        }
        if self.open.is_some() {
            self.end_window()?;
        }
        let mut w = self.w.take().expect("checked above");
        w.finish().map_err(|e| mcap_err(&self.path, e))?;
        w.into_inner()
            .close(true)
            .map_err(|e| Error::io(&self.path, e))
    }

    fn writer(&mut self) -> Result<&mut Writer<Sink>> {
        match self.w.as_mut() {
            Some(w) => Ok(w),
            None => Err(file_err(&self.path, "the log was already finished")),
        }
    }

    /// Opens `window` if it is the next one, or checks that it is the open one.
    fn enter(&mut self, window: u64, iteration: u32, t0: f64, t1: f64) -> Result<()> {
        match &mut self.open {
            Some(o) if o.index == window => {
                if o.t0.to_bits() != t0.to_bits() || o.t1.to_bits() != t1.to_bits() {
                    return Err(file_err(
                        &self.path,
                        format!(
                            "window {window}: times [{t0}, {t1}] differ from the window's \
                             [{}, {}]",
                            o.t0, o.t1
                        ),
                    ));
                }
                o.max_iteration = o.max_iteration.max(iteration);
                Ok(())
            }
            Some(o) => Err(file_err(
                &self.path,
                format!(
                    "window {window} written while window {} is open (call end_window() first)",
                    o.index
                ),
            )),
            None => {
                if window != self.next_window {
                    return Err(file_err(
                        &self.path,
                        format!(
                            "window {window} is out of order: the next window is {}",
                            self.next_window
                        ),
                    ));
                }
                if u32::try_from(window).is_err() {
                    return Err(file_err(&self.path, "more than 2^32 windows"));
                }
                if t0.is_nan() || t1.is_nan() || t0 > t1 {
                    return Err(file_err(
                        &self.path,
                        format!("window {window}: t0 = {t0} is not <= t1 = {t1}"),
                    ));
                }
                time_ns(t0)
                    .and(time_ns(t1))
                    .map_err(|e| file_err(&self.path, e))?;
                self.open = Some(OpenWindow {
                    index: window,
                    t0,
                    t1,
                    messages: 0,
                    max_iteration: iteration,
                });
                Ok(())
            }
        }
    }

    fn open_t1(&self, window: u64, what: &str) -> Result<f64> {
        match &self.open {
            Some(o) if o.index == window => Ok(o.t1),
            _ => Err(file_err(
                &self.path,
                format!(
                    "{what} of window {window}: the window is not open (write a field or an \
                     event of the window first, and the {what} before end_window())"
                ),
            )),
        }
    }

    fn json<T: serde::Serialize>(
        &mut self,
        ch: u16,
        window: u64,
        t1: f64,
        value: &T,
        count: bool,
    ) -> Result<()> {
        self.buf.clear();
        serde_json::to_writer(&mut self.buf, value)
            .map_err(|e| file_err(&self.path, format!("encoding a JSON message: {e}")))?;
        self.write(ch, window, t1, count)
    }

    /// Writes `self.buf` as a message of window `window`.
    fn write(&mut self, ch: u16, window: u64, t1: f64, count: bool) -> Result<()> {
        let ns = time_ns(t1).map_err(|e| file_err(&self.path, e))?;
        let header = MessageHeader {
            channel_id: ch,
            sequence: window as u32,
            log_time: ns,
            publish_time: ns,
        };
        let path = self.path.clone();
        let buf = std::mem::take(&mut self.buf);
        let res = self.writer().and_then(|w| {
            w.write_to_known_channel(&header, &buf)
                .map_err(|e| mcap_err(&path, e))
        });
        self.buf = buf;
        res?;
        if count {
            if let Some(o) = &mut self.open {
                o.messages += 1;
            }
        }
        Ok(())
    }
}

impl Drop for LogWriter {
    /// A writer dropped without `finish()` (an error path) still leaves a valid log.
    fn drop(&mut self) {
        let _ = self.finish_inner();
    }
}
