//! `reduction = craig_bampton(modes = N)` through the binary (issue 16): paper 000's
//! split-torque model at its operating speed, reduced and full, gives the same RMS DTE to
//! 0.5 %, and the run states what the reduction keeps.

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
    std::fs::write(
        &path,
        text.replacen(anchor, &format!("  speed = speed\n  {line}\n}}"), 1),
    )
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

/// `gear simulate --json` of `file` at the model's speed (8000 rpm), 500 mesh cycles, the
/// last 100 kept: the JSON and stderr.
fn simulate(file: &Path) -> (serde_json::Value, String) {
    let out = gear(&[
        "simulate",
        file.to_str().unwrap(),
        "--cycles",
        "500",
        "--keep",
        "100",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json = serde_json::from_slice(&out.stdout).unwrap();
    (json, String::from_utf8_lossy(&out.stderr).to_string())
}

fn rms(json: &serde_json::Value) -> Vec<f64> {
    json["meshes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m["rms_dte_m"].as_f64().unwrap())
        .collect()
}

/// The full model's RMS DTE is the reference. Keeping every interior mode is a change of
/// coordinates (the same RMS to round-off); 80 of the 159 interior modes keep every mesh's
/// RMS within 0.5 % (measured 0.14 %; 20 modes give 3.7 %, docs/performance.md).
#[test]
fn craig_bampton_of_the_split_torque_model_keeps_the_rms_dte() {
    let dir = temp_dir("simulate");
    let full = with_model_line(&dir, "full.gear", "reduction = none");
    let (jf, _) = simulate(&full);
    assert!(jf.get("reduction").is_none(), "no key without a reduction");
    for (modes, tolerance) in [(159, 1e-8), (80, 5e-3)] {
        let file = with_model_line(
            &dir,
            &format!("cb{modes}.gear"),
            &format!("reduction = craig_bampton(modes = {modes})"),
        );
        let (jr, stderr) = simulate(&file);
        let est = &jr["reduction"];
        assert_eq!(est["method"], format!("craig_bampton({modes})"));
        // 39 boundary DOFs (those the ten meshes and the four torques touch) + the modes.
        assert_eq!(
            (
                &est["full_dofs"],
                &est["reduced_dofs"],
                &est["boundary_dofs"]
            ),
            (&198.into(), &(39 + modes).into(), &39.into())
        );
        assert!(
            stderr.contains(&format!(
                "reduction craig_bampton({modes}): {} of 198 DOF",
                39 + modes
            )),
            "{stderr}"
        );
        for (a, b) in rms(&jf).iter().zip(rms(&jr)) {
            assert!(
                (a - b).abs() <= tolerance * a.abs(),
                "{modes} modes: rms {b} vs full {a}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_mode_count_out_of_range_is_e1041_on_the_setting() {
    let dir = temp_dir("count");
    let file = with_model_line(&dir, "m.gear", "reduction = craig_bampton(modes = 5000)");
    let out = gear(&[
        "simulate",
        file.to_str().unwrap(),
        "--cycles",
        "10",
        "--keep",
        "5",
    ]);
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("E1041"), "{stderr}");
    assert!(stderr.contains("5000 modes asked for"), "{stderr}");
    assert!(
        stderr.contains("reduction = craig_bampton"),
        "the source line: {stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
