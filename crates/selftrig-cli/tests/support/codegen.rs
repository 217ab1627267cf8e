//! What the codegen tests and campaign share: cases (a scenario and a strategy), random
//! scenarios using every function of the expression language and every strategy kind with a
//! formula or a table, the library's own values, and harnesses that run the generated C
//! (gcc) and Rust (cargo, offline) on states given as hex bits.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use selftrig::codegen::{generate, Lang, Precision, Request};
use selftrig::scenario::{from_str, Problem};
use selftrig::seeded::SplitMix64;
use selftrig::strategy::{SelfTrigger, Strategy};

// Tolerances, and why:
// - C, double: the inputs, the rules' values and the region-table lookups are equal to the
//   last bit (the same operations in the same order, the same glibc functions as the
//   library's `f64` methods; constant steps computed by the generator, not left to gcc's
//   correctly rounded folding). The intervals of the formulas end in `log1p` (and `pow` for
//   `homogeneous`), which the library takes from the `libm` crate and C from glibc: within
//   [`LOG1P_ULPS`] ulps. The dynamic rule's `eta` step uses `expm1` (glibc against `libm`):
//   within [`LOG1P_ULPS`] ulps of the same formula in Rust.
// - Rust, double: the crate calls `libm` for every function, the library glibc for the
//   expressions: the inputs and rules' values are compared with [`RUST_RELATIVE`] relative to
//   `1 + |value|`; the intervals of expression-free formulas (`libm` on both sides) and the
//   lookups to the last bit.
// - C, single: against the library's `f32` evaluation of the same plan
//   (`selftrig::codegen::eval`), which is what `--precision single` reports: the inputs and
//   rules to the last bit (glibc's float functions on both sides), the intervals within
//   [`LOG1P_ULPS`] ulps of `f32` (`log1pf`, `powf` of glibc against `libm`).

/// One generated unit: a scenario, a strategy of it, the prefix of its code.
pub struct Case {
    /// For messages.
    pub label: String,
    /// The scenario.
    pub problem: Problem,
    /// The strategy's name.
    pub strategy: String,
    /// The prefix (C) or crate name (Rust).
    pub prefix: String,
}

/// What a case's code exposes.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Shape {
    /// `next_interval`.
    Sampler,
    /// `rule_value` and `event(x, xk)`.
    Rule,
    /// `rule_value` and the dynamic `event(x, xk, s, dt)`.
    Dynamic,
}

impl Case {
    /// The strategy of the case.
    pub fn strategy(&self) -> &selftrig::scenario::NamedStrategy {
        self.problem.strategies.iter().find(|s| s.name == self.strategy).expect("the case's strategy")
    }

    /// What its code exposes.
    pub fn shape(&self) -> Shape {
        match self.strategy().strategy {
            Strategy::Event(_) | Strategy::Petc { .. } => Shape::Rule,
            Strategy::Dynamic(_) => Shape::Dynamic,
            _ => Shape::Sampler,
        }
    }

    /// The states.
    pub fn nx(&self) -> usize {
        self.problem.model.states.len()
    }

    /// The inputs.
    pub fn nu(&self) -> usize {
        self.problem.model.inputs.len()
    }

    /// The generated files.
    pub fn files(&self, lang: Lang, precision: Precision) -> Vec<(String, String)> {
        let req = Request { strategy: self.strategy.clone(), lang, prefix: self.prefix.clone(), precision, certificate: None };
        generate(&self.problem, &req).unwrap_or_else(|e| panic!("{}: {e}", self.label)).files
    }

    /// The library's values at `(x, x_k)`: the inputs, then the interval (NaN where the
    /// sampler gives none) or the rule's value.
    pub fn reference(&self, x: &[f64], xk: &[f64]) -> Vec<f64> {
        let nominal = &self.problem.nominal;
        let mut v: Vec<f64> = self.problem.model.controller.iter().map(|k| k.eval(&[x, nominal].concat())).collect();
        match &self.strategy().strategy {
            Strategy::Periodic { period } => v.push(*period),
            Strategy::SelfTriggered(t) => v.push(interval(t, x, nominal)),
            Strategy::Event(r) | Strategy::Petc { rule: r, .. } => v.push(r.value_at(x, xk, nominal)),
            Strategy::Dynamic(d) => v.push(d.g.eval(&[x, xk, nominal].concat())),
            _ => unreachable!("no code for this kind"),
        }
        v
    }
}

