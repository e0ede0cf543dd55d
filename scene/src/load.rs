//! Reading and validating a scene file. Every problem becomes one [`Error::Scene`] that names the
//! file, the field (with its line when it can be found) and what is wrong.

use crate::error::{Error, Result};
use crate::scene::*;
use std::path::{Path, PathBuf};

/// A parsed and validated scene together with where it came from.
#[derive(Debug, Clone)]
pub struct LoadedScene {
    /// The scene file as given.
    pub path: PathBuf,
    /// The file's text (kept for logs and FMU resources).
    pub text: String,
    pub scene: Scene,
}

impl LoadedScene {
    /// Short name: the file stem (`scenes/flow1d.toml` → `flow1d`).
    pub fn name(&self) -> String {
        self.path
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    }

    /// Resolves a path written in the scene relative to the scene file's folder.
    pub fn resolve(&self, rel: &str) -> PathBuf {
        let p = Path::new(rel);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.path.parent().unwrap_or(Path::new(".")).join(p)
        }
    }

    /// An error about `field` of this scene, located at its line where it can be found.
    pub fn error(&self, field: &str, message: impl Into<String>) -> Error {
        scene_error(&self.path, &self.text, field, message.into())
    }
}

/// Reads, parses and validates a scene file.
pub fn load(path: impl AsRef<Path>) -> Result<LoadedScene> {
    let path = path.as_ref();
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    let text = String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..at].iter().filter(|&&c| c == b'\n').count() + 1;
        Error::Scene {
            path: path.to_path_buf(),
            location: format!("line {line}: "),
            field: "scene".into(),
            message: format!(
                "the file is not UTF-8 text (invalid byte 0x{:02x} at offset {at}); a scene is a TOML text file",
                e.as_bytes()[at]
            ),
        }
    })?;
    parse(path, text)
}

/// Parses and validates scene text; `path` is used in messages and to resolve relative files.
pub fn parse(path: impl AsRef<Path>, text: String) -> Result<LoadedScene> {
    let path = path.as_ref().to_path_buf();
    let scene: Scene = match toml::from_str(&text) {
        Ok(s) => s,
        Err(e) => {
            let (location, field) = match e.span() {
                Some(span) => {
                    let (line, field) = field_at(&text, span.start);
                    (format!("line {line}: "), field)
                }
                None => (String::new(), String::from("scene")),
            };
            let field = match field.trim_matches(|c| c == '[' || c == ']').trim() {
                "" => String::from("scene"),
                f => f.to_string(),
            };
            return Err(Error::Scene {
                path,
                location,
                field,
                message: e
                    .message()
                    .trim()
                    .lines()
                    .map(str::trim)
                    .collect::<Vec<_>>()
                    .join("; "),
            });
        }
    };
    let loaded = LoadedScene { path, text, scene };
    validate(&loaded)?;
    Ok(loaded)
}

/// The 1-based line of byte `offset` and the dotted key path written there
/// (`solid.young`, `fractures[1].from`).
fn field_at(text: &str, offset: usize) -> (usize, String) {
    let offset = offset.min(text.len());
    let line_no = text[..offset].matches('\n').count() + 1;
    let line = text.lines().nth(line_no - 1).unwrap_or("").trim();
    let mut table = String::new();
    let mut counts: std::collections::HashMap<String, usize> = Default::default();
    for l in text[..offset].lines() {
        if let Some(h) = header(l) {
            table = indexed_header(&h, &mut counts);
        }
    }
    if let Some(h) = header(line) {
        return (line_no, indexed_header(&h, &mut counts.clone()));
    }
    let key = line
        .split('=')
        .next()
        .unwrap_or("")
        .trim()
        .trim_matches('"');
    let field = match (table.is_empty(), key.is_empty()) {
        (true, _) => key.to_string(),
        (false, true) => table,
        (false, false) => format!("{table}.{key}"),
    };
    (line_no, field)
}

