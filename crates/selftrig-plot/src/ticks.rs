//! Tick values and labels for linear and logarithmic axes.
//!
//! Linear axes get "nice" steps of 1, 2 or 5 times a power of ten. Logarithmic axes get
//! ticks at the decades (every decade, or every 2nd, 3rd, 5th, ... when the range spans many
//! decades) with unlabelled minor ticks at 2..9 times each decade; a range spanning two
//! decades or less is labelled at 1, 2 and 5 times the decades, and a range narrower than that
//! falls back to 1..9 times the decades or to linear ticks.
//!
//! Labels are plain decimals (`0.25`, `-3`, `1500`) unless the values are very large or
//! very small, where they use Rust's exponent form (`1.5e6`, `1e-4`).

use crate::Scale;

/// One tick on an axis.
#[derive(Debug, Clone, PartialEq)]
pub struct Tick {
    /// The data value at which the tick is drawn.
    pub value: f64,
    /// The text drawn next to a major tick; `None` for a minor (unlabelled) tick.
    pub label: Option<String>,
}

impl Tick {
    /// Whether the tick is a major (labelled) tick.
    pub fn is_major(&self) -> bool {
        self.label.is_some()
    }
}

/// Ticks for `scale` on `[lo, hi]`, with at most `max_major` labelled ticks (at least 2 is
/// assumed). All returned ticks lie within `[lo, hi]` (up to rounding), in increasing order.
/// An empty or non-finite range (or, for [`Scale::Log10`], a non-positive bound) gives no
/// ticks.
pub fn ticks(scale: Scale, lo: f64, hi: f64, max_major: usize) -> Vec<Tick> {
    match scale {
        Scale::Linear => linear(lo, hi, max_major),
        Scale::Log10 => log10(lo, hi, max_major),
    }
}

/// The step chosen by [`linear`]: the smallest value `m * 10^e` with `m` in {1, 2, 5} such
/// that a range of width `span` holds at most `max_ticks` multiples of it. Returns `(m, e)`,
/// or `None` for a non-finite or non-positive span.
pub fn nice_step(span: f64, max_ticks: usize) -> Option<(u32, i32)> {
    if !(span.is_finite() && span > 0.0) {
        return None;
    }
    let intervals = max_ticks.max(2) - 1;
    let raw = span / intervals as f64;
    let mut e = raw.log10().floor() as i32;
    loop {
        for m in [1u32, 2, 5] {
            let step = f64::from(m) * pow10(e);
            if step >= raw * (1.0 - 1e-9) {
                return Some((m, e));
            }
        }
        e += 1;
    }
}

/// Linear ticks on `[lo, hi]`: multiples of a 1-2-5 step, at most `max_ticks` of them and,
/// for any range of positive width, at least two.
pub fn linear(lo: f64, hi: f64, max_ticks: usize) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return Vec::new();
    }
    let span = hi - lo;
    if !span.is_finite() {
        // Range wider than f64::MAX: label the ends only.
        return vec![Tick { value: lo, label: Some(format!("{lo:.1e}")) }, Tick { value: hi, label: Some(format!("{hi:.1e}")) }];
    }
    let Some((mut m, mut e)) = nice_step(span, max_ticks) else {
        return Vec::new();
    };
    // A step chosen for `max_ticks` leaves at least two multiples inside the range unless
    // max_ticks is tiny; then take smaller steps until two fit.
    for _ in 0..6 {
        let v = multiples(lo, hi, m, e);
        if v.len() >= 2 {
            break;
        }
        (m, e) = smaller_step(m, e);
    }
    let values = multiples(lo, hi, m, e);
    let magnitude = lo.abs().max(hi.abs());
    let sci = !(1e-3..1e6).contains(&magnitude);
    values
        .into_iter()
        .map(|v| {
            let label = if sci { sci_label(v, e) } else { fixed_label(v, e) };
            Tick { value: v, label: Some(label) }
        })
        .collect()
}

