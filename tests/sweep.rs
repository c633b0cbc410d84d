//! Continuation sweeps (issue 5).
//!
//! - Single backlash oscillator of paper 004 (Samani, Molaie, Pellicano 2019, eq. 4d)
//!   against the independent reference `tests/data/sdof_backlash_sweep.json`
//!   (fixed-step RK4 in Python, 200 steps per period), written as
//!   `tests/sweep_models/sdof_backlash.gear`.
//! - A linear single-DOF mesh excited by a harmonic transmission error: the DTE
//!   `delta = x - e` obeys `m delta'' + c delta' + k delta = F + m Omega^2 E cos(Omega t)`,
//!   so `|delta| = Omega^2 E / sqrt((1 - Omega^2)^2 + (2 zeta Omega)^2)` (m = k = 1,
//!   any vibration text, e.g. Inman, Engineering Vibration, base excitation).
//! - Serial and parallel `both` sweeps identical; JSON keys of issue 5; `--resume`.

use gear::pipeline::Compiled;
use gear::sweep::{run_sweep, Direction, SweepParam, SweepResult, SweepSpec};
use std::path::{Path, PathBuf};

fn model(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/sweep_models")
        .join(name)
}

/// The independent Python reference (see `tests/data/README.md`), in the repository.
fn reference() -> serde_json::Value {
    let p = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/sdof_backlash_sweep.json"
    );
    let text = std::fs::read_to_string(p).expect("tests/data/sdof_backlash_sweep.json");
    serde_json::from_str(&text).expect("reference JSON")
}

/// The reference grid (Omega 0.1..2.5, 300 values), steps `lo..=hi` of it.
fn grid_spec(lo: usize, hi: usize, direction: Direction) -> SweepSpec {
    let h = 2.4 / 299.0;
    SweepSpec {
        param: SweepParam::FrequencyRatio,
        from: 0.1 + lo as f64 * h,
        to: 0.1 + hi as f64 * h,
        steps: hi - lo + 1,
        direction,
        cycles: 100,
        discard: 50,
        points_per_cycle: 100,
        integrator: gear::simulate::Integrator::Rk4,
        ..SweepSpec::default()
    }
}

/// The model file at `path`, compiled.
fn compiled(path: &Path) -> Compiled {
    Compiled::from_path(path, &gear::Options::default())
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .unwrap_or_else(|f| panic!("{}: {:?}", path.display(), f.diagnostics))
}

fn sweep(name: &str, spec: &SweepSpec) -> SweepResult {
    run_sweep(&compiled(&model(name)), spec, None, &|_| {}).unwrap_or_else(|e| panic!("{e}"))
}

fn ref_steps<'a>(r: &'a serde_json::Value, dir: &str) -> &'a Vec<serde_json::Value> {
    r["directions"][dir]["steps"].as_array().unwrap()
}

fn jump(res: &SweepResult, dir: &str) -> Option<(f64, f64)> {
    res.jumps
        .iter()
        .find(|j| j.direction == dir)
        .map(|j| (j.from, j.to))
}

/// Coarse version (a few seconds): steps 60..140 of the reference grid (Omega 0.58 to
/// 1.22), up and down. The forward jump up at 0.903 -> 0.911 is found at the same
/// step; the curves agree within 1% wherever the mesh keeps contact (both directions)
/// and on the contact-loss branch of the up sweep within 3%.
#[test]
fn sdof_backlash_forward_jump_and_curves() {
    let r = reference();
    let (lo, hi) = (60, 140);
    let res = sweep("sdof_backlash.gear", &grid_spec(lo, hi, Direction::Both));
    let fj = &r["directions"]["forward"]["jumps"][0];
    let (a, b) = jump(&res, "up").expect("an up jump");
    let h = 2.4 / 299.0;
    assert!(
        (a - fj["from_x"].as_f64().unwrap()).abs() <= h * 1.01,
        "up jump from {a}"
    );
    assert!(
        (b - fj["to_x"].as_f64().unwrap()).abs() <= h * 1.01,
        "up jump to {b}"
    );
    for (run, dir) in res.runs.iter().zip(["forward", "backward"]) {
        let rs = ref_steps(&r, dir);
        let rs: Vec<&serde_json::Value> = if dir == "forward" {
            rs[lo..=hi].iter().collect()
        } else {
            rs[299 - hi..=299 - lo].iter().collect()
        };
        for (s, rf) in run.steps.iter().zip(rs) {
            assert!((s.value - rf["Omega"].as_f64().unwrap()).abs() < 1e-9);
            let want = rf["rms_ac"].as_f64().unwrap();
            let got = s.meshes[0].rms_dte_m;
            let loss = rf["contact_loss"].as_bool().unwrap();
            let tol = if !loss {
                0.01
            } else if dir == "forward" {
                0.03
            } else {
                continue; // see sdof_backlash_backward_jump
            };
            // The down sweep holds the upper branch to 0.71 (sdof_backlash_backward_jump).
            if dir == "backward" && (0.70..0.84).contains(&s.value) {
                continue;
            }
            assert!(
                (got - want).abs() <= tol * want,
                "{dir} Omega {}: rms {got} vs reference {want}",
                s.value
            );
        }
    }
}

/// The backward jump down near 0.838 -> 0.830 and the contact-loss branch within 1%.
/// Fails today: with backlash, `simulate::dynamic_model` applies the mesh damping only
/// in contact (`DampingMode::InContact`), while eq. (4d) writes `2 zeta lam'`
/// unconditionally; the down sweep then stays on the upper branch to 0.71. With the
/// damping acting in the gap too, both jumps are found at the reference's steps and
/// the whole curve agrees within 0.03% (checked by hand).
#[test]
fn sdof_backlash_backward_jump() {
    let r = reference();
    let res = sweep("sdof_backlash.gear", &grid_spec(0, 299, Direction::Both));
    let bj = &r["directions"]["backward"]["jumps"][0];
    let (a, b) = jump(&res, "down").expect("a down jump");
    let h = 2.4 / 299.0;
    assert!(
        (a - bj["from_x"].as_f64().unwrap()).abs() <= h * 1.01,
        "down jump from {a}"
    );
    assert!(
        (b - bj["to_x"].as_f64().unwrap()).abs() <= h * 1.01,
        "down jump to {b}"
    );
    for (run, dir) in res.runs.iter().zip(["forward", "backward"]) {
        for (s, rf) in run.steps.iter().zip(ref_steps(&r, dir)) {
            let want = rf["rms_ac"].as_f64().unwrap();
            let got = s.meshes[0].rms_dte_m;
            assert!(
                (got - want).abs() <= 0.01 * want,
                "{dir} {}: {got} vs {want}",
                s.value
            );
        }
    }
}

