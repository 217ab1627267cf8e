//! No expression crashes a pass: the parser refuses trees deeper than `MAX_DEPTH` with a
//! short message, and every recursive algorithm (printing, compiling, point and interval
//! evaluation, simplifying, differentiating, compiling and printing the derivative,
//! substitution, polynomial expansion, cloning, comparing, dropping) runs on the deepest
//! trees the parser accepts, of every shape, on a 2 MiB thread stack (the default of test
//! threads and of rayon's workers), in a debug build.

use selftrig_expr::{excerpt, parse, Ast, ErrorKind, Interval, Poly, PolyError, EXCERPT, MAX_DEPTH, MAX_NESTING};

const STACK: usize = 2 << 20;

/// Runs `f` on a thread with a 2 MiB stack (a stack overflow aborts the test binary).
fn on_small_stack<T: Send + 'static>(f: impl FnOnce() -> T + Send + 'static) -> T {
    std::thread::Builder::new().stack_size(STACK).spawn(f).unwrap().join().unwrap()
}

/// Every pass over the tree of `src`; returns the value at `x = 0.5, y = 2` for a check.
fn every_pass(src: &str) -> f64 {
    let ast = parse(src).unwrap_or_else(|e| panic!("{}: {e}", excerpt(src)));
    let printed = ast.to_string();
    assert_eq!(parse(&printed).unwrap(), ast, "printing round-trips");
    let vars = ["x", "y"];
    let p = ast.compile(&vars).unwrap();
    let v = p.eval(&[0.5, 2.0]);
    let iv = p.eval_interval(&[Interval::point(0.5), Interval::point(2.0)]);
    assert!(v.is_nan() || iv.is_empty() || (iv.lo <= v && v <= iv.hi), "{v} in {iv:?}");
    let s = ast.simplify();
    let _ = s.compile(&vars).unwrap().eval(&[0.5, 2.0]);
    for var in vars {
        let d = ast.derivative(var);
        let _ = d.to_string();
        let _ = d.compile(&vars).unwrap().eval(&[0.5, 2.0]);
    }
    assert!(ast.variables().len() <= 2);
    assert!(ast.depends_on("x") || ast.depends_on("y") || ast.variables().is_empty());
    let sub = ast.substitute("y", 2.0);
    let _ = sub.compile(&vars).unwrap();
    let copy = ast.clone();
    assert_eq!(copy, ast);
    let _ = format!("{ast:?}").len();
    let lookup = |n: &str| match n {
        "x" => Some(Poly::var(2, 0)),
        "y" => Some(Poly::var(2, 1)),
        _ => None,
    };
    match Poly::from_ast(&ast, 2, &lookup) {
        Ok(poly) => {
            let _ = poly.to_text(&["x".into(), "y".into()]);
        }
        Err(e) => assert!(e.to_string().len() < 400, "a short polynomial error: {e}"),
    }
    drop((ast, s, sub, copy));
    v
}

/// A chain of `n` terms joined by the operators of `ops` in turn.
fn chain(term: &str, ops: &[&str], n: usize) -> String {
    let mut s = String::from(term);
    for i in 1..n {
        s.push_str(ops[i % ops.len()]);
        s.push_str(term);
    }
    s
}

#[test]
fn deepest_accepted_trees_pass_every_algorithm() {
    let shapes: Vec<(&str, String)> = vec![
        ("sum", chain("x", &[" + "], MAX_DEPTH)),
        ("product", chain("x", &["*"], MAX_DEPTH)),
        ("mixed", chain("y", &[" - ", "*", " + ", "/"], MAX_DEPTH)),
        ("quotients", chain("x", &["/"], MAX_DEPTH)),
        ("powers in a product", chain("x^y", &["*"], MAX_DEPTH / 2)),
        ("functions in a product", chain("sin(x)", &["*", "/"], MAX_DEPTH / 2)),
        // Nested parentheses, each holding a chain: depth = nesting + chain length.
        ("nested chains", {
            let depth = MAX_NESTING - 1;
            let per = (MAX_DEPTH - depth) / depth;
            let mut s = chain("x", &["*", " + "], per);
            for _ in 0..depth - 1 {
                s = format!("exp({s})*{}", chain("y", &[" - "], per));
            }
            s
        }),
        ("right powers", {
            let mut s = String::from("x");
            for _ in 0..MAX_NESTING - 2 {
                s = format!("y^{s}");
            }
            s
        }),
        ("min max atan2", {
            let mut s = String::from("x");
            for i in 0..MAX_NESTING - 2 {
                s = match i % 3 {
                    0 => format!("min({s}, y)"),
                    1 => format!("max(x, {s})"),
                    _ => format!("atan2({s}, x + y)"),
                };
            }
            s
        }),
    ];
    for (name, src) in shapes {
        let value = on_small_stack(move || every_pass(&src));
        // Spot checks of values the chains have in closed form.
        match name {
            "sum" => assert_eq!(value, 0.5 * MAX_DEPTH as f64, "{name}"),
            "product" => assert_eq!(value, 0.5f64.powi(MAX_DEPTH as i32), "{name}"),
            _ => {}
        }
    }
}

