//! Shrinking a violating scenario: greedy, the largest cuts first (other strategies, the
//! network, states, disturbances, parameters), then single keys and terms, then constants
//! rounded to 1-3 significant digits; a candidate is kept when the violation persists.

use std::time::Instant;

use super::spec::{index_of, map_literals, mentions, rename, DelaySpec, Kind, NetSpec, Rule, Spec, Term};

/// Shrink `spec` while `still` finds the violation (it returns the new one), until no
/// candidate is kept or `deadline`; the smallest scenario, its violation and the number of
/// steps kept.
pub fn shrink<V>(mut cur: Spec, keep: &str, mut v: V, deadline: Instant, still: &mut dyn FnMut(&Spec) -> Option<V>) -> (Spec, V, usize) {
    let mut steps = 0;
    'outer: while Instant::now() < deadline {
        for c in candidates(&cur, keep) {
            if Instant::now() >= deadline {
                break 'outer;
            }
            if c == cur {
                continue;
            }
            if let Some(nv) = still(&c) {
                cur = c;
                v = nv;
                steps += 1;
                continue 'outer;
            }
        }
        break;
    }
    (cur, v, steps)
}

/// Every one-step simplification of `spec`, the largest first.
pub fn candidates(spec: &Spec, keep: &str) -> Vec<Spec> {
    let mut out = Vec::new();
    if spec.strategies.len() > 1 {
        let mut s = spec.clone();
        s.strategies.retain(|st| st.name == keep);
        out.push(s);
    }
    if spec.network.is_some() {
        out.push(Spec { network: None, ..spec.clone() });
    }
    out.extend((0..spec.n).filter(|_| spec.n > 1).map(|i| drop_state(spec, i)));
    out.extend((0..spec.dists.len()).map(|l| drop_dist(spec, l)));
    out.extend((0..spec.params.len()).map(|k| drop_param(spec, k)));
    out.extend((0..spec.m).filter(|_| spec.m > 1).map(|j| drop_input(spec, j)));
    out.extend(network_keys(spec));
    out.extend(parameter_keys(spec));
    for i in (0..spec.dists.len()).filter(|&i| !spec.dists[i].profile.is_empty()) {
        let mut s = spec.clone();
        s.dists[i].profile.clear();
        out.push(s);
    }
    out.extend(drop_terms(spec));
    for digits in 1..=3 {
        out.extend(rounded(spec, digits));
    }
    out
}

/// Every row of dynamics and law, with `f` applied to each term's body (`None`: drop it).
fn map_terms(spec: &mut Spec, f: &dyn Fn(&Term) -> Option<String>) {
    for row in spec.dynamics.iter_mut().chain(spec.law.iter_mut()) {
        *row = row.iter().filter_map(|t| f(t).map(|body| Term { body, ..t.clone() })).collect();
    }
}

/// A rename of `prefix{k}` for `k > gone` to `prefix{k-1}` (`gone` is 1-based).
fn shift(prefix: &'static str, gone: usize) -> impl Fn(&str) -> Option<String> {
    move |w: &str| index_of(w, prefix).filter(|k| *k > gone).map(|k| format!("{prefix}{}", k - 1))
}

fn drop_state(spec: &Spec, i: usize) -> Spec {
    let mut s = spec.clone();
    let name = format!("x{}", i + 1);
    s.dynamics.remove(i);
    s.n -= 1;
    let sh = shift("x", i + 1);
    map_terms(&mut s, &|t| (!mentions(&t.body, &name)).then(|| rename(&t.body, &sh)));
    s
}

fn drop_input(spec: &Spec, j: usize) -> Spec {
    let mut s = spec.clone();
    let name = format!("u{}", j + 1);
    s.law.remove(j);
    s.m -= 1;
    let sh = shift("u", j + 1);
    map_terms(&mut s, &|t| (!mentions(&t.body, &name)).then(|| rename(&t.body, &sh)));
    if let Some(u) = s.network.as_mut().and_then(|n| n.initial_input.as_mut()) {
        u.remove(j);
    }
    s
}

fn drop_dist(spec: &Spec, l: usize) -> Spec {
    let mut s = spec.clone();
    let name = format!("w{}", l + 1);
    s.dists.remove(l);
    let sh = shift("w", l + 1);
    map_terms(&mut s, &|t| (!mentions(&t.body, &name)).then(|| rename(&t.body, &sh)));
    s
}

/// The parameter replaced by its nominal value everywhere.
fn drop_param(spec: &Spec, k: usize) -> Spec {
    let mut s = spec.clone();
    let name = format!("p{}", k + 1);
    let value = format!("({})", super::spec::num(spec.params[k].nominal));
    s.params.remove(k);
    let sh = shift("p", k + 1);
    let sub = |w: &str| if w == name { Some(value.clone()) } else { sh(w) };
    map_terms(&mut s, &|t| Some(rename(&t.body, &sub)));
    for st in &mut s.strategies {
        if let Kind::Functional { nu, .. } = &mut st.kind {
            for e in nu.iter_mut() {
                *e = rename(e, &sub);
            }
        }
    }
    s
}

