//! The exchange interface (DESIGN §7) and the framing of the external-process protocol
//! `fdem_external` version 1 (`docs/external.md`).
//!
//! **Names and units.** [`VARIABLES`] is the table of the exchanged arrays (name, direction,
//! size, unit), [`DIAGNOSTICS`] the optional scalar outputs. Every participant — in-process,
//! FMU, external process — uses these names.
//!
//! **Framing.** A message is one UTF-8 JSON object on one line ending in `\n` (the *header*),
//! followed by the raw *payload* the header announces: if the header has a key `arrays`, it is
//! a list of `{"name": …, "len": n}` and the payload is those arrays' values as little-endian
//! IEEE-754 f64, concatenated in list order (8 × Σ n bytes, no padding, no separators). A header
//! without `arrays` has no payload. A reader therefore frames every message without knowing
//! what it means. Floats in headers are JSON numbers (shortest round-trip form); a writer may
//! add the exact IEEE-754 bit pattern of a float field `x` as `x_bits` (16 lower-case hex
//! digits of the u64), which a reader uses in preference to `x` — our Rust writer always does,
//! so times cross bit for bit even where a JSON parser is not correctly rounded.
//!
//! Both the client (`fdem_coupler::external`) and the server (`fdem-fluid --serve`) use
//! [`Message`] to read and write.

use crate::Network;
use serde_json::{Map, Value};
use std::io::{self, BufRead, Read, Write};
use std::path::Path;

/// Protocol name: the key of the version number in the `init` message.
pub const PROTOCOL: &str = "fdem_external";
/// Protocol version of this framing and command set.
pub const VERSION: u64 = 1;

pub const APERTURE_START: &str = "aperture_start";
pub const APERTURE_END: &str = "aperture_end";
pub const EDGE_LENGTH: &str = "edge_length";
pub const BROKEN: &str = "broken";
pub const PRESSURE: &str = "pressure";

/// The arrays the solid delivers to the fluid, in the order the coupler sends them.
pub const SOLID_OUTPUTS: [&str; 4] = [APERTURE_START, APERTURE_END, EDGE_LENGTH, BROKEN];
/// The arrays the fluid delivers to the solid.
pub const FLUID_OUTPUTS: [&str; 1] = [PRESSURE];

/// What an exchanged array is indexed by.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Extent {
    /// One value per hydraulic edge (`n_edges`), in network edge order.
    Edges,
    /// One value per hydraulic node (`n_nodes`), in network node order.
    Nodes,
}

/// One row of the DESIGN §7 table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variable {
    pub name: &'static str,
    /// `"solid"` or `"fluid"`.
    pub from: &'static str,
    pub to: &'static str,
    pub extent: Extent,
    /// SI unit, `"-"` for none.
    pub unit: &'static str,
    pub about: &'static str,
}

/// The exchanged arrays (DESIGN §7). `broken` travels as 0.0 / 1.0 in the f64 payload.
pub const VARIABLES: [Variable; 5] = [
    Variable {
        name: APERTURE_START,
        from: "solid",
        to: "fluid",
        extent: Extent::Edges,
        unit: "m",
        about: "aperture at the edge's first node (0 on intact joints)",
    },
    Variable {
        name: APERTURE_END,
        from: "solid",
        to: "fluid",
        extent: Extent::Edges,
        unit: "m",
        about: "aperture at the edge's second node (0 on intact joints)",
    },
    Variable {
        name: EDGE_LENGTH,
        from: "solid",
        to: "fluid",
        extent: Extent::Edges,
        unit: "m",
        about: "current edge length",
    },
    Variable {
        name: BROKEN,
        from: "solid",
        to: "fluid",
        extent: Extent::Edges,
        unit: "-",
        about: "1 if the edge is open to flow (broken joint, preset fracture, well), else 0",
    },
    Variable {
        name: PRESSURE,
        from: "fluid",
        to: "solid",
        extent: Extent::Nodes,
        unit: "Pa",
        about: "fluid pressure at each hydraulic node (gauge, >= 0)",
    },
];

