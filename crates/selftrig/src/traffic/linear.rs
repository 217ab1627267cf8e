//! The linear loop a traffic model is built on: `x' = A x + B u`, `u = K x_k`, read exactly
//! from the model's expressions by the polynomial rule of [`Poly::from_ast`] (parameters at
//! their nominal values; a scenario with disturbances is refused before), and the rule as a quadratic form over `z = [x; x_k]`.

use selftrig_expr::{parse, Interval, Poly};

use super::imat::IMat;
use super::TrafficError;
use crate::model::Model;
use crate::strategy::EventRule;

/// `A` (`n x n`), `B` (`n x m`), `K` (`m x n`), row-major, and the rule's symmetric `S`.
#[derive(Debug, Clone)]
pub struct LinearLoop {
    /// States.
    pub n: usize,
    /// Inputs.
    pub m: usize,
    /// `A`.
    pub a: Vec<f64>,
    /// `B`.
    pub b: Vec<f64>,
    /// `K`.
    pub k: Vec<f64>,
    /// The rule `g = z' S z`, `S` symmetric `2n x 2n` (an enclosure of the real matrix).
    pub s: IMat,
}

impl LinearLoop {
    /// The augmented matrix `[[A, B K], [0, 0]]` of `[x; x_k]` (`B K` in interval arithmetic).
    pub fn augmented(&self) -> IMat {
        let (n, m) = (self.n, self.m);
        let mut f = IMat::zeros(2 * n, 2 * n);
        for i in 0..n {
            for j in 0..n {
                f.a[i * 2 * n + j] = Interval::point(self.a[i * n + j]);
                let bk = (0..m).fold(Interval::point(0.0), |s, l| s + Interval::point(self.b[i * m + l]) * self.k[l * n + j]);
                f.a[i * 2 * n + n + j] = bk;
            }
        }
        f
    }
}

/// Reads `A`, `B`, `K` from `model` and `S` from `rule`; refuses what is not linear (naming
/// the expression and its term) and rules that are no quadratic form.
pub fn extract(model: &Model, rule: &EventRule) -> Result<LinearLoop, TrafficError> {
    let (n, m) = (model.states.len(), model.inputs.len());
    let param = |name: &str, nv: usize| model.parameters.iter().find(|p| p.name == name).map(|p| Poly::constant(nv, p.nominal));
    let mut a = vec![0.0; n * n];
    let mut b = vec![0.0; n * m];
    let nv = n + m;
    let names: Vec<String> = model.states.iter().chain(&model.inputs).cloned().collect();
    for (i, src) in model.dynamics_src.iter().enumerate() {
        let lookup = |s: &str| {
            if let Some(j) = names.iter().position(|v| v == s) {
                return Some(Poly::var(nv, j));
            }
            param(s, nv)
        };
        let row = linear_row(&format!("dynamics[{i}]"), src, nv, &names, &lookup, "the states and inputs")?;
        a[i * n..(i + 1) * n].copy_from_slice(&row[..n]);
        b[i * m..(i + 1) * m].copy_from_slice(&row[n..]);
    }
    let mut k = vec![0.0; m * n];
    for (j, src) in model.controller_src.iter().enumerate() {
        let lookup = |s: &str| model.states.iter().position(|v| v == s).map(|i| Poly::var(n, i)).or_else(|| param(s, n));
        let row = linear_row(&format!("controller[{j}]"), src, n, &model.states, &lookup, "the states")?;
        k[j * n..(j + 1) * n].copy_from_slice(&row);
    }
    let s = rule_form(model, rule)?;
    Ok(LinearLoop { n, m, a, b, k, s })
}

