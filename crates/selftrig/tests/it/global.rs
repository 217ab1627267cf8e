//! Theorem 3's `Lhat(r)` (`design --global`) against a linear plant's closed form and against
//! sampled Lipschitz values of two nonlinear plants; the functional tuning (`tune --global`)
//! against rule (15) at many radii through a scenario's own `nu` tables; the table form's
//! semantics and errors.

use selftrig::design::global::{cell_rule, geometric_grid, global_lipschitz, tune_global, GlobalLipschitz, GlobalSettings, GlobalTuneRequest};
use selftrig::scenario::{from_str, Problem};
use selftrig::seeded::SplitMix64;
use selftrig::strategy::{NuTable, NuTableError, SelfTrigger, Strategy};

fn scenario(model: &str, law: &str, strategies: &str) -> Problem {
    let text = format!(
        "name = \"t\"\n[model]\n{model}\n[controller]\nlaw = {law}\n[simulation]\nhorizon = 1.0\n\
         [initial_conditions]\nsphere = {{ radius = 1.0, count = 1 }}\n[[strategy]]\nname = \"c\"\nkind = \"continuous\"\n{strategies}"
    );
    from_str(&text, "t.toml").unwrap_or_else(|e| panic!("{e}"))
}

fn settings(radii: Vec<f64>, delta: f64) -> GlobalSettings {
    GlobalSettings { radii, delta, tol: 0.02, max_boxes: 200_000, seed: 3 }
}

/// `||M||_2` of a 2 x 2 matrix (closed form of the largest eigenvalue of `M^T M`).
fn norm2x2(m: [[f64; 2]; 2]) -> f64 {
    let (a, b, c, d) = (m[0][0], m[0][1], m[1][0], m[1][1]);
    let (p, q, s) = (a * a + c * c, a * b + c * d, b * b + d * d);
    (0.5 * (p + s) + (0.25 * (p - s) * (p - s) + q * q).sqrt()).sqrt()
}

#[test]
fn linear_plant_brackets_norm_b_times_norm_k_at_every_radius() {
    // x' = A x + B(eta) u, u = K x with B = [[1, 0.5], [0, eta]]: Lhat = max_eta |B| |K|,
    // constant in r (eta = 2.5, the top of the range, maximises |B|).
    let p = scenario(
        "states = [\"x1\", \"x2\"]\ninputs = [\"u1\", \"u2\"]\n\
         dynamics = [\"x2 + u1 + 0.5*u2\", \"-x1 - 0.3*x2 + eta*u2\"]\n\
         [model.parameters.eta]\nnominal = 1.0\nrange = [0.5, 2.5]",
        "[\"-1.2*x1 - 0.4*x2\", \"0.7*x1 - 2.0*x2\"]",
        "",
    );
    let exact = norm2x2([[1.0, 0.5], [0.0, 2.5]]) * norm2x2([[-1.2, -0.4], [0.7, -2.0]]);
    let g = global_lipschitz(&p, &settings(geometric_grid(8.0, 4, None), 0.5)).unwrap();
    assert_eq!(g.cells.len(), 4);
    for c in &g.cells {
        assert!(c.l_lower <= exact * (1.0 + 1e-12), "r = {}: lower {} > exact {exact}", c.r, c.l_lower);
        assert!(c.l_upper >= exact * (1.0 - 1e-12), "r = {}: upper {} < exact {exact}", c.r, c.l_upper);
        // Stated tolerance: 2% (the search's tol) plus rounding.
        assert!(c.l_upper <= exact * 1.0201, "r = {}: upper {} not within 2% of {exact}", c.r, c.l_upper);
        assert!(c.rho > c.r && c.l_inner > 0.0);
    }
    // The origin's value is |B(nominal)| |K|, a lower bound of every cell's constant.
    let at0 = norm2x2([[1.0, 0.5], [0.0, 1.0]]) * norm2x2([[-1.2, -0.4], [0.7, -2.0]]);
    assert!((g.l_origin - at0).abs() <= 1e-12 * at0, "{} vs {at0}", g.l_origin);
    // rho_1 = r_1 + delta / L(origin).
    assert!((g.cells[0].rho - (g.cells[0].r + 0.5 / at0)).abs() <= 1e-12 * g.cells[0].rho);
}

