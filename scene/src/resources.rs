//! Resource guards: a scene whose mesh would exceed `mesh.max_triangles`, the memory limit set
//! on the command line (`fdem --max-memory GB`, or `FDEM_MAX_MEMORY` in GB) or the memory the
//! machine has available is refused before anything is allocated, with the estimate.
//!
//! The built-in mesher's triangle count is estimated from the size field: the far-field area at
//! `mesh.size`, plus a band around every feature (fracture, well, hole wall, joint zone) where
//! the size grows from `size_near` at `grading` (integrated in closed form). A Gmsh file's count
//! is read from its `$Nodes` / `$Elements` headers before the file is parsed, and a header that
//! claims more entries than the file's bytes could hold is refused as damaged.

use crate::error::{Error, Result};
use crate::scene::Scene;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};

/// Triangles per unit area of equilateral triangles of edge h: 1 / (√3/4 h²).
const DENSITY: f64 = 2.309_401_076_758_503;

/// The built-in mesher makes more triangles than the size field's equilateral density: the
/// shipped scenes have 1.2–1.8 times it (up to 6 times for a tiny `size_near` under strong
/// grading, sneddon.toml); the estimate is scaled by the typical ratio.
const MESHER_FACTOR: f64 = 1.5;

/// Bytes of peak memory per triangle of a run (mesh, mesher, discretisation, network, solver
/// state and contact), measured as the peak resident size of `fdem run` over the triangle count
/// with a margin (docs/reliability.md).
pub const BYTES_PER_TRIANGLE: f64 = 3000.0;

/// Fixed memory of a run independent of the mesh (binary, buffers), bytes.
const BASE_BYTES: f64 = 64.0e6;

/// Memory limit from the command line, bytes; 0 = none set.
static LIMIT: AtomicU64 = AtomicU64::new(0);

/// Sets the memory limit (bytes) that every later model build is checked against; `None`
/// clears it. `fdem --max-memory GB` calls this.
pub fn set_memory_limit(bytes: Option<u64>) {
    LIMIT.store(bytes.unwrap_or(0), Ordering::Relaxed);
}

/// The memory a model may use, bytes, and where that figure comes from: the smallest of the
/// command-line limit, `FDEM_MAX_MEMORY` (GB) and the machine's available memory.
pub fn memory_limit() -> Option<(f64, String)> {
    let mut best: Option<(f64, String)> = None;
    let mut take = |v: f64, what: String| {
        if v > 0.0 && best.as_ref().is_none_or(|(b, _)| v < *b) {
            best = Some((v, what));
        }
    };
    let cli = LIMIT.load(Ordering::Relaxed);
    if cli > 0 {
        take(cli as f64, "--max-memory".into());
    }
    if let Some(gb) = std::env::var("FDEM_MAX_MEMORY")
        .ok()
        .and_then(|v| v.trim().parse::<f64>().ok())
    {
        take(gb * 1e9, "FDEM_MAX_MEMORY".into());
    }
    if let Some(avail) = available_memory() {
        take(avail, "the memory available on this machine".into());
    }
    best
}

/// `MemAvailable` of /proc/meminfo, bytes (None where there is no such file).
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// An estimate of a model's size before it is built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub triangles: f64,
    pub bytes: f64,
}

impl Estimate {
    pub fn from_triangles(triangles: f64) -> Estimate {
        Estimate {
            triangles,
            bytes: BASE_BYTES + BYTES_PER_TRIANGLE * triangles,
        }
    }
}

/// Human-readable byte count (`1.2 GB`).
pub fn human_bytes(b: f64) -> String {
    if !b.is_finite() {
        return "unbounded".into();
    }
    let units = ["B", "kB", "MB", "GB", "TB", "PB", "EB"];
    let mut v = b;
    let mut k = 0;
    while v >= 1000.0 && k + 1 < units.len() {
        v /= 1000.0;
        k += 1;
    }
    if k + 1 == units.len() && v >= 1000.0 {
        return format!("{b:.1e} B");
    }
    format!("{v:.1} {}", units[k])
}

/// Human-readable count (`2.3e12` for large ones).
pub fn human_count(n: f64) -> String {
    if !n.is_finite() {
        "unbounded".into()
    } else if n < 1e7 {
        format!("{n:.0}")
    } else {
        format!("{n:.1e}")
    }
}

