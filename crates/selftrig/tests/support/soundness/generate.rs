//! Random scenarios: 1 to 4 states, polynomial, rational, transcendental and non-smooth
//! terms (some undefined in part of the region), stabilising linear feedback plus nonlinear
//! terms, uncertain (sometimes time-varying) parameters, bounded disturbances with profiles,
//! sometimes a `[network]` with any of its keys, and strategies of every kind with a claim.
//! The constants of each strategy are aimed, from sampled sizes of the plant, at claims near
//! the edge of truth (a hold of `factor * limit / max |f|`, `factor` around 1).

use super::estimate::{estimate, Estimates};
use super::rng::Rng;
use super::spec::{DelaySpec, Dist, Kind, NetSpec, Param, Quant, Rule, Spec, Strat, Term};

/// How a term behaves on the region.
#[derive(Clone, Copy, PartialEq)]
enum Class {
    Smooth,
    NonSmooth,
    /// Undefined (NaN or a pole) somewhere when `c` is below the radius.
    Risky,
}

/// Dynamics terms: a template in `{a}`, `{b}` (states) and `{c}` (a domain constant), whether
/// it is affine in the states, and its class.
const TERMS: &[(&str, bool, Class)] = &[
    ("{a}^2", false, Class::Smooth),
    ("{a}*{b}", false, Class::Smooth),
    ("{a}^3", false, Class::Smooth),
    ("{a}*{b}^2", false, Class::Smooth),
    ("{a}/(1 + {b}^2)", false, Class::Smooth),
    ("{a}^2/(1 + {a}^2)", false, Class::Smooth),
    ("sin({a})", false, Class::Smooth),
    ("cos({a}) - 1", false, Class::Smooth),
    ("exp({a}) - 1", false, Class::Smooth),
    ("tanh({a})", false, Class::Smooth),
    ("atan({a})", false, Class::Smooth),
    ("sqrt(1 + {a}^2) - 1", false, Class::Smooth),
    ("ln(1 + {a}^2)", false, Class::Smooth),
    ("abs({a})^1.5", false, Class::Smooth),
    ("{a}*cos({b})", false, Class::Smooth),
    ("exp(-{a}^2)*{b}", false, Class::Smooth),
    ("sinh({a})", false, Class::Smooth),
    ("abs({a})", false, Class::NonSmooth),
    ("sign({a})", false, Class::NonSmooth),
    ("sign({a})*{a}^2", false, Class::NonSmooth),
    ("min({a}, {b})", false, Class::NonSmooth),
    ("max({a}, 0)", false, Class::NonSmooth),
    ("atan2({a}, 1 + {b}^2)", false, Class::NonSmooth),
    ("atan2({a}, {b})", false, Class::NonSmooth),
    ("max(-1, min(1, {a}))", false, Class::NonSmooth),
    ("{a}*abs({b})", false, Class::NonSmooth),
    ("{a}^1.5", false, Class::Risky),
    ("sqrt({a} + {c})", false, Class::Risky),
    ("ln({a} + {c})", false, Class::Risky),
    ("asin({a}/{c})", false, Class::Risky),
    ("acos({a}/{c})", false, Class::Risky),
    ("1/({a} + {c})", false, Class::Risky),
];

/// Controller terms (the controller sees the nominal parameters).
const LAW_TERMS: &[&str] = &["-{a}^3", "-sin({a})", "-tanh({a})", "{a}*{b}", "-sign({a})", "-{a}*abs({a})", "max(-1, min(1, {a}))", "atan({a})", "{a}^2"];

/// The weights of one case's choices. Each case leans one way (a plain mix, non-smooth
/// terms with relative claims, terms undefined in part of the region, or a network), so that
/// each area is explored in depth.
#[derive(Clone, Copy)]
struct Mix {
    /// Smooth, non-smooth, risky terms.
    classes: [f64; 3],
    /// 0, 1, 2 disturbances.
    dists: [f64; 3],
    /// The strategy kinds of [`strategy`].
    kinds: [f64; 7],
    /// The probability of a `[network]`, and of each of its optional keys.
    network: f64,
    net_keys: f64,
}

