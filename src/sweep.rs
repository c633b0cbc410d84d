//! Continuation sweeps: the time response stepped over the speed, the dimensionless
//! mesh frequency or any `param` of the model, up and down, with per-step statistics,
//! Poincare samples and a motion class for every mesh, and the jumps between steps.
//!
//! - `speed`: the model is assembled once; each step builds the nonlinear system at its
//!   speed (`simulate::dynamic_model`).
//! - `frequency_ratio`: the value is `Omega = omega_m / omega_n` of the first mesh, where
//!   `omega_m` is its mesh frequency and `omega_n = sqrt(k_mean / m_e)` its natural
//!   frequency, with `m_e = 1 / (h^T M^-1 h)` the effective mass of the mesh along its
//!   line of action (`h` the mesh's coupling vector, `M` the mass matrix). For a
//!   torsional pair this is `m_e = 1 / (r1^2 / I1 + r2^2 / I2)` (in the relative
//!   coordinate `I_eq / r1^2`), the usual definition of papers 001 and 004. The step is
//!   run at the speed whose first mesh frequency is `Omega omega_n`.
//! - `param NAME`: each step checks the model's AST again with the typed override
//!   `NAME = value` (the value in the parameter's SI unit) over the compiled ones, and
//!   lowers and assembles it ([`Compiled::with_overrides`]); the file is not read again.
//!
//! Continuation: each step starts from the end state of the previous step of the same
//! direction; the first step from the static equilibrium (`continuation = false`
//! starts every step from it). `Direction::Both` runs up and down on two threads; each
//! direction is computed exactly as in a serial run, so the results are identical.
//!
//! Statistics are taken over the kept cycles (`cycles - discard`). `rms_dte_m` is the
//! RMS about the mean (the standard deviation, as `gear simulate` reports it and as the
//! paper-004 reference's `rms_ac`). Poincare samples are taken stroboscopically at the
//! period of the first mesh, locked to the excitation phase.
//!
//! A speed sweep of a model compiled from a string. The torsional pair is linear (no
//! backlash), so at every step the RMS DTE is the single-DOF response to the harmonic
//! transmission error `e`: `e r^2 / sqrt((1 - r^2)^2 + (2 zeta r)^2) / sqrt(2)`, with `r`
//! the mesh frequency `z n / 60` over the mesh mode's natural frequency
//! `f_n = sqrt(k (r_b1^2 / J_1 + r_b2^2 / J_2)) / 2 pi` (closed forms; the same check as
//! the crate's front page, here at two speeds):
//!
//! ```
//! use gear::pipeline::Compiled;
//! use gear::sweep::{run_sweep, SweepParam, SweepSpec};
//!
//! let text = "
//! node a { }
//! node b { }
//! gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
//! gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
//! mesh m { pinion = p  gear = w  stiffness = 3e8 N/m  damping = ratio(zeta = 0.1)  error = harmonic(amplitude = 5 um) }
//! model pair { dofs = torsional  reference = p  speed = 1000 rpm }
//! ";
//! let model = Compiled::from_source("pair.gear", text, &gear::Options::default())
//!     .map_err(|f| format!("{:?}", f.diagnostics))?;
//! let rad_s = |rpm: f64| rpm * std::f64::consts::PI / 30.0;
//! let spec = SweepSpec {
//!     param: SweepParam::Speed,
//!     from: rad_s(1000.0),
//!     to: rad_s(2000.0),
//!     steps: 2,
//!     cycles: 20,
//!     discard: 10,
//!     points_per_cycle: 64,
//!     ..SweepSpec::default()
//! };
//! let result = run_sweep(&model, &spec, None, &|_| {}).map_err(|e| e.to_string())?;
//! let (rb1, rb2) = (0.020 * 20f64.to_radians().cos(), 0.040 * 20f64.to_radians().cos());
//! let f_n = (3e8 * (rb1 * rb1 / 1e-4 + rb2 * rb2 / 1.6e-3)).sqrt() / (2.0 * std::f64::consts::PI);
//! for step in &result.runs[0].steps {
//!     let r = 20.0 * step.speed_rpm / 60.0 / f_n;
//!     let expected = 5e-6 * r * r / ((1.0 - r * r).powi(2) + (0.2 * r).powi(2)).sqrt() / 2f64.sqrt();
//!     let rms = step.meshes[0].rms_dte_m;
//!     assert!((rms - expected).abs() < 0.01 * expected, "{} rpm: {rms} vs {expected}", step.speed_rpm);
//! }
//! assert!((result.runs[0].steps[1].speed_rpm - 2000.0).abs() < 1e-9);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::assemble::System;
use crate::check::Override;
use crate::pipeline::Compiled;
use crate::post::{self, ClassifyOptions, JumpGroup, JumpOptions, MeshCurve, Motion, MotionInput};
use crate::simulate::{self, SimulateOptions};
use crate::units::Dim;
use serde::Serialize;
use std::f64::consts::PI;
use std::sync::OnceLock;

mod lyapunov;
pub(crate) use lyapunov::{rigid_modes, step_lyapunov, LyapunovInput, StepLyapunov};

use crate::analysis::KeptByDefault;
pub use crate::analysis::{Direction, Discard, SweepParam, SweepSettings, SweepSpec};

/// One direction of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunDirection {
    /// From the first value to the last.
    Up,
    /// From the last value to the first.
    Down,
}

impl RunDirection {
    /// `up` or `down`.
    pub fn name(self) -> &'static str {
        match self {
            RunDirection::Up => "up",
            RunDirection::Down => "down",
        }
    }
}

/// An `f64` that JSON wrote as `null` (serde_json writes NaN so: the values of an
/// unbounded step) read back as NaN; a shard's steps go through JSON to `gear merge`.
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize as _;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// Share of the kept time a mesh spends in each contact state (they add up to 1).
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ContactFractions {
    /// Drive flank in contact.
    #[serde(deserialize_with = "nan_if_null")]
    pub drive: f64,
    /// Teeth apart (inside the backlash).
    #[serde(deserialize_with = "nan_if_null")]
    pub open: f64,
    /// Back flank in contact.
    #[serde(deserialize_with = "nan_if_null")]
    pub back: f64,
}

/// A spectral line of the kept DTE window.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Line {
    /// Frequency of the line (Hz).
    pub frequency_hz: f64,
    /// Amplitude of the DTE at that frequency (m; half backlashes when dimensionless).
    pub amplitude_m: f64,
    /// Frequency over the mesh frequency of this mesh.
    pub mesh_order: f64,
}

/// One mesh at one step.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct MeshStep {
    /// Mesh name.
    pub name: String,
    /// RMS about the mean over the kept cycles.
    #[serde(deserialize_with = "nan_if_null")]
    pub rms_dte_m: f64,
    /// Peak-to-peak DTE over the kept cycles (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub p2p_dte_m: f64,
    /// Largest DTE over the kept cycles (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub max_dte_m: f64,
    /// Smallest DTE over the kept cycles (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub min_dte_m: f64,
    /// Mean DTE over the kept cycles (m).
    #[serde(deserialize_with = "nan_if_null")]
    pub mean_dte_m: f64,
    /// Largest dynamic mesh force over the static one (not computed per sweep step: `None`).
    pub dynamic_factor: Option<f64>,
    /// Time shares of the contact states.
    pub contact: ContactFractions,
    /// "period-1", "period-2", ..., "quasi-periodic", "chaotic", "unresolved".
    pub motion: Motion,
    /// Largest Lyapunov exponent of the step times the excitation period (`--lyapunov`;
    /// a property of the whole system, the same for every mesh).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov_per_period: Option<f64>,
    /// DTE sampled once per excitation period over the kept cycles (m).
    pub poincare_dte_m: Vec<f64>,
    /// Dominant spectral lines of the kept DTE (`spectrum` on).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub spectrum: Vec<Line>,
}

/// The kept time records of one step (for detail plots).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Record {
    /// Sample times (s).
    pub time: Vec<f64>,
    /// Time step (s).
    pub step_s: f64,
    /// DTE of each mesh at the sample times (m).
    pub dte: Vec<Vec<f64>>,
    /// Its rate (m/s).
    pub dte_rate: Vec<Vec<f64>>,
    /// Mesh frequency of each mesh (Hz).
    pub mesh_frequency_hz: Vec<f64>,
}

