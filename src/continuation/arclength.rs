//! Pseudo-arclength continuation of periodic orbits (Keller): the unknowns are the start
//! state and the parameter, `z = (x0, lambda)`, scaled to `z^ = (x0 / s, lambda / s_l)`
//! (a displacement scale `s` for `q`, `s 2 pi / T` for `v`, the parameter range for
//! `lambda`). From a point with unit tangent `tau` the predictor is `z^ + ds tau`, the
//! corrector Newton's method on
//!
//! ```text
//! G(x0, lambda) = phi_T(x0; lambda) - x0 = 0,   tau . (z^ - z^_pred) = 0,
//! ```
//!
//! with the Jacobian `[[Phi - I, G_lambda], [tau^T]]` (the monodromy `Phi` from the
//! tangent steps, `G_lambda` by central differences in the parameter). The tangent at a
//! new point is the null vector of `[Phi - I, G_lambda]`, oriented along the previous
//! one, so the branch turns through folds. The step grows after quick corrections and is
//! halved after a failed one or a sharp turn of the tangent.

use nalgebra::{Complex, DMatrix, DVector};

pub(crate) use super::error::ContinueError;
use super::floquet::{is_stable, multipliers, unstable, Unstable};
use super::shooting::{scaled_norm, ElementStats, PeriodProblem, Scheme, MAX_ITERATIONS};
use crate::dynamics::{DynamicsError, SecondOrderSystem};

/// The system at one parameter value.
pub(crate) struct Setting {
    pub(crate) system: SecondOrderSystem,
    pub(crate) scheme: Scheme,
    pub(crate) step: f64,
    pub(crate) steps: usize,
    /// The reference speed (rad/s) at this value.
    pub(crate) speed: f64,
    /// The free rigid-body motions taken out of the unknowns.
    pub(crate) reduction: Option<super::shooting::Reduction>,
}

impl Setting {
    pub(crate) fn problem(&self) -> PeriodProblem<'_> {
        PeriodProblem {
            system: &self.system,
            scheme: self.scheme,
            step: self.step,
            steps: self.steps,
            reduction: self.reduction.as_ref(),
            start_time: 0.0,
        }
    }
}

/// A one-parameter family of periodic problems.
pub(crate) trait Family: Sync {
    fn at(&self, lambda: f64) -> Result<Setting, ContinueError>;
    /// The parameter value `lambda` in the user's words (`1764.2 rpm`), for errors.
    fn describe(&self, lambda: f64) -> String {
        format!("{lambda}")
    }
}

/// A time-integration error at `lambda`.
fn dynamics_at(family: &dyn Family, lambda: f64) -> impl Fn(DynamicsError) -> ContinueError + '_ {
    move |error| ContinueError::Dynamics {
        at: family.describe(lambda),
        error,
    }
}

/// A linear-algebra failure at `lambda`.
fn numerical_at(family: &dyn Family, lambda: f64, why: &str) -> ContinueError {
    ContinueError::Numerical {
        at: family.describe(lambda),
        why: why.to_string(),
    }
}

/// One point of a branch.
#[derive(Debug, Clone)]
pub(crate) struct Point {
    pub(crate) lambda: f64,
    pub(crate) speed: f64,
    pub(crate) x: DVector<f64>,
    /// Unit tangent in scaled coordinates (`2n + 1` entries, the parameter last).
    pub(crate) tangent: DVector<f64>,
    pub(crate) multipliers: Vec<Complex<f64>>,
    pub(crate) elements: Vec<ElementStats>,
    pub(crate) stable: bool,
    pub(crate) unstable: Unstable,
    /// Sign of `det [[Phi - I, G_lambda], [tau^T]]` (changes at a branch point).
    pub(crate) augmented_sign: f64,
    pub(crate) newton_iterations: usize,
}

/// The scales of the unknowns.
#[derive(Debug, Clone)]
pub(crate) struct Scales {
    pub(crate) x: DVector<f64>,
    pub(crate) lambda: f64,
}

impl Scales {
    pub(crate) fn of(x: &DVector<f64>, period: f64, range: f64, floor: f64) -> Scales {
        let n = x.len() / 2;
        let sq = scaled_norm(x, period).max(floor).max(f64::MIN_POSITIVE);
        let sv = sq * std::f64::consts::TAU / period;
        Scales {
            x: DVector::from_fn(2 * n, |i, _| if i < n { sq } else { sv }),
            lambda: range.abs().max(f64::MIN_POSITIVE),
        }
    }
    pub(crate) fn to_scaled(&self, x: &DVector<f64>, lambda: f64) -> DVector<f64> {
        let n2 = x.len();
        DVector::from_fn(n2 + 1, |i, _| {
            if i < n2 {
                x[i] / self.x[i]
            } else {
                lambda / self.lambda
            }
        })
    }
    fn unscaled(&self, z: &DVector<f64>) -> (DVector<f64>, f64) {
        let n2 = z.len() - 1;
        (
            DVector::from_fn(n2, |i, _| z[i] * self.x[i]),
            z[n2] * self.lambda,
        )
    }
}

