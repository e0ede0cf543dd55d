//! Profiling helper: `bench_one N THREADS STEPS` on a fully jointed unit square of about N triangles.
fn main() {
    let arg = |k: usize, d: f64| {
        std::env::args()
            .nth(k)
            .and_then(|s| s.parse().ok())
            .unwrap_or(d)
    };
    let (n, th, steps) = (arg(1, 8e4), arg(2, 1.0) as usize, arg(3, 200.0) as u64);
    let model = fdem_solid::bench::jointed_square((4.0 / n).sqrt()).unwrap();
    let mut s = fdem_solid::bench::prepare(&model, th).unwrap();
    let r = fdem_solid::bench::throughput(&mut s, steps).unwrap();
    println!(
        "{} triangles, {} joints, {th} threads: {:.3e} triangle-steps/s",
        s.n_triangles(),
        s.n_joints(),
        r * s.n_triangles() as f64
    );
}