fn mix(r: &mut Rng) -> Mix {
    let plain = Mix { classes: [0.6, 0.3, 0.1], dists: [0.55, 0.3, 0.15], kinds: [0.28, 0.1, 0.14, 0.16, 0.16, 0.11, 0.05], network: 0.15, net_keys: 0.3 };
    match r.weighted(&[0.4, 0.2, 0.15, 0.25]) {
        0 => plain,
        1 => Mix { classes: [0.3, 0.65, 0.05], dists: [0.8, 0.15, 0.05], kinds: [0.15, 0.05, 0.1, 0.15, 0.35, 0.2, 0.0], ..plain },
        2 => Mix { classes: [0.4, 0.2, 0.4], ..plain },
        _ => Mix { network: 1.0, net_keys: 0.5, ..plain },
    }
}

/// A random scenario from `seed`, with at least one strategy.
pub fn generate(seed: u64) -> Spec {
    let mut r = Rng::new(seed);
    let mix = mix(&mut r);
    let mut spec = plant(&mut r, &mix);
    let est = provisional(&spec).map_or(Estimates { f_max: 1.0, gain: 1.0, lip: 1.0, u_max: 1.0 }, |p| estimate(&p, spec.radius));
    let count = 1 + r.weighted(&[0.5, 0.35, 0.15]);
    let (mut shortest, mut smallest) = (f64::INFINITY, f64::INFINITY);
    for i in 0..count {
        let (s, h, size) = strategy(&mut r, &spec, &est, &mix, i);
        spec.strategies.push(s);
        shortest = shortest.min(h);
        smallest = smallest.min(size);
    }
    if r.chance(mix.network) {
        spec.network = Some(network(&mut r, &spec, &est, &mix, (shortest, smallest)));
    }
    spec
}

/// The plant alone, read with a strategy certify skips, for the estimates.
fn provisional(spec: &Spec) -> Option<selftrig::scenario::Problem> {
    let mut s = spec.clone();
    s.strategies = vec![Strat { name: "probe".into(), kind: Kind::Periodic { period: 0.1 } }];
    selftrig::scenario::from_str(&s.toml(), "probe.toml").ok()
}

fn plant(r: &mut Rng, mix: &Mix) -> Spec {
    let n = 1 + r.weighted(&[0.25, 0.35, 0.25, 0.15]);
    let m = if r.chance(0.6) { n } else { 1 + r.int(n) };
    let radius = if r.chance(0.15) { *r.pick(&[1e-3, 1e-2, 10.0]) } else { r.log(1e-3, 10.0) };
    let params = (0..r.weighted(&[0.4, 0.35, 0.2, 0.05])).map(|_| param(r)).collect();
    let dists = (0..r.weighted(&mix.dists)).map(|_| dist(r, radius)).collect();
    let mut spec = Spec { n, m, dynamics: vec![vec![]; n], law: vec![vec![]; m], params, dists, network: None, strategies: vec![], radius };
    linear_part(r, &mut spec);
    nonlinear_terms(r, &mut spec, mix);
    disturbance_terms(r, &mut spec);
    parameter_terms(r, &mut spec);
    spec
}

fn param(r: &mut Rng) -> Param {
    let nominal = if r.chance(0.85) { r.range(0.5, 2.0) } else { r.range(-1.0, 1.0) };
    let range = if r.chance(0.1) { [nominal, nominal] } else { [nominal - nominal.abs() * r.range(0.0, 0.6), nominal + nominal.abs() * r.range(0.0, 0.6)] };
    let actual = r.range(range[0], range[1]).clamp(range[0], range[1]);
    Param { nominal, actual, range, time_varying: range[0] < range[1] && r.chance(0.3) }
}

fn dist(r: &mut Rng, radius: f64) -> Dist {
    let bound = if r.chance(0.1) { 0.0 } else { r.log(1e-4, 1.0) * radius.max(0.01) };
    let mut cuts: Vec<f64> = (0..2 * r.int(4)).map(|_| r.u()).collect();
    cuts.sort_by(f64::total_cmp);
    let profile = cuts.chunks(2).filter(|c| c[0] < c[1]).map(|c| [c[0], c[1], r.range(-bound, bound)]).collect();
    Dist { bound, profile }
}