/// One value of the swept parameter: the motion found and each mesh's statistics.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Step {
    /// Position in the sweep's values (0-based, in sweep order).
    pub index: usize,
    /// The parameter (rpm for speed sweeps, SI for params, plain for frequency_ratio).
    pub value: f64,
    /// Reference speed of the step (rpm).
    pub speed_rpm: f64,
    /// The class of the whole system's motion ([`post::system_motion`] over the meshes,
    /// whose own classes can disagree).
    pub motion: Motion,
    /// The length scale of a dimensionless sweep: the half backlash of the mesh.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub half_backlash_m: Option<f64>,
    /// Why the step is `unbounded`: the integrator's divergence message.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diverged: Option<String>,
    /// How the Lyapunov exponent was estimated: "benettin" or "rosenstein".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lyapunov_method: Option<String>,
    /// Statistics of each mesh, in the element graph's order.
    pub meshes: Vec<MeshStep>,
    /// The periodic orbit the step settled on and its Floquet multipliers (`--floquet`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub floquet: Option<crate::continuation::settled::SettledOrbit>,
    /// The kept time records, for the `detail` values only.
    #[serde(skip)]
    pub record: Option<Record>,
}

/// The steps of one direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Run {
    /// Up or down.
    pub direction: RunDirection,
    /// Its steps, in the order they were run.
    pub steps: Vec<Step>,
    /// State at the end of the last step (continuation, resume).
    #[serde(skip)]
    pub end_state: Option<(Vec<f64>, Vec<f64>)>,
}

/// What a sweep ran with: the settings its JSON, CSV and figures name, kept once for a
/// whole sweep ([`SweepResult`]) and a shard's record (`results::ShardRecord`), so the
/// two cannot drift apart.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SweepHeader {
    /// Name of the swept parameter (`speed`, `frequency_ratio` or a param).
    pub param: String,
    /// Unit of the values: "rpm", an SI unit, or "" (dimensionless).
    pub unit: String,
    /// Integrator word (`newmark`, `rk4`, `rk45`).
    pub integrator: String,
    /// Mesh cycles integrated per step.
    pub cycles: usize,
    /// Cycles discarded per step before the kept ones.
    pub discard: usize,
    /// Time steps per mesh cycle.
    pub points_per_cycle: usize,
    /// Whether each step started from the previous step's end state.
    pub continuation: bool,
    /// DTE values divided by the half backlash (keys `rms_dte`, `poincare_dte`, ...).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub dimensionless: bool,
    /// omega_n of the first mesh (rad/s), for frequency_ratio sweeps.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub natural_frequency_rad_s: Option<f64>,
}

/// A finished sweep: its settings, each direction's steps, and the jumps between
/// branches found where the up and down runs disagree.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepResult {
    /// The model's title, for the figures.
    #[serde(skip)]
    pub title: Option<String>,
    /// The unit the text shows the values in, when the range was written in another unit
    /// than [`SweepResult::unit`] (`--from 0.05mm`: mm); the JSON and CSV stay in `unit`.
    #[serde(skip)]
    pub(crate) shown: Option<ShownUnit>,
    /// What the sweep ran with (its JSON keys at this level).
    #[serde(flatten)]
    pub header: SweepHeader,
    /// One run per direction.
    pub runs: Vec<Run>,
    /// Jumps between the up and down branches (hysteresis).
    pub jumps: Vec<JumpGroup>,
    /// What the reduction keeps and the error it makes, at the model's reference speed
    /// (`None`: the full model).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) reduction: Option<crate::reduction::ReductionEstimate>,
}

/// Reported after every step (from the thread that computed it).
pub struct StepEvent<'a> {
    /// Direction of the step.
    pub direction: RunDirection,
    /// The step just finished.
    pub step: &'a Step,
    /// The state `(q, v)` it ended in, when it ended bounded.
    pub end_state: Option<&'a (Vec<f64>, Vec<f64>)>,
}

/// What an interrupted sweep had computed: per direction, the steps done (in sweep
/// order, from the first) and the state to continue from.
#[derive(Debug, Clone, Default)]
pub struct Resume {
    /// Steps of the up run done.
    pub up: Vec<Step>,
    /// State `(q, v)` at the end of the last up step.
    pub up_state: Option<(Vec<f64>, Vec<f64>)>,
    /// Steps of the down run done.
    pub down: Vec<Step>,
    /// State `(q, v)` at the end of the last down step.
    pub down_state: Option<(Vec<f64>, Vec<f64>)>,
}

/// Why a sweep failed.
#[derive(Debug)]
pub enum SweepError {
    /// Reading or writing a file failed.
    Io(std::io::Error),
    /// The model has errors (the diagnostics, with the source text).
    Model(String, Vec<crate::Diagnostic>),
    /// Settings that cannot be run (message for the user).
    Usage(String),
    /// A usage error with its own code (the flags ask for what cannot be run, e.g.
    /// E1056); exit 2.
    Flag(Box<crate::Diagnostic>),
    /// A step failed (not a divergence, which is an `unbounded` step), or a direction's
    /// thread did not finish.
    Step(StepError),
    /// A result file or directory could not be written.
    Write(std::path::PathBuf, std::io::Error),
    /// The step-by-step files could not be written.
    StepFiles(String),
    /// `--resume` found nothing to continue.
    Resume(String),
}

impl SweepError {
    /// The exit code: 1 when the model or a step failed, 2 for a usage or I/O error.
    pub fn exit_code(&self) -> u8 {
        match self {
            SweepError::Model(..) | SweepError::Step(_) => 1,
            _ => 2,
        }
    }
}

impl crate::diagnostics::IntoDiagnostics for SweepError {
    fn into_diagnostics(self) -> Vec<crate::Diagnostic> {
        use crate::diagnostics::{codes, Diagnostic};
        match self {
            SweepError::Model(_, d) => d,
            SweepError::Flag(d) => vec![*d],
            e => vec![Diagnostic::error(codes::UNCODED, e.to_string())],
        }
    }
}

impl std::fmt::Display for SweepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SweepError::Io(e) => write!(f, "{e}"),
            SweepError::Model(_, d) => write!(f, "the model has {} error(s)", d.len()),
            SweepError::Usage(m) => f.write_str(m),
            SweepError::Flag(d) => f.write_str(&d.message),
            SweepError::Step(e) => write!(f, "{e}"),
            SweepError::Write(p, e) => write!(f, "cannot write `{}`: {e}", p.display()),
            SweepError::StepFiles(e) => write!(f, "cannot write the sweep files: {e}"),
            SweepError::Resume(e) => write!(f, "--resume: {e}"),
        }
    }
}

/// Why a sweep stopped at a step.
#[derive(Debug)]
pub enum StepError {
    /// Step `step` (1-based, in the order of `direction`) at the value `value` of the
    /// parameter `param` (in its output unit) failed for `cause`.
    At {
        /// Up or down.
        direction: RunDirection,
        /// Step number, 1-based, in the order of `direction`.
        step: usize,
        /// The swept parameter.
        param: String,
        /// Its value at the step (output unit).
        value: f64,
        /// What failed.
        cause: StepCause,
    },
    /// The cycles to discard (`discard = auto`) cannot be worked out at a step.
    Discard(crate::solve::SolverError),
    /// The thread running one direction panicked.
    DirectionPanicked(RunDirection),
    /// The thread running one step of a parallel chunk panicked.
    StepPanicked,
}

/// What failed at a step.
#[derive(Debug)]
pub enum StepCause {
    /// The nonlinear system cannot be built at the step's value (the diagnostics).
    Build(Vec<crate::Diagnostic>),
    /// The time integration failed for a reason other than divergence.
    Simulate(simulate::SimulateError),
    /// The statistics of mesh `mesh`'s kept window cannot be taken.
    Statistics {
        /// Mesh name.
        mesh: String,
        /// What is wrong with its window.
        error: post::PostError,
    },
}

impl std::fmt::Display for StepError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepError::At {
                direction,
                step,
                param,
                value,
                cause,
            } => write!(
                f,
                "{} sweep, step {step} ({param} = {}): {cause}",
                direction.name(),
                crate::render::number(*value)
            ),
            StepError::Discard(e) => write!(f, "{e}"),
            StepError::DirectionPanicked(d) => write!(f, "the {} sweep panicked", d.name()),
            StepError::StepPanicked => f.write_str("a sweep step panicked"),
        }
    }
}

impl std::fmt::Display for StepCause {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StepCause::Build(d) => match d.first() {
                Some(d) => f.write_str(&d.message),
                None => f.write_str("the dynamic system cannot be built"),
            },
            StepCause::Simulate(e) => write!(f, "{e}"),
            StepCause::Statistics { mesh, error } => write!(f, "mesh `{mesh}`: {error}"),
        }
    }
}

