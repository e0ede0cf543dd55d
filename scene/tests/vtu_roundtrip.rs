//! VTU output read back: points, cells and fields exactly as written; PVD index well formed.

use fdem_scene::vtu::{read_vtu, write_vtu, Cells, Field, Pvd};

#[test]
fn vtu_round_trip_is_exact() {
    let dir = std::env::temp_dir().join(format!("fdem-vtu-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let points = [
        [0.0, 0.0],
        [1.0, 0.0],
        [0.1 + 0.2, 1.0 / 3.0],
        [-2.5e-7, 7.0],
    ];
    let tris = [[0u32, 1, 2], [0, 2, 3]];
    let p: Vec<f64> = vec![1.0e7, -3.3, f64::MIN_POSITIVE, 0.1];
    let stress = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
    let disp = [[1e-3, -2e-3], [0.0, 0.0], [1.0 / 7.0, 2.0], [3.0, 4.0]];
    write_vtu(
        &dir.join("t.vtu"),
        &points,
        Cells::Triangles(&tris),
        &[
            Field::scalar("pressure", &p),
            Field::vector("displacement", &disp),
        ],
        &[Field::components("stress", 3, stress.clone())],
    )
    .unwrap();
    let back = read_vtu(&dir.join("t.vtu")).unwrap();
    assert_eq!(back.points.len(), 4);
    for (a, b) in points.iter().zip(&back.points) {
        assert_eq!([a[0], a[1], 0.0], *b, "bit-exact coordinates");
    }
    assert_eq!(back.connectivity, vec![0, 1, 2, 0, 2, 3]);
    assert_eq!(back.offsets, vec![3, 6]);
    assert_eq!(back.types, vec![5, 5]);
    assert_eq!(back.point_data["pressure"], (1, p));
    assert_eq!(back.point_data["displacement"].0, 3);
    assert_eq!(back.point_data["displacement"].1[6], 1.0 / 7.0);
    assert_eq!(back.cell_data["stress"], (3, stress));

    write_vtu(
        &dir.join("l.vtu"),
        &points,
        Cells::Lines(&[[0, 1], [2, 3]]),
        &[],
        &[Field::scalar("aperture", &[1e-5, 2e-5])],
    )
    .unwrap();
    let lines = read_vtu(&dir.join("l.vtu")).unwrap();
    assert_eq!(lines.types, vec![3, 3]);
    assert_eq!(lines.cell_data["aperture"].1, vec![1e-5, 2e-5]);

    // A field of the wrong length is an error, not a corrupt file.
    let err = write_vtu(
        &dir.join("x.vtu"),
        &points,
        Cells::Triangles(&tris),
        &[Field::scalar("p", &[1.0])],
        &[],
    );
    assert!(err
        .unwrap_err()
        .to_string()
        .contains("field 'p' has 1 values"));

    let mut pvd = Pvd::default();
    pvd.push(0.0, 0, "t.vtu");
    pvd.push(0.0, 1, "l.vtu");
    pvd.write(&dir.join("run.pvd")).unwrap();
    let text = std::fs::read_to_string(dir.join("run.pvd")).unwrap();
    assert!(text.contains("<DataSet timestep=\"0.0\" part=\"1\" file=\"l.vtu\"/>"));
    std::fs::remove_dir_all(&dir).ok();
}
