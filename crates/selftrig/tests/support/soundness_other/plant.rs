//! Generated plants as data: the states' dynamics and the control law as sums of terms, the
//! uncertain parameters and the disturbance bounds, written out as scenario TOML. The
//! shrinker cuts them down term by term.
//!
//! Names are fixed: states `x1..xn`, inputs `u1..um`; parameters and disturbances keep the
//! name they were generated with (`p2` stays `p2` when `p1` is dropped).

use super::rng::Rng;

/// One term of a sum: `coef * (body)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    pub coef: f64,
    pub body: String,
}

/// An uncertain parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub name: String,
    pub nominal: f64,
    pub actual: f64,
    pub range: [f64; 2],
    pub time_varying: bool,
}

/// A disturbance channel and its bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Dist {
    pub name: String,
    pub bound: f64,
}

/// A plant `x' = f(p, x, u, w)` with its law `u = kappa(x)`, on the ball of `radius`.
#[derive(Debug, Clone, PartialEq)]
pub struct Plant {
    pub n: usize,
    pub m: usize,
    pub dynamics: Vec<Vec<Term>>,
    pub law: Vec<Vec<Term>>,
    pub params: Vec<Param>,
    pub dists: Vec<Dist>,
    pub radius: f64,
}

/// The kinds of term the generator draws, by weight ([`Mix`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Class {
    /// Smooth in the states.
    Smooth,
    /// Nonlinear in an input.
    Input,
    /// Kinks: `abs`, `min`, `max`.
    Kink,
    /// Jumps: `sign`, `atan2`.
    Jump,
    /// Undefined or a pole somewhere when `{c}` is below the radius.
    Risky,
}

/// Dynamics terms: a template in `{a}`, `{b}` (states), `{u}` (an input), `{c}` (a constant of
/// the size of the radius), and its class.
const TERMS: &[(&str, Class)] = &[
    ("{a}^2", Class::Smooth),
    ("{a}*{b}", Class::Smooth),
    ("{a}^3", Class::Smooth),
    ("{a}/(1 + {b}^2)", Class::Smooth),
    ("sin({a})", Class::Smooth),
    ("cos({a}) - 1", Class::Smooth),
    ("exp({a}) - 1", Class::Smooth),
    ("tanh({a})", Class::Smooth),
    ("{a}*cos({b})", Class::Smooth),
    ("sinh({a})", Class::Smooth),
    ("ln(1 + {a}^2)", Class::Smooth),
    ("tanh({u})", Class::Input),
    ("{u}^3", Class::Input),
    ("{a}*{u}", Class::Input),
    ("sin({u})", Class::Input),
    ("{u}/(1 + {a}^2)", Class::Input),
    ("exp(-{u}^2)", Class::Input),
    ("atan({u})", Class::Input),
    ("{u}^2", Class::Input),
    ("sqrt(1 + {u}^2)", Class::Input),
    ("{u}*cos({a})", Class::Input),
    ("abs({a})", Class::Kink),
    ("max({a}, 0)", Class::Kink),
    ("min({a}, {b})", Class::Kink),
    ("max(-{c}, min({c}, {a}))", Class::Kink),
    ("{a}*abs({b})", Class::Kink),
    ("abs({u})", Class::Kink),
    ("max({u}, 0)", Class::Kink),
    ("min({u}, {a})", Class::Kink),
    ("max(-{c}, min({c}, {u}))", Class::Kink),
    ("{u}*abs({u})", Class::Kink),
    ("sign({a})", Class::Jump),
    ("sign({u})", Class::Jump),
    ("atan2({a}, {b})", Class::Jump),
    ("sign({a})*{a}^2", Class::Jump),
    ("sign({u} - {c})", Class::Jump),
    ("sqrt({a} + {c})", Class::Risky),
    ("ln({a} + {c})", Class::Risky),
    ("1/({a} + {c})", Class::Risky),
    ("abs({a})^1.5", Class::Risky),
    ("sqrt({u} + {c})", Class::Risky),
];

/// Control-law terms (the controller sees the nominal parameters): a template and its class.
const LAW_TERMS: &[(&str, Class)] = &[
    ("-{a}^3", Class::Smooth),
    ("-sin({a})", Class::Smooth),
    ("-tanh({a})", Class::Smooth),
    ("{a}*{b}", Class::Smooth),
    ("-{a}^2", Class::Smooth),
    ("atan({a})", Class::Smooth),
    ("-{a}*abs({a})", Class::Kink),
    ("max(-{c}, min({c}, {a}))", Class::Kink),
    ("abs({a})", Class::Kink),
    ("max({a}, {b})", Class::Kink),
    ("-sign({a})", Class::Jump),
    ("sqrt({a} + {c})", Class::Risky),
];

