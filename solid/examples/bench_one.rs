//! Profiling helper: one fully jointed mesh, N triangles, given threads.
fn main() {
    let n: f64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(8e4);
    let th: usize = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1);
    let steps: u64 = std::env::args()
        .nth(3)
        .and_then(|s| s.parse().ok())
        .unwrap_or(200);
    let model = fdem_solid::bench::jointed_square((4.0 / n).sqrt()).unwrap();
    let mut s = fdem_solid::SolidSolver::new(&model).unwrap();
    s.set_threads(th).unwrap();
    for i in 0..s.n_nodes() {
        let [x, y] = s.x_ref[i];
        s.v[i] = [1e-4 * (3.0 * y).sin(), 1e-4 * (2.0 * x).cos()];
    }
    let r = fdem_solid::bench::throughput(&mut s, steps).unwrap();
    println!(
        "{} triangles, {} joints, {th} threads: {:.3e} triangle-steps/s",
        s.triangles.len(),
        s.joints.len(),
        r * s.triangles.len() as f64
    );
}
