//! Levenberg-Marquardt within bounds on a least-squares problem in unknowns `u`, and the
//! tests that end it. [`super::solver::Problem::fit`] runs it in `u = log(param)`; it is
//! its own function so that its stopping rules can be tested on problems with known
//! answers (`tests` below).
//!
//! **Stopping.** A run converges when
//! - the residuals vanish (cost below [`ZERO_COST`]);
//! - or an accepted step lowers the cost by less than [`COST_DECREASE`] of it and the
//!   linearised model predicted less than that too (MINPACK's `ftol` test, Moré, "The
//!   Levenberg-Marquardt algorithm: implementation and theory", 1978): a run that creeps
//!   along a flat valley, where each step gains digits beyond the ninth, stops there
//!   instead of at the iteration limit;
//! - or an accepted step moves no unknown by more than [`STEP`] (its `xtol` test);
//! - or no step within the bounds lowers the cost (a constrained minimum).
//!
//! With a linear rate of convergence `rho` (a problem with large residuals converges so),
//! stopping on a decrease below `COST_DECREASE c` leaves the cost within
//! `COST_DECREASE c / (1 - rho^2)` of its minimum.

use crate::diagnostics::Diagnostic;
use faer::Mat;

/// Below this cost (half the weighted sum of squares) the residuals count as zero.
pub(crate) const ZERO_COST: f64 = 1e-30;
/// The relative decrease of the cost, achieved and predicted, below which a step ends
/// the run.
pub(crate) const COST_DECREASE: f64 = 1e-9;
/// The largest change of an unknown (in log(param): a relative change) below which a step
/// ends the run.
pub(crate) const STEP: f64 = 1e-11;

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Stop {
    /// The residuals vanished.
    ZeroResidual,
    /// The cost decreased by less than [`COST_DECREASE`] of it (and was predicted to).
    CostDecrease,
    /// The step moved no unknown by more than [`STEP`].
    Step,
    /// No step within the bounds lowers the cost.
    NoDescent,
    /// The iteration limit came first.
    Limit,
}

impl Stop {
    /// Whether the run converged.
    pub(crate) fn converged(self) -> bool {
        self != Stop::Limit
    }

    /// What `gear fit` prints after "converged" / "NOT converged".
    pub(crate) fn reason(self) -> String {
        match self {
            Stop::ZeroResidual => "residuals zero".to_string(),
            Stop::CostDecrease => format!("cost decrease below {COST_DECREASE:e} of the cost"),
            Stop::Step => format!("step below {STEP:e} in every log param"),
            Stop::NoDescent => "no step within the bounds lowers the cost".to_string(),
            Stop::Limit => "iteration limit".to_string(),
        }
    }
}

/// The problem: its points (what an evaluation at `u` gives), their residuals and the
/// Jacobian of the residuals in `u`.
pub(crate) trait LeastSquares {
    /// What an evaluation gives (values, mode pairs, ...).
    type Point: Clone;
    /// Evaluates at `u`; an error makes the step shorter (the trial is outside where the
    /// model can be evaluated).
    fn evaluate(&self, u: &[f64]) -> Result<Self::Point, Diagnostic>;
    /// The residuals at a point.
    fn residuals(&self, at: &Self::Point) -> Vec<f64>;
    /// `d residual_i / d u_j` at `u` (evaluated as `at`).
    fn jacobian(&self, u: &[f64], at: &Self::Point) -> Result<Mat<f64>, Diagnostic>;
    /// Called when the step from `from` to `to` is accepted in iteration `iteration`.
    fn accepted(&self, _iteration: usize, _from: &Self::Point, _to: &Self::Point) {}
}

/// A run's end.
pub(crate) struct Outcome<P> {
    pub u: Vec<f64>,
    pub at: P,
    /// Half the sum of squared residuals at the start and at the end.
    pub cost_before: f64,
    pub cost: f64,
    pub iterations: usize,
    pub stop: Stop,
}

/// The tests a run stops on (the constants above, or others in tests).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Tolerances {
    pub cost_decrease: f64,
    pub step: f64,
}

impl Default for Tolerances {
    fn default() -> Self {
        Tolerances {
            cost_decrease: COST_DECREASE,
            step: STEP,
        }
    }
}

fn half_sum_of_squares(r: &[f64]) -> f64 {
    0.5 * r.iter().map(|x| x * x).sum::<f64>()
}

