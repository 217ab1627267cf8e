//! Parsing: precedence, associativity, literals, whitespace, functions,
//! error kinds and positions, printing.

use crate::common;

use common::sexpr;
use selftrig_expr::{compile, parse, Ast, ErrorKind, ExprError};

fn tree(src: &str) -> String {
    sexpr(&parse(src).unwrap_or_else(|e| panic!("{src}: {e}")))
}

fn value(src: &str) -> f64 {
    compile(src, &[]).unwrap().eval(&[])
}

fn err(src: &str) -> ExprError {
    compile(src, &["x", "x1", "x2"]).expect_err(src)
}

#[test]
fn precedence_and_associativity() {
    assert_eq!(tree("-x^2"), "(neg (^ x 2))");
    assert_eq!(tree("2^3^2"), "(^ 2 (^ 3 2))");
    assert_eq!(tree("a-b-c"), "(- (- a b) c)");
    assert_eq!(tree("a/b/c"), "(/ (/ a b) c)");
    assert_eq!(tree("2*-3"), "(* 2 (neg 3))");
    assert_eq!(tree("a + b*c"), "(+ a (* b c))");
    assert_eq!(tree("a*b + c"), "(+ (* a b) c)");
    assert_eq!(tree("-a*b"), "(* (neg a) b)");
    assert_eq!(tree("a^-b^c"), "(^ a (neg (^ b c)))");
    assert_eq!(tree("(a + b)*c"), "(* (+ a b) c)");
    assert_eq!(tree("+x - -y"), "(- x (neg y))");
    // Values that would differ under a wrong precedence.
    assert_eq!(value("-3^2"), -9.0);
    assert_eq!(value("2^3^2"), 512.0);
    assert_eq!(value("5-3-1"), 1.0);
    assert_eq!(value("8/4/2"), 1.0);
    assert_eq!(value("2*-3"), -6.0);
    assert_eq!(value("2^-1"), 0.5);
    assert_eq!(value("(-2)^2"), 4.0);
}

#[test]
fn double_star_is_power() {
    assert_eq!(tree("x**2"), "(^ x 2)");
    assert_eq!(tree("2**3**2"), "(^ 2 (^ 3 2))");
    assert_eq!(value("2**10"), 1024.0);
    assert_eq!(tree("pow(x, 3)"), "(^ x 3)");
}

#[test]
fn numbers() {
    assert_eq!(value("1"), 1.0);
    assert_eq!(value("1.5"), 1.5);
    assert_eq!(value(".5"), 0.5);
    assert_eq!(value("1e-6"), 1e-6);
    assert_eq!(value("2.5E+3"), 2500.0);
    assert_eq!(value("3."), 3.0);
    assert_eq!(value("0.1"), 0.1);
    assert_eq!(value("12345678901234567890"), 12345678901234567890.0);
}

#[test]
fn whitespace_anywhere() {
    assert_eq!(tree(" \t x1\n*\r\n( y +2 ) "), "(* x1 (+ y 2))");
    assert_eq!(tree("sin ( x )"), "(sin x)");
    assert_eq!(tree("x\u{a0}+\u{2003}y"), "(+ x y)");
}

#[test]
fn functions_and_constants() {
    assert_eq!(tree("atan2(y, x)"), "(atan2 y x)");
    assert_eq!(tree("log(x)"), "(ln x)");
    assert_eq!(tree("min(a, max(b, c))"), "(min a (max b c))");
    assert_eq!(value("sqrt(16) + abs(-2) + sign(-5)"), 5.0);
    assert_eq!(value("min(2, 3) * max(2, 3)"), 6.0);
    assert_eq!(value("pi"), std::f64::consts::PI);
    assert_eq!(value("atan2(1, 1)"), 1f64.atan2(1.0));
    assert_eq!(value("log(1)"), 0.0);
    assert_eq!(value("exp(0)"), 1.0);
    assert_eq!(value("cos(pi)"), -1.0);
    // `pi` is a variable when declared.
    let p = compile("2*pi", &["pi"]).unwrap();
    assert_eq!(p.eval(&[10.0]), 20.0);
    // A function name without parentheses is a plain identifier.
    assert_eq!(compile("exp + 1", &["exp"]).unwrap().eval(&[2.0]), 3.0);
}

#[test]
fn variables_in_first_appearance_order() {
    let ast = parse("b*a + sin(c) - a*pi + b").unwrap();
    assert_eq!(ast.variables(), ["b", "a", "c"]);
}

#[test]
fn error_unexpected_token() {
    let e = err("x1 + * 2");
    assert_eq!(e.position, 5);
    assert!(matches!(e.kind, ErrorKind::UnexpectedToken { ref found, .. } if found == "*"));
    assert_eq!(e.to_string(), "expected an operand, found `*` at column 6");
    assert_eq!(e.caret("x1 + * 2"), "x1 + * 2\n     ^");

    let e = err("x x1");
    assert_eq!(e.position, 2);
    assert!(matches!(e.kind, ErrorKind::UnexpectedToken { ref found, .. } if found == "x1"));

    let e = err("2 * * 3");
    assert_eq!(e.position, 4);
    assert!(matches!(e.kind, ErrorKind::UnexpectedToken { .. }));

    let e = err("sin(x,)");
    assert_eq!(e.position, 6);
    assert!(matches!(e.kind, ErrorKind::UnexpectedToken { ref found, .. } if found == ")"));
}

