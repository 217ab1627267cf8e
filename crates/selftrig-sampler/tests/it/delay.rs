//! The delay-aware rule (`selftrig_sampler::delay`) against an exact reference: the scalar
//! loop `x' = u`, `u = -lambda x_applied` (`L = lambda`, `M1 = 1`, no disturbance) is
//! piecewise linear under sample, hold and a constant delay, so it is simulated exactly
//! here and the condition `L |x_applied - x(t)| <= delta` is checked at every instant (on a
//! linear piece the deviation is largest at an end).

use selftrig_sampler::delay::{self, NetworkBounds};
use selftrig_sampler::{max_delay, min_nu2, tune, tune_delayed, TuneError, TuningRule, Universal};

/// SplitMix64: seeded uniform numbers in `[0, 1)`.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// The largest `L |x_applied - x(t)| / delta` over `samples` samples of the exact scalar
/// loop from `x0`, with every packet applied `d` after its sample (`kappa(x0)` in force at
/// `t = 0`), and the largest `|x|` seen.
fn exact_ratio(s: &Universal, lambda: f64, delta: f64, x0: f64, d: f64, samples: usize) -> (f64, f64) {
    let (mut t, mut x, mut applied) = (0.0f64, x0, x0);
    // Packets in flight: (arrival time, sampled state), in order (constant delay).
    let mut flight: std::collections::VecDeque<(f64, f64)> = std::collections::VecDeque::new();
    let mut next_sample = 0.0f64;
    let (mut worst, mut biggest) = (0.0f64, x0.abs());
    let mut taken = 0;
    while taken < samples {
        // The next event: a sample or an arrival.
        let arrival = flight.front().map_or(f64::INFINITY, |p| p.0);
        let te = next_sample.min(arrival);
        // Linear piece on [t, te] with the input -lambda applied.
        x -= lambda * applied * (te - t);
        t = te;
        worst = worst.max(lambda * (applied - x).abs() / delta);
        biggest = biggest.max(x.abs());
        if arrival <= next_sample {
            applied = flight.pop_front().map_or(applied, |p| p.1);
            worst = worst.max(lambda * (applied - x).abs() / delta);
        } else {
            flight.push_back((t + d, x));
            next_sample = t + s.interval(x.abs());
            taken += 1;
        }
    }
    (worst, biggest)
}

/// A seeded random tuning of the scalar loop on `|x| <= 1` that meets (8):
/// `(lambda, delta, rule, sampler)`.
fn random_tuning(rng: &mut Rng) -> (f64, f64, TuningRule, Universal) {
    let lambda = rng.range(0.5, 5.0);
    let delta = rng.range(0.1, 1.0);
    let rule = TuningRule::new(lambda, 1.0, 0.0, delta, 0.0).unwrap();
    let nu0 = rng.range(0.05, 0.5) * delta;
    let nu1 = lambda * rng.range(0.7, 1.5);
    let h_max = rng.range(0.02, 1.0) / lambda;
    let nu3 = nu0 / (nu1 * h_max).exp_m1();
    let (s, _) = min_nu2(&rule, nu0, nu1, nu3).unwrap();
    let [_, _, nu2, _] = s.nu();
    let s = Universal::new([nu0, nu1, nu2 * rng.range(1.0, 3.0), nu3]).unwrap();
    (lambda, delta, rule, s)
}

