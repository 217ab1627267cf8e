//! Traffic models of PETC on linear loops (`selftrig::traffic`), against independent
//! computations: witnesses re-simulated, 20,000 sampled directions classified with a Taylor
//! matrix exponential written here, every certificate re-checked with a Cholesky factorisation
//! written here, closed-form loops, and Karp's algorithm against brute-force cycle enumeration.

use crate::support;
use selftrig::model::Disturbances;
use selftrig::scenario::Problem;
use selftrig::sim::{SampleRecorder, Simulator};
use selftrig::traffic::{karp, traffic, RegionStatus, Traffic, TrafficOptions};
use support::problem;

type Mat = Vec<Vec<f64>>;

fn mul(a: &Mat, b: &Mat) -> Mat {
    (0..a.len()).map(|i| (0..b[0].len()).map(|j| (0..b.len()).map(|k| a[i][k] * b[k][j]).sum()).collect()).collect()
}

fn tr(a: &Mat) -> Mat {
    (0..a[0].len()).map(|j| a.iter().map(|r| r[j]).collect()).collect()
}

fn eye(n: usize) -> Mat {
    (0..n).map(|i| (0..n).map(|j| f64::from(u8::from(i == j))).collect()).collect()
}

/// `exp(F t)`: scaling to `|F t / 2^s|_inf <= 1/8`, Taylor to 25 terms, squaring.
fn expm(f: &Mat, t: f64) -> Mat {
    let norm = f.iter().map(|r| r.iter().map(|v| v.abs()).sum::<f64>()).fold(0.0, f64::max) * t;
    let s = if norm > 0.125 { (norm / 0.125).log2().ceil() as i32 } else { 0 };
    let x: Mat = f.iter().map(|r| r.iter().map(|v| v * t / 2f64.powi(s)).collect()).collect();
    let (mut sum, mut term) = (eye(f.len()), eye(f.len()));
    for k in 1..=25 {
        term = mul(&term, &x).into_iter().map(|r| r.into_iter().map(|v| v / k as f64).collect()).collect();
        for (a, b) in sum.iter_mut().zip(&term) {
            for (p, q) in a.iter_mut().zip(b) {
                *p += q;
            }
        }
    }
    for _ in 0..s {
        sum = mul(&sum, &sum);
    }
    sum
}

/// A loop as this test knows it: `A`, `B K`, the rule's `Q` over `[x; x_k]`, `h`, `kbar`.
struct Known {
    a: Mat,
    bk: Mat,
    q: Mat,
    h: f64,
    kbar: u64,
}

impl Known {
    fn n(&self) -> usize {
        self.a.len()
    }
    /// `M_i = E11 + E12` of `E = exp([[A, BK], [0, 0]] i h)`.
    fn m(&self, i: u64) -> Mat {
        let n = self.n();
        let mut f = vec![vec![0.0; 2 * n]; 2 * n];
        for r in 0..n {
            for c in 0..n {
                f[r][c] = self.a[r][c];
                f[r][n + c] = self.bk[r][c];
            }
        }
        let e = expm(&f, i as f64 * self.h);
        (0..n).map(|r| (0..n).map(|c| e[r][c] + e[r][n + c]).collect()).collect()
    }
    /// `N_i = [M_i; I]' Q [M_i; I]`.
    fn nq(&self, i: u64) -> Mat {
        let n = self.n();
        let m = self.m(i);
        let z: Mat = (0..2 * n).map(|r| if r < n { m[r].clone() } else { eye(n)[r - n].clone() }).collect();
        let g = mul(&mul(&tr(&z), &self.q), &z);
        (0..n).map(|r| (0..n).map(|c| 0.5 * (g[r][c] + g[c][r])).collect()).collect()
    }
    /// The inter-sample times of the first `levels` samples from `x`.
    fn sequence(&self, x: &[f64], levels: usize, ms: &[Mat], ns: &[Mat]) -> Vec<u64> {
        let mut y = x.to_vec();
        let mut out = Vec::new();
        for _ in 0..levels {
            let k = (1..self.kbar).find(|&i| quad(&ns[i as usize - 1], &y) > 0.0).unwrap_or(self.kbar);
            out.push(k);
            y = mv(&ms[k as usize - 1], &y);
            let r = y.iter().map(|v| v * v).sum::<f64>().sqrt();
            y.iter_mut().for_each(|v| *v /= r);
        }
        out
    }
}