/// The weights of the term classes, in the order of [`Class`], and of the plant's sizes.
#[derive(Debug, Clone, Copy)]
pub struct Mix {
    pub classes: [f64; 5],
    /// 1, 2, 3 states.
    pub states: [f64; 3],
    /// 0, 1, 2 parameters.
    pub params: [f64; 3],
    /// 0, 1, 2 disturbances.
    pub dists: [f64; 3],
    /// Extra nonlinear terms per state: 0, 1, 2.
    pub terms: [f64; 3],
    /// The radius, log-uniform in this range.
    pub radius: [f64; 2],
    /// The chance that a parameter is time-varying.
    pub time_varying: f64,
}

/// A number as TOML and expressions read it back exactly.
pub fn num(v: f64) -> String {
    format!("{v:?}")
}

/// A sum of terms as an expression (`0` when empty).
pub fn sum(terms: &[Term]) -> String {
    let mut out = String::new();
    for t in terms {
        let mag = num(t.coef.abs());
        let piece = if t.body == "1" { mag } else { format!("{mag}*({})", t.body) };
        let sign = if t.coef < 0.0 { "-" } else { "+" };
        out = match (out.is_empty(), sign) {
            (true, "-") => format!("-{piece}"),
            (true, _) => piece,
            (false, s) => format!("{out} {s} {piece}"),
        };
    }
    if out.is_empty() {
        "0".into()
    } else {
        out
    }
}

/// `expr` with every identifier `name` replaced by `by`.
pub fn subst(expr: &str, name: &str, by: &str) -> String {
    subst_with(expr, &mut |w| (w == name).then(|| by.to_string()))
}

/// The identifiers of `expr`, in order.
pub fn words(expr: &str) -> Vec<String> {
    let mut out = Vec::new();
    subst_each(expr, &mut |w| out.push(w.to_string()));
    out
}

fn subst_each(expr: &str, f: &mut dyn FnMut(&str)) {
    let _ = subst_with(expr, &mut |w| {
        f(w);
        None
    });
}

/// `expr` with each identifier `w` replaced by `map(w)` (kept on `None`).
fn subst_with(expr: &str, map: &mut dyn FnMut(&str) -> Option<String>) -> String {
    let chars: Vec<char> = expr.chars().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < chars.len() {
        let starts = chars[i].is_ascii_alphabetic() && !(i > 0 && (chars[i - 1].is_ascii_digit() || chars[i - 1] == '.'));
        if starts {
            let j = (i..chars.len()).find(|&j| !(chars[j].is_ascii_alphanumeric() || chars[j] == '_')).unwrap_or(chars.len());
            let word: String = chars[i..j].iter().collect();
            out += &map(&word).unwrap_or(word);
            i = j;
        } else {
            out.push(chars[i]);
            i += 1;
        }
    }
    out
}

fn list(items: impl Iterator<Item = String>) -> String {
    format!("[{}]", items.collect::<Vec<_>>().join(", "))
}

fn quoted(items: impl Iterator<Item = String>) -> String {
    list(items.map(|s| format!("\"{s}\"")))
}

impl Plant {
    /// A one-state, one-input plant without parameters or disturbances, from `(coef, body)`
    /// terms.
    pub fn scalar(dynamics: &[(f64, &str)], law: &[(f64, &str)], radius: f64) -> Plant {
        let terms = |t: &[(f64, &str)]| t.iter().map(|(c, b)| Term { coef: *c, body: b.to_string() }).collect();
        Plant { n: 1, m: 1, dynamics: vec![terms(dynamics)], law: vec![terms(law)], params: vec![], dists: vec![], radius }
    }

    /// `[model]`, its parameters, `[controller]` and `[disturbances.*]`.
    pub fn model_toml(&self) -> String {
        let mut s =
            format!("[model]\nstates = {}\ninputs = {}\n", quoted((1..=self.n).map(|i| format!("x{i}"))), quoted((1..=self.m).map(|j| format!("u{j}"))));
        if !self.dists.is_empty() {
            s += &format!("disturbances = {}\n", quoted(self.dists.iter().map(|d| d.name.clone())));
        }
        s += &format!("dynamics = {}\n", quoted(self.dynamics.iter().map(|t| sum(t))));
        for p in &self.params {
            s += &format!(
                "\n[model.parameters.{}]\nnominal = {}\nactual = {}\nrange = [{}, {}]\n",
                p.name,
                num(p.nominal),
                num(p.actual),
                num(p.range[0]),
                num(p.range[1])
            );
            if p.time_varying {
                s += "time_varying = true\n";
            }
        }
        s += &format!("\n[controller]\nlaw = {}\n", quoted(self.law.iter().map(|t| sum(t))));
        for d in &self.dists {
            s += &format!("\n[disturbances.{}]\nbound = {}\n", d.name, num(d.bound));
        }
        s
    }

