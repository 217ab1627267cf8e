//! The model's vector field and its Jacobians, compiled once and evaluated over boxes with
//! outward-rounded interval arithmetic ([`selftrig_expr::Interval`]).

use selftrig_expr::{first_undefined, parse, Interval, Jumps, Program};

use crate::model::Model;

/// `f` over `[x | u | w | eta]` and `kappa` over `[x | eta]` (the nominal parameters are
/// substituted at evaluation).
pub(crate) struct Field {
    pub(crate) n: usize,
    pub(crate) nw: usize,
    pub(crate) f: Vec<Program>,
    pub(crate) kappa: Vec<Program>,
    /// Nominal parameter values (the controller's).
    pub(crate) nominal: Vec<Interval>,
    /// Whether some parameter may vary in time (then the Taylor tightening, which assumes
    /// constant parameters, is not used).
    pub(crate) time_varying: bool,
    /// `df/dx`, `df/du` over `[x | u | w | eta]` and `dkappa/dx` over `[x | eta]` (symbolic
    /// derivatives of the source text), for the scaled enclosures at the origin; `None` when
    /// an expression cannot be differentiated.
    pub(crate) jacobians: Option<Jacobians>,
    /// Where `f` and `kappa` may jump (their `sign` and `atan2` calls), for the
    /// derivative-based enclosures; `None` when they cannot be compiled.
    jumps: Option<(Vec<Jumps>, Vec<Jumps>)>,
    /// The states' and inputs' names and the sources of `f` and `kappa`, for the messages.
    names: (Vec<String>, Vec<String>),
    sources: (Vec<String>, Vec<String>),
}

/// The Jacobians of [`Field::jacobians`], row `i`, column `j`.
pub(crate) struct Jacobians {
    pub(crate) fx: Vec<Vec<Program>>,
    pub(crate) fu: Vec<Vec<Program>>,
    pub(crate) kx: Vec<Vec<Program>>,
}

impl Field {
    /// Compile the field of `model`.
    pub(crate) fn new(model: &Model) -> Field {
        Field {
            n: model.states.len(),
            nw: model.disturbances.len(),
            f: model.dynamics.clone(),
            kappa: model.controller.clone(),
            nominal: model.nominal().into_iter().map(Interval::point).collect(),
            time_varying: model.parameters.iter().any(|p| p.time_varying),
            jacobians: jacobians(model),
            jumps: jumps(model),
            names: (model.states.clone(), model.inputs.clone()),
            sources: (model.dynamics_src.clone(), model.controller_src.clone()),
        }
    }

    /// Why `f` is not defined at every point of the arguments `z = [X | U | W | P]`, if it is
    /// not (a function's domain left or a pole reached: see
    /// [`selftrig_expr::Program::undefined_on`]).
    pub(crate) fn undefined(&self, z: &[Interval]) -> Option<String> {
        let (i, u) = first_undefined(&self.f, z)?;
        Some(format!("the plant is not defined on the box: {}' = '{}': {u}", self.names.0[i], selftrig_expr::excerpt(&self.sources.0[i])))
    }

    /// Why `kappa` is not defined at every point of the box `x`, if it is not.
    pub(crate) fn control_undefined(&self, x: &[Interval]) -> Option<String> {
        let (i, u) = first_undefined(&self.kappa, &self.control_args(x))?;
        Some(format!("the controller is not defined on the box: {} = '{}': {u}", self.names.1[i], selftrig_expr::excerpt(&self.sources.1[i])))
    }

    /// Why the classical derivatives of `f` (on the arguments `z`) or of `kappa` (on the box
    /// `x`) may not bound their differences there: a jump of `sign` or `atan2`.
    pub(crate) fn jump(&self, z: &[Interval], x: &[Interval]) -> Option<String> {
        let Some((fj, kj)) = &self.jumps else { return Some("the field's jumps cannot be located".into()) };
        let kz = self.control_args(x);
        let in_f = fj.iter().zip(&self.names.0).find_map(|(j, name)| j.on(z).map(|j| format!("{j}, in the dynamics of {name}")));
        let in_k = || kj.iter().zip(&self.names.1).find_map(|(j, name)| j.on(&kz).map(|j| format!("{j}, in the law of {name}")));
        in_f.or_else(in_k).map(|why| format!("the field is not continuous on the box: {why}"))
    }

