//! Result files: the figures of a kept time window (`gear simulate --out`, the sweep's
//! `--detail` steps), and the files of a sweep (`gear sweep --out`, `gear run`): CSV and
//! Poincare rows appended step by step with the end state of every step (so that an
//! interrupted sweep keeps what it computed and `--resume` continues it), then the
//! final CSV, JSON summary and SVG plots, each written atomically.

use crate::pipeline::Compiled;
use crate::sweep::{
    Direction, Record, RunDirection, Shard, Step, StepEvent, SweepError, SweepResult, SweepSpec,
};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The files of `gear simulate --out`: time history CSV, JSON summary, window figures.
pub fn write_simulation(dir: &Path, r: &crate::simulate::SimulateResult) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    crate::post::write_atomic(&dir.join("time_history.csv"), r.to_csv().as_bytes())?;
    crate::post::write_atomic(
        &dir.join("summary.json"),
        serde_json::to_string_pretty(r)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    let at = format!("at {} rpm", crate::render::number(r.speed_rpm));
    // A dimensionless run's records are in tau and lambda (`make_dimensionless`): its
    // step and mesh frequencies are per unit tau, and the axes say so.
    let (step, per_time, units) = match &r.dimensionless {
        Some(d) => (d.step, 1.0 / d.omega_n, DteUnits::DIMENSIONLESS_TIME),
        None => (r.step_s, 1.0, DteUnits::SI),
    };
    let w = Window {
        at: &at,
        model: r.title.as_deref(),
        names: r.meshes.iter().map(|m| m.name.as_str()).collect(),
        time: &r.time,
        step_s: step,
        mesh_frequency_hz: r
            .meshes
            .iter()
            .map(|m| m.mesh_frequency_hz * per_time)
            .collect(),
        dte: &r.dte,
        dte_rate: &r.dte_rate,
        units,
    };
    if !r.meshes.is_empty() {
        write_window_figures(dir, &w)?;
    }
    write_probe_figures(dir, r, &at)
}

/// The probes' figures of `simulate --out`: the orbit (`y` against `x`) of every node
/// whose `x` and `y` are probed, and the reaction of every probed bearing against time.
fn write_probe_figures(
    dir: &Path,
    r: &crate::simulate::SimulateResult,
    at: &str,
) -> std::io::Result<()> {
    use crate::plot::{Figure, Trace};
    let io = |e: crate::post::PostError| std::io::Error::other(e.to_string());
    let find = |node: &str, dof: &str| {
        r.probes
            .iter()
            .position(|p| p.node.as_deref() == Some(node) && p.dof == dof)
    };
    let mut nodes: Vec<&str> = r.probes.iter().filter_map(|p| p.node.as_deref()).collect();
    nodes.dedup();
    for node in nodes {
        let (Some(ix), Some(iy)) = (find(node, "x"), find(node, "y")) else {
            continue;
        };
        let um = |i: usize| -> Vec<f64> { r.probe_records[i].iter().map(|v| v * 1e6).collect() };
        let fig = Figure::new(&format!("Orbit of {node}, {at}"), "x (um)", "y (um)");
        let svg = crate::plot::phase_portrait(&fig, &um(ix), &um(iy), None).map_err(io)?;
        crate::post::write_atomic(
            &dir.join(format!("{}_orbit.svg", sanitize(node))),
            svg.as_bytes(),
        )?;
    }
    let t_ms: Vec<f64> = r.time.iter().map(|t| t * 1e3).collect();
    let mut bearings: Vec<&str> = r
        .probes
        .iter()
        .filter(|p| p.bearing)
        .map(|p| p.name.as_str())
        .collect();
    bearings.dedup();
    for b in bearings {
        let traces: Vec<Trace> = r
            .probes
            .iter()
            .zip(&r.probe_records)
            .filter(|(p, _)| p.bearing && p.name == b && p.unit == "N")
            .map(|(p, rec)| Trace {
                name: p.dof.clone(),
                t: t_ms.clone(),
                y: rec.clone(),
            })
            .collect();
        if traces.is_empty() {
            continue;
        }
        let fig = Figure::new(
            &format!("Reaction of bearing {b}, {at}"),
            "time (ms)",
            "force (N)",
        );
        let svg = crate::plot::time_history(&fig, &traces).map_err(io)?;
        crate::post::write_atomic(
            &dir.join(format!("{}_force.svg", sanitize(b))),
            svg.as_bytes(),
        )?;
    }
    Ok(())
}

/// Output files of a sweep in `dir`.
pub(crate) struct SweepFiles {
    dir: PathBuf,
    lock: std::sync::Mutex<()>,
}

pub(crate) fn sanitize(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

pub(crate) fn append(path: &Path, text: &str) -> std::io::Result<()> {
    use std::io::Write as _;
    let mut f = std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)?;
    f.write_all(text.as_bytes())?;
    f.flush()
}

/// The rows of `poincare.csv` for one step: one per mesh and Poincare sample.
pub(crate) fn poincare_line(d: RunDirection, s: &Step) -> String {
    let mut out = String::new();
    for m in &s.meshes {
        for (k, v) in m.poincare_dte_m.iter().enumerate() {
            out.push_str(&format!(
                "{},{},{},{k},{v:e}\n",
                d.name(),
                s.index,
                sanitize(&m.name)
            ));
        }
    }
    out
}

/// The header of `poincare.csv`: one row per Poincare sample of a step and mesh (tidy:
/// every column one variable), the DTE in metres.
pub(crate) const POINCARE_HEADER: &str = "direction,step,mesh,sample,poincare_dte_m\n";

