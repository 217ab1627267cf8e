//! A generated scenario as data: what the generator makes, the shrinker cuts down and the
//! checker reads (the claim of each strategy), written out as scenario TOML.
//!
//! Names are fixed by position: states `x1..xn`, inputs `u1..um`, parameters `p1..`,
//! disturbances `w1..`; strategies keep the name they were generated with, so that a strategy
//! can be followed through shrinking.

/// One term of a sum: `coef * (body)`; `affine` when the body is affine in the states (for
/// a held input and constant parameters and disturbances), so that the closed form applies.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    pub coef: f64,
    pub body: String,
    pub affine: bool,
}

impl Term {
    pub fn new(coef: f64, body: impl Into<String>, affine: bool) -> Self {
        Term { coef, body: body.into(), affine }
    }
}

/// An uncertain parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Param {
    pub nominal: f64,
    pub actual: f64,
    pub range: [f64; 2],
    pub time_varying: bool,
}

/// A disturbance channel: its bound and a piecewise-constant profile `[from, to, value]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dist {
    pub bound: f64,
    pub profile: Vec<[f64; 3]>,
}

/// `network.delay`.
#[derive(Debug, Clone, PartialEq)]
pub enum DelaySpec {
    Constant(f64),
    Uniform(f64, f64),
    /// `"base + amp*sin(t)^2"`.
    Profile {
        base: f64,
        amp: f64,
    },
}

/// `network.quantization`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quant {
    Step(f64),
    Ratio(f64),
}

/// `[network]`, key by key (`None`: the key is not written).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NetSpec {
    pub delay: Option<DelaySpec>,
    pub p: Option<f64>,
    pub max_consecutive: Option<u32>,
    pub quant: Option<Quant>,
    /// `Some(true)`: `sampler = "controller"`; `Some(false)`: `sampler = "sensor"`.
    pub controller: Option<bool>,
    pub timeout: Option<f64>,
    pub initial_input: Option<Vec<f64>>,
    pub seed: Option<u64>,
}

/// An event rule a strategy stands for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rule {
    Lebesgue(f64),
    Relative(f64),
}

/// What a strategy claims over each hold (independent of the library's reading of it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClaimSpec {
    /// `|x_k - x(t)| <= limit`.
    Deviation(f64),
    /// `|x_k - x(t)| <= c |x(t)|`.
    Relative(f64),
}

/// A strategy kind with its constants.
#[derive(Debug, Clone, PartialEq)]
pub enum Kind {
    Robust {
        nu: [f64; 4],
        l: f64,
        delta: f64,
    },
    Functional {
        nu: [String; 4],
        l: f64,
        delta: f64,
    },
    LebesgueStc {
        l: f64,
        m1: f64,
        m2: Option<f64>,
        delta: f64,
    },
    Homogeneous {
        tau_star: f64,
        alpha: f64,
        rule: Option<Rule>,
    },
    IssGronwall {
        l: f64,
        c: f64,
        w: f64,
    },
    /// Kinds certify leaves alone (exercise its skip path).
    Periodic {
        period: f64,
    },
    Event {
        rule: Rule,
    },
    /// A kind certify refuses (`petc`): never proved.
    Petc {
        period: f64,
        heartbeat: u64,
        rule: Rule,
    },
}

/// A named strategy.
#[derive(Debug, Clone, PartialEq)]
pub struct Strat {
    pub name: String,
    pub kind: Kind,
}

impl Strat {
    /// The claim certify is asked to prove, read from the constants as written.
    pub fn claim(&self) -> Option<ClaimSpec> {
        let rule = |r: &Rule| match *r {
            Rule::Lebesgue(d) => ClaimSpec::Deviation(d),
            Rule::Relative(c) => ClaimSpec::Relative(c),
        };
        match &self.kind {
            Kind::Robust { l, delta, .. } | Kind::Functional { l, delta, .. } => Some(ClaimSpec::Deviation(delta / l)),
            Kind::LebesgueStc { delta, .. } => Some(ClaimSpec::Deviation(*delta)),
            Kind::Homogeneous { rule: r, .. } => r.as_ref().map(rule),
            Kind::IssGronwall { c, .. } => Some(ClaimSpec::Relative(*c)),
            Kind::Periodic { .. } | Kind::Event { .. } | Kind::Petc { .. } => None,
        }
    }
}

/// A whole generated scenario and the radius it is certified on.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    pub n: usize,
    pub m: usize,
    /// One sum per state.
    pub dynamics: Vec<Vec<Term>>,
    /// One sum per input.
    pub law: Vec<Vec<Term>>,
    pub params: Vec<Param>,
    pub dists: Vec<Dist>,
    pub network: Option<NetSpec>,
    pub strategies: Vec<Strat>,
    pub radius: f64,
}

/// A number as TOML and the expressions read it back exactly (`{:?}` is the shortest
/// representation that round-trips).
pub fn num(v: f64) -> String {
    format!("{v:?}")
}

