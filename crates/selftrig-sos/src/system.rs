//! The polynomial closed loop of a scenario: `f(eta, x, kappa(x), 0)` with the controller at
//! the nominal parameter values and the plant parameters kept as variables.

use selftrig::model::Model;

use crate::linalg::Matrix;
use crate::poly::{Poly, PolyError};
use selftrig_expr::ExprError;

/// Errors of the SOS tools.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SosError {
    /// An expression of the scenario could not be parsed.
    #[error("`{what}`: cannot parse `{src}`: {source}")]
    Parse {
        /// Which expression, by its scenario key (`model.dynamics[2]`, `controller.law[0]`).
        what: String,
        /// Its source text.
        src: String,
        /// The parser's error.
        source: ExprError,
    },
    /// An expression of the scenario is not polynomial (the rule of [`Poly::from_ast`]).
    #[error("`{what}` = `{src}` is not polynomial ({source}): the sum-of-squares search takes polynomial dynamics and control laws only")]
    NotPolynomial {
        /// Which expression, by its scenario key (`model.dynamics[2]`, `controller.law[0]`).
        what: String,
        /// Its source text.
        src: String,
        /// The offending part and why.
        source: PolyError,
    },
    /// The numbers of control laws and inputs differ.
    #[error("{laws} control laws for {inputs} inputs")]
    Sizes {
        /// Control laws.
        laws: usize,
        /// Inputs.
        inputs: usize,
    },
    /// The radius of the region is not positive and finite.
    #[error("invalid input: radius must be > 0, got {radius}")]
    Radius {
        /// The radius given.
        radius: f64,
    },
    /// The degree of `V` is odd or below 2.
    #[error("invalid input: degree must be even and >= 2, got {degree}")]
    Degree {
        /// The degree given.
        degree: u32,
    },
    /// The decay constant `c3` is not positive and finite.
    #[error("invalid input: decay must be > 0, got {decay}")]
    Decay {
        /// The decay given.
        decay: f64,
    },
    /// The decay power `m` is odd or below 2.
    #[error("invalid input: decay power must be even and >= 2, got {power}")]
    DecayPower {
        /// The power given.
        power: u32,
    },
    /// The semidefinite program is (primal or dual) infeasible: no certificate of this form
    /// exists (up to the solver's accuracy).
    #[error("no certificate: the SOS program is infeasible (solver status {0})")]
    Infeasible(String),
    /// The solver stopped without a usable point.
    #[error("solver failed (status {0})")]
    Solver(String),
}

/// The polynomial closed loop over the variables `[parameters | states]`.
#[derive(Debug, Clone, PartialEq)]
pub struct PolySystem {
    /// Variable names: parameter names first, then state names.
    pub variables: Vec<String>,
    /// Number of parameters (the first `np` variables).
    pub np: usize,
    /// Number of states (the last `n` variables).
    pub n: usize,
    /// `f_i(eta, x, kappa_nominal(x), 0)`, one per state.
    pub field: Vec<Poly>,
    /// Parameter ranges.
    pub ranges: Vec<[f64; 2]>,
    /// Nominal parameter values.
    pub nominal: Vec<f64>,
}

/// One expression of the model as a polynomial in `nv` variables.
fn parse_poly(src: &str, nv: usize, lookup: &dyn Fn(&str) -> Option<Poly>, what: String) -> Result<Poly, SosError> {
    let ast = selftrig_expr::parse(src).map_err(|source| SosError::Parse { what: what.clone(), src: src.into(), source })?;
    Poly::from_ast(&ast, nv, lookup).map_err(|source| SosError::NotPolynomial { what, src: src.into(), source })
}

impl PolySystem {
    /// Converts a model's closed loop (from `Model::dynamics_src` and
    /// `Model::controller_src`), with disturbances set to zero and the controller's
    /// parameters set to their nominal values.
    pub fn from_model(model: &Model) -> Result<PolySystem, SosError> {
        let n = model.states.len();
        let np = model.parameters.len();
        let nv = np + n;
        if model.controller_src.len() != model.inputs.len() {
            return Err(SosError::Sizes { laws: model.controller_src.len(), inputs: model.inputs.len() });
        }
        let mut variables: Vec<String> = model.parameters.iter().map(|p| p.name.clone()).collect();
        variables.extend(model.states.iter().cloned());
        let state = |name: &str| model.states.iter().position(|s| s == name).map(|i| Poly::var(nv, np + i));
        let param = |name: &str| model.parameters.iter().position(|p| p.name == name);
        // The controller with the parameters at their nominal values.
        let nominal = |name: &str| state(name).or_else(|| param(name).map(|j| Poly::constant(nv, model.parameters[j].nominal)));
        let mut kappa = Vec::new();
        for (j, src) in model.controller_src.iter().enumerate() {
            kappa.push(parse_poly(src, nv, &nominal, format!("controller.law[{j}]"))?);
        }
        // The plant with the parameters as variables, inputs kappa(x), disturbances 0.
        let plant = |name: &str| {
            state(name)
                .or_else(|| model.inputs.iter().position(|u| u == name).map(|j| kappa[j].clone()))
                .or_else(|| model.disturbances.iter().any(|w| w == name).then(|| Poly::zero(nv)))
                .or_else(|| param(name).map(|j| Poly::var(nv, j)))
        };
        let mut field = Vec::new();
        for (i, src) in model.dynamics_src.iter().enumerate() {
            field.push(parse_poly(src, nv, &plant, format!("model.dynamics[{i}]"))?);
        }
        Ok(PolySystem { variables, np, n, field, ranges: model.parameters.iter().map(|p| p.range).collect(), nominal: model.nominal() })
    }

    /// Indices of the parameter variables.
    pub fn param_idx(&self) -> Vec<usize> {
        (0..self.np).collect()
    }
    /// Indices of the state variables.
    pub fn state_idx(&self) -> Vec<usize> {
        (self.np..self.np + self.n).collect()
    }

    /// The Jacobian `A = df/dx` at `x = 0` for the parameters `eta`.
    pub fn linearisation(&self, eta: &[f64]) -> Matrix {
        let mut z = eta.to_vec();
        z.extend(std::iter::repeat_n(0.0, self.n));
        self.field.iter().map(|f| (0..self.n).map(|j| f.derivative(self.np + j).eval(&z)).collect()).collect()
    }

    /// The corners of the parameter box (one empty point without parameters), then the
    /// nominal point.
    pub fn corner_points(&self) -> Vec<Vec<f64>> {
        let mut pts = vec![Vec::new()];
        for r in &self.ranges {
            pts = pts
                .into_iter()
                .flat_map(|p| {
                    r.iter().map(move |&v| {
                        let mut q = p.clone();
                        q.push(v);
                        q
                    })
                })
                .collect();
        }
        if self.np > 0 {
            pts.push(self.nominal.clone());
        }
        pts
    }
}
