//! The `gear` command line: a thin layer over the library. Exit codes: 0 success,
//! 1 the model has errors (diagnostics printed), 2 usage or I/O error.

use clap::{Parser, Subcommand, ValueEnum};
use gear::diagnostics::{self, Diagnostic, Severity, SourceFile};
use std::io::{IsTerminal, Read, Write};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gear",
    version,
    about = "Compiler and solvers for gear-transmission dynamics"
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
enum IntegratorArg {
    Newmark,
    Rk4,
    Rk45,
}

#[derive(Clone, Copy, ValueEnum, PartialEq)]
enum DirectionArg {
    Up,
    Down,
    Both,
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

#[derive(Subcommand)]
enum Command {
    /// Parse and check model files.
    Check {
        files: Vec<String>,
        /// Diagnostic output format.
        #[arg(long, value_enum, default_value = "text")]
        format: DiagFormat,
        /// Treat warnings as errors.
        #[arg(long, value_enum)]
        deny: Option<Deny>,
        /// Print what the model contains and how derived values were obtained.
        #[arg(long)]
        explain: bool,
        /// Override a parameter: `--set backlash=0.08mm`.
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Rewrite files in canonical form (`-` reads stdin, writes stdout).
    Fmt {
        files: Vec<String>,
        /// Exit 1 if a file would change, without writing.
        #[arg(long)]
        check: bool,
    },
    /// The compiled system: DOF map, elements, loads, matrices.
    Build {
        file: String,
        /// What to print: a summary, JSON, the element graph (Graphviz dot), or Matrix Market files.
        #[arg(long, value_enum, default_value = "summary")]
        emit: Emit,
        /// Directory for `--emit mtx` (M.mtx, C.mtx, G.mtx, K.mtx, dofs.csv).
        #[arg(long, default_value = ".")]
        out: String,
        /// Reference speed for the gyroscopic terms, e.g. `3000rpm`.
        #[arg(long, allow_hyphen_values = true)]
        speed: Option<String>,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Static deflection under the mean loads; mean force, flank and load share of every mesh.
    Static {
        file: String,
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Natural frequencies, damping ratios, whirl and mode descriptions.
    Modes {
        file: String,
        /// Reference speed, e.g. `8000rpm` (the model's when omitted).
        #[arg(long, allow_hyphen_values = true)]
        speed: Option<String>,
        /// Number of flexible modes (at least 1).
        #[arg(long)]
        count: Option<usize>,
        /// Undamped frequencies from the symmetric problem (no damping, no gyroscopy).
        #[arg(long)]
        undamped: bool,
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Frequencies tracked over speed; critical speeds for shaft and mesh orders.
    Campbell {
        file: String,
        #[arg(long, allow_hyphen_values = true)]
        from: String,
        #[arg(long, allow_hyphen_values = true)]
        to: String,
        /// Number of speeds, both ends included.
        #[arg(long, default_value_t = 51)]
        steps: usize,
        /// Number of tracked frequencies.
        #[arg(long, default_value_t = 12)]
        count: usize,
        /// Mesh-frequency harmonics counted as excitation orders (1 to 1000).
        #[arg(long, default_value_t = 3)]
        harmonics: usize,
        /// Write the Campbell diagram as SVG.
        #[arg(long)]
        plot: Option<String>,
        /// Write the tracked frequencies as CSV.
        #[arg(long)]
        csv: Option<String>,
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Time response: DTE and mesh force of every mesh, from the static equilibrium.
    Simulate {
        file: String,
        /// Reference speed, e.g. `3000rpm` (the model's when omitted).
        #[arg(long, allow_hyphen_values = true)]
        speed: Option<String>,
        #[arg(long, value_enum, default_value = "newmark")]
        integrator: IntegratorArg,
        /// Mesh cycles integrated (at least 1).
        #[arg(long, default_value_t = 200)]
        cycles: usize,
        /// Time steps per mesh cycle (at least 4).
        #[arg(long = "points-per-cycle", default_value_t = 100)]
        points_per_cycle: usize,
        /// Last cycles the statistics are taken over (1 to --cycles).
        #[arg(long, default_value_t = 50)]
        keep: usize,
        /// Cycles discarded before the kept ones (then --cycles is --discard + --keep), or
        /// `auto`: enough for the slowest lightly damped mode of the linearised system to
        /// decay to 1e-6 of its start, ln(1e6) / (zeta omega_n) seconds.
        #[arg(long, conflicts_with = "cycles", value_parser = discard_arg)]
        discard: Option<DiscardArg>,
        /// Start at rest instead of the static equilibrium.
        #[arg(long)]
        from_rest: bool,
        /// Relative tolerance of rk45 (at least 1e-12, less than 1).
        #[arg(long, default_value_t = 1e-6, value_parser = tolerance_arg)]
        tolerance: f64,
        /// Single-mesh models: time in units of 1/omega_n (omega_n = sqrt(k_m/m_e)) and DTE
        /// in units of the half backlash in the summary, CSV and plots (papers 001, 004).
        #[arg(long)]
        dimensionless: bool,
        /// Directory for CSV and SVG plots.
        #[arg(long)]
        out: Option<String>,
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Continuation sweep over the speed, the frequency ratio or a param: RMS/peak DTE
    /// per mesh, Poincare samples, motion class, jumps.
    Sweep {
        file: String,
        /// `speed`, `frequency_ratio` or the name of a `param` (the model's sweep block's when omitted).
        #[arg(long)]
        param: Option<String>,
        /// Start value with its unit, e.g. `500rpm`, `0.05mm`, `0.1`. The range is
        /// a set of values: `up` runs from its smaller end to its larger, `down` back;
        /// without `--direction`, a range written from high to low runs down.
        #[arg(long, allow_hyphen_values = true)]
        from: Option<String>,
        #[arg(long, allow_hyphen_values = true)]
        to: Option<String>,
        /// Number of values, both ends included.
        #[arg(long)]
        steps: Option<usize>,
        #[arg(long, value_enum)]
        direction: Option<DirectionArg>,
        /// Mesh cycles integrated per step.
        #[arg(long)]
        cycles: Option<usize>,
        /// Cycles discarded as transient per step (the rest are kept), or `auto`: enough
        /// for the slowest lightly damped mode of the linearised system to decay to 1e-6
        /// of its start, ln(1e6) / (zeta omega_n) seconds, over the whole sweep; --cycles
        /// then grows to keep the kept cycles (a quarter of --cycles, or the block's
        /// rms_cycles).
        #[arg(long, value_parser = discard_arg)]
        discard: Option<DiscardArg>,
        #[arg(long = "points-per-cycle")]
        points_per_cycle: Option<usize>,
        #[arg(long, value_enum)]
        integrator: Option<IntegratorArg>,
        /// Relative tolerance of rk45 (at least 1e-12, less than 1).
        #[arg(long, value_parser = tolerance_arg)]
        tolerance: Option<f64>,
        /// Start every step from the static equilibrium.
        #[arg(long)]
        no_continuation: bool,
        /// Dominant spectral lines per step and mesh in the JSON.
        #[arg(long)]
        spectrum: bool,
        /// Largest Lyapunov exponent per step (Benettin, twin trajectory), used in the
        /// motion class.
        #[arg(long)]
        lyapunov: bool,
        /// DTE divided by the half backlash of the only mesh; keys without unit
        /// (`rms_dte`, `poincare_dte`).
        #[arg(long)]
        dimensionless: bool,
        /// Parameter values (output units) whose time history, phase portrait, Poincare map
        /// and spectrum are plotted: `--detail 3000,3500`.
        #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
        detail: Vec<f64>,
        /// Directory for CSV (written step by step), JSON and SVG plots.
        #[arg(long)]
        out: Option<String>,
        /// Continue an interrupted sweep from the CSV in `--out`.
        #[arg(long)]
        resume: bool,
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Every `analysis` block of the file.
    Run {
        file: String,
        /// Directory with one subdirectory per analysis.
        #[arg(long)]
        out: Option<String>,
        #[arg(long)]
        json: bool,
        #[arg(long = "set", value_name = "NAME=VALUE")]
        set: Vec<String>,
    },
    /// Semantic difference of two models.
    Diff {
        old: String,
        new: String,
        #[arg(long)]
        json: bool,
    },
}

fn main() -> ExitCode {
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
            resume,
            json,
            set,
        } => {
            let a = gear::sweep::SweepArgs {
                param,
                from,
                to,
                steps,
                direction: direction.map(|d| match d {
                    DirectionArg::Up => gear::sweep::Direction::Up,
                    DirectionArg::Down => gear::sweep::Direction::Down,
                    DirectionArg::Both => gear::sweep::Direction::Both,
                }),
                cycles,
                discard: discard.map(|d| match d {
                    DiscardArg::Cycles(n) => gear::sweep::Discard::Cycles(n),
                    DiscardArg::Auto => gear::sweep::Discard::Auto,
                }),
                points_per_cycle,
                integrator: integrator.map(integrator_of),
                tolerance,
                no_continuation,
                spectrum,
                detail,
                lyapunov,
                dimensionless,
            };
            sweep_cmd(&file, &a, out.as_deref(), resume, json, &set)
        }
        Command::Run {
            file,
            out,
            json,
            set,
        } => run_all(&file, out.as_deref(), json, &set),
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
            out,
            json,
            set,
        } => {
            let cycles = match discard {
                Some(DiscardArg::Cycles(n)) => n.saturating_add(keep),
                _ => cycles,
            };
            if let Err(m) =
                gear::limits::check_time_options(cycles, points_per_cycle, Some(keep), tolerance)
            {
                return usage_error(&m);
            }
            let integrator = integrator_of(integrator);
            let opts = gear::simulate::SimulateOptions {
                integrator,
                cycles,
                points_per_cycle,
                keep_cycles: keep,
                from_rest,
                tolerance,
            };
            let out = out.as_deref();
            simulate(
                &file,
                speed.as_deref(),
                &opts,
                discard == Some(DiscardArg::Auto),
                dimensionless,
                out,
                json,
                &set,
            )
        }
        Command::Modes {
            file,
            speed,
            count,
            undamped,
            json,
            set,
        } => {
            if count == Some(0) {
                return usage_error("--count 0: give the number of modes, at least 1");
            }
            modes(&file, speed.as_deref(), count, undamped, json, &set)
        }
        Command::Campbell {
            file,
            from,
            to,
            steps,
            count,
            harmonics,
            plot,
            csv,
            json,
            set,
        } => campbell(
            &file,
            &from,
            &to,
            steps,
            count,
            harmonics,
            plot.as_deref(),
            csv.as_deref(),
            json,
            &set,
        ),
    }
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
    match gear::syntax::decode(bytes) {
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
    let opts = gear::Options { overrides };
    let mut worst = 0u8;
    for path in files {
        let (text, mut out) = if path == "-" {
            match read(path) {
                Ok(t) => {
                    let o = gear::check_source(&t, &opts);
                    (t, o)
                }
                Err(code) => {
                    worst = worst.max(code);
                    continue;
                }
            }
        } else {
            match gear::check_path(std::path::Path::new(path), &opts) {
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
                write_stdout(&format!("{}\n", gear::report::summary_json(&m)))
            } else if explain {
                write_stdout(&gear::report::summary(&m))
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
        let formatted = match gear::fmt::format_source(&text) {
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
        if let Err(e) = gear::post::write_atomic(std::path::Path::new(path), formatted.as_bytes()) {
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
            match gear::check_path(std::path::Path::new(path), &gear::Options::default()) {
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
    let d = gear::diff::diff(&models[0], &models[1]);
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
) -> Result<gear::assemble::System, ExitCode> {
    compiled_model(path, set, speed).map(|(_, s)| s)
}

/// [`compiled`] with the checked model beside the system.
fn compiled_model(
    path: &str,
    set: &[String],
    speed: Option<&str>,
) -> Result<(gear::Model, gear::assemble::System), ExitCode> {
    let overrides = parse_overrides(set)?;
    let speed = match speed {
        Some(s) => match gear::quantity_arg(s, gear::units::Dim::SPEED) {
            Ok(w) => Some(w),
            Err(e) => {
                eprintln!("error: --speed {e}");
                return Err(ExitCode::from(2));
            }
        },
        None => None,
    };
    let built = match gear::pipeline::build_path(
        std::path::Path::new(path),
        &gear::Options { overrides },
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

fn solver_error(path: &str, e: gear::solve::SolveError) -> ExitCode {
    match e {
        gear::solve::SolveError::Model(d) => {
            if let Ok(text) = std::fs::read_to_string(path) {
                emit(path, &text, &d, DiagFormat::Text);
            }
            ExitCode::from(1)
        }
        gear::solve::SolveError::Numerical(e) => {
            print_solver_error(&e);
            ExitCode::from(1)
        }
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
        Emit::Summary => print_out(&gear::report::system_summary(&sys)),
        Emit::Dot => print_out(&gear::report::element_graph_dot(&sys.graph)),
        Emit::Json => print_json(&gear::report::system_json(&sys)),
        Emit::Mtx => {
            let dir = std::path::Path::new(out);
            if let Err(e) = std::fs::create_dir_all(dir) {
                eprintln!("error: cannot create `{out}`: {e}");
                return ExitCode::from(2);
            }
            let g = sys.g_sparse();
            let files = [
                ("M.mtx", gear::assemble::matrix_market(&sys.sparse.m)),
                ("C.mtx", gear::assemble::matrix_market(&sys.sparse.c)),
                ("G.mtx", gear::assemble::matrix_market(&g)),
                ("K.mtx", gear::assemble::matrix_market(&sys.sparse.k)),
                ("dofs.csv", sys.dofs_csv()),
            ];
            for (name, text) in files {
                if let Err(e) = gear::post::write_atomic(&dir.join(name), text.as_bytes()) {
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
    let sys = match compiled(path, set, None) {
        Ok(s) => s,
        Err(c) => return c,
    };
    match gear::solve::static_::static_solve(&sys) {
        Ok(r) if json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => solver_error(path, e),
    }
}

fn modes(
    path: &str,
    speed: Option<&str>,
    count: Option<usize>,
    undamped: bool,
    json: bool,
    set: &[String],
) -> ExitCode {
    let speed = match speed.map(|s| gear::quantity_arg(s, gear::units::Dim::SPEED)) {
        Some(Err(e)) => {
            eprintln!("error: --speed {e}");
            return ExitCode::from(2);
        }
        Some(Ok(w)) => Some(w),
        None => None,
    };
    let (model, sys) = match compiled_model(path, set, None) {
        Ok(x) => x,
        Err(c) => return c,
    };
    // The command line over the file's `modes` analysis block.
    let args = gear::run::ModesArgs {
        speed,
        count,
        undamped,
    };
    let (speed, opts) =
        gear::run::modes_settings(gear::run::analysis_block(&model, "modes"), &args);
    let sys = match speed {
        Some(w) => sys.at_speed(w),
        None => sys,
    };
    match gear::solve::modes::modes(&sys, &opts) {
        Ok(r) if json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => solver_error(path, e),
    }
}

#[allow(clippy::too_many_arguments)]
fn campbell(
    path: &str,
    from: &str,
    to: &str,
    steps: usize,
    count: usize,
    harmonics: usize,
    plot: Option<&str>,
    csv: Option<&str>,
    json: bool,
    set: &[String],
) -> ExitCode {
    let rpm = |s: &str, what: &str| {
        gear::quantity_arg(s, gear::units::Dim::SPEED)
            .map(|w| w * 60.0 / (2.0 * std::f64::consts::PI))
            .map_err(|e| {
                eprintln!("error: --{what} {e}");
                ExitCode::from(2)
            })
    };
    let (from_rpm, to_rpm) = match (rpm(from, "from"), rpm(to, "to")) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(c), _) | (_, Err(c)) => return c,
    };
    if steps < 2 {
        eprintln!("error: --steps must be at least 2 (both ends are included)");
        return ExitCode::from(2);
    }
    if count == 0 {
        return usage_error("--count 0: give the number of tracked frequencies, at least 1");
    }
    if !(1..=gear::limits::MAX_HARMONICS).contains(&harmonics) {
        return usage_error(&format!(
            "--harmonics {harmonics}: give 1 to {} mesh-frequency harmonics",
            gear::limits::MAX_HARMONICS
        ));
    }
    let sys = match compiled(path, set, None) {
        Ok(s) => s,
        Err(c) => return c,
    };
    if let Err(m) = gear::limits::check_campbell(sys.n(), steps, count) {
        return usage_error(&m);
    }
    let opts = gear::solve::campbell::CampbellOptions {
        from_rpm,
        to_rpm,
        steps,
        count,
        harmonics,
        threads: 0,
    };
    let r = match gear::solve::campbell::campbell(&sys, &opts) {
        Ok(r) => r,
        Err(e) => return solver_error(path, e),
    };
    if let Some(p) = plot {
        match r.to_svg() {
            Ok(svg) => {
                if let Err(e) = gear::post::write_atomic(std::path::Path::new(p), svg.as_bytes()) {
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
    if let Some(p) = csv {
        if let Err(e) = gear::post::write_atomic(std::path::Path::new(p), r.to_csv().as_bytes()) {
            eprintln!("error: cannot write `{p}`: {e}");
            return ExitCode::from(2);
        }
    }
    if json {
        return print_json(&r.to_json());
    }
    print_out(&r.render())
}

#[allow(clippy::too_many_arguments)]
fn simulate(
    path: &str,
    speed: Option<&str>,
    opts: &gear::simulate::SimulateOptions,
    discard_auto: bool,
    dimensionless: bool,
    out: Option<&str>,
    json: bool,
    set: &[String],
) -> ExitCode {
    let sys = match compiled(path, set, speed) {
        Ok(s) => s,
        Err(c) => return c,
    };
    let dm = match gear::simulate::dynamic_model(&sys, sys.speed) {
        Ok(d) => d,
        Err(d) => {
            if let Ok(text) = std::fs::read_to_string(path) {
                emit(path, &text, &d, DiagFormat::Text);
            }
            return ExitCode::from(1);
        }
    };
    let scales = match dimensionless.then(|| gear::simulate::dimensionless_scales(&dm)) {
        Some(Err(d)) => {
            if let Ok(text) = std::fs::read_to_string(path) {
                emit(path, &text, &[d], DiagFormat::Text);
            }
            return ExitCode::from(1);
        }
        Some(Ok(s)) => Some(s),
        None => None,
    };
    // The slowest mode of the linearised system sets the discard of `--discard auto`
    // and the warning W1015 (one eigenproblem).
    let slowest = gear::simulate::slowest_mode(&sys);
    let mesh_frequency = dm.meshes.first().map_or(0.0, |m| m.mesh_frequency);
    let mut opts = opts.clone();
    if discard_auto && mesh_frequency > 0.0 {
        let at = format!(
            "at {} rpm",
            gear::render::number(dm.speed * 60.0 / (2.0 * std::f64::consts::PI))
        );
        match gear::simulate::auto_discard(
            slowest,
            mesh_frequency,
            opts.keep_cycles,
            opts.points_per_cycle,
            1,
            &at,
        ) {
            Ok(n) => opts.cycles = n + opts.keep_cycles,
            Err(e) => {
                print_solver_error(&e);
                return ExitCode::from(1);
            }
        }
    }
    let opts = &opts;
    let size = gear::limits::Integration {
        ndof: dm.system.ndof(),
        meshes: dm.meshes.len(),
        cycles: opts.cycles,
        points_per_cycle: opts.points_per_cycle,
        keep_cycles: opts.keep_cycles,
    };
    if let Err(m) = gear::limits::check_integration("the simulation", &size) {
        return usage_error(&m);
    }
    let mut r = match gear::simulate::simulate(&dm, None, opts) {
        Ok(r) => r,
        Err(e) => {
            print_solver_error(&e);
            return ExitCode::from(1);
        }
    };
    if mesh_frequency > 0.0 {
        let discarded = opts.cycles.saturating_sub(opts.keep_cycles);
        if let Some(w) = gear::simulate::unsettled_warning(slowest, mesh_frequency, discarded) {
            eprintln!("warning[{}]: {w}", gear::diagnostics::codes::UNSETTLED);
        }
    }
    if let Some(s) = &scales {
        r.make_dimensionless(s);
    }
    if let Some(dir) = out {
        if let Err(e) = gear::results::write_simulation(std::path::Path::new(dir), &r) {
            eprintln!("error: cannot write results to `{dir}`: {e}");
            return ExitCode::from(2);
        }
    }
    if json {
        return print_json(&serde_json::to_string_pretty(&r).unwrap_or_default());
    }
    print_out(&r.render())
}

/// `--discard`: a count of cycles or `auto`.
#[derive(Debug, Clone, Copy, PartialEq)]
enum DiscardArg {
    Cycles(usize),
    Auto,
}

fn discard_arg(s: &str) -> Result<DiscardArg, String> {
    match s.trim() {
        "auto" => Ok(DiscardArg::Auto),
        t => t
            .parse()
            .map(DiscardArg::Cycles)
            .map_err(|_| format!("give a number of mesh cycles or `auto`, found `{s}`")),
    }
}

/// A usage error: the message, exit 2.
fn usage_error(message: &str) -> ExitCode {
    eprintln!("error: {message}");
    ExitCode::from(2)
}

/// `--tolerance`: a number in `gear::simulate::TOLERANCE_RANGE` (a usage error otherwise).
fn tolerance_arg(s: &str) -> Result<f64, String> {
    let (lo, hi) = gear::simulate::TOLERANCE_RANGE;
    match s.trim().parse::<f64>() {
        Ok(t) if t >= lo && t < hi => Ok(t),
        _ => Err(format!(
            "the rk45 tolerance must be a number at least {lo:e} and less than {hi}, found `{s}` (below {lo:e} the error estimate is round-off and the steps shrink without end)"
        )),
    }
}

/// Prints a solver error as the diagnostics are printed: `error[CODE]: message`.
fn print_solver_error(e: &gear::solve::SolverError) {
    eprintln!("error[{}]: {}", e.code, e.message);
}

fn integrator_of(i: IntegratorArg) -> gear::simulate::Integrator {
    match i {
        IntegratorArg::Newmark => gear::simulate::Integrator::Newmark,
        IntegratorArg::Rk4 => gear::simulate::Integrator::Rk4,
        IntegratorArg::Rk45 => gear::simulate::Integrator::Rk45,
    }
}

/// The model compiled once from its file with the `--set` overrides, for the analyses
/// that compile it again in memory (a param sweep); its diagnostics printed when it
/// fails, its warnings also when `warnings`.
fn compiled_once(
    path: &str,
    set: &[String],
    warnings: bool,
) -> Result<gear::pipeline::Compiled, ExitCode> {
    let opts = gear::Options {
        overrides: parse_overrides(set)?,
    };
    match gear::pipeline::Compiled::from_path(std::path::Path::new(path), &opts) {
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
    a: &gear::sweep::SweepArgs,
    out: Option<&str>,
    resume: bool,
    json: bool,
    set: &[String],
) -> ExitCode {
    let compiled = match compiled_once(path, set, false) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let block = gear::run::analysis_block(&compiled.model, "sweep");
    let spec = match gear::sweep::sweep_spec(&compiled, a, block) {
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
    match gear::results::sweep_to(
        &compiled,
        &spec,
        out.map(std::path::Path::new),
        resume,
        &bar,
    ) {
        Ok(r) if json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => sweep_error(path, e, out.is_some()),
    }
}

/// The message and exit code of a sweep error (`files`: the sweep writes into --out).
fn sweep_error(path: &str, e: gear::sweep::SweepError, files: bool) -> ExitCode {
    use gear::sweep::SweepError;
    match e {
        SweepError::Model(text, d) => {
            emit(path, &text, &d, DiagFormat::Text);
            ExitCode::from(1)
        }
        SweepError::Io(e) => {
            eprintln!("error: cannot read `{path}`: {e}");
            ExitCode::from(2)
        }
        SweepError::Step(m) => {
            eprintln!("error: {m}");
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

impl gear::results::Progress for Bar {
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
    let mut worst = 0u8;
    // Set when stdout fails: nothing more is printed (the analyses still write --out).
    let mut stdout_error = None;
    let mut print = |a: &gear::run::Analysis| match &a.result {
        Ok((text, _)) => {
            if !json && stdout_error.is_none() {
                let report = format!("== analysis {} ({}) ==\n{text}\n", a.name, a.kind);
                stdout_error = write_stdout(&report).err();
            }
        }
        Err(e) => {
            eprintln!("error: analysis `{}` ({}): {e}", a.name, a.kind);
            worst = 1;
        }
    };
    let bar = Bar::new();
    let all = gear::run::run_analyses(&compiled, out.map(std::path::Path::new), &bar, &mut print);
    match all {
        Ok(all) => {
            if let Some(c) = stdout_error {
                return ExitCode::from(worst.max(c));
            }
            if json {
                if let Err(c) = write_stdout(&format!("{}\n", gear::run::analyses_json(&all))) {
                    return ExitCode::from(worst.max(c));
                }
            }
            ExitCode::from(worst)
        }
        Err(gear::run::RunError::NoAnalysis) => {
            eprintln!("error: `{path}` has no `analysis` block");
            ExitCode::from(2)
        }
        Err(gear::run::RunError::Sweep(e)) => sweep_error(path, e, out.is_some()),
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