/// Levenberg-Marquardt with Marquardt's diagonal scaling from `u0` (evaluated as `at0`),
/// each step clamped into `[lo, hi]`, at most `limit` iterations; `progress(done, limit)`
/// after each.
pub(crate) fn minimise<L: LeastSquares>(
    problem: &L,
    (u0, at0): (Vec<f64>, L::Point),
    (lo, hi): (&[f64], &[f64]),
    limit: usize,
    tol: Tolerances,
    progress: &dyn Fn(usize, usize),
) -> Result<Outcome<L::Point>, Diagnostic> {
    let (mut u, mut at) = (u0, at0);
    let mut c = half_sum_of_squares(&problem.residuals(&at));
    let cost_before = c;
    let (mut mu, mut stop, mut iterations) = (None::<f64>, None, 0);
    if c < ZERO_COST {
        stop = Some(Stop::ZeroResidual);
    }
    while iterations < limit && stop.is_none() {
        iterations += 1;
        let jr = problem.jacobian(&u, &at)?;
        let r = problem.residuals(&at);
        let (jtj, jtr) = normal_equations(&jr, &r);
        let diag_max = (0..jtj.nrows()).map(|i| jtj[(i, i)]).fold(0.0, f64::max);
        let mut damping = mu.unwrap_or(1e-3 * diag_max.max(1e-300));
        let mut accepted = false;
        for _ in 0..30 {
            let a = Mat::from_fn(jtj.nrows(), jtj.ncols(), |i, j| {
                jtj[(i, j)]
                    + if i == j {
                        damping * jtj[(i, i)].max(1e-12 * diag_max).max(1e-300)
                    } else {
                        0.0
                    }
            });
            let Some(step) = solve_dense(&a, &jtr.iter().map(|g| -g).collect::<Vec<_>>()) else {
                damping *= 4.0;
                continue;
            };
            let trial: Vec<f64> = (0..u.len())
                .map(|j| (u[j] + step[j]).clamp(lo[j], hi[j]))
                .collect();
            let moved = (0..u.len())
                .map(|j| (trial[j] - u[j]).abs())
                .fold(0.0, f64::max);
            let e = match problem.evaluate(&trial) {
                Ok(e) => e,
                Err(_) => {
                    damping *= 4.0;
                    continue;
                }
            };
            let ct = half_sum_of_squares(&problem.residuals(&e));
            if ct <= c {
                problem.accepted(iterations, &at, &e);
                let taken: Vec<f64> = (0..u.len()).map(|j| trial[j] - u[j]).collect();
                let predicted = predicted_decrease(&jtj, &jtr, &taken);
                stop = if ct < ZERO_COST {
                    Some(Stop::ZeroResidual)
                } else if c - ct <= tol.cost_decrease * c && predicted <= tol.cost_decrease * c {
                    Some(Stop::CostDecrease)
                } else if moved < tol.step {
                    Some(Stop::Step)
                } else {
                    None
                };
                (u, at, c) = (trial, e, ct);
                damping /= 3.0;
                accepted = true;
                break;
            }
            if moved < 1e-13 {
                break;
            }
            damping *= 4.0;
        }
        mu = Some(damping);
        progress(iterations, limit);
        if !accepted {
            stop = Some(Stop::NoDescent);
        }
    }
    Ok(Outcome {
        u,
        at,
        cost_before,
        cost: c,
        iterations,
        stop: stop.unwrap_or(Stop::Limit),
    })
}

/// The decrease of the cost the linearised residuals predict for step `s`:
/// `-(J^T r).s - s^T J^T J s / 2`.
fn predicted_decrease(jtj: &Mat<f64>, jtr: &[f64], s: &[f64]) -> f64 {
    let n = s.len();
    let mut quad = 0.0;
    for a in 0..n {
        for b in 0..n {
            quad += s[a] * jtj[(a, b)] * s[b];
        }
    }
    -(0..n).map(|a| jtr[a] * s[a]).sum::<f64>() - 0.5 * quad
}

fn normal_equations(j: &Mat<f64>, r: &[f64]) -> (Mat<f64>, Vec<f64>) {
    let (m, n) = (j.nrows(), j.ncols());
    let jtj = Mat::from_fn(n, n, |a, b| (0..m).map(|i| j[(i, a)] * j[(i, b)]).sum());
    let jtr = (0..n)
        .map(|a| (0..m).map(|i| j[(i, a)] * r[i]).sum())
        .collect();
    (jtj, jtr)
}