fn network_keys(spec: &Spec) -> Vec<Spec> {
    let Some(net) = &spec.network else { return Vec::new() };
    let with = |f: &dyn Fn(&mut NetSpec)| {
        let mut s = spec.clone();
        f(s.network.as_mut().expect("network"));
        s
    };
    let mut out = vec![
        with(&|n| n.delay = None),
        with(&|n| {
            n.p = None;
            n.max_consecutive = None;
        }),
        with(&|n| n.p = None),
        with(&|n| n.quant = None),
        with(&|n| {
            n.controller = None;
            n.timeout = None;
        }),
        with(&|n| n.timeout = None),
        with(&|n| n.initial_input = None),
        with(&|n| n.seed = None),
    ];
    match net.delay {
        Some(DelaySpec::Uniform(_, b)) => out.push(with(&|n| n.delay = Some(DelaySpec::Constant(b)))),
        Some(DelaySpec::Profile { base, amp }) => out.push(with(&|n| n.delay = Some(DelaySpec::Constant(base + amp)))),
        _ => {}
    }
    if let Some(u) = &net.initial_input {
        for j in 0..u.len() {
            out.push(with(&|n| n.initial_input.as_mut().expect("input")[j] = 0.0));
        }
    }
    out
}

fn parameter_keys(spec: &Spec) -> Vec<Spec> {
    let mut out = Vec::new();
    for k in 0..spec.params.len() {
        let mut s = spec.clone();
        s.params[k].time_varying = false;
        out.push(s);
        let mut s = spec.clone();
        let p = &mut s.params[k];
        p.range = [p.nominal, p.nominal];
        p.actual = p.nominal;
        p.time_varying = false;
        out.push(s);
    }
    out
}

fn drop_terms(spec: &Spec) -> Vec<Spec> {
    let mut out = Vec::new();
    for i in 0..spec.n {
        for t in 0..spec.dynamics[i].len() {
            let mut s = spec.clone();
            s.dynamics[i].remove(t);
            out.push(s);
        }
    }
    for j in 0..spec.m {
        for t in 0..spec.law[j].len() {
            let mut s = spec.clone();
            s.law[j].remove(t);
            out.push(s);
        }
    }
    out
}

/// `v` to `digits` significant digits (its shortest decimal).
pub fn round_sig(v: f64, digits: usize) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{:.*e}", digits - 1, v).parse().unwrap_or(v)
}

/// The constants of one part at a time rounded to `digits` significant digits.
fn rounded(spec: &Spec, d: usize) -> Vec<Spec> {
    let r = |v: f64| round_sig(v, d);
    let mut terms = spec.clone();
    for row in terms.dynamics.iter_mut().chain(terms.law.iter_mut()) {
        row.iter_mut().for_each(|t| t.coef = r(t.coef));
    }
    let mut literals = spec.clone();
    for row in literals.dynamics.iter_mut().chain(literals.law.iter_mut()) {
        row.iter_mut().for_each(|t| t.body = map_literals(&t.body, &r));
    }
    let mut params = spec.clone();
    for p in &mut params.params {
        p.nominal = r(p.nominal);
        p.range = [r(p.range[0]).min(p.nominal), r(p.range[1]).max(p.nominal)];
        p.actual = r(p.actual).clamp(p.range[0], p.range[1]);
    }
    let mut dists = spec.clone();
    for w in &mut dists.dists {
        w.bound = r(w.bound);
        let b = w.bound;
        w.profile.iter_mut().for_each(|s| s[2] = r(s[2]).clamp(-b, b));
    }
    let mut strategies = spec.clone();
    strategies.strategies.iter_mut().for_each(|s| round_kind(&mut s.kind, &r));
    let mut net = spec.clone();
    if let Some(n) = net.network.as_mut() {
        round_net(n, &r);
    }
    let radius = Spec { radius: r(spec.radius), ..spec.clone() };
    vec![terms, literals, params, dists, strategies, net, radius]
}

fn round_rule(rule: &mut Rule, r: &dyn Fn(f64) -> f64) {
    match rule {
        Rule::Lebesgue(v) | Rule::Relative(v) => *v = r(*v),
    }
}

fn round_kind(k: &mut Kind, r: &dyn Fn(f64) -> f64) {
    match k {
        Kind::Robust { nu, l, delta } => {
            nu.iter_mut().for_each(|v| *v = r(*v));
            (*l, *delta) = (r(*l), r(*delta));
        }
        Kind::Functional { l, delta, .. } => (*l, *delta) = (r(*l), r(*delta)),
        Kind::LebesgueStc { l, m1, m2, delta } => {
            (*l, *m1, *delta) = (r(*l), r(*m1), r(*delta));
            *m2 = m2.map(r);
        }
        Kind::Homogeneous { tau_star, alpha, rule } => {
            (*tau_star, *alpha) = (r(*tau_star), r(*alpha));
            if let Some(rule) = rule {
                round_rule(rule, r);
            }
        }
        Kind::IssGronwall { l, c, w } => (*l, *c, *w) = (r(*l), r(*c), r(*w)),
        Kind::Periodic { period } => *period = r(*period),
        Kind::Event { rule } => round_rule(rule, r),
        Kind::Petc { period, rule, .. } => {
            *period = r(*period);
            round_rule(rule, r);
        }
    }
}

fn round_net(n: &mut NetSpec, r: &dyn Fn(f64) -> f64) {
    n.delay = n.delay.as_ref().map(|d| match *d {
        DelaySpec::Constant(v) => DelaySpec::Constant(r(v)),
        DelaySpec::Uniform(a, b) => DelaySpec::Uniform(r(a).min(r(b)), r(b)),
        DelaySpec::Profile { base, amp } => DelaySpec::Profile { base: r(base), amp: r(amp) },
    });
    n.p = n.p.map(r);
    n.timeout = n.timeout.map(r);
    if let Some(u) = n.initial_input.as_mut() {
        u.iter_mut().for_each(|v| *v = r(*v));
    }
    n.quant = n.quant.map(|q| match q {
        super::spec::Quant::Step(v) => super::spec::Quant::Step(r(v)),
        super::spec::Quant::Ratio(v) => super::spec::Quant::Ratio(r(v)),
    });
}
