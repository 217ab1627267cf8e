//! Relative claims at the origin, by scaling.
//!
//! A relative claim `|x_k - x(t)| <= c |x(t)|` vanishes on both sides at `x_k = 0`, so no
//! box containing the origin is proved by the enclosure of [`super::enclosure`]. When the
//! origin is an equilibrium of the loop without disturbance (`f(0, kappa(0), 0, eta) = 0` for
//! every `eta`, `kappa(0) = 0`, checked in interval arithmetic), write `x_k = s z` with
//! `s` in `[0, 1]` and `z` on a face of the box, and `e = s e~`. The claim is scale-free:
//! `|e~| <= c |z + e~|`. By the mean value theorem along the segment from the origin
//! (Moore's mean-value form),
//!
//! ```text
//! e~' = f(s (z + e~), kappa(s z), 0, eta) / s  ∈  J_x(Y, V) (z + e~) + J_u(Y, V) v~,
//! v~ = kappa(s z) / s  ∈  J_kappa([0, 1] Z) Z,
//! ```
//!
//! with `Y = [0, 1] (Z + E~)`, `V = [0, 1] V~` the hulls of the segments' points, which is
//! defined at `s = 0` too (it is the linearisation there). The enclosure of `e~` on `[0, T]`,
//! `T` the hold's upper bound over the whole box, is then found as in step 1 of
//! [`super::enclosure`] (an a-priori Picard box of this interval field) and tightened once.
//! The box `[0, a]` of an orthant is the union of the cones `{s z}` over its `n` outer faces
//! `z_i = a` (corners of other signs likewise), each face cut into [`FACE_CUTS`]`^(n-1)` pieces.

use selftrig_expr::Interval;

use super::claim::Claim;
use super::enclosure::fixed_box;
use super::field::{times, Field};

/// Pieces per side of a face.
pub const FACE_CUTS: usize = 4;

/// The largest ratio bound over the cones covering the box `b` (which contains the origin as
/// a corner or inside); `Err` with the reason when the scaling does not apply, or without one
/// when an enclosure fails.
pub(crate) fn ratio_at_origin(field: &Field, claim: Claim, b: &[Interval], t: f64, p: &[Interval]) -> Result<f64, Option<String>> {
    if !equilibrium(field, p) {
        return Err(Some("the origin is not an equilibrium of the loop (f(0, kappa(0), 0, eta) = 0 and kappa(0) = 0 are needed)".into()));
    }
    if field.jacobians.is_none() {
        return Err(Some("the field's derivatives cannot be formed for the scaled enclosure at the origin".into()));
    }
    let mut worst: f64 = 0.0;
    for z in faces(b) {
        let e = scaled_enclosure(field, &z, t, p)?;
        let r = claim.ratio(&z, &e);
        if r.is_nan() {
            return Err(None);
        }
        worst = worst.max(r);
    }
    Ok(worst)
}

/// Whether `kappa(0) = 0` and `f(0, 0, 0, P) = 0` exactly.
fn equilibrium(field: &Field, p: &[Interval]) -> bool {
    let zero = vec![Interval::point(0.0); field.n];
    let u = field.control(&zero);
    let w = vec![Interval::point(0.0); field.nw];
    let f = field.eval(&field.args(&zero, &u, &w, p));
    let is_zero = |v: &Interval| v.lo == 0.0 && v.hi == 0.0;
    u.iter().all(is_zero) && f.iter().all(is_zero)
}

/// The boxes `z` of the faces of `b` away from the origin, cut in pieces: for each
/// coordinate `i` and each end of `b[i]` other than 0, the face at that end.
fn faces(b: &[Interval]) -> Vec<Vec<Interval>> {
    let n = b.len();
    let mut out = Vec::new();
    for i in 0..n {
        for end in [b[i].lo, b[i].hi] {
            if end == 0.0 {
                continue;
            }
            let mut pieces = vec![vec![Interval::point(end); n]];
            for (j, bj) in b.iter().enumerate().filter(|(j, _)| *j != i) {
                let cuts: Vec<Interval> = (0..FACE_CUTS)
                    .map(|k| {
                        let at = |k: usize| bj.lo + (bj.hi - bj.lo) * k as f64 / FACE_CUTS as f64;
                        Interval::new(at(k), if k + 1 == FACE_CUTS { bj.hi } else { at(k + 1) })
                    })
                    .collect();
                pieces = pieces
                    .into_iter()
                    .flat_map(|z| {
                        cuts.iter().map(move |c| {
                            let mut z = z.clone();
                            z[j] = *c;
                            z
                        })
                    })
                    .collect();
            }
            out.extend(pieces);
        }
    }
    out
}

/// An enclosure of `e~` on `[0, t]` for `z` in the box `z` and every `s` in `[0, 1]`.
fn scaled_enclosure(field: &Field, z: &[Interval], t: f64, p: &[Interval]) -> Result<Vec<Interval>, Option<String>> {
    let j = field.jacobians.as_ref().ok_or(None)?;
    let unit = Interval::new(0.0, 1.0);
    let span = Interval::new(0.0, t);
    let seg: Vec<Interval> = z.iter().map(|v| unit * *v).collect();
    if let Some(why) = field.control_undefined(&seg) {
        return Err(Some(why));
    }
    let v = times(&j.kx, &field.control_args(&seg), z);
    let vseg: Vec<Interval> = v.iter().map(|a| unit * *a).collect();
    let w = vec![Interval::point(0.0); field.nw];
    // [Y | V | 0 | P]: the points of the segments from the origin, and z + e~.
    let args_at = |e: &[Interval]| -> (Vec<Interval>, Vec<Interval>) {
        let ze: Vec<Interval> = z.iter().zip(e).map(|(a, b)| *a + *b).collect();
        let y: Vec<Interval> = ze.iter().map(|a| unit * *a).collect();
        (field.args(&y, &vseg, &w, p), ze)
    };
    let field_at = |e: &[Interval]| -> Vec<Interval> {
        let (args, ze) = args_at(e);
        let a = times(&j.fx, &args, &ze);
        let b = times(&j.fu, &args, &v);
        a.iter().zip(&b).map(|(a, b)| span * (*a + *b)).collect()
    };
    let b = fixed_box(z.len(), field_at).ok_or(None)?;
    // The mean-value form needs f defined, and without jumps, on the segments' hull (the
    // classical derivatives do not bound the difference across a jump).
    let (args, _) = args_at(&b);
    if let Some(why) = field.undefined(&args).or_else(|| field.jump(&args, &seg)) {
        return Err(Some(why));
    }
    Ok(field_at(&b))
}