/// `a x = b` by Gaussian elimination with partial pivoting (a few free params); `None`
/// when `a` is singular.
fn solve_dense(a: &Mat<f64>, b: &[f64]) -> Option<Vec<f64>> {
    let n = b.len();
    let mut m: Vec<Vec<f64>> = (0..n)
        .map(|i| (0..n).map(|j| a[(i, j)]).chain([b[i]]).collect())
        .collect();
    for c in 0..n {
        let p = (c..n).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))?;
        if m[p][c] == 0.0 || !m[p][c].is_finite() {
            return None;
        }
        m.swap(c, p);
        let (top, below) = m.split_at_mut(c + 1);
        let pivot = &top[c];
        for row in below {
            let f = row[c] / pivot[c];
            for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                *x -= f * p;
            }
        }
    }
    let mut x = vec![0.0; n];
    for r in (0..n).rev() {
        let s: f64 = (r + 1..n).map(|k| m[r][k] * x[k]).sum();
        x[r] = (m[r][n] - s) / m[r][r];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Dennis and Schnabel's large-residual problem (*Numerical Methods for Unconstrained
    /// Optimization and Nonlinear Equations*, 1983, example 10.2.5): `r1 = x + 1`,
    /// `r2 = lambda x^2 + x - 1`. Its minimum is at `x = 0` for every `lambda` (the
    /// gradient `(x + 1) + (lambda x^2 + x - 1)(2 lambda x + 1)` vanishes there), with
    /// `r = (1, -1)`, cost 1; Gauss-Newton converges to it linearly at the rate
    /// `|lambda|` (`x+ = lambda x + O(x^2)`): each step gains a fixed fraction of the
    /// remaining cost, a flat valley in one unknown.
    struct LargeResidual {
        lambda: f64,
    }

    impl LeastSquares for LargeResidual {
        type Point = f64;
        fn evaluate(&self, u: &[f64]) -> Result<f64, Diagnostic> {
            Ok(u[0])
        }
        fn residuals(&self, &x: &f64) -> Vec<f64> {
            vec![x + 1.0, self.lambda * x * x + x - 1.0]
        }
        fn jacobian(&self, _: &[f64], &x: &f64) -> Result<Mat<f64>, Diagnostic> {
            Ok(Mat::from_fn(2, 1, |i, _| {
                if i == 0 {
                    1.0
                } else {
                    2.0 * self.lambda * x + 1.0
                }
            }))
        }
    }

    fn run(lambda: f64, limit: usize, tol: Tolerances) -> Outcome<f64> {
        let p = LargeResidual { lambda };
        let (lo, hi) = ([-10.0], [10.0]);
        minimise(&p, (vec![1.0], 1.0), (&lo, &hi), limit, tol, &|_, _| {})
            .unwrap_or_else(|d| panic!("{d:?}"))
    }

    #[test]
    fn a_creeping_run_stops_on_the_cost_decrease_with_the_minimum_to_its_tolerance() {
        let lambda = 0.8;
        // The old rule (a decrease below 1e-15 of the cost, or a step below 1e-11) runs
        // this problem to a limit of 60 iterations.
        let old = Tolerances {
            cost_decrease: 1e-15,
            step: STEP,
        };
        let o = run(lambda, 60, old);
        assert_eq!(o.stop, Stop::Limit);
        assert_eq!(o.iterations, 60);
        let new = run(lambda, 60, Tolerances::default());
        assert_eq!(
            new.stop,
            Stop::CostDecrease,
            "{} iterations",
            new.iterations
        );
        assert!(new.iterations < 60, "{}", new.iterations);
        // The cost at the minimum is 1 (r = (1, -1)); a decrease below COST_DECREASE of
        // the cost at rate rho = lambda leaves it within COST_DECREASE / (1 - rho^2).
        let bound = COST_DECREASE / (1.0 - lambda * lambda);
        assert!(new.cost - 1.0 <= bound, "{} > {}", new.cost - 1.0, bound);
        assert!(new.cost >= 1.0);
        // The unknown: cost - 1 = (1 - lambda) x^2 + O(x^3) near 0.
        let x_bound = (bound / (1.0 - lambda)).sqrt();
        assert!(new.u[0].abs() <= 1.01 * x_bound, "{} > {x_bound}", new.u[0]);
        // Given iterations enough, the old rule ends at the same answer to that tolerance.
        let long = run(lambda, 400, old);
        assert!(long.stop.converged());
        assert!((new.cost - long.cost).abs() <= bound);
    }

    #[test]
    fn a_linear_problem_with_residuals_converges_to_its_minimum() {
        // lambda = 0: r = (x + 1, x - 1), linear, minimum x = 0 with cost 1, which the
        // damped steps approach geometrically as the damping falls.
        let o = run(0.0, 50, Tolerances::default());
        assert!(o.stop.converged());
        assert!(o.u[0].abs() < 1e-9, "{}", o.u[0]);
        assert!((o.cost - 1.0).abs() < 1e-15);
    }
}
