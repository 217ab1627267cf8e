//! The network a certificate is proved against: the scenario's `[network]` as the simulator
//! runs it (delays, losses, the quantizer, the sampler's site, the timeout and the input
//! before the first packet), with the delay and loss bounds of the options.
//!
//! # The hold a sample stays in force
//!
//! The sample `x_k` taken at `t_k` travels as `q(x_k)` and its input `kappa(q(x_k))` is in
//! force from its arrival `t_k + d_k` (`d_k <= D`) until the next packet that arrives. With at
//! most `M` consecutive losses, that is at most `t_k + G + M g + D` with
//!
//! - the sensor-side sampler: `G = h(q(x_k))` and `g = h_sup`, the hold's upper bound over the
//!   region (the sensor computes each interval itself, lost packets or not);
//! - the controller-side sampler: the controller computes `h` at the arrival and requests the
//!   next sample back over the network, so the next sample comes at
//!   `max(t_k + h, t_k + d_k + d_req) <= t_k + max(h, 2D)`, or at `t_k + timeout` when the
//!   packet or the request is lost or late: `G = max(h, 2D)` (and `timeout` when losses are
//!   possible), `g = timeout`.
//!
//! Until the arrival the input is that of the packet applied before: since the claim held for
//! it at `t_k`, its sample lies within the claim's limit of `x_k`, or it is the network's
//! initial input (the first sample of a run). The claim is proved over `[0, G + M g + D]` in
//! two phases (see [`super::judge`]): on `[0, D]` with the hull of both inputs, then with
//! `kappa(q(x_k))`. This needs every packet to arrive before the next sample: `D <= h` over
//! the box (sensor), `D <= timeout` (controller).
//!
//! # The quantizer
//!
//! The controller and the sampler see `q(x_k)`, and the deviation is measured from it, as in
//! the simulator. For a box `X` of `x_k`, `q(x_k) - x_k` lies in the quantizer's cell
//! ([`ProvedNetwork::cell`]): `[-step/2, step/2]` per component (uniform), `x_k [-d, d]`
//! (logarithmic, sector form with `d = (1 - rho)/(1 + rho)`), each widened by
//! [`CELL_SLACK`] for the rounding of the simulator's own `q`.

use selftrig_expr::Interval;
use serde::Serialize;

use super::claim::Claim;
use super::field::{norm, Field};
use super::{CertifyError, CertifyOptions};
use crate::scenario::Problem;
use crate::sim::network::{Quantizer, SamplerSite};

/// Largest number of consecutive losses `certify --losses` accepts (as the sampler crate's
/// `delay::MAX_LOSSES`).
pub const MAX_LOSSES: u32 = selftrig_sampler::delay::MAX_LOSSES;

/// The relative widening of a quantizer's cell for the rounding of `q` in floating point.
pub const CELL_SLACK: f64 = 1e-9;

/// The quantizer of the model, as in the scenario (fields in the order of the JSON).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum QuantizerModel {
    /// `q(v) = step round(v / step)`.
    Uniform {
        /// The step.
        step: f64,
    },
    /// Levels `rho^i`, the sector `|q(v) - v| <= d |v|`.
    Logarithmic {
        /// The ratio `rho`.
        ratio: f64,
    },
}

/// The network bounds and features a certificate is proved against (fields in the order of
/// the JSON).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ProvedNetwork {
    /// `D` \[s\].
    pub delay: f64,
    /// `M`.
    pub losses: u32,
    /// The quantizer of the sampled state.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantizer: Option<QuantizerModel>,
    /// Where the next instant is computed: `sensor` or `controller`.
    pub sampler: &'static str,
    /// The controller-side sampler's timeout \[s\].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub timeout: Option<f64>,
    /// The input before the first packet arrives (zero when the file gives none); in force
    /// only under a delay.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_input: Option<Vec<f64>>,
}

impl ProvedNetwork {
    /// The model of `problem`'s `[network]` with `o`'s bounds (each defaulting to the
    /// network's); `None` for the loop without a network or with one that changes nothing
    /// (no delay, loss or quantizer).
    pub(crate) fn of(problem: &Problem, o: &CertifyOptions) -> Result<Option<ProvedNetwork>, CertifyError> {
        let net = problem.network.as_ref();
        let delay = o.delay.unwrap_or_else(|| net.map_or(0.0, |n| n.delay_bound()));
        if !(delay.is_finite() && delay >= 0.0) {
            return Err(CertifyError::Delay(delay));
        }
        let losses = match (o.losses, net.map(|n| n.max_consecutive())) {
            (Some(m), _) => m,
            (None, None) => 0,
            (None, Some(Some(m))) => m,
            (None, Some(None)) => return Err(CertifyError::UnboundedLosses),
        };
        if losses > MAX_LOSSES {
            return Err(CertifyError::Losses { losses, limit: MAX_LOSSES });
        }
        let quantizer = net.and_then(|n| n.quantizer).map(|q| match q {
            Quantizer::Uniform { step } => QuantizerModel::Uniform { step },
            Quantizer::Logarithmic { ratio } => QuantizerModel::Logarithmic { ratio },
        });
        let controller = net.is_some_and(|n| n.sampler == SamplerSite::Controller);
        let timeout = net.and_then(|n| n.timeout);
        let model = ProvedNetwork {
            delay,
            losses,
            quantizer,
            sampler: if controller { "controller" } else { "sensor" },
            timeout,
            initial_input: net.and_then(|n| n.initial_input.clone()),
        };
        model.check()?;
        let plain = delay == 0.0 && losses == 0 && quantizer.is_none();
        Ok((!plain).then_some(model))
    }

