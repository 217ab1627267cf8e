//! `design` (with the delay-aware rule of `--delay` and of a scenario's `[network]`), `tune`
//! (and `tune --delay`), `design --global` and `tune --global`, feature by feature: what the
//! simulator models, these commands model or refuse, naming the feature's scenario key.
//! Every refusal is checked through the library call the command line and the Python package
//! make, with its message; every feature modelled by a check that fails without it.

use crate::support;
use selftrig::design::global::{global_lipschitz, tune_global, GlobalSettings, GlobalTuneRequest};
use selftrig::design::{certificate_m1, delays_of, report, tune, DesignError, DesignReport, TuneReport, TuneRequest};
use selftrig::scenario::Problem;
use selftrig::verify::{verify, VerifyOptions};
use selftrig_sampler::{max_delay, TuningRule, Universal};

/// The scalar loop `x' = u`, `u = -lambda x` (`L = lambda`, `M1 = 1`, no disturbance) from
/// `x0 = 1`, with the robust sampler `NU` and its claim `lambda |x_applied - x| <= delta`;
/// `network` is the body of a `[network]` section (none when empty).
const LAMBDA: f64 = 2.0;
const DELTA: f64 = 0.5;
const NU: [f64; 4] = [0.1, 2.0, 1.0, 0.05];

fn scalar(network: &str) -> String {
    let [n0, n1, n2, n3] = NU;
    let net = if network.is_empty() { String::new() } else { format!("[network]\n{network}\n") };
    format!(
        "name = \"scalar\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"u\"]\n\
         [controller]\nlaw = [\"-{LAMBDA:e}*x\"]\n\
         [simulation]\nhorizon = 2.0\nrtol = 1e-10\natol = 1e-12\n\
         [initial_conditions]\npoints = [[1.0]]\n{net}\
         [[strategy]]\nname = \"robust\"\nkind = \"robust\"\nnu = [{n0:e}, {n1:e}, {n2:e}, {n3:e}]\nL = {LAMBDA:e}\nM1 = 1.0\ndelta = {DELTA:e}\n"
    )
}

/// A plant of one state and one input with dynamics `f`, control law `law` and the extra
/// TOML `extra` (parameters, disturbances, `[sweep]`); its robust strategy gives `M1` and
/// `delta`, not `L`, which design and tune compute.
fn plant(f: &str, law: &str, extra: &str) -> String {
    format!(
        "name = \"plant\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\n{extra}dynamics = [\"{f}\"]\n\
         [controller]\nlaw = [\"{law}\"]\n[simulation]\nhorizon = 2.0\n\
         [initial_conditions]\npoints = [[0.5]]\n\
         [[strategy]]\nname = \"robust\"\nkind = \"robust\"\nnu = [0.1, 2.0, 1.0, 0.05]\nM1 = 1.0\ndelta = 0.5\n"
    )
}

/// What `selftrig design FILE --radius R [--d-max] [--delay D] [--losses M]` computes.
fn design(p: &Problem, radius: f64, asked: bool, at: Option<f64>, losses: Option<u32>) -> Result<DesignReport, DesignError> {
    let r = report(p, radius, 1, None)?;
    match delays_of(p, asked, at, losses)? {
        Some((at, m)) => r.with_delays(p, at, m),
        None => Ok(r),
    }
}

/// What `selftrig tune FILE --delta 0.5 --h-max 0.05 --radius R [--delay D] [--losses M]`
/// computes (the file gives `L` and `M1`).
fn tune_with(p: &Problem, radius: Option<f64>, delay: Option<f64>, losses: Option<u32>) -> Result<TuneReport, DesignError> {
    tune(p, &TuneRequest { delta: DELTA, h_max: 0.05, radius, delay, losses, ..TuneRequest::default() })
}

/// The global settings of `--global --radii 0.5,1 --delta 0.5`.
fn grid() -> GlobalSettings {
    GlobalSettings { radii: vec![0.5, 1.0], delta: DELTA, tol: 0.05, max_boxes: 20_000, seed: 1 }
}

