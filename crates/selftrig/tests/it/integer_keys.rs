//! Every integer key of the scenario format, given an integer its type cannot hold (beyond
//! 64 bits, or past the type's range within them), is refused naming the key, with the
//! position of the integer and the range, as the other scenario errors are.

use crate::support;
use support::{problem, refusal, FILE};

/// A small valid scenario; `{sim}`, `{ic}`, `{strategy}` and `{rest}` are extra lines of
/// `[simulation]`, `[initial_conditions]`, the one `[[strategy]]` and after it.
fn text(sim: &str, ic: &str, strategy: &str, rest: &str) -> String {
    format!(
        "name = \"ints\"\n[model]\nstates = [\"x\"]\ninputs = [\"u\"]\ndynamics = [\"u\"]\n\
         [model.parameters.k]\nnominal = 1.0\nrange = [0.5, 2.0]\n[controller]\nlaw = [\"-k*x\"]\n\
         [simulation]\nhorizon = 1.0\n{sim}\n[initial_conditions]\n{ic}\n\
         [[strategy]]\nkind = \"periodic\"\nperiod = 0.1\n{strategy}\n{rest}\n"
    )
}

/// 1-based line and column of the first `needle` in `text`.
fn at(text: &str, needle: &str) -> (usize, usize) {
    let i = text.find(needle).unwrap_or_else(|| panic!("`{needle}` not in the text"));
    let line = text[..i].matches('\n').count() + 1;
    let col = text[..i].rsplit('\n').next().unwrap().chars().count() + 1;
    (line, col)
}

const I64_MAX: &str = "9223372036854775807";
const I64_MIN: &str = "-9223372036854775808";
const U64_MAX: &str = "18446744073709551615";
/// Beyond every 64-bit integer.
const WIDE: &str = "99999999999999999999";

#[test]
fn integer_keys_out_of_range_name_the_key_and_the_range() {
    let ok_ic = "points = [[1.0]]";
    // (key, the scenario with `{N}` where the integer goes, the integers and the bound each
    // must name)
    let i64_cases = [(U64_MAX, format!("at most {I64_MAX}")), (WIDE, format!("at most {I64_MAX}")), ("-99999999999999999999", format!("at least {I64_MIN}"))];
    let u64_cases = [("-1", "at least 0".to_string()), (WIDE, format!("at most {U64_MAX}"))];
    type Cases<'a> = &'a [(&'a str, String)];
    let keys: Vec<(&str, String, Cases)> = vec![
        ("simulation.max_updates", text("max_updates = {N}", ok_ic, "", ""), &i64_cases),
        ("simulation.max_steps", text("max_steps = {N}", ok_ic, "", ""), &i64_cases),
        ("initial_conditions.max_count", text("", "points = [[1.0]]\nmax_count = {N}", "", ""), &i64_cases),
        ("initial_conditions.sphere.count", text("", "sphere = { radius = 1.0, count = {N} }", "", ""), &i64_cases),
        ("initial_conditions.ball.count", text("", "ball = { radius = 1.0, count = {N} }", "", ""), &i64_cases),
        ("initial_conditions.ball.seed", text("", "ball = { radius = 1.0, count = 2, seed = {N} }", "", ""), &u64_cases),
        ("strategy[0].p", text("", ok_ic, "p = {N}", ""), &i64_cases),
        ("network.seed", text("", ok_ic, "", "[network]\nseed = {N}"), &i64_cases),
        ("network.dropout.max_consecutive", text("", ok_ic, "", "[network]\ndropout = { max_consecutive = {N} }"), &i64_cases),
        ("sweep.samples", text("", ok_ic, "", "[sweep]\nk = {}\nsamples = {N}"), &i64_cases[1..]),
        ("sweep.seed", text("", ok_ic, "", "[sweep]\nk = {}\nsamples = 2\nseed = {N}"), &i64_cases[1..]),
        ("sweep.k.count", text("", ok_ic, "", "[sweep]\nk = { from = 0.5, to = 2.0, count = {N} }"), &i64_cases[1..]),
        ("sweep.k[1]", text("", ok_ic, "", "[sweep]\nk = [1.0, {N}]"), &i64_cases[1..]),
    ];
    for (key, template, cases) in &keys {
        // The template is valid with a small integer (but for the strategy's `p`, which a
        // periodic strategy does not take).
        if *key != "strategy[0].p" {
            problem(&template.replace("{N}", "2"));
        }
        for (n, bound) in cases.iter() {
            let t = template.replace("{N}", n);
            let e = refusal(&t);
            assert_eq!(e.key, *key, "{key} = {n}: {e}");
            assert_eq!(e.position, Some(at(&t, n)), "{key} = {n}: {e}");
            assert_eq!(e.message, format!("integer {n} is out of range: {bound}"), "{key} = {n}: {e}");
            assert!(e.to_string().starts_with(&format!("{FILE}:{}:", e.position.unwrap().0)), "{e}");
        }
    }
    // A float key given an integer beyond 64 bits: named, and told how to write it.
    let t = text("", ok_ic, "", "").replace("horizon = 1.0", &format!("horizon = {WIDE}"));
    let e = refusal(&t);
    assert_eq!(e.key, "simulation.horizon", "{e}");
    assert!(e.message.contains(&format!("write it as a float (`{WIDE}.0`)")), "{e}");
    // Other type errors at a value are named too.
    let t = text("", ok_ic, "", "[network]\nseed = \"one\"");
    let e = refusal(&t);
    let (line, col) = at(&t, "\"one\"");
    assert_eq!((e.key.as_str(), e.position), ("network.seed", Some((line, col))), "{e}");
}
