//! The Lipschitz constant `L = max_eta L_{f,u} L_{kappa,x}` of Lemma 1 against closed forms,
//! against dense sampling with hand-written Jacobians, on the rigid body, and its errors.

use selftrig::design::lipschitz::{disturbance_bounds, lipschitz, LipschitzError, LipschitzReport, LipschitzSettings};
use selftrig::expr::{compile, parse, Interval, Jumps};
use selftrig::model::Model;
use selftrig::scenario::from_str;
use selftrig::seeded::SplitMix64;

/// A scenario around a model: `model` is the `[model]` table body (without the header),
/// `extra` any further tables (parameters, disturbances).
fn scenario(model: &str, law: &str, extra: &str) -> selftrig::scenario::Problem {
    let text = format!(
        "name = \"t\"\n[model]\n{model}\n{extra}\n[controller]\nlaw = {law}\n[simulation]\nhorizon = 1.0\n\
         [initial_conditions]\nsphere = {{ radius = 1.0, count = 1 }}\n[[strategy]]\nname = \"c\"\nkind = \"continuous\"\n"
    );
    from_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
}

/// Largest eigenvalue of the symmetric 2 x 2 matrix `[[a, b], [b, d]]`.
fn lmax2(a: f64, b: f64, d: f64) -> f64 {
    0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt()
}

/// `||M||_2` for a matrix with two rows (via the closed form of `M M^T`).
fn norm_2rows(r1: &[f64], r2: &[f64]) -> f64 {
    let dot = |p: &[f64], q: &[f64]| p.iter().zip(q).map(|(a, b)| a * b).sum::<f64>();
    lmax2(dot(r1, r1), dot(r1, r2), dot(r2, r2)).sqrt()
}

fn uniform_in_ball(rng: &mut SplitMix64, n: usize, r: f64) -> Vec<f64> {
    loop {
        let x: Vec<f64> = (0..n).map(|_| r * (2.0 * rng.uniform() - 1.0)).collect();
        if x.iter().map(|v| v * v).sum::<f64>() <= r * r {
            return x;
        }
    }
}

fn check_bracket(name: &str, b: &selftrig::design::lipschitz::Bound, exact: f64, tol: f64) {
    // `exact` is itself computed in floating point: allow it a few ulps.
    assert!(b.lower <= exact * (1.0 + 1e-13), "{name}: lower {} > exact {exact}", b.lower);
    assert!(b.upper >= exact * (1.0 - 1e-13), "{name}: upper {} < exact {exact}", b.upper);
    assert!(b.lower >= exact * (1.0 - tol), "{name}: lower {} not within {tol} of {exact}", b.lower);
    assert!(b.upper <= exact * (1.0 + tol), "{name}: upper {} not within {tol} of {exact}", b.upper);
    assert!(b.lower <= b.upper && b.converged, "{name}: {b}");
}

#[test]
fn linear_plant_gives_norm_b_times_norm_k() {
    // xdot = A x + B u (A depends on eta), u = K x; B is 3 x 2, K is 2 x 3.
    let b = [[1.0, 0.5], [0.0, 2.0], [1.0, -1.0]];
    let k = [[-1.0, -2.0, 0.5], [0.3, -1.0, -1.5]];
    let p = scenario(
        "states = [\"x1\", \"x2\", \"x3\"]\ninputs = [\"u1\", \"u2\"]\n\
         dynamics = [\"x2 + u1 + 0.5*u2\", \"-eta*x1 + 2*u2\", \"x1 - x3 + u1 - u2\"]\n\
         [model.parameters.eta]\nnominal = 1.0\nrange = [0.5, 3.0]",
        "[\"-x1 - 2*x2 + 0.5*x3\", \"0.3*x1 - x2 - 1.5*x3\"]",
        "",
    );
    // ||B||: B^T B is 2 x 2; ||K||: K K^T is 2 x 2.
    let col = |j: usize| [b[0][j], b[1][j], b[2][j]];
    let norm_b = norm_2rows(&col(0), &col(1));
    let norm_k = norm_2rows(&k[0], &k[1]);
    for r in [0.5, 3.0] {
        let rep = lipschitz(&p.model, &[], &LipschitzSettings::new(r)).unwrap();
        check_bracket("L_fu", &rep.l_fu, norm_b, 1e-12);
        check_bracket("L_kx", &rep.l_kx, norm_k, 1e-12);
        check_bracket("L", &rep.l, norm_b * norm_k, 1e-12);
        // kappa_j is linear: its range over the ball is [-R |K_j|, R |K_j|].
        for (j, row) in k.iter().enumerate() {
            let ext = r * row.iter().map(|v| v * v).sum::<f64>().sqrt();
            let (lo, hi) = rep.u_hull[j];
            let (alo, ahi) = rep.u_attained[j];
            assert!(lo <= -ext && hi >= ext, "{:?} vs {ext}", rep.u_hull[j]);
            assert!(alo >= -ext * (1.0 + 1e-12) && ahi <= ext * (1.0 + 1e-12));
            assert!(lo <= alo && ahi <= hi);
            assert!(hi - lo <= (1.0 + rep.factor_tol) * (ahi - alo) * (1.0 + 1e-12), "{:?}", rep.u_hull[j]);
        }
    }
}

