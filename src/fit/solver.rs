//! The fit itself: the targets' values of a model at trial params, their derivatives in
//! log(param) (analytic for natural frequencies of the model at rest; for static mesh
//! forces and load shares one solve with the factorised stiffness; central differences of
//! the whole evaluation for frequencies at a speed and critical speeds), Levenberg-Marquardt
//! within the bounds, and what the Jacobian says about identifiability (singular values,
//! null combinations, parameter correlations).

use super::lm;
use super::spec::{FitSpec, Pairing, Quantity, Target};
use crate::assemble::System;
use crate::check::Override;
use crate::diagnostics::{codes, Diagnostic};
use crate::pipeline::Compiled;
use crate::solve::static_::{static_solve, StaticSensitivity};
use crate::solve::{describe, kinetic_shares, undamped, Undamped};
use faer::{c64, Mat};
use std::cell::RefCell;
use std::f64::consts::PI;

const RPM: f64 = 60.0 / (2.0 * PI);
/// Most iterations of the critical-speed search, and its relative tolerance.
const CRITICAL_ITERATIONS: usize = 60;
const CRITICAL_TOLERANCE: f64 = 1e-12;
/// The critical-speed search gives up beyond this multiple of its first estimate (the
/// speed where the mode at rest meets the line): a mode that stiffens with speed as fast as
/// its excitation line runs the search off to ever higher speeds, where its curve is lost
/// among the others. A mode whose frequency rises at 0.999 of the line's slope still
/// crosses below it.
const CRITICAL_SPAN: f64 = 1e3;

/// Step of the central differences in log(param): the matrices of a param that enters
/// linearly are differenced exactly up to `h^2 / 6` (2e-9 relative).
const LOG_STEP: f64 = 1e-4;
/// Below this fraction of the largest singular value a direction counts as not identified.
pub(crate) const UNIDENTIFIED: f64 = 1e-6;

/// The targets' values at one set of params.
#[derive(Debug, Clone)]
pub(crate) struct Evaluation {
    pub values: Vec<f64>,
    /// For each target that pairs with a mode, the index of the model's mode it is paired
    /// with: among all undamped modes (ascending) for a frequency at rest, among the
    /// oscillating modes at the speed (ascending) for a frequency at a speed or a critical
    /// speed.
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

/// Modes a target may pair with: frequencies (Hz), shapes, and each one's index in the
/// solver's list (what `Evaluation::pairs` holds).
struct ModeSet {
    hz: Vec<f64>,
    shapes: Vec<Vec<c64>>,
    index: Vec<usize>,
}

impl ModeSet {
    /// The flexible undamped modes of the model at rest.
    fn at_rest(modes: &Undamped, n: usize) -> ModeSet {
        let index: Vec<usize> = (0..modes.omega2.len())
            .filter(|&i| modes.omega2[i] >= modes.rigid_threshold)
            .collect();
        ModeSet {
            hz: index
                .iter()
                .map(|&i| modes.omega2[i].max(0.0).sqrt() / (2.0 * PI))
                .collect(),
            shapes: index
                .iter()
                .map(|&i| {
                    (0..n)
                        .map(|r| c64::new(modes.shapes[(r, i)], 0.0))
                        .collect()
                })
                .collect(),
            index,
        }
    }

