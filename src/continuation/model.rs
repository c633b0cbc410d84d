//! Continuation of a compiled model: the periodic problem at each value of the sweep's
//! parameter axis (speed, frequency ratio or a param), the shooting period, and the
//! branch as results (JSON, CSV, text).

use std::f64::consts::TAU;

use nalgebra::DVector;

use super::arclength::{ArcOptions, ContinueError, Family, Point, Setting};
use super::bifurcation::{Bifurcation, Kind};
use super::shooting::Scheme;
use super::switch::{switch_all, SwitchOptions, Switched};
use super::{continue_branch, Branch};
use crate::analysis::{Integrator, SweepParam, SweepSpec};
use crate::pipeline::Compiled;
use crate::sweep::SweepAxis;

pub use crate::analysis::ContinueSpec;

/// The periodic problem of a compiled model along a sweep axis.
pub(crate) struct ModelFamily<'a> {
    param: SweepParam,
    axis: SweepAxis<'a>,
    scheme: Scheme,
    points_per_cycle: usize,
    period: usize,
}

/// Mesh periods in the least common period of the excitation frequencies `w` (the
/// first is the reference), or `None` when there is none of at most `MAX_COMMON`.
pub(crate) fn common_periods(w: &[f64]) -> Option<usize> {
    let w0 = *w.first()?;
    (1..=MAX_COMMON).find(|&k| {
        w.iter().all(|&wi| {
            let x = k as f64 * wi / w0;
            (x - x.round()).abs() <= 1e-9 * x.abs().max(1.0)
        })
    })
}

/// Longest common period searched, in mesh periods.
const MAX_COMMON: usize = 400;

impl ModelFamily<'_> {
    /// The dynamic model at parameter value `lambda` (the model compiled again in memory
    /// for a param axis), its build errors in words.
    fn dynamic_model_at(
        &self,
        lambda: f64,
    ) -> Result<crate::simulate::DynamicModel, ContinueError> {
        let mut owned = None;
        let at = || self.describe(lambda);
        let (sys, speed) = self
            .axis
            .source
            .at(lambda, &*self.axis.to_speed, &mut owned)
            .map_err(|e| ContinueError::Usage(format!("at {}: {e}", at())))?;
        crate::simulate::dynamic_model(sys, speed).map_err(|d| {
            ContinueError::Usage(format!(
                "at {}: {}",
                at(),
                d.first()
                    .map(|d| d.message.clone())
                    .unwrap_or_else(|| "the dynamic system cannot be built".into())
            ))
        })
    }

    fn setting(&self, lambda: f64) -> Result<Setting, ContinueError> {
        let dm = self.dynamic_model_at(lambda)?;
        let (mesh_period, common) = timing(&dm, &self.describe(lambda))?;
        setting_of(
            dm.system,
            dm.speed,
            self.scheme,
            mesh_period / self.points_per_cycle as f64,
            self.points_per_cycle * common * self.period,
        )
    }
}

/// One probed quantity over a point's orbit: RMS about the mean and largest magnitude,
/// sampled at the start of every step of the period (the samples of the meshes' DTE).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProbeStat {
    pub(crate) rms: f64,
    pub(crate) max_abs: f64,
}

/// What a probe reports: its name, DOF or component and unit (as `simulate` names them).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ProbeLabel {
    pub(crate) name: String,
    pub(crate) dof: String,
    pub(crate) unit: &'static str,
    pub(crate) key_unit: &'static str,
}

