//! The external-process participant (`fdem_coupler::external`, `docs/external.md`).
//!
//! - Bit identity: the same aperture sequence (a fracture that grows window by window, broken
//!   flags switching on, apertures and lengths changing, implicit re-iterations of a window) is
//!   fed to an in-process `FluidSolver` and to an `ExternalParticipant` whose server is
//!   `fdem_fluid::serve` on a thread behind OS pipes, and also the `fdem-fluid --serve`
//!   executable that `FDEM_FLUID_BIN` names, if set. (The fluid crate's `tests/serve.rs` runs
//!   the executable it builds against the in-process solver: cargo builds only the tested
//!   package's executables, so this crate cannot rely on a fresh one.) Pressures and
//!   diagnostics must agree bit for bit in every window.
//! - Spawned children: a fluid and a solid written in sh go through whole sessions.
//! - Failures: a child that exits, prints garbage, answers a wrong length, refuses, hangs, or
//!   does not exist gives one `Err` naming the command and the problem — no panic, no hang.

use fdem_coupler::external::{ExternalParticipant, Init};
use fdem_coupler::participant::{Exchange, Participant, Role, Window};
use fdem_fluid::serve::ServeOptions;
use fdem_fluid::FluidSolver;
use fdem_scene::network::EdgeKind;
use fdem_scene::scene::FluidScheme;
use fdem_scene::Model;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Network of flow1d.toml, which the scripted participants below answer for: its fracture (1 m
/// at 0.02 m) has 50 edges and 51 nodes.
const N_EDGES: usize = 50;
const N_NODES: usize = 51;

fn scene(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../scenes")
        .join(name)
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("fdem-external-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The network file of a model, written like the coupler writes it.
fn network_file(model: &Model, tag: &str) -> PathBuf {
    let p = temp_dir(tag).join("network.json");
    fdem_scene::exchange::write_network_json(&model.network, &p).unwrap();
    p
}

/// One pass of a window: the window and the solid arrays delivered before it.
struct Pass {
    w: Window,
    ex: Exchange,
}

/// Window ends accumulated like the coupler's clock (non-round times).
fn clock(dt: f64, steps: u64, windows: u64) -> Vec<(f64, f64)> {
    let mut t = 0.0;
    (0..windows)
        .map(|_| {
            let t0 = t;
            for _ in 0..steps {
                t += dt;
            }
            (t0, t)
        })
        .collect()
}

fn window(k: u64, iteration: u32, (t0, t1): (f64, f64), steps: u64, dt: f64) -> Window {
    Window {
        index: k,
        iteration,
        t0,
        t1,
        steps,
        dt,
        rerun: true,
        keep_breaks: true,
    }
}

/// kgd_toughness: a damage band along y = 0 (joint edges with both ends within 1 cm of the
/// line) that grows from the preset notch window by window (broken flags switch on), its
/// lengths stretched a little, its apertures perturbed around a mean that holds 95 % of the
/// injected volume in the part connected to the notch (so the fluid saturates and is
/// pressurised), and every window passed twice as an implicit coupling would: iteration 0 at
/// 90 % aperture, then iteration 1 at the final one.
fn kgd_passes(model: &Model, windows: u64) -> Vec<Pass> {
    let net = &model.network;
    let (ne, nn) = (net.n_edges(), net.n_nodes());
    let rate = model.scene.scene.injection[0].rate.unwrap();
    let d0 = model.scene.scene.fluid.as_ref().unwrap().initial_aperture;
    let (dt, steps) = (1e-2 / 0.7, 7);
    let mut passes = vec![];
    for (k, span) in (1..=windows).zip(clock(dt, steps, windows)) {
        let half = 0.06 + 0.44 * k as f64 / windows as f64;
        let mut ex = Exchange::sized(ne, nn);
        for e in 0..ne {
            let [a, b] = net.edge_nodes[e].map(|n| net.node_xy[n as usize]);
            let (preset, joint) = match net.edge_kind[e] {
                EdgeKind::Joint { preset, .. } => (preset, true),
                EdgeKind::Well { .. } => (false, false),
            };
            let in_band = joint && a[1].abs().max(b[1].abs()) < 0.011;
            ex.broken[e] = preset || (in_band && a[0].abs().max(b[0].abs()) <= half);
            // The coupler's convention: 0 on intact joints, the current length elsewhere.
            if ex.broken[e] {
                ex.edge_length[e] = net.edge_length[e] * (1.0 + 1e-4 * (k as f64).sin());
            }
        }
        // The broken edges connected to the notch hold the fluid.
        let mut reached = vec![false; nn];
        let mut connected = vec![false; ne];
        for e in 0..ne {
            if matches!(net.edge_kind[e], EdgeKind::Joint { preset: true, .. }) {
                reached[net.edge_nodes[e][0] as usize] = true;
            }
        }
        loop {
            let mut grew = false;
            for (e, done) in connected.iter_mut().enumerate() {
                if !ex.broken[e] || *done {
                    continue;
                }
                let [a, b] = net.edge_nodes[e].map(|n| n as usize);
                if reached[a] || reached[b] {
                    *done = true;
                    reached[a] = true;
                    reached[b] = true;
                    grew = true;
                }
            }
            if !grew {
                break;
            }
        }
        let open_length: f64 = (0..ne)
            .filter(|&e| connected[e])
            .map(|e| ex.edge_length[e])
            .sum();
        let mean = 0.95 * rate * span.1 / open_length;
        assert!(
            mean > 1.2 * d0,
            "window {k}: aperture {mean:e} near the floor"
        );
        for e in (0..ne).filter(|&e| ex.broken[e]) {
            ex.aperture_start[e] = mean * (1.0 + 0.01 * (e as f64).sin());
            ex.aperture_end[e] = mean * (1.0 + 0.01 * (e as f64).cos());
        }
        let mut first = ex.clone();
        for a in first
            .aperture_start
            .iter_mut()
            .chain(first.aperture_end.iter_mut())
        {
            *a *= 0.9;
        }
        passes.push(Pass {
            w: window(k, 0, span, steps, dt),
            ex: first,
        });
        passes.push(Pass {
            w: window(k, 1, span, steps, dt),
            ex,
        });
    }
    passes
}

/// flow1d (10 MPa at x = 0): its preset fracture (active whatever the flags say) with
/// apertures and lengths that change every window; explicit windows only.
fn flow1d_passes(model: &Model, windows: u64) -> Vec<Pass> {
    let net = &model.network;
    let (ne, nn) = (net.n_edges(), net.n_nodes());
    let (dt, steps) = (1e-4 / 7.0, 7);
    let mut passes = vec![];
    for (k, span) in (1..=windows).zip(clock(dt, steps, windows)) {
        let mut ex = Exchange::sized(ne, nn);
        for e in 0..ne {
            let f = 1.0 + 0.2 * (k as f64 + e as f64).sin();
            ex.broken[e] = true;
            ex.edge_length[e] = net.edge_length[e] * (1.0 + 1e-3 * f);
            ex.aperture_start[e] = 3e-5 * f;
            ex.aperture_end[e] = 3.3e-5 * f;
        }
        passes.push(Pass {
            w: window(k, 0, span, steps, dt),
            ex,
        });
    }
    passes
}

/// Runs the passes on the in-process solver and on `p`, comparing pressures and diagnostics
/// bit for bit after every pass (and window 0, before any input). Returns the number of
/// windows that had some non-zero pressure.
fn compare(model: &Model, opts: &ServeOptions, passes: &[Pass], p: &mut dyn Participant) -> usize {
    let mut reference = FluidSolver::new(model).unwrap();
    if let Some(s) = opts.scheme {
        reference.options_mut().scheme = s;
    }
    if let Some(dt) = opts.dt {
        reference.options_mut().dt = dt;
    }
    let mut ex = Exchange::sized(model.network.n_edges(), model.network.n_nodes());
    p.get_outputs(&mut ex).unwrap();
    assert_eq!(bits(&ex.pressure), bits(reference.pressure()), "window 0");
    let mut checkpoint = None;
    let mut pressurised = 0;
    for pass in passes {
        let w = &pass.w;
        let inp = &pass.ex;
        reference
            .set_apertures(
                &inp.aperture_start,
                &inp.aperture_end,
                &inp.edge_length,
                &inp.broken,
            )
            .unwrap();
        if w.iteration == 0 {
            checkpoint = Some(reference.checkpoint());
        } else {
            reference.restore(checkpoint.as_ref().unwrap()).unwrap();
        }
        reference.advance(w.t0, w.t1).unwrap();
        p.set_inputs(inp).unwrap();
        p.advance(w).unwrap();
        p.get_outputs(&mut ex).unwrap();
        let what = format!("window {} iteration {}", w.index, w.iteration);
        let want = reference.pressure();
        if let Some(i) = (0..want.len()).find(|&i| ex.pressure[i].to_bits() != want[i].to_bits()) {
            panic!(
                "{what}: pressure[{i}] = {:e} external vs {:e} in-process ({})",
                ex.pressure[i],
                want[i],
                p.label()
            );
        }
        let d = p.diagnostics();
        assert_eq!(
            d.injected_volume.map(f64::to_bits),
            Some(reference.injected_volume().to_bits()),
            "{what}"
        );
        assert_eq!(
            d.injection_pressure.map(f64::to_bits),
            Some(reference.injection_pressure().to_bits()),
            "{what}"
        );
        assert_eq!(
            d.wetted_length.map(f64::to_bits),
            Some(reference.wetted_length().to_bits()),
            "{what}"
        );
        if want.iter().any(|&x| x > 0.0) {
            pressurised += 1;
        }
    }
    p.finish().unwrap();
    eprintln!(
        "{}: {} passes bit-identical, {pressurised} with pressure > 0, last max {:e} Pa",
        p.label(),
        passes.len(),
        reference.pressure().iter().fold(0.0f64, |a, &b| a.max(b))
    );
    pressurised
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// `fdem_fluid::serve` on a thread, connected by two OS pipes.
fn thread_server(
    model: &Model,
    scene_path: &Path,
    net: &Path,
    opts: ServeOptions,
) -> ExternalParticipant {
    let (from_server, server_out) = std::io::pipe().unwrap();
    let (server_in, to_server) = std::io::pipe().unwrap();
    std::thread::spawn(move || {
        let mut input = std::io::BufReader::new(server_in);
        let mut output = server_out;
        let _ = fdem_fluid::serve::serve(&mut input, &mut output, &opts);
    });
    ExternalParticipant::connect(
        "fdem_fluid::serve on a thread",
        &Init {
            role: Role::Fluid,
            scene: scene_path,
            network: net,
            n_nodes: model.network.n_nodes(),
            n_edges: model.network.n_edges(),
        },
        Box::new(from_server),
        Box::new(to_server),
        Duration::from_secs(120),
    )
    .unwrap()
}

/// The `fdem-fluid` executable to compare as well, if `FDEM_FLUID_BIN` names it (the fluid
/// crate's `tests/serve.rs` always tests the executable it builds).
fn fluid_bin() -> Option<PathBuf> {
    std::env::var_os("FDEM_FLUID_BIN").map(PathBuf::from)
}

fn spawn_bin(
    bin: &Path,
    args: &str,
    model: &Model,
    scene_path: &Path,
    net: &Path,
) -> ExternalParticipant {
    let cmd = format!("'{}' --serve {args}", bin.display());
    ExternalParticipant::spawn(
        &cmd,
        Role::Fluid,
        scene_path,
        net,
        model.network.n_nodes(),
        model.network.n_edges(),
    )
    .unwrap()
}

#[test]
fn growing_fracture_implicit_fluid_is_bit_identical() {
    let path = scene("kgd_toughness.toml");
    let model = Model::load(&path).unwrap();
    let net = network_file(&model, "kgd");
    let passes = kgd_passes(&model, 24);
    // The scene's implicit fluid in steps of 0.2 ms (a dry fracture filling in one 23 ms step
    // would trap the whole injection in the first cell: f(s = 0) = 0).
    let opts = ServeOptions {
        scheme: None,
        dt: Some(2e-4),
    };
    let mut p = thread_server(&model, &path, &net, opts.clone());
    let n = compare(&model, &opts, &passes, &mut p);
    assert!(n >= 20, "only {n} windows had pressure");
    match fluid_bin() {
        Some(bin) => {
            let mut p = spawn_bin(&bin, "--dt 2e-4", &model, &path, &net);
            assert!(p.label().contains("fdem-fluid"), "{}", p.label());
            compare(&model, &opts, &passes, &mut p);
        }
        None => {
            eprintln!("note: fdem-fluid executable not built: only the thread server was compared")
        }
    }
}

#[test]
fn flow1d_explicit_fluid_with_changing_apertures_is_bit_identical() {
    let path = scene("flow1d.toml");
    let model = Model::load(&path).unwrap();
    let net = network_file(&model, "flow1d");
    let passes = flow1d_passes(&model, 24);
    let opts = ServeOptions {
        scheme: Some(FluidScheme::Explicit),
        dt: None,
    };
    let mut p = thread_server(&model, &path, &net, opts.clone());
    let n = compare(&model, &opts, &passes, &mut p);
    assert!(n >= 20, "only {n} windows had pressure");
    if let Some(bin) = fluid_bin() {
        let mut p = spawn_bin(&bin, "--scheme explicit", &model, &path, &net);
        compare(&model, &opts, &passes, &mut p);
    }
}

/// Starts `command` as the fluid of flow1d with a short timeout; returns the participant or the
/// error text, and checks that it took less than `limit`.
fn try_spawn(command: &str, timeout: Duration) -> Result<ExternalParticipant, String> {
    let path = scene("flow1d.toml");
    let model = Model::load(&path).unwrap();
    let net = network_file(&model, "errors");
    ExternalParticipant::spawn_with_timeout(
        command,
        &Init {
            role: Role::Fluid,
            scene: &path,
            network: &net,
            n_nodes: model.network.n_nodes(),
            n_edges: model.network.n_edges(),
        },
        timeout,
    )
    .map_err(|e| e.to_string())
}

fn assert_mentions(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "`{w}` missing from: {msg}");
    }
}

/// A shell child that answers `init` and then plays `rest` (shell commands) — for the
/// failures after a good start.
fn scripted(rest: &str) -> String {
    format!("read l; echo '{{\"ok\":true,\"name\":\"scripted\"}}'; {rest}")
}

#[test]
fn a_child_that_exits_is_an_error() {
    let t = Instant::now();
    let e = try_spawn("exit 3", Duration::from_secs(30)).err().unwrap();
    assert_mentions(&e, &["external fluid", "`exit 3`", "`init`", "exited", "3"]);
    assert!(t.elapsed() < Duration::from_secs(10));
}

#[test]
fn a_missing_command_is_an_error() {
    let e = try_spawn(
        "/nonexistent/fdem-no-such-model --serve",
        Duration::from_secs(30),
    )
    .err()
    .unwrap();
    assert_mentions(
        &e,
        &[
            "/nonexistent/fdem-no-such-model",
            "`init`",
            "127",
            "not found",
        ],
    );
    let e = try_spawn("   ", Duration::from_secs(30)).err().unwrap();
    assert_mentions(&e, &["empty"]);
}

#[test]
fn garbage_on_stdout_is_an_error() {
    let e = try_spawn(
        "echo 'Loading model...'; cat >/dev/null",
        Duration::from_secs(30),
    )
    .err()
    .unwrap();
    assert_mentions(
        &e,
        &[
            "`init`",
            "not a protocol message",
            "Loading model...",
            "stderr",
        ],
    );
    // Garbage later, after a good init: the get of window 0.
    let mut p = try_spawn(
        &scripted("read l; echo 'p = 3'; cat >/dev/null"),
        Duration::from_secs(30),
    )
    .unwrap();
    assert_eq!(p.name(), "scripted");
    let mut ex = Exchange::default();
    let e = p.get_outputs(&mut ex).unwrap_err().to_string();
    assert_mentions(&e, &["`get`", "not JSON", "p = 3"]);
    // The participant is closed now: a further request fails at once.
    let e = p
        .set_inputs(&Exchange::sized(N_EDGES, N_NODES))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["`set`", "closed", "`get` failed"]);
}

#[test]
fn a_wrong_length_or_name_is_an_error() {
    // 1 pressure value for a 51-node network.
    let one = r#"printf '{"ok":true,"arrays":[{"name":"pressure","len":1}]}\n\000\000\000\000\000\000\000\000'"#;
    let mut p = try_spawn(
        &scripted(&format!("read l; {one}; cat >/dev/null")),
        Duration::from_secs(30),
    )
    .unwrap();
    let e = p
        .get_outputs(&mut Exchange::default())
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["`get`", "`pressure` has 1 values", "needs 51"]);
    let other = r#"printf '{"ok":true,"arrays":[{"name":"presure","len":0}]}\n'"#;
    let mut p = try_spawn(
        &scripted(&format!("read l; {other}; cat >/dev/null")),
        Duration::from_secs(30),
    )
    .unwrap();
    let e = p
        .get_outputs(&mut Exchange::default())
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["`get`", "presure", "asked for"]);
    // A payload shorter than announced, then exit.
    let short = r#"printf '{"ok":true,"arrays":[{"name":"pressure","len":51}]}\n\000\000'"#;
    let mut p = try_spawn(
        &scripted(&format!("read l; {short}")),
        Duration::from_secs(30),
    )
    .unwrap();
    let e = p
        .get_outputs(&mut Exchange::default())
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["`get`", "payload", "exited"]);
}