/// An optional scalar output of a participant (DESIGN §7).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Scalar {
    pub name: &'static str,
    pub from: &'static str,
    pub unit: &'static str,
    pub about: &'static str,
}

/// The scalar diagnostics (the `diagnostics` object of an `advance` answer).
pub const DIAGNOSTICS: [Scalar; 5] = [
    Scalar {
        name: "injection_pressure",
        from: "fluid",
        unit: "Pa",
        about: "pressure at the first injection",
    },
    Scalar {
        name: "injected_volume",
        from: "fluid",
        unit: "m2",
        about: "volume injected since the start, per unit thickness",
    },
    Scalar {
        name: "wetted_length",
        from: "fluid",
        unit: "m",
        about: "total length of the wet edges",
    },
    Scalar {
        name: "broken",
        from: "solid",
        unit: "-",
        about: "number of broken joints",
    },
    Scalar {
        name: "kinetic_energy",
        from: "solid",
        unit: "J",
        about: "kinetic energy per unit thickness",
    },
];

/// The row of [`VARIABLES`] called `name`.
pub fn variable(name: &str) -> Option<&'static Variable> {
    VARIABLES.iter().find(|v| v.name == name)
}

/// The length an array must have on a network of `n_nodes` / `n_edges`.
pub fn expected_len(v: &Variable, n_nodes: usize, n_edges: usize) -> usize {
    match v.extent {
        Extent::Edges => n_edges,
        Extent::Nodes => n_nodes,
    }
}

/// Longest header line a reader accepts, bytes (a guard against a stream of garbage).
pub const MAX_HEADER_BYTES: usize = 1 << 24;
/// Most values one message may announce (2^32 f64 = 32 GiB: a guard against garbage).
pub const MAX_VALUES: u64 = 1 << 32;

/// The exact bit pattern of `x` as written in `x_bits` fields: 16 lower-case hex digits.
pub fn bits_hex(x: f64) -> String {
    format!("{:016x}", x.to_bits())
}

/// The float of a `_bits` field (exactly 16 hex digits), or `None`.
pub fn from_bits_hex(s: &str) -> Option<f64> {
    if s.len() != 16 {
        return None;
    }
    u64::from_str_radix(s, 16).ok().map(f64::from_bits)
}

/// Inserts float field `key` into a header: the number (JSON `null` if not finite) and its
/// exact bits as `key_bits`.
pub fn put_f64(map: &mut Map<String, Value>, key: &str, x: f64) {
    let v = serde_json::Number::from_f64(x).map_or(Value::Null, Value::Number);
    map.insert(key.to_string(), v);
    map.insert(format!("{key}_bits"), Value::String(bits_hex(x)));
}

/// Float field `key` of a header object: `key_bits` when present and valid, else the number.
/// `None` if absent or null; `Err` if present but not a number.
pub fn get_f64(map: &Map<String, Value>, key: &str) -> Result<Option<f64>, String> {
    if let Some(b) = map.get(&format!("{key}_bits")) {
        return match b.as_str().and_then(from_bits_hex) {
            Some(x) => Ok(Some(x)),
            None => Err(format!(
                "`{key}_bits` = {b}: must be a string of 16 hex digits (the IEEE-754 bits of {key})"
            )),
        };
    }
    match map.get(key) {
        None | Some(Value::Null) => Ok(None),
        Some(Value::Number(n)) => Ok(n.as_f64()),
        Some(v) => Err(format!("`{key}` = {v}: must be a number")),
    }
}

/// Booleans as payload values: 1.0 for true, 0.0 for false.
pub fn bools_to_f64(b: &[bool]) -> Vec<f64> {
    b.iter().map(|&x| if x { 1.0 } else { 0.0 }).collect()
}