/// Seeded points of the ball of radius `r` in `n` dimensions (half on the sphere).
fn ball_point(rng: &mut SplitMix64, n: usize, r: f64, k: usize) -> Vec<f64> {
    loop {
        let x: Vec<f64> = (0..n).map(|_| 2.0 * rng.uniform() - 1.0).collect();
        let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
        if norm <= 1.0 && norm > 1e-9 {
            let s = if k & 1 == 0 { r / norm } else { r };
            return x.iter().map(|v| v * s).collect();
        }
    }
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q) * (p - q)).sum::<f64>().sqrt()
}

/// `Lhat_i` of every cell is at least `max |df/du| * max |kappa(x) - kappa(y)| / |x - y|` over
/// seeded points of its reachable ball `B_{rho_i}` (both factors are attained values, so their
/// product is at most the exact constant).
fn check_sampled(g: &GlobalLipschitz, n: usize, kappa: &dyn Fn(&[f64]) -> Vec<f64>, fu: &dyn Fn(&[f64]) -> f64) {
    let mut rng = SplitMix64(17);
    for c in &g.cells {
        let (mut best_kx, mut best_fu) = (0.0f64, 0.0f64);
        for k in 0..3000 {
            let x = ball_point(&mut rng, n, c.rho, k);
            // A nearby pair (finite difference) and a far pair.
            let h = if k % 3 == 0 { 1e-6 * c.rho } else { 0.5 * c.rho * rng.uniform() };
            let dir = ball_point(&mut rng, n, h, 0);
            let mut y: Vec<f64> = x.iter().zip(&dir).map(|(a, b)| a + b).collect();
            let ny = y.iter().map(|v| v * v).sum::<f64>().sqrt();
            if ny > c.rho {
                y.iter_mut().for_each(|v| *v *= c.rho / ny);
            }
            let d = dist(&x, &y);
            if d > 0.0 {
                best_kx = best_kx.max(dist(&kappa(&x), &kappa(&y)) / d);
            }
            best_fu = best_fu.max(fu(&x));
        }
        let sampled = best_kx * best_fu;
        assert!(sampled <= c.l_upper * (1.0 + 1e-9), "r = {}: sampled {sampled} > Lhat {}", c.r, c.l_upper);
        // Not vacuous: random pairs find the constant to within 25% of the bound (the
        // search's own attained value is within its 2% tolerance).
        assert!(c.l_upper <= 1.25 * sampled && c.l_upper <= 1.0201 * c.l_lower, "r = {}: Lhat {} far above sampled {sampled}", c.r, c.l_upper);
    }
}

#[test]
fn rigid_body_lhat_is_never_below_sampled_values() {
    let text = selftrig::examples::example("rigid-body").unwrap();
    let p = from_str(text, "rigid-body.toml").unwrap();
    let g = global_lipschitz(&p, &settings(vec![0.5, 2.0, 5.0, 20.0], 2.8)).unwrap();
    let kappa = |x: &[f64]| vec![-x[0] * x[1] - 2.0 * x[1] * x[2] - x[0] - x[2], 2.0 * x[0] * x[1] * x[2] + 3.0 * x[2] * x[2] - x[1]];
    // df/du = [[1, 0], [0, 1], [0, 0]]: norm 1.
    check_sampled(&g, 3, &kappa, &|_| 1.0);
    // Lhat grows with the ball (here the grid is coarse enough for the reachable balls to nest).
    assert!(g.cells.windows(2).all(|w| w[0].l_upper <= w[1].l_upper));
}

#[test]
fn pendulum_with_state_dependent_gain_lhat_is_never_below_sampled_values() {
    // x2' = -eta sin(x1) + (1 + 0.5 cos(x1)) u: |df/du| = 1 + 0.5 cos(x1), at most 1.5 at x1 = 0.
    let p = scenario(
        "states = [\"x1\", \"x2\"]\ninputs = [\"u\"]\n\
         dynamics = [\"x2\", \"-eta*sin(x1) + (1 + 0.5*cos(x1))*u\"]\n\
         [model.parameters.eta]\nnominal = 1.0\nrange = [0.5, 2.0]",
        "[\"-2*x1 - x2 - 0.3*x1^3\"]",
        "",
    );
    let g = global_lipschitz(&p, &settings(vec![0.5, 1.0, 3.0], 0.4)).unwrap();
    let kappa = |x: &[f64]| vec![-2.0 * x[0] - x[1] - 0.3 * x[0].powi(3)];
    check_sampled(&g, 2, &kappa, &|x: &[f64]| (1.0 + 0.5 * x[0].cos()).abs());
}

