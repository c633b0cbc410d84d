//! `gear run`: every `analysis` block of a model, in source order, each with its
//! settings, results in one subdirectory per analysis (`result.json` and the files of
//! the analysis: Campbell diagram, simulation CSV and figures, sweep files).

use crate::model::{Model, ModelItem};
use crate::pipeline::Compiled;
use crate::results::{sanitize, sweep_to, write_simulation, Progress};
use crate::sweep::{block_int, sweep_spec, SweepArgs, SweepError};
use std::path::{Path, PathBuf};

/// One analysis and what it gave: its text report and JSON document, or an error.
#[derive(Debug, Clone)]
pub struct Analysis {
    pub name: String,
    /// The block's `type`.
    pub kind: String,
    pub result: Result<(String, String), String>,
}

/// What stops `gear run` as a whole (an analysis that fails on its own is an
/// [`Analysis`] with an error, and the others still run).
#[derive(Debug)]
pub enum RunError {
    NoAnalysis,
    CreateDir(PathBuf, std::io::Error),
    Write(PathBuf, std::io::Error),
    /// A sweep's settings or its files (exit codes as `gear sweep`).
    Sweep(SweepError),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::NoAnalysis => f.write_str("the model has no `analysis` block"),
            RunError::CreateDir(p, e) => write!(f, "cannot create `{}`: {e}", p.display()),
            RunError::Write(p, e) => write!(f, "cannot write `{}`: {e}", p.display()),
            RunError::Sweep(e) => write!(f, "{e}"),
        }
    }
}

/// `gear modes` settings as given on the command line (all optional).
#[derive(Debug, Clone, Copy, Default)]
pub struct ModesArgs {
    /// Reference speed (rad/s).
    pub speed: Option<f64>,
    pub count: Option<usize>,
    /// `--undamped` (a switch: it can only ask for the undamped problem).
    pub undamped: bool,
}

/// The speed (rad/s; `None`: the model's) and options of a modal analysis: each setting
/// given in `args` wins, else the `modes` analysis block's (`block`), else the default
/// (the model's speed, every mode, damped).
pub fn modes_settings(
    block: Option<&ModelItem>,
    args: &ModesArgs,
) -> (Option<f64>, crate::solve::modes::ModesOptions) {
    let speed = args.speed.or_else(|| block.and_then(|b| b.si("speed")));
    let opts = crate::solve::modes::ModesOptions {
        count: args.count.or_else(|| block_int(block, "count")),
        undamped: args.undamped || block.and_then(|b| b.word("undamped")) == Some("true"),
    };
    (speed, opts)
}

/// The first `analysis` block of `model` of type `kind` (`modes`, `sweep`, ...).
pub fn analysis_block<'a>(model: &'a Model, kind: &str) -> Option<&'a ModelItem> {
    model
        .items_of("analysis")
        .find(|b| b.word("type") == Some(kind))
}

