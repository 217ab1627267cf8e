//! The C99 emitter: `PREFIX.h` (sizes, names, prototypes) and `PREFIX.c` (the functions and
//! their `const` tables). No allocation, no recursion, no state but `const` data and the
//! explicit state of a dynamic rule, only `<math.h>`.

use super::emit::{self, Syntax, Tables};
use super::plan::{Plan, RuleMode};
use super::Precision;

/// The C syntax in one precision.
struct C {
    precision: Precision,
    prefix: String,
}

impl C {
    fn suffix(&self) -> &'static str {
        match self.precision {
            Precision::Double => "",
            Precision::Single => "f",
        }
    }
}

impl Syntax for C {
    fn precision(&self) -> Precision {
        self.precision
    }
    fn real(&self) -> &'static str {
        match self.precision {
            Precision::Double => "double",
            Precision::Single => "float",
        }
    }
    fn exact(&self, v: f64) -> String {
        match self.precision {
            Precision::Double => format!("{v:?}"),
            Precision::Single => format!("{:?}f", v as f32),
        }
    }
    fn bind(&self, name: &str, e: &str) -> String {
        format!("const {} {name} = {e};", self.real())
    }
    fn call(&self, f: &str, args: &[&str]) -> String {
        format!("{f}{}({})", self.suffix(), args.join(", "))
    }
    fn return_if(&self, c: &str, v: &str) -> String {
        format!("if ({c}) {{ return {v}; }}")
    }
    fn special(&self, inf: bool) -> String {
        let name = if inf { "INFINITY" } else { "NAN" };
        format!("({}){name}", self.real())
    }
    fn sign(&self, a: &str) -> String {
        format!("({a} > {} ? {} : ({a} < {} ? {} : {a}))", self.lit(0.0), self.lit(1.0), self.lit(0.0), self.lit(-1.0))
    }
}

impl Tables for C {
    fn array(&self, name: &str, values: &[String]) -> String {
        format!("static const {} {name}[{}] = {{\n    {}\n}};", self.real(), values.len(), wrap(values))
    }
    fn matrix(&self, name: &str, cols: usize, rows: &[Vec<String>]) -> String {
        let body: Vec<String> = rows.iter().map(|r| format!("    {{{}}}", r.join(", "))).collect();
        format!("static const {} {name}[{}][{cols}] = {{\n{}\n}};", self.real(), rows.len(), body.join(",\n"))
    }
    fn table_fn(&self, name: &str, k: &str, v: &str, n: usize) -> String {
        let t = self.real();
        format!(
            "/* NuTable::at: the first knot at or after r (of a doubled knot the first), linear between\n   knots, constant beyond the ends. */\nstatic {t} {name}({t} r)\n{{\n    unsigned long lo = 0, hi = {n};\n    while (lo < hi) {{\n        unsigned long mid = lo + (hi - lo) / 2;\n        if ({k}[mid] < r) {{ lo = mid + 1; }} else {{ hi = mid; }}\n    }}\n    if (lo == 0) {{ return {v}[0]; }}\n    if (lo == {n}) {{ return {v}[{last}]; }}\n    if ({k}[lo] == r) {{ return {v}[lo]; }}\n    return {v}[lo - 1] + ({v}[lo] - {v}[lo - 1]) * ((r - {k}[lo - 1]) / ({k}[lo] - {k}[lo - 1]));\n}}",
            last = n - 1
        )
    }
    fn box_scan(&self, lower: &str, upper: &str, tau: &str, boxes: usize, n: usize) -> Vec<String> {
        let t = self.real();
        vec![
            "/* The largest tau_lo of the (closed) boxes holding x_k, the first listed among equal ones. */".to_string(),
            format!("{t} best = {};", self.lit(0.0)),
            "int found = 0;".to_string(),
            "unsigned long i, a;".to_string(),
            format!("for (i = 0; i < {boxes}; ++i) {{"),
            "    int inside = 1;".to_string(),
            format!("    for (a = 0; a < {n}; ++a) {{"),
            format!("        if (!({lower}[i][a] <= x[a] && x[a] <= {upper}[i][a])) {{ inside = 0; }}"),
            "    }".to_string(),
            format!("    if (inside && (!found || {tau}[i] > best)) {{ best = {tau}[i]; found = 1; }}"),
            "}".to_string(),
        ]
    }
    fn table_name(&self, what: &str) -> String {
        format!("{}_{what}", self.prefix)
    }
    fn function_name(&self, what: &str) -> String {
        format!("{}_{what}", self.prefix)
    }
}

