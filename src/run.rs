//! `gear run`: every `analysis` block of a model, in source order, each with its
//! settings, results in one subdirectory per analysis (`result.json` and the files of
//! the analysis: Campbell diagram, simulation CSV and figures, sweep files).
//!
//! The analyses are the typed values lowering made of the blocks
//! ([`crate::analysis::Analysis`]); the single commands run the same functions
//! (`static_analysis`, `modes_analysis`, `campbell_analysis`,
//! `simulate_analysis`) with their flags laid over the same settings, so an analysis
//! fails with the same diagnostics in both.

use crate::analysis::{
    Analysis, CampbellSettings, ModesSettings, NamedAnalysis, SimulateSettings, StaticSettings,
};
use crate::assemble::System;
use crate::diagnostics::{codes, Diagnostic, IntoDiagnostics};
use crate::pipeline::Compiled;
use crate::results::{sanitize, sweep_to, write_simulation, Progress};
use crate::simulate::SimulateResult;
use crate::solve::campbell::CampbellResult;
use crate::sweep::{sweep_spec, SweepError, SweepSettings};
use std::path::{Path, PathBuf};

/// What an analysis gave: its text report, its JSON document and the warnings of the run.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The report printed for people.
    pub text: String,
    /// The JSON document (`--json`).
    pub json: String,
    /// The warnings of the run.
    pub warnings: Vec<Diagnostic>,
}

/// One analysis of `gear run` and what it gave.
#[derive(Debug)]
pub struct Finished {
    /// The analysis block's name.
    pub name: String,
    /// The block's `type`.
    pub kind: &'static str,
    /// What it gave, or why it gave nothing.
    pub result: Result<Outcome, RunError>,
}

/// Why an analysis, or `gear run` as a whole, gave no result.
#[derive(Debug)]
pub enum RunError {
    /// `gear run` on a model without an `analysis` block.
    NoAnalysis,
    /// The output directory could not be created.
    CreateDir(PathBuf, std::io::Error),
    /// An output file could not be written.
    Write(PathBuf, std::io::Error),
    /// A setting out of its range, or a run beyond the limits (exit 2).
    Usage(String),
    /// The model or its solution failed: diagnostics (exit 1).
    Failed(Vec<Diagnostic>),
    /// A sweep's settings, steps or files (exit codes as `gear sweep`).
    Sweep(SweepError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::NoAnalysis => f.write_str("the model has no `analysis` block"),
            RunError::CreateDir(p, e) => write!(f, "cannot create `{}`: {e}", p.display()),
            RunError::Write(p, e) => write!(f, "cannot write `{}`: {e}", p.display()),
            RunError::Usage(m) => f.write_str(m),
            RunError::Failed(d) => {
                let msgs: Vec<String> = d
                    .iter()
                    .map(|d| format!("{}: {}", d.code, d.message))
                    .collect();
                f.write_str(&msgs.join("; "))
            }
            RunError::Sweep(e) => write!(f, "{e}"),
        }
    }
}

/// The errors of the solvers and of the time response are diagnostics of the analysis.
macro_rules! failed_from {
    ($($t:ty),*) => {$(
        impl From<$t> for RunError {
            fn from(e: $t) -> RunError {
                RunError::Failed(e.into_diagnostics())
            }
        }
    )*};
}
failed_from!(
    Vec<Diagnostic>,
    crate::solve::SolveError,
    crate::solve::SolverError,
    crate::simulate::SimulateError
);

impl IntoDiagnostics for RunError {
    fn into_diagnostics(self) -> Vec<Diagnostic> {
        match self {
            RunError::Failed(d) => d,
            RunError::Sweep(e) => e.into_diagnostics(),
            e => vec![Diagnostic::error(codes::UNCODED, e.to_string())],
        }
    }
}

impl RunError {
    /// The diagnostics of the error, which stays where it is (a [`Finished`] keeps it).
    pub fn diagnostics(&self) -> Vec<Diagnostic> {
        match self {
            RunError::Failed(d) | RunError::Sweep(SweepError::Model(_, d)) => d.clone(),
            e => vec![Diagnostic::error(codes::UNCODED, e.to_string())],
        }
    }
    /// The exit code: 1 when the model or its solution failed, 2 for a usage or I/O error.
    pub fn exit_code(&self) -> u8 {
        match self {
            RunError::Failed(_) => 1,
            RunError::Sweep(e) => e.exit_code(),
            _ => 2,
        }
    }
}