/// The residual, Jacobian and orbit data at one `(x, lambda)`.
struct Evaluation {
    residual: DVector<f64>,
    /// `[D^-1 (Phi - I) D, D^-1 G_lambda s_l]`, `2n x (2n + 1)`.
    jacobian: DMatrix<f64>,
    monodromy: DMatrix<f64>,
    elements: Vec<ElementStats>,
    speed: f64,
    period: f64,
}

fn evaluate(
    family: &dyn Family,
    sc: &Scales,
    x: &DVector<f64>,
    lambda: f64,
) -> Result<Evaluation, ContinueError> {
    let err = dynamics_at(family, lambda);
    let setting = family.at(lambda)?;
    let p = setting.problem();
    let run = p.run(x).map_err(&err)?;
    let d = 1e-6 * sc.lambda;
    let plus = family.at(lambda + d)?;
    let minus = family.at(lambda - d)?;
    let ep = plus.problem().advance(x, 1).map_err(&err)?;
    let em = minus.problem().advance(x, 1).map_err(&err)?;
    let g_lambda = (ep - em) / (2.0 * d);
    let n2 = x.len();
    let mut jacobian = DMatrix::zeros(n2, n2 + 1);
    for i in 0..n2 {
        for j in 0..n2 {
            let id = if i == j { 1.0 } else { 0.0 };
            jacobian[(i, j)] = (run.monodromy[(i, j)] - id) * sc.x[j] / sc.x[i];
        }
        jacobian[(i, n2)] = g_lambda[i] * sc.lambda / sc.x[i];
    }
    let residual = DVector::from_fn(n2, |i, _| (run.end[i] - x[i]) / sc.x[i]);
    Ok(Evaluation {
        residual,
        jacobian,
        monodromy: run.monodromy,
        elements: run.elements,
        speed: setting.speed,
        period: p.period(),
    })
}

/// `[J; tau^T]`.
fn augmented(j: &DMatrix<f64>, tau: &DVector<f64>) -> DMatrix<f64> {
    let (r, c) = j.shape();
    let mut a = DMatrix::zeros(r + 1, c);
    a.rows_mut(0, r).copy_from(j);
    a.row_mut(r).copy_from(&tau.transpose());
    a
}

/// Residual size at which a corrected point is accepted (scaled units).
const TOLERANCE: f64 = 1e-10;

/// Newton's method from the scaled predictor `z_pred` on the hyperplane through it
/// normal to `tau`; the point with its tangent (oriented along `tau`).
pub(crate) fn correct(
    family: &dyn Family,
    sc: &Scales,
    z_pred: &DVector<f64>,
    tau: &DVector<f64>,
) -> Result<Point, ContinueError> {
    let mut z = z_pred.clone();
    let n2 = z.len() - 1;
    let mut last = (f64::NAN, z_pred[n2] * sc.lambda);
    for it in 0..MAX_ITERATIONS.min(12) {
        let (x, lambda) = sc.unscaled(&z);
        let ev = evaluate(family, sc, &x, lambda)?;
        let h = tau.dot(&(&z - z_pred));
        let size = ev.residual.amax().max(h.abs());
        let a = augmented(&ev.jacobian, tau);
        let bound = TOLERANCE * (1.0 + z.rows(0, n2).amax());
        if size <= bound {
            return point_of(family, ev, a, x, lambda, tau, it);
        }
        last = (size / bound * TOLERANCE, lambda);
        let mut rhs = DVector::zeros(n2 + 1);
        rhs.rows_mut(0, n2).copy_from(&(-&ev.residual));
        rhs[n2] = -h;
        let dz = a
            .lu()
            .solve(&rhs)
            .ok_or_else(|| numerical_at(family, lambda, "the continuation Jacobian is singular"))?;
        if !dz.iter().all(|v| v.is_finite()) {
            return Err(ContinueError::NoConvergence {
                at: family.describe(lambda),
                why: "the corrector's Newton step is not finite (it diverged)".into(),
                residual: None,
            });
        }
        z += dz;
    }
    Err(ContinueError::NoConvergence {
        at: family.describe(last.1),
        why: "the corrector's Newton method did not converge in 12 iterations; the branch may end or turn too sharply".into(),
        residual: Some(last.0),
    })
}

fn point_of(
    family: &dyn Family,
    ev: Evaluation,
    a: DMatrix<f64>,
    x: DVector<f64>,
    lambda: f64,
    tau: &DVector<f64>,
    iterations: usize,
) -> Result<Point, ContinueError> {
    let n1 = a.nrows();
    let mut e = DVector::zeros(n1);
    e[n1 - 1] = 1.0;
    let lu = a.lu();
    let augmented_sign = lu.determinant().signum();
    let t = lu.solve(&e).ok_or_else(|| {
        numerical_at(
            family,
            lambda,
            "the branch tangent is undefined (singular Jacobian)",
        )
    })?;
    let mut t = t.normalize();
    if t.dot(tau) < 0.0 {
        t = -t;
    }
    let mu = multipliers(&ev.monodromy).ok_or_else(|| {
        numerical_at(
            family,
            lambda,
            "the eigenvalues of the monodromy matrix (the Floquet multipliers) did not converge",
        )
    })?;
    let _ = ev.period;
    Ok(Point {
        lambda,
        speed: ev.speed,
        x,
        tangent: t,
        stable: is_stable(&mu),
        unstable: unstable(&mu),
        multipliers: mu,
        elements: ev.elements,
        augmented_sign,
        newton_iterations: iterations,
    })
}