/// `x_i' = a_ii x_i + sum a_ij x_j + b u_(i mod m)`, with `u` feeding back `-(a_ii + k)/b x_i`.
fn linear_part(r: &mut Rng, spec: &mut Spec) {
    for i in 0..spec.n {
        let a = r.range(-1.0, 1.0);
        spec.dynamics[i].push(Term::new(a, format!("x{}", i + 1), true));
        for j in (0..spec.n).filter(|&j| j != i) {
            if r.chance(0.3) {
                spec.dynamics[i].push(Term::new(r.range(-1.0, 1.0), format!("x{}", j + 1), true));
            }
        }
        let j = i % spec.m;
        let b = r.range(0.5, 2.0) * r.sign();
        let input = if r.chance(0.1) { format!("tanh(u{})", j + 1) } else { format!("u{}", j + 1) };
        spec.dynamics[i].push(Term::new(b, input, true));
        let k = r.log(0.3, 5.0);
        spec.law[j].push(Term::new(-(a + k) / b, format!("x{}", i + 1), true));
    }
}

/// A template filled with random states and the domain constant.
fn fill(r: &mut Rng, template: &str, n: usize, radius: f64) -> String {
    let a = format!("x{}", 1 + r.int(n));
    let b = format!("x{}", 1 + r.int(n));
    let c = super::spec::num(radius * r.range(0.2, 1.5));
    template.replace("{a}", &a).replace("{b}", &b).replace("{c}", &c)
}

fn nonlinear_terms(r: &mut Rng, spec: &mut Spec, mix: &Mix) {
    for i in 0..spec.n {
        for _ in 0..r.weighted(&[0.35, 0.4, 0.2, 0.05]) {
            let class = [Class::Smooth, Class::NonSmooth, Class::Risky][r.weighted(&mix.classes)];
            let pool: Vec<&(&str, bool, Class)> = TERMS.iter().filter(|t| t.2 == class).collect();
            let (template, affine, _) = **r.pick(&pool);
            let body = fill(r, template, spec.n, spec.radius);
            let coef = r.range(-1.0, 1.0) * if r.chance(0.3) { r.log(1e-3, 1.0) } else { 1.0 };
            spec.dynamics[i].push(Term::new(coef, body, affine));
        }
    }
    for j in 0..spec.m {
        for _ in 0..r.weighted(&[0.5, 0.35, 0.15]) {
            let template = LAW_TERMS[r.int(LAW_TERMS.len())];
            let body = fill(r, template, spec.n, spec.radius);
            spec.law[j].push(Term::new(r.range(0.0, 1.0), body, false));
        }
    }
}

fn disturbance_terms(r: &mut Rng, spec: &mut Spec) {
    for l in 0..spec.dists.len() {
        let i = r.int(spec.n);
        let a = 1 + r.int(spec.n);
        let (body, affine) = match r.weighted(&[0.6, 0.25, 0.15]) {
            0 => (format!("w{}", l + 1), true),
            1 => (format!("w{}*x{a}", l + 1), true),
            _ => (format!("w{}*cos(x{a})", l + 1), false),
        };
        spec.dynamics[i].push(Term::new(r.range(0.5, 2.0), body, affine));
    }
}

/// Each parameter multiplies a term of the dynamics (or a new linear one), sometimes one of
/// the law too.
fn parameter_terms(r: &mut Rng, spec: &mut Spec) {
    for k in 0..spec.params.len() {
        let i = r.int(spec.n);
        let row = &mut spec.dynamics[i];
        if r.chance(0.7) && !row.is_empty() {
            let t = r.int(row.len());
            row[t].body = format!("p{}*({})", k + 1, row[t].body);
        } else {
            let a = 1 + r.int(spec.n);
            row.push(Term::new(r.range(-1.0, 1.0), format!("p{}*x{a}", k + 1), true));
        }
        if r.chance(0.2) {
            let j = r.int(spec.m);
            let a = 1 + r.int(spec.n);
            spec.law[j].push(Term::new(r.range(-0.5, 0.5), format!("p{}*x{a}", k + 1), false));
        }
    }
}