#[test]
fn reported_d_max_keeps_the_condition_and_one_and_a_half_breaks_it() {
    let mut rng = Rng(13);
    let (mut tightest, mut broken, mut tried) = (0.0f64, 0, 0);
    for _ in 0..200 {
        let (lambda, delta, rule, s) = random_tuning(&mut rng);
        let Some(m) = max_delay(&rule, &s, 0, 1.0).unwrap() else { continue };
        tried += 1;
        let mut at_max = 0.0f64;
        let mut above = 0.0f64;
        for x0 in [1.0, 0.7, 0.3, 0.05] {
            let (ratio, biggest) = exact_ratio(&s, lambda, delta, x0, m.d_max, 400);
            assert!(biggest <= 1.0 + 1e-12, "left the region: {biggest}");
            // The guarantee: up to rounding of the exact pieces (1e-12 relative).
            assert!(ratio <= 1.0 + 1e-12, "ratio {ratio} at d_max {:?} for {:?}", m, s.nu());
            at_max = at_max.max(ratio);
            above = above.max(exact_ratio(&s, lambda, delta, x0, 1.5 * m.d_max, 400).0);
        }
        tightest = tightest.max(at_max);
        if above > 1.0 {
            broken += 1;
        }
    }
    // Measured (seed 13, 200 tunings): the largest ratio at d_max is printed; the bound is
    // not vacuous: 1.5 d_max breaks the condition for some tunings.
    println!("tried {tried}, tightest ratio at d_max {tightest}, broken at 1.5 d_max: {broken}");
    assert!(tried > 100, "tried {tried}");
    assert!(broken > 0, "1.5 d_max never broke the condition (tightest {tightest})");
}

#[test]
fn the_rule_at_zero_delay_is_the_tuning_rule() {
    let mut rng = Rng(7);
    for _ in 0..50 {
        let (_, _, rule, s) = random_tuning(&mut rng);
        let plain = rule.check(&s);
        let net = NetworkBounds::new(0.0, 0, f64::INFINITY).unwrap();
        assert_eq!(delay::check(&rule, &s, &net).check, plain);
        // On a bounded region the supremum can only be smaller (1e-12 relative): the value
        // found is below the unbounded one's upper bound, and the verdict agrees where the
        // unbounded rule holds (the bounded upper bound is certified, not tight: below delta
        // is all it needs to show).
        let on_ball = delay::check(&rule, &s, &NetworkBounds::new(0.0, 0, 1.0).unwrap()).check;
        assert!(on_ball.value <= plain.upper * (1.0 + 1e-12));
        assert!(on_ball.upper >= on_ball.value);
        if plain.upper <= rule.delta() {
            assert!(on_ball.upper <= rule.delta(), "{} > delta although the unbounded rule holds", on_ball.upper);
        }
        assert!(on_ball.value >= rule.value_at(&s, 1.0) * (1.0 - 1e-12));
    }
    // With a disturbance too (M2 wbar > 0, nu1 != L).
    let rule = TuningRule::new(61.1945, 2.414, 1.0, 2.8, 0.6).unwrap();
    let s = Universal::new([0.14, 40.0, 3.3, 7.86]).unwrap();
    let net = NetworkBounds::new(0.0, 0, f64::INFINITY).unwrap();
    assert_eq!(delay::check(&rule, &s, &net).check, rule.check(&s));
}

#[test]
fn certified_supremum_brackets_the_values_on_a_grid() {
    let mut rng = Rng(99);
    for _ in 0..30 {
        let (_, _, rule, s) = random_tuning(&mut rng);
        let d = rng.range(0.0, 0.5) * s.interval(2.0);
        for losses in [0, 2] {
            let net = NetworkBounds::new(d, losses, 2.0).unwrap();
            let c = delay::check(&rule, &s, &net).check;
            let mut grid_max = 0.0f64;
            for i in 0..=2000 {
                let v = delay::value_at(&rule, &s, &net, 2.0 * f64::from(i) / 2000.0);
                grid_max = grid_max.max(v);
            }
            // value is a value of F, upper bounds every grid value (1e-12 relative).
            assert!(c.upper >= grid_max * (1.0 - 1e-12), "{} < {grid_max}", c.upper);
            assert!(c.value <= c.upper && c.value >= grid_max * (1.0 - 1e-6));
        }
    }
}