#[test]
fn no_continuation_steps_in_parallel_equal_one_step_sweeps() {
    // Without continuation the steps are independent and run several at a time
    // (sweep::run_direction); each must equal the same value swept alone, from the
    // static equilibrium, and come back in order.
    // One direction at a time: each gets every core (`available_parallelism`), so on a
    // machine with more than one the batch path is taken.
    let spec = |direction| SweepSpec {
        continuation: false,
        ..grid_spec(95, 103, direction)
    };
    let up = sweep("sdof_backlash.gear", &spec(Direction::Up))
        .runs
        .remove(0);
    let down = sweep("sdof_backlash.gear", &spec(Direction::Down))
        .runs
        .remove(0);
    for run in [&up, &down] {
        assert_eq!(run.steps.len(), 9);
        for (k, st) in run.steps.iter().enumerate() {
            assert_eq!(st.index, k);
            let one = sweep(
                "sdof_backlash.gear",
                &SweepSpec {
                    from: st.value,
                    to: st.value,
                    steps: 1,
                    ..spec(Direction::Up)
                },
            );
            assert_eq!(one.runs[0].steps[0].meshes, st.meshes, "value {}", st.value);
        }
    }
    // Up and down visit the same values: the same results, in reverse order.
    for (a, b) in up.steps.iter().zip(down.steps.iter().rev()) {
        assert_eq!(a.meshes, b.meshes);
    }
}

#[test]
fn both_directions_in_parallel_equal_serial_runs() {
    let spec = grid_spec(90, 110, Direction::Both);
    let both = sweep("sdof_backlash.gear", &spec);
    let up = sweep(
        "sdof_backlash.gear",
        &SweepSpec {
            direction: Direction::Up,
            ..spec.clone()
        },
    );
    let down = sweep(
        "sdof_backlash.gear",
        &SweepSpec {
            direction: Direction::Down,
            ..spec
        },
    );
    assert_eq!(both.runs.len(), 2);
    assert_eq!(both.runs[0], up.runs[0]);
    assert_eq!(both.runs[1], down.runs[0]);
    let j = |r: &SweepResult| serde_json::to_string(&r.runs).unwrap();
    assert_eq!(
        j(&both),
        format!(
            "[{},{}]",
            &j(&up)[1..j(&up).len() - 1],
            &j(&down)[1..j(&down).len() - 1]
        )
    );
}

#[test]
fn linear_sweep_matches_the_analytic_frequency_response() {
    let spec = SweepSpec {
        param: SweepParam::Param("Omega".into()),
        from: 0.3,
        to: 2.0,
        steps: 18,
        cycles: 150,
        discard: 100,
        integrator: gear::simulate::Integrator::Rk4,
        ..SweepSpec::default()
    };
    let res = sweep("sdof_linear.gear", &spec);
    let (zeta, e) = (0.05, 0.01);
    for s in &res.runs[0].steps {
        let w = s.value;
        let amp = w * w * e / ((1.0 - w * w).powi(2) + (2.0 * zeta * w).powi(2)).sqrt();
        let want = amp / 2f64.sqrt();
        let got = s.meshes[0].rms_dte_m;
        assert!(
            (got - want).abs() <= 0.01 * want,
            "Omega {w}: {got} vs {want}"
        );
        assert_eq!(s.meshes[0].motion, gear::post::Motion::Period(1));
    }
    assert!(res.jumps.is_empty(), "{:?}", res.jumps);
}

fn gear_cmd() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
}

#[test]
fn json_has_the_keys_of_issue_5() {
    let out = gear_cmd()
        .arg("sweep")
        .arg(model("sdof_backlash.gear"))
        .args([
            "--param",
            "frequency_ratio",
            "--from",
            "0.85",
            "--to",
            "0.95",
        ])
        .args([
            "--steps",
            "6",
            "--direction",
            "both",
            "--cycles",
            "60",
            "--discard",
            "40",
        ])
        .args(["--integrator", "rk4"])
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["param"], "frequency_ratio");
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    assert_eq!(runs[0]["direction"], "up");
    assert_eq!(runs[1]["direction"], "down");
    let step = &runs[0]["steps"][0];
    assert!(step["value"].is_f64());
    let m = &step["meshes"][0];
    for k in ["name", "rms_dte_m", "p2p_dte_m", "motion", "poincare_dte_m"] {
        assert!(m.get(k).is_some(), "missing {k} in {m}");
    }
    assert!(m["motion"].as_str().unwrap().starts_with("period-"));
    // The system's class (one mesh: the mesh's).
    assert_eq!(step["motion"], m["motion"]);
    assert!(v["jumps"].is_array());
    for j in v["jumps"].as_array().unwrap() {
        for k in ["direction", "from", "to", "meshes"] {
            assert!(j.get(k).is_some());
        }
    }
}

