//! Lyapunov certificates of the rigid body: `cargo run --release --features sos --example
//! rigid_body -- [RADIUS] [DEGREE] [--no-reduction] [--json]`.

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let nums: Vec<&String> = args.iter().filter(|a| !a.starts_with("--")).collect();
    let radius: f64 = nums.first().map_or(5.0, |s| s.parse().expect("radius"));
    let degree: u32 = nums.get(1).map_or(4, |s| s.parse().expect("degree"));
    let text = selftrig::examples::example("rigid-body").expect("built-in example");
    let model = selftrig::scenario::from_str(text, "rigid-body.toml").expect("scenario").model;
    let opts = selftrig_sos::Options { facial_reduction: !args.iter().any(|a| a == "--no-reduction"), ..Default::default() };
    let t0 = std::time::Instant::now();
    match selftrig_sos::lyapunov(&model, radius, degree, &opts) {
        Ok(cert) => {
            if args.iter().any(|a| a == "--json") {
                println!("{}", serde_json::to_string_pretty(&selftrig_sos::to_json(&cert)).expect("json"));
            } else {
                print!("{}", selftrig_sos::to_text(&cert, 5));
            }
        }
        Err(e) => println!("error: {e}"),
    }
    println!("total {:.3} s", t0.elapsed().as_secs_f64());
}