/// The `I`-th of `N` slices of independent work (1-based, as Slurm's array task ids):
/// the rows of a map (`gear map --shard`), the directions or the `--no-continuation`
/// steps of a sweep ([`work_units`], `gear sweep --shard`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
pub struct Shard {
    /// Which slice, from 1.
    pub index: usize,
    /// How many slices.
    pub count: usize,
}

impl Shard {
    /// All the work: one slice.
    pub const WHOLE: Shard = Shard { index: 1, count: 1 };

    /// `I/N` with `1 <= I <= N`.
    pub fn parse(s: &str) -> Result<Shard, String> {
        let bad = || format!("give the shard as I/N with 1 <= I <= N, found `{s}`");
        let (i, n) = s.trim().split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if index == 0 || index > count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }

    /// The items of `0..rows` in this slice: every `count`-th from `index - 1`
    /// (neighbouring rows or steps cost about the same, so the slices take about the
    /// same time).
    pub fn rows(&self, rows: usize) -> Vec<usize> {
        (0..rows)
            .filter(|r| r % self.count == self.index - 1)
            .collect()
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// The independent pieces of a sweep's work, in the order [`Shard::rows`] slices them:
/// with continuation the directions (up before down; each step needs the one before it),
/// without it every step of every direction (up's steps, then down's).
pub fn work_units(spec: &SweepSpec) -> Vec<(RunDirection, Option<usize>)> {
    let dirs: &[RunDirection] = match spec.direction {
        Direction::Up => &[RunDirection::Up],
        Direction::Down => &[RunDirection::Down],
        Direction::Both => &[RunDirection::Up, RunDirection::Down],
    };
    if spec.continuation {
        dirs.iter().map(|&d| (d, None)).collect()
    } else {
        dirs.iter()
            .flat_map(|&d| (0..spec.steps).map(move |i| (d, Some(i))))
            .collect()
    }
}

/// Whether step `i` of direction `d` is in `shard`'s slice of [`work_units`].
fn in_shard(
    units: &[(RunDirection, Option<usize>)],
    shard: &Shard,
    d: RunDirection,
    i: usize,
) -> bool {
    shard.rows(units.len()).into_iter().any(|u| match units[u] {
        (ud, None) => ud == d,
        (ud, Some(ui)) => ud == d && ui == i,
    })
}

/// The parameter values of the sweep, in SI, from `from` to `to` (both included).
pub(crate) fn values(spec: &SweepSpec) -> Vec<f64> {
    let n = spec.steps.max(1);
    if n == 1 {
        return vec![spec.from];
    }
    (0..n)
        .map(|i| spec.from + (spec.to - spec.from) * i as f64 / (n - 1) as f64)
        .collect()
}

/// `omega_n = sqrt(k / m_e)`, `m_e = 1 / (h^T M^-1 h)` of the first mesh (module docs),
/// and the first mesh frequency per rad/s of the reference speed.
pub fn mesh_natural_frequency(sys: &System) -> Result<(f64, f64), String> {
    let me = sys
        .meshes
        .first()
        .ok_or("frequency_ratio needs a mesh in the model")?;
    let gm = sys
        .graph
        .meshes
        .first()
        .ok_or("frequency_ratio needs a mesh in the model")?;
    let n = sys.n();
    let m = nalgebra::DMatrix::from_fn(n, n, |i, j| sys.m[(i, j)]);
    let h = nalgebra::DVector::from_column_slice(&me.h);
    let x = m
        .clone()
        .lu()
        .solve(&h)
        .ok_or("the mass matrix is singular: no mesh natural frequency")?;
    let hmh = h.dot(&x);
    if hmh <= 0.0 || me.k <= 0.0 {
        return Err("the first mesh has no stiffness or no mass on its line of action".into());
    }
    let wn = (me.k * hmh).sqrt();
    let per_speed = gm.mesh_frequency(1.0);
    if per_speed <= 0.0 {
        return Err("the first mesh does not turn with the reference speed".into());
    }
    Ok((wn, per_speed))
}

/// How each step's system is obtained.
pub(crate) enum Source<'a> {
    /// Speed and frequency-ratio sweeps: the compiled system at every value.
    Fixed(&'a Compiled),
    /// A param sweep: the model compiled again from memory at every value, with the
    /// param `name` (of dimension `dim`) set to it.
    Param {
        model: &'a Compiled,
        name: String,
        dim: Dim,
    },
}

impl Source<'_> {
    /// The system and reference speed (rad/s) at the sweep's value `v`; a param sweep
    /// builds its system into `owned`, which holds it for the caller.
    pub(crate) fn at<'s>(
        &'s self,
        v: f64,
        to_speed: &(dyn Fn(f64) -> f64 + Sync),
        owned: &'s mut Option<System>,
    ) -> Result<(&'s System, f64), SweepError> {
        match self {
            Source::Fixed(c) => Ok((&c.system, to_speed(v))),
            Source::Param { model, name, dim } => {
                let (sys, _) = model
                    .with_overrides(&[Override::si(name, v, *dim)])
                    .map_err(|d| SweepError::Model(model.text.clone(), d))?;
                let sys = owned.insert(sys);
                let speed = sys.speed;
                Ok((sys, speed))
            }
        }
    }

    /// The system compiled without the sweep's value (its size is every step's).
    fn compiled(&self) -> &System {
        match self {
            Source::Fixed(c) | Source::Param { model: c, .. } => &c.system,
        }
    }
}

/// `--discard auto`: the largest over the sweep's values `vals` of the cycles the
/// slowest lightly damped mode needs to decay to [`simulate::AUTO_DISCARD_DECAY`]
/// (one eigenproblem per value: at a higher speed the same decay time is more mesh
/// cycles, and the modes move with the speed or the param).
fn auto_discard_over(
    spec: &SweepSpec,
    source: &Source,
    to_speed: &(dyn Fn(f64) -> f64 + Sync),
    vals: &[f64],
    runs: usize,
) -> Result<usize, SweepError> {
    let keep = spec.cycles - spec.discard;
    let mut most = 0;
    for &v in vals {
        let mut owned = None;
        let (sys, speed) = source.at(v, to_speed, &mut owned)?;
        let at = format!(
            "at {} = {}",
            spec.param.name(),
            crate::render::number(spec.output_value(v))
        );
        let Ok(dm) = simulate::dynamic_model(sys, speed) else {
            // The step itself reports why the dynamic system cannot be built.
            continue;
        };
        let Some(mesh_frequency) = dm.meshes.first().map(|m| m.mesh_frequency) else {
            continue;
        };
        let n = simulate::auto_discard(
            simulate::slowest_mode(&sys.at_speed(speed)),
            mesh_frequency,
            keep,
            spec.points_per_cycle,
            vals.len() * runs,
            &at,
        )
        .map_err(|e| SweepError::Step(StepError::Discard(e)))?;
        most = most.max(n);
    }
    Ok(most)
}

/// The SI unit of a model parameter, from the compiled model.
pub(crate) fn param_dim(model: &Compiled, name: &str) -> Result<Dim, SweepError> {
    crate::lower::analysis::param_dim(&model.model, &SweepParam::Param(name.to_string()))
        .map_err(SweepError::Usage)
}

/// The unit a sweep's values are written in (CSV column, axis label): rpm for a speed
/// sweep, none for a frequency ratio, the SI unit of a param (none for an unknown one).
pub(crate) fn axis_unit(model: &Compiled, param: &SweepParam) -> String {
    match param {
        SweepParam::Speed => "rpm".into(),
        SweepParam::FrequencyRatio => String::new(),
        SweepParam::Param(n) => model.param_dim(n).map(|d| d.si_unit()).unwrap_or_default(),
    }
}

/// `gear sweep`'s flags: the settings of a sweep analysis block (`from` and `to` SI).
pub type SweepArgs = SweepSettings;

