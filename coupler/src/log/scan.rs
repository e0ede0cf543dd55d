//! A tolerant, record-by-record reader of a whole MCAP file held in memory.
//!
//! It frames the records itself (so it knows every offset), decodes their bodies with
//! `mcap::parse_record`, decompresses chunks with bounded memory and checks every CRC. It never
//! panics on damaged input: each problem becomes a message naming the byte offset, and the
//! *prefix* (everything read before the first problem) is what [`super::recover`] keeps.

use mcap::records::{self, op, Record};
use std::collections::BTreeMap;
use std::io::Read;

pub(crate) const MAGIC: &[u8] = mcap::MAGIC;

/// A schema or channel record of the data section, in file order.
#[derive(Debug, Clone)]
pub(crate) enum Def {
    Schema(SchemaRec),
    Channel(records::Channel),
}

#[derive(Debug, Clone)]
pub(crate) struct SchemaRec {
    pub id: u16,
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

#[derive(Debug, Clone)]
pub(crate) struct Msg {
    pub channel_id: u16,
    pub sequence: u32,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
}

#[derive(Debug, Clone)]
pub(crate) struct AttachmentRec {
    pub offset: u64,
    pub log_time: u64,
    pub create_time: u64,
    pub name: String,
    pub media_type: String,
    pub data: Vec<u8>,
}

#[derive(Debug, Clone)]
pub(crate) struct ChunkRec {
    pub offset: u64,
    pub compression: String,
    pub compressed_size: u64,
    pub uncompressed_size: u64,
    pub good: bool,
}

#[derive(Debug, Default)]
pub(crate) struct SummaryRecs {
    pub start: u64,
    pub schemas: Vec<SchemaRec>,
    pub channels: Vec<records::Channel>,
    pub statistics: Option<records::Statistics>,
    pub chunk_indexes: Vec<records::ChunkIndex>,
    pub attachment_indexes: Vec<records::AttachmentIndex>,
    pub metadata_indexes: Vec<records::MetadataIndex>,
    pub summary_offsets: Vec<records::SummaryOffset>,
}

/// How much was read before the first problem.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Prefix {
    /// Byte offset where the first problem is (the file length when there is none).
    pub end: u64,
    pub messages: usize,
    pub attachments: usize,
    pub metadata: usize,
    pub defs: usize,
}

#[derive(Debug, Default)]
pub(crate) struct Scan {
    pub file_size: u64,
    pub header: Option<records::Header>,
    pub defs: Vec<Def>,
    pub schemas: BTreeMap<u16, SchemaRec>,
    pub channels: BTreeMap<u16, records::Channel>,
    pub attachments: Vec<AttachmentRec>,
    pub metadata: Vec<records::Metadata>,
    /// Every message read from a good chunk, in file order.
    pub messages: Vec<Msg>,
    pub chunks: Vec<ChunkRec>,
    /// (offset, saved CRC) of the data end record.
    pub data_end: Option<(u64, u32)>,
    pub summary: Option<SummaryRecs>,
    pub footer: Option<records::Footer>,
    pub end_magic: bool,
    pub problems: Vec<String>,
    /// Set at the first problem.
    pub prefix: Option<Prefix>,
}

impl Scan {
    /// What was read before the first problem (everything when there was none).
    pub fn prefix(&self) -> Prefix {
        self.prefix.unwrap_or(Prefix {
            end: self.file_size,
            messages: self.messages.len(),
            attachments: self.attachments.len(),
            metadata: self.metadata.len(),
            defs: self.defs.len(),
        })
    }

    fn problem(&mut self, offset: u64, msg: impl Into<String>) {
        if self.prefix.is_none() {
            self.prefix = Some(Prefix {
                end: offset,
                messages: self.messages.len(),
                attachments: self.attachments.len(),
                metadata: self.metadata.len(),
                defs: self.defs.len(),
            });
        }
        self.problems.push(format!("byte {offset}: {}", msg.into()));
    }
}

