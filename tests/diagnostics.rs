//! The corpus of bad input files in `tests/bad/`: each file states the codes it must
//! produce on its first line (`// expect: E0302 W0803`), and its rendered diagnostics
//! are kept as an insta snapshot. Regenerate with
//! `INSTA_UPDATE=always cargo test --test diagnostics` and review every changed `.snap`.

use gear::diagnostics::{codes, render_json, render_text, Code, SourceFile};
use gear::{check_source, Options, Outcome};
use std::collections::BTreeSet;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::Path;

/// Codes no corpus file can produce, with the reason (each is tested on its own below).
const NOT_FROM_A_FILE: &[(Code, &str)] = &[
    (
        codes::BAD_OVERRIDE,
        "comes from `--set name=value` on the command line, not from the file",
    ),
    (codes::EIGEN_NO_CONVERGENCE, SOLVER),
    (codes::NOT_FINITE_MATRIX, SOLVER),
    (codes::TIME_SPAN, SOLVER),
    (codes::STEP_BUDGET, SOLVER),
    (codes::STEP_TOO_SMALL, SOLVER),
    (codes::RK4_STEP, SOLVER),
    (codes::SINGULAR_EFFECTIVE_STIFFNESS, SOLVER),
    (codes::DIVERGED, SOLVER),
    (codes::NEWTON_FAILED, SOLVER),
    (codes::INTEGRATOR_SETUP, SOLVER),
    (codes::MAP_SHARD_MISSING, MAP),
    (codes::MAP_SHARD_TWICE, MAP),
    (codes::MAP_SHARDS_DIFFER, MAP),
    (codes::MAP_RESUME_OTHER, MAP),
    (codes::MAP_SHARD_INCOMPLETE, MAP),
    (codes::MAP_NOT_A_SHARD, MAP),
    (codes::NO_EXCITATION, SOLVER),
    (codes::SINGULAR_RESPONSE, SOLVER),
    (codes::NOT_PERIODIC, CONTINUE),
    (codes::SHOOTING_NO_CONVERGENCE, CONTINUE),
    (codes::CONTINUATION_STEP_TOO_SMALL, CONTINUE),
    (codes::UNKNOWN_CONTINUATION_PARAM, CONTINUE),
    (codes::PERIOD_NOT_WHOLE, CONTINUE),
    (codes::CONTINUATION_SINGULAR, CONTINUE),
    (codes::FIT_UNPAIRED, FIT),
    (codes::FIT_TRIAL_FAILED, FIT),
    (codes::FIT_NO_BLOCK, FIT),
    (codes::FIT_SHAPE_NOT_A_DOF, FIT_TARGETS),
    (codes::FIT_NO_CRITICAL_SPEED, FIT_TARGETS),
    (codes::FIT_NO_EXCITATION, FIT_TARGETS),
];

/// Why the continuation's codes come from no corpus file.
const CONTINUE: &str = "`gear continue` and its flags at run time, after the static solve the corpus runs; tested in src/continuation/tests.rs";

/// Why the fit's run-time codes come from no corpus file.
const FIT: &str = "comes from `gear fit` while it fits (pairing modes, compiling trial models), after the check the corpus runs; tested in tests/cli.rs";
/// Why the codes of a fit target's names and searches come from no corpus file.
const FIT_TARGETS: &str = "comes from `gear fit` when it resolves a target's shape DOFs and excitation against the compiled system, or searches a critical speed; E1116, E1117 and E1118 tested in src/fit/tests.rs";

/// Why the map's codes come from no corpus file.
const MAP: &str =
    "comes from the result folders of `gear map` and `gear merge`, not from a model (tests/map.rs)";

/// Why the solvers' codes come from no corpus file.
const SOLVER: &str = "a solver failure at run time (modes, simulate, sweep), after the static solve the corpus runs; tested in tests/solver_errors.rs";

struct Case {
    /// Path relative to the crate root, as shown in diagnostics: `tests/bad/NN_x.gear`.
    path: String,
    /// File stem, the snapshot name.
    name: String,
    text: String,
    expect: Vec<String>,
}

