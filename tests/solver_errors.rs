//! Solver failures end in an error with a code (`docs/errors/E10xx.md`) that names the item,
//! setting or speed; overflow and endless adaptive runs are errors, not results; every
//! analysis block of every shipped model runs.

use gear::diagnostics::codes;
use gear::simulate::{simulate, DynamicModel, Integrator, SimulateOptions};
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The model at `rel` with `--set` overrides, checked, assembled and made dynamic.
fn dynamic(rel: &str, set: &[(&str, &str)], speed: Option<f64>) -> DynamicModel {
    let opts = gear::Options {
        overrides: set
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect(),
    };
    let built = gear::pipeline::build_path(&root().join(rel), &opts, speed).unwrap();
    assert!(!built.has_errors(), "{rel}: {:?}", built.diagnostics);
    let sys = built.system.unwrap();
    let w = speed.unwrap_or(sys.speed);
    gear::simulate::dynamic_model(&sys, w).unwrap()
}

fn short(integrator: Integrator, cycles: usize, tolerance: f64) -> SimulateOptions {
    SimulateOptions {
        integrator,
        cycles,
        keep_cycles: 1,
        tolerance,
        ..SimulateOptions::default()
    }
}

/// `--set pte=1e290m`: the response overflows (RMS `inf` was reported with exit 0); now
/// a divergence naming the mesh.
#[test]
fn overflowing_response_is_a_divergence() {
    let dm = dynamic("models/spiral_bevel_pte.gear", &[("pte", "1e290m")], None);
    let e = simulate(&dm, None, &short(Integrator::Newmark, 5, 1e-6)).unwrap_err();
    assert_eq!(e.code, codes::DIVERGED, "{e}");
    assert!(e.message.contains("`bevel_mesh`"), "{e}");
}

/// `--speed 1e-300rpm`: the mesh period (2.4e300 s) is no time span to integrate (it
/// printed a 300-digit step from a singular Newmark matrix).
#[test]
fn speed_far_too_low_is_a_time_span_error() {
    let w = 1e-300 * 2.0 * std::f64::consts::PI / 60.0;
    let dm = dynamic("models/helical_pair.gear", &[], Some(w));
    let e = simulate(&dm, None, &short(Integrator::Newmark, 2, 1e-6)).unwrap_err();
    assert_eq!(e.code, codes::TIME_SPAN, "{e}");
    assert!(
        e.message.contains("1e-300 rpm") && e.message.contains("`m`"),
        "{e}"
    );
}

/// `--set k_r=1e21N/m` with rk45 ran for hours (a step budget of 1e8); now the budget
/// of 100000 steps per cycle, or the smallest step, ends it.
#[test]
fn stiff_rk45_run_ends_in_its_step_budget() {
    let dm = dynamic("models/helical_pair.gear", &[("k_r", "1e21N/m")], None);
    let e = simulate(&dm, None, &short(Integrator::Rk45, 1, 1e-6)).unwrap_err();
    assert!(
        e.code == codes::STEP_BUDGET || e.code == codes::STEP_TOO_SMALL,
        "{e}"
    );
    assert!(e.message.contains("rk45 at 3000 rpm"), "{e}");
}

/// A tolerance of 1e-20 (below round-off) never meets its error estimate: refused.
#[test]
fn tolerance_below_round_off_is_refused() {
    let dm = dynamic("models/helical_pair.gear", &[], None);
    let e = simulate(&dm, None, &short(Integrator::Rk45, 5, 1e-20)).unwrap_err();
    assert_eq!(e.code, codes::INTEGRATOR_SETUP, "{e}");
    assert!(e.message.contains("1e-20"), "{e}");
}

/// `tolerance = 1e-20` in a sweep block is a diagnostic of the file (E0401).
#[test]
fn tolerance_in_a_block_has_a_range() {
    let text = std::fs::read_to_string(root().join("models/helical_pair.gear"))
        .unwrap()
        .replace("type = sweep", "type = sweep\n  tolerance = 1e-20");
    let out = gear::check_source(&text, &gear::Options::default());
    assert!(
        out.diagnostics
            .iter()
            .any(|d| d.code == codes::OUT_OF_RANGE && d.message.contains("tolerance")),
        "{:?}",
        out.diagnostics
    );
}