    /// A whole scenario: the model, `[simulation]` with the `horizon`, the initial conditions
    /// (the origin's neighbour when none is given), then `rest` (`[network]`, strategies; a
    /// periodic strategy when empty).
    pub fn scenario(&self, horizon: f64, points: &[Vec<f64>], rest: &str) -> String {
        let points: Vec<Vec<f64>> = if points.is_empty() { vec![vec![0.01 * self.radius; self.n]] } else { points.to_vec() };
        let pts = list(points.iter().map(|p| list(p.iter().map(|v| num(*v)))));
        let rest = if rest.is_empty() { "\n[[strategy]]\nname = \"probe\"\nkind = \"periodic\"\nperiod = 0.01\n" } else { rest };
        format!(
            "name = \"soundness-other\"\n\n{}\n[simulation]\nhorizon = {}\nrtol = 1e-10\natol = 1e-12\nmax_steps = 200000\n\n[initial_conditions]\npoints = {pts}\n{rest}",
            self.model_toml(),
            num(horizon)
        )
    }

    /// The scenario read back.
    pub fn problem(&self, horizon: f64, points: &[Vec<f64>], rest: &str) -> Result<selftrig::scenario::Problem, String> {
        selftrig::scenario::from_str(&self.scenario(horizon, points, rest), "case.toml").map_err(|e| e.to_string())
    }

    /// Every parameter corner of the ranges (one empty vector without parameters).
    pub fn corners(&self) -> Vec<Vec<f64>> {
        let np = self.params.len();
        (0..1usize << np).map(|c| (0..np).map(|j| self.params[j].range[(c >> j) & 1]).collect()).collect()
    }

    /// The edits the shrinker tries, simplest result first.
    pub fn edits(&self) -> Vec<Plant> {
        let mut out = Vec::new();
        for (k, _) in self.dists.iter().enumerate() {
            let mut q = self.clone();
            let d = q.dists.remove(k);
            q.replace(&d.name, "0", "0");
            out.push(q);
        }
        for (k, p) in self.params.iter().enumerate() {
            for v in [p.range[0], p.range[1], p.nominal] {
                let mut q = self.clone();
                q.params.remove(k);
                q.replace(&p.name, &format!("({})", num(v)), &format!("({})", num(p.nominal)));
                out.push(q);
            }
            if p.time_varying {
                let mut q = self.clone();
                q.params[k].time_varying = false;
                out.push(q);
            }
        }
        out.extend(self.term_edits());
        out
    }

    /// Drop one term, or round its coefficient to one significant digit.
    fn term_edits(&self) -> Vec<Plant> {
        let mut out = Vec::new();
        for (dyn_side, rows) in [(true, &self.dynamics), (false, &self.law)] {
            for (i, row) in rows.iter().enumerate() {
                for (t, term) in row.iter().enumerate() {
                    let mut q = self.clone();
                    q.row(dyn_side, i).remove(t);
                    out.push(q);
                    let rounded = round1(term.coef);
                    if rounded != term.coef {
                        let mut q = self.clone();
                        q.row(dyn_side, i)[t].coef = rounded;
                        out.push(q);
                    }
                }
            }
        }
        out
    }

    fn row(&mut self, dynamics: bool, i: usize) -> &mut Vec<Term> {
        if dynamics {
            &mut self.dynamics[i]
        } else {
            &mut self.law[i]
        }
    }

    /// Every `name` replaced by `in_dynamics` in the dynamics and by `in_law` in the law.
    fn replace(&mut self, name: &str, in_dynamics: &str, in_law: &str) {
        for t in self.dynamics.iter_mut().flatten() {
            t.body = subst(&t.body, name, in_dynamics);
        }
        for t in self.law.iter_mut().flatten() {
            t.body = subst(&t.body, name, in_law);
        }
    }
}

/// `v` to one significant digit.
pub fn round1(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    let e = v.abs().log10().floor();
    let s = 10f64.powf(e);
    let r = (v / s).round() * s;
    format!("{r:.1e}").parse().unwrap_or(r)
}

/// A random plant: a stabilising linear part (`x_i' = a x_i + .. + b u_j`, `u_j` feeding
/// back `-(a + k)/b x_i`), then nonlinear terms of the classes `mix` weighs, parameters
/// multiplying terms, and disturbances entering additively or through a state.
pub fn generate(r: &mut Rng, mix: &Mix) -> Plant {
    let n = 1 + r.weighted(&mix.states);
    let m = if r.chance(0.6) { n } else { 1 + r.int(n) };
    let radius = r.log(mix.radius[0], mix.radius[1]);
    let params = (0..r.weighted(&mix.params)).map(|k| param(r, k, mix.time_varying)).collect();
    let dists = (0..r.weighted(&mix.dists)).map(|k| Dist { name: format!("w{}", k + 1), bound: r.log(1e-3, 0.3) * radius }).collect();
    let mut p = Plant { n, m, dynamics: vec![vec![]; n], law: vec![vec![]; m], params, dists, radius };
    linear_part(r, &mut p);
    nonlinear_terms(r, &mut p, mix);
    disturbance_terms(r, &mut p);
    parameter_terms(r, &mut p);
    p
}

