//! The whole pipeline survives mutated models: every mutant of a shipped model that checks
//! goes through lower, assemble, static, modes and a short simulate. No stage may panic,
//! hang, or return a non-finite number as a result; an error (a diagnostic, a solver error)
//! is an acceptable answer.
//!
//! Mutations are the text edits of `robustness.rs` and numeric ones: a number literal of the
//! model scaled by 0, 1e-12, 1e12, 1e100 or -1. The seed is fixed so that CI runs the same
//! cases every time (a failure is reproducible from its printed case); explore more with
//! `GEAR_FUZZ_CASES=2000 GEAR_FUZZ_SEED=<n> cargo test --release --test pipeline_fuzz`.

mod common;

use std::sync::{mpsc, Arc, Mutex};
use std::time::Duration;

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use proptest::test_runner::{Config, RngSeed, TestRunner};

/// A stage that takes longer than this on a mutant of a shipped model hangs: the slowest
/// honest case (modes of the 198-DOF split-torque model plus a 2-cycle simulate) takes well
/// under a second in the test profile.
const HANG_LIMIT: Duration = Duration::from_secs(60);

#[derive(Debug, Clone)]
enum Mutation {
    /// Scale the `index`-th number literal (counted modulo their number) by `factor`.
    Scale { index: usize, factor: f64 },
    /// Replace the `index`-th number literal by `text`.
    Replace { index: usize, text: &'static str },
    /// Delete `len` bytes at `at` (modulo the text length, on a char boundary).
    Delete { at: usize, len: usize },
}

const FACTORS: &[f64] = &[0.0, 1e-12, 1e12, 1e100, -1.0];
const REPLACEMENTS: &[&str] = &["0", "1e308", "1e-308", "-0", "4.9e-324", "1e300"];

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        4 => (any::<usize>(), prop::sample::select(FACTORS))
            .prop_map(|(index, factor)| Mutation::Scale { index, factor }),
        1 => (any::<usize>(), prop::sample::select(REPLACEMENTS))
            .prop_map(|(index, text)| Mutation::Replace { index, text }),
        1 => (any::<usize>(), 1usize..12).prop_map(|(at, len)| Mutation::Delete { at, len }),
    ]
}

/// Byte ranges of the number literals outside comments (`1`, `2.5e-3`, `206`), found by a
/// small scanner: a digit not preceded by a letter, digit, `_` or `.`.
fn number_literals(text: &str) -> Vec<(usize, usize)> {
    let b = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'/' && b.get(i + 1) == Some(&b'/') {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
            continue;
        }
        if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += 1;
            }
            i += 1;
            continue;
        }
        let starts = b[i].is_ascii_digit()
            && (i == 0
                || !(b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_' || b[i - 1] == b'.'));
        if !starts {
            i += 1;
            continue;
        }
        let s = i;
        while i < b.len() && (b[i].is_ascii_digit() || b[i] == b'.') {
            i += 1;
        }
        if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
            let mut j = i + 1;
            if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
                j += 1;
            }
            if j < b.len() && b[j].is_ascii_digit() {
                i = j;
                while i < b.len() && b[i].is_ascii_digit() {
                    i += 1;
                }
            }
        }
        out.push((s, i));
    }
    out
}

use common::char_boundary as boundary;

fn apply(text: &str, mutations: &[Mutation]) -> String {
    let mut s = text.to_string();
    for m in mutations {
        match *m {
            Mutation::Scale { index, factor } => {
                let nums = number_literals(&s);
                if nums.is_empty() {
                    continue;
                }
                let (a, b) = nums[index % nums.len()];
                let Ok(v) = s[a..b].parse::<f64>() else {
                    continue;
                };
                // `{:e}` keeps every digit and never prints `inf` for a finite product;
                // an overflow to infinity is written as a literal too large for f64.
                let scaled = v * factor;
                let lit = if scaled.is_finite() {
                    format!("{scaled:e}")
                } else {
                    "1e400".into()
                };
                s.replace_range(a..b, &lit);
            }
            Mutation::Replace { index, text } => {
                let nums = number_literals(&s);
                if nums.is_empty() {
                    continue;
                }
                let (a, b) = nums[index % nums.len()];
                s.replace_range(a..b, text);
            }
            Mutation::Delete { at, len } => {
                let a = boundary(&s, at);
                let b = boundary(&s, a + len).max(a);
                s.replace_range(a..b, "");
            }
        }
    }
    s
}

fn finite(what: &str, v: f64) -> Result<(), String> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(format!("{what} is {v}"))
    }
}