#[test]
fn error_unknown_variable() {
    let e = compile("x + y", &["x"]).unwrap_err();
    assert_eq!(e.kind, ErrorKind::UnknownVariable { name: "y".into() });
    assert_eq!(e.position, 4);
    assert_eq!(e.to_string(), "unknown variable `y` at column 5");
    // The first unknown identifier in source order is reported.
    let e = compile("a*(x + b)", &["x"]).unwrap_err();
    assert_eq!((e.kind, e.position), (ErrorKind::UnknownVariable { name: "a".into() }, 0));
    let e = compile("x*(x + b) + c", &["x"]).unwrap_err();
    assert_eq!((e.kind, e.position), (ErrorKind::UnknownVariable { name: "b".into() }, 7));
}

#[test]
fn positions_are_character_columns() {
    // U+00A0 and U+2003 are two and three bytes long in UTF-8.
    let src = "x +\u{a0}\u{2003}y";
    let e = compile(src, &["x"]).unwrap_err();
    assert_eq!(e.position, 5);
    assert_eq!(e.caret(src), format!("{src}\n     ^"));
    // Letters of any script are identifiers; other symbols are not.
    let e = compile("x + é", &["x"]).unwrap_err();
    assert_eq!((e.kind, e.position), (ErrorKind::UnknownVariable { name: "é".into() }, 4));
    let e = compile("θ² + x", &["θ", "x"]).unwrap_err();
    assert_eq!((e.kind, e.position), (ErrorKind::UnknownVariable { name: "θ²".into() }, 0));
    let e = compile("θ + x ⋅ 2", &["θ", "x"]).unwrap_err();
    assert_eq!((e.kind, e.position), (ErrorKind::UnexpectedChar { found: '⋅' }, 6));
}

#[test]
fn unicode_identifiers() {
    let p = compile("-ω^2*sin(θ) + θ_ref - θ_k2", &["θ", "ω", "θ_ref", "θ_k2"]).unwrap();
    assert_eq!(p.eval(&[0.5, 2.0, 1.0, 0.25]), -4.0 * 0.5f64.sin() + 1.0 - 0.25);
    assert_eq!(parse("Ω*é").unwrap().variables(), ["Ω", "é"]);
    assert_eq!(parse("sin(φ)").unwrap().to_string(), "sin(φ)");
    // The constant and the functions keep their names; a digit still starts a number.
    let e = compile("2θ", &["θ"]).unwrap_err();
    assert_eq!(e.position, 1);
}

#[test]
fn error_unknown_function() {
    let e = err("x + foo(x)");
    assert_eq!(e.kind, ErrorKind::UnknownFunction { name: "foo".into() });
    assert_eq!(e.position, 4);
    assert_eq!(e.to_string(), "unknown function `foo` at column 5");
}

#[test]
fn error_wrong_arity() {
    let e = err("sin(x, x1)");
    assert_eq!(e.kind, ErrorKind::WrongArity { name: "sin".into(), expected: 1, got: 2 });
    assert_eq!(e.position, 0);
    assert_eq!(e.to_string(), "function `sin` takes 1 argument, got 2 at column 1");
    let e = err("2 + atan2(x)");
    assert_eq!((e.kind, e.position), (ErrorKind::WrongArity { name: "atan2".into(), expected: 2, got: 1 }, 4));
    let e = err("pow(x)");
    assert_eq!((e.kind, e.position), (ErrorKind::WrongArity { name: "pow".into(), expected: 2, got: 1 }, 0));
    let e = err("cos()");
    assert_eq!((e.kind, e.position), (ErrorKind::WrongArity { name: "cos".into(), expected: 1, got: 0 }, 0));
}

#[test]
fn error_unbalanced_paren() {
    let e = err("(x + 1");
    assert_eq!((e.kind.clone(), e.position), (ErrorKind::UnbalancedParen, 0));
    assert_eq!(e.to_string(), "unbalanced parenthesis at column 1");
    let e = err("2*(x + (x1 - 1)");
    assert_eq!((e.kind, e.position), (ErrorKind::UnbalancedParen, 2));
    let e = err("x + 1)");
    assert_eq!((e.kind, e.position), (ErrorKind::UnbalancedParen, 5));
    let e = err("sin(x");
    assert_eq!((e.kind, e.position), (ErrorKind::UnbalancedParen, 3));
    let e = err(")");
    assert_eq!((e.kind, e.position), (ErrorKind::UnbalancedParen, 0));
    // An empty pair is an unexpected token, not an imbalance.
    let e = err("x*()");
    assert_eq!(e.position, 3);
    assert!(matches!(e.kind, ErrorKind::UnexpectedToken { .. }));
}

