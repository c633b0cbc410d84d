//! `gear continue` through the binary: a shooting that really does not converge (E1091)
//! and what the user sees of it, and `--switch` on a period doubling.

use std::process::Command;

fn gear() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gear"))
}

fn model(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn a_period_three_orbit_where_none_exists_is_e1091_and_writes_nothing() {
    // tests/sweep_models/sdof_backlash.gear at zeta = 0.01 and Omega = 2: inside the
    // principal parametric tongue the motion that settles is period-2 (the period-1
    // orbit is unstable there, multiplier beyond -1). Asked for a period-3 orbit, Newton's
    // method from the settled state (100 periods of 3 mesh periods) wanders and does not
    // reach its tolerance in 30 iterations: a real non-convergence, not a rendered one.
    let dir = std::env::temp_dir().join(format!("gear-e1091-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = gear()
        .args([
            "continue",
            &model("tests/sweep_models/sdof_backlash.gear"),
            "--param",
            "Omega",
            "--from",
            "2.0",
            "--to",
            "2.2",
            "--period",
            "3",
            "--set",
            "zeta=0.01",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert!(
        stderr.contains("error[E1091]: no periodic orbit found at Omega = 2.000000")
            && stderr.contains("did not converge in 30 iterations"),
        "{stderr}"
    );
    assert!(
        stderr.contains("the last relative residual was"),
        "{stderr}"
    );
    assert!(
        stderr.contains("help: start nearer the orbit") && stderr.contains("--period"),
        "{stderr}"
    );
    // Nothing written: not the directory, not a partial file.
    assert!(!dir.exists(), "{} was created", dir.display());
    // The same model asked for the period it settles on converges.
    let ok = gear()
        .args([
            "continue",
            &model("tests/sweep_models/sdof_backlash.gear"),
            "--param",
            "Omega",
            "--from",
            "2.0",
            "--to",
            "2.01",
            "--period",
            "2",
            "--max-points",
            "2",
            "--set",
            "zeta=0.01",
        ])
        .output()
        .unwrap();
    assert_eq!(
        ok.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
}

#[test]
fn switch_writes_the_period_two_branch_beside_the_first() {
    // The oscillator above at zeta = 0.02: the period-1 branch over Omega 2.0-2.2 has
    // one period doubling (near 2.090, the top of the parametric tongue) and `--switch`
    // follows the period-2 branch it sheds (the orbits and the numbers are checked in
    // src/continuation/switch/tests.rs; here what the user gets).
    let dir = std::env::temp_dir().join(format!("gear-switch-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = gear()
        .args([
            "continue",
            &model("tests/sweep_models/sdof_backlash.gear"),
            "--param",
            "Omega",
            "--from",
            "2.0",
            "--to",
            "2.2",
            "--set",
            "zeta=0.02",
            "--switch",
            "--out",
        ])
        .arg(&dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        stdout.contains("branch 1 (switched from branch 0 at its period-doubling at Omega = 2.0"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("continue.json")).unwrap()).unwrap();
    let branches = json["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 2, "{json}");
    assert_eq!(branches[0]["period"], 1);
    assert_eq!(branches[1]["period"], 2);
    let j = branches[1]["from"]["bifurcation"].as_u64().unwrap() as usize;
    assert_eq!(branches[0]["bifurcations"][j]["kind"], "period-doubling");
    assert!(branches[1]["points"].as_array().unwrap().len() > 5);
    let csv = std::fs::read_to_string(dir.join("points.csv")).unwrap();
    assert!(csv.starts_with("branch,period,point,Omega,"), "{csv}");
    assert!(csv.lines().any(|l| l.starts_with("1,2,")), "{csv}");
    let svg = std::fs::read_to_string(dir.join("rms_dte.svg")).unwrap();
    assert!(
        svg.contains("mesh (period 2)") && svg.contains("period-doubled"),
        "legend"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn kahraman_switched_branch_has_no_fold_where_the_parameter_does_not_turn() {
    // models/kahraman_spur.gear over frequency ratio 0.635-0.65 (RK4, 100 steps per
    // period): the period-1 branch's period doubling at 0.643618 sheds a period-2 branch
    // that is first a family at fixed ratio (the in-contact system is linear: the orbits
    // x* + a v for every a) and, once the mesh starts to open (grazing), runs down in
    // ratio. Its parameter never turns back, so no point of it is a fold. Before
    // session 10 a fold marker was printed at 0.643618 (multiplier 1.04023) where the
    // tangent's parameter part, round-off of either sign along the fixed-ratio family,
    // met the branch's downward run after the grazing point.
    let out = gear()
        .args([
            "continue",
            &model("models/kahraman_spur.gear"),
            "--param",
            "frequency_ratio",
            "--from",
            "0.635",
            "--to",
            "0.65",
            "--switch",
            "--json",
        ])
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let json: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let branches = json["branches"].as_array().unwrap();
    assert_eq!(branches.len(), 2, "{json}");
    let pd =
        &branches[0]["bifurcations"][branches[1]["from"]["bifurcation"].as_u64().unwrap() as usize];
    assert_eq!(pd["kind"], "period-doubling");
    assert!(
        (pd["value"].as_f64().unwrap() - 0.643618).abs() < 1e-6,
        "{pd}"
    );
    let values: Vec<f64> = branches[1]["points"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["value"].as_f64().unwrap())
        .collect();
    assert!(values.len() > 5, "{values:?}");
    // The independent check: the parameter along the branch is monotone (to 1e-8, the
    // corrector's wander along the fixed-ratio family) and it reaches the range's end.
    for w in values.windows(2) {
        assert!(w[1] <= w[0] + 1e-8, "{values:?}");
    }
    assert!(
        (values[values.len() - 1] - 0.635).abs() < 1e-9,
        "{values:?}"
    );
    let kinds: Vec<&str> = branches[1]["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["kind"].as_str().unwrap())
        .collect();
    assert!(!kinds.contains(&"fold"), "{kinds:?}");
    // The grazing point is still reported, with the mesh named.
    let grazing = branches[1]["bifurcations"]
        .as_array()
        .unwrap()
        .iter()
        .find(|b| b["kind"] == "grazing")
        .unwrap_or_else(|| panic!("{kinds:?}"));
    assert_eq!(grazing["mesh"], "spur_mesh", "{grazing}");
}

#[test]
fn an_overlay_of_a_sweep_over_another_parameter_or_scale_is_refused_before_the_branch() {
    // A sweep of the oscillator over frequency_ratio (3 steps, 10 cycles), then a branch
    // over zeta with that sweep as --overlay: its steps (0.5-1.3) would be drawn on the
    // zeta axis (0.04-0.06). Before session 10 they were, silently. Likewise a sweep in
    // metres under a --dimensionless branch (the scales differ by the half backlash).
    let base = std::env::temp_dir().join(format!("gear-overlay-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let sweep = base.join("sweep");
    let ok = gear()
        .args([
            "sweep",
            &model("tests/sweep_models/sdof_backlash.gear"),
            "--param",
            "frequency_ratio",
            "--from",
            "0.9",
            "--to",
            "1.1",
            "--steps",
            "3",
            "--cycles",
            "10",
            "--integrator",
            "rk4",
            "--out",
        ])
        .arg(&sweep)
        .output()
        .unwrap();
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let branch = base.join("branch");
    let run = |extra: &[&str]| {
        gear()
            .args(["continue", &model("tests/sweep_models/sdof_backlash.gear")])
            .args(extra)
            .args(["--max-points", "3", "--overlay"])
            .arg(&sweep)
            .arg("--out")
            .arg(&branch)
            .output()
            .unwrap()
    };
    let out = run(&["--param", "zeta", "--from", "0.04", "--to", "0.06"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("is over `frequency_ratio`, the branch over `zeta`")
            && stderr.contains("a sweep over zeta"),
        "{stderr}"
    );
    assert!(!branch.exists());
    let out = run(&[
        "--param",
        "frequency_ratio",
        "--from",
        "0.9",
        "--to",
        "1.1",
        "--dimensionless",
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("give --dimensionless to both or to neither"),
        "{stderr}"
    );
    assert!(!branch.exists());
    // The same parameter and scale is drawn: the sweep's 3 x 2 steps are grey dots.
    let out = run(&["--param", "frequency_ratio", "--from", "0.9", "--to", "1.1"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let svg = std::fs::read_to_string(branch.join("rms_dte.svg")).unwrap();
    assert!(svg.contains("up sweep (mesh)"), "legend");
    let _ = std::fs::remove_dir_all(&base);
}