/// One strategy aimed at the edge of its claim, its hold at `|x_k| = R` and the size of its
/// claim there (the deviation allowed).
fn strategy(r: &mut Rng, spec: &Spec, est: &Estimates, mix: &Mix, i: usize) -> (Strat, f64, f64) {
    let big_r = spec.radius;
    let factor = r.log(0.05, 1.5);
    let lim = if r.chance(0.05) { big_r * r.log(1e-7, 1e-5) } else { big_r * r.log(1e-3, 1.0) };
    let h_dev = factor * lim / est.f_max;
    let c = r.log(0.01, 0.5);
    let h_rel = factor * c / ((1.0 + c) * est.gain);
    let wbar = spec.dists.iter().map(|d| d.bound * d.bound).sum::<f64>().sqrt();
    let (kind, h) = match r.weighted(&mix.kinds) {
        0 => (robust(r, est, big_r, lim, h_dev), h_dev),
        1 => (functional(r, spec, est, lim, h_dev), h_dev),
        2 => (lebesgue_stc(r, est, big_r, wbar, lim, h_dev), h_dev),
        3 => {
            let alpha = r.range(0.0, 3.0);
            (Kind::Homogeneous { tau_star: h_dev * (1.0 + big_r * big_r).powf(alpha / 2.0), alpha, rule: Some(Rule::Lebesgue(lim)) }, h_dev)
        }
        4 => {
            let rule = if r.chance(0.95) { Some(Rule::Relative(c)) } else { None };
            (Kind::Homogeneous { tau_star: h_rel, alpha: r.range(0.0, 3.0), rule }, h_rel)
        }
        5 => {
            let w = if wbar > 0.0 || r.chance(0.5) { r.log(1e-3, 1.0) * (wbar + 0.01 * est.f_max) } else { 0.0 };
            (Kind::IssGronwall { l: est.lip * r.log(0.3, 3.0), c, w }, h_rel)
        }
        // Of index 2 mod 3, a `petc` strategy in place of the periodic one (one draw either
        // way, so the random stream of the cases stays as it was): certify must refuse it.
        _ if r.chance(0.5) && i % 3 == 2 => (Kind::Petc { period: h_dev / 4.0, heartbeat: 4, rule: Rule::Lebesgue(lim) }, h_dev),
        _ if i % 3 == 2 => (Kind::Event { rule: Rule::Relative(c) }, h_rel),
        _ if r.chance(0.5) => (Kind::Periodic { period: h_dev }, h_dev),
        _ => (Kind::Event { rule: Rule::Relative(c) }, h_rel),
    };
    let size = if h == h_dev { lim } else { c * big_r };
    (Strat { name: format!("s{i}"), kind }, h, size)
}

/// Theorem 1's `nu` with `h(R) = h`; the claim `L |x_k - x| <= delta` with `delta = L lim`.
fn robust(r: &mut Rng, est: &Estimates, big_r: f64, lim: f64, h: f64) -> Kind {
    let nu1 = est.lip * r.log(0.3, 3.0);
    let nu2 = r.log(0.1, 10.0);
    let nu3 = r.log(1e-6, 1.0) * (1.0 + nu2 * big_r);
    let nu0 = (nu1 * h).exp_m1() * (nu2 * big_r + nu3);
    let l = r.log(0.5, 100.0);
    Kind::Robust { nu: [nu0, nu1, nu2, nu3], l, delta: lim * l }
}

