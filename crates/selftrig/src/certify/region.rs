//! The region of sampled states a proof covers: the ball `|x_k| <= R`, or a box
//! `lower <= x_k <= upper` (one bound a state, in the scenario's state order), and the grid of
//! cells `certify --timing --grid` cuts a box into.
//!
//! The boxes a search starts from have the origin as a corner whenever the region holds it
//! (the relative claims are proved there in scaled coordinates, [`super::origin`]): the `2^n`
//! orthants of the cube `[-R, R]^n` for the ball; for a box, the box split at the origin along
//! every side whose interior holds 0 (the box itself when the origin is not inside).

use selftrig_expr::Interval;
use serde::Serialize;

use super::bnb;
use super::field::norm;
use super::CertifyError;

/// The region of `x_k` a proof or a timing table covers.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum StateRegion {
    /// The Euclidean ball `|x_k| <= radius`.
    Ball {
        /// `R` (positive, finite).
        radius: f64,
    },
    /// The box `lower <= x_k <= upper`, coordinate by coordinate.
    Box {
        /// One lower bound a state.
        lower: Vec<f64>,
        /// One upper bound a state, each above its lower bound.
        upper: Vec<f64>,
    },
}

/// Why a box region or a grid is refused. The messages start with the option they are about
/// (`lower`, `upper`, `grid`), which the command line writes `--lower` and Python `lower=`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RegionError {
    /// Neither a radius nor a box, or both.
    #[error("radius, lower and upper: give either the radius of the ball |x_k| <= R or both corners of the box lower <= x_k <= upper")]
    Choice,
    /// One corner of the box without the other.
    #[error("{given}: the box lower <= x_k <= upper needs both corners; {missing} is missing")]
    Corner {
        /// The corner given.
        given: &'static str,
        /// The one missing.
        missing: &'static str,
    },
    /// Not one value a state.
    #[error("{option}: {got} values, expected {states}, one a state in the scenario's order ({names})")]
    Length {
        /// `lower`, `upper` or `grid`.
        option: &'static str,
        /// The values given.
        got: usize,
        /// The model's states.
        states: usize,
        /// Their names.
        names: String,
    },
    /// A bound that is not a finite number.
    #[error("{option}: the value for state `{state}` (coordinate {coordinate}) is {value}, not a finite number")]
    NotFinite {
        /// `lower` or `upper`.
        option: &'static str,
        /// The state's name.
        state: String,
        /// Its coordinate, from 1.
        coordinate: usize,
        /// The value.
        value: f64,
    },
    /// `lower >= upper` in a coordinate.
    #[error("lower and upper: for state `{state}` (coordinate {coordinate}) the lower bound {lower} is not below the upper bound {upper}")]
    Empty {
        /// The state's name.
        state: String,
        /// Its coordinate, from 1.
        coordinate: usize,
        /// Its bounds.
        lower: f64,
        /// Its bounds.
        upper: f64,
    },
    /// A box whose boxes cannot be enclosed.
    #[error(
        "lower and upper: {quantity} is {value:e}, not a finite positive normal number, so the boxes of the region cannot be \
         enclosed; give a {advice} box"
    )]
    Range {
        /// What is out of range.
        quantity: &'static str,
        /// Its value.
        value: f64,
        /// `smaller` or `larger`.
        advice: &'static str,
    },
    /// A grid on the ball.
    #[error("grid: a grid of cells needs a box region (lower and upper); the ball |x_k| <= R is not cut into cells")]
    GridNeedsBox,
    /// A count of zero cells.
    #[error("grid: the count for state `{state}` (coordinate {coordinate}) is 0; each count must be at least 1")]
    GridZero {
        /// The state's name.
        state: String,
        /// Its coordinate, from 1.
        coordinate: usize,
    },
    /// More cells than [`MAX_GRID_CELLS`].
    #[error("grid: {cells} cells, more than the limit of {MAX_GRID_CELLS}: give smaller counts")]
    GridCells {
        /// The product of the counts (saturated at `u64::MAX`).
        cells: u64,
    },
    /// Cells too narrow for floating-point numbers to tell their edges apart.
    #[error("grid: {count} cells of state `{state}` (coordinate {coordinate}) are too narrow for the box's side [{lower}, {upper}]: give a smaller count")]
    GridTooFine {
        /// The state's name.
        state: String,
        /// Its coordinate, from 1.
        coordinate: usize,
        /// The count.
        count: usize,
        /// The side's bounds.
        lower: f64,
        /// The side's bounds.
        upper: f64,
    },
}