fn text<T, E: std::fmt::Display>(r: Result<T, E>) -> String {
    match r {
        Ok(_) => panic!("accepted, expected a refusal"),
        Err(e) => e.to_string(),
    }
}

/// The message names the key (in backticks) and says `what`.
fn names(message: &str, key: &str, what: &str) {
    assert!(message.contains(&format!("`{key}`")) && message.contains(what), "{message}");
}

#[test]
fn a_quantizer_is_refused_by_design_and_tune() {
    for q in ["quantization = { step = 0.01 }", "quantization = { ratio = 0.5 }"] {
        let p = support::problem(&scalar(&format!("delay = 1e-3\n{q}")));
        let key = "network.quantization";
        names(&text(design(&p, 1.0, false, None, None)), key, "does not model a quantizer");
        names(&text(design(&p, 1.0, true, Some(1e-4), Some(0))), key, "quantizer");
        names(&text(tune_with(&p, Some(1.0), None, None)), key, "quantizer");
        names(&text(tune_with(&p, Some(1.0), Some(1e-4), Some(0))), key, "quantizer");
        // A quantizer without delay or loss is still one.
        let p = support::problem(&scalar(q));
        names(&text(tune_with(&p, Some(1.0), None, None)), key, "quantizer");
    }
}

#[test]
fn the_controller_side_sampler_is_refused_unless_nothing_is_delayed_or_lost() {
    let p = support::problem(&scalar("delay = 1e-3\nsampler = \"controller\""));
    let key = "network.sampler";
    names(&text(design(&p, 1.0, false, None, None)), key, "round trip");
    names(&text(design(&p, 1.0, true, None, Some(0))), key, "round trip");
    names(&text(tune_with(&p, Some(1.0), None, None)), key, "round trip");
    // Without delay or loss the controller computes h at t_k itself: the sensor's loop.
    let p = support::problem(&scalar("sampler = \"controller\""));
    assert!(design(&p, 1.0, false, None, None).is_ok());
    names(&text(design(&p, 1.0, true, Some(1e-4), None)), key, "round trip");
}

#[test]
fn uncapped_random_losses_are_refused() {
    let p = support::problem(&scalar("dropout = { p = 0.1 }"));
    names(&text(design(&p, 1.0, false, None, None)), "network.dropout", "network.dropout.max_consecutive");
    names(&text(tune_with(&p, Some(1.0), None, None)), "network.dropout", "max_consecutive");
    // A number of losses given designs for it.
    assert_eq!(design(&p, 1.0, true, None, Some(1)).unwrap().robust[0].delay.unwrap().losses, 1);
}

#[test]
fn global_refuses_a_network_that_changes_the_loop() {
    for net in ["delay = 1e-3", "dropout = { max_consecutive = 1 }", "quantization = { step = 0.01 }"] {
        let p = support::problem(&scalar(net));
        names(&text(global_lipschitz(&p, &grid())), "network", "Theorem 3's rule (15)");
        let req = GlobalTuneRequest { settings: grid(), h_max: 0.05, nu0: None };
        names(&text(tune_global(&p, &req)), "network", "does not model the [network]");
    }
    // A network that neither delays, loses nor quantizes is the loop without one.
    let p = support::problem(&scalar("seed = 3"));
    assert!(global_lipschitz(&p, &grid()).is_ok());
}

#[test]
fn an_initial_input_outside_the_inputs_of_the_region_is_refused() {
    // kappa(x) = -2x takes [-2, 2] on |x| <= 1, where L_fu is bounded: u0 = 20 is not in it.
    let p = support::problem(&scalar("delay = 1e-3\ninitial_input = [20.0]"));
    names(&text(design(&p, 1.0, false, None, None)), "network.initial_input", "lies outside the hull");
    names(&text(tune_with(&p, Some(1.0), None, None)), "network.initial_input", "outside the hull");
}