impl ModelFamily<'_> {
    /// The probed quantities of `names` at `lambda` (on the dynamic system, reduced when
    /// the model is), or the probes' diagnostics (E1070, E1071).
    fn probes_at(
        &self,
        lambda: f64,
        names: &[crate::analysis::ProbeName],
    ) -> Result<Vec<crate::probe::Quantity>, ContinueError> {
        let mut owned = None;
        let (sys, speed) = self
            .axis
            .source
            .at(lambda, &*self.axis.to_speed, &mut owned)
            .map_err(|e| ContinueError::Usage(format!("at {}: {e}", self.describe(lambda))))?;
        let targets = crate::probe::resolve(&sys.graph, names).map_err(ContinueError::Model)?;
        let quantities = crate::probe::quantities(&sys.at_speed(speed), &targets);
        let dm = self.dynamic_model_at(lambda)?;
        Ok(match &dm.reduced {
            Some(basis) => crate::reduction::project_probes(basis, &quantities),
            None => quantities,
        })
    }

    /// The statistics of `names` over the orbit of `point`.
    fn probe_stats(
        &self,
        point: &Point,
        names: &[crate::analysis::ProbeName],
    ) -> Result<Vec<ProbeStat>, ContinueError> {
        use crate::probe::Reading;
        let quantities = self.probes_at(point.lambda, names)?;
        let setting = self.setting(point.lambda)?;
        let p = setting.problem();
        let mut samples = vec![Vec::with_capacity(p.steps); quantities.len()];
        let sys = &setting.system;
        p.sample(&point.x, &mut |t, q, v| {
            for (x, quantity) in samples.iter_mut().zip(&quantities) {
                let value = match quantity.reading {
                    Reading::MeshDte(i) => sys.element_eval(i, t, q, v).map(|e| e.deflection),
                    Reading::MeshForce(i) => sys.element_eval(i, t, q, v).map(|e| e.force),
                    Reading::Linear { .. } => Some(quantity.reading.linear(q, v)),
                };
                x.push(value.unwrap_or(f64::NAN));
            }
        })
        .map_err(|error| ContinueError::Dynamics {
            at: self.describe(point.lambda),
            error,
        })?;
        Ok(samples
            .iter()
            .map(|x| {
                let [_, rms, _, max_abs] = crate::simulate::signal_stats(x);
                ProbeStat { rms, max_abs }
            })
            .collect())
    }
}

impl Family for ModelFamily<'_> {
    fn at(&self, lambda: f64) -> Result<Setting, ContinueError> {
        self.setting(lambda)
    }
    fn describe(&self, lambda: f64) -> String {
        describe_value(&self.axis.unit, &self.param, lambda)
    }
}

/// The mesh period of `dm` (the reference period the orbit's is a multiple of) and the
/// reference periods in the least common period of its excitations; `at` names the
/// parameter value in errors.
pub(crate) fn timing(
    dm: &crate::simulate::DynamicModel,
    at: &str,
) -> Result<(f64, usize), ContinueError> {
    let first = reference_frequency(dm)?;
    let mut w: Vec<f64> = vec![first];
    w.extend(dm.meshes.iter().map(|m| m.mesh_frequency));
    w.extend(
        dm.system
            .load
            .terms
            .iter()
            .map(|t| t.frequency.abs())
            .filter(|f| *f > 0.0),
    );
    let common = common_periods(&w).ok_or_else(|| ContinueError::PeriodNotWhole {
        what: format!(
            "at {at}: the mesh frequencies and the harmonic loads have no common period of at most {MAX_COMMON} reference periods"
        ),
        help: "the response is quasi-periodic, not periodic: give the harmonic loads frequencies in whole-number ratios to the mesh frequency (or the shaft speed)".into(),
    })?;
    if dm.system.load.custom.is_some() {
        return Err(ContinueError::NotPeriodic {
            why: "a load given as a function of time has no known period".into(),
            help: "give the load as harmonic terms (a `load` with `frequency`) instead".into(),
        });
    }
    Ok((TAU / first, common))
}

