//! `design`, `tune` and `verify`: thin layers over `selftrig::design`, the tuning of
//! `selftrig-sampler` and `selftrig::verify`.

use crate::args::Format;
use crate::error::CliError;
use selftrig::design::{DelayRequest, DesignReport, RobustDesign, TuneReport, TuneRequest};
use selftrig::scenario;
use selftrig::verify::{verify as run_verify, StrategyOutcome, VerifyOptions};
use std::path::Path;

fn vecf(v: &[f64]) -> String {
    format!("({})", v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", "))
}

fn ms(v: f64) -> String {
    format!("{:.6} ms", v * 1e3)
}

fn design_text(r: &DesignReport, p: &scenario::Problem) -> String {
    let l = &r.lipschitz;
    let widened = |name: &str, range: [f64; 2]| p.model.parameters.iter().any(|q| q.name == name && q.range != range);
    let params: Vec<String> = r
        .parameters
        .iter()
        .map(|(name, range)| {
            let note = if widened(name, *range) { " (its range widened to the plant's `actual` and [sweep] values)" } else { "" };
            format!("{name} in [{}, {}]{note}", range[0], range[1])
        })
        .collect();
    let mut o = format!(
        "design of `{}` over |x| <= {}{}{}\n",
        p.name,
        r.radius,
        if params.is_empty() { String::new() } else { format!(", {}", params.join(", ")) },
        if r.wbar > 0.0 { format!(", wbar = {}", r.wbar) } else { String::new() }
    );
    o += "L = max_eta L_{f,u} L_{kappa,x} (Lemma 1):\n";
    o += &format!("  lower estimate {:.6} at x = {}, eta = {}\n", l.l.lower, vecf(&l.l.lower_at), vecf(&l.l.lower_eta));
    o += &format!(
        "  upper bound    {:.6} (rigorous: outward-rounded interval branch and bound; gap {:.2}%, {} boxes, {})\n",
        l.l.upper,
        100.0 * l.l.gap,
        l.l.boxes,
        if l.l.converged { "converged" } else { "box budget exhausted before the tolerance" }
    );
    o += &format!("  L_{{f,u}} in [{:.6}, {:.6}], L_{{kappa,x}} in [{:.6}, {:.6}]\n", l.l_fu.lower, l.l_fu.upper, l.l_kx.lower, l.l_kx.upper);
    match r.m1.estimate() {
        Ok(m1) => {
            o += &format!(
                "M1 = {m1:.4} (estimate: largest sup|x(t)|/|x0| of the continuous loop, {} runs; worst x0 = {}, eta = {})\n",
                r.m1.runs,
                vecf(&r.m1.x0),
                vecf(&r.m1.eta)
            )
        }
        Err(why) => o += &format!("M1: unavailable, the continuous loop is not stable on |x| <= {}: {why}\n", r.radius),
    }
    if let Some(v) = r.m1_proven {
        o += &format!("M1 = {v:.4} (proven: sqrt(c2/c1) of the Lyapunov certificate)\n");
    }
    match r.m2.as_ref().map(|m| (m.estimate(), m.runs)) {
        Some((Ok(m2), runs)) => {
            o += &format!("M2 = {m2:.4} (estimate: largest sup|x(t)|/wbar from x = 0 under constant disturbances at the bound corners, {runs} runs)\n")
        }
        Some((Err(why), _)) => o += &format!("M2: unavailable, the continuous loop is not stable under the disturbance bound: {why}\n"),
        None => o += "M2: no disturbance (wbar = 0)\n",
    }
    if !r.drift.is_empty() {
        o += &format!(
            "Lemma 1: the dynamics depend on {} directly, not only through u; its bound (6) then needs more than L = L_fu L_kappa,x and the overshoot M1 (see the errata of the paper in the book): the tuning rule and d_max below are design figures for this plant, `certify` proves claims\n",
            r.drift.join(", ")
        );
    }
    match &r.tau_star {
        Ok(selftrig::design::TauStarDesign { tau_star: t, alpha, rule }) => {
            o += &format!(
                "tau_star = {:.6} s (homogeneous sampler, alpha = {alpha}, never later than the nominal event {rule}; {} states of the homogenised unit sphere with |x_k| <= {}; minimum at x_k = {})\n",
                t.value,
                t.points,
                r.radius,
                vecf(&t.at)
            )
        }
        Err(e) => o += &format!("tau_star: not computed ({e})\n"),
    }
    let u0 = selftrig::design::network::initial_input(p);
    for d in &r.robust {
        o += &robust_text(d, &u0);
    }
    for (n, why) in &r.skipped {
        o += &format!("robust `{n}`: {why}\n");
    }
    o
}

