//! `fdem-fluid --serve` (the external-process protocol, `docs/external.md`): the executable
//! this crate builds, driven over its stdin/stdout with `fdem_scene::exchange` messages, answers
//! bit for bit what the in-process `FluidSolver` computes from the same arrays — over 24
//! windows of flow1d's fracture with apertures changing every window (explicit), and of a
//! damage band growing from kgd_toughness's notch (broken flags switching on), re-iterated as
//! implicit coupling does (iteration 0, then 1).
//! (`coupler/tests/external.rs` tests the coupler's client against the same server.)

use fdem_fluid::FluidSolver;
use fdem_scene::exchange::{self as ex, Message};
use fdem_scene::network::EdgeKind;
use fdem_scene::scene::FluidScheme;
use fdem_scene::Model;
use std::io::{BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenes")
        .join(name)
}

struct Server {
    child: Child,
    to: ChildStdin,
    from: BufReader<ChildStdout>,
}

impl Server {
    fn start(args: &[&str]) -> Server {
        let mut child = Command::new(env!("CARGO_BIN_EXE_fdem-fluid"))
            .arg("--serve")
            .args(args)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let to = child.stdin.take().unwrap();
        let from = BufReader::new(child.stdout.take().unwrap());
        Server { child, to, from }
    }

    fn call(&mut self, m: Message) -> Message {
        m.write_to(&mut self.to).unwrap();
        let a = Message::read_from(&mut self.from).unwrap().unwrap();
        assert_eq!(
            a.header.get("ok").and_then(|v| v.as_bool()),
            Some(true),
            "{:?}",
            a.header
        );
        a
    }

    fn refused(&mut self, m: Message) -> String {
        m.write_to(&mut self.to).unwrap();
        let a = Message::read_from(&mut self.from).unwrap().unwrap();
        assert_eq!(
            a.header.get("ok").and_then(|v| v.as_bool()),
            Some(false),
            "{:?}",
            a.header
        );
        a.str("error").unwrap().to_string()
    }

    fn pressure(&mut self) -> Vec<f64> {
        let a = self.call(Message::command("get").with("names", vec![ex::PRESSURE]));
        assert_eq!(a.arrays.len(), 1);
        a.arrays[0].values.clone()
    }

    fn end(mut self) {
        self.call(Message::command("end"));
        drop(self.to);
        assert!(self.child.wait().unwrap().success());
    }
}

fn init(model: &Model, path: &Path) -> Message {
    Message::command("init")
        .with(ex::PROTOCOL, ex::VERSION)
        .with("role", "fluid")
        .with("scene", path.to_string_lossy().into_owned())
        .with("network", "unused.json")
        .with("n_nodes", model.network.n_nodes() as u64)
        .with("n_edges", model.network.n_edges() as u64)
}

/// One pass: window, iteration, t0, t1 and the four solid arrays.
struct Pass {
    window: u64,
    iteration: u64,
    t0: f64,
    t1: f64,
    start: Vec<f64>,
    end: Vec<f64>,
    length: Vec<f64>,
    broken: Vec<bool>,
}

