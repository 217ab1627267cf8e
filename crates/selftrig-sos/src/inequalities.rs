//! The proof of a certificate's inequalities from the solver's Gram matrices
//! ([`crate::gram`] does the rigorous part).
//!
//! One `V` (exact floats) and one set of constants serve every inequality: each target `p`
//! (`V - c1 |x|^2`, `c2 |x|^2 - V`, `-Vdot - c3 |x|^m`, `c4^2 |x|^2 - |dV/dx|^2`) is formed in
//! interval arithmetic from them and from the closed loop's polynomial coefficients, and so are
//! the multipliers `R^2 - |x|^2` and `(eta_j - a_j)(b_j - eta_j)`: the parameter range is
//! handled by its S-procedure multipliers, as the search formulates it.
//!
//! Facial reduction. When the linearisation `A(eta)` has a common null space `N`, the decay
//! inequality's quadratic part `-x^T (A^T P + P A) x` vanishes on `N`, and every Gram matrix on
//! the linear monomials `x_i` is singular: rounding cannot keep it PSD. The search uses linear
//! forms `u^T x` (`u` orthogonal to `N`) instead. The proof uses exact coordinates: the null
//! vectors in reduced row echelon form, their entries snapped to multiples of `2^-20` when
//! within `1e-9` (so `(-1, 0, 1) / sqrt 2` becomes `(1, 0, -1)`), and `x = S y` with `S` the
//! identity whose pivot columns are replaced by the null vectors (`det S = 1`). In `y` the
//! forms vanishing on `N` are the non-pivot coordinates, so the bases are monomials again, and
//! the quadratic part of `-Vdot(S y)` must have no pivot coordinate: linear equalities on the
//! quadratic coefficients of `V`, which the solver meets only to its tolerance. `V` is
//! projected onto them ([`project_face`], one pivot coefficient per equality set from the
//! others), and the proof then checks that they hold exactly: a pivot-coordinate monomial left
//! in the residual is no product of two basis monomials, and the proof fails.

use crate::exact::{IPoly, Ival};
use crate::gram::{prove, to_monomials, ConstraintProof, Identity, ProofFailure, ProofReport};
use crate::linalg::Matrix;
use crate::poly::{sum_squares, Exponents, Poly};
use crate::region::{Mult, Parts, Region};
use crate::sdp::SosProgram;
use crate::system::PolySystem;

/// The constants to prove.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Targets {
    pub(crate) c1: f64,
    pub(crate) c2: f64,
    pub(crate) c3: f64,
    pub(crate) c4: f64,
    pub(crate) m: u32,
}

/// The exact change of variables for the null vectors `null` of the linearisation: `S` and
/// the pivot (null) coordinates; `None` when there is no pivot.
pub(crate) fn face(null: &[Vec<f64>], n: usize) -> Option<(Matrix, Vec<usize>)> {
    let mut rows: Vec<Vec<f64>> = null.to_vec();
    let mut pivots = Vec::new();
    let mut r = 0;
    for c in 0..n {
        if r == rows.len() {
            break;
        }
        let Some(p) = (r..rows.len()).max_by(|&a, &b| rows[a][c].abs().total_cmp(&rows[b][c].abs())) else { break };
        if rows[p][c].abs() < 1e-9 {
            continue;
        }
        rows.swap(r, p);
        let piv = rows[r][c];
        rows[r].iter_mut().for_each(|v| *v /= piv);
        for k in 0..rows.len() {
            if k != r {
                let f = rows[k][c];
                let pr = rows[r].clone();
                rows[k].iter_mut().zip(&pr).for_each(|(v, w)| *v -= f * w);
            }
        }
        pivots.push(c);
        r += 1;
    }
    if pivots.is_empty() {
        return None;
    }
    let unit = 2f64.powi(20);
    let mut s: Matrix = (0..n).map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect()).collect();
    for (k, &pc) in pivots.iter().enumerate() {
        for i in 0..n {
            let v = rows[k][i];
            let snapped = (v * unit).round() / unit;
            let v = if (v - snapped).abs() <= 1e-9 * v.abs().max(1.0) { snapped } else { v };
            // exact: 1 at its own pivot, 0 at the others (then det S = 1)
            s[i][pc] = match pivots.iter().position(|&q| q == i) {
                Some(l) => f64::from(u8::from(l == k)),
                None => v,
            };
        }
    }
    Some((s, pivots))
}

