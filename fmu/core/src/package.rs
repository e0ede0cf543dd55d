//! Packaging: `solid.fmu` and `fluid.fmu` for a scene (`fdem fmu SCENE --out DIR`). Each zip
//! holds `modelDescription.xml` (generated from the variable table with the scene's sizes as
//! the structural parameters' start values), `binaries/x86_64-linux/<id>.so` and, in
//! `resources/`, the scene, the Gmsh file it references, and `fdem_fmu.json` (the start
//! values, read at instantiation). The zip is written uncompressed with fixed timestamps, so
//! the same inputs give the same bytes.

use crate::vars::model_description;
use crate::Model;
use fdem_scene::{Error, Result};
use std::path::{Component, Path, PathBuf};

/// The start values inside `resources/`.
pub const START_FILE: &str = "fdem_fmu.json";

/// Writes an uncompressed (stored) zip archive.
pub fn write_zip(path: &Path, files: &[(String, Vec<u8>)]) -> Result<()> {
    let mut out: Vec<u8> = vec![];
    let mut central: Vec<u8> = vec![];
    const DOS_DATE: u16 = (1 << 5) | 1; // 1980-01-01
    for (name, data) in files {
        if data.len() > u32::MAX as usize || out.len() > u32::MAX as usize {
            return Err(Error::Other(format!(
                "{name}: too large for a zip without zip64"
            )));
        }
        let crc = crc32fast::hash(data);
        let offset = out.len() as u32;
        let n = name.as_bytes();
        let mut local = vec![];
        local.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        local.extend_from_slice(&20u16.to_le_bytes()); // version needed
        local.extend_from_slice(&0u16.to_le_bytes()); // flags
        local.extend_from_slice(&0u16.to_le_bytes()); // stored
        local.extend_from_slice(&0u16.to_le_bytes()); // time
        local.extend_from_slice(&DOS_DATE.to_le_bytes());
        local.extend_from_slice(&crc.to_le_bytes());
        local.extend_from_slice(&(data.len() as u32).to_le_bytes());
        local.extend_from_slice(&(data.len() as u32).to_le_bytes());
        local.extend_from_slice(&(n.len() as u16).to_le_bytes());
        local.extend_from_slice(&0u16.to_le_bytes());
        out.extend_from_slice(&local);
        out.extend_from_slice(n);
        out.extend_from_slice(data);
        central.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
        central.extend_from_slice(&(0x0300u16 | 20).to_le_bytes()); // made by: Unix
        central.extend_from_slice(&local[4..]); // needed … extra length
        central.extend_from_slice(&0u16.to_le_bytes()); // comment
        central.extend_from_slice(&0u16.to_le_bytes()); // disk
        central.extend_from_slice(&0u16.to_le_bytes()); // internal attributes
        let mode: u32 = if name.ends_with(".so") {
            0o100755
        } else {
            0o100644
        };
        central.extend_from_slice(&(mode << 16).to_le_bytes());
        central.extend_from_slice(&offset.to_le_bytes());
        central.extend_from_slice(n);
    }
    let cd_offset = out.len() as u32;
    let count = files.len() as u16;
    out.extend_from_slice(&central);
    out.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&count.to_le_bytes());
    out.extend_from_slice(&count.to_le_bytes());
    out.extend_from_slice(&(central.len() as u32).to_le_bytes());
    out.extend_from_slice(&cd_offset.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    std::fs::write(path, out).map_err(|e| Error::io(path, e))
}

fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| Error::io(path, e))
}

/// A relative path that stays inside the resources folder, with `/` separators.
fn inside(rel: &str) -> Option<String> {
    let p = Path::new(rel);
    let mut parts = vec![];
    for c in p.components() {
        match c {
            Component::Normal(s) => parts.push(s.to_string_lossy().into_owned()),
            Component::CurDir => {}
            _ => return None,
        }
    }
    (!parts.is_empty()).then(|| parts.join("/"))
}

/// Builds one FMU of model `M` for a loaded scene.
fn build_one<M: Model>(model: &fdem_scene::Model, lib_dir: &Path, out: &Path) -> Result<PathBuf> {
    let scene_path = &model.scene.path;
    let scene_name = scene_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .ok_or_else(|| Error::Other(format!("{}: not a file", scene_path.display())))?;
    let (ne, nn) = (
        model.network.n_edges() as u64,
        model.network.n_nodes() as u64,
    );
    let lib = lib_dir.join(format!("lib{}.so", M::ID));
    if !lib.is_file() {
        return Err(Error::Other(format!(
            "{}: the {} FMU library is not built (cargo build --release --workspace builds it next to fdem)",
            lib.display(),
            M::ID
        )));
    }
    let mut files = vec![
        (
            "modelDescription.xml".to_string(),
            model_description::<M>(ne, nn, &scene_name).into_bytes(),
        ),
        (format!("binaries/x86_64-linux/{}.so", M::ID), read(&lib)?),
        (
            format!("resources/{scene_name}"),
            model.scene.text.clone().into_bytes(),
        ),
        (
            format!("resources/{START_FILE}"),
            serde_json::json!({"scene": scene_name, "n_edges": ne, "n_nodes": nn})
                .to_string()
                .into_bytes(),
        ),
    ];
    if let Some(mesh) = &model.scene.scene.mesh.file {
        let rel = inside(mesh).ok_or_else(|| {
            Error::Other(format!(
                "mesh.file = \"{mesh}\": to embed it in the FMU the mesh must be beside or below the scene file (a relative path without ..)"
            ))
        })?;
        let dir = scene_path.parent().unwrap_or(Path::new("."));
        files.push((format!("resources/{rel}"), read(&dir.join(mesh))?));
    }
    let path = out.join(format!("{}.fmu", M::ID));
    write_zip(&path, &files)?;
    Ok(path)
}

/// `fdem fmu SCENE --out DIR`: `solid.fmu` and, when the scene has `[fluid]`, `fluid.fmu` (the
/// network model) and `lumped.fmu` (the uniform-pressure model). `lib_dir` holds `libsolid.so`,
/// `libfluid.so` and `liblumped.so` (the folder of the fdem executable).
pub fn build_fmus(scene: &Path, out: &Path, lib_dir: &Path) -> Result<Vec<PathBuf>> {
    let model = fdem_scene::Model::load(scene)?;
    std::fs::create_dir_all(out).map_err(|e| Error::io(out, e))?;
    let mut built = vec![build_one::<crate::solid::SolidModel>(&model, lib_dir, out)?];
    if model.scene.scene.fluid.is_some() {
        built.push(build_one::<crate::fluid::FluidModel>(&model, lib_dir, out)?);
        built.push(build_one::<crate::lumped::LumpedModel>(
            &model, lib_dir, out,
        )?);
    }
    Ok(built)
}