/// A scenario with the `[[strategy]]` block of a global tuning pasted in.
fn with_block(block: &str) -> Problem {
    let text = selftrig::examples::example("rigid-body").unwrap();
    from_str(&format!("{text}\n{block}"), "rigid-body.toml").unwrap_or_else(|e| panic!("{e}\n{block}"))
}

#[test]
fn tune_global_meets_rule_15_at_many_radii_through_the_scenario_tables() {
    let text = selftrig::examples::example("rigid-body").unwrap();
    let p = from_str(text, "rigid-body.toml").unwrap();
    let delta = 2.8;
    let req = GlobalTuneRequest { settings: settings(vec![0.5, 1.0, 2.0, 4.0], delta), h_max: 0.2, nu0: None };
    let t = tune_global(&p, &req).unwrap();
    assert_eq!(t.nu0, 0.15 * delta);
    let q = with_block(&t.strategy_block("g"));
    let s = q.strategies.iter().find(|s| s.name == "g").unwrap();
    let Strategy::SelfTriggered(trigger @ SelfTrigger::Functional { .. }) = &s.strategy else { panic!("not functional") };
    let mut scratch = vec![0.0; 2];
    // h(0) = (1/Lhat_1) ln(1 + nu0/nu3) = h_max (to rounding).
    let h0 = trigger.interval(&[0.0, 0.0, 0.0], &mut scratch, 0.0).unwrap();
    assert!((h0 - 0.2).abs() < 1e-12, "h(0) = {h0}");
    let mut worst = 0.0f64;
    for (i, c) in t.cells.iter().enumerate() {
        for k in 0..=400 {
            let r = if k == 0 { c.r_lo + 1e-12 * c.r_hi } else { c.r_lo + (c.r_hi - c.r_lo) * k as f64 / 400.0 };
            let h = trigger.interval(&[r, 0.0, 0.0], &mut scratch, 0.0).unwrap();
            // Rule (15) with the interval the sampler takes: (M1 r) Lhat (e^(Lhat h) - 1).
            let g = c.m1 * r * c.lhat * (c.lhat * h).exp_m1();
            assert!(g <= delta * (1.0 + 1e-12), "cell {i}, r = {r}: {g} > {delta}");
            worst = worst.max(g / delta);
            // The interval is the formula with the cell's values.
            let want = (t.nu0 / (c.nu2_slope * r + t.nu3)).ln_1p() / c.lhat;
            assert!((h - want).abs() <= 1e-12 * want, "cell {i}, r = {r}: h {h} vs {want}");
        }
        assert!(c.rule.iter().all(|&v| v <= delta));
        // The rigorous end checks agree with the direct value.
        let direct = cell_rule(c.m1, 0.0, c.lhat, t.nu0, c.nu2_slope, t.nu3, c.r_hi);
        assert_eq!(direct, c.rule[1]);
    }
    // Not vacuous: the rule is nearly tight at the outer end of the cells.
    assert!(worst > 0.99, "worst ratio {worst}");
}

#[test]
fn nu_tables_jump_at_doubled_knots_and_are_constant_beyond_the_ends() {
    let t = NuTable::new(vec![1.0, 1.0, 2.0, 3.0], vec![5.0, 7.0, 9.0, 9.0]).unwrap();
    assert_eq!(t.at(0.0), 5.0);
    assert_eq!(t.at(1.0), 5.0); // the left value at the knot
    assert_eq!(t.at(1.5), 8.0);
    assert_eq!(t.at(2.5), 9.0);
    assert_eq!(t.at(100.0), 9.0);
    let iv = t.range(0.5, 1.25);
    assert!(iv.lo <= 5.0 && iv.hi >= 7.5 && iv.hi < 7.5 + 1e-12);
    let errs = [
        (NuTable::new(vec![1.0, 2.0], vec![1.0]), NuTableError::Lengths { r: 2, value: 1 }),
        (NuTable::new(vec![], vec![]), NuTableError::Empty),
        (NuTable::new(vec![2.0, 1.0], vec![1.0, 1.0]), NuTableError::Decreasing { index: 1, v: 1.0 }),
        (NuTable::new(vec![1.0, 1.0, 1.0], vec![1.0, 2.0, 3.0]), NuTableError::Tripled { index: 2, v: 1.0 }),
    ];
    for (got, want) in errs {
        assert_eq!(got.unwrap_err(), want);
    }
    assert!(matches!(NuTable::new(vec![1.0], vec![f64::NAN]), Err(NuTableError::NotFinite { which: "value", index: 0, .. })));
}

