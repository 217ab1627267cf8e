//! `design`, `tune` and `verify`: thin layers over `selftrig::design`, the tuning of
//! `selftrig-sampler` and `selftrig::verify`.

use crate::args::Format;
use selftrig::design::{report, DesignReport};
use selftrig::scenario;
use selftrig::verify::{verify as run_verify, VerifyOptions};
use selftrig::sampler::{tune as tune_nu, TuningRule};
use serde_json::{json, Value};
use std::path::Path;

fn vecf(v: &[f64]) -> String {
    format!("({})", v.iter().map(|x| format!("{x:.4}")).collect::<Vec<_>>().join(", "))
}

fn ms(v: f64) -> String {
    format!("{:.6} ms", v * 1e3)
}

fn design_text(r: &DesignReport, p: &scenario::Problem) -> String {
    let l = &r.lipschitz;
    let params: Vec<String> = p.model.parameters.iter().map(|q| format!("{} in [{}, {}]", q.name, q.range[0], q.range[1])).collect();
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
    o += &format!(
        "M1 = {:.4} (estimate: largest sup|x(t)|/|x0| of the continuous loop, {} runs; worst x0 = {}, eta = {})\n",
        r.m1.m1,
        r.m1.runs,
        vecf(&r.m1.x0),
        vecf(&r.m1.eta)
    );
    if let Some(v) = r.m1_proven {
        o += &format!("M1 = {v:.4} (proven: sqrt(c2/c1) of the Lyapunov certificate)\n");
    }
    match r.m2 {
        Some((m2, runs)) => o += &format!("M2 = {m2:.4} (estimate: largest sup|x(t)|/wbar from x = 0 under constant disturbances at the bound corners, {runs} runs)\n"),
        None => o += "M2: no disturbance (wbar = 0)\n",
    }
    match &r.tau_star {
        Ok((t, alpha, rule)) => {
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
    for d in &r.robust {
        o += &format!("robust `{}`: nu = {:?}\n", d.name, d.nu);
        o += &format!(
            "  constants: {}\n",
            d.constants.iter().map(|(k, v, src)| format!("{k} = {v} ({src})")).collect::<Vec<_>>().join(", ")
        );
        match (d.tuning_value, d.satisfied) {
            (Some(v), Some(ok)) => {
                let delta = d.constants.iter().find(|c| c.0 == "delta").map_or(f64::NAN, |c| c.1);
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
    }
    for (n, why) in &r.skipped {
        o += &format!("robust `{n}`: {why}\n");
    }
    o
}

fn design_json(r: &DesignReport) -> Value {
    let l = &r.lipschitz;
    let strategies: serde_json::Map<String, Value> = r
        .robust
        .iter()
        .map(|d| {
            let mut m = json!({
                "nu": d.nu, "tuning_value": d.tuning_value, "satisfied": d.satisfied,
                "tuning_argmax_r": d.tuning_argmax, "h_min": d.h_min, "h_mid": d.h_mid, "h_max": d.h_max,
                "nu2_required": d.nu2_required,
            });
            for (k, v, src) in &d.constants {
                m[k] = json!(v);
                m[format!("{k}_source")] = json!(src);
            }
            (d.name.clone(), m)
        })
        .collect();
    let (tau, tau_at, alpha) = match &r.tau_star {
        Ok((t, a, _)) => (json!(t.value), json!(t.at), json!(a)),
        Err(e) => (Value::Null, json!(e), Value::Null),
    };
    json!({
        "radius": r.radius,
        "L_lower": l.l.lower, "L_lower_at": l.l.lower_at, "L_lower_eta": l.l.lower_eta,
        "L_upper": l.l.upper, "L_gap": l.l.gap, "L_boxes": l.l.boxes, "L_converged": l.l.converged,
        "L_fu": [l.l_fu.lower, l.l_fu.upper], "L_kappa_x": [l.l_kx.lower, l.l_kx.upper],
        "M1": r.m1.m1, "M1_proven": r.m1_proven, "M1_runs": r.m1.runs, "M1_x0": r.m1.x0, "M1_eta": r.m1.eta, "M1_kind": "estimate",
        "M2": r.m2.map(|m| m.0), "M2_runs": r.m2.map(|m| m.1), "wbar": r.wbar,
        "tau_star": tau, "tau_star_at": tau_at, "alpha": alpha,
        "strategies": strategies,
    })
}

/// `M1` of a certificate file written by `selftrig lyapunov --format json`, checked to be a
/// certificate that passed its check and that covers the ball of radius `radius`.
pub fn certificate_m1(path: &Path, radius: f64) -> Result<f64, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: cannot read the certificate: {e}", path.display()))?;
    let v: Value = serde_json::from_str(&text).map_err(|e| format!("{}: not a certificate (JSON of `selftrig lyapunov --format json`): {e}", path.display()))?;
    let status = v["status"].as_str().unwrap_or("");
    if status != "certified" {
        return Err(format!("{}: the certificate's status is `{status}`, not `certified`", path.display()));
    }
    let r = v["radius"].as_f64().ok_or_else(|| format!("{}: no `radius`", path.display()))?;
    if r < radius {
        return Err(format!("{}: the certificate holds on |x| <= {r}, smaller than the design region |x| <= {radius}", path.display()));
    }
    v["M1"].as_f64().filter(|m| m.is_finite() && *m >= 1.0).ok_or_else(|| format!("{}: no valid `M1`", path.display()))
}

/// `selftrig design`.
pub fn design(path: &Path, radius: f64, format: Format, seed: u64, certificate: Option<&Path>) -> Result<(), String> {
    let p = scenario::load(path).map_err(|e| e.to_string())?;
    let proven = certificate.map(|c| certificate_m1(c, radius)).transpose()?;
    let r = report(&p, radius, seed, proven)?;
    match format {
        Format::Table => print!("{}", design_text(&r, &p)),
        Format::Json => println!("{}", serde_json::to_string_pretty(&design_json(&r)).map_err(|e| e.to_string())?),
    }
    Ok(())
}

/// The arguments of `selftrig tune`.
pub struct TuneArgs<'a> {
    pub path: &'a Path,
    pub delta: f64,
    pub h_max: f64,
    pub nu0: Option<f64>,
    pub l: Option<f64>,
    pub m1: Option<f64>,
    pub m2: Option<f64>,
    pub radius: Option<f64>,
    pub strategy: Option<String>,
    pub certificate: Option<&'a Path>,
    pub format: Format,
}

/// `selftrig tune`.
pub fn tune(a: TuneArgs<'_>) -> Result<(), String> {
    let p = scenario::load(a.path).map_err(|e| e.to_string())?;
    if !(a.delta.is_finite() && a.delta > 0.0) {
        return Err(format!("--delta must be a positive finite number, got {}", a.delta));
    }
    if !(a.h_max.is_finite() && a.h_max > 0.0) {
        return Err(format!("--h-max must be a positive finite number of seconds, got {}", a.h_max));
    }
    let robust: Vec<_> = p.strategies.iter().filter(|s| s.kind == selftrig::scenario::StrategyKind::Robust).collect();
    let chosen = match &a.strategy {
        Some(n) => Some(*robust.iter().find(|s| &s.name == n).ok_or_else(|| format!("no robust strategy named `{n}` in {}", a.path.display()))?),
        None => robust.first().copied(),
    };
    let key = |k: &str| {
        chosen.and_then(|s| match k {
            "L" => s.constants.l,
            "M1" => s.constants.m1,
            _ => s.constants.m2,
        })
    };
    let wbar = p.disturbances.wbar();
    let proven = match a.certificate {
        Some(c) => Some(certificate_m1(c, a.radius.unwrap_or(0.0))?),
        None => None,
    };
    let mut sources = Vec::new();
    let mut computed: Option<DesignReport> = None;
    let mut get = |name: &str, flag: Option<f64>, file: Option<f64>| -> Result<f64, String> {
        if let Some(v) = flag {
            sources.push(if name.contains("proven") { format!("{name}: {v}") } else { format!("{name} = {v} (command line)") });
            return Ok(v);
        }
        if let Some(v) = file {
            sources.push(format!("{name} = {v} (file)"));
            return Ok(v);
        }
        if name == "M2" && wbar == 0.0 {
            sources.push("M2 = 0 (no disturbance)".into());
            return Ok(0.0);
        }
        let radius = a.radius.ok_or_else(|| format!("{name} is neither given (--{name}) nor in the robust strategy: give --radius to compute it"))?;
        if computed.is_none() {
            computed = Some(report(&p, radius, 1, None)?);
        }
        let r = computed.as_ref().expect("computed");
        let v = match name {
            "L" => r.lipschitz.l.upper,
            "M1" => r.m1.m1,
            _ => r.m2.map_or(0.0, |m| m.0),
        };
        sources.push(format!("{name} = {v} (computed over |x| <= {radius}{})", if name == "L" { ", rigorous upper bound" } else { ", simulation estimate" }));
        Ok(v)
    };
    let l = get("L", a.l, key("L"))?;
    let m1 = match proven {
        Some(v) if a.m1.is_none() && key("M1").is_none() => {
            get("M1 (proven by the Lyapunov certificate)", Some(v), None)?
        }
        _ => get("M1", a.m1, key("M1"))?,
    };
    let m2 = get("M2", a.m2, key("M2"))?;
    let nu0 = a.nu0.unwrap_or(0.15 * a.delta);
    let rule = TuningRule::new(l, m1, m2, a.delta, wbar).map_err(|e| e.to_string())?;
    let t = tune_nu(&rule, nu0, a.h_max).map_err(|e| e.to_string())?;
    let nu = t.sampler.nu();
    let x0max = p.initial_conditions.iter().map(|x| x.iter().map(|v| v * v).sum::<f64>().sqrt()).fold(0.0, f64::max);
    let h_min = t.sampler.h_min(m1, m2, wbar, x0max);
    let b = chosen.and_then(|s| s.ultimate_bound);
    let h_mid = b.map(|b| t.sampler.h_mid(b));
    let name = chosen.map_or("robust self-triggered (tuned)".to_string(), |s| s.name.clone());
    let block = format!(
        "[[strategy]]\nname = \"{name}\"\nkind = \"robust\"\nnu = [{:?}, {:?}, {:?}, {:?}]\nL = {l:?}\nM1 = {m1:?}\nM2 = {m2:?}\ndelta = {:?}\n",
        nu[0], nu[1], nu[2], nu[3], a.delta
    );
    match a.format {
        Format::Table => {
            println!("constants: {}, wbar = {wbar}", sources.join(", "));
            println!("nu = [{:?}, {:?}, {:?}, {:?}] (nu1 = L, nu3 from h_max, nu2 the smallest the tuning rule allows)", nu[0], nu[1], nu[2], nu[3]);
            println!("tuning rule: {:.6} <= delta = {} (certified upper bound {:.6})", t.check.value, a.delta, t.check.upper);
            println!(
                "h_min = {}, h_mid = {}, h_max = {}",
                ms(h_min),
                h_mid.map_or("- (no ultimate bound `b` in the strategy)".to_string(), ms),
                ms(t.sampler.h_max())
            );
            println!("\n{block}");
        }
        Format::Json => {
            let doc = json!({
                "nu": nu, "L": l, "M1": m1, "M2": m2, "wbar": wbar, "delta": a.delta, "nu0": nu0,
                "tuning_value": t.check.value, "tuning_upper": t.check.upper, "satisfied": t.check.satisfied,
                "h_min": h_min, "h_mid": h_mid, "h_max": t.sampler.h_max(), "strategy_block": block, "sources": sources,
            });
            println!("{}", serde_json::to_string_pretty(&doc).map_err(|e| e.to_string())?);
        }
    }
    Ok(())
}

/// `selftrig verify`: returns whether every check held.
pub fn verify(path: &Path, o: &VerifyOptions, format: Format, quiet: bool) -> Result<bool, String> {
    let p = scenario::load(path).map_err(|e| e.to_string())?;
    let cases = selftrig::verify::parameter_cases(&p.model, p.settings.horizon, o).len();
    let total = (cases * p.initial_conditions.len() * p.strategies.len()) as u64;
    let pb = crate::commands::progress_bar(total, quiet);
    let verdicts = run_verify(&p, o, &|| pb.inc(1))?;
    pb.finish_and_clear();
    let all_ok = verdicts.iter().all(|v| v.ok());
    match format {
        Format::Table => {
            println!(
                "verify `{}`: {} initial conditions x {cases} parameter cases (corners of the range, {} seeded interior points{}), checked at every instant on the dense output",
                p.name,
                p.initial_conditions.len(),
                o.samples,
                if p.model.parameters.iter().any(|q| q.time_varying) { format!(", {} seeded time-varying paths", o.paths) } else { String::new() }
            );
            for v in &verdicts {
                println!("{} [{}]: {}: {} {}/{} runs", v.name, v.kind, v.check, if v.ok() { "held in" } else { "FAILED:" }, v.held, v.runs);
                if let Some(n) = &v.note {
                    println!("    note: {n}");
                }
                if let Some(w) = &v.worst {
                    println!(
                        "    worst: x0 = {}, {}, t = {:.6} s, measured/allowed = {:.6}, excess = {:.3e}{}",
                        vecf(&w.x0),
                        w.parameters,
                        w.t,
                        w.ratio,
                        w.excess,
                        w.failure.as_ref().map_or(String::new(), |f| format!(" ({f})"))
                    );
                }
            }
            println!("{}", if all_ok { "all checks held" } else { "some checks failed" });
        }
        Format::Json => {
            let doc: Vec<Value> = verdicts
                .iter()
                .map(|v| {
                    json!({
                        "name": v.name, "kind": v.kind, "check": v.check, "runs": v.runs, "held": v.held, "ok": v.ok(), "note": v.note,
                        "worst": v.worst.as_ref().map(|w| json!({
                            "x0": w.x0, "parameters": w.parameters, "t": w.t, "ratio": w.ratio, "excess": w.excess, "failure": w.failure,
                        })),
                    })
                })
                .collect();
            println!("{}", serde_json::to_string_pretty(&json!({ "scenario": p.name, "ok": all_ok, "strategies": doc })).map_err(|e| e.to_string())?);
        }
    }
    Ok(all_ok)
}

