//! The `gear` command line: a thin layer over the library. Exit codes: 0 success,
//! 1 the model has errors (diagnostics printed), 2 usage or I/O error.

use crate::diagnostics::{self, Diagnostic, IntoDiagnostics, Severity, SourceFile};
use clap::{CommandFactory, Parser, Subcommand, ValueEnum};
use std::io::{IsTerminal, Read, Write};
use std::process::ExitCode;

use crate::help as examples;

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
    Check {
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
    },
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
    Build {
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
    },
    /// Static deflection under the mean loads: mean force, flank and load share of every
    /// mesh, node deflections (um, mrad), bearing reactions (N, N*m).
    #[command(after_help = examples::STATIC)]
    Static {
        /// The model file.
        file: String,
        /// Print one JSON document (SI units in the key names) instead of text.
        #[arg(long)]
        json: bool,
        /// Override a parameter: `--set backlash=0.08mm` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Natural frequencies (Hz), damping ratios, whirl and mode descriptions.
    #[command(after_help = examples::MODES)]
    Modes {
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
    },
    /// Frequencies tracked over speed; critical speeds for shaft and mesh orders.
    #[command(after_help = examples::CAMPBELL)]
    Campbell {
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
    },
    /// Time response from the static equilibrium: DTE and force of every mesh, and the
    /// probed quantities. A cycle is a mesh cycle of the first mesh, or a revolution of the
    /// reference shaft in a model without meshes.
    #[command(after_help = examples::SIMULATE)]
    Simulate {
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
        /// Override a parameter: `--set backlash=0.08mm` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Continuation sweep over the speed, the frequency ratio or a param: RMS/peak DTE
    /// per mesh, Poincare samples, motion class, jumps.
    #[command(after_help = examples::SWEEP)]
    Sweep {
        /// The model file.
        file: String,
        /// `speed`, `frequency_ratio` or the name of a `param` (default the model's sweep
        /// block's, else `speed`).
        #[arg(long)]
        param: Option<String>,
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
        /// Parameter values (in the output unit: rpm, SI, or plain) whose time history,
        /// phase portrait, Poincare map and spectrum are plotted: `--detail 3000,3500`.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        detail: Vec<f64>,
        /// Directory for CSV (written step by step), JSON and SVG plots.
        #[arg(long)]
        out: Option<String>,
        /// Figures in --out as `svg` (default) or also as `png` (a PNG beside every SVG).
        #[arg(long, value_enum)]
        format: Option<FigureFormat>,
        /// Continue an interrupted sweep from the files in --out.
        #[arg(long)]
        resume: bool,
        /// Print one JSON document instead of text.
        #[arg(long)]
        json: bool,
        /// Override a parameter: `--set backlash=0.08mm` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Steady-state frequency response at one speed or over a range: unbalances (order 1
    /// of their shaft), harmonic torques and mesh transmission-error harmonics, by complex
    /// solves of (K - w^2 M + i w (C + Omega G)) X = F.
    #[command(after_help = examples::RESPONSE)]
    Response {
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
    },
    /// A 2-D map: one continuation sweep along --param per value of --over; map.json,
    /// map.csv, heat maps. `--shard I/N` runs a slice of the rows; `--slurm-script`
    /// writes a Slurm job array.
    #[command(after_help = examples::MAP)]
    Map(Box<MapArgs>),
    /// Merge the shards of one map into OUT, byte for byte the unsharded run's files.
    #[command(after_help = examples::MERGE)]
    Merge {
        /// The folder the merged map is written to.
        out: String,
        /// The shards' --out folders, each once.
        #[arg(required = true)]
        dirs: Vec<String>,
        /// Print one JSON document instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Model updating: vary the `fit` block's free params within their bounds to fit its
    /// targets (natural frequencies, mean mesh forces, load shares) by Levenberg-Marquardt
    /// in log(param); prints the fitted values, every target before and after, the
    /// sensitivities, the Jacobian's singular values and the params' correlations.
    #[command(after_help = examples::FIT)]
    Fit {
        /// The model file (with a `fit` block).
        file: String,
        /// The fit block to run (default the first in the file).
        #[arg(long)]
        block: Option<String>,
        /// Write the model with the fitted values here (canonically formatted, each
        /// changed param commented with its value before the fit).
        #[arg(long, value_name = "OUT.gear")]
        write: Option<String>,
        /// Print one JSON document instead of text.
        #[arg(long)]
        json: bool,
        /// Override a parameter: `--set backlash=0.08mm` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Periodic orbits followed by pseudo-arclength continuation (shooting on the
    /// model's integrator): Floquet multipliers, stability, folds, period doublings,
    /// Neimark-Sacker and grazing points.
    #[command(after_help = examples::CONTINUE)]
    Continue {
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
        /// Mesh periods per orbit (a period-N branch; default 1).
        #[arg(long)]
        period: Option<usize>,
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
        /// Print one JSON document instead of text.
        #[arg(long)]
        json: bool,
        /// Override a parameter: `--set backlash=0.08mm` (repeatable).
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Every `analysis` block of the file, in order.
    #[command(after_help = examples::RUN)]
    Run {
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
    },
    /// Semantic difference of two models: items added, removed, values changed with units.
    #[command(after_help = examples::DIFF)]
    Diff {
        /// The model before.
        old: String,
        /// The model after.
        new: String,
        /// Print one JSON document instead of text.
        #[arg(long)]
        json: bool,
    },
    /// A stable, reviewable text of the compiled system; `--check` compares it with a
    /// stored one (exit 1 with a line diff when it changed).
    #[command(after_help = examples::SNAPSHOT)]
    Snapshot {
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
    },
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

/// `gear map`'s flags: the sweep's, the rows' range, the shard and the Slurm script.
#[derive(clap::Args)]
struct MapArgs {
    /// The model file.
    file: String,
    /// `speed`, `frequency_ratio` or the name of a `param`, swept along each row.
    #[arg(long)]
    param: Option<String>,
    /// Start value of --param with its unit, e.g. `500rpm`, `0.1`.
    #[arg(long, allow_hyphen_values = true)]
    from: Option<String>,
    /// End value of --param with its unit, e.g. `4000rpm`, `1.3`.
    #[arg(long, allow_hyphen_values = true)]
    to: Option<String>,
    /// Number of values of --param, both ends included.
    #[arg(long)]
    steps: Option<usize>,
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
    /// `up`, `down` or `both` along every row (default from the range's order).
    #[arg(long, value_enum)]
    direction: Option<DirectionArg>,
    /// Mesh cycles integrated per step (default 200).
    #[arg(long)]
    cycles: Option<usize>,
    /// Cycles discarded per step, or `auto` (as `gear sweep --discard`).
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
    /// Start every step from the static equilibrium.
    #[arg(long)]
    no_continuation: bool,
    /// Dominant spectral lines per step and mesh in the rows' JSON.
    #[arg(long)]
    spectrum: bool,
    /// The largest Lyapunov exponent of every step (about twice the run time).
    #[arg(long)]
    lyapunov: bool,
    /// Dimensionless keys as `gear sweep --dimensionless` (single-mesh models).
    #[arg(long)]
    dimensionless: bool,
    /// Values of --param whose windows every row plots (in its folder under rows/).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    detail: Vec<f64>,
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
        Command::Check {
            files,
            format,
            deny,
            explain,
            set,
        } => check(&files, format, deny.is_some(), explain, &set),
        Command::Fmt { files, check } => fmt(&files, check),
        Command::Diff { old, new, json } => diff(&old, &new, json),
        Command::Lsp => match crate::lsp::run_stdio() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(2)
            }
        },
        Command::Sweep {
            file,
            param,
            from,
            to,
            steps,
            direction,
            cycles,
            discard,
            points_per_cycle,
            integrator,
            tolerance,
            no_continuation,
            spectrum,
            lyapunov,
            dimensionless,
            detail,
            out,
            format,
            resume,
            json,
            set,
        } => {
            let flags = crate::analysis::SweepSettings {
                param: param.as_deref().map(crate::analysis::SweepParam::parse),
                from: None,
                to: None,
                steps,
                direction: direction.map(Into::into),
                cycles,
                keep: None,
                discard,
                points_per_cycle,
                integrator,
                tolerance,
                no_continuation,
                spectrum,
                detail,
                lyapunov,
                dimensionless,
            };
            let range = [from, to];
            let code = sweep_cmd(&file, flags, &range, out.as_deref(), resume, json, &set);
            png_figures(code, out.as_deref(), format)
        }
        Command::Run {
            file,
            out,
            format,
            json,
            set,
        } => {
            let code = run_all(&file, out.as_deref(), json, &set);
            png_figures(code, out.as_deref(), format)
        }
        Command::Snapshot {
            file,
            check,
            update,
            set,
        } => snapshot(&file, check.as_deref(), update, &set),
        Command::Completions { shell } => {
            let mut out = Vec::new();
            clap_complete::generate(shell, &mut Cli::command(), "gear", &mut out);
            print_out(&String::from_utf8_lossy(&out))
        }
        Command::Man => {
            let mut out = Vec::new();
            match clap_mangen::Man::new(Cli::command()).render(&mut out) {
                Ok(()) => print_out(&String::from_utf8_lossy(&out)),
                Err(e) => usage_error(&format!("cannot write the manual page: {e}")),
            }
        }
        Command::Map(a) => map_cmd(*a),
        Command::Merge { out, dirs, json } => {
            let dirs: Vec<std::path::PathBuf> = dirs.iter().map(Into::into).collect();
            match crate::map::merge(std::path::Path::new(&out), &dirs) {
                Ok(f) if json => print_out(&f.json),
                Ok(f) => print_out(&f.text),
                Err(e) => map_error(&out, e),
            }
        }
        Command::Fit {
            file,
            block,
            write,
            json,
            set,
        } => {
            let args = crate::fit::FitArgs {
                block,
                json,
                write: write.map(Into::into),
            };
            fit_cmd(&file, &args, &set)
        }
        Command::Continue {
            file,
            param,
            from,
            to,
            start,
            period,
            max_points,
            integrator,
            points_per_cycle,
            dimensionless,
            out,
            overlay,
            json,
            set,
        } => {
            let args = crate::continuation::command::ContinueArgs {
                param,
                from,
                to,
                start,
                period,
                max_points,
                integrator,
                points_per_cycle,
                dimensionless,
                out: out.map(Into::into),
                overlay: overlay.map(Into::into),
                json,
            };
            continue_cmd(&file, &args, &set)
        }
        Command::Build {
            file,
            emit,
            out,
            speed,
            set,
        } => build(&file, emit, &out, speed.as_deref(), &set),
        Command::Static { file, json, set } => run_static(&file, json, &set),
        Command::Simulate {
            file,
            speed,
            integrator,
            cycles,
            points_per_cycle,
            keep,
            discard,
            from_rest,
            tolerance,
            dimensionless,
            probe,
            out,
            format,
            json,
            set,
        } => {
            let speed = match speed_arg(speed.as_deref(), "speed") {
                Ok(s) => s,
                Err(c) => return c,
            };
            let flags = crate::analysis::SimulateSettings {
                speed,
                integrator,
                cycles,
                keep,
                discard,
                points_per_cycle,
                tolerance,
                from_rest,
                dimensionless,
                probes: probe
                    .iter()
                    .map(|p| crate::analysis::ProbeName::flag(p))
                    .collect(),
            };
            let code = simulate(&file, &flags, out.as_deref(), json, &set);
            png_figures(code, out.as_deref(), format)
        }
        Command::Response {
            file,
            speed,
            from,
            to,
            steps,
            harmonics,
            probe,
            out,
            json,
            set,
        } => {
            let speeds = (
                speed_arg(speed.as_deref(), "speed"),
                speed_arg(from.as_deref(), "from"),
                speed_arg(to.as_deref(), "to"),
            );
            let (speed, from, to) = match speeds {
                (Ok(a), Ok(b), Ok(c)) => (a, b, c),
                (Err(c), _, _) | (_, Err(c), _) | (_, _, Err(c)) => return c,
            };
            let flags = crate::analysis::ResponseSettings {
                speed,
                from,
                to,
                steps,
                harmonics,
                probes: probe
                    .iter()
                    .map(|p| crate::analysis::ProbeName::flag(p))
                    .collect(),
            };
            response(&file, flags, out.as_deref(), json, &set)
        }
        Command::Modes {
            file,
            speed,
            count,
            undamped,
            shapes,
            out,
            json,
            set,
        } => {
            if count == Some(0) {
                return usage_error("--count 0: give the number of modes, at least 1");
            }
            let speed = match speed_arg(speed.as_deref(), "speed") {
                Ok(s) => s,
                Err(c) => return c,
            };
            let flags = crate::analysis::ModesSettings {
                speed,
                count,
                undamped,
                shapes,
            };
            modes(&file, &flags, out.as_deref(), json, &set)
        }
        Command::Campbell {
            file,
            from,
            to,
            steps,
            count,
            harmonics,
            plot,
            format,
            csv,
            json,
            set,
        } => {
            let from_text = from.clone();
            let (from, to) = match (speed_arg(Some(&from), "from"), speed_arg(Some(&to), "to")) {
                (Ok(a), Ok(b)) => (a, b),
                (Err(c), _) | (_, Err(c)) => return c,
            };
            let flags = crate::analysis::CampbellSettings {
                from,
                to,
                steps,
                count,
                harmonics,
            };
            let files = CampbellFiles {
                plot: plot.as_deref(),
                csv: csv.as_deref(),
                png: format == Some(FigureFormat::Png)
                    || plot.as_deref().is_some_and(|p| p.ends_with(".png")),
                speed_unit: crate::solve::campbell::SpeedUnit::of_text(&from_text),
            };
            campbell(&file, &flags, &files, json, &set)
        }
    }
}

/// A speed flag's value (rad/s); a bad one is a usage error naming `--flag`.
fn speed_arg(text: Option<&str>, flag: &str) -> Result<Option<f64>, ExitCode> {
    text.map(|s| crate::quantity_arg(s, crate::units::Dim::SPEED))
        .transpose()
        .map_err(|e| {
            eprintln!("error: --{flag} {e}");
            ExitCode::from(2)
        })
}

/// A model file's text; a file that cannot be read is exit 2, one that is not UTF-8 a
/// diagnostic (printed here) and exit 1.
fn read(path: &str) -> Result<String, u8> {
    let r = if path == "-" {
        let mut s = Vec::new();
        std::io::stdin().read_to_end(&mut s).map(|_| s)
    } else {
        std::fs::read(path)
    };
    let bytes = r.map_err(|e| {
        eprintln!("error: cannot read `{path}`: {e}");
        2
    })?;
    match crate::syntax::decode(bytes) {
        (text, None) => Ok(text),
        (text, Some(d)) => {
            emit(path, &text, &[d], DiagFormat::Text);
            Err(1)
        }
    }
}

fn use_color() -> bool {
    std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()) && std::io::stderr().is_terminal()
}

fn parse_overrides(set: &[String]) -> Result<Vec<(String, String)>, ExitCode> {
    set.iter()
        .map(|s| match s.split_once('=') {
            Some((n, v)) if !n.trim().is_empty() => {
                Ok((n.trim().to_string(), v.trim().to_string()))
            }
            _ => {
                eprintln!(
                    "error: `--set {s}`: write `--set NAME=VALUE`, e.g. `--set backlash=0.08mm`"
                );
                Err(ExitCode::from(2))
            }
        })
        .collect()
}

fn emit(name: &str, text: &str, diags: &[Diagnostic], format: DiagFormat) {
    let file = SourceFile { name, text };
    let out = match format {
        DiagFormat::Text => diagnostics::render_text(&file, diags, use_color()),
        DiagFormat::Json => diagnostics::render_json(&file, diags),
    };
    let _ = std::io::stderr().write_all(out.as_bytes());
}

fn check(
    files: &[String],
    format: DiagFormat,
    deny_warnings: bool,
    explain: bool,
    set: &[String],
) -> ExitCode {
    if files.is_empty() {
        eprintln!("error: `gear check` needs at least one file");
        return ExitCode::from(2);
    }
    let overrides = match parse_overrides(set) {
        Ok(o) => o,
        Err(c) => return c,
    };
    let opts = crate::Options { overrides };
    let mut worst = 0u8;
    for path in files {
        let (text, mut out) = if path == "-" {
            match read(path) {
                Ok(t) => {
                    let o = crate::check_source(&t, &opts);
                    (t, o)
                }
                Err(code) => {
                    worst = worst.max(code);
                    continue;
                }
            }
        } else {
            match crate::check_path(std::path::Path::new(path), &opts) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: cannot read `{path}`: {e}");
                    worst = 2;
                    continue;
                }
            }
        };
        if deny_warnings {
            for d in &mut out.diagnostics {
                d.severity = Severity::Error;
            }
        }
        emit(path, &text, &out.diagnostics, format);
        let errors = out.diagnostics.iter().filter(|d| d.is_error()).count();
        let warnings = out.diagnostics.len() - errors;
        if errors > 0 {
            worst = worst.max(1);
            if format == DiagFormat::Text {
                eprintln!(
                    "{path}: {errors} error{}, {warnings} warning{}",
                    plural(errors),
                    plural(warnings)
                );
            }
        } else if let Some(m) = out.model {
            let printed = if explain && format == DiagFormat::Json {
                write_stdout(&format!("{}\n", crate::report::explain_json(&m)))
            } else if explain {
                write_stdout(&crate::report::explain(&m))
            } else if format == DiagFormat::Text && files.len() > 1 {
                write_stdout(&format!(
                    "{path}: ok{}\n",
                    if warnings > 0 {
                        format!(" ({warnings} warning{})", plural(warnings))
                    } else {
                        String::new()
                    }
                ))
            } else {
                Ok(())
            };
            if let Err(c) = printed {
                return ExitCode::from(worst.max(c));
            }
        }
    }
    ExitCode::from(worst)
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

fn fmt(files: &[String], check_only: bool) -> ExitCode {
    if files.is_empty() {
        eprintln!("error: `gear fmt` needs at least one file (or `-` for stdin)");
        return ExitCode::from(2);
    }
    let mut worst = 0u8;
    for path in files {
        let text = match read(path) {
            Ok(t) => t,
            Err(code) => {
                worst = worst.max(code);
                continue;
            }
        };
        let formatted = match crate::fmt::format_source(&text) {
            Ok(f) => f,
            Err(d) => {
                emit(path, &text, &[d], DiagFormat::Text);
                worst = worst.max(1);
                continue;
            }
        };
        if path == "-" {
            if check_only {
                if formatted != text {
                    worst = worst.max(1);
                }
            } else if let Err(c) = write_stdout(&formatted) {
                return ExitCode::from(worst.max(c));
            }
            continue;
        }
        if formatted == text {
            continue;
        }
        if check_only {
            worst = worst.max(1);
            if let Err(c) = write_stdout(&format!("{path}: would be reformatted\n")) {
                return ExitCode::from(worst.max(c));
            }
            continue;
        }
        // Atomically, so an interrupted run leaves no partial file (and a symlink stays one).
        if let Err(e) = crate::post::write_atomic(std::path::Path::new(path), formatted.as_bytes())
        {
            eprintln!("error: cannot write `{path}`: {e}");
            worst = 2;
        }
    }
    ExitCode::from(worst)
}

fn diff(old_path: &str, new_path: &str, json: bool) -> ExitCode {
    let mut models = Vec::new();
    for path in [old_path, new_path] {
        let (text, out) =
            match crate::check_path(std::path::Path::new(path), &crate::Options::default()) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: cannot read `{path}`: {e}");
                    return ExitCode::from(2);
                }
            };
        match out.model {
            Some(m) => models.push(m),
            None => {
                emit(path, &text, &out.diagnostics, DiagFormat::Text);
                eprintln!("error: `{path}` has errors; `gear diff` compares valid models");
                return ExitCode::from(2);
            }
        }
    }
    let d = crate::diff::diff(&models[0], &models[1]);
    let status = if d.same { 0 } else { 1 };
    let text = if json {
        match serde_json::to_string_pretty(&d) {
            Ok(s) => s + "\n",
            Err(e) => {
                eprintln!("error: {e}");
                return ExitCode::from(2);
            }
        }
    } else {
        d.render()
    };
    match write_stdout(&text) {
        Ok(()) => ExitCode::from(status),
        Err(c) => ExitCode::from(status.max(c)),
    }
}

