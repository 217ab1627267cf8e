//! Point evaluation against direct Rust computation.

use crate::common;

use common::{close, Rng};
use selftrig_expr::{compile, parse, Ast, BinOp, Func, Program, ProgramSet};

/// Relative tolerance: |got - want| <= REL * max(1, |want|).
const REL: f64 = 1e-14;

type Direct = fn(&[f64]) -> f64;

/// Expression, variables, sampling range of every variable, direct Rust.
type Case = (&'static str, &'static [&'static str], (f64, f64), Direct);

fn cases() -> Vec<Case> {
    vec![
        // The rigid-body model.
        ("-x1*x2 - 2*x2*x3 - x1 - x3", &["x1", "x2", "x3"], (-5.0, 5.0), |v| -v[0] * v[1] - 2.0 * v[1] * v[2] - v[0] - v[2]),
        ("2*x1*x2*x3 + 3*x3^2 - x2", &["x1", "x2", "x3"], (-5.0, 5.0), |v| 2.0 * v[0] * v[1] * v[2] + 3.0 * v[2] * v[2] - v[1]),
        ("eta*x1*x2", &["x1", "x2", "eta"], (-5.0, 5.0), |v| v[2] * v[0] * v[1]),
        ("u2 + w", &["u2", "w"], (-5.0, 5.0), |v| v[0] + v[1]),
        // Functions and powers.
        ("sin(x)*cos(y) + exp(-x^2)", &["x", "y"], (-4.0, 4.0), |v| v[0].sin() * v[1].cos() + (-(v[0] * v[0])).exp()),
        ("sqrt(x^2 + y^2)", &["x", "y"], (-4.0, 4.0), |v| (v[0] * v[0] + v[1] * v[1]).sqrt()),
        ("atan2(y, x) + tanh(x*y)", &["x", "y"], (-4.0, 4.0), |v| v[1].atan2(v[0]) + (v[0] * v[1]).tanh()),
        ("x/(1 + y^2) - ln(1 + x^2)", &["x", "y"], (-4.0, 4.0), |v| v[0] / (1.0 + v[1] * v[1]) - (1.0 + v[0] * v[0]).ln()),
        ("min(x, y)*max(x, -y) + abs(x - y)", &["x", "y"], (-4.0, 4.0), |v| v[0].min(v[1]) * v[0].max(-v[1]) + (v[0] - v[1]).abs()),
        ("x^3 - 2*x^-2 + y^0.5 + x^7 - x^-1", &["x", "y"], (0.1, 3.0), |v| v[0].powi(3) - 2.0 * v[0].powi(-2) + v[1].sqrt() + v[0].powi(7) - 1.0 / v[0]),
        ("x^y + 2^x + pow(y, 1.5) + x**0", &["x", "y"], (0.1, 3.0), |v| v[0].powf(v[1]) + 2f64.powf(v[0]) + v[1].powf(1.5) + 1.0),
        ("log(x) + log10(y) - ln(x*y)", &["x", "y"], (0.01, 10.0), |v| v[0].ln() + v[1].log10() - (v[0] * v[1]).ln()),
        ("sinh(x) - cosh(y) + tan(x/4)", &["x", "y"], (-3.0, 3.0), |v| v[0].sinh() - v[1].cosh() + (v[0] / 4.0).tan()),
        ("asin(x/3) + acos(y/3) + atan(x)", &["x", "y"], (-3.0, 3.0), |v| (v[0] / 3.0).asin() + (v[1] / 3.0).acos() + v[0].atan()),
        ("sign(x)*x - -x^2 + 2^3^2*y", &["x", "y"], (-3.0, 3.0), |v| {
            (if v[0] > 0.0 {
                1.0
            } else if v[0] < 0.0 {
                -1.0
            } else {
                0.0
            }) * v[0]
                + v[0] * v[0]
                + 512.0 * v[1]
        }),
        ("pi*x - 1/3 + sin(1)*y", &["x", "y"], (-3.0, 3.0), |v| std::f64::consts::PI * v[0] - 1.0 / 3.0 + 1f64.sin() * v[1]),
        ("1 - x/y - 2/x", &["x", "y"], (0.5, 3.0), |v| 1.0 - v[0] / v[1] - 2.0 / v[0]),
    ]
}

#[test]
fn eval_matches_direct_computation() {
    let mut rng = Rng::new(1);
    for (src, vars, (lo, hi), direct) in cases() {
        let p = compile(src, vars).unwrap_or_else(|e| panic!("{src}: {e}"));
        for _ in 0..2000 {
            let x: Vec<f64> = vars.iter().map(|_| rng.uniform(lo, hi)).collect();
            let (got, want) = (p.eval(&x), direct(&x));
            assert!(close(got, want, REL), "{src} at {x:?}: got {got}, want {want}");
        }
    }
}

#[test]
fn simple_values() {
    let p = compile("-x1*x2 - 2*x2*x3 - x1 - x3", &["x1", "x2", "x3"]).unwrap();
    assert_eq!(p.eval(&[1.0, 2.0, 3.0]), -2.0 - 12.0 - 1.0 - 3.0);
    let p = compile("2*x1*x2*x3 + 3*x3^2 - x2", &["x1", "x2", "x3"]).unwrap();
    assert_eq!(p.eval(&[0.5, -2.0, 3.0]), -6.0 + 27.0 + 2.0);
    // Inputs beyond those used are ignored; variable order is the caller's.
    let p = compile("w - u2", &["u2", "w", "unused"]).unwrap();
    assert_eq!(p.eval(&[1.0, 10.0, 99.0]), 9.0);
}

#[test]
fn constants_and_used_inputs() {
    let p = compile("2*3 + sqrt(16) - x*0", &["y", "x"]).unwrap();
    assert_eq!(p.is_constant(), None);
    assert!(p.uses(1) && !p.uses(0));
    assert_eq!(p.used_vars(), [1]);
    let c = compile("2^10 - 1/4 + 0*pi", &["x"]).unwrap();
    assert_eq!(c.is_constant(), Some(1023.75));
    assert_eq!(c.eval(&[5.0]), 1023.75);
    assert!(c.used_vars().is_empty());
    assert_eq!(c.n_inputs(), 1);
    let p = compile("x3 + x1", &["x1", "x2", "x3"]).unwrap();
    assert_eq!(p.used_vars(), [0, 2]);
}

#[test]
fn deep_expressions_use_the_heap_stack() {
    // x^2 + (x^2 + (x^2 + ...)) keeps one pending value per level (a plain
    // `x + (...)` would be fused into add-variable instructions).
    let n = 150;
    let src = format!("{}x{}", "x^2 + (".repeat(n), ")".repeat(n));
    let p = compile(&src, &["x"]).unwrap();
    assert!(p.stack_depth() > 64, "depth {}", p.stack_depth());
    assert_eq!(p.eval(&[2.0]), 4.0 * n as f64 + 2.0);
    let iv = p.eval_interval(&[selftrig_expr::Interval::point(2.0)]);
    assert!(iv.contains(4.0 * n as f64 + 2.0) && iv.width() < 1e-10);
    let mid = format!("{}x{}", "sin(x) + (".repeat(30), ")".repeat(30));
    let p = compile(&mid, &["x"]).unwrap();
    assert!(p.stack_depth() > 8 && p.stack_depth() <= 64);
    let want = (0..30).fold(0.5f64, |acc, _| 0.5f64.sin() + acc);
    assert_eq!(p.eval(&[0.5]), want);
}

#[test]
#[should_panic(expected = "inputs given")]
fn too_few_inputs_panic() {
    compile("x + y", &["x", "y"]).unwrap().eval(&[1.0]);
}

#[test]
fn program_is_clone_send_sync() {
    fn check<T: Clone + Send + Sync + 'static>() {}
    check::<Program>();
    let p = compile("x^2 + 1", &["x"]).unwrap();
    let q = p.clone();
    let h = std::thread::spawn(move || q.eval(&[3.0]));
    assert_eq!(h.join().unwrap(), 10.0);
    assert_eq!(p.eval(&[3.0]), 10.0);
}

#[test]
fn substitute_then_simplify() {
    let ast = parse("eta*x1*x2 + eta^2").unwrap();
    let s = ast.substitute("eta", 0.5);
    assert_eq!(s.to_string(), "0.5*x1*x2 + 0.5^2");
    assert_eq!(s.simplify().to_string(), "0.5*x1*x2 + 0.25");
    assert_eq!(s.variables(), ["x1", "x2"]);
    let p = s.compile(&["x1", "x2"]).unwrap();
    assert_eq!(p.eval(&[2.0, 3.0]), 3.25);
}

#[test]
fn simplify_folds_exact_constants_only() {
    let cases = [
        ("2*3 + x", "6 + x"),
        ("x*1 + 0", "x"),
        ("0*x + y", "y"),
        ("x*2*3", "6*x"), // (x*2)*3 = 3*(2*x) = 6*x, exact in real arithmetic
        ("2*(3*x)", "6*x"),
        ("x - -y", "x + y"),
        ("x + -3", "x - 3"),
        ("0 - x", "-x"),
        ("--x", "x"),
        ("x^1 + y^0", "x + 1"),
        ("x/1 + 1/4", "x + 0.25"),
        ("1/3 + x", "1/3 + x"),
        ("sin(0) + cos(0) + sqrt(2.25) + sin(1)", "2.5 + sin(1)"),
        ("0.1 + 0.2", "0.1 + 0.2"),
        ("pi*2", "2*pi"),
    ];
    for (src, want) in cases {
        assert_eq!(parse(src).unwrap().simplify().to_string(), want, "{src}");
    }
}

// ---------------------------------------------------------------------------
// Bit-for-bit agreement with a tree-walking reference.
//
// The tape fuses, reorders registers and skips bounds checks for speed; its
// value must stay the value of the tree with the compiler's documented
// rules: constant subtrees folded with the same `f64` operations, exact
// constant exponents 1, 2, 3, -1, 0.5 as `x`, `x*x`, `x*x*x`, `1/x`,
// `sqrt(x)`, other exact integer exponents by binary powering, everything
// else with `powf`.

/// Binary powering as the compiler documents it: multiply the result by the
/// running square for each set bit of `|n|`, from the lowest bit, then take
/// the reciprocal for negative `n`.
fn powi_reference(x: f64, n: i32) -> f64 {
    let (mut a, mut b, mut r) = (x, n.unsigned_abs(), 1.0);
    loop {
        if b & 1 == 1 {
            r *= a;
        }
        b >>= 1;
        if b == 0 {
            break;
        }
        a *= a;
    }
    if n < 0 {
        1.0 / r
    } else {
        r
    }
}

/// The folded value and exactness of a constant subtree, `None` if it reads
/// a variable.
fn constant(ast: &Ast) -> Option<(f64, bool)> {
    let p = ast.compile(&[]).ok()?;
    let c = p.is_constant()?;
    Some((c, p.eval_interval(&[]).is_point()))
}

fn power_reference(base: f64, exp: &Ast, vars: &[&str], x: &[f64]) -> f64 {
    match constant(exp) {
        Some((1.0, true)) => base,
        Some((2.0, true)) => base * base,
        Some((3.0, true)) => base * base * base,
        Some((-1.0, true)) => 1.0 / base,
        Some((0.5, true)) => base.sqrt(),
        Some((c, true)) if c.fract() == 0.0 && c.abs() <= f64::from(i32::MAX) => powi_reference(base, c as i32),
        Some((c, _)) => base.powf(c),
        None => base.powf(reference(exp, vars, x)),
    }
}

fn sign_reference(v: f64) -> f64 {
    if v > 0.0 {
        1.0
    } else if v < 0.0 {
        -1.0
    } else {
        v
    }
}

fn call_reference(func: Func, args: &[Ast], vars: &[&str], x: &[f64]) -> f64 {
    let a = reference(&args[0], vars, x);
    let b = || reference(&args[1], vars, x);
    match func {
        Func::Sin => a.sin(),
        Func::Cos => a.cos(),
        Func::Tan => a.tan(),
        Func::Asin => a.asin(),
        Func::Acos => a.acos(),
        Func::Atan => a.atan(),
        Func::Sinh => a.sinh(),
        Func::Cosh => a.cosh(),
        Func::Tanh => a.tanh(),
        Func::Exp => a.exp(),
        Func::Ln => a.ln(),
        Func::Log10 => a.log10(),
        Func::Sqrt => a.sqrt(),
        Func::Abs => a.abs(),
        Func::Sign => sign_reference(a),
        Func::Min => a.min(b()),
        Func::Max => a.max(b()),
        Func::Atan2 => a.atan2(b()),
    }
}

/// The value of `ast` at `x`, walking the tree.
fn reference(ast: &Ast, vars: &[&str], x: &[f64]) -> f64 {
    match ast {
        Ast::Num(v) => *v,
        Ast::Var { name, .. } => match vars.iter().position(|v| v == name) {
            Some(i) => x[i],
            None => std::f64::consts::PI,
        },
        Ast::Neg(a) => -reference(a, vars, x),
        Ast::Binary { op, lhs, rhs } => {
            let l = reference(lhs, vars, x);
            match op {
                BinOp::Add => l + reference(rhs, vars, x),
                BinOp::Sub => l - reference(rhs, vars, x),
                BinOp::Mul => l * reference(rhs, vars, x),
                BinOp::Div => l / reference(rhs, vars, x),
                BinOp::Pow => power_reference(l, rhs, vars, x),
            }
        }
        Ast::Call { func, args, .. } => call_reference(*func, args, vars, x),
    }
}

/// A random, fully parenthesised expression of `x`, `y`, `z` (and `pi`)
/// with every node kind; `depth` bounds the nesting.
fn random_source(rng: &mut Rng, depth: u32) -> String {
    const LEAVES: [&str; 12] = ["x", "y", "z", "x", "y", "z", "2", "3", "0.5", "0.1", "pi", "1"];
    const EXPONENTS: [&str; 12] = ["2", "3", "4", "5", "7", "-1", "-2", "-3", "0.5", "1.5", "0", "(1/3)"];
    const FUNCS: [&str; 15] = ["sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "ln", "log10", "sqrt", "abs", "sign"];
    const FUNCS2: [&str; 4] = ["min", "max", "atan2", "pow"];
    let pick = |rng: &mut Rng, n: usize| (rng.next_u64() % n as u64) as usize;
    if depth == 0 || pick(rng, 5) == 0 {
        return LEAVES[pick(rng, LEAVES.len())].to_string();
    }
    let sub = |rng: &mut Rng| random_source(rng, depth - 1);
    match pick(rng, 12) {
        0 => format!("-({})", sub(rng)),
        1 => format!("({})^{}", sub(rng), EXPONENTS[pick(rng, EXPONENTS.len())]),
        2 => format!("({})^({})", sub(rng), sub(rng)),
        3 => format!("{}({})", FUNCS[pick(rng, FUNCS.len())], sub(rng)),
        4 => format!("{}({}, {})", FUNCS2[pick(rng, FUNCS2.len())], sub(rng), sub(rng)),
        k => {
            let op = ["+", "-", "*", "/"][k % 4];
            format!("({}) {op} ({})", sub(rng), sub(rng))
        }
    }
}

/// An input value: mostly ordinary, sometimes zero, a signed zero, one, a
/// huge or tiny magnitude, an infinity or NaN.
fn random_input(rng: &mut Rng) -> f64 {
    const SPECIAL: [f64; 9] = [0.0, -0.0, 1.0, -1.0, 1e300, -1e-300, f64::INFINITY, f64::NEG_INFINITY, f64::NAN];
    match rng.next_u64() % 16 {
        0 => SPECIAL[(rng.next_u64() % SPECIAL.len() as u64) as usize],
        _ => rng.uniform(-3.0, 3.0),
    }
}

/// Equal bits, or both NaN (Rust leaves the payload and sign of a NaN
/// result unspecified when operands are NaN: LLVM commutes sums and
/// products).
fn same_bits(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn assert_matches_reference(src: &str, vars: &[&str], points: &[Vec<f64>]) {
    let ast = parse(src).unwrap_or_else(|e| panic!("{src}: {e}"));
    let p = ast.compile(vars).unwrap_or_else(|e| panic!("{src}: {e}"));
    for x in points {
        let (got, want) = (p.eval(x), reference(&ast, vars, x));
        assert!(same_bits(got, want), "{src} at {x:?}: tape {got:e}, tree {want:e}");
    }
}

#[test]
fn random_expressions_match_the_tree_bit_for_bit() {
    let vars = ["x", "y", "z"];
    let mut rng = Rng::new(11);
    for _ in 0..3000 {
        let depth = 1 + (rng.next_u64() % 6) as u32;
        let src = random_source(&mut rng, depth);
        let points: Vec<Vec<f64>> = (0..40).map(|_| vars.iter().map(|_| random_input(&mut rng)).collect()).collect();
        assert_matches_reference(&src, &vars, &points);
    }
}

#[test]
fn scenario_expressions_match_the_tree_bit_for_bit() {
    let field = ["x1", "x2", "x3", "u1", "u2", "w", "eta"];
    let control = ["x1", "x2", "x3", "eta"];
    let cases: [(&str, &[&str]); 12] = [
        ("u1", &field),
        ("u2", &field),
        ("u2 + w", &field),
        ("eta*x1*x2", &field),
        ("x1*x2", &field),
        ("-x1*x2 - 2*x2*x3 - x1 - x3", &control),
        ("2*x1*x2*x3 + 3*x3^2 - x2", &control),
        ("-x1*x2 - 2*x2*x3 - x1 - x3 + w", &field),
        ("x2 + 0.1*x1*u1", &field),
        ("eta*(1 + 0.5*sin(x2))*u1 + 0.2*u1^2 + 0.3*w*u1 - x1", &field),
        ("-eta*x1 + 2*u2 - x3^4 + x1^5/6", &field),
        ("sqrt(x1 - 0.5)*u1 - (x2 - x3)/(x1 + 2)", &field),
    ];
    let mut rng = Rng::new(12);
    for (src, vars) in cases {
        let points: Vec<Vec<f64>> = (0..5000).map(|_| vars.iter().map(|_| random_input(&mut rng)).collect()).collect();
        assert_matches_reference(src, vars, &points);
    }
}

#[test]
fn program_sets_match_their_programs_bit_for_bit() {
    let vars = ["x", "y", "z"];
    let mut rng = Rng::new(13);
    for _ in 0..300 {
        let n = 1 + (rng.next_u64() % 4) as usize;
        // Some components of a single input, as `x1' = u1`.
        let programs: Vec<Program> = (0..n)
            .map(|_| match rng.next_u64() % 3 {
                0 => compile(vars[(rng.next_u64() % 3) as usize], &vars).unwrap(),
                _ => compile(&random_source(&mut rng, 4), &vars).unwrap(),
            })
            .collect();
        let set = ProgramSet::new(&programs);
        assert_eq!((set.len(), set.n_inputs()), (n, 3));
        let mut out = vec![0.0; n];
        for _ in 0..40 {
            let x: Vec<f64> = vars.iter().map(|_| random_input(&mut rng)).collect();
            set.eval_into(&x, &mut out);
            for (&o, p) in out.iter().zip(&programs) {
                assert!(same_bits(o, p.eval(&x)), "at {x:?}: {o:e}");
            }
        }
    }
    assert!(ProgramSet::new(&[]).is_empty());
}

#[test]
#[should_panic(expected = "outputs given")]
fn program_set_with_a_short_output_panics() {
    let p = compile("x", &["x"]).unwrap();
    ProgramSet::new(&[p.clone(), p]).eval_into(&[1.0], &mut [0.0]);
}