fn mv(m: &Mat, y: &[f64]) -> Vec<f64> {
    m.iter().map(|r| r.iter().zip(y).map(|(a, b)| a * b).sum()).collect()
}

fn quad(m: &Mat, y: &[f64]) -> f64 {
    mv(m, y).iter().zip(y).map(|(a, b)| a * b).sum()
}

/// `Q` of the relative rule `|x_k - x|^2 - c^2 |x|^2`.
fn relative_q(n: usize, c: f64) -> Mat {
    let mut q = vec![vec![0.0; 2 * n]; 2 * n];
    for i in 0..n {
        q[i][i] = 1.0 - c * c;
        q[i][n + i] = -1.0;
        q[n + i][i] = -1.0;
        q[n + i][n + i] = 1.0;
    }
    q
}

/// Whether the symmetric `t` minus `shift I` has a Cholesky factorisation with positive pivots.
fn cholesky_pd(t: &Mat, shift: f64) -> bool {
    let n = t.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = t[i][i] - shift - s;
                if d <= 0.0 {
                    return false;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (t[i][j] - s) / l[j][j];
            }
        }
    }
    true
}

fn petc(name: &str, h: f64, kbar: u64, rule: &str) -> String {
    format!("[[strategy]]\nname = \"{name}\"\nkind = \"petc\"\nperiod = {h:?}\nheartbeat = {kbar}\n{rule}\n")
}

/// The petc test's loop: `A = [[0, 1], [-1.5, 3]]` (nominal `a`), `B = [0; 1]`, `K = [-2.5, -4]`.
fn loop2(strategies: &str) -> (Problem, Mat, Mat) {
    let text = format!(
        "name = \"l2\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"-a*x1 + 3*x2 + u\"]\n\
         [model.parameters.a]\nnominal = 1.5\nactual = 2.0\n\
         [controller]\nlaw = [\"-(1 + a)*x1 - 4*x2\"]\n[simulation]\nhorizon = 5.0\n[initial_conditions]\npoints = [[1.0, 0.0]]\n{strategies}"
    );
    (problem(&text), vec![vec![0.0, 1.0], vec![-1.5, 3.0]], vec![vec![0.0, 0.0], vec![-2.5, -4.0]])
}

/// A triple integrator with `u = -x1 - 3 x2 - 3 x3` (poles at -1).
fn loop3(strategies: &str) -> (Problem, Mat, Mat) {
    let text = format!(
        "name = \"l3\"\n[model]\nstates = [\"x1\", \"x2\", \"x3\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"x3\", \"u\"]\n\
         [controller]\nlaw = [\"-x1 - 3*x2 - 3*x3\"]\n[simulation]\nhorizon = 5.0\n[initial_conditions]\npoints = [[1.0, 0.0, 0.0]]\n{strategies}"
    );
    let a = vec![vec![0.0, 1.0, 0.0], vec![0.0, 0.0, 1.0], vec![0.0; 3]];
    let bk = vec![vec![0.0; 3], vec![0.0; 3], vec![-1.0, -3.0, -3.0]];
    (problem(&text), a, bk)
}

/// `x' = u`, `u = -x` in `n` decoupled copies: `M_i = (1 - i h) I`.
fn integrators(n: usize, strategies: &str) -> (Problem, Mat, Mat) {
    let names: Vec<String> = (1..=n).map(|i| format!("\"x{i}\"")).collect();
    let inputs: Vec<String> = (1..=n).map(|i| format!("\"u{i}\"")).collect();
    let laws: Vec<String> = (1..=n).map(|i| format!("\"-x{i}\"")).collect();
    let x0: Vec<String> = (0..n).map(|_| "1.0".to_string()).collect();
    let text = format!(
        "name = \"int\"\n[model]\nstates = [{}]\ninputs = [{}]\ndynamics = [{}]\n[controller]\nlaw = [{}]\n[simulation]\nhorizon = 5.0\n[initial_conditions]\npoints = [[{}]]\n{strategies}",
        names.join(", "),
        inputs.join(", "),
        inputs.join(", "),
        laws.join(", "),
        x0.join(", ")
    );
    let mut bk = eye(n);
    bk.iter_mut().flatten().for_each(|v| *v = -*v);
    (problem(&text), vec![vec![0.0; n]; n], bk)
}