/// Theorems 2-3's `nu(r)` with `nu2(r) = k g(r)`, sometimes `nu1` through a parameter.
fn functional(r: &mut Rng, spec: &Spec, est: &Estimates, lim: f64, h: f64) -> Kind {
    let big_r = spec.radius;
    let (g, at_r) = *r.pick(&[("r", big_r), ("r^2", big_r * big_r), ("r + r^3", big_r + big_r.powi(3)), ("tanh(r)", big_r.tanh()), ("sqrt(r)", big_r.sqrt())]);
    let nu1 = est.lip * r.log(0.3, 3.0);
    let k = r.log(0.1, 10.0);
    let nu3 = r.log(1e-6, 1.0) * (1.0 + k * at_r);
    let nu0 = (nu1 * h).exp_m1() * (k * at_r + nu3);
    let num = super::spec::num;
    let nu1_text = match spec.params.first() {
        Some(p) if p.nominal > 0.0 && r.chance(0.3) => format!("{}*p1", num(nu1 / p.nominal)),
        _ => num(nu1),
    };
    let l = r.log(0.5, 100.0);
    Kind::Functional { nu: [num(nu0), nu1_text, format!("{}*({g})", num(k)), num(nu3)], l, delta: lim * l }
}

/// Proposition 1 with `h(R) = h` when `M1` can be positive (else a random `M1`).
fn lebesgue_stc(r: &mut Rng, est: &Estimates, big_r: f64, wbar: f64, lim: f64, h: f64) -> Kind {
    let l = est.lip * r.log(0.3, 3.0);
    let m2 = if wbar > 0.0 {
        Some(r.log(0.3, 3.0))
    } else if r.chance(0.3) {
        Some(0.0)
    } else {
        None
    };
    let m1 = (lim / (l * h).exp_m1() - m2.unwrap_or(0.0) * wbar) / big_r;
    let m1 = if m1 > 0.0 && m1.is_finite() { m1 } else { r.log(0.1, 1.0) };
    Kind::LebesgueStc { l, m1, m2, delta: lim }
}

/// A `[network]` for holds of about `h` and claims of about `size`.
fn network(r: &mut Rng, spec: &Spec, est: &Estimates, mix: &Mix, (h, size): (f64, f64)) -> NetSpec {
    let d = h * r.log(0.01, 1.0);
    let delay = match r.weighted(&[0.2, 0.35, 0.25, 0.2]) {
        0 => None,
        1 => Some(DelaySpec::Constant(if r.chance(0.1) { 0.0 } else { d })),
        2 => Some(DelaySpec::Uniform(if r.chance(0.5) { 0.0 } else { d * r.range(0.0, 0.5) }, d)),
        _ => Some(DelaySpec::Profile { base: d * r.range(0.0, 0.5), amp: d * r.range(0.0, 0.5) }),
    };
    let mut net = NetSpec { delay, ..NetSpec::default() };
    if r.chance(0.4) {
        net.p = if r.chance(0.6) { Some(r.range(0.05, 0.5)) } else { None };
        net.max_consecutive = if r.chance(0.8) || net.p.is_none() { Some(r.int(4) as u32) } else { None };
    }
    if r.chance(mix.net_keys) {
        net.quant = Some(if r.chance(0.5) { Quant::Step(size * r.log(0.01, 3.0)) } else { Quant::Ratio(r.range(0.8, 0.999)) });
    }
    let may_lose = net.p.is_some_and(|p| p > 0.0) || (net.p.is_none() && net.max_consecutive.is_some_and(|m| m > 0));
    if r.chance(mix.net_keys) {
        net.controller = Some(true);
        if may_lose || r.chance(0.5) {
            // Mostly above the delay bound (certify refuses a timeout below it).
            let bound = match net.delay {
                None => 0.0,
                Some(DelaySpec::Constant(d)) | Some(DelaySpec::Uniform(_, d)) => d,
                Some(DelaySpec::Profile { base, amp }) => base + amp,
            };
            let t = h * r.log(0.5, 3.0);
            net.timeout = Some(if r.chance(0.9) { t.max(1.1 * bound) } else { t });
        }
    } else if r.chance(0.1) {
        net.controller = Some(false);
    }
    if r.chance(mix.net_keys) {
        let scale = est.u_max.max(0.1) * r.log(0.1, 30.0);
        net.initial_input = Some((0..spec.m).map(|_| r.range(-1.0, 1.0) * scale).collect());
    }
    if r.chance(0.5) {
        net.seed = Some(r.int(1000) as u64);
    }
    net
}
