//! Bifurcations between two points of a branch, detected by test functions that change
//! sign there and located by bisection on the arclength:
//!
//! - fold: the parameter component of the tangent changes sign (the branch turns back;
//!   with piecewise-linear contact the multipliers may jump past +1 at a grazing point
//!   instead of passing it, and the turn is still a fold);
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
        Kind::Fold => (p.tangent[p.tangent.len() - 1] > 0.0) as i64,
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

/// Size of the parameter part of a unit tangent below which the branch runs at fixed
/// parameter (round-off: the tangent is a null vector found by an LU solve).
const VERTICAL: f64 = 1e-7;

/// Bisection steps on the arclength (the location to `ds / 2^BISECTIONS`).
const BISECTIONS: usize = 14;

/// Every bifurcation between the consecutive points `a` and `b`, located.
pub(crate) fn between(family: &dyn Family, sc: &Scales, a: &Point, b: &Point) -> Vec<Bifurcation> {
    let mut tests: Vec<(Kind, Option<usize>)> = Vec::new();
    // A turn of the parameter; not the round-off sign of a tangent that is orthogonal
    // to the parameter axis on both sides (a family at fixed parameter: the period-2N
    // orbits of a linear stretch at its period doubling, `x* + a v` for every `a`).
    let lambda_part = |p: &Point| p.tangent[p.tangent.len() - 1].abs();
    let folded = side(Kind::Fold, None, a) != side(Kind::Fold, None, b)
        && lambda_part(a).max(lambda_part(b)) > VERTICAL;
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
        let want = side(kind, element, a);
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