#[test]
fn a_refusal_is_an_error_with_the_childs_reason() {
    let e = try_spawn(
        r#"read l; echo '{"ok":false,"error":"cannot read the scene"}'; cat >/dev/null"#,
        Duration::from_secs(30),
    )
    .err()
    .unwrap();
    assert_mentions(&e, &["`init`", "refused", "cannot read the scene"]);
    let e = try_spawn(
        r#"read l; echo '{"name":"x"}'; cat >/dev/null"#,
        Duration::from_secs(30),
    )
    .err()
    .unwrap();
    assert_mentions(&e, &["`init`", "\"ok\""]);
}

#[test]
fn a_hanging_child_times_out_and_is_killed() {
    let t = Instant::now();
    let e = try_spawn("sleep 60", Duration::from_millis(300))
        .err()
        .unwrap();
    assert_mentions(&e, &["`init`", "no answer within", "killed"]);
    // Hangs after init, in the middle of a window.
    let mut p = try_spawn(&scripted("read l; sleep 60"), Duration::from_millis(300)).unwrap();
    let w = Window {
        index: 1,
        iteration: 0,
        t0: 0.0,
        t1: 1e-4,
        steps: 1,
        dt: 1e-4,
        rerun: false,
        keep_breaks: false,
    };
    let e = p.advance(&w).unwrap_err().to_string();
    assert_mentions(&e, &["`advance`", "no answer"]);
    drop(p);
    assert!(t.elapsed() < Duration::from_secs(10), "{:?}", t.elapsed());
}

