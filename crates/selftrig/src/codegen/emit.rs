//! What the two languages share: a [`Syntax`] for statements, literals and calls, and the
//! bodies of the generated functions written once over it, in the operation order of
//! [`super::eval`] (and so of the library).

use selftrig_expr::{Func, Linear, Operand, Step};

use super::eval::{self, shrunk_box};
use super::plan::{Nu, Plan, RuleValue, Sampler};
use super::Precision;

/// How a language writes the little the bodies need.
pub(super) trait Syntax {
    /// The precision.
    fn precision(&self) -> Precision;
    /// The real type (`double`, `float`, `f64`, `f32`).
    fn real(&self) -> &'static str;
    /// A literal of a value already of the precision (finite).
    fn exact(&self, v: f64) -> String;
    /// `let name = e;`, immutable.
    fn bind(&self, name: &str, e: &str) -> String;
    /// The call of a `<math.h>` function of double precision named `f` (the emitter adds the
    /// `f` of single precision and a path).
    fn call(&self, f: &str, args: &[&str]) -> String;
    /// `if (c) { return v; }`.
    fn return_if(&self, c: &str, v: &str) -> String;
    /// The literal of `NAN` or `INFINITY`.
    fn special(&self, inf: bool) -> String;
    /// `sign(a)`: 1 above 0, -1 below, `a` itself at a zero or NaN (`a` an operand).
    fn sign(&self, a: &str) -> String;

    /// A plan constant as a literal of the precision (rounded to nearest).
    fn lit(&self, v: f64) -> String {
        let v = match self.precision() {
            Precision::Double => v,
            Precision::Single => f64::from(v as f32),
        };
        if v.is_nan() {
            self.special(false)
        } else if v.is_infinite() {
            let inf = self.special(true);
            if v < 0.0 {
                format!("-{inf}")
            } else {
                inf
            }
        } else {
            self.exact(v)
        }
    }
}

/// The statements computing `l` (temporaries `{tag}{j}`), and the expression of its value;
/// `input(i)` names input `i`. A step of constants only is computed here, in the precision,
/// by the functions the library calls, and printed as a literal: so that no C compiler folds
/// it by another rounding (gcc folds `sinh` of a constant correctly rounded, glibc's `sinhf`
/// may differ by an ulp).
pub(super) fn linear(s: &dyn Syntax, l: &Linear, tag: &str, input: &dyn Fn(usize) -> String, out: &mut Vec<String>) -> String {
    let mut known: Vec<Option<f64>> = Vec::with_capacity(l.steps.len());
    let value = |known: &[Option<f64>], o: Operand| match o {
        Operand::Input(_) => None,
        Operand::Const(c) => Some(in_precision(s.precision(), c)),
        Operand::Step(j) => known[j],
    };
    let op = |known: &[Option<f64>], o: Operand| match (value(known, o), o) {
        (Some(v), _) => s.lit(v),
        (None, Operand::Input(i)) => input(i),
        (None, Operand::Const(c)) => s.lit(c),
        (None, Operand::Step(j)) => format!("{tag}{j}"),
    };
    for (j, st) in l.steps.iter().enumerate() {
        let (a, b) = eval::operands(st);
        let folded = match (value(&known, a), b.map(|b| value(&known, b))) {
            (Some(va), None) => Some(fold(s.precision(), st, va, 0.0)),
            (Some(va), Some(Some(vb))) => Some(fold(s.precision(), st, va, vb)),
            _ => None,
        };
        known.push(folded);
        if folded.is_some() {
            continue;
        }
        let (a, b) = (op(&known, a), b.map(|b| op(&known, b)).unwrap_or_default());
        let (pa, pb) = (paren(&a), paren(&b));
        let e = match *st {
            Step::Add(..) => format!("{pa} + {pb}"),
            Step::Sub(..) => format!("{pa} - {pb}"),
            Step::Mul(..) => format!("{pa} * {pb}"),
            Step::Div(..) => format!("{pa} / {pb}"),
            Step::Neg(_) => format!("-{pa}"),
            Step::Pow(..) => s.call("pow", &[&a, &b]),
            Step::Call(Func::Sign, _) => s.sign(&a),
            Step::Call(f, _) => s.call(c_name(f), &[&a]),
            Step::Call2(f, ..) => s.call(c_name(f), &[&a, &b]),
        };
        out.push(s.bind(&format!("{tag}{j}"), &e));
    }
    op(&known, l.result)
}

