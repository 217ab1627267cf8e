//! The Rust emitter: a `no_std` crate, `Cargo.toml` (depending on `libm` only) and `lib.rs`
//! (the crate's root, named by `[lib] path`), with the functions of the C emitter.

use super::emit::{self, Syntax, Tables};
use super::plan::{Plan, RuleMode};
use super::Precision;

/// The Rust syntax in one precision.
struct Rust {
    precision: Precision,
}

impl Syntax for Rust {
    fn precision(&self) -> Precision {
        self.precision
    }
    fn real(&self) -> &'static str {
        match self.precision {
            Precision::Double => "f64",
            Precision::Single => "f32",
        }
    }
    fn exact(&self, v: f64) -> String {
        match self.precision {
            Precision::Double => format!("{v:?}_f64"),
            Precision::Single => format!("{:?}_f32", v as f32),
        }
    }
    fn bind(&self, name: &str, e: &str) -> String {
        format!("let {name}: {} = {e};", self.real())
    }
    fn call(&self, f: &str, args: &[&str]) -> String {
        let suffix = if self.precision == Precision::Single { "f" } else { "" };
        format!("libm::{f}{suffix}({})", args.join(", "))
    }
    fn return_if(&self, c: &str, v: &str) -> String {
        format!("if {c} {{\n    return {v};\n}}")
    }
    fn special(&self, inf: bool) -> String {
        format!("{}::{}", self.real(), if inf { "INFINITY" } else { "NAN" })
    }
    fn sign(&self, a: &str) -> String {
        format!("if {a} > {} {{ {} }} else if {a} < {} {{ {} }} else {{ {a} }}", self.lit(0.0), self.lit(1.0), self.lit(0.0), self.lit(-1.0))
    }
}

impl Tables for Rust {
    fn array(&self, name: &str, values: &[String]) -> String {
        let rows: Vec<String> = values.chunks(8).map(|c| format!("    {},", c.join(", "))).collect();
        format!("const {name}: [{}; {}] = [\n{}\n];", self.real(), values.len(), rows.join("\n"))
    }
    fn matrix(&self, name: &str, cols: usize, rows: &[Vec<String>]) -> String {
        let body: Vec<String> = rows.iter().map(|r| format!("    [{}],", r.join(", "))).collect();
        format!("const {name}: [[{}; {cols}]; {}] = [\n{}\n];", self.real(), rows.len(), body.join("\n"))
    }
    fn table_fn(&self, name: &str, k: &str, v: &str, n: usize) -> String {
        let t = self.real();
        format!(
            "/// `NuTable::at`: the first knot at or after `r` (of a doubled knot the first), linear\n/// between knots, constant beyond the ends.\nfn {name}(r: {t}) -> {t} {{\n    let (mut lo, mut hi) = (0usize, {n}usize);\n    while lo < hi {{\n        let mid = lo + (hi - lo) / 2;\n        if {k}[mid] < r {{\n            lo = mid + 1;\n        }} else {{\n            hi = mid;\n        }}\n    }}\n    if lo == 0 {{\n        return {v}[0];\n    }}\n    if lo == {n} {{\n        return {v}[{last}];\n    }}\n    if {k}[lo] == r {{\n        return {v}[lo];\n    }}\n    {v}[lo - 1] + ({v}[lo] - {v}[lo - 1]) * ((r - {k}[lo - 1]) / ({k}[lo] - {k}[lo - 1]))\n}}",
            last = n - 1
        )
    }
    fn box_scan(&self, lower: &str, upper: &str, tau: &str, _boxes: usize, _n: usize) -> Vec<String> {
        vec![
            "// The largest tau_lo of the (closed) boxes holding x_k, the first listed among equal ones.".to_string(),
            format!("let mut best: {} = {};", self.real(), self.lit(0.0)),
            "let mut found = false;".to_string(),
            format!("for i in 0..{tau}.len() {{"),
            "    let mut inside = true;".to_string(),
            "    for a in 0..NX {".to_string(),
            format!("        if !({lower}[i][a] <= x[a] && x[a] <= {upper}[i][a]) {{"),
            "            inside = false;".to_string(),
            "        }".to_string(),
            "    }".to_string(),
            format!("    if inside && (!found || {tau}[i] > best) {{"),
            format!("        best = {tau}[i];"),
            "        found = true;".to_string(),
            "    }".to_string(),
            "}".to_string(),
        ]
    }
    fn table_name(&self, what: &str) -> String {
        what.to_uppercase()
    }
    fn function_name(&self, what: &str) -> String {
        what.to_string()
    }
}

/// The two files.
pub fn files(p: &Plan, name: &str, precision: Precision, provenance: &[String]) -> Vec<(String, String)> {
    let r = Rust { precision };
    let toml_head: String = provenance.iter().map(|l| format!("# {l}\n")).collect();
    let cargo = format!(
        "{toml_head}[package]\nname = \"{name}\"\nversion = \"0.1.0\"\nedition = \"2021\"\npublish = false\n\n[lib]\npath = \"lib.rs\"\n\n[dependencies]\nlibm = \"0.2\"\n"
    );
    vec![("Cargo.toml".to_string(), cargo), ("lib.rs".to_string(), lib(&r, p, provenance))]
}

