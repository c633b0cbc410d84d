//! Bifurcations between two points of a branch, detected by test functions that change
//! sign there and located by bisection on the arclength:
//!
//! - fold: the parameter component of the tangent changes sign (the branch turns back;
//!   with piecewise-linear contact the multipliers may jump past +1 at a grazing point
//!   instead of passing it, and the turn is still a fold). The sign is the branch's
//!   heading, carried across stretches where the tangent is orthogonal to the parameter
//!   axis to round-off (see [`heading`]): a family at fixed parameter is no turn;
//! - branch point: the sign of `det [[Phi - I, G_lambda], [tau^T]]` changes without a turn;
//! - period doubling: the count of real multipliers beyond -1 changes;
//! - Neimark-Sacker: the count of complex pairs outside the unit circle changes;
//! - grazing: an element (mesh or clearance) starts or stops visiting its gap or its back
//!   flank over the period.

use nalgebra::Complex;

use super::arclength::{distance_along, point_at, Family, Point, Scales};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Kind {
    Fold,
    PeriodDoubling,
    NeimarkSacker,
    BranchPoint,
    Grazing,
}

impl Kind {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Kind::Fold => "fold",
            Kind::PeriodDoubling => "period-doubling",
            Kind::NeimarkSacker => "neimark-sacker",
            Kind::BranchPoint => "branch-point",
            Kind::Grazing => "grazing",
        }
    }
}

/// A located bifurcation.
#[derive(Debug, Clone)]
pub(crate) struct Bifurcation {
    pub(crate) kind: Kind,
    pub(crate) point: Point,
    /// The multiplier that crosses (nearest its crossing value), or the largest.
    pub(crate) multiplier: Complex<f64>,
    /// The element a grazing point belongs to.
    pub(crate) element: Option<usize>,
}

/// Which of an element's contact states the orbit visits: (gap, back flank).
fn visits(p: &Point, e: usize) -> (bool, bool) {
    p.elements
        .get(e)
        .map_or((false, false), |s| (s.contact[1] > 0.0, s.contact[2] > 0.0))
}

/// The test of one kind: a value that differs between the two sides.
fn side(kind: Kind, element: Option<usize>, p: &Point) -> i64 {
    match kind {
        Kind::Fold => (lambda_part(p) > 0.0) as i64,
        Kind::BranchPoint => (p.augmented_sign > 0.0) as i64,
        Kind::PeriodDoubling => p.unstable.beyond_minus_one as i64,
        Kind::NeimarkSacker => p.unstable.complex_outside as i64,
        Kind::Grazing => {
            let (g, b) = visits(p, element.unwrap_or(0));
            g as i64 + 2 * b as i64
        }
    }
}

/// The multiplier that marks a bifurcation of `kind` at `p`.
fn marker(kind: Kind, p: &Point) -> Complex<f64> {
    let nearest = |target: Complex<f64>| {
        p.multipliers
            .iter()
            .copied()
            .min_by(|a, b| (a - target).norm().total_cmp(&(b - target).norm()))
            .unwrap_or_default()
    };
    match kind {
        Kind::Fold | Kind::BranchPoint => nearest(Complex::new(1.0, 0.0)),
        Kind::PeriodDoubling => nearest(Complex::new(-1.0, 0.0)),
        Kind::NeimarkSacker => p
            .multipliers
            .iter()
            .copied()
            .filter(|m| m.im > 0.0)
            .min_by(|a, b| (a.norm() - 1.0).abs().total_cmp(&(b.norm() - 1.0).abs()))
            .unwrap_or_default(),
        Kind::Grazing => p.multipliers.first().copied().unwrap_or_default(),
    }
}

/// The parameter part of the unit tangent at `p` (scaled).
fn lambda_part(p: &Point) -> f64 {
    p.tangent[p.tangent.len() - 1]
}

/// Size of the parameter part of a unit tangent (scaled coordinates) below which the
/// branch runs at fixed parameter and has no heading. Such a stretch is a family of
/// orbits at one parameter value: the period-2N orbits `x* + a v` of a linear stretch at
/// its period doubling, for every `a`, until the orbit grazes. There the tangent is the
/// null vector of `Phi - I` and its parameter part is round-off of either sign: up to
/// 9e-7 on the period-2 branches of `models/kahraman_spur.gear` (frequency ratio
/// 0.6436 and 0.6809), where a bound of 1e-7 reported three folds at the period doubling
/// and its grazing point that are no turn of the parameter. A real turn has a parameter
/// part of the order of the step times the curvature on both sides.
const VERTICAL: f64 = 1e-5;

/// Which way the branch runs along the parameter at `p`: `Some(true)` for increasing,
/// `None` when its tangent is orthogonal to the parameter axis to round-off
/// ([`VERTICAL`]).
pub(crate) fn heading(p: &Point) -> Option<bool> {
    let part = lambda_part(p);
    (part.abs() > VERTICAL).then_some(part > 0.0)
}

/// Bisection steps on the arclength (the location to `ds / 2^BISECTIONS`).
const BISECTIONS: usize = 14;

/// Every bifurcation between the consecutive points `a` and `b`, located. `was` is the
/// branch's heading before `b` (the last [`heading`] that was not `None`, up to and
/// including `a`'s): a fold is a heading at `b` opposite to it, so a stretch at fixed
/// parameter between them is crossed without a fold, and a turn is still found when
/// `a` lies on such a stretch.
pub(crate) fn between(
    family: &dyn Family,
    sc: &Scales,
    a: &Point,
    b: &Point,
    was: Option<bool>,
) -> Vec<Bifurcation> {
    let mut tests: Vec<(Kind, Option<usize>)> = Vec::new();
    let folded = matches!((was, heading(b)), (Some(x), Some(y)) if x != y);
    if folded {
        tests.push((Kind::Fold, None));
    } else if side(Kind::BranchPoint, None, a) != side(Kind::BranchPoint, None, b) {
        tests.push((Kind::BranchPoint, None));
    }
    for k in [Kind::PeriodDoubling, Kind::NeimarkSacker] {
        if side(k, None, a) != side(k, None, b) {
            tests.push((k, None));
        }
    }
    for e in 0..a.elements.len().min(b.elements.len()) {
        if a.elements[e].has_gap && visits(a, e) != visits(b, e) {
            tests.push((Kind::Grazing, Some(e)));
        }
    }
    let ds = distance_along(sc, a, b);
    let mut out = Vec::new();
    for (kind, element) in tests {
        // A fold's bisection keeps the side of the heading before it.
        let want = match (kind, was) {
            (Kind::Fold, Some(up)) => up as i64,
            _ => side(kind, element, a),
        };
        let (mut lo, mut hi) = (0.0, ds);
        let mut best = b.clone();
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            match point_at(family, sc, a, mid) {
                Ok(p) => {
                    if side(kind, element, &p) == want {
                        lo = mid;
                    } else {
                        hi = mid;
                        best = p;
                    }
                }
                // A point that cannot be corrected ends the bisection: the last bracket
                // stands.
                Err(_) => break,
            }
        }
        out.push(Bifurcation {
            kind,
            multiplier: marker(kind, &best),
            point: best,
            element,
        });
    }
    out
}