/// The sweep spec from the caller's settings `a` over the `sweep` analysis block's
/// `block` (which applies only when it sweeps the same parameter) and the defaults
/// ([`SweepSpec::default`]).
pub fn sweep_spec(
    a: &SweepSettings,
    block: Option<&SweepSettings>,
) -> Result<SweepSpec, SweepError> {
    let usage = SweepError::Usage;
    let param = a
        .param
        .clone()
        .or_else(|| block.map(SweepSettings::param_or_speed))
        .unwrap_or(SweepParam::Speed);
    let block = block.filter(|b| b.param_or_speed() == param);
    let value = |given: Option<f64>, end: fn(&SweepSettings) -> Option<f64>, key: &str| {
        given.or_else(|| block.and_then(end)).ok_or_else(|| {
            usage(format!(
                "--{key} is needed (the model has no sweep analysis of `{}` to take it from)",
                param.name()
            ))
        })
    };
    let from = value(a.from, |b| b.from, "from")?;
    let to = value(a.to, |b| b.to, "to")?;
    // The range is a set of values: `up` always runs from its smaller end to its
    // larger one, `down` back, and the steps are labelled so. A range written from
    // high to low without a direction runs down, in the order written.
    let written_down = from > to;
    let (from, to) = if written_down { (to, from) } else { (from, to) };
    let d = SweepSpec::default();
    let time = TimeCounts::of(a, block, &d)?;
    let steps = a.steps.or(block.and_then(|b| b.steps)).unwrap_or(d.steps);
    if steps < 2 {
        return Err(usage(
            "--steps must be at least 2 (both ends are included)".into(),
        ));
    }
    let direction = a
        .direction
        .or(block.and_then(|b| b.direction))
        .unwrap_or(if written_down {
            Direction::Down
        } else {
            Direction::Up
        });
    let switch = |f: fn(&SweepSettings) -> bool| f(a) || block.is_some_and(f);
    Ok(SweepSpec {
        param,
        from,
        to,
        steps,
        direction,
        cycles: time.cycles,
        discard: time.discard,
        auto_discard: time.auto_discard,
        points_per_cycle: time.points_per_cycle,
        integrator: a
            .integrator
            .or(block.and_then(|b| b.integrator))
            .unwrap_or(d.integrator),
        continuation: !a.no_continuation,
        tolerance: time.tolerance,
        detail: a.detail.clone(),
        spectrum: a.spectrum,
        lyapunov: switch(|s| s.lyapunov),
        dimensionless: switch(|s| s.dimensionless),
        floquet: switch(|s| s.floquet),
    })
}

/// The cycle counts, time steps and tolerance of a sweep's steps.
struct TimeCounts {
    cycles: usize,
    discard: usize,
    auto_discard: bool,
    points_per_cycle: usize,
    tolerance: f64,
}

impl TimeCounts {
    /// From the flags `a` over the block `block` and the defaults `d`: the cycle counts
    /// by the one resolver, [`crate::analysis::CycleCounts::resolve`] (a quarter of the
    /// cycles kept when neither gives `keep` or `discard`).
    fn of(
        a: &SweepSettings,
        block: Option<&SweepSettings>,
        d: &SweepSpec,
    ) -> Result<TimeCounts, SweepError> {
        let usage = SweepError::Usage;
        let below = block.map(SweepSettings::cycle_counts).unwrap_or_default();
        let window = a.cycle_counts().over(below).resolve(KeptByDefault::SWEEP);
        let points_per_cycle = a
            .points_per_cycle
            .or(block.and_then(|b| b.points_per_cycle))
            .unwrap_or(d.points_per_cycle);
        let tolerance = a
            .tolerance
            .or(block.and_then(|b| b.tolerance))
            .unwrap_or(d.tolerance);
        crate::limits::check_time_options(window.cycles, points_per_cycle, None, tolerance)
            .map_err(usage)?;
        window.check().map_err(usage)?;
        Ok(TimeCounts {
            cycles: window.cycles,
            discard: window.discard,
            auto_discard: window.auto,
            points_per_cycle,
            tolerance,
        })
    }
}