/// Check, lower and assemble a file, printing diagnostics; the system or the exit code.
fn compiled(
    path: &str,
    set: &[String],
    speed: Option<&str>,
) -> Result<crate::assemble::System, ExitCode> {
    compiled_model(path, set, speed).map(|(_, s)| s)
}

/// [`compiled`] with the checked model beside the system.
fn compiled_model(
    path: &str,
    set: &[String],
    speed: Option<&str>,
) -> Result<(crate::Model, crate::assemble::System), ExitCode> {
    let overrides = parse_overrides(set)?;
    let speed = match speed {
        Some(s) => match crate::quantity_arg(s, crate::units::Dim::SPEED) {
            Ok(w) => Some(w),
            Err(e) => {
                eprintln!("error: --speed {e}");
                return Err(ExitCode::from(2));
            }
        },
        None => None,
    };
    let built = match crate::pipeline::build_path(
        std::path::Path::new(path),
        &crate::Options { overrides },
        speed,
    ) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("error: cannot read `{path}`: {e}");
            return Err(ExitCode::from(2));
        }
    };
    emit(path, &built.text, &built.diagnostics, DiagFormat::Text);
    let has_errors = built.has_errors();
    match (built.model, built.system) {
        (Some(m), Some(s)) if !has_errors => Ok((m, s)),
        _ => Err(ExitCode::from(1)),
    }
}