/// Estimated triangle count of the built-in mesher for `scene` (validated fields assumed finite).
pub fn builtin_triangles(s: &Scene) -> f64 {
    let d = &s.domain;
    let size = s.mesh_size();
    let near = s.mesh_size_near();
    let g = s.mesh.grading;
    let holes_area: f64 = d
        .holes
        .iter()
        .map(|h| std::f64::consts::PI * h.radius * h.radius)
        .sum();
    let area = (d.width * d.height - holes_area).max(0.0);
    let mut n = area * DENSITY / (size * size);

    // Bands around features: segments (both sides, with round ends) and hole walls (one side).
    // With no grading the size stays at the feature size everywhere: the whole domain is fine.
    let mut uniform = size;
    let mut band = |length: f64, sides: f64, ends: bool, h0: f64| -> f64 {
        if !(h0 < size) {
            return 0.0;
        }
        if g <= 0.0 {
            uniform = uniform.min(h0);
            return 0.0;
        }
        let dmax = (size - h0) / g;
        // ∫0^D (sides·L + [ends] 2πr) (1/(h0+g r)² − 1/size²) dr
        let lin = sides * length * ((1.0 / h0 - 1.0 / size) / g - dmax / (size * size));
        let cap = if ends {
            2.0 * std::f64::consts::PI
                * (((size / h0).ln() + h0 / size - 1.0) / (g * g)
                    - 0.5 * dmax * dmax / (size * size))
        } else {
            0.0
        };
        DENSITY * (lin + cap).max(0.0)
    };
    for f in &s.fractures {
        let l = ((f.to[0] - f.from[0]).powi(2) + (f.to[1] - f.from[1]).powi(2)).sqrt();
        n += band(l, 2.0, true, near);
    }
    for p in &s.mesh.lines {
        let l = ((p[1][0] - p[0][0]).powi(2) + (p[1][1] - p[0][1]).powi(2)).sqrt();
        n += band(l, 2.0, true, near);
    }
    for w in &s.wells {
        for p in w.points.windows(2) {
            let l = ((p[1][0] - p[0][0]).powi(2) + (p[1][1] - p[0][1]).powi(2)).sqrt();
            n += band(l, 2.0, true, near);
        }
    }
    for h in &d.holes {
        // An explicit polygon: each wall segment is the side of at least one triangle.
        n += h.segments as f64;
        // The ring's area grows as 2π(r + d): the wall length plus the same 2πd as a segment's ends.
        n += band(2.0 * std::f64::consts::PI * h.radius, 1.0, true, near);
    }
    if s.mesh.zone_size > 0.0 {
        if let Some(j) = &s.joints {
            let zones: Vec<Vec<[f64; 2]>> = if j.zones.is_empty() {
                vec![vec![
                    d.origin,
                    [d.origin[0] + d.width, d.origin[1]],
                    [d.origin[0] + d.width, d.origin[1] + d.height],
                    [d.origin[0], d.origin[1] + d.height],
                ]]
            } else {
                j.zones.clone()
            };
            let hz = s.mesh.zone_size;
            for z in &zones {
                let (mut a2, mut perim) = (0.0, 0.0);
                for k in 0..z.len() {
                    let (p, q) = (z[k], z[(k + 1) % z.len()]);
                    a2 += p[0] * q[1] - q[0] * p[1];
                    perim += ((q[0] - p[0]).powi(2) + (q[1] - p[1]).powi(2)).sqrt();
                }
                let za = (0.5 * a2.abs()).min(area);
                if hz < size {
                    n += za * DENSITY * (1.0 / (hz * hz) - 1.0 / (size * size));
                    n += band(perim, 1.0, false, hz);
                }
            }
        }
    }
    MESHER_FACTOR
        * n.max(area * DENSITY / (uniform * uniform))
            .min(area * DENSITY / (near * near))
}

/// Refuses more than `max_triangles` (`what` says where the estimate comes from).
pub fn check_triangles(
    triangles: f64,
    max_triangles: usize,
    what: &str,
    error: impl Fn(String) -> Error,
) -> Result<()> {
    if !(triangles <= max_triangles as f64) {
        return Err(error(format!(
            "{what}: about {} triangles would exceed mesh.max_triangles = {max_triangles} (is the size in metres?)",
            human_count(triangles)
        )));
    }
    Ok(())
}

