//! What a checked run varies besides `x_k`: parameter values (the vertices of the range,
//! constant, and for time-varying parameters switching between their bounds), disturbances
//! (zero, constant at the corners of the box, bang-bang between opposite corners) and, with a
//! `[network]`, its extremes (as written, every delay at its bound, no delay, the worst loss
//! pattern, bursts of losses; the initial input as written throughout).

use selftrig::model::{Channel, Disturbances, Segment};
use selftrig::scenario::Problem;
use selftrig::sim::network::{Delay, Dropout, NetworkModel};

use super::estimate::corners;

/// Parameter values of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum Eta {
    Constant(Vec<f64>),
    /// `a` then `b` then `a`..., each for `fraction` of the hold.
    Switch {
        a: Vec<f64>,
        b: Vec<f64>,
        fraction: f64,
    },
}

/// The disturbance of a run.
#[derive(Debug, Clone, PartialEq)]
pub enum W {
    Constant(Vec<f64>),
    /// `c` then `-c` then `c`..., each for `fraction` of the hold.
    BangBang {
        c: Vec<f64>,
        fraction: f64,
    },
}

/// A network of a run, and what it stands for.
#[derive(Debug, Clone)]
pub struct NetVariant {
    pub net: NetworkModel,
    pub label: &'static str,
}

/// Everything a run may vary, as lists (a case is one entry of each).
pub struct Cases {
    pub etas: Vec<Eta>,
    pub ws: Vec<W>,
    pub nets: Vec<NetVariant>,
}

/// One combination: indices into [`Cases`] (`net` is `None` without a network).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Combo {
    pub eta: usize,
    pub w: usize,
    pub net: Option<usize>,
}

/// Most pieces of a switching parameter path or a bang-bang disturbance.
const MAX_PIECES: usize = 400;

impl Cases {
    pub fn new(p: &Problem) -> Cases {
        Cases { etas: etas(p), ws: ws(p), nets: p.network.as_ref().map_or_else(Vec::new, variants) }
    }

    /// The number of combinations.
    pub fn len(&self) -> usize {
        self.etas.len() * self.ws.len() * self.nets.len().max(1)
    }

    /// Combination `k` (mixed radix: parameters fastest).
    pub fn combo(&self, k: usize) -> Combo {
        let k = k % self.len();
        let (eta, rest) = (k % self.etas.len(), k / self.etas.len());
        let (w, net) = (rest % self.ws.len(), rest / self.ws.len());
        Combo { eta, w, net: (!self.nets.is_empty()).then_some(net) }
    }

    /// The constant parameter values and the path of a run with hold `h` and horizon `t_end`.
    pub fn eta(&self, c: Combo, h: f64, t_end: f64) -> (Vec<f64>, Vec<(f64, Vec<f64>)>) {
        match &self.etas[c.eta] {
            Eta::Constant(v) => (v.clone(), Vec::new()),
            Eta::Switch { a, b, fraction } => {
                let period = (fraction * h).max(t_end / MAX_PIECES as f64);
                let path = (0..).map(|k| k as f64 * period).take_while(|t| *t < t_end).enumerate();
                let path: Vec<(f64, Vec<f64>)> = path.map(|(k, t)| (t, if k % 2 == 0 { a.clone() } else { b.clone() })).collect();
                (a.clone(), path)
            }
        }
    }

    /// The disturbances of a run with hold `h` and horizon `t_end`.
    pub fn w(&self, p: &Problem, c: Combo, h: f64, t_end: f64) -> Disturbances {
        let bounds: Vec<f64> = p.disturbances.channels.iter().map(|ch| ch.bound).collect();
        let channels = match &self.ws[c.w] {
            W::Constant(v) => v.iter().zip(&bounds).map(|(v, b)| constant(*b, *v)).collect(),
            W::BangBang { c, fraction } => {
                let period = (fraction * h).max(t_end / MAX_PIECES as f64);
                let count = ((t_end / period).ceil() as usize).max(1);
                let seg = |i: usize, v: f64| Segment { from: i as f64 * period, to: if i + 1 == count { f64::MAX } else { (i + 1) as f64 * period }, value: v };
                c.iter()
                    .zip(&bounds)
                    .map(|(v, b)| Channel { bound: *b, segments: (0..count).map(|i| seg(i, if i % 2 == 0 { *v } else { -*v })).collect() })
                    .collect()
            }
        };
        Disturbances { channels }
    }