fn print_json(text: &str) -> ExitCode {
    print_out(&format!("{text}\n"))
}

/// Write `text` to stdout. A closed pipe (`gear ... | head`) ends the command quietly
/// with exit 0, as other Unix tools do (`Err(0)`); any other write error, such as a full
/// disk, is an I/O error (`Err(2)`, with a message).
fn write_stdout(text: &str) -> Result<(), u8> {
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(0),
        Err(e) => {
            eprintln!("error: cannot write to standard output: {e}");
            Err(2)
        }
    }
}

/// [`write_stdout`] as the exit code of a command whose work is done.
fn print_out(text: &str) -> ExitCode {
    match write_stdout(text) {
        Ok(()) => ExitCode::SUCCESS,
        Err(c) => ExitCode::from(c),
    }
}

fn build(path: &str, what: Emit, out: &str, speed: Option<&str>, set: &[String]) -> ExitCode {
    let sys = match compiled(path, set, speed) {
        Ok(s) => s,
        Err(c) => return c,
    };
    match what {
        Emit::Summary => print_out(&crate::report::system_summary(&sys)),
        Emit::Dot => print_out(&crate::report::element_graph_dot(&sys.graph)),
        Emit::Json => print_json(&crate::report::system_json(&sys)),
        Emit::Mtx => {
            let dir = std::path::Path::new(out);
            if let Err(e) = std::fs::create_dir_all(dir) {
                eprintln!("error: cannot create `{out}`: {e}");
                return ExitCode::from(2);
            }
            let g = sys.g_sparse();
            let files = [
                ("M.mtx", crate::assemble::matrix_market(&sys.sparse.m)),
                ("C.mtx", crate::assemble::matrix_market(&sys.sparse.c)),
                ("G.mtx", crate::assemble::matrix_market(&g)),
                ("K.mtx", crate::assemble::matrix_market(&sys.sparse.k)),
                ("dofs.csv", sys.dofs_csv()),
            ];
            for (name, text) in files {
                if let Err(e) = crate::post::write_atomic(&dir.join(name), text.as_bytes()) {
                    eprintln!("error: cannot write `{}`: {e}", dir.join(name).display());
                    return ExitCode::from(2);
                }
            }
            print_out(&format!(
                "wrote M.mtx, C.mtx, G.mtx, K.mtx and dofs.csv to {out} ({} DOF)\n",
                sys.n()
            ))
        }
    }
}