pub(crate) fn op_name(op: u8) -> String {
    match op {
        op::HEADER => "header".into(),
        op::FOOTER => "footer".into(),
        op::SCHEMA => "schema".into(),
        op::CHANNEL => "channel".into(),
        op::MESSAGE => "message".into(),
        op::CHUNK => "chunk".into(),
        op::MESSAGE_INDEX => "message index".into(),
        op::CHUNK_INDEX => "chunk index".into(),
        op::ATTACHMENT => "attachment".into(),
        op::ATTACHMENT_INDEX => "attachment index".into(),
        op::STATISTICS => "statistics".into(),
        op::METADATA => "metadata".into(),
        op::METADATA_INDEX => "metadata index".into(),
        op::SUMMARY_OFFSET => "summary offset".into(),
        op::DATA_END => "data end".into(),
        other => format!("unknown (opcode {other:#04x})"),
    }
}

/// Largest chunk the reader decompresses (4 GiB): a larger declared size is damage.
const MAX_CHUNK: u64 = 1 << 32;

/// Reads the whole file. Never panics: a panic inside a decoder becomes a problem too.
pub(crate) fn scan(buf: &[u8]) -> Scan {
    match std::panic::catch_unwind(|| scan_inner(buf)) {
        Ok(s) => s,
        Err(_) => {
            let mut s = Scan {
                file_size: buf.len() as u64,
                ..Default::default()
            };
            s.problem(0, "the reader failed on damaged data (internal error)");
            s
        }
    }
}

fn scan_inner(buf: &[u8]) -> Scan {
    let len = buf.len();
    let mut s = Scan {
        file_size: len as u64,
        ..Default::default()
    };
    if len < MAGIC.len() || &buf[..MAGIC.len()] != MAGIC {
        s.problem(0, "does not start with the MCAP magic: not an MCAP file");
        return s;
    }
    let mut pos = MAGIC.len();
    let mut in_summary = false;
    loop {
        let at = pos as u64;
        if pos == len {
            s.problem(
                at,
                "the file ends here without a footer: it was truncated (the run was killed?)",
            );
            break;
        }
        if len - pos < 9 {
            s.problem(at, "truncated record header: the file was truncated");
            break;
        }
        let opcode = buf[pos];
        let rlen = u64::from_le_bytes(buf[pos + 1..pos + 9].try_into().expect("8 bytes"));
        let avail = (len - pos - 9) as u64;
        if rlen > avail {
            s.problem(
                at,
                format!(
                    "{} record of {rlen} bytes runs past the end of the file ({avail} bytes \
                     left): the file was truncated or damaged",
                    op_name(opcode)
                ),
            );
            break;
        }
        let body = &buf[pos + 9..pos + 9 + rlen as usize];
        let end = pos + 9 + rlen as usize;
        if opcode == op::HEADER && pos != MAGIC.len() {
            s.problem(at, "a second header record");
        } else if opcode != op::HEADER && pos == MAGIC.len() {
            s.problem(at, "the file does not start with a header record");
        }
        match opcode {
            op::ATTACHMENT => match parse_attachment(body, at) {
                Ok(a) if !in_summary => s.attachments.push(a),
                Ok(_) => s.problem(at, "attachment record in the summary section"),
                Err(e) => s.problem(at, format!("attachment record: {e}")),
            },
            op::CHUNK => {
                if in_summary {
                    s.problem(at, "chunk record in the summary section");
                } else {
                    read_chunk(&mut s, body, at);
                }
            }
            op::DATA_END => match mcap::parse_record(opcode, body) {
                Ok(Record::DataEnd(d)) => {
                    if in_summary {
                        s.problem(at, "a second data end record");
                    } else {
                        let calculated = crc32fast::hash(&buf[..pos]);
                        if d.data_section_crc != 0 && d.data_section_crc != calculated {
                            s.problem(
                                at,
                                format!(
                                    "data section CRC mismatch (saved {:08x}, computed \
                                     {calculated:08x}): the data section is damaged",
                                    d.data_section_crc
                                ),
                            );
                        }
                        s.data_end = Some((at, d.data_section_crc));
                        s.summary = Some(SummaryRecs {
                            start: end as u64,
                            ..Default::default()
                        });
                        in_summary = true;
                    }
                }
                Ok(_) => unreachable_record(&mut s, at),
                Err(e) => s.problem(at, format!("data end record: {e}")),
            },
            op::FOOTER => {
                match mcap::parse_record(opcode, body) {
                    Ok(Record::Footer(f)) => {
                        check_footer(&mut s, buf, pos, &f);
                        s.footer = Some(f);
                    }
                    Ok(_) => unreachable_record(&mut s, at),
                    Err(e) => s.problem(at, format!("footer record: {e}")),
                }
                if !in_summary {
                    s.problem(at, "footer without a data end record before it");
                }
                if buf.len() - end >= MAGIC.len() && &buf[end..end + MAGIC.len()] == MAGIC {
                    s.end_magic = true;
                    if end + MAGIC.len() != len {
                        s.problem(
                            (end + MAGIC.len()) as u64,
                            format!("{} bytes after the end magic", len - end - MAGIC.len()),
                        );
                    }
                } else {
                    s.problem(
                        end as u64,
                        "the end magic after the footer is missing or damaged",
                    );
                }
                return s;
            }
            _ => match mcap::parse_record(opcode, body) {
                Ok(rec) => top_record(&mut s, rec, at, in_summary),
                Err(e) => s.problem(at, format!("{} record: {e}", op_name(opcode))),
            },
        }
        pos = end;
    }
    s
}