/// `SelfTrigger::interval` at `x` (NaN for its errors).
pub fn interval(t: &SelfTrigger, x: &[f64], nominal: &[f64]) -> f64 {
    let mut scratch = [&[0.0][..], nominal].concat();
    t.interval(x, &mut scratch, 0.0).unwrap_or(f64::NAN)
}

/// A state: each component uniform in `[-s, s]`, `s` one of 1e-3, 0.1, 1, 3 (so that the
/// region tables' boxes, the tables' knots and both branches of every function are met).
pub fn state(rng: &mut SplitMix64, n: usize) -> Vec<f64> {
    let s = [1e-3, 0.1, 1.0, 3.0][(rng.next_u64() % 4) as usize];
    (0..n).map(|_| s * (2.0 * rng.uniform() - 1.0)).collect()
}

/// Every function of the expression language, as a term in `v` that is defined for every
/// real `v` (so that most values are finite; NaN is compared too).
pub const TERMS: [&str; 22] = [
    "sin(V)",
    "cos(V)",
    "tan(V/4)",
    "asin(V/(1 + abs(V)))",
    "acos(V/(2 + abs(V)))",
    "atan(V)",
    "sinh(V/2)",
    "cosh(V/3)",
    "tanh(V)",
    "exp(-V^2)",
    "ln(1 + V^2)",
    "log10(2 + abs(V))",
    "sqrt(1 + V^2)",
    "abs(V)",
    "sign(V)",
    "min(V, 0.5)",
    "max(V, -0.25)",
    "atan2(V, 1.5)",
    "pow(1 + V^2, 0.75)",
    "V^3 - 2*V^-2*V^4",
    "(1 + V^2)^-1.5",
    "1/(2 + V^2) - V/3",
];

/// Terms of the region tables' fallbacks, defined at `r = 0` (where a fallback is checked).
const FALLBACK_TERMS: [&str; 4] = ["sin(r) + atan(r)", "tanh(r) - exp(-r^2)", "ln(1 + r^2) * sqrt(1 + r^2)", "min(r, 0.5) + sign(r)"];

/// A random expression over the names `vars`: a sum of two to four terms, each a random
/// coefficient times a term of [`TERMS`] (the first `first` ones taken in turn, so that
/// every function is used) at a random name.
pub fn expression(rng: &mut SplitMix64, vars: &[&str], turn: &mut usize) -> String {
    let terms = 2 + (rng.next_u64() % 3) as usize;
    let mut e = String::new();
    for k in 0..terms {
        let t = TERMS[*turn % TERMS.len()];
        *turn += 1;
        let v = vars[(rng.next_u64() % vars.len() as u64) as usize];
        let c = (rng.uniform() * 4.0 - 2.0 * f64::from(u8::from(k > 0))).clamp(-2.0, 2.0);
        let _ = write!(e, "{}{c:?}*({})", if k == 0 { "" } else { " + " }, t.replace('V', v));
    }
    e
}