fn run_static(path: &str, json: bool, set: &[String]) -> ExitCode {
    let (model, sys) = match compiled_model(path, set, None) {
        Ok(x) => x,
        Err(c) => return c,
    };
    // The file's static block under the command (which has no settings of its own).
    let block = match crate::lower::analysis::first_of(&model, "static") {
        Some(crate::analysis::Analysis::Static(s)) => s,
        _ => Default::default(),
    };
    match crate::run::static_analysis(&sys, &block) {
        Ok(r) if json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => analysis_error(path, e),
    }
}

fn modes(
    path: &str,
    flags: &crate::analysis::ModesSettings,
    out: Option<&str>,
    json: bool,
    set: &[String],
) -> ExitCode {
    let (model, sys) = match compiled_model(path, set, None) {
        Ok(x) => x,
        Err(c) => return c,
    };
    // The command line over the file's `modes` analysis block.
    let block = match crate::lower::analysis::first_of(&model, "modes") {
        Some(crate::analysis::Analysis::Modes(s)) => s,
        _ => Default::default(),
    };
    let r = crate::run::modes_analysis(&sys, &flags.over(&block));
    if let (Some(dir), Ok(r)) = (out, &r) {
        if let Err(e) = crate::run::write_modes(std::path::Path::new(dir), &sys, r) {
            eprintln!("error: cannot write results to `{dir}`: {e}");
            return ExitCode::from(2);
        }
    }
    match r {
        Ok(r) if json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => analysis_error(path, e),
    }
}

