//! The description of a valid scenario that `selftrig check` prints.

use crate::scenario::Problem;
use std::path::Path;

/// What `selftrig check` prints of a valid scenario read from `path`: its variables, laws,
/// parameters, disturbances, settings, parameter sweep and strategies.
pub fn describe(p: &Problem, path: &Path) -> String {
    let m = &p.model;
    let mut o = format!("{}: valid scenario `{}`\n", path.display(), p.name);
    o += &format!("  states ({}): {}\n", m.states.len(), m.states.join(", "));
    o += &format!("  inputs ({}): {}\n", m.inputs.len(), m.inputs.join(", "));
    for (s, e) in m.states.iter().zip(&m.dynamics_src) {
        o += &format!("    d{s}/dt = {e}\n");
    }
    for (u, e) in m.inputs.iter().zip(&m.controller_src) {
        o += &format!("    {u} = {e}\n");
    }
    for par in &m.parameters {
        o += &format!(
            "  parameter {}: nominal {}, actual {}, range [{}, {}]{}\n",
            par.name,
            par.nominal,
            par.actual,
            par.range[0],
            par.range[1],
            if par.actual < par.range[0] || par.actual > par.range[1] { "  (warning: actual outside the range)" } else { "" }
        );
    }
    for (name, ch) in m.disturbances.iter().zip(&p.disturbances.channels) {
        o += &format!("  disturbance {name}: bound {}, {} segment(s)\n", ch.bound, ch.segments.len());
    }
    if !m.disturbances.is_empty() {
        o += &format!("  wbar = {}\n", p.disturbances.wbar());
    }
    let s = &p.settings;
    o += &format!(
        "  simulation: horizon {} s, weights q = {}, r = {}, rtol {:e}, atol {:e}\n",
        s.horizon, s.state_weight, s.input_weight, s.tolerances.rtol, s.tolerances.atol
    );
    o += &format!("  initial conditions: {}\n", p.initial_conditions.len());
    if let Some(sweep) = p.sweep_summary() {
        o += &format!("  sweep: {sweep}\n");
    }
    o += &format!("  strategies ({}):\n", p.strategies.len());
    for st in &p.strategies {
        let detail = st.strategy.describe();
        o += &format!("    {} [{}]: {detail}\n", st.name, st.kind);
    }
    o
}
