//! The Dormand–Prince 5(4) integrator with dense output.
//!
//! Own code rather than a crate: the simulator needs (a) integration that stops exactly at
//! sampling instants and disturbance switches, with the stage `k1` recomputed after every jump
//! of the held input, (b) direct access to the dense-output polynomial of each accepted step, so
//! that events and the largest deviation `|x_k - x(t)|` are found on the interpolant with a
//! guarantee (see [`crate::sim::bernstein`]), and (c) no allocation per step. The crates measured for this
//! (`differential-equations` 0.7, `diffsol` 0.19) either locate events early or allocate and
//! build slowly; the method itself is fifty lines.
//!
//! Coefficients, error estimate, step-size controller (with the PI stabilisation of Hairer,
//! Nørsett & Wanner, *Solving ODEs I*, §II.4 and the code `DOPRI5`) and the continuous
//! extension of order 4 are those of Dormand & Prince (1980) as given in `DOPRI5`.

/// Tolerances and limits of the integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerances {
    /// Relative tolerance (per component, on `max(|y_old|, |y_new|)`).
    pub rtol: f64,
    /// Absolute tolerance.
    pub atol: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances { rtol: 1e-10, atol: 1e-12 }
    }
}

const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Step-size controller constants of `DOPRI5`.
const SAFE: f64 = 0.9;
const FAC_MIN: f64 = 0.2; // the step changes by a factor in [FAC_MIN, FAC_MAX] (see `step`)
const FAC_MAX: f64 = 10.0;
const BETA: f64 = 0.04;
const EXPO1: f64 = 0.2 - BETA * 0.75;

/// `facold^BETA` of the PI controller and the error threshold below which the new step-size
/// factor is surely the clamp `1/FAC_MAX`, cached for one `facold` (it stays at its floor
/// `1e-4` while steps are cut short by sampling instants, and the powers are then the bulk of
/// the controller's cost).
#[derive(Debug, Clone, Copy)]
struct PiCache {
    facold: f64,
    facold_beta: f64,
    surely_clamped: f64,
}

impl PiCache {
    const EMPTY: PiCache = PiCache { facold: f64::NAN, facold_beta: f64::NAN, surely_clamped: 0.0 };

    #[inline]
    fn for_facold(self, facold: f64) -> PiCache {
        if self.facold == facold {
            return self;
        }
        let facold_beta = facold.powf(BETA);
        // err^EXPO1 / facold_beta / SAFE < 1/FAC_MAX iff err < (SAFE facold_beta / FAC_MAX)^(1/EXPO1);
        // half of that factor keeps the test far from the boundary (err a factor 50 below it).
        let surely_clamped = (0.5 * SAFE * facold_beta / FAC_MAX).powf(1.0 / EXPO1);
        PiCache { facold, facold_beta, surely_clamped: if surely_clamped.is_finite() { surely_clamped } else { 0.0 } }
    }
}

/// The working storage of one integration: the state, the seven stages and the dense output
/// of the last accepted step. Allocated once per run; stepping does not allocate.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    n: usize,
    tol: Tolerances,
    /// Current time and state.
    pub t: f64,
    pub y: Vec<f64>,
    k: [Vec<f64>; 7],
    ynew: Vec<f64>,
    ytmp: Vec<f64>,
    /// `k[0]` holds `f(t, y)` (false after a jump of the input or a restart).
    k1_valid: bool,
    facold: f64,
    /// `facold^BETA`, and the error below which the step-size factor is surely clamped to
    /// `1/FAC_MAX`, for the `facold` they were computed for (`NaN` when none).
    pi_cache: PiCache,
    /// Dense output of the last accepted step, as monomial coefficients in `theta`:
    /// `y_i(t0 + theta h) = sum_j dense[i][j] theta^j`, `j = 0..=4`.
    dense: Vec<[f64; 5]>,
    /// Start and length of the last accepted step.
    pub step_t0: f64,
    pub step_h: f64,
    /// Number of right-hand-side evaluations.
    pub evaluations: u64,
    /// The size of the last trial step.
    trial_h: f64,
}

/// Result of one attempted step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StepOutcome {
    /// Accepted; the state advanced. Carries the proposed next step.
    Accepted { h_next: f64 },
    /// Rejected; the state is unchanged. Carries the smaller step to retry with.
    Rejected { h_next: f64 },
}

