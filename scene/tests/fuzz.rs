//! Mutation fuzzing of the scene parser (parse, validate, mesh, discretise, network) and of the
//! Gmsh reader (read, discretise, network), seeded from the shipped scenes, the bad-input corpus
//! and the corpus meshes. No input may panic, take more than a few seconds, or allocate more
//! than [`MAX_ALLOC`] at once. Stable Rust: a seeded xorshift RNG, `catch_unwind`, and a
//! counting global allocator.
//!
//! `cargo test -p fdem-scene --test fuzz` runs a short fixed-seed pass (CI);
//! `FDEM_FUZZ_SECS=300 FDEM_FUZZ_SEED=7 cargo test -p fdem-scene --test fuzz -- --ignored --nocapture`
//! runs each fuzzer for that long (docs/reliability.md). A finding is written to
//! `$TMPDIR/fdem-fuzz/` (and the input in progress to `current.*`, so an abort leaves it too).

use fdem_scene::mesh::read_gmsh_bytes;
use fdem_scene::{parse, Discretisation, LoadedScene, Network};
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

/// A single allocation above this is a finding (a size taken from the input, unchecked).
const MAX_ALLOC: usize = 512 << 20;
/// Above this the allocator refuses (the process aborts; `current.*` holds the input).
const REFUSE_ALLOC: usize = 4 << 30;

struct Counting;
static LARGEST: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        LARGEST.fetch_max(l.size(), Ordering::Relaxed);
        if l.size() > REFUSE_ALLOC {
            return std::ptr::null_mut();
        }
        System.alloc(l)
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        System.dealloc(p, l)
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        LARGEST.fetch_max(new, Ordering::Relaxed);
        if new > REFUSE_ALLOC {
            return std::ptr::null_mut();
        }
        System.realloc(p, l, new)
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// xorshift64*.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

const INTERESTING: &[&str] = &[
    "0",
    "-0.0",
    "-1",
    "1",
    "0.5",
    "0.4999999999",
    "1e-9",
    "1e-300",
    "1e300",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "-inf",
    "18446744073709551615",
    "9223372036854775807",
    "4294967296",
    "1000000000000",
    "2",
    "3",
    "\"x\"",
    "[]",
    "[0.0, 0.0]",
    "{}",
    "true",
    "hole:0",
    "fracture:9",
];

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The unit square of `gmsh_import.rs`: 5 nodes, 4 triangles, bottom/left/fracture/joints.
const SQUARE_MSH: &str = "$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$PhysicalNames\n4\n1 1 \"bottom\"\n1 2 \"left\"\n1 3 \"fracture:0\"\n2 4 \"joints\"\n$EndPhysicalNames\n$Entities\n0 3 1 0\n1 0 0 0 1 0 0 1 1 0\n2 0 0 0 0 1 0 1 2 0\n3 0 0 0 0.5 0.5 0 1 3 0\n1 0 0 0 1 1 0 1 4 0\n$EndEntities\n$Nodes\n2 5 1 5\n0 1 0 4\n1\n2\n3\n4\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n2 1 0 1\n5\n0.5 0.5 0\n$EndNodes\n$Elements\n4 7 1 7\n1 1 1 1\n1 1 2\n1 2 1 1\n2 4 1\n1 3 1 1\n3 1 5\n2 1 2 4\n4 1 5 2\n5 2 5 3\n6 3 5 4\n7 4 5 1\n$EndElements\n";

/// Seeds: (good inputs — shipped scenes and meshes —, bad ones — the corpus).
fn seeds(ext: &str) -> (Vec<Vec<u8>>, Vec<Vec<u8>>) {
    let (mut good, mut bad) = (vec![], vec![]);
    if ext == "msh" {
        good.push(SQUARE_MSH.as_bytes().to_vec());
    }
    for dir in ["scenes", "tests/bad", "tests/bad/msh"] {
        let Ok(rd) = std::fs::read_dir(root().join(dir)) else {
            continue;
        };
        let mut files: Vec<PathBuf> = rd.map(|e| e.unwrap().path()).collect();
        files.sort();
        for p in files {
            if p.extension().is_some_and(|e| e == ext) {
                let data = std::fs::read(&p).unwrap();
                if dir == "scenes" {
                    good.push(data);
                } else {
                    bad.push(data);
                }
            }
        }
    }
    assert!(!good.is_empty() && !bad.is_empty());
    (good, bad)
}