#[test]
fn resume_continues_an_interrupted_csv() {
    let dir = std::env::temp_dir().join(format!("gear_sweep_resume_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |extra: &[&str]| {
        let o = gear_cmd()
            .arg("sweep")
            .arg(model("sdof_backlash.gear"))
            .args([
                "--param",
                "Omega",
                "--from",
                "0.8",
                "--to",
                "1.0",
                "--steps",
                "9",
                "--direction",
                "up",
            ])
            .args(["--cycles", "60", "--discard", "40", "--integrator", "rk4"])
            .arg("--out")
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[]);
    let csv = dir.join("sweep.csv");
    let full = std::fs::read_to_string(&csv).unwrap();
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    assert_eq!(full.lines().count(), 10);
    // Interrupt after step 4: keep the header and 4 rows, plus half a line.
    let lines: Vec<&str> = full.lines().collect();
    let cut = format!("{}\n{}", lines[..5].join("\n"), &lines[5][..10]);
    std::fs::write(&csv, cut).unwrap();
    std::fs::remove_file(dir.join("summary.json")).unwrap();
    run(&["--resume"]);
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), full);
    assert_eq!(
        std::fs::read_to_string(dir.join("summary.json")).unwrap(),
        summary
    );
    for f in ["rms.svg", "bifurcation_mesh.svg", "poincare.csv"] {
        assert!(dir.join(f).exists(), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--lyapunov` on the SDOF backlash oscillator (zeta = 0.05, omega_n = 1), Newmark and
/// RK4. On a period-1 orbit that never leaves contact, the variational equation is the
/// damped Hill equation `d'' + 2 zeta d' + k(tau) d = 0`; outside its instability
/// tongues the two Floquet multipliers are a complex pair with `|mu|^2 = det =
/// exp(-2 zeta T)` (Liouville: the trace of the Jacobian is `-2 zeta`), so the largest
/// exponent is exactly `-zeta` per unit time, `-2 pi zeta / Omega` per period
/// (Nayfeh and Mook, Nonlinear Oscillations, 1979, sec. 5.2; Floquet theory). The
/// twin estimate over 50 periods must be within 3% of it; steps with contact loss must
/// be negative too (stable period-1 orbits). Without the rigid-body projection the
/// free rotation of the torque-balanced pair would hold the estimate near zero.
#[test]
fn lyapunov_of_period_1_steps_is_minus_zeta_per_unit_time() {
    for integrator in [
        gear::simulate::Integrator::Rk4,
        gear::simulate::Integrator::Newmark,
    ] {
        let spec = SweepSpec {
            param: SweepParam::FrequencyRatio,
            from: 0.3,
            to: 1.2,
            steps: 10,
            cycles: 100,
            discard: 50,
            integrator,
            lyapunov: true,
            ..SweepSpec::default()
        };
        let res = sweep("sdof_backlash.gear", &spec);
        let mut in_contact = 0;
        for s in &res.runs[0].steps {
            let m = &s.meshes[0];
            assert_eq!(m.motion, gear::post::Motion::Period(1), "{}", s.value);
            assert_eq!(s.lyapunov_method.as_deref(), Some("benettin"));
            let l = m.lyapunov_per_period.expect("exponent");
            let want = -2.0 * std::f64::consts::PI * 0.05 / s.value;
            assert!(l < -0.1, "Omega {}: {l}", s.value);
            if m.contact.open == 0.0 && m.contact.back == 0.0 {
                in_contact += 1;
                assert!(
                    (l - want).abs() <= 0.03 * want.abs(),
                    "{integrator:?} Omega {}: {l} vs {want}",
                    s.value
                );
            }
        }
        assert!(in_contact >= 8, "{in_contact} steps in contact");
    }
}

/// The forced Duffing oscillator `x'' + delta x' - x + x^3 = gamma cos(w t)` of
/// tests/post.rs (Guckenheimer and Holmes 1983, sec. 2.2: chaotic at delta 0.3,
/// gamma 0.5, w 1.2; period-1 in one well at gamma 0.1), written as the relative
/// coordinate `x = q1 - q2` of two unit masses joined by the Duffing spring — a
/// drivetrain with a free rigid-body motion `q1 + q2`, as the sweep sees one — and
/// driven by the sweep's estimator (Benettin with the rigid motion projected out,
/// renormalised once per period). Chaotic: positive per period, and the sweep's
/// classification with it says chaotic; periodic: the sum of the exponents of the
/// relative motion is `-delta` (Liouville) and on the stable focus-like orbit both are
/// `-delta / 2 = -0.15` per unit time, and the classification says period-1. Without
/// the projection the neutral rigid direction hides the negative exponent.
#[test]
fn duffing_through_the_sweep_estimator() {
    use gear::post::{
        classify_motion, lyapunov_benettin, lyapunov_benettin_projected, poincare_points,
        window_stats, BenettinOptions, ClassifyOptions, Motion, MotionInput, PoincareOptions,
    };
    let run = |gamma: f64, project: bool| -> (f64, Motion) {
        let (delta, w) = (0.3, 1.2);
        // State (q1, q2, v1, v2); unit masses, spring force f(x) = -x + x^3 on q1,
        // opposite on q2, damping delta on the relative velocity (force split so that
        // x'' = -delta x' + x - x^3 + gamma cos(w t)).
        let f = |t: f64, s: &[f64; 4]| -> [f64; 4] {
            let x = s[0] - s[1];
            let xv = s[2] - s[3];
            let g = 0.5 * (-delta * xv + x - x * x * x + gamma * (w * t).cos());
            [s[2], s[3], g, -g]
        };
        let per = 200usize;
        let period = 2.0 * std::f64::consts::PI / w;
        let h = period / per as f64;
        let rk4 = |t: f64, y: &mut [f64]| {
            let s = [y[0], y[1], y[2], y[3]];
            let add = |a: &[f64; 4], k: &[f64; 4], c: f64| {
                [
                    a[0] + c * k[0],
                    a[1] + c * k[1],
                    a[2] + c * k[2],
                    a[3] + c * k[3],
                ]
            };
            let k1 = f(t, &s);
            let k2 = f(t + h / 2.0, &add(&s, &k1, h / 2.0));
            let k3 = f(t + h / 2.0, &add(&s, &k2, h / 2.0));
            let k4 = f(t + h, &add(&s, &k3, h));
            for i in 0..4 {
                y[i] = s[i] + h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
            }
        };
        // Transient of 100 periods, then the record for the Poincare set (x, v).
        let mut y = vec![0.5, -0.5, 0.0, 0.0];
        let mut t = 0.0;
        for k in 0..100 * per {
            rk4(t, &mut y);
            t = (k + 1) as f64 * h;
        }
        let (mut xs, mut vs) = (Vec::new(), Vec::new());
        for k in 0..=300 * per {
            xs.push(y[0] - y[1]);
            vs.push(y[2] - y[3]);
            rk4(t, &mut y);
            t = (100 * per + k + 1) as f64 * h;
        }
        let o = BenettinOptions {
            t0: 0.0,
            dt: h,
            separation: 1e-8,
            steps_per_renormalisation: per,
            transient_steps: 20 * per,
            steps: 1000 * per,
        };
        let y0 = [0.5, -0.5, 0.0, 0.0];
        // The rigid motion (1, 1)/sqrt(2) in q and in v, removed.
        let rigid = |d: &mut [f64]| {
            for half in [0, 2] {
                let c = 0.5 * (d[half] + d[half + 1]);
                d[half] -= c;
                d[half + 1] -= c;
            }
        };
        let est = if project {
            lyapunov_benettin_projected(rk4, &y0, &o, rigid)
        } else {
            lyapunov_benettin(rk4, &y0, &o)
        }
        .unwrap();
        let per_period = est.exponent * period;
        let pts = poincare_points(&xs, &vs, &PoincareOptions::new(h, period)).unwrap();
        let px: Vec<f64> = pts.iter().map(|p| p[0]).collect();
        let pv: Vec<f64> = pts.iter().map(|p| p[1]).collect();
        let input = MotionInput {
            v: Some(&pv),
            lyapunov_per_period: Some(per_period),
            ..MotionInput::new(&px, window_stats(&xs).unwrap().p2p)
        };
        let c = classify_motion(&input, &ClassifyOptions::default()).unwrap();
        (est.exponent, c.motion)
    };
    let (chaotic, m) = run(0.5, true);
    assert!(chaotic > 0.05, "chaotic set: {chaotic}");
    assert_eq!(m, Motion::Chaotic);
    let (periodic, m) = run(0.1, true);
    assert!((periodic + 0.15).abs() < 0.01, "periodic set: {periodic}");
    assert_eq!(m, Motion::Period(1));
    let (unprojected, _) = run(0.1, false);
    assert!(
        unprojected > -0.01,
        "the rigid direction shows: {unprojected}"
    );
}

/// `--dimensionless` (issue 5: "for dimensionless runs the values are dimensionless
/// and the keys say so"): the Kahraman-Blankenship pair, one mesh with 0.1 mm total
/// backlash, so b = 0.05 mm (the model's `backlash_total / 2`). The same sweep run both
/// ways gives the dimensionless values as the dimensional ones over b (to round-off);
/// JSON keys are `rms_dte`, `p2p_dte`, `poincare_dte` instead of DESIGN.md's
/// `rms_dte_m`, `p2p_dte_m`, `poincare_dte_m`; CSV columns lose their `_m`; the plots'
/// axes say `DTE / b`. A model with ten meshes has no single half backlash: a usage
/// error (exit 2).
#[test]
fn dimensionless_keys_values_and_labels() {
    let base = std::env::temp_dir().join(format!("gear_sweep_dimless_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let run = |extra: &[&str], dir: &Path| -> serde_json::Value {
        let o = gear_cmd()
            .arg("sweep")
            .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/kahraman_spur.gear"))
            .args(["--from", "3000rpm", "--to", "3500rpm", "--steps", "2"])
            .args(["--cycles", "30", "--discard", "20", "--detail", "3000"])
            .args(["--json", "--out"])
            .arg(dir)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (dd, dl) = (base.join("si"), base.join("dimensionless"));
    let si = run(&[], &dd);
    let nd = run(&["--dimensionless"], &dl);
    let b = 0.05e-3;
    assert_eq!(nd["dimensionless"], true);
    assert!(si.get("dimensionless").is_none());
    for (s, n) in si["runs"][0]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .zip(nd["runs"][0]["steps"].as_array().unwrap())
    {
        assert!((n["half_backlash_m"].as_f64().unwrap() - b).abs() < 1e-15);
        let (ms, mn) = (&s["meshes"][0], &n["meshes"][0]);
        for k in ["rms_dte", "p2p_dte", "max_dte", "min_dte", "mean_dte"] {
            let want = ms[format!("{k}_m")].as_f64().unwrap() / b;
            let got = mn[k].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 1e-9 * want.abs(),
                "{k}: {got} vs {want}"
            );
            assert!(mn.get(format!("{k}_m")).is_none() && ms.get(k).is_none());
        }
        let (ps, pn) = (
            ms["poincare_dte_m"].as_array().unwrap(),
            mn["poincare_dte"].as_array().unwrap(),
        );
        assert_eq!(ps.len(), pn.len());
        for (a, c) in ps.iter().zip(pn) {
            let want = a.as_f64().unwrap() / b;
            assert!((c.as_f64().unwrap() - want).abs() <= 1e-9 * want.abs());
        }
        assert_eq!(ms["motion"], mn["motion"]);
    }
    let header = |d: &Path| {
        std::fs::read_to_string(d.join("sweep.csv"))
            .unwrap()
            .lines()
            .next()
            .unwrap()
            .to_string()
    };
    assert!(header(&dd).contains(",rms_dte_m,rms_total_dte_m,p2p_dte_m,"));
    assert!(header(&dl).contains(",rms_dte,rms_total_dte,p2p_dte,max_dte,"));
    // One meaning per name: the CSV's `rms_dte_m` is the JSON's (the RMS about the mean,
    // i.e. the standard deviation of the kept window; `rms_total_dte_m` is about zero and
    // so at least as large).
    let csv = std::fs::read_to_string(dd.join("sweep.csv")).unwrap();
    let cols: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    let at = |name: &str| -> f64 {
        row[cols.iter().position(|c| *c == name).unwrap()]
            .parse()
            .unwrap()
    };
    let json_rms = si["runs"][0]["steps"][0]["meshes"][0]["rms_dte_m"]
        .as_f64()
        .unwrap();
    // The same number, to the last bit but one: serde_json's default float parser (without
    // its `float_roundtrip` feature) can land one ulp off the shortest form it read.
    assert!((at("rms_dte_m") - json_rms).abs() <= 4.0 * f64::EPSILON * json_rms.abs());
    assert!(at("rms_total_dte_m") >= json_rms);
    let summary = std::fs::read_to_string(dl.join("summary.json")).unwrap();
    assert!(summary.contains("\"rms_dte\":") && summary.contains("\"poincare_dte\":"));
    assert!(!summary.contains("_dte_m\":"));
    let svg = |d: &Path, f: &str| std::fs::read_to_string(d.join(f)).unwrap();
    assert!(svg(&dl, "rms.svg").contains("RMS DTE / b"));
    assert!(svg(&dd, "rms.svg").contains("RMS DTE (µm)"));
    assert!(svg(&dl, "bifurcation_spur_mesh.svg").contains("Poincare DTE / b"));
    let phase = svg(&dl, "detail_up_0000/spur_mesh_phase.svg");
    assert!(phase.contains("DTE / b") && phase.contains("DTE rate / (b omega_n)"));
    // More than one mesh: no single length scale.
    let o = gear_cmd()
        .arg("sweep")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/gtf_star_gearbox.gear"))
        .args(["--from", "1000rpm", "--to", "2000rpm", "--steps", "2"])
        .args(["--cycles", "4", "--discard", "2", "--dimensionless"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("exactly one mesh"));
    let _ = std::fs::remove_dir_all(&base);
}

/// Floquet multiplier (largest modulus) of the damped Hill equation
/// `x'' + 2 zeta x' + (1 + sum_j (a_j cos j Omega tau + b_j sin j Omega tau) / k0) x = 0`
/// over one period `2 pi / Omega`: the monodromy matrix from two unit initial states,
/// each integrated with its own RK4 (4000 steps per period), independent of the
/// project's integrators. The same computation in Python (plain RK4) gave 1.0570 at
/// Omega = 0.49443, 0.8792 at 0.48789, 0.8719 at 0.4584 and 0.8883 at 0.5304.
fn hill_multiplier(omega: f64, zeta: f64, k0: f64, a: &[f64], b: &[f64]) -> f64 {
    let k = |th: f64| {
        1.0 + a
            .iter()
            .zip(b)
            .enumerate()
            .map(|(j, (aj, bj))| {
                let jj = (j + 1) as f64;
                (aj * (jj * th).cos() + bj * (jj * th).sin()) / k0
            })
            .sum::<f64>()
    };
    let n = 4000;
    let h = 2.0 * std::f64::consts::PI / omega / n as f64;
    let f = |t: f64, y: [f64; 2]| [y[1], -2.0 * zeta * y[1] - k(omega * t) * y[0]];
    let mut cols = [[0.0; 2]; 2];
    for (c, y0) in [[1.0, 0.0], [0.0, 1.0]].iter().enumerate() {
        let mut y = *y0;
        for i in 0..n {
            let t = i as f64 * h;
            let k1 = f(t, y);
            let k2 = f(
                t + h / 2.0,
                [y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]],
            );
            let k3 = f(
                t + h / 2.0,
                [y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]],
            );
            let k4 = f(t + h, [y[0] + h * k3[0], y[1] + h * k3[1]]);
            for j in 0..2 {
                y[j] += h / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]);
            }
        }
        cols[c] = y;
    }
    let (tr, det) = (
        cols[0][0] + cols[1][1],
        cols[0][0] * cols[1][1] - cols[1][0] * cols[0][1],
    );
    let d = tr * tr / 4.0 - det;
    if d >= 0.0 {
        (tr / 2.0).abs() + d.sqrt()
    } else {
        det.sqrt()
    }
}

