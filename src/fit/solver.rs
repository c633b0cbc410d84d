//! The fit itself: the targets' values of a model at trial params, their derivatives in
//! log(param) (analytic for natural frequencies, central differences for the static
//! solve), Levenberg-Marquardt within the bounds, and what the Jacobian says about
//! identifiability (singular values, null combinations, parameter correlations).

use super::spec::{FitSpec, Quantity, Target};
use crate::assemble::System;
use crate::check::Override;
use crate::diagnostics::{codes, Diagnostic};
use crate::pipeline::Compiled;
use crate::solve::static_::static_solve;
use crate::solve::{describe, kinetic_shares, undamped, Undamped};
use faer::{c64, Mat};
use std::f64::consts::PI;

/// Step of the central differences in log(param): the matrices of a param that enters
/// linearly are differenced exactly up to `h^2 / 6` (2e-9 relative).
const LOG_STEP: f64 = 1e-4;
/// Below this fraction of the largest singular value a direction counts as not identified.
pub(crate) const UNIDENTIFIED: f64 = 1e-6;

/// The targets' values at one set of params.
#[derive(Debug, Clone)]
pub(crate) struct Evaluation {
    pub values: Vec<f64>,
    /// For each frequency target, the index (among all undamped modes, ascending) of the
    /// model's mode it is paired with.
    pub pairs: Vec<Option<usize>>,
    /// The paired mode's kinetic-energy description.
    pub descriptions: Vec<String>,
}

/// A model family along the free params, and the targets.
pub(crate) struct Problem<'a> {
    pub compiled: &'a Compiled,
    pub spec: &'a FitSpec,
}

/// What one trial model gives: its system, undamped modes and static solve when targets
/// need them.
struct Trial {
    sys: System,
    modes: Option<Undamped>,
    statics: Option<crate::solve::static_::StaticResult>,
}

fn trial_failed(message: String, span: crate::syntax::ast::Span) -> Diagnostic {
    Diagnostic::error(codes::FIT_TRIAL_FAILED, message)
        .primary(span, "in this fit")
        .help("narrow the bounds of the free params to values where the model is physical")
}

