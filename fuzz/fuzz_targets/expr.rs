//! Any text given to the expression parser, and every pass over what it parses (compile,
//! point and interval evaluation, simplification, derivatives, the polynomial rule, display),
//! must return a value or a typed error: never a panic, a stack overflow or a hang.
#![no_main]

use libfuzzer_sys::fuzz_target;
use selftrig_expr::{parse, Interval, Poly};

const VARS: [&str; 3] = ["x1", "x2", "x3"];

fuzz_target!(|data: &[u8]| {
    let Ok(src) = std::str::from_utf8(data) else { return };
    let Ok(ast) = parse(src) else { return };
    let _ = ast.to_string();
    let _ = ast.variables();
    let simple = ast.simplify();
    let lookup = |name: &str| VARS.iter().position(|v| *v == name).map(|i| Poly::var(VARS.len(), i));
    let _ = Poly::from_ast(&simple, VARS.len(), &lookup);
    for v in VARS {
        let _ = simple.derivative(v).simplify();
    }
    if let Ok(p) = ast.compile(&VARS) {
        let _ = p.eval(&[0.5, -1.0, 2.0]);
        let b = Interval::new(-1.0, 1.0);
        let _ = p.eval_interval(&[b, b, b]);
    }
});