/// The shooting setting of `system` (at reference speed `speed`, rad/s): its free
/// rigid-body motions reduced out, `steps` steps of `step` seconds per orbit.
pub(crate) fn setting_of(
    system: crate::dynamics::SecondOrderSystem,
    speed: f64,
    scheme: Scheme,
    step: f64,
    steps: usize,
) -> Result<Setting, ContinueError> {
    let reduction =
        super::shooting::Reduction::of(&system).map_err(|why| ContinueError::NotPeriodic {
            why,
            help: "ground the free motion (a bearing or coupling to ground) or remove its damping"
                .into(),
        })?;
    Ok(Setting {
        reduction,
        system,
        scheme,
        step,
        steps,
        speed,
    })
}

/// `lambda` as the user gave it: rpm for a speed, the param's SI unit otherwise.
fn describe_value(unit: &str, param: &SweepParam, lambda: f64) -> String {
    let v = match param {
        SweepParam::Speed => lambda * 60.0 / TAU,
        _ => lambda,
    };
    let name = param.name();
    if unit.is_empty() {
        format!("{name} = {v:.6}")
    } else {
        format!("{name} = {v:.6} {unit}")
    }
}

/// The frequency (rad/s) whose period the orbit's period is a multiple of: the first
/// mesh's mesh frequency or, without a turning mesh, one revolution of the reference
/// shaft when a harmonic load (an unbalance, say) forces the model.
fn reference_frequency(dm: &crate::simulate::DynamicModel) -> Result<f64, ContinueError> {
    let usable = |w: f64| w > 0.0 && w.is_finite();
    if let Some(w) = dm.meshes.first().map(|m| m.mesh_frequency) {
        if usable(w) {
            return Ok(w);
        }
    }
    let forced = dm.system.load.terms.iter().any(|t| t.frequency != 0.0);
    if forced && usable(dm.speed) {
        return Ok(dm.speed);
    }
    let why = if dm.meshes.is_empty() {
        "it has no mesh and no unbalance or harmonic load at a nonzero speed"
    } else {
        "no mesh turns at a nonzero speed and no unbalance or harmonic load forces it"
    };
    Err(ContinueError::NotPeriodic {
        why: why.into(),
        help: "give the reference shaft a nonzero speed (a turning mesh is periodic with its mesh period), or add an `unbalance` or a harmonic `load`".into(),
    })
}

/// The result of `gear continue`.
pub struct ContinueResult {
    pub(crate) spec: ContinueSpec,
    pub(crate) unit: String,
    pub(crate) mesh_names: Vec<String>,
    pub(crate) element_names: Vec<String>,
    /// Deflection per dimensionless unit (the half backlash) with `--dimensionless`.
    pub(crate) scale: f64,
    pub(crate) branch: Branch,
    /// The branches switched onto at period doublings (`--switch`), parents first.
    pub(crate) switched: Vec<Switched>,
    /// The model's title, under the figures.
    pub(crate) title: Option<String>,
    /// The probed quantities (`--probe`) and their statistics per point of the branch.
    pub(crate) probe_labels: Vec<ProbeLabel>,
    /// Per point of the branch, the statistics of each probe in `probe_labels`.
    pub(crate) probes: Vec<Vec<ProbeStat>>,
}

/// The periodic problem of `model` along the axis of `spec`.
pub(crate) fn family_of<'a>(
    model: &'a Compiled,
    spec: &ContinueSpec,
) -> Result<ModelFamily<'a>, ContinueError> {
    let sweep_spec = SweepSpec {
        param: spec.param.clone(),
        from: spec.from,
        to: spec.to,
        ..SweepSpec::default()
    };
    let axis =
        SweepAxis::of(model, &sweep_spec).map_err(|e| ContinueError::Usage(e.to_string()))?;
    let scheme = match spec.integrator {
        Integrator::Rk4 => Scheme::Rk4,
        Integrator::Newmark => Scheme::Newmark,
        Integrator::Rk45 => {
            return Err(ContinueError::Usage(
                "continuation needs a fixed-step integrator: give --integrator rk4 or newmark"
                    .into(),
            ))
        }
    };
    if spec.period == 0 || spec.points_per_cycle < 4 {
        return Err(ContinueError::Usage(
            "--period must be at least 1 and --points-per-cycle at least 4".into(),
        ));
    }
    let family = ModelFamily {
        param: spec.param.clone(),
        axis,
        scheme,
        points_per_cycle: spec.points_per_cycle,
        period: spec.period,
    };
    Ok(family)
}

