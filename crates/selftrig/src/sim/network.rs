//! The network between the sensor and the controller (`[network]` of a scenario): the delay
//! model, packet dropout, the quantizer of the sampled state, where the next sampling instant
//! is computed, and the per-run link ([`Link`]): its seeded generator and the queue of
//! packets in flight, ordered by arrival.
//!
//! A packet is sent at every sampling instant `t_k`; it carries the quantized sample
//! `q(x_k)` and the input `u_k = kappa(q(x_k))` and is applied at its arrival
//! `a_k = t_k + d_k`, unless it is lost or a newer packet was applied before it arrived (it is
//! then stale and discarded). Until the first arrival the plant runs with
//! [`NetworkModel::initial_input`] (zero when not given).
//!
//! Random draws, per transmission and in this order: the delay (a `{ min, max }` delay only),
//! then the loss (a dropout probability only); a request of the controller-side sampler draws
//! the same way after the packet it answers. The generator of a run is SplitMix64 seeded from
//! `(seed, job number)` ([`NetworkModel::rng`]): a run's losses and delays do not depend on the
//! thread count, the shard or a resume.

use crate::seeded::SplitMix64;
use selftrig_expr::{Interval, Program};
use std::collections::VecDeque;

/// The transmission delay `d_k` of a packet sent at `t_k`.
#[derive(Debug, Clone)]
pub enum Delay {
    /// `d_k = d` for every packet.
    Constant(f64),
    /// `d_k` uniform in `[min, max]`, drawn per transmission.
    Uniform {
        /// Smallest delay [s].
        min: f64,
        /// Largest delay [s].
        max: f64,
    },
    /// `d_k = d(t_k)`, an expression of the transmission time `t`.
    Profile {
        /// The expression as written.
        expression: String,
        /// It compiled over the one variable `t`.
        program: Program,
        /// An upper bound of `d(t)` over `[0, T]` (interval evaluation, [`profile_range`]).
        bound: f64,
    },
}

impl Delay {
    /// The largest delay any packet can have.
    pub fn bound(&self) -> f64 {
        match self {
            Delay::Constant(d) => *d,
            Delay::Uniform { max, .. } => *max,
            Delay::Profile { bound, .. } => *bound,
        }
    }

    /// The delay of a packet sent at `t` (a profile's value clamped into `[0, bound]`, which
    /// its interval enclosure guarantees up to rounding).
    fn draw(&self, t: f64, rng: &mut SplitMix64) -> f64 {
        match self {
            Delay::Constant(d) => *d,
            Delay::Uniform { min, max } => min + (max - min) * rng.uniform(),
            Delay::Profile { program, bound, .. } => {
                let d = program.eval(&[t]);
                if d >= 0.0 {
                    d.min(*bound)
                } else {
                    0.0
                }
            }
        }
    }
}

/// Pieces of `[0, T]` a profile's range is enclosed on.
pub const PROFILE_PIECES: usize = 256;

/// How many times a piece of [`PROFILE_PIECES`] whose enclosure reaches below 0 is halved, at
/// most, to decide whether the profile is non-negative there.
pub const PROFILE_HALVINGS: u32 = 30;

/// The most interval evaluations spent halving pieces, over the whole horizon.
pub const PROFILE_BUDGET: usize = 1 << 16;

/// An enclosure of a delay profile over `[0, T]` ([`profile_enclosure`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileEnclosure {
    /// A lower bound of `d(t)` over `[0, T]`: `>= 0` proves the profile non-negative there.
    pub lo: f64,
    /// An upper bound of `d(t)` over `[0, T]`; infinite or NaN when the expression is
    /// unbounded (or undefined) there.
    pub hi: f64,
    /// A point `(t, d(t))` of `[0, T]` where the profile is negative (proved by the interval
    /// evaluation at the point; `d(t)` as the simulator computes it), when one was met.
    pub negative_at: Option<(f64, f64)>,
}

