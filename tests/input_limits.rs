//! Input that once crashed, hung or passed with a wrong value: deep and long
//! expressions, long parameter chains, line ends, byte-order marks, bytes that are not
//! UTF-8 and values that overflow. Each either checks or gives a diagnostic with a
//! code; none may overflow the stack (these run on test threads, 2 MB of stack).

mod common;

use gear::diagnostics::{codes, SourceFile};
use gear::{check_source, Options};
use std::process::Command;

fn codes_of(text: &str) -> Vec<&'static str> {
    check_source(text, &Options::default())
        .diagnostics
        .iter()
        .map(|d| d.code.0)
        .collect()
}

#[test]
fn deep_expressions_are_a_diagnostic_not_a_stack_overflow() {
    // The three inputs of the issue, and a 50,000-term sum for `gear fmt`.
    let signs = format!("param p = {}1 mm\n", "-".repeat(5000));
    let sum = format!("param p = {} mm\n", vec!["1"; 5000].join(" + "));
    for text in [&signs, &sum] {
        assert_eq!(codes_of(text), ["E0740"]);
    }
    let long = format!("param p = {} mm\n", vec!["1"; 50_000].join(" + "));
    let e = gear::fmt::format_source(&long).unwrap_err();
    assert_eq!(e.code, codes::EXPRESSION_TOO_DEEP);
    // Calls and lists count too.
    let calls = format!("param p = {}1 mm{}\n", "abs(".repeat(120), ")".repeat(120));
    // 90 calls, each with two signs: 270 levels, within the 128 brackets.
    let nested = format!("param p = {}1 mm{}\n", "abs(--".repeat(90), ")".repeat(90));
    assert!(codes_of(&calls).iter().all(|c| *c != "E0740"));
    assert!(
        codes_of(&nested).contains(&"E0740"),
        "{:?}",
        codes_of(&nested)
    );
}

#[test]
fn a_sum_just_inside_the_limit_checks_and_formats() {
    // 256 terms: 255 additions, then the number itself is the 256th level (the limit of
    // docs/errors/E0740.md).
    let n = 256;
    let text = format!(
        "param p = {}\nnode n1 {{}}\nbearing b1 {{ at = n1  clearance = p }}\n",
        vec!["1 mm"; n].join(" + ")
    );
    let out = check_source(&text, &Options::default());
    assert!(!out.has_errors(), "{:?}", out.diagnostics);
    let p = &out.model.as_ref().unwrap().params["p"];
    assert!((p.value.si - n as f64 * 1e-3).abs() < 1e-12);
    let formatted = gear::fmt::format_source(&text).unwrap();
    assert_eq!(gear::fmt::format_source(&formatted).unwrap(), formatted);
    let one_more = format!("param p = {}\n", vec!["1 mm"; n + 1].join(" + "));
    assert_eq!(codes_of(&one_more), ["E0740"]);
}

/// `n` parameters each equal to the next (`forward`) or the previous one, the last (or
/// first) `1 mm`, the end of the chain used by a bearing.
fn chain(n: usize, forward: bool) -> String {
    let mut s = String::new();
    for i in 0..n {
        let value = match (forward, i) {
            (true, i) if i == n - 1 => "1 mm".to_string(),
            (true, i) => format!("p{}", i + 1),
            (false, 0) => "1 mm".to_string(),
            (false, i) => format!("p{}", i - 1),
        };
        s.push_str(&format!("param p{i} = {value}\n"));
    }
    let used = if forward { 0 } else { n - 1 };
    s.push_str(&format!(
        "node n1 {{}}\nbearing b1 {{ at = n1  clearance = p{used} }}\n"
    ));
    s
}

#[test]
fn long_parameter_chains_check_in_either_order() {
    for forward in [true, false] {
        let text = chain(5000, forward);
        let out = check_source(&text, &Options::default());
        assert!(out.diagnostics.is_empty(), "{:?}", &out.diagnostics[..1]);
        let model = out.model.unwrap();
        assert_eq!(model.params.len(), 5000);
        assert!(model.params.values().all(|p| p.value.si == 1e-3));
        // Each value names only the parameter it refers to (n names, not n^2), and the
        // chain is still found through them.
        let total: usize = model.params.values().map(|p| p.value.deps.len()).sum();
        assert_eq!(total, 4999);
        let top = if forward { "p0" } else { "p4999" };
        let deps = model.params[top].value.deps.clone();
        assert_eq!(model.param_closure(&deps).len(), 4999);
    }
}

#[test]
fn a_cycle_through_a_long_chain_is_one_diagnostic() {
    let mut text = String::new();
    for i in 0..3000 {
        text.push_str(&format!("param p{i} = p{}\n", (i + 1) % 3000));
    }
    let codes = codes_of(&text);
    assert!(codes.contains(&"E0704"), "{codes:?}");
}

