//! The `[network]` in `design` and `tune`: the delay and loss bounds designed for, the
//! features the delay-aware rule of `selftrig_sampler::delay` does not model (refused), and
//! the forcing of the input in force before the first packet.
//!
//! # What the rule models
//!
//! The sensor-side sampler, the exact sample `x_k`, packets applied in order, each within `D`
//! of its sample and before the next one (`D <= h(R)`), at most `M` lost in a row. `D` is the
//! `[network]`'s delay bound (constant, `{ min, max }`'s `max`, a profile's interval bound over
//! the horizon) unless `--delay` gives one; `M` its `dropout.max_consecutive` unless
//! `--losses` gives one (random losses without a cap are refused: no bound). A quantizer and
//! the controller-side sampler are refused ([`Unmodelled`]).
//!
//! # The input before the first packet
//!
//! Until the first packet arrives the plant runs with the network's `initial_input` `u0`
//! (zero when not given; also without a `[network]`, as the simulator would run the delay
//! asked for). For a sample taken then, the stale input's forcing is
//! `sigma0 = L_{f,u} |u0 - kappa(x_k)|` instead of `delta`, which the rule takes as
//! `max(delta, sigma0)` ([`selftrig_sampler::NetworkBounds::with_initial_forcing`]). The samples
//! taken before the first packet arrives are the initial conditions when no packet can be
//! lost (every packet arrives before the next sample), else any state of the region; the
//! bound is then taken over the hull of `kappa` on the region. `L_{f,u}` is the rigorous
//! bound of [`super::lipschitz`] over that hull, so `u0` must lie in it (else refused).

use super::features::Unmodelled;
use super::lipschitz::LipschitzReport;
use super::{DesignError, RobustDesign};
use crate::model::System;
use crate::scenario::Problem;
use crate::sim::network::SamplerSite;
use selftrig_expr::Interval;
use selftrig_sampler::{TuningRule, Universal};
use serde::Serialize;

/// The delay-aware tuning rule of one robust strategy on the design region
/// (`selftrig_sampler::delay`: delays up to `D`, at most `losses` consecutive losses).
/// Fields alphabetical, as in the JSON.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DelayDesign {
    /// The rule at the requested delay, when one was given.
    pub at: Option<DelayAt>,
    /// `h(R)`: the shortest interval on the region, which caps the delay (each packet must
    /// arrive before the next sample).
    pub cap: f64,
    /// The cap, not the rule, limits `d_max`.
    pub capped: bool,
    /// The largest tolerated delay `min(d_max_by_rule, cap)` [s]; `None` when the rule fails
    /// on the region already at `D = 0`.
    pub d_max: Option<f64>,
    /// The largest delay the rule alone tolerates (certified) [s].
    pub d_max_by_rule: Option<f64>,
    /// `sigma0`: the forcing of the input before the first packet (the rule's stale forcing
    /// is `max(delta, sigma0)`).
    pub initial_forcing: f64,
    /// At most this many consecutive losses.
    pub losses: u32,
}

/// The delay-aware rule at one requested delay (alphabetical).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct DelayAt {
    /// `D <= h(R)`.
    pub arrives: bool,
    /// `D` [s].
    pub delay: f64,
    /// The rule holds (certified upper bound `<= delta`, and `arrives`).
    pub satisfied: bool,
    /// Certified upper bound of the rule's supremum over `[0, R]`.
    pub upper: f64,
    /// The supremum found.
    pub value: f64,
}

/// The delay-aware rule of one robust strategy on `|x| <= radius` with the initial forcing
/// `sigma0`; `None` without `delta`.
pub(super) fn delay_design(d: &RobustDesign, radius: f64, at: Option<f64>, losses: u32, sigma0: f64) -> Result<Option<DelayDesign>, DesignError> {
    let c = &d.constants;
    let Some(delta) = c.delta else { return Ok(None) };
    let fail = |source| DesignError::StrategyRule { strategy: d.name.clone(), source };
    let rule = TuningRule::new(c.l.value, c.m1.value, c.m2.value, delta.value, c.wbar.value).map_err(fail)?;
    let u = Universal::new(d.nu).map_err(fail)?;
    let net = selftrig_sampler::NetworkBounds::new(0.0, losses, radius)?.with_initial_forcing(sigma0)?;
    let m = selftrig_sampler::max_delay_on(&rule, &u, &net)?;
    let at = match at {
        Some(delay) => {
            let net = selftrig_sampler::NetworkBounds::new(delay, losses, radius)?.with_initial_forcing(sigma0)?;
            let k = selftrig_sampler::delay::check(&rule, &u, &net);
            Some(DelayAt { arrives: k.arrives, delay, satisfied: k.satisfied, upper: k.check.upper, value: k.check.value })
        }
        None => None,
    };
    Ok(Some(DelayDesign {
        at,
        cap: u.interval(radius),
        capped: m.is_some_and(|m| m.capped),
        d_max: m.map(|m| m.d_max),
        d_max_by_rule: m.map(|m| m.by_rule),
        initial_forcing: sigma0,
        losses,
    }))
}