/// The files `gear campbell` writes besides its report.
struct CampbellFiles<'a> {
    plot: Option<&'a str>,
    csv: Option<&'a str>,
    /// The plot as PNG instead of SVG.
    png: bool,
    /// The unit the range was written in: the text and the plot show speeds in it.
    speed_unit: crate::solve::campbell::SpeedUnit,
}

fn campbell(
    path: &str,
    flags: &crate::analysis::CampbellSettings,
    files: &CampbellFiles,
    json: bool,
    set: &[String],
) -> ExitCode {
    // The ranges of the flags are usage errors before the model is read.
    if let Err(m) = flags.resolve(0.0) {
        return usage_error(&m);
    }
    let (model, sys) = match compiled_model(path, set, None) {
        Ok(x) => x,
        Err(c) => return c,
    };
    let block = match crate::lower::analysis::first_of(&model, "campbell") {
        Some(crate::analysis::Analysis::Campbell(s)) => s,
        _ => Default::default(),
    };
    let mut r = match crate::run::campbell_analysis(&sys, &flags.over(&block)) {
        Ok(r) => r,
        Err(e) => return analysis_error(path, e),
    };
    r.speed_unit = files.speed_unit;
    if let Some(p) = files.plot {
        let figure = r.to_svg().and_then(|svg| {
            if files.png {
                crate::plot::svg_to_png(&svg)
            } else {
                Ok(svg.into_bytes())
            }
        });
        match figure {
            Ok(bytes) => {
                if let Err(e) = crate::post::write_atomic(std::path::Path::new(p), &bytes) {
                    eprintln!("error: cannot write `{p}`: {e}");
                    return ExitCode::from(2);
                }
            }
            Err(e) => {
                eprintln!("error: cannot draw the Campbell diagram: {e}");
                return ExitCode::from(2);
            }
        }
    }
    if let Some(p) = files.csv {
        if let Err(e) = crate::post::write_atomic(std::path::Path::new(p), r.to_csv().as_bytes()) {
            eprintln!("error: cannot write `{p}`: {e}");
            return ExitCode::from(2);
        }
    }
    if json {
        return print_json(&r.to_json());
    }
    print_out(&r.render())
}