/// The lines of one robust strategy in `design`'s text (`u0`: the input before the first
/// packet).
fn robust_text(d: &RobustDesign, u0: &[f64]) -> String {
    let mut o = String::new();
    o += &format!("robust `{}`: nu = {:?}\n", d.name, d.nu);
    o += &format!(
        "  constants: {}\n",
        d.constants.list().iter().map(|c| format!("{} = {} ({})", c.name, c.value, c.source_word())).collect::<Vec<_>>().join(", ")
    );
    match (d.tuning_value, d.satisfied) {
        (Some(v), Some(ok)) => {
            let delta = d.constants.delta.map_or(f64::NAN, |c| c.value);
            o += &format!(
                "  tuning rule: max_r (M1 r + M2 wbar) L [(1 + nu0/(nu2 r + nu3))^(L/nu1) - 1] = {v:.6} {} delta = {delta}: {} (attained {})\n",
                if ok { "<=" } else { ">" },
                if ok { "satisfied, Theorem 1 applies" } else { "NOT satisfied, Theorem 1 does not cover this tuning" },
                d.tuning_argmax.map_or("as r -> inf".to_string(), |r| format!("at r = {r:.6}"))
            );
        }
        _ => o += "  tuning rule: not checked (give `delta` in the strategy)\n",
    }
    if let Some(n2) = d.nu2_required {
        o += &format!("  smallest nu2 that satisfies the tuning rule with these nu0, nu1, nu3 and constants: {n2:.6}\n");
    }
    o += &format!(
        "  h_min = {} (|x0| <= largest initial condition), h_mid = {}, h_max = {}\n",
        ms(d.h_min),
        d.h_mid.map_or("- (give the ultimate bound `b`)".to_string(), ms),
        ms(d.h_max)
    );
    if let Some(n) = &d.delay {
        o += &delay_text(n, u0, d.constants.delta.map_or(f64::NAN, |c| c.value));
    }
    o
}

/// The line, after `indent`, on what a delay-aware rule models and the input before the first
/// packet.
fn initial_text(indent: &str, u0: &[f64], sigma0: f64, delta: f64) -> String {
    format!(
        "{indent}model: the sampler at the sensor, the exact sample, packets in order; before the first packet the input u0 = {u0:?} (`network.initial_input`, zero when not given): its forcing L_fu |u0 - kappa(x_k)| <= sigma0 = {sigma0:.6}, the rule's stale forcing max(delta, sigma0) = {:.6}\n",
        delta.max(sigma0)
    )
}

/// The delay-aware rule's lines of one robust strategy (`design --d-max`).
fn delay_text(n: &selftrig::design::DelayDesign, u0: &[f64], delta: f64) -> String {
    let losses = if n.losses > 0 { format!(", at most {} consecutive losses", n.losses) } else { String::new() };
    let mut o = match (n.d_max, n.d_max_by_rule) {
        (Some(d), Some(by_rule)) => format!(
            "  delay-aware rule{losses}: d_max = {d:.6e} s ({}; the rule alone allows {by_rule:.6e} s, h(R) = {})\n",
            if n.capped {
                "capped by h(R): each packet must arrive before the next sample"
            } else {
                "by the rule with these constants: a design figure, not a proof; `certify --delay` proves"
            },
            ms(n.cap)
        ),
        _ => format!("  delay-aware rule{losses}: NOT satisfied on |x| <= R even without delay (no delay is tolerated)\n"),
    };
    if let Some(a) = &n.at {
        o += &format!(
            "  at delay D = {:e} s: sup = {:.6} (certified upper bound {:.6}), D <= h(R): {} => {}\n",
            a.delay,
            a.value,
            a.upper,
            if a.arrives { "yes" } else { "no" },
            if a.satisfied { "satisfied" } else { "NOT satisfied" }
        );
    }
    o + &initial_text("  ", u0, n.initial_forcing, delta)
}