/// Follows the periodic branch of `model` over `spec`, calling `on_point` per point.
pub fn continue_model(
    model: &Compiled,
    spec: &ContinueSpec,
    on_point: &dyn Fn(usize),
) -> Result<ContinueResult, ContinueError> {
    let family = family_of(model, spec)?;
    let unit = family.axis.unit.clone();
    let start = spec.start.unwrap_or(spec.from);
    // Unknown probe names fail before any orbit is computed.
    let probe_labels: Vec<ProbeLabel> = family
        .probes_at(start, &spec.probes)?
        .into_iter()
        .map(|q| ProbeLabel {
            name: q.name,
            dof: q.dof,
            unit: q.unit,
            key_unit: q.key_unit,
        })
        .collect();
    let dm = family.dynamic_model_at(start)?;
    let n = dm.system.ndof();
    let mut full = DVector::zeros(2 * n);
    if let Some(q) = &dm.static_state {
        full.rows_mut(0, n).copy_from_slice(q);
    }
    let guess = family.setting(start).map(|s| s.problem().project(&full))?;
    let floor = dm
        .meshes
        .iter()
        .map(|m| m.half_backlash_m)
        .fold(0.0, f64::max);
    let mesh_names: Vec<String> = dm.meshes.iter().map(|m| m.name.clone()).collect();
    let element_names: Vec<String> = dm
        .system
        .element_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let scale = if spec.dimensionless {
        let s = crate::dynamics::MeshScales::for_single_mesh(&dm.system)
            .map_err(|e| ContinueError::Usage(format!("--dimensionless: {e}")))?;
        s.deflection(1.0)
    } else {
        1.0
    };
    let opts = ArcOptions {
        from: spec.from,
        to: spec.to,
        start,
        max_points: spec.max_points,
        settle_periods: spec.settle,
    };
    let count = std::sync::atomic::AtomicUsize::new(0);
    let counted = |_p: &Point| {
        let k = count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        on_point(k + 1);
    };
    let branch = continue_branch(&family, &opts, &guess, floor, &counted)?;
    let switched = if spec.switch_depth > 0 {
        let range = (spec.from.min(spec.to), spec.from.max(spec.to));
        let opts = SwitchOptions {
            range,
            max_points: spec.max_points,
            depth: spec.switch_depth,
        };
        switch_all(&family, &branch, &opts, &counted)
    } else {
        Vec::new()
    };
    let probes = if probe_labels.is_empty() {
        Vec::new()
    } else {
        branch
            .points
            .iter()
            .map(|p| family.probe_stats(p, &spec.probes))
            .collect::<Result<_, _>>()?
    };
    Ok(ContinueResult {
        spec: spec.clone(),
        unit,
        mesh_names,
        element_names,
        scale,
        branch,
        switched,
        title: model.system.graph.title.clone(),
        probe_labels,
        probes,
    })
}

impl ContinueResult {
    pub(crate) fn out_value(&self, lambda: f64) -> f64 {
        match self.spec.param {
            SweepParam::Speed => lambda * 60.0 / TAU,
            _ => lambda,
        }
    }

    fn dte_key(&self, what: &str) -> String {
        if self.spec.dimensionless {
            format!("{what}_dte")
        } else {
            format!("{what}_dte_m")
        }
    }

