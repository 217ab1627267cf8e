//! `certify` never proves what the simulator or a closed form contradicts: one test per class
//! of scenario feature the proof engine once ignored (a jump of the field at the origin, the
//! quantizer, the controller-side sampler, the input before the first packet, a plant
//! undefined in part of the region). Each claim below is false, by a closed form given in the
//! test; the verdict must not be `proved`, and a refutation's witness must be a real violation.

use selftrig::certify::{certify, CertifyOptions, StrategyCertificate, Verdict};

/// A scalar loop `x' = f`, `u = law`, under one `homogeneous` sampler (`alpha = 0`: the hold
/// is `tau_star` everywhere) with the given rule keys, and an optional `[network]`.
fn scalar(f: &str, law: &str, rule: &str, network: &str) -> selftrig::scenario::Problem {
    let text = format!(
        r#"name = "scalar"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["{f}"]
[controller]
law = ["{law}"]
[simulation]
horizon = 1.0
rtol = 1e-10
atol = 1e-12
[initial_conditions]
points = [[0.5]]
[[strategy]]
name = "h"
kind = "homogeneous"
alpha = 0.0
{rule}
{network}
"#
    );
    selftrig::scenario::from_str(&text, "scalar.toml").unwrap()
}

fn options(radius: f64) -> CertifyOptions {
    CertifyOptions { max_boxes: 3000, threads: Some(1), ..CertifyOptions::new(radius) }
}

fn only(p: &selftrig::scenario::Problem, radius: f64) -> StrategyCertificate {
    let r = certify(p, &options(radius)).unwrap();
    assert!(r.skipped.is_empty(), "{:?}", r.skipped);
    r.strategies[0].clone()
}

/// Not proved, and a witness (if any) above the claim.
fn not_proved(s: &StrategyCertificate) {
    assert_ne!(s.verdict, Verdict::Proved, "a false claim was proved: {s:?}");
    if let Some(w) = &s.witness {
        assert!(w.ratio > 1.0, "{w:?}");
    }
}

#[test]
fn a_jump_at_the_origin_is_not_differentiated_away() {
    // x' = -x_k + 0.5 sign(x): from x_k = 0.001 the deviation is exactly 0.499 t while x > 0,
    // so at t = 0.01 it is 0.00499 against 0.5 |x| = 0.5 * 0.00599: ratio 1.666.
    let rule = "tau_star = 0.01\nrule = \"relative\"\nc = 0.5";
    let (e, x) = (0.499 * 0.01, 0.001 + 0.499 * 0.01);
    assert!(e / (0.5 * x) > 1.6);
    for law in ["-x", "-x - 0.2*sign(x)"] {
        let s = only(&scalar("u + 0.5*sign(x)", law, rule, ""), 1.0);
        not_proved(&s);
        if s.verdict == Verdict::Undecided {
            assert!(s.reasons.iter().any(|r| r.contains("sign")), "{:?}", s.reasons);
        }
    }
}

#[test]
fn the_quantizer_is_modelled() {
    // x' = u, u = -x with the uniform quantizer of step 0.1: from x_k = 0.04 the plant holds
    // q(x_k) = 0, so the deviation |q(x_k) - x(t)| = 0.04 at t = 0 already, above delta = 0.03.
    let rule = "tau_star = 0.01\nrule = \"lebesgue\"\ndelta = 0.03";
    let p = scalar("u", "-x", rule, "[network]\nquantization = { step = 0.1 }");
    let s = only(&p, 1.0);
    not_proved(&s);
    assert!(s.model.contains("uniform quantizer of step 0.1"), "{}", s.model);
    // Without the quantizer the same claim holds: |e| <= |x_k| t <= 0.01 (radius 1).
    let plain = only(&scalar("u", "-x", rule, ""), 1.0);
    assert_eq!(plain.verdict, Verdict::Proved, "{plain:?}");
}

#[test]
fn a_quantized_claim_is_proved_when_it_holds() {
    // x' = u, u = -x, step 0.01, hold 0.01, delta = 0.02: |q(x_k) - x(t)| <= 0.005 + |u| t
    // <= 0.005 + (1 + 0.005) 0.01 = 0.01505 on |x_k| <= 1.
    let rule = "tau_star = 0.01\nrule = \"lebesgue\"\ndelta = 0.02";
    let p = scalar("u", "-x", rule, "[network]\nquantization = { step = 0.01 }");
    let s = only(&p, 1.0);
    assert_eq!(s.verdict, Verdict::Proved, "{s:?}");
    assert!(s.worst_ratio.unwrap() >= 0.015 / 0.02 - 1e-9, "{s:?}");
}

#[test]
fn the_controller_side_sampler_waits_for_the_request() {
    // x' = u, u = -x, hold 0.1, delay 0.07 at the controller: the next sample comes at
    // max(0.1, 0.14) and its packet at 0.21; from x_k = 1 with the initial input -1,
    // x(t) = 1 - t, so |e(0.21)| = 0.21 > delta = 0.19.
    let rule = "tau_star = 0.1\nrule = \"lebesgue\"\ndelta = 0.19";
    let net = "[network]\ndelay = 0.07\nsampler = \"controller\"\ninitial_input = [-1.0]";
    let s = only(&scalar("u", "-x", rule, net), 1.0);
    not_proved(&s);
    assert!(s.model.contains("controller"), "{}", s.model);
}

