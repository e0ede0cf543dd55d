//! The external-process participant: any executable that speaks the `fdem_external` protocol
//! (`docs/external.md`) on its stdin/stdout plays the fluid (or the solid) of a run, so a model
//! in any language can be coupled without FMI.
//!
//! The command line runs through `sh -c` in its own process group, with its stderr inherited
//! (the child's logs appear in the user's terminal). Two threads move the bytes: one writes the
//! requests to the child's stdin, one reads and frames its answers ([`Message::read_from`]) and
//! hands them over a channel, so every answer is awaited with a timeout and a child that hangs,
//! dies or talks nonsense gives one clear error — naming the command line, the request and the
//! problem — instead of a hang or a panic. After an error the child is killed and the
//! participant refuses further requests. Dropping the participant kills the child's process
//! group unless [`Participant::finish`] ended it cleanly.

use crate::participant::{Diagnostics, Exchange, Participant, Role, Window};
use fdem_scene::exchange::{self as ex, Message};
use fdem_scene::{Error, Result};
use std::io::{BufReader, Read, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// How long the coupler waits for any one answer by default (init may load a large scene).
pub const DEFAULT_TIMEOUT: Duration = Duration::from_secs(600);
/// Environment variable that overrides [`DEFAULT_TIMEOUT`] for [`ExternalParticipant::spawn`],
/// in seconds (so `fdem run --fluid-exec` and `fdem replay --exec` can be given one).
pub const TIMEOUT_ENV: &str = "FDEM_EXTERNAL_TIMEOUT";

/// The answer timeout: `FDEM_EXTERNAL_TIMEOUT` seconds if set, else [`DEFAULT_TIMEOUT`].
pub fn timeout_from_env() -> Result<Duration> {
    match std::env::var(TIMEOUT_ENV) {
        Err(_) => Ok(DEFAULT_TIMEOUT),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s.is_finite() && s > 0.0 && s < 1e9 => Ok(Duration::from_secs_f64(s)),
            _ => Err(Error::Other(format!(
                "{TIMEOUT_ENV} = {v:?}: must be a number of seconds > 0"
            ))),
        },
    }
}
/// How long a child may take to exit after answering `end`.
const EXIT_GRACE: Duration = Duration::from_secs(10);

type Answer = std::io::Result<Option<Message>>;

/// A participant running in another process (or behind any byte streams, see
/// [`ExternalParticipant::connect`]).
pub struct ExternalParticipant {
    role: Role,
    /// The command line, or the label of the streams, for messages.
    command: String,
    /// The name the child gave in its `init` answer.
    name: String,
    n_nodes: usize,
    n_edges: usize,
    timeout: Duration,
    requests: Option<Sender<Vec<u8>>>,
    answers: Receiver<Answer>,
    write_error: Arc<Mutex<Option<String>>>,
    child: Option<Child>,
    /// Set after an error or after `end`: no further requests.
    closed: Option<String>,
    diagnostics: Diagnostics,
}

/// What the `init` request carries.
#[derive(Debug, Clone)]
pub struct Init<'a> {
    pub role: Role,
    /// The scene file (made absolute).
    pub scene: &'a Path,
    /// The network file `fdem.network.v1` written by the coupler (made absolute).
    pub network: &'a Path,
    pub n_nodes: usize,
    pub n_edges: usize,
}

impl ExternalParticipant {
    /// Starts `command` (run by `sh -c`) and initialises it for `role`, waiting at most
    /// [`timeout_from_env`] for each answer. `network_json_path` must exist: write it with
    /// [`fdem_scene::exchange::write_network_json`].
    pub fn spawn(
        command: &str,
        role: Role,
        scene_path: &Path,
        network_json_path: &Path,
        n_nodes: usize,
        n_edges: usize,
    ) -> Result<ExternalParticipant> {
        ExternalParticipant::spawn_with_timeout(
            command,
            &Init {
                role,
                scene: scene_path,
                network: network_json_path,
                n_nodes,
                n_edges,
            },
            timeout_from_env()?,
        )
    }

