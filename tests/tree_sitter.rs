//! The tree-sitter grammar (editors/tree-sitter-gear, its generated parser compiled by
//! that crate's build script) parses every `.gear` text of the repository that the
//! compiler's own parser accepts without an ERROR or MISSING node: the shipped models,
//! the test inputs, the examples and the `gear` snippets of the documentation. Its
//! queries compile against the grammar.

use std::path::{Path, PathBuf};
use std::process::Command;
use tree_sitter::{Node, Parser, Query};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn files_with(dir: &Path, ext: &str, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut entries: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    entries.sort();
    for p in entries {
        if p.is_dir() {
            files_with(&p, ext, out);
        } else if p.extension().is_some_and(|e| e == ext) {
            out.push(p);
        }
    }
}

/// Every `.gear` text: files under models/, tests/, examples/, and the ```gear blocks of
/// the Markdown under docs/ and the README, each with where it came from.
fn gear_texts() -> Vec<(String, String)> {
    let mut files = Vec::new();
    for dir in ["models", "tests", "examples", "editors"] {
        files_with(&root().join(dir), "gear", &mut files);
    }
    let mut out: Vec<(String, String)> = files
        .iter()
        .filter_map(|p| {
            let bytes = std::fs::read(p).ok()?;
            Some((
                p.display().to_string(),
                String::from_utf8_lossy(&bytes).into_owned(),
            ))
        })
        .collect();
    let mut docs = vec![root().join("README.md")];
    files_with(&root().join("docs"), "md", &mut docs);
    for p in docs {
        let text = std::fs::read_to_string(&p).unwrap_or_default();
        let mut block: Option<(usize, String)> = None;
        for (i, line) in text.lines().enumerate() {
            match &mut block {
                None if line.trim() == "```gear" => block = Some((i + 1, String::new())),
                Some((start, body)) if line.trim() == "```" => {
                    out.push((format!("{}:{start}", p.display()), std::mem::take(body)));
                    block = None;
                }
                Some((_, body)) => {
                    body.push_str(line);
                    body.push('\n');
                }
                None => {}
            }
        }
    }
    out
}

/// Whether `gear` itself rejects the text's syntax (E0001 or E0002).
fn gear_rejects_syntax(text: &str, scratch: &Path) -> bool {
    if std::fs::write(scratch, text).is_err() {
        return false;
    }
    let out = Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(["check", "--format", "json"])
        .arg(scratch)
        .output();
    out.map(|o| {
        let err = String::from_utf8_lossy(&o.stderr).to_string();
        err.contains("\"code\":\"E0001\"") || err.contains("\"code\":\"E0002\"")
    })
    .unwrap_or(false)
}

fn first_problem(node: Node<'_>) -> Option<Node<'_>> {
    if node.is_error() || node.is_missing() {
        return Some(node);
    }
    if !node.has_error() {
        return None;
    }
    let mut cursor = node.walk();
    let children: Vec<Node<'_>> = node.children(&mut cursor).collect();
    children.into_iter().find_map(first_problem)
}

fn parser() -> Parser {
    let mut p = Parser::new();
    p.set_language(&tree_sitter_gear::LANGUAGE.into())
        .expect("the grammar's ABI fits the tree-sitter crate");
    p
}

#[test]
fn every_gear_text_the_compiler_accepts_parses_without_error() {
    let texts = gear_texts();
    assert!(texts.len() > 100, "found {} texts", texts.len());
    let scratch_dir = std::env::temp_dir().join(format!("gear-ts-{}", std::process::id()));
    std::fs::create_dir_all(&scratch_dir).expect("scratch dir");
    let scratch = scratch_dir.join("snippet.gear");
    let mut parser = parser();
    let (mut parsed, mut rejected, mut failures) = (0, Vec::new(), Vec::new());
    for (name, text) in &texts {
        if gear_rejects_syntax(text, &scratch) {
            rejected.push(name.clone());
            continue;
        }
        let tree = parser.parse(text, None).expect("a tree");
        parsed += 1;
        if let Some(n) = first_problem(tree.root_node()) {
            let p = n.start_position();
            failures.push(format!(
                "{name}:{}:{}: {} `{}`",
                p.row + 1,
                p.column + 1,
                n.kind(),
                &text[n.byte_range()]
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&scratch_dir);
    assert!(
        failures.is_empty(),
        "{} of {parsed} texts:\n{}",
        failures.len(),
        failures.join("\n")
    );
    // Every shipped model is among them, and the corpus of syntax errors is not.
    assert!(parsed >= 100, "{parsed} parsed");
    assert!(
        rejected
            .iter()
            .all(|n| n.contains("tests/bad/") || n.contains("docs/errors/")),
        "{rejected:?}"
    );
}

#[test]
fn the_queries_compile_and_capture() {
    let language: tree_sitter::Language = tree_sitter_gear::LANGUAGE.into();
    let highlights =
        Query::new(&language, tree_sitter_gear::HIGHLIGHTS_QUERY).expect("highlights.scm");
    let folds = Query::new(&language, tree_sitter_gear::FOLDS_QUERY).expect("folds.scm");
    assert!(highlights.capture_names().contains(&"type.builtin"));
    assert_eq!(folds.capture_names(), &["fold"]);
    // Units bind to their number; a word followed by `=` is the next property.
    let text = "gear p { teeth = 20  module = 2 mm  polar_inertia = 1.6e-3 kg*m^2 }\n";
    let tree = parser().parse(text, None).expect("a tree");
    let mut cursor = tree_sitter::QueryCursor::new();
    let mut units = Vec::new();
    let mut matches = cursor.matches(&highlights, tree.root_node(), text.as_bytes());
    use tree_sitter::StreamingIterator;
    while let Some(m) = matches.next() {
        for c in m.captures() {
            if highlights.capture_names()[c.index as usize] == "type.builtin" {
                units.push(text[c.node.byte_range()].to_string());
            }
        }
    }
    assert_eq!(units, ["mm", "kg*m^2"]);
    let props = tree
        .root_node()
        .named_child(0)
        .and_then(|i| i.child_by_field_name("body"))
        .map(|b| b.named_child_count());
    assert_eq!(props, Some(3), "{}", tree.root_node().to_sexp());
}