    /// The probes of point `i` as JSON (`[]` without probes).
    fn probes_json(&self, i: usize) -> Vec<serde_json::Value> {
        use serde_json::json;
        let Some(stats) = self.probes.get(i) else {
            return Vec::new();
        };
        self.probe_labels
            .iter()
            .zip(stats)
            .map(|(l, s)| {
                let mut m = serde_json::Map::new();
                m.insert("name".into(), json!(l.name));
                m.insert("dof".into(), json!(l.dof));
                m.insert(format!("rms_{}", l.key_unit), json!(s.rms));
                m.insert(format!("max_abs_{}", l.key_unit), json!(s.max_abs));
                serde_json::Value::Object(m)
            })
            .collect()
    }

    /// One row per point and probe (`probes.csv`; the header alone without probes).
    pub fn probes_csv(&self) -> String {
        let mut s = format!(
            "point,{},speed_rpm,stable,probe,dof,unit,rms,max_abs\n",
            self.spec.param.name()
        );
        for (i, (p, stats)) in self.branch.points.iter().zip(&self.probes).enumerate() {
            for (l, st) in self.probe_labels.iter().zip(stats) {
                s += &format!(
                    "{},{},{},{},{},{},{},{},{}\n",
                    i + 1,
                    self.out_value(p.lambda),
                    p.speed * 60.0 / TAU,
                    p.stable,
                    l.name,
                    l.dof,
                    l.unit,
                    st.rms,
                    st.max_abs
                );
            }
        }
        s
    }

    /// Point `p` as JSON; `i`, its index on the first branch, gives its probes.
    fn point_json(&self, i: Option<usize>, p: &Point) -> serde_json::Value {
        use serde_json::json;
        let meshes: Vec<serde_json::Value> = self
            .mesh_names
            .iter()
            .zip(&p.elements)
            .map(|(name, e)| {
                let mut m = serde_json::Map::new();
                m.insert("name".into(), json!(name));
                m.insert(self.dte_key("rms"), json!(e.rms / self.scale));
                m.insert(self.dte_key("p2p"), json!((e.max - e.min) / self.scale));
                m.insert(self.dte_key("min"), json!(e.min / self.scale));
                m.insert(self.dte_key("max"), json!(e.max / self.scale));
                m.insert(
                    "contact".into(),
                    json!({"drive": e.contact[0], "open": e.contact[1], "back": e.contact[2]}),
                );
                serde_json::Value::Object(m)
            })
            .collect();
        let mut v = json!({
            "value": self.out_value(p.lambda),
            "speed_rpm": p.speed * 60.0 / TAU,
            "stable": p.stable,
            "multipliers": p.multipliers.iter().take(MULTIPLIERS_SHOWN).map(|m| json!([m.re, m.im])).collect::<Vec<_>>(),
            "meshes": meshes,
        });
        if let (false, Some(i)) = (self.probe_labels.is_empty(), i) {
            v["probes"] = json!(self.probes_json(i));
        }
        v
    }

    fn bifurcation_json(&self, b: &Bifurcation) -> serde_json::Value {
        use serde_json::json;
        let mut v = json!({
            "kind": b.kind.name(),
            "value": self.out_value(b.point.lambda),
            "speed_rpm": b.point.speed * 60.0 / TAU,
            "multiplier": [b.multiplier.re, b.multiplier.im],
        });
        if let (Kind::Grazing, Some(e)) = (b.kind, b.element) {
            v["mesh"] = json!(self.element_names.get(e).cloned().unwrap_or_default());
        }
        v
    }

    /// Why `branch` stopped before the end of the range, as a diagnostic.
    fn stopped_diagnostic(branch: &Branch) -> Option<crate::diagnostics::Diagnostic> {
        use crate::diagnostics::IntoDiagnostics;
        branch
            .stopped
            .clone()
            .and_then(|e| e.into_diagnostics().into_iter().next())
    }

    /// Every branch with its period (mesh periods): the first, then the switched ones.
    pub(crate) fn branches(&self) -> Vec<(usize, &Branch)> {
        let mut out = vec![(self.spec.period, &self.branch)];
        out.extend(
            self.switched
                .iter()
                .map(|w| (self.spec.period * w.multiple, &w.branch)),
        );
        out
    }