/// An operand of arithmetic: parenthesised when it begins with a minus sign.
pub(super) fn paren(e: &str) -> String {
    if e.starts_with('-') {
        format!("({e})")
    } else {
        e.to_string()
    }
}

/// `v` rounded to the precision.
fn in_precision(p: Precision, v: f64) -> f64 {
    match p {
        Precision::Double => v,
        Precision::Single => f64::from(v as f32),
    }
}

/// A step of constants computed in the precision (as [`eval::linear`] computes it).
fn fold(p: Precision, st: &Step, a: f64, b: f64) -> f64 {
    match p {
        Precision::Double => eval::step::<f64>(st, a, b),
        Precision::Single => f64::from(eval::step::<f32>(st, a as f32, b as f32)),
    }
}

/// The `<math.h>` name of a function (double precision).
fn c_name(f: Func) -> &'static str {
    match f {
        Func::Ln => "log",
        Func::Abs => "fabs",
        Func::Min => "fmin",
        Func::Max => "fmax",
        f => f.name(),
    }
}

/// `r = sqrt(x[0]*x[0] + x[1]*x[1] + ...)` into `out`, named `name`, over the array `x`.
pub(super) fn norm(s: &dyn Syntax, x: &str, n: usize, name: &str, out: &mut Vec<String>) {
    let sum: Vec<String> = (0..n).map(|i| format!("{x}[{i}] * {x}[{i}]")).collect();
    out.push(s.bind(name, &s.call("sqrt", &[&sum.join(" + ")])));
}

/// The body of the controller: one expression per input, returned as their values.
pub(super) fn control(s: &dyn Syntax, p: &Plan, out: &mut Vec<String>) -> Vec<String> {
    let x = |i: usize| format!("x[{i}]");
    p.control.iter().enumerate().map(|(j, k)| linear(s, k, &format!("k{j}_"), &x, out)).collect()
}

/// The data a sampler needs outside its function (tables), and its body (ending in the
/// value's expression). `prefix` names the tables (`st_` in C, `` in Rust); `arr` writes a
/// constant array declaration.
pub(super) struct SamplerCode {
    /// Declarations of constant tables.
    pub tables: Vec<String>,
    /// Statements.
    pub body: Vec<String>,
    /// The returned value.
    pub value: String,
}

/// How a language declares a constant array of reals and loops (what tables need).
pub(super) trait Tables: Syntax {
    /// `static const double name[n] = {..};`
    fn array(&self, name: &str, values: &[String]) -> String;
    /// `static const double name[rows][cols] = {..};`
    fn matrix(&self, name: &str, cols: usize, rows: &[Vec<String>]) -> String;
    /// A function `name(r)` returning `NuTable::at(r)` of the arrays `k` and `v` (length
    /// `n`): a binary search for the first knot at or after `r`.
    fn table_fn(&self, name: &str, k: &str, v: &str, n: usize) -> String;
    /// The statements that set `best` to the largest `tau_lo` of the boxes that hold `x`
    /// (the first listed among equal ones) and `found` to whether one does.
    fn box_scan(&self, lower: &str, upper: &str, tau: &str, boxes: usize, n: usize) -> Vec<String>;
    /// The name of a table of the generated code (`st_nu0_r`, `NU0_R`).
    fn table_name(&self, what: &str) -> String;
    /// The name of a function of the generated code (`st_nu0`, `nu0`).
    fn function_name(&self, what: &str) -> String;
}