    /// The oscillating modes of `sys` at reference speed `speed` (rad/s), as the Campbell
    /// diagram solves them (`System::at_speed`: gyroscopic terms, speed-dependent bearings,
    /// a rotating carrier's centripetal stiffness; damping), by damped frequency.
    fn at_speed(sys: &System, rest: &Undamped, speed: f64) -> Result<ModeSet, String> {
        let s = sys.at_speed(speed);
        let eig = crate::solve::modes::flexible_eigen(
            &s,
            rest.rigid_threshold.sqrt(),
            rest.state_scale(),
        )
        .map_err(|e| format!("{e:?}"))?;
        let (mut hz, mut shapes) = (Vec::new(), Vec::new());
        for (l, shape) in eig {
            if l.im > 0.0 {
                hz.push(l.im / (2.0 * PI));
                shapes.push(shape);
            }
        }
        let index = (0..hz.len()).collect();
        Ok(ModeSet { hz, shapes, index })
    }
}

/// MAC of a measured shape (values at DOFs) against a model shape on those DOFs:
/// `|t . phi|^2 / (|t|^2 |phi|^2)`.
fn mac(target: &[(usize, f64)], phi: &[c64]) -> f64 {
    let (mut tp, mut tt, mut pp) = (c64::new(0.0, 0.0), 0.0, 0.0);
    for &(i, t) in target {
        tp += phi[i] * t;
        tt += t * t;
        pp += phi[i].norm_sqr();
    }
    if tt > 0.0 && pp > 0.0 {
        tp.norm_sqr() / (tt * pp)
    } else {
        0.0
    }
}

/// Why a target found no mode.
fn unpaired(target: &Target, why: String) -> Diagnostic {
    Diagnostic::error(
        codes::FIT_UNPAIRED,
        format!("target {} pairs with no mode: {why}", target.label()),
    )
    .primary(target.span, "this target")
    .help("give a `mode` order within the model's modes, or other `describe` words (see `gear modes --undamped`)")
}

/// Pair one target with a mode of `set` that `taken` leaves: by `shape` (largest MAC
/// among the modes with the `describe` words), by `describe` (the lowest with every
/// word), else by order. Returns the position in `set`.
fn pick(
    sys: &System,
    set: &ModeSet,
    pairing: &Pairing,
    dofs: &[(usize, f64)],
    taken: &[bool],
) -> Result<usize, String> {
    let described = |i: usize| describe(&kinetic_shares(sys, &set.shapes[i]));
    if pairing.shape.is_empty() && pairing.describe.is_none() {
        return if pairing.order >= 1 && pairing.order <= set.hz.len() {
            Ok(pairing.order - 1)
        } else {
            Err(format!("the model has {} flexible modes", set.hz.len()))
        };
    }
    let words = |i: usize| {
        pairing.describe.as_ref().is_none_or(|w| {
            let d = described(i);
            w.split_whitespace().all(|x| d.contains(x))
        })
    };
    let open = (0..set.hz.len()).filter(|&i| !taken[i]);
    if dofs.is_empty() {
        return open.into_iter().find(|&i| words(i)).ok_or_else(|| {
            format!(
                "no flexible mode left whose description contains \"{}\"",
                pairing.describe.as_deref().unwrap_or_default()
            )
        });
    }
    let mut best: Option<(usize, f64)> = None;
    for i in open {
        if !words(i) {
            continue;
        }
        let m = mac(dofs, &set.shapes[i]);
        if best.is_none_or(|(_, b)| m > b) {
            best = Some((i, m));
        }
    }
    best.map(|(i, _)| i)
        .ok_or_else(|| "no flexible mode left to compare the shape with".to_string())
}

/// Each target's paired mode, its description and (for targets that pair) its value.
type Paired = (Vec<Option<usize>>, Vec<String>, Vec<f64>);

/// The excitation line of a critical-speed target: Hz per rad/s of reference speed.
fn excitation_rate(sys: &System, order: f64, of: Option<&str>) -> Option<f64> {
    let g = &sys.graph;
    let rate = match of {
        None => 1.0,
        Some(name) => match g.meshes.iter().find(|m| m.name == name) {
            Some(m) => m.mesh_frequency(1.0),
            None => g.nodes[g.node_index(name)?].speed_ratio.abs(),
        },
    };
    Some(order * rate / (2.0 * PI))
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
        let modes = if needs(|q| q.pairing().is_some()) {
            Some(undamped(&sys).map_err(|e| {
                trial_failed(
                    format!("no undamped modes at {}: {}", self.params_text(p), e),
                    span,
                )
            })?)
        } else {
            None
        };
        let statics = if needs(|q| q.pairing().is_none()) {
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

    /// Every target's shape DOFs as system indices (a DOF the graph does not have is left
    /// out; `validate` reports it).
    fn shape_dofs(&self, sys: &System) -> Vec<Vec<(usize, f64)>> {
        self.spec
            .targets
            .iter()
            .map(|t| {
                t.quantity.pairing().map_or(Vec::new(), |p| {
                    p.shape
                        .iter()
                        .filter_map(|v| Some((dof_index(sys, &v.dof)?, v.value)))
                        .collect()
                })
            })
            .collect()
    }

    /// The names a target refers to that only the compiled system knows (the DOFs of a
    /// shape, what excites a critical speed), resolved once before the fit; the errors
    /// accumulate.
    pub fn validate(&self) -> Result<(), Vec<Diagnostic>> {
        let sys = &self.compiled.system;
        let mut errors = Vec::new();
        for t in &self.spec.targets {
            let Some(p) = t.quantity.pairing() else {
                continue;
            };
            for v in &p.shape {
                let names = [crate::analysis::ProbeName {
                    name: v.dof.clone(),
                    span: Some(v.span),
                }];
                match crate::probe::resolve(&sys.graph, &names) {
                    Err(e) => errors.extend(e),
                    Ok(r) => {
                        if !matches!(
                            r.first().map(|x| x.1),
                            Some(crate::probe::Target::Node { dof: Some(_), .. })
                        ) {
                            errors.push(
                                Diagnostic::error(
                                    codes::FIT_SHAPE_NOT_A_DOF,
                                    format!(
                                        "`{}` in the shape of target {} is not one DOF",
                                        v.dof,
                                        t.label()
                                    ),
                                )
                                .primary(v.span, "a node, bearing or mesh, not one DOF")
                                .help("name one DOF as `NODE.DOF` (`n2.rz`, `STATION.x`)"),
                            );
                        }
                    }
                }
            }
            if let Quantity::CriticalSpeed { order, of, .. } = &t.quantity {
                let rate = excitation_rate(sys, *order, of.as_deref());
                if !rate.is_some_and(|r| r > 0.0) {
                    let what = of
                        .as_deref()
                        .map_or("the reference".to_string(), |o| format!("`{o}`"));
                    errors.push(
                        Diagnostic::error(
                            codes::FIT_NO_EXCITATION,
                            format!(
                                "target {}: {what} does not turn, so it excites no critical speed",
                                t.label()
                            ),
                        )
                        .primary(t.span, "this target")
                        .help("name a mesh or a rotating node with `of`"),
                    );
                }
            }
        }
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    /// Pair every target that pairs with a mode and give the values of those at a speed:
    /// frequencies at rest share the modes at rest, frequencies at one speed the modes at
    /// that speed (a mode taken by `describe` or `shape` is not open to the targets after
    /// it); a critical speed pairs on its own at every speed of its search.
    fn pair(&self, t: &Trial) -> Result<Paired, Diagnostic> {
        let n = self.spec.targets.len();
        let (mut pairs, mut descriptions, mut values) =
            (vec![None; n], vec![String::new(); n], vec![f64::NAN; n]);
        let Some(modes) = &t.modes else {
            return Ok((pairs, descriptions, values));
        };
        let dofs = self.shape_dofs(&t.sys);
        let span = self.spec.name_span;
        let failed = |e: String| trial_failed(format!("no modes at a speed: {e}"), span);
        // The mode sets by speed (bits of the speed; `None` at rest), with their taken modes.
        let mut sets: Vec<(Option<u64>, ModeSet, Vec<bool>)> = Vec::new();
        for (k, target) in self.spec.targets.iter().enumerate() {
            match &target.quantity {
                Quantity::Frequency { pairing, speed } => {
                    let key = speed.map(f64::to_bits);
                    let at = match sets.iter().position(|s| s.0 == key) {
                        Some(i) => i,
                        None => {
                            let set = match speed {
                                None => ModeSet::at_rest(modes, t.sys.n()),
                                Some(w) => {
                                    ModeSet::at_speed(&t.sys, modes, self.signed(&t.sys, *w))
                                        .map_err(failed)?
                                }
                            };
                            let len = set.hz.len();
                            sets.push((key, set, vec![false; len]));
                            sets.len() - 1
                        }
                    };
                    let (_, set, taken) = &mut sets[at];
                    let i = pick(&t.sys, set, pairing, &dofs[k], taken)
                        .map_err(|why| unpaired(target, why))?;
                    if pairing.takes() {
                        taken[i] = true;
                    }
                    pairs[k] = Some(set.index[i]);
                    values[k] = set.hz[i];
                    descriptions[k] = describe(&kinetic_shares(&t.sys, &set.shapes[i]));
                }
                Quantity::CriticalSpeed { pairing, order, of } => {
                    let (rpm, i, d) = self.critical_speed(
                        t,
                        modes,
                        target,
                        pairing,
                        &dofs[k],
                        *order,
                        of.as_deref(),
                    )?;
                    pairs[k] = Some(i);
                    values[k] = rpm;
                    descriptions[k] = d;
                }
                _ => {}
            }
        }
        Ok((pairs, descriptions, values))
    }

    /// A speed magnitude (rad/s) with the sign of the model's reference speed (the
    /// direction the gyroscopic terms take).
    fn signed(&self, sys: &System, w: f64) -> f64 {
        if sys.speed < 0.0 {
            -w
        } else {
            w
        }
    }

    /// The critical speed (rpm) of one target: the root of `f(W) = c W` in the reference
    /// speed `W`, `f` the paired mode's frequency at `W`, `c` the excitation's Hz per rad/s;
    /// a fixed-point step from the mode at rest, then secant steps. With the paired mode's
    /// position among the oscillating modes there and its description.
    #[allow(clippy::too_many_arguments)]
    fn critical_speed(
        &self,
        t: &Trial,
        rest: &Undamped,
        target: &Target,
        pairing: &Pairing,
        dofs: &[(usize, f64)],
        order: f64,
        of: Option<&str>,
    ) -> Result<(f64, usize, String), Diagnostic> {
        let span = self.spec.name_span;
        let c = excitation_rate(&t.sys, order, of)
            .filter(|c| *c > 0.0)
            .ok_or_else(|| unpaired(target, "its excitation does not turn".into()))?;
        let at = |w: f64| -> Result<(f64, usize, String), Diagnostic> {
            let set = ModeSet::at_speed(&t.sys, rest, self.signed(&t.sys, w))
                .map_err(|e| trial_failed(format!("no modes at {} rpm: {e}", w * RPM), span))?;
            let taken = vec![false; set.hz.len()];
            let i =
                pick(&t.sys, &set, pairing, dofs, &taken).map_err(|why| unpaired(target, why))?;
            let d = describe(&kinetic_shares(&t.sys, &set.shapes[i]));
            Ok((set.hz[i], set.index[i], d))
        };
        let g = |w: f64, f: f64| f - c * w;
        let (f0, _, _) = at(0.0)?;
        let mut w0 = f0 / c;
        let limit = CRITICAL_SPAN * w0;
        let (f1, mut i1, mut d1) = at(w0)?;
        let mut g0 = g(w0, f1);
        let mut w1 = f1 / c;
        for _ in 0..CRITICAL_ITERATIONS {
            if w1 > limit {
                break;
            }
            let (f, i, d) = at(w1)?;
            (i1, d1) = (i, d);
            let g1 = g(w1, f);
            if (w1 - w0).abs() <= CRITICAL_TOLERANCE * w1.abs() || g1 == 0.0 {
                return Ok((w1 * RPM, i1, d1));
            }
            let next = if g1 != g0 {
                w1 - g1 * (w1 - w0) / (g1 - g0)
            } else {
                f / c
            };
            (w0, g0) = (w1, g1);
            w1 = if next > 0.0 && next.is_finite() {
                next
            } else {
                f / c
            };
        }
        let _ = (&i1, &d1);
        Err(Diagnostic::error(
            codes::FIT_NO_CRITICAL_SPEED,
            format!(
                "target {}: the search for the speed where the mode meets the excitation line did not settle (last at {} rpm)",
                target.label(),
                crate::render::number(w1 * RPM)
            ),
        )
        .primary(target.span, "this target")
        .help("the mode's frequency may change with speed as fast as the excitation line; pair it with `describe` or `shape`, or use another order"))
    }

    /// The targets' values at `p`, with their mode pairs.
    pub fn evaluate(&self, p: &[f64]) -> Result<Evaluation, Diagnostic> {
        let t = self.trial(p)?;
        self.assess(&t)
    }

    fn assess(&self, t: &Trial) -> Result<Evaluation, Diagnostic> {
        let (pairs, descriptions, moded) = self.pair(t)?;
        let values = self
            .spec
            .targets
            .iter()
            .enumerate()
            .map(|(k, target)| match target.quantity.pairing() {
                Some(_) => moded[k],
                None => static_value(target, t),
            })
            .collect();
        Ok(Evaluation {
            values,
            pairs,
            descriptions,
        })
    }

    /// `d value_i / d log(p_j)` at `p` with the pairs of `at`: for a frequency at rest
    /// `d lambda = phi^T (dK - lambda dM) phi` with the M-normalised undamped shape and
    /// `dK`, `dM` differenced between the models at `p_j e^(+-h)`; for a static mean mesh
    /// force one solve with the base model's factorised stiffness,
    /// `K dq = df - dK q` (`StaticSensitivity`), and a load share from its group's force
    /// derivatives; for a frequency at a speed and a critical speed the central difference
    /// of the two evaluations (their modes re-paired).
    pub fn jacobian(&self, p: &[f64], at: &Evaluation) -> Result<Mat<f64>, Diagnostic> {
        let (m, n) = (self.spec.targets.len(), p.len());
        let base = self.trial(p)?;
        let any = |f: fn(&Quantity) -> bool| self.spec.targets.iter().any(|t| f(&t.quantity));
        let differenced = any(|q| {
            matches!(
                q,
                Quantity::Frequency { speed: Some(_), .. } | Quantity::CriticalSpeed { .. }
            )
        });
        let statics = if any(|q| q.pairing().is_none()) {
            Some(StaticSensitivity::new(&base.sys).map_err(|e| {
                trial_failed(
                    format!("no static solution at {}: {}", self.params_text(p), e),
                    self.spec.name_span,
                )
            })?)
        } else {
            None
        };
        let mut jac = Mat::zeros(m, n);
        for j in 0..n {
            let shifted = |s: f64| {
                let mut q = p.to_vec();
                q[j] *= (s * LOG_STEP).exp();
                self.trial(&q)
            };
            let (plus, minus) = (shifted(1.0)?, shifted(-1.0)?);
            let (ep, em) = if differenced {
                (Some(self.assess(&plus)?), Some(self.assess(&minus)?))
            } else {
                (None, None)
            };
            let dforce = statics
                .as_ref()
                .and_then(|s| s.force_derivatives(&plus.sys, &minus.sys, LOG_STEP));
            for (i, target) in self.spec.targets.iter().enumerate() {
                jac[(i, j)] = match (&target.quantity, at.pairs[i], &base.modes) {
                    (Quantity::Frequency { speed: None, .. }, Some(k), Some(modes)) => {
                        frequency_derivative(modes, k, &base.sys, &plus.sys, &minus.sys)
                    }
                    (Quantity::MeshForce { mesh } | Quantity::LoadShare { mesh }, _, _) => {
                        match (&statics, &dforce) {
                            (Some(s), Some(df)) => static_derivative(
                                &base.sys,
                                s,
                                df,
                                mesh,
                                matches!(target.quantity, Quantity::LoadShare { .. }),
                                base.statics.as_ref(),
                            ),
                            _ => f64::NAN,
                        }
                    }
                    _ => match (&ep, &em) {
                        (Some(a), Some(b)) => (a.values[i] - b.values[i]) / (2.0 * LOG_STEP),
                        _ => f64::NAN,
                    },
                };
            }
        }
        Ok(jac)
    }
}

/// The index of a DOF named as a probe names one (`n2.rz`).
fn dof_index(sys: &System, name: &str) -> Option<usize> {
    let g = &sys.graph;
    let (node, dof) = name.rsplit_once('.')?;
    let d = crate::lower::DOF_NAMES.iter().position(|x| *x == dof)?;
    g.dofs.index(g.node_index(node)?, d)
}

/// `d F / d log p` of a mesh force, or of its load share `|F| / sum |F_j|` over its group.
fn static_derivative(
    sys: &System,
    s: &StaticSensitivity,
    df: &[f64],
    mesh: &str,
    share: bool,
    statics: Option<&crate::solve::static_::StaticResult>,
) -> f64 {
    let Some(i) = sys.meshes.iter().position(|m| m.name == mesh) else {
        return f64::NAN;
    };
    if !share {
        return df[i];
    }
    let f = s.forces(sys);
    let group: Vec<usize> = statics
        .and_then(|st| st.meshes.iter().find(|x| x.name == mesh))
        .map(|x| {
            x.group
                .iter()
                .filter_map(|g| sys.meshes.iter().position(|m| &m.name == g))
                .collect()
        })
        .unwrap_or_else(|| vec![i]);
    let total: f64 = group.iter().map(|&j| f[j].abs()).sum();
    if total <= 0.0 {
        return 0.0;
    }
    let dtotal: f64 = group.iter().map(|&j| f[j].signum() * df[j]).sum();
    f[i].signum() * df[i] / total - f[i].abs() * dtotal / (total * total)
}

fn static_value(target: &Target, t: &Trial) -> f64 {
    let mesh_force = |mesh: &str| {
        t.statics
            .as_ref()
            .and_then(|s| s.meshes.iter().find(|f| f.name == mesh))
    };
    match &target.quantity {
        Quantity::MeshForce { mesh } => mesh_force(mesh).map_or(f64::NAN, |f| f.normal_force_n),
        Quantity::LoadShare { mesh } => mesh_force(mesh).map_or(f64::NAN, |f| f.load_share),
        _ => f64::NAN,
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
    /// Why the iterations ended.
    pub stop: lm::Stop,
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
    pub(super) fn weighted(&self, jac: &Mat<f64>) -> Mat<f64> {
        Mat::from_fn(jac.nrows(), jac.ncols(), |i, j| {
            let t = &self.spec.targets[i];
            t.weight * jac[(i, j)] / t.scale()
        })
    }

    fn flexible_number(&self, e: &Evaluation, k: usize) -> usize {
        e.pairs[k].unwrap_or(0) + 1
    }

    /// Levenberg-Marquardt ([`lm::minimise`]) on the weighted residuals in `u = log p`,
    /// each step projected into the bounds. `progress(done, total)` after every iteration.
    pub fn fit(&self, progress: &dyn Fn(usize, usize)) -> Result<Fitted, Diagnostic> {
        let spec = self.spec;
        let (lo, hi): (Vec<f64>, Vec<f64>) =
            spec.free.iter().map(|f| (f.lo.ln(), f.hi.ln())).unzip();
        let start: Vec<f64> = spec.free.iter().map(|f| f.start).collect();
        let before = self.evaluate(&start)?;
        let in_logs = InLogs {
            problem: self,
            switches: RefCell::new(Vec::new()),
        };
        let u0 = start.iter().map(|v| v.ln()).collect();
        let end = lm::minimise(
            &in_logs,
            (u0, before.clone()),
            (&lo, &hi),
            spec.iterations,
            lm::Tolerances::default(),
            progress,
        )?;
        let params = exp(&end.u);
        let jacobian = self.jacobian(&params, &end.at)?;
        let (singular, directions, correlation) = identifiability(&self.weighted(&jacobian));
        Ok(Fitted {
            start,
            params,
            before,
            after: end.at,
            jacobian,
            singular,
            directions,
            correlation,
            iterations: end.iterations,
            converged: end.stop.converged(),
            stop: end.stop,
            cost_before: end.cost_before,
            cost_after: end.cost,
            switches: in_logs.switches.into_inner(),
        })
    }
}

fn exp(u: &[f64]) -> Vec<f64> {
    u.iter().map(|x| x.exp()).collect()
}

/// The fit as a least-squares problem in `u = log p`, recording mode-pair switches.
struct InLogs<'p, 'a> {
    problem: &'p Problem<'a>,
    switches: RefCell<Vec<PairSwitch>>,
}

impl lm::LeastSquares for InLogs<'_, '_> {
    type Point = Evaluation;
    fn evaluate(&self, u: &[f64]) -> Result<Evaluation, Diagnostic> {
        self.problem.evaluate(&exp(u))
    }
    fn residuals(&self, at: &Evaluation) -> Vec<f64> {
        self.problem.residuals(at)
    }
    fn jacobian(&self, u: &[f64], at: &Evaluation) -> Result<Mat<f64>, Diagnostic> {
        Ok(self.problem.weighted(&self.problem.jacobian(&exp(u), at)?))
    }
    fn accepted(&self, iteration: usize, from: &Evaluation, to: &Evaluation) {
        let mut switches = self.switches.borrow_mut();
        for k in 0..self.problem.spec.targets.len() {
            if to.pairs[k] != from.pairs[k] {
                switches.push(PairSwitch {
                    iteration,
                    target: k,
                    from: self.problem.flexible_number(from, k),
                    to: self.problem.flexible_number(to, k),
                });
            }
        }
    }
}

/// Singular values of `j` (one per column, zeros where it has fewer rows), its right
/// singular vectors, and the correlation matrix of the covariance `(j^T j)^-1`,
/// regularised at [`UNIDENTIFIED`] of the largest singular value, so that two params the
/// targets only see together correlate at +-1 (the sign of their unseen direction).
pub(super) fn identifiability(j: &Mat<f64>) -> (Vec<f64>, Mat<f64>, Mat<f64>) {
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