/// Run a sweep of a compiled model. A param sweep compiles the model again from memory
/// at every value ([`Compiled::with_overrides`]); nothing is read from its file.
pub fn run_sweep(
    model: &Compiled,
    spec: &SweepSpec,
    resume: Option<Resume>,
    on_step: &(dyn Fn(StepEvent<'_>) + Sync),
) -> Result<SweepResult, SweepError> {
    run_sweep_shard(model, spec, resume, Shard::WHOLE, on_step)
}

/// The steps of `shard`'s slice of a sweep's [`work_units`] (all of them for
/// [`Shard::WHOLE`], which is [`run_sweep`]): each step exactly as the whole sweep
/// computes it. The runs hold the slice's steps only (a direction outside the slice has
/// none), and the jumps are looked for in them; `gear merge` puts the slices together.
pub fn run_sweep_shard(
    model: &Compiled,
    spec: &SweepSpec,
    resume: Option<Resume>,
    shard: Shard,
    on_step: &(dyn Fn(StepEvent<'_>) + Sync),
) -> Result<SweepResult, SweepError> {
    if spec.steps == 0 {
        return Err(SweepError::Usage("a sweep needs at least one step".into()));
    }
    if spec.discard >= spec.cycles {
        return Err(SweepError::Usage(format!(
            "{} cycles discarded of {} integrated leave none to keep",
            spec.discard, spec.cycles
        )));
    }
    let axis = SweepAxis::of(model, spec)?;
    let dirs: Vec<RunDirection> = match spec.direction {
        Direction::Up => vec![RunDirection::Up],
        Direction::Down => vec![RunDirection::Down],
        Direction::Both => vec![RunDirection::Up, RunDirection::Down],
    };
    // Threads per direction for the independent steps of a `--no-continuation` sweep.
    let workers = (std::thread::available_parallelism().map_or(1, |n| n.get()) / dirs.len()).max(1);
    let to_speed = &*axis.to_speed;
    let auto;
    let spec = if spec.auto_discard {
        let discard = auto_discard_over(spec, &axis.source, to_speed, &values(spec), dirs.len())?;
        auto = SweepSpec {
            cycles: discard + (spec.cycles - spec.discard),
            discard,
            ..spec.clone()
        };
        &auto
    } else {
        spec
    };
    // Refuse what cannot fit before allocating the values and the steps.
    let sys = axis.source.compiled();
    let size = crate::limits::Integration {
        ndof: sys.n(),
        meshes: sys.meshes.len(),
        cycles: spec.cycles,
        points_per_cycle: spec.points_per_cycle,
        keep_cycles: spec.cycles - spec.discard,
    };
    // A speed sweep's steps inside every bearing coefficient table (E1101).
    if let Source::Fixed(c) = &axis.source {
        if let Some(d) = values(spec)
            .into_iter()
            .find_map(|v| c.system.speed_outside_tables(to_speed(v)))
        {
            return Err(SweepError::Model(c.text.clone(), vec![d]));
        }
    }
    let batch = if spec.continuation { 1 } else { workers };
    crate::limits::check_sweep(&size, spec.steps, dirs.len(), batch).map_err(SweepError::Usage)?;
    let vals = values(spec);
    let resume = resume.unwrap_or_default();
    let units = work_units(spec);
    let sweeper = Sweeper {
        spec,
        source: &axis.source,
        to_speed,
        on_step,
        workers,
        wanted: &|d, i| shard == Shard::WHOLE || in_shard(&units, &shard, d, i),
        slowest: Default::default(),
    };
    let job = |d: RunDirection| -> Result<Run, SweepError> {
        let (done, state) = match d {
            RunDirection::Up => (resume.up.clone(), resume.up_state.clone()),
            RunDirection::Down => (resume.down.clone(), resume.down_state.clone()),
        };
        let order: Vec<f64> = match d {
            RunDirection::Up => vals.clone(),
            RunDirection::Down => vals.iter().rev().copied().collect(),
        };
        sweeper.run_direction(d, &order, done, state)
    };
    let runs: Vec<Result<Run, SweepError>> = if dirs.len() == 2 {
        std::thread::scope(|s| {
            let h = s.spawn(|| job(RunDirection::Down));
            let up = job(RunDirection::Up);
            let down = h
                .join()
                .unwrap_or(Err(SweepError::Step(StepError::DirectionPanicked(
                    RunDirection::Down,
                ))));
            vec![up, down]
        })
    } else {
        dirs.iter().map(|d| job(*d)).collect()
    };
    let runs: Vec<Run> = runs.into_iter().collect::<Result<_, _>>()?;
    let jumps = jumps_of(&runs);
    Ok(SweepResult {
        title: model.system.graph.title.clone(),
        shown: None,
        header: SweepHeader {
            param: spec.param.name().to_string(),
            unit: axis.unit,
            integrator: spec.integrator.name().to_string(),
            cycles: spec.cycles,
            discard: spec.discard,
            points_per_cycle: spec.points_per_cycle,
            continuation: spec.continuation,
            dimensionless: spec.dimensionless,
            natural_frequency_rad_s: axis.natural_frequency,
        },
        runs,
        jumps,
        reduction: reduction_estimate(sys),
    })
}

/// The estimate of the error the sweep's reduction makes, at the model's reference
/// speed (the basis does not depend on the speed); a reduction that cannot be built has
/// failed the steps already.
pub(crate) fn reduction_estimate(
    sys: &crate::assemble::System,
) -> Option<crate::reduction::ReductionEstimate> {
    if sys.graph.reduction == crate::reduction::Reduction::None {
        return None;
    }
    let dm = simulate::dynamic_model(sys, sys.speed).ok()?;
    simulate::reduction_estimate(sys, &dm).ok().flatten()
}

/// What a sweep's parameter is: where each step's system comes from, the unit of the
/// values, the reference speed (rad/s) at a value, and omega_n of the first mesh for a
/// frequency-ratio sweep.
pub(crate) struct SweepAxis<'a> {
    pub(crate) source: Source<'a>,
    pub(crate) unit: String,
    pub(crate) to_speed: Box<dyn Fn(f64) -> f64 + Sync>,
    pub(crate) natural_frequency: Option<f64>,
}

impl<'a> SweepAxis<'a> {
    pub(crate) fn of(model: &'a Compiled, spec: &SweepSpec) -> Result<SweepAxis<'a>, SweepError> {
        Ok(match &spec.param {
            SweepParam::Speed => SweepAxis {
                source: Source::Fixed(model),
                unit: axis_unit(model, &spec.param),
                to_speed: Box::new(|w| w),
                natural_frequency: None,
            },
            SweepParam::FrequencyRatio => {
                let (wn, per) = mesh_natural_frequency(&model.system).map_err(SweepError::Usage)?;
                SweepAxis {
                    source: Source::Fixed(model),
                    unit: axis_unit(model, &spec.param),
                    to_speed: Box::new(move |r| r * wn / per),
                    natural_frequency: Some(wn),
                }
            }
            SweepParam::Param(name) => {
                let dim = param_dim(model, name)?;
                SweepAxis {
                    source: Source::Param {
                        model,
                        name: name.clone(),
                        dim,
                    },
                    unit: axis_unit(model, &spec.param),
                    to_speed: Box::new(|w| w),
                    natural_frequency: None,
                }
            }
        })
    }
}

/// The jumps of every run, looked for between its bounded steps.
pub(crate) fn jumps_of(runs: &[Run]) -> Vec<JumpGroup> {
    let mut jumps = Vec::new();
    for r in runs {
        if r.steps.len() < 2 {
            continue;
        }
        // Unbounded steps have no RMS: jumps are looked for between the others.
        let kept: Vec<&Step> = r.steps.iter().filter(|s| !s.is_unbounded()).collect();
        if kept.len() < 2 {
            continue;
        }
        let p: Vec<f64> = kept.iter().map(|s| s.value).collect();
        let names: Vec<String> = kept[0].meshes.iter().map(|m| m.name.clone()).collect();
        let curves: Vec<MeshCurve> = names
            .iter()
            .enumerate()
            .map(|(i, n)| MeshCurve {
                name: n.clone(),
                values: kept
                    .iter()
                    .map(|s| s.meshes.get(i).map_or(0.0, |m| m.rms_dte_m))
                    .collect(),
            })
            .collect();
        if let Ok(g) = post::group_jumps(r.direction.name(), &p, &curves, &JumpOptions::default()) {
            jumps.extend(g);
        }
    }
    jumps
}

/// The state a step ends in, the next one's start (`None`: the static equilibrium).
type EndState = Option<(Vec<f64>, Vec<f64>)>;

/// What every direction of a sweep shares.
struct Sweeper<'a> {
    spec: &'a SweepSpec,
    source: &'a Source<'a>,
    to_speed: &'a (dyn Fn(f64) -> f64 + Sync),
    on_step: &'a (dyn Fn(StepEvent<'_>) + Sync),
    /// Threads for the independent steps of a sweep without continuation.
    workers: usize,
    /// Whether step `i` of a direction is computed (a shard's slice; with continuation
    /// a direction's steps are all in or all out).
    wanted: &'a (dyn Fn(RunDirection, usize) -> bool + Sync),
    /// The slowest mode at each sweep value (by its bits) that `mark_unsettled` has
    /// asked for: the up and the down run of a sweep both visit every value, and the
    /// eigenproblem (0.1 s on paper 000's model) is a function of the value alone, so
    /// whichever direction comes second reads it here (the same value whichever thread
    /// computed it).
    slowest: std::sync::Mutex<std::collections::HashMap<u64, Option<simulate::SlowestMode>>>,
}

/// What the steps of one direction share: the indices whose records are kept and the
/// rigid-body modes of a speed or frequency-ratio sweep.
struct DirectionSteps {
    detail: Vec<usize>,
    fixed_rigid: OnceLock<Vec<(Vec<f64>, Vec<f64>)>>,
}

impl Sweeper<'_> {
    /// The steps of direction `d` over the values `order`, after the `steps` done
    /// already (resumed, continuing from `state`).
    fn run_direction(
        &self,
        d: RunDirection,
        order: &[f64],
        mut steps: Vec<Step>,
        mut state: EndState,
    ) -> Result<Run, SweepError> {
        let spec = self.spec;
        steps.truncate(order.len());
        if steps.is_empty() {
            state = None;
        }
        // Which step indices keep their records.
        let out_value = |v: f64| spec.output_value(v);
        let detail: Vec<usize> = spec
            .detail
            .iter()
            .filter_map(|&x| {
                (0..order.len()).min_by(|&a, &b| {
                    (out_value(order[a]) - x)
                        .abs()
                        .total_cmp(&(out_value(order[b]) - x).abs())
                })
            })
            .collect();
        let shared = DirectionSteps {
            detail,
            fixed_rigid: OnceLock::new(),
        };
        let compute = |i: usize, v: f64, start: EndState| self.step(d, i, v, start, &shared);
        let todo: Vec<(usize, f64)> = order
            .iter()
            .copied()
            .enumerate()
            .skip(steps.len())
            .filter(|&(i, _)| (self.wanted)(d, i))
            .collect();
        // With continuation each step needs the one before; without, the steps are
        // independent and run `workers` at a time, handed on in order (so the files, the
        // resume point and every result are those of a serial run).
        let batch = if spec.continuation {
            1
        } else {
            self.workers.max(1)
        };
        for chunk in todo.chunks(batch) {
            let results: Vec<Result<(Step, EndState), SweepError>> = if chunk.len() == 1 {
                let start = if spec.continuation {
                    state.take()
                } else {
                    None
                };
                vec![compute(chunk[0].0, chunk[0].1, start)]
            } else {
                let compute = &compute;
                std::thread::scope(|s| {
                    let handles: Vec<_> = chunk[1..]
                        .iter()
                        .map(|&(i, v)| s.spawn(move || compute(i, v, None)))
                        .collect();
                    let first = compute(chunk[0].0, chunk[0].1, None);
                    std::iter::once(first)
                        .chain(handles.into_iter().map(|h| {
                            h.join()
                                .unwrap_or(Err(SweepError::Step(StepError::StepPanicked)))
                        }))
                        .collect()
                })
            };
            for r in results {
                let (step, end) = r?;
                state = end;
                (self.on_step)(StepEvent {
                    direction: d,
                    step: &step,
                    end_state: state.as_ref(),
                });
                steps.push(step);
            }
        }
        Ok(Run {
            direction: d,
            steps,
            end_state: state,
        })
    }

    /// Step `i` of direction `d`, at the value `v`, from `start` (the static equilibrium
    /// when `None`): the step and its end state (`None` for an unbounded step, after
    /// which the next starts from rest).
    fn step(
        &self,
        d: RunDirection,
        i: usize,
        v: f64,
        start: EndState,
        shared: &DirectionSteps,
    ) -> Result<(Step, EndState), SweepError> {
        let spec = self.spec;
        let out_value = |v: f64| spec.output_value(v);
        let mut owned = None;
        let (sys, speed) = self.source.at(v, self.to_speed, &mut owned)?;
        let fail = |cause: StepCause| {
            SweepError::Step(StepError::At {
                direction: d,
                step: i + 1,
                param: spec.param.name().to_string(),
                value: out_value(v),
                cause,
            })
        };
        let dm = simulate::dynamic_model(sys, speed).map_err(|e| fail(StepCause::Build(e)))?;
        let start = start
            .as_ref()
            .filter(|(q, _)| q.len() == dm.system.ndof())
            .map(|(q, v)| (q.as_slice(), v.as_slice()));
        let scales = if spec.dimensionless {
            Some(
                crate::dynamics::MeshScales::for_single_mesh(&dm.system)
                    .map_err(|e| SweepError::Usage(format!("--dimensionless: {e}")))?,
            )
        } else {
            None
        };
        let opts = SimulateOptions {
            integrator: spec.integrator,
            cycles: spec.cycles,
            points_per_cycle: spec.points_per_cycle,
            keep_cycles: spec.cycles - spec.discard,
            from_rest: false,
            tolerance: spec.tolerance,
        };
        let r = match simulate::simulate(&dm, start, &opts) {
            Ok(r) => r,
            // The model's response grows without bound at this value (module docs): a
            // result, not a failure of the sweep. The next step starts again from the
            // static equilibrium.
            Err(simulate::SimulateError::Diverged(e)) => {
                return Ok((unbounded_step(i, out_value(v), &dm, e.message), None))
            }
            Err(e) => return Err(fail(StepCause::Simulate(e))),
        };
        let lyap = if spec.lyapunov {
            // The rigid-body modes come from K and M alone, which a speed or
            // frequency-ratio sweep does not change: one eigenproblem per direction
            // (30-40 ms on the split-torque model) instead of one per step.
            let fresh;
            let rigid = match self.source {
                Source::Fixed(_) => shared
                    .fixed_rigid
                    .get_or_init(|| rigid_modes(&sys.at_speed(dm.speed))),
                Source::Param { .. } => {
                    fresh = rigid_modes(&sys.at_speed(dm.speed));
                    &fresh
                }
            };
            lyapunov_of(&dm, &r, spec, rigid)
        } else {
            None
        };
        let step = summarise(StepRun {
            index: i,
            value: out_value(v),
            dm: &dm,
            result: &r,
            spec,
            keep_record: shared.detail.contains(&i),
            lyap,
            scales,
        })
        .map_err(fail)?;
        let slowest = || {
            let known = self
                .slowest
                .lock()
                .ok()
                .and_then(|m| m.get(&v.to_bits()).copied());
            known.unwrap_or_else(|| {
                let mode = simulate::slowest_mode(&sys.at_speed(dm.speed));
                if let Ok(mut m) = self.slowest.lock() {
                    m.insert(v.to_bits(), mode);
                }
                mode
            })
        };
        let mut step = mark_unsettled(
            step,
            slowest,
            r.step_s * r.points_per_cycle as f64,
            spec.discard,
        );
        if spec.floquet {
            if let Some((q, v)) = &r.end_state {
                let hint = match step.motion {
                    Motion::Period(k) => Some(k),
                    _ => None,
                };
                let end_time = r.cycles as f64 * r.step_s * r.points_per_cycle as f64;
                step.floquet = Some(crate::continuation::settled::settled_orbit(
                    &dm,
                    spec.integrator,
                    spec.points_per_cycle,
                    (q, v),
                    end_time,
                    hint,
                ));
            }
        }
        Ok((step, r.end_state))
    }
}

