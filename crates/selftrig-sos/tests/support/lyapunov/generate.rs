//! Random polynomial plants for the Lyapunov search: 1 to 3 states, each with a stabilising
//! linear part (`x_i' = a x_i + .. + b u_j`, `u_j` feeding back `-(a + k)/b x_i`) or only a
//! damping cube `-c x_i^3` (a linearisation that is not Hurwitz), quadratic and
//! cubic terms, sometimes a cubic term in the law, parameters multiplying terms (some
//! time-varying), on a ball of random radius, for `V` of degree 2 or 4.

use selftrig::seeded::SplitMix64;

/// A generated case.
#[derive(Debug, Clone, PartialEq)]
pub struct Case {
    pub n: usize,
    pub m: usize,
    pub dynamics: Vec<String>,
    pub law: Vec<String>,
    /// `(nominal, actual, [lo, hi], time_varying)`, named `p1..`.
    pub params: Vec<(f64, f64, [f64; 2], bool)>,
    pub radius: f64,
    pub degree: u32,
}

struct Rng(SplitMix64);

impl Rng {
    fn u(&mut self) -> f64 {
        self.0.uniform()
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.u()
    }
    fn log(&mut self, a: f64, b: f64) -> f64 {
        (a.ln() + (b.ln() - a.ln()) * self.u()).exp()
    }
    fn int(&mut self, n: usize) -> usize {
        ((self.u() * n as f64) as usize).min(n - 1)
    }
    fn chance(&mut self, p: f64) -> bool {
        self.u() < p
    }
}

/// Polynomial terms in `{a}`, `{b}` (states).
const TERMS: &[&str] = &["{a}^2", "{a}*{b}", "{a}^3", "{a}*{b}^2", "{a}^2*{b}", "{a}*{b}*{a}"];

fn num(v: f64) -> String {
    format!("{v:?}")
}

pub fn generate(seed: u64) -> Case {
    let mut r = Rng(SplitMix64(SplitMix64(seed ^ 0x50_5eed).next_u64()));
    let n = 1 + [0, 0, 1, 1, 1, 2][r.int(6)];
    let m = if r.chance(0.6) { n } else { 1 + r.int(n) };
    let mut dynamics = vec![String::new(); n];
    let mut law = vec![String::new(); m];
    for i in 0..n {
        if r.chance(0.25) {
            // No linear feedback: the linearisation is not Hurwitz (decay power 4).
            dynamics[i] = format!("-{}*x{}^3", num(r.range(0.2, 2.0)), i + 1);
        } else {
            linear(&mut r, i, n, m, &mut dynamics, &mut law);
        }
        for _ in 0..r.int(3) {
            let t = TERMS[r.int(TERMS.len())].replace("{a}", &format!("x{}", 1 + r.int(n))).replace("{b}", &format!("x{}", 1 + r.int(n)));
            dynamics[i] += &format!(" + {}*{t}", num(r.range(-1.0, 1.0)));
        }
    }
    for (j, l) in law.iter_mut().enumerate() {
        if l.is_empty() {
            *l = "0".into();
        }
        if r.chance(0.3) {
            *l += &format!(" - {}*x{}^3", num(r.range(0.0, 1.0)), 1 + (j % n));
        }
    }
    let params = (0..[0, 0, 1, 1, 2][r.int(5)]).map(|k| param(&mut r, k, n, &mut dynamics)).collect();
    Case { n, m, dynamics, law, params, radius: r.log(0.1, 2.0), degree: if r.chance(0.5) { 2 } else { 4 } }
}

fn linear(r: &mut Rng, i: usize, n: usize, m: usize, dynamics: &mut [String], law: &mut [String]) {
    let a = r.range(-1.0, 1.0);
    dynamics[i] = format!("{}*x{}", num(a), i + 1);
    for j in (0..n).filter(|&j| j != i) {
        if r.chance(0.3) {
            dynamics[i] += &format!(" + {}*x{}", num(r.range(-1.0, 1.0)), j + 1);
        }
    }
    let j = i % m;
    let b = r.range(0.5, 2.0) * if r.chance(0.5) { 1.0 } else { -1.0 };
    dynamics[i] += &format!(" + {}*u{}", num(b), j + 1);
    let k = r.log(0.3, 5.0);
    let c = -(a + k) / b;
    law[j] += &format!("{}{}*x{}", if law[j].is_empty() { "" } else { " + " }, num(c), i + 1);
}

/// A parameter multiplying a new linear term of a random state.
fn param(r: &mut Rng, k: usize, n: usize, dynamics: &mut [String]) -> (f64, f64, [f64; 2], bool) {
    let nominal = r.range(0.5, 2.0);
    let range = [nominal * (1.0 - r.range(0.0, 0.4)), nominal * (1.0 + r.range(0.0, 0.4))];
    let i = r.int(n);
    dynamics[i] += &format!(" + {}*p{}*x{}", num(r.range(-0.5, 0.5)), k + 1, 1 + r.int(n));
    (nominal, r.range(range[0], range[1]), range, r.chance(0.2))
}

impl Case {
    pub fn toml(&self) -> String {
        let q = |v: &[String]| format!("[{}]", v.iter().map(|s| format!("\"{s}\"")).collect::<Vec<_>>().join(", "));
        let states: Vec<String> = (1..=self.n).map(|i| format!("x{i}")).collect();
        let inputs: Vec<String> = (1..=self.m).map(|j| format!("u{j}")).collect();
        let mut s = format!("name = \"soundness-lyapunov\"\n\n[model]\nstates = {}\ninputs = {}\ndynamics = {}\n", q(&states), q(&inputs), q(&self.dynamics));
        for (k, (nominal, actual, range, tv)) in self.params.iter().enumerate() {
            s += &format!(
                "\n[model.parameters.p{}]\nnominal = {}\nactual = {}\nrange = [{}, {}]\n",
                k + 1,
                num(*nominal),
                num(*actual),
                num(range[0]),
                num(range[1])
            );
            if *tv {
                s += "time_varying = true\n";
            }
        }
        let point = format!("[{}]", vec!["0.1"; self.n].join(", "));
        s + &format!(
            "\n[controller]\nlaw = {}\n\n[simulation]\nhorizon = 1.0\n\n[initial_conditions]\npoints = [{point}]\n\n[[strategy]]\nname = \"c\"\nkind = \"continuous\"\n",
            q(&self.law)
        )
    }

    pub fn command(&self) -> String {
        format!("OPENBLAS_NUM_THREADS=1 selftrig lyapunov case.toml --radius {} --degree {}", num(self.radius), self.degree)
    }
}