/// The sampler's code (`None` without a sampler).
pub(super) fn sampler(s: &dyn Tables, p: &Plan) -> Option<SamplerCode> {
    let n = p.states.len();
    let mut c = SamplerCode { tables: Vec::new(), body: Vec::new(), value: String::new() };
    let sampler = p.sampler.as_ref()?;
    if !matches!(sampler, Sampler::Periodic(_)) {
        norm(s, "x", n, "r", &mut c.body);
    }
    c.value = match sampler {
        Sampler::Periodic(h) => s.lit(*h),
        Sampler::Universal { nu, inv_nu1 } => {
            // Theorem 1, (9): h = (1/nu1) ln(1 + nu0 / (nu2 |x_k| + nu3)).
            let den = format!("{} * {} + {}", s.lit(nu[2]), s.call("fabs", &["r"]), s.lit(nu[3]));
            c.body.push(s.bind("den", &den));
            format!("{} * {}", s.call("log1p", &[&format!("{} / den", s.lit(nu[0]))]), s.lit(*inv_nu1))
        }
        Sampler::Lebesgue { m1, offset, delta, inv_l } => {
            // Proposition 1, (7): h = (1/L) ln(1 + delta / (M1 |x_k| + M2 wbar)), infinite at
            // a zero denominator (no disturbance, x_k = 0).
            c.body.push(s.bind("den", &format!("{} * {} + {}", s.lit(*m1), s.call("fabs", &["r"]), s.lit(*offset))));
            c.body.push(s.return_if(&format!("den == {}", s.lit(0.0)), &s.special(true)));
            format!("{} * {}", s.call("log1p", &[&format!("{} / den", s.lit(*delta))]), s.lit(*inv_l))
        }
        Sampler::Homogeneous { tau_star, exponent } => {
            // Anta & Tabuada 2010: h = tau_star (1 + |x_k|^2)^(-alpha/2).
            format!("{} * {}", s.lit(*tau_star), s.call("pow", &[&format!("{} + r * r", s.lit(1.0)), &s.lit(*exponent)]))
        }
        Sampler::Functional(nu) => functional(s, nu, &mut c),
        Sampler::Region { boxes, fallback } => region(s, boxes, fallback, n, &mut c),
    };
    Some(c)
}

/// Theorems 2-3, (14) and (16): `h = (1/nu1(r)) ln(1 + nu0(r) / (nu2(r) + nu3(r)))`, NaN when
/// the coefficients are refused (`nu0, nu1 > 0`, `nu2, nu3 >= 0`, finite, `nu2 + nu3 > 0`).
fn functional(s: &dyn Tables, nu: &[Nu; 4], c: &mut SamplerCode) -> String {
    let r = |_: usize| "r".to_string();
    for (i, f) in nu.iter().enumerate() {
        let v = match f {
            Nu::Expr(l) => linear(s, l, &format!("n{i}_"), &r, &mut c.body),
            Nu::Table(k, v) => {
                let (kn, vn, fname) = (s.table_name(&format!("nu{i}_r")), s.table_name(&format!("nu{i}_value")), s.function_name(&format!("nu{i}")));
                c.tables.push(s.array(&kn, &k.iter().map(|&a| s.lit(a)).collect::<Vec<_>>()));
                c.tables.push(s.array(&vn, &v.iter().map(|&a| s.lit(a)).collect::<Vec<_>>()));
                c.tables.push(s.table_fn(&fname, &kn, &vn, k.len()));
                format!("{fname}(r)")
            }
        };
        c.body.push(s.bind(&format!("nu{i}"), &v));
    }
    let zero = s.lit(0.0);
    let finite: Vec<String> = (0..4).map(|i| format!("nu{i} - nu{i} == {zero}")).collect();
    let ok = format!("nu0 > {zero} && nu1 > {zero} && nu2 >= {zero} && nu3 >= {zero} && {} && nu2 + nu3 > {zero}", finite.join(" && "));
    c.body.push(s.return_if(&format!("!({ok})"), &s.special(false)));
    format!("{} * ({} / nu1)", s.call("log1p", &["nu0 / (nu2 + nu3)"]), s.lit(1.0))
}