#[test]
fn error_unexpected_char() {
    let e = err("x $ 2");
    assert_eq!((e.kind.clone(), e.position), (ErrorKind::UnexpectedChar { found: '$' }, 2));
    assert_eq!(e.to_string(), "unexpected character `$` at column 3");
    let e = err("x1 = 2");
    assert_eq!((e.kind, e.position), (ErrorKind::UnexpectedChar { found: '=' }, 3));
}

#[test]
fn error_unexpected_end() {
    let e = err("x +");
    assert_eq!((e.kind.clone(), e.position), (ErrorKind::UnexpectedEnd, 3));
    assert_eq!(e.caret("x +"), "x +\n   ^");
    let e = err("");
    assert_eq!((e.kind, e.position), (ErrorKind::UnexpectedEnd, 0));
    let e = err("2^");
    assert_eq!((e.kind, e.position), (ErrorKind::UnexpectedEnd, 2));
    let e = err("-");
    assert_eq!((e.kind, e.position), (ErrorKind::UnexpectedEnd, 1));
}

#[test]
fn error_invalid_number() {
    for (src, pos) in [("x + 1e", 4), ("1.2.3", 0), ("2*.", 2), ("3e+", 0), ("x + 2.5ex", 4), (".e5", 0)] {
        let e = err(src);
        assert_eq!((e.kind, e.position), (ErrorKind::InvalidNumber, pos), "{src}");
    }
}

#[test]
fn error_too_deep() {
    let deep = format!("{}x{}", "(".repeat(1000), ")".repeat(1000));
    assert_eq!(err(&deep).kind, ErrorKind::TooDeep);
    let minus = format!("{}x", "-".repeat(1000));
    assert_eq!(err(&minus).kind, ErrorKind::TooDeep);
    // Just below the limit is fine.
    let ok = format!("{}x{}", "(".repeat(200), ")".repeat(200));
    assert_eq!(compile(&ok, &["x"]).unwrap().eval(&[3.0]), 3.0);
}

#[test]
fn error_is_std_error() {
    let e: Box<dyn std::error::Error> = Box::new(err("x +"));
    assert_eq!(e.to_string(), "unexpected end of expression at column 4");
}

#[test]
fn caret_on_multiline_source() {
    let src = "x +\n\ty $ 1";
    let e = compile(src, &["x", "y"]).unwrap_err();
    assert_eq!(e.position, 7);
    assert_eq!(e.caret(src), "\ty $ 1\n\t  ^");
}

#[test]
fn display_minimal_parentheses() {
    let cases = [
        ("-x1*x2 - 2*x2*x3 - x1 - x3", "-x1*x2 - 2*x2*x3 - x1 - x3"),
        ("a - (b - c)", "a - (b - c)"),
        ("(a - b) - c", "a - b - c"),
        ("a + (b + c)", "a + (b + c)"),
        ("a / (b * c)", "a/(b*c)"),
        ("(a / b) * c", "a/b*c"),
        ("-(x^2)", "-x^2"),
        ("(-x)^2", "(-x)^2"),
        ("2^(3^2)", "2^3^2"),
        ("(2^3)^2", "(2^3)^2"),
        ("-(a*b)", "-(a*b)"),
        ("a * (-b)", "a*-b"),
        ("x^(-2)", "x^-2"),
        ("--x", "--x"),
        ("sin(x + 1)^2", "sin(x + 1)^2"),
        ("atan2(y, x - 1)", "atan2(y, x - 1)"),
        ("x**2", "x^2"),
        ("log(x)", "ln(x)"),
        ("1e-7*x + 2.5e20", "1e-7*x + 2.5e20"),
        ("0.1 + .5", "0.1 + 0.5"),
    ];
    for (src, want) in cases {
        assert_eq!(parse(src).unwrap().to_string(), want, "{src}");
    }
    // Hand-built trees with negative and non-finite numbers re-parse.
    let t = Ast::binary(selftrig_expr::BinOp::Pow, Ast::Num(-2.0), Ast::binary(selftrig_expr::BinOp::Sub, Ast::var("x"), Ast::Num(-0.5)));
    assert_eq!(t.to_string(), "(-2)^(x - -0.5)");
    assert_eq!(tree(&t.to_string()), "(^ (neg 2) (- x (neg 0.5)))");
    assert_eq!(Ast::Num(f64::INFINITY).to_string(), "(1/0)");
    assert_eq!(value(&Ast::Num(f64::NEG_INFINITY).to_string()), f64::NEG_INFINITY);
}

#[test]
fn long_flat_chains() {
    // Left-associative chains are not limited by MAX_NESTING; the recursive
    // tree algorithms handle them (here on a 2 MiB test-thread stack).
    let n = 1500;
    let src = vec!["x"; n].join(" + ");
    let ast = parse(&src).unwrap();
    assert_eq!(ast.to_string(), src);
    let p = ast.compile(&["x"]).unwrap();
    assert_eq!(p.eval(&[0.5]), 0.5 * n as f64);
    let d = ast.derivative("x").compile(&["x"]).unwrap();
    assert_eq!(d.is_constant(), Some(n as f64));
}