/// Refuses an estimate above the memory limit ([`memory_limit`]).
pub fn check_memory(est: Estimate, what: &str, error: impl Fn(String) -> Error) -> Result<()> {
    if let Some((limit, source)) = memory_limit() {
        if !(est.bytes <= limit) {
            return Err(error(format!(
                "{what}: about {} triangles need about {} of memory, more than the {} allowed by {}; coarsen the mesh",
                human_count(est.triangles),
                human_bytes(est.bytes),
                human_bytes(limit),
                source
            )));
        }
    }
    Ok(())
}

/// Counts a Gmsh 4.1 file declares before it is parsed: (nodes, elements), from the `$Nodes`
/// and `$Elements` headers (ASCII or binary). A claim larger than the file's bytes could hold is
/// an error naming the section.
pub fn gmsh_counts(path: &Path, bytes: &[u8]) -> Result<(u64, u64)> {
    let bad = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        message: format!("not a readable Gmsh 4.1 file: {message}"),
    };
    let binary = mesh_format(bytes).is_some_and(|(_, b)| b);
    let mut out = [0u64; 2];
    for (k, (section, min_bytes, what)) in [
        // The smallest entry: ASCII "1\n0 0 0\n" (8 bytes) or binary tag + 3 doubles (32).
        ("$Nodes", if binary { 32 } else { 8 }, "nodes"),
        // ASCII "1 1 2\n" per line element (6), binary tag + 1 node tag (16).
        ("$Elements", if binary { 16 } else { 6 }, "elements"),
    ]
    .into_iter()
    .enumerate()
    {
        let Some(at) = find(bytes, section.as_bytes()).map(|i| i + section.len()) else {
            continue;
        };
        let rest = &bytes[at..];
        let rest = rest.strip_prefix(b"\r").unwrap_or(rest);
        let rest = rest.strip_prefix(b"\n").unwrap_or(rest);
        let count = if binary {
            // numEntityBlocks, numNodes/numElements, min tag, max tag as size_t (8 bytes LE).
            match rest.get(8..16) {
                Some(b) => u64::from_le_bytes(b.try_into().unwrap_or([0; 8])),
                None => return Err(bad(format!("{section}: the section header is cut short"))),
            }
        } else {
            let line = rest.split(|&c| c == b'\n').next().unwrap_or(&[]);
            let line = String::from_utf8_lossy(line);
            let f: Vec<&str> = line.split_whitespace().collect();
            if f.len() != 4 {
                return Err(bad(format!(
                    "{section}: the section header must be 4 numbers (blocks, count, min tag, max tag), got {:?}",
                    line.trim()
                )));
            }
            let nums: Vec<Option<u64>> = f.iter().map(|v| v.parse::<u64>().ok()).collect();
            if nums.iter().any(|v| v.is_none()) {
                return Err(bad(format!(
                    "{section}: the section header must be 4 non-negative integers, got {:?}",
                    line.trim()
                )));
            }
            let (count, min, max) = (nums[1].unwrap(), nums[2].unwrap(), nums[3].unwrap());
            if count > 0 && (min == 0 || max < min) {
                return Err(bad(format!(
                    "{section}: tags must run from min ≥ 1 to max ≥ min, got {min} and {max}"
                )));
            }
            count
        };
        if count == 0 {
            return Err(bad(format!("{section}: the section declares no {what}")));
        }
        if count as f64 * min_bytes as f64 > rest.len() as f64 {
            return Err(bad(format!(
                "{section}: the header claims {} {what} but the file has only {} bytes after it (damaged or cut-short file)",
                human_count(count as f64),
                rest.len()
            )));
        }
        out[k] = count;
    }
    Ok((out[0], out[1]))
}

/// `$MeshFormat`: (version text, binary).
fn mesh_format(bytes: &[u8]) -> Option<(String, bool)> {
    let at = find(bytes, b"$MeshFormat")? + "$MeshFormat".len();
    let line = bytes[at..]
        .split(|&c| c == b'\n')
        .find(|l| !l.iter().all(|c| c.is_ascii_whitespace()))?;
    let line = String::from_utf8_lossy(line);
    let mut f = line.split_whitespace();
    let version = f.next()?.to_string();
    let binary = f.next()? == "1";
    Some((version, binary))
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    hay.windows(needle.len()).position(|w| w == needle)
}
