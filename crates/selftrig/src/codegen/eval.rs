//! The plan evaluated as the generated code computes it, in `f64` or `f32`: the `f64`
//! instance is checked against the library (tests), the `f32` one measures what
//! `--precision single` costs.

use std::ops::{Add, Div, Mul, Neg, Sub};

use selftrig_expr::{Func, Linear, Operand, Step};

use super::plan::{Nu, Plan, RuleValue, Sampler};

/// The arithmetic of a precision: the expression functions as the platform's `<math.h>`
/// (Rust's `f64`/`f32` methods), the sampler's `log1p` and `pow` as `libm`.
pub trait Real: Copy + PartialOrd + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self> {
    /// A constant of the plan, rounded to this precision (to nearest).
    fn of(v: f64) -> Self;
    /// `v` rounded down (the largest value of this precision at most `v`).
    fn down(v: f64) -> Self;
    /// `v` rounded up.
    fn up(v: f64) -> Self;
    /// Back to `f64` (exact).
    fn wide(self) -> f64;
    /// A function of one argument.
    fn call1(f: Func, x: Self) -> Self;
    /// A function of two.
    fn call2(f: Func, a: Self, b: Self) -> Self;
    /// `log1p`.
    fn log1p(self) -> Self;
    /// `pow`, as the sampler calls it (`libm`).
    fn pow(self, e: Self) -> Self;
    /// `pow`, as an expression calls it (the platform's).
    fn powf(self, e: Self) -> Self;
}

impl Real for f64 {
    fn of(v: f64) -> f64 {
        v
    }
    fn down(v: f64) -> f64 {
        v
    }
    fn up(v: f64) -> f64 {
        v
    }
    fn wide(self) -> f64 {
        self
    }
    fn call1(f: Func, x: f64) -> f64 {
        f.point1(x)
    }
    fn call2(f: Func, a: f64, b: f64) -> f64 {
        f.point2(a, b)
    }
    fn log1p(self) -> f64 {
        libm::log1p(self)
    }
    fn pow(self, e: f64) -> f64 {
        libm::pow(self, e)
    }
    fn powf(self, e: f64) -> f64 {
        f64::powf(self, e)
    }
}

impl Real for f32 {
    fn of(v: f64) -> f32 {
        v as f32
    }
    fn down(v: f64) -> f32 {
        f32_down(v)
    }
    fn up(v: f64) -> f32 {
        -f32_down(-v)
    }
    fn wide(self) -> f64 {
        f64::from(self)
    }
    fn call1(f: Func, x: f32) -> f32 {
        match f {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Tan => x.tan(),
            Func::Asin => x.asin(),
            Func::Acos => x.acos(),
            Func::Atan => x.atan(),
            Func::Sinh => x.sinh(),
            Func::Cosh => x.cosh(),
            Func::Tanh => x.tanh(),
            Func::Exp => x.exp(),
            Func::Ln => x.ln(),
            Func::Log10 => x.log10(),
            Func::Sqrt => x.sqrt(),
            Func::Abs => x.abs(),
            Func::Sign if x > 0.0 => 1.0,
            Func::Sign if x < 0.0 => -1.0,
            Func::Sign => x,
            Func::Min | Func::Max | Func::Atan2 => f32::NAN,
        }
    }
    fn call2(f: Func, a: f32, b: f32) -> f32 {
        match f {
            Func::Min => a.min(b),
            Func::Max => a.max(b),
            Func::Atan2 => a.atan2(b),
            _ => f32::NAN,
        }
    }
    fn log1p(self) -> f32 {
        libm::log1pf(self)
    }
    fn pow(self, e: f32) -> f32 {
        libm::powf(self, e)
    }
    fn powf(self, e: f32) -> f32 {
        f32::powf(self, e)
    }
}