/// `f = [x2, p u]`, `u = -x1^3 - x2`, `p in [1, 2]`: `||df/du|| = p <= 2`,
/// `||dkappa/dx|| = sqrt(9 x1^4 + 1) <= sqrt(9 R^4 + 1)`.
fn cubic() -> selftrig::scenario::Problem {
    scenario(
        "states = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"p*u\"]\n\
         [model.parameters.p]\nnominal = 1.5\nrange = [1.0, 2.0]",
        "[\"-x1^3 - x2\"]",
        "",
    )
}

#[test]
fn cubic_controller_with_known_constants() {
    let p = cubic();
    for (r, tol) in [(1.5, 0.05), (1.5, 0.01), (0.3, 0.05)] {
        let s = LipschitzSettings { tol, ..LipschitzSettings::new(r) };
        let rep = lipschitz(&p.model, &[], &s).unwrap();
        let kx = (9.0 * r * r * r * r + 1.0f64).sqrt();
        check_bracket("L_fu", &rep.l_fu, 2.0, rep.factor_tol);
        check_bracket("L_kx", &rep.l_kx, kx, rep.factor_tol);
        check_bracket("L", &rep.l, 2.0 * kx, tol);
        assert!(rep.l.gap <= tol);
        assert_eq!(rep.l_fu.lower_eta, vec![2.0]);
        // The argmax of ||dkappa/dx|| is at x = (±R, 0).
        assert!((rep.l_kx.lower_at[0].abs() - r).abs() <= 0.05 * r && rep.l_kx.lower_at[1].abs() <= 0.2 * r);
        // The worst box of L_kx touches x1 = ±R.
        let (a, b) = rep.l_kx.upper_at[0];
        assert!(a <= -0.9 * r || b >= 0.9 * r, "{:?}", rep.l_kx.upper_at);
    }
}

/// `||df/du||` and `||dkappa/dx||` by hand for the model of [`rich`].
fn rich_jacobian_norms(x: &[f64], u: f64, w: f64, eta: f64, xk: &[f64]) -> (f64, f64) {
    let dfdu = [0.1 * x[0], eta * (1.0 + 0.5 * x[1].sin()) + 0.4 * u + 0.3 * w];
    let dkdx = [-1.0 - 0.3 * xk[1], -2.0 - 0.3 * xk[0]];
    (dfdu[0].hypot(dfdu[1]), dkdx[0].hypot(dkdx[1]))
}

/// A plant whose `df/du` depends on the state, the input, the disturbance and the parameter,
/// and whose controller reads the parameter (nominal 1).
fn rich() -> selftrig::scenario::Problem {
    scenario(
        "states = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndisturbances = [\"w\"]\n\
         dynamics = [\"x2 + 0.1*x1*u\", \"eta*(1 + 0.5*sin(x2))*u + 0.2*u^2 + 0.3*w*u - x1\"]\n\
         [model.parameters.eta]\nnominal = 1.0\nactual = 1.5\nrange = [0.5, 2.0]",
        "[\"-x1/eta - 2*x2 - 0.3*x1*x2\"]",
        "[disturbances.w]\nbound = 0.2\n",
    )
}

