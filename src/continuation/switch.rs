//! Branch switching at a period doubling (`--switch`): the period-2N branch that a
//! period-N branch sheds where a Floquet multiplier passes through -1, and, recursively,
//! the branches those shed (a cascade).
//!
//! At a located period doubling `(x*, lambda*)` the period-N monodromy `Phi_N` has the
//! multiplier -1 with eigenvector `v` (the null vector of `Phi_N + I`, from the SVD in
//! scaled coordinates). For the period-2N shooting problem `x*` is a branch point: the
//! period-N branch passes through it and the period-2N branch leaves it along `v` with
//! the parameter fixed to first order (a pitchfork of the doubled map). The first
//! point of the new branch is the pseudo-arclength corrector of the period-2N family
//! from `x* + h v` on the hyperplane normal to `(v, 0)` made orthogonal to the period-N
//! branch's tangent (so that the corrector cannot fall back onto the period-N branch),
//! `h` a small multiple of the state's scale, both signs tried. The new branch is then
//! followed in both directions: one direction returns to the period-N branch at once
//! (the two halves of the orbit, `x0` and its state N periods later, become equal, or
//! trade places: the other sign of `v` is the same orbit shifted by N periods), and the
//! branch begins there, at the period doubling itself; the other runs until the
//! parameter leaves the range, the corrector fails, or it returns to the period-N branch
//! at another period doubling (which is then not switched at again).

use std::cell::RefCell;

use nalgebra::{DMatrix, DVector};

use super::arclength::{correct, ContinueError, Family, Point, Scales, Setting};
use super::bifurcation::Kind;
use super::floquet::{is_stable, multipliers, unstable};
use super::{follow, Branch};

/// The family of `inner` whose orbits last `factor` of its periods.
pub(crate) struct Multiple<'a> {
    pub(crate) inner: &'a dyn Family,
    pub(crate) factor: usize,
}

impl Family for Multiple<'_> {
    fn at(&self, lambda: f64) -> Result<Setting, ContinueError> {
        let mut s = self.inner.at(lambda)?;
        s.steps *= self.factor;
        Ok(s)
    }
    fn describe(&self, lambda: f64) -> String {
        self.inner.describe(lambda)
    }
}

/// A branch switched onto at a period doubling.
pub(crate) struct Switched {
    /// Periods of the first branch's orbit per orbit of this one (2, 4, ...).
    pub(crate) multiple: usize,
    /// The branch it was switched from: 0 for the first branch, `k` for the `k`-th
    /// switched branch (in the order of the list).
    pub(crate) parent: usize,
    /// The index of the period doubling among the parent's bifurcations.
    pub(crate) bifurcation: usize,
    /// The branch (without points, and `stopped` saying why, when no period-2N orbit
    /// was found next to the period doubling).
    pub(crate) branch: Branch,
}

/// What `--switch` follows: the parameter range, the most points per direction and the
/// depth of the cascade (1: the period-2N branches of the first branch only).
#[derive(Debug, Clone, Copy)]
pub(crate) struct SwitchOptions {
    pub(crate) range: (f64, f64),
    pub(crate) max_points: usize,
    pub(crate) depth: usize,
}

/// Offsets along the eigenvector tried for the first point (scaled units: fractions of
/// the orbit's size).
const OFFSETS: [f64; 3] = [1e-3, 1e-2, 1e-4];

/// Scaled size below which the two halves of a doubled orbit are the same orbit.
const SAME_HALVES: f64 = 1e-7;

/// The state N periods after `p.x` minus `p.x`, scaled (zero on a period-N orbit).
fn halves(inner: &dyn Family, sc: &Scales, p: &Point) -> Option<DVector<f64>> {
    let s = inner.at(p.lambda).ok()?;
    let end = s.problem().advance(&p.x, 1).ok()?;
    Some(DVector::from_fn(p.x.len(), |i, _| {
        (end[i] - p.x[i]) / sc.x[i]
    }))
}