/// Runs the passes on the executable and the in-process solver; every pressure and diagnostic
/// must match bit for bit. Returns the number of passes with some pressure.
fn compare(
    model: &Model,
    path: &Path,
    args: &[&str],
    scheme: FluidScheme,
    dt: f64,
    passes: &[Pass],
) -> usize {
    let mut reference = FluidSolver::new(model).unwrap();
    reference.options_mut().scheme = scheme;
    reference.options_mut().dt = dt;
    let mut server = Server::start(args);
    let hello = server.call(init(model, path));
    assert_eq!(hello.str("name"), Some("fdem-fluid"));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&server.pressure()), bits(reference.pressure()));
    let mut checkpoint = None;
    let mut pressurised = 0;
    for p in passes {
        reference
            .set_apertures(&p.start, &p.end, &p.length, &p.broken)
            .unwrap();
        if p.iteration == 0 {
            checkpoint = Some(reference.checkpoint());
        } else {
            reference.restore(checkpoint.as_ref().unwrap()).unwrap();
        }
        reference.advance(p.t0, p.t1).unwrap();
        server.call(
            Message::command("set")
                .with_array(ex::APERTURE_START, p.start.clone())
                .with_array(ex::APERTURE_END, p.end.clone())
                .with_array(ex::EDGE_LENGTH, p.length.clone())
                .with_array(ex::BROKEN, ex::bools_to_f64(&p.broken)),
        );
        let a = server.call(
            Message::command("advance")
                .with("window", p.window)
                .with("iteration", p.iteration)
                .with_f64("t0", p.t0)
                .with_f64("t1", p.t1)
                .with("steps", 1u64)
                .with_f64("dt", p.t1 - p.t0),
        );
        let d = a.header["diagnostics"].as_object().unwrap();
        let diag = |k: &str| ex::get_f64(d, k).unwrap().unwrap().to_bits();
        assert_eq!(
            diag("injected_volume"),
            reference.injected_volume().to_bits()
        );
        assert_eq!(
            diag("injection_pressure"),
            reference.injection_pressure().to_bits()
        );
        assert_eq!(diag("wetted_length"), reference.wetted_length().to_bits());
        assert_eq!(
            bits(&server.pressure()),
            bits(reference.pressure()),
            "window {} iteration {}",
            p.window,
            p.iteration
        );
        if reference.pressure().iter().any(|&x| x > 0.0) {
            pressurised += 1;
        }
    }
    server.end();
    pressurised
}

#[test]
fn flow1d_explicit_changing_apertures_are_bit_identical() {
    let path = scene("flow1d.toml");
    let model = Model::load(&path).unwrap();
    let net = &model.network;
    let n = 24;
    let dt = 1e-4 / 7.0;
    let mut t = 0.0;
    let mut passes = vec![];
    for k in 1..=n {
        let t0 = t;
        for _ in 0..7 {
            t += dt;
        }
        let ne = net.n_edges();
        let f = |e: usize| 1.0 + 0.2 * (k as f64 + e as f64).sin();
        passes.push(Pass {
            window: k,
            iteration: 0,
            t0,
            t1: t,
            start: (0..ne).map(|e| 3e-5 * f(e)).collect(),
            end: (0..ne).map(|e| 3.3e-5 * f(e)).collect(),
            length: (0..ne)
                .map(|e| net.edge_length[e] * (1.0 + 1e-3 * f(e)))
                .collect(),
            broken: vec![true; ne],
        });
    }
    let got = compare(
        &model,
        &path,
        &["--scheme", "explicit"],
        FluidScheme::Explicit,
        0.0,
        &passes,
    );
    assert!(got >= 20, "{got}");
}