fn unreachable_record(s: &mut Scan, at: u64) {
    s.problem(at, "record decoded as another type");
}

fn top_record(s: &mut Scan, rec: Record<'_>, at: u64, in_summary: bool) {
    let summary_only = matches!(
        rec,
        Record::ChunkIndex(_)
            | Record::AttachmentIndex(_)
            | Record::Statistics(_)
            | Record::MetadataIndex(_)
            | Record::SummaryOffset(_)
    );
    if summary_only && !in_summary {
        s.problem(at, "summary record in the data section");
        return;
    }
    if in_summary {
        let sum = s.summary.as_mut().expect("in_summary implies a summary");
        match rec {
            Record::Schema { header, data } => sum.schemas.push(SchemaRec {
                id: header.id,
                name: header.name,
                encoding: header.encoding,
                data: data.into_owned(),
            }),
            Record::Channel(c) => sum.channels.push(c),
            Record::Statistics(st) => {
                if sum.statistics.is_some() {
                    s.problem(at, "a second statistics record");
                } else {
                    sum.statistics = Some(st);
                }
            }
            Record::ChunkIndex(i) => sum.chunk_indexes.push(i),
            Record::AttachmentIndex(i) => sum.attachment_indexes.push(i),
            Record::MetadataIndex(i) => sum.metadata_indexes.push(i),
            Record::SummaryOffset(o) => sum.summary_offsets.push(o),
            Record::Metadata(_) | Record::Message { .. } | Record::MessageIndex(_) => {
                s.problem(at, "data record in the summary section")
            }
            _ => s.problem(at, "unexpected record in the summary section"),
        }
        return;
    }
    match rec {
        Record::Header(h) => {
            if s.header.is_none() {
                s.header = Some(h);
            }
        }
        Record::Schema { header, data } => {
            let sc = SchemaRec {
                id: header.id,
                name: header.name,
                encoding: header.encoding,
                data: data.into_owned(),
            };
            add_schema(s, sc, at);
        }
        Record::Channel(c) => add_channel(s, c, at),
        Record::Message { header, data } => add_message(s, header, data.into_owned(), at),
        Record::Metadata(m) => s.metadata.push(m),
        Record::MessageIndex(_) => {}
        _ => s.problem(at, "unexpected record in the data section"),
    }
}

fn add_schema(s: &mut Scan, sc: SchemaRec, at: u64) {
    if sc.id == 0 {
        s.problem(at, "schema with id 0");
        return;
    }
    if let Some(old) = s.schemas.get(&sc.id) {
        if old.name != sc.name || old.encoding != sc.encoding || old.data != sc.data {
            s.problem(at, format!("schema {} redefined differently", sc.id));
        }
        return;
    }
    s.schemas.insert(sc.id, sc.clone());
    s.defs.push(Def::Schema(sc));
}

