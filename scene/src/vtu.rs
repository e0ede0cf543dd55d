//! VTK XML UnstructuredGrid (`.vtu`) files and `.pvd` time-series indices for ParaView.
//!
//! Files are ASCII with shortest round-trip float formatting, so reading one back gives the
//! exact values written. Triangles and line cells (joints, fractures) go in separate files, tied
//! together per time step as parts of the `.pvd` collection.

use crate::error::{Error, Result};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Cells of one file.
#[derive(Debug, Clone, Copy)]
pub enum Cells<'a> {
    Triangles(&'a [[u32; 3]]),
    Lines(&'a [[u32; 2]]),
}

/// A field: `n` components per point or cell, stored flat.
#[derive(Debug, Clone)]
pub struct Field<'a> {
    pub name: &'a str,
    pub components: usize,
    pub values: std::borrow::Cow<'a, [f64]>,
}

impl<'a> Field<'a> {
    pub fn scalar(name: &'a str, values: &'a [f64]) -> Self {
        Field {
            name,
            components: 1,
            values: values.into(),
        }
    }
    /// A 2D vector written as 3 components (z = 0), as ParaView expects for glyphs.
    pub fn vector(name: &'a str, values: &[[f64; 2]]) -> Self {
        let flat: Vec<f64> = values.iter().flat_map(|v| [v[0], v[1], 0.0]).collect();
        Field {
            name,
            components: 3,
            values: flat.into(),
        }
    }
    pub fn components(name: &'a str, components: usize, values: Vec<f64>) -> Self {
        Field {
            name,
            components,
            values: values.into(),
        }
    }
}

/// Writes one `.vtu` file.
pub fn write_vtu(
    path: &Path,
    points: &[[f64; 2]],
    cells: Cells,
    point_fields: &[Field],
    cell_fields: &[Field],
) -> Result<()> {
    let (n_cells, per, vtk_type) = match cells {
        Cells::Triangles(t) => (t.len(), 3, 5),
        Cells::Lines(l) => (l.len(), 2, 3),
    };
    for f in point_fields {
        check_len(path, f, points.len())?;
    }
    for f in cell_fields {
        check_len(path, f, n_cells)?;
    }
    let mut s = String::with_capacity(64 * (points.len() + n_cells));
    s.push_str("<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<UnstructuredGrid>\n");
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        n_cells
    );
    s.push_str(
        "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n",
    );
    for p in points {
        let _ = writeln!(s, "{:?} {:?} 0", p[0], p[1]);
    }
    s.push_str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int64\" Name=\"connectivity\" format=\"ascii\">\n");
    match cells {
        Cells::Triangles(t) => t.iter().for_each(|c| {
            let _ = writeln!(s, "{} {} {}", c[0], c[1], c[2]);
        }),
        Cells::Lines(l) => l.iter().for_each(|c| {
            let _ = writeln!(s, "{} {}", c[0], c[1]);
        }),
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int64\" Name=\"offsets\" format=\"ascii\">\n");
    for i in 1..=n_cells {
        let _ = writeln!(s, "{}", i * per);
    }
    s.push_str("</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for _ in 0..n_cells {
        let _ = writeln!(s, "{vtk_type}");
    }
    s.push_str("</DataArray>\n</Cells>\n");
    for (tag, fields) in [("PointData", point_fields), ("CellData", cell_fields)] {
        let _ = writeln!(s, "<{tag}>");
        for f in fields {
            let _ = writeln!(
                s,
                "<DataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\" format=\"ascii\">",
                f.name, f.components
            );
            for chunk in f.values.chunks(f.components) {
                let line: Vec<String> = chunk.iter().map(|v| format!("{v:?}")).collect();
                s.push_str(&line.join(" "));
                s.push('\n');
            }
            s.push_str("</DataArray>\n");
        }
        let _ = writeln!(s, "</{tag}>");
    }
    s.push_str("</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    std::fs::write(path, s).map_err(|e| Error::io(path, e))
}