/// `[a.b]` → `a.b`, `[[fractures]]` → `[]fractures` (array of tables).
fn header(line: &str) -> Option<String> {
    let l = line.split('#').next()?.trim();
    if let Some(inner) = l.strip_prefix("[[").and_then(|s| s.strip_suffix("]]")) {
        Some(format!("[]{}", inner.trim()))
    } else {
        l.strip_prefix('[')
            .and_then(|s| s.strip_suffix(']'))
            .map(|s| s.trim().to_string())
    }
}

fn indexed_header(h: &str, counts: &mut std::collections::HashMap<String, usize>) -> String {
    match h.strip_prefix("[]") {
        Some(name) => {
            let n = counts.entry(name.to_string()).or_insert(0);
            *n += 1;
            format!("{name}[{}]", *n - 1)
        }
        None => h.to_string(),
    }
}

/// Finds the line of a dotted field path (`fractures[1].from`, `solid.young`), if written.
fn line_of(text: &str, field: &str) -> Option<usize> {
    let (table, key) = match field.rsplit_once('.') {
        Some((t, k)) => (t.to_string(), k),
        None => (String::new(), field),
    };
    let key = key.split('[').next().unwrap_or(key);
    let mut current = String::new();
    let mut counts = Default::default();
    let mut table_line = None;
    for (i, l) in text.lines().enumerate() {
        if let Some(h) = header(l) {
            current = indexed_header(&h, &mut counts);
            if current == table || current == field {
                table_line = Some(i + 1);
            }
            continue;
        }
        let k = l.split('=').next().unwrap_or("").trim().trim_matches('"');
        if current == table && k == key && l.contains('=') {
            return Some(i + 1);
        }
    }
    table_line
}

fn scene_error(path: &Path, text: &str, field: &str, message: String) -> Error {
    let location = line_of(text, field)
        .map(|l| format!("line {l}: "))
        .unwrap_or_default();
    Error::Scene {
        path: path.to_path_buf(),
        location,
        field: field.to_string(),
        message,
    }
}

