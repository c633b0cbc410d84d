//! Paper 000's primary-resonance branch (issue 13): `gear continue` on
//! `models/split_torque_face_gear.gear` (198 DOF, ten backlash meshes, Newmark, 100 points
//! per mesh cycle) over 8050-9500 rpm, against the brute-force sweep over the same speeds
//! on the model's own grid (100-15000 rpm in 400 speeds, steps of 14900/399 rpm), both
//! directions.
//!
//! The independent numbers are the sweep's group jumps, first read from the model's full
//! 400-speed sweep (docs/validation.md, "Forced response: the paper's 400-speed sweep"):
//! up 8838 -> 8876 rpm, down 8726 -> 8689 rpm. The test runs the sweep itself over
//! 7979-9511 rpm (grid steps 211-252), takes in each direction the jump of its
//! `summary.json` in which the most meshes jump together (nine up, eight down when this
//! test was written), checks they are those, and then that the
//! continued branch has a fold within one sweep step of each jump.
//!
//! The branch starts at 8050 rpm, not 8000: near 8022 rpm a multiplier of an undamped mode
//! of the model (about 7 times the mesh frequency there, |mu| = 1 to 2e-8) passes through
//! +1, where shooting's Jacobian `Phi - I` is singular and Newton stalls at a relative
//! residual of 1.2e-5 (docs/validation.md).
//!
//! **Session 9 it failed**: the branch stopped at 8098.55 rpm (E1092), long before the
//! folds, because the plain Newmark period map is discontinuous with `gap_damping = off`
//! (confirmed in session 10: `continuation::event_tests`). Session 10 made the shooting
//! map continuous (`dynamics::contact_fraction`); this test was not run to its end then
//! (docs/validation.md, "Paper 000's primary-resonance branch"). It is the acceptance
//! test of that target.
//!
//! `#[ignore]`d: a few minutes of CPU in release (README, "Longer runs"):
//! `cargo test --release --test continuation_paper000 -- --ignored --nocapture`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn gear(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_gear"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .expect("gear runs");
    assert!(
        out.status.success(),
        "gear {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

const MODEL: &str = "models/split_torque_face_gear.gear";
/// The model's sweep step (rpm): 100-15000 rpm in 400 speeds.
const STEP: f64 = 14900.0 / 399.0;

/// The group jump of `direction` in the sweep's `summary.json`: of the jumps `gear sweep`
/// finds between neighbouring steps, the one in which the most meshes jump together,
/// `(from, to)` in rpm.
fn group_jump(summary: &str, direction: &str) -> (f64, f64) {
    let v: serde_json::Value = serde_json::from_str(summary).expect("summary.json");
    let j = v["jumps"]
        .as_array()
        .expect("jumps")
        .iter()
        .filter(|j| j["direction"] == direction)
        .max_by_key(|j| j["meshes"].as_array().map_or(0, Vec::len))
        .expect("a jump");
    let rpm = |k: &str| j[k].as_f64().expect(k);
    (rpm("from"), rpm("to"))
}

/// The speeds (rpm) of the branch's folds in `continue.json`.
fn folds(json: &str) -> Vec<f64> {
    let v: serde_json::Value = serde_json::from_str(json).expect("continue.json");
    let mut out = Vec::new();
    for b in v["branches"].as_array().expect("branches") {
        for f in b["bifurcations"].as_array().expect("bifurcations") {
            if f["kind"] == "fold" {
                out.push(f["speed_rpm"].as_f64().expect("speed_rpm"));
            }
        }
    }
    out
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gear-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
#[ignore = "paper 000's branch and sweep: a few minutes of CPU in release"]
fn paper000_primary_resonance_folds_bracket_the_sweep_jumps() {
    let dir = scratch("p000-continue");
    let sweep = dir.join("sweep");
    let branch = dir.join("branch");
    let (from, to) = (100.0 + 211.0 * STEP, 100.0 + 252.0 * STEP);
    gear(&[
        "sweep",
        MODEL,
        "--from",
        &format!("{from}rpm"),
        "--to",
        &format!("{to}rpm"),
        "--steps",
        "42",
        "--direction",
        "both",
        "--out",
        sweep.to_str().expect("utf-8 path"),
    ]);
    let summary = std::fs::read_to_string(sweep.join("summary.json")).expect("summary.json");
    let up = group_jump(&summary, "up");
    let down = group_jump(&summary, "down");
    let near = |x: f64, y: f64| (x - y).abs() < 1.0;
    assert!(near(up.0, 8838.35) && near(up.1, 8875.69), "up jump {up:?}");
    assert!(
        near(down.0, 8726.32) && near(down.1, 8688.97),
        "down jump {down:?}"
    );
    gear(&[
        "continue",
        MODEL,
        "--param",
        "speed",
        "--from",
        "8050rpm",
        "--to",
        "9500rpm",
        "--integrator",
        "newmark",
        "--points-per-cycle",
        "100",
        "--max-points",
        "200",
        "--overlay",
        sweep.to_str().expect("utf-8 path"),
        "--out",
        branch.to_str().expect("utf-8 path"),
    ]);
    let json = std::fs::read_to_string(branch.join("continue.json")).expect("continue.json");
    let f = folds(&json);
    let brackets = |(a, b): (f64, f64)| {
        let (lo, hi) = (a.min(b) - STEP, a.max(b) + STEP);
        f.iter().any(|&x| lo <= x && x <= hi)
    };
    assert!(
        brackets(up),
        "no fold within a step of the up jump {up:?}: folds {f:?}"
    );
    assert!(
        brackets(down),
        "no fold within a step of the down jump {down:?}: folds {f:?}"
    );
    let _ = std::fs::remove_dir_all(Path::new(&dir));
}