fn add_channel(s: &mut Scan, c: records::Channel, at: u64) {
    if c.schema_id != 0 && !s.schemas.contains_key(&c.schema_id) {
        s.problem(
            at,
            format!(
                "channel {} ({}) names unknown schema {}",
                c.id, c.topic, c.schema_id
            ),
        );
        return;
    }
    if let Some(old) = s.channels.get(&c.id) {
        if *old != c {
            s.problem(at, format!("channel {} redefined differently", c.id));
        }
        return;
    }
    s.channels.insert(c.id, c.clone());
    s.defs.push(Def::Channel(c));
}

fn add_message(s: &mut Scan, h: records::MessageHeader, data: Vec<u8>, at: u64) {
    if !s.channels.contains_key(&h.channel_id) {
        s.problem(at, format!("message on unknown channel {}", h.channel_id));
        return;
    }
    s.messages.push(Msg {
        channel_id: h.channel_id,
        sequence: h.sequence,
        log_time: h.log_time,
        publish_time: h.publish_time,
        data,
    });
}

fn read_chunk(s: &mut Scan, body: &[u8], at: u64) {
    let (header, data) = match mcap::parse_record(op::CHUNK, body) {
        Ok(Record::Chunk { header, data }) => (header, data),
        Ok(_) => return unreachable_record(s, at),
        Err(e) => {
            s.chunks.push(ChunkRec {
                offset: at,
                compression: String::new(),
                compressed_size: 0,
                uncompressed_size: 0,
                good: false,
            });
            return s.problem(at, format!("chunk record: {e}"));
        }
    };
    let idx = s.chunks.len();
    s.chunks.push(ChunkRec {
        offset: at,
        compression: header.compression.clone(),
        compressed_size: header.compressed_size,
        uncompressed_size: header.uncompressed_size,
        good: false,
    });
    let content = match decompress(&header, &data) {
        Ok(c) => c,
        Err(e) => return s.problem(at, format!("chunk: {e}")),
    };
    if header.uncompressed_crc != 0 {
        let calculated = crc32fast::hash(&content);
        if calculated != header.uncompressed_crc {
            return s.problem(
                at,
                format!(
                    "chunk CRC mismatch (saved {:08x}, computed {calculated:08x}): the chunk \
                     is damaged",
                    header.uncompressed_crc
                ),
            );
        }
    }
    // Parse every record first; a chunk is taken whole or not at all.
    let mut recs = Vec::new();
    let mut p = 0usize;
    while p < content.len() {
        if content.len() - p < 9 {
            return s.problem(
                at,
                format!("chunk: truncated record header at chunk byte {p}"),
            );
        }
        let opcode = content[p];
        let rlen = u64::from_le_bytes(content[p + 1..p + 9].try_into().expect("8 bytes"));
        if rlen > (content.len() - p - 9) as u64 {
            return s.problem(
                at,
                format!("chunk: record at chunk byte {p} runs past the end of the chunk"),
            );
        }
        let body = &content[p + 9..p + 9 + rlen as usize];
        match mcap::parse_record(opcode, body) {
            Ok(r @ (Record::Schema { .. } | Record::Channel(_) | Record::Message { .. })) => {
                recs.push(r)
            }
            Ok(_) => {
                return s.problem(
                    at,
                    format!("chunk: {} record inside a chunk", op_name(opcode)),
                )
            }
            Err(e) => {
                return s.problem(
                    at,
                    format!("chunk: {} record at chunk byte {p}: {e}", op_name(opcode)),
                )
            }
        }
        p += 9 + rlen as usize;
    }
    let before = s.problems.len();
    for r in recs {
        match r {
            Record::Schema { header, data } => add_schema(
                s,
                SchemaRec {
                    id: header.id,
                    name: header.name,
                    encoding: header.encoding,
                    data: data.into_owned(),
                },
                at,
            ),
            Record::Channel(c) => add_channel(s, c, at),
            Record::Message { header, data } => add_message(s, header, data.into_owned(), at),
            _ => {}
        }
    }
    s.chunks[idx].good = s.problems.len() == before;
}

