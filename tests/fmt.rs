//! The formatter: a fixed point on every `.gear` file in the repository, the same
//! checked model before and after, and one canonical output whatever the spacing of
//! the input. (That it keeps the syntax tree and every comment is tested inside the
//! crate, `fmt::tests`, where the syntax tree is visible.)

mod common;

use gear::fmt::format_source;
use proptest::prelude::*;

#[test]
fn every_file_is_a_fixed_point_and_keeps_its_meaning() {
    let files = common::all_gear_files();
    assert!(!files.is_empty());
    for path in files {
        let text = common::read(&path);
        let Ok(once) = format_source(&text) else {
            continue;
        }; // syntax-error corpus files
        let twice = format_source(&once).unwrap_or_else(|d| {
            panic!(
                "{}: formatted text does not parse: {}",
                path.display(),
                d.message
            )
        });
        assert_eq!(
            once,
            twice,
            "{}: formatting is not idempotent",
            path.display()
        );
        // Same checked model: the semantic diff sees nothing, and the diagnostics agree.
        let (ca, cb) = (
            gear::check_source(&text, &Default::default()),
            gear::check_source(&once, &Default::default()),
        );
        let codes = |o: &gear::Outcome| {
            o.diagnostics
                .iter()
                .map(|d| (d.code, d.message.clone()))
                .collect::<Vec<_>>()
        };
        assert_eq!(
            codes(&ca),
            codes(&cb),
            "{}: formatting changed the diagnostics",
            path.display()
        );
        if let (Some(ma), Some(mb)) = (ca.model, cb.model) {
            let d = gear::diff::diff(&ma, &mb);
            assert!(
                d.same,
                "{}: formatting changed the model:\n{}",
                path.display(),
                d.render()
            );
        }
    }
}

#[test]
fn shipped_models_are_canonical() {
    for path in common::models() {
        let text = common::read(&path);
        let f = format_source(&text).unwrap();
        assert!(
            f == text,
            "{} is not in canonical form; run `gear fmt {}`",
            path.display(),
            path.display()
        );
    }
}

#[test]
fn layout_is_canonical() {
    let messy = "param  a=1 mm\nmaterial steel{E=206 GPa nu=0.3\n  rho = 7850 kg/m^3 }\n";
    let expected =
        "param a = 1 mm\n\nmaterial steel {\n  E = 206 GPa\n  nu = 0.3\n  rho = 7850 kg/m^3\n}\n";
    assert_eq!(format_source(messy).unwrap(), expected);
}

#[test]
fn comments_stay_where_they_belong() {
    let src = "// head\nparam a = 1 mm // why a\n\n// about steel\nmaterial steel {\n  E = 206 GPa // modulus\n  // density next\n  rho = 7850 kg/m^3\n  nu = 0.3\n  // last\n}\n// tail\n";
    assert_eq!(format_source(src).unwrap(), src);
}

#[test]
fn comments_with_trailing_spaces_stay_on_their_line() {
    // Found by tests/robustness.rs: a comment whose line ended in spaces had a span
    // longer than its text, so the statement before it kept the comment inside its span
    // and the printer moved the comment to a line of its own (and a second pass then
    // added a blank line: not a fixed point).
    let src = "param a = 1 // trailing a\n// own line  \nparam b = 2 // trailing b   \n";
    let want = "param a = 1 // trailing a\n// own line\nparam b = 2 // trailing b\n";
    let once = format_source(src).unwrap();
    assert_eq!(once, want);
    assert_eq!(format_source(&once).unwrap(), once);
}

/// Respace a file: runs of spaces become 1-3 spaces, blank-line runs 1-3 blank lines.
/// Comments and strings are left alone, and newlines are never added where there were none.
fn respace(text: &str, seed: &[u8]) -> String {
    let mut out = String::new();
    let mut k = 0usize;
    let mut next = || {
        let v = seed.get(k % seed.len().max(1)).copied().unwrap_or(0) as usize;
        k += 1;
        v
    };
    for (li, line) in text.split('\n').enumerate() {
        if li > 0 {
            out.push('\n');
        }
        let (code, comment) = match line.find("//") {
            Some(i) => line.split_at(i),
            None => (line, ""),
        };
        let mut prev_space = false;
        let mut in_string = false;
        for ch in code.chars() {
            if ch == '"' {
                in_string = !in_string;
            }
            if ch == ' ' && !in_string {
                if !prev_space {
                    out.push_str(&" ".repeat(1 + next() % 3));
                }
                prev_space = true;
            } else {
                out.push(ch);
                prev_space = false;
            }
        }
        out.push_str(comment);
        if line.trim().is_empty() && li > 0 {
            for _ in 0..next() % 3 {
                out.push('\n');
            }
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn respaced_models_format_identically(seed in proptest::collection::vec(any::<u8>(), 1..64)) {
        for path in common::models() {
            let text = common::read(&path);
            let canonical = format_source(&text).unwrap();
            let messy = respace(&text, &seed);
            let f = format_source(&messy).map_err(|d| TestCaseError::fail(format!("{}: {}", path.display(), d.message)))?;
            prop_assert_eq!(&f, &canonical, "{}", path.display());
        }
    }
}