/// One random edit of `data` (byte, token, range or splice level).
fn mutate(rng: &mut Rng, data: &mut Vec<u8>, pool: &[Vec<u8>]) {
    let n = data.len();
    match rng.below(10) {
        0 if n > 0 => {
            let i = rng.below(n);
            data[i] ^= 1 << rng.below(8);
        }
        1 => {
            let i = rng.below(n + 1);
            data.insert(i, rng.next() as u8);
        }
        2 if n > 0 => {
            let i = rng.below(n);
            let len = rng.below((n - i).min(64)) + 1;
            data.drain(i..i + len);
        }
        3 if n > 0 => {
            let i = rng.below(n);
            let len = rng.below((n - i).min(256)) + 1;
            let piece = data[i..i + len].to_vec();
            let j = rng.below(data.len() + 1);
            data.splice(j..j, piece);
        }
        4 | 5 | 6 => {
            // Replace a number-like token by an interesting value.
            let starts: Vec<usize> = (0..n)
                .filter(|&i| {
                    (data[i].is_ascii_digit() || data[i] == b'-')
                        && (i == 0 || !data[i - 1].is_ascii_alphanumeric() && data[i - 1] != b'.')
                })
                .collect();
            if let Some(&i) = starts.get(rng.below(starts.len())) {
                let mut j = i + 1;
                while j < n && (data[j].is_ascii_alphanumeric() || b".-+".contains(&data[j])) {
                    j += 1;
                }
                // An edge value, or another number of the same file (a node tag moved to
                // another element, a count taken from elsewhere).
                let v: Vec<u8> = if rng.below(2) == 0 {
                    INTERESTING[rng.below(INTERESTING.len())]
                        .as_bytes()
                        .to_vec()
                } else {
                    let k = starts[rng.below(starts.len())];
                    let mut e = k + 1;
                    while e < n && (data[e].is_ascii_alphanumeric() || b".-+".contains(&data[e])) {
                        e += 1;
                    }
                    data[k..e].to_vec()
                };
                data.splice(i..j, v);
            }
        }
        7 if n > 0 => data.truncate(rng.below(n)),
        8 => {
            // Splice a piece of another seed.
            let other = &pool[rng.below(pool.len())];
            if !other.is_empty() {
                let i = rng.below(other.len());
                let len = rng.below((other.len() - i).min(512)) + 1;
                let j = rng.below(n + 1);
                data.splice(j..j, other[i..i + len].iter().copied());
            }
        }
        _ => {
            // Duplicate a whole line (repeated keys, sections, elements).
            let lines: Vec<usize> = (0..n).filter(|&i| data[i] == b'\n').collect();
            if lines.len() >= 2 {
                let k = rng.below(lines.len() - 1);
                let piece = data[lines[k] + 1..=lines[k + 1]].to_vec();
                let at = lines[rng.below(lines.len())] + 1;
                data.splice(at..at, piece);
            }
        }
    }
}

