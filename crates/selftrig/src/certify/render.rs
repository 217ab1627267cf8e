//! The reports of `certify` and `certify --timing` as text (the command line prints them;
//! Python can too).

use super::region::StateRegion;
use super::timing::{Timing, TimingOptions, Why};
use super::{CertifyReport, StrategyCertificate, Verdict};

impl CertifyReport {
    /// The report as text.
    pub fn text(&self) -> String {
        text(self)
    }
}

impl Timing {
    /// The table's summary as text, for the scenario `name`, built with the options `o` in
    /// `seconds`.
    pub fn text(&self, name: &str, o: &TimingOptions, seconds: f64) -> String {
        timing_text(name, o, self, seconds)
    }
}

fn text(r: &CertifyReport) -> String {
    let mut out = format!("certify `{}`: every x_k {}, every parameter in its range, every disturbance in its bounds\n", r.scenario, r.region.phrase());
    if let Some(n) = &r.network {
        let stretch = if n.at_controller() { "max(h(x_k), 2 D)" } else { "h(x_k)" };
        let then = if n.losses == 0 {
            String::new()
        } else if n.at_controller() {
            format!(" + {} timeout", n.losses)
        } else {
            format!(" + {} h_sup", n.losses)
        };
        let phase = if n.delay > 0.0 {
            " + D, the previous sample's input (within the claim of x_k) or the initial input in force for the first D seconds"
        } else {
            ""
        };
        let q = if n.quantizer.is_some() { "; the deviation from the quantized sample q(x_k), kappa and h of q(x_k)" } else { "" };
        out += &format!("{}: holds up to {stretch}{then}{phase}{q}\n", n.describe());
    }
    for s in &r.strategies {
        out += &strategy_text(s, r.region.noun());
    }
    for s in &r.skipped {
        out += &format!("{}: not certified: {}\n", s.name, s.reason);
    }
    if r.strategies.is_empty() {
        out += "no strategy has a claim certify can prove\n";
    }
    out
}

fn strategy_text(s: &StrategyCertificate, region: &str) -> String {
    let verdict = match s.verdict {
        Verdict::Proved => "PROVED".to_string(),
        Verdict::Refuted => "REFUTED".to_string(),
        Verdict::Undecided => {
            format!(
                "undecided (proved on at least {:.4}% of the {region}; undecided boxes of total volume {:.3e})",
                100.0 * s.proved_fraction,
                s.undecided_volume
            )
        }
    };
    let mut out = format!("{} [{}]: {}: {verdict}\n    model: {}\n", s.name, s.kind, s.claim, s.model);
    out += &format!("    {} boxes in {:.2} s", s.boxes, s.seconds);
    if let Some(w) = s.worst_ratio {
        out += &format!(", measured/allowed <= {w:.6} on the proved boxes");
    }
    out += &format!("\n    origin: {}\n", s.origin);
    if let Some(w) = &s.witness {
        let params: Vec<String> = w.parameters.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let dist: Vec<String> = w.disturbance.iter().map(|(k, v)| format!("{k} = {v}")).collect();
        let mut at = vec![format!("x_k = {:?}", w.x_k)];
        at.extend(params);
        if !dist.is_empty() {
            at.push(format!("constant {}", dist.join(", ")));
        }
        out += &format!("    witness (simulated): {}, t = {:.6e} s after t_k, measured/allowed = {:.6}\n", at.join(", "), w.t, w.ratio);
    }
    if s.verdict != Verdict::Proved {
        for b in s.undecided.iter().take(3) {
            out += &format!("    undecided box: {:?} .. {:?}\n", b.lower, b.upper);
        }
        for why in &s.reasons {
            out += &format!("    why undecided: {why}\n");
        }
    }
    out
}

/// What the table's boxes cover: `boxes covering |x_k| <= R`, `boxes covering the box ..`,
/// `cells of the grid N1 x N2 of the box ..`.
fn covering(o: &TimingOptions) -> String {
    match (&o.region, &o.grid) {
        (StateRegion::Ball { radius }, _) => format!("boxes covering |x_k| <= {}", number_text(*radius)),
        (r, None) => format!("boxes covering the box {}", r.sides()),
        (r, Some(g)) => {
            let counts: Vec<String> = g.iter().map(usize::to_string).collect();
            format!("cells of the grid {} of the box {} (row-major: the first state's index slowest)", counts.join(" x "), r.sides())
        }
    }
}

fn timing_text(name: &str, o: &TimingOptions, timing: &Timing, seconds: f64) -> String {
    let cap = o.cap;
    let t = &timing.table;
    let n = t.regions.len();
    let lo: Vec<f64> = t.regions.iter().map(|r| r.tau_lo).collect();
    let min = lo.iter().copied().fold(f64::INFINITY, f64::min);
    let mean = lo.iter().sum::<f64>() / n.max(1) as f64;
    let capped = lo.iter().filter(|v| **v >= cap).count();
    let hi = t.regions.iter().filter(|r| r.tau_hi.is_some()).count();
    let out = timing.left_out.len();
    let besides = if out > 0 { format!(" ({out} more left out, below)") } else { String::new() };
    let longest = lo.iter().copied().fold(0.0, f64::max);
    // tau_hi is searched in steps of cap/256: longer than every tau_lo, they prove none.
    let steps = if hi == 0 && cap / 256.0 > longest {
        format!(" (its steps, cap/256 = {:e} s, are longer than every tau_lo: a smaller --cap may prove it)", cap / 256.0)
    } else {
        String::new()
    };
    let mut text = format!(
        "certify --timing `{name}`: rule {}, {n} {}{besides}, in {seconds:.2} s\n\
         tau_lo: min {min:.6e} s, mean {mean:.6e} s ({capped} boxes at the cap of {} s)\n\
         tau_hi proved on {hi} of {n} boxes{steps}\n",
        t.rule,
        covering(o),
        number_text(cap)
    );
    if matches!(t.claim(), Ok(Some(crate::strategy::EventRule::Relative { .. }))) {
        text += &format!("origin: {}\n", timing.origin);
    }
    if out > 0 {
        text += &left_out_text(timing);
    }
    text
}

/// A number as the user would type it: plain between 1e-4 and 1e15, else with an exponent.
fn number_text(t: f64) -> String {
    if (1e-4..1e15).contains(&t) {
        format!("{t}")
    } else {
        format!("{t:e}")
    }
}

/// The boxes left out of the table, counted by why.
fn left_out_text(timing: &Timing) -> String {
    let mut whys: Vec<(Why, usize)> = Vec::new();
    for l in &timing.left_out {
        match whys.iter_mut().find(|(w, _)| *w == l.why) {
            Some((_, k)) => *k += 1,
            None => whys.push((l.why, 1)),
        }
    }
    let parts: Vec<String> = whys.iter().map(|(w, k)| format!("{k}: {}", w.describe())).collect();
    format!(
        "left out: {} boxes are not in the table (nothing proved of at least the floor, {} s); a region-table strategy's \
         fallback covers them: {}\n",
        timing.left_out.len(),
        timing.floor,
        parts.join("; ")
    )
}