/// Every check on one model: (a) witnesses re-simulated, (b) sampling, (c) certificates.
fn check_model(p: &Problem, t: &Traffic, known: &Known, samples: usize) {
    let n = known.n();
    let s = &p.strategies.iter().find(|s| s.name == t.strategy).unwrap().strategy;
    // (a)
    for r in t.regions.iter().filter(|r| r.status == RegionStatus::Reachable) {
        let x = r.witness.as_ref().expect("a witness");
        let mut settings = p.settings.clone();
        settings.horizon = (r.k.iter().sum::<u64>() as f64 + 0.5) * known.h;
        settings.tolerances.rtol = 1e-12;
        settings.tolerances.atol = 1e-14;
        let none = Disturbances::none();
        let sim = Simulator { system: &p.model, disturbances: &none, actual: &p.nominal, nominal: &p.nominal, settings: &settings };
        let mut rec = SampleRecorder::default();
        sim.run(s, x, &mut rec);
        let got: Vec<u64> = rec.samples.windows(2).map(|w| ((w[1].0 - w[0].0) / known.h).round() as u64).collect();
        assert_eq!(&got[..r.k.len()], &r.k[..], "region {} witness {x:?}", r.id);
    }
    // (b)
    let ms: Vec<Mat> = (1..=known.kbar).map(|i| known.m(i)).collect();
    let ns: Vec<Mat> = (1..=known.kbar).map(|i| known.nq(i)).collect();
    let mut rng = selftrig::seeded::SplitMix64(99);
    let mut hits = vec![0usize; t.regions.len()];
    for _ in 0..samples {
        let x: Vec<f64> = (0..n).map(|_| selftrig::seeded::gaussian(&mut rng)).collect();
        let seq = known.sequence(&x, t.depth, &ms, &ns);
        let r = t.regions.iter().find(|r| seq.starts_with(&r.k)).unwrap_or_else(|| panic!("{seq:?} in no region"));
        assert_ne!(r.status, RegionStatus::Unreachable, "sampled {x:?} has k = {seq:?}, in region {} reported unreachable", r.id);
        hits[r.id] += 1;
    }
    for r in t.regions.iter().filter(|r| r.status == RegionStatus::Reachable) {
        let w = r.witness.as_ref().unwrap();
        assert_eq!(known.sequence(w, r.k.len(), &ms, &ns), r.k, "witness of region {}", r.id);
    }
    // (c)
    for r in t.regions.iter().filter(|r| r.status == RegionStatus::Unreachable) {
        let c = r.certificate.as_ref().expect("a certificate");
        assert!(c.margin > 0.0);
        let mut sum = vec![vec![0.0; n]; n];
        let mut scale = 0.0;
        for m in &c.multipliers {
            let mut pm = eye(n);
            for &k in &m.path {
                pm = mul(&ms[k as usize - 1], &pm);
            }
            let g = mul(&mul(&tr(&pm), &ns[m.check as usize - 1]), &pm);
            let sign = if m.fires { -1.0 } else { 1.0 };
            assert!(m.weight >= 0.0);
            scale += m.weight * g.iter().flatten().map(|v| v.abs()).fold(0.0, f64::max);
            for i in 0..n {
                for j in 0..n {
                    sum[i][j] += sign * m.weight * 0.5 * (g[i][j] + g[j][i]);
                }
            }
        }
        assert!(cholesky_pd(&sum, 0.5 * c.margin), "region {} k = {:?}: the certificate does not hold here ({sum:?}, margin {})", r.id, r.k, c.margin);
        assert!(c.margin > 1e-10 * scale);
    }
    eprintln!("{}: hits per region {hits:?}", t.strategy);
}

fn opts(depth: usize) -> TrafficOptions {
    TrafficOptions { depth, ..TrafficOptions::default() }
}