/// The Poincare samples of `poincare.csv`, keyed by direction, step and (sanitised) mesh
/// name, in sample order; the rows of the older layout (all of a step's samples in one
/// field, `;`-separated) are read too.
fn read_poincare(text: &str) -> BTreeMap<(String, usize, String), Vec<f64>> {
    let mut pc: BTreeMap<(String, usize, String), Vec<f64>> = BTreeMap::new();
    for l in text.lines() {
        let f: Vec<&str> = l.split(',').collect();
        let Some(step) = f.get(1).and_then(|i| i.parse::<usize>().ok()) else {
            continue; // the header
        };
        let key = (f[0].to_string(), step, f.get(2).unwrap_or(&"").to_string());
        match f.len() {
            5 => {
                if let Ok(v) = f[4].parse::<f64>() {
                    pc.entry(key).or_default().push(v);
                }
            }
            4 => {
                let v: Vec<f64> = f[3].split(';').filter_map(|x| x.parse().ok()).collect();
                pc.insert(key, v);
            }
            _ => {}
        }
    }
    pc
}

impl SweepFiles {
    fn step(&self, e: &StepEvent<'_>) -> std::io::Result<()> {
        let _g = self.lock.lock().unwrap_or_else(|p| p.into_inner());
        let rows: String = crate::sweep::csv_rows(e.direction, e.step)
            .iter()
            .map(crate::post::sweep_csv_row)
            .collect();
        append(&self.dir.join("sweep.csv"), &rows)?;
        append(
            &self.dir.join("poincare.csv"),
            &poincare_line(e.direction, e.step),
        )?;
        // The end state (continuation), and what the CSV does not hold (read back by
        // `read_resume`). An unbounded step has no end state; its file keeps the message.
        let mut s = serde_json::json!({"step": e.step.index, "speed_rpm": e.step.speed_rpm});
        if let Some((q, v)) = e.end_state {
            s["q"] = serde_json::json!(q);
            s["v"] = serde_json::json!(v);
        }
        if let Some(m) = &e.step.lyapunov_method {
            s["lyapunov_method"] = serde_json::json!(m);
        }
        if let Some(b) = e.step.half_backlash_m {
            s["half_backlash_m"] = serde_json::json!(b);
        }
        if let Some(m) = &e.step.diverged {
            s["diverged"] = serde_json::json!(m);
        }
        if e.end_state.is_some() || e.step.diverged.is_some() {
            let d = self.dir.join("state");
            std::fs::create_dir_all(&d)?;
            crate::post::write_atomic(
                &d.join(format!("{}_{:05}.json", e.direction.name(), e.step.index)),
                s.to_string().as_bytes(),
            )?;
        }
        Ok(())
    }
}

/// What an earlier, interrupted run in `dir` computed.
pub(crate) fn read_resume(dir: &Path) -> Result<crate::sweep::Resume, String> {
    let csv = std::fs::read_to_string(dir.join("sweep.csv"))
        .map_err(|e| format!("cannot read `{}`: {e}", dir.join("sweep.csv").display()))?;
    let pc = std::fs::read_to_string(dir.join("poincare.csv"))
        .map(|t| read_poincare(&t))
        .unwrap_or_default();
    // Poincare keys use sanitized mesh names; map the CSV's names the same way.
    let mut pcs = BTreeMap::new();
    let (up0, down0) = crate::sweep::read_csv(&csv, &Default::default())?;
    for (d, steps) in [("up", &up0), ("down", &down0)] {
        for s in steps {
            for m in &s.meshes {
                if let Some(v) = pc.get(&(d.to_string(), s.index, sanitize(&m.name))) {
                    pcs.insert((d.to_string(), s.index, m.name.clone()), v.clone());
                }
            }
        }
    }
    let (mut up, mut down) = crate::sweep::read_csv(&csv, &pcs)?;
    // The state after the last complete step that has one; later steps are redone.
    let state = |d: &str, steps: &mut Vec<crate::sweep::Step>| {
        while let Some(last) = steps.last() {
            let f = dir
                .join("state")
                .join(format!("{d}_{:05}.json", last.index));
            let got = std::fs::read_to_string(f).ok().and_then(|t| {
                let v: serde_json::Value = serde_json::from_str(&t).ok()?;
                let q: Vec<f64> = serde_json::from_value(v.get("q")?.clone()).ok()?;
                let w: Vec<f64> = serde_json::from_value(v.get("v")?.clone()).ok()?;
                Some((q, w))
            });
            if got.is_some() {
                return got;
            }
            steps.pop();
        }
        None
    };
    for (d, steps) in [("up", &mut up), ("down", &mut down)] {
        for s in steps.iter_mut() {
            let f = dir.join("state").join(format!("{d}_{:05}.json", s.index));
            let Some(v) = std::fs::read_to_string(f)
                .ok()
                .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            else {
                continue;
            };
            if let Some(w) = v.get("speed_rpm").and_then(|x| x.as_f64()) {
                s.speed_rpm = w;
            }
            let text = |k: &str| v.get(k).and_then(|x| x.as_str()).map(str::to_string);
            s.lyapunov_method = text("lyapunov_method");
            s.diverged = text("diverged");
            s.half_backlash_m = v.get("half_backlash_m").and_then(|x| x.as_f64());
        }
    }
    let up_state = state("up", &mut up);
    let down_state = state("down", &mut down);
    // Without a state, the continuation cannot go on: redo that direction.
    if up_state.is_none() {
        up.clear();
    }
    if down_state.is_none() {
        down.clear();
    }
    Ok(crate::sweep::Resume {
        up,
        up_state,
        down,
        down_state,
    })
}

/// The file in a sweep's folder that says what the sweep is ([`sweep_identity`]).
pub(crate) const SWEEP_SPEC_FILE: &str = "sweep_spec.json";

