//! The region of a Lyapunov search (the ball of radius `R` and the parameter box) and how a
//! constraint `p >= 0` is posed on it: the S-procedure multipliers of the ball and of each
//! parameter interval, each with its Gram matrix. Shared by the search and the proof.

use crate::poly::{monomials_in, sum_squares, Poly};
use crate::sdp::{LinPoly, SosProgram};
use crate::system::PolySystem;

/// Which multiplier a Gram matrix of a constraint belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Mult {
    /// `s0` (multiplier 1).
    One,
    /// `s_R`, multiplier `R^2 - |x|^2`.
    Ball,
    /// `s_j`, multiplier `(eta_j - a_j)(b_j - eta_j)`.
    Param(usize),
}

/// The Gram matrices of one constraint (index in the program's list) and their multipliers.
pub(crate) type Parts = Vec<(usize, Mult)>;

pub(crate) struct Region<'a> {
    pub(crate) sys: &'a PolySystem,
    pub(crate) radius: f64,
}

impl Region<'_> {
    pub(crate) fn nv(&self) -> usize {
        self.sys.np + self.sys.n
    }
    /// State part of a basis: linear part (monomials or the given linear forms), then the
    /// monomials of degree `2..=hi`.
    fn state_basis(&self, hi: u32, linear: Option<&[Vec<f64>]>) -> Vec<Poly> {
        let nv = self.nv();
        let xi = self.sys.state_idx();
        let mut b: Vec<Poly> = match linear {
            Some(forms) if hi >= 1 => forms
                .iter()
                .map(|u| {
                    let mut p = Poly::zero(nv);
                    for (k, &c) in u.iter().enumerate() {
                        p = p.add(&Poly::var(nv, self.sys.np + k).scale(c));
                    }
                    p
                })
                .collect(),
            _ if hi >= 1 => monomials_in(nv, &xi, 1, 1).into_iter().map(|e| Poly::monomial(e, 1.0)).collect(),
            _ => Vec::new(),
        };
        if hi >= 2 {
            b.extend(monomials_in(nv, &xi, 2, hi).into_iter().map(|e| Poly::monomial(e, 1.0)));
        }
        b
    }
    fn basis(&self, pdeg: i64, hi: i64, linear: Option<&[Vec<f64>]>) -> Vec<Poly> {
        if pdeg < 0 || hi < 1 {
            return Vec::new();
        }
        let nv = self.nv();
        let ps = monomials_in(nv, &self.sys.param_idx(), 0, pdeg as u32);
        let xs = self.state_basis(hi as u32, linear);
        ps.iter().flat_map(|e| xs.iter().map(move |x| x.mul(&Poly::monomial(e.clone(), 1.0)))).collect()
    }
    /// Adds `p >= 0` on the region; `p` has state degree `xdeg` and parameter degree
    /// `pdeg`.
    /// Returns the Gram matrices created, each with its multiplier `g` (`1` for `s0`).
    pub(crate) fn constrain(&self, prog: &mut SosProgram, name: &str, p: &LinPoly, xdeg: u32, pdeg: u32, linear: Option<&[Vec<f64>]>) -> Parts {
        let nv = self.nv();
        let k = i64::from(pdeg.div_ceil(2));
        let hi = i64::from(xdeg.div_ceil(2));
        let (g0, s0) = prog.new_sos(&format!("{name}.s0"), self.basis(k, hi, linear));
        let mut parts = vec![(g0, Mult::One)];
        let mut rest = p.add_scaled(&s0, -1.0);
        let xi = self.sys.state_idx();
        let ball = Poly::constant(nv, self.radius * self.radius).sub(&sum_squares(nv, &xi));
        let bb = self.basis(k, hi - 1, linear);
        if !bb.is_empty() {
            let (gr, sr) = prog.new_sos(&format!("{name}.ball"), bb);
            rest = rest.add_scaled(&sr.mul_poly(&ball), -1.0);
            parts.push((gr, Mult::Ball));
        }
        for (j, r) in self.sys.ranges.iter().enumerate() {
            let bj = self.basis(k - 1, hi, linear);
            if bj.is_empty() {
                continue;
            }
            let e = Poly::var(nv, j);
            let g = e.sub(&Poly::constant(nv, r[0])).mul(&Poly::constant(nv, r[1]).sub(&e));
            let (gj, sj) = prog.new_sos(&format!("{name}.{}", self.sys.variables[j]), bj);
            rest = rest.add_scaled(&sj.mul_poly(&g), -1.0);
            parts.push((gj, Mult::Param(j)));
        }
        prog.add_zero(&rest);
        parts
    }
}