/// Settings of one continuation run.
#[derive(Debug, Clone)]
pub(crate) struct ArcOptions {
    pub(crate) from: f64,
    pub(crate) to: f64,
    pub(crate) start: f64,
    pub(crate) max_points: usize,
    /// Periods integrated from the guess before Newton's method.
    pub(crate) settle_periods: usize,
}

/// The first point: the orbit at `start`, from `guess` integrated `settle` periods, by
/// Newton at fixed parameter (the hyperplane `lambda = start`).
pub(crate) fn first_point(
    family: &dyn Family,
    opts: &ArcOptions,
    guess: &DVector<f64>,
    floor: f64,
) -> Result<(Point, Scales), ContinueError> {
    let setting = family.at(opts.start)?;
    let p = setting.problem();
    let x = p
        .advance(guess, opts.settle_periods.max(1))
        .map_err(dynamics_at(family, opts.start))?;
    let n2 = x.len();
    let mut tau = DVector::zeros(n2 + 1);
    tau[n2] = if opts.to >= opts.from { 1.0 } else { -1.0 };
    // Newton at fixed parameter first (plain shooting), then the point with its tangent.
    let orbit = super::shooting::shoot(&p, &x)
        .map_err(|e| ContinueError::shooting(&family.describe(opts.start), e))?;
    // The unknowns are scaled by the size of the orbit's end state.
    let sc = Scales::of(&orbit.run.end, p.period(), opts.to - opts.from, floor);
    let z = sc.to_scaled(&orbit.start, opts.start);
    let pt = correct(family, &sc, &z, &tau)?;
    Ok((pt, sc))
}

/// The step control of the arclength.
const DS_START: f64 = 0.01;
const DS_MAX: f64 = 0.05;
const DS_MIN: f64 = 1e-6;
/// Smallest cosine between successive tangents accepted without halving the step.
const TURN_COS: f64 = 0.95;

/// The next point after `p` along its tangent, with the step `ds` adapted (in place).
pub(crate) fn next_point(
    family: &dyn Family,
    sc: &Scales,
    p: &Point,
    ds: &mut f64,
) -> Result<Point, ContinueError> {
    let z0 = sc.to_scaled(&p.x, p.lambda);
    loop {
        let pred = &z0 + &p.tangent * *ds;
        match correct(family, sc, &pred, &p.tangent) {
            Ok(q) if q.tangent.dot(&p.tangent) >= TURN_COS || *ds <= 64.0 * DS_MIN => {
                if q.newton_iterations <= 3 {
                    *ds = (*ds * 1.5).min(DS_MAX);
                } else if q.newton_iterations > 6 {
                    *ds = (*ds * 0.5).max(DS_MIN);
                }
                return Ok(q);
            }
            Ok(_) | Err(_) if *ds > DS_MIN => *ds *= 0.5,
            Ok(q) => return Ok(q),
            Err(e) => {
                return Err(ContinueError::StepTooSmall {
                    at: family.describe(p.lambda),
                    min: DS_MIN,
                    cause: Box::new(e),
                })
            }
        }
    }
}

/// The point at scaled arclength `s` from `p` along its tangent (for bisection).
pub(crate) fn point_at(
    family: &dyn Family,
    sc: &Scales,
    p: &Point,
    s: f64,
) -> Result<Point, ContinueError> {
    let z0 = sc.to_scaled(&p.x, p.lambda);
    correct(family, sc, &(&z0 + &p.tangent * s), &p.tangent)
}

/// The scaled arclength from `a` to `b` along `a`'s tangent.
pub(crate) fn distance_along(sc: &Scales, a: &Point, b: &Point) -> f64 {
    let za = sc.to_scaled(&a.x, a.lambda);
    let zb = sc.to_scaled(&b.x, b.lambda);
    a.tangent.dot(&(zb - za))
}

pub(crate) const START_STEP: f64 = DS_START;

/// The point of the branch at `lambda = bound`, between `a` and `b` (which lie on either
/// side of it): Newton on the hyperplane `lambda = bound` from the interpolated state.
pub(crate) fn point_on(
    family: &dyn Family,
    sc: &Scales,
    a: &Point,
    b: &Point,
    bound: f64,
) -> Result<Point, ContinueError> {
    let s = (bound - a.lambda) / (b.lambda - a.lambda);
    let x = &a.x + (&b.x - &a.x) * s;
    let z = sc.to_scaled(&x, bound);
    let n = z.len();
    let mut e = DVector::zeros(n);
    e[n - 1] = if b.lambda >= a.lambda { 1.0 } else { -1.0 };
    let mut p = correct(family, sc, &z, &e)?;
    // The tangent of the branch, oriented as `b`'s.
    if p.tangent.dot(&b.tangent) < 0.0 {
        p.tangent = -p.tangent;
    }
    Ok(p)
}
