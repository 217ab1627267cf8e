//! Writes a two-panel demo figure to /tmp/selftrig-plot-demo.svg and .png:
//! a damped oscillation on a linear axis, and scattered / step-like sampling intervals on a
//! log axis.
//!
//! Run with `cargo run -p selftrig-plot --example demo [--release]`.

use selftrig_plot::{png, svg, Axis, Chart, Figure, Series};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let n = 20_001;
    let t: Vec<f64> = (0..n).map(|i| 10.0 * i as f64 / (n - 1) as f64).collect();
    let x1: Vec<f64> = t.iter().map(|&t| (-0.35 * t).exp() * (2.2 * t).cos()).collect();
    let x2: Vec<f64> = t.iter().map(|&t| (-0.35 * t).exp() * (-2.2 * (2.2 * t).sin() - 0.35 * (2.2 * t).cos())).collect();

    // A sampled-and-held version of x1: sample every 0.25 s.
    let ts: Vec<f64> = (0..=40).map(|k| 0.25 * k as f64).collect();
    let x1s: Vec<f64> = ts.iter().map(|&t| (-0.35 * t).exp() * (2.2 * t).cos()).collect();

    let states = Chart::new("State response, η = 1", Axis::linear("time [s]"), Axis::linear("state"))
        .with_series(Series::line("x₁ (continuous)", t.clone(), x1))
        .with_series(Series::line("x₂ (continuous)", t.clone(), x2))
        .with_series(Series::steps("x₁ held, T = 0.25 s", ts, x1s))
        .with_size(720, 320);

    // Inter-sampling times [ms]: a self-triggered rule whose intervals grow as the state
    // decays, with jitter; a periodic rule; an event rule shown as points.
    let mut st_t = vec![0.0];
    let mut st_h = Vec::new();
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    while *st_t.last().unwrap() < 10.0 {
        let tk: f64 = *st_t.last().unwrap();
        let h_ms = 2.0 * (0.25 * tk).exp() * (0.7 + 0.6 * rnd());
        st_h.push(h_ms);
        st_t.push(tk + h_ms / 1000.0);
    }
    st_t.pop();
    let mut ev_t = Vec::new();
    let mut ev_h = Vec::new();
    let mut tk = 0.0;
    while tk < 10.0 {
        let h_ms = 0.5 * 10f64.powf(2.5 * rnd()) * (1.0 + 0.3 * tk);
        ev_t.push(tk);
        ev_h.push(h_ms);
        tk += h_ms / 1000.0 * 2.0;
    }
    let periodic_t = vec![0.0, 10.0];
    let periodic_h = vec![1.0, 1.0];
    let intervals = Chart::new("Inter-sampling times", Axis::linear("time [s]"), Axis::log10("interval [ms]"))
        .with_series(Series::steps("self-triggered", st_t, st_h))
        .with_series(Series::steps("periodic, 1 ms", periodic_t, periodic_h))
        .with_series(Series::points("event-triggered", ev_t, ev_h))
        .with_size(720, 320);

    let fig = Figure::new(vec![states, intervals], 1).with_title("selftrig-plot demo");
    fig.validate()?;
    std::fs::write("/tmp/selftrig-plot-demo.svg", svg(&fig))?;
    std::fs::write("/tmp/selftrig-plot-demo.png", png(&fig, 2.0)?)?;
    println!("wrote /tmp/selftrig-plot-demo.svg and /tmp/selftrig-plot-demo.png");
    Ok(())
}