/// Payload values as booleans: each must be exactly 0 or 1 (an error names array and index).
pub fn f64_to_bools(name: &str, v: &[f64]) -> Result<Vec<bool>, String> {
    v.iter()
        .enumerate()
        .map(|(i, &x)| {
            if x == 0.0 {
                Ok(false)
            } else if x == 1.0 {
                Ok(true)
            } else {
                Err(format!("{name}[{i}] = {x}: a flag must be 0 or 1"))
            }
        })
        .collect()
}

/// Writes the network file an external participant reads (`fdem.network.v1`,
/// `docs/network.md`).
pub fn write_network_json(network: &Network, path: &Path) -> crate::Result<()> {
    let text = serde_json::to_string_pretty(&network.to_json())
        .map_err(|e| crate::Error::Other(format!("{}: {e}", path.display())))?;
    std::fs::write(path, text + "\n").map_err(|e| crate::Error::io(path, e))
}

/// One named array of a message's payload.
#[derive(Debug, Clone, PartialEq)]
pub struct Array {
    pub name: String,
    pub values: Vec<f64>,
}

/// A protocol message: the JSON header (without its `arrays` key) and the payload arrays.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Message {
    pub header: Map<String, Value>,
    pub arrays: Vec<Array>,
}

impl Message {
    /// A message from a JSON object (anything else gives an empty header). An `arrays` key in
    /// it is dropped: [`Message::encode`] writes it from [`Message::arrays`].
    pub fn new(header: Value) -> Message {
        let mut header = match header {
            Value::Object(m) => m,
            _ => Map::new(),
        };
        header.remove("arrays");
        Message {
            header,
            arrays: vec![],
        }
    }

    /// `{"cmd": cmd}`.
    pub fn command(cmd: &str) -> Message {
        Message::new(serde_json::json!({ "cmd": cmd }))
    }

    /// `{"ok": true}`.
    pub fn ok() -> Message {
        Message::new(serde_json::json!({ "ok": true }))
    }

    /// `{"ok": false, "error": message}`.
    pub fn error(message: impl Into<String>) -> Message {
        Message::new(serde_json::json!({ "ok": false, "error": message.into() }))
    }

    /// Adds a payload array.
    pub fn with_array(mut self, name: &str, values: Vec<f64>) -> Message {
        self.arrays.push(Array {
            name: name.to_string(),
            values,
        });
        self
    }

    /// Sets header field `key`.
    pub fn with(mut self, key: &str, value: impl Into<Value>) -> Message {
        self.header.insert(key.to_string(), value.into());
        self
    }

    /// Sets float header field `key` and its exact `key_bits`.
    pub fn with_f64(mut self, key: &str, x: f64) -> Message {
        put_f64(&mut self.header, key, x);
        self
    }

    /// The `cmd` field.
    pub fn cmd(&self) -> Option<&str> {
        self.header.get("cmd").and_then(Value::as_str)
    }

    /// A string field.
    pub fn str(&self, key: &str) -> Option<&str> {
        self.header.get(key).and_then(Value::as_str)
    }

    /// A non-negative integer field.
    pub fn u64(&self, key: &str) -> Option<u64> {
        self.header.get(key).and_then(Value::as_u64)
    }

    /// A float field, exact through `key_bits` (see [`get_f64`]).
    pub fn f64(&self, key: &str) -> Result<Option<f64>, String> {
        get_f64(&self.header, key)
    }

    /// The payload array called `name`.
    pub fn array(&self, name: &str) -> Option<&[f64]> {
        self.arrays
            .iter()
            .find(|a| a.name == name)
            .map(|a| a.values.as_slice())
    }