fn simulate(
    path: &str,
    flags: &crate::analysis::SimulateSettings,
    out: Option<&str>,
    json: bool,
    set: &[String],
) -> ExitCode {
    let (model, sys) = match compiled_model(path, set, None) {
        Ok(x) => x,
        Err(c) => return c,
    };
    let block = match crate::lower::analysis::first_of(&model, "simulate") {
        Some(crate::analysis::Analysis::Simulate(s)) => s,
        _ => Default::default(),
    };
    let settings = flags.clone().over(&block);
    let (r, warnings) = match crate::run::simulate_analysis(&sys, &settings) {
        Ok(x) => x,
        Err(e) => return analysis_error(path, e),
    };
    print_diagnostics(path, &warnings);
    if let Some(dir) = out {
        if let Err(e) = crate::results::write_simulation(std::path::Path::new(dir), &r) {
            eprintln!("error: cannot write results to `{dir}`: {e}");
            return ExitCode::from(2);
        }
    }
    if json {
        return print_json(&serde_json::to_string_pretty(&r).unwrap_or_default());
    }
    print_out(&r.render())
}

fn response(
    path: &str,
    flags: crate::analysis::ResponseSettings,
    out: Option<&str>,
    json: bool,
    set: &[String],
) -> ExitCode {
    let (model, sys) = match compiled_model(path, set, None) {
        Ok(x) => x,
        Err(c) => return c,
    };
    let block = match crate::lower::analysis::first_of(&model, "response") {
        Some(crate::analysis::Analysis::Response(s)) => s,
        _ => Default::default(),
    };
    let bar = Bar::new();
    let dir = out.map(std::path::Path::new);
    match crate::run::response_analysis(&sys, &flags.over(&block), dir, &bar) {
        Ok(o) if json => print_json(&o.json),
        Ok(o) => print_out(&o.text),
        Err(e) => analysis_error(path, e),
    }
}

/// Prints the diagnostics of an analysis that failed; its exit code.
fn analysis_error(path: &str, e: crate::run::RunError) -> ExitCode {
    let code = e.exit_code();
    print_diagnostics(path, &e.into_diagnostics());
    ExitCode::from(code)
}

/// Prints diagnostics as `gear check` does: with the source lines they point at, or, for
/// one that points at nothing (a solver's error in words), as `error[CODE]: message`
/// (`error: message` for a usage or I/O error).
fn print_diagnostics(path: &str, diags: &[Diagnostic]) {
    let (plain, placed): (Vec<&Diagnostic>, Vec<&Diagnostic>) = diags
        .iter()
        .partition(|d| d.labels.is_empty() && d.notes.is_empty() && d.help.is_none());
    if !placed.is_empty() {
        if let Ok(text) = std::fs::read_to_string(path) {
            let placed: Vec<Diagnostic> = placed.into_iter().cloned().collect();
            emit(path, &text, &placed, DiagFormat::Text);
        }
    }
    for d in plain {
        let severity = if d.is_error() { "error" } else { "warning" };
        if d.code == crate::diagnostics::codes::UNCODED {
            eprintln!("{severity}: {}", d.message);
        } else {
            eprintln!("{severity}[{}]: {}", d.code, d.message);
        }
    }
}

/// A usage error: the message, exit 2.
fn usage_error(message: &str) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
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

/// The model compiled once from its file with the `--set` overrides, for the analyses
/// that compile it again in memory (a param sweep); its diagnostics printed when it
/// fails, its warnings also when `warnings`.
fn compiled_once(
    path: &str,
    set: &[String],
    warnings: bool,
) -> Result<crate::pipeline::Compiled, ExitCode> {
    let opts = crate::Options {
        overrides: parse_overrides(set)?,
    };
    match crate::pipeline::Compiled::from_path(std::path::Path::new(path), &opts) {
        Ok(Ok(c)) => {
            if warnings {
                emit(path, &c.text, &c.warnings, DiagFormat::Text);
            }
            Ok(c)
        }
        Ok(Err(f)) => {
            emit(path, &f.text, &f.diagnostics, DiagFormat::Text);
            Err(ExitCode::from(1))
        }
        Err(e) => {
            eprintln!("error: cannot read `{path}`: {e}");
            Err(ExitCode::from(2))
        }
    }
}

fn sweep_cmd(
    path: &str,
    mut flags: crate::analysis::SweepSettings,
    range: &[Option<String>; 2],
    out: Option<&str>,
    resume: bool,
    json: bool,
    set: &[String],
) -> ExitCode {
    let compiled = match compiled_once(path, set, false) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let block = match crate::lower::analysis::first_of(&compiled.model, "sweep") {
        Some(crate::analysis::Analysis::Sweep(s)) => Some(s),
        _ => None,
    };
    // `--from` and `--to` are in the unit of what is swept.
    let param = flags
        .param
        .clone()
        .or_else(|| block.as_ref().map(|b| b.param_or_speed()))
        .unwrap_or(crate::analysis::SweepParam::Speed);
    let dim = match crate::lower::analysis::param_dim(&compiled.model, &param) {
        Ok(d) => d,
        Err(m) => return usage_error(&m),
    };
    let ends = [("from", &mut flags.from), ("to", &mut flags.to)];
    for (text, (key, value)) in range.iter().zip(ends) {
        if let Some(t) = text {
            match crate::quantity_arg(t, dim) {
                Ok(v) => *value = Some(v),
                Err(e) => return usage_error(&format!("--{key} {e}")),
            }
        }
    }
    let spec = match crate::sweep::sweep_spec(&flags, block.as_ref()) {
        Ok(s) => s,
        Err(e) => return sweep_error(path, e, false),
    };
    for w in spec.detail_warnings() {
        eprintln!("warning: {w}");
    }
    if resume && out.is_none() {
        eprintln!("error: --resume continues the sweep in --out DIR; give --out");
        return ExitCode::from(2);
    }
    let bar = Bar::new();
    match crate::results::sweep_to(
        &compiled,
        &spec,
        out.map(std::path::Path::new),
        resume,
        &bar,
    ) {
        Ok(r) if json => print_json(&r.to_json()),
        Ok(mut r) => {
            // The values in the unit `--from` was written in (`0.05mm`), as the user chose.
            r.shown = range[0]
                .as_deref()
                .and_then(|t| crate::sweep::ShownUnit::of_text(t, &r.unit, dim));
            print_out(&r.render())
        }
        Err(e) => sweep_error(path, e, out.is_some()),
    }
}