/// The Kahraman-Blankenship model's mesh: Fourier stiffness of models/kahraman_spur.gear
/// (inputs copied from the model), damping ratio 0.01, and its natural frequency
/// `omega_n = sqrt(k0 / m_e)`, `m_e = I / (2 r_b^2)`: solid steel discs of outside
/// diameter 156 mm and width 20 mm (`I = rho pi r^4 w / 2`), base radius
/// `75 mm cos 20 deg`.
struct Kahraman;

impl Kahraman {
    const K0: f64 = 3.2075e8;
    const A: [f64; 7] = [
        -5.091e7, -1.495e6, 1.691e7, 1.492e6, -1.008e7, -1.488e6, 7.123e6,
    ];
    const B: [f64; 7] = [
        4.943e7, 5.089e7, 1.847e7, 8.772e4, 8.696e6, 1.685e7, 8.761e6,
    ];
    fn omega_n() -> f64 {
        let i = 0.5 * 7850.0 * std::f64::consts::PI * 0.078f64.powi(4) * 0.02;
        let rb = 0.075 * 20f64.to_radians().cos();
        (Self::K0 * 2.0 * rb * rb / i).sqrt()
    }
    /// Mesh frequency over omega_n at `rpm` (50 teeth).
    fn ratio(rpm: f64) -> f64 {
        50.0 * rpm * 2.0 * std::f64::consts::PI / 60.0 / Self::omega_n()
    }
    fn multiplier(rpm: f64) -> f64 {
        hill_multiplier(Self::ratio(rpm), 0.01, Self::K0, &Self::A, &Self::B)
    }
}