#[test]
fn max_delay_is_tight_monotone_and_capped() {
    let mut rng = Rng(3);
    for _ in 0..30 {
        let (_, _, rule, s) = random_tuning(&mut rng);
        let m = max_delay(&rule, &s, 0, 1.0).unwrap().unwrap();
        let holds = |d: f64, r: f64, losses: u32| delay::check(&rule, &s, &NetworkBounds::new(d, losses, r).unwrap()).check.upper <= rule.delta();
        assert!(holds(m.by_rule, 1.0, 0));
        // The rule fails just above it (1e-9 relative), unless the closed form at an end is hit.
        assert!(!holds(m.by_rule * (1.0 + 1e-9) + 1e-300, 1.0, 0));
        // The cap is the shortest interval on the region.
        assert_eq!(m.cap, s.interval(1.0));
        assert_eq!(m.d_max, m.by_rule.min(m.cap));
        assert_eq!(m.capped, m.cap < m.by_rule);
        // A larger region or a loss tolerates no more.
        let wider = max_delay(&rule, &s, 0, 3.0).unwrap();
        if let Some(w) = wider {
            assert!(w.by_rule <= m.by_rule);
        }
        let lossy = max_delay(&rule, &s, 1, 1.0).unwrap();
        if let Some(w) = lossy {
            assert!(w.by_rule <= m.by_rule);
        }
    }
    // A sampler whose intervals are short next to 1/L is capped by h(R).
    let rule = TuningRule::new(1.0, 1.0, 0.0, 1.0, 0.0).unwrap();
    let s = Universal::new([0.001, 1.0, 0.001, 0.1]).unwrap();
    let m = max_delay(&rule, &s, 0, 1.0).unwrap().unwrap();
    assert!(m.capped && m.d_max == s.interval(1.0) && m.by_rule > m.d_max);
    // No finite radius: no delay can be certified.
    assert_eq!(max_delay(&rule, &s, 0, f64::INFINITY).unwrap(), None);
}

#[test]
fn closed_form_at_one_radius_solves_the_rule() {
    // At r = 0 with no disturbance, the rule is delta E (e^{LD} - 1) <= delta:
    // D = ln(1 + 1/E)/L exactly, E = e^{L h_max}.
    let rule = TuningRule::new(2.0, 1.0, 0.0, 0.5, 0.0).unwrap();
    let s = Universal::new([0.1, 2.0, 0.5, 0.2]).unwrap();
    let e = (2.0 * s.h_max()).exp();
    let d = (1.0 + 1.0 / e).ln() / 2.0;
    let v = delay::value_at(&rule, &s, &NetworkBounds::new(d, 0, 1.0).unwrap(), 0.0);
    assert!((v / 0.5 - 1.0).abs() < 1e-14, "{v}");
}

#[test]
fn tune_delayed_meets_the_rule_checked_independently() {
    let rule = TuningRule::new(61.1945, 1.0, 0.0, 2.8, 0.0).unwrap();
    let plain = tune(&rule, 0.42, 0.05).unwrap();
    for d in [0.0, 5e-5, 1e-4] {
        let net = NetworkBounds::new(d, 0, 1.5).unwrap();
        let t = tune_delayed(&rule, 0.42, 0.05, &net).unwrap();
        // h_max as requested (1e-9 relative), and the rule holds on a dense grid of [0, R].
        assert!((t.sampler.h_max() / 0.05 - 1.0).abs() < 1e-9);
        for i in 0..=3000 {
            let r = 1.5 * f64::from(i) / 3000.0;
            assert!(delay::value_at(&rule, &t.sampler, &net, r) <= 2.8 * (1.0 + 1e-12));
        }
        assert!(d <= t.sampler.interval(1.5));
        // More delay needs a larger nu2 than the plain tuning (at D = 0, on the ball, no more).
        assert!(t.sampler.nu()[2] <= plain.sampler.nu()[2] * (1.0 + 1e-9) || d > 0.0);
    }
    // A delay the r = 0 term alone forbids: delta E(0) (e^{LD} - 1) >= delta.
    let net = NetworkBounds::new(0.05, 0, 1.5).unwrap();
    assert!(matches!(tune_delayed(&rule, 0.42, 0.05, &net), Err(TuneError::DelayInfeasible { .. })));
    // One the limit at r = R forbids: L M1 R (e^{LD} - 1) + delta (e^{LD} - 1) >= delta
    // for e^{LD} - 1 >= 2.8/(61.1945 * 1.5 + 2.8), i.e. D >= 4.79e-4 s.
    let limit = (2.8f64 / (61.1945 * 1.5 + 2.8)).ln_1p() / 61.1945;
    // (Below the limit a nu2 meets the rule, but its h(R) is then below D: the other refusal.)
    for (d, beyond) in [(0.99 * limit, false), (1.01 * limit, true)] {
        let net = NetworkBounds::new(d, 0, 1.5).unwrap();
        match tune_delayed(&rule, 0.42, 1e-3, &net) {
            Err(TuneError::DelayInfeasible { floor, h_min, .. }) => {
                assert_eq!(floor >= 2.8, beyond, "{d}: floor {floor}");
                assert!(beyond || h_min < d);
            }
            other => panic!("{d}: {other:?}"),
        }
    }
}