/// The largest `f32` at most `v` (`v` itself when it is one).
pub fn f32_down(v: f64) -> f32 {
    let f = v as f32;
    if f64::from(f) > v {
        f.next_down()
    } else {
        f
    }
}

/// A box of a region table in precision `T`, shrunk so that a point inside it in `T` is
/// inside the box as written, and its `tau_lo` rounded down: a lookup in `T` never claims
/// more than the table proved.
pub fn shrunk_box<T: Real>(lo: &[f64], hi: &[f64], tau: f64) -> (Vec<T>, Vec<T>, T) {
    (lo.iter().map(|&v| T::up(v)).collect(), hi.iter().map(|&v| T::down(v)).collect(), T::down(tau))
}

/// A program at `x` in precision `T`.
pub fn linear<T: Real>(l: &Linear, x: &[T]) -> T {
    let mut v: Vec<T> = Vec::with_capacity(l.steps.len());
    let get = |v: &[T], o: Operand| match o {
        Operand::Input(i) => x[i],
        Operand::Const(c) => T::of(c),
        Operand::Step(j) => v[j],
    };
    for s in &l.steps {
        let (a, b) = operands(s);
        let r = step(s, get(&v, a), b.map_or(T::of(0.0), |b| get(&v, b)));
        v.push(r);
    }
    get(&v, l.result)
}

/// The operands of a step (the second for binary steps).
pub fn operands(s: &Step) -> (Operand, Option<Operand>) {
    match *s {
        Step::Add(a, b) | Step::Sub(a, b) | Step::Mul(a, b) | Step::Div(a, b) | Step::Pow(a, b) | Step::Call2(_, a, b) => (a, Some(b)),
        Step::Neg(a) | Step::Call(_, a) => (a, None),
    }
}

/// One step on the values `a` and `b` of its operands (`b` unused by unary steps).
pub fn step<T: Real>(s: &Step, a: T, b: T) -> T {
    match *s {
        Step::Add(..) => a + b,
        Step::Sub(..) => a - b,
        Step::Mul(..) => a * b,
        Step::Div(..) => a / b,
        Step::Neg(_) => -a,
        Step::Pow(..) => a.powf(b),
        Step::Call(f, _) => T::call1(f, a),
        Step::Call2(f, ..) => T::call2(f, a, b),
    }
}

/// `sqrt(x_0^2 + x_1^2 + ...)`, summed in state order (from `-0`, which adds exactly, as
/// Rust's `sum`).
pub fn norm<T: Real>(x: &[T]) -> T {
    let s = x.iter().fold(T::of(-0.0), |s, &v| s + v * v);
    T::call1(Func::Sqrt, s)
}

/// `kappa(x)`.
pub fn control<T: Real>(p: &Plan, x: &[T]) -> Vec<T> {
    p.control.iter().map(|k| linear(k, x)).collect()
}

/// The interval after the sample `x` (`None` without a sampler); NaN where the library
/// refuses the coefficients.
pub fn interval<T: Real>(p: &Plan, x: &[T]) -> Option<T> {
    let r = norm(x);
    let (zero, one) = (T::of(0.0), T::of(1.0));
    Some(match p.sampler.as_ref()? {
        Sampler::Periodic(h) => T::of(*h),
        Sampler::Universal { nu, inv_nu1 } => (T::of(nu[0]) / (T::of(nu[2]) * T::call1(Func::Abs, r) + T::of(nu[3]))).log1p() * T::of(*inv_nu1),
        Sampler::Lebesgue { m1, offset, delta, inv_l } => {
            let den = T::of(*m1) * T::call1(Func::Abs, r) + T::of(*offset);
            if den == zero {
                T::of(f64::INFINITY)
            } else {
                (T::of(*delta) / den).log1p() * T::of(*inv_l)
            }
        }
        Sampler::Homogeneous { tau_star, exponent } => T::of(*tau_star) * (one + r * r).pow(T::of(*exponent)),
        Sampler::Functional(nu) => {
            let v = nu.each_ref().map(|f| nu_at(f, r));
            // The checks of `functional_interval`: NaN fails every comparison.
            let ok = v[0] > zero && v[1] > zero && v[2] >= zero && v[3] >= zero && finite(&v) && v[2] + v[3] > zero;
            if ok {
                (v[0] / (v[2] + v[3])).log1p() * (one / v[1])
            } else {
                T::of(f64::NAN)
            }
        }
        Sampler::Region { boxes, fallback } => region(boxes, fallback, x, r),
    })
}

