//! `gear fit`: the fit of a model's `fit` block, printed for an engineer or as one JSON
//! document, and `--write`: the model with the fitted values, canonically formatted.

use super::solver::{Fitted, Problem, UNIDENTIFIED};
use super::spec::{fit_spec, FitSpec, Quantity};
use crate::diagnostics::Diagnostic;
use crate::pipeline::Compiled;
use crate::render::{number, quantity, significant};
use serde_json::{json, Value as Json};

/// What `gear fit` was asked.
pub(crate) struct FitArgs {
    /// The fit block to run (default the first).
    pub block: Option<String>,
    pub json: bool,
    /// Where to write the model with the fitted values.
    pub write: Option<std::path::PathBuf>,
}

/// Why `gear fit` gave no result.
pub(crate) enum FitError {
    /// The model's problem (exit 1).
    Model(Vec<Diagnostic>),
    /// The output file could not be written (exit 2).
    Io(String),
}

/// What a fit gives: the report for people, the JSON document and the model with the
/// fitted values (canonical text).
pub(crate) struct FitOutputs {
    pub text: String,
    pub json: String,
    pub model: String,
}

/// Fit the block `block` (the model's first when `None`) of `compiled`; its diagnostics
/// when the block, its names or a trial model fail.
pub(crate) fn fit_outputs(
    compiled: &Compiled,
    block: Option<&str>,
    progress: &dyn Fn(usize, usize),
) -> Result<FitOutputs, Vec<Diagnostic>> {
    let spec = fit_spec(&compiled.model, block).map_err(|d| vec![d])?;
    let problem = Problem {
        compiled,
        spec: &spec,
    };
    problem.validate()?;
    let fitted = problem.fit(progress).map_err(|d| vec![d])?;
    Ok(FitOutputs {
        text: render(&spec, &fitted),
        json: to_json(&spec, &fitted).to_string(),
        model: fitted_model_text(compiled, &spec, &fitted),
    })
}

/// Run the fit and return what to print.
pub(crate) fn run_fit(
    compiled: &Compiled,
    args: &FitArgs,
    progress: &dyn Fn(usize, usize),
) -> Result<String, FitError> {
    let out = fit_outputs(compiled, args.block.as_deref(), progress).map_err(FitError::Model)?;
    if let Some(path) = &args.write {
        crate::post::io::write_atomic(path, out.model.as_bytes())
            .map_err(|e| FitError::Io(format!("cannot write `{}`: {e}", path.display())))?;
    }
    Ok(if args.json { out.json } else { out.text })
}

fn percent(y: f64, t: f64) -> String {
    if t == 0.0 {
        return String::new();
    }
    format!("{:+.2} %", 100.0 * (y - t) / t.abs())
}

/// `d log(value) / d log(param)`: the share of a relative change of the param that the
/// target follows.
fn elasticity(f: &Fitted, i: usize, j: usize) -> f64 {
    let y = f.after.values[i];
    if y != 0.0 {
        f.jacobian[(i, j)] / y
    } else {
        f64::NAN
    }
}

fn table(rows: &[Vec<String>]) -> String {
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let width: Vec<usize> = (0..cols)
        .map(|c| {
            rows.iter()
                .filter_map(|r| r.get(c))
                .map(|s| s.chars().count())
                .max()
                .unwrap_or(0)
        })
        .collect();
    let mut out = String::new();
    for r in rows {
        let line: Vec<String> = r
            .iter()
            .enumerate()
            .map(|(c, s)| format!("{s:<w$}", w = width[c]))
            .collect();
        out.push_str("  ");
        out.push_str(line.join("  ").trim_end());
        out.push('\n');
    }
    out
}

fn params_table(spec: &FitSpec, f: &Fitted) -> String {
    let mut rows = vec![vec![
        "param".into(),
        "start".into(),
        "fitted".into(),
        "change".into(),
        "bounds".into(),
    ]];
    for (j, p) in spec.free.iter().enumerate() {
        let v = f.params[j];
        let at_bound = (v - p.lo).abs() <= 1e-9 * p.lo || (v - p.hi).abs() <= 1e-9 * p.hi;
        rows.push(vec![
            p.name.clone(),
            quantity(f.start[j], p.dim),
            quantity(v, p.dim),
            format!("x {}", significant(v / f.start[j], 4)),
            format!(
                "{} .. {}{}",
                quantity(p.lo, p.dim),
                quantity(p.hi, p.dim),
                if at_bound { "  (at a bound)" } else { "" }
            ),
        ]);
    }
    table(&rows)
}