/// Semantic checks serde cannot express. The first problem found is reported.
fn validate(l: &LoadedScene) -> Result<()> {
    let s = &l.scene;
    let err = |field: &str, msg: String| Err(l.error(field, msg));
    let positive = |field: &str, v: f64| -> Result<()> {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(l.error(field, format!("must be a positive number, got {v}")))
        }
    };
    let non_negative = |field: &str, v: f64| -> Result<()> {
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(l.error(field, format!("must be zero or positive, got {v}")))
        }
    };
    let finite2 = |field: &str, p: [f64; 2]| -> Result<()> {
        if p.iter().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(l.error(field, format!("must be finite, got {p:?}")))
        }
    };

    let d = &s.domain;
    positive("domain.width", d.width)?;
    positive("domain.height", d.height)?;
    finite2("domain.origin", d.origin)?;
    // Squares of lengths must stay far from overflow and underflow in the mesher's arithmetic.
    for (field, v) in [
        ("domain.width", d.width),
        ("domain.height", d.height),
        ("domain.origin", d.origin[0].abs().max(d.origin[1].abs())),
    ] {
        if v > MAX_LENGTH || (field != "domain.origin" && v < MIN_LENGTH) {
            return err(
                field,
                format!("{v:e} m is out of range: lengths and coordinates lie within [{MIN_LENGTH:e}, {MAX_LENGTH:e}] m"),
            );
        }
    }
    let inside = |p: [f64; 2]| {
        let tol = 1e-9 * d.width.max(d.height);
        p[0] >= d.origin[0] - tol
            && p[0] <= d.origin[0] + d.width + tol
            && p[1] >= d.origin[1] - tol
            && p[1] <= d.origin[1] + d.height + tol
    };
    for (i, h) in d.holes.iter().enumerate() {
        let f = |k: &str| format!("domain.holes[{i}].{k}");
        finite2(&f("center"), h.center)?;
        positive(&f("radius"), h.radius)?;
        let c = h.center;
        if c[0] - h.radius <= d.origin[0]
            || c[0] + h.radius >= d.origin[0] + d.width
            || c[1] - h.radius <= d.origin[1]
            || c[1] + h.radius >= d.origin[1] + d.height
        {
            return err(
                &f("center"),
                "the hole must lie strictly inside the domain".into(),
            );
        }
        if h.segments > MAX_HOLE_SEGMENTS {
            return err(
                &f("segments"),
                format!("at most {MAX_HOLE_SEGMENTS} segments, got {}", h.segments),
            );
        }
        if h.segments != 0 && h.segments < 6 {
            return err(
                &f("segments"),
                format!("need at least 6 segments, got {}", h.segments),
            );
        }
        for (j, o) in d.holes.iter().enumerate().take(i) {
            let dist = ((c[0] - o.center[0]).powi(2) + (c[1] - o.center[1]).powi(2)).sqrt();
            if dist <= h.radius + o.radius {
                return err(&f("center"), format!("hole {i} overlaps hole {j}"));
            }
        }
    }

    let m = &s.mesh;
    if m.file.is_none() {
        non_negative("mesh.size", m.size)?;
        non_negative("mesh.size_near", m.size_near)?;
        non_negative("mesh.grading", m.grading)?;
        non_negative("mesh.zone_size", m.zone_size)?;
        if !(m.min_angle >= 0.0 && m.min_angle <= 33.0) {
            return err(
                "mesh.min_angle",
                format!("must lie in [0, 33] degrees, got {}", m.min_angle),
            );
        }
        if m.max_triangles == 0 {
            return err("mesh.max_triangles", "must be at least 1".into());
        }
        // Up front, before the mesher allocates anything; the memory guard follows when the
        // mesh is built (mesh::mesh_scene), so a scene still parses on a smaller machine.
        crate::resources::check_triangles(
            crate::resources::builtin_triangles(s),
            m.max_triangles,
            "the built-in mesher",
            |msg| l.error("mesh.size", msg),
        )?;
    } else if let Some(f) = &m.file {
        let p = l.resolve(f);
        if !p.is_file() {
            return err("mesh.file", format!("no such file: {}", p.display()));
        }
    }

    if let Some(so) = &s.solid {
        positive("solid.density", so.density)?;
        positive("solid.young", so.young)?;
        if !(so.poisson > -1.0 && so.poisson < 0.5) {
            return err(
                "solid.poisson",
                format!("must lie in (-1, 0.5), got {}", so.poisson),
            );
        }
        non_negative("solid.damping", so.damping)?;
        non_negative("solid.viscous", so.viscous)?;
        if let TimeStep::Fixed(dt) = so.dt {
            positive("solid.dt", dt)?;
        }
        if !(so.dt_safety > 0.0 && so.dt_safety <= 1.0) {
            return err(
                "solid.dt_safety",
                format!("must lie in (0, 1], got {}", so.dt_safety),
            );
        }
        if !(so.mass_scaling >= 0.0 && so.mass_scaling < 1.0) {
            return err(
                "solid.mass_scaling",
                format!(
                    "must be 0 (off) or in (0, 1): the fraction of the solid's critical step the coupled step keeps; got {}",
                    so.mass_scaling
                ),
            );
        }
        finite2("solid.gravity", so.gravity)?;
        for (i, iv) in so.initial_velocity.iter().enumerate() {
            if iv.region.len() < 3 {
                return err(
                    &format!("solid.initial_velocity[{i}].region"),
                    format!(
                        "a region polygon needs at least 3 points, got {}",
                        iv.region.len()
                    ),
                );
            }
            check_polygon(
                l,
                &format!("solid.initial_velocity[{i}].region"),
                &iv.region,
            )?;
            finite2(
                &format!("solid.initial_velocity[{i}].velocity"),
                iv.velocity,
            )?;
        }
    }

    if let Some(j) = &s.joints {
        if s.solid.is_none() {
            return err("joints", "joints need a [solid] section".into());
        }
        positive("joints.tensile_strength", j.tensile_strength)?;
        non_negative("joints.cohesion", j.cohesion)?;
        if !(0.0..90.0).contains(&j.friction_angle) {
            return err(
                "joints.friction_angle",
                format!("must lie in [0, 90) degrees, got {}", j.friction_angle),
            );
        }
        if let Some(r) = j.residual_friction_angle {
            if !(0.0..90.0).contains(&r) {
                return err(
                    "joints.residual_friction_angle",
                    format!("must lie in [0, 90) degrees, got {r}"),
                );
            }
        }
        positive("joints.GI", j.gi)?;
        positive("joints.GII", j.gii)?;
        positive("joints.normal_penalty", j.normal_penalty)?;
        positive("joints.shear_penalty", j.shear_penalty)?;
        if !(0.0..45.0).contains(&j.dilation_angle) {
            return err(
                "joints.dilation_angle",
                format!("must lie in [0, 45) degrees, got {}", j.dilation_angle),
            );
        }
        if let Some(d) = j.dilation_limit {
            positive("joints.dilation_limit", d)?;
        }
        if j.dilation_mode == DilationMode::Mechanical && j.dilation_angle == 0.0 {
            return err(
                "joints.dilation_mode",
                "\"mechanical\" needs a dilation_angle > 0 (it is 0: no dilation)".to_string(),
            );
        }
        for (i, z) in j.zones.iter().enumerate() {
            if z.len() < 3 {
                return err(
                    &format!("joints.zones[{i}]"),
                    format!("a zone polygon needs at least 3 points, got {}", z.len()),
                );
            }
            check_polygon(l, &format!("joints.zones[{i}]"), z)?;
        }
    }

    if m.file.is_some() && !m.lines.is_empty() {
        return err(
            "mesh.lines",
            "constraint lines are for the built-in mesher; draw them in the Gmsh file instead"
                .into(),
        );
    }
    for (i, line) in m.lines.iter().enumerate() {
        let name = format!("mesh.lines[{i}]");
        for p in line {
            finite2(&name, *p)?;
            if !inside(*p) {
                return err(&name, format!("point {p:?} lies outside the domain"));
            }
        }
        if line[0] == line[1] {
            return err(&name, "the two end points coincide".into());
        }
    }

    for (i, f) in s.fractures.iter().enumerate() {
        let name = |k: &str| format!("fractures[{i}].{k}");
        finite2(&name("from"), f.from)?;
        finite2(&name("to"), f.to)?;
        for (k, p) in [("from", f.from), ("to", f.to)] {
            if !inside(p) {
                return err(&name(k), format!("point {p:?} lies outside the domain"));
            }
            for (h, hole) in d.holes.iter().enumerate() {
                let r = ((p[0] - hole.center[0]).powi(2) + (p[1] - hole.center[1]).powi(2)).sqrt();
                if r < hole.radius * (1.0 - 1e-6) {
                    return err(
                        &name(k),
                        format!(
                            "point {p:?} lies inside hole {h}; start the fracture on the hole wall"
                        ),
                    );
                }
            }
        }
        if f.from == f.to {
            return err(&name("to"), "the fracture has zero length".into());
        }
        let tol = 1e-9 * d.width.max(d.height);
        for (side, [a, b]) in domain_sides(d).iter().enumerate() {
            if overlap(f.from, f.to, *a, *b, tol) {
                return err(
                    &name("to"),
                    format!(
                        "the fracture runs along the domain's {} side; move it inside",
                        ["bottom", "right", "top", "left"][side]
                    ),
                );
            }
        }
        for (j, o) in s.fractures.iter().enumerate().take(i) {
            if overlap(f.from, f.to, o.from, o.to, tol) {
                return err(
                    &name("to"),
                    format!("fracture {i} overlaps fracture {j} (collinear and sharing a stretch); merge them"),
                );
            }
        }
        for (h, hole) in d.holes.iter().enumerate() {
            if through_hole(f.from, f.to, hole) {
                return err(
                    &name("to"),
                    format!("the fracture passes through hole {h}; end it on the hole wall"),
                );
            }
        }
        non_negative(&name("aperture"), f.aperture)?;
    }

    if let Some(i) = &s.insitu {
        finite2("insitu.sxx", [i.sxx, i.sxy])?;
        finite2("insitu.syy", [i.syy, 0.0])?;
        if s.solid.is_none() {
            return err("insitu", "in-situ stress needs a [solid] section".into());
        }
    }

    for (i, b) in s.boundary.iter().enumerate() {
        let name = |k: &str| format!("boundary[{i}].{k}");
        if !valid_edge_name(&b.edge, d.holes.len(), s.mesh.file.is_some()) {
            return err(
                &name("edge"),
                format!(
                    "unknown edge '{}': use left, right, top, bottom or hole:N (N < {})",
                    b.edge,
                    d.holes.len()
                ),
            );
        }
        if let Some(t) = b.traction {
            finite2(&name("traction"), t)?;
        }
        if let Some(p) = b.pressure {
            finite2(&name("pressure"), [p, 0.0])?;
            if b.traction.is_some() {
                return err(
                    &name("pressure"),
                    "give either traction or pressure, not both".into(),
                );
            }
        }
    }

    non_negative("contact.penalty", s.contact.penalty)?;
    non_negative("contact.shear_penalty", s.contact.shear_penalty)?;
    non_negative("contact.buffer", s.contact.buffer)?;
    if s.contact.mode == ContactMode::Full && s.solid.is_none() {
        return err(
            "contact.mode",
            "contact mode \"full\" needs a [solid] section".into(),
        );
    }
    if !(0.0..90.0).contains(&s.contact.friction_angle) {
        return err(
            "contact.friction_angle",
            format!(
                "must lie in [0, 90) degrees, got {}",
                s.contact.friction_angle
            ),
        );
    }

    if let Some(f) = &s.fluid {
        positive("fluid.bulk_modulus", f.bulk_modulus)?;
        positive("fluid.viscosity", f.viscosity)?;
        positive("fluid.density", f.density)?;
        non_negative("fluid.gravity", f.gravity)?;
        positive("fluid.initial_aperture", f.initial_aperture)?;
        if !(f.safety > 0.0 && f.safety <= 1.0) {
            return err(
                "fluid.safety",
                format!("must lie in (0, 1], got {}", f.safety),
            );
        }
        non_negative("fluid.dt", f.dt)?;
        if !(0.0..=1.0).contains(&f.initial_saturation) {
            return err(
                "fluid.initial_saturation",
                format!("must lie in [0, 1], got {}", f.initial_saturation),
            );
        }
    }

    for (i, w) in s.wells.iter().enumerate() {
        let name = |k: &str| format!("wells[{i}].{k}");
        if w.points.len() < 2 {
            return err(
                &name("points"),
                format!("a well needs at least 2 points, got {}", w.points.len()),
            );
        }
        for p in &w.points {
            finite2(&name("points"), *p)?;
            if !inside(*p) {
                return err(
                    &name("points"),
                    format!("point {p:?} lies outside the domain"),
                );
            }
        }
        positive(&name("aperture"), w.aperture)?;
        let tol = 1e-9 * d.width.max(d.height);
        let segs: Vec<[[f64; 2]; 2]> = w.points.windows(2).map(|p| [p[0], p[1]]).collect();
        for (k, sg) in segs.iter().enumerate() {
            if sg[0] == sg[1] {
                return err(
                    &name("points"),
                    format!("points {k} and {} coincide", k + 1),
                );
            }
            for (m, o) in segs.iter().enumerate().take(k) {
                let crosses = m + 1 < k && proper_cross(sg[0], sg[1], o[0], o[1]);
                if crosses || overlap(sg[0], sg[1], o[0], o[1], tol) {
                    return err(
                        &name("points"),
                        format!("the well crosses or runs back over itself (segments {m} and {k})"),
                    );
                }
            }
            for (h, hole) in d.holes.iter().enumerate() {
                if through_hole(sg[0], sg[1], hole) {
                    return err(
                        &name("points"),
                        format!("segment {k} of the well passes through hole {h}"),
                    );
                }
            }
        }
    }

    for (i, inj) in s.injection.iter().enumerate() {
        let name = |k: &str| format!("injection[{i}].{k}");
        if s.fluid.is_none() {
            return err(
                &format!("injection[{i}]"),
                "an injection needs a [fluid] section".into(),
            );
        }
        let targets = inj.hole.is_some() as u8 + (inj.well.is_some() || inj.point.is_some()) as u8;
        if targets != 1 {
            return err(&format!("injection[{i}]"), "give exactly one target: hole = N, well = N (optionally with point) or point = [x, y]".into());
        }
        if let Some(h) = inj.hole {
            if h >= d.holes.len() {
                return err(
                    &name("hole"),
                    format!("no hole {h}: the scene has {} hole(s)", d.holes.len()),
                );
            }
        }
        if let Some(w) = inj.well {
            if w >= s.wells.len() {
                return err(
                    &name("well"),
                    format!("no well {w}: the scene has {} well(s)", s.wells.len()),
                );
            }
        }
        if let Some(p) = inj.point {
            finite2(&name("point"), p)?;
            if !inside(p) {
                return err(
                    &name("point"),
                    format!("point {p:?} lies outside the domain"),
                );
            }
        }
        match (inj.rate, inj.pressure) {
            (Some(r), None) => finite2(&name("rate"), [r, 0.0])?,
            (None, Some(p)) => non_negative(&name("pressure"), p)?,
            _ => {
                return err(
                    &format!("injection[{i}]"),
                    "give exactly one of rate or pressure".into(),
                )
            }
        }
        non_negative(&name("start"), inj.start)?;
    }

    non_negative("time.end", s.time.end)?;
    if s.coupling.sync_steps == 0 {
        return err("coupling.sync_steps", "must be at least 1".into());
    }
    positive("coupling.tolerance", s.coupling.tolerance)?;
    positive("coupling.check_tolerance", s.coupling.check_tolerance)?;
    non_negative("coupling.window_change", s.coupling.window_change)?;
    let w = s.coupling.relaxation;
    if !(w > 0.0 && w <= 1.0) {
        return err("coupling.relaxation", format!("must be in (0, 1], got {w}"));
    }
    if s.coupling.interpolation == Interpolation::Linear
        && s.coupling.scheme != CouplingScheme::Implicit
    {
        return err(
            "coupling.interpolation",
            "\"linear\" needs coupling.scheme = \"implicit\" (an explicit window does not know the pressure at its end)".into(),
        );
    }
    if let (Some(so), Some(_)) = (&s.solid, &s.fluid) {
        if let Some(why) = so.fluid_bound.refusal(&s.coupling, s.coupling.sync_steps) {
            return err("solid.fluid_bound", why);
        }
    }
    non_negative("output.interval", s.output.interval)?;
    if let Some([a, b]) = s.output.view {
        finite2("output.view", a)?;
        finite2("output.view", b)?;
        if !(a[0] < b[0] && a[1] < b[1]) {
            return err(
                "output.view",
                format!(
                    "give [[x0, y0], [x1, y1]] with x0 < x1 and y0 < y1, got {:?}",
                    [a, b]
                ),
            );
        }
    }
    if s.output.stress_directions && !s.output.stress_png {
        return err(
            "output.stress_directions",
            "draws on the stress maps: set stress_png = true as well".into(),
        );
    }
    Ok(())
}

