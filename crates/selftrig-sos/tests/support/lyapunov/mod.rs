//! Soundness of `selftrig lyapunov`'s certificates on generated polynomial plants: for every
//! certificate `lyapunov_for` reports `certified` (and every one whose proof says proved,
//! whatever its sample check said), its inequalities on `|x| <= R` and the
//! parameter box, `c1 |x|^2 <= V <= c2 |x|^2`, `Vdot = dV/dx . f(eta, x, kappa(x), 0) <=
//! -c3 |x|^m` and `|dV/dx| <= c4 |x|` (hence `V > 0` and `Vdot < 0` away from the origin), are
//! checked at sampled points: uniform in the ball, on its sphere, and scaled towards the
//! origin down to `1e-4 R`; the parameters at the box's corners and inside it. `V` and its
//! gradient are evaluated from the certificate's JSON terms (not its polynomial type), `f`
//! and `kappa` by the scenario's compiled expressions (the simulator's). A margin below
//! minus its rounding allowance (`1e-12` of the sum of the absolute values of the terms) is a
//! violation.
#![allow(dead_code)]

pub mod generate;

use std::fmt;
use std::time::Instant;

use selftrig::model::System;
use selftrig::scenario::Problem;
use selftrig::seeded::SplitMix64;
use selftrig_sos::{lyapunov_for, to_json, to_text, Certificate, Options};

pub use generate::{generate, Case};

/// `V` as monomials over `[eta | x]`, read from the certificate's JSON.
pub struct Terms(pub Vec<(f64, Vec<i32>)>);

impl Terms {
    pub fn of(cert: &Certificate) -> Terms {
        let j = to_json(cert);
        let terms = j["V"].as_array().map_or(Vec::new(), |a| {
            a.iter()
                .map(|t| {
                    let c = t["coefficient"].as_f64().unwrap_or(f64::NAN);
                    let e = t["exponents"].as_array().map_or(Vec::new(), |e| e.iter().map(|v| v.as_i64().unwrap_or(-1) as i32).collect());
                    (c, e)
                })
                .collect()
        });
        Terms(terms)
    }

    /// `V(z)` and the sum of the absolute values of its terms.
    pub fn value(&self, z: &[f64]) -> (f64, f64) {
        let (mut v, mut abs) = (0.0, 0.0);
        for (c, e) in &self.0 {
            let t = c * e.iter().zip(z).map(|(k, x)| x.powi(*k)).product::<f64>();
            v += t;
            abs += t.abs();
        }
        (v, abs)
    }

    /// `dV/dz_i` and the sum of the absolute values of its terms.
    pub fn partial(&self, z: &[f64], i: usize) -> (f64, f64) {
        let (mut v, mut abs) = (0.0, 0.0);
        for (c, e) in self.0.iter().filter(|(_, e)| e[i] > 0) {
            let mut t = c * f64::from(e[i]);
            for (j, (k, x)) in e.iter().zip(z).enumerate() {
                t *= x.powi(if j == i { k - 1 } else { *k });
            }
            v += t;
            abs += t.abs();
        }
        (v, abs)
    }
}

/// The worst margins found, each over its power of `|x|` (negative: violated).
#[derive(Debug, Clone, Copy, Default)]
pub struct Margins {
    pub lower: f64,
    pub upper: f64,
    pub decay: f64,
    pub gradient: f64,
}

/// One sampled point where an inequality fails.
#[derive(Debug, Clone)]
pub struct Violation {
    pub inequality: &'static str,
    pub x: Vec<f64>,
    pub eta: Vec<f64>,
    /// The margin (over its power of `|x|`) and its rounding allowance.
    pub margin: f64,
    pub allowance: f64,
}

/// The outcome of one case.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// `Err` of the search, or the certificate's status.
    pub status: String,
    pub certified: bool,
    /// The proof of the inequalities says proved (whatever the status).
    pub proved: bool,
    pub points: usize,
    pub worst: Margins,
    pub violations: Vec<Violation>,
    /// The certificate as text (for a reproducer).
    pub certificate: String,
}

const REL: f64 = 1e-12;

/// Searches a certificate for `case` (the command's defaults: `Options::default()`) and,
/// when it is certified or its proof says proved, checks it at `points` sampled points.
pub fn check(case: &Case, points: usize, seed: u64) -> Outcome {
    let p = match selftrig::scenario::from_str(&case.toml(), "case.toml") {
        Ok(p) => p,
        Err(e) => return Outcome { status: format!("scenario refused: {e}"), ..Outcome::default() },
    };
    let cert = match lyapunov_for(&p, case.radius, case.degree, &Options::default()) {
        Ok(c) => c,
        Err(e) => return Outcome { status: format!("search: {}", gist(&e.to_string())), ..Outcome::default() },
    };
    let proved = cert.proof.as_ref().is_some_and(|r| r.proved());
    let status = format!("{}{}", cert.status.name(), if proved { " (proof: proved)" } else { " (proof: not proved)" });
    let mut o = Outcome { status, certified: cert.is_certified(), proved, certificate: to_text(&cert, 17), ..Outcome::default() };
    if o.certified || o.proved {
        sample(&p, &cert, points, seed, &mut o);
    }
    o
}