/// Logarithmic (base 10) ticks on `[lo, hi]`, `0 < lo < hi`: see the module documentation.
/// At most `max_major` ticks are labelled; minor ticks are returned as well.
pub fn log10(lo: f64, hi: f64, max_major: usize) -> Vec<Tick> {
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && hi > lo) {
        return Vec::new();
    }
    let max_major = max_major.max(2);
    let (a, b) = (lo.log10(), hi.log10());
    let in_range = |v: f64| v >= lo * (1.0 - 1e-9) && v <= hi * (1.0 + 1e-9);
    let d0 = (a - 1e-9).ceil() as i32;
    let d1 = (b + 1e-9).floor() as i32;
    let decades = d1 - d0 + 1;

    if decades >= 2 {
        let one_two_five = decades <= 2 && {
            let n = (d0 - 1..=d1).flat_map(|d| [1u32, 2, 5].map(move |m| (m, d))).filter(|&(m, d)| in_range(f64::from(m) * pow10(d))).count();
            n <= max_major
        };
        // Decade step k: the smallest of 1, 2, 3, 5, 10, 20, ... leaving at most max_major.
        let mut k = 1i32;
        let mut i = 0usize;
        while count_multiples(d0, d1, k) > max_major {
            i += 1;
            k = [1, 2, 3, 5][i % 4] * 10i32.pow((i / 4) as u32);
        }
        let mut out = Vec::new();
        if k == 1 {
            for d in d0 - 1..=d1 {
                for m in 1u32..=9 {
                    let v = f64::from(m) * pow10(d);
                    if !in_range(v) {
                        continue;
                    }
                    let labelled = m == 1 || (one_two_five && (m == 2 || m == 5));
                    out.push(Tick { value: v, label: labelled.then(|| log_label(m, d)) });
                }
            }
        } else {
            for d in d0..=d1 {
                let labelled = d.rem_euclid(k) == 0;
                out.push(Tick { value: pow10(d), label: labelled.then(|| log_label(1, d)) });
            }
        }
        return out;
    }

    // Less than two decades inside the range.
    for mantissas in [&[1u32, 2, 5][..], &[1, 2, 3, 4, 5, 6, 7, 8, 9][..]] {
        let mut out = Vec::new();
        let mut labelled = 0;
        for d in d0 - 1..=d1 {
            for m in 1u32..=9 {
                let v = f64::from(m) * pow10(d);
                if !in_range(v) {
                    continue;
                }
                let major = mantissas.contains(&m);
                labelled += usize::from(major);
                out.push(Tick { value: v, label: major.then(|| log_label(m, d)) });
            }
        }
        if (2..=max_major).contains(&labelled) {
            return out;
        }
    }
    linear(lo, hi, max_major)
}

/// `10^e` as exactly as f64 allows (`powi` drifts for negative exponents).
fn pow10(e: i32) -> f64 {
    if e >= 0 {
        10f64.powi(e)
    } else {
        1.0 / 10f64.powi(-e)
    }
}

fn smaller_step(m: u32, e: i32) -> (u32, i32) {
    match m {
        5 => (2, e),
        2 => (1, e),
        _ => (5, e - 1),
    }
}

/// Multiples of `m * 10^e` within `[lo, hi]` (with a little tolerance for rounding).
fn multiples(lo: f64, hi: f64, m: u32, e: i32) -> Vec<f64> {
    let step = f64::from(m) * pow10(e);
    let i0 = (lo / step - 1e-9).ceil();
    let i1 = (hi / step + 1e-9).floor();
    if !(i0.is_finite() && i1.is_finite()) || i1 - i0 > 10_000.0 {
        return Vec::new();
    }
    let mut out = Vec::new();
    let mut i = i0;
    while i <= i1 {
        // Computing i * step (not an accumulated sum) keeps values like 0.3 as close as f64 can.
        let v = if e < 0 { i * f64::from(m) / pow10(-e) } else { i * step };
        out.push(if v == 0.0 { 0.0 } else { v });
        i += 1.0;
    }
    out
}

fn count_multiples(d0: i32, d1: i32, k: i32) -> usize {
    (d0..=d1).filter(|d| d.rem_euclid(k) == 0).count()
}

/// Label of `v`, a multiple of a step `m * 10^e`, as a plain decimal.
fn fixed_label(v: f64, e: i32) -> String {
    let decimals = (-e).max(0) as usize;
    let s = format!("{v:.decimals$}");
    clean_negative_zero(s)
}