fn check_len(path: &Path, f: &Field, n: usize) -> Result<()> {
    if f.values.len() != n * f.components {
        return Err(Error::Other(format!(
            "{}: field '{}' has {} values, expected {} × {}",
            path.display(),
            f.name,
            f.values.len(),
            n,
            f.components
        )));
    }
    Ok(())
}

/// A `.pvd` collection: (time, part, file relative to the `.pvd`).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Pvd {
    pub entries: Vec<(f64, usize, String)>,
}

impl Pvd {
    pub fn push(&mut self, time: f64, part: usize, file: impl Into<String>) {
        self.entries.push((time, part, file.into()));
    }

    /// Writes the index; called after every output so an interrupted run stays viewable.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut s = String::from("<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\">\n<Collection>\n");
        for (t, part, file) in &self.entries {
            let _ = writeln!(
                s,
                "<DataSet timestep=\"{t:?}\" part=\"{part}\" file=\"{file}\"/>"
            );
        }
        s.push_str("</Collection>\n</VTKFile>\n");
        std::fs::write(path, s).map_err(|e| Error::io(path, e))
    }
}

/// What [`read_vtu`] returns: the contents of a file written by [`write_vtu`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VtuData {
    pub points: Vec<[f64; 3]>,
    pub connectivity: Vec<i64>,
    pub offsets: Vec<i64>,
    pub types: Vec<u8>,
    /// name → (components, values)
    pub point_data: BTreeMap<String, (usize, Vec<f64>)>,
    pub cell_data: BTreeMap<String, (usize, Vec<f64>)>,
}

/// Reads back an ASCII `.vtu` of the shape [`write_vtu`] writes (for tests and tools).
pub fn read_vtu(path: &Path) -> Result<VtuData> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let bad = |m: &str| Error::Other(format!("{}: {m}", path.display()));
    let mut out = VtuData::default();
    let mut section = "";
    let mut rest = text.as_str();
    while let Some(start) = rest.find('<') {
        let end = rest[start..]
            .find('>')
            .ok_or_else(|| bad("unterminated tag"))?
            + start;
        let tag = &rest[start + 1..end];
        rest = &rest[end + 1..];
        let name = tag.split_whitespace().next().unwrap_or("");
        if let Some(s) = ["Points", "Cells", "PointData", "CellData"]
            .into_iter()
            .find(|s| *s == name)
        {
            section = s;
        }
        if !tag.starts_with("DataArray") {
            continue;
        }
        let attr = |name: &str| {
            tag.split_whitespace().find_map(|kv| {
                kv.strip_prefix(&format!("{name}=\""))
                    .map(|v| v.trim_end_matches('"').to_string())
            })
        };
        let close = rest
            .find("</DataArray>")
            .ok_or_else(|| bad("unterminated DataArray"))?;
        let body = &rest[..close];
        rest = &rest[close..];
        let nums: Vec<f64> = body
            .split_whitespace()
            .map(|t| t.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .map_err(|_| bad("non-numeric data"))?;
        let comps: usize = attr("NumberOfComponents")
            .and_then(|c| c.parse().ok())
            .unwrap_or(1);
        match (section, attr("Name").as_deref()) {
            ("Points", _) => out.points = nums.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
            ("Cells", Some("connectivity")) => {
                out.connectivity = nums.iter().map(|&v| v as i64).collect()
            }
            ("Cells", Some("offsets")) => out.offsets = nums.iter().map(|&v| v as i64).collect(),
            ("Cells", Some("types")) => out.types = nums.iter().map(|&v| v as u8).collect(),
            ("PointData", Some(n)) => {
                out.point_data.insert(n.to_string(), (comps, nums));
            }
            ("CellData", Some(n)) => {
                out.cell_data.insert(n.to_string(), (comps, nums));
            }
            _ => return Err(bad("unexpected DataArray")),
        }
    }
    Ok(out)
}

/// `dir/name` as a `PathBuf`, creating `dir`.
pub fn output_path(dir: &Path, name: &str) -> Result<PathBuf> {
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
    Ok(dir.join(name))
}