#[test]
fn fifty_thousand_terms_are_refused_briefly() {
    // The input: a flat sum of 50,000 terms (400 kB) overflowed the stack.
    let src = chain("x1", &[" + "], 50_000);
    let e = on_small_stack(move || {
        let e = parse(&src).unwrap_err();
        (e.clone(), e.caret(&src), e.to_string())
    });
    assert_eq!(e.0.kind, ErrorKind::TooLong);
    // The operator that would make the tree one level deeper than MAX_DEPTH.
    assert_eq!(e.0.position, MAX_DEPTH * 5 - 2);
    assert!(e.2.contains("more than 2000 operations"), "{}", e.2);
    let (line, caret) = e.1.split_once('\n').unwrap();
    assert!(line.starts_with("...") && line.ends_with("..."), "{line}");
    assert_eq!(line.chars().count(), EXCERPT + 6);
    assert_eq!(&line[caret.len() - 1..caret.len()], "+", "the caret under the operator: {}", e.1);
}

#[test]
fn one_term_past_the_limit_is_refused() {
    for ops in [[" + "], ["*"], ["^"]] {
        let ok = chain("x", &ops, MAX_DEPTH);
        let over = chain("x", &ops, MAX_DEPTH + 1);
        let (ok, over) = on_small_stack(move || (parse(&ok).map(|_| ()), parse(&over).map(|_| ()).unwrap_err().kind));
        if ops[0] == "^" {
            // Powers nest (right-associative): the nesting limit comes first.
            assert_eq!(over, ErrorKind::TooDeep);
        } else {
            assert_eq!(ok, Ok(()));
            assert_eq!(over, ErrorKind::TooLong);
        }
    }
    // Unary minus and calls count towards the depth too.
    let neg = format!("-({})", chain("x", &[" + "], MAX_DEPTH));
    let call = format!("sin({})", chain("x", &[" + "], MAX_DEPTH));
    let inner = format!("({}) + x", chain("x", &[" + "], MAX_DEPTH));
    for src in [neg, call, inner] {
        let kind = on_small_stack(move || parse(&src).unwrap_err().kind);
        assert_eq!(kind, ErrorKind::TooLong);
    }
}

#[test]
fn long_lines_are_cut_around_the_error() {
    let src = format!("{} + $ + {}", "x".repeat(200), "y".repeat(200));
    let e = parse(&src).unwrap_err();
    assert_eq!(e.position, 203);
    let shown = e.caret(&src);
    let (line, caret) = shown.split_once('\n').unwrap();
    assert_eq!(line, format!("...{} + $ + {}...", "x".repeat(27), "y".repeat(26)));
    assert_eq!(caret, format!("{}^", " ".repeat(33)));
    // Short lines are shown whole, as before.
    assert_eq!(parse("x $").unwrap_err().caret("x $"), "x $\n  ^");
    // An error at the very end of a long line.
    let src = format!("{} +", "x".repeat(100));
    let e = parse(&src).unwrap_err();
    let shown = e.caret(&src);
    let (line, caret) = shown.split_once('\n').unwrap();
    assert!(line.starts_with("...x") && line.ends_with(" +"), "{line}");
    assert_eq!(caret.len(), line.chars().count() + 1);
}

#[test]
fn polynomial_expansions_are_bounded() {
    let lookup = |n: &str| match n {
        "x" => Some(Poly::var(4, 0)),
        "y" => Some(Poly::var(4, 1)),
        "z" => Some(Poly::var(4, 2)),
        "w" => Some(Poly::var(4, 3)),
        _ => None,
    };
    for src in ["((x^64)^64)^64", "((x + y + z + w)^16)^4", "((x + y + z + w)^32)^2*(x + y)^64"] {
        let e = Poly::from_ast(&parse(src).unwrap(), 4, &lookup).unwrap_err();
        assert!(matches!(e, PolyError::TooLarge { .. }), "{src}: {e}");
    }
    // Within the limits the expansion is exact: (x + y)^10 has the binomial coefficients.
    let p = Poly::from_ast(&parse("(x + y)^10").unwrap(), 4, &lookup).unwrap();
    assert_eq!(p.len(), 11);
    assert_eq!(p.coeff(&[5, 5, 0, 0]), 252.0);
    assert_eq!(p.coeff(&[3, 7, 0, 0]), 120.0);
    // Messages quote a bounded excerpt of the offending expression.
    let long = format!("({})/x", chain("y", &[" + "], 500));
    let e = Poly::from_ast(&parse(&long).unwrap(), 4, &lookup).unwrap_err();
    assert!(e.to_string().len() < 250, "{e}");
    assert!(e.to_string().contains("... (2001 characters)"), "{e}");
}

#[test]
fn excerpt_keeps_short_sources_and_cuts_long_ones() {
    assert_eq!(excerpt(""), "");
    let sixty = "θ".repeat(EXCERPT);
    assert_eq!(excerpt(&sixty), sixty);
    let more = "θ".repeat(EXCERPT + 1);
    assert_eq!(excerpt(&more), format!("{sixty}... (61 characters)"));
}

/// A hand-built tree as deep as a derivative of the deepest parsed tree can be is still
/// printed, compiled and dropped on a small stack.
#[test]
fn derivative_depth_is_within_four_times_the_tree() {
    let src = chain("x", &["*"], MAX_DEPTH);
    let depth = on_small_stack(move || {
        fn depth(a: &Ast) -> usize {
            match a {
                Ast::Num(_) | Ast::Var { .. } => 1,
                Ast::Neg(x) => 1 + depth(x),
                Ast::Binary { lhs, rhs, .. } => 1 + depth(lhs).max(depth(rhs)),
                Ast::Call { args, .. } => 1 + args.iter().map(depth).max().unwrap_or(0),
            }
        }
        depth(&parse(&src).unwrap().derivative("x"))
    });
    assert!(depth <= 4 * MAX_DEPTH, "{depth}");
    assert!(depth > MAX_DEPTH, "the product rule deepens the tree: {depth}");
}