/// An enclosure of the values of `program` (a function of `t`) over `[0, horizon]`: the hull
/// of its interval evaluations on [`PROFILE_PIECES`] equal pieces (the pieces tighten what one
/// evaluation over the whole horizon would overestimate). A piece whose enclosure reaches
/// below 0 is halved ([`PROFILE_HALVINGS`] times at most, within [`PROFILE_BUDGET`]
/// evaluations in all) until every part of it is proved non-negative, or a point of it is
/// proved negative ([`ProfileEnclosure::negative_at`]), or the halvings run out (its
/// enclosure then stays in the hull: `lo < 0`). The pieces of a profile proved non-negative
/// at once are not halved, so its enclosure is that of the equal pieces.
pub fn profile_enclosure(program: &Program, horizon: f64) -> ProfileEnclosure {
    let unbounded = ProfileEnclosure { lo: f64::NAN, hi: f64::NAN, negative_at: None };
    let eval = |a: f64, b: f64| program.eval_interval(&[Interval::new(a, b)]);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut budget = PROFILE_BUDGET;
    let mut negative_at = None;
    for i in 0..PROFILE_PIECES {
        let a = horizon * i as f64 / PROFILE_PIECES as f64;
        let b = if i + 1 == PROFILE_PIECES { horizon } else { horizon * (i + 1) as f64 / PROFILE_PIECES as f64 };
        let v = eval(a, b);
        if v.lo.is_nan() || v.hi.is_nan() {
            return unbounded;
        }
        if v.lo >= 0.0 || negative_at.is_some() || !v.hi.is_finite() {
            lo = lo.min(v.lo);
            hi = hi.max(v.hi);
            continue;
        }
        // Halve [a, b], depth first in the order of t: the parts proved non-negative, and
        // those left undecided, enter the hull.
        let mut stack = vec![(a, b, v, 0u32)];
        while let Some((a, b, v, depth)) = stack.pop() {
            let m = a + (b - a) / 2.0;
            let split = v.lo < 0.0 && negative_at.is_none() && depth < PROFILE_HALVINGS && budget >= 3 && a < m && m < b;
            if !split {
                lo = lo.min(v.lo);
                hi = hi.max(v.hi);
                continue;
            }
            budget -= 3;
            let at = eval(m, m);
            if at.hi < 0.0 {
                negative_at = Some((m, program.eval(&[m])));
            }
            let (left, right) = (eval(a, m), eval(m, b));
            if left.lo.is_nan() || left.hi.is_nan() || right.lo.is_nan() || right.hi.is_nan() {
                return unbounded;
            }
            stack.push((m, b, right, depth + 1));
            stack.push((a, m, left, depth + 1));
        }
    }
    ProfileEnclosure { lo, hi, negative_at }
}

/// `(lo, hi)` of [`profile_enclosure`].
pub fn profile_range(program: &Program, horizon: f64) -> (f64, f64) {
    let e = profile_enclosure(program, horizon);
    (e.lo, e.hi)
}

/// Packet dropout: a seeded Bernoulli loss with probability `p`, and at most
/// `max_consecutive` losses in a row (the next packet is then delivered). With only
/// `max_consecutive = m` the pattern is the worst case: `m` lost, one delivered, repeated
/// (from the packet at `t = 0`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Dropout {
    /// Loss probability in `[0, 1)`.
    pub p: Option<f64>,
    /// The most losses in a row.
    pub max_consecutive: Option<u32>,
}

impl Dropout {
    /// Whether the next packet is lost; `run` counts the losses in a row so far.
    fn lost(&self, rng: &mut SplitMix64, run: &mut u32) -> bool {
        let lost = match (self.p, self.max_consecutive) {
            (None, None) => false,
            (None, Some(m)) => *run < m,
            // The draw is taken even when the cap forces a delivery, so that the stream of
            // draws does not depend on the cap.
            (Some(p), cap) => {
                let l = rng.uniform() < p;
                l && match cap {
                    Some(m) => *run < m,
                    None => true,
                }
            }
        };
        *run = if lost { *run + 1 } else { 0 };
        lost
    }

    /// Whether any packet can be lost.
    pub fn may_lose(&self) -> bool {
        self.p.is_some_and(|p| p > 0.0) || self.max_consecutive.is_some_and(|m| m > 0) && self.p.is_none()
    }
}

/// The quantizer of the sampled state, per component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Quantizer {
    /// `q(v) = step * round(v / step)`: `|q(v) - v| <= step / 2`.
    Uniform {
        /// The step `q > 0`.
        step: f64,
    },
    /// The logarithmic quantizer of Elia & Mitter (2001) in the sector form of Fu & Xie
    /// (2005): levels `±rho^i` (`i` an integer), `q(0) = 0`, and for `v > 0`
    /// `q(v) = rho^i` when `rho^i / (1 + delta) < v <= rho^i / (1 - delta)`,
    /// `delta = (1 - rho) / (1 + rho)`; `q(-v) = -q(v)`. Then `|q(v) - v| <= delta |v|`.
    Logarithmic {
        /// The ratio `rho` in `(0, 1)` of successive levels.
        ratio: f64,
    },
}

impl Quantizer {
    /// `delta_q`, the sector bound `|q(v) - v| <= delta_q |v|` of the logarithmic quantizer
    /// (`None` for the uniform one, whose error is bounded by `step / 2` instead).
    pub fn sector(&self) -> Option<f64> {
        match self {
            Quantizer::Uniform { .. } => None,
            Quantizer::Logarithmic { ratio } => Some((1.0 - ratio) / (1.0 + ratio)),
        }
    }