/// `gear modes ... --set k0=1e308N/m` printed "error: eigensolver: NoConvergence".
#[test]
fn eigensolver_failure_names_the_stiffest_mesh() {
    let opts = gear::Options {
        overrides: vec![("k0".into(), "1e308N/m".into())],
    };
    let built =
        gear::pipeline::build_path(&root().join("models/spiral_bevel_hte.gear"), &opts, None)
            .unwrap();
    assert!(built
        .diagnostics
        .iter()
        .any(|d| d.code == codes::IMPLAUSIBLE_MAGNITUDE));
    let sys = built.system.unwrap();
    match gear::solve::modes::modes(&sys, &Default::default()) {
        Err(gear::solve::SolveError::Numerical(e)) => {
            assert_eq!(e.code, codes::EIGEN_NO_CONVERGENCE, "{e}");
            assert!(e.message.contains("mesh `bevel_mesh`"), "{e}");
        }
        other => panic!("expected E1005, got {:?}", other.map(|_| ())),
    }
}

/// A density of 7.85e303 kg/m^3 overflows the element matrices: the error names the node
/// (it was "invalid the velocity matrix: an entry is not finite").
#[test]
fn overflowing_density_names_the_node() {
    let text = std::fs::read_to_string(root().join("models/kahraman_spur.gear"))
        .unwrap()
        .replace("rho = 7850 kg/m^3", "rho = 7.85e303 kg/m^3");
    let out = gear::check_source(&text, &gear::Options::default());
    assert!(out
        .diagnostics
        .iter()
        .any(|d| d.code == codes::IMPLAUSIBLE_MAGNITUDE && d.message.contains("rho")));
    let model = out.model.unwrap();
    let graph = gear::lower::lower(&model).unwrap();
    let sys = gear::assemble::assemble(&graph, None).unwrap();
    let Err(d) = gear::simulate::dynamic_model(&sys, sys.speed) else {
        panic!("the overflowing density built a dynamic system");
    };
    assert_eq!(d[0].code, codes::NOT_FINITE_MATRIX, "{:?}", d);
    assert!(d[0].message.contains("at node `"), "{}", d[0].message);
    assert!(d[0].primary_span().is_some());
}

