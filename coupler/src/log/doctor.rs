//! [`doctor`]: checks a log from its magic to its footer and reports every problem found.

use super::json::EventKind;
use super::proto::{file_descriptor_set, FIELD_ARRAY_SCHEMA};
use super::reader::{complete_windows, decode, fdem_metadata, read_file, Decoded};
use super::scan::scan;
use super::{
    time_ns, Topic, DIAGNOSTICS_TOPIC, EVENT_TOPIC, METADATA_NAME, NETWORK_ATTACHMENT,
    RESIDUAL_TOPIC, SCENE_ATTACHMENT, TIMING_TOPIC,
};
use fdem_scene::Result;
use serde::Serialize;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// What [`doctor`] found. `ok` is true when `problems` is empty; `warnings` (a missing
/// attachment or metadata key, say) do not make a log bad.
#[derive(Debug, Clone, Serialize)]
pub struct DoctorReport {
    pub file: String,
    pub ok: bool,
    pub problems: Vec<String>,
    pub warnings: Vec<String>,
    /// Complete windows 0..n readable before the first problem (what `recover` keeps).
    pub complete_windows: u64,
    /// Distinct windows with a readable message.
    pub windows_seen: u64,
    /// Messages read from good chunks.
    pub messages: u64,
    pub chunks: u64,
    pub bad_chunks: u64,
    pub file_size: u64,
    /// Bytes before the first problem (the file size when there is none).
    pub readable_bytes: u64,
    /// The summary section and footer are present.
    pub summary: bool,
}

/// At most this many problems are listed; the rest are counted.
const MAX_PROBLEMS: usize = 100;