    /// A readable account of a combination.
    pub fn describe(&self, p: &Problem, c: Combo) -> String {
        let names: Vec<&str> = p.model.parameters.iter().map(|q| q.name.as_str()).collect();
        let eta = match &self.etas[c.eta] {
            Eta::Constant(v) => format!("parameters {}", pairs(&names, v)),
            Eta::Switch { a, b, fraction } => format!("parameters switching {} <-> {} every {fraction} of the hold", pairs(&names, a), pairs(&names, b)),
        };
        let wn: Vec<&str> = p.model.disturbances.iter().map(String::as_str).collect();
        let w = match &self.ws[c.w] {
            W::Constant(v) => format!("disturbance {}", pairs(&wn, v)),
            W::BangBang { c, fraction } => format!("disturbance bang-bang +-{} every {fraction} of the hold", pairs(&wn, c)),
        };
        let net = c.net.map_or(String::new(), |i| format!("; network {}", self.nets[i].label));
        format!("{eta}; {w}{net}")
    }
}

fn pairs(names: &[&str], v: &[f64]) -> String {
    let items: Vec<String> = names.iter().zip(v).map(|(n, x)| format!("{n} = {x:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn constant(bound: f64, v: f64) -> Channel {
    Channel { bound, segments: vec![Segment { from: 0.0, to: f64::MAX, value: v }] }
}

fn etas(p: &Problem) -> Vec<Eta> {
    let params = &p.model.parameters;
    let mut out: Vec<Eta> = corners(&params.iter().map(|q| q.range).collect::<Vec<_>>()).into_iter().map(Eta::Constant).collect();
    for v in [p.nominal.clone(), p.actual.clone()] {
        if !out.contains(&Eta::Constant(v.clone())) {
            out.push(Eta::Constant(v));
        }
    }
    if params.iter().any(|q| q.time_varying) {
        for fixed in [0, 1] {
            let at = |tv_end: usize| -> Vec<f64> { params.iter().map(|q| q.range[if q.time_varying { tv_end } else { fixed }]).collect() };
            for fraction in [0.5, 0.2, 1.0 / 7.0] {
                out.push(Eta::Switch { a: at(0), b: at(1), fraction });
                out.push(Eta::Switch { a: at(1), b: at(0), fraction });
            }
        }
    }
    out
}

fn ws(p: &Problem) -> Vec<W> {
    let sides: Vec<[f64; 2]> = p.disturbances.channels.iter().map(|c| [-c.bound, c.bound]).collect();
    let mut out = vec![W::Constant(vec![0.0; sides.len()])];
    if sides.iter().all(|s| s[1] == 0.0) {
        return out;
    }
    let cs = corners(&sides);
    out.extend(cs.iter().cloned().map(W::Constant));
    for c in cs.iter().take(4) {
        for fraction in [0.5, 0.25, 0.1] {
            out.push(W::BangBang { c: c.clone(), fraction });
        }
    }
    out
}

/// The network as written and at its extremes (the initial input as written in every one).
fn variants(net: &NetworkModel) -> Vec<NetVariant> {
    let mut out = vec![NetVariant { net: net.clone(), label: "as written" }];
    if let Some(b) = net.at_bounds() {
        out.push(NetVariant { net: b, label: "at its bounds" });
    }
    let worst_loss = match net.dropout.max_consecutive {
        Some(m) => Dropout { p: None, max_consecutive: Some(m) },
        None => net.dropout,
    };
    let bound = net.delay_bound();
    out.push(NetVariant { net: NetworkModel { delay: Delay::Constant(0.0), dropout: worst_loss, ..net.clone() }, label: "no delay, the worst losses" });
    out.push(NetVariant {
        net: NetworkModel { delay: Delay::Constant(bound), dropout: worst_loss, ..net.clone() },
        label: "delay at its bound, the worst losses",
    });
    out.push(NetVariant {
        net: NetworkModel { delay: Delay::Constant(bound), dropout: Dropout::default(), ..net.clone() },
        label: "delay at its bound, no loss",
    });
    if let Some(m) = net.dropout.max_consecutive.filter(|m| *m > 0) {
        let bursts = Dropout { p: Some(0.7), max_consecutive: Some(m) };
        out.push(NetVariant {
            net: NetworkModel { delay: Delay::Uniform { min: 0.0, max: bound }, dropout: bursts, ..net.clone() },
            label: "random delays, bursts of losses",
        });
    }
    out
}