#[test]
fn bad_tables_in_a_file_name_the_key_and_line() {
    let text = selftrig::examples::example("rigid-body").unwrap();
    let cases = [
        ("{ r = [1.0, 0.5], value = [1.0, 2.0] }", "must not decrease"),
        ("{ r = [1.0, 2.0], value = [1.0] }", "equal lengths"),
        ("{ r = [1.0], value = [inf] }", "not finite"),
        ("{ r = [1.0], value = [1.0], step = true }", "nu"),
    ];
    for (table, want) in cases {
        let block = format!("[[strategy]]\nname = \"g\"\nkind = \"robust\"\nnu = [\"0.4\", {table}, \"10*r\", \"0.01\"]\n");
        let src = format!("{text}\n{block}");
        let e = from_str(&src, "g.toml").unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains(want), "{table}: {msg}");
        assert!(msg.contains("g.toml"), "{msg}");
        let line = src.lines().count();
        assert!(msg.contains(&format!(":{line}:")) || msg.contains(&format!("line {line}")), "{table}: no line {line} in {msg}");
    }
}

#[test]
fn bad_grids_and_deltas_are_refused() {
    let text = selftrig::examples::example("rigid-body").unwrap();
    let p = from_str(text, "rigid-body.toml").unwrap();
    for radii in [vec![], vec![1.0, 1.0], vec![-1.0], vec![f64::NAN], vec![1.0; 65]] {
        assert!(global_lipschitz(&p, &settings(radii.clone(), 1.0)).is_err(), "{radii:?}");
    }
    assert!(global_lipschitz(&p, &settings(vec![1.0], 0.0)).is_err());
    assert!(global_lipschitz(&p, &settings(vec![1.0], f64::INFINITY)).is_err());
    // A controller with no linear part: L = 0 at the origin, the first cell is unbounded.
    let q = scenario("states = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"u\"]", "[\"-x^3\"]", "");
    let e = global_lipschitz(&q, &settings(vec![1.0], 1.0)).unwrap_err();
    assert!(e.to_string().contains("not bounded"), "{e}");
    let g = geometric_grid(20.0, 6, None);
    assert_eq!(g.len(), 6);
    assert!((g[0] - 0.625).abs() < 1e-15 && g[5] == 20.0);
    assert!(g.windows(2).all(|w| (w[1] / w[0] - 2.0).abs() < 1e-12));
}

/// The `Lhat` table of a strategy's `nu1` (the global tuning's).
fn lhat_table(s: &selftrig::scenario::NamedStrategy) -> NuTable {
    match &s.strategy {
        Strategy::SelfTriggered(SelfTrigger::Functional { nu, .. }) => match &nu[1] {
            selftrig::strategy::NuFn::Table(t) => t.clone(),
            selftrig::strategy::NuFn::Expr(_) => panic!("nu1 is not a table"),
        },
        _ => panic!("not functional"),
    }
}

/// Runs the example `rigid-body-global.toml` with its initial conditions replaced by a sphere of
/// radius `radius` (`count` points).
fn run_example(radius: f64, count: usize) -> (Problem, Vec<selftrig::batch::StrategyRuns>) {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/rigid-body-global.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let text = text.replace("sphere = { radius = 20.0, count = 25 }", &format!("sphere = {{ radius = {radius:?}, count = {count} }}"));
    let p = from_str(&text, "rigid-body-global.toml").unwrap_or_else(|e| panic!("{e}"));
    let runs = selftrig::batch::run_all(&p, &selftrig::batch::BatchOptions { threads: Some(1), ..Default::default() }, &|_| {}).unwrap();
    (p, runs)
}