/// What defines a sweep's results, kept in its folder as `sweep_spec.json` so that
/// `--resume` continues only the same sweep: the model's canonical text (`gear fmt`, of
/// the model in memory: the file is not read again), the `--set` overrides as written
/// and every setting that changes a step. `--detail` only
/// chooses which steps are plotted and is left out.
pub fn sweep_identity(model: &Compiled, spec: &SweepSpec) -> serde_json::Value {
    let direction = match spec.direction {
        Direction::Up => "up",
        Direction::Down => "down",
        Direction::Both => "both",
    };
    let set: Vec<String> = model
        .written_overrides()
        .iter()
        .map(|(n, v)| format!("{n}={v}"))
        .collect();
    let mut id = serde_json::json!({
        "model": model.canonical_text(),
        "set": set,
        "param": spec.param.name(),
        "from": spec.from,
        "to": spec.to,
        "steps": spec.steps,
        "direction": direction,
        "cycles": spec.cycles,
        "discard": spec.discard,
        "points_per_cycle": spec.points_per_cycle,
        "integrator": spec.integrator.name(),
        "continuation": spec.continuation,
        "tolerance": spec.tolerance,
        "spectrum": spec.spectrum,
        "lyapunov": spec.lyapunov,
        "dimensionless": spec.dimensionless,
    });
    // The reduction the steps integrate in (the model's `reduction` or `--reduction`,
    // which the model's text does not show): its coordinates are those of every end
    // state a resume continues from. Kept only when there is one, so that the identity of
    // an unreduced sweep is what it was before reductions existed.
    let reduction = model.system.graph.reduction;
    if reduction != crate::reduction::Reduction::None {
        id["reduction"] = serde_json::json!(reduction.text());
    }
    id
}

/// How the sweep `now` differs from the one `then` began, one line per setting (empty
/// when it is the same sweep).
pub(crate) fn identity_differences(
    then: &serde_json::Value,
    now: &serde_json::Value,
) -> Vec<String> {
    let Some(keys) = now.as_object() else {
        return Vec::new();
    };
    // A setting kept only when it is not the default (`reduction`): absent now, present
    // then, is a difference too.
    let none = serde_json::Value::String("none".into());
    let dropped: Vec<(&String, &serde_json::Value)> = then
        .as_object()
        .into_iter()
        .flatten()
        .filter(|(k, _)| k.as_str() == "reduction" && !keys.contains_key(k.as_str()))
        .map(|(k, _)| (k, &none))
        .collect();
    let shown = |v: Option<&serde_json::Value>| match v {
        None => "not given".to_string(),
        Some(serde_json::Value::Number(n)) => n
            .as_f64()
            .map_or_else(|| n.to_string(), crate::render::number),
        Some(v) => v.to_string(),
    };
    keys.iter()
        .filter(|(k, v)| then.get(k.as_str()) != Some(*v))
        .chain(dropped)
        .map(|(k, v)| match k.as_str() {
            "model" => "the model: its text differs from the one the sweep began with".to_string(),
            "reduction" => format!(
                "--reduction (or the model's `reduction`): {} then, {} now; the end states of the steps done are in the coordinates of the reduction they ran in",
                then.get("reduction").and_then(|x| x.as_str()).unwrap_or("none"),
                v.as_str().unwrap_or("none")
            ),
            k => {
                // The range is kept in SI (rad/s for speed), as the sweep computes it.
                let si = if matches!(k, "from" | "to") {
                    " (SI)"
                } else {
                    ""
                };
                format!(
                    "--{}{si}: {} then, {} now",
                    k.replace('_', "-"),
                    shown(then.get(k)),
                    shown(Some(v))
                )
            }
        })
        .collect()
}

/// Check that `dir` holds the sweep `identity` (or a sweep from before the spec file
/// was kept) and remove the temporaries a killed run left.
fn check_resume(dir: &Path, identity: &serde_json::Value) -> Result<(), SweepError> {
    for d in [dir.to_path_buf(), dir.join("state")] {
        match crate::post::remove_stale_temporaries(&d) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(SweepError::Write(d, e))
            }
            _ => {}
        }
    }
    let file = dir.join(SWEEP_SPEC_FILE);
    let Ok(text) = std::fs::read_to_string(&file) else {
        return Ok(());
    };
    let then: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| SweepError::Resume(format!("cannot read `{}`: {e}", file.display())))?;
    let diffs = identity_differences(&then, identity);
    if diffs.is_empty() {
        return Ok(());
    }
    Err(SweepError::Resume(format!(
        "`{}` holds another sweep; it differs in\n  {}\nrun it again without --resume, or with another --out",
        dir.display(),
        diffs.join("\n  ")
    )))
}

/// Progress of a sweep (the binary's progress bar; [`NoProgress`] for none).
pub trait Progress: Sync {
    /// Before the first step: steps in all, and steps already done (resumed).
    fn start(&self, _total: u64, _done: u64) {}
    /// After every step (from the thread that computed it).
    fn step(&self) {}
    /// After the last step.
    fn finish(&self) {}
}

/// No progress report.
pub struct NoProgress;

impl Progress for NoProgress {}

/// Run a sweep, writing step by step into `out` when given (CSV and Poincare rows
/// appended, the end state of every step in `state/`), the final files at the end
/// ([`write_sweep`]). With `resume`, the steps found in `out` are kept and the sweep
/// continues after them.
pub fn sweep_to(
    model: &Compiled,
    spec: &SweepSpec,
    out: Option<&Path>,
    resume: bool,
    progress: &dyn Progress,
) -> Result<SweepResult, SweepError> {
    SweepRun {
        model,
        spec,
        out,
        resume,
        shard: None,
        shown: None,
        progress,
    }
    .run()
}