#[test]
fn two_state_loop_relative_and_quadratic_rules() {
    let q = relative_q(2, 0.4);
    let qs: Vec<String> = q.iter().map(|r| format!("[{}]", r.iter().map(|v| format!("{v:?}")).collect::<Vec<_>>().join(", "))).collect();
    let (p, a, bk) = loop2(&format!(
        "{}{}",
        petc("rel", 0.05, 8, "rule = \"relative\"\nc = 0.4"),
        petc("quad", 0.05, 8, &format!("rule = \"quadratic\"\nQ = [{}]", qs.join(", ")))
    ));
    let known = Known { a, bk, q, h: 0.05, kbar: 8 };
    for name in ["rel", "quad"] {
        for depth in [1, 2] {
            let t = traffic(&p, name, &opts(depth)).unwrap();
            assert!(t.model.contains("a = 1.5") && t.model.contains("not the plant with the actual parameter values"), "{}", t.model);
            check_model(&p, &t, &known, 20_000);
            assert!(t.regions.iter().any(|r| r.status == RegionStatus::Unreachable), "{}", t.text());
            let avg = &t.average;
            assert!(avg.min.unwrap() <= avg.max.unwrap());
            assert!(avg.min.unwrap() <= t.average_reachable.min.unwrap() + 1e-12);
            assert!(avg.max.unwrap() + 1e-12 >= t.average_reachable.max.unwrap());
        }
    }
}

#[test]
fn three_state_loop() {
    let (p, a, bk) = loop3(&petc("rel3", 0.1, 6, "rule = \"relative\"\nc = 0.5"));
    let known = Known { a, bk, q: relative_q(3, 0.5), h: 0.1, kbar: 6 };
    let t = traffic(&p, "rel3", &opts(1)).unwrap();
    check_model(&p, &t, &known, 20_000);
    assert!(t.regions.iter().filter(|r| r.status == RegionStatus::Reachable).count() >= 2, "{}", t.text());
    // custom gamma: the same relative rule written out
    let (p, _, _) = loop3(&petc("custom", 0.1, 6, "rule = \"custom\"\ngamma = \"(x1_k - x1)^2 + (x2_k - x2)^2 + (x3_k - x3)^2 - 0.25*(x1^2 + x2^2 + x3^2)\""));
    let c = traffic(&p, "custom", &opts(1)).unwrap();
    let st = |t: &Traffic| t.regions.iter().map(|r| (r.k.clone(), r.status)).collect::<Vec<_>>();
    assert_eq!(st(&c), st(&t));
}

#[test]
fn closed_form_loops_have_one_region() {
    // M_i = 1 - 0.1 i: the relative rule with c = 0.5 fires first at i = 4 for every x_k
    // (0.4 > 0.5 * 0.6, 0.3 < 0.5 * 0.7)
    for n in [1, 2] {
        let (p, a, bk) = integrators(n, &petc("int", 0.1, 6, "rule = \"relative\"\nc = 0.5"));
        let known = Known { a, bk, q: relative_q(n, 0.5), h: 0.1, kbar: 6 };
        for depth in [1, 2] {
            let t = traffic(&p, "int", &opts(depth)).unwrap();
            check_model(&p, &t, &known, 2_000);
            let reach: Vec<&Vec<u64>> = t.regions.iter().filter(|r| r.status == RegionStatus::Reachable).map(|r| &r.k).collect();
            assert_eq!(reach, [&vec![4u64; depth]], "{}", t.text());
            assert!(t.undecided.is_empty(), "{}", t.text());
            assert!(t.regions.iter().all(|r| r.status != RegionStatus::Undecided));
            assert_eq!((t.average.min, t.average.max), (Some(0.4), Some(0.4)));
        }
    }
}