impl Dopri5 {
    /// Storage for a system of dimension `n`.
    pub fn new(n: usize, tol: Tolerances) -> Self {
        let v = || vec![0.0; n];
        Dopri5 {
            n,
            tol,
            t: 0.0,
            y: v(),
            k: [v(), v(), v(), v(), v(), v(), v()],
            ynew: v(),
            ytmp: v(),
            k1_valid: false,
            facold: 1e-4,
            pi_cache: PiCache::EMPTY,
            dense: vec![[0.0; 5]; n],
            step_t0: 0.0,
            step_h: 0.0,
            evaluations: 0,
            trial_h: 0.0,
        }
    }

    /// Dimension of the state.
    pub fn dim(&self) -> usize {
        self.n
    }

    /// Restart at `(t, y)`; the next step evaluates `f` afresh.
    pub fn reset(&mut self, t: f64, y: &[f64]) {
        self.t = t;
        self.y.copy_from_slice(y);
        self.k1_valid = false;
        self.facold = 1e-4;
    }

    /// Forget `f(t, y)`: the right-hand side changed at `t` (new held input, disturbance switch).
    pub fn invalidate(&mut self) {
        self.k1_valid = false;
    }

    fn scale(&self, a: f64, b: f64) -> f64 {
        self.tol.atol + self.tol.rtol * a.abs().max(b.abs())
    }