fn decompress(header: &records::ChunkHeader, data: &[u8]) -> Result<Vec<u8>, String> {
    if header.uncompressed_size > MAX_CHUNK {
        return Err(format!(
            "declares {} uncompressed bytes, more than any fdem log chunk",
            header.uncompressed_size
        ));
    }
    let size = header.uncompressed_size as usize;
    match header.compression.as_str() {
        "" => {
            if data.len() != size {
                return Err(format!(
                    "uncompressed chunk of {} bytes declares {size}",
                    data.len()
                ));
            }
            Ok(data.to_vec())
        }
        "zstd" => {
            let dec =
                zstd::stream::read::Decoder::with_buffer(data).map_err(|e| format!("zstd: {e}"))?;
            let mut out = Vec::with_capacity(size.min(data.len().saturating_mul(16)));
            dec.take(size as u64 + 1)
                .read_to_end(&mut out)
                .map_err(|e| format!("zstd decompression failed: {e}"))?;
            if out.len() != size {
                return Err(format!(
                    "decompresses to {} bytes, the header declares {size}",
                    if out.len() > size {
                        "more than".to_string()
                    } else {
                        out.len().to_string()
                    }
                ));
            }
            Ok(out)
        }
        other => Err(format!("unsupported compression `{other}`")),
    }
}

fn check_footer(s: &mut Scan, buf: &[u8], pos: usize, f: &records::Footer) {
    let at = pos as u64;
    let Some(sum) = &s.summary else {
        return;
    };
    let sum_start = sum.start;
    if f.summary_start == 0 {
        s.problem(at, "the footer says the file has no summary section");
        return;
    }
    if f.summary_start != sum_start {
        s.problem(
            at,
            format!(
                "the footer puts the summary at byte {}, it starts at byte {sum_start}",
                f.summary_start
            ),
        );
        return;
    }
    if f.summary_crc != 0 {
        // The CRC covers the summary section and the footer up to its CRC field.
        let end = pos + 1 + 8 + 8 + 8;
        let calculated = crc32fast::hash(&buf[sum_start as usize..end]);
        if calculated != f.summary_crc {
            s.problem(
                at,
                format!(
                    "summary CRC mismatch (saved {:08x}, computed {calculated:08x}): the \
                     summary is damaged",
                    f.summary_crc
                ),
            );
        }
    }
}

fn take_u64(b: &[u8], p: &mut usize) -> Result<u64, String> {
    let v = b
        .get(*p..*p + 8)
        .ok_or("record too short")?
        .try_into()
        .map(u64::from_le_bytes)
        .map_err(|_| "record too short")?;
    *p += 8;
    Ok(v)
}

fn take_string(b: &[u8], p: &mut usize) -> Result<String, String> {
    let n = b
        .get(*p..*p + 4)
        .ok_or("record too short")?
        .try_into()
        .map(u32::from_le_bytes)
        .map_err(|_| "record too short")? as usize;
    *p += 4;
    let bytes = b.get(*p..*p + n).ok_or("string runs past the record")?;
    *p += n;
    String::from_utf8(bytes.to_vec()).map_err(|_| "string is not UTF-8".to_string())
}

fn parse_attachment(b: &[u8], offset: u64) -> Result<AttachmentRec, String> {
    let mut p = 0;
    let log_time = take_u64(b, &mut p)?;
    let create_time = take_u64(b, &mut p)?;
    let name = take_string(b, &mut p)?;
    let media_type = take_string(b, &mut p)?;
    let n = take_u64(b, &mut p)?;
    let data_end = usize::try_from(n)
        .ok()
        .and_then(|n| p.checked_add(n))
        .filter(|&e| e.checked_add(4) == Some(b.len()))
        .ok_or_else(|| format!("data length {n} does not fit the record"))?;
    let data = b[p..data_end].to_vec();
    let saved = u32::from_le_bytes(b[data_end..].try_into().map_err(|_| "record too short")?);
    if saved != 0 {
        let calculated = crc32fast::hash(&b[..data_end]);
        if calculated != saved {
            return Err(format!(
                "`{name}`: CRC mismatch (saved {saved:08x}, computed {calculated:08x})"
            ));
        }
    }
    Ok(AttachmentRec {
        offset,
        log_time,
        create_time,
        name,
        media_type,
        data,
    })
}