/// The largest Lyapunov exponent of a computed step, from its end state (`None` when
/// neither method gives one).
fn lyapunov_of(
    dm: &simulate::DynamicModel,
    r: &simulate::SimulateResult,
    spec: &SweepSpec,
    rigid: &[(Vec<f64>, Vec<f64>)],
) -> Option<StepLyapunov> {
    let (q, v) = r.end_state.as_ref()?;
    let projected;
    let rigid = match &dm.reduced {
        Some(basis) => {
            projected = crate::reduction::project_rigid(basis, &dm.system.mass, rigid);
            &projected[..]
        }
        None => rigid,
    };
    let period = r.step_s * r.points_per_cycle as f64;
    step_lyapunov(&LyapunovInput {
        system: &dm.system,
        integrator: spec.integrator,
        period,
        step_s: r.step_s,
        t0: r.cycles as f64 * period,
        q,
        v,
        periods: r.keep_cycles,
        rigid,
        dte: r.dte.first().map_or(&[][..], |d| d.as_slice()),
    })
    .ok()
}

/// A step's meshes whose class is other than period-1 although they are in contact
/// throughout the kept window (never open: on the drive side, or on the back side of a
/// mesh without backlash), and whose response has not settled, become `unsettled`, and
/// the system's class is taken again.
///
/// In contact throughout, a mesh is its linear (or parametric) spring, and a linear
/// system's transient decays as `exp(-zeta omega_n t)`. Its ringing at `omega_d`, sampled
/// once a mesh period, turns the Poincare points by `2 pi omega_d / Omega` a period: a
/// slowly decaying ring reads period-n near `Omega = n omega_d`, quasi-periodic or
/// chaotic elsewhere. The response has not settled when either
/// - the slowest lightly damped mode of `sys` (linearised at the step) still shows after
///   the `discard` cycles of `period` seconds ([`post::transient_visible`]: a start of the
///   order of the response, as from the static equilibrium), or
/// - the Poincare points are still closing in at the mode's rate: the mean change from
///   one point to the next over the second half of the kept window is at most `sqrt(q)`
///   of that over the first half, where `q = exp(-zeta omega_n T_half)` is what the
///   mode's transient shrinks by in half the window (the geometric midpoint between a
///   steady set, ratio about 1, and the transient, ratio `q`; only when `q <= 1/2`, so that
///   the scatter of a steady quasi-periodic set cannot pass). This catches a transient
///   that started larger than the response (after a jump of the previous step, with
///   continuation), which the first test assumes away.
///
/// Meshes that open are left alone: their impacts make the response nonlinear, and its
/// class can be a property of the motion. The eigenproblem is solved only for a step
/// that has a suspect mesh.
fn mark_unsettled(
    mut step: Step,
    slowest: impl FnOnce() -> Option<simulate::SlowestMode>,
    period: f64,
    discard: usize,
) -> Step {
    let o = ClassifyOptions::default();
    let suspect = |m: &MeshStep| {
        !matches!(m.motion, Motion::Period(1) | Motion::Unbounded) && m.contact.open == 0.0
    };
    if !step.meshes.iter().any(suspect) {
        return step;
    }
    let Some(mode) = slowest() else {
        return step;
    };
    let visible = post::transient_visible(mode.decay_rate, discard as f64 * period, &o);
    let mean_change =
        |p: &[f64]| p.windows(2).map(|w| (w[1] - w[0]).abs()).sum::<f64>() / (p.len() - 1) as f64;
    let closing_in = |m: &MeshStep| {
        let p = &m.poincare_dte_m;
        let half = p.len() / 2;
        let q = (-mode.decay_rate * half as f64 * period).exp();
        half >= 3 && q <= 0.5 && {
            let (first, second) = (mean_change(&p[..half]), mean_change(&p[p.len() - half..]));
            second <= q.sqrt() * first
        }
    };
    let mut changed = false;
    for m in step.meshes.iter_mut() {
        if suspect(m) && (visible || closing_in(m)) {
            m.motion = Motion::Unsettled;
            changed = true;
        }
    }
    if changed {
        step.motion = system_motion_of(&step.meshes);
    }
    step
}

/// The system's class from its meshes ([`post::system_motion`], default thresholds).
pub(crate) fn system_motion_of(meshes: &[MeshStep]) -> Motion {
    let parts: Vec<post::MeshMotion<'_>> = meshes
        .iter()
        .map(|m| post::MeshMotion {
            poincare: &m.poincare_dte_m,
            scale: m.p2p_dte_m,
            motion: m.motion,
        })
        .collect();
    post::system_motion(&parts, &ClassifyOptions::default())
}

/// A step whose response diverged: no statistics (NaN, `null` in JSON), motion
/// `unbounded`, the integrator's message.
fn unbounded_step(index: usize, value: f64, dm: &simulate::DynamicModel, why: String) -> Step {
    let nan = f64::NAN;
    Step {
        index,
        value,
        speed_rpm: dm.speed * 60.0 / (2.0 * PI),
        motion: Motion::Unbounded,
        half_backlash_m: None,
        lyapunov_method: None,
        diverged: Some(why),
        meshes: dm
            .meshes
            .iter()
            .map(|m| MeshStep {
                name: m.name.clone(),
                rms_dte_m: nan,
                p2p_dte_m: nan,
                max_dte_m: nan,
                min_dte_m: nan,
                mean_dte_m: nan,
                dynamic_factor: None,
                contact: ContactFractions {
                    drive: nan,
                    open: nan,
                    back: nan,
                },
                motion: Motion::Unbounded,
                lyapunov_per_period: None,
                poincare_dte_m: Vec::new(),
                spectrum: Vec::new(),
            })
            .collect(),
        floquet: None,
        record: None,
    }
}