/// The region table: boxes as constant arrays (in single precision shrunk, `tau_lo` rounded
/// down: [`shrunk_box`]), scanned in table order; the fallback outside every box.
fn region(s: &dyn Tables, boxes: &[(Vec<f64>, Vec<f64>, f64)], fallback: &Linear, n: usize, c: &mut SamplerCode) -> String {
    let (mut lower, mut upper, mut tau) = (Vec::new(), Vec::new(), Vec::new());
    for (lo, hi, t) in boxes {
        let (l, h, t) = match s.precision() {
            Precision::Double => (lo.clone(), hi.clone(), *t),
            Precision::Single => {
                let (l, h, t) = shrunk_box::<f32>(lo, hi, *t);
                (l.into_iter().map(f64::from).collect(), h.into_iter().map(f64::from).collect(), f64::from(t))
            }
        };
        lower.push(l.iter().map(|&v| s.lit(v)).collect());
        upper.push(h.iter().map(|&v| s.lit(v)).collect());
        tau.push(s.lit(t));
    }
    let (ln, un, tn) = (s.table_name("box_lower"), s.table_name("box_upper"), s.table_name("box_tau"));
    c.tables.push(s.matrix(&ln, n, &lower));
    c.tables.push(s.matrix(&un, n, &upper));
    c.tables.push(s.array(&tn, &tau));
    c.body.extend(s.box_scan(&ln, &un, &tn, boxes.len(), n));
    c.body.push(s.return_if("found", "best"));
    linear(s, fallback, "f", &|_| "r".to_string(), &mut c.body)
}

/// The statements computing `g(x, x_k)` of the rule, and its value.
pub(super) fn rule_value(s: &dyn Syntax, p: &Plan, out: &mut Vec<String>) -> Option<String> {
    let n = p.states.len();
    let rule = p.rule.as_ref()?;
    let sq = |a: &str| format!("{a} * {a}");
    let e2: Vec<String> = (0..n).map(|i| format!("(xk[{i}] - x[{i}]) * (xk[{i}] - x[{i}])")).collect();
    let x2: Vec<String> = (0..n).map(|i| sq(&format!("x[{i}]"))).collect();
    let mut sums = || {
        out.push(s.bind("e2", &e2.join(" + ")));
        out.push(s.bind("x2", &x2.join(" + ")));
    };
    Some(match &rule.g {
        // The relative rule |x_k - x|^2 - c^2 |x|^2, divided by c^2 for c > 1.
        RuleValue::Relative { c } => {
            sums();
            if *c > 1.0 {
                format!("e2 * {} - x2", s.lit((1.0 / c) * (1.0 / c)))
            } else {
                format!("e2 - {} * x2", s.lit(c * c))
            }
        }
        // Lebesgue sampling |x_k - x|^2 - delta^2, divided by delta^2 for delta > 1.
        RuleValue::Lebesgue { delta } => {
            out.push(s.bind("e2", &e2.join(" + ")));
            if *delta > 1.0 {
                format!("e2 * {} - {}", s.lit((1.0 / delta) * (1.0 / delta)), s.lit(1.0))
            } else {
                format!("e2 - {}", s.lit(delta * delta))
            }
        }
        RuleValue::Custom(l) => {
            let input = |i: usize| if i < n { format!("x[{i}]") } else { format!("xk[{}]", i - n) };
            linear(s, l, "g", &input, out)
        }
        RuleValue::Quadratic(m) => quadratic(s, m, n, out),
    })
}

/// `z' S z`, `z = [x; x_k]`: each row `sum_j S_ij z_j`, then `g = sum_i z_i row_i`.
fn quadratic(s: &dyn Syntax, m: &[f64], n: usize, out: &mut Vec<String>) -> String {
    let z = |i: usize| if i < n { format!("x[{i}]") } else { format!("xk[{}]", i - n) };
    let d = 2 * n;
    let mut g = s.lit(0.0);
    for i in 0..d {
        let row: Vec<String> = (0..d).map(|j| format!("{} * {}", paren(&s.lit(m[i * d + j])), z(j))).collect();
        out.push(s.bind(&format!("row{i}"), &row.join(" + ")));
        out.push(s.bind(&format!("g{i}"), &format!("{g} + {} * row{i}", z(i))));
        g = format!("g{i}");
    }
    g
}