/// A sweep to run with its files: [`sweep_to`] with the slice and the unit of the
/// values' text.
pub struct SweepRun<'a> {
    /// The compiled model the steps are built from (in memory; the file is not read again).
    pub model: &'a Compiled,
    /// The sweep's settings.
    pub spec: &'a SweepSpec,
    /// The output folder (`--out`); `None` computes without writing files.
    pub out: Option<&'a Path>,
    /// Continue the steps found in `out`.
    pub resume: bool,
    /// `gear sweep --shard I/N --out DIR`: the steps of this slice of the sweep's
    /// [`crate::sweep::work_units`], written step by step into `out` as a whole sweep
    /// writes them (so `--resume` continues a shard), with the identity in
    /// `sweep_spec.json` naming the slice (`"shard": "I/N"`) and, once the slice is done,
    /// its steps in [`SHARD_FILE`] (and the figures of its `--detail` steps) for `gear
    /// merge`; the result holds the slice's steps only (`1/1`: all of them, as a shard).
    /// `None`: the sweep and its final files.
    pub shard: Option<Shard>,
    /// The unit the range was written in (`--from 0.05mm`): the figures' parameter axis
    /// and the text show the values in it.
    pub shown: Option<crate::sweep::ShownUnit>,
    /// Told of every finished step (the command line's progress bar).
    pub progress: &'a dyn Progress,
}

impl SweepRun<'_> {
    /// Run the sweep (its slice), writing into `out` when given.
    pub fn run(&self) -> Result<SweepResult, SweepError> {
        sweep_into(self)
    }
}

/// The record of a finished sweep shard (`shard.json`): its slice and every step it
/// computed, with what the sweep's files take from the model (title, units, reduction),
/// so that `gear merge` needs nothing but the folders.
pub const SHARD_FILE: &str = "shard.json";

/// The contents of [`SHARD_FILE`].
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct ShardRecord {
    /// The slice this shard computed.
    pub shard: Shard,
    /// The model's title (the figures' heading).
    pub title: Option<String>,
    /// The unit the values are shown in (the figures' axis).
    pub shown: Option<crate::sweep::ShownUnit>,
    /// What the sweep ran with.
    #[serde(flatten)]
    pub header: crate::sweep::SweepHeader,
    /// The reduction's estimate of its own error, when the model is reduced.
    pub reduction: Option<crate::reduction::ReductionEstimate>,
    /// Per direction of the sweep (up before down), the slice's steps in step order.
    pub runs: Vec<(RunDirection, Vec<Step>)>,
}

impl ShardRecord {
    fn of(shard: Shard, r: &SweepResult) -> ShardRecord {
        ShardRecord {
            shard,
            title: r.title.clone(),
            shown: r.shown.clone(),
            header: r.header.clone(),
            reduction: r.reduction.clone(),
            runs: r
                .runs
                .iter()
                .map(|run| (run.direction, run.steps.clone()))
                .collect(),
        }
    }

    /// The whole sweep from the records of all its slices (each once, of one sweep):
    /// every direction's steps in step order, the jumps looked for over them, exactly
    /// as the unsharded run has them.
    pub fn whole(records: &[ShardRecord]) -> Option<SweepResult> {
        let first = records.first()?;
        let mut runs: Vec<crate::sweep::Run> = first
            .runs
            .iter()
            .map(|(d, _)| crate::sweep::Run {
                direction: *d,
                steps: Vec::new(),
                end_state: None,
            })
            .collect();
        for rec in records {
            for (d, steps) in &rec.runs {
                let run = runs.iter_mut().find(|r| r.direction == *d)?;
                run.steps.extend(steps.iter().cloned());
            }
        }
        for run in &mut runs {
            run.steps.sort_by_key(|s| s.index);
        }
        let jumps = crate::sweep::jumps_of(&runs);
        Some(SweepResult {
            title: first.title.clone(),
            shown: first.shown.clone(),
            header: first.header.clone(),
            runs,
            jumps,
            reduction: first.reduction.clone(),
        })
    }
}