impl Step {
    /// The response of this step diverged (motion `unbounded`).
    pub fn is_unbounded(&self) -> bool {
        self.diverged.is_some()
            || (!self.meshes.is_empty()
                && self.meshes.iter().all(|m| m.motion == Motion::Unbounded))
    }
}

/// One computed step, as [`summarise`] reads it.
struct StepRun<'a> {
    /// The step's index in the sweep's values.
    index: usize,
    /// The parameter's value in its output unit.
    value: f64,
    dm: &'a simulate::DynamicModel,
    result: &'a simulate::SimulateResult,
    spec: &'a SweepSpec,
    /// Keep the step's full record (`--detail`).
    keep_record: bool,
    lyap: Option<StepLyapunov>,
    /// The dimensionless scales (`--dimensionless`).
    scales: Option<crate::dynamics::MeshScales>,
}

fn summarise(run: StepRun<'_>) -> Result<Step, StepCause> {
    let StepRun {
        index,
        value,
        dm,
        result: r,
        spec,
        keep_record,
        lyap,
        scales,
    } = run;
    // Dimensionless: lambda = delta / b, lambda' = delta' / (b omega_n).
    let (fx, fv) = scales.map_or((1.0, 1.0), |s| {
        (1.0 / s.half_backlash, 1.0 / (s.half_backlash * s.omega_n))
    });
    let scaled = |x: &[f64], f: f64| -> Vec<f64> {
        if f == 1.0 {
            x.to_vec()
        } else {
            x.iter().map(|v| v * f).collect()
        }
    };
    let dte: Vec<Vec<f64>> = r.dte.iter().map(|x| scaled(x, fx)).collect();
    let rate: Vec<Vec<f64>> = r.dte_rate.iter().map(|x| scaled(x, fv)).collect();
    let lyap_pp = lyap.map(|l| l.per_period).filter(|l| l.is_finite());
    let period = r.step_s * r.points_per_cycle as f64;
    let t0 = r.time.first().copied().unwrap_or(0.0);
    let popts = post::PoincareOptions {
        t0,
        dt: r.step_s,
        period,
        phase: 0.0,
    };
    let mut meshes = Vec::new();
    for (i, m) in r.meshes.iter().enumerate() {
        let x = &dte[i];
        let st = post::window_stats(x).map_err(|error| StepCause::Statistics {
            mesh: m.name.clone(),
            error,
        })?;
        let pc = post::poincare_samples(x, &popts).unwrap_or_default();
        let pv = post::poincare_samples(&rate[i], &popts).unwrap_or_default();
        let motion = if pc.is_empty() {
            Motion::Unresolved
        } else {
            let input = MotionInput {
                v: (pv.len() == pc.len()).then_some(pv.as_slice()),
                lyapunov_per_period: lyap_pp,
                ..MotionInput::new(&pc, st.p2p)
            };
            post::classify_motion(&input, &ClassifyOptions::default())
                .map(|c| c.motion)
                .unwrap_or(Motion::Unresolved)
        };
        let spectrum = if spec.spectrum {
            post::amplitude_spectrum(x, r.step_s, &post::SpectrumOptions::default())
                .map(|s| {
                    post::dominant_peaks(
                        &s,
                        &post::PeakOptions {
                            max_peaks: 5,
                            ..Default::default()
                        },
                    )
                    .iter()
                    .map(|p| Line {
                        frequency_hz: p.frequency_hz,
                        amplitude_m: p.amplitude,
                        mesh_order: p.frequency_hz / m.mesh_frequency_hz,
                    })
                    .collect()
                })
                .unwrap_or_default()
        } else {
            Vec::new()
        };
        meshes.push(MeshStep {
            name: m.name.clone(),
            rms_dte_m: st.rms_ac,
            p2p_dte_m: st.p2p,
            max_dte_m: st.max,
            min_dte_m: st.min,
            mean_dte_m: st.mean,
            dynamic_factor: m.dynamic_factor,
            contact: ContactFractions {
                drive: m.contact.drive,
                open: m.contact.open,
                back: m.contact.back,
            },
            motion,
            lyapunov_per_period: lyap_pp,
            poincare_dte_m: pc,
            spectrum,
        });
    }
    let record = keep_record.then(|| Record {
        time: r.time.clone(),
        step_s: r.step_s,
        dte: dte.clone(),
        dte_rate: rate.clone(),
        mesh_frequency_hz: r.meshes.iter().map(|m| m.mesh_frequency_hz).collect(),
    });
    Ok(Step {
        index,
        value,
        speed_rpm: dm.speed * 60.0 / (2.0 * PI),
        motion: system_motion_of(&meshes),
        half_backlash_m: scales.map(|s| s.half_backlash),
        diverged: None,
        lyapunov_method: lyap.map(|l| l.method.to_string()),
        meshes,
        floquet: None,
        record,
    })
}

impl SweepResult {
    /// The JSON document of `gear sweep --json` (issue 5's shape, plus settings).
    /// A dimensionless sweep names its DTE keys without the unit: `rms_dte`,
    /// `p2p_dte`, `max_dte`, `min_dte`, `mean_dte`, `poincare_dte`, and `amplitude` for
    /// spectral lines.
    pub fn to_json(&self) -> String {
        self.dimensionless_keys(serde_json::to_string_pretty(self).unwrap_or_default())
    }

    /// The runs alone, as [`SweepResult::to_json`] writes them (indented from the first
    /// column): a map's rows (`gear map`).
    pub(crate) fn runs_json(&self) -> String {
        self.dimensionless_keys(serde_json::to_string_pretty(&self.runs).unwrap_or_default())
    }

    fn dimensionless_keys(&self, mut j: String) -> String {
        if self.header.dimensionless {
            for k in DTE_KEYS {
                j = j.replace(&format!("\"{k}_m\":"), &format!("\"{k}\":"));
            }
        }
        j
    }

    /// CSV column naming for this sweep.
    pub(crate) fn csv_columns(&self) -> post::CsvColumns {
        csv_columns(
            &self.header.param,
            &self.header.unit,
            self.header.dimensionless,
        )
    }

    /// Every step and mesh as CSV rows, up run first.
    pub(crate) fn csv_rows(&self) -> Vec<post::SweepCsvRow> {
        self.runs
            .iter()
            .flat_map(|r| r.steps.iter().flat_map(move |s| csv_rows(r.direction, s)))
            .collect()
    }

    /// Human-readable table; values in the `--from` text's unit when set.
    pub fn render(&self) -> String {
        use crate::render::number as plain;
        let (unit, per_value) = match &self.shown {
            Some(u) => (u.symbol.as_str(), u.per_value),
            None => (self.header.unit.as_str(), 1.0),
        };
        let value = |v: f64| plain(v * per_value);
        let number = plain;
        let mut s = format!(
            "sweep of {}{}: {}, {} cycles per step ({} kept) x {} points{}\n",
            self.header.param,
            if unit.is_empty() {
                String::new()
            } else {
                format!(" ({unit})")
            },
            self.header.integrator,
            self.header.cycles,
            self.header.cycles - self.header.discard,
            self.header.points_per_cycle,
            if self.header.continuation {
                ", continuation"
            } else {
                ""
            }
        );
        if let Some(w) = self.header.natural_frequency_rad_s {
            s.push_str(&format!(
                "mesh natural frequency of the first mesh: {} rad/s ({} Hz)\n",
                number(w),
                number(w / (2.0 * PI))
            ));
        }
        for r in &self.runs {
            s.push_str(&format!("\n{} sweep\n", r.direction.name()));
            let (unit, f) = if self.header.dimensionless {
                ("/b", 1.0)
            } else {
                (" um", 1e6)
            };
            s.push_str(&format!(
                "{:>12} {:<24} {:>12} {:>12} {:>16}\n",
                "value",
                "mesh",
                format!("rms DTE{unit}"),
                format!("p2p DTE{unit}"),
                "motion"
            ));
            let row =
                |s: &mut String, at: f64, name: &str, rms: &str, p2p: &str, motion: Motion| {
                    s.push_str(&format!(
                        "{:>12} {:<24} {rms:>12} {p2p:>12} {:>16}\n",
                        value(at),
                        name,
                        motion.to_string()
                    ));
                };
            for st in &r.steps {
                for m in &st.meshes {
                    let (rms, p2p) = (number(m.rms_dte_m * f), number(m.p2p_dte_m * f));
                    row(&mut s, st.value, &m.name, &rms, &p2p, m.motion);
                }
                if st.meshes.len() > 1 {
                    row(&mut s, st.value, "(system)", "", "", st.motion);
                }
                if let Some(f) = &st.floquet {
                    s.push_str(&format!("{:>12} {}\n", value(st.value), f.render()));
                }
            }
        }
        if self.jumps.is_empty() {
            s.push_str("\nno jumps\n");
        } else {
            s.push_str("\njumps\n");
            for j in &self.jumps {
                s.push_str(&format!(
                    "  {} sweep, {} -> {}: {}\n",
                    j.direction,
                    value(j.from),
                    value(j.to),
                    j.meshes.join(", ")
                ));
            }
        }
        s
    }
}