fn corpus() -> Vec<Case> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("tests/bad exists")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "gear"))
        .collect();
    files.sort();
    assert!(files.len() >= 45, "the corpus has {} files", files.len());
    files
        .iter()
        .map(|p| {
            let file_name = p.file_name().unwrap().to_string_lossy().into_owned();
            // Decoded as the checker does: a corpus file may hold bytes that are not UTF-8.
            let (text, _) = gear::decode(std::fs::read(p).expect("readable corpus file"));
            // Any line end ends the first line (some files test CR line ends).
            let first = text
                .trim_start_matches('\u{feff}')
                .split(['\n', '\r'])
                .next()
                .unwrap_or("");
            let expect: Vec<String> = first
                .strip_prefix("// expect:")
                .unwrap_or_else(|| panic!("{file_name}: first line must be `// expect: CODE ...`"))
                .split_whitespace()
                .map(str::to_string)
                .collect();
            assert!(
                !expect.is_empty(),
                "{file_name}: `// expect:` lists no code"
            );
            Case {
                path: format!("tests/bad/{file_name}"),
                name: file_name.trim_end_matches(".gear").to_string(),
                text,
                expect,
            }
        })
        .collect()
}

fn check(case: &Case) -> Outcome {
    catch_unwind(AssertUnwindSafe(|| {
        // Through `check_path`, so table files are read relative to the corpus file.
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(&case.path);
        let mut out = match gear::check_path(&path, &Options::default()) {
            Ok((_, out)) => out,
            Err(e) => panic!("{}: {e}", case.path),
        };
        // Files that expect a lowering or solver code (E10xx, W10xx) go on through
        // lower, assemble and the static solve, as `gear build` and `gear static` do;
        // so do the carrier frame's (E1105-E1109, W1105-W1109: lowering checks them too).
        if case
            .expect
            .iter()
            .any(|c| c[1..].starts_with("10") || ("1105".."1110").contains(&&c[1..]))
        {
            if let Some(model) = &out.model {
                out.diagnostics.extend(build_diagnostics(model));
            }
        }
        out
    }))
    .unwrap_or_else(|_| panic!("{}: the checker panicked", case.path))
}

fn build_diagnostics(model: &gear::Model) -> Vec<gear::Diagnostic> {
    let graph = match gear::lower::lower(model) {
        Ok(g) => g,
        Err(d) => return d,
    };
    let mut out = graph.warnings.clone();
    match gear::assemble::assemble(&graph, None) {
        Err(d) => out.extend(d),
        Ok(sys) => {
            if let Err(gear::solve::SolveError::Model(d)) = gear::solve::static_::static_solve(&sys)
            {
                out.extend(d);
            }
        }
    }
    out
}

fn produced(out: &Outcome) -> BTreeSet<String> {
    out.diagnostics
        .iter()
        .map(|d| d.code.0.to_string())
        .collect()
}

#[test]
fn corpus_diagnostics() {
    let known: BTreeSet<&str> = codes::ALL.iter().map(|(c, _)| c.0).collect();
    let mut missing = Vec::new();
    for case in corpus() {
        let out = check(&case);
        let found = produced(&out);
        for code in &case.expect {
            assert!(
                known.contains(code.as_str()),
                "{}: `{code}` is not a diagnostic code",
                case.path
            );
            if !found.contains(code) {
                missing.push(format!("{}: expected {code}, found {found:?}", case.path));
            }
        }
        let file = SourceFile {
            name: &case.path,
            text: &case.text,
        };
        for d in &out.diagnostics {
            assert_no_line_break(&case.path, d);
        }
        let rendered = render_text(&file, &out.diagnostics, false);
        insta::assert_snapshot!(case.name.as_str(), rendered);
    }
    assert!(missing.is_empty(), "missing codes:\n{}", missing.join("\n"));
}

/// A message, label, note or help is one line: a raw line break would break the
/// codespan layout and the one-line JSON records.
fn assert_no_line_break(path: &str, d: &gear::Diagnostic) {
    let texts = std::iter::once(&d.message)
        .chain(d.labels.iter().map(|l| &l.message))
        .chain(&d.notes)
        .chain(&d.help);
    for t in texts {
        assert!(
            !t.contains(['\n', '\r']),
            "{path}: {} has a line break in {t:?}",
            d.code
        );
    }
}