    /// The message as bytes: header line, then payload.
    pub fn encode(&self) -> Vec<u8> {
        let mut header = self.header.clone();
        if !self.arrays.is_empty() {
            let list: Vec<Value> = self
                .arrays
                .iter()
                .map(|a| serde_json::json!({ "name": a.name, "len": a.values.len() }))
                .collect();
            header.insert("arrays".into(), Value::Array(list));
        }
        let mut out = serde_json::to_vec(&Value::Object(header)).unwrap_or_default();
        out.push(b'\n');
        let n: usize = self.arrays.iter().map(|a| a.values.len()).sum();
        out.reserve(8 * n);
        for a in &self.arrays {
            for x in &a.values {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
        out
    }

    /// Writes the message and flushes.
    pub fn write_to(&self, w: &mut impl Write) -> io::Result<()> {
        w.write_all(&self.encode())?;
        w.flush()
    }

    /// Reads one message. `Ok(None)` at a clean end of stream (no byte of a new message);
    /// `InvalidData` for a header that is not a JSON object or announces a malformed `arrays`
    /// list; `UnexpectedEof` when the stream ends inside a message. Errors say what was read.
    pub fn read_from(r: &mut impl BufRead) -> io::Result<Option<Message>> {
        let mut line = Vec::new();
        let n = (&mut *r)
            .take(MAX_HEADER_BYTES as u64 + 1)
            .read_until(b'\n', &mut line)?;
        if n == 0 {
            return Ok(None);
        }
        if line.last() != Some(&b'\n') {
            if line.len() > MAX_HEADER_BYTES {
                return Err(bad(format!(
                    "no end of line within {MAX_HEADER_BYTES} bytes (starts {})",
                    excerpt(&line)
                )));
            }
            return Err(io::Error::new(
                io::ErrorKind::UnexpectedEof,
                format!("the stream ended inside a header line: {}", excerpt(&line)),
            ));
        }
        let text = std::str::from_utf8(&line)
            .map_err(|_| bad(format!("header is not UTF-8: {}", excerpt(&line))))?;
        let header: Value = serde_json::from_str(text)
            .map_err(|e| bad(format!("header is not JSON ({e}): {}", excerpt(&line))))?;
        let Value::Object(mut header) = header else {
            return Err(bad(format!(
                "header is not a JSON object: {}",
                excerpt(&line)
            )));
        };
        let mut specs = Vec::new();
        match header.remove("arrays") {
            None | Some(Value::Null) => {}
            Some(Value::Array(list)) => {
                let mut total = 0u64;
                for item in &list {
                    let name = item.get("name").and_then(Value::as_str);
                    let len = item.get("len").and_then(Value::as_u64);
                    match (name, len) {
                        (Some(name), Some(len)) => {
                            total = total.saturating_add(len);
                            specs.push((name.to_string(), len));
                        }
                        _ => {
                            return Err(bad(format!(
                                "`arrays` entry {item}: each must be {{\"name\": string, \"len\": integer ≥ 0}}"
                            )))
                        }
                    }
                }
                if total > MAX_VALUES {
                    return Err(bad(format!(
                        "`arrays` announces {total} values (more than {MAX_VALUES})"
                    )));
                }
            }
            Some(v) => {
                return Err(bad(format!(
                    "`arrays` = {v}: must be a list of {{\"name\", \"len\"}}"
                )))
            }
        }
        let mut arrays = Vec::with_capacity(specs.len());
        for (name, len) in specs {
            let values = read_values(r, len).map_err(|e| {
                if e.kind() == io::ErrorKind::UnexpectedEof {
                    io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        format!("the stream ended inside the payload of `{name}` ({len} values announced): {e}"),
                    )
                } else {
                    e
                }
            })?;
            arrays.push(Array { name, values });
        }
        Ok(Some(Message { header, arrays }))
    }
}

/// Reads `len` little-endian f64 without trusting `len` for the allocation up front.
fn read_values(r: &mut impl Read, len: u64) -> io::Result<Vec<f64>> {
    const CHUNK: u64 = 1 << 16;
    let mut values = Vec::with_capacity(len.min(CHUNK) as usize);
    let mut buf = vec![0u8; (8 * len.min(CHUNK)) as usize];
    let mut left = len;
    while left > 0 {
        let k = left.min(CHUNK) as usize;
        let bytes = &mut buf[..8 * k];
        let mut got = 0;
        while got < bytes.len() {
            match r.read(&mut bytes[got..]) {
                Ok(0) => {
                    return Err(io::Error::new(
                        io::ErrorKind::UnexpectedEof,
                        format!(
                            "got {} of {} bytes",
                            8 * (len - left) as usize + got,
                            8 * len
                        ),
                    ))
                }
                Ok(n) => got += n,
                Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
                Err(e) => return Err(e),
            }
        }
        values.extend(
            bytes
                .chunks_exact(8)
                .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8]))),
        );
        left -= k as u64;
    }
    Ok(values)
}