/// Checks a log: magic, header, footer and summary present; every chunk's CRC and
/// decompression; the data-section and summary CRCs; the summary agrees with the data; every
/// message decodes (FieldArray to dense, JSON to its struct) and its log time is its window's
/// t1; the windows are 0..n, each complete (end-of-window marker, with the message count it
/// states) and with every array topic of the run (a topic no window has, like the pressure of
/// a solid-only run, is only a warning), arrays of one size per topic matching `n_edges` /
/// `n_nodes`. Errors only when the file cannot be read at all.
pub fn doctor(path: &Path) -> Result<DoctorReport> {
    let buf = read_file(path)?;
    let s = scan(&buf);
    let mut problems = s.problems.clone();
    let mut warnings = Vec::new();
    let prefix = s.prefix();

    // Summary against data.
    let summary_present = s.footer.is_some_and(|f| f.summary_start != 0) && s.summary.is_some();
    if let (true, Some(sum)) = (summary_present, &s.summary) {
        let all_good = s.chunks.iter().all(|c| c.good);
        match &sum.statistics {
            None => problems.push("summary: no statistics record".into()),
            Some(st) => {
                let mut check = |what: &str, saved: u64, found: u64| {
                    if saved != found {
                        problems.push(format!(
                            "summary: statistics say {saved} {what}, the file has {found}"
                        ));
                    }
                };
                if all_good {
                    check("messages", st.message_count, s.messages.len() as u64);
                }
                check("chunks", st.chunk_count as u64, s.chunks.len() as u64);
                check("channels", st.channel_count as u64, s.channels.len() as u64);
                check("schemas", st.schema_count as u64, s.schemas.len() as u64);
                check(
                    "attachments",
                    st.attachment_count as u64,
                    s.attachments.len() as u64,
                );
                check(
                    "metadata records",
                    st.metadata_count as u64,
                    s.metadata.len() as u64,
                );
            }
        }
        let offsets: Vec<u64> = s.chunks.iter().map(|c| c.offset).collect();
        let indexed: Vec<u64> = sum
            .chunk_indexes
            .iter()
            .map(|i| i.chunk_start_offset)
            .collect();
        if offsets != indexed {
            problems.push(format!(
                "summary: {} chunk indexes do not match the {} chunks of the data section",
                indexed.len(),
                offsets.len()
            ));
        }
        let att: Vec<u64> = s.attachments.iter().map(|a| a.offset).collect();
        let att_idx: Vec<u64> = sum.attachment_indexes.iter().map(|i| i.offset).collect();
        if att != att_idx {
            problems.push("summary: the attachment indexes do not match the attachments".into());
        }
        if sum.metadata_indexes.len() != s.metadata.len() {
            problems.push("summary: the metadata indexes do not match the metadata".into());
        }
        let chans: Vec<_> = s.channels.values().cloned().collect();
        if sum.channels != chans {
            problems.push("summary: its channels differ from the data section's".into());
        }
        let schema_ids: Vec<u16> = sum.schemas.iter().map(|x| x.id).collect();
        if schema_ids != s.schemas.keys().copied().collect::<Vec<_>>() {
            problems.push("summary: its schemas differ from the data section's".into());
        }
    } else if s.footer.is_some() {
        // The scan reported a footer without summary.
    }

    // Channels.
    let mut channel_of: BTreeMap<&str, u16> = BTreeMap::new();
    for c in s.channels.values() {
        let schema = s.schemas.get(&c.schema_id);
        let (name, enc) = schema
            .map(|x| (x.name.as_str(), x.encoding.as_str()))
            .unwrap_or(("", ""));
        if let Some(_t) = Topic::from_name(&c.topic) {
            if name != FIELD_ARRAY_SCHEMA || enc != "protobuf" || c.message_encoding != "protobuf" {
                problems.push(format!(
                    "channel {}: schema `{name}` ({enc}), messages {}; expected \
                     {FIELD_ARRAY_SCHEMA} (protobuf)",
                    c.topic, c.message_encoding
                ));
            } else if schema.is_some_and(|x| x.data != file_descriptor_set()) {
                warnings.push(format!(
                    "channel {}: its protobuf descriptor differs from this version's",
                    c.topic
                ));
            }
        } else if [EVENT_TOPIC, RESIDUAL_TOPIC, DIAGNOSTICS_TOPIC, TIMING_TOPIC]
            .contains(&c.topic.as_str())
        {
            if enc != "jsonschema" || c.message_encoding != "json" {
                problems.push(format!(
                    "channel {}: schema encoding `{enc}`, messages `{}`; expected jsonschema / json",
                    c.topic, c.message_encoding
                ));
            }
        } else {
            warnings.push(format!("channel {}: not a topic of fdem logs", c.topic));
        }
        if channel_of.insert(c.topic.as_str(), c.id).is_some() {
            problems.push(format!("topic {} has two channels", c.topic));
        }
    }
    if s.prefix.is_none() || prefix.defs > 0 {
        for t in Topic::ALL.iter().map(|t| t.name()).chain([
            EVENT_TOPIC,
            RESIDUAL_TOPIC,
            DIAGNOSTICS_TOPIC,
        ]) {
            if !channel_of.contains_key(t) && !s.channels.is_empty() {
                problems.push(format!("channel {t} is missing"));
            }
        }
    }

    // Attachments and metadata.
    for name in [SCENE_ATTACHMENT, NETWORK_ATTACHMENT] {
        if !s.attachments.iter().any(|a| a.name == name) {
            warnings.push(format!("attachment {name} is missing"));
        }
    }
    let meta = fdem_metadata(&s);
    if !s.metadata.iter().any(|m| m.name == METADATA_NAME) {
        warnings.push(format!("metadata record `{METADATA_NAME}` is missing"));
    } else {
        for k in ["version", "scheme", "sync_steps", "n_nodes", "n_edges"] {
            if !meta.contains_key(k) {
                warnings.push(format!("metadata `{METADATA_NAME}` has no `{k}`"));
            }
        }
    }
    let expected_size = |t: Topic| meta.get(t.size_key()).and_then(|v| v.parse::<u64>().ok());

    // Messages and windows.
    #[derive(Default)]
    struct Win {
        t1_ns: Option<u64>,
        topics: BTreeSet<Topic>,
        counted: u64,
        marker: Option<(usize, String)>,
        diverged: bool,
    }
    let mut wins: BTreeMap<u64, Win> = BTreeMap::new();
    let mut sizes: BTreeMap<Topic, u64> = BTreeMap::new();
    let mut max_window: Option<u64> = None;
    for (i, m) in s.messages.iter().enumerate() {
        let topic = s
            .channels
            .get(&m.channel_id)
            .map(|c| c.topic.as_str())
            .unwrap_or("?");
        let d = match decode(&s, m) {
            Ok(d) => d,
            Err(e) => {
                problems.push(format!("message {i} (window {}): {e}", m.sequence));
                continue;
            }
        };
        let w = d.window();
        let is_timing = matches!(d, Decoded::Timing(_));
        if u64::from(m.sequence) != w {
            problems.push(format!(
                "message {i} ({topic}): sequence {} but window {w}",
                m.sequence
            ));
        }
        if m.log_time != m.publish_time {
            problems.push(format!("message {i} ({topic}): log_time != publish_time"));
        }
        match max_window {
            Some(mw) if w < mw && !(is_timing && w + 1 == mw) => problems.push(format!(
                "message {i} ({topic}): window {w} after window {mw}"
            )),
            _ => max_window = Some(max_window.map_or(w, |mw| mw.max(w))),
        }
        let win = wins.entry(w).or_default();
        let t1 = match &d {
            Decoded::Field(_, f) => Some(f.t1),
            Decoded::Event(e) => Some(e.t1),
            _ => None,
        };
        if let Some(t1) = t1 {
            match time_ns(t1) {
                Ok(ns) => {
                    if *win.t1_ns.get_or_insert(ns) != ns {
                        problems.push(format!("message {i} ({topic}): window {w} with another t1"));
                    }
                }
                Err(e) => problems.push(format!("message {i} ({topic}): {e}")),
            }
        }
        match win.t1_ns {
            Some(ns) if ns != m.log_time => problems.push(format!(
                "message {i} ({topic}): log_time {} is not the window's t1 ({ns} ns)",
                m.log_time
            )),
            None => problems.push(format!(
                "message {i} ({topic}): written before any array or event of window {w}"
            )),
            _ => {}
        }
        if win.marker.is_some() && !is_timing {
            problems.push(format!(
                "message {i} ({topic}): after the end-of-window marker of window {w}"
            ));
        }
        match &d {
            Decoded::Field(t, f) => match f.to_dense() {
                Ok(v) => {
                    win.topics.insert(*t);
                    let n = v.len() as u64;
                    if *sizes.entry(*t).or_insert(n) != n {
                        problems.push(format!(
                            "message {i} ({topic}): {n} values, earlier windows have {}",
                            sizes[t]
                        ));
                    }
                    if *t == Topic::Broken && v.iter().any(|&x| x != 0.0 && x != 1.0) {
                        problems.push(format!("message {i} ({topic}): values other than 0 and 1"));
                    }
                }
                Err(e) => problems.push(format!("message {i} ({topic}): {e}")),
            },
            Decoded::Event(e) if e.kind == EventKind::Window => {
                win.marker = Some((i, e.detail.clone()));
                continue;
            }
            Decoded::Event(e) if e.kind == EventKind::Diverged => win.diverged = true,
            _ => {}
        }
        if !is_timing {
            win.counted += 1;
        }
    }
    for (t, n) in &sizes {
        if let Some(e) = expected_size(*t) {
            if e != *n {
                problems.push(format!(
                    "{}: {n} values, metadata {} = {e}",
                    t.name(),
                    t.size_key()
                ));
            }
        }
    }
    let seen = wins.len() as u64;
    if let Some((&last, _)) = wins.iter().next_back() {
        if last + 1 != seen {
            let missing: Vec<String> = (0..=last)
                .filter(|w| !wins.contains_key(w))
                .take(10)
                .map(|w| w.to_string())
                .collect();
            problems.push(format!(
                "windows are not contiguous 0..{last}: missing {}{}",
                missing.join(", "),
                if (last + 1 - seen) as usize > missing.len() {
                    ", …"
                } else {
                    ""
                }
            ));
        }
    }
    // A topic no window has was not exchanged in this run (a solid-only run has no pressure).
    let exchanged: BTreeSet<Topic> = wins
        .values()
        .flat_map(|w| w.topics.iter().copied())
        .collect();
    if !wins.is_empty() {
        // pressure_in exists in implicit-coupling logs only: its absence says nothing.
        for t in Topic::ALL
            .iter()
            .filter(|t| !exchanged.contains(t) && **t != Topic::PressureIn)
        {
            warnings.push(format!(
                "{}: no window has it (not exchanged in this run)",
                t.name()
            ));
        }
    }
    for (w, win) in &wins {
        match &win.marker {
            None => problems.push(format!("window {w} is incomplete: no end-of-window marker")),
            Some((_, detail)) => {
                let stated = format!("{} messages", win.counted);
                if *detail != stated {
                    problems.push(format!(
                        "window {w}: the marker says `{detail}`, the log has {stated}"
                    ));
                }
            }
        }
        let missing: Vec<&str> = exchanged
            .iter()
            .filter(|t| !win.topics.contains(t))
            .map(|t| t.name())
            .collect();
        if !missing.is_empty() {
            let msg = format!("window {w} has no {}", missing.join(", "));
            if win.diverged {
                warnings.push(format!("{msg} (it diverged)"));
            } else {
                problems.push(msg);
            }
        }
    }

    if problems.len() > MAX_PROBLEMS {
        let n = problems.len() - MAX_PROBLEMS;
        problems.truncate(MAX_PROBLEMS);
        problems.push(format!("… and {n} more problems"));
    }
    Ok(DoctorReport {
        file: path.display().to_string(),
        ok: problems.is_empty(),
        problems,
        warnings,
        complete_windows: complete_windows(&s, prefix.messages),
        windows_seen: seen,
        messages: s.messages.len() as u64,
        chunks: s.chunks.len() as u64,
        bad_chunks: s.chunks.iter().filter(|c| !c.good).count() as u64,
        file_size: s.file_size,
        readable_bytes: prefix.end,
        summary: summary_present,
    })
}