/// A random scenario of `n` states (one to four) with a parameter `a`, and every strategy
/// kind with a formula or a table (region-table boxes around the origin).
pub fn random_scenario(rng: &mut SplitMix64, n: usize, turn: &mut usize) -> String {
    let states: Vec<String> = (0..n).map(|i| format!("x{}", i + 1)).collect();
    let nu = 1 + (rng.next_u64() % 2) as usize;
    let inputs: Vec<String> = (0..nu).map(|j| format!("u{}", j + 1)).collect();
    let a = 0.5 + rng.uniform();
    let mut vars: Vec<&str> = states.iter().map(String::as_str).collect();
    vars.push("a");
    let q = |v: &[String]| v.iter().map(|s| format!("{s:?}")).collect::<Vec<_>>().join(", ");
    let laws: Vec<String> = (0..nu).map(|_| expression(rng, &vars, turn)).collect();
    let dynamics: Vec<String> = (0..n).map(|i| if i == 0 { inputs[0].clone() } else { format!("-{}", states[i]) }).collect();
    let mut s = format!(
        "name = \"random\"\n[model]\nstates = [{}]\ninputs = [{}]\ndynamics = [{}]\n[model.parameters.a]\nnominal = {a:?}\nrange = [0.1, 3.0]\n\
         [controller]\nlaw = [{}]\n[simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [[{}]]\n",
        q(&states),
        q(&inputs),
        q(&dynamics),
        q(&laws),
        vec!["0.5"; n].join(", ")
    );
    let rv = ["r", "a"];
    let nu_expr = |rng: &mut SplitMix64, turn: &mut usize| format!("0.2 + abs({})", expression(rng, &rv, turn));
    let table = "{ r = [0.0, 0.5, 0.5, 1.0, 2.5], value = [4.0, 3.0, 2.0, 2.5, 6.0] }";
    let mut kx: Vec<&str> = states.iter().map(String::as_str).collect();
    let ks: Vec<String> = states.iter().map(|x| format!("{x}_k")).collect();
    kx.extend(ks.iter().map(String::as_str));
    kx.push("a");
    let gamma = expression(rng, &kx, turn);
    let boxes = region_boxes(rng, n);
    let d = 2 * n;
    let qrows: Vec<String> =
        (0..d).map(|_| format!("[{}]", (0..d).map(|_| format!("{:?}", 2.0 * rng.uniform() - 1.0)).collect::<Vec<_>>().join(", "))).collect();
    let strategies = [
        "name = \"periodic\"\nkind = \"periodic\"\nperiod = 0.01".to_string(),
        format!("name = \"robust\"\nkind = \"robust\"\nnu = [0.3, {:?}, 4.0, 0.1]", 2.0 + 5.0 * rng.uniform()),
        format!("name = \"functional\"\nkind = \"robust\"\nnu = [\"{}\", \"5.0 + a\", {table}, \"{}\"]", nu_expr(rng, turn), nu_expr(rng, turn)),
        "name = \"functional refused\"\nkind = \"robust\"\nnu = [\"0.3\", \"2.0\", \"r - 0.5\", \"0.0\"]".to_string(),
        "name = \"lebesgue\"\nkind = \"lebesgue-stc\"\nL = 5.0\nM1 = 1.5\nM2 = 0.0\ndelta = 0.3".to_string(),
        "name = \"homogeneous\"\nkind = \"homogeneous\"\ntau_star = 0.02\nalpha = 1.5".to_string(),
        format!(
            "name = \"table\"\nkind = \"region-table\"\nregions = [{boxes}]\nfallback = \"0.01/(1 + r) + 0.001*abs({})\"",
            FALLBACK_TERMS[n % FALLBACK_TERMS.len()]
        ),
        "name = \"relative\"\nkind = \"event\"\nrule = \"relative\"\nc = 0.3".to_string(),
        "name = \"relative big\"\nkind = \"event\"\nrule = \"relative\"\nc = 1.7".to_string(),
        "name = \"lebesgue rule\"\nkind = \"petc\"\nperiod = 0.01\nheartbeat = 20\nrule = \"lebesgue\"\ndelta = 0.05".to_string(),
        "name = \"lebesgue big\"\nkind = \"event\"\nrule = \"lebesgue\"\ndelta = 2.5".to_string(),
        format!("name = \"custom\"\nkind = \"event\"\nrule = \"custom\"\ngamma = \"{gamma}\""),
        format!("name = \"quadratic\"\nkind = \"petc\"\nperiod = 0.02\nheartbeat = 5\nrule = \"quadratic\"\nQ = [{}]", qrows.join(", ")),
        format!("name = \"dynamic\"\nkind = \"dynamic\"\ng = \"{}\"\nlambda = 2.0\ntheta = 3.0\neta0 = 0.1", expression(rng, &kx, turn)),
    ];
    for st in strategies {
        s += &format!("[[strategy]]\n{st}\n");
    }
    s
}

/// Boxes of a grid over `[-1, 1]^n` (spacing 0.5 per axis, at most 64), sharing faces, with
/// random `tau_lo` (ties included).
fn region_boxes(rng: &mut SplitMix64, n: usize) -> String {
    let cells = 4usize.pow(n.min(3) as u32);
    let mut out = Vec::new();
    for c in 0..cells {
        let (mut lo, mut hi) = (Vec::new(), Vec::new());
        for a in 0..n {
            let k = if a < 3 { (c / 4usize.pow(a as u32)) % 4 } else { 1 };
            lo.push(format!("{:?}", -1.0 + 0.5 * k as f64));
            hi.push(format!("{:?}", -0.5 + 0.5 * k as f64));
        }
        let tau = [0.01, 0.02, 0.02, 0.05][(rng.next_u64() % 4) as usize];
        out.push(format!("{{ lower = [{}], upper = [{}], tau_lo = {tau:?} }}", lo.join(", "), hi.join(", ")));
    }
    out.join(", ")
}

