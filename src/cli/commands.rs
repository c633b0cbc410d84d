//! One function per command: its flags into the analyses' settings, laid over the
//! model's first block of the command's kind, the library call, the output.

use super::output::{
    analysis_error, compile, emit, map_error, parse_overrides, png_figures, print_diagnostics,
    print_json, print_out, read, speed_arg, sweep_error, usage_error, write_stdout, Bar, Warnings,
};
use super::{
    BuildArgs, CampbellArgs, CheckArgs, ContinueArgs, DiagFormat, DiffArgs, Emit, FigureFormat,
    FitArgs, MapArgs, MergeArgs, ModesArgs, ResponseArgs, RunArgs, SimulateArgs, SnapshotArgs,
    StaticArgs, SweepArgs,
};
use crate::analysis::Analysis;
use crate::diagnostics::{IntoDiagnostics, Severity};
use crate::lower::analysis::first_of;
use std::path::Path;
use std::process::ExitCode;

/// `gear check`: every file's diagnostics; `--explain` prints the derived values.
pub(super) fn cmd_check(a: CheckArgs) -> ExitCode {
    if a.files.is_empty() {
        eprintln!("error: `gear check` needs at least one file");
        return ExitCode::from(2);
    }
    let overrides = match parse_overrides(&a.set) {
        Ok(o) => o,
        Err(c) => return c,
    };
    let opts = crate::Options { overrides };
    let mut worst = 0u8;
    for path in &a.files {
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
            match crate::check_path(Path::new(path), &opts) {
                Ok(r) => r,
                Err(e) => {
                    eprintln!("error: cannot read `{path}`: {e}");
                    worst = 2;
                    continue;
                }
            }
        };
        if a.deny.is_some() {
            for d in &mut out.diagnostics {
                d.severity = Severity::Error;
            }
        }
        emit(path, &text, &out.diagnostics, a.format);
        let errors = out.diagnostics.iter().filter(|d| d.is_error()).count();
        let warnings = out.diagnostics.len() - errors;
        if errors > 0 {
            worst = worst.max(1);
            if a.format == DiagFormat::Text {
                eprintln!(
                    "{path}: {errors} error{}, {warnings} warning{}",
                    plural(errors),
                    plural(warnings)
                );
            }
        } else if let Some(m) = out.model {
            let many = a.files.len() > 1;
            if let Err(c) = write_stdout(&check_report(&m, &a, path, warnings, many)) {
                return ExitCode::from(worst.max(c));
            }
        }
    }
    ExitCode::from(worst)
}

/// What `gear check` prints on stdout for a model without errors: the explanation with
/// `--explain`, `PATH: ok` when several files are checked, else nothing.
fn check_report(
    m: &crate::Model,
    a: &CheckArgs,
    path: &str,
    warnings: usize,
    many: bool,
) -> String {
    if a.explain && a.format == DiagFormat::Json {
        format!("{}\n", crate::report::explain_json(m))
    } else if a.explain {
        crate::report::explain(m)
    } else if a.format == DiagFormat::Text && many {
        let noted = if warnings > 0 {
            format!(" ({warnings} warning{})", plural(warnings))
        } else {
            String::new()
        };
        format!("{path}: ok{noted}\n")
    } else {
        String::new()
    }
}

fn plural(n: usize) -> &'static str {
    if n == 1 {
        ""
    } else {
        "s"
    }
}

/// `gear fmt`: every file in canonical form, in place (atomically), or `--check`.
pub(super) fn cmd_fmt(files: &[String], check_only: bool) -> ExitCode {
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
        if let Err(e) = crate::post::write_atomic(Path::new(path), formatted.as_bytes()) {
            eprintln!("error: cannot write `{path}`: {e}");
            worst = 2;
        }
    }
    ExitCode::from(worst)
}