/// `--format png`: a PNG beside every SVG figure the command wrote into `out`, once it
/// succeeded; a failure to convert is an I/O error (exit 2).
fn png_figures(code: ExitCode, out: Option<&str>, format: Option<FigureFormat>) -> ExitCode {
    match (out, format) {
        (Some(dir), Some(FigureFormat::Png)) if code == ExitCode::SUCCESS => {
            match crate::plot::png_beside_svgs(std::path::Path::new(dir)) {
                Ok(_) => code,
                Err(e) => usage_error(&format!("cannot write the PNG figures in `{dir}`: {e}")),
            }
        }
        _ => code,
    }
}

/// `gear snapshot`: the snapshot on stdout, or its check against (and update of) `snap`.
fn snapshot(path: &str, snap: Option<&str>, update: bool, set: &[String]) -> ExitCode {
    let compiled = match compiled_once(path, set, false) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let fresh = compiled.snapshot();
    let Some(snap) = snap else {
        return print_out(&fresh);
    };
    let stored = match std::fs::read_to_string(snap) {
        Ok(t) => Some(t),
        Err(e) if update && e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return usage_error(&format!("cannot read `{snap}`: {e}")),
    };
    let outcome = stored
        .as_deref()
        .map(|old| crate::snapshot::check(old, &fresh, snap));
    if let Some(crate::snapshot::Check::Changed(diff)) = &outcome {
        if let Err(c) = write_stdout(diff) {
            return ExitCode::from(c);
        }
    }
    let unchanged = outcome == Some(crate::snapshot::Check::Unchanged);
    if update && !unchanged {
        if let Err(e) = crate::post::write_atomic(std::path::Path::new(snap), fresh.as_bytes()) {
            return usage_error(&format!("cannot write `{snap}`: {e}"));
        }
        return ExitCode::SUCCESS;
    }
    ExitCode::from(if unchanged { 0 } else { 1 })
}

fn map_cmd(a: MapArgs) -> ExitCode {
    let compiled = match compiled_once(&a.file, &a.set, false) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let flags = crate::analysis::MapSettings {
        sweep: crate::analysis::SweepSettings {
            param: a.param.as_deref().map(crate::analysis::SweepParam::parse),
            steps: a.steps,
            direction: a.direction.map(Into::into),
            cycles: a.cycles,
            discard: a.discard,
            points_per_cycle: a.points_per_cycle,
            integrator: a.integrator,
            tolerance: a.tolerance,
            no_continuation: a.no_continuation,
            spectrum: a.spectrum,
            detail: a.detail,
            lyapunov: a.lyapunov,
            dimensionless: a.dimensionless,
            ..Default::default()
        },
        over: a.over,
        over_steps: a.over_steps,
        ..Default::default()
    };
    let text = crate::map::RangeText {
        from: a.from,
        to: a.to,
        over_from: a.over_from,
        over_to: a.over_to,
    };
    let spec = match crate::map::command_spec(&compiled, flags, &text) {
        Ok(s) => s,
        Err(e) => return sweep_error(&a.file, e, false),
    };
    let Some(out) = a.out.as_deref().map(std::path::Path::new) else {
        if a.resume || a.slurm_script.is_some() {
            return usage_error("--resume and --slurm-script need the map's folder: give --out");
        }
        return map_run(
            &a.file,
            &compiled,
            &spec,
            None,
            false,
            a.shard.as_deref(),
            a.json,
        );
    };
    if let Some(script) = &a.slurm_script {
        let args: Vec<String> = std::env::args().skip(2).collect();
        return crate::map::write_slurm_script(
            std::path::Path::new(script),
            out,
            &crate::map::shard_args(&args),
            a.shards,
            (a.partition, a.time),
        )
        .map_or_else(|e| usage_error(&e), |m| print_out(&m));
    }
    map_run(
        &a.file,
        &compiled,
        &spec,
        Some(out),
        a.resume,
        a.shard.as_deref(),
        a.json,
    )
}

fn map_run(
    path: &str,
    compiled: &crate::pipeline::Compiled,
    spec: &crate::map::MapSpec,
    out: Option<&std::path::Path>,
    resume: bool,
    shard: Option<&str>,
    json: bool,
) -> ExitCode {
    let shard = match shard.map(crate::map::Shard::parse) {
        None => crate::map::Shard::WHOLE,
        Some(Ok(s)) => s,
        Some(Err(e)) => return usage_error(&format!("--shard: {e}")),
    };
    let bar = Bar::new();
    let run = crate::map::MapRun {
        model: compiled,
        spec,
        shard,
        out,
        resume,
        progress: &bar,
    };
    match crate::map::run_map(&run) {
        Ok(f) if json => print_out(&f.json),
        Ok(f) => print_out(&f.text),
        Err(e) => map_error(path, e),
    }
}

fn map_error(path: &str, e: crate::map::MapError) -> ExitCode {
    match e {
        crate::map::MapError::Sweep(e) => sweep_error(path, e, false),
        e => {
            let code = e.exit_code();
            print_diagnostics(path, &e.into_diagnostics());
            ExitCode::from(code)
        }
    }
}