#[test]
fn refusals_name_what_is_not_linear() {
    let text = |dynamics: &str, law: &str, rule: &str| {
        format!(
            "name = \"r\"\n[model]\nstates = [\"x1\", \"x2\"]\ninputs = [\"u\"]\ndynamics = [\"x2\", \"{dynamics}\"]\n[controller]\nlaw = [\"{law}\"]\n\
             [simulation]\nhorizon = 1.0\n[initial_conditions]\npoints = [[1.0, 0.0]]\n{}[[strategy]]\nname = \"per\"\nkind = \"periodic\"\nperiod = 0.1\n",
            petc("p", 0.1, 4, rule)
        )
    };
    let err = |d: &str, l: &str, r: &str| traffic(&problem(&text(d, l, r)), "p", &opts(1)).unwrap_err().to_string();
    assert_eq!(
        err("x1*x2 + u", "-x1", "rule = \"relative\"\nc = 0.5"),
        "dynamics[1] `x1*x2 + u` is not linear in the states and inputs: it has a term of degree 2, `x1*x2`; the `petc` abstraction needs a linear plant and a linear law (a timing abstraction, kind `timing`, takes any plant and a lebesgue or relative rule)"
    );
    assert_eq!(
        err("u", "-sin(x1)", "rule = \"relative\"\nc = 0.5"),
        "controller[0] `-sin(x1)` is not linear in the states: it is not polynomial: `sin(x1)` applies `sin` to `x1`, which is not a constant; the `petc` abstraction needs a linear plant and a linear law (a timing abstraction, kind `timing`, takes any plant and a lebesgue or relative rule)"
    );
    assert!(err("u + 1", "-x1", "rule = \"relative\"\nc = 0.5").contains("it has a constant term, `1`"));
    assert!(err("u", "-x1", "rule = \"lebesgue\"\ndelta = 0.1").starts_with("the lebesgue rule |x_k - x|^2 - delta^2 is not homogeneous"));
    assert!(err("u", "-x1", "rule = \"custom\"\ngamma = \"x1 - x1_k\"").contains("not a quadratic form in (x, x_k)"));
    let p = problem(&text("u", "-x1", "rule = \"relative\"\nc = 0.5"));
    assert_eq!(traffic(&p, "nope", &opts(1)).unwrap_err().to_string(), "no strategy named `nope`; the scenario has: p, per");
    assert_eq!(
        traffic(&p, "per", &opts(1)).unwrap_err().to_string(),
        "strategy `per` is of kind `periodic`: the `petc` abstraction is built for kind `petc` (the rule checked every period, with a heartbeat); `--kind timing` builds a timing abstraction of an `event` or `petc` rule"
    );
    // What the simulator models and the traffic model does not: refused by name.
    let with = |extra: &str| problem(&text("u", "-x1", "rule = \"relative\"\nc = 0.5").replacen("[simulation]", &format!("{extra}[simulation]"), 1));
    assert_eq!(
        traffic(&with("[network]\ndelay = 0.01\n"), "p", &opts(1)).unwrap_err().to_string(),
        "a network (delay, loss, quantization, sampler site) (`network`) is not modelled by traffic models (they cover the undisturbed loop, sampled and applied at once): remove it to model the loop without it"
    );
    let disturbed = problem(
        &text("u + w", "-x1", "rule = \"relative\"\nc = 0.5").replacen("inputs = [\"u\"]\n", "inputs = [\"u\"]\ndisturbances = [\"w\"]\n", 1).replacen(
            "[simulation]",
            "[disturbances.w]\nbound = 0.1\n[simulation]",
            1,
        ),
    );
    assert_eq!(
        traffic(&disturbed, "p", &opts(1)).unwrap_err().to_string(),
        "a disturbance (`model.disturbances`) is not modelled by traffic models (they cover the undisturbed loop, sampled and applied at once): remove it to model the loop without it"
    );
    assert_eq!(traffic(&p, "p", &opts(0)).unwrap_err().to_string(), "the depth must be 1 to 6, got 0");
    assert_eq!(traffic(&p, "p", &opts(7)).unwrap_err().to_string(), "the depth must be 1 to 6, got 7");
}

/// Every simple cycle of `succ` (each once, from its least node), as node lists.
fn simple_cycles(succ: &[Vec<usize>]) -> Vec<Vec<usize>> {
    fn go(s: usize, u: usize, succ: &[Vec<usize>], path: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
        for &v in &succ[u] {
            if v == s {
                out.push(path.clone());
            } else if v > s && !path.contains(&v) {
                path.push(v);
                go(s, v, succ, path, out);
                path.pop();
            }
        }
    }
    let mut out = Vec::new();
    for s in 0..succ.len() {
        go(s, s, succ, &mut vec![s], &mut out);
    }
    out
}