impl Problem<'_> {
    fn params_text(&self, p: &[f64]) -> String {
        self.spec
            .free
            .iter()
            .zip(p)
            .map(|(f, v)| format!("{} = {}", f.name, crate::render::quantity(*v, f.dim)))
            .collect::<Vec<_>>()
            .join(", ")
    }

    fn trial(&self, p: &[f64]) -> Result<Trial, Diagnostic> {
        let overrides: Vec<Override> = self
            .spec
            .free
            .iter()
            .zip(p)
            .map(|(f, v)| Override::si(&f.name, *v, f.dim))
            .collect();
        let span = self.spec.name_span;
        let (sys, _) = self.compiled.with_overrides(&overrides).map_err(|d| {
            let first = d
                .iter()
                .find(|d| d.is_error())
                .map_or(String::new(), |d| format!(": {}", d.message));
            trial_failed(
                format!(
                    "the model does not compile at {}{first}",
                    self.params_text(p)
                ),
                span,
            )
        })?;
        let needs = |f: fn(&Quantity) -> bool| self.spec.targets.iter().any(|t| f(&t.quantity));
        let modes = if needs(|q| matches!(q, Quantity::Frequency { .. })) {
            Some(undamped(&sys).map_err(|e| {
                trial_failed(
                    format!("no undamped modes at {}: {}", self.params_text(p), e),
                    span,
                )
            })?)
        } else {
            None
        };
        let statics = if needs(|q| !matches!(q, Quantity::Frequency { .. })) {
            Some(static_solve(&sys).map_err(|e| {
                trial_failed(
                    format!("no static solution at {}: {}", self.params_text(p), e),
                    span,
                )
            })?)
        } else {
            None
        };
        Ok(Trial {
            sys,
            modes,
            statics,
        })
    }

    /// Pair every frequency target with a flexible mode: by its words when it has a
    /// `describe` (the lowest mode not already taken whose description contains every
    /// word), else by order.
    fn pair(&self, t: &Trial) -> Result<(Vec<Option<usize>>, Vec<String>), Diagnostic> {
        let n = self.spec.targets.len();
        let (mut pairs, mut descriptions) = (vec![None; n], vec![String::new(); n]);
        let Some(modes) = &t.modes else {
            return Ok((pairs, descriptions));
        };
        let flexible: Vec<usize> = (0..modes.omega2.len())
            .filter(|&i| modes.omega2[i] >= modes.rigid_threshold)
            .collect();
        let mut described: Vec<Option<String>> = vec![None; modes.omega2.len()];
        let mut describe_mode = |i: usize| -> String {
            described[i]
                .get_or_insert_with(|| {
                    let v: Vec<c64> = (0..t.sys.n())
                        .map(|r| c64::new(modes.shapes[(r, i)], 0.0))
                        .collect();
                    describe(&kinetic_shares(&t.sys, &v))
                })
                .clone()
        };
        let mut taken = vec![false; modes.omega2.len()];
        for (k, target) in self.spec.targets.iter().enumerate() {
            let Quantity::Frequency { order, describe } = &target.quantity else {
                continue;
            };
            let found = match describe {
                None => flexible.get(order - 1).copied(),
                Some(words) => flexible.iter().copied().find(|&i| {
                    !taken[i] && {
                        let d = describe_mode(i);
                        words.split_whitespace().all(|w| d.contains(w))
                    }
                }),
            };
            let Some(i) = found else {
                let why = match describe {
                    None => format!("the model has {} flexible modes", flexible.len()),
                    Some(w) => format!("no flexible mode left whose description contains \"{w}\""),
                };
                return Err(Diagnostic::error(
                    codes::FIT_UNPAIRED,
                    format!("target {} pairs with no mode: {why}", target.label()),
                )
                .primary(target.span, "this target")
                .help("give a `mode` order within the model's modes, or other `describe` words (see `gear modes --undamped`)"));
            };
            if describe.is_some() {
                taken[i] = true;
            }
            pairs[k] = Some(i);
            descriptions[k] = describe_mode(i);
        }
        Ok((pairs, descriptions))
    }

    fn values(&self, t: &Trial, pairs: &[Option<usize>]) -> Vec<f64> {
        self.spec
            .targets
            .iter()
            .zip(pairs)
            .map(|(target, pair)| target_value(target, t, *pair))
            .collect()
    }

    /// The targets' values at `p`, with their mode pairs.
    pub fn evaluate(&self, p: &[f64]) -> Result<Evaluation, Diagnostic> {
        let t = self.trial(p)?;
        let (pairs, descriptions) = self.pair(&t)?;
        Ok(Evaluation {
            values: self.values(&t, &pairs),
            pairs,
            descriptions,
        })
    }

    /// `d value_i / d log(p_j)` at `p` with the pairs of `at`: for a frequency
    /// `d lambda = phi^T (dK - lambda dM) phi` with the M-normalised undamped shape and
    /// `dK`, `dM` differenced between the models at `p_j e^(+-h)`; for a static value the
    /// central difference of the two static solves.
    pub fn jacobian(&self, p: &[f64], at: &Evaluation) -> Result<Mat<f64>, Diagnostic> {
        let (m, n) = (self.spec.targets.len(), p.len());
        let base = self.trial(p)?;
        let mut jac = Mat::zeros(m, n);
        for j in 0..n {
            let shifted = |s: f64| {
                let mut q = p.to_vec();
                q[j] *= (s * LOG_STEP).exp();
                self.trial(&q)
            };
            let (plus, minus) = (shifted(1.0)?, shifted(-1.0)?);
            for (i, target) in self.spec.targets.iter().enumerate() {
                jac[(i, j)] = match (&target.quantity, at.pairs[i], &base.modes) {
                    (Quantity::Frequency { .. }, Some(k), Some(modes)) => {
                        frequency_derivative(modes, k, &base.sys, &plus.sys, &minus.sys)
                    }
                    _ => {
                        (target_value(target, &plus, at.pairs[i])
                            - target_value(target, &minus, at.pairs[i]))
                            / (2.0 * LOG_STEP)
                    }
                };
            }
        }
        Ok(jac)
    }
}

