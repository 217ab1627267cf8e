//! Plants and controllers: the [`System`] trait the simulator runs, and [`Model`], its
//! implementation by compiled expressions from a scenario file.

use selftrig_expr::Program;

/// Sizes of a system: states `n`, inputs `m`, disturbances `nw`, parameters `np`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Number of states.
    pub n: usize,
    /// Number of inputs.
    pub m: usize,
    /// Number of disturbance channels.
    pub nw: usize,
    /// Number of uncertain parameters.
    pub np: usize,
}

/// A plant `xdot = f(eta, x, u, w)` with its feedback `u = kappa(x)`.
///
/// Arguments are passed as one contiguous slice, so that an implementation by expressions
/// reads its variables without copying:
/// - [`System::field`] gets `z = [x | u | w | eta]` (the plant, with the *actual* parameters);
/// - [`System::control`] gets `z = [x | eta]` (the controller, with the *nominal* parameters:
///   the controller does not know the real plant).
pub trait System: Sync {
    /// Sizes.
    fn dims(&self) -> Dims;
    /// Write `f(eta, x, u, w)` into `dx` (length `n`).
    fn field(&self, z: &[f64], dx: &mut [f64]);
    /// Write `kappa(x)` into `u` (length `m`).
    fn control(&self, z: &[f64], u: &mut [f64]);
    /// The compiled expressions of `f` (over `[x | u | w | eta]`) and `kappa` (over
    /// `[x | eta]`), for a system made of them: the simulator then evaluates each of the two
    /// in one pass ([`selftrig_expr::ProgramSet`], bit for bit the same values). `None` by
    /// default: [`System::field`] and [`System::control`] are called.
    fn programs(&self) -> Option<(&[Program], &[Program])> {
        None
    }
    /// For messages: the name of state `i` (`x[i]` by default).
    fn state_name(&self, i: usize) -> String {
        format!("x[{i}]")
    }
    /// For messages: component `i` of the field (`f[i]` by default; a [`Model`] says
    /// `f[x2] = 'x1/x3'`).
    fn field_label(&self, i: usize) -> String {
        format!("f[{i}]")
    }
    /// For messages: component `j` of the law (`kappa[j]` by default).
    fn control_label(&self, j: usize) -> String {
        format!("kappa[{j}]")
    }
}

/// One uncertain parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Name used in expressions.
    pub name: String,
    /// Value the controller and model-based samplers are designed with.
    pub nominal: f64,
    /// Value the simulated plant uses.
    pub actual: f64,
    /// The set `D_eta` for this parameter, `[lo, hi]`, containing `nominal`.
    pub range: [f64; 2],
    /// Whether the parameter may vary in time inside its range (`verify` then also tries
    /// seeded piecewise-constant paths).
    pub time_varying: bool,
}

/// A plant and controller defined by expressions (compiled once).
#[derive(Debug, Clone)]
pub struct Model {
    /// State names, in order.
    pub states: Vec<String>,
    /// Input names.
    pub inputs: Vec<String>,
    /// Disturbance names.
    pub disturbances: Vec<String>,
    /// Parameters.
    pub parameters: Vec<Parameter>,
    /// `f_i`, over the variables `[states | inputs | disturbances | parameters]`.
    pub dynamics: Vec<Program>,
    /// `kappa_j`, over the variables `[states | parameters]`.
    pub controller: Vec<Program>,
    /// Source text of the dynamics and controller (for messages and design tools).
    pub dynamics_src: Vec<String>,
    /// Source text of the control law.
    pub controller_src: Vec<String>,
}

impl Model {
    /// Variable names of the dynamics, in slice order.
    pub fn field_variables(&self) -> Vec<String> {
        let mut v = self.states.clone();
        v.extend(self.inputs.iter().cloned());
        v.extend(self.disturbances.iter().cloned());
        v.extend(self.parameters.iter().map(|p| p.name.clone()));
        v
    }
    /// Variable names of the controller, in slice order.
    pub fn control_variables(&self) -> Vec<String> {
        let mut v = self.states.clone();
        v.extend(self.parameters.iter().map(|p| p.name.clone()));
        v
    }
    /// Nominal parameter values.
    pub fn nominal(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.nominal).collect()
    }
    /// Actual parameter values.
    pub fn actual(&self) -> Vec<f64> {
        self.parameters.iter().map(|p| p.actual).collect()
    }
}

impl System for Model {
    fn dims(&self) -> Dims {
        Dims { n: self.states.len(), m: self.inputs.len(), nw: self.disturbances.len(), np: self.parameters.len() }
    }
    #[inline]
    fn field(&self, z: &[f64], dx: &mut [f64]) {
        for (d, p) in dx.iter_mut().zip(&self.dynamics) {
            *d = p.eval(z);
        }
    }
    #[inline]
    fn control(&self, z: &[f64], u: &mut [f64]) {
        for (v, p) in u.iter_mut().zip(&self.controller) {
            *v = p.eval(z);
        }
    }
    fn programs(&self) -> Option<(&[Program], &[Program])> {
        Some((&self.dynamics, &self.controller))
    }
    fn state_name(&self, i: usize) -> String {
        self.states.get(i).cloned().unwrap_or_else(|| format!("x[{i}]"))
    }
    fn field_label(&self, i: usize) -> String {
        match (self.states.get(i), self.dynamics_src.get(i)) {
            (Some(x), Some(src)) => format!("f[{x}] = '{}'", selftrig_expr::excerpt(src)),
            _ => format!("f[{i}]"),
        }
    }
    fn control_label(&self, j: usize) -> String {
        match (self.inputs.get(j), self.controller_src.get(j)) {
            (Some(u), Some(src)) => format!("kappa[{u}] = '{}'", selftrig_expr::excerpt(src)),
            _ => format!("kappa[{j}]"),
        }
    }
}

/// Piecewise-constant disturbance profiles with declared bounds.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Disturbances {
    /// One profile per disturbance channel.
    pub channels: Vec<Channel>,
}

/// One disturbance channel: `w(t) = value` on each `[from, to)`, zero elsewhere.
#[derive(Debug, Clone, PartialEq)]
pub struct Channel {
    /// Declared bound `|w| <= bound`.
    pub bound: f64,
    /// Non-overlapping segments, sorted by `from`.
    pub segments: Vec<Segment>,
}

/// A constant piece of a disturbance profile on `[from, to)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start (included).
    pub from: f64,
    /// End (excluded).
    pub to: f64,
    /// Value.
    pub value: f64,
}

impl Disturbances {
    /// No disturbance channels.
    pub fn none() -> Self {
        Disturbances { channels: Vec::new() }
    }

    /// `w(t)` into `out`.
    pub fn value_at(&self, t: f64, out: &mut [f64]) {
        for (o, ch) in out.iter_mut().zip(&self.channels) {
            *o = ch.segments.iter().find(|s| s.from <= t && t < s.to).map_or(0.0, |s| s.value);
        }
    }

    /// All instants where some `w` may jump, sorted, without duplicates.
    pub fn switch_times(&self) -> Vec<f64> {
        let mut v: Vec<f64> = self.channels.iter().flat_map(|c| c.segments.iter().flat_map(|s| [s.from, s.to])).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    }

    /// `wbar`: the Euclidean norm of the declared bounds (0 without disturbances).
    pub fn wbar(&self) -> f64 {
        self.channels.iter().map(|c| c.bound * c.bound).sum::<f64>().sqrt().max(0.0)
    }
}