/// The most cells a grid may have.
pub const MAX_GRID_CELLS: u64 = 1 << 16;

impl StateRegion {
    /// The ball `|x_k| <= radius`.
    pub fn ball(radius: f64) -> StateRegion {
        StateRegion::Ball { radius }
    }

    /// The region of the options as the command line and Python take them: `radius`, or
    /// `lower` and `upper` (not checked here: see [`StateRegion::check`]).
    pub fn from_options(radius: Option<f64>, lower: Option<Vec<f64>>, upper: Option<Vec<f64>>) -> Result<StateRegion, RegionError> {
        match (radius, lower, upper) {
            (Some(radius), None, None) => Ok(StateRegion::Ball { radius }),
            (None, Some(lower), Some(upper)) => Ok(StateRegion::Box { lower, upper }),
            (None, Some(_), None) => Err(RegionError::Corner { given: "lower", missing: "upper" }),
            (None, None, Some(_)) => Err(RegionError::Corner { given: "upper", missing: "lower" }),
            _ => Err(RegionError::Choice),
        }
    }

    /// The radius of a ball.
    pub fn radius(&self) -> Option<f64> {
        match self {
            StateRegion::Ball { radius } => Some(*radius),
            StateRegion::Box { .. } => None,
        }
    }

    /// Checks that the region's boxes can be enclosed for the model's `states` (names, in
    /// order): the ball by [`super::check_radius`]; a box has one finite bound a state, each
    /// lower bound below its upper bound, and its volume, its widest side and the squared
    /// norm `n max |bound|^2` finite positive normal numbers.
    pub fn check(&self, states: &[String]) -> Result<(), CertifyError> {
        match self {
            StateRegion::Ball { radius } => super::check_radius(*radius, states.len()),
            StateRegion::Box { lower, upper } => check_box(lower, upper, states).map_err(CertifyError::Region),
        }
    }

    /// The region in words: `with |x_k| <= R`, `in the box [l1, u1] x [l2, u2]`.
    pub fn phrase(&self) -> String {
        match self {
            StateRegion::Ball { radius } => format!("with |x_k| <= {radius}"),
            StateRegion::Box { .. } => format!("in the box {}", self.sides()),
        }
    }

    /// `[l1, u1] x [l2, u2] x ..` of a box (the cube `[-R, R]^n`'s side for a ball).
    pub fn sides(&self) -> String {
        match self {
            StateRegion::Ball { radius } => format!("[-{radius}, {radius}]^n"),
            StateRegion::Box { lower, upper } => lower.iter().zip(upper).map(|(l, u)| format!("[{l}, {u}]")).collect::<Vec<_>>().join(" x "),
        }
    }

