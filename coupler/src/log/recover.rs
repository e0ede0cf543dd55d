//! [`recover`]: rewrites a truncated or damaged log as a valid one holding its complete windows.

use super::json::{Event, EventKind};
use super::reader::{complete_windows, fdem_metadata, read_file};
use super::scan::{scan, Def, Scan};
use super::writer::{library, mcap_err, mcap_options, Sink};
use super::{file_err, EVENT_TOPIC};
use fdem_scene::{Error, Result};
use mcap::records::MessageHeader;
use mcap::{Attachment, Writer};
use serde::Serialize;
use std::borrow::Cow;
use std::collections::BTreeSet;
use std::path::Path;
use std::sync::atomic::AtomicU64;
use std::sync::Arc;

/// What [`recover`] kept.
#[derive(Debug, Clone, Serialize)]
pub struct RecoverReport {
    pub input: String,
    pub output: String,
    /// Complete windows 0..n written to the output.
    pub windows_kept: u64,
    /// Windows with readable messages that were not complete (or came after damage).
    pub windows_dropped: u64,
    pub messages_kept: u64,
    pub messages_dropped: u64,
    /// Names of the attachments kept.
    pub attachments_kept: Vec<String>,
    /// The `fdem` metadata record was kept.
    pub metadata_kept: bool,
    /// Bytes of the input before its first problem.
    pub readable_bytes: u64,
    pub input_size: u64,
    pub output_size: u64,
    /// The problems of the input (empty when it was a valid log).
    pub input_problems: Vec<String>,
}

/// Reads `path` as far as it is intact (up to its first bad record: a truncation, a chunk with
/// a bad CRC, …) and writes to `out` a valid log with the attachments, the metadata, and every
/// complete window (one whose end-of-window marker was read) before that point. For a log that
/// was intact the output is byte-identical to the input.
pub fn recover(path: &Path, out: &Path) -> Result<RecoverReport> {
    let same = match (path.canonicalize(), out.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => path == out,
    };
    if same {
        return Err(file_err(
            out,
            "recover must write to another file than the one it reads",
        ));
    }
    let buf = read_file(path)?;
    let s = scan(&buf);
    let pre = s.prefix();
    let kept_windows = complete_windows(&s, pre.messages);
    let (mut w, counter, kept) = rewrite(&s, kept_windows, out)?;
    let e = |e| mcap_err(out, e);
    let attachments_kept = s.attachments[..pre.attachments]
        .iter()
        .map(|a| a.name.clone())
        .collect();
    w.finish().map_err(e)?;
    // No fsync: the input is still there if the machine goes down now.
    w.into_inner()
        .close(false)
        .map_err(|err| Error::io(out, err))?;

    let windows: BTreeSet<u32> = s.messages.iter().map(|m| m.sequence).collect();
    Ok(RecoverReport {
        input: path.display().to_string(),
        output: out.display().to_string(),
        windows_kept: kept_windows,
        windows_dropped: windows
            .iter()
            .filter(|&&w| u64::from(w) >= kept_windows)
            .count() as u64,
        messages_kept: kept,
        messages_dropped: s.messages.len() as u64 - kept,
        attachments_kept,
        metadata_kept: s.metadata[..pre.metadata]
            .iter()
            .any(|m| m.name == super::METADATA_NAME),
        readable_bytes: pre.end,
        input_size: s.file_size,
        output_size: counter.load(std::sync::atomic::Ordering::Relaxed),
        input_problems: s.problems,
    })
}

/// A log writer that has written, byte for byte as the run's own writer did, the attachments,
/// metadata, schemas and channels of `s` and the messages of its windows `0..windows` (each
/// window's chunk flushed after its end-of-window marker): the writer's state is the one the
/// run had after closing window `windows − 1` (what `fdem run --resume` continues from).
/// Returns the writer, its byte counter and the number of messages written.
pub(crate) fn rewrite(
    s: &Scan,
    windows: u64,
    out: &Path,
) -> Result<(Writer<Sink>, Arc<AtomicU64>, u64)> {
    let pre = s.prefix();
    let profile = s
        .header
        .as_ref()
        .map(|h| h.profile.clone())
        .unwrap_or_default();
    let lib = s
        .header
        .as_ref()
        .map(|h| h.library.clone())
        .unwrap_or_else(library);
    let meta = fdem_metadata(s);
    let level = meta
        .get("compression_level")
        .and_then(|l| l.parse::<i32>().ok())
        .unwrap_or(1);

    let (sink, counter) = Sink::create(out)?;
    let e = |e| mcap_err(out, e);
    let mut w = mcap_options(level, &profile, &lib)
        .create(sink)
        .map_err(e)?;
    for a in &s.attachments[..pre.attachments] {
        w.attach(&Attachment {
            log_time: a.log_time,
            create_time: a.create_time,
            name: a.name.clone(),
            media_type: a.media_type.clone(),
            data: Cow::Borrowed(&a.data),
        })
        .map_err(e)?;
    }
    for m in &s.metadata[..pre.metadata] {
        w.write_metadata(m).map_err(e)?;
    }
    for d in &s.defs[..pre.defs] {
        match d {
            Def::Schema(sc) => w
                .add_schema_with_id(sc.id, &sc.name, &sc.encoding, &sc.data)
                .map(|_| ()),
            Def::Channel(c) => w
                .add_channel_with_id(
                    c.id,
                    c.schema_id,
                    &c.topic,
                    &c.message_encoding,
                    &c.metadata,
                )
                .map(|_| ()),
        }
        .map_err(e)?;
    }
    if pre.defs > 0 {
        w.flush().map_err(e)?;
    }
    let event_ch = s
        .channels
        .values()
        .find(|c| c.topic == EVENT_TOPIC)
        .map(|c| c.id);
    let mut kept = 0u64;
    for m in &s.messages[..pre.messages] {
        if u64::from(m.sequence) >= windows {
            continue;
        }
        w.write_to_known_channel(
            &MessageHeader {
                channel_id: m.channel_id,
                sequence: m.sequence,
                log_time: m.log_time,
                publish_time: m.publish_time,
            },
            &m.data,
        )
        .map_err(e)?;
        kept += 1;
        let marker = Some(m.channel_id) == event_ch
            && serde_json::from_slice::<Event>(&m.data)
                .is_ok_and(|ev| ev.kind == EventKind::Window);
        if marker {
            w.flush().map_err(e)?;
        }
    }
    Ok((w, counter, kept))
}