/// `sys` at `speed` (rad/s), or `sys` itself at the model's speed; a speed outside a
/// bearing's coefficient table is refused (E1101).
fn at_speed(sys: &System, speed: Option<f64>) -> Result<std::borrow::Cow<'_, System>, RunError> {
    match speed {
        Some(w) => {
            within_tables(sys, w, w)?;
            Ok(std::borrow::Cow::Owned(sys.at_speed(w)))
        }
        None => Ok(std::borrow::Cow::Borrowed(sys)),
    }
}

/// E1101 when a reference speed in `lo..=hi` (rad/s) turns a bearing's shaft outside its
/// coefficient table: the ends are checked, and zero when the range holds it (tables
/// are over the shaft speed's magnitude, linear in the reference speed).
pub(crate) fn within_tables(sys: &System, lo: f64, hi: f64) -> Result<(), RunError> {
    let zero = (lo < 0.0 && hi > 0.0).then_some(0.0);
    match [lo, hi]
        .into_iter()
        .chain(zero)
        .find_map(|w| sys.speed_outside_tables(w))
    {
        Some(d) => Err(RunError::Failed(vec![d])),
        None => Ok(()),
    }
}

/// The static analysis of `sys` with `settings`.
pub(crate) fn static_analysis(
    sys: &System,
    settings: &StaticSettings,
) -> Result<crate::solve::static_::StaticResult, RunError> {
    let at = at_speed(sys, settings.speed)?;
    Ok(crate::solve::static_::static_solve(&at)?)
}

/// The modal analysis of `sys` with `settings`.
pub(crate) fn modes_analysis(
    sys: &System,
    settings: &ModesSettings,
) -> Result<crate::solve::modes::ModesResult, RunError> {
    let (speed, opts) = settings.resolve();
    let at = at_speed(sys, speed)?;
    let mut r = crate::solve::modes::modes(&at, &opts)?;
    if settings.shapes {
        r.add_shapes(&at);
    }
    Ok(r)
}

/// The files of `gear modes --out`: `mode_shapes.csv` and a deflected-shape plot per
/// mode (`mode_N.svg`).
pub(crate) fn write_modes(
    dir: &Path,
    sys: &System,
    r: &crate::solve::modes::ModesResult,
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    crate::post::write_atomic(&dir.join("mode_shapes.csv"), r.shapes_csv(sys).as_bytes())?;
    crate::results::write_mode_shapes(dir, sys, r)
}

/// The Campbell diagram of `sys` with `settings` (the range ends at the model's speed
/// when not given).
pub(crate) fn campbell_analysis(
    sys: &System,
    settings: &CampbellSettings,
) -> Result<CampbellResult, RunError> {
    let opts = settings.resolve(sys.speed).map_err(RunError::Usage)?;
    crate::limits::check_campbell(sys.n(), opts.steps, opts.count).map_err(RunError::Usage)?;
    within_tables(
        sys,
        opts.from_rpm.min(opts.to_rpm) * std::f64::consts::PI / 30.0,
        opts.from_rpm.max(opts.to_rpm) * std::f64::consts::PI / 30.0,
    )?;
    Ok(crate::solve::campbell::campbell(sys, &opts)?)
}

/// A time response of `sys` with `settings`, and the warning W1015 when the response has
/// not settled.
pub(crate) fn simulate_analysis(
    sys: &System,
    settings: &SimulateSettings,
) -> Result<(SimulateResult, Vec<Diagnostic>), RunError> {
    let run = settings.resolve().map_err(RunError::Usage)?;
    let at_run_speed = at_speed(sys, run.speed)?;
    let dm = crate::simulate::dynamic_model(sys, at_run_speed.speed)?;
    let probes = crate::probe::resolve(&sys.graph, &run.probes)?;
    // Bearing-force probes read the bearing's coefficients at the run's speed.
    let probes = crate::probe::quantities(&at_run_speed, &probes);
    let mesh_frequency = crate::simulate::cycle_frequency(&dm).unwrap_or(0.0);
    // The slowest mode of the linearised system sets the discard of `--discard auto`
    // and the warning W1015 (one eigenproblem, only where a mesh cycle counts the time).
    let slowest = (mesh_frequency > 0.0)
        .then(|| crate::simulate::slowest_mode(&at_run_speed))
        .flatten();
    let mut opts = run.options;
    if run.auto_discard && mesh_frequency > 0.0 {
        let where_ = format!(
            "at {} rpm",
            crate::render::number(dm.speed * 60.0 / (2.0 * std::f64::consts::PI))
        );
        let n = crate::simulate::auto_discard(
            slowest,
            mesh_frequency,
            opts.keep_cycles,
            opts.points_per_cycle,
            1,
            &where_,
        )?;
        opts.cycles = n + opts.keep_cycles;
    }
    let size = crate::limits::Integration {
        ndof: dm.system.ndof(),
        meshes: dm.meshes.len(),
        cycles: opts.cycles,
        points_per_cycle: opts.points_per_cycle,
        keep_cycles: opts.keep_cycles,
    };
    crate::limits::check_integration("the simulation", &size).map_err(RunError::Usage)?;
    // Dimensionless runs (single-mesh models): the scales from the dynamic system, checked
    // before the run.
    let scales = if run.dimensionless {
        Some(crate::simulate::dimensionless_scales(&dm).map_err(|d| vec![d])?)
    } else {
        None
    };
    let mut r = crate::simulate::simulate_probed(&dm, None, &opts, &probes)?;
    if run.floquet {
        if let Some((q, v)) = &r.end_state {
            let end_time = r.cycles as f64 * r.step_s * r.points_per_cycle as f64;
            r.floquet = Some(crate::continuation::settled::settled_orbit(
                &dm,
                opts.integrator,
                opts.points_per_cycle,
                (q, v),
                end_time,
                None,
            ));
        }
    }
    r.reduction = crate::simulate::reduction_estimate(&at_run_speed, &dm)?;
    r.title = sys.graph.title.clone();
    if let Some(s) = &scales {
        r.make_dimensionless(s);
    }
    let discarded = opts.cycles.saturating_sub(opts.keep_cycles);
    let warnings = (mesh_frequency > 0.0)
        .then(|| crate::simulate::unsettled_warning(slowest, mesh_frequency, discarded))
        .flatten()
        .map(|w| Diagnostic::warning(codes::UNSETTLED, w));
    Ok((r, warnings.into_iter().collect()))
}