    /// `q(v)` (a value that is not finite is returned as it is).
    pub fn apply(&self, v: f64) -> f64 {
        if !v.is_finite() {
            return v;
        }
        match *self {
            Quantizer::Uniform { step } => {
                // A step finer than v's own resolution (v / step overflows, or is beyond
                // 2^52 where every double is an integer): v is its own level.
                let n = v / step;
                if n.abs() < 4.5e15 {
                    step * n.round()
                } else {
                    v
                }
            }
            Quantizer::Logarithmic { ratio } => {
                if v == 0.0 {
                    return 0.0;
                }
                // rho^i < |v| / c <= rho^(i-1) with c = (1 + rho) / 2 = 1 / (1 + delta),
                // i.e. i = floor(log_rho(|v| / c)) + 1, then corrected by one level where
                // the logarithm rounded across a boundary.
                let (a, c) = (v.abs(), (1.0 + ratio) / 2.0);
                let mut i = ((a / c).ln() / ratio.ln()).floor() + 1.0;
                let level = |i: f64| ratio.powf(i);
                if !(level(i) * c < a) {
                    i += 1.0;
                } else if level(i - 1.0) * c < a {
                    i -= 1.0;
                }
                level(i).copysign(v)
            }
        }
    }
}

/// Where the next sampling instant is computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SamplerSite {
    /// At the sensor, from the (quantized) `x_k` it measured.
    #[default]
    Sensor,
    /// At the controller, from the `x_k` it received, at the packet's arrival `a_k`; the
    /// request for the sample at `t_k + h` goes back over the same network, and the sensor
    /// samples at `max(t_k + h, request arrival)` (or `t_k + timeout` when the packet or the
    /// request is lost or has not arrived by then).
    Controller,
}

/// The network of a scenario (`[network]`).
#[derive(Debug, Clone)]
pub struct NetworkModel {
    /// The delay model.
    pub delay: Delay,
    /// Packet dropout.
    pub dropout: Dropout,
    /// The quantizer of the sampled state (`None`: exact).
    pub quantizer: Option<Quantizer>,
    /// Where the next instant is computed.
    pub sampler: SamplerSite,
    /// The sensor samples again `timeout` after `t_k` when no request has come
    /// ([`SamplerSite::Controller`]).
    pub timeout: Option<f64>,
    /// The input before the first arrival (`None`: zero).
    pub initial_input: Option<Vec<f64>>,
    /// The seed of the delays and losses.
    pub seed: u64,
}

impl NetworkModel {
    /// The largest possible delay of a packet (or of a request).
    pub fn delay_bound(&self) -> f64 {
        self.delay.bound()
    }

    /// The most packets lost in a row: `Some(0)` without losses, `Some(m)` with a cap `m`,
    /// `None` when losses are random and uncapped (unbounded).
    pub fn max_consecutive(&self) -> Option<u32> {
        match (self.dropout.p, self.dropout.max_consecutive) {
            (_, Some(m)) => Some(m),
            (Some(p), None) if p > 0.0 => None,
            _ => Some(0),
        }
    }

    /// The generator of the run with job number `job`: SplitMix64 seeded with the mix of
    /// the seed's and the job's SplitMix64 outputs.
    pub fn rng(&self, job: u64) -> SplitMix64 {
        let a = SplitMix64(self.seed).next_u64();
        let b = SplitMix64(job ^ 0x6e65_7477_6f72_6b00).next_u64();
        SplitMix64(a ^ b.rotate_left(17))
    }

    /// The network at its bounds, for `verify`: every packet delayed by
    /// [`NetworkModel::delay_bound`] and, with a cap `m` on the losses in a row, the pattern of
    /// `m` lost then one delivered (random losses without a cap stay random: they have no
    /// bound; the other keys as they are). `None` when nothing changes (a constant delay, no
    /// capped random losses).
    pub fn at_bounds(&self) -> Option<NetworkModel> {
        let random_delay = !matches!(self.delay, Delay::Constant(_));
        let capped_random_loss = self.dropout.p.is_some_and(|p| p > 0.0) && self.dropout.max_consecutive.is_some();
        if !random_delay && !capped_random_loss {
            return None;
        }
        let dropout = if capped_random_loss { Dropout { p: None, ..self.dropout } } else { self.dropout };
        Some(NetworkModel { delay: Delay::Constant(self.delay_bound()), dropout, ..self.clone() })
    }