#[test]
fn the_input_before_the_first_packet_is_modelled_by_its_forcing() {
    let rule = TuningRule::new(LAMBDA, 1.0, 0.0, DELTA, 0.0).unwrap();
    let u = Universal::new(NU).unwrap();
    let plain = max_delay(&rule, &u, 0, 1.0).unwrap().unwrap().d_max;
    let delay_of = |net: &str| {
        let p = support::problem(&scalar(net));
        design(&p, 1.0, false, None, None).unwrap().robust[0].delay.unwrap()
    };
    // u0 = kappa(x0) = -2 for the one initial condition: no forcing, the rule of the
    // sampler crate as it is.
    let exact = delay_of("delay = 1e-3\ninitial_input = [-2.0]");
    assert_eq!(exact.initial_forcing, 0.0);
    assert_eq!(exact.d_max, Some(plain));
    // u0 = 0 (not given): L_fu |u0 - kappa(x0)| = 2 > delta: a smaller d_max.
    let zero = delay_of("delay = 1e-3");
    assert!((zero.initial_forcing - 2.0).abs() < 1e-12, "{}", zero.initial_forcing);
    assert!(zero.d_max.unwrap() < 0.8 * plain, "{:?} vs {plain}", zero.d_max);
    // With losses a later sample may be taken before the first packet: the region's hull.
    let lossy = delay_of("delay = 1e-3\ninitial_input = [-2.0]\ndropout = { max_consecutive = 1 }");
    assert!(lossy.initial_forcing >= 4.0 - 1e-9, "{}", lossy.initial_forcing);
}

/// The largest `L |x_applied - x| / delta` that `verify` measures on `p` (its network as
/// written).
fn measured_ratio(p: &Problem) -> f64 {
    let o = VerifyOptions { samples: 0, paths: 0, seed: 1, threads: Some(1) };
    let v = verify(p, &o, &|| {}).expect("verify runs");
    v[0].worst.as_ref().expect("one run").ratio
}

#[test]
fn the_simulator_keeps_the_claim_at_the_d_max_that_models_the_initial_input() {
    let net = |d: f64, u0: f64| format!("delay = {d:e}\ninitial_input = [{u0:e}]");
    let rule = TuningRule::new(LAMBDA, 1.0, 0.0, DELTA, 0.0).unwrap();
    let plain = max_delay(&rule, &Universal::new(NU).unwrap(), 0, 1.0).unwrap().unwrap().d_max;
    for (x0, u0) in [(1.0, 2.0), (1.0, 0.0), (0.5, -2.0), (0.5, 2.0)] {
        let start = |text: String| text.replace("points = [[1.0]]", &format!("points = [[{x0:e}]]"));
        let p = support::problem(&start(scalar(&net(1e-3, u0))));
        let d = design(&p, 1.0, false, None, None).unwrap().robust[0].delay.unwrap();
        let sigma0 = (u0 + LAMBDA * x0).abs();
        assert!((d.initial_forcing - sigma0).abs() < 1e-12, "{} vs {sigma0}", d.initial_forcing);
        let d_max = d.d_max.unwrap();
        assert!(d_max < plain, "{d_max} vs {plain}");
        let ratio = measured_ratio(&support::problem(&start(scalar(&net(d_max, u0)))));
        assert!(ratio <= 1.0 + 1e-8, "x0 = {x0}, u0 = {u0}: ratio {ratio} at d_max = {d_max}");
    }
}