/// The steady-state frequency response of `settings` (`gear response`, a `response`
/// block), its CSV and Bode plots written into `dir` when given; `progress` is told
/// each speed.
pub fn response_analysis(
    sys: &System,
    settings: &crate::analysis::ResponseSettings,
    dir: Option<&Path>,
    progress: &dyn Progress,
) -> Result<Outcome, RunError> {
    let speeds = settings.speeds(sys.speed).map_err(RunError::Usage)?;
    for &w in &speeds {
        within_tables(sys, w, w)?;
    }
    let harmonics = settings.harmonics().map_err(RunError::Usage)?;
    let names = if settings.probes.is_empty() {
        default_probes(sys)
    } else {
        settings.probes.clone()
    };
    let targets = crate::probe::resolve(&sys.graph, &names)?;
    let probes = crate::probe::quantities(sys, &targets);
    let run = crate::response::ResponseRun {
        speeds: &speeds,
        probes: &probes,
        harmonics,
    };
    progress.start(speeds.len() as u64, 0);
    let r = crate::response::response(sys, &run, &mut || progress.step())?;
    progress.finish();
    if let Some(d) = dir {
        crate::results::write_response(d, &r).map_err(|e| RunError::Write(d.to_path_buf(), e))?;
    }
    Ok(Outcome {
        text: r.render(),
        json: r.to_json(),
        warnings: Vec::new(),
    })
}

/// The probes of a response that names none: the nodes that carry an unbalance or a
/// harmonic force.
fn default_probes(sys: &System) -> Vec<crate::analysis::ProbeName> {
    let g = &sys.graph;
    let mut nodes: Vec<usize> = g.unbalances.iter().map(|u| u.node).collect();
    nodes.extend(
        g.forces
            .iter()
            .filter(|f| f.harmonic.amplitude != 0.0)
            .map(|f| f.node),
    );
    nodes.sort_unstable();
    nodes.dedup();
    nodes
        .into_iter()
        .map(|n| crate::analysis::ProbeName::flag(&g.nodes[n].name))
        .collect()
}