/// The cases of a random scenario: every strategy, prefixes `{tag}_{i}`.
pub fn cases_of(text: &str, label: &str, tag: &str) -> Vec<Case> {
    let problem = from_str(text, "random.toml").unwrap_or_else(|e| panic!("{label}: {e}\n{text}"));
    problem
        .strategies
        .iter()
        .enumerate()
        .map(|(i, s)| Case {
            label: format!("{label}, strategy `{}`", s.name),
            problem: problem.clone(),
            strategy: s.name.clone(),
            prefix: format!("{tag}_{i}"),
        })
        .collect()
}

/// Values as hex bits (`f64`, or `f32` bits in single precision).
fn hex(v: &[f64], precision: Precision) -> String {
    let each = |x: &f64| match precision {
        Precision::Double => format!("{:016x}", x.to_bits()),
        Precision::Single => format!("{:08x}", (*x as f32).to_bits()),
    };
    v.iter().map(each).collect::<Vec<_>>().join(" ")
}

/// Reads a harness's output line: hex bits to values.
fn unhex(line: &str, precision: Precision) -> Vec<f64> {
    line.split_whitespace()
        .map(|w| match precision {
            Precision::Double => f64::from_bits(u64::from_str_radix(w, 16).unwrap()),
            Precision::Single => f64::from(f32::from_bits(u32::from_str_radix(w, 16).unwrap())),
        })
        .collect()
}

/// The time step of the dynamic rule's `event` in the harnesses.
pub const DT: f64 = 0.01;

/// The C harness: for each input line `CASE x.. xk..` (hex bits) prints the inputs, then the
/// interval or the rule's value and the event (for a dynamic rule `eta` after one step of
/// [`DT`] from `eta0`, then the event).
fn c_harness(cases: &[Case], precision: Precision) -> String {
    let (t, bits, fmt) = match precision {
        Precision::Double => ("double", "unsigned long long", "%016llx"),
        Precision::Single => ("float", "unsigned int", "%08x"),
    };
    let mut h = String::from("#include <stdio.h>\n#include <stdlib.h>\n#include <string.h>\n");
    for c in cases {
        let _ = writeln!(h, "#include \"{}.h\"", c.prefix);
    }
    let _ = write!(
        h,
        "typedef {t} real;\ntypedef {bits} bits;\nstatic real get(char **p) {{ bits b = (bits)strtoull(*p, p, 16); real v; memcpy(&v, &b, sizeof v); return v; }}\n\
         static void put(real v) {{ bits b; memcpy(&b, &v, sizeof b); printf(\"{fmt} \", b); }}\n"
    );
    h += "int main(void) {\n    static char line[1 << 16];\n    while (fgets(line, sizeof line, stdin)) {\n        char *p = line;\n        long k = strtol(p, &p, 10);\n        real x[8], xk[8], u[8];\n        int i;\n        (void)xk;\n        switch (k) {\n";
    for (i, c) in cases.iter().enumerate() {
        let (n, m, pre) = (c.nx(), c.nu(), &c.prefix);
        let _ = write!(
            h,
            "        case {i}:\n            for (i = 0; i < {n}; ++i) {{ x[i] = get(&p); }}\n            for (i = 0; i < {n}; ++i) {{ xk[i] = get(&p); }}\n"
        );
        let _ = write!(h, "            {pre}_control(x, u);\n            for (i = 0; i < {m}; ++i) {{ put(u[i]); }}\n");
        h += &match c.shape() {
            Shape::Sampler => format!("            put({pre}_next_interval(x));\n"),
            Shape::Rule => format!("            put({pre}_rule_value(x, xk));\n            printf(\"%d\", {pre}_event(x, xk));\n"),
            Shape::Dynamic => format!(
                "            {{ {pre}_dynamic s; int e; {pre}_dynamic_init(&s); put({pre}_rule_value(x, xk)); e = {pre}_event(x, xk, &s, ({t}){DT:?}); put(s.eta); printf(\"%d\", e); }}\n"
            ),
        };
        h += "            break;\n";
    }
    h += "        default: return 2;\n        }\n        printf(\"\\n\");\n    }\n    return 0;\n}\n";
    h
}

