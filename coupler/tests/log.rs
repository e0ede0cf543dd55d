//! The MCAP coupling log: encoding, writer/reader round trip, determinism, doctor and recover
//! on truncated and damaged files.

use fdem_coupler::log::{
    doctor, encode_field, file_descriptor_set, info, recover, Diagnostics, Event, EventKind,
    FieldArray, LogReader, LogWriter, Residual, Timing, Topic, WriterOptions,
};
use prost::Message;
use std::path::{Path, PathBuf};

/// xorshift64*: deterministic test data without a dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// A finite double of any sign and a wide exponent range (never NaN or infinite).
    fn any_finite(&mut self) -> f64 {
        loop {
            let v = f64::from_bits(self.next());
            if v.is_finite() {
                return v;
            }
        }
    }
}

fn dir(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("log-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Writes a fresh file (removing it first: overwriting in place makes ext4 flush on close).
fn put(path: &Path, bytes: &[u8]) {
    let _ = std::fs::remove_file(path);
    std::fs::write(path, bytes).unwrap();
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

const N_EDGES: usize = 300;
const N_NODES: usize = 200;
const SCENE: &[u8] = b"[scene]\nname = \"log test\"\n";
const NETWORK: &[u8] = b"{\"format\":\"fdem.network.v1\",\"n_nodes\":200,\"n_edges\":300}";

/// The arrays delivered in window `w` (iteration `it`).
fn window_data(w: u64, it: u32) -> [Vec<f64>; 5] {
    let mut r = Rng(0x9E37_79B9_7F4A_7C15 ^ (w * 1000 + u64::from(it) + 1));
    let broken_upto = (w as usize * 7).min(N_EDGES);
    let mut a0 = vec![0.0; N_EDGES];
    let mut a1 = vec![0.0; N_EDGES];
    for e in 0..broken_upto {
        a0[e] = 1e-5 * r.unit();
        a1[e] = if e % 5 == 0 { -0.0 } else { 1e-5 * r.unit() };
    }
    let len: Vec<f64> = (0..N_EDGES).map(|e| 0.01 + 1e-4 * e as f64).collect();
    let broken: Vec<f64> = (0..N_EDGES)
        .map(|e| if e < broken_upto { 1.0 } else { 0.0 })
        .collect();
    let p: Vec<f64> = (0..N_NODES).map(|_| 1e6 * r.unit() - 1e5).collect();
    [a0, a1, len, broken, p]
}

fn times(w: u64) -> (f64, f64) {
    (w as f64 * 1e-4, (w + 1) as f64 * 1e-4)
}

fn opts(timing: bool) -> WriterOptions {
    WriterOptions {
        timing,
        compression_level: 1,
        metadata: vec![
            ("scheme".into(), "implicit".into()),
            ("sync_steps".into(), "10".into()),
            ("n_nodes".into(), N_NODES.to_string()),
            ("n_edges".into(), N_EDGES.to_string()),
        ],
    }
}

/// Iterations of window `w`: implicit windows iterate (1 to 3 times).
fn iterations(w: u64) -> u32 {
    1 + (w % 3) as u32
}

/// Writes windows 0..n; returns the bytes written after each `end_window`.
fn write_log(path: &Path, n: u64, timing: bool) -> Vec<u64> {
    write_log_full(path, n, timing).1
}

/// Also returns the bytes written by `create` (magic to the channel definitions).
fn write_log_full(path: &Path, n: u64, timing: bool) -> (u64, Vec<u64>) {
    let mut log = LogWriter::create(path, opts(timing), SCENE, NETWORK).unwrap();
    let start = log.bytes_written();
    let mut ends = Vec::new();
    for w in 0..n {
        let (t0, t1) = times(w);
        for it in 0..iterations(w) {
            let kind = if it == 0 {
                EventKind::Checkpoint
            } else {
                EventKind::Iteration
            };
            log.event(&Event {
                window: w,
                iteration: it,
                t0,
                t1,
                kind,
                detail: String::new(),
            })
            .unwrap();
            let d = window_data(w, it);
            for (topic, v) in Topic::ALL.into_iter().zip(&d) {
                if topic == Topic::Broken {
                    let b: Vec<bool> = v.iter().map(|&x| x == 1.0).collect();
                    log.broken(w, it, t0, t1, &b).unwrap();
                } else {
                    log.field(topic, w, it, t0, t1, v).unwrap();
                }
            }
            log.residual(&Residual {
                window: w,
                iteration: it,
                pressure_rel: 10f64.powi(-(it as i32) - 2),
                aperture_rel: if it == 0 { f64::NAN } else { 1e-3 },
            })
            .unwrap();
        }
        log.event(&Event {
            window: w,
            iteration: iterations(w) - 1,
            t0,
            t1,
            kind: EventKind::Accept,
            detail: "converged".into(),
        })
        .unwrap();
        log.diagnostics(&Diagnostics {
            window: w,
            t1,
            broken: Some(w * 7),
            injection_pressure: Some(1e6 + w as f64),
            injected_volume: None,
            wetted_length: Some(0.01 * w as f64),
            kinetic_energy: Some(f64::NAN),
        })
        .unwrap();
        log.timing(&Timing {
            window: w,
            solid_s: 0.5,
            fluid_s: 0.25,
            exchange_s: 0.01,
            logging_s: 0.001,
        })
        .unwrap();
        log.end_window().unwrap();
        ends.push(log.bytes_written());
    }
    log.finish().unwrap();
    (start, ends)
}

#[test]
fn sparse_encoding_round_trips_bit_exact() {
    let mut r = Rng(42);
    for &(n, density) in &[
        (0usize, 0.0),
        (1, 0.0),
        (1, 1.0),
        (1000, 0.0),
        (1000, 0.01),
        (1000, 0.3),
        (1000, 0.49),
        (1000, 0.51),
        (1000, 1.0),
    ] {
        let mut v: Vec<f64> = (0..n)
            .map(|_| {
                if r.unit() < density {
                    r.any_finite()
                } else {
                    0.0
                }
            })
            .collect();
        // -0.0 is kept by the sparse encoding (only +0.0 is left out).
        if n > 3 {
            v[3] = -0.0;
        }
        let nnz = v.iter().filter(|x| x.to_bits() != 0).count();
        let fa = encode_field(7, 2, 0.5, 0.75, &v);
        assert_eq!(fa.size, n as u64);
        assert_eq!(fa.is_sparse(), 2 * nnz < n, "n {n} nnz {nnz}");
        if fa.is_sparse() {
            assert_eq!(fa.indices.len(), nnz);
        } else {
            assert!(fa.indices.is_empty());
            assert_eq!(fa.values.len(), n);
        }
        // Through the protobuf bytes and back.
        let bytes = fa.encode_to_vec();
        let back = FieldArray::decode(bytes.as_slice()).unwrap();
        assert_eq!(
            (back.window, back.iteration, back.t0, back.t1),
            (7, 2, 0.5, 0.75)
        );
        assert_eq!(
            bits(&back.to_dense().unwrap()),
            bits(&v),
            "n {n} density {density}"
        );
    }
    // Exactly half non-zero is stored dense, fewer is sparse.
    assert!(!encode_field(0, 0, 0.0, 0.0, &[1.0, 0.0]).is_sparse());
    assert!(encode_field(0, 0, 0.0, 0.0, &[1.0, 0.0, 0.0]).is_sparse());
    assert!(encode_field(0, 0, 0.0, 0.0, &[-0.0, -0.0, 0.0])
        .indices
        .is_empty());
    // An all-zero array is stored with no values at all.
    let z = encode_field(0, 0, 0.0, 0.0, &[0.0; 64]);
    assert!(z.values.is_empty() && z.indices.is_empty() && z.is_sparse());
    assert_eq!(z.to_dense().unwrap(), vec![0.0; 64]);
}

#[test]
fn to_dense_rejects_inconsistent_arrays() {
    let base = FieldArray {
        window: 0,
        iteration: 0,
        t0: 0.0,
        t1: 1.0,
        size: 4,
        indices: vec![1, 3],
        values: vec![2.0, 3.0],
    };
    assert_eq!(base.to_dense().unwrap(), vec![0.0, 2.0, 0.0, 3.0]);
    let bad = [
        FieldArray {
            indices: vec![1, 4],
            ..base.clone()
        },
        FieldArray {
            indices: vec![3, 1],
            ..base.clone()
        },
        FieldArray {
            indices: vec![1, 1],
            ..base.clone()
        },
        FieldArray {
            values: vec![2.0],
            ..base.clone()
        },
        FieldArray {
            indices: vec![],
            values: vec![1.0, 2.0, 3.0],
            ..base.clone()
        },
        FieldArray {
            size: 1,
            ..base.clone()
        },
    ];
    for b in bad {
        let e = b.to_dense().unwrap_err().to_string();
        assert!(e.contains("fdem.v1.FieldArray"), "{e}");
    }
}

#[test]
fn descriptor_set_describes_field_array() {
    let set = prost_types::FileDescriptorSet::decode(file_descriptor_set().as_slice()).unwrap();
    let file = &set.file[0];
    assert_eq!(file.package(), "fdem.v1");
    assert_eq!(file.syntax(), "proto3");
    let m = &file.message_type[0];
    assert_eq!(m.name(), "FieldArray");
    let fields: Vec<(&str, i32, bool)> = m
        .field
        .iter()
        .map(|f| {
            (
                f.name(),
                f.number(),
                f.options.as_ref().is_some_and(|o| o.packed()),
            )
        })
        .collect();
    assert_eq!(
        fields,
        vec![
            ("window", 1, false),
            ("iteration", 2, false),
            ("t0", 3, false),
            ("t1", 4, false),
            ("size", 5, false),
            ("indices", 6, true),
            ("values", 7, true),
        ]
    );
}

#[test]
fn twenty_windows_read_back_identical() {
    let d = dir("roundtrip");
    let path = d.join("run.mcap");
    write_log(&path, 20, true);
    let r = LogReader::open(&path).unwrap();
    let ws = r.windows();
    assert_eq!(ws.len(), 20);
    for (w, win) in ws.iter().enumerate() {
        let w = w as u64;
        assert_eq!(win.index, w);
        assert_eq!((win.t0, win.t1), times(w));
        assert!(win.complete);
        assert_eq!(win.iterations, iterations(w));
        let last = window_data(w, iterations(w) - 1);
        for (topic, v) in Topic::ALL.into_iter().zip(&last) {
            assert_eq!(bits(&win.fields[&topic]), bits(v), "window {w} {topic:?}");
        }
        for it in 0..iterations(w) {
            let d = window_data(w, it);
            let got = r.field(Topic::ApertureEnd, w, it).unwrap();
            assert_eq!(bits(&got), bits(&d[1]));
        }
        let kinds: Vec<EventKind> = win.events.iter().map(|e| e.kind).collect();
        assert_eq!(kinds.first(), Some(&EventKind::Checkpoint));
        assert_eq!(
            &kinds[kinds.len() - 2..],
            &[EventKind::Accept, EventKind::Window]
        );
        assert_eq!(win.residuals.len(), iterations(w) as usize);
        assert!(win.residuals[0].aperture_rel.is_nan());
        let diag = win.diagnostics.as_ref().unwrap();
        assert_eq!(diag.broken, Some(w * 7));
        assert_eq!(diag.injected_volume, None);
        assert_eq!(diag.kinetic_energy, None); // NaN is written as null
        assert_eq!(win.timing.as_ref().unwrap().solid_s, 0.5);
    }
    assert_eq!(r.attachment("scene.toml").unwrap(), SCENE);
    assert_eq!(r.attachment("network.json").unwrap(), NETWORK);
    let meta = r.metadata();
    assert_eq!(meta["scheme"], "implicit");
    assert_eq!(meta["n_edges"], "300");
    assert_eq!(meta["timing"], "true");
    assert_eq!(meta["compression_level"], "1");
    assert!(meta.contains_key("version"));

    let rep = doctor(&path).unwrap();
    assert!(rep.ok, "{:?}", rep.problems);
    assert!(rep.warnings.is_empty(), "{:?}", rep.warnings);
    assert_eq!(rep.complete_windows, 20);
    assert!(rep.summary);

    let i = info(&path).unwrap();
    assert_eq!(i["windows"], 20);
    assert_eq!(i["compression"], "zstd");
    assert_eq!(i["summary"], true);
    // One chunk for the channel definitions, then one per window.
    assert_eq!(i["chunks"], 21);
    let topics = i["topics"].as_array().unwrap();
    let count = |t: &str| {
        topics
            .iter()
            .find(|x| x["topic"] == t)
            .map(|x| x["messages"].as_u64().unwrap())
    };
    let iters: u64 = (0..20).map(|w| iterations(w) as u64).sum();
    assert_eq!(count("/fluid/pressure"), Some(iters));
    assert_eq!(count("/solid/broken"), Some(iters));
    assert_eq!(count("/coupling/residual"), Some(iters));
    assert_eq!(count("/coupling/diagnostics"), Some(20));
    assert_eq!(count("/timing"), Some(20));
    // checkpoint/iteration per iteration, accept, window marker.
    assert_eq!(count("/coupling/event"), Some(iters + 40));
    let schema = |t: &str| topics.iter().find(|x| x["topic"] == t).unwrap()["schema"].clone();
    assert_eq!(schema("/solid/aperture_start"), "fdem.v1.FieldArray");
    assert_eq!(schema("/coupling/event"), "fdem.v1.Event");
    assert_eq!(i["first_time_ns"], 100_000);
    assert_eq!(i["last_time_ns"], 2_000_000);
    assert_eq!(i["attachments"][0]["name"], "scene.toml");
    assert_eq!(i["attachments"][0]["size"], SCENE.len());
    assert_eq!(i["metadata"]["fdem"]["sync_steps"], "10");
}

#[test]
fn identical_runs_write_identical_bytes() {
    let d = dir("determinism");
    write_log(&d.join("a.mcap"), 6, false);
    write_log(&d.join("b.mcap"), 6, false);
    let a = std::fs::read(d.join("a.mcap")).unwrap();
    let b = std::fs::read(d.join("b.mcap")).unwrap();
    assert_eq!(a, b);
    // With timing off there is no /timing topic at all.
    let r = LogReader::open(&d.join("a.mcap")).unwrap();
    assert!(!r.message_counts().contains_key("/timing"));
    assert!(r.windows().iter().all(|w| w.timing.is_none()));
    assert!(doctor(&d.join("a.mcap")).unwrap().ok);
}

#[test]
fn writer_rejects_misuse() {
    let d = dir("misuse");
    let path = d.join("run.mcap");
    let mut bad_opts = opts(false);
    bad_opts.metadata.push(("version".into(), "9".into()));
    let e = LogWriter::create(&path, bad_opts, SCENE, NETWORK)
        .err()
        .unwrap();
    assert!(e.to_string().contains("version"), "{e}");

    let mut log = LogWriter::create(&path, opts(false), SCENE, NETWORK).unwrap();
    let v = vec![1.0; 4];
    // Windows start at 0 and come in order.
    let e = log.field(Topic::Pressure, 1, 0, 0.0, 1.0, &v).unwrap_err();
    assert!(e.to_string().contains("out of order"), "{e}");
    assert!(log.end_window().is_err());
    assert!(log
        .residual(&Residual {
            window: 0,
            iteration: 0,
            pressure_rel: 0.0,
            aperture_rel: 0.0
        })
        .is_err());
    log.field(Topic::Pressure, 0, 0, 0.0, 1.0, &v).unwrap();
    // Another t1 for the open window, and another window while it is open.
    assert!(log.field(Topic::Pressure, 0, 0, 0.0, 2.0, &v).is_err());
    assert!(log.field(Topic::Pressure, 1, 0, 1.0, 2.0, &v).is_err());
    let e = log
        .event(&Event {
            window: 0,
            iteration: 0,
            t0: 0.0,
            t1: 1.0,
            kind: EventKind::Window,
            detail: String::new(),
        })
        .unwrap_err();
    assert!(e.to_string().contains("end_window"), "{e}");
    log.end_window().unwrap();
    assert!(log.field(Topic::Pressure, 0, 0, 0.0, 1.0, &v).is_err());
    // Negative or non-finite times cannot be log times.
    assert!(log.field(Topic::Pressure, 1, 0, -1.0, -0.5, &v).is_err());
    assert!(log.field(Topic::Pressure, 1, 0, 1.0, f64::NAN, &v).is_err());
    log.finish().unwrap();
    assert_eq!(LogReader::open(&path).unwrap().windows().len(), 1);
}

#[test]
fn dropped_writer_leaves_a_valid_log() {
    let d = dir("drop");
    let path = d.join("run.mcap");
    let len = [1.0; 3];
    {
        let mut o = opts(false);
        o.metadata.retain(|(k, _)| !k.starts_with("n_"));
        o.metadata.push(("n_edges".into(), "3".into()));
        o.metadata.push(("n_nodes".into(), "2".into()));
        let mut log = LogWriter::create(&path, o, SCENE, NETWORK).unwrap();
        // Windows 0 and 2 have pressure and edge lengths, window 1 only edge lengths, and
        // window 3 (it diverges) only the pressure; no window has the apertures or flags.
        for w in 0..4u64 {
            let (t0, t1) = (w as f64, w as f64 + 1.0);
            if w != 3 {
                log.field(Topic::EdgeLength, w, 0, t0, t1, &len).unwrap();
            }
            if w != 1 {
                log.field(Topic::Pressure, w, 0, t0, t1, &[w as f64, 2.0])
                    .unwrap();
            }
            if w < 3 {
                log.end_window().unwrap();
            }
        }
        log.event(&Event {
            window: 3,
            iteration: 0,
            t0: 3.0,
            t1: 4.0,
            kind: EventKind::Diverged,
            detail: "pressure is NaN".into(),
        })
        .unwrap();
        // dropped on an error path: the open window is closed and the summary written
    }
    let r = LogReader::open(&path).unwrap();
    let ws = r.windows();
    assert_eq!(ws.len(), 4);
    assert!(ws[3].complete);
    assert_eq!(ws[3].fields[&Topic::Pressure], vec![3.0, 2.0]);
    assert_eq!(ws[3].events.last().unwrap().kind, EventKind::Window);
    let rep = doctor(&path).unwrap();
    // A window without an array topic of the run is a problem, unless it diverged; a topic
    // no window has (not exchanged in this run) only warns.
    assert!(!rep.ok);
    assert_eq!(rep.problems.len(), 1, "{:?}", rep.problems);
    assert!(
        rep.problems[0].contains("window 1 has no /fluid/pressure"),
        "{:?}",
        rep.problems
    );
    assert!(
        rep.warnings
            .iter()
            .any(|p| p.contains("window 3 has no /solid/edge_length")),
        "{:?}",
        rep.warnings
    );
    assert!(
        rep.warnings
            .iter()
            .any(|p| p.contains("/solid/aperture_start: no window has it")),
        "{:?}",
        rep.warnings
    );
}

#[test]
fn truncated_logs_are_detected_and_recovered() {
    let d = dir("truncate");
    let path = d.join("run.mcap");
    let ends = write_log(&path, 20, false);
    let full = std::fs::read(&path).unwrap();
    // The log written with only the first k windows: what recovery must reproduce exactly.
    let reference: Vec<Vec<u8>> = (0..=20)
        .map(|k| {
            let p = d.join(format!("ref{k}.mcap"));
            write_log(&p, k, false);
            std::fs::read(&p).unwrap()
        })
        .collect();
    assert_eq!(reference[20], full);

    // Recovering an intact log rewrites it byte for byte.
    let rep = recover(&path, &d.join("same.mcap")).unwrap();
    assert_eq!(rep.windows_kept, 20);
    assert!(rep.input_problems.is_empty());
    assert_eq!(std::fs::read(d.join("same.mcap")).unwrap(), full);

    // Cut offsets: a sweep over the file plus every chunk boundary ± 2 bytes, and the very
    // start (inside the magic, header and attachments).
    let mut cuts: Vec<usize> = (0..400).collect();
    cuts.extend((0..full.len()).step_by(full.len() / 150));
    for &e in &ends {
        let e = e as usize;
        cuts.extend([e - 2, e - 1, e, e + 1, e + 2]);
    }
    cuts.push(full.len() - 1);
    cuts.sort_unstable();
    cuts.dedup();
    let cut_path = d.join("cut.mcap");
    let out = d.join("recovered.mcap");
    let mut windows_recovered = 0;
    for &c in &cuts {
        put(&cut_path, &full[..c]);
        let _ = std::fs::remove_file(&out);
        let expect = ends.iter().filter(|&&e| e as usize <= c).count() as u64;
        let rep = doctor(&cut_path).unwrap();
        assert!(!rep.ok && !rep.problems.is_empty(), "cut at {c}");
        assert_eq!(rep.complete_windows, expect, "cut at {c}");
        let rr = recover(&cut_path, &out).unwrap();
        assert_eq!(rr.windows_kept, expect, "cut at {c}");
        assert!(!rr.input_problems.is_empty());
        let rd = doctor(&out).unwrap();
        assert!(rd.ok, "cut at {c}: {:?}", rd.problems);
        assert_eq!(rd.complete_windows, expect);
        let recovered = std::fs::read(&out).unwrap();
        if expect > 0 {
            assert_eq!(recovered, reference[expect as usize], "cut at {c}");
        }
        windows_recovered += expect;
        if expect > 0 {
            let r = LogReader::open(&out).unwrap();
            assert_eq!(r.windows().len() as u64, expect);
            assert_eq!(r.attachment("scene.toml").unwrap(), SCENE);
        }
    }

    // The summary section cut off (the file ends after the data end record).
    let data_end = full.len() - summary_len(&full);
    put(&cut_path, &full[..data_end]);
    let rep = doctor(&cut_path).unwrap();
    assert!(!rep.ok);
    assert!(!rep.summary);
    assert_eq!(rep.complete_windows, 20);
    let rr = recover(&cut_path, &out).unwrap();
    assert_eq!(rr.windows_kept, 20);
    assert_eq!(std::fs::read(&out).unwrap(), full);
    // The figures of docs/reliability.md (cargo test --test log -- --nocapture).
    println!(
        "truncation: {} cut offsets of a {}-byte, 20-window log: every cut detected, every \
         complete window before it recovered ({windows_recovered} windows in all), each \
         recovered log byte-identical to the log written with only those windows; summary \
         cut off: 20 of 20 windows recovered, byte-identical",
        cuts.len(),
        full.len()
    );

    // A footer that says there is no summary.
    let mut no_summary = full[..data_end].to_vec();
    no_summary.push(0x02);
    no_summary.extend(20u64.to_le_bytes());
    no_summary.extend([0u8; 20]);
    no_summary.extend(b"\x89MCAP0\r\n");
    put(&cut_path, &no_summary);
    let rep = doctor(&cut_path).unwrap();
    assert!(!rep.ok);
    assert!(
        rep.problems.iter().any(|p| p.contains("no summary")),
        "{:?}",
        rep.problems
    );
}

/// Length of the summary section + footer + magic: everything after the data end record.
fn summary_len(full: &[u8]) -> usize {
    // Walk the records: opcode, u64 length, body.
    let mut p = 8;
    while p < full.len() {
        let op = full[p];
        let len = u64::from_le_bytes(full[p + 1..p + 9].try_into().unwrap()) as usize;
        p += 9 + len;
        if op == 0x0f {
            return full.len() - p;
        }
    }
    panic!("no data end record");
}

#[test]
fn flipped_byte_in_a_chunk_is_detected() {
    let d = dir("flip");
    let path = d.join("run.mcap");
    let ends = write_log(&path, 10, false);
    let full = std::fs::read(&path).unwrap();
    // Flip a byte in the middle of window 5's chunk (its compressed data).
    let (start, end) = (ends[4] as usize, ends[5] as usize);
    for at in [(start + end) / 2, end - 3] {
        let mut bad = full.clone();
        bad[at] ^= 0x10;
        let p = d.join("bad.mcap");
        put(&p, &bad);
        let rep = doctor(&p).unwrap();
        assert!(!rep.ok);
        assert!(
            rep.problems
                .iter()
                .any(|x| x.starts_with(&format!("byte {start}: chunk"))),
            "{:?}",
            rep.problems
        );
        assert_eq!(rep.bad_chunks, 1);
        if at == (start + end) / 2 {
            // This flip decompresses (zstd frames carry no checksum): the chunk CRC catches it.
            assert!(
                rep.problems[0].contains("chunk CRC mismatch"),
                "{:?}",
                rep.problems
            );
        }
        assert!(rep.problems.iter().any(|x| x.contains("data section CRC")));
        assert_eq!(rep.complete_windows, 5);
        // The windows after the bad chunk are still readable, but not contiguous.
        assert_eq!(rep.windows_seen, 9);
        let rr = recover(&p, &d.join("rec.mcap")).unwrap();
        assert_eq!(rr.windows_kept, 5);
        assert!(doctor(&d.join("rec.mcap")).unwrap().ok);
        assert!(LogReader::open(&p).is_err());
    }
}

#[test]
fn every_single_byte_flip_is_detected_and_survived() {
    let d = dir("flip-all");
    let path = d.join("run.mcap");
    let (start, ends) = write_log_full(&path, 3, false);
    let full = std::fs::read(&path).unwrap();
    let p = d.join("bad.mcap");
    let out = d.join("rec.mcap");
    // Every byte of the head (magic, header, attachments, metadata, channel chunk) and of the
    // tail (data end, summary, footer, magic); every 7th byte of the window chunks.
    let head = start as usize;
    let tail = ends[2] as usize;
    let offsets = (0..head)
        .chain((head..tail).step_by(7))
        .chain(tail..full.len());
    // Flips, windows kept in all, flips in the head, windows complete before the flipped byte
    // that recovery lost (must stay 0).
    let (mut flips, mut kept, mut in_head, mut lost_early) = (0, 0, 0, 0u64);
    for at in offsets {
        let mut bad = full.clone();
        bad[at] ^= 0xA5;
        put(&p, &bad);
        let _ = std::fs::remove_file(&out);
        let rep = doctor(&p).unwrap();
        assert!(!rep.ok, "flip at {at} not detected");
        let _ = info(&p).unwrap();
        let rr = recover(&p, &out).unwrap();
        // A flip inside window k's chunk loses windows k.. (and nothing before it).
        let before = ends.iter().filter(|&&e| (e as usize) <= at).count() as u64;
        assert!(
            rr.windows_kept >= before.min(3) || at < ends[0] as usize,
            "flip at {at}"
        );
        let rd = doctor(&out).unwrap();
        assert!(rd.ok, "flip at {at}: recovered log: {:?}", rd.problems);
        flips += 1;
        kept += rr.windows_kept;
        in_head += usize::from(at < head);
        lost_early += before.min(3).saturating_sub(rr.windows_kept);
    }
    println!(
        "byte flips: {flips} offsets of a {}-byte, 3-window log ({in_head} in the head before \
         window 0's chunk): {flips} detected by doctor, {flips} recovered to a valid log; \
         {kept} of {} windows kept; windows complete before the flipped byte and lost: \
         {lost_early}",
        full.len(),
        3 * flips
    );
}

/// Bytes and write time per window for 200k-value arrays (`--ignored`, release build).
#[test]
#[ignore]
fn bench_window_size_and_write_time() {
    let d = dir("bench");
    let n = 200_000;
    let windows = 20u64;
    for (name, sparse) in [("dense", false), ("sparse", true)] {
        let path = d.join(format!("{name}.mcap"));
        let mut log = LogWriter::create(
            &path,
            WriterOptions {
                timing: false,
                ..WriterOptions::default()
            },
            SCENE,
            NETWORK,
        )
        .unwrap();
        let mut r = Rng(7);
        let mut total = std::time::Duration::ZERO;
        let start_bytes = log.bytes_written();
        for w in 0..windows {
            let (t0, t1) = times(w);
            // dense: every entry non-zero; sparse: 1% of the apertures, flags and pressures.
            let arr = |r: &mut Rng, scale: f64| -> Vec<f64> {
                (0..n)
                    .map(|_| {
                        if !sparse || r.unit() < 0.01 {
                            scale * (0.5 + r.unit())
                        } else {
                            0.0
                        }
                    })
                    .collect()
            };
            let a0 = arr(&mut r, 1e-5);
            let a1 = arr(&mut r, 1e-5);
            let len: Vec<f64> = (0..n).map(|e| 0.002 + 1e-7 * (e % 1000) as f64).collect();
            let broken: Vec<bool> = a0.iter().map(|&a| a != 0.0).collect();
            let p = arr(&mut r, 1e6);
            let t = std::time::Instant::now();
            log.field(Topic::ApertureStart, w, 0, t0, t1, &a0).unwrap();
            log.field(Topic::ApertureEnd, w, 0, t0, t1, &a1).unwrap();
            log.field(Topic::EdgeLength, w, 0, t0, t1, &len).unwrap();
            log.broken(w, 0, t0, t1, &broken).unwrap();
            log.field(Topic::Pressure, w, 0, t0, t1, &p).unwrap();
            log.end_window().unwrap();
            total += t.elapsed();
        }
        let bytes = log.bytes_written() - start_bytes;
        log.finish().unwrap();
        println!(
            "{name}: {:.0} bytes/window ({:.2} bytes/value), {:.2} ms/window write time",
            bytes as f64 / windows as f64,
            bytes as f64 / (windows as f64 * 5.0 * n as f64),
            total.as_secs_f64() * 1e3 / windows as f64
        );
        let t = std::time::Instant::now();
        let ws = LogReader::open(&path).unwrap().windows();
        println!(
            "{name}: read back {} windows in {:.1} ms",
            ws.len(),
            t.elapsed().as_secs_f64() * 1e3
        );
    }
}

#[test]
fn doctor_checks_array_sizes() {
    let d = dir("sizes");
    let path = d.join("run.mcap");
    let mut log = LogWriter::create(&path, opts(false), SCENE, NETWORK).unwrap();
    for w in 0..2u64 {
        let (t0, t1) = times(w);
        let mut data = window_data(w, 0);
        if w == 1 {
            data[4].push(1.0); // the pressure grows by one node
        }
        for (topic, v) in Topic::ALL.into_iter().zip(&data) {
            log.field(topic, w, 0, t0, t1, v).unwrap();
        }
        log.end_window().unwrap();
    }
    log.finish().unwrap();
    let rep = doctor(&path).unwrap();
    assert!(!rep.ok);
    assert_eq!(rep.complete_windows, 2);
    assert!(
        rep.problems
            .iter()
            .any(|p| p.contains("201 values, earlier windows have 200")),
        "{:?}",
        rep.problems
    );
    // Sizes against the metadata.
    let path = d.join("meta.mcap");
    let mut o = opts(false);
    o.metadata.retain(|(k, _)| k != "n_edges");
    o.metadata.push(("n_edges".into(), "301".into()));
    let mut log = LogWriter::create(&path, o, SCENE, NETWORK).unwrap();
    let (t0, t1) = times(0);
    for (topic, v) in Topic::ALL.into_iter().zip(&window_data(0, 0)) {
        log.field(topic, 0, 0, t0, t1, v).unwrap();
    }
    log.finish().unwrap();
    let rep = doctor(&path).unwrap();
    let expect = "/solid/aperture_start: 300 values, metadata n_edges = 301";
    assert!(
        rep.problems.iter().any(|p| p == expect),
        "{:?}",
        rep.problems
    );
    assert_eq!(rep.problems.len(), 4, "{:?}", rep.problems); // the four n_edges topics
}