/// Regression for `gear run models/kahraman_spur.gear`, which stopped with "the
/// response diverged" at step 109 (1764.21 rpm) of the up sweep of its 300-step
/// `validation_sweep`. Cause: not the continuation state, the RK4 limit or the time
/// origin, but the model. From 1108 rpm the up sweep follows a branch with impacts on
/// both flanks whose amplitude grows as the speed nears 1764 rpm; there, far beyond
/// the backlash, the mesh force is the time-varying stiffness on either flank, i.e. the
/// linear Hill equation, and 1764.21 rpm (mesh frequency 0.4944 omega_n, about
/// omega_n / 2) lies in one of its instability tongues: the Floquet multiplier is
/// 1.057 per mesh period (independent computation above), so the response grows
/// without bound and no integrator can make it finite. A standalone run from the
/// static equilibrium stays on the small, contact-loss branch (the backlash detunes
/// it), which is why it ran fine. Fix: a step whose response diverges is a result, the
/// motion class `unbounded` (no statistics), and the sweep goes on from the static
/// equilibrium at the next step, instead of failing the whole sweep and `gear run`.
///
/// Fast version: the carried large-amplitude state (the up sweep had 0.18 m RMS at
/// 1752.5 rpm) is made by displacing the end state of a first step by 0.1 m along the
/// mesh line (2000 half backlashes; a few half backlashes are not enough, there the
/// piecewise force law still bounds the motion); from it, 1764.21 rpm diverges after
/// the number of periods the Floquet multiplier predicts and is `unbounded`, the next
/// step (outside the tongue) is the same as a step started from the static
/// equilibrium, and the same displaced state at 1700 rpm (outside the tongue,
/// multiplier 0.88) stays bounded.
#[test]
fn kahraman_unbounded_step_in_a_parametric_tongue_and_the_sweep_goes_on() {
    use gear::post::Motion;
    use gear::sweep::Resume;
    // The independent numbers first: omega_n, the tongue.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/kahraman_spur.gear");
    let kahraman = compiled(&path);
    let sys = &kahraman.system;
    let (wn, _) = gear::sweep::mesh_natural_frequency(sys).unwrap();
    assert!((wn - Kahraman::omega_n()).abs() < 1e-3 * wn, "{wn}");
    let mu = Kahraman::multiplier(1764.2140468227424);
    assert!((mu - 1.0570).abs() < 0.003, "multiplier {mu}");
    for rpm in [1635.785953177258, 1700.0, 1892.642140468227] {
        assert!(Kahraman::multiplier(rpm) < 0.9, "{rpm}");
    }
    let spec = |from: f64, to: f64, steps: usize, continuation: bool| SweepSpec {
        param: SweepParam::Speed,
        from: from * std::f64::consts::PI / 30.0,
        to: to * std::f64::consts::PI / 30.0,
        steps,
        cycles: 200,
        discard: 190,
        integrator: gear::simulate::Integrator::Rk4,
        continuation,
        ..SweepSpec::default()
    };
    let h = sys.meshes[0].h.clone();
    let hh: f64 = h.iter().map(|x| x * x).sum();
    // One step at `from`, then the displaced state carried into the rest.
    let resumed = |from: f64, to: f64, steps: usize| -> SweepResult {
        let s = spec(from, to, steps, true);
        let first = run_sweep(
            &kahraman,
            &SweepSpec {
                steps: 1,
                ..s.clone()
            },
            None,
            &|_| {},
        )
        .unwrap();
        let run = &first.runs[0];
        let (mut q, v) = run.end_state.clone().unwrap();
        for (qi, hi) in q.iter_mut().zip(&h) {
            *qi += 0.1 * hi / hh; // H . q grows by 0.1 m
        }
        let resume = Resume {
            up: run.steps.clone(),
            up_state: Some((q, v)),
            ..Resume::default()
        };
        run_sweep(&kahraman, &s, Some(resume), &|_| {}).unwrap()
    };
    let r = resumed(1635.785953177258, 1892.642140468227, 3);
    let steps = &r.runs[0].steps;
    assert!((steps[1].speed_rpm - 1764.2140468227424).abs() < 1e-9);
    assert!(steps[1].is_unbounded());
    assert_eq!(steps[1].meshes[0].motion, Motion::Unbounded);
    assert!(steps[1].meshes[0].rms_dte_m.is_nan());
    // The growth is the tongue's: from 0.1 m to the divergence limit 1e6 b = 50 m
    // takes ln(500) / ln(mu) = 112 mesh periods at the Floquet multiplier mu.
    let msg = steps[1].diverged.as_deref().unwrap();
    let t: f64 = msg
        .split("at t = ")
        .nth(1)
        .and_then(|r| r.split(':').next())
        .and_then(|t| t.parse().ok())
        .unwrap_or_else(|| panic!("{msg}"));
    let periods = t * 50.0 * 1764.2140468227424 / 60.0;
    let want = (50.0f64 / 0.1).ln() / mu.ln();
    assert!((periods - want).abs() < 0.1 * want, "{periods} vs {want}");
    // The step after starts from the static equilibrium: as in a sweep without
    // continuation, to the bit.
    let fresh = run_sweep(
        &kahraman,
        &spec(1635.785953177258, 1892.642140468227, 3, false),
        None,
        &|_| {},
    )
    .unwrap();
    assert_eq!(steps[2].meshes, fresh.runs[0].steps[2].meshes);
    assert!(steps[2].meshes[0].rms_dte_m < 50e-6);
    // Jumps are looked for around the unbounded step, and JSON has null there.
    let j: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    assert!(j["runs"][0]["steps"][1]["meshes"][0]["rms_dte_m"].is_null());
    assert_eq!(j["runs"][0]["steps"][1]["meshes"][0]["motion"], "unbounded");
    assert_eq!(j["runs"][0]["steps"][1]["motion"], "unbounded");
    // The same 2 mm displacement outside the tongue stays bounded.
    let r = resumed(1571.57, 1700.0, 2);
    let s = &r.runs[0].steps[1];
    assert!(!s.is_unbounded(), "{:?}", s.diverged);
    assert!(s.meshes[0].rms_dte_m.is_finite());
}