/// The error of `design` or `tune` on the scenario `path`.
fn design_err(path: &Path) -> impl Fn(selftrig::design::DesignError) -> CliError + '_ {
    move |source| CliError::Design { path: path.to_path_buf(), source: Box::new(source) }
}

/// `selftrig design`: the library's design flow ([`selftrig::design::design`]), printed.
pub fn design(path: &Path, radius: f64, format: Format, seed: u64, certificate: Option<&Path>, delays: &DelayRequest) -> Result<(), CliError> {
    // The flags are checked before the scenario is read.
    delays.check().map_err(design_err(path))?;
    let p = crate::input::load(path)?;
    let r = selftrig::design::design(&p, radius, seed, certificate, delays).map_err(design_err(path))?;
    match format {
        Format::Table => crate::stdout::print(&design_text(&r, &p))?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&r.json())?)?,
    }
    Ok(())
}

/// `selftrig tune`.
pub fn tune(path: &Path, req: &TuneRequest<'_>, format: Format) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    let t = selftrig::design::tune(&p, req).map_err(design_err(path))?;
    match format {
        Format::Table => crate::stdout::print(&tune_text(&t, &selftrig::design::network::initial_input(&p)))?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&t.json())?)?,
    }
    Ok(())
}

fn tune_text(t: &TuneReport, u0: &[f64]) -> String {
    let nu = t.tuned.sampler.nu();
    let check = &t.tuned.check;
    let mut o = format!("constants: {}, wbar = {}\n", t.sources().join(", "), t.constants.wbar);
    o += &format!("nu = [{:?}, {:?}, {:?}, {:?}] (nu1 = L, nu3 from h_max, nu2 the smallest the tuning rule allows)\n", nu[0], nu[1], nu[2], nu[3]);
    match &t.network {
        Some(n) => {
            o += &format!(
                "delay-aware rule (delay D = {}, at most {} consecutive losses, |x| <= {}): {:.6} <= delta = {} (certified upper bound {:.6}); h(R) = {} >= D\n",
                ms(n.delay),
                n.losses,
                n.radius,
                check.value,
                t.delta,
                check.upper,
                ms(n.h_at_radius)
            );
            o += &initial_text("", u0, n.initial_forcing, t.delta);
        }
        None => o += &format!("tuning rule: {:.6} <= delta = {} (certified upper bound {:.6})\n", check.value, t.delta, check.upper),
    }
    o += &format!(
        "h_min = {}, h_mid = {}, h_max = {}\n",
        ms(t.h_min),
        t.h_mid.map_or("- (no ultimate bound `b` in the strategy)".to_string(), ms),
        ms(t.tuned.sampler.h_max())
    );
    o + &format!("\n{}\n", t.strategy_block)
}

/// `selftrig verify`: an error when a check did not hold (after printing the report).
pub fn verify(path: &Path, o: &VerifyOptions, format: Format, quiet: bool) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    selftrig::verify::check_options(&p, o)?;
    let cases = selftrig::verify::parameter_cases(&p.model, p.settings.horizon, o).len();
    let total = (cases * p.initial_conditions.len() * p.strategies.len()) as u64;
    let pb = crate::input::progress_bar(total, quiet);
    let verdicts = run_verify(&p, o, &|| pb.inc(1))?;
    pb.finish_and_clear();
    match format {
        Format::Table => crate::stdout::print(&verify_text(&p, o, cases, &verdicts))?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&selftrig::verify::json(&p, &verdicts))?)?,
    }
    if verdicts.iter().all(StrategyOutcome::ok) {
        Ok(())
    } else {
        Err(CliError::VerifyFailed)
    }
}