#[test]
fn dropping_a_running_child_does_not_hang() {
    let t = Instant::now();
    let p = try_spawn(&scripted("sleep 60"), Duration::from_secs(30)).unwrap();
    drop(p);
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
}

/// A whole session with a spawned child: a zero-pressure fluid written in sh (it skips the
/// payload of `set` and answers `get` with zeros), ending with `end` and exit status 0.
#[test]
fn a_fluid_written_in_sh_goes_through_a_session() {
    let script = r#"read l; echo '{"ok":true,"name":"zero.sh"}'
while read l; do
  case "$l" in
    *'"cmd":"set"'*) head -c SET_BYTES >/dev/null; echo '{"ok":true}';;
    *'"cmd":"advance"'*) echo '{"ok":true,"diagnostics":{"injected_volume":0.5,"wetted_length":null}}';;
    *'"cmd":"get"'*) echo '{"ok":true,"arrays":[{"name":"pressure","len":N_NODES}]}'; head -c GET_BYTES /dev/zero;;
    *'"cmd":"end"'*) echo '{"ok":true}'; exit 0;;
    *) echo '{"ok":false,"error":"what?"}';;
  esac
done
exit 1"#
        .replace("SET_BYTES", &(4 * 8 * N_EDGES).to_string())
        .replace("N_NODES", &N_NODES.to_string())
        .replace("GET_BYTES", &(8 * N_NODES).to_string());
    let t = Instant::now();
    let mut p = try_spawn(&script, Duration::from_secs(30)).unwrap();
    assert_eq!(p.name(), "zero.sh");
    assert!(
        p.label().starts_with("external fluid: read l;"),
        "{}",
        p.label()
    );
    let mut ex = Exchange::sized(N_EDGES, N_NODES);
    ex.pressure[0] = 1.0;
    p.get_outputs(&mut ex).unwrap();
    assert_eq!(ex.pressure, vec![0.0; N_NODES]);
    for k in 1..=3 {
        assert_eq!(p.step(&ex).unwrap(), None, "a fluid proposes no step");
        p.set_inputs(&ex).unwrap();
        p.advance(&window(k, 0, (0.0, 1e-3 * k as f64), 1, 1e-3))
            .unwrap();
        p.get_outputs(&mut ex).unwrap();
        assert_eq!(p.diagnostics().injected_volume, Some(0.5));
        assert_eq!(p.diagnostics().wetted_length, None);
    }
    // Our own size check runs before anything is sent.
    let e = p
        .set_inputs(&Exchange::sized(N_EDGES - 1, N_NODES))
        .unwrap_err()
        .to_string();
    assert_mentions(&e, &["`set`", "`aperture_start` has 49 values", "needs 50"]);
    // The participant is closed after an error; finishing it then is a no-op.
    p.finish().unwrap();
    // A clean session ends with status 0.
    let mut p = try_spawn(&script, Duration::from_secs(30)).unwrap();
    p.finish().unwrap();
    assert!(t.elapsed() < Duration::from_secs(10));
}