fn bad(msg: String) -> io::Error {
    io::Error::new(io::ErrorKind::InvalidData, msg)
}

/// The first bytes of a line, quoted, for an error message.
fn excerpt(line: &[u8]) -> String {
    const N: usize = 120;
    let text = String::from_utf8_lossy(&line[..line.len().min(N)]);
    let text = text.trim_end_matches(['\n', '\r']);
    let more = if line.len() > N { "…" } else { "" };
    format!("{text:?}{more}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_with_payload_and_exact_floats() {
        let t = 0.1 + 0.2; // 17 significant digits
        let m = Message::command("set")
            .with_f64("t0", t)
            .with("window", 3u64)
            .with_array("a", vec![1.5, -0.0, f64::MIN_POSITIVE, f64::NAN])
            .with_array("b", vec![])
            .with_array("c", vec![2.0]);
        let bytes = m.encode();
        let line_end = bytes.iter().position(|&b| b == b'\n').unwrap();
        assert_eq!(bytes.len(), line_end + 1 + 8 * 5);
        let mut r = io::Cursor::new(bytes);
        let back = Message::read_from(&mut r).unwrap().unwrap();
        assert_eq!(back.cmd(), Some("set"));
        assert_eq!(back.u64("window"), Some(3));
        assert_eq!(back.f64("t0").unwrap().unwrap().to_bits(), t.to_bits());
        let a = back.array("a").unwrap();
        assert_eq!(a[0], 1.5);
        assert!(a[1] == 0.0 && a[1].is_sign_negative());
        assert!(a[3].is_nan());
        assert_eq!(back.array("b").unwrap().len(), 0);
        assert_eq!(back.array("c").unwrap(), &[2.0]);
        assert!(Message::read_from(&mut r).unwrap().is_none());
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        for (input, want) in [
            (&b"hello\n"[..], "not JSON"),
            (&b"[1,2]\n"[..], "not a JSON object"),
            (&b"{\"arrays\":[{\"name\":\"x\"}]}\n"[..], "each must be"),
            (
                &b"{\"arrays\":[{\"name\":\"x\",\"len\":2}]}\n12345678"[..],
                "payload",
            ),
            (&b"{\"ok\":true"[..], "inside a header"),
            (
                &b"{\"arrays\":[{\"name\":\"x\",\"len\":18446744073709551615}]}\n"[..],
                "more than",
            ),
            (&b"{\"t_bits\":\"xyz\"}\n"[..], ""),
        ] {
            let r = Message::read_from(&mut io::Cursor::new(input));
            match r {
                Err(e) => assert!(e.to_string().contains(want), "{e}"),
                Ok(m) => {
                    let m = m.unwrap();
                    assert!(m.f64("t").is_err());
                }
            }
        }
    }

    #[test]
    fn flags() {
        assert_eq!(bools_to_f64(&[true, false]), vec![1.0, 0.0]);
        assert_eq!(f64_to_bools("b", &[1.0, 0.0]).unwrap(), vec![true, false]);
        assert!(f64_to_bools("b", &[0.5])
            .unwrap_err()
            .contains("b[0] = 0.5"));
    }

    #[test]
    fn table_matches_the_lists() {
        for n in SOLID_OUTPUTS {
            assert_eq!(variable(n).unwrap().from, "solid");
        }
        assert_eq!(variable(PRESSURE).unwrap().extent, Extent::Nodes);
        assert_eq!(expected_len(variable(BROKEN).unwrap(), 3, 7), 7);
    }
}