/// Every `analysis` block of every shipped model runs (`gear run`), cut short: sweeps of
/// 2 steps and campbell diagrams of 2 speeds, 4 cycles with 2 discarded. The spiral bevel
/// models' `static` blocks failed (E1003) before their output torque was balanced
/// through the force arms.
#[test]
fn every_analysis_of_every_shipped_model_runs() {
    let mut failures = Vec::new();
    let mut models: Vec<_> = std::fs::read_dir(root().join("models"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "gear"))
        .collect();
    models.sort();
    for path in models {
        let mut compiled = gear::pipeline::Compiled::from_path(&path, &gear::Options::default())
            .unwrap()
            .unwrap_or_else(|f| panic!("{}: {:?}", path.display(), f.diagnostics));
        let model = &mut compiled.model;
        if model.items_of("analysis").next().is_none() {
            continue;
        }
        for item in model.items.values_mut().filter(|i| i.kind == "analysis") {
            let span = item.span;
            for (k, v) in [("steps", 2), ("cycles", 4), ("discard", 2), ("keep", 2)] {
                item.props.insert(
                    k.into(),
                    gear::model::Checked {
                        value: gear::model::Value::Int(v),
                        span,
                        defaulted: false,
                    },
                );
            }
            item.props.remove("direction");
        }
        let analyses = gear::lower::analysis::analyses(&compiled.model);
        let all = gear::run::run_analyses(
            &compiled,
            &analyses,
            None,
            &gear::results::NoProgress,
            &mut |_| {},
        )
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        for a in all {
            if let Err(e) = a.result {
                failures.push(format!("{} `{}` ({}): {e}", path.display(), a.name, a.kind));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// The same overflow in a sweep: the step is `unbounded` with the divergence message (the
/// sweep called it period-1).
#[test]
fn overflowing_sweep_step_is_unbounded() {
    let path = root().join("models/spiral_bevel_pte.gear");
    let overrides = vec![("pte".to_string(), "1e290m".to_string())];
    let a = gear::sweep::SweepArgs {
        param: Some(gear::sweep::SweepParam::parse("Omega")),
        from: Some(0.5),
        to: Some(0.6),
        steps: Some(2),
        direction: Some(gear::sweep::Direction::Up),
        cycles: Some(5),
        discard: Some(gear::sweep::Discard::Cycles(2)),
        ..Default::default()
    };
    let compiled = gear::pipeline::Compiled::from_path(&path, &gear::Options { overrides })
        .unwrap()
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    let spec = gear::sweep::sweep_spec(&a, None).unwrap();
    let r =
        gear::results::sweep_to(&compiled, &spec, None, false, &gear::results::NoProgress).unwrap();
    let steps: Vec<_> = r.runs.iter().flat_map(|run| &run.steps).collect();
    assert_eq!(steps.len(), 2);
    for s in steps {
        assert_eq!(s.motion, gear::post::Motion::Unbounded, "{:?}", s.diverged);
        let why = s.diverged.as_deref().unwrap_or("");
        assert!(why.contains("mesh `bevel_mesh` overflowed"), "{why}");
    }
}

/// `gear run` prints a failing analysis's diagnostics exactly as the single command does:
/// a simulate block of the rotor without gears (E1007, no mesh turning) and a modes block
/// whose eigenproblem cannot converge (`k0 = 1e308 N/m`, E1005) give, after the line
/// naming the analysis, the same bytes on stderr as `gear simulate` and `gear modes`
/// (before, `gear run` printed `error: analysis ...: ` and the message).
#[test]
fn gear_run_prints_an_analysis_error_as_the_single_command() {
    let dir = std::env::temp_dir().join(format!("gear-run-errors-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let gear = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
            .args(args)
            .env("NO_COLOR", "1")
            .output()
            .expect("gear runs")
    };
    let cases = [
        (
            "models/ross_rotor.gear",
            "simulate",
            "analysis sim {\n  type = simulate\n  cycles = 4\n  keep = 2\n}\n",
            vec![],
        ),
        (
            "models/spiral_bevel_hte.gear",
            "modes",
            "",
            vec!["--set", "k0=1e308N/m"],
        ),
    ];
    for (model, command, block, set) in cases {
        let base = std::fs::read_to_string(root().join(model)).unwrap();
        // Only the one analysis block of the command.
        let head = base
            .split("\nanalysis ")
            .next()
            .unwrap_or(&base)
            .to_string();
        let text = match command {
            "modes" => format!("{head}\nanalysis md {{\n  type = modes\n}}\n"),
            _ => format!("{head}\n{block}"),
        };
        let file = dir.join(format!("{command}.gear"));
        std::fs::write(&file, &text).unwrap();
        let path = file.to_str().unwrap();
        let mut single = vec![command, path];
        single.extend(&set);
        let mut run = vec!["run", path];
        run.extend(&set);
        let (one, all) = (gear(&single), gear(&run));
        let (one_err, all_err) = (
            String::from_utf8_lossy(&one.stderr),
            String::from_utf8_lossy(&all.stderr),
        );
        assert_eq!(one.status.code(), Some(1), "{one_err}");
        assert_eq!(all.status.code(), Some(1), "{all_err}");
        assert!(one_err.contains("error["), "{one_err}");
        let name = if command == "modes" { "md" } else { "sim" };
        let header = format!("== analysis {name} ({command}) failed ==\n");
        assert_eq!(all_err.replacen(&header, "", 1), one_err, "{command}");
    }
    std::fs::remove_dir_all(&dir).ok();
}