/// A sum of terms as an expression (`0` when empty).
pub fn sum(terms: &[Term]) -> String {
    let mut out = String::new();
    for t in terms {
        let (sign, mag) = if t.coef < 0.0 { ("-", -t.coef) } else { ("+", t.coef) };
        let piece = if t.body == "1" { num(mag) } else { format!("{}*({})", num(mag), t.body) };
        match (out.is_empty(), sign) {
            (true, "-") => out = format!("-{piece}"),
            (true, _) => out = piece,
            (false, s) => out = format!("{out} {s} {piece}"),
        }
    }
    if out.is_empty() {
        "0".into()
    } else {
        out
    }
}

fn list(items: impl Iterator<Item = String>) -> String {
    format!("[{}]", items.collect::<Vec<_>>().join(", "))
}

fn names(prefix: &str, count: usize) -> String {
    list((1..=count).map(|i| format!("\"{prefix}{i}\"")))
}

impl Spec {
    /// The scenario file (the radius in a comment: it is certify's option, not a key).
    pub fn toml(&self) -> String {
        let mut s = format!("# selftrig certify FILE --radius {}\nname = \"soundness-fuzz\"\n\n", num(self.radius));
        s += &self.model_toml();
        s += &format!("\n[controller]\nlaw = {}\n", list(self.law.iter().map(|t| format!("\"{}\"", sum(t)))));
        for (i, d) in self.dists.iter().enumerate() {
            s += &format!("\n[disturbances.w{}]\nbound = {}\n", i + 1, num(d.bound));
            if !d.profile.is_empty() {
                let segs = d.profile.iter().map(|p| format!("{{ from = {}, to = {}, value = {} }}", num(p[0]), num(p[1]), num(p[2])));
                s += &format!("profile = {}\n", list(segs));
            }
        }
        // A step cap keeps the simulations of certify's witness search short on a plant that
        // chatters at a discontinuity.
        s += "\n[simulation]\nhorizon = 1.0\nrtol = 1e-10\natol = 1e-12\nmax_steps = 1000\n";
        s += &format!("\n[initial_conditions]\npoints = [{}]\n", list((0..self.n).map(|_| "0.1".to_string())));
        if let Some(net) = &self.network {
            s += &net.toml();
        }
        for st in &self.strategies {
            s += &st.toml();
        }
        s
    }

    fn model_toml(&self) -> String {
        let mut s = format!("[model]\nstates = {}\ninputs = {}\n", names("x", self.n), names("u", self.m));
        if !self.dists.is_empty() {
            s += &format!("disturbances = {}\n", names("w", self.dists.len()));
        }
        s += &format!("dynamics = {}\n", list(self.dynamics.iter().map(|t| format!("\"{}\"", sum(t)))));
        for (i, p) in self.params.iter().enumerate() {
            s += &format!(
                "\n[model.parameters.p{}]\nnominal = {}\nactual = {}\nrange = [{}, {}]\n",
                i + 1,
                num(p.nominal),
                num(p.actual),
                num(p.range[0]),
                num(p.range[1])
            );
            if p.time_varying {
                s += "time_varying = true\n";
            }
        }
        s
    }
}

impl NetSpec {
    fn toml(&self) -> String {
        let mut s = "\n[network]\n".to_string();
        match &self.delay {
            None => {}
            Some(DelaySpec::Constant(d)) => s += &format!("delay = {}\n", num(*d)),
            Some(DelaySpec::Uniform(a, b)) => s += &format!("delay = {{ min = {}, max = {} }}\n", num(*a), num(*b)),
            Some(DelaySpec::Profile { base, amp }) => s += &format!("delay = \"{} + {}*sin(t)^2\"\n", num(*base), num(*amp)),
        }
        let drop = match (self.p, self.max_consecutive) {
            (None, None) => None,
            (Some(p), None) => Some(format!("p = {}", num(p))),
            (None, Some(m)) => Some(format!("max_consecutive = {m}")),
            (Some(p), Some(m)) => Some(format!("p = {}, max_consecutive = {m}", num(p))),
        };
        if let Some(d) = drop {
            s += &format!("dropout = {{ {d} }}\n");
        }
        match self.quant {
            None => {}
            Some(Quant::Step(q)) => s += &format!("quantization = {{ step = {} }}\n", num(q)),
            Some(Quant::Ratio(r)) => s += &format!("quantization = {{ ratio = {} }}\n", num(r)),
        }
        if let Some(c) = self.controller {
            s += &format!("sampler = \"{}\"\n", if c { "controller" } else { "sensor" });
        }
        if let Some(t) = self.timeout {
            s += &format!("timeout = {}\n", num(t));
        }
        if let Some(u) = &self.initial_input {
            s += &format!("initial_input = {}\n", list(u.iter().map(|v| num(*v))));
        }
        if let Some(seed) = self.seed {
            s += &format!("seed = {seed}\n");
        }
        s
    }
}