/// The solid role: a solid written in sh proposes a step (reading the pressure that comes with
/// the request), takes the pressure by `set` and returns the four edge arrays (zeros, no joint
/// broken) by `get`.
#[test]
fn a_solid_written_in_sh_goes_through_a_session() {
    let script = r#"read l; echo '{"ok":true,"name":"still.sh"}'
while read l; do
  case "$l" in
    *'"cmd":"step"'*) head -c P_BYTES >/dev/null; echo '{"ok":true,"dt":2.5e-7,"dt_bits":"3e90c6f7a0b5ed8d"}';;
    *'"cmd":"set"'*) head -c P_BYTES >/dev/null; echo '{"ok":true}';;
    *'"cmd":"advance"'*) echo '{"ok":true,"diagnostics":{"broken":0,"kinetic_energy":0.0}}';;
    *'"cmd":"get"'*) echo '{"ok":true,"arrays":[{"name":"aperture_start","len":N_EDGES},{"name":"aperture_end","len":N_EDGES},{"name":"edge_length","len":N_EDGES},{"name":"broken","len":N_EDGES}]}'; head -c E4_BYTES /dev/zero;;
    *'"cmd":"end"'*) echo '{"ok":true}'; exit 0;;
    *) echo '{"ok":false,"error":"what?"}';;
  esac
