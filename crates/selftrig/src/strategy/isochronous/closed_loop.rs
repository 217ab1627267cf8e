//! The extended system of section 1 of the module documentation: the nominal closed loop with
//! held input as polynomials over `(x, y = x_k, w)`, its homogenisation, the rule `phi`, the
//! Lie derivatives `L^i phi` and the radial rate `g`, and a flat evaluator for them.

use selftrig_expr::{parse, ExprError, Poly, PolyError, Program};

use super::{IsoError, Rule};
use crate::model::Model;

/// Why a model's nominal closed loop is not a polynomial vector field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ClosedLoopError {
    /// The numbers of dynamics and control laws do not match the states and inputs.
    #[error("{states} states with {dynamics} dynamics, {inputs} inputs with {laws} control laws")]
    Sizes {
        /// Number of states.
        states: usize,
        /// Number of dynamics expressions.
        dynamics: usize,
        /// Number of inputs.
        inputs: usize,
        /// Number of control laws.
        laws: usize,
    },
    /// An expression that does not parse.
    #[error("{what} `{expr}`: {source}")]
    Parse {
        /// Which expression (`dynamics[0]`, `controller[1]`).
        what: String,
        /// Its source.
        expr: String,
        /// The parser's error.
        source: ExprError,
    },
    /// An expression that is not a polynomial (the rule of [`Poly::from_ast`]).
    #[error("{what} `{expr}` is not polynomial ({source})")]
    NotPolynomial {
        /// Which expression (`dynamics[0]`, `controller[1]`).
        what: String,
        /// Its source.
        expr: String,
        /// The offending part.
        source: PolyError,
    },
}

/// The nominal closed loop `f(x, kappa(y), 0)` with held input, over the `2n + 1` variables
/// `(x, y = x_k, w)` (not homogenised: `w` does not occur): parameters at their nominal values,
/// disturbances 0, inputs the control law at `y`.
///
/// This is the closed loop both the isochronous bound and [`crate::design::homogeneity_alpha`]
/// read the homogeneity degree from.
pub fn nominal_closed_loop(model: &Model) -> Result<Vec<Poly>, ClosedLoopError> {
    let n = model.states.len();
    let nv = 2 * n + 1;
    if model.dynamics_src.len() != n || model.controller_src.len() != model.inputs.len() {
        return Err(ClosedLoopError::Sizes { states: n, dynamics: model.dynamics_src.len(), inputs: model.inputs.len(), laws: model.controller_src.len() });
    }
    let param = |name: &str| model.parameters.iter().find(|p| p.name == name).map(|p| Poly::constant(nv, p.nominal));
    let state = |name: &str| model.states.iter().position(|s| s == name);
    let mut kappa = Vec::new();
    for (j, src) in model.controller_src.iter().enumerate() {
        let lookup = |name: &str| state(name).map(|i| Poly::var(nv, n + i)).or_else(|| param(name));
        kappa.push(convert(format!("controller[{j}]"), src, nv, &lookup)?);
    }
    let mut f = Vec::new();
    for (i, src) in model.dynamics_src.iter().enumerate() {
        let lookup = |name: &str| {
            if let Some(k) = state(name) {
                return Some(Poly::var(nv, k));
            }
            if let Some(j) = model.inputs.iter().position(|s| s == name) {
                return Some(kappa[j].clone());
            }
            if model.disturbances.iter().any(|s| s == name) {
                return Some(Poly::zero(nv));
            }
            param(name)
        };
        f.push(convert(format!("dynamics[{i}]"), src, nv, &lookup)?);
    }
    Ok(f)
}

/// One model expression as a polynomial.
fn convert(what: String, src: &str, nv: usize, lookup: &dyn Fn(&str) -> Option<Poly>) -> Result<Poly, ClosedLoopError> {
    let ast = parse(src).map_err(|source| ClosedLoopError::Parse { what: what.clone(), expr: src.into(), source })?;
    Poly::from_ast(&ast, nv, lookup).map_err(|source| ClosedLoopError::NotPolynomial { what, expr: src.into(), source })
}

/// The homogenised extended system and the polynomials the bound is built from.
pub(super) struct Extended {
    pub n: usize,
    pub has_w: bool,
    /// `alpha = D - 1`, `D` the largest total degree of the field.
    pub alpha: i32,
    /// `L^0 phi .. L^p phi` over `(x, y, w)`.
    pub lie: Vec<Poly>,
    /// The radial rate `g = (x - e).F = (2x - y).F` (section 3).
    pub rate: Poly,
}