/// The coefficients of the linear expression `src` in `nv` variables, or why it is not linear.
fn linear_row(what: &str, src: &str, nv: usize, names: &[String], lookup: &dyn Fn(&str) -> Option<Poly>, over: &str) -> Result<Vec<f64>, TrafficError> {
    let not_linear = |why: String| TrafficError::NotLinear { what: what.to_string(), expr: src.to_string(), over: over.to_string(), why };
    let ast = parse(src).map_err(|e| not_linear(e.to_string()))?;
    let p = Poly::from_ast(&ast, nv, lookup).map_err(|e| not_linear(format!("it is not polynomial: {e}")))?;
    let mut row = vec![0.0; nv];
    for (e, c) in p.terms() {
        let d: u32 = e.iter().sum();
        if d != 1 {
            let term = Poly::monomial_ast(e, c, names).to_string();
            let kind = if d == 0 { "a constant term".to_string() } else { format!("a term of degree {d}") };
            return Err(not_linear(format!("it has {kind}, `{term}`")));
        }
        row[e.iter().position(|&x| x == 1).expect("degree 1")] = c;
    }
    Ok(row)
}

/// The rule as the symmetric `S` of `g = z' S z`: relative `[[(1 - c^2) I, -I], [-I, I]]`,
/// quadratic the symmetric part of `Q` as the simulator evaluates it, custom when `gamma` is
/// a quadratic form in `(x, x_k)` (nominal parameters); Lebesgue is refused.
fn rule_form(model: &Model, rule: &EventRule) -> Result<IMat, TrafficError> {
    let n = model.states.len();
    let d = 2 * n;
    let mut s = IMat::zeros(d, d);
    match rule {
        EventRule::Relative { c } => {
            let cc = Interval::point(*c) * *c;
            for i in 0..n {
                s.a[i * d + i] = Interval::point(1.0) - cc;
                s.a[i * d + n + i] = Interval::point(-1.0);
                s.a[(n + i) * d + i] = Interval::point(-1.0);
                s.a[(n + i) * d + n + i] = Interval::point(1.0);
            }
        }
        EventRule::Quadratic(q) => {
            for i in 0..d {
                for j in 0..d {
                    s.a[i * d + j] = Interval::point(q.scaled(i, j));
                }
            }
        }
        EventRule::Custom { source, .. } => s = custom_form(model, source)?,
        EventRule::Lebesgue { .. } => {
            return Err(TrafficError::Rule(
                "the lebesgue rule |x_k - x|^2 - delta^2 is not homogeneous in x_k: its regions are no cones, and a traffic model needs a quadratic form (relative, quadratic, or a custom gamma that is one)".into(),
            ))
        }
    }
    Ok(s)
}

/// A custom `gamma` over `[x | x_k]` that is a quadratic form (every term of degree 2).
fn custom_form(model: &Model, source: &str) -> Result<IMat, TrafficError> {
    let n = model.states.len();
    let d = 2 * n;
    let names: Vec<String> = model.states.iter().cloned().chain(model.states.iter().map(|s| format!("{s}_k"))).collect();
    let lookup = |s: &str| {
        names
            .iter()
            .position(|v| v == s)
            .map(|i| Poly::var(d, i))
            .or_else(|| model.parameters.iter().find(|p| p.name == s).map(|p| Poly::constant(d, p.nominal)))
    };
    let refuse = |why: String| TrafficError::Rule(format!("the custom rule `{source}` is not a quadratic form in (x, x_k): {why}"));
    let ast = parse(source).map_err(|e| refuse(e.to_string()))?;
    let p = Poly::from_ast(&ast, d, &lookup).map_err(|e| refuse(format!("it is not polynomial: {e}")))?;
    let mut s = IMat::zeros(d, d);
    for (e, c) in p.terms() {
        if e.iter().sum::<u32>() != 2 {
            return Err(refuse(format!("it has the term `{}`, not of degree 2", Poly::monomial_ast(e, c, &names))));
        }
        let idx: Vec<usize> = (0..d).flat_map(|i| std::iter::repeat_n(i, e[i] as usize)).collect();
        let (i, j) = (idx[0], idx[1]);
        if i == j {
            s.a[i * d + i] = Interval::point(c);
        } else {
            s.a[i * d + j] = Interval::point(c) * 0.5;
            s.a[j * d + i] = Interval::point(c) * 0.5;
        }
    }
    Ok(s)
}