    /// [`ExternalParticipant::spawn`] with a chosen timeout per answer.
    pub fn spawn_with_timeout(
        command: &str,
        init: &Init,
        timeout: Duration,
    ) -> Result<ExternalParticipant> {
        let fail =
            |m: String| Error::Other(format!("external {} `{command}`: {m}", init.role.name()));
        if command.trim().is_empty() {
            return Err(fail("the command line is empty".into()));
        }
        let mut cmd = Command::new("sh");
        cmd.arg("-c")
            .arg(command)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit());
        #[cfg(unix)]
        {
            use std::os::unix::process::CommandExt;
            cmd.process_group(0);
        }
        let mut child = cmd
            .spawn()
            .map_err(|e| fail(format!("cannot start `sh -c`: {e}")))?;
        let (Some(stdin), Some(stdout)) = (child.stdin.take(), child.stdout.take()) else {
            kill_group(&mut child);
            return Err(fail("no pipes to the child".into()));
        };
        let mut p = ExternalParticipant::over(
            command,
            init.role,
            Box::new(stdout),
            Box::new(stdin),
            timeout,
        );
        p.child = Some(child);
        p.init(init)?;
        Ok(p)
    }

    /// A participant that talks to a server over the given streams (`from_server` carries its
    /// answers, `to_server` our requests) instead of a child process: a socket, a pipe pair, or a
    /// server on a thread in tests. `label` names it in messages.
    pub fn connect(
        label: &str,
        init: &Init,
        from_server: Box<dyn Read + Send>,
        to_server: Box<dyn Write + Send>,
        timeout: Duration,
    ) -> Result<ExternalParticipant> {
        let mut p = ExternalParticipant::over(label, init.role, from_server, to_server, timeout);
        p.init(init)?;
        Ok(p)
    }

    fn over(
        command: &str,
        role: Role,
        from: Box<dyn Read + Send>,
        mut to: Box<dyn Write + Send>,
        timeout: Duration,
    ) -> ExternalParticipant {
        let (req_tx, req_rx) = mpsc::channel::<Vec<u8>>();
        let write_error = Arc::new(Mutex::new(None));
        let werr = write_error.clone();
        std::thread::Builder::new()
            .name("fdem-external-writer".into())
            .spawn(move || {
                for buf in req_rx {
                    if let Err(e) = to.write_all(&buf).and_then(|_| to.flush()) {
                        if let Ok(mut w) = werr.lock() {
                            *w = Some(e.to_string());
                        }
                        break;
                    }
                }
                // Dropping `to` closes the child's stdin.
            })
            .ok();
        let (ans_tx, ans_rx) = mpsc::channel::<Answer>();
        std::thread::Builder::new()
            .name("fdem-external-reader".into())
            .spawn(move || {
                let mut r = BufReader::with_capacity(1 << 16, from);
                loop {
                    let m = Message::read_from(&mut r);
                    let more = matches!(m, Ok(Some(_)));
                    if ans_tx.send(m).is_err() || !more {
                        break;
                    }
                }
            })
            .ok();
        ExternalParticipant {
            role,
            command: command.to_string(),
            name: String::new(),
            n_nodes: 0,
            n_edges: 0,
            timeout,
            requests: Some(req_tx),
            answers: ans_rx,
            write_error,
            child: None,
            closed: None,
            diagnostics: Diagnostics::default(),
        }
    }

    fn init(&mut self, init: &Init) -> Result<()> {
        self.n_nodes = init.n_nodes;
        self.n_edges = init.n_edges;
        let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
        let msg = Message::command("init")
            .with(ex::PROTOCOL, ex::VERSION)
            .with("role", init.role.name())
            .with("scene", abs(init.scene).to_string_lossy().into_owned())
            .with("network", abs(init.network).to_string_lossy().into_owned())
            .with("n_nodes", init.n_nodes as u64)
            .with("n_edges", init.n_edges as u64);
        let answer = self.call("init", msg)?;
        if let Some(v) = answer.u64(ex::PROTOCOL) {
            if v != ex::VERSION {
                return Err(self.fail(
                    "init",
                    format!(
                        "the child speaks {} version {v}, the coupler version {}",
                        ex::PROTOCOL,
                        ex::VERSION
                    ),
                ));
            }
        }
        self.name = answer.str("name").unwrap_or("").to_string();
        Ok(())
    }

    /// The timeout per answer.
    pub fn timeout(&self) -> Duration {
        self.timeout
    }
    pub fn set_timeout(&mut self, timeout: Duration) {
        self.timeout = timeout;
    }
    /// The name the child gave itself in its `init` answer.
    pub fn name(&self) -> &str {
        &self.name
    }
    /// The command line.
    pub fn command(&self) -> &str {
        &self.command
    }

    /// An error naming the command line and the request; closes the link (kills the child).
    fn fail(&mut self, what: &str, problem: String) -> Error {
        let text = format!(
            "external {} `{}`: `{what}`: {problem}",
            self.role.name(),
            self.command
        );
        self.shut_down();
        self.closed = Some(format!("`{what}` failed"));
        Error::Other(text)
    }

    /// Sends a request and waits for its answer; `ok: false`, garbage, an early exit or a
    /// timeout is an error.
    fn call(&mut self, what: &str, msg: Message) -> Result<Message> {
        if let Some(c) = &self.closed {
            return Err(Error::Other(format!(
                "external {} `{}`: `{what}`: the participant is closed ({c})",
                self.role.name(),
                self.command
            )));
        }
        // Strictly request–answer: anything already waiting was never asked for.
        if let Ok(stray) = self.answers.try_recv() {
            let p = match stray {
                Ok(Some(m)) => format!(
                    "the child sent a message nobody asked for: {}",
                    header_excerpt(&m)
                ),
                Ok(None) => self.exited("without answering"),
                Err(e) => format!("the child's output is not a protocol message: {e}{STDOUT_HINT}"),
            };
            return Err(self.fail(what, p));
        }
        let sent = self
            .requests
            .as_ref()
            .map(|tx| tx.send(msg.encode()).is_ok())
            .unwrap_or(false);
        let answer = self.answers.recv_timeout(self.timeout);
        let answer = match answer {
            Ok(Ok(Some(m))) => m,
            Ok(Ok(None)) | Err(RecvTimeoutError::Disconnected) => {
                let p = self.exited("without answering");
                return Err(self.fail(what, p));
            }
            Ok(Err(e)) => {
                let p = if e.kind() == std::io::ErrorKind::UnexpectedEof {
                    format!("{e} ({})", self.exited("mid-message"))
                } else {
                    format!("the answer is not a protocol message: {e}{STDOUT_HINT}")
                };
                return Err(self.fail(what, p));
            }
            Err(RecvTimeoutError::Timeout) => {
                let mut p = format!(
                    "no answer within {} s (the timeout); the child was killed",
                    self.timeout.as_secs_f64()
                );
                if !sent {
                    p.push_str(" (the request could not be written)");
                }
                return Err(self.fail(what, p));
            }
        };
        match answer.header.get("ok").and_then(|v| v.as_bool()) {
            Some(true) => Ok(answer),
            Some(false) => {
                let e = answer
                    .str("error")
                    .map(str::to_string)
                    .unwrap_or_else(|| "(no error text)".into());
                Err(self.fail(what, format!("the child refused: {e}")))
            }
            None => Err(self.fail(
                what,
                format!(
                    "the answer has no \"ok\": true/false: {}",
                    header_excerpt(&answer)
                ),
            )),
        }
    }

    /// Why the stream ended: the child's exit status if it exited (waits briefly for it).
    fn exited(&mut self, when: &str) -> String {
        let werr = self
            .write_error
            .lock()
            .ok()
            .and_then(|w| w.clone())
            .map(|e| format!("; writing to it failed: {e}"))
            .unwrap_or_default();
        let Some(child) = self.child.as_mut() else {
            return format!("the server closed the connection {when}{werr}");
        };
        let deadline = Instant::now() + Duration::from_secs(2);
        loop {
            match child.try_wait() {
                Ok(Some(st)) => {
                    let status = match st.code() {
                        Some(127) => "exit status 127: command not found".to_string(),
                        Some(126) => "exit status 126: not executable".to_string(),
                        Some(c) => format!("exit status {c}"),
                        None => st.to_string(),
                    };
                    self.child = None;
                    return format!("the child exited {when} ({status}){werr}");
                }
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                _ => return format!("the child closed its stdout {when}{werr}"),
            }
        }
    }

    /// Closes the child's stdin and kills its process group if it is still running.
    fn shut_down(&mut self) {
        self.requests = None;
        if let Some(mut c) = self.child.take() {
            if !matches!(c.try_wait(), Ok(Some(_))) {
                kill_group(&mut c);
            }
        }
    }

    fn check_len(&mut self, what: &str, name: &str, got: usize) -> Result<()> {
        let want = ex::variable(name)
            .map(|v| ex::expected_len(v, self.n_nodes, self.n_edges))
            .unwrap_or(0);
        if got != want {
            return Err(self.fail(
                what,
                format!("array `{name}` has {got} values, the network needs {want}"),
            ));
        }
        Ok(())
    }

    /// `get` of `names`; checks that the answer carries exactly these arrays, sized right.
    fn get(&mut self, names: &[&str]) -> Result<Message> {
        let msg = Message::command("get").with("names", names.to_vec());
        let answer = self.call("get", msg)?;
        let got: Vec<&str> = answer.arrays.iter().map(|a| a.name.as_str()).collect();
        if got != names {
            return Err(self.fail(
                "get",
                format!("the answer carries arrays {got:?}, the coupler asked for {names:?}"),
            ));
        }
        let lens: Vec<(String, usize)> = answer
            .arrays
            .iter()
            .map(|a| (a.name.clone(), a.values.len()))
            .collect();
        for (name, n) in lens {
            self.check_len("get", &name, n)?;
        }
        Ok(answer)
    }

    /// Diagnostics of an `advance` answer (absent = unknown) or of a `get` answer (absent =
    /// unchanged; lets a model report those of its initial state, window 0).
    fn read_diagnostics(&mut self, answer: &Message, cmd: &str) -> Result<()> {
        let Some(d) = answer.header.get("diagnostics") else {
            if cmd == "advance" {
                self.diagnostics = Diagnostics::default();
            }
            return Ok(());
        };
        let Some(d) = d.as_object() else {
            return Err(self.fail(
                cmd,
                format!("`diagnostics` = {d}: must be an object of numbers"),
            ));
        };
        let num = |k: &str| ex::get_f64(d, k);
        let parsed = (|| -> std::result::Result<Diagnostics, String> {
            Ok(Diagnostics {
                broken: num("broken")?.map(|x| x.max(0.0) as u64),
                kinetic_energy: num("kinetic_energy")?,
                injection_pressure: num("injection_pressure")?,
                injected_volume: num("injected_volume")?,
                wetted_length: num("wetted_length")?,
            })
        })();
        match parsed {
            Ok(p) => {
                self.diagnostics = p;
                Ok(())
            }
            Err(e) => Err(self.fail(cmd, format!("diagnostics: {e}"))),
        }
    }
}