fn finite<T: Real>(v: &[T]) -> bool {
    v.iter().all(|x| x.wide().is_finite())
}

fn nu_at<T: Real>(f: &Nu, r: T) -> T {
    match f {
        Nu::Expr(l) => linear(l, &[r]),
        Nu::Table(k, v) => table(k, v, r),
    }
}

/// `NuTable::at`: the first knot at or after `r`, linear between knots, constant beyond.
pub fn table<T: Real>(k: &[f64], v: &[f64], r: T) -> T {
    let (k, v): (Vec<T>, Vec<T>) = (k.iter().map(|&a| T::of(a)).collect(), v.iter().map(|&a| T::of(a)).collect());
    let j = k.partition_point(|&a| a < r);
    if j == 0 {
        v[0]
    } else if j == k.len() {
        v[k.len() - 1]
    } else if k[j] == r {
        v[j]
    } else {
        v[j - 1] + (v[j] - v[j - 1]) * ((r - k[j - 1]) / (k[j] - k[j - 1]))
    }
}

fn region<T: Real>(boxes: &[(Vec<f64>, Vec<f64>, f64)], fallback: &Linear, x: &[T], r: T) -> T {
    let mut best: Option<T> = None;
    for (lo, hi, tau) in boxes {
        let (lo, hi, tau) = shrunk_box::<T>(lo, hi, *tau);
        let inside = x.iter().enumerate().all(|(a, &xa)| lo[a] <= xa && xa <= hi[a]);
        if inside && best.is_none_or(|b| tau > b) {
            best = Some(tau);
        }
    }
    best.unwrap_or_else(|| linear(fallback, &[r]))
}

/// `g(x, x_k)` (`None` without a rule).
pub fn rule_value<T: Real>(p: &Plan, x: &[T], xk: &[T]) -> Option<T> {
    let rule = p.rule.as_ref()?;
    let sq = |v: T| v * v;
    let e2 = xk.iter().zip(x).fold(T::of(-0.0), |s, (&a, &b)| s + sq(a - b));
    let x2 = x.iter().fold(T::of(-0.0), |s, &v| s + sq(v));
    Some(match &rule.g {
        RuleValue::Relative { c } if *c > 1.0 => e2 * T::of((1.0 / c) * (1.0 / c)) - x2,
        RuleValue::Relative { c } => e2 - T::of(c * c) * x2,
        RuleValue::Lebesgue { delta } if *delta > 1.0 => e2 * T::of((1.0 / delta) * (1.0 / delta)) - T::of(1.0),
        RuleValue::Lebesgue { delta } => e2 - T::of(delta * delta),
        RuleValue::Custom(l) => linear(l, &[x, xk].concat()),
        RuleValue::Quadratic(s) => quadratic(s, x, xk),
    })
}

/// `Quadratic::value`: rows `sum_j S_ij z_j` (from `0`), then `g += z_i row_i` (from `0`).
fn quadratic<T: Real>(s: &[f64], x: &[T], xk: &[T]) -> T {
    let n = x.len();
    let z = |i: usize| if i < n { x[i] } else { xk[i - n] };
    let mut g = T::of(0.0);
    for i in 0..2 * n {
        let row = (0..2 * n).fold(T::of(-0.0), |a, j| a + T::of(s[i * 2 * n + j]) * z(j));
        g = g + z(i) * row;
    }
    g
}