/// The eigenvector (scaled, unit length) of the period-N monodromy at `pd` for its
/// multiplier nearest -1.
fn flip_vector(inner: &dyn Family, sc: &Scales, pd: &Point) -> Result<DVector<f64>, ContinueError> {
    let setting = inner.at(pd.lambda)?;
    let run = setting
        .problem()
        .run(&pd.x)
        .map_err(|error| ContinueError::Dynamics {
            at: inner.describe(pd.lambda),
            error,
        })?;
    let n2 = pd.x.len();
    let a = DMatrix::from_fn(n2, n2, |i, j| {
        let id = if i == j { 1.0 } else { 0.0 };
        (run.monodromy[(i, j)] + id) * sc.x[j] / sc.x[i]
    });
    let svd = a.svd(false, true);
    let smallest = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map(|(k, _)| k);
    match (svd.v_t, smallest) {
        (Some(vt), Some(k)) => Ok(vt.row(k).transpose().normalize()),
        _ => Err(ContinueError::Numerical {
            at: inner.describe(pd.lambda),
            why: "the eigenvector of the multiplier -1 at the period doubling was not found (the SVD of the monodromy did not converge)".into(),
        }),
    }
}

/// The period doubling `pd` as a point of the period-2N branch: its state, the period-2N
/// multipliers (the squares of the period-N ones), `tangent` along the new branch.
fn doubling_point(
    doubled: &dyn Family,
    pd: &Point,
    tangent: DVector<f64>,
) -> Result<Point, ContinueError> {
    let at = || doubled.describe(pd.lambda);
    let run = doubled
        .at(pd.lambda)?
        .problem()
        .run(&pd.x)
        .map_err(|error| ContinueError::Dynamics { at: at(), error })?;
    let mu = multipliers(&run.monodromy).ok_or_else(|| ContinueError::Numerical {
        at: at(),
        why: "the eigenvalues of the period-2N monodromy did not converge".into(),
    })?;
    Ok(Point {
        lambda: pd.lambda,
        speed: pd.speed,
        x: pd.x.clone(),
        tangent,
        stable: is_stable(&mu),
        unstable: unstable(&mu),
        multipliers: mu,
        elements: run.elements,
        augmented_sign: pd.augmented_sign,
        newton_iterations: 0,
    })
}

/// Is `p` back on the period-N branch: its halves equal, or traded places since the
/// last point (`last`, updated when not)?
fn returned(inner: &dyn Family, sc: &Scales, last: &RefCell<DVector<f64>>, p: &Point) -> bool {
    let Some(d) = halves(inner, sc, p) else {
        return false;
    };
    let back = d.norm() < SAME_HALVES || d.dot(&last.borrow()) <= 0.0;
    if !back {
        *last.borrow_mut() = d;
    }
    back
}