const STDOUT_HINT: &str =
    " (the child's stdout carries only protocol messages: it must write its logs to stderr)";

/// The start of a header, for messages.
fn header_excerpt(m: &Message) -> String {
    let s = serde_json::Value::Object(m.header.clone()).to_string();
    if s.chars().count() > 160 {
        format!("{}…", s.chars().take(160).collect::<String>())
    } else {
        s
    }
}

#[cfg(unix)]
extern "C" {
    fn kill(pid: i32, sig: i32) -> i32;
}

/// Kills the child's whole process group (the `sh` and what it started), then reaps the child.
fn kill_group(child: &mut Child) {
    #[cfg(unix)]
    {
        // The child leads its own group (process_group(0)) and is not reaped yet, so its pid
        // still names that group.
        if let Ok(pid) = i32::try_from(child.id()) {
            // SAFETY: kill(2) has no memory effects; a negative pid addresses the group.
            unsafe {
                kill(-pid, 9);
            }
        }
    }
    let _ = child.kill();
    let _ = child.wait();
}

impl Participant for ExternalParticipant {
    fn role(&self) -> Role {
        self.role
    }

    fn label(&self) -> String {
        if self.name.is_empty() {
            format!("external {}: {}", self.role.name(), self.command)
        } else {
            format!(
                "external {}: {} ({})",
                self.role.name(),
                self.command,
                self.name
            )
        }
    }