fn rule_toml(r: &Rule) -> String {
    match r {
        Rule::Lebesgue(d) => format!("rule = \"lebesgue\"\ndelta = {}\n", num(*d)),
        Rule::Relative(c) => format!("rule = \"relative\"\nc = {}\n", num(*c)),
    }
}

impl Strat {
    fn toml(&self) -> String {
        let head = |kind: &str| format!("\n[[strategy]]\nname = \"{}\"\nkind = \"{kind}\"\n", self.name);
        match &self.kind {
            Kind::Robust { nu, l, delta } => head("robust") + &format!("nu = {}\nL = {}\ndelta = {}\n", list(nu.iter().map(|v| num(*v))), num(*l), num(*delta)),
            Kind::Functional { nu, l, delta } => {
                head("robust") + &format!("nu = {}\nL = {}\ndelta = {}\n", list(nu.iter().map(|v| format!("\"{v}\""))), num(*l), num(*delta))
            }
            Kind::LebesgueStc { l, m1, m2, delta } => {
                let m2 = m2.map_or(String::new(), |v| format!("M2 = {}\n", num(v)));
                head("lebesgue-stc") + &format!("L = {}\nM1 = {}\n{m2}delta = {}\n", num(*l), num(*m1), num(*delta))
            }
            Kind::Homogeneous { tau_star, alpha, rule } => {
                let r = rule.as_ref().map_or(String::new(), rule_toml);
                head("homogeneous") + &format!("tau_star = {}\nalpha = {}\n{r}", num(*tau_star), num(*alpha))
            }
            Kind::IssGronwall { l, c, w } => head("iss-gronwall") + &format!("L = {}\nc = {}\nW = {}\n", num(*l), num(*c), num(*w)),
            Kind::Periodic { period } => head("periodic") + &format!("period = {}\n", num(*period)),
            Kind::Event { rule } => head("event") + &rule_toml(rule),
            Kind::Petc { period, heartbeat, rule } => head("petc") + &format!("period = {}\nheartbeat = {heartbeat}\n", num(*period)) + &rule_toml(rule),
        }
    }
}

/// Rename the identifiers of `expr` by `map` (`None`: kept): `x3` to `x2`, `p1` to `(1.5)`.
pub fn rename(expr: &str, map: &dyn Fn(&str) -> Option<String>) -> String {
    let mut out = String::new();
    let chars: Vec<char> = expr.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let starts = c.is_ascii_alphabetic() || c == '_';
        // A number's exponent (`1e-6`) is not an identifier.
        let in_number = i > 0 && (chars[i - 1].is_ascii_digit() || chars[i - 1] == '.');
        if starts && !in_number {
            let j = (i..chars.len()).find(|&j| !(chars[j].is_ascii_alphanumeric() || chars[j] == '_')).unwrap_or(chars.len());
            let word: String = chars[i..j].iter().collect();
            out += &map(&word).unwrap_or(word);
            i = j;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}

/// Whether `expr` mentions the identifier `name`.
pub fn mentions(expr: &str, name: &str) -> bool {
    let found = std::cell::Cell::new(false);
    rename(expr, &|w| {
        if w == name {
            found.set(true);
        }
        None
    });
    found.get()
}

/// `prefix` + a 1-based index, when `word` is one: `x3` is `Some(3)` for `x`.
pub fn index_of(word: &str, prefix: &str) -> Option<usize> {
    word.strip_prefix(prefix).filter(|d| !d.is_empty() && d.bytes().all(|b| b.is_ascii_digit())).and_then(|d| d.parse().ok())
}

/// The numbers written in `expr` passed through `f` (identifiers, with their digits, kept).
pub fn map_literals(expr: &str, f: &dyn Fn(f64) -> f64) -> String {
    let chars: Vec<char> = expr.chars().collect();
    let mut out = String::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_ascii_alphabetic() || c == '_' {
            let j = (i..chars.len()).find(|&j| !(chars[j].is_ascii_alphanumeric() || chars[j] == '_')).unwrap_or(chars.len());
            out.extend(&chars[i..j]);
            i = j;
        } else if c.is_ascii_digit() || (c == '.' && chars.get(i + 1).is_some_and(char::is_ascii_digit)) {
            let mut j = i;
            while j < chars.len() && (chars[j].is_ascii_digit() || chars[j] == '.') {
                j += 1;
            }
            if j < chars.len() && (chars[j] == 'e' || chars[j] == 'E') {
                let k = j + 1 + usize::from(chars.get(j + 1).is_some_and(|s| *s == '-' || *s == '+'));
                if chars.get(k).is_some_and(char::is_ascii_digit) {
                    j = k;
                    while j < chars.len() && chars[j].is_ascii_digit() {
                        j += 1;
                    }
                }
            }
            let text: String = chars[i..j].iter().collect();
            out += &text.parse::<f64>().map_or(text.clone(), |v| num(f(v)));
            i = j;
        } else {
            out.push(c);
            i += 1;
        }
    }
    out
}