/// Writes the C files of `cases` and the harness into `dir` and builds it with
/// `gcc -std=c99 -Wall -Wextra -Werror -pedantic -O2`; the binary.
pub fn build_c(dir: &Path, cases: &[Case], precision: Precision) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let mut sources = vec![dir.join("harness.c")];
    for c in cases {
        for (name, text) in c.files(Lang::C, precision) {
            std::fs::write(dir.join(&name), text).unwrap();
            if name.ends_with(".c") {
                sources.push(dir.join(name));
            }
        }
    }
    std::fs::write(dir.join("harness.c"), c_harness(cases, precision)).unwrap();
    let exe = dir.join("harness");
    let o = Command::new("gcc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-o"])
        .arg(&exe)
        .args(&sources)
        .arg("-lm")
        .output()
        .expect("gcc");
    assert!(o.status.success(), "gcc in {}:\n{}", dir.display(), String::from_utf8_lossy(&o.stderr));
    exe
}

/// The Rust harness crate: the generated crates of `cases` as path dependencies.
fn rust_harness(dir: &Path, cases: &[Case], precision: Precision) {
    let t = if precision == Precision::Double { "f64" } else { "f32" };
    let (bits, from, width) = if precision == Precision::Double { ("u64", "u64::from_str_radix", 16) } else { ("u32", "u32::from_str_radix", 8) };
    let mut toml = String::from("[package]\nname = \"harness\"\nversion = \"0.0.0\"\nedition = \"2021\"\npublish = false\n\n[workspace]\n\n[dependencies]\n");
    let mut main = format!(
        "use std::io::BufRead;\nfn put(v: {t}) {{ print!(\"{{:0{width}x}} \", v.to_bits()); }}\nfn main() {{\n    for line in std::io::stdin().lock().lines() {{\n        let line = line.unwrap();\n        let mut w = line.split_whitespace();\n        let k: usize = w.next().unwrap().parse().unwrap();\n        let mut get = || {t}::from_bits({from}(w.next().unwrap(), 16).unwrap());\n        match k {{\n"
    );
    let _ = bits;
    for (i, c) in cases.iter().enumerate() {
        let (n, pre) = (c.nx(), &c.prefix);
        let _ = writeln!(toml, "{pre} = {{ path = \"{pre}\" }}");
        let _ = write!(main, "            {i} => {{\n                let x: [{t}; {n}] = core::array::from_fn(|_| get());\n                let xk: [{t}; {n}] = core::array::from_fn(|_| get());\n                let _ = xk;\n                {pre}::control(&x).iter().for_each(|&u| put(u));\n");
        main += &match c.shape() {
            Shape::Sampler => format!("                put({pre}::next_interval(&x));\n"),
            Shape::Rule => format!("                put({pre}::rule_value(&x, &xk));\n                print!(\"{{}}\", u8::from({pre}::event(&x, &xk)));\n"),
            Shape::Dynamic => format!(
                "                let mut s = {pre}::Dynamic::new();\n                put({pre}::rule_value(&x, &xk));\n                let e = {pre}::event(&x, &xk, &mut s, {DT:?});\n                put(s.eta);\n                print!(\"{{}}\", u8::from(e));\n"
            ),
        };
        main += "            }\n";
    }
    main += "            _ => std::process::exit(2),\n        }\n        println!();\n    }\n}\n";
    std::fs::create_dir_all(dir.join("src")).unwrap();
    std::fs::write(dir.join("Cargo.toml"), toml).unwrap();
    std::fs::write(dir.join("src/main.rs"), main).unwrap();
}

