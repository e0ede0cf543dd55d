//! Restart files of `fdem run --checkpoint-every N` and `fdem run --resume DIR`
//! (docs/reliability.md).
//!
//! Every N sync windows the run writes `checkpoint.json` into its output folder: the states of
//! the solid, the fluid and the coupler after that window, the run's own progress (outputs
//! written, next output time), its settings, and a SHA-256 of the scene text. The file is
//! written to a temporary file in the same folder, synced and renamed over the old one, so a
//! run killed at any point leaves either the old or the new checkpoint, whole.
//!
//! Layout: one header line `fdem-checkpoint <format> sha256=<hex of the rest>`, then the JSON
//! body (serde_json with `float_roundtrip`: every f64 comes back bit for bit). The checksum
//! catches damage that still parses; the format number refuses files of another layout.

use crate::scheme::CouplerState;
use fdem_scene::{Error, Result};
use sha2::{Digest, Sha256};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of the checkpoint in the output folder.
pub const FILE: &str = "checkpoint.json";
const MAGIC: &str = "fdem-checkpoint";
/// Layout of the file; bump it when [`Checkpoint`] changes.
pub const FORMAT: u32 = 1;

/// The run settings a resumed run keeps (the ones that change results or outputs).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Settings {
    /// The scene as given on the command line (reported in summary.json) and its absolute path
    /// (what a resumed run loads).
    pub scene: PathBuf,
    pub scene_path: PathBuf,
    pub max_steps: Option<u64>,
    pub sync_steps: Option<u64>,
    pub output_every: Option<u64>,
    pub no_log: bool,
    pub no_timing: bool,
    /// Windows between checkpoints.
    pub checkpoint_every: u64,
}

/// Everything a run needs to continue after a window.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Checkpoint {
    /// Version of fdem that wrote it (a resumed run must be the same build to continue the
    /// run bit for bit).
    pub fdem_version: String,
    /// SHA-256 of the scene text, hex.
    pub scene_sha256: String,
    pub settings: Settings,
    /// The last window done (the log keeps windows 0..=window).
    pub window: u64,
    pub coupler: CouplerState,
    pub solid: serde_json::Value,
    pub fluid: Option<serde_json::Value>,
    /// `outputs` of summary.json so far.
    pub outputs: Vec<serde_json::Value>,
    /// Simulated time of the next field output with `[output] interval`, s.
    pub next_output: f64,
    /// The fracture-path tracker (`paths.rs`); absent in checkpoints of older builds.
    #[serde(default)]
    pub fractures: Option<serde_json::Value>,
    /// Wall time of the run up to the checkpoint, s (summary.json reports the sum over the
    /// sessions of a resumed run).
    pub wall_s: f64,
}

/// SHA-256 of `text`, hex.
pub fn sha256(text: &[u8]) -> String {
    Sha256::digest(text)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Writes `cp` to `dir/checkpoint.json` atomically (temporary file, fsync, rename, fsync of the
/// folder).
pub fn write(dir: &Path, cp: &Checkpoint) -> Result<()> {
    let body = serde_json::to_vec(cp).map_err(|e| Error::Other(format!("checkpoint: {e}")))?;
    let path = dir.join(FILE);
    let tmp = dir.join(format!("{FILE}.tmp"));
    let io = |p: &Path| {
        let p = p.to_path_buf();
        move |e| Error::io(&p, e)
    };
    let mut f = std::fs::File::create(&tmp).map_err(io(&tmp))?;
    writeln!(f, "{MAGIC} {FORMAT} sha256={}", sha256(&body)).map_err(io(&tmp))?;
    f.write_all(&body).map_err(io(&tmp))?;
    f.sync_all().map_err(io(&tmp))?;
    drop(f);
    std::fs::rename(&tmp, &path).map_err(io(&path))?;
    // The rename itself is on disk once the folder is synced.
    std::fs::File::open(dir)
        .and_then(|d| d.sync_all())
        .map_err(io(dir))
}

/// Reads the checkpoint of the output folder `dir`, refusing a missing, damaged or foreign one
/// with a message naming the file and the problem.
pub fn read(dir: &Path) -> Result<Checkpoint> {
    let path = dir.join(FILE);
    let bad = |msg: String| Error::Other(format!("{}: {msg}", path.display()));
    let buf = match std::fs::read(&path) {
        Ok(b) => b,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(bad(format!(
                "no checkpoint: the run in {} wrote none (was it started with --checkpoint-every, and killed after its first checkpoint?)",
                dir.display()
            )))
        }
        Err(e) => return Err(Error::io(&path, e)),
    };
    let nl = buf
        .iter()
        .position(|&b| b == b'\n')
        .ok_or_else(|| bad("not a checkpoint (no header line)".into()))?;
    let header = String::from_utf8_lossy(&buf[..nl]);
    let body = &buf[nl + 1..];
    let mut parts = header.split(' ');
    if parts.next() != Some(MAGIC) {
        return Err(bad(format!(
            "not a checkpoint (header `{header}`, expected `{MAGIC} …`)"
        )));
    }
    let format = parts.next().unwrap_or("");
    if format != FORMAT.to_string() {
        return Err(bad(format!(
            "checkpoint format {format}, this fdem reads format {FORMAT}: resume with the fdem that wrote it, or start the run again"
        )));
    }
    let sum = parts.next().and_then(|s| s.strip_prefix("sha256="));
    if sum != Some(sha256(body).as_str()) {
        return Err(bad(
            "the checkpoint is damaged (its SHA-256 does not match its contents): start the run again".into(),
        ));
    }
    let cp: Checkpoint =
        serde_json::from_slice(body).map_err(|e| bad(format!("unreadable checkpoint: {e}")))?;
    if cp.fdem_version != env!("CARGO_PKG_VERSION") {
        return Err(bad(format!(
            "written by fdem {}, this is fdem {}: a run continues bit for bit only with the build that started it",
            cp.fdem_version,
            env!("CARGO_PKG_VERSION")
        )));
    }
    Ok(cp)
}

/// Refuses to resume when the scene file is not the one the run started with.
pub fn check_scene(cp: &Checkpoint, dir: &Path, text: &[u8]) -> Result<()> {
    let now = sha256(text);
    if now != cp.scene_sha256 {
        return Err(Error::Other(format!(
            "{}: the scene file changed since the run in {} started (SHA-256 {} then, {now} now): a resumed run must use the scene it started with; restore it or start the run again",
            cp.settings.scene_path.display(),
            dir.display(),
            cp.scene_sha256
        )));
    }
    Ok(())
}
