//! A soundness campaign for the rigorous results other than `certify`'s claims (`certify
//! --timing`'s bounds, `design`'s `L`, `design --d-max`'s `d_max`): the generator and checker
//! of `tests/it/soundness_other.rs` for a wall-clock budget, with the release budgets.
//!
//! ```sh
//! cargo run --release --example soundness_other_campaign -p selftrig -- --minutes 30 --seed 7
//! ```
//!
//! Options: `--minutes M` (default 10), `--seed S` (default 1), `--verbose` (a line per case;
//! without it, a line per case with a violation), `--case SEED --engine timing|lipschitz|delay|traffic`
//! (only that case, as a campaign prints it, with the reproducer of each violation). Every
//! violation is printed with its shrunk scenario; the last lines are the summary per engine.
//! Exits 1 when a violation was found.

#[path = "../tests/support/soundness_other/mod.rs"]
mod soundness_other;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |key: &str| args.iter().position(|a| a == key).and_then(|i| args.get(i + 1));
    let parse = |key: &str, default: f64| match value(key) {
        None => Ok(default),
        Some(v) => v.parse::<f64>().ok().filter(|x| x.is_finite() && *x >= 0.0).ok_or_else(|| format!("{key}: expected a non-negative number, got `{v}`")),
    };
    let (minutes, seed) = match (parse("--minutes", 10.0), parse("--seed", 1.0)) {
        (Ok(m), Ok(s)) => (m, s as u64),
        (Err(e), _) | (_, Err(e)) => {
            eprintln!("soundness_other_campaign: {e}");
            std::process::exit(2);
        }
    };
    let verbose = args.iter().any(|a| a == "--verbose");
    if let Some(case) = value("--case") {
        std::process::exit(one_case(case, value("--engine").map_or("delay", String::as_str)));
    }
    let cfg = soundness_other::Config::campaign();
    let summary = soundness_other::drive(seed, minutes * 60.0, &cfg, &|e, case, t| {
        if verbose || !t.findings.is_empty() {
            eprintln!("{} case {case}: {} claims, {} checks, {} violation(s), {:.2} s", e.name(), t.claims, t.checks, t.findings.len(), t.seconds);
        }
    });
    println!("{summary}");
    if summary.violations() > 0 {
        std::process::exit(1);
    }
}

/// `--case SEED --engine E`: that case alone, each violation with its scenario; the exit
/// status.
fn one_case(case: &str, engine: &str) -> i32 {
    use soundness_other::Engine;
    let e = match engine {
        "timing" => Engine::Timing,
        "lipschitz" => Engine::Lipschitz,
        "delay" => Engine::Delay,
        "traffic" => Engine::Traffic,
        other => {
            eprintln!("soundness_other_campaign: --engine `{other}`: expected timing, lipschitz, delay or traffic");
            return 2;
        }
    };
    let Ok(seed) = case.parse::<u64>() else {
        eprintln!("soundness_other_campaign: --case `{case}`: expected a case seed");
        return 2;
    };
    let stop = std::time::Instant::now() + std::time::Duration::from_secs(600);
    let t = soundness_other::run_case(e, seed, &soundness_other::Config::campaign(), stop);
    for f in &t.findings {
        println!("{}\n", f.text());
    }
    println!("{} case {seed}: {} claims, {} checks, {} violation(s), {:.2} s", e.name(), t.claims, t.checks, t.findings.len(), t.seconds);
    i32::from(!t.findings.is_empty())
}