/// Writes the crates of `cases` and a harness into `dir` and builds it with
/// `cargo build --offline` (warnings denied) into `target`; the binary.
pub fn build_rust(dir: &Path, cases: &[Case], precision: Precision, target: &Path) -> PathBuf {
    for c in cases {
        let d = dir.join(&c.prefix);
        std::fs::create_dir_all(&d).unwrap();
        for (name, text) in c.files(Lang::Rust, precision) {
            std::fs::write(d.join(name), text).unwrap();
        }
    }
    rust_harness(dir, cases, precision);
    let o = Command::new(env!("CARGO"))
        .args(["build", "--offline", "--quiet", "--manifest-path"])
        .arg(dir.join("Cargo.toml"))
        .env("CARGO_TARGET_DIR", target)
        .env("RUSTFLAGS", "-D warnings")
        .output()
        .expect("cargo");
    assert!(o.status.success(), "cargo build in {}:\n{}", dir.display(), String::from_utf8_lossy(&o.stderr));
    target.join("debug/harness")
}

/// One input line: the case, `x`, `x_k`.
pub struct Input {
    /// The case's index.
    pub case: usize,
    /// The state.
    pub x: Vec<f64>,
    /// The sample.
    pub xk: Vec<f64>,
}

/// Runs a harness on `inputs`; one line of values (and an event flag) per input.
pub fn run(exe: &Path, inputs: &[Input], precision: Precision) -> Vec<(Vec<f64>, Option<bool>)> {
    let mut text = String::new();
    for i in inputs {
        let _ = writeln!(text, "{} {} {}", i.case, hex(&i.x, precision), hex(&i.xk, precision));
    }
    let mut child = Command::new(exe).stdin(Stdio::piped()).stdout(Stdio::piped()).spawn().unwrap();
    let mut stdin = child.stdin.take().unwrap();
    let writer = std::thread::spawn(move || stdin.write_all(text.as_bytes()).unwrap());
    let o = child.wait_with_output().unwrap();
    writer.join().unwrap();
    assert!(o.status.success(), "{} failed", exe.display());
    let out = String::from_utf8(o.stdout).unwrap();
    let lines: Vec<(Vec<f64>, Option<bool>)> = out
        .lines()
        .map(|l| {
            let (vals, flag) = match l.rsplit_once(' ') {
                Some((v, f)) if f.len() == 1 => (v, Some(f == "1")),
                _ => (l, None),
            };
            (unhex(vals, precision), flag)
        })
        .collect();
    assert_eq!(lines.len(), inputs.len(), "{}: one line per input", exe.display());
    lines
}

/// The distance of `a` and `b` in units in the last place of `f64` (0 for equal bits or two
/// NaNs; `u64::MAX` for one NaN or opposite signs).
pub fn ulps(a: f64, b: f64) -> u64 {
    if a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) {
        return 0;
    }
    if a.is_nan() || b.is_nan() || a.is_sign_negative() != b.is_sign_negative() {
        return if a == b { 0 } else { u64::MAX };
    }
    a.to_bits().abs_diff(b.to_bits())
}

/// [`ulps`] in `f32`.
pub fn ulps32(a: f32, b: f32) -> u64 {
    if a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()) {
        return 0;
    }
    if a.is_nan() || b.is_nan() || a.is_sign_negative() != b.is_sign_negative() {
        return if a == b { 0 } else { u64::MAX };
    }
    u64::from(a.to_bits().abs_diff(b.to_bits()))
}

/// glibc's `log1p`, `pow`, `expm1` against the `libm` crate's, at most (measured: 1).
pub const LOG1P_ULPS: u64 = 2;

/// The generated Rust's inputs and rules (`libm`) against the library's (glibc), relative to
/// `1 + |value|`.
pub const RUST_RELATIVE: f64 = 1e-14;

/// Random scenarios of one to four states (every strategy of each).
pub fn random_cases(seed: u64, tag: &str) -> Vec<Case> {
    let mut rng = SplitMix64(seed);
    let mut turn = 0;
    (1..=4).flat_map(|n| cases_of(&random_scenario(&mut rng, n, &mut turn), &format!("random scenario {n} (seed {seed})"), &format!("{tag}{n}"))).collect()
}

/// `count` random `(x, x_k)` per case.
pub fn inputs(cases: &[Case], count: usize, seed: u64) -> Vec<Input> {
    let mut rng = SplitMix64(seed);
    (0..cases.len())
        .flat_map(|case| (0..count).map(move |_| case))
        .map(|case| {
            let n = cases[case].nx();
            let x = state(&mut rng, n);
            // x_k near x half the time, so that rules are met on both sides.
            let xk = if rng.uniform() < 0.5 { x.iter().map(|v| v + 0.05 * (rng.uniform() - 0.5)).collect() } else { state(&mut rng, n) };
            Input { case, x, xk }
        })
        .collect()
}