fn verify_text(p: &scenario::Problem, o: &VerifyOptions, cases: usize, verdicts: &[StrategyOutcome]) -> String {
    let paths = if p.model.parameters.iter().any(|q| q.time_varying) { format!(", {} seeded time-varying paths", o.paths) } else { String::new() };
    let mut out = format!(
        "verify `{}`: {} initial conditions x {cases} parameter cases (corners of the range, {} seeded interior points{paths}), checked at every instant on the dense output\n",
        p.name,
        p.initial_conditions.len(),
        o.samples,
    );
    if let Some(n) = &p.network {
        let at_bounds = match n.at_bounds() {
            Some(b) => format!(
                ", and at its bounds (every delay {} s{})",
                b.delay_bound(),
                b.max_consecutive().filter(|m| *m > 0).map_or(String::new(), |m| format!(", {m} lost in a row then one delivered"))
            ),
            None => String::new(),
        };
        out += &format!("over the scenario's [network] as written{at_bounds}; the deviation is measured from the sample last applied\n");
    }
    for v in verdicts {
        out += &format!("{} [{}]: {}: {} {}/{} runs\n", v.name, v.kind, v.check, if v.ok() { "held in" } else { "FAILED:" }, v.held, v.runs);
        if let Some(n) = &v.note {
            out += &format!("    note: {n}\n");
        }
        if let Some(w) = &v.worst {
            out += &format!(
                "    worst: x0 = {}, {}, t = {:.6} s, measured/allowed = {:.6}, excess = {:.3e}{}\n",
                vecf(&w.x0),
                w.parameters,
                w.t,
                w.ratio,
                w.excess,
                w.failure.as_ref().map_or(String::new(), |f| format!(" ({f})"))
            );
        }
    }
    out += if verdicts.iter().all(StrategyOutcome::ok) { "all checks held\n" } else { "some checks failed\n" };
    out
}

// ---- `design --global` and `tune --global` (Theorem 3's Lhat(r)) ----

use selftrig::design::global::{design_global as run_design_global, tune_global_flow, GlobalError, GlobalLipschitz, GridRequest, TUNED_NAME};

/// The grid request of the command line's `--global` flags.
fn grid_request(g: &crate::args::GlobalGrid) -> GridRequest {
    GridRequest { radii: g.radii.clone(), radius_max: g.radius_max, radius_min: g.radius_min, grid: usize::from(g.grid), max_boxes: g.max_boxes, tol: g.tol }
}

fn global_err(path: &Path) -> impl Fn(GlobalError) -> CliError + '_ {
    move |e| CliError::Design { path: path.to_path_buf(), source: Box::new(selftrig::design::DesignError::Global(Box::new(e))) }
}

/// `selftrig design --global`.
pub fn design_global(path: &Path, g: &crate::args::DesignGlobal, format: Format, seed: u64) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    let r = run_design_global(&p, &grid_request(&g.grid), g.delta, seed).map_err(global_err(path))?;
    match format {
        Format::Table => crate::stdout::print(&global_text(&r, &p))?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&r)?)?,
    }
    Ok(())
}

fn global_text(r: &GlobalLipschitz, p: &scenario::Problem) -> String {
    let mut o = format!(
        "Lhat(r) of Theorem 3 for `{}`, delta = {}: on (r_prev, r], Lhat(r) <= Lhat upper (rigorous bound of L over the ball |x| <= rho that the state reaches within one interval from |x_k| <= r; rho = r + delta / L inner, a lower bound of L on the inner ball; L at the origin {:.6})\n",
        p.name, r.delta, r.l_origin
    );
    o += &format!("{:>12} {:>12} {:>12} {:>14} {:>14} {:>14} {:>9}\n", "r", "rho", "L inner", "L sampled(r)", "L lower(rho)", "Lhat upper", "boxes");
    for c in &r.cells {
        o += &format!(
            "{:>12.6} {:>12.6} {:>12.6} {:>14.6} {:>14.6} {:>14.6} {:>9}{}\n",
            c.r,
            c.rho,
            c.l_inner,
            c.l_sampled,
            c.l_lower,
            c.l_upper,
            c.boxes,
            if c.converged { "" } else { " (budget spent: still a bound)" }
        );
    }
    let last = r.cells.last().map_or(0.0, |c| c.r);
    o + &format!("beyond r = {last}: no guarantee (extend the grid)\n")
}

/// `selftrig tune --global`.
pub fn tune_global(
    path: &Path,
    g: &crate::args::TuneGlobal,
    delta: f64,
    h_max: f64,
    nu0: Option<f64>,
    strategy: Option<&str>,
    format: Format,
) -> Result<(), CliError> {
    let p = crate::input::load(path)?;
    let t = tune_global_flow(&p, &grid_request(&g.grid), delta, h_max, nu0, strategy).map_err(global_err(path))?;
    let name = strategy.unwrap_or(TUNED_NAME);
    match format {
        Format::Table => crate::stdout::print(&t.text(name))?,
        Format::Json => crate::stdout::println(&serde_json::to_string_pretty(&t.document(name))?)?,
    }
    Ok(())
}