/// `V` projected onto the face: the quadratic part of `-Vdot(S y)` free of the pivot
/// coordinates (see the module documentation). Floating point; the proof checks the result.
pub(crate) fn project_face(sys: &PolySystem, v: &Poly, face: &(Matrix, Vec<usize>)) -> Poly {
    let (s, pivots) = face;
    let (np, nv) = (sys.np, sys.np + sys.n);
    let xdeg = |e: &Exponents| e[np..].iter().sum::<u32>();
    let params: std::collections::BTreeSet<Vec<u32>> = v.terms().map(|(e, _)| e[..np].to_vec()).collect();
    let cols: Vec<Exponents> = params
        .iter()
        .flat_map(|b| {
            crate::poly::monomials_in(nv, &sys.state_idx(), 2, 2).into_iter().map(move |mut a| {
                a[..np].copy_from_slice(b);
                a
            })
        })
        .collect();
    let lin: Vec<IPoly> = sys
        .field
        .iter()
        .map(|f| {
            let mut l = IPoly::zero(nv);
            f.terms().filter(|(e, _)| xdeg(e) == 1).for_each(|(e, c)| l.add_term(e.clone(), Ival::point(c)));
            l
        })
        .collect();
    // column k: the pivot-coordinate quadratic coefficients of -dV_k/dx . f_lin (S y)
    let contrib = |e: &Exponents| {
        let mono = IPoly::from_poly(&Poly::monomial(e.clone(), 1.0));
        let mut q = IPoly::zero(nv);
        for (i, l) in lin.iter().enumerate() {
            q = q.add_scaled(&mono.derivative(np + i).mul(l), -1.0);
        }
        q.substitute(s, np)
    };
    let colpolys: Vec<IPoly> = cols.iter().map(contrib).collect();
    let mut conds: Vec<Exponents> = colpolys.iter().flat_map(|q| q.terms.keys().filter(|e| pivots.iter().any(|&p| e[np + p] > 0)).cloned()).collect();
    conds.sort();
    conds.dedup();
    let mut a: Matrix = conds.iter().map(|e| colpolys.iter().map(|q| q.terms.get(e).map_or(0.0, |c| c.mid())).collect()).collect();
    let pivcols = rref(&mut a);
    let mut c: Vec<f64> = cols.iter().map(|e| v.coeff(e)).collect();
    for (row, &pc) in pivcols.iter().enumerate() {
        // c_pc = -sum_{j != pc} a_row,j c_j (the other pivot columns are zero in this row)
        let s: f64 = (0..cols.len()).filter(|&j| j != pc).map(|j| a[row][j] * c[j]).sum();
        c[pc] = -s;
    }
    let mut out = Poly::zero(nv);
    for (e, x) in v.terms() {
        if xdeg(e) != 2 {
            out.add_term(e.clone(), x);
        }
    }
    for (e, x) in cols.iter().zip(c) {
        if x != 0.0 {
            out.add_term(e.clone(), x);
        }
    }
    out
}

/// Reduced row echelon form in place (partial pivoting, entries below `1e-10` of the largest
/// count as zero); the pivot column of each leading row.
fn rref(a: &mut Matrix) -> Vec<usize> {
    let top = a.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let ncols = a.first().map_or(0, Vec::len);
    let mut piv = Vec::new();
    let mut r = 0;
    for c in 0..ncols {
        if r == a.len() {
            break;
        }
        let p = (r..a.len()).max_by(|&x, &y| a[x][c].abs().total_cmp(&a[y][c].abs())).unwrap_or(r);
        if a[p][c].abs() <= 1e-10 * top {
            continue;
        }
        a.swap(r, p);
        let d = a[r][c];
        a[r].iter_mut().for_each(|v| *v /= d);
        a[r][c] = 1.0;
        for k in 0..a.len() {
            if k != r && a[k][c] != 0.0 {
                let f = a[k][c];
                let pr = a[r].clone();
                a[k].iter_mut().zip(&pr).for_each(|(v, w)| *v -= f * w);
                a[k][c] = 0.0;
            }
        }
        piv.push(c);
        r += 1;
    }
    // elimination noise: a ratio such as -2 must stay exactly -2
    a.iter_mut().flatten().filter(|v| v.abs() <= 1e-12 * top).for_each(|v| *v = 0.0);
    piv
}