/// The message and exit code of a sweep error (`files`: the sweep writes into --out).
fn sweep_error(path: &str, e: crate::sweep::SweepError, files: bool) -> ExitCode {
    use crate::sweep::SweepError;
    match e {
        SweepError::Model(text, d) => {
            emit(path, &text, &d, DiagFormat::Text);
            ExitCode::from(1)
        }
        SweepError::Io(e) => {
            eprintln!("error: cannot read `{path}`: {e}");
            ExitCode::from(2)
        }
        SweepError::Step(e) => {
            eprintln!("error: {e}");
            if files {
                eprintln!("the steps computed so far are kept; `--resume` continues");
            }
            ExitCode::from(1)
        }
        e @ (SweepError::Usage(_)
        | SweepError::Write(..)
        | SweepError::StepFiles(_)
        | SweepError::Resume(_)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// A progress bar on a terminal (steps done, rate, time left); hidden when piped. A new
/// bar for every sweep (`gear run` may run several).
struct Bar(std::sync::Mutex<indicatif::ProgressBar>);

impl Bar {
    fn new() -> Bar {
        Bar(std::sync::Mutex::new(indicatif::ProgressBar::hidden()))
    }
    fn bar(&self) -> std::sync::MutexGuard<'_, indicatif::ProgressBar> {
        self.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl crate::results::Progress for Bar {
    fn start(&self, total: u64, done: u64) {
        let b = if std::io::stderr().is_terminal() {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} steps  {per_sec}  {elapsed} elapsed, {eta} left",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            b
        } else {
            indicatif::ProgressBar::hidden()
        };
        b.set_position(done);
        *self.bar() = b;
    }
    fn step(&self) {
        self.bar().inc(1);
    }
    fn finish(&self) {
        self.bar().finish_and_clear();
    }
}

fn run_all(path: &str, out: Option<&str>, json: bool, set: &[String]) -> ExitCode {
    let compiled = match compiled_once(path, set, true) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let analyses = crate::lower::analysis::analyses(&compiled.model);
    let mut worst = 0u8;
    // Set when stdout fails: nothing more is printed (the analyses still write --out).
    let mut stdout_error = None;
    // An analysis's report on stdout, its diagnostics (warnings, or why it failed) on
    // stderr exactly as the single command prints them.
    let mut print = |a: &crate::run::Finished| match &a.result {
        Ok(o) => {
            print_diagnostics(path, &o.warnings);
            if !json && stdout_error.is_none() {
                let report = format!("== analysis {} ({}) ==\n{}\n", a.name, a.kind, o.text);
                stdout_error = write_stdout(&report).err();
            }
        }
        Err(e) => {
            eprintln!("== analysis {} ({}) failed ==", a.name, a.kind);
            print_diagnostics(path, &e.diagnostics());
            worst = worst.max(e.exit_code());
        }
    };
    let bar = Bar::new();
    let all = crate::run::run_analyses(
        &compiled,
        &analyses,
        out.map(std::path::Path::new),
        &bar,
        &mut print,
    );
    match all {
        Ok(all) => {
            if let Some(c) = stdout_error {
                return ExitCode::from(worst.max(c));
            }
            if json {
                if let Err(c) = write_stdout(&format!("{}\n", crate::run::analyses_json(&all))) {
                    return ExitCode::from(worst.max(c));
                }
            }
            ExitCode::from(worst)
        }
        Err(crate::run::RunError::NoAnalysis) => {
            eprintln!("error: `{path}` has no `analysis` block");
            ExitCode::from(2)
        }
        Err(crate::run::RunError::Sweep(e)) => sweep_error(path, e, out.is_some()),
        Err(e) => analysis_error(path, e),
    }
}

/// `gear continue`: the branch, with a progress bar of the points.
fn fit_cmd(path: &str, args: &crate::fit::FitArgs, set: &[String]) -> ExitCode {
    let compiled = match compiled_once(path, set, true) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let bar = Bar::new();
    let started = std::sync::atomic::AtomicBool::new(false);
    let progress = |done: usize, total: usize| {
        use crate::results::Progress;
        if !started.swap(true, std::sync::atomic::Ordering::Relaxed) {
            bar.start(total as u64, 0);
        }
        bar.bar().set_position(done as u64);
    };
    let r = crate::fit::run_fit(&compiled, args, &progress);
    bar.bar().finish_and_clear();
    match r {
        Ok(text) if args.json => print_json(&text),
        Ok(text) => print_out(&text),
        Err(crate::fit::FitError::Model(d)) => {
            emit(path, &compiled.text, &d, DiagFormat::Text);
            ExitCode::from(1)
        }
        Err(crate::fit::FitError::Io(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn continue_cmd(
    path: &str,
    args: &crate::continuation::command::ContinueArgs,
    set: &[String],
) -> ExitCode {
    let compiled = match compiled_once(path, set, false) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let bar = Bar::new();
    let started = std::sync::atomic::AtomicBool::new(false);
    let progress = |done: usize, total: usize| {
        use crate::results::Progress;
        if !started.swap(true, std::sync::atomic::Ordering::Relaxed) {
            bar.start(total as u64, 0);
        }
        bar.bar().set_position(done as u64);
    };
    let r = crate::continuation::command::run_continue(&compiled, args, &progress);
    bar.bar().finish_and_clear();
    match r {
        Ok(text) if args.json => print_json(&text),
        Ok(text) => print_out(&text),
        Err(e) => {
            eprintln!("error: {}", e.message());
            ExitCode::from(e.exit_code())
        }
    }
}