done
exit 1"#
        .replace("P_BYTES", &(8 * N_NODES).to_string())
        .replace("E4_BYTES", &(4 * 8 * N_EDGES).to_string())
        .replace("N_EDGES", &N_EDGES.to_string());
    let path = scene("flow1d.toml");
    let model = Model::load(&path).unwrap();
    let net = network_file(&model, "solid");
    let mut p =
        ExternalParticipant::spawn(&script, Role::Solid, &path, &net, N_NODES, N_EDGES).unwrap();
    assert_eq!(p.role(), Role::Solid);
    let mut ex = Exchange::sized(N_EDGES, N_NODES);
    ex.broken[3] = true;
    ex.edge_length[3] = 1.0;
    p.get_outputs(&mut ex).unwrap();
    assert!(ex.broken.iter().all(|&b| !b) && ex.edge_length.iter().all(|&l| l == 0.0));
    let dt = p.step(&ex).unwrap().unwrap();
    assert_eq!(dt.to_bits(), 0x3e90c6f7a0b5ed8d);
    p.set_inputs(&ex).unwrap();
    p.advance(&window(1, 0, (0.0, 5.0 * dt), 5, dt)).unwrap();
    assert_eq!(p.diagnostics().broken, Some(0));
    assert_eq!(p.diagnostics().kinetic_energy, Some(0.0));
    p.get_outputs(&mut ex).unwrap();
    p.finish().unwrap();
}
