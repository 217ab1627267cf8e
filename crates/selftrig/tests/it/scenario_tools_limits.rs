//! Limits of the tools that take sizes and constants besides the file: `tune` (h_max below
//! the Zeno floor, constants that overflow, invalid constants), `verify` (samples, paths,
//! runs) and the thread count of batches.

use selftrig::design::{tune, DesignError, TuneRequest};
use selftrig::examples::example;
use selftrig::scenario::from_str;
use selftrig::verify::{check_options, VerifyError, VerifyOptions, MAX_RUNS, MAX_SAMPLES};

fn rigid_body() -> selftrig::scenario::Problem {
    from_str(example("rigid-body").unwrap(), "rb.toml").unwrap()
}

fn request(h_max: f64, l: f64, m1: f64) -> TuneRequest<'static> {
    let mut r = TuneRequest { delta: 2.8, h_max, ..TuneRequest::default() };
    r.given.l = Some(l);
    r.given.m1 = Some(m1);
    r
}

#[test]
fn tune_refuses_h_max_below_the_zeno_floor() {
    let p = rigid_body();
    let e = tune(&p, &request(1e-300, 61.0, 1.5)).unwrap_err();
    assert!(matches!(e, DesignError::HMaxBelowFloor { h_max, floor } if h_max == 1e-300 && floor == 1e-12), "{e}");
    // At the floor and above, the tuning is made, and its h_max is the one asked for.
    let t = tune(&p, &request(0.2, 61.0, 1.5)).unwrap();
    assert!((t.tuned.sampler.h_max() - 0.2).abs() < 1e-12, "{}", t.tuned.sampler.h_max());
}

#[test]
fn tune_refuses_constants_that_overflow() {
    let p = rigid_body();
    // The issue: --M1 1e300 printed "h_max must be below NaN s".
    for req in [request(0.2, 61.0, 1e300), request(100.0, 61.0, 1.5)] {
        let e = tune(&p, &req).unwrap_err();
        assert!(matches!(e, DesignError::Overflow { .. }), "{e}");
        assert!(!e.to_string().contains("NaN"), "{e}");
    }
}

#[test]
fn tune_names_invalid_constants() {
    let p = rigid_body();
    for (req, name) in [(request(0.2, 0.0, 1.5), "L"), (request(0.2, 61.0, -1.0), "M1"), (request(0.2, f64::INFINITY, 1.5), "L")] {
        let e = tune(&p, &req).unwrap_err();
        assert!(matches!(e, DesignError::Given { name: n, .. } if n == name), "{e}");
    }
}

#[test]
fn verify_sizes_are_checked_before_anything_is_allocated() {
    let p = rigid_body();
    let o = VerifyOptions { samples: 10_000_000, ..VerifyOptions::default() };
    assert!(matches!(check_options(&p, &o), Err(VerifyError::Samples { samples: 10_000_000, limit: MAX_SAMPLES })));
    // 25 initial conditions x (2 corners + 50,000 samples) runs per strategy.
    let o = VerifyOptions { samples: 50_000, ..VerifyOptions::default() };
    match check_options(&p, &o) {
        Err(VerifyError::Runs { cases, initial, runs, limit }) => {
            assert_eq!((cases, initial, runs, limit), (50_002, 25, 1_250_050, MAX_RUNS));
        }
        other => panic!("{other:?}"),
    }
    assert!(check_options(&p, &VerifyOptions::default()).is_ok());
    // verify itself refuses first.
    assert!(selftrig::verify::verify(&p, &VerifyOptions { samples: 10_000_000, ..VerifyOptions::default() }, &|| {}).is_err());
}

#[test]
fn thread_counts_are_bounded() {
    let limit = selftrig::batch::max_threads();
    assert!((64..=1024).contains(&limit));
    let t0 = std::time::Instant::now();
    let e = selftrig::batch::thread_pool(Some(65_535)).unwrap_err();
    assert!(t0.elapsed().as_secs_f64() < 1.0);
    assert!(e.to_string().starts_with(&format!("65535 threads, more than the limit of {limit}")), "{e}");
    assert!(selftrig::batch::thread_pool(Some(2)).is_ok());
}
