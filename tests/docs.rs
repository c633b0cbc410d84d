//! Every diagnostic code has its page under `docs/errors/`, and nothing names a path
//! outside the repository. (The property reference in `docs/language.md`, generated from
//! the schema, is checked inside the crate: `schema::tests`.)

use std::path::Path;

#[test]
fn every_code_has_a_page() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/errors");
    let missing: Vec<&str> = gear::diagnostics::codes::ALL
        .iter()
        .map(|(c, _)| c.0)
        .filter(|c| !dir.join(format!("{c}.md")).exists())
        .collect();
    assert!(
        missing.is_empty(),
        "docs/errors/ lacks pages for {missing:?}"
    );
}

/// The repository stands alone: a clone with nothing beside it must build, test and read
/// completely, so no source, test, bench, example, model or doc names a path outside it
/// (reference data lives in `tests/data/`, the papers are cited in `docs/papers.md`).
#[test]
fn nothing_names_a_path_outside_the_repository() {
    fn walk(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                walk(&path, out);
            } else {
                out.push(path);
            }
        }
    }
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![
        root.join("README.md"),
        root.join("ARCHITECTURE.md"),
        root.join("Cargo.toml"),
    ];
    for dir in [
        "src", "tests", "benches", "examples", "docs", "models", "grammar", ".ci",
    ] {
        walk(&root.join(dir), &mut files);
    }
    // Spelled in pieces so that this file does not match itself.
    let outside = [
        concat!("..", "/shared"),
        concat!("/wo", "rk/"),
        concat!("shared", "/papers"),
        concat!("shared", "/validation"),
    ];
    let mut found = Vec::new();
    for file in &files {
        let Ok(text) = std::fs::read_to_string(file) else {
            continue; // binary files (figures as PNG) cannot name paths we read
        };
        for (n, line) in text.lines().enumerate() {
            if outside.iter().any(|p| line.contains(p)) {
                found.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "paths outside the repository:\n{}",
        found.join("\n")
    );
}

/// Every `.rs` file under `dir` (or `dir` itself when it is a file).
fn rust_files(dir: &Path) -> Vec<std::path::PathBuf> {
    if dir.is_file() {
        return vec![dir.to_path_buf()];
    }
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(&d) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// Issue 11's boundary, kept true by a test rather than by a sentence in ARCHITECTURE.md:
/// lowering is the only back-end reader of the checked `Model`; the time response, the
/// sweeps, `gear run`, the result files and the linear solvers work on the `System`, its
/// element graph, `pipeline::Compiled` and the typed analyses.
#[test]
fn the_back_end_does_not_read_the_model() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut found = Vec::new();
    for part in [
        "simulate.rs",
        "simulate",
        "sweep.rs",
        "sweep",
        "run.rs",
        "results.rs",
        "solve",
    ] {
        for file in rust_files(&root.join(part)) {
            let text = std::fs::read_to_string(&file).unwrap();
            for (n, line) in text.lines().enumerate() {
                if line.contains(concat!("crate::", "model")) {
                    found.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
                }
            }
        }
    }
    assert!(
        found.is_empty(),
        "the back end reads the model:\n{}",
        found.join("\n")
    );
}

/// A gear kind's word appears as a string only in the schema and in `GearKind::parse`
/// (`src/gear_kind.rs`): the checker and lowering compare enums, not words.
#[test]
fn gear_kind_words_live_in_the_schema_and_one_parse_function() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let words = [
        "\"spur\"",
        "\"helical\"",
        "\"internal\"",
        "\"face\"",
        "\"bevel\"",
        "\"spiral_bevel\"",
    ];
    let mut found = Vec::new();
    for file in rust_files(&root) {
        let name = file.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if matches!(name, "schema.rs" | "gear_kind.rs" | "tests.rs") {
            continue;
        }
        let text = std::fs::read_to_string(&file).unwrap();
        // Unit tests at the end of a file write models, where the words are data.
        let code = text.split("#[cfg(test)]").next().unwrap_or("");
        for (n, line) in code.lines().enumerate() {
            if words.iter().any(|w| line.contains(w)) {
                found.push(format!("{}:{}: {}", file.display(), n + 1, line.trim()));
            }
        }
    }
    assert!(
        found.is_empty(),
        "gear kind words outside the schema:\n{}",
        found.join("\n")
    );
}
