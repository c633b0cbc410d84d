//! Arbitrary edits of the shipped models never make the checker or the formatter
//! panic, and every diagnostic they produce points inside the file.

mod common;

use proptest::prelude::*;

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Duplicate(usize, usize),
    Swap(usize, usize),
    Insert(usize, &'static str),
}

const TOKENS: &[&str] = &[
    "{", "}", "=", "[", "]", "(", ")", ",", "-", "*", "/", "^", "mm", "deg", "rpm", "N/m", "param",
    "template", "use", "mesh", "gear", "shaft", "0", "1e400", "-3", "\"", "//", "\n", " ", "{p}",
    "x", "1.5.3", "µm", "°",
];

fn edit_strategy() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), 1usize..200).prop_map(|(a, n)| Edit::Duplicate(a, n)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::Swap(a, b)),
        (any::<usize>(), prop::sample::select(TOKENS)).prop_map(|(a, t)| Edit::Insert(a, t)),
    ]
}

use common::char_boundary as boundary;

fn apply(text: &str, edits: &[Edit]) -> String {
    let mut s = text.to_string();
    for e in edits {
        match *e {
            Edit::Delete(a, n) => {
                let a = boundary(&s, a);
                let b = boundary(&s, a + n);
                s.replace_range(a..b.max(a), "");
            }
            Edit::Duplicate(a, n) => {
                let a = boundary(&s, a);
                let b = boundary(&s, a + n).max(a);
                let piece = s[a..b].to_string();
                s.insert_str(b, &piece);
            }
            Edit::Swap(a, b) => {
                let (a, b) = (boundary(&s, a), boundary(&s, b));
                let (a, b) = (a.min(b), a.max(b));
                let ca = s[a..].chars().next();
                let cb = s[b..].chars().next();
                if let (Some(ca), Some(cb)) = (ca, cb) {
                    if a + ca.len_utf8() <= b {
                        let mut t = String::with_capacity(s.len());
                        t.push_str(&s[..a]);
                        t.push(cb);
                        t.push_str(&s[a + ca.len_utf8()..b]);
                        t.push(ca);
                        t.push_str(&s[b + cb.len_utf8()..]);
                        s = t;
                    }
                }
            }
            Edit::Insert(a, t) => {
                let a = boundary(&s, a);
                s.insert_str(a, t);
            }
        }
    }
    s
}

fn check_survives(text: &str) -> Result<(), TestCaseError> {
    let out = gear::check_source(text, &Default::default());
    let file = gear::diagnostics::SourceFile {
        name: "mutated.gear",
        text,
    };
    for d in &out.diagnostics {
        prop_assert!(
            d.code.0.len() == 5,
            "diagnostic without a code: {}",
            d.message
        );
        let span = d.primary_span();
        prop_assert!(
            span.is_some(),
            "diagnostic without a primary label: {} {}",
            d.code,
            d.message
        );
        let span = span.unwrap();
        prop_assert!(
            span.start <= text.len() && span.end <= text.len(),
            "label outside the file: {:?}",
            span
        );
        let (line, col) = file.line_col(span.start);
        prop_assert!(line >= 1 && col >= 1);
    }
    prop_assert_eq!(out.model.is_some(), !out.has_errors());
    // Rendering never fails either.
    let _ = gear::diagnostics::render_text(&file, &out.diagnostics, false);
    let _ = gear::diagnostics::render_json(&file, &out.diagnostics);
    if let Ok(f) = gear::fmt::format_source(text) {
        let again = gear::fmt::format_source(&f).map_err(|d| {
            TestCaseError::fail(format!("formatted text does not parse: {}", d.message))
        })?;
        prop_assert_eq!(again, f);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn mutated_models_never_panic(edits in proptest::collection::vec(edit_strategy(), 1..6)) {
        let mut files = common::models();
        files.extend(common::all_gear_files().into_iter().filter(|p| p.starts_with(concat!(env!("CARGO_MANIFEST_DIR"), "/examples"))));
        for path in files {
            let text = common::read(&path);
            let mutated = apply(&text, &edits);
            check_survives(&mutated)?;
        }
    }

    #[test]
    fn random_text_never_panics(s in "[ -~\n]{0,200}") {
        check_survives(&s)?;
    }
}

#[test]
fn pathological_inputs() {
    let deep = format!("param p = {}1{}\n", "(".repeat(200), ")".repeat(200));
    let long_list = format!("param p = [{}]\n", vec!["1 mm"; 5000].join(", "));
    for text in [
        "",
        "\n",
        "{",
        "}",
        "param",
        "param p =",
        "mesh",
        "mesh m {",
        "\u{feff}",
        &deep,
        &long_list,
        "param p = 1 mm*",
        "x y { a = [b = ] }",
    ] {
        let out = gear::check_source(text, &Default::default());
        let _ = out.has_errors();
    }
}

#[test]
fn self_recursive_template_is_stopped() {
    let src = "template t(x) {\n  use t(x = x)\n}\nuse t(x = 1)\n";
    let out = gear::check_source(src, &Default::default());
    assert!(out
        .diagnostics
        .iter()
        .any(|d| d.code == gear::diagnostics::codes::EXPANSION_LIMIT));
}