#[test]
fn the_input_before_the_first_packet_is_modelled() {
    // x' = 3x + u, u = -4x, delay 0.019, no initial input: from x_0 = 1 the plant runs
    // open-loop until 0.019, so |e(0.019)| = e^0.057 - 1 = 0.0587 > delta = 0.048.
    let exact = (3.0f64 * 0.019).exp() - 1.0;
    assert!(exact > 0.058);
    let rule = "tau_star = 0.02\nrule = \"lebesgue\"\ndelta = 0.048";
    let s = only(&scalar("3*x + u", "-4*x", rule, "[network]\ndelay = 0.019"), 1.0);
    not_proved(&s);
    assert!(s.model.contains("initial input zero"), "{}", s.model);
}

#[test]
fn a_plant_undefined_in_part_of_the_region_is_not_proved() {
    // x^1.5 is not a real number for x < 0: every run from there fails at t = 0.
    let rule = "tau_star = 0.01\nrule = \"lebesgue\"\ndelta = 0.05";
    for f in ["u + 2*x^1.5", "u + sqrt(x)", "u + ln(1 + x)", "u + asin(2*x)"] {
        let s = only(&scalar(f, "-x", rule, ""), 1.0);
        not_proved(&s);
        assert!(s.reasons.iter().any(|r| r.contains("not defined")), "{f}: {:?}", s.reasons);
        assert!(s.proved_fraction > 0.0, "{f}: the part where the plant is defined is still proved: {s:?}");
    }
}

#[test]
fn a_sweep_beyond_the_range_is_covered() {
    // x' = a x + u, u = -x, hold 0.1, delta = 0.15: for a in [0, 0.5] the deviation from
    // x_k = 1 is at most 1 - e^-0.1 = 0.095; the sweep's a = 3 gives e^0.2 - 1 = 0.221.
    assert!((0.2f64).exp() - 1.0 > 0.15 && 1.0 - (-0.1f64).exp() < 0.15);
    let rule = "tau_star = 0.1\nrule = \"lebesgue\"\ndelta = 0.15";
    let param = "[model.parameters.a]\nnominal = 0.0\nrange = [0.0, 0.5]";
    let plain = only(&scalar("a*x + u", "-x", rule, param), 1.0);
    assert_eq!(plain.verdict, Verdict::Proved, "{plain:?}");
    let swept = only(&scalar("a*x + u", "-x", rule, &format!("{param}\n[sweep]\na = [0.2, 3.0]")), 1.0);
    not_proved(&swept);
    assert_eq!(swept.verdict, Verdict::Refuted, "the sweep's case is simulated as a witness: {swept:?}");
}

#[test]
fn a_timing_table_leaves_out_boxes_where_the_controller_is_undefined() {
    // kappa = 0.3 sqrt(x + 0.01) is NaN for x < -0.01: a run from there fails at t = 0, so
    // no box reaching there may get a tau_lo (the soundness fuzzer's reproducer, in one state).
    use selftrig::certify::timing::{timing_table, TimingOptions, Why};
    let p = scalar("u", "0.3*sqrt(x + 0.01)", "tau_star = 0.01\nrule = \"lebesgue\"\ndelta = 0.05", "");
    let o = TimingOptions { depth: 4, cap: 0.5, order: 4, ..TimingOptions::new(1.0) };
    let t = timing_table(&p, selftrig::certify::Claim::Deviation { limit: 0.05 }, &o).unwrap();
    assert!(!t.table.regions.is_empty());
    for r in &t.table.regions {
        assert!(r.lower[0] >= -0.01, "a region reaching x < -0.01: {r:?}");
    }
    assert!(t.left_out.iter().any(|l| l.why == Why::Undefined), "{:?}", t.left_out);
}

#[test]
fn an_actual_value_outside_the_range_is_in_the_proof() {
    // x' = a x - 3 x_k with the plant's a = -20, outside its declared range [0.5, 1.5] (a
    // warning, not an error): after 0.1 s, x = x_k (1 + (a - 3)/a (e^{a t} - 1)) = 0.0057 x_k
    // and the deviation is 0.994 |x_k|, far above 0.5 |x|. Inside the range the claim holds
    // (ratio at most 0.69), so a proof over the range alone would be false for the plant run.
    let text = r#"name = "outside"
[model]
states = ["x"]
inputs = ["u"]
dynamics = ["a*x + u"]
[model.parameters.a]
nominal = 1.0
actual = -20.0
range = [0.5, 1.5]
[controller]
law = ["-3*x"]
[simulation]
horizon = 1.0
[initial_conditions]
points = [[0.5]]
[[strategy]]
name = "h"
kind = "homogeneous"
alpha = 0.0
tau_star = 0.1
rule = "relative"
c = 0.5
"#;
    let p = selftrig::scenario::from_str(text, "outside.toml").unwrap();
    let a: f64 = -20.0;
    let x = 1.0 + (a - 3.0) / a * ((a * 0.1).exp() - 1.0);
    assert!((1.0 - x) / (0.5 * x) > 100.0, "the closed form's ratio");
    not_proved(&only(&p, 1.0));
}