    /// `kappa(X)` with the nominal parameters.
    pub(crate) fn control(&self, x: &[Interval]) -> Vec<Interval> {
        let z = self.control_args(x);
        self.kappa.iter().map(|p| p.eval_interval(&z)).collect()
    }

    /// `[X | nominal]`, the arguments of `kappa` and `dkappa/dx`.
    pub(crate) fn control_args(&self, x: &[Interval]) -> Vec<Interval> {
        let mut z = x.to_vec();
        z.extend_from_slice(&self.nominal);
        z
    }

    /// `[X | U | W | P]`, the arguments of `f` and its Jacobians.
    pub(crate) fn args(&self, x: &[Interval], u: &[Interval], w: &[Interval], p: &[Interval]) -> Vec<Interval> {
        let mut z = Vec::with_capacity(x.len() + u.len() + w.len() + p.len());
        z.extend_from_slice(x);
        z.extend_from_slice(u);
        z.extend_from_slice(w);
        z.extend_from_slice(p);
        z
    }

    /// `f` over the arguments `z = [X | U | W | P]`.
    pub(crate) fn eval(&self, z: &[Interval]) -> Vec<Interval> {
        self.f.iter().map(|p| p.eval_interval(z)).collect()
    }
}

/// The Euclidean norm of a box, as an interval `[lower, upper]` of `|x|` over it.
pub(crate) fn norm(x: &[Interval]) -> Interval {
    let mut lo = Interval::point(0.0);
    let mut hi = Interval::point(0.0);
    for v in x {
        lo = lo + Interval::point(v.mig()).sqr();
        hi = hi + Interval::point(v.mag()).sqr();
    }
    Interval::new(lo.sqrt().lo, hi.sqrt().hi)
}

/// The Jacobians of `model`, or `None` when some derivative cannot be formed.
fn jacobians(model: &Model) -> Option<Jacobians> {
    let fvars = model.field_variables();
    let kvars = model.control_variables();
    Some(Jacobians {
        fx: jacobian(&model.dynamics_src, &model.states, &fvars)?,
        fu: jacobian(&model.dynamics_src, &model.inputs, &fvars)?,
        kx: jacobian(&model.controller_src, &model.states, &kvars)?,
    })
}

/// The jumps of `f` over `[x | u | w | eta]` and of `kappa` over `[x | eta]`.
fn jumps(model: &Model) -> Option<(Vec<Jumps>, Vec<Jumps>)> {
    let of = |src: &[String], vars: &[String]| -> Option<Vec<Jumps>> {
        let names: Vec<&str> = vars.iter().map(String::as_str).collect();
        src.iter().map(|s| Jumps::new(&parse(s).ok()?, &names).ok()).collect()
    };
    Some((of(&model.dynamics_src, &model.field_variables())?, of(&model.controller_src, &model.control_variables())?))
}

/// `d src_i / d wrt_j`, compiled over `vars`.
fn jacobian(src: &[String], wrt: &[String], vars: &[String]) -> Option<Vec<Vec<Program>>> {
    let names: Vec<&str> = vars.iter().map(String::as_str).collect();
    src.iter()
        .map(|s| {
            let ast = parse(s).ok()?;
            wrt.iter().map(|v| ast.derivative(v).compile(&names).ok()).collect()
        })
        .collect()
}

/// `A v` for an interval matrix `A` (rows of programs evaluated over `z`) and a box `v`.
pub(crate) fn times(a: &[Vec<Program>], z: &[Interval], v: &[Interval]) -> Vec<Interval> {
    a.iter().map(|row| row.iter().zip(v).fold(Interval::point(0.0), |acc, (p, vj)| acc + p.eval_interval(z) * *vj)).collect()
}