#[test]
fn every_delay_model_is_designed_for_its_bound() {
    let at_of = |net: &str| {
        let p = support::problem(&scalar(net));
        let d = design(&p, 1.0, false, None, None).unwrap().robust[0].delay.unwrap();
        (d.at.unwrap(), p.network.unwrap().delay_bound())
    };
    let (constant, _) = at_of("delay = 4e-3\ninitial_input = [-2.0]");
    // `{ min, max }`: its max, whatever the draws.
    let (uniform, bound) = at_of("delay = { min = 0.0, max = 4e-3 }\ninitial_input = [-2.0]");
    assert_eq!(bound, 4e-3);
    assert_eq!(uniform, constant);
    // A profile of t: its interval bound over the horizon (at least its largest value).
    let (profile, bound) = at_of("delay = \"2e-3*(1 + sin(t))\"\ninitial_input = [-2.0]");
    assert!((4e-3..4.1e-3).contains(&bound), "{bound}");
    assert_eq!(profile.delay, bound);
    assert!(profile.value >= constant.value);
    // The flag wins over the file.
    let p = support::problem(&scalar("delay = 4e-3\ninitial_input = [-2.0]"));
    assert_eq!(design(&p, 1.0, true, Some(1e-3), None).unwrap().robust[0].delay.unwrap().at.unwrap().delay, 1e-3);
}

#[test]
fn capped_losses_are_designed_for() {
    let p = support::problem(&scalar("delay = 1e-4\ninitial_input = [-2.0]\ndropout = { p = 0.2, max_consecutive = 2 }"));
    let two = design(&p, 1.0, false, None, None).unwrap().robust[0].delay.unwrap();
    assert_eq!(two.losses, 2);
    let none = design(&p, 1.0, true, None, Some(0)).unwrap().robust[0].delay.unwrap();
    // Two losses hold the input for two more h_max: the rule fails already at D = 0.
    assert!(none.d_max.is_some() && two.d_max.is_none(), "{none:?} {two:?}");
    let t = tune_with(&p, Some(1.0), None, None).map(|t| t.network.unwrap().losses);
    assert!(matches!(t, Ok(2) | Err(DesignError::Tune(_))), "{t:?}");
}

#[test]
fn tune_takes_the_scenarios_network_and_needs_a_radius_for_it() {
    let p = support::problem(&scalar("delay = { min = 0.0, max = 1e-3 }\ninitial_input = [-2.0]"));
    let n = tune_with(&p, Some(1.0), None, None).unwrap().network.unwrap();
    assert_eq!((n.delay, n.losses, n.initial_forcing), (1e-3, 0, 0.0));
    names(&text(tune_with(&p, None, None, None)), "network", "needs the radius");
    // Without a [network] and without flags: the plain rule (8), no network.
    assert!(tune_with(&support::problem(&scalar("")), None, None, None).unwrap().network.is_none());
}

#[test]
fn functions_the_bound_cannot_cover_are_refused_with_the_expressions_key() {
    let law = "-2*x";
    for (f, law, key, what) in [
        ("u", "-2*x + 0.1*sign(x)", "controller.law[0]", "sign"),
        ("u", "-2*x + 0.1*atan2(x, -1)", "controller.law[0]", "atan2"),
        ("u + sign(x)", law, "model.dynamics[0]", "sign"),
        ("u*sqrt(x)", law, "model.dynamics[0]", "sqrt"),
        ("u*ln(x + 0.5)", law, "model.dynamics[0]", "ln"),
        ("u*log10(x + 0.5)", law, "model.dynamics[0]", "log10"),
        ("u*asin(2*x)", law, "model.dynamics[0]", "asin"),
        ("u*acos(2*x)", law, "model.dynamics[0]", "acos"),
        ("u*x^1.5", law, "model.dynamics[0]", "^"),
        ("u/x", law, "model.dynamics[0]", "division"),
        ("u*tan(2*x + 0.5)", law, "model.dynamics[0]", "tan"),
    ] {
        let p = support::problem(&plant(f, law, ""));
        let m = text(design(&p, 1.0, false, None, None));
        assert!(m.starts_with(&format!("`{key}`: ")) && m.contains(what), "{f} / {law}: {m}");
        assert!(m.contains("undefined") || m.contains("discontinuous"), "{m}");
        assert!(text(tune_with(&p, Some(1.0), None, None).map(|_| ())).contains(&format!("`{key}`")));
        // --global may meet the expression first at the origin (`1/x` there is not finite).
        let g = text(global_lipschitz(&p, &grid()));
        assert!(g.starts_with(&format!("`{key}`: ")) && (g.contains(what) || g.contains("cannot be evaluated at the origin")), "{f}: {g}");
    }
}