    /// The controller-side sampler's timeout against the bounds.
    fn check(&self) -> Result<(), CertifyError> {
        if !self.at_controller() {
            return Ok(());
        }
        match self.timeout {
            None if self.losses > 0 => {
                Err(CertifyError::Timeout("`network.timeout` is needed with losses: the sensor samples again only when it expires".into()))
            }
            Some(t) if t < self.delay => Err(CertifyError::Timeout(format!(
                "`network.timeout` = {t} s is below the delay bound {} s: a sample may then be taken before the previous \
                 packet arrives, which the proof does not model",
                self.delay
            ))),
            _ => Ok(()),
        }
    }

    /// Whether the next instant is computed at the controller.
    pub fn at_controller(&self) -> bool {
        self.sampler == "controller"
    }

    /// The longest time after `t_k` the input of `x_k` may stay in force (rounded up): `h`
    /// the hold's upper bound over the box, `h_sup` over the region (see the module docs).
    pub(crate) fn extent(&self, h: f64, h_sup: f64) -> f64 {
        let pt = Interval::point;
        let (d, m) = (pt(self.delay), pt(f64::from(self.losses)));
        let lossy = self.losses > 0;
        let timeout = self.timeout.unwrap_or(f64::INFINITY);
        let (first, then) = if self.at_controller() {
            let first = h.max((pt(2.0) * d).hi).max(if lossy { timeout } else { 0.0 });
            (first, timeout)
        } else {
            (h, h_sup)
        };
        let then = if lossy { (m * pt(then)).hi } else { 0.0 };
        (pt(first) + pt(then) + d).hi
    }

    /// Whether every packet of a sample whose hold is at least `h_lo` arrives before the next
    /// sample.
    pub(crate) fn in_order(&self, h_lo: f64) -> bool {
        self.delay == 0.0 || self.at_controller() || self.delay <= h_lo
    }

    /// The box of `q(x_k) - x_k` over the box `x` of `x_k` (`None` without a quantizer).
    pub(crate) fn cell(&self, x: &[Interval]) -> Option<Vec<Interval>> {
        let widen = |v: f64| v * (1.0 + CELL_SLACK) + f64::MIN_POSITIVE;
        Some(match self.quantizer? {
            QuantizerModel::Uniform { step } => {
                let a = widen(0.5 * step);
                vec![Interval::new(-a, a); x.len()]
            }
            QuantizerModel::Logarithmic { ratio } => {
                let d = widen((1.0 - ratio) / (1.0 + ratio));
                x.iter().map(|v| Interval::new(-d, d) * Interval::point(v.mag())).collect()
            }
        })
    }

    /// The input in force before the packet of `x_k` (box `x`) arrives, with `u` the box of
    /// `kappa(q(x_k))`: the hull of `u`, of the input of an earlier sample within the claim's
    /// limit of `x_k` (`kappa(x + [-rho, rho]^n)`, `rho` the limit or `c max |x_k|`), and of
    /// the initial input.
    /// `Err` when `kappa` is not defined on the stale box.
    pub(crate) fn stale_input(&self, field: &Field, claim: Claim, x: &[Interval], u: &[Interval]) -> Result<Vec<Interval>, String> {
        let rho = match claim {
            Claim::Deviation { limit } => Interval::point(limit),
            Claim::Relative { c } => Interval::point(c) * Interval::point(norm(x).hi),
        };
        let stale: Vec<Interval> = x.iter().map(|v| *v + Interval::new(-rho.hi, rho.hi)).collect();
        if let Some(why) = field.control_undefined(&stale) {
            return Err(format!("{why} (an earlier sample within the claim of x_k)"));
        }
        let zero = vec![0.0; u.len()];
        let first = self.initial_input.as_deref().unwrap_or(&zero);
        Ok(field.control(&stale).iter().zip(u).zip(first).map(|((a, b), c)| a.hull(*b).hull(Interval::point(*c))).collect())
    }

    /// The model, in words.
    pub fn describe(&self) -> String {
        let mut parts = vec![if self.delay > 0.0 { format!("delays up to {} s", self.delay) } else { "no delay".into() }];
        if self.losses > 0 {
            parts.push(format!("at most {} consecutive losses", self.losses));
        }
        if let Some(q) = self.quantizer {
            parts.push(match q {
                QuantizerModel::Uniform { step } => format!("the uniform quantizer of step {step}"),
                QuantizerModel::Logarithmic { ratio } => format!("the logarithmic quantizer of ratio {ratio}"),
            });
        }
        parts.push(format!("the sampler at the {}", self.sampler));
        if let Some(t) = self.timeout {
            parts.push(format!("timeout {t} s"));
        }
        if self.delay > 0.0 {
            let u = self.initial_input.as_ref().map_or_else(|| "zero".to_string(), |u| format!("{u:?}"));
            parts.push(format!("the initial input {u} until the first packet"));
        }
        format!("network: {}", parts.join(", "))
    }
}
