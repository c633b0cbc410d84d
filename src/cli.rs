//! The `gear` command line: a thin layer over the library. Exit codes: 0 success,
//! 1 the model has errors (diagnostics printed), 2 usage or I/O error.
//!
//! This file holds the flags (one `clap::Args` struct per command with more than two)
//! and the dispatch, one `match` arm per command calling its `cmd_*` function in
//! `commands.rs`; `output.rs` has what the commands share (the one compile path, printing
//! diagnostics and results, error exit codes, the progress bar).

use clap::{CommandFactory, Parser, Subcommand, ValueEnum};
use std::process::ExitCode;

use crate::help as examples;

mod commands;
mod output;

#[derive(Parser)]
#[command(
    name = "gear",
    version,
    about = "Compiler and solvers for gear-transmission dynamics",
    after_help = examples::TOP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum DiagFormat {
    Text,
    Json,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum DirectionArg {
    Up,
    Down,
    Both,
}

impl From<DirectionArg> for crate::analysis::Direction {
    fn from(d: DirectionArg) -> Self {
        match d {
            DirectionArg::Up => Self::Up,
            DirectionArg::Down => Self::Down,
            DirectionArg::Both => Self::Both,
        }
    }
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Emit {
    Summary,
    Json,
    Dot,
    Mtx,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum Deny {
    Warnings,
}

/// How the figures are written.
#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum FigureFormat {
    Svg,
    Png,
}

#[derive(Subcommand)]
enum Command {
    /// Parse and check model files: diagnostics with the source lines, codes and hints.
    #[command(after_help = examples::CHECK)]
    Check(CheckArgs),
    /// Rewrite files in canonical form, comments kept (`-` reads stdin, writes stdout).
    #[command(after_help = examples::FMT)]
    Fmt {
        /// Model files to format in place (`-`: standard input to standard output).
        files: Vec<String>,
        /// Exit 1 if a file would change, without writing.
        #[arg(long)]
        check: bool,
    },
    /// The compiled system: DOF map, elements, loads, matrices.
    #[command(after_help = examples::BUILD)]
    Build(BuildArgs),
    /// Static deflection under the mean loads: mean force, flank and load share of every
    /// mesh, node deflections (um, mrad), bearing reactions (N, N*m).
    #[command(after_help = examples::STATIC)]
    Static(StaticArgs),
    /// Natural frequencies (Hz), damping ratios, whirl and mode descriptions.
    #[command(after_help = examples::MODES)]
    Modes(ModesArgs),
    /// Frequencies tracked over speed; critical speeds for shaft and mesh orders.
    #[command(after_help = examples::CAMPBELL)]
    Campbell(CampbellArgs),
    /// Time response from the static equilibrium: DTE and force of every mesh, and the
    /// probed quantities. A cycle is a mesh cycle of the first mesh, or a revolution of the
    /// reference shaft in a model without meshes.
    #[command(after_help = examples::SIMULATE)]
    Simulate(Box<SimulateArgs>),
    /// Continuation sweep over the speed, the frequency ratio or a param: RMS/peak DTE
    /// per mesh, Poincare samples, motion class, jumps.
    #[command(after_help = examples::SWEEP)]
    Sweep(Box<SweepArgs>),
    /// Steady-state frequency response at one speed or over a range: unbalances (order 1
    /// of their shaft), harmonic torques and mesh transmission-error harmonics, by complex
    /// solves of (K - w^2 M + i w (C + Omega G)) X = F.
    #[command(after_help = examples::RESPONSE)]
    Response(ResponseArgs),
    /// A 2-D map: one continuation sweep along --param per value of --over; map.json,
    /// map.csv, heat maps. `--shard I/N` runs a slice of the rows; `--slurm-script`
    /// writes a Slurm job array.
    #[command(after_help = examples::MAP)]
    Map(Box<MapArgs>),
    /// Merge the shards of one map (`gear map --shard`) or one sweep (`gear sweep
    /// --shard`) into OUT, byte for byte the unsharded run's files.
    #[command(after_help = examples::MERGE)]
    Merge(MergeArgs),
    /// Model updating: vary the `fit` block's free params within their bounds to fit its
    /// targets (natural frequencies, mean mesh forces, load shares) by Levenberg-Marquardt
    /// in log(param); prints the fitted values, every target before and after, the
    /// sensitivities, the Jacobian's singular values and the params' correlations.
    #[command(after_help = examples::FIT)]
    Fit(FitArgs),
    /// Periodic orbits followed by pseudo-arclength continuation (shooting on the
    /// model's integrator): Floquet multipliers, stability, folds, period doublings,
    /// Neimark-Sacker and grazing points.
    #[command(after_help = examples::CONTINUE)]
    Continue(Box<ContinueArgs>),
    /// Every `analysis` block of the file, in order.
    #[command(after_help = examples::RUN)]
    Run(RunArgs),
    /// Semantic difference of two models: items added, removed, values changed with units.
    #[command(after_help = examples::DIFF)]
    Diff(DiffArgs),
    /// A stable, reviewable text of the compiled system; `--check` compares it with a
    /// stored one (exit 1 with a line diff when it changed).
    #[command(after_help = examples::SNAPSHOT)]
    Snapshot(SnapshotArgs),
    /// Shell completions on standard output.
    #[command(after_help = examples::COMPLETIONS)]
    Completions {
        /// The shell: bash, zsh, fish, powershell or elvish.
        shell: clap_complete::Shell,
    },
    /// The manual page (roff) on standard output.
    #[command(after_help = examples::MAN)]
    Man,
    /// Language server for editors (the Language Server Protocol on stdin and stdout).
    #[command(after_help = examples::LSP)]
    Lsp,
}

// `gear check`'s flags.
#[derive(clap::Args)]
struct CheckArgs {
    /// Model files to check (`-` reads standard input).
    files: Vec<String>,
    /// Diagnostic output format: `text` (codespan, on stderr) or `json` (one object per
    /// diagnostic); with --explain, `json` prints the explanation as one JSON document.
    #[arg(long, value_enum, default_value = "text")]
    format: DiagFormat,
    /// Treat warnings as errors (exit 1 on any warning).
    #[arg(long, value_enum)]
    deny: Option<Deny>,
    /// Print what the model contains and every derived value with how it was obtained
    /// (masses, inertias, radii, speeds; per mesh k_mean, eps_alpha, eps_beta, damping
    /// and m_e, phase, friction switch, hands).
    #[arg(long)]
    explain: bool,
    /// Override a parameter, value with its unit as in the language:
    /// `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear build`'s flags.
#[derive(clap::Args)]
struct BuildArgs {
    /// The model file.
    file: String,
    /// What to print: a summary, JSON, the element graph (Graphviz dot), or Matrix Market files.
    #[arg(long, value_enum, default_value = "summary")]
    emit: Emit,
    /// Directory for `--emit mtx` (M.mtx, C.mtx, G.mtx, K.mtx, dofs.csv); default the
    /// current directory.
    #[arg(long, default_value = ".")]
    out: String,
    /// Reference speed for the gyroscopic terms, with its unit: `3000rpm`, `50Hz`
    /// (default the model's speed).
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<String>,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear static`'s flags.
#[derive(clap::Args)]
struct StaticArgs {
    /// The model file.
    file: String,
    /// Print one JSON document (SI units in the key names) instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear modes`'s flags.
#[derive(clap::Args)]
struct ModesArgs {
    /// The model file.
    file: String,
    /// Reference speed with its unit, e.g. `8000rpm` (default the modes block's, else
    /// the model's speed).
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<String>,
    /// Number of flexible modes, at least 1 (default all; rigid-body modes are always listed).
    #[arg(long)]
    count: Option<usize>,
    /// Undamped frequencies from the symmetric problem (no damping, no gyroscopy).
    #[arg(long)]
    undamped: bool,
    /// Each mode's shape per DOF (node, DOF, real and imaginary part, the largest entry
    /// 1) in the JSON (`shape`).
    #[arg(long)]
    shapes: bool,
    /// Directory for `mode_shapes.csv` and the mode-shape plots.
    #[arg(long)]
    out: Option<String>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear campbell`'s flags.
#[derive(clap::Args)]
struct CampbellArgs {
    /// The model file.
    file: String,
    /// First speed of the reference body, with its unit (`0rpm`, `0Hz`, `0rad/s`); the
    /// text and the plot show speeds in this unit (the JSON and CSV stay in rpm).
    #[arg(long, allow_hyphen_values = true)]
    from: String,
    /// Last speed, with its unit (`10000rpm`).
    #[arg(long, allow_hyphen_values = true)]
    to: String,
    /// Number of speeds, both ends included (default 51).
    #[arg(long)]
    steps: Option<usize>,
    /// Number of tracked frequencies (default 12).
    #[arg(long)]
    count: Option<usize>,
    /// Mesh-frequency harmonics counted as excitation orders (1 to 1000; default 3).
    #[arg(long)]
    harmonics: Option<usize>,
    /// Write the Campbell diagram to this file (SVG; PNG when the name ends in `.png`
    /// or with `--format png`).
    #[arg(long)]
    plot: Option<String>,
    /// Format of the --plot figure: `svg` (default) or `png` (rasterised, 2x size).
    #[arg(long, value_enum)]
    format: Option<FigureFormat>,
    /// Write the tracked frequencies as CSV (speed_rpm, one column per curve in Hz).
    #[arg(long)]
    csv: Option<String>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear simulate`'s flags.
#[derive(clap::Args)]
struct SimulateArgs {
    /// The model file.
    file: String,
    /// Reference speed with its unit, e.g. `3000rpm` (default the simulate block's,
    /// else the model's speed).
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<String>,
    /// Time integrator: newmark, rk4 or rk45 (default newmark). Flags not given take
    /// the model's simulate block's settings, else the defaults.
    #[arg(long, value_parser = integrator_arg)]
    integrator: Option<crate::analysis::Integrator>,
    /// Cycles integrated (at least 1; default 200): mesh cycles of the first mesh, or
    /// revolutions of the reference shaft in a model without meshes.
    #[arg(long)]
    cycles: Option<usize>,
    /// Time steps per cycle (at least 4; default 100).
    #[arg(long = "points-per-cycle")]
    points_per_cycle: Option<usize>,
    /// Last mesh cycles the statistics are taken over (1 to --cycles; default 50).
    #[arg(long)]
    keep: Option<usize>,
    /// Mesh cycles discarded before the kept ones (then --cycles is --discard + --keep), or
    /// `auto`: enough for the slowest lightly damped mode of the linearised system to
    /// decay to 1e-6 of its start, ln(1e6) / (zeta omega_n) seconds (default: --cycles
    /// minus --keep).
    #[arg(long, conflicts_with = "cycles", value_parser = crate::analysis::Discard::parse)]
    discard: Option<crate::analysis::Discard>,
    /// Start at rest instead of the static equilibrium.
    #[arg(long)]
    from_rest: bool,
    /// Relative tolerance of rk45, a plain number (at least 1e-12, less than 1; default 1e-6).
    #[arg(long, value_parser = tolerance_arg)]
    tolerance: Option<f64>,
    /// Single-mesh models: time in units of 1/omega_n (omega_n = sqrt(k_m/m_e)) and DTE
    /// in units of the half backlash in the summary, CSV and plots (papers 001, 004).
    #[arg(long)]
    dimensionless: bool,
    /// A quantity to report (repeatable): a node (all its DOFs), `NODE.x|y|z|rx|ry|rz`,
    /// a bearing (its reaction force and moment) or a mesh (DTE and force); replaces the
    /// simulate block's `probes`.
    #[arg(long = "probe", value_name = "NAME")]
    probe: Vec<String>,
    /// After the run, converge the periodic orbit it settled on by shooting from its final
    /// state and report the orbit's Floquet multipliers (stable, period-doubled, or a
    /// Neimark-Sacker pair of a quasi-periodic response).
    #[arg(long)]
    floquet: bool,
    /// Directory for the CSV time history, summary.json and the SVG figures (DTE in um,
    /// time in ms).
    #[arg(long)]
    out: Option<String>,
    /// Figures in --out as `svg` (default) or also as `png` (a PNG beside every SVG).
    #[arg(long, value_enum)]
    format: Option<FigureFormat>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    reduction: ReductionFlag,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `--reduction` (simulate, sweep, map, continue): the time response's reduction, over
// the model's `reduction` setting.
#[derive(clap::Args, Debug, Clone, Default)]
struct ReductionFlag {
    /// Reduction of the linear part in the time response: `none`, `modal:N` (the N
    /// lowest modes) or `craig_bampton:N` (every DOF a mesh, clearance or load touches
    /// kept, N fixed-interface modes of the rest; also written `craig_bampton(N)`); over
    /// the model's `reduction` (default none).
    #[arg(long, value_name = "none|modal:N|craig_bampton:N", value_parser = reduction_arg)]
    reduction: Option<crate::reduction::Reduction>,
}

impl ReductionFlag {
    /// The model compiled with the flag laid over its `reduction` setting.
    fn apply(&self, c: &mut crate::pipeline::Compiled) {
        if let Some(r) = self.reduction {
            c.set_reduction(r);
        }
    }
}

fn reduction_arg(s: &str) -> Result<crate::reduction::Reduction, String> {
    crate::reduction::Reduction::parse(s)
}

// The flags of a continuation sweep, the same for `gear sweep` and every row of `gear
// map`: the range of what is swept, and how each step is integrated and read. (`--param`
// is each command's own: its default comes from the command's own block.)
#[derive(clap::Args)]
struct SweepFlags {
    /// Start value with its unit, e.g. `500rpm`, `0.05mm`, `0.1`; the text shows the
    /// values in this unit. The range is a set of values: `up` runs from its smaller
    /// end to its larger, `down` back; without `--direction`, a range written from
    /// high to low runs down.
    #[arg(long, allow_hyphen_values = true)]
    from: Option<String>,
    /// End value with its unit, e.g. `4000rpm`, `0.2mm`, `2.5`.
    #[arg(long, allow_hyphen_values = true)]
    to: Option<String>,
    /// Number of values, both ends included (default 51).
    #[arg(long)]
    steps: Option<usize>,
    /// `up`, `down` or `both` (both: two runs, one per core; default from the range's order).
    #[arg(long, value_enum)]
    direction: Option<DirectionArg>,
    /// Mesh cycles integrated per step (default 200).
    #[arg(long)]
    cycles: Option<usize>,
    /// Mesh cycles discarded as transient per step (default three quarters of --cycles;
    /// the rest are kept), or `auto`: enough for the slowest lightly damped mode of the
    /// linearised system to decay to 1e-6 of its start, ln(1e6) / (zeta omega_n)
    /// seconds, over the whole sweep; --cycles then grows to keep the kept cycles.
    #[arg(long, value_parser = crate::analysis::Discard::parse)]
    discard: Option<crate::analysis::Discard>,
    /// Time steps per mesh cycle (at least 4; default 100).
    #[arg(long = "points-per-cycle")]
    points_per_cycle: Option<usize>,
    /// Time integrator: newmark, rk4 or rk45 (default newmark).
    #[arg(long, value_parser = integrator_arg)]
    integrator: Option<crate::analysis::Integrator>,
    /// Relative tolerance of rk45, a plain number (at least 1e-12, less than 1; default 1e-6).
    #[arg(long, value_parser = tolerance_arg)]
    tolerance: Option<f64>,
    /// Start every step from the static equilibrium (steps then run on every core).
    #[arg(long)]
    no_continuation: bool,
    /// Dominant spectral lines per step and mesh in the JSON.
    #[arg(long)]
    spectrum: bool,
    /// Largest Lyapunov exponent per step (Benettin, twin trajectory), used in the
    /// motion class; about twice the run time.
    #[arg(long)]
    lyapunov: bool,
    /// DTE divided by the half backlash of the only mesh; keys without unit
    /// (`rms_dte`, `poincare_dte`).
    #[arg(long)]
    dimensionless: bool,
    /// Parameter values whose time history, phase portrait, Poincare map and spectrum
    /// are plotted, in the unit the values are shown in (that of `--from` when it has
    /// one, as `0.05mm`; else rpm, SI or plain): `--detail 3000,3500`.
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    detail: Vec<f64>,
    #[command(flatten)]
    reduction: ReductionFlag,
}

impl SweepFlags {
    /// The sweep settings the flags give, of the parameter `param` (`--param`); `from`
    /// and `to` stay unset, since their text is read in the unit of what is swept, which
    /// only the model knows ([`SweepFlags::range`]).
    fn settings(&self, param: Option<&str>) -> crate::analysis::SweepSettings {
        crate::analysis::SweepSettings {
            param: param.map(crate::analysis::SweepParam::parse),
            from: None,
            to: None,
            steps: self.steps,
            direction: self.direction.map(Into::into),
            cycles: self.cycles,
            keep: None,
            discard: self.discard,
            points_per_cycle: self.points_per_cycle,
            integrator: self.integrator,
            tolerance: self.tolerance,
            no_continuation: self.no_continuation,
            spectrum: self.spectrum,
            detail: self.detail.clone(),
            lyapunov: self.lyapunov,
            dimensionless: self.dimensionless,
            floquet: false,
        }
    }
    /// `--from` and `--to` as written.
    fn range(&self) -> [Option<String>; 2] {
        [self.from.clone(), self.to.clone()]
    }
}

// `gear sweep`'s flags: the sweep's and where its results go.
#[derive(clap::Args)]
struct SweepArgs {
    /// The model file.
    file: String,
    /// `speed`, `frequency_ratio` or the name of a `param` (default the model's sweep
    /// block's, else `speed`).
    #[arg(long)]
    param: Option<String>,
    #[command(flatten)]
    sweep: SweepFlags,
    /// Directory for CSV (written step by step), JSON and SVG plots.
    #[arg(long)]
    out: Option<String>,
    /// Figures in --out as `svg` (default) or also as `png` (a PNG beside every SVG).
    #[arg(long, value_enum)]
    format: Option<FigureFormat>,
    /// Continue an interrupted sweep from the files in --out.
    #[arg(long)]
    resume: bool,
    /// Run the I-th of N slices of the sweep into --out, e.g. `--shard 2/4`: the
    /// directions (with continuation) or the steps (`--no-continuation`); merge the
    /// shards' folders with `gear merge`.
    #[arg(long)]
    shard: Option<String>,
    /// After every step, converge the periodic orbit it settled on by shooting from its
    /// final state and report the orbit's Floquet multipliers (JSON key `floquet` per
    /// step; a Neimark-Sacker pair says quasi-periodic).
    #[arg(long)]
    floquet: bool,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear response`'s flags.
#[derive(clap::Args)]
struct ResponseArgs {
    /// The model file.
    file: String,
    /// One reference speed, e.g. `3000rpm` (the response block's, else the model's, when
    /// no speed or range is given).
    #[arg(long, allow_hyphen_values = true)]
    speed: Option<String>,
    /// Start of the speed range.
    #[arg(long, allow_hyphen_values = true)]
    from: Option<String>,
    /// End of the speed range.
    #[arg(long, allow_hyphen_values = true)]
    to: Option<String>,
    /// Number of speeds, both ends included (default 51).
    #[arg(long)]
    steps: Option<usize>,
    /// Transmission-error harmonics per mesh (default 3).
    #[arg(long)]
    harmonics: Option<usize>,
    /// A quantity to report (repeatable): a node, `NODE.x|y|z|rx|ry|rz`, a bearing or a
    /// mesh; the nodes carrying unbalances when none is given.
    #[arg(long = "probe", value_name = "NAME")]
    probe: Vec<String>,
    /// Directory for the CSV, JSON and Bode plots.
    #[arg(long)]
    out: Option<String>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear map`'s flags: the sweep's, the rows' range, the shard and the Slurm script.
#[derive(clap::Args)]
struct MapArgs {
    /// The model file.
    file: String,
    /// `speed`, `frequency_ratio` or the name of a `param`, swept along each row (default
    /// the model's map block's, else `speed`).
    #[arg(long)]
    param: Option<String>,
    #[command(flatten)]
    sweep: SweepFlags,
    /// The param of the model the rows vary (units checked as `--set` checks them).
    #[arg(long)]
    over: Option<String>,
    /// First value of --over with its unit, e.g. `0.5m`, `1000N*m`.
    #[arg(long = "over-from", allow_hyphen_values = true)]
    over_from: Option<String>,
    /// Last value of --over with its unit.
    #[arg(long = "over-to", allow_hyphen_values = true)]
    over_to: Option<String>,
    /// Number of rows, both ends of --over included.
    #[arg(long = "over-steps")]
    over_steps: Option<usize>,
    /// Directory for map.json, map.csv, the heat maps and the rows' sweeps.
    #[arg(long)]
    out: Option<String>,
    /// Continue an interrupted map in --out (refused for another map).
    #[arg(long)]
    resume: bool,
    /// Run the I-th of N slices of the rows, e.g. `--shard 2/8` (merge with `gear merge`).
    #[arg(long)]
    shard: Option<String>,
    /// Write an sbatch script for a job array of --shards shards and a merge job,
    /// instead of running the map.
    #[arg(long = "slurm-script")]
    slurm_script: Option<String>,
    /// Number of shards of the Slurm job array.
    #[arg(long, default_value_t = 4)]
    shards: usize,
    /// Slurm partition of the jobs.
    #[arg(long)]
    partition: Option<String>,
    /// Slurm time limit of each job, e.g. `2:00:00`.
    #[arg(long)]
    time: Option<String>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear merge`'s arguments.
#[derive(clap::Args)]
struct MergeArgs {
    /// The folder the merged map or sweep is written to.
    out: String,
    /// The shards' --out folders, each once.
    #[arg(required = true)]
    dirs: Vec<String>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
}

// `gear continue`'s flags.
#[derive(clap::Args)]
struct ContinueArgs {
    /// The model file.
    file: String,
    /// `speed`, `frequency_ratio` or the name of a `param`.
    #[arg(long)]
    param: Option<String>,
    /// Range of the parameter with its unit, e.g. `1500rpm`, `0.5`.
    #[arg(long, allow_hyphen_values = true)]
    from: Option<String>,
    /// End of the parameter's range with its unit.
    #[arg(long, allow_hyphen_values = true)]
    to: Option<String>,
    /// Where the branch starts (default --from), integrated from the static equilibrium.
    #[arg(long, allow_hyphen_values = true)]
    start: Option<String>,
    /// Mesh periods per orbit, a whole number (a period-N branch; default 1).
    #[arg(long)]
    period: Option<String>,
    /// Most points computed (default 200).
    #[arg(long = "max-points")]
    max_points: Option<usize>,
    /// Fixed-step integrator: rk4 (default) or newmark.
    #[arg(long, value_parser = integrator_arg)]
    integrator: Option<crate::analysis::Integrator>,
    /// Time steps per mesh period (default 100).
    #[arg(long = "points-per-cycle")]
    points_per_cycle: Option<usize>,
    /// DTE divided by the half backlash of the only mesh; keys without unit.
    #[arg(long)]
    dimensionless: bool,
    /// Directory for JSON, CSV and SVG plots.
    #[arg(long)]
    out: Option<String>,
    /// A sweep's --out directory whose steps are drawn over the branch.
    #[arg(long)]
    overlay: Option<String>,
    /// Report a quantity at every point by name, repeatable (RMS and largest magnitude
    /// over the orbit): a node, `NODE.DOF`, a bearing or a mesh; replaces the block's
    /// `probes`.
    #[arg(long = "probe", value_name = "NAME")]
    probe: Vec<String>,
    /// At every period doubling, switch onto the period-2N branch (along the eigenvector
    /// of the multiplier -1) and follow it in both directions: another entry of
    /// `branches`, with `from`.
    #[arg(long)]
    switch: bool,
    /// Levels of switching (implies --switch; default 1): 2 also switches at the period
    /// doublings of the period-2N branches (a cascade), at most 6.
    #[arg(long = "switch-depth", value_name = "K")]
    switch_depth: Option<usize>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    #[command(flatten)]
    reduction: ReductionFlag,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear fit`'s flags.
#[derive(clap::Args)]
struct FitArgs {
    /// The model file (with a `fit` block).
    file: String,
    /// The fit block to run (default the first in the file).
    #[arg(long)]
    block: Option<String>,
    /// Write the model with the fitted values here (canonically formatted, each changed
    /// param commented with its value before the fit).
    #[arg(long, value_name = "OUT.gear")]
    write: Option<String>,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear run`'s flags.
#[derive(clap::Args)]
struct RunArgs {
    /// The model file.
    file: String,
    /// Directory with one subdirectory per analysis (CSV, JSON, SVG).
    #[arg(long)]
    out: Option<String>,
    /// Figures in --out as `svg` (default) or also as `png` (a PNG beside every SVG).
    #[arg(long, value_enum)]
    format: Option<FigureFormat>,
    /// Print one JSON document with every analysis instead of text.
    #[arg(long)]
    json: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

// `gear diff`'s arguments.
#[derive(clap::Args)]
struct DiffArgs {
    /// The model before.
    old: String,
    /// The model after.
    new: String,
    /// Print one JSON document instead of text.
    #[arg(long)]
    json: bool,
}

// `gear snapshot`'s flags.
#[derive(clap::Args)]
struct SnapshotArgs {
    /// The model file.
    file: String,
    /// The stored snapshot to compare with: exit 0 when unchanged, 1 with a unified
    /// diff when the compiled system changed, 2 when it cannot be read.
    #[arg(long, value_name = "SNAP")]
    check: Option<String>,
    /// With --check: write the fresh snapshot to SNAP (created when missing), exit 0.
    #[arg(long, requires = "check")]
    update: bool,
    /// Override a parameter: `--set backlash=0.08mm` (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    set: Vec<String>,
}

/// Run the `gear` command line on the process arguments; the exit code follows DESIGN.md
/// (0 success, 1 model errors, 2 usage or I/O error).
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return ExitCode::from(code);
        }
    };
    match cli.command {
        Command::Check(a) => commands::cmd_check(a),
        Command::Fmt { files, check } => commands::cmd_fmt(&files, check),
        Command::Build(a) => commands::cmd_build(a),
        Command::Static(a) => commands::cmd_static(a),
        Command::Modes(a) => commands::cmd_modes(a),
        Command::Campbell(a) => commands::cmd_campbell(a),
        Command::Simulate(a) => commands::cmd_simulate(*a),
        Command::Sweep(a) => commands::cmd_sweep(*a),
        Command::Response(a) => commands::cmd_response(a),
        Command::Map(a) => commands::cmd_map(*a),
        Command::Merge(a) => commands::cmd_merge(a),
        Command::Continue(a) => commands::cmd_continue(*a),
        Command::Fit(a) => commands::cmd_fit(a),
        Command::Run(a) => commands::cmd_run(a),
        Command::Diff(a) => commands::cmd_diff(a),
        Command::Snapshot(a) => commands::cmd_snapshot(a),
        Command::Completions { shell } => {
            let mut out = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "gear", &mut out);
            output::print_out(&String::from_utf8_lossy(&out))
        }
        Command::Man => {
            let mut out = Vec::new();
            match clap_mangen::Man::new(Cli::command()).render(&mut out) {
                Ok(()) => output::print_out(&String::from_utf8_lossy(&out)),
                Err(e) => output::usage_error(&format!("cannot write the manual page: {e}")),
            }
        }
        Command::Lsp => commands::cmd_lsp(),
    }
}

/// `--tolerance`: a number in `crate::simulate::TOLERANCE_RANGE` (a usage error otherwise).
fn tolerance_arg(s: &str) -> Result<f64, String> {
    let (lo, hi) = crate::simulate::TOLERANCE_RANGE;
    match s.trim().parse::<f64>() {
        Ok(t) if t >= lo && t < hi => Ok(t),
        _ => Err(format!(
            "the rk45 tolerance must be a number at least {lo:e} and less than {hi}, found `{s}` (below {lo:e} the error estimate is round-off and the steps shrink without end)"
        )),
    }
}

/// `--integrator`: `newmark`, `rk4` or `rk45`.
fn integrator_arg(s: &str) -> Result<crate::analysis::Integrator, String> {
    crate::analysis::Integrator::parse(s.trim())
        .ok_or_else(|| format!("give newmark, rk4 or rk45, found `{s}`"))
}
