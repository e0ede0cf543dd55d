//! `fdem-fluid --serve`: our [`FluidSolver`] behind the external-process protocol
//! (`fdem_external` v1, `docs/external.md`), so the coupler can run it as a separate process
//! exactly as it runs a user's fluid model. The answers are bit-identical to the in-process
//! solver's: the arrays cross as raw f64, the times through their exact `_bits` fields.
//!
//! Commands: `init` (loads the scene named in it, checks the network sizes), `set` (the four
//! solid arrays → [`FluidSolver::set_apertures`]), `advance` (→ [`FluidSolver::advance`];
//! iteration > 0 of a window first returns to the state at the window's start, for implicit
//! coupling), `get` (`pressure`), `end`. A command that fails is answered `{"ok": false,
//! "error": …}` and the server keeps serving; a message it cannot frame ends it with an error.

use crate::solver::{FluidSolver, FluidState};
use fdem_scene::exchange::{self as ex, Message};
use fdem_scene::scene::FluidScheme;
use fdem_scene::{Error, Model, Result};
use std::io::{BufRead, Write};

/// Overrides of the scene's fluid options (the `--scheme` / `--dt` of `fdem-fluid`).
#[derive(Debug, Clone, Default)]
pub struct ServeOptions {
    pub scheme: Option<FluidScheme>,
    pub dt: Option<f64>,
}

struct Session {
    solver: FluidSolver,
    /// State at the start of the window being iterated: (window, snapshot).
    checkpoint: Option<(u64, FluidState)>,
}

/// Serves one session on `input` / `output` until `end` (Ok) or the end of `input` before it
/// (Err). Logs go to stderr only; `output` carries nothing but protocol messages.
pub fn serve(input: &mut impl BufRead, output: &mut impl Write, opts: &ServeOptions) -> Result<()> {
    let mut session: Option<Session> = None;
    loop {
        let msg = match Message::read_from(input) {
            Ok(Some(m)) => m,
            Ok(None) => {
                return Err(Error::Other(
                    "the coupler closed the connection without `end`".into(),
                ))
            }
            Err(e) => {
                let text = format!("cannot read the message: {e}");
                // Try to tell the coupler; the stream is out of step, so stop either way.
                let _ = Message::error(text.clone()).write_to(output);
                return Err(Error::Other(text));
            }
        };
        let cmd = msg.cmd().unwrap_or("").to_string();
        let reply = match handle(&cmd, &msg, &mut session, opts) {
            Ok(r) => r,
            Err(e) => Message::error(e),
        };
        reply
            .write_to(output)
            .map_err(|e| Error::Other(format!("cannot write the answer to `{cmd}`: {e}")))?;
        if cmd == "end" {
            return Ok(());
        }
    }
}

fn handle(
    cmd: &str,
    msg: &Message,
    session: &mut Option<Session>,
    opts: &ServeOptions,
) -> std::result::Result<Message, String> {
    if cmd == "init" {
        if session.is_some() {
            return Err("`init` twice in one session".into());
        }
        *session = Some(init(msg, opts)?);
        return Ok(Message::ok().with("name", "fdem-fluid"));
    }
    if cmd == "end" {
        return Ok(Message::ok());
    }
    let s = session
        .as_mut()
        .ok_or_else(|| format!("`{cmd}` before `init`"))?;
    match cmd {
        "set" => {
            let n_edges = s.solver.network().n_edges();
            for a in &msg.arrays {
                if !ex::SOLID_OUTPUTS.contains(&a.name.as_str()) {
                    return Err(format!(
                        "`set`: unknown array `{}` for a fluid (expected {})",
                        a.name,
                        ex::SOLID_OUTPUTS.join(", ")
                    ));
                }
            }
            let get = |name: &str| -> std::result::Result<&[f64], String> {
                let v = msg.array(name).ok_or_else(|| {
                    format!(
                        "`set`: array `{name}` is missing (a fluid needs all of {})",
                        ex::SOLID_OUTPUTS.join(", ")
                    )
                })?;
                if v.len() != n_edges {
                    return Err(format!(
                        "`set`: array `{name}` has {} values, the network has {n_edges} edges",
                        v.len()
                    ));
                }
                Ok(v)
            };
            let start = get(ex::APERTURE_START)?;
            let end = get(ex::APERTURE_END)?;
            let length = get(ex::EDGE_LENGTH)?;
            let broken = ex::f64_to_bools(ex::BROKEN, get(ex::BROKEN)?)?;
            s.solver
                .set_apertures(start, end, length, &broken)
                .map_err(|e| e.to_string())?;
            Ok(Message::ok())
        }
        "advance" => {
            let window = msg
                .u64("window")
                .ok_or("`advance`: `window` must be an integer ≥ 0")?;
            let iteration = msg.u64("iteration").unwrap_or(0);
            let t0 = msg.f64("t0")?.ok_or("`advance`: `t0` is missing")?;
            let t1 = msg.f64("t1")?.ok_or("`advance`: `t1` is missing")?;
            if iteration == 0 {
                s.checkpoint = Some((window, s.solver.checkpoint()));
            } else {
                match &s.checkpoint {
                    Some((w, state)) if *w == window => {
                        s.solver.restore(state).map_err(|e| e.to_string())?
                    }
                    _ => {
                        return Err(format!(
                            "`advance`: iteration {iteration} of window {window} without its iteration 0"
                        ))
                    }
                }
            }
            s.solver.advance(t0, t1).map_err(|e| e.to_string())?;
            Ok(Message::ok().with("diagnostics", diagnostics(&s.solver)))
        }
        "get" => {
            let names = names_of(msg)?;
            let mut reply = Message::ok().with("diagnostics", diagnostics(&s.solver));
            for n in names {
                if n != ex::PRESSURE {
                    return Err(format!(
                        "`get`: a fluid has no output `{n}` (it has {})",
                        ex::FLUID_OUTPUTS.join(", ")
                    ));
                }
                reply = reply.with_array(ex::PRESSURE, s.solver.pressure().to_vec());
            }
            Ok(reply)
        }
        "step" => {
            Err("`step`: a fluid has no time step to propose (only solids answer `step`)".into())
        }
        "" => Err("the message has no `cmd`".into()),
        other => Err(format!(
            "unknown command `{other}` (expected init, set, advance, get or end)"
        )),
    }
}