    /// `q(x)` into `out` (a copy of `x` without a quantizer).
    pub fn quantize(&self, x: &[f64], out: &mut [f64]) {
        match &self.quantizer {
            Some(q) => out.iter_mut().zip(x).for_each(|(o, &v)| *o = q.apply(v)),
            None => out.copy_from_slice(x),
        }
    }
}

/// A packet in flight: its sequence number, arrival and delay, and what it carries.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Packet {
    pub(crate) seq: u64,
    pub(crate) arrival: f64,
    pub(crate) delay: f64,
    /// The quantized sample `q(x_k)`.
    pub(crate) x: Vec<f64>,
    /// `kappa(q(x_k))`.
    pub(crate) u: Vec<f64>,
}

/// The network of one run: its generator, the packets in flight and the counts.
pub(crate) struct Link<'a> {
    pub(crate) net: &'a NetworkModel,
    rng: SplitMix64,
    /// Losses in a row: sensor to controller, controller to sensor.
    runs: [u32; 2],
    /// Packets in flight, by arrival then sequence number.
    queue: VecDeque<Packet>,
    next_seq: u64,
    applied: Option<u64>,
    pub(crate) sent: u64,
    pub(crate) lost: u64,
    pub(crate) stale: u64,
    pub(crate) max_delay: f64,
}

impl<'a> Link<'a> {
    /// The link of run `job` on `net`.
    pub(crate) fn new(net: &'a NetworkModel, job: u64) -> Self {
        Link { net, rng: net.rng(job), runs: [0, 0], queue: VecDeque::new(), next_seq: 0, applied: None, sent: 0, lost: 0, stale: 0, max_delay: 0.0 }
    }

    /// Send the sample `x` (quantized) with its input `u` at `t`: its arrival, `None` when
    /// lost. A packet arriving after `horizon` is not queued (it never arrives in the run).
    pub(crate) fn send(&mut self, t: f64, x: &[f64], u: &[f64], horizon: f64) -> Option<f64> {
        let seq = self.next_seq;
        self.next_seq += 1;
        self.sent += 1;
        let delay = self.net.delay.draw(t, &mut self.rng);
        if self.net.dropout.lost(&mut self.rng, &mut self.runs[0]) {
            self.lost += 1;
            return None;
        }
        let arrival = t + delay;
        if arrival <= horizon {
            let p = Packet { seq, arrival, delay, x: x.to_vec(), u: u.to_vec() };
            let at = self.queue.partition_point(|q| (q.arrival, q.seq) <= (arrival, seq));
            self.queue.insert(at, p);
        }
        Some(arrival)
    }

    /// The arrival of a request the controller sends at `t`, `None` when lost.
    pub(crate) fn request(&mut self, t: f64) -> Option<f64> {
        let delay = self.net.delay.draw(t, &mut self.rng);
        let lost = self.net.dropout.lost(&mut self.rng, &mut self.runs[1]);
        (!lost).then_some(t + delay)
    }

    /// The next arrival (`+inf` when nothing is in flight).
    pub(crate) fn next_arrival(&self) -> f64 {
        self.queue.front().map_or(f64::INFINITY, |p| p.arrival)
    }

    /// Deliver every packet arriving at or before `t`, in order, each told to `seen` (with
    /// whether it is stale): the newest that is not stale is returned (to apply); a packet
    /// older than one applied before is counted stale.
    pub(crate) fn deliver(&mut self, t: f64, seen: &mut dyn FnMut(&Packet, bool)) -> Option<Packet> {
        let mut newest = None;
        while self.queue.front().is_some_and(|p| p.arrival <= t) {
            let Some(p) = self.queue.pop_front() else { break };
            self.max_delay = self.max_delay.max(p.delay);
            let stale = self.applied.is_some_and(|a| p.seq < a);
            seen(&p, stale);
            if stale {
                self.stale += 1;
                continue;
            }
            self.applied = Some(p.seq);
            newest = Some(p);
        }
        newest
    }

    /// The number the next packet sent will have.
    pub(crate) fn next_seq(&self) -> u64 {
        self.next_seq
    }

    /// The controller-side sampler's next instant after the sample at `t_k` (its packet
    /// arriving at `arrival`, `None` when lost) whose interval the controller computes as
    /// `h`: `max(t_k + h, r)` with `r` the arrival of the request sent at `arrival`, or
    /// `t_k + timeout` when the packet or the request is lost or `r > t_k + timeout`.
    pub(crate) fn controller_next(&mut self, t_k: f64, h: f64, arrival: Option<f64>) -> f64 {
        let timeout = self.net.timeout.unwrap_or(f64::INFINITY);
        match arrival.and_then(|a| self.request(a)) {
            Some(r) if r <= t_k + timeout => (t_k + h).max(r),
            _ => t_k + timeout,
        }
    }
}