/// A unit to show a sweep's values in: its symbol and the factor from the value's own unit.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct ShownUnit {
    /// The unit's symbol as the user wrote it (`mm`).
    pub symbol: String,
    /// How many of this unit one of the value's own unit is (1000 for m shown in mm).
    pub per_value: f64,
}

impl ShownUnit {
    /// The unit `text` (`0.05mm`, `3000 rpm`, `50Hz`) is written in, for values whose own
    /// unit is `value_unit` (`rpm`, an SI unit, or empty) of dimension `dim`; `None` for a
    /// plain number or the value's own unit.
    pub(crate) fn of_text(
        text: &str,
        value_unit: &str,
        dim: crate::units::Dim,
    ) -> Option<ShownUnit> {
        let t = text.trim();
        // The longest prefix that reads as a number ("1e3" of "1e3rpm", "0.05" of "0.05mm").
        let number_end = (1..=t.len())
            .rev()
            .find(|&i| t.is_char_boundary(i) && t[..i].trim().parse::<f64>().is_ok())?;
        let symbol = t[number_end..].trim().to_string();
        if symbol.is_empty() || symbol == value_unit {
            return None;
        }
        let si_of = |u: &str| crate::quantity_arg(&format!("1 {u}"), dim).ok();
        let own = if value_unit.is_empty() {
            Some(1.0)
        } else {
            si_of(value_unit)
        };
        let per_value = own? / si_of(&symbol)?;
        (per_value.is_finite() && per_value > 0.0).then_some(ShownUnit { symbol, per_value })
    }
}

/// The JSON keys of a step's DTE values (with `_m` in dimensional sweeps).
pub(crate) const DTE_KEYS: [&str; 7] = [
    "rms_dte",
    "p2p_dte",
    "max_dte",
    "min_dte",
    "mean_dte",
    "poincare_dte",
    "amplitude",
];

/// CSV columns: the parameter column with its unit in the name; DTE columns without
/// the unit suffix when dimensionless.
pub(crate) fn csv_columns(param: &str, unit: &str, dimensionless: bool) -> post::CsvColumns {
    let col = match unit {
        "" => param.to_string(),
        "rpm" => format!("{param}_rpm"),
        u => format!(
            "{param}_{}",
            u.replace('*', "_").replace('/', "_per_").replace('^', "")
        ),
    };
    post::CsvColumns::new(&col, dimensionless)
}

/// The CSV rows of one step.
pub(crate) fn csv_rows(d: RunDirection, s: &Step) -> Vec<post::SweepCsvRow> {
    s.meshes
        .iter()
        .map(|m| post::SweepCsvRow {
            direction: d.name().into(),
            step: s.index,
            value: s.value,
            mesh: m.name.clone(),
            dte: post::WindowStats {
                count: 0,
                mean: m.mean_dte_m,
                rms: (m.rms_dte_m.powi(2) + m.mean_dte_m.powi(2)).sqrt(),
                rms_ac: m.rms_dte_m,
                p2p: m.p2p_dte_m,
                max: m.max_dte_m,
                min: m.min_dte_m,
            },
            dynamic_factor: m.dynamic_factor,
            contact: Some(post::ContactFractions {
                drive: m.contact.drive,
                open: m.contact.open,
                back: m.contact.back,
            }),
            motion: m.motion,
            lyapunov_per_period: m.lyapunov_per_period,
            poincare_count: m.poincare_dte_m.len(),
        })
        .collect()
}

/// Read back the steps of a sweep CSV written by `gear sweep --out` (header from
/// [`post::sweep_csv_header`]): per direction, the steps whose every mesh row is
/// present, in step order. Poincare samples are not in the CSV; `poincare` gives them
/// per (direction, step, mesh) when a Poincare file was kept.
pub(crate) fn read_csv(
    text: &str,
    poincare: &std::collections::BTreeMap<(String, usize, String), Vec<f64>>,
) -> Result<(Vec<Step>, Vec<Step>), String> {
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().ok_or("empty CSV")?.split(',').collect();
    let col = |n: &str| header.iter().position(|h| *h == n);
    let need = |n: &str| col(n).ok_or_else(|| format!("the CSV has no column `{n}`"));
    let (cd, cs, cm) = (need("direction")?, need("step")?, need("mesh")?);
    let cv = 2;
    let find = |base: &str| col(&format!("{base}_m")).or_else(|| col(base));
    let (crms, cp2p, cmax, cmin, cmean) = (
        // `rms_dte` is the RMS about the mean; CSVs written before it was (December
        // 2026) hold that in `rms_ac_dte` and the RMS about zero in `rms_dte`.
        find("rms_ac_dte")
            .or_else(|| find("rms_dte"))
            .ok_or("no rms_dte column")?,
        find("p2p_dte").ok_or("no p2p_dte column")?,
        find("max_dte").ok_or("no max_dte column")?,
        find("min_dte").ok_or("no min_dte column")?,
        find("mean_dte").ok_or("no mean_dte column")?,
    );
    let cly = col("lyapunov_per_period");
    let (cdf, cdr, cop, cbk, cmo) = (
        need("dynamic_factor")?,
        need("contact_drive")?,
        need("contact_open")?,
        need("contact_back")?,
        need("motion")?,
    );
    let mut up: Vec<Step> = Vec::new();
    let mut down: Vec<Step> = Vec::new();
    for line in lines {
        // Mesh names with commas are quoted; split respecting quotes.
        let f = split_csv(line);
        if f.len() < header.len() {
            continue; // a line cut short by an interruption
        }
        let num = |i: usize| {
            f[i].parse::<f64>()
                .map_err(|_| format!("bad number `{}`", f[i]))
        };
        let target = match f[cd].as_str() {
            "up" => &mut up,
            "down" => &mut down,
            _ => continue,
        };
        let index: usize = f[cs].parse().map_err(|_| format!("bad step `{}`", f[cs]))?;
        let value = num(cv)?;
        let m = MeshStep {
            name: f[cm].clone(),
            rms_dte_m: num(crms)?,
            p2p_dte_m: num(cp2p)?,
            max_dte_m: num(cmax)?,
            min_dte_m: num(cmin)?,
            mean_dte_m: num(cmean)?,
            dynamic_factor: f[cdf].parse().ok(),
            contact: ContactFractions {
                drive: num(cdr).unwrap_or(0.0),
                open: num(cop).unwrap_or(0.0),
                back: num(cbk).unwrap_or(0.0),
            },
            motion: f[cmo].parse().unwrap_or(Motion::Unresolved),
            lyapunov_per_period: cly.and_then(|c| f[c].parse().ok()),
            poincare_dte_m: poincare
                .get(&(f[cd].clone(), index, f[cm].clone()))
                .cloned()
                .unwrap_or_default(),
            spectrum: Vec::new(),
        };
        match target.last_mut() {
            Some(s) if s.index == index => s.meshes.push(m),
            _ => target.push(Step {
                index,
                value,
                speed_rpm: 0.0,
                motion: Motion::Unresolved, // set from the meshes below
                half_backlash_m: None,
                diverged: None,
                lyapunov_method: None,
                meshes: vec![m],
                floquet: None,
                record: None,
            }),
        }
    }
    for v in [&mut up, &mut down] {
        for s in v.iter_mut() {
            s.motion = system_motion_of(&s.meshes);
        }
        v.sort_by_key(|s| s.index);
        v.dedup_by_key(|s| s.index);
        // Keep the leading run of consecutive steps with a full set of meshes.
        let full = v.first().map_or(0, |s| s.meshes.len());
        let keep = v
            .iter()
            .enumerate()
            .take_while(|(i, s)| s.index == *i && s.meshes.len() == full)
            .count();
        v.truncate(keep);
    }
    Ok((up, down))
}

fn split_csv(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}