fn function(doc: &str, signature: &str, body: &[String]) -> String {
    let lines: Vec<String> = body.iter().flat_map(|l| l.lines().map(|s| format!("    {s}")).collect::<Vec<_>>()).collect();
    format!("{doc}\n{signature} {{\n{}\n}}\n", lines.join("\n"))
}

fn lib(r: &Rust, p: &Plan, provenance: &[String]) -> String {
    let t = r.real();
    let mut out: Vec<String> = provenance.iter().map(|l| format!("//! {l}")).collect();
    out.extend(["#![no_std]".to_string(), String::new()]);
    out.push(format!("/// States.\npub const NX: usize = {};\n/// Inputs.\npub const NU: usize = {};", p.states.len(), p.inputs.len()));
    let quoted = |v: &[String]| v.iter().map(|s| format!("{s:?}")).collect::<Vec<_>>().join(", ");
    out.push(format!("/// The states' names, in order.\npub const STATES: [&str; NX] = [{}];", quoted(&p.states)));
    out.push(format!("/// The inputs' names, in order.\npub const INPUTS: [&str; NU] = [{}];\n", quoted(&p.inputs)));
    let mut body = vec!["let _ = x;".to_string()];
    let values = emit::control(r, p, &mut body);
    body.push(format!("[{}]", values.join(", ")));
    let mut funcs =
        vec![function("/// The control law at the nominal parameters: `u = kappa(x)`.", &format!("pub fn control(x: &[{t}; NX]) -> [{t}; NU]"), &body)];
    if let Some(s) = emit::sampler(r, p) {
        out.extend(s.tables.iter().map(|t| format!("{t}\n")));
        let mut body = vec!["let _ = x;".to_string()];
        body.extend(s.body);
        body.push(s.value);
        let doc = "/// The interval `h(x_k)` \\[s\\] after the sample `x_k`: wake at `t_k + h`. Not positive and\n/// finite: the sampler gives no interval there (the simulator would stop the run).";
        funcs.push(function(doc, &format!("pub fn next_interval(x: &[{t}; NX]) -> {t}"), &body));
    }
    if let Some(rule) = &p.rule {
        let mut body = vec!["let _ = (x, xk);".to_string()];
        let g = emit::rule_value(r, p, &mut body).unwrap_or_default();
        body.push(g);
        funcs.push(function(
            "/// The rule's value `g(x, x_k)` at the state `x` for the sample `x_k`.",
            &format!("pub fn rule_value(x: &[{t}; NX], xk: &[{t}; NX]) -> {t}"),
            &body,
        ));
        funcs.extend(rule_functions(r, rule.mode));
    }
    out.extend(funcs);
    out.join("\n")
}

fn rule_functions(r: &Rust, mode: RuleMode) -> Vec<String> {
    let t = r.real();
    let zero = r.lit(0.0);
    let sig = format!("pub fn event(x: &[{t}; NX], xk: &[{t}; NX]) -> bool");
    match mode {
        RuleMode::Event => {
            vec![function("/// Whether the event rule has fired at `x` (`g(x, x_k) >= 0`): sample now.", &sig, &[format!("rule_value(x, xk) >= {zero}")])]
        }
        RuleMode::Petc { period, heartbeat } => vec![
            format!("/// The checking period \\[s\\]: check at `t_k + i PERIOD`.\npub const PERIOD: {t} = {};", r.lit(period)),
            format!("/// Sample at the latest after this many checks.\npub const HEARTBEAT: u64 = {heartbeat};\n"),
            function("/// At a check instant: whether the rule fires (`g(x, x_k) > 0`): sample now.", &sig, &[format!("rule_value(x, xk) > {zero}")]),
        ],
        RuleMode::Dynamic { lambda, theta, eta0 } => {
            let doc = format!("/// Girard's dynamic rule: `eta' = -{} eta + g`, fires when `eta / {} + g <= 0`.", r.lit(lambda), r.lit(theta));
            vec![
                format!("{doc}\n#[derive(Clone, Copy, Debug, PartialEq)]\npub struct Dynamic {{\n    /// `eta`, never reset.\n    pub eta: {t},\n}}\n"),
                format!("impl Dynamic {{\n    /// `eta = eta(0)`.\n    pub const fn new() -> Dynamic {{\n        Dynamic {{ eta: {} }}\n    }}\n}}\n", r.lit(eta0)),
                function(
                    "/// Advances `eta` over `dt` \\[s\\] with `g(x, x_k)` held (exact for a constant `g`), then\n/// whether the rule fires at `x`: sample now.",
                    &format!("pub fn event(x: &[{t}; NX], xk: &[{t}; NX], s: &mut Dynamic, dt: {t}) -> bool"),
                    &[
                        format!("let g: {t} = rule_value(x, xk);"),
                        "// eta(t + dt) = eta e^(-lambda dt) + (g / lambda)(1 - e^(-lambda dt)).".to_string(),
                        format!("let a: {t} = {};", r.call("expm1", &[&format!("{} * dt", emit::paren(&r.lit(-lambda)))])),
                        format!("s.eta = s.eta + a * (s.eta - g / {});", r.lit(lambda)),
                        format!("s.eta / {} + g <= {zero}", r.lit(theta)),
                    ],
                ),
            ]
        }
    }
}