impl Extended {
    /// Homogenises the nominal closed loop of `model` and differentiates `phi` `p` times.
    pub fn new(model: &Model, rule: Rule, p: usize) -> Result<Extended, IsoError> {
        let n = model.states.len();
        let nv = 2 * n + 1;
        let f = nominal_closed_loop(model)?;
        let (lo, hi) = f.iter().filter_map(Poly::degree_range).fold((u32::MAX, 0), |(lo, hi), (a, b)| (lo.min(a), hi.max(b)));
        if lo == u32::MAX {
            return Err(IsoError::ZeroField);
        }
        if hi == 0 {
            return Err(IsoError::ConstantField);
        }
        // Homogenisation (section 1): every monomial of degree k times w^(D - k).
        let has_w = lo != hi || matches!(rule, Rule::Lebesgue { .. });
        let fh: Vec<Poly> = f.iter().map(|fi| fi.homogenize(2 * n, hi)).collect();
        let mut lie = vec![rule_poly(rule, n)];
        for i in 0..p {
            let next = lie_derivative(&lie[i], &fh, n);
            lie.push(next);
        }
        // d|z|/dt = |z|^(alpha+1) g(z/|z|), g(z) = (x - e).f = (2x - y).f
        let mut rate = Poly::zero(nv);
        for (i, fi) in fh.iter().enumerate() {
            let lin = Poly::var(nv, i).scale(2.0).sub(&Poly::var(nv, n + i));
            rate = rate.add(&lin.mul(fi));
        }
        Ok(Extended { n, has_w, alpha: hi as i32 - 1, lie, rate })
    }

    /// The compiled `L^i phi` at `e = 0` (`y = x`) over `[x | w]`, `i < p`, and their text
    /// over the model's state names and `w` (`w_hom` when the model uses `w`).
    pub fn programs(&self, model: &Model, p: usize) -> (Vec<Program>, Vec<String>) {
        let n = self.n;
        let mut map: Vec<usize> = (0..n).chain(0..n).collect();
        map.push(n);
        let mut names: Vec<String> = (0..n).map(|i| format!("_x{i}")).collect();
        names.push("_w".into());
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let mut shown: Vec<String> = model.states.clone();
        let taken = |name: &str| model.field_variables().iter().any(|s| s == name);
        shown.push(if taken("w") { "w_hom".into() } else { "w".into() });
        let mut programs = Vec::new();
        let mut sources = Vec::new();
        for li in self.lie.iter().take(p) {
            let r = li.map_vars(n + 1, &map);
            programs.push(r.to_ast(&names).compile(&refs).expect("a polynomial over the declared names compiles"));
            sources.push(r.to_text(&shown));
        }
        (programs, sources)
    }
}

/// `phi` over `(x, y, w)`: `|y - x|^2 - c^2 |x|^2` (the relative rule `Gamma(x, x_k)` of the
/// paper's motivating example, after eq. (5), with `c = 0.79 sigma`) or
/// `|y - x|^2 - delta^2 w^2`.
pub(super) fn rule_poly(rule: Rule, n: usize) -> Poly {
    let nv = 2 * n + 1;
    let mut phi = Poly::zero(nv);
    for i in 0..n {
        let e = Poly::var(nv, n + i).sub(&Poly::var(nv, i));
        phi = phi.add(&e.mul(&e));
        if let Rule::Relative { c } = rule {
            phi = phi.sub(&Poly::var(nv, i).pow(2).scale(c * c));
        }
    }
    if let Rule::Lebesgue { delta } = rule {
        phi = phi.sub(&Poly::var(nv, 2 * n).pow(2).scale(delta * delta));
    }
    phi
}

/// `L_F g = sum_i dg/dx_i F_i` (`y = x_k` and `w` are constant along the flow).
pub(super) fn lie_derivative(g: &Poly, f: &[Poly], n: usize) -> Poly {
    let mut r = Poly::zero(g.nvars());
    for (i, fi) in f.iter().enumerate().take(n) {
        let d = g.derivative(i);
        if !d.is_zero() {
            r = r.add(&d.mul(fi));
        }
    }
    r
}

/// Several polynomials flattened for fast evaluation at one point.
#[derive(Clone, Debug)]
pub(super) struct FastPolys {
    nv: usize,
    maxdeg: usize,
    /// Term range of each polynomial.
    ranges: Vec<(usize, usize)>,
    coef: Vec<f64>,
    /// Factor range of each term.
    fstart: Vec<usize>,
    /// `var * (maxdeg + 1) + exponent`.
    factors: Vec<u32>,
}