/// Values eight to a line.
fn wrap(values: &[String]) -> String {
    values.chunks(8).map(|c| c.join(", ")).collect::<Vec<_>>().join(",\n    ")
}

/// `text` as a C comment block (no `*/` inside).
fn comment(lines: &[String]) -> String {
    let body: Vec<String> = lines.iter().map(|l| format!(" * {}", l.replace("*/", "* /"))).collect();
    format!("/*\n{}\n */\n", body.join("\n"))
}

/// The two files.
pub fn files(p: &Plan, prefix: &str, precision: Precision, provenance: &[String]) -> Vec<(String, String)> {
    let c = C { precision, prefix: prefix.to_string() };
    let head = comment(provenance);
    vec![(format!("{prefix}.h"), header(&c, p, &head)), (format!("{prefix}.c"), source(&c, p, &head))]
}

fn header(c: &C, p: &Plan, head: &str) -> String {
    let (up, pre, t) = (c.prefix.to_uppercase(), &c.prefix, c.real());
    let mut h = vec![head.to_string(), format!("#ifndef {up}_H"), format!("#define {up}_H"), String::new()];
    h.push(format!("#define {up}_NX {} /* states */", p.states.len()));
    h.push(format!("#define {up}_NU {} /* inputs */", p.inputs.len()));
    h.extend(p.states.iter().enumerate().map(|(i, s)| format!("#define {up}_X_{s} {i} /* x[{i}] is state `{s}` */")));
    h.extend(p.inputs.iter().enumerate().map(|(i, s)| format!("#define {up}_U_{s} {i} /* u[{i}] is input `{s}` */")));
    let x = format!("const {t} x[{up}_NX]");
    let xk = format!("const {t} xk[{up}_NX]");
    h.push(String::new());
    h.push("/* The control law at the nominal parameters: u = kappa(x). */".to_string());
    h.push(format!("void {pre}_control({x}, {});", output(c, p)));
    if p.sampler.is_some() {
        h.push("/* The interval h(x_k) [s] after the sample x_k: wake at t_k + h. Not positive and finite:\n   the sampler gives no interval there (the simulator would stop the run). */".to_string());
        h.push(format!("{t} {pre}_next_interval({x});"));
    }
    if let Some(rule) = &p.rule {
        h.push("/* The rule's value g(x, x_k) at the state x for the sample x_k. */".to_string());
        h.push(format!("{t} {pre}_rule_value({x}, {xk});"));
        h.extend(rule_prototypes(c, rule.mode, &x, &xk));
    }
    h.extend([String::new(), format!("#endif /* {up}_H */"), String::new()]);
    h.join("\n")
}

fn rule_prototypes(c: &C, mode: RuleMode, x: &str, xk: &str) -> Vec<String> {
    let (up, pre, t) = (c.prefix.to_uppercase(), &c.prefix, c.real());
    match mode {
        RuleMode::Event => vec!["/* 1 when the event rule has fired at x (g(x, x_k) >= 0): sample now. */".to_string(), format!("int {pre}_event({x}, {xk});")],
        RuleMode::Petc { period, heartbeat } => vec![
            format!("#define {up}_PERIOD {} /* [s]: check at t_k + i {up}_PERIOD */", c.lit(period)),
            format!("#define {up}_HEARTBEAT {heartbeat} /* sample at the latest after this many checks */"),
            "/* At a check instant: 1 when the rule fires (g(x, x_k) > 0): sample now. */".to_string(),
            format!("int {pre}_event({x}, {xk});"),
        ],
        RuleMode::Dynamic { lambda, theta, eta0 } => vec![
            format!("/* Girard's dynamic rule: eta' = -{} eta + g, fires when eta / {} + g <= 0. */", c.lit(lambda), c.lit(theta)),
            format!("typedef struct {{ {t} eta; }} {pre}_dynamic;"),
            format!("/* eta = eta(0) = {}, once (eta is never reset). */", c.lit(eta0)),
            format!("void {pre}_dynamic_init({pre}_dynamic *s);"),
            "/* Advances eta over dt [s] with g(x, x_k) held (exact for a constant g), then 1 when the rule\n   fires at x: sample now. */".to_string(),
            format!("int {pre}_event({x}, {xk}, {pre}_dynamic *s, {t} dt);"),
        ],
    }
}

