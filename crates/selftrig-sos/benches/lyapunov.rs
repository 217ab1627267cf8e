//! The Lyapunov search's time on the rigid body (`rigid-body`, radius 5, degrees 2 and 4): the
//! measurement the test `sos::rigid_body_radius_5` printed, which checks only the certificate.
//!
//! `cargo bench -p selftrig-sos --features sos --bench lyapunov`. A plain timed run, not
//! criterion.

use selftrig_sos::{lyapunov, Options};
use std::time::Instant;

fn main() {
    if std::env::args().any(|a| a == "--list" || a == "--test") {
        return;
    }
    let text = selftrig::examples::example("rigid-body").expect("built-in");
    let model = selftrig::scenario::from_str(text, "rigid-body.toml").expect("valid scenario").model;
    for degree in [2, 4] {
        let start = Instant::now();
        let found = lyapunov(&model, 5.0, degree, &Options::default());
        let secs = start.elapsed().as_secs_f64();
        let status = found.as_ref().map_or_else(|e| format!("not found: {e}"), |c| format!("{:?}", c.status));
        println!("lyapunov, rigid body, R = 5, degree {degree}: {secs:.3} s, {status}");
    }
}