fn sweep_into(run: &SweepRun<'_>) -> Result<SweepResult, SweepError> {
    let SweepRun {
        model,
        spec,
        out,
        resume,
        shard,
        progress,
        ..
    } = *run;
    let files = out.map(|d| SweepFiles {
        dir: d.to_path_buf(),
        lock: std::sync::Mutex::new(()),
    });
    let mut previous = None;
    if let Some(f) = &files {
        std::fs::create_dir_all(&f.dir).map_err(|e| SweepError::Write(f.dir.clone(), e))?;
        let unit = crate::sweep::axis_unit(model, &spec.param);
        let mut identity = sweep_identity(model, spec);
        if let Some(shard) = shard {
            if let Some(o) = identity.as_object_mut() {
                o.insert("shard".into(), serde_json::json!(shard.to_string()));
            }
        }
        if resume {
            check_resume(&f.dir, &identity)?;
            previous = Some(read_resume(&f.dir).map_err(SweepError::Resume)?);
        }
        let p = f.dir.join(SWEEP_SPEC_FILE);
        let text = serde_json::to_string_pretty(&identity).unwrap_or_default() + "\n";
        crate::post::write_atomic(&p, text.as_bytes()).map_err(|e| SweepError::Write(p, e))?;
        // Start the step-by-step files over with what is kept.
        let cols = crate::sweep::csv_columns(spec.param.name(), &unit, spec.dimensionless);
        let mut csv = crate::post::sweep_csv_header(&cols);
        let mut pc = String::from(POINCARE_HEADER);
        if let Some(r) = &previous {
            for (d, steps) in [(RunDirection::Up, &r.up), (RunDirection::Down, &r.down)] {
                for s in steps {
                    for row in crate::sweep::csv_rows(d, s) {
                        csv.push_str(&crate::post::sweep_csv_row(&row));
                    }
                    pc.push_str(&poincare_line(d, s));
                }
            }
        }
        for (name, text) in [("sweep.csv", &csv), ("poincare.csv", &pc)] {
            let p = f.dir.join(name);
            crate::post::write_atomic(&p, text.as_bytes()).map_err(|e| SweepError::Write(p, e))?;
        }
    }
    let runs = if spec.direction == Direction::Both {
        2
    } else {
        1
    };
    let done = previous.as_ref().map_or(0, |r| r.up.len() + r.down.len()) as u64;
    let total = match shard {
        None => spec.steps * runs,
        Some(shard) => {
            let units = crate::sweep::work_units(spec);
            let per_unit = if spec.continuation { spec.steps } else { 1 };
            shard.rows(units.len()).len() * per_unit
        }
    };
    progress.start(total as u64, done);
    let write_error = std::sync::Mutex::new(None::<String>);
    let on_step = |e: StepEvent<'_>| {
        progress.step();
        if let Some(f) = &files {
            if let Err(err) = f.step(&e) {
                *write_error.lock().unwrap_or_else(|p| p.into_inner()) = Some(err.to_string());
            }
        }
    };
    let slice = shard.unwrap_or(Shard::WHOLE);
    let r = crate::sweep::run_sweep_shard(model, spec, previous, slice, &on_step);
    progress.finish();
    if let Some(e) = write_error.into_inner().unwrap_or_else(|p| p.into_inner()) {
        return Err(SweepError::StepFiles(e));
    }
    let mut r = r?;
    r.shown = run.shown.clone();
    if let Some(f) = &files {
        let w = |e| SweepError::Write(f.dir.clone(), e);
        match shard {
            None => write_sweep(&f.dir, &r).map_err(w)?,
            Some(shard) => {
                write_details(&f.dir, &r).map_err(w)?;
                let text =
                    serde_json::to_string(&ShardRecord::of(shard, &r)).unwrap_or_default() + "\n";
                crate::post::write_atomic(&f.dir.join(SHARD_FILE), text.as_bytes()).map_err(w)?;
            }
        }
    }
    Ok(r)
}

/// The parameter axis of a sweep's figures, in the unit its values are shown in.
pub(crate) fn sweep_axis(r: &SweepResult) -> String {
    match &r.shown {
        Some(u) => axis_label(&r.header.param, &u.symbol),
        None => axis_label(&r.header.param, &r.header.unit),
    }
}

/// The factor from a sweep's values to the unit its figures show them in.
fn shown_factor(r: &SweepResult) -> f64 {
    r.shown.as_ref().map_or(1.0, |u| u.per_value)
}

/// The axis label of a swept parameter `param` whose values are in `unit`.
pub(crate) fn axis_label(param: &str, unit: &str) -> String {
    match (param, unit) {
        ("speed", "") => "input speed (rpm)".into(),
        ("speed", u) => format!("input speed ({u})"),
        ("frequency_ratio", _) => "frequency ratio omega_m / omega_n".into(),
        (p, "") => p.to_string(),
        (p, u) => format!("{p} ({u})"),
    }
}

/// Final files of a sweep: CSV (rewritten in order), JSON summary, SVG plots.
pub fn write_sweep(dir: &Path, r: &SweepResult) -> std::io::Result<()> {
    use crate::plot::{BifurcationSet, Figure, SweepCurve};
    let io = |e: crate::post::PostError| std::io::Error::other(e.to_string());
    let csv = crate::post::sweep_csv(&r.csv_columns(), &r.csv_rows());
    crate::post::write_atomic(&dir.join("sweep.csv"), csv.as_bytes())?;
    let pc: String = std::iter::once(POINCARE_HEADER.to_string())
        .chain(
            r.runs
                .iter()
                .flat_map(|run| run.steps.iter().map(|s| poincare_line(run.direction, s))),
        )
        .collect();
    crate::post::write_atomic(&dir.join("poincare.csv"), pc.as_bytes())?;
    crate::post::write_atomic(&dir.join("summary.json"), r.to_json().as_bytes())?;
    let dir_of = |d: RunDirection| match d {
        RunDirection::Up => crate::plot::Direction::Up,
        RunDirection::Down => crate::plot::Direction::Down,
    };
    let xl = sweep_axis(r);
    let xf = shown_factor(r);
    let u = DteUnits::of(r.header.dimensionless);
    let mut curves = Vec::new();
    for run in &r.runs {
        let Some(first) = run.steps.first() else {
            continue;
        };
        // Unbounded steps (diverged) have no values to draw.
        let steps: Vec<&Step> = run.steps.iter().filter(|s| !s.is_unbounded()).collect();
        if steps.is_empty() {
            continue;
        }
        for (i, m) in first.meshes.iter().enumerate() {
            curves.push(SweepCurve {
                mesh: m.name.clone(),
                direction: dir_of(run.direction),
                param: steps.iter().map(|s| s.value * xf).collect(),
                values: steps
                    .iter()
                    .map(|s| s.meshes.get(i).map_or(0.0, |m| m.rms_dte_m * u.dte_factor))
                    .collect(),
            });
        }
    }
    if !curves.is_empty() {
        let fig = Figure::new("RMS of the dynamic transmission error", &xl, u.rms_label)
            .of_model(r.title.as_deref());
        crate::post::write_atomic(
            &dir.join("rms.svg"),
            crate::plot::rms_curves(&fig, &curves)
                .map_err(io)?
                .as_bytes(),
        )?;
    }
    let names: Vec<String> = r
        .runs
        .first()
        .and_then(|run| run.steps.first())
        .map(|s| s.meshes.iter().map(|m| m.name.clone()).collect())
        .unwrap_or_default();
    for (i, name) in names.iter().enumerate() {
        let sets: Vec<BifurcationSet> = r
            .runs
            .iter()
            .map(|run| BifurcationSet {
                direction: dir_of(run.direction),
                param: run
                    .steps
                    .iter()
                    .filter(|s| !s.is_unbounded())
                    .map(|s| s.value * xf)
                    .collect(),
                samples: run
                    .steps
                    .iter()
                    .filter(|s| !s.is_unbounded())
                    .map(|s| {
                        s.meshes
                            .get(i)
                            .map(|m| m.poincare_dte_m.iter().map(|v| v * u.dte_factor).collect())
                            .unwrap_or_default()
                    })
                    .collect(),
            })
            .collect();
        let fig = Figure::new(
            &format!("Bifurcation diagram, {name}"),
            &xl,
            u.poincare_label,
        )
        .of_model(r.title.as_deref());
        if let Ok(svg) = crate::plot::bifurcation_diagram(&fig, &sets) {
            crate::post::write_atomic(
                &dir.join(format!("bifurcation_{}.svg", sanitize(name))),
                svg.as_bytes(),
            )?;
        }
    }
    write_details(dir, r)
}