#[test]
fn bad_networks_are_refused() {
    assert_eq!(NetworkBounds::new(-1.0, 0, 1.0).unwrap_err().name(), "delay");
    assert_eq!(NetworkBounds::new(f64::NAN, 0, 1.0).unwrap_err().name(), "delay");
    assert_eq!(NetworkBounds::new(f64::INFINITY, 0, 1.0).unwrap_err().name(), "delay");
    assert_eq!(NetworkBounds::new(0.1, 0, 0.0).unwrap_err().name(), "radius");
    assert_eq!(NetworkBounds::new(0.1, 0, f64::NAN).unwrap_err().name(), "radius");
    assert_eq!(NetworkBounds::new(0.1, u32::MAX, 1.0).unwrap_err().name(), "losses");
}

#[test]
fn a_tiny_nu2_does_not_break_the_certified_supremum() {
    // tune --delay chose nu2 = 7.5e-17 for this request (the region binds, not r -> inf);
    // in the variable x = nu0/(nu2 r + nu3) the rule's coefficients (~4e15) cancel. The
    // certified upper bound must stay above the rule's value at every r of a fine grid
    // (1e-12 relative) and the verdict follow it: at D = 0.0125 the value at r = R is
    // 1.0008 > delta (the closed form below), so the rule does not hold.
    let rule = TuningRule::new(2.0, 1.0, 0.0, 1.0, 0.0).unwrap();
    let s = Universal::new([0.15, 2.0, 7.462413136496368e-17, 0.10004847175301528]).unwrap();
    for d in [0.0, 0.01, 0.0124, 0.0125, 0.013, 0.02] {
        let net = NetworkBounds::new(d, 0, 0.3).unwrap();
        let c = delay::check(&rule, &s, &net).check;
        let grid_max = (0..=3000).map(|i| delay::value_at(&rule, &s, &net, 0.3 * i as f64 / 3000.0)).fold(0.0f64, f64::max);
        assert!(c.upper >= grid_max * (1.0 - 1e-12), "D = {d}: upper {} below the grid's {grid_max}", c.upper);
        assert!(c.value <= c.upper && c.value >= grid_max * (1.0 - 1e-9), "D = {d}: value {} vs {grid_max}", c.value);
        // By hand at r = R: h = ln(1 + nu0/(nu2 R + nu3))/nu1, E = e^{L h}, g = e^{L D}.
        let e = (2.0 * (0.15f64 / (7.462413136496368e-17 * 0.3 + 0.10004847175301528)).ln_1p() / 2.0).exp();
        let g = (2.0 * d).exp();
        let by_hand = 0.3 * 2.0 * (e * g - 1.0) + e * (g - 1.0);
        assert!((delay::value_at(&rule, &s, &net, 0.3) - by_hand).abs() <= 1e-12 * by_hand.max(1.0));
        if by_hand > 1.0 {
            assert!(c.upper > 1.0 && !delay::check(&rule, &s, &net).satisfied, "D = {d}: {by_hand} > delta but satisfied");
        }
    }
}