/// Label of `v`, a multiple of a step `m * 10^e`, in exponent form.
fn sci_label(v: f64, e: i32) -> String {
    if v == 0.0 {
        return "0".to_owned();
    }
    let ev = v.abs().log10().floor() as i32;
    let digits = (ev - e).max(0) as usize;
    clean_negative_zero(format!("{v:.digits$e}"))
}

/// Label of the log tick `m * 10^d`.
fn log_label(m: u32, d: i32) -> String {
    if (-3..=3).contains(&d) {
        let decimals = (-d).max(0) as usize;
        format!("{:.decimals$}", f64::from(m) * pow10(d))
    } else {
        format!("{m}e{d}")
    }
}

fn clean_negative_zero(s: String) -> String {
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_owned()
    } else {
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn labels(t: &[Tick]) -> Vec<&str> {
        t.iter().filter_map(|t| t.label.as_deref()).collect()
    }

    /// Checks the properties of linear ticks: nice step, within the range, covering it.
    fn check_linear(lo: f64, hi: f64, max: usize) -> Vec<Tick> {
        let t = linear(lo, hi, max);
        assert!(t.len() >= 2 && t.len() <= max.max(2), "{lo}..{hi}: {} ticks", t.len());
        let step = (t.last().unwrap().value - t[0].value) / (t.len() - 1) as f64;
        let e = step.log10().floor();
        let m = step / 10f64.powf(e);
        assert!([1.0, 2.0, 5.0, 10.0].iter().any(|n| (m - n).abs() < 1e-6), "{lo}..{hi}: step {step} is not 1-2-5");
        for w in t.windows(2) {
            assert!(((w[1].value - w[0].value) - step).abs() < 1e-6 * step);
        }
        for tick in &t {
            assert!(tick.value >= lo - 1e-9 * step && tick.value <= hi + 1e-9 * step);
            let k = tick.value / step;
            assert!((k - k.round()).abs() < 1e-6 * (1.0 + k.abs()), "{} is not a multiple of {step}", tick.value);
        }
        // Covering: no gap of a full step at either end.
        assert!(t[0].value - lo < step * (1.0 + 1e-9));
        assert!(hi - t.last().unwrap().value < step * (1.0 + 1e-9));
        let l = labels(&t);
        let mut dedup = l.clone();
        dedup.dedup();
        assert_eq!(l.len(), dedup.len(), "labels not distinct: {l:?}");
        assert!(l.iter().all(|s| !s.starts_with("-0") || s.starts_with("-0.")), "{l:?}");
        t
    }

    #[test]
    fn linear_simple_ranges() {
        assert_eq!(labels(&check_linear(0.0, 1.0, 6)), ["0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]);
        assert_eq!(labels(&check_linear(0.0, 10.0, 6)), ["0", "2", "4", "6", "8", "10"]);
        assert_eq!(labels(&check_linear(-0.89, 1.09, 6)), ["-0.5", "0.0", "0.5", "1.0"]);
        assert_eq!(labels(&check_linear(0.0, 7.3, 8)), ["0", "2", "4", "6"]);
        assert_eq!(labels(&check_linear(0.0, 7.3, 9)), ["0", "1", "2", "3", "4", "5", "6", "7"]);
        assert_eq!(labels(&check_linear(-30.0, 30.0, 7)), ["-30", "-20", "-10", "0", "10", "20", "30"]);
    }

    #[test]
    fn linear_awkward_ranges() {
        check_linear(3.2, 3.9, 6);
        check_linear(0.001, 0.0013, 5);
        check_linear(-1e-5, 3e-5, 5);
        check_linear(1e6, 5e6, 6);
        check_linear(123_456.0, 123_457.0, 6);
        check_linear(-7.0, -6.99, 4);
        check_linear(0.0, 1e-12, 6);
        check_linear(1.0, 1.0 + 1e-9, 6);
        for max in 2..15 {
            check_linear(0.37, 2.91, max);
            check_linear(-1234.5, 77.0, max);
        }
    }

    #[test]
    fn linear_labels_large_and_small() {
        assert_eq!(labels(&check_linear(1e6, 5e6, 5)), ["1e6", "2e6", "3e6", "4e6", "5e6"]);
        assert_eq!(labels(&check_linear(0.0, 2.5e-4, 6)), ["0", "5e-5", "1.0e-4", "1.5e-4", "2.0e-4", "2.5e-4"]);
        assert_eq!(labels(&check_linear(1.5e7, 1.8e7, 4)), ["1.5e7", "1.6e7", "1.7e7", "1.8e7"]);
    }

    #[test]
    fn linear_degenerate() {
        assert!(linear(1.0, 1.0, 5).is_empty());
        assert!(linear(2.0, 1.0, 5).is_empty());
        assert!(linear(f64::NAN, 1.0, 5).is_empty());
        assert!(linear(0.0, f64::INFINITY, 5).is_empty());
        let t = linear(-f64::MAX, f64::MAX, 5);
        assert_eq!(t.len(), 2);
    }

    #[test]
    fn nice_steps() {
        assert_eq!(nice_step(10.0, 6), Some((2, 0)));
        assert_eq!(nice_step(1.0, 11), Some((1, -1)));
        assert_eq!(nice_step(0.7, 6), Some((2, -1)));
        assert_eq!(nice_step(3.0e5, 4), Some((1, 5)));
        assert_eq!(nice_step(0.0, 4), None);
    }

    #[test]
    fn log_decades() {
        let t = log10(1e-4, 10.0, 8);
        assert_eq!(labels(&t), ["1e-4", "0.001", "0.01", "0.1", "1", "10"]);
        // Minor ticks at 2..9 times each decade, none labelled.
        assert_eq!(t.iter().filter(|t| !t.is_major()).count(), 5 * 8);
        assert!(t.windows(2).all(|w| w[0].value < w[1].value));
        assert!(t.iter().all(|t| t.value >= 1e-4 * (1.0 - 1e-9) && t.value <= 10.0 * (1.0 + 1e-9)));
    }

    #[test]
    fn log_ranges_not_on_decades() {
        // 0.86..23.3: two decades inside, labelled at 1-2-5.
        assert_eq!(labels(&log10(0.86, 23.3, 8)), ["1", "2", "5", "10", "20"]);
        assert_eq!(labels(&log10(0.09, 1.1, 8)), ["0.1", "0.2", "0.5", "1"]);
        // Three decades or more: decades only.
        assert_eq!(labels(&log10(0.7, 1500.0, 8)), ["1", "10", "100", "1000"]);
        assert_eq!(labels(&log10(3e-6, 2e5, 12)), ["1e-5", "1e-4", "0.001", "0.01", "0.1", "1", "10", "100", "1000", "1e4", "1e5"]);
        // Less than a decade.
        assert_eq!(labels(&log10(1.5, 9.5, 8)), ["2", "5"]);
        assert_eq!(labels(&log10(2.1, 4.9, 8)), ["3", "4"]);
        // Narrower than any 1..9 pair: linear fallback, still nice values.
        assert_eq!(labels(&log10(3.1, 3.9, 5)), ["3.2", "3.4", "3.6", "3.8"]);
    }

    #[test]
    fn log_many_decades() {
        let t = log10(1e-30, 1e30, 7);
        let l = labels(&t);
        assert!(l.len() >= 2 && l.len() <= 7, "{l:?}");
        assert_eq!(l, ["1e-30", "1e-20", "1e-10", "1", "1e10", "1e20", "1e30"]);
        // Skipped decades are minor ticks.
        assert_eq!(t.len(), 61);
        let t = log10(1e-9, 1e3, 6);
        let l = labels(&t);
        assert!(l.len() >= 2 && l.len() <= 6, "{l:?}");
        assert_eq!(l, ["1e-8", "1e-6", "1e-4", "0.01", "1", "100"]);
    }

    #[test]
    fn log_degenerate() {
        assert!(log10(0.0, 10.0, 5).is_empty());
        assert!(log10(-1.0, 10.0, 5).is_empty());
        assert!(log10(10.0, 10.0, 5).is_empty());
        assert!(log10(1.0, f64::NAN, 5).is_empty());
    }
}
