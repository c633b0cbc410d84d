//! `gear continue`: the command's logic (the command line only parses flags and prints).

use std::path::{Path, PathBuf};

use super::error::{whole_period, ContinueError};
use super::model::{continue_model, ContinueResult, ContinueSpec};
use crate::analysis::{Analysis, ContinueSettings, Integrator, ProbeName, SweepParam};
use crate::pipeline::Compiled;
use crate::plot::continuation::{continuation_curves, BranchCurve, Mark, MarkShape, Overlay};
use crate::plot::Figure;

/// The flags of `gear continue`, as given (values with their units as text).
#[derive(Debug, Clone, Default)]
pub struct ContinueArgs {
    pub param: Option<String>,
    pub from: Option<String>,
    pub to: Option<String>,
    pub start: Option<String>,
    /// Mesh periods per orbit, as given (a whole number).
    pub period: Option<String>,
    pub max_points: Option<usize>,
    pub integrator: Option<Integrator>,
    pub points_per_cycle: Option<usize>,
    pub dimensionless: bool,
    pub out: Option<PathBuf>,
    pub overlay: Option<PathBuf>,
    pub json: bool,
    /// `--probe` names (repeatable).
    pub probes: Vec<String>,
    /// `--switch`: follow the period-2N branches of the period doublings.
    pub switch: bool,
    /// `--switch-depth K`: levels of switching (implies `--switch`).
    pub switch_depth: Option<usize>,
}

fn value_of(
    text: &Option<String>,
    flag: &str,
    dim: crate::units::Dim,
) -> Result<Option<f64>, ContinueError> {
    text.as_deref()
        .map(|t| {
            crate::quantity_arg(t, dim).map_err(|e| ContinueError::Usage(format!("--{flag} {e}")))
        })
        .transpose()
}

/// The dimension of `param`'s values; a name that is no param of the model is E1093.
fn param_dim(model: &Compiled, param: &SweepParam) -> Result<crate::units::Dim, ContinueError> {
    if let SweepParam::Param(name) = param {
        if !model.model.params.contains_key(name) {
            let params: Vec<String> = model.model.params.keys().cloned().collect();
            let builtin = ["speed", "frequency_ratio"];
            let suggestion = crate::diagnostics::did_you_mean(
                name,
                params.iter().map(String::as_str).chain(builtin),
            )
            .map(str::to_string);
            return Err(ContinueError::UnknownParam {
                name: name.clone(),
                params,
                suggestion,
            });
        }
    }
    crate::lower::analysis::param_dim(&model.model, param).map_err(ContinueError::Usage)
}

/// `--period`'s text: a whole number of mesh periods (E1094 otherwise).
fn period_of(text: &Option<String>) -> Result<Option<usize>, ContinueError> {
    let Some(t) = text.as_deref() else {
        return Ok(None);
    };
    let v: f64 = t.trim().parse().map_err(|_| {
        ContinueError::Usage(format!(
            "--period `{t}`: give a whole number of mesh periods (1, 2, ...)"
        ))
    })?;
    whole_period(v).map(Some)
}

/// The block settings of `model`'s first `continue` analysis, if it has one.
fn block_settings(model: &Compiled) -> Option<ContinueSettings> {
    match crate::lower::analysis::first_of(&model.model, "continue") {
        Some(Analysis::Continue(s)) => Some(s),
        _ => None,
    }
}

/// The spec of `args` for `model`: the flags laid over the model's first `continue`
/// block, defaults applied.
pub fn continue_spec(model: &Compiled, args: &ContinueArgs) -> Result<ContinueSpec, ContinueError> {
    let block = block_settings(model).unwrap_or_default();
    let param = args
        .param
        .as_deref()
        .map(SweepParam::parse)
        .or_else(|| block.param.clone())
        .ok_or_else(|| {
            ContinueError::Usage("give --param (speed, frequency_ratio or a param's name)".into())
        })?;
    let dim = param_dim(model, &param)?;
    let flags = ContinueSettings {
        param: args.param.as_deref().map(SweepParam::parse),
        from: value_of(&args.from, "from", dim)?,
        to: value_of(&args.to, "to", dim)?,
        start: value_of(&args.start, "start", dim)?,
        period: period_of(&args.period)?,
        max_points: args.max_points,
        integrator: args.integrator,
        points_per_cycle: args.points_per_cycle,
        dimensionless: args.dimensionless,
        probes: args.probes.iter().map(|p| ProbeName::flag(p)).collect(),
        switch: args.switch,
        switch_depth: args.switch_depth,
    };
    spec_of(model, &flags.over(&block))
}

/// The spec of `settings` (a block's, or flags laid over one) for `model`.
pub(crate) fn spec_of(
    model: &Compiled,
    settings: &ContinueSettings,
) -> Result<ContinueSpec, ContinueError> {
    if let Some(p) = &settings.param {
        param_dim(model, p)?;
    }
    settings.resolve().map_err(ContinueError::Usage)
}