/// How closely an output must match the library's.
#[derive(Clone, Copy, PartialEq, Debug)]
pub enum Tol {
    /// To the last bit.
    Bits,
    /// Within this many ulps.
    Ulps(u64),
    /// Within [`RUST_RELATIVE`].
    Close,
}

/// The tolerance of the interval of `c` (see the module docs).
pub fn interval_tol(c: &Case, rust: bool) -> Tol {
    match (&c.strategy().strategy, rust) {
        (Strategy::Periodic { .. }, _) | (Strategy::SelfTriggered(SelfTrigger::RegionTable(_)), false) => Tol::Bits,
        (Strategy::SelfTriggered(SelfTrigger::RegionTable(_) | SelfTrigger::Functional { .. }), true) => Tol::Close,
        (_, true) => Tol::Bits,
        (_, false) => Tol::Ulps(LOG1P_ULPS),
    }
}

/// Whether `g` is `w` within `tol`.
pub fn within(w: f64, g: f64, tol: Tol) -> bool {
    match tol {
        Tol::Bits => ulps(w, g) == 0,
        Tol::Ulps(n) => ulps(w, g) <= n,
        Tol::Close => close(w, g),
    }
}

/// Checks the output `got` of case `c` at `input` against the library; returns the ulps of
/// the interval (0 without one).
pub fn check_double(c: &Case, input: &Input, got: &(Vec<f64>, Option<bool>), rust: bool) -> u64 {
    let want = c.reference(&input.x, &input.xk);
    let m = c.nu();
    let at = || format!("{} at x = {:?}, x_k = {:?}", c.label, input.x, input.xk);
    let value_tol = if rust { Tol::Close } else { Tol::Bits };
    for (j, (&w, &g)) in want.iter().zip(&got.0).take(m).enumerate() {
        assert!(within(w, g, value_tol), "{}: u[{j}]: {w:e} vs {g:e}", at());
    }
    let (w, g) = (want[m], got.0[m]);
    if c.shape() == Shape::Sampler {
        let tol = interval_tol(c, rust);
        assert!(within(w, g, tol), "{}: interval {w:e} vs {g:e} ({} ulps, {tol:?})", at(), ulps(w, g));
        return if tol == Tol::Close { 0 } else { ulps(w, g) };
    }
    assert!(within(w, g, value_tol), "{}: g {w:e} vs {g:e}", at());
    check_rule(c, &want, got, rust);
    0
}

/// Within [`RUST_RELATIVE`] of `1 + |w|`, or both NaN, or equal infinities.
pub fn close(w: f64, g: f64) -> bool {
    (w.is_nan() && g.is_nan()) || w == g || (w - g).abs() <= RUST_RELATIVE * (1.0 + w.abs())
}

/// The event flag and, for the dynamic rule, `eta` after one step.
pub fn check_rule(c: &Case, want: &[f64], got: &(Vec<f64>, Option<bool>), rust: bool) {
    let m = c.nu();
    let g = got.0[m];
    let flag = got.1.expect("an event flag");
    match &c.strategy().strategy {
        Strategy::Event(_) => assert_eq!(flag, g >= 0.0, "{}: event at g = {g:e}", c.label),
        Strategy::Petc { .. } => assert_eq!(flag, g > 0.0, "{}: petc at g = {g:e}", c.label),
        Strategy::Dynamic(d) => {
            // eta(dt) = eta0 e^(-lambda dt) + (g / lambda)(1 - e^(-lambda dt)).
            let a = libm::expm1(-d.lambda * DT);
            let eta = d.eta0 + a * (d.eta0 - want[m] / d.lambda);
            let got_eta = got.0[m + 1];
            let ok = if rust { close(eta, got_eta) } else { ulps(eta, got_eta) <= LOG1P_ULPS };
            assert!(ok, "{}: eta {eta:e} vs {got_eta:e}", c.label);
            assert_eq!(flag, got_eta / d.theta + g <= 0.0, "{}: dynamic event", c.label);
        }
        _ => unreachable!(),
    }
}
