//! SOS search tests (need the `sos` feature and the system OpenBLAS).
#![cfg(feature = "sos")]

use selftrig_sos::{check, is_sos, lyapunov, prove_certificate, to_json, to_text, CertStatus, Options, Poly};

fn scenario(states: &str, inputs: &str, dynamics: &str, law: &str, params: &str) -> selftrig::model::Model {
    let text = format!(
        r#"name = "lin"
[model]
states = {states}
inputs = {inputs}
dynamics = {dynamics}
{params}
[controller]
law = {law}
[simulation]
horizon = 1.0
[initial_conditions]
points = [[1.0{extra}]]
[[strategy]]
kind = "continuous"
"#,
        extra = if states.contains(',') { ", 0.0" } else { "" }
    );
    selftrig::scenario::from_str(&text, "lin.toml").unwrap().model
}

/// Scalar plant `xdot = eta x + u`, `u = -3 x`, `eta` in `[0, 1]`: the loop is
/// `xdot = (eta - 3) x`. With `c1 = 1` and `Vdot <= -c3 x^2`, `c3 = 8`: `V = p(eta) x^2` with
/// `p >= 1` and `p(eta) >= 8 / (2 (3 - eta))`, maximal at `eta = 1`: `min c2 = 2`.
#[test]
fn scalar_plant_closed_form() {
    let model = scenario(r#"["x"]"#, r#"["u"]"#, r#"["eta*x + u"]"#, r#"["-3*x"]"#, "[model.parameters.eta]\nnominal = 0.5\nrange = [0.0, 1.0]\n");
    let opts = Options { decay: 8.0, samples: 20_000, ..Options::default() };
    let cert = lyapunov(&model, 2.0, 2, &opts).unwrap();
    println!("{}", to_text(&cert, 6));
    assert_eq!(cert.decay_power, 2);
    assert_eq!(cert.status, CertStatus::Certified, "{}", to_text(&cert, 6));
    // tolerance: solver accuracy 1e-8 relative plus the 1e-4 safety margin
    assert!((cert.c2 - 2.0).abs() < 3e-4, "c2 = {}", cert.c2);
    // the back-off's V: at the binding eta = 1 the coefficient lies in [c3 / 4, c2]
    let p1 = cert.v.eval(&[1.0, 1.0]);
    assert!(p1 >= cert.c3 / 4.0 - 1e-9 && p1 <= cert.c2 + 1e-9, "{p1}");
    let proof = cert.proof.as_ref().unwrap();
    assert!(proof.proved(), "{proof:?}");
    assert_eq!(proof.constraints.iter().map(|c| c.name.as_str()).collect::<Vec<_>>(), ["lower", "upper", "decay", "gradient"]);
}

/// Soundness: the scalar plant's certificate with `V` lowered so that `V - c1 x^2 = -0.01` at
/// the known point `eta = 0, x = 1` is never proved (the lower inequality fails), nor
/// certified; the certificate as found is proved again by the same route.
#[test]
fn a_perturbed_certificate_is_never_certified() {
    let model = scenario(r#"["x"]"#, r#"["u"]"#, r#"["eta*x + u"]"#, r#"["-3*x"]"#, "[model.parameters.eta]\nnominal = 0.5\nrange = [0.0, 1.0]\n");
    let opts = Options { decay: 8.0, samples: 20_000, ..Options::default() };
    let cert = lyapunov(&model, 2.0, 2, &opts).unwrap();
    assert_eq!(cert.status, CertStatus::Certified, "{}", to_text(&cert, 6));
    assert!(prove_certificate(&model, &cert, &opts).unwrap().proved());
    let mut bad = cert.clone();
    let gap = bad.v.eval(&[0.0, 1.0]) - bad.c1 + 0.01;
    bad.v.add_term(vec![0, 2], -gap);
    assert!(bad.v.eval(&[0.0, 1.0]) - bad.c1 < -0.009, "the perturbation is a real violation");
    match prove_certificate(&model, &bad, &opts) {
        Ok(p) => {
            assert!(!p.proved(), "{p:?}");
            assert!(!p.constraints[0].proved(), "lower: {:?}", p.constraints[0]);
        }
        Err(e) => println!("no point: {e}"),
    }
    assert!(!check(&bad, &model, 20_000, 1).passed);
    // a decay constant a little too large (the binding eta = 1 allows 8 with this V) is not
    // proved either
    let mut fast = cert.clone();
    fast.c3 *= 1.01;
    if let Ok(p) = prove_certificate(&model, &fast, &opts) {
        assert!(!p.proved(), "{p:?}");
    }
}

/// `xdot = A x + B u`, `A = [[0, 1], [0, 0]]`, `B = I`, `u = K x` with `A + BK = -I`; with
/// `c3 = 4`: `V = x^T P x` needs `P >= I` and `Vdot = -2 x^T P x <= -4 |x|^2`, i.e.
/// `P >= 2 I`; `min c2 = lambda_max(P)` is then attained only by `P = 2 I`, the solution of
/// the Lyapunov equation `(A+BK)^T P + P (A+BK) = -Q` with the implied `Q = c3 I = 4 I`.
/// Tolerance `1e-4` on the coefficients (solver accuracy and the `1e-6` margin).
#[test]
fn linear_plant_matches_lyapunov_equation() {
    let model = scenario(r#"["x1", "x2"]"#, r#"["u1", "u2"]"#, r#"["x2 + u1", "u2"]"#, r#"["-x1 - x2", "-x2"]"#, "");
    let opts = Options { decay: 4.0, samples: 20_000, ..Options::default() };
    let cert = lyapunov(&model, 1.0, 2, &opts).unwrap();
    println!("{}", to_text(&cert, 6));
    assert_eq!(cert.status, CertStatus::Certified);
    let p = selftrig_sos::linalg::lyapunov_equation(&vec![vec![-1.0, 0.0], vec![0.0, -1.0]], &vec![vec![4.0, 0.0], vec![0.0, 4.0]]).unwrap();
    // The back-off's V (c3 lowered by 1%): P between (c3 / 2) I and c2 I, i.e. within 1% of
    // the Lyapunov equation's P = 2 I.
    for (e, want) in [([2, 0], p[0][0]), ([0, 2], p[1][1]), ([1, 1], 2.0 * p[0][1])] {
        assert!((cert.v.coeff(&e) - want).abs() < 0.021, "{e:?}: {} vs {want}", cert.v.coeff(&e));
    }
    assert!((cert.c2 - 2.0).abs() < 3e-4);
    assert!(cert.proof.as_ref().unwrap().proved());
}

#[test]
fn motzkin_is_not_sos() {
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let m = x.pow(4).mul(&y.pow(2)).add(&x.pow(2).mul(&y.pow(4))).sub(&x.pow(2).mul(&y.pow(2)).scale(3.0)).add(&Poly::constant(2, 1.0));
    assert_ne!(is_sos(&m), Ok(true));
    // and a true SOS is recognised: (x^2 - y)^2 + (x y + 1)^2
    let s = x.pow(2).sub(&y).pow(2).add(&x.mul(&y).add(&Poly::constant(2, 1.0)).pow(2));
    assert_eq!(is_sos(&s), Ok(true));
}

#[test]
fn rigid_body_radius_5() {
    let text = selftrig::examples::example("rigid-body").unwrap();
    let model = selftrig::scenario::from_str(text, "t").unwrap().model;
    for degree in [2, 4] {
        // Its time is measured by `cargo bench -p selftrig-sos --features sos --bench lyapunov`.
        let r = lyapunov(&model, 5.0, degree, &Options::default());
        match r {
            Ok(cert) => {
                println!("{}", to_text(&cert, 5));
                if degree == 4 {
                    assert_eq!(cert.status, CertStatus::Certified, "{}", to_text(&cert, 5));
                    assert!(cert.proof.as_ref().unwrap().proved());
                    assert_eq!(cert.decay_power, 4);
                    assert!(cert.m1() >= 2.414, "M1 = {}", cert.m1());
                    let j = to_json(&cert);
                    assert_eq!(j["variables"][0], "eta");
                    assert!(j["V"].as_array().unwrap().len() > 3);
                }
            }
            Err(e) => {
                println!("{e}");
                assert!(degree != 4, "{e}");
            }
        }
    }
}

/// The loop of `selftrig/tests/it/isochronous.rs` with constant sub-expressions (`cos(0.1)*x1`,
/// `2^3`): polynomial for the SOS search too. The full loop is linear, `x2' = -(1 + cos 0.1)
/// x1 - 2 x2` (the cubic terms cancel), and Hurwitz: a quadratic `V` is certified.
#[test]
fn constant_sub_expressions_are_polynomial_for_lyapunov() {
    let model = scenario(r#"["x1", "x2"]"#, r#"["u"]"#, r#"["x2", "-cos(0.1)*x1 + x1^3/6 + u"]"#, r#"["-x1 - 2*x2 - x1^3/2^3*4/3"]"#, "");
    // A decay well inside what the loop allows and a margin for the solver's residuals.
    let opts = Options { decay: 0.5, margin: 1e-4, samples: 20_000, ..Options::default() };
    let cert = lyapunov(&model, 1.0, 2, &opts).unwrap();
    assert_eq!(cert.decay_power, 2);
    assert_eq!(cert.status, CertStatus::Certified, "{}", to_text(&cert, 6));
}