/// The period-2N branch at the period doubling `pd` of a period-N branch (N = `m`
/// periods of `base`) with scales `sc`; beside it, when the branch returned to the
/// period-N branch away from `pd`, the parameter interval where it did.
fn switch_at(
    base: &dyn Family,
    m: usize,
    sc: &Scales,
    pd: &Point,
    opts: &SwitchOptions,
    on_point: &dyn Fn(&Point),
) -> Result<(Branch, Option<(f64, f64)>), ContinueError> {
    let inner = Multiple {
        inner: base,
        factor: m,
    };
    let doubled = Multiple {
        inner: base,
        factor: 2 * m,
    };
    let v = flip_vector(&inner, sc, pd)?;
    let n2 = pd.x.len();
    let t1 = &pd.tangent;
    let mut w = DVector::zeros(n2 + 1);
    w.rows_mut(0, n2).copy_from(&v);
    let tau = (&w - t1 * t1.dot(&w)).normalize();
    let z0 = sc.to_scaled(&pd.x, pd.lambda);
    let mut first = None;
    let mut last_error = None;
    'search: for h in OFFSETS {
        for sign in [1.0, -1.0] {
            let dir = &tau * sign;
            match correct(&doubled, sc, &(&z0 + &dir * h), &dir) {
                Ok(q) => {
                    // A corrector that found the period-N orbit again is no switch.
                    if let Some(d) = halves(&inner, sc, &q) {
                        if d.norm() > 0.5 * h {
                            first = Some((q, d, dir));
                            break 'search;
                        }
                    }
                }
                Err(e) => last_error = Some(e),
            }
        }
    }
    let Some((q, d0, dir)) = first else {
        return Err(last_error.unwrap_or_else(|| ContinueError::NoConvergence {
            at: base.describe(pd.lambda),
            why: format!(
                "no period-{} orbit was found next to the period doubling: the corrector returned to the period-{} orbit from both sides",
                2 * m,
                m
            ),
            residual: None,
        }));
    };
    // Backward first: towards the period doubling.
    let mut back_start = q.clone();
    back_start.tangent = -&back_start.tangent;
    let last = RefCell::new(d0.clone());
    let (back, back_end) = follow(
        &doubled,
        sc.clone(),
        back_start,
        opts.range,
        opts.max_points,
        &|p| returned(&inner, sc, &last, p),
        on_point,
    );
    let last = RefCell::new(d0);
    let (fwd, fwd_end) = follow(
        &doubled,
        sc.clone(),
        q,
        opts.range,
        opts.max_points,
        &|p| returned(&inner, sc, &last, p),
        on_point,
    );
    let mut points = Vec::new();
    if back_end.is_some() {
        points.push(doubling_point(&doubled, pd, dir)?);
    }
    points.extend(back.points.into_iter().skip(1).rev().map(|mut p| {
        p.tangent = -p.tangent;
        p
    }));
    let returned_at = match (fwd_end, fwd.points.last()) {
        (Some(b), Some(a)) => {
            // Near the period doubling both points lie on the same side of it (the
            // parameter is quadratic in the amplitude there): widen by their distance.
            let w = (b.lambda - a.lambda)
                .abs()
                .max(1e-3 * (opts.range.1 - opts.range.0).abs());
            Some((a.lambda.min(b.lambda) - w, a.lambda.max(b.lambda) + w))
        }
        _ => None,
    };
    points.extend(fwd.points);
    let mut bifurcations = back.bifurcations;
    bifurcations.extend(fwd.bifurcations);
    Ok((
        Branch {
            points,
            bifurcations,
            stopped: fwd.stopped.or(back.stopped),
            scales: sc.clone(),
        },
        returned_at,
    ))
}

/// The branches switched onto at every period doubling of `first` (a branch of `base`),
/// and at theirs down to `opts.depth` levels, in the order found (parents before their
/// children). A period doubling that a branch switched onto earlier returned to is not
/// switched at again (the same period-2N branch joins the two).
pub(crate) fn switch_all(
    base: &dyn Family,
    first: &Branch,
    opts: &SwitchOptions,
    on_point: &dyn Fn(&Point),
) -> Vec<Switched> {
    let mut out: Vec<Switched> = Vec::new();
    // (parent, its multiple, its depth), parents in the order of `out` (0 is `first`).
    let mut todo = vec![(0usize, 1usize, 1usize)];
    let mut covered: Vec<(usize, f64, f64)> = Vec::new();
    let mut k = 0;
    while k < todo.len() {
        let (parent, m, depth) = todo[k];
        k += 1;
        let branch = if parent == 0 {
            first
        } else {
            &out[parent - 1].branch
        };
        let doublings: Vec<(usize, Point)> = branch
            .bifurcations
            .iter()
            .enumerate()
            .filter(|(_, b)| b.kind == Kind::PeriodDoubling)
            .map(|(j, b)| (j, b.point.clone()))
            .collect();
        let sc = branch.scales.clone();
        let width = (opts.range.1 - opts.range.0).abs();
        for (j, pd) in doublings {
            let slack = 1e-9 * width;
            let joined = covered.iter().any(|&(p, lo, hi)| {
                p == parent && pd.lambda >= lo - slack && pd.lambda <= hi + slack
            });
            if joined {
                continue;
            }
            let branch = match switch_at(base, m, &sc, &pd, opts, on_point) {
                Ok((b, ret)) => {
                    if let Some((lo, hi)) = ret {
                        covered.push((parent, lo, hi));
                    }
                    b
                }
                Err(e) => Branch {
                    points: Vec::new(),
                    bifurcations: Vec::new(),
                    stopped: Some(e),
                    scales: sc.clone(),
                },
            };
            let has_points = !branch.points.is_empty();
            out.push(Switched {
                multiple: 2 * m,
                parent,
                bifurcation: j,
                branch,
            });
            if depth < opts.depth && has_points {
                todo.push((out.len(), 2 * m, depth + 1));
            }
        }
    }
    out
}

#[cfg(test)]
mod tests;