/// The controller's output parameter (a pointer without inputs: ISO C has no array of 0).
fn output(c: &C, p: &Plan) -> String {
    if p.inputs.is_empty() {
        format!("{} *u", c.real())
    } else {
        format!("{} u[{}_NU]", c.real(), c.prefix.to_uppercase())
    }
}

/// A function definition.
fn function(signature: &str, body: &[String]) -> String {
    let lines: Vec<String> = body.iter().flat_map(|l| l.lines().map(|s| format!("    {s}")).collect::<Vec<_>>()).collect();
    format!("{signature}\n{{\n{}\n}}\n", lines.join("\n"))
}

fn source(c: &C, p: &Plan, head: &str) -> String {
    let (up, pre, t) = (c.prefix.to_uppercase(), &c.prefix, c.real());
    let (x, xk) = (format!("const {t} x[{up}_NX]"), format!("const {t} xk[{up}_NX]"));
    let mut out = vec![head.to_string(), "#include <math.h>".to_string(), format!("#include \"{pre}.h\""), String::new()];
    let mut body = vec!["(void)x;".to_string()];
    let values = emit::control(c, p, &mut body);
    body.extend(values.iter().enumerate().map(|(j, v)| format!("u[{j}] = {v};")));
    if p.inputs.is_empty() {
        body.push("(void)u;".to_string());
    }
    let mut funcs = vec![function(&format!("void {pre}_control({x}, {})", output(c, p)), &body)];
    if let Some(s) = emit::sampler(c, p) {
        out.extend(s.tables.iter().map(|t| format!("{t}\n")));
        let mut body = vec!["(void)x;".to_string()];
        body.extend(s.body);
        body.push(format!("return {};", s.value));
        funcs.push(function(&format!("{t} {pre}_next_interval({x})"), &body));
    }
    if let Some(rule) = &p.rule {
        let mut body = vec!["(void)x;".to_string(), "(void)xk;".to_string()];
        let g = emit::rule_value(c, p, &mut body).unwrap_or_default();
        body.push(format!("return {g};"));
        funcs.push(function(&format!("{t} {pre}_rule_value({x}, {xk})"), &body));
        funcs.extend(rule_functions(c, rule.mode, &x, &xk));
    }
    out.extend(funcs);
    out.join("\n")
}

fn rule_functions(c: &C, mode: RuleMode, x: &str, xk: &str) -> Vec<String> {
    let (pre, t) = (&c.prefix, c.real());
    let zero = c.lit(0.0);
    match mode {
        RuleMode::Event => vec![function(&format!("int {pre}_event({x}, {xk})"), &[format!("return {pre}_rule_value(x, xk) >= {zero};")])],
        RuleMode::Petc { .. } => vec![function(&format!("int {pre}_event({x}, {xk})"), &[format!("return {pre}_rule_value(x, xk) > {zero};")])],
        RuleMode::Dynamic { lambda, theta, eta0 } => vec![
            function(&format!("void {pre}_dynamic_init({pre}_dynamic *s)"), &[format!("s->eta = {};", c.lit(eta0))]),
            function(
                &format!("int {pre}_event({x}, {xk}, {pre}_dynamic *s, {t} dt)"),
                &[
                    format!("const {t} g = {pre}_rule_value(x, xk);"),
                    "/* eta(t + dt) = eta e^(-lambda dt) + (g / lambda)(1 - e^(-lambda dt)), as eta + a (eta - g / lambda)\n   with a = expm1(-lambda dt). */"
                        .to_string(),
                    format!("const {t} a = {};", c.call("expm1", &[&format!("{} * dt", emit::paren(&c.lit(-lambda)))])),
                    format!("s->eta = s->eta + a * (s->eta - g / {});", c.lit(lambda)),
                    format!("return s->eta / {} + g <= {zero};", c.lit(theta)),
                ],
            ),
        ],
    }
}