fn targets_table(spec: &FitSpec, f: &Fitted) -> String {
    let mut rows = vec![vec![
        "target".into(),
        "measured".into(),
        "before".into(),
        "".into(),
        "after".into(),
        "".into(),
        "weight".into(),
        "paired with".into(),
    ]];
    for (i, t) in spec.targets.iter().enumerate() {
        let u = t.unit();
        let show = |v: f64| {
            if u.is_empty() {
                number(v)
            } else {
                format!("{} {u}", number(v))
            }
        };
        let paired = match (&t.quantity, f.after.pairs[i]) {
            (Quantity::Frequency { speed: None, .. }, Some(k)) => {
                format!("mode {}: {}", k + 1, f.after.descriptions[i])
            }
            (Quantity::Frequency { speed: Some(_), .. }, Some(k)) => {
                format!("mode {} at the speed: {}", k + 1, f.after.descriptions[i])
            }
            (Quantity::CriticalSpeed { .. }, Some(k)) => {
                format!(
                    "mode {} at the crossing: {}",
                    k + 1,
                    f.after.descriptions[i]
                )
            }
            _ => String::new(),
        };
        rows.push(vec![
            t.label(),
            show(t.value),
            show(f.before.values[i]),
            percent(f.before.values[i], t.value),
            show(f.after.values[i]),
            percent(f.after.values[i], t.value),
            number(t.weight),
            paired,
        ]);
    }
    table(&rows)
}

fn matrix_table(names: &[String], cols: &[String], cell: impl Fn(usize, usize) -> f64) -> String {
    let mut rows = vec![std::iter::once(String::new())
        .chain(cols.iter().cloned())
        .collect::<Vec<_>>()];
    for (i, n) in names.iter().enumerate() {
        rows.push(
            std::iter::once(n.clone())
                .chain((0..cols.len()).map(|j| {
                    let v = cell(i, j);
                    if v.is_finite() {
                        format!("{v:+.3}")
                    } else {
                        "-".into()
                    }
                }))
                .collect(),
        );
    }
    table(&rows)
}

/// The combinations of log params the targets do not determine, in words.
fn unidentified(spec: &FitSpec, f: &Fitted) -> Vec<(f64, Vec<(String, f64)>)> {
    let smax = f.singular.iter().copied().fold(0.0, f64::max);
    (0..f.singular.len())
        .filter(|&k| f.singular[k].is_nan() || f.singular[k] <= UNIDENTIFIED * smax)
        .map(|k| {
            let terms = spec
                .free
                .iter()
                .enumerate()
                .map(|(j, p)| (p.name.clone(), f.directions[(j, k)]))
                .filter(|(_, c)| c.abs() >= 1e-3)
                .collect();
            (f.singular[k], terms)
        })
        .collect()
}

fn render(spec: &FitSpec, f: &Fitted) -> String {
    let mut out = format!(
        "fit `{}`: {} free params, {} targets; {} ({}) after {} iterations (weighted sum of squares {} -> {})\n\n",
        spec.name,
        spec.free.len(),
        spec.targets.len(),
        if f.converged { "converged" } else { "NOT converged" },
        f.stop.reason(),
        f.iterations,
        number(2.0 * f.cost_before),
        number(2.0 * f.cost_after)
    );
    out.push_str(&params_table(spec, f));
    out.push('\n');
    out.push_str(&targets_table(spec, f));
    let names: Vec<String> = spec.free.iter().map(|p| p.name.clone()).collect();
    let labels: Vec<String> = spec.targets.iter().map(|t| t.label()).collect();
    out.push_str("\nsensitivity d log(target) / d log(param) at the fit:\n");
    out.push_str(&matrix_table(&labels, &names, |i, j| elasticity(f, i, j)));
    let sv: Vec<String> = f.singular.iter().map(|s| significant(*s, 4)).collect();
    out.push_str(&format!(
        "\nsingular values of the weighted Jacobian (in log params): {}\n",
        sv.join(", ")
    ));
    let missing = unidentified(spec, f);
    if missing.is_empty() {
        out.push_str("  every free param is identified by the targets\n");
    }
    for (s, terms) in &missing {
        let combo: Vec<String> = terms
            .iter()
            .map(|(n, c)| format!("{c:+.3} log {n}"))
            .collect();
        out.push_str(&format!(
            "  NOT IDENTIFIED: the targets do not determine {} (singular value {}); the fit chose one of many equally good values\n",
            combo.join(" "),
            significant(*s, 3)
        ));
    }
    out.push_str("\ncorrelation of the fitted params:\n");
    out.push_str(&matrix_table(&names, &names, |a, b| f.correlation[(a, b)]));
    for (a, b) in (0..names.len()).flat_map(|a| (a + 1..names.len()).map(move |b| (a, b))) {
        if f.correlation[(a, b)].abs() > 0.99 {
            out.push_str(&format!(
                "  `{}` and `{}` correlate at {:+.3}: the targets see them only together\n",
                names[a],
                names[b],
                f.correlation[(a, b)]
            ));
        }
    }
    for s in &f.switches {
        out.push_str(&format!(
            "pair switch at iteration {}: {} now paired with mode {} (was mode {})\n",
            s.iteration,
            spec.targets[s.target].label(),
            s.to,
            s.from
        ));
    }
    out
}

