//! Polynomial arithmetic, derivatives, evaluation and conversion (no solver).

use selftrig_sos::linalg::{is_hurwitz, min_eigenvalue, sym_eigen};
use selftrig_sos::{monomials, Poly, PolyError, PolySystem};

fn vars(n: &[&str]) -> Vec<String> {
    n.iter().map(|s| s.to_string()).collect()
}

fn conv(src: &str, v: &[&str]) -> Result<Poly, PolyError> {
    let lookup = |s: &str| v.iter().position(|n| *n == s).map(|i| Poly::var(v.len(), i));
    Poly::from_ast(&selftrig_expr::parse(src).unwrap(), v.len(), &lookup)
}

#[test]
fn arithmetic_against_direct_evaluation() {
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let p = x.mul(&x).scale(3.0).add(&y.scale(-2.0)).add(&Poly::constant(2, 1.5)); // 3x^2 - 2y + 1.5
    let q = x.mul(&y).sub(&Poly::constant(2, 1.0)); // xy - 1
    let pts = [[0.3, -1.2], [2.0, 0.5], [-1.7, 3.1]];
    for z in pts {
        let (a, b) = (z[0], z[1]);
        let pv = 3.0 * a * a - 2.0 * b + 1.5;
        let qv = a * b - 1.0;
        assert!((p.eval(&z) - pv).abs() < 1e-12);
        assert!((p.add(&q).eval(&z) - (pv + qv)).abs() < 1e-12);
        assert!((p.sub(&q).eval(&z) - (pv - qv)).abs() < 1e-12);
        assert!((p.mul(&q).eval(&z) - pv * qv).abs() < 1e-10);
        assert!((q.pow(3).eval(&z) - qv.powi(3)).abs() < 1e-9);
        assert!((p.scale(-0.5).eval(&z) + 0.5 * pv).abs() < 1e-12);
        // d/dx (3x^2 - 2y + 1.5)(xy - 1) = 6x (xy - 1) + (3x^2 - 2y + 1.5) y
        let d = p.mul(&q).derivative(0).eval(&z);
        assert!((d - (6.0 * a * qv + pv * b)).abs() < 1e-9);
        assert!((p.derivative(1).eval(&z) + 2.0).abs() < 1e-12);
    }
    assert_eq!(p.degree(), 2);
    assert_eq!(q.pow(0), Poly::constant(2, 1.0));
    assert!(x.sub(&x).is_zero());
    // compose: p(x + y, 2) in two variables
    let c = p.compose(&[x.add(&y), Poly::constant(2, 2.0)]);
    assert!((c.eval(&[0.5, 0.25]) - (3.0 * 0.75f64.powi(2) - 4.0 + 1.5)).abs() < 1e-12);
}

#[test]
fn monomial_bases() {
    assert_eq!(monomials(3, 2, 2).len(), 6);
    assert_eq!(monomials(3, 2, 4).len(), 6 + 10 + 15);
    assert_eq!(monomials(2, 0, 3).len(), 10);
    assert_eq!(monomials(2, 1, 1), vec![vec![1, 0], vec![0, 1]]);
    assert!(monomials(3, 3, 2).is_empty());
}