#[test]
fn karp_matches_brute_force_on_small_graphs() {
    let mut rng = selftrig::seeded::SplitMix64(5);
    for case in 0..300 {
        let n = 1 + (rng.next_u64() % 8) as usize;
        let succ: Vec<Vec<usize>> = (0..n).map(|_| (0..n).filter(|_| rng.uniform() < 0.35).collect()).collect();
        let w: Vec<i64> = (0..n).map(|_| 1 + (rng.next_u64() % 9) as i64).collect();
        let cycles = simple_cycles(&succ);
        let mean = |c: &[usize]| c.iter().map(|&u| w[u]).sum::<i64>() as f64 / c.len() as f64;
        let got = [
            (karp::min_cycle_mean(&succ, &w), karp::max_cycle_mean(&succ, &w)),
            (karp::min_cycle_mean_by_components(&succ, &w), karp::max_cycle_mean_by_components(&succ, &w)),
        ];
        if cycles.is_empty() {
            assert!(got.iter().all(|(lo, hi)| lo.is_none() && hi.is_none()), "case {case}");
            continue;
        }
        let bl = cycles.iter().map(|c| mean(c)).fold(f64::INFINITY, f64::min);
        let bh = cycles.iter().map(|c| mean(c)).fold(f64::NEG_INFINITY, f64::max);
        for (got, want) in got.into_iter().flat_map(|(lo, hi)| [(lo.unwrap(), bl), (hi.unwrap(), bh)]) {
            assert!((got.num as f64 / got.den as f64 - want).abs() < 1e-12, "case {case}: {got:?} vs {want} {succ:?} {w:?}");
            // the cycle is one of the graph's and has that mean
            let c = &got.cycle;
            assert_eq!(c.len() as i64, got.den);
            for (i, &u) in c.iter().enumerate() {
                assert!(succ[u].contains(&c[(i + 1) % c.len()]), "case {case}: {c:?} not a cycle");
            }
            assert!((mean(c) - want).abs() < 1e-12);
        }
    }
}

#[path = "../support/etcetera_batch_reactor.rs"]
mod etcetera;

/// The built-in `batch-reactor-petc` (ETCetera's linear PETC example) against ETCetera's own
/// traffic model of it: the same regions (7 to 20 checks reachable, each with a simulated
/// witness; 1 to 6 proved unreachable), and every transition witnessed here is one that
/// ETCetera's conservative relaxation keeps (a witnessed transition it left out would mean that
/// one of the two tools is wrong). Transitions that ETCetera keeps and this proves impossible
/// are counted, as are those it excludes and this leaves undecided.
#[test]
fn the_batch_reactor_has_etceteras_regions_and_no_transition_it_excludes() {
    let p = problem(selftrig::examples::example("batch-reactor-petc").unwrap());
    let t = traffic(&p, "petc", &TrafficOptions::default()).unwrap();
    let k_of = |id: usize| t.regions[id].k[0];
    for r in &t.regions {
        let want = if etcetera::REGIONS.contains(&r.k[0]) { RegionStatus::Reachable } else { RegionStatus::Unreachable };
        assert_eq!(r.status, want, "region k = {:?}", r.k);
    }
    let undecided: Vec<(usize, usize, Option<u64>)> = t
        .undecided
        .iter()
        .filter_map(|u| match u {
            selftrig::traffic::Undecided::Transition { from, to, early } => Some((*from, *to, *early)),
            _ => None,
        })
        .collect();
    let (mut witnessed, mut tighter, mut looser) = (0, 0, 0);
    for tr in &t.transitions {
        let (k, i) = (k_of(tr.from), tr.early.unwrap_or(k_of(tr.from)));
        let mask = etcetera::TRANSITIONS.iter().find(|e| (e.0, e.1) == (k, i)).map_or(0, |e| e.2);
        for &to in &tr.to {
            let kept = mask & (1 << k_of(to)) != 0;
            if undecided.contains(&(tr.from, to, tr.early)) {
                looser += usize::from(!kept);
            } else {
                witnessed += 1;
                assert!(kept, "k = {k} sampled at check {i} -> k = {} is witnessed, yet ETCetera excludes it", k_of(to));
            }
        }
        let ours: u32 = tr.to.iter().map(|&to| 1u32 << k_of(to)).sum();
        tighter += (mask & !ours).count_ones();
    }
    eprintln!("batch reactor: {witnessed} transitions witnessed; {tighter} of ETCetera's proved impossible here; {looser} it excludes left undecided here");
    assert!(witnessed > 100, "{witnessed} witnessed transitions");
}