#[test]
fn smooth_functions_and_kinks_are_bounded() {
    // L = sup |dkappa/dx| (L_fu = 1): 2.5 at x = 0 for the sine, 3 on x < 0 for the kink.
    for (law, l) in [("-2*x - 0.5*sin(x)", 2.5), ("-2*x - abs(x)", 3.0), ("-2*x - max(x, 0)", 3.0), ("-2*x - 0.5*tanh(x)", 2.5)] {
        let p = support::problem(&plant("u", law, ""));
        let r = design(&p, 1.0, false, None, None).unwrap_or_else(|e| panic!("{law}: {e}"));
        let b = &r.lipschitz.l;
        assert!(b.lower <= l + 1e-9 && b.upper >= l && b.upper <= 1.06 * l, "{law}: {} .. {}", b.lower, b.upper);
    }
    // A restricted domain the region stays in: sqrt(2 + x) on |x| <= 1, L_fu = sqrt 3.
    let p = support::problem(&plant("u*sqrt(2 + x)", "-2*x", ""));
    let b = design(&p, 1.0, false, None, None).unwrap().lipschitz.l;
    assert!(b.upper >= 2.0 * 3f64.sqrt() && b.lower <= 2.0 * 3f64.sqrt() + 1e-9, "{b:?}");
}

#[test]
fn sweep_and_actual_values_outside_the_range_are_covered() {
    let param = |actual: f64| format!("[model.parameters.a]\nnominal = 1.0\nactual = {actual:e}\nrange = [0.5, 1.0]\n");
    let text_of = |actual: f64, sweep: &str| plant("a*u", "-x", "").replace("[controller]", &format!("{}{sweep}[controller]", param(actual)));
    // L = max |a| over the box: the range's 1 without sweep, the swept 2 with it.
    let l_of = |p: &Problem| design(p, 1.0, false, None, None).unwrap().lipschitz.l.upper;
    let inside = support::problem(&text_of(1.0, ""));
    assert!(l_of(&inside) < 1.1);
    let swept = support::problem(&text_of(1.0, "[sweep]\na = [0.8, 2.0]\n"));
    assert!(!swept.warnings.is_empty(), "the swept value outside the range is warned about");
    let r = design(&swept, 1.0, false, None, None).unwrap();
    assert!(r.lipschitz.l.upper >= 2.0, "{}", r.lipschitz.l.upper);
    assert_eq!(r.parameters, vec![("a".to_string(), [0.5, 2.0])]);
    assert!(l_of(&support::problem(&text_of(3.0, ""))) >= 3.0, "the actual value outside the range");
    let cells = global_lipschitz(&swept, &grid()).unwrap().cells;
    assert!(cells.iter().all(|c| c.l_upper >= 2.0), "{cells:?}");
    // tune's computed L too.
    assert!(tune_with(&swept, Some(1.0), None, None).unwrap().constants.l.value >= 2.0);
}

#[test]
fn disturbance_bounds_enter_l_and_m2() {
    // f = (1 + w) u with |w| <= 0.5 (a profile within the bound): L_fu = 1.5, L = 3 for -2x.
    let extra = "disturbances = [\"w\"]\n";
    let text = plant("(1 + w)*u", "-2*x", extra)
        .replace("[simulation]", "[disturbances.w]\nbound = 0.5\nprofile = [{ from = 0.5, to = 1.0, value = 0.2 }]\n[simulation]");
    let r = design(&support::problem(&text), 1.0, false, None, None).unwrap();
    assert_eq!(r.wbar, 0.5);
    assert!(r.lipschitz.l.upper >= 3.0 && r.lipschitz.l.upper <= 3.2, "{}", r.lipschitz.l.upper);
    assert!(r.m2.unwrap().estimate().is_ok());
}