const MODEL_LF: &str = "// a model\nparam backlash = 0.06 mm // total\n\nnode n1 {}\nbearing b1 {\n  at = n1\n  clearance = backlash\n}\n";

#[test]
fn cr_crlf_and_bom_read_like_lf() {
    let lf = check_source(MODEL_LF, &Options::default());
    assert!(lf.diagnostics.is_empty(), "{:?}", lf.diagnostics);
    let cr = MODEL_LF.replace('\n', "\r");
    let crlf = MODEL_LF.replace('\n', "\r\n");
    let bom = format!("\u{feff}{MODEL_LF}");
    for text in [&cr, &crlf, &bom] {
        let out = check_source(text, &Options::default());
        assert!(
            out.diagnostics.is_empty(),
            "{text:?}: {:?}",
            out.diagnostics
        );
        assert_eq!(out.model.unwrap().params["backlash"].value.si, 6e-5);
        // Canonical output: LF line ends, no byte-order mark, comments kept.
        let formatted = gear::fmt::format_source(text).unwrap();
        assert_eq!(formatted, gear::fmt::format_source(MODEL_LF).unwrap());
    }
    // Before the fix a CR-only file was one long comment: an error in it passed.
    let bad = "// first line\rparam p = 1 mmm\r";
    assert_eq!(codes_of(bad), ["W0803", "E0301"]);
    let out = check_source(bad, &Options::default());
    let file = SourceFile {
        name: "cr.gear",
        text: bad,
    };
    let unit = out
        .diagnostics
        .iter()
        .find(|d| d.code.0 == "E0301")
        .unwrap();
    assert_eq!(file.line_col(unit.primary_span().unwrap().start), (2, 13));
    // Columns on the first line do not count the byte-order mark.
    let file = SourceFile {
        name: "bom.gear",
        text: &bom,
    };
    assert_eq!(file.line_col(3 + 3), (1, 4));
}

fn gear_cli(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(args)
        .output()
        .expect("gear runs")
}

#[test]
fn a_byte_that_is_not_utf8_is_a_diagnostic_with_its_place() {
    let dir = std::env::temp_dir().join(format!("gear-input-limits-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("latin1.gear");
    std::fs::write(&path, b"param a = 1 mm\nparam b = 2 mm // 2 \xb5m\n").unwrap();
    let (_, out) = gear::check_path(&path, &Options::default()).unwrap();
    assert_eq!(out.diagnostics.len(), 1);
    assert_eq!(out.diagnostics[0].code, codes::INVALID_UTF8);
    let p = path.to_str().unwrap();
    for args in [vec!["check", p], vec!["fmt", "--check", p]] {
        let o = gear_cli(&args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(
            stderr.contains("E0002") && stderr.contains(":2:21"),
            "{stderr}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn overflowing_values_are_errors_where_they_overflow() {
    let text = "param t = 1e308 N*m * 10\nparam k = 1e300 GPa\n";
    let out = check_source(text, &Options::default());
    let spans: Vec<(&str, &str)> = out
        .diagnostics
        .iter()
        .filter(|d| d.is_error())
        .map(|d| {
            let s = d.primary_span().unwrap();
            (d.code.0, &text[s.start..s.end])
        })
        .collect();
    assert_eq!(spans, [("E0304", "1e308 N*m * 10"), ("E0304", "1e300 GPa")]);
}

#[test]
fn diff_of_a_file_with_itself_is_the_same() {
    for model in common::models() {
        let p = model.to_str().unwrap();
        let o = gear_cli(&["diff", p, p]);
        assert_eq!(
            o.status.code(),
            Some(0),
            "{p}: {}",
            String::from_utf8_lossy(&o.stdout)
        );
    }
    // The file that once passed with infinite values (and then differed from itself)
    // now fails check: diff prints the errors and refuses (exit 2, as for any model
    // with errors).
    let bad = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/bad/95_value_overflows.gear"
    );
    let o = gear_cli(&["diff", bad, bad]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("E0304"));
}

#[test]
fn template_substitution_keeps_the_depth_limit() {
    // Each expression is within the limit; the argument substituted 200 times into a
    // sum is not.
    let arg = vec!["1 mm"; 200].join(" + ");
    let body = vec!["x"; 200].join(" + ");
    let text = format!(
        "template t(x) {{\n  node n {{}}\n  bearing b {{ at = n  clearance = {body} }}\n}}\nuse t(x = ({arg}))\n"
    );
    let codes = codes_of(&text);
    assert!(codes.contains(&"E0740"), "{codes:?}");
}