    /// The JSON document of issue 13: one entry of `branches` per branch, a switched
    /// one with `from` (the index of its parent in `branches`, the index of the period
    /// doubling among the parent's `bifurcations`, and its value).
    pub fn to_json(&self) -> String {
        use serde_json::json;
        let mut branches = Vec::new();
        for (k, (period, b)) in self.branches().into_iter().enumerate() {
            // The probes are computed along the first branch only.
            let point = |i: usize, p: &Point| self.point_json((k == 0).then_some(i), p);
            let mut v = json!({
                "period": period,
                "points": b.points.iter().enumerate().map(|(i, p)| point(i, p)).collect::<Vec<_>>(),
                "bifurcations": b.bifurcations.iter().map(|x| self.bifurcation_json(x)).collect::<Vec<_>>(),
            });
            if let Some(w) = k.checked_sub(1).and_then(|i| self.switched.get(i)) {
                let parent = if w.parent == 0 {
                    &self.branch
                } else {
                    &self.switched[w.parent - 1].branch
                };
                let value = parent
                    .bifurcations
                    .get(w.bifurcation)
                    .map(|x| self.out_value(x.point.lambda));
                v["from"] = json!({
                    "branch": w.parent,
                    "bifurcation": w.bifurcation,
                    "value": value,
                });
            }
            if let Some(d) = Self::stopped_diagnostic(b) {
                v["stopped"] = json!({
                    "code": d.code.to_string(),
                    "message": d.message,
                    "help": d.help,
                });
            }
            branches.push(v);
        }
        let doc = json!({
            "param": self.spec.param.name(),
            "unit": self.unit,
            "branches": branches,
        });
        serde_json::to_string_pretty(&doc).unwrap_or_default()
    }

    /// One row per branch, point and mesh (`branch` counts from 0, the first branch).
    pub fn points_csv(&self) -> String {
        let mut s = format!(
            "branch,period,point,{},speed_rpm,stable,largest_multiplier,mesh,{},{},{},{},drive,open,back\n",
            self.spec.param.name(),
            self.dte_key("rms"),
            self.dte_key("p2p"),
            self.dte_key("min"),
            self.dte_key("max")
        );
        for (k, (period, b)) in self.branches().into_iter().enumerate() {
            for (i, p) in b.points.iter().enumerate() {
                let mu = p.multipliers.first().map_or(0.0, |m| m.norm());
                for (name, e) in self.mesh_names.iter().zip(&p.elements) {
                    s += &format!(
                        "{k},{period},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
                        i + 1,
                        self.out_value(p.lambda),
                        p.speed * 60.0 / TAU,
                        p.stable,
                        mu,
                        name,
                        e.rms / self.scale,
                        (e.max - e.min) / self.scale,
                        e.min / self.scale,
                        e.max / self.scale,
                        e.contact[0],
                        e.contact[1],
                        e.contact[2]
                    );
                }
            }
        }
        s
    }

    /// One row per bifurcation of every branch.
    pub fn bifurcations_csv(&self) -> String {
        let mut s = format!(
            "branch,period,kind,{},speed_rpm,multiplier_re,multiplier_im,mesh\n",
            self.spec.param.name()
        );
        for (k, (period, branch)) in self.branches().into_iter().enumerate() {
            for b in &branch.bifurcations {
                let mesh = match (b.kind, b.element) {
                    (Kind::Grazing, Some(e)) => {
                        self.element_names.get(e).cloned().unwrap_or_default()
                    }
                    _ => String::new(),
                };
                s += &format!(
                    "{k},{period},{},{},{},{},{},{}\n",
                    b.kind.name(),
                    self.out_value(b.point.lambda),
                    b.point.speed * 60.0 / TAU,
                    b.multiplier.re,
                    b.multiplier.im,
                    mesh
                );
            }
        }
        s
    }