fn target_value(target: &Target, t: &Trial, pair: Option<usize>) -> f64 {
    let mesh_force = |mesh: &str| {
        t.statics
            .as_ref()
            .and_then(|s| s.meshes.iter().find(|f| f.name == mesh))
    };
    match &target.quantity {
        Quantity::Frequency { .. } => match (pair, &t.modes) {
            (Some(k), Some(modes)) => modes.omega2[k].max(0.0).sqrt() / (2.0 * PI),
            _ => f64::NAN,
        },
        Quantity::MeshForce { mesh } => mesh_force(mesh).map_or(f64::NAN, |f| f.normal_force_n),
        Quantity::LoadShare { mesh } => mesh_force(mesh).map_or(f64::NAN, |f| f.load_share),
    }
}

/// `d f / d log p` of mode `k` (Hz): `d lambda = phi^T (dK - lambda dM) phi` with
/// `dK = (K+ - K-) / 2h`, `dM` likewise, and `f = sqrt(lambda) / 2 pi`.
fn frequency_derivative(
    modes: &Undamped,
    k: usize,
    base: &System,
    plus: &System,
    minus: &System,
) -> f64 {
    let lambda = modes.omega2[k];
    let n = base.n();
    if plus.n() != n || minus.n() != n || lambda <= 0.0 {
        return f64::NAN;
    }
    let phi = |r: usize| modes.shapes[(r, k)];
    let mut dlambda = 0.0;
    for c in 0..n {
        let pc = phi(c);
        if pc == 0.0 {
            continue;
        }
        let mut col = 0.0;
        for r in 0..n {
            let dk = plus.k[(r, c)] - minus.k[(r, c)];
            let dm = plus.m[(r, c)] - minus.m[(r, c)];
            col += phi(r) * (dk - lambda * dm);
        }
        dlambda += col * pc;
    }
    dlambda /= 2.0 * LOG_STEP;
    let f = lambda.sqrt() / (2.0 * PI);
    dlambda / (8.0 * PI * PI * f)
}

/// A mode pair that changed during the fit.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PairSwitch {
    pub iteration: usize,
    pub target: usize,
    /// Flexible-mode numbers (1-based), before and after.
    pub from: usize,
    pub to: usize,
}

/// The fit's outcome.
#[derive(Debug, Clone)]
pub(crate) struct Fitted {
    pub start: Vec<f64>,
    pub params: Vec<f64>,
    pub before: Evaluation,
    pub after: Evaluation,
    /// `d value_i / d log p_j` at the fitted params.
    pub jacobian: Mat<f64>,
    /// Singular values of the weighted relative Jacobian, largest first, one per param.
    pub singular: Vec<f64>,
    /// Right singular vectors (columns, in log params), in the order of `singular`.
    pub directions: Mat<f64>,
    /// Correlation of the log params, from `(J^T J)^-1` regularised at the
    /// identifiability limit.
    pub correlation: Mat<f64>,
    pub iterations: usize,
    pub converged: bool,
    pub cost_before: f64,
    pub cost_after: f64,
    pub switches: Vec<PairSwitch>,
}