/// A `continue` block of `gear run`: the branch, its files written into `dir` when
/// given.
pub(crate) fn run_block(
    model: &Compiled,
    settings: &ContinueSettings,
    dir: Option<&Path>,
    on_point: &dyn Fn(usize, usize),
) -> Result<ContinueResult, ContinueError> {
    let spec = spec_of(model, settings)?;
    let total = spec.max_points;
    let r = continue_model(model, &spec, &|k| on_point(k, total))?;
    if let Some(dir) = dir {
        write_files(&r, dir, None).map_err(ContinueError::Io)?;
    }
    Ok(r)
}

/// Runs `gear continue` on `model`: the text (or JSON) to print; with `--out`, the
/// files written once the branch is complete (nothing is written on failure).
pub fn run_continue(
    model: &Compiled,
    args: &ContinueArgs,
    on_point: &dyn Fn(usize, usize),
) -> Result<String, ContinueError> {
    let spec = continue_spec(model, args)?;
    let overlay = match &args.overlay {
        Some(dir) => Some(read_overlay(dir, &spec)?),
        None => None,
    };
    let total = spec.max_points;
    let r = continue_model(model, &spec, &|k| on_point(k, total))?;
    if let Some(dir) = &args.out {
        write_files(&r, dir, overlay.as_ref()).map_err(ContinueError::Io)?;
    }
    Ok(if args.json { r.to_json() } else { r.render() })
}

/// A sweep's steps from its `--out` folder: (label, values, RMS per mesh, max per mesh).
type OverlayData = Vec<(String, Vec<f64>, Vec<Vec<f64>>, Vec<Vec<f64>>)>;

/// The sweep's steps in `dir` to draw over the branch of `spec`. The sweep must be over
/// the same parameter in the unit the branch is drawn in (rpm for speed, the plain or
/// SI value otherwise: its CSV's third column names it), and dimensionless exactly when
/// the branch is: otherwise its steps would be drawn on another axis or scale.
fn read_overlay(dir: &Path, spec: &ContinueSpec) -> Result<OverlayData, ContinueError> {
    let path = dir.join("sweep.csv");
    let text = std::fs::read_to_string(&path).map_err(|e| {
        ContinueError::Io(format!("--overlay: cannot read `{}`: {e}", path.display()))
    })?;
    let header: Vec<&str> = text.lines().next().unwrap_or("").split(',').collect();
    let want = match spec.param {
        SweepParam::Speed => "speed_rpm".to_string(),
        ref p => p.name().to_string(),
    };
    let found = header.get(2).copied().unwrap_or("");
    if found != want {
        return Err(ContinueError::Usage(format!(
            "--overlay: the sweep in `{}` is over `{found}`, the branch over `{want}`: its steps would be drawn on the wrong axis; give the --out folder of a sweep over {} (a param sweep with --from and --to without a unit, in SI)",
            dir.display(),
            spec.param.name(),
        )));
    }
    let metres = header.iter().any(|h| h.ends_with("dte_m"));
    if metres == spec.dimensionless {
        let (sweep, branch) = if metres {
            ("with DTE in metres", "--dimensionless")
        } else {
            ("with --dimensionless", "in metres")
        };
        return Err(ContinueError::Usage(format!(
            "--overlay: the sweep in `{}` was run {sweep} and the branch is asked {branch}: give --dimensionless to both or to neither",
            dir.display()
        )));
    }
    read_steps(&text).map_err(|e| ContinueError::Io(format!("--overlay `{}`: {e}", path.display())))
}

/// The steps of a sweep CSV's text, per direction, as drawn over a branch.
fn read_steps(text: &str) -> Result<OverlayData, String> {
    let (up, down) = crate::sweep::read_csv(text, &Default::default())?;
    let mut out = Vec::new();
    for (label, steps) in [("up sweep", up), ("down sweep", down)] {
        if steps.is_empty() {
            continue;
        }
        let meshes = steps[0].meshes.len();
        let values = steps.iter().map(|s| s.value).collect();
        let per = |f: &dyn Fn(&crate::sweep::MeshStep) -> f64| -> Vec<Vec<f64>> {
            (0..meshes)
                .map(|i| {
                    steps
                        .iter()
                        .map(|s| s.meshes.get(i).map_or(f64::NAN, f))
                        .collect()
                })
                .collect()
        };
        out.push((
            label.to_string(),
            values,
            per(&|m| m.rms_dte_m),
            per(&|m| m.max_dte_m),
        ));
    }
    Ok(out)
}