#[test]
fn upper_bound_is_never_below_sampled_values() {
    let r = 1.5;
    let p = rich();
    let wb = disturbance_bounds(&p.disturbances);
    assert_eq!(wb, vec![0.2]);
    let rep = lipschitz(&p.model, &wb, &LipschitzSettings::new(r)).unwrap();
    assert!(rep.l.converged && rep.l.gap <= 0.05, "{rep}");
    let mut rng = SplitMix64(2024);
    let kappa = compile("-x1/1 - 2*x2 - 0.3*x1*x2", &["x1", "x2"]).unwrap();
    let mut max_fu: f64 = 0.0;
    let mut max_kx: f64 = 0.0;
    for _ in 0..10_000 {
        let x = uniform_in_ball(&mut rng, 2, r);
        let xk = uniform_in_ball(&mut rng, 2, r);
        // An input the loop applies: kappa at some state of the ball.
        let u = kappa.eval(&uniform_in_ball(&mut rng, 2, r));
        let (lo, hi) = rep.u_hull[0];
        assert!(lo <= u && u <= hi);
        let w = 0.2 * (2.0 * rng.uniform() - 1.0);
        let eta = 0.5 + 1.5 * rng.uniform();
        let (nf, nk) = rich_jacobian_norms(&x, u, w, eta, &xk);
        assert!(nf <= rep.l_fu.upper, "{nf} > {}", rep.l_fu.upper);
        assert!(nk <= rep.l_kx.upper, "{nk} > {}", rep.l_kx.upper);
        assert!(nf * nk <= rep.l.upper, "{} > {}", nf * nk, rep.l.upper);
        max_fu = max_fu.max(nf);
        max_kx = max_kx.max(nk);
    }
    // The lower estimates are attained values: at least as good as random sampling, up to the
    // random sampling's luck of hitting the corners of U (it samples U through kappa).
    assert!(rep.l_kx.lower >= max_kx * (1.0 - 1e-9), "{} < {max_kx}", rep.l_kx.lower);
    assert!(rep.l_fu.lower >= 0.95 * max_fu, "{} vs {max_fu}", rep.l_fu.lower);
    // The lower estimate of L_fu is attained at an input inside the attained range of kappa.
    let (alo, ahi) = rep.u_attained[0];
    assert!(alo <= rep.l_fu.lower_u[0] && rep.l_fu.lower_u[0] <= ahi);
    let (nf, nk) = rich_jacobian_norms(&rep.l_fu.lower_at, rep.l_fu.lower_u[0], rep.l_fu.lower_w[0], rep.l_fu.lower_eta[0], &rep.l_kx.lower_at);
    assert!((nf - rep.l_fu.lower).abs() <= 1e-12 * nf && (nk - rep.l_kx.lower).abs() <= 1e-12 * nk);
}

fn rigid_body_norms(x: &[f64]) -> f64 {
    let (x1, x2, x3) = (x[0], x[1], x[2]);
    norm_2rows(&[-x2 - 1.0, -x1 - 2.0 * x3, -2.0 * x2 - 1.0], &[2.0 * x2 * x3, 2.0 * x1 * x3 - 1.0, 2.0 * x1 * x2 + 6.0 * x3])
}

fn rigid_body(radius: f64, max_boxes: usize) -> (LipschitzReport, std::time::Duration) {
    let p = from_str(selftrig::examples::example("rigid-body").unwrap(), "rigid-body.toml").unwrap();
    let s = LipschitzSettings { max_boxes, ..LipschitzSettings::new(radius) };
    let t = std::time::Instant::now();
    let rep = lipschitz(&p.model, &disturbance_bounds(&p.disturbances), &s).unwrap();
    (rep, t.elapsed())
}