fn names_of(msg: &Message) -> std::result::Result<Vec<String>, String> {
    let list = msg
        .header
        .get("names")
        .and_then(|v| v.as_array())
        .ok_or("`get`: `names` must be a list of array names")?;
    list.iter()
        .map(|v| {
            v.as_str()
                .map(str::to_string)
                .ok_or_else(|| format!("`get`: name {v} is not a string"))
        })
        .collect()
}

fn init(msg: &Message, opts: &ServeOptions) -> std::result::Result<Session, String> {
    match msg.u64(ex::PROTOCOL) {
        Some(ex::VERSION) => {}
        Some(v) => {
            return Err(format!(
                "protocol version {v}: this fdem-fluid speaks {} version {}",
                ex::PROTOCOL,
                ex::VERSION
            ))
        }
        None => {
            return Err(format!(
                "`init` lacks \"{}\": {} (the protocol version)",
                ex::PROTOCOL,
                ex::VERSION
            ))
        }
    }
    match msg.str("role") {
        Some("fluid") => {}
        r => {
            return Err(format!(
                "role {r:?}: fdem-fluid can only be the fluid participant"
            ))
        }
    }
    let scene = msg
        .str("scene")
        .ok_or("`init`: `scene` (a path) is missing")?;
    let model = Model::load(scene).map_err(|e| e.to_string())?;
    let (nn, ne) = (model.network.n_nodes(), model.network.n_edges());
    let want = (msg.u64("n_nodes"), msg.u64("n_edges"));
    if want != (Some(nn as u64), Some(ne as u64)) {
        return Err(format!(
            "{scene}: the network has {nn} nodes and {ne} edges, the coupler announced n_nodes = {:?}, n_edges = {:?}",
            want.0, want.1
        ));
    }
    let mut solver = FluidSolver::new(&model).map_err(|e| e.to_string())?;
    if let Some(s) = opts.scheme {
        solver.options_mut().scheme = s;
    }
    if let Some(dt) = opts.dt {
        solver.options_mut().dt = dt;
    }
    eprintln!(
        "fdem-fluid --serve: {scene}: {nn} hydraulic nodes, {ne} edges, scheme {:?}",
        solver.options().scheme
    );
    Ok(Session {
        solver,
        checkpoint: None,
    })
}

/// The fluid's scalar diagnostics (sent with `advance` and `get` answers).
fn diagnostics(solver: &FluidSolver) -> serde_json::Map<String, serde_json::Value> {
    let mut d = serde_json::Map::new();
    ex::put_f64(&mut d, "injection_pressure", solver.injection_pressure());
    ex::put_f64(&mut d, "injected_volume", solver.injected_volume());
    ex::put_f64(&mut d, "wetted_length", solver.wetted_length());
    d
}