/// One analysis, its files written into `dir` when given.
fn run_one(
    compiled: &Compiled,
    analysis: &Analysis,
    dir: Option<&Path>,
    progress: &dyn Progress,
) -> Result<Outcome, RunError> {
    let sys = &compiled.system;
    let plain = |text: String, json: String| Outcome {
        text,
        json,
        warnings: Vec::new(),
    };
    match analysis {
        Analysis::Static(s) => static_analysis(sys, s).map(|r| plain(r.render(), r.to_json())),
        Analysis::Modes(s) => modes_analysis(sys, s).map(|r| plain(r.render(), r.to_json())),
        Analysis::Campbell(s) => {
            let r = campbell_analysis(sys, s)?;
            if let Some(d) = dir {
                if let Ok(svg) = r.to_svg() {
                    write(&d.join("campbell.svg"), svg.as_bytes())?;
                }
                write(&d.join("campbell.csv"), r.to_csv().as_bytes())?;
            }
            Ok(plain(r.render(), r.to_json()))
        }
        Analysis::Simulate(s) => {
            let (r, warnings) = simulate_analysis(sys, s)?;
            if let Some(d) = dir {
                write_simulation(d, &r).map_err(|e| RunError::Write(d.to_path_buf(), e))?;
            }
            Ok(Outcome {
                text: r.render(),
                json: serde_json::to_string_pretty(&r).unwrap_or_default(),
                warnings,
            })
        }
        Analysis::Response(s) => response_analysis(sys, s, dir, progress),
        Analysis::Fit(s) => {
            let out = crate::fit::fit_outputs(compiled, s.block.as_deref(), &|_, _| {})
                .map_err(RunError::Failed)?;
            if let Some(d) = dir {
                write(&d.join("fitted.gear"), out.model.as_bytes())?;
            }
            Ok(plain(out.text, out.json))
        }
        Analysis::Sweep(s) => {
            let spec = sweep_spec(&SweepSettings::default(), Some(s)).map_err(RunError::Sweep)?;
            let r = sweep_to(compiled, &spec, dir, false, progress).map_err(RunError::Sweep)?;
            Ok(plain(r.render(), r.to_json()))
        }
        Analysis::Continue(s) => {
            let step = |k: usize, total: usize| {
                if k == 1 {
                    progress.start(total as u64, 0);
                }
                progress.step();
            };
            let r = crate::continuation::command::run_block(compiled, s, dir, &step);
            progress.finish();
            let r = r.map_err(|e| match e.exit_code() {
                2 => RunError::Usage(e.to_string()),
                _ => RunError::Failed(e.into_diagnostics()),
            })?;
            Ok(plain(r.render(), r.to_json()))
        }
        Analysis::Map(s) => {
            let settings = crate::analysis::MapSettings::default();
            let spec = crate::map::map_spec(&settings, Some(s)).map_err(RunError::Sweep)?;
            let run = crate::map::MapRun {
                model: compiled,
                spec: &spec,
                shard: crate::map::Shard::WHOLE,
                out: dir,
                resume: false,
                progress,
            };
            let files = crate::map::run_map(&run).map_err(|e| match e {
                crate::map::MapError::Sweep(e) => RunError::Sweep(e),
                e => RunError::Usage(e.to_string()),
            })?;
            Ok(plain(files.text, files.json))
        }
    }
}

fn write(path: &Path, bytes: &[u8]) -> Result<(), RunError> {
    crate::post::write_atomic(path, bytes).map_err(|e| RunError::Write(path.to_path_buf(), e))
}

/// Run every analysis of `analyses` on `input`, writing into `out/<analysis>` when given.
/// `done` is called after each analysis, in order. An analysis that fails is a
/// [`Finished`] with its error and the others still run; a sweep's error or a file that
/// cannot be written stops the run.
pub fn run_analyses(
    compiled: &Compiled,
    analyses: &[NamedAnalysis],
    out: Option<&Path>,
    progress: &dyn Progress,
    done: &mut dyn FnMut(&Finished),
) -> Result<Vec<Finished>, RunError> {
    if analyses.is_empty() {
        return Err(RunError::NoAnalysis);
    }
    let mut all = Vec::new();
    for a in analyses {
        let dir = out.map(|o| o.join(sanitize(&a.name)));
        if let Some(d) = &dir {
            std::fs::create_dir_all(d).map_err(|e| RunError::CreateDir(d.clone(), e))?;
        }
        let result = match run_one(compiled, &a.analysis, dir.as_deref(), progress) {
            Err(e @ (RunError::Sweep(_) | RunError::Write(..))) => return Err(e),
            r => r,
        };
        if let (Ok(o), Some(d)) = (&result, &dir) {
            write(&d.join("result.json"), o.json.as_bytes())?;
        }
        let f = Finished {
            name: a.name.clone(),
            kind: a.analysis.kind(),
            result,
        };
        done(&f);
        all.push(f);
    }
    Ok(all)
}

/// The JSON document of `gear run --json`: `{"analyses": [{"name", "type", "result"
/// | "error"}]}`.
pub(crate) fn analyses_json(all: &[Finished]) -> String {
    let docs: Vec<serde_json::Value> = all
        .iter()
        .map(|a| match &a.result {
            Ok(o) => {
                let v: serde_json::Value = serde_json::from_str(&o.json).unwrap_or_default();
                serde_json::json!({"name": a.name, "type": a.kind, "result": v})
            }
            Err(e) => serde_json::json!({"name": a.name, "type": a.kind, "error": e.to_string()}),
        })
        .collect();
    serde_json::to_string_pretty(&serde_json::json!({ "analyses": docs })).unwrap_or_default()
}