/// The margins at `points` seeded points.
fn sample(p: &Problem, cert: &Certificate, points: usize, seed: u64, o: &mut Outcome) {
    let terms = Terms::of(cert);
    let n = p.model.states.len();
    let mut rng = SplitMix64(seed ^ 0x1a9b);
    let corners: Vec<Vec<f64>> = (0..1usize << cert.np).map(|c| (0..cert.np).map(|j| cert.ranges[j][(c >> j) & 1]).collect()).collect();
    o.worst = Margins { lower: f64::INFINITY, upper: f64::INFINITY, decay: f64::INFINITY, gradient: f64::INFINITY };
    for k in 0..points {
        let x = point(&mut rng, n, cert.radius, k);
        let eta: Vec<f64> =
            if k % 3 == 0 { corners[(k / 3) % corners.len()].clone() } else { cert.ranges.iter().map(|r| r[0] + (r[1] - r[0]) * rng.uniform()).collect() };
        at(p, cert, &terms, &x, &eta, o);
        o.points += 1;
    }
}

/// The `k`-th point: uniform in the ball, on its sphere, or scaled towards the origin.
fn point(rng: &mut SplitMix64, n: usize, radius: f64, k: usize) -> Vec<f64> {
    let dir: Vec<f64> = loop {
        let v: Vec<f64> = (0..n).map(|_| selftrig::seeded::gaussian(rng)).collect();
        let s = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if s > 1e-9 {
            break v.iter().map(|a| a / s).collect();
        }
    };
    let r = match k % 5 {
        0 => radius * (1.0 - 1e-12),
        1 | 2 => radius * rng.uniform().powf(1.0 / n as f64),
        _ => radius * 10f64.powf(-4.0 * rng.uniform()),
    };
    dir.iter().map(|v| v * r).collect()
}

/// The four margins at one point, kept when worse, and a violation when one fails.
fn at(p: &Problem, cert: &Certificate, terms: &Terms, x: &[f64], eta: &[f64], o: &mut Outcome) {
    let n = x.len();
    let mut z = eta.to_vec();
    z.extend_from_slice(x);
    let r2: f64 = x.iter().map(|v| v * v).sum();
    let rm = r2.sqrt().powi(cert.decay_power as i32);
    let (v, v_abs) = terms.value(&z);
    let f = field(p, x, eta);
    let (mut vdot, mut vdot_abs, mut g2, mut g2_abs) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..n {
        let (g, g_abs) = terms.partial(&z, cert.np + i);
        vdot += g * f.0[i];
        vdot_abs += g_abs * f.1[i].max(f.0[i].abs());
        g2 += g * g;
        g2_abs += g_abs * g_abs;
    }
    let checks = [
        ("c1 |x|^2 <= V", (v - cert.c1 * r2) / r2, REL * (v_abs + cert.c1 * r2) / r2),
        ("V <= c2 |x|^2", (cert.c2 * r2 - v) / r2, REL * (v_abs + cert.c2 * r2) / r2),
        ("Vdot <= -c3 |x|^m", (-vdot - cert.c3 * rm) / rm, REL * (vdot_abs + cert.c3 * rm) / rm),
        ("|dV/dx| <= c4 |x|", (cert.c4 * cert.c4 * r2 - g2) / r2, REL * (g2_abs + cert.c4 * cert.c4 * r2) / r2),
    ];
    let worst = [&mut o.worst.lower, &mut o.worst.upper, &mut o.worst.decay, &mut o.worst.gradient];
    for ((name, margin, allowance), w) in checks.into_iter().zip(worst) {
        *w = w.min(margin);
        if (margin.is_nan() || margin < -allowance) && o.violations.len() < 8 {
            o.violations.push(Violation { inequality: name, x: x.to_vec(), eta: eta.to_vec(), margin, allowance });
        }
    }
}

