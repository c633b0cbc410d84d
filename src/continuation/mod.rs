//! Periodic orbits of the time-periodic model and their continuation (issue 13):
//! shooting on the model's own integrator ([`shooting`]), Floquet multipliers
//! ([`floquet`]), pseudo-arclength continuation through folds ([`arclength`]) and the
//! bifurcations between its points ([`bifurcation`]).
//!
//! Depends on `dynamics` (the systems, the integrators and their tangent steps) and, for
//! a compiled model, on `simulate` (the dynamic model) and `sweep` (the parameter axis);
//! nothing in `dynamics` depends on it.

pub(crate) mod arclength;
pub(crate) mod bifurcation;
pub(crate) mod command;
pub(crate) mod error;
pub(crate) mod floquet;
pub(crate) mod model;
pub(crate) mod settled;
pub(crate) mod shooting;
pub(crate) mod switch;

use nalgebra::DVector;

use arclength::{
    first_point, next_point, ArcOptions, ContinueError, Family, Point, Scales, START_STEP,
};
use bifurcation::Bifurcation;

/// A computed branch: its points in arclength order and the bifurcations between them.
pub(crate) struct Branch {
    pub(crate) points: Vec<Point>,
    pub(crate) bifurcations: Vec<Bifurcation>,
    /// Why the branch stopped before leaving the parameter range (a corrector failure).
    pub(crate) stopped: Option<ContinueError>,
    /// The scales of the unknowns the branch was computed in (a switched branch keeps
    /// its parent's).
    pub(crate) scales: Scales,
}

/// Follows the branch through the orbit near `guess` at `opts.start` until the parameter
/// leaves `[from, to]` or `max_points` points are computed. `floor` is the smallest
/// displacement scale of the unknowns (the half backlash, say), `on_point` sees every
/// point as it is accepted.
pub(crate) fn continue_branch(
    family: &dyn Family,
    opts: &ArcOptions,
    guess: &DVector<f64>,
    floor: f64,
    on_point: &dyn Fn(&Point),
) -> Result<Branch, ContinueError> {
    let (first, sc) = first_point(family, opts, guess, floor)?;
    let range = (opts.from.min(opts.to), opts.from.max(opts.to));
    let (branch, _) = follow(
        family,
        sc,
        first,
        range,
        opts.max_points,
        &|_| false,
        on_point,
    );
    Ok(branch)
}

/// Follows the branch from `first` along its tangent until the parameter leaves `range`
/// (the last point then on its end), `max_points` points are computed, the corrector
/// fails (`stopped`), or `stop` is true of a new point: that point is not kept and is
/// returned beside the branch.
pub(crate) fn follow(
    family: &dyn Family,
    sc: Scales,
    first: Point,
    (lo, hi): (f64, f64),
    max_points: usize,
    stop: &dyn Fn(&Point) -> bool,
    on_point: &dyn Fn(&Point),
) -> (Branch, Option<Point>) {
    on_point(&first);
    let mut points = vec![first];
    let mut bifurcations = Vec::new();
    let mut ds = START_STEP;
    let mut stopped = None;
    let mut stopped_by = None;
    // The last heading along the parameter that was not round-off (see
    // `bifurcation::heading`).
    let mut heading = None;
    while points.len() < max_points.max(1) {
        let Some(last) = points.last() else { break };
        let next = match next_point(family, &sc, last, &mut ds) {
            Ok(p) => p,
            Err(e) => {
                stopped = Some(e);
                break;
            }
        };
        if stop(&next) {
            stopped_by = Some(next);
            break;
        }
        heading = bifurcation::heading(last).or(heading);
        bifurcations.extend(bifurcation::between(family, &sc, last, &next, heading));
        let outside = next.lambda < lo || next.lambda > hi;
        if outside {
            // The branch ends on the range's end: the point at lambda = that end.
            let bound = if next.lambda > hi { hi } else { lo };
            if let Ok(end) = arclength::point_on(family, &sc, last, &next, bound) {
                on_point(&end);
                points.push(end);
            }
            break;
        }
        on_point(&next);
        points.push(next);
    }
    // A bifurcation located beyond the range (between the last point and the one that
    // left it) is not reported.
    bifurcations.retain(|b| b.point.lambda >= lo && b.point.lambda <= hi);
    let branch = Branch {
        points,
        bifurcations,
        stopped,
        scales: sc,
    };
    (branch, stopped_by)
}

#[cfg(test)]
mod tests;

#[cfg(test)]
mod neutral_tests;

#[cfg(test)]
mod event_tests;
