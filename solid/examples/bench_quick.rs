fn main() {
    let opts = fdem_scene::report::CaseOptions {
        scenes_dir: "scenes".into(),
        out_dir: "out".into(),
        threads: 0,
    };
    let r = (fdem_solid::bench_cases()[0].run)(&opts).unwrap();
    println!("{}", serde_json::to_string_pretty(&r).unwrap());
}
