//! Taylor coefficients of the solutions of an autonomous ODE.

use crate::interval::Interval;
use crate::program::Program;

use super::rec::shrink;
use super::tape::{constant_series, Tape};
use super::{TaylorError, MAX_ORDER};

/// The Taylor coefficients of the solutions of `x' = F(x, c)`, with a
/// reusable workspace.
///
/// Component `i` of `F` is a [`Program`] over the inputs `[x (n states) |
/// c (the constants)]`. For every initial state in the box `x0` and every
/// constant vector in the box `c`, [`compute`](OdeTaylor::compute) encloses
/// the coefficients `x_j = x^(j)(0) / j!`, `j = 0..=order`, of the solution
/// through that point (Moore 1966, Section 11.2; the Taylor-coefficient step
/// of Nedialkov, Jackson & Corliss 1999 and of VNODE-LP):
///
/// * `x_0 = x0`;
/// * `x_{k+1} = [F(x(t), c)]_k / (k + 1)`, where `[F(x(t), c)]_k`, the
///   coefficient `k` of the field along the solution, depends only on
///   `x_0..x_k`.
///
/// The tape of `F` is swept once per order (coefficient `k` of every
/// intermediate result from the earlier ones), so that no coefficient is
/// computed twice.
///
/// **Cost**: for order `p`, about `p^2 / 2` interval multiply-adds per
/// product or elementary function of the tape and `p` per sum or product by
/// a constant, plus `O(p * (n + tape))` bookkeeping; no allocation once the
/// workspace has grown to the largest order used.
///
/// **Remainder**: called with `x0` an a-priori enclosure `E` of the solution
/// on `[0, h]`, coefficient `p` encloses `x^(p)(s) / p!` for every `s` in
/// `[0, h]` and every solution staying in `E`, which is the Lagrange
/// remainder term of the expansion at the true initial point.
///
/// The edge rules of [`Taylor`](super::Taylor) apply: a field entirely
/// outside its domain on the box gives empty coefficients, one that may
/// reach a singularity or a kink gives the entire line.
#[derive(Clone, Debug)]
pub struct OdeTaylor {
    tape: Tape,
    n: usize,
    n_consts: usize,
    order: usize,
    /// Series of every slot, `order + 1` coefficients each.
    store: Vec<Interval>,
    /// `coeffs[j * n + i]` is coefficient `j` of state `i`.
    coeffs: Vec<Interval>,
}

impl OdeTaylor {
    /// The system `x' = f(x, c)` with `n` states and `n_consts` constants.
    ///
    /// # Errors
    ///
    /// [`TaylorError::FieldSize`] unless `f.len() == n`, and
    /// [`TaylorError::ProgramInputs`] for a program compiled for more than
    /// `n + n_consts` inputs.
    pub fn new(f: &[Program], n: usize, n_consts: usize) -> Result<OdeTaylor, TaylorError> {
        if f.len() != n {
            return Err(TaylorError::FieldSize { expected: n, got: f.len() });
        }
        let available = n + n_consts;
        if let Some((index, p)) = f.iter().enumerate().find(|(_, p)| p.n_inputs() > available) {
            return Err(TaylorError::ProgramInputs { index, inputs: p.n_inputs(), available });
        }
        let constant: Vec<bool> = (0..available).map(|i| i >= n).collect();
        Ok(OdeTaylor { tape: Tape::new(f, available, &constant), n, n_consts, order: 0, store: Vec::new(), coeffs: Vec::new() })
    }

    /// Number of states.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Encloses the coefficients `x_0..=x_order` for every `x(0)` in `x0`
    /// and every constant vector in `consts`; returns them as
    /// `[j * dim + i]` (coefficient `j` of state `i`), also available through
    /// [`coefficient`](OdeTaylor::coefficient).
    ///
    /// # Errors
    ///
    /// [`TaylorError::OrderTooLarge`] for `order > MAX_ORDER`,
    /// [`TaylorError::BoxSize`] for boxes of the wrong lengths.
    pub fn compute(&mut self, x0: &[Interval], consts: &[Interval], order: usize) -> Result<&[Interval], TaylorError> {
        if order > MAX_ORDER {
            return Err(TaylorError::OrderTooLarge { order });
        }
        for (what, got, expected) in [("the initial box", x0.len(), self.n), ("the constants", consts.len(), self.n_consts)] {
            if got != expected {
                return Err(TaylorError::BoxSize { what, expected, got });
            }
        }
        let (n, stride, tape) = (self.n, order + 1, &self.tape);
        self.order = order;
        self.store.resize(tape.n_slots() * stride, Interval::point(0.0));
        let store = &mut self.store[..tape.n_slots() * stride];
        for (i, &x) in x0.iter().enumerate() {
            store[i * stride] = x;
        }
        for (i, &c) in consts.iter().enumerate() {
            constant_series(&mut store[(n + i) * stride..][..stride], c);
        }
        tape.init_consts(store, stride);
        self.coeffs.clear();
        self.coeffs.extend_from_slice(x0);
        for k in 0..order {
            tape.sweep(store, stride, k);
            for i in 0..n {
                let v = shrink(store[tape.output(i) * stride + k], (k + 1) as f64);
                store[i * stride + k + 1] = v;
                self.coeffs.push(v);
            }
        }
        Ok(&self.coeffs)
    }

    /// Coefficient `j` (of `t^j`) of every state, from the last
    /// [`compute`](OdeTaylor::compute).
    ///
    /// # Panics
    ///
    /// If `j` is above the order of the last computation.
    pub fn coefficient(&self, j: usize) -> &[Interval] {
        assert!(j <= self.order && self.coeffs.len() >= (j + 1) * self.n, "coefficient {j} was not computed");
        &self.coeffs[j * self.n..][..self.n]
    }
}

/// The Taylor coefficients of the solutions of the autonomous system
/// `x' = F(x, c)`: `f[i]` reads `[x (n states) | c]`, `x(0)` ranges over the
/// box `x0` and `c` over the box `consts`; `result[j][i]` encloses
/// coefficient `j` (`x^(j)(0) / j!`) of state `i`, `j = 0..=order`, for
/// every such point. See [`OdeTaylor`] for the recurrence, the cost and the
/// use for remainders; keep an [`OdeTaylor`] to reuse its workspace.
///
/// ```
/// use selftrig_expr::{compile, ode_taylor, Interval};
///
/// // x' = a x: x_j = a^j x0 / j!
/// let f = [compile("a*x", &["x", "a"]).unwrap()];
/// let c = ode_taylor(&f, 1, &[Interval::point(1.0)], &[Interval::point(2.0)], 3);
/// assert!(c[3][0].contains(8.0 / 6.0));
/// ```
///
/// # Panics
///
/// On the errors of [`OdeTaylor::new`] and [`OdeTaylor::compute`]
/// (inconsistent sizes, `order > MAX_ORDER`).
pub fn ode_taylor(f: &[Program], n: usize, x0: &[Interval], consts: &[Interval], order: usize) -> Vec<Vec<Interval>> {
    let mut ode = OdeTaylor::new(f, n, consts.len()).unwrap_or_else(|e| panic!("ode_taylor: {e}"));
    if let Err(e) = ode.compute(x0, consts, order) {
        panic!("ode_taylor: {e}");
    }
    (0..=order).map(|j| ode.coefficient(j).to_vec()).collect()
}