/// Bounds of the domain's size and position, m.
const MAX_LENGTH: f64 = 1e9;
const MIN_LENGTH: f64 = 1e-6;

/// Largest `segments` of a hole (a guard against a typing slip allocating millions of points).
const MAX_HOLE_SEGMENTS: usize = 10_000;

fn domain_sides(d: &Domain) -> [[[f64; 2]; 2]; 4] {
    let [x0, y0] = d.origin;
    let (x1, y1) = (x0 + d.width, y0 + d.height);
    [
        [[x0, y0], [x1, y0]],
        [[x1, y0], [x1, y1]],
        [[x1, y1], [x0, y1]],
        [[x0, y1], [x0, y0]],
    ]
}

fn cross(o: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
}

/// Segments ab and cd are collinear (within `tol`) and share a stretch of positive length.
fn overlap(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2], tol: f64) -> bool {
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    if len == 0.0 {
        return false;
    }
    // Distances of c and d from the line ab.
    if (cross(a, b, c) / len).abs() > tol || (cross(a, b, d) / len).abs() > tol {
        return false;
    }
    let t = |p: [f64; 2]| ((p[0] - a[0]) * (b[0] - a[0]) + (p[1] - a[1]) * (b[1] - a[1])) / len;
    let (tc, td) = (t(c), t(d));
    let (lo, hi) = (tc.min(td).max(0.0), tc.max(td).min(len));
    hi - lo > tol
}