fn findings_dir() -> PathBuf {
    let d = std::env::temp_dir().join("fdem-fuzz");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The scene target: parse and validate; when valid, mesh (capped), discretise, network.
/// Returns how far the input got: 0 refused by the parser or validation, 1 valid, 2 meshed.
fn scene_target(bytes: &[u8]) -> usize {
    let text = String::from_utf8_lossy(bytes).into_owned();
    let Ok(mut loaded) = parse("fuzz/scene.toml", text) else {
        return 0;
    };
    // Keep meshing quick: coarsen a scene estimated above 4000 triangles (the geometry stays).
    let est = fdem_scene::resources::builtin_triangles(&loaded.scene);
    let s = &mut loaded.scene;
    s.mesh.max_triangles = s.mesh.max_triangles.min(4000);
    if est > 3000.0 && s.mesh.file.is_none() {
        let k = (est / 3000.0).sqrt();
        let (size, near) = (s.mesh_size(), s.mesh_size_near());
        s.mesh.size = size * k;
        s.mesh.size_near = near * k;
        s.mesh.zone_size *= k;
        if fdem_scene::resources::builtin_triangles(s) > 4000.0 {
            return 1;
        }
    }
    match fdem_scene::Model::build(loaded) {
        Ok(model) => {
            let _ = fdem_scene::Quality::of(&model.mesh, 20.0);
            2
        }
        Err(_) => 1,
    }
}

fn msh_scene() -> LoadedScene {
    let text = "[domain]\nwidth = 1.0\nheight = 1.0\n[solid]\ndensity = 1\nyoung = 1\npoisson = 0.2\n[joints]\ntensile_strength = 1\ncohesion = 1\nfriction_angle = 30\nGI = 1\nGII = 1\n[fluid]\nbulk_modulus = 1e9\nviscosity = 1e-3\ninitial_aperture = 1e-5\n";
    let mut s = parse("fuzz/scene.toml", text.into()).unwrap();
    s.scene.mesh.file = Some("fuzz.msh".into());
    s.scene.mesh.max_triangles = 200_000;
    s
}

/// The mesh target: read, then discretise and build the network as a model build would.
/// Returns how far the input got: 0 refused by the reader, 2 read and discretised.
fn msh_target(bytes: &[u8], scene: &LoadedScene) -> usize {
    match read_gmsh_bytes(Path::new("fuzz.msh"), bytes, scene) {
        Ok(mesh) => {
            let disc = Discretisation::build(&mesh, &scene.scene);
            let _ = Network::build(&mesh, &disc, &scene.scene);
            let _ = fdem_scene::Quality::of(&mesh, 20.0);
            2
        }
        Err(_) => 0,
    }
}

struct Outcome {
    inputs: usize,
    findings: Vec<String>,
}

/// Runs `target` on mutated seeds for `budget` (or `max_inputs`), collecting findings.
fn fuzz(
    name: &str,
    ext: &str,
    seed: u64,
    budget: Duration,
    max_inputs: usize,
    target: &dyn Fn(&[u8]) -> usize,
) -> Outcome {
    let (good, bad) = seeds(ext);
    let pool: Vec<Vec<u8>> = good.iter().chain(&bad).cloned().collect();
    let dir = findings_dir();
    let mut rng = Rng(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1);
    let start = Instant::now();
    let mut findings = vec![];
    let mut inputs = 0;
    let mut depth = [0usize; 3];
    let current = dir.join(format!("current.{ext}"));
    while inputs < max_inputs && start.elapsed() < budget {
        // Mostly valid seeds, so that mutations reach the mesher and the discretisation.
        let mut data = if rng.below(4) > 0 {
            good[rng.below(good.len())].clone()
        } else {
            bad[rng.below(bad.len())].clone()
        };
        for _ in 0..1 + rng.below(if ext == "msh" { 2 } else { 6 }) {
            mutate(&mut rng, &mut data, &pool);
        }
        inputs += 1;
        std::fs::write(&current, &data).unwrap();
        LARGEST.store(0, Ordering::Relaxed);
        let t0 = Instant::now();
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| target(&data)));
        if let Ok(d) = r {
            depth[d.min(2)] += 1;
        }
        let took = t0.elapsed();
        let largest = LARGEST.load(Ordering::Relaxed);
        let problem = if r.is_err() {
            Some("panic".to_string())
        } else if largest > MAX_ALLOC {
            Some(format!("allocation of {largest} bytes"))
        } else if took > Duration::from_secs(5) {
            Some(format!("took {took:?}"))
        } else {
            None
        };
        if let Some(p) = problem {
            let file = dir.join(format!("{name}-{seed}-{inputs}.{ext}"));
            std::fs::write(&file, &data).unwrap();
            findings.push(format!("{p}: {}", file.display()));
        }
    }
    eprintln!(
        "fuzz {name}: seed {seed}, {inputs} inputs in {:.1} s ({} refused, {} valid but not built, {} built), {} finding(s)",
        start.elapsed().as_secs_f64(),
        depth[0],
        depth[1],
        depth[2],
        findings.len()
    );
    Outcome { inputs, findings }
}

fn quiet_panics() {
    std::panic::set_hook(Box::new(|_| {}));
}

#[test]
fn fuzz_short_fixed_seed() {
    quiet_panics();
    let scene = msh_scene();
    let a = fuzz(
        "scene",
        "toml",
        1,
        Duration::from_secs(60),
        1500,
        &scene_target,
    );
    let b = fuzz("msh", "msh", 1, Duration::from_secs(60), 1500, &|d| {
        msh_target(d, &scene)
    });
    let findings: Vec<String> = a.findings.into_iter().chain(b.findings).collect();
    assert!(a.inputs > 0 && b.inputs > 0);
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}

#[test]
#[ignore = "long: FDEM_FUZZ_SECS seconds per fuzzer (docs/reliability.md)"]
fn fuzz_long() {
    quiet_panics();
    let secs: u64 = std::env::var("FDEM_FUZZ_SECS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(180);
    let seed: u64 = std::env::var("FDEM_FUZZ_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(7);
    let which = std::env::var("FDEM_FUZZ_TARGET").unwrap_or_default();
    let scene = msh_scene();
    let mut findings = vec![];
    if which.is_empty() || which == "scene" {
        let a = fuzz(
            "scene",
            "toml",
            seed,
            Duration::from_secs(secs),
            usize::MAX,
            &scene_target,
        );
        findings.extend(a.findings);
    }
    if which.is_empty() || which == "msh" {
        let b = fuzz(
            "msh",
            "msh",
            seed,
            Duration::from_secs(secs),
            usize::MAX,
            &|d| msh_target(d, &scene),
        );
        findings.extend(b.findings);
    }
    assert!(findings.is_empty(), "{}", findings.join("\n"));
}