#[test]
fn example_global_keeps_its_claim_and_is_longer_than_local_inside_the_small_ball() {
    // |x0| = 1 (Table 1's initial conditions): both end ok; the global tuning's intervals are
    // longer (its Lhat there is far below Table 1's L = 61.19).
    let (p, runs) = run_example(1.0, 25);
    let (local, global) = (&runs[0], &runs[1]);
    assert!(local.runs.iter().chain(&global.runs).all(|r| r.status.word() == "ok"));
    let mean = |s: &selftrig::batch::StrategyRuns| s.runs.iter().map(|r| r.mean_interval.unwrap()).sum::<f64>() / s.runs.len() as f64;
    let ratio = mean(global) / mean(local);
    assert!(ratio > 5.0, "global / local mean interval {ratio}");
    // The claim Lhat(|x_k|) |x_k - x| <= delta at every instant, checked through the recorded
    // largest deviation against the smallest limit delta / Lhat(r) of the cells the state can
    // visit (|x| <= M1 |x0| with M1 < 2 on these runs: r <= 2.5).
    let lhat = lhat_table(&p.strategies[1]);
    let delta = p.strategies[1].constants.delta.unwrap();
    for r in &global.runs {
        assert!(r.max_deviation <= delta / lhat.at(2.5), "{} > {}", r.max_deviation, delta / lhat.at(2.5));
    }
}

#[test]
fn example_at_radius_20_global_stops_on_the_zeno_pace_check_local_runs_unguaranteed() {
    // From |x0| = 20 rule (15) forces h of about delta / (M1 r Lhat^2) = 4.3e-8 s: the pace check
    // stops every global run (`zeno`) before the horizon; the local tuning ends ok but with no
    // guarantee (its L holds on |x| <= 5 only). The global runs keep their claim while they run.
    let (p, runs) = run_example(20.0, 5);
    let (local, global) = (&runs[0], &runs[1]);
    assert!(local.runs.iter().all(|r| r.status.word() == "ok"));
    let lhat = lhat_table(&p.strategies[1]);
    for r in &global.runs {
        assert_eq!(r.status.word(), "zeno", "{:?}", r.status);
        let h = r.mean_interval.unwrap();
        assert!(h > 1e-8 && h < 1e-7, "mean interval {h}");
        // Every x_k stayed near |x0| = 20 (t < 1e-3 s): the limit is delta / Lhat(20).
        assert!(r.t_end < 1e-3 && r.max_deviation <= 2.8 / lhat.at(20.0), "{} at t = {}", r.max_deviation, r.t_end);
    }
}

#[test]
fn tune_global_with_a_disturbance_meets_rule_15_with_m2_wbar() {
    // Table 2's rigid body (wbar = 0.6): nu3 carries M2 wbar Lhat_max nu0 / delta.
    let text = selftrig::examples::example("rigid-body-disturbed").unwrap();
    let p = from_str(text, "rigid-body-disturbed.toml").unwrap();
    let delta = 2.8;
    let req = GlobalTuneRequest { settings: settings(vec![1.0, 3.0], delta), h_max: 0.2, nu0: Some(0.1) };
    let t = tune_global(&p, &req).unwrap();
    assert!(t.wbar == 0.6 && t.m2 > 0.0, "wbar {} M2 {}", t.wbar, t.m2);
    let lmax = t.cells.iter().map(|c| c.lhat).fold(0.0, f64::max);
    assert!(t.nu3 >= t.m2 * t.wbar * lmax * 0.1 / delta);
    let q = from_str(&format!("{text}\n{}", t.strategy_block("g")), "d.toml").unwrap();
    let s = q.strategies.iter().find(|s| s.name == "g").unwrap();
    let Strategy::SelfTriggered(trigger) = &s.strategy else { panic!("not self-triggered") };
    let mut scratch = vec![0.0; 2];
    for c in &t.cells {
        for k in 0..=200 {
            // r_lo itself belongs to the cell before (the tables' left value at a knot).
            let r = if k == 0 && c.r_lo > 0.0 { c.r_lo * (1.0 + 1e-12) } else { c.r_lo + (c.r_hi - c.r_lo) * k as f64 / 200.0 };
            let h = trigger.interval(&[r, 0.0, 0.0], &mut scratch, 0.0).unwrap();
            let g = (c.m1 * r + t.m2 * t.wbar) * c.lhat * (c.lhat * h).exp_m1();
            assert!(g <= delta * (1.0 + 1e-12), "r = {r}: {g} > {delta}");
        }
        assert!(c.rule.iter().all(|&v| v <= delta));
    }
}