/// Segments ab and cd cross at a point interior to both.
fn proper_cross(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let (d1, d2) = (cross(a, b, c), cross(a, b, d));
    let (d3, d4) = (cross(c, d, a), cross(c, d, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

/// Segment ab passes through the inside of the hole (beyond touching its wall).
fn through_hole(a: [f64; 2], b: [f64; 2], h: &Hole) -> bool {
    crate::mesh::dist_to_segment(h.center, a, b) < h.radius * (1.0 - 1e-6)
}

/// A polygon (zone, region) must not cross itself and must enclose an area.
fn check_polygon(l: &LoadedScene, field: &str, poly: &[[f64; 2]]) -> Result<()> {
    let n = poly.len();
    for p in poly {
        if !(p[0].abs() <= 1e3 * MAX_LENGTH && p[1].abs() <= 1e3 * MAX_LENGTH) {
            return Err(l.error(
                field,
                format!(
                    "must be finite and within ±{:e} m, got {p:?}",
                    1e3 * MAX_LENGTH
                ),
            ));
        }
    }
    for k in 0..n {
        for m in 0..k {
            let adjacent = k == m + 1 || (m == 0 && k == n - 1);
            if !adjacent && proper_cross(poly[k], poly[(k + 1) % n], poly[m], poly[(m + 1) % n]) {
                return Err(l.error(
                    field,
                    format!("the polygon crosses itself (edges {m} and {k})"),
                ));
            }
        }
    }
    let area2: f64 = (0..n)
        .map(|k| cross([0.0, 0.0], poly[k], poly[(k + 1) % n]))
        .sum();
    let scale = poly
        .iter()
        .map(|p| p[0].abs().max(p[1].abs()))
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    if !(area2.abs() > 1e-12 * scale * scale) {
        return Err(l.error(field, "the polygon encloses no area"));
    }
    Ok(())
}

fn valid_edge_name(name: &str, n_holes: usize, gmsh: bool) -> bool {
    if gmsh {
        return !name.is_empty();
    }
    match name {
        "left" | "right" | "top" | "bottom" => true,
        _ => name
            .strip_prefix("hole:")
            .and_then(|n| n.parse::<usize>().ok())
            .is_some_and(|n| n < n_holes),
    }
}

impl Scene {
    /// Far-field target element size, m (`mesh.size`, or width/20 when 0).
    pub fn mesh_size(&self) -> f64 {
        if self.mesh.size > 0.0 {
            self.mesh.size
        } else {
            self.domain.width / 20.0
        }
    }

    /// Target size at features, m (`mesh.size_near`, or the far-field size when 0).
    pub fn mesh_size_near(&self) -> f64 {
        if self.mesh.size_near > 0.0 {
            self.mesh.size_near.min(self.mesh_size())
        } else {
            self.mesh_size()
        }
    }
}
