//! The delay-aware rule against the simulator: the scalar loop `x' = u`, `u = -lambda x_k`
//! (`L = lambda`, `M1 = 1`, no disturbance) as a scenario with a `[network]` of constant
//! delay, run by `verify` (the deviation `|x_applied - x(t)|` monitored on the dense output
//! of every step). The sampler crate's own test checks the same rule against the loop solved
//! exactly piece by piece; this one checks that the simulator, the scenario's `[network]` and
//! `verify` agree with the rule: with the reported `d_max` the claim `L |x_applied - x| <=
//! delta` holds at every instant, and `1.5 d_max` breaks it for some tuning.

use crate::support;
use selftrig::verify::{verify, VerifyOptions};
use selftrig_sampler::{max_delay, min_nu2, TuningRule, Universal};

/// Seeded uniform numbers in `[0, 1)` (SplitMix64).
struct Rng(u64);

impl Rng {
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        lo + (hi - lo) * (((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// The scenario of the scalar loop from `x0` with every packet applied `d` after its sample,
/// `kappa(x0)` in force before the first arrival (`initial_input`), the robust sampler `nu`
/// and its claim `lambda |x_applied - x| <= delta`.
fn scenario(lambda: f64, delta: f64, nu: [f64; 4], x0: f64, d: f64) -> String {
    let [n0, n1, n2, n3] = nu;
    format!(
        "name = \"scalar-delay\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"u\"]\n\
         [controller]\nlaw = [\"-{lambda:e}*x\"]\n\
         [simulation]\nhorizon = {:e}\nrtol = 1e-10\natol = 1e-12\n\
         [initial_conditions]\npoints = [[{x0:e}]]\n\
         [network]\ndelay = {d:e}\ninitial_input = [{:e}]\n\
         [[strategy]]\nname = \"robust\"\nkind = \"robust\"\nnu = [{n0:e}, {n1:e}, {n2:e}, {n3:e}]\nL = {lambda:e}\ndelta = {delta:e}\n",
        4.0 / lambda,
        -lambda * x0,
    )
}

/// The largest `L |x_applied - x| / delta` that `verify` measured over the run.
fn measured_ratio(text: &str) -> f64 {
    let p = support::problem(text);
    let o = VerifyOptions { samples: 0, paths: 0, seed: 1, threads: Some(1) };
    let v = verify(&p, &o, &|| {}).expect("verify runs");
    assert_eq!(v.len(), 1);
    v[0].worst.as_ref().expect("one run").ratio
}

#[test]
fn simulated_loop_keeps_the_claim_at_d_max_and_breaks_it_at_one_and_a_half() {
    let mut rng = Rng(29);
    let (mut tried, mut broken, mut tightest) = (0, 0, 0.0f64);
    for _ in 0..24 {
        let lambda = rng.range(0.5, 5.0);
        let delta = rng.range(0.1, 1.0);
        let rule = TuningRule::new(lambda, 1.0, 0.0, delta, 0.0).unwrap();
        let nu0 = rng.range(0.05, 0.5) * delta;
        let nu1 = lambda * rng.range(0.7, 1.5);
        let nu3 = nu0 / (nu1 * rng.range(0.02, 1.0) / lambda).exp_m1();
        let (s, _) = min_nu2(&rule, nu0, nu1, nu3).unwrap();
        let [_, _, nu2, _] = s.nu();
        let s = Universal::new([nu0, nu1, nu2 * rng.range(1.0, 3.0), nu3]).unwrap();
        // On |x| <= 1 (the loop never leaves it from |x0| <= 1: M1 = 1).
        let Some(m) = max_delay(&rule, &s, 0, 1.0).unwrap() else { continue };
        tried += 1;
        let mut above = 0.0f64;
        for x0 in [1.0, 0.3] {
            let at = measured_ratio(&scenario(lambda, delta, s.nu(), x0, m.d_max));
            // The guarantee, up to verify's own slack on the ratio (1e-9) and the
            // integrator's tolerances (rtol 1e-10).
            assert!(at <= 1.0 + 1e-8, "ratio {at} at d_max = {} for nu = {:?}, x0 = {x0}", m.d_max, s.nu());
            tightest = tightest.max(at);
            above = above.max(measured_ratio(&scenario(lambda, delta, s.nu(), x0, 1.5 * m.d_max)));
        }
        if above > 1.0 + 1e-8 {
            broken += 1;
        }
    }
    println!("tried {tried}, tightest simulated ratio at d_max {tightest}, broken at 1.5 d_max: {broken}");
    assert!(tried >= 12, "only {tried} tunings met the rule");
    assert!(broken > 0, "1.5 d_max never broke the claim (tightest ratio at d_max {tightest})");
}

#[test]
fn verify_runs_a_random_network_also_at_its_bounds() {
    // A tuning of the scalar loop and a delay drawn in [0, D]: verify runs it as written and
    // with every delay at D, which is exactly the run with the constant delay D.
    let (lambda, delta, nu) = (2.0, 0.5, [0.1, 2.0, 1.0, 0.05]);
    let d = 0.02;
    let uniform = scenario(lambda, delta, nu, 1.0, d).replace(&format!("delay = {d:e}"), &format!("delay = {{ min = 0.0, max = {d:e} }}"));
    let o = VerifyOptions { samples: 0, paths: 0, seed: 1, threads: Some(1) };
    let v = verify(&support::problem(&uniform), &o, &|| {}).unwrap();
    assert_eq!(v[0].runs, 2, "as written and at its bounds");
    let constant = measured_ratio(&scenario(lambda, delta, nu, 1.0, d));
    let worst = v[0].worst.as_ref().unwrap();
    // The seeded uniform delays stay below D, so the run at the bounds is the worst here, and
    // it is the constant-delay run to the bit.
    assert_eq!(worst.ratio, constant);
    assert!(worst.parameters.ends_with("the network at its bounds"), "{}", worst.parameters);
}
