//! `selftrig certify`: a thin layer over `selftrig::certify`.

use std::path::Path;

use selftrig::certify::{certify as run, CertifyOptions, CertifyReport, Claim, StrategyCertificate, Verdict};

use crate::args::Format;
use crate::error::CliError;

/// Certify and print; [`CliError::NotProved`] unless every claim is proved. The delay and
/// loss bounds are `--delay` and `--losses`, each defaulting to the scenario's `[network]`.
pub fn certify(path: &Path, mut o: CertifyOptions, network: (Option<f64>, Option<u32>), format: Format) -> Result<(), CliError> {
    let p = crate::commands::load(path)?;
    (o.delay, o.losses) = network_bounds(path, &p, network)?;
    let report = run(&p, &o).map_err(CliError::Certify)?;
    match format {
        Format::Table => crate::stdout::print(&text(&report))?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&report)?)?,
    }
    if report.all_proved() {
        Ok(())
    } else {
        Err(CliError::NotProved)
    }
}

/// `--delay` and `--losses`, or the bounds of the scenario's `[network]` (none: 0 and 0).
fn network_bounds(path: &Path, p: &selftrig::scenario::Problem, (delay, losses): (Option<f64>, Option<u32>)) -> Result<(f64, u32), CliError> {
    let net = p.network.as_ref();
    let losses = match (losses, net.map(|n| n.max_consecutive())) {
        (Some(m), _) => m,
        (None, None) => 0,
        (None, Some(Some(m))) => m,
        (None, Some(None)) => {
            return Err(CliError::Network(format!(
                "{}: the [network]'s losses are random without `max_consecutive`, so no number of losses in a row bounds them: \
                 give `dropout.max_consecutive` in the file, or --losses M to certify for at most M",
                path.display()
            )))
        }
    };
    Ok((delay.unwrap_or_else(|| net.map_or(0.0, |n| n.delay_bound())), losses))
}

/// The report as text.
fn text(r: &CertifyReport) -> String {
    let mut out = format!(
        "certify `{}`: every x_k with |x_k| <= {}, every parameter in its range, every disturbance in its bounds\n",
        r.scenario, r.radius
    );
    if let Some(n) = &r.network {
        out += &format!(
            "network: transmission delays up to D = {} s and at most {} consecutive losses: holds up to h(x_k) + {} h_sup + D, the previous sample's input (within the claim of x_k) in force for the first D seconds\n",
            n.delay, n.losses, n.losses
        );
    }
    for s in &r.strategies {
        out += &strategy_text(s);
    }
    for s in &r.skipped {
        out += &format!("{}: not certified: {}\n", s.name, s.reason);
    }
    if r.strategies.is_empty() {
        out += "no strategy has a claim certify can prove\n";
    }
    out
}

fn strategy_text(s: &StrategyCertificate) -> String {
    let verdict = match s.verdict {
        Verdict::Proved => "PROVED".to_string(),
        Verdict::Refuted => "REFUTED".to_string(),
        Verdict::Undecided => format!(
            "undecided (proved on at least {:.4}% of the ball; undecided boxes of total volume {:.3e})",
            100.0 * s.proved_fraction,
            s.undecided_volume
        ),
    };
    let mut out = format!("{} [{}]: {}: {verdict}\n", s.name, s.kind, s.claim);
    out += &format!("    {} boxes in {:.2} s", s.boxes, s.seconds);
    if let Some(w) = s.worst_ratio {
        out += &format!(", measured/allowed <= {w:.6} on the proved boxes");
    }
    out += &format!("\n    origin: {}\n", s.origin);
    if let Some(w) = &s.witness {
        let params: Vec<String> = w.parameters.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let dist: Vec<String> = w.disturbance.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        out += &format!(
            "    witness (simulated): x_k = {:?}, {}{}, t = {:.6e} s after t_k, measured/allowed = {:.6}\n",
            w.x_k,
            params.join(", "),
            if dist.is_empty() { String::new() } else { format!(", constant {}", dist.join(", ")) },
            w.t,
            w.ratio
        );
    }
    if s.verdict != Verdict::Proved {
        for b in s.undecided.iter().take(3) {
            out += &format!("    undecided box: {:?} .. {:?}\n", b.lower, b.upper);
        }
    }
    out
}

/// The options of `certify --timing`.
pub struct TimingArgs {
    pub rule: Option<String>,
    pub depth: u32,
    pub cap: f64,
    pub out: Option<std::path::PathBuf>,
}

