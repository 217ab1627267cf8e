//! The observer of a checked run: it follows the sample in force (on a network, the quantized
//! sample of the packet last applied, as the simulator's deviation monitor does) and measures
//! the claim on the dense output of every step of a hold whose sample lies in the region.

use selftrig::sim::network::NetworkModel;
use selftrig::sim::{DenseStep, Observer, PacketEvent};

use super::spec::ClaimSpec;

/// Points of each step's dense output the claim is measured at (ends included).
pub const POINTS_PER_STEP: usize = 24;

/// The worst instant seen.
#[derive(Debug, Clone, PartialEq)]
pub struct Hit {
    /// Measured / allowed.
    pub ratio: f64,
    /// The instant \[s\].
    pub t: f64,
    /// The number of the sample (from 0 in the run) and its time.
    pub seq: usize,
    pub t_k: f64,
    /// The sample measured, and the reference the deviation is taken from (quantized).
    pub x_k: Vec<f64>,
    pub x_ref: Vec<f64>,
    /// `x(t)`.
    pub x_t: Vec<f64>,
}

/// The sample in force.
struct Current {
    seq: usize,
    x_ref: Vec<f64>,
    in_region: bool,
    counted: bool,
}

/// Watches one run.
pub struct Watch<'a> {
    claim: ClaimSpec,
    radius: f64,
    net: Option<&'a NetworkModel>,
    /// `(t_k, x_k)` as measured.
    pub samples: Vec<(f64, Vec<f64>)>,
    current: Option<Current>,
    /// The worst instant of a hold from a sample in the region.
    pub worst: Option<Hit>,
    /// Holds from a sample in the region that were measured.
    pub holds: usize,
    /// Whether every hold measured had its sample in the region.
    pub all_in_region: bool,
    x: Vec<f64>,
}

impl<'a> Watch<'a> {
    pub fn new(claim: ClaimSpec, radius: f64, n: usize, net: Option<&'a NetworkModel>) -> Self {
        Watch { claim, radius, net, samples: Vec::new(), current: None, worst: None, holds: 0, all_in_region: true, x: vec![0.0; n] }
    }

    /// Whether the sample in force (or, before the first packet, the last one taken) lies in
    /// the region.
    pub fn in_force_in_region(&self) -> bool {
        match &self.current {
            Some(c) => c.in_region,
            None => self.samples.last().is_some_and(|(_, x)| norm(x) <= self.radius),
        }
    }

    /// Measured / allowed at `x(t)` for the reference `x_ref`.
    pub fn ratio(claim: ClaimSpec, x_ref: &[f64], x: &[f64]) -> f64 {
        let dev = x_ref.iter().zip(x).map(|(a, b)| (a - b) * (a - b)).sum::<f64>().sqrt();
        match claim {
            ClaimSpec::Deviation(limit) => dev / limit,
            ClaimSpec::Relative(c) => {
                let size = c * norm(x);
                if dev == 0.0 {
                    0.0
                } else if size == 0.0 {
                    f64::INFINITY
                } else {
                    dev / size
                }
            }
        }
    }

    fn set(&mut self, seq: usize) {
        let (_, x) = &self.samples[seq];
        let mut x_ref = x.clone();
        if let Some(net) = self.net {
            net.quantize(x, &mut x_ref);
        }
        let in_region = norm(x) <= self.radius;
        self.current = Some(Current { seq, x_ref, in_region, counted: false });
    }
}

pub fn norm(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum::<f64>().sqrt()
}

impl Observer for Watch<'_> {
    fn on_sample(&mut self, t: f64, x: &[f64]) {
        self.samples.push((t, x.to_vec()));
        if self.net.is_none() {
            self.set(self.samples.len() - 1);
        }
    }

    fn on_packet(&mut self, event: &PacketEvent) {
        if let PacketEvent::Applied { seq, .. } = event {
            if (*seq as usize) < self.samples.len() {
                self.set(*seq as usize);
            }
        }
    }

    fn on_dense(&mut self, step: &DenseStep<'_>) {
        let Some(cur) = self.current.as_mut() else { return };
        if !cur.in_region {
            self.all_in_region = false;
            return;
        }
        if !cur.counted {
            cur.counted = true;
            self.holds += 1;
        }
        for j in 0..=POINTS_PER_STEP {
            let t = step.t0 + (step.t1 - step.t0) * j as f64 / POINTS_PER_STEP as f64;
            step.state(t, &mut self.x);
            let ratio = Watch::ratio(self.claim, &cur.x_ref, &self.x);
            let worse = match &self.worst {
                None => true,
                Some(w) => ratio > w.ratio || (ratio.is_nan() && !w.ratio.is_nan()),
            };
            if worse {
                let (t_k, x_k) = self.samples[cur.seq].clone();
                self.worst = Some(Hit { ratio, t, seq: cur.seq, t_k, x_k, x_ref: cur.x_ref.clone(), x_t: self.x.clone() });
            }
        }
    }
}