/// The target polynomial of the inequality `name`, enclosed.
fn target(region: &Region, v: &Poly, k: &Targets, name: &str) -> IPoly {
    let sys = region.sys;
    let nv = region.nv();
    let xx = IPoly::from_poly(&sum_squares(nv, &sys.state_idx()));
    let iv = IPoly::from_poly(v);
    let grad: Vec<IPoly> = (0..sys.n).map(|i| iv.derivative(sys.np + i)).collect();
    match name {
        "lower" => iv.add_scaled(&xx, -k.c1),
        "upper" => xx.scale_ival(Ival::point(k.c2)).add_scaled(&iv, -1.0),
        "decay" => {
            let mut p = IPoly::zero(nv);
            for (g, f) in grad.iter().zip(&sys.field) {
                p = p.add_scaled(&g.mul(&IPoly::from_poly(f)), -1.0);
            }
            let mut xm = IPoly::from_poly(&Poly::constant(nv, 1.0));
            for _ in 0..k.m / 2 {
                xm = xm.mul(&xx);
            }
            p.add_scaled(&xm, -k.c3)
        }
        _ => {
            let c4 = Ival::point(k.c4);
            let mut p = xx.scale_ival(c4 * c4);
            for g in &grad {
                p = p.add_scaled(&g.mul(g), -1.0);
            }
            p
        }
    }
}

/// The multiplier `g`, enclosed (`R^2` as an interval).
fn multiplier(region: &Region, m: Mult) -> IPoly {
    let nv = region.nv();
    let one = IPoly::from_poly(&Poly::constant(nv, 1.0));
    match m {
        Mult::One => one,
        Mult::Ball => {
            let r = Ival::point(region.radius);
            one.scale_ival(r * r).add_scaled(&IPoly::from_poly(&sum_squares(nv, &region.sys.state_idx())), -1.0)
        }
        Mult::Param(j) => {
            let [a, b] = region.sys.ranges[j];
            let e = IPoly::from_poly(&Poly::var(nv, j));
            let ea = e.add_scaled(&one.scale_ival(Ival::point(a)), -1.0);
            let be = one.scale_ival(Ival::point(b)).add_scaled(&e, -1.0);
            ea.mul(&be)
        }
    }
}

/// A solved program, its solution and the Gram parts of each of its inequalities.
pub(crate) type ProgramParts<'a> = (&'a SosProgram, &'a Vec<f64>, &'a Vec<(String, Parts)>);

/// Proves every inequality of the programs' `parts` (see the module documentation); the
/// decay inequality in the coordinates `y` of `face` when given.
pub(crate) fn prove_all(region: &Region, v: &Poly, k: &Targets, programs: &[ProgramParts<'_>], face: Option<&(Matrix, Vec<usize>)>) -> ProofReport {
    let np = region.sys.np;
    let mut constraints = Vec::new();
    for (prog, z, parts) in programs {
        for (name, grams) in parts.iter() {
            let subst = face.filter(|_| name == "decay").map(|f| (&f.0, np));
            let sub = |p: IPoly| match subst {
                Some((s, off)) => p.substitute(s, off),
                None => p,
            };
            let mut s0 = None;
            let mut multipliers = Vec::new();
            let mut bad = None;
            for &(gi, mult) in grams {
                let g = &prog.grams[gi];
                match to_monomials(&g.basis, &g.matrix(z), subst) {
                    Some(mg) if mult == Mult::One => s0 = Some(mg),
                    Some(mg) => multipliers.push((g.name.clone(), sub(multiplier(region, mult)), mg)),
                    None => bad = Some(g.name.clone()),
                }
            }
            let result = match (bad, s0) {
                (None, Some(s0)) => prove(&Identity { name: name.clone(), p: sub(target(region, v, k, name)), s0, multipliers }),
                (bad, _) => ConstraintProof {
                    name: name.clone(),
                    size: 0,
                    min_eigenvalue: f64::NAN,
                    residual: f64::NAN,
                    multiplier_min_eigenvalue: f64::NAN,
                    failure: Some(ProofFailure::Basis { name: bad.unwrap_or_else(|| format!("{name}.s0")) }),
                },
            };
            constraints.push(result);
        }
    }
    ProofReport { constraints, seconds: 0.0, change_of_variables: face.map(|f| f.0.clone()) }
}