/// Build, print and write a timing table.
pub fn timing(path: &Path, o: &CertifyOptions, t: &TimingArgs, format: Format) -> Result<(), CliError> {
    use selftrig::certify::timing::{timing as build, TimingOptions, MAX_TIMING_BOXES};
    let p = crate::commands::load(path)?;
    if !(o.radius.is_finite() && o.radius > 0.0) {
        return Err(CliError::Certify(selftrig::certify::CertifyError::Radius(o.radius)));
    }
    if !(t.cap.is_finite() && t.cap > 0.0) {
        return Err(CliError::Timing(format!("--cap must be a positive finite number of seconds, got {}", t.cap)));
    }
    let n = p.model.states.len() as u32;
    if n + t.depth > MAX_TIMING_BOXES.trailing_zeros() {
        return Err(CliError::Timing(format!(
            "--depth {} gives 2^{} boxes for {n} states, more than the limit of {MAX_TIMING_BOXES}: give a smaller --depth",
            t.depth,
            n + t.depth
        )));
    }
    let claim = timing_claim(&p, o, t)?;
    let pool = selftrig::batch::thread_pool(o.threads).map_err(CliError::Batch)?;
    let start = std::time::Instant::now();
    let table = pool.install(|| build(&p, claim, &TimingOptions { radius: o.radius, depth: t.depth, cap: t.cap, order: o.order }));
    let seconds = start.elapsed().as_secs_f64();
    let doc = serde_json::json!({ "scenario": p.name, "radius": o.radius, "seconds": seconds, "timing": table });
    if let Some(out) = &t.out {
        write_atomic(out, &serde_json::to_string_pretty(&table)?)?;
    }
    match format {
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&doc)?)?,
        Format::Table => crate::stdout::print(&timing_text(&p.name, o.radius, &table, t.cap, seconds))?,
    }
    Ok(())
}

/// The rule of `--timing`.
fn timing_claim(p: &selftrig::scenario::Problem, o: &CertifyOptions, t: &TimingArgs) -> Result<Claim, CliError> {
    if let Some(r) = &t.rule {
        return parse_rule(r).ok_or_else(|| {
            CliError::Timing(format!("--rule `{r}`: expected `lebesgue:D` or `relative:C` with D, C positive numbers"))
        });
    }
    let with: Vec<(String, Claim)> = p
        .strategies
        .iter()
        .filter(|s| o.strategy.is_none() || o.strategy.as_deref() == Some(s.name.as_str()))
        .filter_map(|s| Claim::of(s).ok().map(|(c, _)| (s.name.clone(), c)))
        .collect();
    match with.as_slice() {
        [(_, c)] => Ok(*c),
        [] => Err(CliError::Timing("no strategy with a rule or a deviation claim: give --rule".into())),
        _ => Err(CliError::Timing(format!(
            "several strategies have a claim ({}): give --strategy NAME or --rule",
            with.iter().map(|(n, _)| format!("`{n}`")).collect::<Vec<_>>().join(", ")
        ))),
    }
}

/// `lebesgue:D` or `relative:C`.
fn parse_rule(r: &str) -> Option<Claim> {
    let (kind, v) = r.split_once(':')?;
    let v: f64 = v.trim().parse().ok().filter(|v: &f64| v.is_finite() && *v > 0.0)?;
    match kind.trim() {
        "lebesgue" => Some(Claim::Deviation { limit: v }),
        "relative" => Some(Claim::Relative { c: v }),
        _ => None,
    }
}

fn timing_text(name: &str, radius: f64, t: &selftrig::strategy::region::RegionTable, cap: f64, seconds: f64) -> String {
    let n = t.regions.len();
    let lo: Vec<f64> = t.regions.iter().map(|r| r.tau_lo).collect();
    let min = lo.iter().copied().fold(f64::INFINITY, f64::min);
    let mean = lo.iter().sum::<f64>() / n.max(1) as f64;
    let capped = lo.iter().filter(|v| **v >= cap).count();
    let hi = t.regions.iter().filter(|r| r.tau_hi.is_some()).count();
    format!(
        "certify --timing `{name}`: rule {}, {n} boxes covering |x_k| <= {radius}, in {seconds:.2} s\n\
         tau_lo: min {min:.6e} s, mean {mean:.6e} s ({capped} boxes at the cap of {cap} s)\n\
         tau_hi proved on {hi} of {n} boxes\n",
        t.rule
    )
}

/// Write `text` to `path` whole or not at all (a temporary file beside it, renamed).
fn write_atomic(path: &Path, text: &str) -> Result<(), CliError> {
    let tmp = path.with_extension("partial");
    let err = |e: std::io::Error| CliError::Timing(format!("cannot write {}: {e}", path.display()));
    std::fs::write(&tmp, text).map_err(err)?;
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        err(e)
    })
}