/// `f(eta, x, kappa(x), 0)` (controller at the nominal parameters) and a bound of each
/// component's rounding scale (its absolute value: the compiled tape gives no terms).
fn field(p: &Problem, x: &[f64], eta: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let d = p.model.dims();
    let mut zc = x.to_vec();
    zc.extend_from_slice(&p.nominal);
    let mut u = vec![0.0; d.m];
    p.model.control(&zc, &mut u);
    let mut zf = x.to_vec();
    zf.extend_from_slice(&u);
    zf.extend_from_slice(&vec![0.0; d.nw]);
    zf.extend_from_slice(eta);
    let mut f = vec![0.0; d.n];
    p.model.field(&zf, &mut f);
    let scale = f.iter().map(|v| v.abs()).collect();
    (f, scale)
}

/// A message's first line, numbers dropped, at most 70 characters (a class).
pub fn gist(msg: &str) -> String {
    let mut out = String::new();
    for c in msg.lines().next().unwrap_or("").chars() {
        match c {
            '0'..='9' if out.ends_with('#') => {}
            '.' | 'e' | '-' if out.ends_with('#') => {}
            '0'..='9' => out.push('#'),
            _ => out.push(c),
        }
    }
    out.chars().take(70).collect()
}

/// The figures of a campaign.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    pub seed: u64,
    pub seconds: f64,
    pub cases: usize,
    /// Outcomes by status (`certified`, `inaccurate`, the class of an error).
    pub statuses: std::collections::BTreeMap<String, usize>,
    pub certified: usize,
    pub points: usize,
    /// The smallest margin of each inequality over the certified cases.
    pub worst: Margins,
    /// Reproducers of the violations.
    pub findings: Vec<String>,
}

impl Summary {
    fn add(&mut self, case: &Case, seed: u64, o: &Outcome) {
        self.cases += 1;
        *self.statuses.entry(o.status.clone()).or_default() += 1;
        self.points += o.points;
        if o.certified {
            self.certified += 1;
            let w = &mut self.worst;
            w.lower = w.lower.min(o.worst.lower);
            w.upper = w.upper.min(o.worst.upper);
            w.decay = w.decay.min(o.worst.decay);
            w.gradient = w.gradient.min(o.worst.gradient);
        }
        if !o.violations.is_empty() {
            self.findings.push(reproducer(case, seed, o));
        }
    }
}

/// The account of a case's violations, its certificate and its scenario.
pub fn reproducer(case: &Case, seed: u64, o: &Outcome) -> String {
    let what = if o.certified { "a certified certificate" } else { "a certificate whose proof says proved" };
    let mut s = format!("# selftrig lyapunov: {what} fails its inequality at sampled points (case seed {seed}; status {})\n", o.status);
    for v in &o.violations {
        s += &format!("# {}: margin {:e} (allowance {:.1e}) at x = {:?}, eta = {:?}\n", v.inequality, v.margin, v.allowance, v.x, v.eta);
    }
    s += &format!("# {}\n", case.command());
    s += &o.certificate.lines().map(|l| format!("#   {l}\n")).collect::<String>();
    s + &case.toml()
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "soundness of lyapunov certificates, seed {}, {:.1} s: {} cases, {} certified, {} points checked, {} violation(s)",
            self.seed,
            self.seconds,
            self.cases,
            self.certified,
            self.points,
            self.findings.len()
        )?;
        let w = &self.worst;
        if self.certified > 0 {
            writeln!(
                f,
                "  smallest margins (over |x|^2, |x|^m): lower {:.3e}, upper {:.3e}, decay {:.3e}, gradient {:.3e}",
                w.lower, w.upper, w.decay, w.gradient
            )?;
        }
        for (s, k) in &self.statuses {
            writeln!(f, "  {k:5} x {s}")?;
        }
        for r in &self.findings {
            writeln!(f, "\n{r}")?;
        }
        Ok(())
    }
}

/// Cases from `seed` until `seconds` have passed (no case starts later), `points` points per
/// certificate; `progress` sees each case.
pub fn drive(seed: u64, seconds: f64, points: usize, progress: &dyn Fn(u64, &Outcome)) -> Summary {
    let start = Instant::now();
    let mut s =
        Summary { seed, worst: Margins { lower: f64::INFINITY, upper: f64::INFINITY, decay: f64::INFINITY, gradient: f64::INFINITY }, ..Summary::default() };
    let mut k = 0u64;
    while start.elapsed().as_secs_f64() < seconds {
        let cs = SplitMix64(seed.wrapping_mul(0x9e37_79b9) ^ k).next_u64();
        k += 1;
        let case = generate(cs);
        let o = check(&case, points, cs);
        progress(cs, &o);
        s.add(&case, cs, &o);
    }
    s.seconds = start.elapsed().as_secs_f64();
    s
}

/// A campaign of `seconds` from `seed` (20,000 points per certificate).
pub fn campaign(seed: u64, seconds: f64) -> Summary {
    drive(seed, seconds, 20_000, &|_, _| {})
}