#[test]
fn kgd_implicit_iterated_windows_are_bit_identical() {
    let path = scene("kgd_toughness.toml");
    let model = Model::load(&path).unwrap();
    let net = &model.network;
    let (ne, nn) = (net.n_edges(), net.n_nodes());
    let rate = model.scene.scene.injection[0].rate.unwrap();
    let n = 24;
    let mut passes = vec![];
    for k in 1..=n {
        let (t0, t1) = (0.1 * (k - 1) as f64, 0.1 * k as f64);
        let half = 0.06 + 0.44 * k as f64 / n as f64;
        let broken: Vec<bool> = (0..ne)
            .map(|e| {
                let [a, b] = net.edge_nodes[e].map(|i| net.node_xy[i as usize]);
                match net.edge_kind[e] {
                    EdgeKind::Joint { preset: true, .. } => true,
                    EdgeKind::Joint { .. } => {
                        a[1].abs().max(b[1].abs()) < 0.011 && a[0].abs().max(b[0].abs()) <= half
                    }
                    EdgeKind::Well { .. } => false,
                }
            })
            .collect();
        // Connected to the notch: grow from the preset edges' nodes.
        let mut reached = vec![false; nn];
        for e in 0..ne {
            if matches!(net.edge_kind[e], EdgeKind::Joint { preset: true, .. }) {
                reached[net.edge_nodes[e][0] as usize] = true;
            }
        }
        let mut connected = vec![false; ne];
        let mut grew = true;
        while grew {
            grew = false;
            for e in 0..ne {
                let [a, b] = net.edge_nodes[e].map(|i| i as usize);
                if broken[e] && !connected[e] && (reached[a] || reached[b]) {
                    connected[e] = true;
                    reached[a] = true;
                    reached[b] = true;
                    grew = true;
                }
            }
        }
        let open: f64 = (0..ne)
            .filter(|&e| connected[e])
            .map(|e| net.edge_length[e])
            .sum();
        let mean = 0.95 * rate * t1 / open;
        for (iteration, f) in [(0, 0.9), (1, 1.0)] {
            let ap = |phase: fn(f64) -> f64| -> Vec<f64> {
                (0..ne)
                    .map(|e| {
                        if broken[e] {
                            f * mean * (1.0 + 0.01 * phase(e as f64))
                        } else {
                            0.0
                        }
                    })
                    .collect()
            };
            passes.push(Pass {
                window: k,
                iteration,
                t0,
                t1,
                start: ap(f64::sin),
                end: ap(f64::cos),
                // 0 on intact joints, as the coupler sends.
                length: (0..ne)
                    .map(|e| if broken[e] { net.edge_length[e] } else { 0.0 })
                    .collect(),
                broken: broken.clone(),
            });
        }
    }
    let got = compare(
        &model,
        &path,
        &["--dt", "2e-4"],
        FluidScheme::Implicit,
        2e-4,
        &passes,
    );
    assert!(got >= 40, "{got}");
}

#[test]
fn serve_refuses_bad_requests_and_keeps_serving() {
    let path = scene("flow1d.toml");
    let model = Model::load(&path).unwrap();
    let mut s = Server::start(&[]);
    assert!(s.refused(Message::command("set")).contains("before `init`"));
    let e = s.refused(init(&model, &path).with("n_edges", 3u64));
    assert!(
        e.contains(&format!("{} edges", model.network.n_edges()))
            && e.contains("n_edges = Some(3)"),
        "{e}"
    );
    assert!(s
        .refused(init(&model, &path).with("role", "solid"))
        .contains("fluid participant"));
    assert!(s
        .refused(init(&model, &path).with(ex::PROTOCOL, 2u64))
        .contains("version"));
    s.call(init(&model, &path));
    let ne = model.network.n_edges();
    let e = s.refused(Message::command("set").with_array(ex::APERTURE_START, vec![0.0; ne]));
    assert!(e.contains("`aperture_end` is missing"), "{e}");
    let e = s.refused(
        Message::command("set")
            .with_array(ex::APERTURE_START, vec![0.0; ne])
            .with_array(ex::APERTURE_END, vec![0.0; ne])
            .with_array(ex::EDGE_LENGTH, vec![0.02; ne])
            .with_array(ex::BROKEN, vec![0.5; ne]),
    );
    assert!(e.contains("broken[0] = 0.5"), "{e}");
    let e = s.refused(
        Message::command("advance")
            .with("window", 1u64)
            .with("iteration", 1u64)
            .with_f64("t0", 0.0)
            .with_f64("t1", 1e-4),
    );
    assert!(e.contains("without its iteration 0"), "{e}");
    assert!(s.refused(Message::command("step")).contains("only solids"));
    assert!(s
        .refused(Message::command("jump"))
        .contains("unknown command"));
    s.end();
    // Arguments that make no sense with --serve are refused by the command line.
    let st = Command::new(env!("CARGO_BIN_EXE_fdem-fluid"))
        .args(["--serve", "scenes/flow1d.toml"])
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert_eq!(st.status.code(), Some(2));
    // End of input without `end`: a message on stderr, exit status 2.
    let mut c = Command::new(env!("CARGO_BIN_EXE_fdem-fluid"))
        .arg("--serve")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    c.stdin.take().unwrap().write_all(b"").unwrap();
    let out = c.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("without `end`"));
}