    /// Solids: `step` with the current pressure; the answer's `dt` (s, > 0), or none if it
    /// gives `null` / no `dt`. Fluids: no request, `None`.
    fn step(&mut self, exchange: &Exchange) -> Result<Option<f64>> {
        if self.role == Role::Fluid {
            return Ok(None);
        }
        self.check_len("step", ex::PRESSURE, exchange.pressure.len())?;
        let msg = Message::command("step").with_array(ex::PRESSURE, exchange.pressure.clone());
        let answer = self.call("step", msg)?;
        match answer.f64("dt") {
            Ok(None) => Ok(None),
            Ok(Some(dt)) if dt.is_finite() && dt > 0.0 => Ok(Some(dt)),
            Ok(Some(dt)) => {
                Err(self.fail("step", format!("dt = {dt}: must be a finite step > 0 s")))
            }
            Err(e) => Err(self.fail("step", e)),
        }
    }

    fn set_inputs(&mut self, exchange: &Exchange) -> Result<()> {
        let msg = match self.role {
            Role::Fluid => {
                for (name, n) in [
                    (ex::APERTURE_START, exchange.aperture_start.len()),
                    (ex::APERTURE_END, exchange.aperture_end.len()),
                    (ex::EDGE_LENGTH, exchange.edge_length.len()),
                    (ex::BROKEN, exchange.broken.len()),
                ] {
                    self.check_len("set", name, n)?;
                }
                Message::command("set")
                    .with_array(ex::APERTURE_START, exchange.aperture_start.clone())
                    .with_array(ex::APERTURE_END, exchange.aperture_end.clone())
                    .with_array(ex::EDGE_LENGTH, exchange.edge_length.clone())
                    .with_array(ex::BROKEN, ex::bools_to_f64(&exchange.broken))
            }
            Role::Solid => {
                self.check_len("set", ex::PRESSURE, exchange.pressure.len())?;
                Message::command("set").with_array(ex::PRESSURE, exchange.pressure.clone())
            }
        };
        self.call("set", msg).map(|_| ())
    }

