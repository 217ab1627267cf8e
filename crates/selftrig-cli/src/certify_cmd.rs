//! `selftrig certify`: a thin layer over `selftrig::certify`.

use std::path::Path;

use selftrig::certify::{certify as run, CertifyOptions, CertifyReport, StrategyCertificate, Verdict};

use crate::args::Format;
use crate::error::CliError;

/// Certify and print; [`CliError::NotProved`] unless every claim is proved.
pub fn certify(path: &Path, o: &CertifyOptions, format: Format) -> Result<(), CliError> {
    let p = crate::commands::load(path)?;
    let report = run(&p, o).map_err(CliError::Certify)?;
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

/// The report as text.
fn text(r: &CertifyReport) -> String {
    let mut out = format!(
        "certify `{}`: every x_k with |x_k| <= {}, every parameter in its range, every disturbance in its bounds\n",
        r.scenario, r.radius
    );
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
        Verdict::Undecided => format!("undecided (proved on at least {:.4}% of the ball)", 100.0 * s.proved_fraction),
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