fn finite(v: f64) -> Json {
    if v.is_finite() {
        json!(v)
    } else {
        Json::Null
    }
}

fn to_json(spec: &FitSpec, f: &Fitted) -> Json {
    let params: Vec<Json> = spec
        .free
        .iter()
        .enumerate()
        .map(|(j, p)| {
            json!({
                "name": p.name,
                "unit": p.dim.si_unit(),
                "start": p.start,
                "fitted": f.params[j],
                "lower": p.lo,
                "upper": p.hi,
            })
        })
        .collect();
    let targets: Vec<Json> = spec
        .targets
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let (kind, mesh, mode) = match &t.quantity {
                Quantity::Frequency { pairing, .. } => ("frequency", None, Some(pairing.order)),
                Quantity::CriticalSpeed { pairing, of, .. } => {
                    ("critical_speed", of.clone(), Some(pairing.order))
                }
                Quantity::MeshForce { mesh } => ("mesh_force", Some(mesh.clone()), None),
                Quantity::LoadShare { mesh } => ("load_share", Some(mesh.clone()), None),
            };
            let speed_rpm = match &t.quantity {
                Quantity::Frequency { speed: Some(w), .. } => Some(w * 60.0 / (2.0 * std::f64::consts::PI)),
                _ => None,
            };
            let rel = |y: f64| finite(t.weight * (y - t.value) / t.scale());
            json!({
                "kind": kind,
                "label": t.label(),
                "mesh": mesh,
                "mode": mode,
                "speed_rpm": speed_rpm,
                "unit": t.unit(),
                "measured": t.value,
                "weight": t.weight,
                "before": finite(f.before.values[i]),
                "after": finite(f.after.values[i]),
                "residual_before": rel(f.before.values[i]),
                "residual_after": rel(f.after.values[i]),
                "paired_mode_before": f.before.pairs[i].map(|k| k + 1),
                "paired_mode_after": f.after.pairs[i].map(|k| k + 1),
                "paired_description": f.after.pairs[i].map(|_| f.after.descriptions[i].clone()),
                "sensitivity": (0..spec.free.len()).map(|j| finite(elasticity(f, i, j))).collect::<Vec<_>>(),
            })
        })
        .collect();
    let n = spec.free.len();
    let correlation: Vec<Vec<Json>> = (0..n)
        .map(|a| (0..n).map(|b| finite(f.correlation[(a, b)])).collect())
        .collect();
    let unidentified: Vec<Json> = unidentified(spec, f)
        .into_iter()
        .map(|(s, terms)| {
            json!({
                "singular_value": s,
                "direction": terms.into_iter().map(|(n, c)| json!({"param": n, "coefficient": c})).collect::<Vec<_>>(),
            })
        })
        .collect();
    let switches: Vec<Json> = f
        .switches
        .iter()
        .map(|s| json!({"iteration": s.iteration, "target": spec.targets[s.target].label(), "from_mode": s.from, "to_mode": s.to}))
        .collect();
    json!({
        "fit": spec.name,
        "converged": f.converged,
        "stop": f.stop.reason(),
        "iterations": f.iterations,
        "sum_of_squares_before": 2.0 * f.cost_before,
        "sum_of_squares_after": 2.0 * f.cost_after,
        "params": params,
        "targets": targets,
        "singular_values": f.singular.iter().map(|s| finite(*s)).collect::<Vec<_>>(),
        "unidentified": unidentified,
        "correlation": correlation,
        "pair_switches": switches,
    })
}

/// The model's canonical text with each free param's value replaced by its fit, the old
/// value kept in a comment.
fn fitted_model_text(compiled: &Compiled, spec: &FitSpec, f: &Fitted) -> String {
    let text = compiled.canonical_text();
    let mut out = String::with_capacity(text.len());
    for line in text.split_inclusive('\n') {
        let fitted = spec.free.iter().enumerate().find(|(_, p)| {
            line.strip_prefix("param ")
                .and_then(|r| r.strip_prefix(p.name.as_str()))
                .is_some_and(|r| r.trim_start().starts_with('='))
        });
        let Some((j, p)) = fitted else {
            out.push_str(line);
            continue;
        };
        let (v, unit) = crate::render::readable(f.params[j], p.dim);
        let value = if unit.is_empty() {
            significant(v, 10)
        } else {
            format!("{} {unit}", significant(v, 10))
        };
        let old = line
            .split_once(" //")
            .map(|(_, c)| format!("; {}", c.trim()))
            .unwrap_or_default();
        out.push_str(&format!(
            "param {} = {value} // fitted by `gear fit` ({}), was {}{old}\n",
            p.name,
            spec.name,
            quantity(f.start[j], p.dim)
        ));
    }
    crate::fmt::format_source(&out).unwrap_or(out)
}

#[cfg(test)]
pub(super) fn render_for_tests(spec: &FitSpec, f: &Fitted) -> String {
    render(spec, f)
}