/// The whole 300-step `validation_sweep` of models/kahraman_spur.gear through
/// `gear run` (about 15 s in a release build): it completes, and every `unbounded` step
/// lies in an instability tongue of the Hill equation (multiplier above 1). Run with
/// `cargo test --release --test sweep -- --ignored kahraman_gear_run`.
#[test]
#[ignore]
fn kahraman_gear_run_completes() {
    let dir = std::env::temp_dir().join(format!("gear_kahraman_run_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let o = gear_cmd()
        .arg("run")
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("models/kahraman_spur.gear"))
        .arg("--out")
        .arg(&dir)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("validation_sweep/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 601);
    let mut unbounded = 0;
    for l in csv.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        if f[14] == "unbounded" {
            unbounded += 1;
            let rpm: f64 = f[2].parse().unwrap();
            assert!(Kahraman::multiplier(rpm) > 1.0, "{rpm} rpm");
        }
    }
    assert!(unbounded >= 1);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `gear run` (the library's `run::run_analyses` behind the binary): every analysis
/// block of the SDOF model, with a shortened sweep and a static, a modes and a simulate
/// block added; one subdirectory per analysis with its files, the text report per
/// analysis, and the `--json` document listing them in order.
#[test]
fn gear_run_writes_every_analysis() {
    let dir = std::env::temp_dir().join(format!("gear_run_all_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let text = std::fs::read_to_string(model("sdof_backlash.gear"))
        .unwrap()
        .replace("steps = 300", "steps = 4")
        .replace("from = 0.1", "from = 0.8")
        .replace("to = 2.5", "to = 1.0")
        .replace("cycles = 100", "cycles = 40")
        .replace("discard = 50", "discard = 30")
        + "\nanalysis st {\n  type = static\n}\n\nanalysis md {\n  type = modes\n}\n\n\
           analysis sim {\n  type = simulate\n  integrator = rk4\n  cycles = 40\n  \
           discard = 30\n}\n";
    let file = dir.join("m.gear");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    let o = gear_cmd()
        .arg("run")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    for h in [
        "== analysis sweep (sweep) ==",
        "== analysis st (static) ==",
        "== analysis md (modes) ==",
        "== analysis sim (simulate) ==",
    ] {
        assert!(stdout.contains(h), "{h} in {stdout}");
    }
    for f in [
        "sweep/result.json",
        "sweep/sweep.csv",
        "sweep/summary.json",
        "sweep/rms.svg",
        "st/result.json",
        "md/result.json",
        "sim/result.json",
        "sim/time_history.csv",
        "sim/dte.svg",
        "sim/mesh_phase.svg",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let o = gear_cmd()
        .arg("run")
        .arg(&file)
        .arg("--json")
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let names: Vec<(&str, &str)> = v["analyses"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| (a["name"].as_str().unwrap(), a["type"].as_str().unwrap()))
        .collect();
    assert_eq!(
        names,
        [
            ("sweep", "sweep"),
            ("st", "static"),
            ("md", "modes"),
            ("sim", "simulate")
        ]
    );
    assert_eq!(
        v["analyses"][0]["result"]["runs"][0]["steps"]
            .as_array()
            .map(Vec::len),
        Some(4)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `--lyapunov` through the CLI: the CSV's `lyapunov_per_period` column is filled (the
/// same value on every mesh row of a step; negative on these period-1 steps, as in
/// `lyapunov_of_period_1_steps_is_minus_zeta_per_unit_time`), and an interrupted run
/// resumed with `--resume` reads it back and ends with the same files.
#[test]
fn lyapunov_column_and_resume() {
    let dir = std::env::temp_dir().join(format!("gear_sweep_lyap_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let run = |extra: &[&str]| {
        let o = gear_cmd()
            .arg("sweep")
            .arg(model("sdof_backlash.gear"))
            .args(["--param", "Omega", "--from", "0.5", "--to", "0.7"])
            .args(["--steps", "5", "--direction", "up", "--lyapunov"])
            .args(["--cycles", "60", "--discard", "40", "--integrator", "rk4"])
            .arg("--out")
            .arg(&dir)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    run(&[]);
    let csv = dir.join("sweep.csv");
    let full = std::fs::read_to_string(&csv).unwrap();
    let summary = std::fs::read_to_string(dir.join("summary.json")).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    let col = lines[0]
        .split(',')
        .position(|c| c == "lyapunov_per_period")
        .unwrap();
    for l in &lines[1..] {
        let x: f64 = l.split(',').nth(col).unwrap().parse().unwrap();
        assert!(x < -0.1, "{l}");
    }
    let cut = format!("{}\n", lines[..3].join("\n"));
    std::fs::write(&csv, cut).unwrap();
    run(&["--resume"]);
    assert_eq!(std::fs::read_to_string(&csv).unwrap(), full);
    assert_eq!(
        std::fs::read_to_string(dir.join("summary.json")).unwrap(),
        summary
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A sweep block can sweep the frequency ratio, and `discard` with `keep`
/// (no `cycles`) run their sum and keep the kept ones; the kept count used to be ignored
/// once a transient count was given. Counts that contradict are error E0722.
#[test]
fn sweep_block_frequency_ratio_and_cycle_counts() {
    let text = |cycles: &str| {
        format!(
            "
material steel {{ E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }}
node a {{ }}
node b {{ }}
gear p {{ at = a  teeth = 20  module = 2 mm  face_width = 20 mm  material = steel }}
gear w {{ at = b  teeth = 40  module = 2 mm  face_width = 20 mm  material = steel }}
mesh m {{ pinion = p  gear = w  stiffness = 3e8 N/m }}
model t {{ dofs = torsional  reference = p  speed = 1000 rpm  reference_frame = relative }}
analysis s {{
  type = sweep
  param = frequency_ratio
  from = 0.5
  to = 1.5
  steps = 11
  {}
}}
",
            // A number takes a unit from the same line: one property a line.
            cycles.replace("  ", "\n  ")
        )
    };
    let out = gear::check_source(&text("discard = 30  keep = 10"), &gear::Options::default());
    let model = out.model.expect("checks");
    let block = match gear::lower::analysis::first_of(&model, "sweep") {
        Some(gear::analysis::Analysis::Sweep(s)) => s,
        other => panic!("{other:?}"),
    };
    let spec = gear::sweep::sweep_spec(&gear::sweep::SweepArgs::default(), Some(&block))
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(spec.param, SweepParam::FrequencyRatio);
    assert_eq!((spec.from, spec.to), (0.5, 1.5));
    assert_eq!((spec.cycles, spec.discard), (40, 30));
    for contradiction in [
        "cycles = 200  discard = 150  keep = 100",
        "cycles = 200  discard = 200",
        "cycles = 200  keep = 300",
    ] {
        let out = gear::check_source(&text(contradiction), &gear::Options::default());
        let codes: Vec<&str> = out.diagnostics.iter().map(|d| d.code.0).collect();
        assert_eq!(codes, ["E0722"], "{contradiction}");
    }
}

/// The linear single-DOF mesh (m = k = 1, zeta = 0.05: the free response decays as
/// `exp(-zeta omega_n t)` with `zeta omega_n = 0.05 /s`) near resonance, 60 cycles of
/// which 10 are discarded: the transient has shrunk to `exp(-0.05 * 10 * 2 pi / Omega)`,
/// 4 to 6 %, of its start, above the period test's 1 %, and a step that does not read
/// period-1 reads `unsettled` (it read quasi-periodic or period-n before). With the
/// discard `auto` every step is period-1, and the count is
/// `ceil(ln(1e6) / (zeta omega_n) / (2 pi / Omega_max))` = ceil(48.37) = 49 at
/// Omega = 1.1.
#[test]
fn a_linear_response_that_has_not_settled_reads_unsettled_and_auto_discard_settles_it() {
    let short = SweepSpec {
        param: SweepParam::FrequencyRatio,
        from: 0.9,
        to: 1.1,
        steps: 3,
        cycles: 60,
        discard: 10,
        integrator: gear::simulate::Integrator::Rk4,
        ..SweepSpec::default()
    };
    let res = sweep("sdof_linear.gear", &short);
    let motions: Vec<_> = res.runs[0].steps.iter().map(|s| s.motion).collect();
    use gear::post::Motion;
    assert_eq!(
        motions,
        [Motion::Unsettled, Motion::Period(1), Motion::Unsettled],
        "{motions:?}"
    );
    let auto = SweepSpec {
        auto_discard: true,
        ..short
    };
    let res = sweep("sdof_linear.gear", &auto);
    let want = ((1e6f64).ln() / 0.05 / (2.0 * std::f64::consts::PI / 1.1)).ceil() as usize;
    assert_eq!(want, 49);
    assert_eq!(res.header.discard, want);
    assert_eq!(res.header.cycles, want + 50, "the 50 kept cycles stay");
    for s in &res.runs[0].steps {
        assert_eq!(s.motion, Motion::Period(1), "Omega {}", s.value);
    }
}

/// Paper 004's backlash oscillator with zeta = 0.01 (slowest decay 0.01 /s) just above
/// the parametric resonance at Omega = 2 (mesh stiffness 1 +- 0.2 N/m): at Omega = 2.1
/// the mesh is in drive contact throughout the kept window and read period-2 with the
/// default 150 of 200 cycles discarded (the ring of the large Omega = 2 response of the
/// step before, continued, in a 1.5..2.5 sweep); it reads `unsettled`, and period-1 with `--discard auto`.
#[test]
fn a_backlash_step_in_full_contact_that_has_not_settled_reads_unsettled() {
    let motion_at_2_1 = |discard: &str| {
        let out = gear_cmd()
            .arg("sweep")
            .arg(model("sdof_backlash.gear"))
            .args(["--set", "zeta=0.01", "--param", "frequency_ratio"])
            .args(["--from", "1.5", "--to", "2.5", "--steps", "11"])
            .args([
                "--direction",
                "up",
                "--cycles",
                "200",
                "--discard",
                discard,
                "--json",
            ])
            .output()
            .expect("gear runs");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
        let step = &j["runs"][0]["steps"][6];
        assert!((step["value"].as_f64().unwrap() - 2.1).abs() < 1e-9);
        (
            step["motion"].as_str().unwrap().to_string(),
            step["meshes"][0]["contact"]["open"].as_f64().unwrap(),
        )
    };
    assert_eq!(motion_at_2_1("150"), ("unsettled".to_string(), 0.0));
    assert_eq!(motion_at_2_1("auto").0, "period-1");
}

/// A param sweep compiles its model again at every step from the AST in memory, never
/// from the file: a model file overwritten after the first step (here with another
/// damping ratio, which changes every step) leaves the sweep's results bit for bit those
/// of an undisturbed run, and the sweep's identity (`--resume`) is the text it began with.
#[test]
fn a_model_file_overwritten_during_its_sweep_does_not_change_the_results() {
    let dir = std::env::temp_dir().join(format!("gear-overwritten-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("sdof_linear.gear");
    let original = std::fs::read_to_string(model("sdof_linear.gear")).unwrap();
    let changed = original.replace("param zeta = 0.05", "param zeta = 0.5");
    assert_ne!(changed, original);
    std::fs::write(&path, &original).unwrap();
    let spec = SweepSpec {
        param: SweepParam::Param("Omega".into()),
        from: 0.5,
        to: 1.5,
        steps: 3,
        direction: Direction::Both,
        cycles: 20,
        discard: 10,
        integrator: gear::simulate::Integrator::Rk4,
        ..SweepSpec::default()
    };
    let undisturbed = run_sweep(&compiled(&path), &spec, None, &|_| {}).unwrap();
    let model = compiled(&path);
    let overwritten = std::sync::atomic::AtomicBool::new(false);
    let disturbed = run_sweep(&model, &spec, None, &|_| {
        if !overwritten.swap(true, std::sync::atomic::Ordering::SeqCst) {
            std::fs::write(&path, &changed).unwrap();
        }
    })
    .unwrap_or_else(|e| panic!("{e}"));
    assert!(overwritten.into_inner());
    assert_eq!(std::fs::read_to_string(&path).unwrap(), changed);
    assert_eq!(disturbed, undisturbed);
    // The new text does change the results: the sweep above did not read it.
    let of_changed = run_sweep(&compiled(&path), &spec, None, &|_| {}).unwrap();
    assert_ne!(of_changed.runs, undisturbed.runs);
    let identity = gear::results::sweep_identity(&model, &spec);
    assert_eq!(
        identity["model"].as_str(),
        Some(gear::fmt::format_source(&original).unwrap().as_str())
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The linear single-DOF mesh of `tests/sweep_models/sdof_linear.gear` written as a
/// string, with no file on disk.
const SDOF_LINEAR: &str = "
param Omega = 1.0
param zeta = 0.05
model sdof { dofs = torsional  reference_frame = relative  reference = pinion  speed = Omega * 1 rad/s / 20 }
node pinion_shaft {}
node gear_shaft {}
gear pinion { at = pinion_shaft  teeth = 20  module = 2 m / (20 * cos(20 deg))  face_width = 10 mm  force_arm = 1 m  polar_inertia = 2 kg*m^2 }
gear wheel { at = gear_shaft  teeth = 20  module = 2 m / (20 * cos(20 deg))  face_width = 10 mm  force_arm = 1 m  polar_inertia = 2 kg*m^2 }
mesh mesh { pinion = pinion  gear = wheel  pressure_angle = 20 deg  stiffness = 1 N/m  error = harmonic(amplitude = 0.01 m)  phase = 0 deg  damping = ratio(zeta = zeta) }
torque input { at = pinion  mean = 0.1 N*m }
torque output { at = wheel  mean = 0.1 N*m }
";

/// A library user compiles a model from a string and sweeps it, a param (`Omega`, the
/// frequency ratio, as the model's speed is `Omega` rad/s per tooth) and the speed:
/// the RMS DTE is the analytic base-excitation response
/// `|delta| = Omega^2 E / sqrt((1 - Omega^2)^2 + (2 zeta Omega)^2)` over sqrt(2) (module
/// docs), within 1 % as `linear_sweep_matches_the_analytic_frequency_response` asks, and
/// the speed sweep at the same speeds gives the same steps as the param sweep.
#[test]
fn a_model_compiled_from_a_string_sweeps_through_the_public_api() {
    let model = Compiled::from_source("sdof.gear", SDOF_LINEAR, &gear::Options::default())
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    let by_param = SweepSpec {
        param: SweepParam::Param("Omega".into()),
        from: 0.5,
        to: 1.5,
        steps: 3,
        cycles: 150,
        discard: 100,
        integrator: gear::simulate::Integrator::Rk4,
        ..SweepSpec::default()
    };
    let r = run_sweep(&model, &by_param, None, &|_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.header.unit, "");
    let (zeta, e) = (0.05, 0.01);
    for s in &r.runs[0].steps {
        let w = s.value;
        let want =
            w * w * e / ((1.0 - w * w).powi(2) + (2.0 * zeta * w).powi(2)).sqrt() / 2f64.sqrt();
        let got = s.meshes[0].rms_dte_m;
        assert!(
            (got - want).abs() <= 0.01 * want,
            "Omega {w}: {got} vs {want}"
        );
    }
    // Omega rad/s per tooth of 20: the same speeds, swept as the speed.
    let by_speed = SweepSpec {
        param: SweepParam::Speed,
        from: 0.5 / 20.0,
        to: 1.5 / 20.0,
        ..by_param.clone()
    };
    let s = run_sweep(&model, &by_speed, None, &|_| {}).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(s.header.unit, "rpm");
    for (a, b) in s.runs[0].steps.iter().zip(&r.runs[0].steps) {
        let (x, y) = (a.meshes[0].rms_dte_m, b.meshes[0].rms_dte_m);
        assert!((x - y).abs() <= 1e-9 * y, "{} rpm: {x} vs {y}", a.speed_rpm);
    }
}