#[test]
fn rigid_body_radius_5() {
    let (rep, took) = rigid_body(5.0, 200_000);
    println!("rigid body, R = 5, {took:?}:\n{rep}");
    assert!(rep.l.lower <= rep.l.upper);
    assert!(rep.l.converged && rep.l.gap <= 0.05, "{rep}");
    // df/du = [[1, 0], [0, 1], [0, 0]]: exactly 1.
    assert_eq!(rep.l_fu.lower, 1.0);
    assert!(rep.l_fu.upper >= 1.0 && rep.l_fu.upper <= 1.0 + 1e-14);
    // The lower estimate is attained where it says, and lies in the ball.
    let x = &rep.l_kx.lower_at;
    assert!(x.iter().map(|v| v * v).sum::<f64>() <= 25.0 * (1.0 + 1e-15));
    assert!((rigid_body_norms(x) - rep.l_kx.lower).abs() <= 1e-12 * rep.l_kx.lower);
    // A dense independent search puts the maximum at 42.9122 (on the sphere); the paper's
    // L = 61.1945 is a valid but looser bound.
    assert!((rep.l.lower - 42.9122).abs() <= 1e-3, "{}", rep.l.lower);
    assert!(rep.l.upper < 61.1945);
    // No sampled value exceeds the upper bound.
    let mut rng = SplitMix64(9);
    for _ in 0..10_000 {
        let x = uniform_in_ball(&mut rng, 3, 5.0);
        assert!(rigid_body_norms(&x) <= rep.l_kx.upper);
    }
    // Seconds, not minutes, even unoptimised.
    assert!(took.as_secs_f64() < 60.0, "{took:?}");
}

#[test]
fn rigid_body_small_budget_reports_not_converged() {
    let (rep, _) = rigid_body(5.0, 50);
    assert!(!rep.l.converged && !rep.l_kx.converged);
    assert!(rep.l.lower <= rep.l.upper && rep.l.gap > 0.05 && rep.l.boxes <= 2 * 51);
    assert!(rep.to_string().contains("box budget exhausted"), "{rep}");
    // Still a true bound: every sampled value lies below it.
    let mut rng = SplitMix64(10);
    for _ in 0..2_000 {
        let x = uniform_in_ball(&mut rng, 3, 5.0);
        assert!(rigid_body_norms(&x) <= rep.l_kx.upper);
    }
}

#[test]
fn same_seed_same_report() {
    let p = rich();
    let s = LipschitzSettings::new(1.0);
    let a = lipschitz(&p.model, &[0.2], &s).unwrap();
    let b = lipschitz(&p.model, &[0.2], &s).unwrap();
    assert_eq!(a, b);
}