    fn advance(&mut self, w: &Window) -> Result<()> {
        let msg = Message::command("advance")
            .with("window", w.index)
            .with("iteration", w.iteration)
            .with_f64("t0", w.t0)
            .with_f64("t1", w.t1)
            .with("steps", w.steps)
            .with_f64("dt", w.dt);
        let answer = self.call("advance", msg)?;
        self.read_diagnostics(&answer, "advance")
    }

    fn get_outputs(&mut self, exchange: &mut Exchange) -> Result<()> {
        match self.role {
            Role::Fluid => {
                let mut a = self.get(&ex::FLUID_OUTPUTS)?;
                self.read_diagnostics(&a, "get")?;
                exchange.pressure = std::mem::take(&mut a.arrays[0].values);
            }
            Role::Solid => {
                let mut a = self.get(&ex::SOLID_OUTPUTS)?;
                self.read_diagnostics(&a, "get")?;
                let broken = match ex::f64_to_bools(ex::BROKEN, &a.arrays[3].values) {
                    Ok(b) => b,
                    Err(e) => return Err(self.fail("get", e)),
                };
                exchange.aperture_start = std::mem::take(&mut a.arrays[0].values);
                exchange.aperture_end = std::mem::take(&mut a.arrays[1].values);
                exchange.edge_length = std::mem::take(&mut a.arrays[2].values);
                exchange.broken = broken;
            }
        }
        Ok(())
    }

    fn diagnostics(&self) -> Diagnostics {
        self.diagnostics
    }

    /// Sends `end`, waits for its answer and for the child to exit with status 0.
    fn finish(&mut self) -> Result<()> {
        if self.closed.is_some() {
            return Ok(());
        }
        self.call("end", Message::command("end"))?;
        self.requests = None; // closes the child's stdin
        self.closed = Some("ended".into());
        let Some(mut child) = self.child.take() else {
            return Ok(());
        };
        let deadline = Instant::now() + EXIT_GRACE;
        loop {
            match child.try_wait() {
                Ok(Some(st)) if st.success() => return Ok(()),
                Ok(Some(st)) => {
                    return Err(Error::Other(format!(
                        "external {} `{}`: the child answered `end` but exited with {st}",
                        self.role.name(),
                        self.command
                    )))
                }
                Ok(None) if Instant::now() < deadline => {
                    std::thread::sleep(Duration::from_millis(10))
                }
                _ => {
                    kill_group(&mut child);
                    return Err(Error::Other(format!(
                        "external {} `{}`: the child answered `end` but did not exit within {} s; it was killed",
                        self.role.name(),
                        self.command,
                        EXIT_GRACE.as_secs()
                    )));
                }
            }
        }
    }
}

impl Drop for ExternalParticipant {
    fn drop(&mut self) {
        self.shut_down();
    }
}