/// The figures of the `--detail` steps of `r` (those that kept their records).
fn write_details(dir: &Path, r: &SweepResult) -> std::io::Result<()> {
    let u = DteUnits::of(r.header.dimensionless);
    for run in &r.runs {
        for s in &run.steps {
            if let Some(rec) = &s.record {
                write_detail(dir, r, run.direction, s, rec, u)?;
            }
        }
    }
    Ok(())
}

/// The figures of one kept window, shared by `simulate --out` and the sweep's
/// `--detail` steps: DTE time history of every mesh, then per mesh its phase portrait
/// (with the Poincare points at the first mesh's period), Poincare map and spectrum
/// with 1/2x, 1x and 2x mesh-order markers.
pub(crate) struct Window<'a> {
    /// Appended to every title: "at 3000 rpm", "up sweep, value 0.9".
    pub at: &'a str,
    /// The model's title, under every figure.
    pub model: Option<&'a str>,
    pub names: Vec<&'a str>,
    pub time: &'a [f64],
    pub step_s: f64,
    pub mesh_frequency_hz: Vec<f64>,
    pub dte: &'a [Vec<f64>],
    pub dte_rate: &'a [Vec<f64>],
    /// How the DTE and its rate are shown.
    pub units: DteUnits,
}

/// Plot units of the DTE: dimensional (um, mm/s, m) or dimensionless (`DTE / b`,
/// `DTE rate / (b omega_n)`, records already divided).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DteUnits {
    /// Factor from the record to the plotted DTE, and its axis label.
    pub dte_factor: f64,
    pub dte_label: &'static str,
    pub rate_factor: f64,
    pub rate_label: &'static str,
    /// Label of a spectrum amplitude (in the record's unit).
    pub amplitude_label: &'static str,
    /// Label of RMS curves and Poincare samples.
    pub rms_label: &'static str,
    pub poincare_label: &'static str,
    /// Factor from the record's time to the plotted time, its label, and the label of
    /// the spectrum's frequency axis (the record's frequency unit).
    pub time_factor: f64,
    pub time_label: &'static str,
    pub frequency_label: &'static str,
}

impl DteUnits {
    /// Records in metres and m/s.
    pub const SI: DteUnits = DteUnits {
        dte_factor: 1e6,
        dte_label: "DTE (µm)",
        rate_factor: 1e3,
        rate_label: "DTE rate (mm/s)",
        amplitude_label: "amplitude (m)",
        rms_label: "RMS DTE (µm)",
        poincare_label: "Poincare DTE (µm)",
        time_factor: 1e3,
        time_label: "time (ms)",
        frequency_label: "frequency (Hz)",
    };
    /// Records divided by the half backlash `b` (the rate by `b omega_n`).
    pub const DIMENSIONLESS: DteUnits = DteUnits {
        dte_factor: 1.0,
        dte_label: "DTE / b",
        rate_factor: 1.0,
        rate_label: "DTE rate / (b omega_n)",
        amplitude_label: "amplitude / b",
        rms_label: "RMS DTE / b",
        poincare_label: "Poincare DTE / b",
        time_factor: 1e3,
        time_label: "time (ms)",
        frequency_label: "frequency (Hz)",
    };
    /// Records fully dimensionless (`gear simulate --dimensionless`): time in
    /// `tau = omega_n t` as well.
    pub const DIMENSIONLESS_TIME: DteUnits = DteUnits {
        time_factor: 1.0,
        time_label: "dimensionless time tau = omega_n t",
        frequency_label: "frequency (cycles per unit tau)",
        ..DteUnits::DIMENSIONLESS
    };
    pub fn of(dimensionless: bool) -> DteUnits {
        if dimensionless {
            DteUnits::DIMENSIONLESS
        } else {
            DteUnits::SI
        }
    }
}

