//! `reduction = craig_bampton(modes = N)` through the binary (issue 16): a shortened
//! sweep of paper 000's split-torque model, reduced and full, gives the same RMS DTE at
//! its periodic steps to 0.5 %, and the run states what the reduction keeps.

use std::path::{Path, PathBuf};
use std::process::Command;

const MODEL: &str = "models/split_torque_face_gear.gear";

/// The split-torque model with `line` added to its `model` block, written to `dir`.
fn with_model_line(dir: &Path, name: &str, line: &str) -> PathBuf {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(MODEL))
        .expect("the shipped model");
    let anchor = "  speed = speed\n}";
    assert!(text.contains(anchor), "the model block of {MODEL} changed");
    let path = dir.join(name);
    std::fs::write(&path, text.replacen(anchor, &format!("  speed = speed\n  {line}\n}}"), 1))
        .unwrap();
    path
}

fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gear_reduction_{tag}_{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn gear(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(args)
        .output()
        .expect("gear runs")
}

/// `(motion, [rms_dte_m per mesh])` of every step of the first run.
fn steps(json: &serde_json::Value) -> Vec<(String, Vec<f64>)> {
    json["runs"][0]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| {
            let rms = s["meshes"]
                .as_array()
                .unwrap()
                .iter()
                .map(|m| m["rms_dte_m"].as_f64().unwrap())
                .collect();
            (s["motion"].as_str().unwrap().to_string(), rms)
        })
        .collect()
}

#[test]
fn craig_bampton_sweep_of_the_split_torque_model_keeps_the_rms_within_half_a_percent() {
    let dir = temp_dir("sweep");
    let full = with_model_line(&dir, "full.gear", "reduction = none");
    let reduced = with_model_line(&dir, "reduced.gear", "reduction = craig_bampton(modes = 80)");
    // Five speeds around the model's operating speed, the model's own step (100 points
    // per mesh cycle, Newmark), continuation from step to step.
    let args = |file: &Path| {
        let f = file.to_str().unwrap().to_string();
        vec![
            "sweep".to_string(),
            f,
            "--from".into(),
            "6000rpm".into(),
            "--to".into(),
            "10000rpm".into(),
            "--steps".into(),
            "5".into(),
            "--cycles".into(),
            "150".into(),
            "--discard".into(),
            "100".into(),
            "--json".into(),
        ]
    };
    let run = |file: &Path| {
        let a = args(file);
        let out = gear(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (json, String::from_utf8_lossy(&out.stderr).to_string())
    };
    let (jf, _) = run(&full);
    let (jr, stderr) = run(&reduced);
    assert!(jf.get("reduction").is_none(), "no key without a reduction");
    let est = &jr["reduction"];
    assert_eq!(est["method"], "craig_bampton(80)");
    // 39 boundary DOFs (those the ten meshes and the four torques touch) + 80 modes.
    assert_eq!(
        (&est["full_dofs"], &est["reduced_dofs"], &est["boundary_dofs"]),
        (&198.into(), &119.into(), &39.into())
    );
    // Measured 3.5e-2 (at 21.9 kHz, near the 22.7 kHz the comparison stops at).
    assert!(est["max_relative_error"].as_f64().unwrap() < 0.05, "{est}");
    assert!(stderr.contains("reduction craig_bampton(80):"), "{stderr}");
    let (sf, sr) = (steps(&jf), steps(&jr));
    let mut periodic = 0;
    for ((mf, rf), (mr, rr)) in sf.iter().zip(&sr) {
        assert_eq!(mf, mr, "motion class");
        if mf != "periodic" {
            continue;
        }
        periodic += 1;
        for (a, b) in rf.iter().zip(rr) {
            assert!((a - b).abs() <= 0.005 * a.abs(), "rms {b} vs full {a}");
        }
    }
    assert!(periodic >= 2, "{sf:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_mode_count_out_of_range_is_e1041_on_the_setting() {
    let dir = temp_dir("count");
    let file = with_model_line(&dir, "m.gear", "reduction = craig_bampton(modes = 5000)");
    let out = gear(&["simulate", file.to_str().unwrap(), "--cycles", "2"]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("E1041"), "{stderr}");
    assert!(stderr.contains("5000 modes asked for"), "{stderr}");
    assert!(stderr.contains("reduction = craig_bampton"), "the source line: {stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