impl Problem<'_> {
    /// Weighted relative residuals `w (y - t) / |t|`.
    fn residuals(&self, e: &Evaluation) -> Vec<f64> {
        self.spec
            .targets
            .iter()
            .zip(&e.values)
            .map(|(t, y)| t.weight * (y - t.value) / t.scale())
            .collect()
    }

    /// The Jacobian of the residuals from that of the values.
    fn weighted(&self, jac: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(jac.nrows(), jac.ncols(), |i, j| {
            let t = &self.spec.targets[i];
            t.weight * jac[(i, j)] / t.scale()
        })
    }

    fn flexible_number(&self, e: &Evaluation, k: usize) -> usize {
        e.pairs[k].unwrap_or(0) + 1
    }

    /// Levenberg-Marquardt on the weighted residuals in `u = log p`, each step projected
    /// into the bounds. `progress(done, total)` after every iteration.
    pub fn fit(&self, progress: &dyn Fn(usize, usize)) -> Result<Fitted, Diagnostic> {
        let spec = self.spec;
        let (lo, hi): (Vec<f64>, Vec<f64>) =
            spec.free.iter().map(|f| (f.lo.ln(), f.hi.ln())).unzip();
        let start: Vec<f64> = spec.free.iter().map(|f| f.start).collect();
        let mut u: Vec<f64> = start.iter().map(|v| v.ln()).collect();
        let exp = |u: &[f64]| u.iter().map(|x| x.exp()).collect::<Vec<_>>();
        let before = self.evaluate(&start)?;
        let mut at = before.clone();
        let cost = |e: &Evaluation| 0.5 * self.residuals(e).iter().map(|r| r * r).sum::<f64>();
        let cost_before = cost(&before);
        let mut c = cost_before;
        let (mut mu, mut converged, mut iterations) = (None::<f64>, false, 0);
        let mut switches = Vec::new();
        while iterations < spec.iterations && !converged {
            iterations += 1;
            let jr = self.weighted(&self.jacobian(&exp(&u), &at)?);
            let r = self.residuals(&at);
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
                let Some(step) = solve_dense(&a, &jtr.iter().map(|g| -g).collect::<Vec<_>>())
                else {
                    damping *= 4.0;
                    continue;
                };
                let trial: Vec<f64> = (0..u.len())
                    .map(|j| (u[j] + step[j]).clamp(lo[j], hi[j]))
                    .collect();
                let moved = (0..u.len())
                    .map(|j| (trial[j] - u[j]).abs())
                    .fold(0.0, f64::max);
                let e = match self.evaluate(&exp(&trial)) {
                    Ok(e) => e,
                    Err(_) => {
                        damping *= 4.0;
                        continue;
                    }
                };
                let ct = cost(&e);
                if ct <= c {
                    for k in 0..spec.targets.len() {
                        if e.pairs[k] != at.pairs[k] {
                            switches.push(PairSwitch {
                                iteration: iterations,
                                target: k,
                                from: self.flexible_number(&at, k),
                                to: self.flexible_number(&e, k),
                            });
                        }
                    }
                    converged = moved < 1e-11 || ct < 1e-30 || c - ct <= 1e-15 * c;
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
            progress(iterations, spec.iterations);
            if !accepted {
                // No step lowers the cost: a (constrained) minimum.
                converged = true;
            }
        }
        let params = exp(&u);
        let jacobian = self.jacobian(&params, &at)?;
        let (singular, directions, correlation) = identifiability(&self.weighted(&jacobian));
        Ok(Fitted {
            start,
            params,
            before,
            after: at,
            jacobian,
            singular,
            directions,
            correlation,
            iterations,
            converged,
            cost_before,
            cost_after: c,
            switches,
        })
    }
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

/// Singular values of `j` (one per column, zeros where it has fewer rows), its right
/// singular vectors, and the correlation matrix of the covariance `(j^T j)^-1`,
/// regularised at [`UNIDENTIFIED`] of the largest singular value, so that two params the
/// targets only see together correlate at +-1 (the sign of their unseen direction).
fn identifiability(j: &Mat<f64>) -> (Vec<f64>, Mat<f64>, Mat<f64>) {
    let n = j.ncols();
    let Ok(svd) = j.svd() else {
        return (vec![f64::NAN; n], Mat::zeros(n, n), Mat::zeros(n, n));
    };
    let s = svd.S().column_vector();
    let singular: Vec<f64> = (0..n)
        .map(|i| if i < s.nrows() { s[i] } else { 0.0 })
        .collect();
    let v = svd.V().to_owned();
    let smax = singular.iter().copied().fold(0.0, f64::max);
    // `(J^T J + eps^2)^-1` with eps at the identifiability limit: a direction the targets
    // do not see dominates the covariance (the params move along it together), as it
    // would without bound; identified directions are unchanged.
    let eps2 = (UNIDENTIFIED * smax).powi(2);
    let cov = Mat::from_fn(n, n, |a, b| {
        (0..n)
            .map(|k| v[(a, k)] * v[(b, k)] / (singular[k] * singular[k] + eps2))
            .sum::<f64>()
    });
    let correlation = Mat::from_fn(n, n, |a, b| {
        let d = (cov[(a, a)] * cov[(b, b)]).sqrt();
        if d > 0.0 {
            cov[(a, b)] / d
        } else {
            f64::NAN
        }
    });
    (singular, v, correlation)
}