pub(crate) fn write_window_figures(dir: &Path, w: &Window) -> std::io::Result<()> {
    use crate::plot::{Figure, Trace};
    let io = |e: crate::post::PostError| std::io::Error::other(e.to_string());
    std::fs::create_dir_all(dir)?;
    let at = w.at;
    let u = w.units;
    let t_ms: Vec<f64> = w.time.iter().map(|t| t * u.time_factor).collect();
    let traces: Vec<Trace> = w
        .names
        .iter()
        .enumerate()
        .map(|(i, name)| Trace {
            name: (*name).to_string(),
            t: t_ms.clone(),
            y: w.dte[i].iter().map(|x| x * u.dte_factor).collect(),
        })
        .collect();
    let fig = Figure::new(
        &format!("Dynamic transmission error, {at}"),
        u.time_label,
        u.dte_label,
    )
    .of_model(w.model);
    crate::post::write_atomic(
        &dir.join("dte.svg"),
        crate::plot::time_history(&fig, &traces)
            .map_err(io)?
            .as_bytes(),
    )?;
    let period = 1.0
        / w.mesh_frequency_hz
            .first()
            .copied()
            .filter(|f| *f > 0.0)
            .unwrap_or(1.0);
    let popts = crate::post::PoincareOptions {
        t0: w.time.first().copied().unwrap_or(0.0),
        dt: w.step_s,
        period,
        phase: 0.0,
    };
    for (i, name) in w.names.iter().enumerate() {
        let n = sanitize(name);
        let x: Vec<f64> = w.dte[i].iter().map(|x| x * u.dte_factor).collect();
        let v: Vec<f64> = w.dte_rate[i].iter().map(|x| x * u.rate_factor).collect();
        let pts = crate::post::poincare_points(&x, &v, &popts).ok();
        let fig = Figure::new(
            &format!("Phase portrait, {name}, {at}"),
            u.dte_label,
            u.rate_label,
        )
        .of_model(w.model);
        crate::post::write_atomic(
            &dir.join(format!("{n}_phase.svg")),
            crate::plot::phase_portrait(&fig, &x, &v, pts.as_deref())
                .map_err(io)?
                .as_bytes(),
        )?;
        if let Some(p) = &pts {
            let fig = Figure::new(
                &format!("Poincare map, {name}, {at}"),
                u.dte_label,
                u.rate_label,
            )
            .of_model(w.model);
            if let Ok(svg) = crate::plot::poincare_map(&fig, p) {
                crate::post::write_atomic(&dir.join(format!("{n}_poincare.svg")), svg.as_bytes())?;
            }
        }
        if let Ok(spec) = crate::post::amplitude_spectrum(
            &w.dte[i],
            w.step_s,
            &crate::post::SpectrumOptions::default(),
        ) {
            let fm = w.mesh_frequency_hz.get(i).copied().unwrap_or(0.0);
            let fig = Figure::new(
                &format!("DTE spectrum, {name}, {at}"),
                u.frequency_label,
                u.amplitude_label,
            )
            .of_model(w.model);
            let markers: Vec<crate::plot::OrderMarker> =
                [(0.5, "1/2x mesh"), (1.0, "1x mesh"), (2.0, "2x mesh")]
                    .iter()
                    .map(|(o, l)| crate::plot::OrderMarker {
                        frequency_hz: o * fm,
                        label: (*l).into(),
                    })
                    .collect();
            crate::post::write_atomic(
                &dir.join(format!("{n}_spectrum.svg")),
                crate::plot::spectrum_plot(&fig, &spec, &markers, Some(4.0 * fm))
                    .map_err(io)?
                    .as_bytes(),
            )?;
        }
    }
    Ok(())
}

pub(crate) fn write_detail(
    dir: &Path,
    r: &SweepResult,
    d: RunDirection,
    s: &Step,
    rec: &Record,
    units: DteUnits,
) -> std::io::Result<()> {
    // "up sweep, 8950.38 rpm", "down sweep, frequency_ratio 0.9", "up sweep, backlash 0.1 mm".
    let value = crate::render::number(s.value * shown_factor(r));
    let unit = r
        .shown
        .as_ref()
        .map_or(r.header.unit.as_str(), |u| u.symbol.as_str());
    let at = match (r.header.param.as_str(), unit) {
        ("speed", u) => format!("{} sweep, {value} {u}", d.name()),
        (p, "") => format!("{} sweep, {p} {value}", d.name()),
        (p, u) => format!("{} sweep, {p} {value} {u}", d.name()),
    };
    let w = Window {
        at: &at,
        model: r.title.as_deref(),
        names: s.meshes.iter().map(|m| m.name.as_str()).collect(),
        time: &rec.time,
        step_s: rec.step_s,
        mesh_frequency_hz: rec.mesh_frequency_hz.clone(),
        dte: &rec.dte,
        dte_rate: &rec.dte_rate,
        units,
    };
    write_window_figures(&dir.join(format!("detail_{}_{:04}", d.name(), s.index)), &w)
}