/// Run every analysis block of the compiled model, writing into `out/<analysis>` when
/// given. `done` is called after each analysis, in order.
pub fn run_analyses(
    compiled: &Compiled,
    out: Option<&Path>,
    progress: &dyn Progress,
    done: &mut dyn FnMut(&Analysis),
) -> Result<Vec<Analysis>, RunError> {
    let (model, sys) = (&compiled.model, &compiled.system);
    let blocks: Vec<&ModelItem> = model.items_of("analysis").collect();
    if blocks.is_empty() {
        return Err(RunError::NoAnalysis);
    }
    let mut all = Vec::new();
    for b in blocks {
        let ty = b.word("type").unwrap_or("");
        let dir = out.map(|o| o.join(sanitize(&b.name)));
        if let Some(d) = &dir {
            std::fs::create_dir_all(d).map_err(|e| RunError::CreateDir(d.clone(), e))?;
        }
        let speed = b.si("speed");
        let at_speed = |s: Option<f64>| match s {
            Some(w) => sys.at_speed(w),
            None => sys.clone(),
        };
        let res: Result<(String, String), String> = match ty {
            "static" => crate::solve::static_::static_solve(&at_speed(speed))
                .map(|r| (r.render(), r.to_json()))
                .map_err(|e| e.to_string()),
            "modes" => {
                let (speed, opts) = modes_settings(Some(b), &ModesArgs::default());
                crate::solve::modes::modes(&at_speed(speed), &opts)
                    .map(|r| (r.render(), r.to_json()))
                    .map_err(|e| e.to_string())
            }
            "campbell" => {
                let rpm = |k: &str| b.si(k).map(|w| w * 60.0 / (2.0 * std::f64::consts::PI));
                let opts = crate::solve::campbell::CampbellOptions {
                    from_rpm: rpm("from").unwrap_or(0.0),
                    to_rpm: rpm("to").unwrap_or(sys.speed * 60.0 / std::f64::consts::TAU),
                    steps: block_int(Some(b), "steps").unwrap_or(51).max(2),
                    count: block_int(Some(b), "count").unwrap_or(12),
                    harmonics: 3,
                    threads: 0,
                };
                crate::limits::check_campbell(sys.n(), opts.steps, opts.count)
                    .and_then(|()| {
                        crate::solve::campbell::campbell(sys, &opts).map_err(|e| e.to_string())
                    })
                    .and_then(|r| {
                        if let Some(d) = &dir {
                            if let Ok(svg) = r.to_svg() {
                                crate::post::write_atomic(&d.join("campbell.svg"), svg.as_bytes())
                                    .map_err(|e| e.to_string())?;
                            }
                            crate::post::write_atomic(
                                &d.join("campbell.csv"),
                                r.to_csv().as_bytes(),
                            )
                            .map_err(|e| e.to_string())?;
                        }
                        Ok((r.render(), r.to_json()))
                    })
            }
            "simulate" => {
                let cycles = block_int(Some(b), "cycles").unwrap_or(200);
                let discard_auto = b.word("transient_cycles") == Some("auto");
                let mut opts = crate::simulate::SimulateOptions {
                    integrator: match b.word("integrator") {
                        Some("rk4") => crate::simulate::Integrator::Rk4,
                        Some("rk45") => crate::simulate::Integrator::Rk45,
                        _ => crate::simulate::Integrator::Newmark,
                    },
                    cycles,
                    points_per_cycle: block_int(Some(b), "points_per_cycle").unwrap_or(100),
                    keep_cycles: block_int(Some(b), "transient_cycles")
                        .map_or(50, |t| cycles.saturating_sub(t).max(1)),
                    from_rest: false,
                    tolerance: b.si("tolerance").unwrap_or(1e-6),
                };
                let w = speed.unwrap_or(sys.speed);
                crate::simulate::dynamic_model(sys, w)
                    .map_err(|d| d.first().map(|d| d.message.clone()).unwrap_or_default())
                    .and_then(|dm| {
                        // `transient_cycles = auto`: as `gear simulate --discard auto`, the
                        // kept cycles stay and the discard follows the slowest mode.
                        let mesh_frequency = dm.meshes.first().map_or(0.0, |m| m.mesh_frequency);
                        if discard_auto && mesh_frequency > 0.0 {
                            let at = format!(
                                "at {} rpm",
                                crate::render::number(w * 60.0 / (2.0 * std::f64::consts::PI))
                            );
                            let n = crate::simulate::auto_discard(
                                crate::simulate::slowest_mode(&sys.at_speed(w)),
                                mesh_frequency,
                                opts.keep_cycles,
                                opts.points_per_cycle,
                                1,
                                &at,
                            )
                            .map_err(|e| e.to_string())?;
                            opts.cycles = n + opts.keep_cycles;
                        }
                        let size = crate::limits::Integration {
                            ndof: dm.system.ndof(),
                            meshes: dm.meshes.len(),
                            cycles: opts.cycles,
                            points_per_cycle: opts.points_per_cycle,
                            keep_cycles: opts.keep_cycles,
                        };
                        crate::limits::check_integration("the simulation", &size)?;
                        crate::simulate::simulate(&dm, None, &opts).map_err(|e| e.to_string())
                    })
                    .and_then(|r| {
                        if let Some(d) = &dir {
                            write_simulation(d, &r).map_err(|e| e.to_string())?;
                        }
                        Ok((
                            r.render(),
                            serde_json::to_string_pretty(&r).unwrap_or_default(),
                        ))
                    })
            }
            "sweep" => {
                let spec = sweep_spec(compiled, &SweepArgs::default(), Some(b))
                    .map_err(RunError::Sweep)?;
                let r = sweep_to(compiled, &spec, dir.as_deref(), false, progress)
                    .map_err(RunError::Sweep)?;
                Ok((r.render(), r.to_json()))
            }
            other => Err(format!(
                "analysis type `{other}` is not supported by `gear run`"
            )),
        };
        if let (Ok((_, j)), Some(d)) = (&res, &dir) {
            let p = d.join("result.json");
            crate::post::write_atomic(&p, j.as_bytes()).map_err(|e| RunError::Write(p, e))?;
        }
        let a = Analysis {
            name: b.name.clone(),
            kind: ty.to_string(),
            result: res,
        };
        done(&a);
        all.push(a);
    }
    Ok(all)
}

/// The JSON document of `gear run --json`: `{"analyses": [{"name", "type", "result"
/// | "error"}]}`.
pub fn analyses_json(all: &[Analysis]) -> String {
    let docs: Vec<serde_json::Value> = all
        .iter()
        .map(|a| match &a.result {
            Ok((_, j)) => {
                let v: serde_json::Value = serde_json::from_str(j).unwrap_or_default();
                serde_json::json!({"name": a.name, "type": a.kind, "result": v})
            }
            Err(e) => serde_json::json!({"name": a.name, "type": a.kind, "error": e}),
        })
        .collect();
    serde_json::to_string_pretty(&serde_json::json!({ "analyses": docs })).unwrap_or_default()
}