/// A loop that is stable for every constant value of `s` in `[0, 1]` and can be driven away
/// from the origin by switching `s` (the rotation speeds of its two ellipses differ tenfold).
fn switched(time_varying: bool) -> String {
    let tv = if time_varying { "time_varying = true\n" } else { "" };
    format!(
        "name = \"switched\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\n\
         dynamics = [\"-0.05*x1 + (1 + 9*s)*x2 + u\", \"-(10 - 9*s)*x1 - 0.05*x2\"]\n\
         [model.parameters.s]\nnominal = 0.5\nrange = [0.0, 1.0]\n{tv}\
         [controller]\nlaw = [\"-0.01*x1\"]\n[simulation]\nhorizon = 20.0\n\
         [initial_conditions]\npoints = [[0.5, 0.0]]\n[[strategy]]\nname = \"continuous\"\nkind = \"continuous\"\n"
    )
}

#[test]
fn time_varying_parameters_are_run_as_paths_by_the_estimates() {
    let constant = design(&support::problem(&switched(false)), 1.0, false, None, None).unwrap();
    let varying = design(&support::problem(&switched(true)), 1.0, false, None, None).unwrap();
    // L is a supremum over the box: the same for both.
    assert_eq!(constant.lipschitz.l.upper, varying.lipschitz.l.upper);
    // The estimates also run the seeded paths, on which the switched loop grows further.
    assert_eq!(varying.m1.runs, constant.m1.runs + 4 * 64);
    let (m1c, m1v) = (constant.m1.m1, varying.m1.m1);
    assert!(m1v > 1.5 * m1c, "M1 {m1c} with constant s, {m1v} with paths");
}

/// A certificate file as `selftrig lyapunov --format json` writes it: `a` in `range`, `V`
/// with the terms `terms` (exponents over `[a, x]`).
fn certificate(dir: &std::path::Path, range: [f64; 2], terms: &str) -> std::path::PathBuf {
    let f = dir.join("cert.json");
    let json = format!(
        "{{\"status\": \"certified\", \"proof\": {{\"proved\": true}}, \"radius\": 2.0, \"M1\": 1.5, \
         \"variables\": [\"a\", \"x\"], \"parameter_ranges\": [[{}, {}]], \"V\": [{terms}]}}",
        range[0], range[1]
    );
    std::fs::write(&f, json).unwrap();
    f
}

#[test]
fn a_certificate_must_cover_the_parameter_box_and_its_time_variation() {
    let dir = std::env::temp_dir().join(format!("selftrig-proof-features-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let param = |tv: &str| format!("[model.parameters.a]\nnominal = 1.0\nrange = [0.5, 1.0]\n{tv}");
    let scenario = |tv: &str, sweep: &str| support::problem(&plant("a*u", "-x", "").replace("[controller]", &format!("{}{sweep}[controller]", param(tv))));
    let quadratic = "{\"coefficient\": 1.0, \"exponents\": [0, 2]}";
    let with_a = "{\"coefficient\": 1.0, \"exponents\": [0, 2]}, {\"coefficient\": 0.1, \"exponents\": [1, 2]}";
    let c = certificate(&dir, [0.5, 1.0], with_a);
    assert_eq!(certificate_m1(&scenario("", ""), &c, 1.0).unwrap(), 1.5);
    // A swept value beyond the certificate's range.
    names(&text(certificate_m1(&scenario("", "[sweep]\na = [2.0]\n"), &c, 1.0)), "model.parameters.a", "[0.5, 2.0]");
    // A time-varying parameter V depends on.
    let tv = scenario("time_varying = true\n", "");
    names(&text(certificate_m1(&tv, &c, 1.0)), "model.parameters.a.time_varying", "depends on a");
    let c = certificate(&dir, [0.5, 1.0], quadratic);
    assert_eq!(certificate_m1(&tv, &c, 1.0).unwrap(), 1.5);
    std::fs::remove_dir_all(&dir).ok();
}
