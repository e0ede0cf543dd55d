//! Apertures of a fluid-only run (rigid fractures, no solid solver).
//!
//! Preset-fracture edges take `[[fractures]].aperture` of their fracture (0 there means
//! `fluid.initial_aperture`) and count as broken; other joint edges are intact (aperture 0,
//! not broken, so they carry no flow); well edges take `[[wells]].aperture`. Lengths are the
//! network's initial edge lengths.

use fdem_scene::network::EdgeKind;
use fdem_scene::Model;

/// The coupling arrays of DESIGN §7 for rigid fractures.
#[derive(Debug, Clone, PartialEq)]
pub struct Apertures {
    pub start: Vec<f64>,
    pub end: Vec<f64>,
    pub length: Vec<f64>,
    pub broken: Vec<bool>,
}

pub fn rigid_apertures(model: &Model) -> Apertures {
    let scene = &model.scene.scene;
    let d0 = scene
        .fluid
        .as_ref()
        .map(|f| f.initial_aperture)
        .unwrap_or(0.0);
    let net = &model.network;
    let mut a = Apertures {
        start: vec![],
        end: vec![],
        length: net.edge_length.clone(),
        broken: vec![],
    };
    for kind in &net.edge_kind {
        let (ap, broken) = match *kind {
            EdgeKind::Joint {
                joint,
                preset: true,
            } => {
                let f = model.disc.joints.fracture[joint as usize]
                    .and_then(|f| scene.fractures.get(f as usize));
                let ap = f.map(|f| f.aperture).filter(|&x| x > 0.0).unwrap_or(d0);
                (ap, true)
            }
            EdgeKind::Joint { preset: false, .. } => (0.0, false),
            EdgeKind::Well { well } => (
                scene
                    .wells
                    .get(well as usize)
                    .map(|w| w.aperture)
                    .unwrap_or(d0),
                false,
            ),
        };
        a.start.push(ap);
        a.end.push(ap);
        a.broken.push(broken);
    }
    a
}