fn write_files(
    r: &ContinueResult,
    dir: &Path,
    overlay: Option<&OverlayData>,
) -> Result<(), String> {
    let mut files = vec![
        ("continue.json", r.to_json()),
        ("points.csv", r.points_csv()),
        ("bifurcations.csv", r.bifurcations_csv()),
    ];
    if !r.probe_labels.is_empty() {
        files.push(("probes.csv", r.probes_csv()));
    }
    // A branch of a model without meshes or clearances (a rotor with an unbalance) has
    // no DTE to draw; its points are in continue.json and points.csv.
    if !r.mesh_names.is_empty() {
        files.push(("rms_dte.svg", plot(r, overlay, false)?));
        files.push(("max_dte.svg", plot(r, overlay, true)?));
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create `{}`: {e}", dir.display()))?;
    for (name, text) in files {
        let p = dir.join(name);
        crate::post::write_atomic(&p, text.as_bytes())
            .map_err(|e| format!("cannot write `{}`: {e}", p.display()))?;
    }
    Ok(())
}

/// The figure of the RMS (or, with `max`, the largest) DTE of every mesh.
/// One curve of a continuation figure: label, parameter values, DTE values, stability.
type Series = (String, Vec<f64>, Vec<f64>, Vec<bool>);

fn plot(r: &ContinueResult, overlay: Option<&OverlayData>, max: bool) -> Result<String, String> {
    let (factor, unit) = if r.spec.dimensionless {
        (1.0 / r.scale, "")
    } else {
        (1e6, " (µm)")
    };
    let pick = |e: &super::shooting::ElementStats| if max { e.max } else { e.rms };
    // Per branch and mesh: its label (the mesh, with the period on a switched branch),
    // parameter values, DTE values and stability; each its own colour.
    let mut series: Vec<Series> = Vec::new();
    for (k, (period, b)) in r.branches().into_iter().enumerate() {
        let param: Vec<f64> = b.points.iter().map(|p| r.out_value(p.lambda)).collect();
        let stable: Vec<bool> = b.points.iter().map(|p| p.stable).collect();
        for (i, m) in r.mesh_names.iter().enumerate() {
            let values = b
                .points
                .iter()
                .map(|p| p.elements.get(i).map_or(f64::NAN, |e| pick(e) * factor))
                .collect();
            let label = if k == 0 {
                m.clone()
            } else {
                format!("{m} (period {period})")
            };
            series.push((label, param.clone(), values, stable.clone()));
        }
    }
    let curves: Vec<BranchCurve<'_>> = series
        .iter()
        .filter(|s| !s.1.is_empty())
        .map(|(m, param, v, stable)| BranchCurve {
            mesh: m,
            param,
            values: v,
            stable,
        })
        .collect();
    let marks: Vec<Mark> = r
        .branches()
        .into_iter()
        .flat_map(|(_, b)| b.bifurcations.iter())
        .filter_map(|x| {
            let e = x.point.elements.first()?;
            use super::bifurcation::Kind;
            Some(Mark {
                param: r.out_value(x.point.lambda),
                value: pick(e) * factor,
                shape: match x.kind {
                    Kind::Fold => MarkShape::Cross,
                    Kind::BranchPoint => MarkShape::Diamond,
                    Kind::PeriodDoubling => MarkShape::Triangle,
                    Kind::NeimarkSacker => MarkShape::Square,
                    Kind::Grazing => MarkShape::Ring,
                },
                label: x.kind.name(),
            })
        })
        .collect();
    let sweep_values: Vec<(String, &Vec<f64>, Vec<f64>)> = overlay
        .into_iter()
        .flatten()
        .map(|(label, x, rms, mx)| {
            // A dimensionless sweep's steps are already in half backlashes.
            let to_shown = if r.spec.dimensionless { 1.0 } else { factor };
            let series = if max { mx } else { rms };
            let first = series
                .first()
                .map_or_else(Vec::new, |s| s.iter().map(|v| v * to_shown).collect());
            (
                format!(
                    "{label} ({})",
                    r.mesh_names.first().map_or("", |s| s.as_str())
                ),
                x,
                first,
            )
        })
        .collect();
    let overlays: Vec<Overlay<'_>> = sweep_values
        .iter()
        .map(|(l, x, y)| Overlay {
            label: l,
            param: x,
            values: y,
        })
        .collect();
    let what = if max { "Largest DTE" } else { "RMS DTE" };
    let unit_x = if r.unit.is_empty() {
        String::new()
    } else {
        format!(" ({})", r.unit)
    };
    let fig = Figure::new(
        &if r.switched.is_empty() {
            format!("{what} along the period-{} branch", r.spec.period)
        } else {
            format!(
                "{what} along the period-{} branch and its period-doubled ones",
                r.spec.period
            )
        },
        &format!("{}{unit_x}", r.spec.param.name()),
        &format!("{what}{unit}"),
    )
    .of_model(r.title.as_deref());
    continuation_curves(&fig, &curves, &marks, &overlays).map_err(|e| e.to_string())
}