/// The files of `gear response --out`: `response.csv`, `response.json` and per probed
/// quantity and mesh a Bode plot (`NAME_amplitude.svg` on a logarithmic axis and
/// `NAME_phase.svg`, one curve per excitation order, against the reference speed).
pub(crate) fn write_response(
    dir: &Path,
    r: &crate::response::ResponseResult,
) -> std::io::Result<()> {
    use crate::plot::{BodeCurve, Figure};
    let io = |e: crate::post::PostError| std::io::Error::other(e.to_string());
    std::fs::create_dir_all(dir)?;
    crate::post::write_atomic(&dir.join("response.csv"), r.to_csv().as_bytes())?;
    crate::post::write_atomic(&dir.join("response.json"), r.to_json().as_bytes())?;
    let Some(first) = r.speeds.first() else {
        return Ok(());
    };
    // (label, unit, harmonics per speed) of every quantity.
    let mut series: Vec<(String, &str, Vec<&[crate::response::Harmonic]>)> = Vec::new();
    for (k, p) in first.probes.iter().enumerate() {
        let unit = r.units.get(k).copied().unwrap_or("");
        let per: Vec<&[crate::response::Harmonic]> = r
            .speeds
            .iter()
            .map(|s| s.probes[k].harmonics.as_slice())
            .collect();
        series.push((crate::response::probe_label(&p.name, &p.dof), unit, per));
    }
    for (k, m) in first.meshes.iter().enumerate() {
        let per: Vec<&[crate::response::Harmonic]> = r
            .speeds
            .iter()
            .map(|s| s.meshes[k].harmonics.as_slice())
            .collect();
        series.push((format!("{}.dte", m.name), "m", per));
    }
    for (label, unit, per) in &series {
        // One curve per order (or per frequency, for excitations at a fixed frequency).
        let mut amplitude: Vec<BodeCurve> = Vec::new();
        let mut phase: Vec<BodeCurve> = Vec::new();
        for (s, hs) in r.speeds.iter().zip(per) {
            for h in hs.iter() {
                let name = match h.order {
                    Some(o) => format!("order {}", crate::render::number(o)),
                    None => format!("{} Hz", crate::render::number(h.frequency_hz)),
                };
                let i = match amplitude.iter().position(|c| c.label == name) {
                    Some(i) => i,
                    None => {
                        amplitude.push(BodeCurve {
                            label: name.clone(),
                            points: Vec::new(),
                        });
                        phase.push(BodeCurve {
                            label: name,
                            points: Vec::new(),
                        });
                        amplitude.len() - 1
                    }
                };
                amplitude[i].points.push((s.speed_rpm, h.amplitude));
                phase[i].points.push((s.speed_rpm, h.phase_deg));
            }
        }
        if amplitude
            .iter()
            .all(|c| c.points.iter().all(|p| p.1 <= 0.0))
        {
            continue;
        }
        let n = sanitize(label);
        let fig = Figure::new(
            &format!("Frequency response, {label}"),
            "reference speed (rpm)",
            &format!("amplitude ({unit})"),
        );
        let svg = crate::plot::bode_plot(&fig, &amplitude, true).map_err(io)?;
        crate::post::write_atomic(&dir.join(format!("{n}_amplitude.svg")), svg.as_bytes())?;
        let fig = Figure::new(
            &format!("Phase, {label}"),
            "reference speed (rpm)",
            "phase (deg)",
        );
        let svg = crate::plot::bode_plot(&fig, &phase, false).map_err(io)?;
        crate::post::write_atomic(&dir.join(format!("{n}_phase.svg")), svg.as_bytes())?;
    }
    Ok(())
}

/// One deflected-shape figure per mode (`mode_N.svg`): the shafts' lines in the plane of
/// the mode's largest motion (`x` or `y`; the twist `rz` in a model without translations),
/// the real part of the shape divided by its largest entry.
pub(crate) fn write_mode_shapes(
    dir: &Path,
    sys: &crate::assemble::System,
    r: &crate::solve::modes::ModesResult,
) -> std::io::Result<()> {
    use crate::plot::{Figure, ShapeLine, ShapeSymbol};
    let io = |e: crate::post::PostError| std::io::Error::other(e.to_string());
    let g = &sys.graph;
    let axial = |n: usize| {
        let (p, a) = (g.nodes[n].position, g.nodes[n].axis);
        p[0] * a[0] + p[1] * a[1] + p[2] * a[2]
    };
    for m in r.modes.iter().filter(|m| !m.rigid_body) {
        let shape = crate::solve::modes::shape_entries(sys, &m.shape);
        let energy = |d: &str| -> f64 {
            shape
                .iter()
                .filter(|e| e.dof == d)
                .map(|e| e.re * e.re + e.im * e.im)
                .sum()
        };
        let plane = ["x", "y", "rz"]
            .into_iter()
            .max_by(|a, b| energy(a).total_cmp(&energy(b)))
            .unwrap_or("x");
        let value = |n: usize| {
            shape
                .iter()
                .zip(&g.dofs.labels)
                .find(|(e, (node, _))| *node == n && e.dof == plane)
                .map_or(0.0, |(e, _)| e.re)
        };
        // The plotted plane scaled to its own largest entry (a shape's largest entry may be
        // a tilt, in other units).
        let top = (0..g.nodes.len())
            .map(|n| value(n).abs())
            .fold(0.0, f64::max);
        let value = |n: usize| if top > 0.0 { value(n) / top } else { 0.0 };
        let mut owners: Vec<&str> = g.nodes.iter().map(|n| n.owner.as_str()).collect();
        owners.dedup();
        let lines: Vec<ShapeLine> = owners
            .iter()
            .map(|o| {
                let mut points: Vec<(f64, f64)> = (0..g.nodes.len())
                    .filter(|&n| g.nodes[n].owner == *o)
                    .map(|n| (axial(n) * 1e3, value(n)))
                    .collect();
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                ShapeLine {
                    name: (*o).to_string(),
                    points,
                }
            })
            .collect();
        let mut symbols: Vec<ShapeSymbol> = g
            .bodies
            .iter()
            .map(|b| ShapeSymbol::Body(axial(b.node) * 1e3, value(b.node)))
            .collect();
        for e in g
            .elements
            .iter()
            .filter(|e| e.kind == crate::lower::ElementKind::Bearing)
        {
            if let Some(&n) = e.nodes.first() {
                symbols.push(ShapeSymbol::Bearing(axial(n) * 1e3, value(n)));
            }
        }
        let fig = Figure::new(
            &format!(
                "Mode {}, {} Hz ({})",
                m.index,
                crate::render::number(m.frequency_hz),
                plane
            ),
            "axial position (mm)",
            &format!("{plane} (normalised)"),
        );
        let svg = crate::plot::mode_shape_plot(&fig, &lines, &symbols).map_err(io)?;
        crate::post::write_atomic(&dir.join(format!("mode_{}.svg", m.index)), svg.as_bytes())?;
    }
    Ok(())
}