    /// `ball` or `box`.
    pub fn noun(&self) -> &'static str {
        match self {
            StateRegion::Ball { .. } => "ball",
            StateRegion::Box { .. } => "box",
        }
    }

    /// The smallest box holding the region, in `n` dimensions.
    pub(crate) fn hull(&self, n: usize) -> Vec<Interval> {
        match self {
            StateRegion::Ball { radius } => vec![Interval::new(-radius, *radius); n],
            StateRegion::Box { lower, upper } => lower.iter().zip(upper).map(|(l, u)| Interval::new(*l, *u)).collect(),
        }
    }

    /// The widest side of [`hull`](Self::hull) (the scale of the smallest boxes searched).
    pub(crate) fn side(&self) -> f64 {
        match self {
            StateRegion::Ball { radius } => 2.0 * radius,
            StateRegion::Box { lower, upper } => lower.iter().zip(upper).map(|(l, u)| u - l).fold(0.0, f64::max),
        }
    }

    /// Whether the box `b` certainly misses the region.
    pub(crate) fn misses(&self, b: &[Interval]) -> bool {
        match self {
            StateRegion::Ball { radius } => norm(b).lo > *radius,
            StateRegion::Box { lower, upper } => b.iter().zip(lower.iter().zip(upper)).any(|(v, (l, u))| v.hi < *l || v.lo > *u),
        }
    }

    /// Whether the point `x` is in the region (a ball's norm computed in floating point).
    pub fn contains(&self, x: &[f64]) -> bool {
        match self {
            StateRegion::Ball { radius } => x.iter().map(|v| v * v).sum::<f64>().sqrt() <= *radius,
            StateRegion::Box { lower, upper } => x.iter().zip(lower.iter().zip(upper)).all(|(v, (l, u))| l <= v && v <= u),
        }
    }

    /// The region's volume in `n` dimensions (what the proved fraction is of).
    pub fn volume(&self, n: usize) -> f64 {
        match self {
            StateRegion::Ball { radius } => bnb::ball_volume(n, *radius),
            StateRegion::Box { .. } => bnb::volume(&self.hull(n)),
        }
    }

    /// The boxes a search starts from (see the [module docs](self)), in `n` dimensions.
    pub(crate) fn start(&self, n: usize) -> Vec<Vec<Interval>> {
        match self {
            StateRegion::Ball { radius } => bnb::orthants(n, *radius),
            StateRegion::Box { .. } => bnb::split_at_origin(&self.hull(n)),
        }
    }

    /// `log2` of the number of [`start`](Self::start) boxes in `n` dimensions (without
    /// making them): `n` for the ball, a box's sides whose interior holds 0.
    pub(crate) fn start_exponent(&self, n: usize) -> u64 {
        match self {
            StateRegion::Ball { .. } => n as u64,
            StateRegion::Box { lower, upper } => lower.iter().zip(upper).filter(|(l, u)| **l < 0.0 && 0.0 < **u).count() as u64,
        }
    }

    /// `count` seeded points of the region in `n` dimensions (a box's centre first).
    pub(crate) fn points(&self, n: usize, count: usize, seed: u64) -> Vec<Vec<f64>> {
        match self {
            StateRegion::Ball { radius } => crate::seeded::ball_points(n, count, *radius, seed),
            StateRegion::Box { lower, upper } => super::witness::box_points(lower, upper, count, &mut crate::seeded::SplitMix64(seed)),
        }
    }

    /// The cells of the grid `counts` of a box, in row-major order (the first state's index
    /// slowest, the last state's fastest); the edges of state `i` are
    /// `lower + (upper - lower) j / counts[i]`, the last one `upper` exactly. Checked: a box,
    /// one count a state, each at least 1, at most [`MAX_GRID_CELLS`] cells (before any is
    /// made), edges distinct.
    pub fn cells(&self, counts: &[usize], states: &[String]) -> Result<Vec<Vec<Interval>>, RegionError> {
        let StateRegion::Box { lower, upper } = self else { return Err(RegionError::GridNeedsBox) };
        let edges = grid_edges(lower, upper, counts, states)?;
        let mut cells: Vec<Vec<Interval>> = vec![Vec::with_capacity(counts.len())];
        for e in &edges {
            cells = cells.into_iter().flat_map(|c| e.windows(2).map(move |w| [c.clone(), vec![Interval::new(w[0], w[1])]].concat())).collect();
        }
        Ok(cells)
    }
}

/// The names of `states`, for messages.
fn names(states: &[String]) -> String {
    states.iter().map(|s| format!("`{s}`")).collect::<Vec<_>>().join(", ")
}

/// The checks of [`StateRegion::check`] on a box.
fn check_box(lower: &[f64], upper: &[f64], states: &[String]) -> Result<(), RegionError> {
    let n = states.len();
    for (option, v) in [("lower", lower), ("upper", upper)] {
        if v.len() != n {
            return Err(RegionError::Length { option, got: v.len(), states: n, names: names(states) });
        }
        if let Some((i, &value)) = v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(RegionError::NotFinite { option, state: states[i].clone(), coordinate: i + 1, value });
        }
    }
    if let Some(i) = (0..n).find(|&i| lower[i] >= upper[i]) {
        return Err(RegionError::Empty { state: states[i].clone(), coordinate: i + 1, lower: lower[i], upper: upper[i] });
    }
    let widest = lower.iter().zip(upper).map(|(l, u)| u - l).fold(0.0, f64::max);
    let far = lower.iter().chain(upper).map(|v| v.abs()).fold(0.0, f64::max);
    let volume: f64 = lower.iter().zip(upper).map(|(l, u)| u - l).product();
    let quantities = [
        ("the widest side upper - lower", widest),
        ("n max |bound|^2 (a bound of the squared norm of the box's points)", n as f64 * far * far),
        ("the volume of the box", volume),
    ];
    match quantities.into_iter().find(|(_, v)| !(v.is_finite() && *v >= f64::MIN_POSITIVE)) {
        None => Ok(()),
        Some((quantity, value)) => Err(RegionError::Range { quantity, value, advice: if value.is_finite() { "larger" } else { "smaller" } }),
    }
}