fn param(r: &mut Rng, k: usize, time_varying: f64) -> Param {
    let nominal = r.range(0.5, 2.0);
    let range = [nominal * (1.0 - r.range(0.0, 0.5)), nominal * (1.0 + r.range(0.0, 0.5))];
    let actual = r.range(range[0], range[1]).clamp(range[0], range[1]);
    Param { name: format!("p{}", k + 1), nominal, actual, range, time_varying: r.chance(time_varying) }
}

fn linear_part(r: &mut Rng, p: &mut Plant) {
    for i in 0..p.n {
        let a = r.range(-1.0, 1.0);
        p.dynamics[i].push(Term { coef: a, body: format!("x{}", i + 1) });
        for j in (0..p.n).filter(|&j| j != i) {
            if r.chance(0.3) {
                p.dynamics[i].push(Term { coef: r.range(-1.0, 1.0), body: format!("x{}", j + 1) });
            }
        }
        let j = i % p.m;
        let b = r.range(0.5, 2.0) * r.sign();
        p.dynamics[i].push(Term { coef: b, body: format!("u{}", j + 1) });
        let k = r.log(0.3, 5.0);
        p.law[j].push(Term { coef: -(a + k) / b, body: format!("x{}", i + 1) });
    }
}

/// A template filled with random states and input, and the constant.
fn fill(r: &mut Rng, template: &str, p: &Plant) -> String {
    let a = format!("x{}", 1 + r.int(p.n));
    let b = format!("x{}", 1 + r.int(p.n));
    let u = format!("u{}", 1 + r.int(p.m));
    let c = num(p.radius * r.range(0.2, 1.5));
    template.replace("{a}", &a).replace("{b}", &b).replace("{u}", &u).replace("{c}", &c)
}

fn draw<'a>(r: &mut Rng, pool: &'a [(&'a str, Class)], mix: &Mix) -> Option<&'a str> {
    let classes = [Class::Smooth, Class::Input, Class::Kink, Class::Jump, Class::Risky];
    let class = classes[r.weighted(&mix.classes)];
    let of: Vec<&str> = pool.iter().filter(|t| t.1 == class).map(|t| t.0).collect();
    (!of.is_empty()).then(|| *r.pick(&of))
}

fn nonlinear_terms(r: &mut Rng, p: &mut Plant, mix: &Mix) {
    for i in 0..p.n {
        for _ in 0..r.weighted(&mix.terms) {
            if let Some(t) = draw(r, TERMS, mix) {
                let body = fill(r, t, p);
                let coef = r.range(-1.0, 1.0) * if r.chance(0.3) { r.log(1e-2, 1.0) } else { 1.0 };
                p.dynamics[i].push(Term { coef, body });
            }
        }
    }
    for j in 0..p.m {
        if r.chance(0.5) {
            if let Some(t) = draw(r, LAW_TERMS, mix) {
                let body = fill(r, t, p);
                p.law[j].push(Term { coef: r.range(0.0, 0.5), body });
            }
        }
    }
}

fn disturbance_terms(r: &mut Rng, p: &mut Plant) {
    for d in 0..p.dists.len() {
        let i = r.int(p.n);
        let a = 1 + r.int(p.n);
        let name = p.dists[d].name.clone();
        let body = match r.weighted(&[0.6, 0.25, 0.15]) {
            0 => name,
            1 => format!("{name}*x{a}"),
            _ => format!("{name}*cos(x{a})"),
        };
        p.dynamics[i].push(Term { coef: r.range(0.5, 2.0), body });
    }
}

/// Each parameter multiplies a term of the dynamics (or a new linear one), sometimes one of
/// the law too.
fn parameter_terms(r: &mut Rng, p: &mut Plant) {
    for k in 0..p.params.len() {
        let name = p.params[k].name.clone();
        let i = r.int(p.n);
        let a = 1 + r.int(p.n);
        if r.chance(0.7) {
            let t = r.int(p.dynamics[i].len());
            let body = &mut p.dynamics[i][t].body;
            *body = format!("{name}*({body})");
        } else {
            p.dynamics[i].push(Term { coef: r.range(-1.0, 1.0), body: format!("{name}*x{a}") });
        }
        if r.chance(0.2) {
            let j = r.int(p.m);
            p.law[j].push(Term { coef: r.range(-0.5, 0.5), body: format!("{name}*x{a}") });
        }
    }
}