    /// An initial step size, from Hairer's `HINIT` (order 5). The norms are sums of squares;
    /// when one overflows (a tiny `atol`, a huge derivative) it is taken again scaled by its
    /// largest term ([`Dopri5::scaled_norm`]), so the estimate stays positive and finite
    /// whenever the derivative is finite. The result may still be tiny: the caller's step-size
    /// floor then ends the run; it is 0 when `f(t, y)` is not finite or so large that its
    /// scaled norm overflows (beyond `1e308 (atol + rtol |y|)`).
    pub fn initial_step<F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F, h_max: f64) -> f64 {
        self.ensure_k1(f);
        let n = self.n as f64;
        let (mut dnf, mut dny): (f64, f64) = (0.0, 0.0);
        for i in 0..self.n {
            let sk = self.scale(self.y[i], self.y[i]);
            dnf += (self.k[0][i] / sk).powi(2);
            dny += (self.y[i] / sk).powi(2);
        }
        // |f| and |y| in the scaled norm (not divided by n), without overflow.
        let (nf, ny) =
            if dnf.is_finite() && dny.is_finite() { (dnf.sqrt(), dny.sqrt()) } else { (self.scaled_norm(|s, i| s.k[0][i]), self.scaled_norm(|s, i| s.y[i])) };
        if !nf.is_finite() {
            // f(t, y) is not finite: no step can be taken (the caller's floor ends the run).
            return 0.0;
        }
        let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
            1e-6
        } else if dnf.is_finite() && dny.is_finite() {
            0.01 * (dny / dnf).sqrt()
        } else {
            0.01 * (ny / nf)
        };
        h = h.min(h_max);
        for i in 0..self.n {
            self.ytmp[i] = self.y[i] + h * self.k[0][i];
        }
        f(self.t + h, &self.ytmp, &mut self.k[1]);
        self.evaluations += 1;
        let mut der2: f64 = 0.0;
        for i in 0..self.n {
            let sk = self.scale(self.y[i], self.y[i]);
            der2 += ((self.k[1][i] - self.k[0][i]) / sk).powi(2);
        }
        let der2 = if der2.is_finite() { (der2 / n).sqrt() / h } else { self.scaled_norm(|s, i| s.k[1][i] - s.k[0][i]) / n.sqrt() / h };
        let der12 = der2.abs().max(nf / n.sqrt());
        let h1 = if der12 <= 1e-15 { (h * 1e-3).max(1e-6) } else { (0.01 / der12).powf(0.2) };
        (100.0 * h).min(h1).min(h_max)
    }

    /// `sqrt(sum_i (v_i / sk_i)^2)` without overflow of the squares: scaled by the largest
    /// `|v_i / sk_i|` (infinite or NaN when a term is).
    fn scaled_norm(&self, v: impl Fn(&Self, usize) -> f64) -> f64 {
        let mut m = 0.0f64;
        for i in 0..self.n {
            let q = (v(self, i) / self.scale(self.y[i], self.y[i])).abs();
            if q.is_nan() {
                return q;
            }
            m = m.max(q);
        }
        if m == 0.0 || !m.is_finite() {
            return m;
        }
        let s: f64 = (0..self.n).map(|i| (v(self, i) / self.scale(self.y[i], self.y[i]) / m).powi(2)).sum();
        m * s.sqrt()
    }

    fn ensure_k1<F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F) {
        if !self.k1_valid {
            f(self.t, &self.y, &mut self.k[0]);
            self.evaluations += 1;
            self.k1_valid = true;
        }
    }

    /// Attempt one step of size `h` from the current `(t, y)`. When `land_at` is `Some(t_end)`
    /// and the step reaches it, the new time is set to exactly `t_end`.
    pub fn step<F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F, h: f64, land_at: Option<f64>) -> StepOutcome {
        let err = self.trial(f, h);
        if err <= 1.0 {
            // Lund stabilisation (PI control), as in DOPRI5.
            let cache = self.pi_cache.for_facold(self.facold);
            let fac = if err < cache.surely_clamped {
                // err^EXPO1 / facold^BETA / SAFE is far below 1/FAC_MAX: the clamp's value,
                // without the two powers.
                1.0 / FAC_MAX
            } else {
                (err.powf(EXPO1) / cache.facold_beta / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN)
            };
            self.pi_cache = cache;
            self.facold = err.max(1e-4);
            self.accept(h, land_at);
            StepOutcome::Accepted { h_next: h / fac }
        } else {
            let fac = (err.powf(EXPO1) / SAFE).min(1.0 / FAC_MIN);
            StepOutcome::Rejected { h_next: h / fac }
        }
    }

    /// Take a step of size `h` without error control (used to land on an event time found
    /// inside an accepted step, which is shorter than that step).
    pub fn step_unchecked<F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F, h: f64, t_end: f64) {
        self.trial(f, h);
        self.accept(h, Some(t_end));
    }

    /// Go back to the start of the last accepted step and take, without error control, the
    /// part of it up to `theta` in `(0, 1]` (an event found inside the step), landing at
    /// exactly `t_end`. Shorter than an accepted step, so within its error estimate.
    pub fn redo_to<F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F, theta: f64, t_end: f64) {
        for i in 0..self.n {
            self.y[i] = self.dense[i][0];
        }
        self.t = self.step_t0;
        self.k1_valid = false;
        let h = theta * self.step_h;
        self.step_unchecked(f, h, t_end);
    }

    /// Compute the stages and the new state into `ynew`; return the scaled error norm.
    fn trial<F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F, h: f64) -> f64 {
        self.ensure_k1(f);
        self.trial_h = h;
        // Small systems get loops of a fixed length (unrolled by the compiler; the same
        // operations in the same order).
        match self.n {
            2 => self.trial_sized::<2, F>(f, h),
            3 => self.trial_sized::<3, F>(f, h),
            4 => self.trial_sized::<4, F>(f, h),
            5 => self.trial_sized::<5, F>(f, h),
            6 => self.trial_sized::<6, F>(f, h),
            _ => self.trial_sized::<0, F>(f, h),
        }
    }

    /// [`Dopri5::trial`] for `N` components (`N = 0`: any number), `k1` valid.
    #[inline(always)]
    fn trial_sized<const N: usize, F: FnMut(f64, &[f64], &mut [f64])>(&mut self, f: &mut F, h: f64) -> f64 {
        let n = if N == 0 { self.n } else { N };
        let t = self.t;
        // Every buffer as a slice of exactly n entries: the loops below run without bounds
        // checks.
        let [k0, k1, k2, k3, k4, k5, k6] = &mut self.k;
        let (y, yt, ynew) = (&self.y[..n], &mut self.ytmp[..n], &mut self.ynew[..n]);
        let k0: &[f64] = &k0[..n];
        for i in 0..n {
            yt[i] = y[i] + h * (0.0 + A21 * k0[i]);
        }
        f(t + C2 * h, yt, &mut k1[..n]);
        let k1: &[f64] = &k1[..n];
        for i in 0..n {
            yt[i] = y[i] + h * (0.0 + A31 * k0[i] + A32 * k1[i]);
        }
        f(t + C3 * h, yt, &mut k2[..n]);
        let k2: &[f64] = &k2[..n];
        for i in 0..n {
            yt[i] = y[i] + h * (0.0 + A41 * k0[i] + A42 * k1[i] + A43 * k2[i]);
        }
        f(t + C4 * h, yt, &mut k3[..n]);
        let k3: &[f64] = &k3[..n];
        for i in 0..n {
            yt[i] = y[i] + h * (0.0 + A51 * k0[i] + A52 * k1[i] + A53 * k2[i] + A54 * k3[i]);
        }
        f(t + C5 * h, yt, &mut k4[..n]);
        let k4: &[f64] = &k4[..n];
        for i in 0..n {
            yt[i] = y[i] + h * (0.0 + A61 * k0[i] + A62 * k1[i] + A63 * k2[i] + A64 * k3[i] + A65 * k4[i]);
        }
        f(t + h, yt, &mut k5[..n]);
        let k5: &[f64] = &k5[..n];
        for i in 0..n {
            ynew[i] = y[i] + h * (A71 * k0[i] + A73 * k2[i] + A74 * k3[i] + A75 * k4[i] + A76 * k5[i]);
        }
        f(t + h, ynew, &mut k6[..n]);
        let k6: &[f64] = &k6[..n];
        self.evaluations += 6;
        let mut err = 0.0;
        for i in 0..n {
            let e = h * (E1 * k0[i] + E3 * k2[i] + E4 * k3[i] + E5 * k4[i] + E6 * k5[i] + E7 * k6[i]);
            let sk = self.tol.atol + self.tol.rtol * y[i].abs().max(ynew[i].abs());
            err += (e / sk) * (e / sk);
        }
        let err = (err / n as f64).sqrt();
        if err.is_nan() {
            f64::INFINITY
        } else {
            err
        }
    }

    fn accept(&mut self, h: f64, land_at: Option<f64>) {
        match self.n {
            2 => self.accept_sized::<2>(h, land_at),
            3 => self.accept_sized::<3>(h, land_at),
            4 => self.accept_sized::<4>(h, land_at),
            5 => self.accept_sized::<5>(h, land_at),
            6 => self.accept_sized::<6>(h, land_at),
            _ => self.accept_sized::<0>(h, land_at),
        }
    }

    /// [`Dopri5::accept`] for `N` components (`N = 0`: any number).
    #[inline(always)]
    fn accept_sized<const N: usize>(&mut self, h: f64, land_at: Option<f64>) {
        let n = if N == 0 { self.n } else { N };
        let [k0, _, k2, k3, k4, k5, k6] = &self.k;
        let (k0, k2, k3, k4, k5, k6) = (&k0[..n], &k2[..n], &k3[..n], &k4[..n], &k5[..n], &k6[..n]);
        let (y, ynew, dense) = (&self.y[..n], &self.ynew[..n], &mut self.dense[..n]);
        for i in 0..n {
            // Continuous extension of DOPRI5 (rcont1..rcont5), then converted to monomials:
            // y(theta) = r1 + theta (r2 + (1-theta)(r3 + theta (r4 + (1-theta) r5))).
            let r1 = y[i];
            let ydiff = ynew[i] - r1;
            let bspl = h * k0[i] - ydiff;
            let r2 = ydiff;
            let r3 = bspl;
            let r4 = ydiff - h * k6[i] - bspl;
            let r5 = h * (D1 * k0[i] + D3 * k2[i] + D4 * k3[i] + D5 * k4[i] + D6 * k5[i] + D7 * k6[i]);
            dense[i] = [r1, r2 + r3, -r3 + r4 + r5, -r4 - 2.0 * r5, r5];
        }
        self.step_t0 = self.t;
        self.step_h = h;
        self.t = match land_at {
            Some(te) if self.t + h >= te => te,
            _ => self.t + h,
        };
        std::mem::swap(&mut self.y, &mut self.ynew);
        // First same as last: f(t + h, y_new) is the next step's k1.
        self.k.swap(0, 6);
        self.k1_valid = true;
    }

    /// The points at which the stages 2 to 7 of the last trial step evaluated `f`, with the
    /// values they got (for diagnosing a step-size collapse: meaningful after a rejection).
    pub fn trial_stages(&self) -> Vec<(Vec<f64>, Vec<f64>)> {
        const A: [&[f64]; 6] = [&[A21], &[A31, A32], &[A41, A42, A43], &[A51, A52, A53, A54], &[A61, A62, A63, A64, A65], &[A71, 0.0, A73, A74, A75, A76]];
        let h = self.trial_h;
        A.iter()
            .enumerate()
            .map(|(j, row)| {
                let y = (0..self.n).map(|i| self.y[i] + h * row.iter().enumerate().map(|(l, a)| a * self.k[l][i]).sum::<f64>()).collect();
                (y, self.k[j + 1].clone())
            })
            .collect()
    }

    /// Dense-output coefficients of the last accepted step, component `i`:
    /// `x_i(t0 + theta h) = c[0] + c[1] theta + ... + c[4] theta^4`.
    #[inline]
    pub fn dense_coefficients(&self, i: usize) -> [f64; 5] {
        self.dense[i]
    }

    /// Evaluate the dense output of the last accepted step at `theta` in `[0, 1]` into `out`
    /// (first `out.len()` components).
    pub fn dense_eval(&self, theta: f64, out: &mut [f64]) {
        for (i, o) in out.iter_mut().enumerate() {
            let c = self.dense[i];
            *o = c[0] + theta * (c[1] + theta * (c[2] + theta * (c[3] + theta * c[4])));
        }
    }
}