    /// The text lines of `b`'s bifurcations and of why it stopped.
    fn render_bifurcations(&self, b: &Branch, unit: &str) -> String {
        let r = crate::render::number;
        let name = self.spec.param.name();
        let mut s = String::new();
        for x in &b.bifurcations {
            let mesh = match (x.kind, x.element) {
                (Kind::Grazing, Some(e)) => format!(
                    " (`{}`)",
                    self.element_names.get(e).cloned().unwrap_or_default()
                ),
                _ => String::new(),
            };
            let (re, im) = (x.multiplier.re, x.multiplier.im);
            let sign = if im < 0.0 { '-' } else { '+' };
            s += &format!(
                "{:<16} at {} = {}{unit}{mesh}, multiplier {} {sign} {}i (|mu| {})\n",
                x.kind.name(),
                name,
                r(self.out_value(x.point.lambda)),
                r(re),
                r(im.abs()),
                r(x.multiplier.norm())
            );
        }
        s
    }

    /// The text of why `b` stopped early (empty when it did not).
    fn render_stopped(b: &Branch) -> String {
        let mut s = String::new();
        if let Some(d) = Self::stopped_diagnostic(b) {
            s += &format!(
                "the branch stopped early: error[{}]: {}\n",
                d.code, d.message
            );
            if let Some(h) = &d.help {
                s += &format!(" = help: {h}\n");
            }
        }
        s
    }

    /// The text summary: the first branch, then every switched one.
    pub fn render(&self) -> String {
        let r = crate::render::number;
        let b = &self.branch;
        let name = self.spec.param.name();
        let unit = if self.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        let counts = |b: &Branch, period: usize| {
            format!(
                "{} points, period {period} ({} stable, {} unstable)",
                b.points.len(),
                b.points.iter().filter(|p| p.stable).count(),
                b.points.iter().filter(|p| !p.stable).count()
            )
        };
        let range = |b: &Branch| match (b.points.first(), b.points.last()) {
            (Some(a), Some(z)) => format!(
                "from {}{unit} to {}{unit}\n",
                r(self.out_value(a.lambda)),
                r(self.out_value(z.lambda))
            ),
            _ => String::new(),
        };
        let mut s = format!(
            "continuation over {name}: {}\n",
            counts(b, self.spec.period)
        );
        s += &range(b);
        s += &self.render_bifurcations(b, &unit);
        for (j, l) in self.probe_labels.iter().enumerate() {
            let peak = b
                .points
                .iter()
                .zip(&self.probes)
                .filter_map(|(p, st)| Some((p, st.get(j)?.max_abs)))
                .max_by(|a, b| a.1.total_cmp(&b.1));
            if let Some((p, v)) = peak {
                s += &format!(
                    "probe {}.{}: largest {} {} at {name} = {}{unit}\n",
                    l.name,
                    l.dof,
                    r(v),
                    l.unit,
                    r(self.out_value(p.lambda))
                );
            }
        }
        s += &Self::render_stopped(b);
        for (k, w) in self.switched.iter().enumerate() {
            let period = self.spec.period * w.multiple;
            let parent = if w.parent == 0 {
                b
            } else {
                &self.switched[w.parent - 1].branch
            };
            let at = parent
                .bifurcations
                .get(w.bifurcation)
                .map_or(String::new(), |x| {
                    format!(" at {name} = {}{unit}", r(self.out_value(x.point.lambda)))
                });
            s += &format!(
                "\nbranch {} (switched from branch {} at its period-doubling{at}): {}\n",
                k + 1,
                w.parent,
                counts(&w.branch, period)
            );
            s += &range(&w.branch);
            s += &self.render_bifurcations(&w.branch, &unit);
            s += &Self::render_stopped(&w.branch);
        }
        s
    }
}

/// Multipliers listed per point, largest first.
const MULTIPLIERS_SHOWN: usize = 6;