impl FastPolys {
    pub fn new(polys: &[Poly]) -> FastPolys {
        let nv = polys[0].nvars();
        let maxdeg = polys.iter().flat_map(|p| p.terms().flat_map(|(e, _)| e.iter())).map(|&k| k as usize).max().unwrap_or(0);
        let mut fp = FastPolys { nv, maxdeg, ranges: Vec::new(), coef: Vec::new(), fstart: vec![0], factors: Vec::new() };
        for p in polys {
            let start = fp.coef.len();
            for (e, c) in p.terms() {
                fp.coef.push(c);
                for (v, &k) in e.iter().enumerate() {
                    if k > 0 {
                        fp.factors.push((v * (maxdeg + 1) + k as usize) as u32);
                    }
                }
                fp.fstart.push(fp.factors.len());
            }
            fp.ranges.push((start, fp.coef.len()));
        }
        fp
    }

    /// All the polynomials at `z` into `out`; `pw` is scratch space for the powers.
    pub fn eval(&self, z: &[f64], pw: &mut Vec<f64>, out: &mut [f64]) {
        let k = self.maxdeg + 1;
        pw.resize(self.nv * k, 0.0);
        for v in 0..self.nv {
            let mut acc = 1.0;
            for j in 0..k {
                pw[v * k + j] = acc;
                acc *= z[v];
            }
        }
        for (o, &(a, b)) in out.iter_mut().zip(&self.ranges) {
            let mut s = 0.0;
            for t in a..b {
                let mut m = self.coef[t];
                for &f in &self.factors[self.fstart[t]..self.fstart[t + 1]] {
                    m *= pw[f as usize];
                }
                s += m;
            }
            *o = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::seeded::SplitMix64;
    use selftrig_expr::{Ast, BinOp};

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * (1.0 + b.abs())
    }

    fn poly(src: &str, names: &[&str]) -> Poly {
        let lookup = |s: &str| names.iter().position(|n| *n == s).map(|i| Poly::var(names.len(), i));
        Poly::from_ast(&parse(src).unwrap(), names.len(), &lookup).unwrap()
    }

    #[test]
    fn lie_derivatives_agree_with_symbolic_derivatives_of_the_expression_crate() {
        // Rigid body, relative rule, compared with Ast::derivative on the printed polynomials.
        let n = 3;
        let nv = 2 * n + 1;
        let names: Vec<String> = ["x1", "x2", "x3", "y1", "y2", "y3", "w"].iter().map(|s| s.to_string()).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        let u1 = poly("-y1*y2 - 2*y2*y3 - y1 - y3", &refs);
        let u2 = poly("2*y1*y2*y3 + 3*y3^2 - y2", &refs);
        let x3 = poly("x1*x2", &refs);
        let fh: Vec<Poly> = [u1, u2, x3].iter().map(|p| p.homogenize(6, 3)).collect();
        let phi = rule_poly(Rule::Relative { c: 0.079 }, n);
        let l1 = lie_derivative(&phi, &fh, n);
        let l2 = lie_derivative(&l1, &fh, n);
        let fa: Vec<Ast> = fh.iter().map(|p| p.to_ast(&names)).collect();
        let lie_ast = |g: &Ast| {
            let mut acc = Ast::Num(0.0);
            for (i, fi) in fa.iter().enumerate() {
                acc = Ast::binary(BinOp::Add, acc, Ast::binary(BinOp::Mul, g.derivative(&names[i]), fi.clone()));
            }
            acc.simplify()
        };
        let a1 = lie_ast(&phi.to_ast(&names));
        let a2 = lie_ast(&a1);
        let p1 = a1.compile(&refs).unwrap();
        let p2 = a2.compile(&refs).unwrap();
        let mut rng = SplitMix64(3);
        for _ in 0..50 {
            let z: Vec<f64> = (0..nv).map(|_| 2.0 * rng.uniform() - 1.0).collect();
            assert!(close(l1.eval(&z), p1.eval(&z), 1e-12));
            assert!(close(l2.eval(&z), p2.eval(&z), 1e-11));
        }
        assert_eq!(l2.degree_range(), Some((6, 6)));
        // The fast evaluator agrees.
        let fast = FastPolys::new(&[phi.clone(), l1.clone(), l2.clone()]);
        let (mut pw, mut out) = (Vec::new(), [0.0; 3]);
        let z = [0.1, -0.4, 0.3, 0.2, -0.5, 0.35, 0.6];
        fast.eval(&z, &mut pw, &mut out);
        assert!(close(out[0], phi.eval(&z), 1e-14) && close(out[1], l1.eval(&z), 1e-14) && close(out[2], l2.eval(&z), 1e-14));
    }
}