/// Run every stage on `text`; `Err` describes a non-finite result. Errors of the stages
/// themselves are answers, not failures.
fn pipeline(text: &str, stage: &Stage) -> Result<String, String> {
    stage.enter("check");
    let out = gear::check_source(text, &Default::default());
    let Some(model) = out.model else {
        return Ok("check: errors".into());
    };
    stage.enter("lower");
    let graph = match gear::lower::lower(&model) {
        Ok(g) => g,
        Err(_) => return Ok("lower: errors".into()),
    };
    stage.enter("assemble");
    let sys = match gear::assemble::assemble(&graph, None) {
        Ok(s) => s,
        Err(_) => return Ok("assemble: errors".into()),
    };
    let mut reached = vec!["assembled"];
    stage.enter("static");
    if let Ok(st) = gear::solve::static_::static_solve(&sys) {
        for m in &st.meshes {
            finite(
                &format!("static force of mesh {}", m.name),
                m.normal_force_n,
            )?;
            finite(
                &format!("static load share of mesh {}", m.name),
                m.load_share,
            )?;
            finite(
                &format!("static deflection of mesh {}", m.name),
                m.deflection_m,
            )?;
        }
        for n in &st.nodes {
            for v in n.translation_m.iter().chain(&n.rotation_rad) {
                finite(&format!("static deflection of node {}", n.node), *v)?;
            }
        }
        reached.push("static");
    }
    let opts = gear::solve::modes::ModesOptions {
        count: Some(12),
        undamped: false,
    };
    stage.enter("modes");
    if let Ok(r) = gear::solve::modes::modes(&sys, &opts) {
        for m in r.modes.iter().chain(&r.overdamped_modes) {
            finite(&format!("frequency of mode {}", m.index), m.frequency_hz)?;
            finite(
                &format!("damping ratio of mode {}", m.index),
                m.damping_ratio,
            )?;
        }
        reached.push("modes");
    }
    stage.enter("dynamic model");
    if let Ok(dm) = gear::simulate::dynamic_model(&sys, sys.speed) {
        let opts = gear::simulate::SimulateOptions {
            cycles: 2,
            keep_cycles: 1,
            points_per_cycle: 16,
            ..Default::default()
        };
        stage.enter("simulate");
        if let Ok(r) = gear::simulate::simulate(&dm, None, &opts) {
            for m in &r.meshes {
                for (what, v) in [
                    ("RMS DTE", m.rms_dte_m),
                    ("peak-to-peak DTE", m.p2p_dte_m),
                    ("mean DTE", m.mean_dte_m),
                    ("mean force", m.mean_force_n),
                    ("max force", m.max_force_n),
                ] {
                    finite(&format!("simulate {what} of mesh {}", m.name), v)?;
                }
            }
            for c in &r.clearances {
                finite(&format!("clearance {} RMS", c.name), c.rms_deflection)?;
            }
            reached.push("simulate");
        }
    }
    Ok(reached.join(" "))
}

/// The stage a pipeline run is in, shared with the thread that watches it.
#[derive(Clone, Default)]
struct Stage(Arc<Mutex<&'static str>>);

impl Stage {
    fn enter(&self, name: &'static str) {
        if let Ok(mut s) = self.0.lock() {
            *s = name;
        }
    }
    fn current(&self) -> &'static str {
        self.0.lock().map(|s| *s).unwrap_or("?")
    }
}

/// `pipeline` on its own thread, failing when it hangs or panics.
fn pipeline_bounded(text: String) -> Result<String, String> {
    let (tx, rx) = mpsc::channel();
    let stage = Stage::default();
    let watched = stage.clone();
    let handle = std::thread::spawn(move || {
        let _ = tx.send(pipeline(&text, &watched));
    });
    match rx.recv_timeout(HANG_LIMIT) {
        Ok(r) => {
            let _ = handle.join();
            r
        }
        Err(mpsc::RecvTimeoutError::Timeout) => {
            Err(format!("{} ran over {HANG_LIMIT:?}", stage.current()))
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => Err(format!("{} panicked", stage.current())),
    }
}

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

#[test]
fn mutated_models_survive_the_whole_pipeline() {
    let models: Vec<(String, String)> = common::models()
        .into_iter()
        .map(|p| (p.display().to_string(), common::read(&p)))
        .collect();
    let config = Config {
        cases: env_or("GEAR_FUZZ_CASES", 96),
        rng_seed: RngSeed::Fixed(env_or("GEAR_FUZZ_SEED", 20261217)),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner = TestRunner::new(config.clone());
    let strategy = (0..models.len(), proptest::collection::vec(mutation(), 1..4));
    // Every case runs and every failure is reported (not only the first): a hang costs
    // HANG_LIMIT, and the list is what a fix needs.
    let mut failures = Vec::new();
    let mut reached_counts = std::collections::BTreeMap::new();
    for _ in 0..config.cases {
        let Ok(tree) = strategy.new_tree(&mut runner) else {
            continue;
        };
        let (which, mutations) = tree.current();
        let (name, text) = &models[which];
        let mutated = apply(text, &mutations);
        if std::env::var_os("GEAR_FUZZ_VERBOSE").is_some() {
            eprintln!("{name} {mutations:?}");
        }
        match pipeline_bounded(mutated) {
            Ok(reached) => *reached_counts.entry(reached).or_insert(0usize) += 1,
            Err(e) => failures.push(format!("{name} with {mutations:?}: {e}")),
        }
    }
    // How far the mutants went (visible with --nocapture): a fuzz that never gets past the
    // checker tests nothing downstream.
    eprintln!("stages reached: {reached_counts:?}");
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        config.cases,
        failures.join("\n")
    );
}

#[test]
fn number_scanner_finds_literals_not_names_or_comments() {
    let text = "param k2 = 3.2e8 N/m // 5 teeth\nnode n1 { position = [0 mm, 1.5 mm, 2e-3 m] }\n";
    let found: Vec<&str> = number_literals(text)
        .into_iter()
        .map(|(a, b)| &text[a..b])
        .collect();
    assert_eq!(found, ["3.2e8", "0", "1.5", "2e-3"]);
}

#[test]
fn scaling_writes_numbers_the_language_reads() {
    let text = "param a = 2 mm\n";
    let scaled = apply(
        text,
        &[Mutation::Scale {
            index: 0,
            factor: -1.0,
        }],
    );
    assert_eq!(scaled, "param a = -2e0 mm\n");
    let huge = apply(
        text,
        &[Mutation::Scale {
            index: 0,
            factor: 1e100,
        }],
    );
    assert_eq!(huge, "param a = 2e100 mm\n");
}