/// The edges of the grid `counts` on the box, state by state (see [`StateRegion::cells`]).
fn grid_edges(lower: &[f64], upper: &[f64], counts: &[usize], states: &[String]) -> Result<Vec<Vec<f64>>, RegionError> {
    if counts.len() != lower.len() {
        return Err(RegionError::Length { option: "grid", got: counts.len(), states: lower.len(), names: names(states) });
    }
    if let Some(i) = counts.iter().position(|&c| c == 0) {
        return Err(RegionError::GridZero { state: states[i].clone(), coordinate: i + 1 });
    }
    let cells = counts.iter().fold(1u64, |p, &c| p.saturating_mul(c as u64));
    if cells > MAX_GRID_CELLS {
        return Err(RegionError::GridCells { cells });
    }
    let mut edges = Vec::with_capacity(counts.len());
    for (i, &count) in counts.iter().enumerate() {
        let (l, u) = (lower[i], upper[i]);
        let e: Vec<f64> = (0..=count).map(|j| if j == count { u } else { l + (u - l) * j as f64 / count as f64 }).collect();
        if e.windows(2).any(|w| w[0].partial_cmp(&w[1]) != Some(std::cmp::Ordering::Less)) {
            return Err(RegionError::GridTooFine { state: states[i].clone(), coordinate: i + 1, count, lower: l, upper: u });
        }
        edges.push(e);
    }
    Ok(edges)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(n: usize) -> Vec<String> {
        (1..=n).map(|i| format!("x{i}")).collect()
    }

    #[test]
    fn a_box_holding_the_origin_starts_from_pieces_with_the_origin_as_a_corner() {
        let r = StateRegion::Box { lower: vec![-1.0, 0.0, 1.0], upper: vec![2.0, 3.0, 2.0] };
        let start = r.start(3);
        // split in x1 only: x2 has 0 at its end, x3 does not hold 0
        assert_eq!(start.len(), 2);
        assert_eq!(start[0][0], Interval::new(-1.0, 0.0));
        assert_eq!(start[1][0], Interval::new(0.0, 2.0));
        assert_eq!(bnb::volume(&start[0]) + bnb::volume(&start[1]), r.volume(3));
    }

    #[test]
    fn grid_cells_are_the_product_in_row_major_order() {
        let r = StateRegion::Box { lower: vec![0.0, -1.0], upper: vec![1.0, 1.0] };
        let c = r.cells(&[2, 3], &names(2)).unwrap();
        assert_eq!(c.len(), 6);
        let third = -1.0 + 2.0 * (1.0 / 3.0);
        assert_eq!(c[0], vec![Interval::new(0.0, 0.5), Interval::new(-1.0, third)]);
        assert_eq!(c[1][0], Interval::new(0.0, 0.5));
        assert_eq!(c[3][0], Interval::new(0.5, 1.0));
        assert_eq!(c[5], vec![Interval::new(0.5, 1.0), Interval::new(-1.0 + 2.0 * (2.0 / 3.0), 1.0)]);
        assert_eq!(r.cells(&[1 << 9, 1 << 9], &names(2)), Err(RegionError::GridCells { cells: 1 << 18 }));
        assert_eq!(r.cells(&[usize::MAX, usize::MAX], &names(2)), Err(RegionError::GridCells { cells: u64::MAX }));
        assert!(matches!(r.cells(&[2, 0], &names(2)), Err(RegionError::GridZero { coordinate: 2, .. })));
        assert!(matches!(StateRegion::ball(1.0).cells(&[2], &names(1)), Err(RegionError::GridNeedsBox)));
    }

    #[test]
    fn box_checks_name_the_coordinate() {
        let check = |l: Vec<f64>, u: Vec<f64>| StateRegion::Box { lower: l, upper: u }.check(&names(2));
        assert!(check(vec![0.0, 0.0], vec![1.0, 1.0]).is_ok());
        let e = check(vec![0.0, 1.0], vec![1.0, 1.0]).unwrap_err().to_string();
        assert!(e.contains("`x2`") && e.contains("coordinate 2"), "{e}");
        let e = check(vec![0.0], vec![1.0, 1.0]).unwrap_err().to_string();
        assert!(e.starts_with("lower: 1 values, expected 2"), "{e}");
        let e = check(vec![0.0, f64::NAN], vec![1.0, 1.0]).unwrap_err().to_string();
        assert!(e.starts_with("lower: the value for state `x2`"), "{e}");
        assert!(check(vec![-1e300, 0.0], vec![1e300, 1.0]).is_err());
        assert!(check(vec![0.0, 0.0], vec![1e-200, 1e-200]).is_err());
    }
}
