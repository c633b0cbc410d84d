//! Table files named by a model (`stiffness = table(file = "...")`,
//! `error = table(file = "...")`): read relative to the model file, validated, and kept
//! in the model. This is the one check that touches the file system, so it runs
//! separately from the pure checker (`check_path` calls both).

use crate::diagnostics::{codes, Diagnostic};
use crate::model::{Model, Table, Value};
use std::path::Path;

/// Load and validate every table the model names.
pub fn load_tables(model: &mut Model, base_dir: &Path) -> Vec<Diagnostic> {
    let mut diags = Vec::new();
    let mut wanted = Vec::new();
    for it in model.items.values() {
        for (prop, c) in &it.props {
            if let Value::Call { name, args } = &c.value {
                if name == "table" {
                    if let Some(f) = args.get("file") {
                        if let Value::Str(s) = &f.value {
                            wanted.push((
                                s.clone(),
                                f.span,
                                format!("`{prop}` of {} `{}`", it.kind, it.name),
                                prop == "stiffness",
                            ));
                        }
                    }
                }
            }
        }
    }
    for (file, span, place, positive) in wanted {
        if model.tables.contains_key(&file) {
            continue;
        }
        let path = base_dir.join(&file);
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) => {
                diags.push(
                    Diagnostic::error(
                        codes::TABLE_FILE,
                        format!("cannot read table `{file}` for {place}: {e}"),
                    )
                    // The path as written: an absolute path would make the message (and its
                    // snapshot) depend on where the repository lives.
                    .primary(span, "cannot open this file")
                    .help("table paths are relative to the directory of the model file"),
                );
                continue;
            }
        };
        match parse_table(&text, positive) {
            Ok(t) => {
                model.tables.insert(file, t);
            }
            Err((line, why)) => diags.push(
                Diagnostic::error(codes::TABLE_FILE, format!("table `{file}` line {line}: {why}"))
                    .primary(span, "this table")
                    .help("a table has two columns, the mesh-cycle fraction in [0, 1), increasing, and the value in SI units; `#` starts a comment"),
            ),
        }
    }
    diags
}

/// Two numeric columns separated by commas or whitespace; `#` comments and one header
/// line allowed.
pub(crate) fn parse_table(text: &str, positive: bool) -> Result<Table, (usize, String)> {
    let mut t = Table::default();
    let mut header_seen = false;
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let cols: Vec<&str> = line
            .split(|c: char| c == ',' || c.is_whitespace())
            .filter(|s| !s.is_empty())
            .collect();
        let nums: Option<Vec<f64>> = cols.iter().map(|c| c.parse::<f64>().ok()).collect();
        let Some(nums) = nums else {
            if !header_seen && t.x.is_empty() {
                header_seen = true;
                continue;
            }
            return Err((i + 1, format!("`{line}` is not two numbers")));
        };
        if nums.len() != 2 {
            return Err((i + 1, format!("expected 2 columns, found {}", nums.len())));
        }
        let (x, y) = (nums[0], nums[1]);
        if !(0.0..1.0).contains(&x) {
            return Err((i + 1, format!("mesh-cycle fraction {x} is outside [0, 1)")));
        }
        if t.x.last().is_some_and(|&p| x <= p) {
            return Err((i + 1, format!("fraction {x} does not increase")));
        }
        if !y.is_finite() || (positive && y <= 0.0) {
            return Err((
                i + 1,
                format!(
                    "value {y} is not {}",
                    if positive {
                        "a positive stiffness"
                    } else {
                        "finite"
                    }
                ),
            ));
        }
        t.x.push(x);
        t.y.push(y);
    }
    if t.x.len() < 2 {
        return Err((
            text.lines().count().max(1),
            "a table needs at least two rows".into(),
        ));
    }
    Ok(t)
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn reads_csv_with_header_and_comments() {
        let t = parse_table(
            "# HTE of paper 004\nfraction,error\n0, 1e-6\n0.5, -1e-6 # mid\n",
            false,
        )
        .unwrap();
        assert_eq!(t.x, vec![0.0, 0.5]);
        assert_eq!(t.y, vec![1e-6, -1e-6]);
    }
    #[test]
    fn rejects_bad_rows() {
        assert_eq!(parse_table("0,1\n0,2\n", false).unwrap_err().0, 2);
        assert!(parse_table("0,1\n1.5,2\n", false).is_err());
        assert!(parse_table("0,-1\n0.5,2\n", true).is_err());
        assert!(parse_table("0,1\n", false).is_err());
    }
}
