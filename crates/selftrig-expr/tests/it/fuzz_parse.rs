//! Property tests of the parser and the passes behind it on random sources: token soups,
//! random characters, and well-formed random expressions (deep and flat). No input panics;
//! accepted sources print to text that parses back to the same tree and compile; errors
//! carry a position inside the source and a bounded excerpt.

use proptest::prelude::*;
use selftrig_expr::{parse, Interval, Poly, EXCERPT};

const VARS: [&str; 3] = ["x", "y", "θ"];

/// The longest source the expression generator builds (characters, about).
const MAX_SOURCE: usize = 1_000_000;

/// Pieces a source is made of: every token kind, Unicode letters and symbols, malformed
/// numbers and huge literals.
fn token() -> impl Strategy<Value = &'static str> {
    prop::sample::select(vec![
        "x", "y", "θ", "pi", "1", "0", "2.5", ".5", "1e308", "1e-320", "1e", "1.2.3", "+", "-", "*", "/", "^", "**", "(", ")", ",", " ", "sin(", "min(",
        "atan2(", "pow(", "sqrt(", "exp(", "foo(", "$", "²", "⋅", "\t", "\n", "é",
    ])
}

/// A well-formed expression of random shape, as text.
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        prop::sample::select(VARS.to_vec()).prop_map(str::to_string),
        (-1e3f64..1e3).prop_map(|v| format!("{v}")),
        prop::sample::select(vec!["0", "1e300", "1e-300", "pi"]).prop_map(str::to_string),
    ];
    leaf.prop_recursive(8, 64, 4, |inner| {
        prop_oneof![
            (inner.clone(), prop::sample::select(vec!["+", "-", "*", "/", "^"]), inner.clone()).prop_map(|(a, op, b)| format!("({a}){op}({b})")),
            (prop::sample::select(vec!["sin", "cos", "exp", "ln", "sqrt", "abs", "sign", "tanh", "atan"]), inner.clone())
                .prop_map(|(f, a)| format!("{f}({a})")),
            (prop::sample::select(vec!["min", "max", "atan2", "pow"]), inner.clone(), inner.clone()).prop_map(|(f, a, b)| format!("{f}({a}, {b})")),
            inner.clone().prop_map(|a| format!("-{a}")),
            // Flat chains, up to past the depth limit. Chains nest, so the copies are capped
            // to keep a source below about 10^6 characters (three nested chains of 2,100
            // would be 10^10: the generator, not the parser, would run out of memory).
            (inner, prop::sample::select(vec![10usize, 200, 2100]), prop::sample::select(vec![" + ", "*", " - "])).prop_map(|(a, n, op)| vec![
                format!("({a})");
                n.min(
                    MAX_SOURCE / (a.len() + 5)
                )
                .max(1)
            ]
            .join(op)),
        ]
    })
}

/// Every pass on an accepted source; every error checked for position and length.
fn check(src: &str) -> Result<(), TestCaseError> {
    let ast = match parse(src) {
        Ok(a) => a,
        Err(e) => {
            prop_assert!(e.position <= src.chars().count(), "position {} past the end", e.position);
            let caret = e.caret(src);
            let first = caret.lines().next().unwrap_or("");
            prop_assert!(first.chars().count() <= EXCERPT + 6, "an excerpt, not the source: {} chars", first.chars().count());
            prop_assert!(e.to_string().len() < 300);
            return Ok(());
        }
    };
    let printed = ast.to_string();
    // Printing is a fixed point (positions differ, the trees do not).
    prop_assert_eq!(parse(&printed).expect("printed text parses").to_string(), printed.clone());
    match ast.compile(&VARS) {
        Ok(p) => {
            let v = p.eval(&[0.5, -1.5, 2.0]);
            let iv = p.eval_interval(&[Interval::point(0.5), Interval::point(-1.5), Interval::point(2.0)]);
            prop_assert!(!v.is_finite() || iv.is_empty() || iv.contains(v), "{} not in {:?}", v, iv);
            let d = ast.derivative("x");
            let _ = d.compile(&VARS).expect("a derivative compiles").eval(&[0.5, -1.5, 2.0]);
            let _ = d.to_string();
        }
        Err(e) => prop_assert!(e.position <= src.chars().count()),
    }
    let lookup = |n: &str| VARS.iter().position(|v| *v == n).map(|i| Poly::var(3, i));
    if let Err(e) = Poly::from_ast(&ast, 3, &lookup) {
        prop_assert!(e.to_string().len() < 600, "a short polynomial error");
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn token_soups_never_panic(tokens in prop::collection::vec(token(), 0..60)) {
        check(&tokens.concat())?;
    }

    #[test]
    fn random_characters_never_panic(src in "\\PC{0,80}") {
        check(&src)?;
    }

}

/// Well-formed random expressions, from a fixed seed: the cases are the same on every run
/// (with proptest's random seed, one CI run drew nested chains whose text alone outgrew the
/// machine's memory before the generator capped them; this seed drew them too).
#[test]
fn random_expressions_pass_every_algorithm() {
    use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};
    let config = Config { cases: 300, failure_persistence: None, ..Config::default() };
    let rng = TestRng::from_seed(RngAlgorithm::ChaCha, &[7; 32]);
    let mut runner = TestRunner::new_with_rng(config, rng);
    if let Err(e) = runner.run(&expression(), |src| check(&src)) {
        panic!("{e}");
    }
}
