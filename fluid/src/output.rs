//! Files of a fluid-only run: pressure profiles as CSV and JSON, the network as VTU line cells.
//!
//! `profiles.csv`: one row per (output time, network node): `time_s,node,x_m,y_m,pressure_pa,
//! saturation`. `profiles.json`: `{"format": "fdem.fluid.profiles.v1", "x": [..], "y": [..],
//! "snapshots": [{"t": .., "pressure": [..], "saturation": [..]}], "summary": {..}}` with one
//! array entry per network node. `fluid_NNNN.vtu` + `fluid.pvd`: network edges as line cells
//! with point fields `pressure` (Pa) and `saturation`, cell fields `aperture` (mean of the two
//! ends, m) and `wet` (1/0).

use fdem_scene::vtu::{write_vtu, Cells, Field, Pvd};
use fdem_scene::{Error, Network, Result};
use std::fmt::Write as _;
use std::path::Path;

/// Pressure and saturation of every node at one time.
#[derive(Debug, Clone)]
pub struct Snapshot {
    pub t: f64,
    pub pressure: Vec<f64>,
    pub saturation: Vec<f64>,
}

pub fn write_csv(path: &Path, net: &Network, snaps: &[Snapshot]) -> Result<()> {
    let mut s = String::from("time_s,node,x_m,y_m,pressure_pa,saturation\n");
    for snap in snaps {
        for i in 0..net.n_nodes() {
            let [x, y] = net.node_xy[i];
            let _ = writeln!(
                s,
                "{:?},{i},{x:?},{y:?},{:?},{:?}",
                snap.t, snap.pressure[i], snap.saturation[i]
            );
        }
    }
    std::fs::write(path, s).map_err(|e| Error::io(path, e))
}

pub fn write_json(
    path: &Path,
    net: &Network,
    snaps: &[Snapshot],
    summary: serde_json::Value,
) -> Result<()> {
    let v = serde_json::json!({
        "format": "fdem.fluid.profiles.v1",
        "n_nodes": net.n_nodes(),
        "x": net.node_xy.iter().map(|p| p[0]).collect::<Vec<_>>(),
        "y": net.node_xy.iter().map(|p| p[1]).collect::<Vec<_>>(),
        "snapshots": snaps.iter().map(|s| serde_json::json!({"t": s.t, "pressure": s.pressure, "saturation": s.saturation})).collect::<Vec<_>>(),
        "summary": summary,
    });
    let text = serde_json::to_string_pretty(&v).map_err(|e| Error::Other(e.to_string()))?;
    std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
}

/// Writes `fluid_{index:04}.vtu` into `dir` and adds it to `pvd`.
pub fn write_network_vtu(
    dir: &Path,
    index: usize,
    net: &Network,
    snap: &Snapshot,
    aperture: &[f64],
    wet: &[bool],
    pvd: &mut Pvd,
) -> Result<()> {
    let name = format!("fluid_{index:04}.vtu");
    let wet_f: Vec<f64> = wet.iter().map(|&w| w as u8 as f64).collect();
    write_vtu(
        &dir.join(&name),
        &net.node_xy,
        Cells::Lines(&net.edge_nodes),
        &[
            Field::scalar("pressure", &snap.pressure),
            Field::scalar("saturation", &snap.saturation),
        ],
        &[
            Field::scalar("aperture", aperture),
            Field::scalar("wet", &wet_f),
        ],
    )?;
    pvd.push(snap.t, 0, name);
    pvd.write(&dir.join("fluid.pvd"))
}