#[test]
fn conversion() {
    let p = conv("2*x1*x2*x3 + 3*x3^2 - x2", &["x1", "x2", "x3"]).unwrap();
    assert_eq!(p.coeff(&[1, 1, 1]), 2.0);
    assert_eq!(p.coeff(&[0, 0, 2]), 3.0);
    assert_eq!(p.coeff(&[0, 1, 0]), -1.0);
    assert_eq!(p.len(), 3);
    let q = conv("-(x1 - 1)^2 / 4 + x2 ** 2", &["x1", "x2"]).unwrap();
    assert!((q.eval(&[3.0, 0.5]) - (-1.0 + 0.25)).abs() < 1e-15);
    assert!(matches!(conv("sin(x1)", &["x1"]), Err(PolyError::Function { func: "sin", .. })));
    assert!(matches!(conv("x1/x2", &["x1", "x2"]), Err(PolyError::VariableDivisor { .. })));
    assert!(matches!(conv("x1^0.5", &["x1"]), Err(PolyError::Exponent { .. })));
    assert!(matches!(conv("x1^x1", &["x1"]), Err(PolyError::VariableExponent { .. })));
    assert!(matches!(conv("y", &["x1"]), Err(PolyError::UnknownVariable { .. })));
    // Constant sub-expressions fold, as everywhere in the workspace.
    assert_eq!(conv("cos(0.1)*x1", &["x1"]).unwrap().coeff(&[1]), 0.1f64.cos());
}

#[test]
fn rigid_body_closed_loop() {
    let text = selftrig::examples::example("rigid-body").unwrap();
    let model = selftrig::scenario::from_str(text, "t").unwrap().model;
    let sys = PolySystem::from_model(&model).unwrap();
    assert_eq!(sys.variables, vars(&["eta", "x1", "x2", "x3"]));
    let a = sys.linearisation(&[8.2]);
    let expect = [[-1.0, 0.0, -1.0], [0.0, -1.0, 0.0], [0.0, 0.0, 0.0]];
    for i in 0..3 {
        for j in 0..3 {
            assert!((a[i][j] - expect[i][j]).abs() < 1e-14);
        }
    }
    assert!(!is_hurwitz(&a));
    assert!(is_hurwitz(&vec![vec![-1.0, 5.0], vec![0.0, -2.0]]));
    // x3dot = eta x1 x2
    assert_eq!(sys.field[2].coeff(&[1, 1, 1, 0]), 1.0);
}

#[test]
fn non_polynomial_model_is_rejected() {
    let text = selftrig::examples::example("rigid-body").unwrap().replace("eta*x1*x2\"", "eta*sin(x1)\"");
    let model = selftrig::scenario::from_str(&text, "t").unwrap().model;
    let e = PolySystem::from_model(&model).unwrap_err().to_string();
    assert!(e.contains("dynamics[2]") && e.contains("sin") && e.contains("not polynomial"), "{e}");
}

#[test]
fn constant_sub_expressions_in_the_model_fold() {
    // cos(0.1)*x1 in the dynamics and 2^2/4 in the law: polynomial for the SOS tools too.
    let text = selftrig::examples::example("rigid-body")
        .unwrap()
        .replace("eta*x1*x2\"", "eta*x1*x2 - (1 - cos(0.1))*x3\"")
        .replace("- x1 - x3\"", "- 2^2/4*x1 - x3\"");
    assert!(text.contains("cos(0.1)") && text.contains("2^2/4"), "{text}");
    let model = selftrig::scenario::from_str(&text, "t").unwrap().model;
    let sys = PolySystem::from_model(&model).unwrap();
    assert_eq!(sys.field[2].coeff(&[0, 0, 0, 1]), -(1.0 - 0.1f64.cos()));
    assert_eq!(sys.field[0].coeff(&[0, 1, 0, 0]), -1.0);
}

#[test]
fn jacobi() {
    let a = vec![vec![2.0, 1.0, 0.0], vec![1.0, 2.0, 1.0], vec![0.0, 1.0, 2.0]];
    let (l, v) = sym_eigen(&a);
    let s = 2f64.sqrt();
    for (x, y) in l.iter().zip([2.0 - s, 2.0, 2.0 + s]) {
        assert!((x - y).abs() < 1e-12);
    }
    // A v = l v for the first eigenvector
    for r in 0..3 {
        let av: f64 = (0..3).map(|k| a[r][k] * v[k][0]).sum();
        assert!((av - l[0] * v[r][0]).abs() < 1e-12);
    }
    assert!((min_eigenvalue(&a) - (2.0 - s)).abs() < 1e-12);
}