#[test]
fn errors() {
    let p = cubic();
    let m = &p.model;
    for r in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let e = lipschitz(m, &[], &LipschitzSettings::new(r)).unwrap_err();
        assert!(matches!(e, LipschitzError::Radius(_)), "{e}");
        assert!(e.to_string().contains("radius"));
    }
    for tol in [0.0, -0.1, f64::NAN] {
        let e = lipschitz(m, &[], &LipschitzSettings { tol, ..LipschitzSettings::new(1.0) }).unwrap_err();
        assert!(matches!(e, LipschitzError::Tolerance(_)), "{e}");
    }
    // Disturbance bounds: one per channel, finite, nonnegative.
    let e = lipschitz(m, &[0.1], &LipschitzSettings::new(1.0)).unwrap_err();
    assert_eq!(e, LipschitzError::DisturbanceCount { expected: 0, got: 1 });
    let rich = rich();
    let e = lipschitz(&rich.model, &[-0.1], &LipschitzSettings::new(1.0)).unwrap_err();
    assert!(matches!(e, LipschitzError::DisturbanceBound { .. }), "{e}");
    assert!(e.to_string().contains("`w`"));

    // No inputs.
    let no_inputs = Model {
        states: vec!["x".into()],
        inputs: vec![],
        disturbances: vec![],
        parameters: vec![],
        dynamics: vec![compile("-x", &["x"]).unwrap()],
        controller: vec![],
        dynamics_src: vec!["-x".into()],
        controller_src: vec![],
    };
    let e = lipschitz(&no_inputs, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert_eq!(e, LipschitzError::NoInputs);
    assert!(e.to_string().contains("no inputs"));

    // Dynamics undefined on part of the ball: the message names the expression, the function,
    // its argument's interval and the box (before any Jacobian entry is evaluated).
    let p = scenario("states = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"sqrt(x1 - 0.5)*u\"]", "[\"-x1 - x2\"]", "");
    let e = lipschitz(&p.model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    let msg = e.to_string();
    assert!(matches!(e, LipschitzError::Undefined { .. }), "{msg}");
    assert!(msg.contains("dynamics of `x2` = `sqrt(x1 - 0.5)*u`") && msg.contains("sqrt of [-0.5, -0.5]") && msg.contains("at x1 = 0, x2 = 0, u = "), "{msg}");

    // A controller derivative that blows up at the origin.
    let p = scenario("states = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"u\"]", "[\"-x1 - x2 - abs(x1)^0.5\"]", "");
    let e = lipschitz(&p.model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert!(e.to_string().contains("dkappa/dx entry d(u)/d(x1)"), "{e}");

    // A hand-built model whose source does not parse.
    let mut bad = cubic().model;
    bad.controller_src[0] = "-x1^3 - ".into();
    let e = lipschitz(&bad, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert!(matches!(e, LipschitzError::Expression { .. }), "{e}");
    assert!(e.to_string().contains("control law `u`"), "{e}");
    bad.controller_src.push("x1".into());
    let e = lipschitz(&bad, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert_eq!(e, LipschitzError::ModelShape { what: "controller_src", expected: 1, got: 2 });
}

/// Timings and gaps of the rigid body at several tolerances (run with
/// `cargo test --release -p selftrig --test it lipschitz:: -- --ignored --nocapture`).
#[test]
#[ignore]
fn rigid_body_timings() {
    let p = from_str(selftrig::examples::example("rigid-body").unwrap(), "rigid-body.toml").unwrap();
    for (r, tol) in [(1.0, 0.05), (5.0, 0.05), (5.0, 0.01), (5.0, 0.001), (5.0, 1e-4)] {
        let s = LipschitzSettings { tol, ..LipschitzSettings::new(r) };
        let t = std::time::Instant::now();
        let rep = lipschitz(&p.model, &[], &s).unwrap();
        println!(
            "R = {r}, tol = {tol}: {:.6} <= L <= {:.6}, gap {:.4}%, {} + {} boxes, converged {}, {:?}",
            rep.l.lower,
            rep.l.upper,
            100.0 * rep.l.gap,
            rep.l.boxes,
            rep.u_boxes,
            rep.l.converged,
            t.elapsed()
        );
    }
}

/// The messages (derived with thiserror) name the data of each variant; an expression error
/// carries the parser's error as its source, with a caret under the position.
#[test]
fn error_messages() {
    use std::error::Error;
    let cases = [
        (LipschitzError::Radius(-1.0), "the radius must be positive and finite, got -1"),
        (LipschitzError::Tolerance(0.0), "the tolerance must be positive and finite, got 0"),
        (LipschitzError::NoInputs, "the model has no inputs: L = L_fu L_kappa,x of Lemma 1 is not defined"),
        (LipschitzError::ModelShape { what: "dynamics_src", expected: 3, got: 2 }, "the model's `dynamics_src` has 2 expression(s), expected 3"),
        (LipschitzError::DisturbanceCount { expected: 1, got: 2 }, "2 disturbance bound(s) given, but the model has 1 disturbance channel(s)"),
        (LipschitzError::DisturbanceBound { name: "w".into(), value: f64::NAN }, "the bound of disturbance `w` must be finite and >= 0, got NaN"),
        (LipschitzError::ParameterRange { name: "eta".into(), lo: 2.0, hi: 1.0 }, "the range [2, 1] of parameter `eta` must be finite with lo <= hi"),
        (LipschitzError::NotEvaluable { what: "entry".into(), at: "at x = 1".into() }, "entry cannot be evaluated at x = 1"),
        (
            LipschitzError::Undefined {
                what: "f".into(),
                undefined: Box::new(compile("sqrt(x)", &["x"]).unwrap().undefined_on(&[Interval::new(-1.0, 0.0)]).unwrap()),
                at: "on the box x in [-1, 0]".into(),
            },
            "f may be undefined on the region: sqrt of [-1, 0]: the argument can be negative, on the box x in [-1, 0]",
        ),
        (
            LipschitzError::Discontinuous {
                what: "f".into(),
                jump: Box::new(Jumps::new(&parse("sign(x)").unwrap(), &["x"]).unwrap().on(&[Interval::new(-1.0, 0.0)]).unwrap()),
                at: "on the box x in [-1, 0]".into(),
            },
            "f may be discontinuous on the region: sign(x) may jump: its argument can be 0 (it lies in [-1, 0]), \
             on the box x in [-1, 0]; a jump has no finite Lipschitz constant",
        ),
    ];
    for (e, msg) in cases {
        assert_eq!(e.to_string(), msg);
        assert!(e.source().is_none());
    }
    let mut bad = cubic().model;
    bad.controller_src[0] = "-x1^3 - ".into();
    let e = lipschitz(&bad, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    let LipschitzError::Expression { error, .. } = &e else { panic!("{e}") };
    assert_eq!(e.to_string(), format!("control law `u` `-x1^3 - `: {error}\n{}", error.caret("-x1^3 - ")));
    assert_eq!(e.source().map(|s| s.to_string()), Some(error.to_string()));
}

/// A one-state plant with the given dynamics and law.
fn scalar(dynamics: &str, law: &str, extra: &str) -> selftrig::scenario::Problem {
    scenario(&format!("states = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"{dynamics}\"]{extra}"), &format!("[\"{law}\"]"), "")
}

#[test]
fn a_field_that_may_jump_gets_no_finite_l() {
    // sign(x) jumps at x = 0, inside every ball: Lemma 1 needs f Lipschitz in x and u.
    let p = scalar("u + 0.5*sign(x)", "-x", "");
    let e = lipschitz(&p.model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    let msg = e.to_string();
    let LipschitzError::Discontinuous { what, jump, at } = &e else { panic!("{msg}") };
    assert_eq!(what, "dynamics of `x` = `u + 0.5*sign(x)`");
    assert_eq!(jump.call, "sign(x)");
    // The box is a small one around the jump, not the whole ball.
    assert!(at.starts_with("on the box x in [") && !at.contains("x in [-1, 1]"), "{msg}");
    assert!(msg.contains("sign(x) may jump: its argument can be 0") && msg.contains("no finite Lipschitz constant"), "{msg}");
    // In the input, and in the control law, alike.
    let e = lipschitz(&scalar("x + sign(u)", "-x", "").model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert!(matches!(&e, LipschitzError::Discontinuous { jump, .. } if jump.call == "sign(u)"), "{e}");
    let e = lipschitz(&scalar("u", "-x - 0.2*sign(x)", "").model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert!(matches!(&e, LipschitzError::Discontinuous { what, .. } if what.starts_with("control law `u`")), "{e}");
    let e = lipschitz(&scalar("u*atan2(x, -1)", "-x", "").model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert!(e.to_string().contains("atan2(x, -1) may jump: it can cross its branch cut"), "{e}");
}

#[test]
fn jumps_away_from_the_region_or_in_a_parameter_are_no_obstacle() {
    // The line x1 + x2 = 1.6 misses the unit ball (distance 1.13), though the bounding box
    // [-1, 1]^2 meets it: the bisection clears it. L is that of the smooth part.
    let p = scenario("states = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"u + sign(x1 + x2 - 1.6)\"]", "[\"-x1 - x2\"]", "");
    let rep = lipschitz(&p.model, &[], &LipschitzSettings::new(1.0)).unwrap();
    check_bracket("L", &rep.l, 2f64.sqrt(), 1e-12);
    // A jump in a parameter is constant along the loop: f is Lipschitz in x and u.
    let p = scalar("u*(1 + 0.5*sign(eta - 1)) - x", "-x", "\n[model.parameters.eta]\nnominal = 1.5\nrange = [0.5, 2.0]");
    let rep = lipschitz(&p.model, &[], &LipschitzSettings::new(1.0)).unwrap();
    check_bracket("L", &rep.l, 1.5, 1e-12);
    // abs, min and max have kinks, not jumps.
    let rep = lipschitz(&scalar("u + abs(x) - max(u, 0)", "-x - 0.5*min(x, 0)", "").model, &[], &LipschitzSettings::new(1.0)).unwrap();
    check_bracket("L", &rep.l, 1.5, 1e-12);
}

#[test]
fn a_field_undefined_on_the_region_is_refused_naming_the_function() {
    let p = scalar("u + 2*x^1.5", "-x", "");
    let e = lipschitz(&p.model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    let msg = e.to_string();
    let LipschitzError::Undefined { what, undefined, at } = &e else { panic!("{msg}") };
    assert_eq!(what, "dynamics of `x` = `u + 2*x^1.5`");
    assert_eq!(undefined.function, "x^1.5");
    // A witness: a point of the region where the simulator's evaluation is NaN.
    assert_eq!((undefined.argument, at.as_str()), (Interval::point(-0.5), "at x = -0.5, u = 0"));
    assert!(p.model.dynamics[0].eval(&[-0.5, 0.0]).is_nan());
    assert!(msg.ends_with("x^1.5 of [-0.5, -0.5]: the base can be negative, at x = -0.5, u = 0"), "{msg}");
    // The control law is checked on the ball too, and a pole counts.
    let e = lipschitz(&scalar("u", "-x/(x + 0.5)", "").model, &[], &LipschitzSettings::new(1.0)).unwrap_err();
    assert!(matches!(&e, LipschitzError::Undefined { undefined, .. } if undefined.function == "division"), "{e}");
    // Defined on a smaller ball: x^1.5 of x + 1 > 0.
    let rep = lipschitz(&scalar("u + 2*(x + 1)^1.5", "-x", "").model, &[], &LipschitzSettings::new(0.5)).unwrap();
    check_bracket("L", &rep.l, 1.0, 1e-12);
}

/// A smooth plant and law with functions, not polynomials.
fn smooth() -> selftrig::scenario::Problem {
    scenario(
        "states = [\"x1\", \"x2\"]\ninputs = [\"u\"]\n\
         dynamics = [\"x2 + 0.3*sin(u)*x1\", \"-x1 + exp(0.2*u)*(1 + 0.1*x2^2) + atan(u*x2)\"]",
        "[\"-tanh(x1 + 2*x2) - 0.5*sin(x1)\"]",
        "",
    )
}

#[test]
fn rigorous_l_bounds_every_sampled_difference_quotient() {
    // The independent check: |g(a) - g(b)| / |a - b| for sampled pairs of points (the mean value
    // inequality on the convex region), computed in floating point from the scenario's own
    // expressions; pairs at least 1e-6 apart, so that the rounding error of a quotient is below
    // 1e-9 of it (the tolerance).
    const TOL: f64 = 1e-9;
    let r = 1.5;
    let p = smooth();
    let rep = lipschitz(&p.model, &[], &LipschitzSettings::new(r)).unwrap();
    assert!(rep.l.converged, "{rep}");
    let f = |x: &[f64], u: f64| {
        let z = [x[0], x[1], u];
        [p.model.dynamics[0].eval(&z), p.model.dynamics[1].eval(&z)]
    };
    let kappa = |x: &[f64]| p.model.controller[0].eval(x);
    let dist = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt();
    let mut rng = SplitMix64(77);
    let (mut q_kx, mut q_fu, mut q_l): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for k in 0..20_000 {
        let a = uniform_in_ball(&mut rng, 2, r);
        let scale = [1.0, 1e-2, 1e-4, 1e-6][k % 4];
        let mut b: Vec<f64> = a.iter().map(|v| v + scale * (2.0 * rng.uniform() - 1.0)).collect();
        if dist(&b, &[0.0, 0.0]) > r || dist(&a, &b) < 1e-6 {
            b = uniform_in_ball(&mut rng, 2, r);
        }
        let x = uniform_in_ball(&mut rng, 2, r);
        let (ka, kb) = (kappa(&a), kappa(&b));
        q_kx = q_kx.max((ka - kb).abs() / dist(&a, &b));
        // The two inputs kappa(a), kappa(b) lie in U; f at the same state x.
        if (ka - kb).abs() >= 1e-6 {
            q_fu = q_fu.max(dist(&f(&x, ka), &f(&x, kb)) / (ka - kb).abs());
        }
        q_l = q_l.max(dist(&f(&x, ka), &f(&x, kb)) / dist(&a, &b));
    }
    assert!(q_kx <= rep.l_kx.upper * (1.0 + TOL), "{q_kx} > {}", rep.l_kx.upper);
    assert!(q_fu <= rep.l_fu.upper * (1.0 + TOL), "{q_fu} > {}", rep.l_fu.upper);
    assert!(q_l <= rep.l.upper * (1.0 + TOL), "{q_l} > {}", rep.l.upper);
    // And the sampling comes near the bounds (it is not a vacuous check).
    assert!(q_kx >= 0.9 * rep.l_kx.lower && q_fu >= 0.5 * rep.l_fu.lower, "{q_kx}, {q_fu}: {rep}");
}