/// `gear diff`: the semantic difference of two valid models (exit 1 when they differ).
pub(super) fn cmd_diff(a: DiffArgs) -> ExitCode {
    let mut models = Vec::new();
    for path in [&a.old, &a.new] {
        let (text, out) = match crate::check_path(Path::new(path), &crate::Options::default()) {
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
    let text = if a.json {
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

/// `gear lsp`: the language server on stdin and stdout.
pub(super) fn cmd_lsp() -> ExitCode {
    match crate::lsp::run_stdio() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

/// `gear build`: the compiled system (at `--speed` when given) as a summary, JSON, dot
/// or Matrix Market files.
pub(super) fn cmd_build(a: BuildArgs) -> ExitCode {
    let speed = match speed_arg(a.speed.as_deref(), "speed") {
        Ok(s) => s,
        Err(c) => return c,
    };
    let compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let sys = match speed {
        None => compiled.system,
        // The gyroscopic terms at another reference speed: the same graph assembled again.
        Some(w) => match crate::assemble::assemble(&compiled.system.graph, Some(w)) {
            Ok(s) => s,
            Err(d) => {
                emit(&a.file, &compiled.text, &d, DiagFormat::Text);
                return ExitCode::from(1);
            }
        },
    };
    match a.emit {
        Emit::Summary => print_out(&crate::report::system_summary(&sys)),
        Emit::Dot => print_out(&crate::report::element_graph_dot(&sys.graph)),
        Emit::Json => print_json(&crate::report::system_json(&sys)),
        Emit::Mtx => write_matrix_market(&sys, &a.out),
    }
}

/// `gear build --emit mtx`: M, C, G, K and the DOF map into `out`.
fn write_matrix_market(sys: &crate::assemble::System, out: &str) -> ExitCode {
    let dir = Path::new(out);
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

/// `gear static`: the file's static block (the command has no settings of its own).
pub(super) fn cmd_static(a: StaticArgs) -> ExitCode {
    let compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let block = match first_of(&compiled.model, "static") {
        Some(Analysis::Static(s)) => s,
        _ => Default::default(),
    };
    match crate::run::static_analysis(&compiled.system, &block) {
        Ok(r) if a.json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => analysis_error(&a.file, e),
    }
}

/// `gear modes`: the flags over the file's `modes` block; `--out` writes the shapes.
pub(super) fn cmd_modes(a: ModesArgs) -> ExitCode {
    if a.count == Some(0) {
        return usage_error("--count 0: give the number of modes, at least 1");
    }
    let speed = match speed_arg(a.speed.as_deref(), "speed") {
        Ok(s) => s,
        Err(c) => return c,
    };
    let flags = crate::analysis::ModesSettings {
        speed,
        count: a.count,
        undamped: a.undamped,
        shapes: a.shapes,
    };
    let compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let block = match first_of(&compiled.model, "modes") {
        Some(Analysis::Modes(s)) => s,
        _ => Default::default(),
    };
    let sys = &compiled.system;
    let r = crate::run::modes_analysis(sys, &flags.over(&block));
    if let (Some(dir), Ok(r)) = (&a.out, &r) {
        if let Err(e) = crate::run::write_modes(Path::new(dir), sys, r) {
            eprintln!("error: cannot write results to `{dir}`: {e}");
            return ExitCode::from(2);
        }
    }
    match r {
        Ok(r) if a.json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => analysis_error(&a.file, e),
    }
}

/// `gear campbell`: the flags over the file's `campbell` block; the diagram and CSV.
pub(super) fn cmd_campbell(a: CampbellArgs) -> ExitCode {
    let (from, to) = match (
        speed_arg(Some(&a.from), "from"),
        speed_arg(Some(&a.to), "to"),
    ) {
        (Ok(f), Ok(t)) => (f, t),
        (Err(c), _) | (_, Err(c)) => return c,
    };
    let flags = crate::analysis::CampbellSettings {
        from,
        to,
        steps: a.steps,
        count: a.count,
        harmonics: a.harmonics,
    };
    // The ranges of the flags are usage errors before the model is read.
    if let Err(m) = flags.resolve(0.0) {
        return usage_error(&m);
    }
    let compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let block = match first_of(&compiled.model, "campbell") {
        Some(Analysis::Campbell(s)) => s,
        _ => Default::default(),
    };
    let mut r = match crate::run::campbell_analysis(&compiled.system, &flags.over(&block)) {
        Ok(r) => r,
        Err(e) => return analysis_error(&a.file, e),
    };
    // The text and the plot show speeds in the unit the range was written in.
    r.speed_unit = crate::solve::campbell::SpeedUnit::of_text(&a.from);
    if let Some(p) = &a.plot {
        let png = a.format == Some(FigureFormat::Png) || p.ends_with(".png");
        let figure = r.to_svg().and_then(|svg| {
            if png {
                crate::plot::svg_to_png(&svg)
            } else {
                Ok(svg.into_bytes())
            }
        });
        match figure {
            Ok(bytes) => {
                if let Err(e) = crate::post::write_atomic(Path::new(p), &bytes) {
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
    if let Some(p) = &a.csv {
        if let Err(e) = crate::post::write_atomic(Path::new(p), r.to_csv().as_bytes()) {
            eprintln!("error: cannot write `{p}`: {e}");
            return ExitCode::from(2);
        }
    }
    if a.json {
        return print_json(&r.to_json());
    }
    print_out(&r.render())
}

/// `gear simulate`: the flags over the file's `simulate` block; `--out` writes the
/// time history and figures.
pub(super) fn cmd_simulate(a: SimulateArgs) -> ExitCode {
    let speed = match speed_arg(a.speed.as_deref(), "speed") {
        Ok(s) => s,
        Err(c) => return c,
    };
    let flags = crate::analysis::SimulateSettings {
        speed,
        integrator: a.integrator,
        cycles: a.cycles,
        keep: a.keep,
        discard: a.discard,
        points_per_cycle: a.points_per_cycle,
        tolerance: a.tolerance,
        from_rest: a.from_rest,
        dimensionless: a.dimensionless,
        probes: a
            .probe
            .iter()
            .map(|p| crate::analysis::ProbeName::flag(p))
            .collect(),
        floquet: a.floquet,
    };
    let mut compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    a.reduction.apply(&mut compiled);
    let block = match first_of(&compiled.model, "simulate") {
        Some(Analysis::Simulate(s)) => s,
        _ => Default::default(),
    };
    let settings = flags.over(&block);
    let (r, warnings) = match crate::run::simulate_analysis(&compiled.system, &settings) {
        Ok(x) => x,
        Err(e) => return analysis_error(&a.file, e),
    };
    print_diagnostics(&a.file, &warnings);
    if let Some(e) = &r.reduction {
        eprintln!("{}", e.render());
    }
    if let Some(dir) = &a.out {
        if let Err(e) = crate::results::write_simulation(Path::new(dir), &r) {
            eprintln!("error: cannot write results to `{dir}`: {e}");
            return ExitCode::from(2);
        }
    }
    let code = if a.json {
        print_json(&serde_json::to_string_pretty(&r).unwrap_or_default())
    } else {
        print_out(&r.render())
    };
    png_figures(code, a.out.as_deref(), a.format)
}

/// `gear response`: the flags over the file's `response` block.
pub(super) fn cmd_response(a: ResponseArgs) -> ExitCode {
    let speeds = (
        speed_arg(a.speed.as_deref(), "speed"),
        speed_arg(a.from.as_deref(), "from"),
        speed_arg(a.to.as_deref(), "to"),
    );
    let (speed, from, to) = match speeds {
        (Ok(s), Ok(f), Ok(t)) => (s, f, t),
        (Err(c), _, _) | (_, Err(c), _) | (_, _, Err(c)) => return c,
    };
    let flags = crate::analysis::ResponseSettings {
        speed,
        from,
        to,
        steps: a.steps,
        harmonics: a.harmonics,
        probes: a
            .probe
            .iter()
            .map(|p| crate::analysis::ProbeName::flag(p))
            .collect(),
    };
    let compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let block = match first_of(&compiled.model, "response") {
        Some(Analysis::Response(s)) => s,
        _ => Default::default(),
    };
    let bar = Bar::new();
    let dir = a.out.as_deref().map(Path::new);
    match crate::run::response_analysis(&compiled.system, &flags.over(&block), dir, &bar) {
        Ok(o) if a.json => print_json(&o.json),
        Ok(o) => print_out(&o.text),
        Err(e) => analysis_error(&a.file, e),
    }
}

/// `gear sweep`: the flags over the file's `sweep` block, `--from` and `--to` read in
/// the unit of what is swept; the steps written into `--out` as they finish.
pub(super) fn cmd_sweep(a: SweepArgs) -> ExitCode {
    let mut compiled = match compile(&a.file, &a.set, Warnings::Quiet) {
        Ok(c) => c,
        Err(c) => return c,
    };
    a.sweep.reduction.apply(&mut compiled);
    let block = match first_of(&compiled.model, "sweep") {
        Some(Analysis::Sweep(s)) => Some(s),
        _ => None,
    };
    let mut flags = a.sweep.settings(a.param.as_deref());
    flags.floquet = a.floquet;
    let range = a.sweep.range();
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
    let mut spec = match crate::sweep::sweep_spec(&flags, block.as_ref()) {
        Ok(s) => s,
        Err(e) => return sweep_error(&a.file, e, false),
    };
    let unit = crate::sweep::axis_unit(&compiled, &spec.param);
    // The values in the unit `--from` was written in (`0.05mm`), as the user chose; the
    // `--detail` values are read in the same unit.
    let shown = range[0]
        .as_deref()
        .and_then(|t| crate::sweep::ShownUnit::of_text(t, &unit, dim));
    if let Some(u) = &shown {
        for x in &mut spec.detail {
            *x /= u.per_value;
        }
    }
    let shown_scale = shown.as_ref().map(|u| (u.per_value, u.symbol.as_str()));
    for w in spec.detail_warnings(shown_scale, &unit) {
        eprintln!("warning: {w}");
    }
    let out = a.out.as_deref();
    if a.resume && out.is_none() {
        eprintln!("error: --resume continues the sweep in --out DIR; give --out");
        return ExitCode::from(2);
    }
    if let Some(e) = crate::sweep::reduction_estimate(&compiled.system) {
        eprintln!("{}", e.render());
    }
    let shard = match a.shard.as_deref().map(crate::sweep::Shard::parse) {
        None => None,
        Some(Ok(s)) => Some(s),
        Some(Err(e)) => return usage_error(&format!("--shard: {e}")),
    };
    if shard.is_some() && out.is_none() {
        return usage_error("--shard writes its slice into --out DIR for `gear merge`; give --out");
    }
    let bar = Bar::new();
    let result = crate::results::SweepRun {
        model: &compiled,
        spec: &spec,
        out: out.map(Path::new),
        resume: a.resume,
        shard,
        shown,
        progress: &bar,
    }
    .run();
    if let (Ok(r), Some(shard)) = (&result, shard) {
        let steps: usize = r.runs.iter().map(|run| run.steps.len()).sum();
        eprintln!(
            "shard {shard}: {steps} step(s) of the sweep; merge every shard's folder with `gear merge OUT DIR...`"
        );
    }
    let code = match result {
        Ok(r) if a.json => print_json(&r.to_json()),
        Ok(r) => print_out(&r.render()),
        Err(e) => sweep_error(&a.file, e, out.is_some()),
    };
    png_figures(code, out, a.format)
}

/// `gear snapshot`: the snapshot on stdout, or its check against (and update of) SNAP.
pub(super) fn cmd_snapshot(a: SnapshotArgs) -> ExitCode {
    let compiled = match compile(&a.file, &a.set, Warnings::Quiet) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let fresh = compiled.snapshot();
    let Some(snap) = a.check.as_deref() else {
        return print_out(&fresh);
    };
    let stored = match std::fs::read_to_string(snap) {
        Ok(t) => Some(t),
        Err(e) if a.update && e.kind() == std::io::ErrorKind::NotFound => None,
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
    if a.update && !unchanged {
        if let Err(e) = crate::post::write_atomic(Path::new(snap), fresh.as_bytes()) {
            return usage_error(&format!("cannot write `{snap}`: {e}"));
        }
        return ExitCode::SUCCESS;
    }
    ExitCode::from(if unchanged { 0 } else { 1 })
}

/// `gear map`: the flags over the file's `map` block; the rows run (a shard of them),
/// or the Slurm script written.
pub(super) fn cmd_map(a: MapArgs) -> ExitCode {
    let mut compiled = match compile(&a.file, &a.set, Warnings::Quiet) {
        Ok(c) => c,
        Err(c) => return c,
    };
    a.sweep.reduction.apply(&mut compiled);
    let flags = crate::analysis::MapSettings {
        sweep: a.sweep.settings(a.param.as_deref()),
        over: a.over.clone(),
        over_steps: a.over_steps,
        ..Default::default()
    };
    let [from, to] = a.sweep.range();
    let text = crate::map::RangeText {
        from,
        to,
        over_from: a.over_from.clone(),
        over_to: a.over_to.clone(),
    };
    let spec = match crate::map::command_spec(&compiled, flags, &text) {
        Ok(s) => s,
        Err(e) => return sweep_error(&a.file, e, false),
    };
    let out = a.out.as_deref().map(Path::new);
    match (out, &a.slurm_script) {
        (None, _) if a.resume || a.slurm_script.is_some() => {
            usage_error("--resume and --slurm-script need the map's folder: give --out")
        }
        (Some(out), Some(script)) => {
            let args: Vec<String> = std::env::args().skip(2).collect();
            crate::map::write_slurm_script(
                Path::new(script),
                out,
                &crate::map::shard_args(&args),
                a.shards,
                (a.partition.clone(), a.time.clone()),
            )
            .map_or_else(|e| usage_error(&e), |m| print_out(&m))
        }
        _ => map_run(&a, &compiled, &spec, out),
    }
}

/// The rows of a map (the `--shard` given), into `out` when given.
fn map_run(
    a: &MapArgs,
    compiled: &crate::pipeline::Compiled,
    spec: &crate::map::MapSpec,
    out: Option<&Path>,
) -> ExitCode {
    let shard = match a.shard.as_deref().map(crate::map::Shard::parse) {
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
        resume: out.is_some() && a.resume,
        progress: &bar,
    };
    match crate::map::run_map(&run) {
        Ok(f) if a.json => print_out(&f.json),
        Ok(f) => print_out(&f.text),
        Err(e) => map_error(&a.file, e),
    }
}

/// `gear merge`: the shards of one map merged into OUT.
pub(super) fn cmd_merge(a: MergeArgs) -> ExitCode {
    let dirs: Vec<std::path::PathBuf> = a.dirs.iter().map(Into::into).collect();
    if dirs.first().is_some_and(|d| crate::map::is_sweep_folder(d)) {
        return match crate::map::merge_sweep(Path::new(&a.out), &dirs) {
            Ok(r) if a.json => print_json(&r.to_json()),
            Ok(r) => print_out(&r.render()),
            Err(e) => map_error(&a.out, e),
        };
    }
    match crate::map::merge(Path::new(&a.out), &dirs) {
        Ok(f) if a.json => print_out(&f.json),
        Ok(f) => print_out(&f.text),
        Err(e) => map_error(&a.out, e),
    }
}

/// `gear run`: every analysis block in order, each report as its single command prints
/// it; `--out` gets one subdirectory per analysis.
pub(super) fn cmd_run(a: RunArgs) -> ExitCode {
    let compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let path = a.file.as_str();
    let analyses = crate::lower::analysis::analyses(&compiled.model);
    let mut worst = 0u8;
    // Set when stdout fails: nothing more is printed (the analyses still write --out).
    let mut stdout_error = None;
    // An analysis's report on stdout, its diagnostics (warnings, or why it failed) on
    // stderr exactly as the single command prints them.
    let mut print = |f: &crate::run::Finished| match &f.result {
        Ok(o) => {
            print_diagnostics(path, &o.warnings);
            if !a.json && stdout_error.is_none() {
                let report = format!("== analysis {} ({}) ==\n{}\n", f.name, f.kind, o.text);
                stdout_error = write_stdout(&report).err();
            }
        }
        Err(e) => {
            eprintln!("== analysis {} ({}) failed ==", f.name, f.kind);
            print_diagnostics(path, &e.diagnostics());
            worst = worst.max(e.exit_code());
        }
    };
    let bar = Bar::new();
    let out = a.out.as_deref();
    let all = crate::run::run_analyses(&compiled, &analyses, out.map(Path::new), &bar, &mut print);
    let code = match all {
        Ok(all) => match stdout_error {
            Some(c) => ExitCode::from(worst.max(c)),
            None if a.json => {
                match write_stdout(&format!("{}\n", crate::run::analyses_json(&all))) {
                    Ok(()) => ExitCode::from(worst),
                    Err(c) => ExitCode::from(worst.max(c)),
                }
            }
            None => ExitCode::from(worst),
        },
        Err(crate::run::RunError::NoAnalysis) => {
            eprintln!("error: `{path}` has no `analysis` block");
            ExitCode::from(2)
        }
        Err(crate::run::RunError::Sweep(e)) => sweep_error(path, e, out.is_some()),
        Err(e) => analysis_error(path, e),
    };
    png_figures(code, out, a.format)
}

/// `gear continue`: the branch, with a progress bar of the points.
pub(super) fn cmd_continue(a: ContinueArgs) -> ExitCode {
    let mut compiled = match compile(&a.file, &a.set, Warnings::Quiet) {
        Ok(c) => c,
        Err(c) => return c,
    };
    a.reduction.apply(&mut compiled);
    let args = crate::continuation::command::ContinueArgs {
        param: a.param,
        from: a.from,
        to: a.to,
        start: a.start,
        period: a.period,
        max_points: a.max_points,
        integrator: a.integrator,
        points_per_cycle: a.points_per_cycle,
        dimensionless: a.dimensionless,
        out: a.out.map(Into::into),
        overlay: a.overlay.map(Into::into),
        json: a.json,
        probes: a.probe,
        switch: a.switch,
        switch_depth: a.switch_depth,
    };
    let bar = Bar::new();
    let progress = bar.counter();
    let r = crate::continuation::command::run_continue(&compiled, &args, &progress);
    bar.bar().finish_and_clear();
    match r {
        Ok(text) if args.json => print_json(&text),
        Ok(text) => print_out(&text),
        Err(e) => {
            let code = e.exit_code();
            print_diagnostics(&a.file, &e.into_diagnostics());
            ExitCode::from(code)
        }
    }
}

/// `gear fit`: the model's `fit` block fitted (`fit::run_fit`); its refusals are model
/// diagnostics (exit 1), an unwritable `--write` an I/O error (exit 2).
pub(super) fn cmd_fit(a: FitArgs) -> ExitCode {
    let compiled = match compile(&a.file, &a.set, Warnings::Print) {
        Ok(c) => c,
        Err(c) => return c,
    };
    let args = crate::fit::FitArgs {
        block: a.block,
        json: a.json,
        write: a.write.map(Into::into),
    };
    let bar = Bar::new();
    let progress = bar.counter();
    let r = crate::fit::run_fit(&compiled, &args, &progress);
    bar.bar().finish_and_clear();
    match r {
        Ok(text) if args.json => print_json(&text),
        Ok(text) => print_out(&text),
        Err(crate::fit::FitError::Model(d)) => {
            emit(&a.file, &compiled.text, &d, DiagFormat::Text);
            ExitCode::from(1)
        }
        Err(crate::fit::FitError::Io(e)) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
