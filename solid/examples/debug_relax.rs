fn main() {
    let path = std::env::args().nth(1).unwrap();
    let n: u64 = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(200);
    let model = fdem_scene::Model::load(&path).unwrap();
    let mut s = fdem_solid::SolidSolver::new(&model).unwrap();
    let q = fdem_scene::Quality::of(&model.mesh, 25.0);
    eprintln!("{:?}", q);
    eprintln!(
        "tris {} nodes {} joints {} dt {:e} crit {:?}",
        s.triangles.len(),
        s.n_nodes(),
        s.joints.len(),
        s.dt(),
        s.critical_step()
    );
    for k in 0..n {
        s.advance(1000).unwrap();
        let (i, vmax) =
            s.v.iter()
                .enumerate()
                .map(|(i, v)| (i, v[0].hypot(v[1])))
                .fold((0, 0.0), |a, b| if b.1 > a.1 { b } else { a });
        eprintln!(
            "{} t={:.4e} res={:.3e} ke={:.3e} vmax={:.3e} at {:?} m={:.3e}",
            k,
            s.time(),
            s.residual_ratio(),
            s.kinetic_energy(),
            vmax,
            s.x_ref[i],
            s.mass[i]
        );
    }
}
#[allow(dead_code)]
fn unused() {}