/// What `design` reports on delays for `p`: `(D, M)` for [`super::DesignReport::with_delays`],
/// or `None` for no delay report. Asked for (`--d-max`, `--delay D`, `--losses M`), or the scenario has
/// a `[network]`: then its delay bound unless `D` is given, and its `max_consecutive` unless
/// `M` is given (random losses without a cap and no `M`: [`DesignError::UnboundedLosses`]).
pub fn delays_of(p: &Problem, asked: bool, at: Option<f64>, losses: Option<u32>) -> Result<Option<(Option<f64>, u32)>, DesignError> {
    Ok(match &p.network {
        None if !asked => None,
        None => Some((at, losses.unwrap_or(0))),
        Some(n) => {
            let m = match losses.or(n.max_consecutive()) {
                Some(m) => m,
                None => return Err(DesignError::UnboundedLosses),
            };
            Some((at.or(Some(n.delay_bound())), m))
        }
    })
}

/// A delay bound given on the command line: finite and `>= 0`; losses within the limit.
pub fn check_network(delay: Option<f64>, losses: u32) -> Result<(), DesignError> {
    if let Some(d) = delay.filter(|d| !(d.is_finite() && *d >= 0.0)) {
        return Err(DesignError::Delay { delay: d });
    }
    let limit = selftrig_sampler::delay::MAX_LOSSES;
    if losses > limit {
        return Err(DesignError::Losses { losses, limit });
    }
    Ok(())
}

/// The features of `p`'s `[network]` that the delay-aware rule does not model, designed for
/// the delay `at` (`None`: every delay, as `d_max` searches) and `losses`: a quantizer; the
/// controller-side sampler unless neither delay nor loss can occur (it is then the sensor's).
pub fn check_modelled(p: &Problem, at: Option<f64>, losses: u32) -> Result<(), DesignError> {
    let Some(n) = &p.network else { return Ok(()) };
    if n.quantizer.is_some() {
        return Err(Unmodelled::Quantizer.into());
    }
    let exact = at == Some(0.0) && losses == 0;
    if n.sampler == SamplerSite::Controller && !exact {
        return Err(Unmodelled::ControllerSampler.into());
    }
    Ok(())
}

/// Refuses a `[network]` that changes the loop (a delay, a loss or a quantizer) for
/// Theorem 3's rule (`design --global`, `tune --global`).
pub fn check_global(p: &Problem) -> Result<(), DesignError> {
    match &p.network {
        Some(n) if n.quantizer.is_some() || n.delay_bound() > 0.0 || n.max_consecutive() != Some(0) => Err(Unmodelled::GlobalNetwork.into()),
        _ => Ok(()),
    }
}

/// `u0`: the `[network]`'s `initial_input`, zero when not given or without a `[network]`.
pub fn initial_input(p: &Problem) -> Vec<f64> {
    let zero = vec![0.0; p.model.inputs.len()];
    p.network.as_ref().and_then(|n| n.initial_input.clone()).unwrap_or(zero)
}

/// `sigma0 = L_{f,u} max |u0 - kappa(x_k)|` (rounded up) over the samples that can be taken
/// before the first packet arrives: the initial conditions when `losses == 0` and all lie in
/// `|x| <= radius`, else the hull of `kappa` over the region (see the [module docs](self)).
///
/// # Errors
///
/// [`Unmodelled::InitialInput`] when `u0` lies outside that hull.
pub fn initial_forcing(p: &Problem, lip: &LipschitzReport, losses: u32, radius: f64) -> Result<f64, DesignError> {
    let u0 = initial_input(p);
    let inside = u0.iter().zip(&lip.u_hull).all(|(u, (lo, hi))| lo <= u && u <= hi);
    if !inside {
        return Err(Unmodelled::InitialInput { u0, hull: lip.u_hull.clone() }.into());
    }
    let firsts = first_inputs(p, radius).filter(|_| losses == 0);
    let far = match firsts {
        Some(us) => us.iter().map(|u| distance(&u0, u.iter().map(|&v| (v, v)))).fold(0.0, f64::max),
        None => distance(&u0, lip.u_hull.iter().copied()),
    };
    Ok((Interval::point(lip.l_fu.upper) * Interval::point(far)).hi)
}

/// `kappa(x0)` (nominal parameters) of every initial condition, `None` when one lies outside
/// `|x| <= radius`.
fn first_inputs(p: &Problem, radius: f64) -> Option<Vec<Vec<f64>>> {
    let m = p.model.inputs.len();
    p.initial_conditions
        .iter()
        .map(|x0| {
            let r2: f64 = x0.iter().map(|v| v * v).sum();
            (r2.sqrt() <= radius).then(|| {
                let mut z = x0.clone();
                z.extend_from_slice(&p.nominal);
                let mut u = vec![0.0; m];
                p.model.control(&z, &mut u);
                u
            })
        })
        .collect()
}

/// An upper bound of `|u0 - v|` over the box of `v` (per component `(lo, hi)`: the farther
/// end), rounded up.
fn distance(u0: &[f64], v: impl Iterator<Item = (f64, f64)>) -> f64 {
    let squares = u0.iter().zip(v).map(|(&u, (lo, hi))| {
        let far = (Interval::point(u) - Interval::point(lo)).abs().hi.max((Interval::point(hi) - Interval::point(u)).abs().hi);
        Interval::point(far).sqr()
    });
    squares.fold(Interval::point(0.0), |a, b| a + b).sqrt().hi
}
