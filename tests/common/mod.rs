//! Shared by the integration tests: the `.gear` files of the repository.

use std::path::{Path, PathBuf};

fn collect(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<_> = entries.filter_map(Result::ok).map(|e| e.path()).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            collect(&p, out);
        } else if p.extension().is_some_and(|e| e == "gear") {
            out.push(p);
        }
    }
}

/// Every `.gear` file under `models/`, `tests/` and `examples/`, sorted.
#[allow(dead_code)]
pub fn all_gear_files() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for d in ["models", "tests", "examples"] {
        collect(&root.join(d), &mut out);
    }
    out
}

/// The shipped models.
#[allow(dead_code)]
pub fn models() -> Vec<PathBuf> {
    let mut out = Vec::new();
    collect(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("models"),
        &mut out,
    );
    out
}

#[allow(dead_code)]
pub fn read(p: &Path) -> String {
    // Decoded as `gear` does: a corpus file may hold a byte that is not UTF-8.
    let bytes = std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    gear::decode(bytes).0
}

/// The char boundary at or before `i % (len + 1)` of `s`: where a text mutation may cut a
/// model without splitting a UTF-8 character.
#[allow(dead_code)]
pub fn char_boundary(s: &str, i: usize) -> usize {
    let mut i = if s.is_empty() { 0 } else { i % (s.len() + 1) };
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}
