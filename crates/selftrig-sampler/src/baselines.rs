//! The self-triggered samplers the paper compares against (Section 6).

use crate::error::{non_negative, positive, SamplerError};

/// Anta & Tabuada 2010, homogeneous scaling: for a system homogeneous of degree `alpha`
/// (made homogeneous with one extra variable fixed at 1),
///
/// ```text
/// h(x_k) = tau_star (1 + |x_k|^2)^(-alpha/2),
/// ```
///
/// with `tau_star` the event time on the unit sphere of the homogenised system.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Homogeneous {
    tau_star: f64,
    alpha: f64,
}

impl Homogeneous {
    /// `tau_star > 0` and `alpha >= 0`, both finite.
    ///
    /// # Errors
    ///
    /// Naming `"tau_star"` or `"alpha"`.
    pub fn new(tau_star: f64, alpha: f64) -> Result<Self, SamplerError> {
        positive("tau_star", tau_star)?;
        non_negative("alpha", alpha)?;
        Ok(Self { tau_star, alpha })
    }

    /// `tau_star (1 + r^2)^(-alpha/2)`, `r = |x_k|`.
    #[inline]
    pub fn interval(&self, r: f64) -> f64 {
        crate::formula::homogeneous(self.tau_star, -0.5 * self.alpha, r)
    }

    /// `tau_star`.
    pub fn tau_star(&self) -> f64 {
        self.tau_star
    }

    /// `alpha`.
    pub fn alpha(&self) -> f64 {
        self.alpha
    }
}

/// A sampler of the family of Tiberi & Johansson 2013 ("A simple self-triggered sampler for
/// perturbed nonlinear systems"). **The formula is a reconstruction** (the cited paper's exact
/// formula could not be checked): from the Gronwall bound
/// `|x_k - x(t)| <= (|f_n(x_k, kappa(x_k))| + W)(e^{L (t - t_k)} - 1)/L`, which keeps
/// `|x_k - x| <= c |x|` as long as `|x_k - x| <= c |x_k| / (1 + c)`:
///
/// ```text
/// h(x_k) = (1/L) ln(1 + L c |x_k| / ((1 + c)(|f_n(x_k, kappa(x_k))| + W))),
/// ```
///
/// with `L` a Lipschitz constant of the field in `x`, `W` a bound on the disturbance and the
/// model error, `f_n` the nominal vector field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IssGronwall {
    l: f64,
    c: f64,
    w: f64,
}

impl IssGronwall {
    /// `l > 0`, `c > 0`, `w >= 0`, all finite.
    ///
    /// # Errors
    ///
    /// Naming `"L"`, `"c"` or `"W"`.
    pub fn new(l: f64, c: f64, w: f64) -> Result<Self, SamplerError> {
        positive("L", l)?;
        positive("c", c)?;
        non_negative("W", w)?;
        Ok(Self { l, c, w })
    }

    /// The interval for `r = |x_k|` and `fn_norm = |f_n(x_k, kappa(x_k))|`; infinite when
    /// `fn_norm + W = 0` (an equilibrium of an exact model: the caller caps it).
    #[inline]
    pub fn interval(&self, r: f64, fn_norm: f64) -> f64 {
        if (1.0 + self.c) * (fn_norm + self.w) == 0.0 {
            return f64::INFINITY;
        }
        crate::formula::iss_gronwall([self.l, self.c, self.w], r.abs(), fn_norm)
    }

    /// `(L, c, W)`.
    pub fn constants(&self) -> (f64, f64, f64) {
        (self.l, self.c, self.w)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn homogeneous_by_hand() {
        let h = Homogeneous::new(0.0051, 2.0).unwrap();
        // r = 0: tau_star; r = 1: tau_star / 2 (alpha = 2); r = 3: tau_star / 10.
        assert_eq!(h.interval(0.0), 0.0051);
        assert!((h.interval(1.0) - 0.00255).abs() < 1e-18);
        assert!((h.interval(3.0) - 0.00051).abs() < 1e-18);
        // alpha = 1, r = sqrt(3): tau_star / 2.
        let h1 = Homogeneous::new(2.0, 1.0).unwrap();
        assert!((h1.interval(3f64.sqrt()) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn iss_gronwall_by_hand() {
        let s = IssGronwall::new(5.0, 0.079, 90.0).unwrap();
        // (1/5) ln(1 + 5 * 0.079 * 1 / (1.079 * (3 + 90))) = ln(1 + 0.395/100.347)/5.
        let want = (1.0f64 + 0.395 / (1.079 * 93.0)).ln() / 5.0;
        assert!((s.interval(1.0, 3.0) - want).abs() < 1e-16);
        assert!(IssGronwall::new(5.0, 0.079, 0.0).unwrap().interval(1.0, 0.0).is_infinite());
    }

    #[test]
    fn bad_parameters() {
        assert_eq!(Homogeneous::new(0.0, 2.0).unwrap_err().name(), "tau_star");
        assert_eq!(Homogeneous::new(1.0, -1.0).unwrap_err().name(), "alpha");
        assert_eq!(Homogeneous::new(f64::NAN, 1.0).unwrap_err().name(), "tau_star");
        assert_eq!(IssGronwall::new(-1.0, 0.1, 0.0).unwrap_err().name(), "L");
        assert_eq!(IssGronwall::new(1.0, 0.0, 0.0).unwrap_err().name(), "c");
        assert_eq!(IssGronwall::new(1.0, 0.1, f64::INFINITY).unwrap_err().name(), "W");
    }
}