#[test]
fn every_diagnostic_has_a_primary_location() {
    for case in corpus() {
        let out = check(&case);
        // A diagnostic at the end of the file sits on the line after the last newline.
        // CR LF, CR and LF each end a line.
        let lines = case
            .text
            .replace("\r\n", "\n")
            .matches(['\n', '\r'])
            .count()
            + 1;
        for d in &out.diagnostics {
            assert!(
                d.primary_span().is_some(),
                "{}: {} `{}` has no primary label",
                case.path,
                d.code,
                d.message
            );
        }
        let file = SourceFile {
            name: &case.path,
            text: &case.text,
        };
        for json in render_json(&file, &out.diagnostics).lines() {
            let v: serde_json::Value = serde_json::from_str(json).expect("valid JSON");
            let line = v["line"].as_u64().unwrap_or(0) as usize;
            let column = v["column"].as_u64().unwrap_or(0);
            assert_eq!(v["file"], case.path.as_str());
            assert!(
                (1..=lines).contains(&line) && column >= 1,
                "{}: {} at {line}:{column} is outside the file",
                case.path,
                v["code"]
            );
            let primaries = v["labels"]
                .as_array()
                .map(|ls| ls.iter().filter(|l| l["primary"] == true).count())
                .unwrap_or(0);
            assert!(primaries >= 1, "{}: {} has no primary label", case.path, v);
        }
    }
}

#[test]
fn every_code_is_covered() {
    let mut produced_by_corpus = BTreeSet::new();
    for case in corpus() {
        produced_by_corpus.extend(produced(&check(&case)));
    }
    let exempt: BTreeSet<&str> = NOT_FROM_A_FILE.iter().map(|(c, _)| c.0).collect();
    let uncovered: Vec<String> = codes::ALL
        .iter()
        .filter(|(c, _)| !produced_by_corpus.contains(c.0) && !exempt.contains(c.0))
        .map(|(c, title)| format!("{c} ({title})"))
        .collect();
    assert!(
        uncovered.is_empty(),
        "codes no corpus file produces (add a file to tests/bad, or list the code in NOT_FROM_A_FILE with the reason): {}",
        uncovered.join(", ")
    );
    for (c, why) in NOT_FROM_A_FILE {
        assert!(!why.is_empty());
        assert!(
            !produced_by_corpus.contains(c.0),
            "{c} is listed as not reachable from a file, but a corpus file produces it"
        );
    }
}

const OVERRIDE_MODEL: &str = "param backlash = 0.1 mm
model m { dofs = torsional  reference_frame = relative }
node n1 {}
bearing b1 { at = n1  clearance = backlash }
";

fn with_overrides(set: &[(&str, &str)]) -> String {
    let opts = Options {
        overrides: set
            .iter()
            .map(|(n, v)| (n.to_string(), v.to_string()))
            .collect(),
    };
    let out = check_source(OVERRIDE_MODEL, &opts);
    assert!(!out.diagnostics.is_empty(), "{set:?} was accepted");
    for d in &out.diagnostics {
        assert_eq!(d.code, codes::BAD_OVERRIDE, "{set:?}: {}", d.message);
    }
    let file = SourceFile {
        name: "override.gear",
        text: OVERRIDE_MODEL,
    };
    render_text(&file, &out.diagnostics, false)
}

#[test]
fn bad_overrides() {
    // A valid override is accepted.
    let ok = check_source(
        OVERRIDE_MODEL,
        &Options {
            overrides: vec![("backlash".into(), "0.08mm".into())],
        },
    );
    assert!(ok.diagnostics.is_empty(), "{:?}", ok.diagnostics);
    insta::assert_snapshot!(
        "override_unknown_parameter",
        with_overrides(&[("backlsh", "0.08mm")])
    );
    insta::assert_snapshot!(
        "override_wrong_dimension",
        with_overrides(&[("backlash", "3000rpm")])
    );
    insta::assert_snapshot!(
        "override_not_a_value",
        with_overrides(&[("backlash", "0.08 mm mm")])
    );
}
