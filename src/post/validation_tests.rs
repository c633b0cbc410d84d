//! Validation of the post-processing layer (`post`) and the figures drawn from its
//! results (`plot`) on signals with known answers; every expected number cites its source.

use std::f64::consts::PI;

use crate::post::{
    amplitude_spectrum, assign_orders, classify_motion, dominant_peaks, group_jumps, line_fraction,
    lyapunov_benettin, lyapunov_rosenstein, poincare_points, poincare_samples, window_stats,
    BaseFrequency, BenettinOptions, Classification, ClassifyOptions, JumpOptions, MeshCurve,
    Motion, MotionInput, OrderOptions, PeakOptions, PoincareOptions, RosensteinOptions,
    SpectrumOptions,
};

/// The forced Duffing oscillator x'' + delta x' - x + x^3 = gamma cos(w t) as a
/// first-order system, integrated with a classical RK4 step (local to the test, so the
/// post layer is checked independently of the project's integrators).
struct Duffing {
    delta: f64,
    gamma: f64,
    w: f64,
}

impl Duffing {
    fn f(&self, t: f64, s: [f64; 2]) -> [f64; 2] {
        [
            s[1],
            -self.delta * s[1] + s[0] - s[0].powi(3) + self.gamma * (self.w * t).cos(),
        ]
    }
    fn rk4(&self, t: f64, s: &mut [f64], h: f64) {
        let y = [s[0], s[1]];
        let k1 = self.f(t, y);
        let k2 = self.f(
            t + h / 2.0,
            [y[0] + h / 2.0 * k1[0], y[1] + h / 2.0 * k1[1]],
        );
        let k3 = self.f(
            t + h / 2.0,
            [y[0] + h / 2.0 * k2[0], y[1] + h / 2.0 * k2[1]],
        );
        let k4 = self.f(t + h, [y[0] + h * k3[0], y[1] + h * k3[1]]);
        for i in 0..2 {
            s[i] = y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    fn period(&self) -> f64 {
        2.0 * PI / self.w
    }
    /// Samples (x, v) at `per` points per forcing period for `keep` periods after
    /// `discard` periods of transient, integrating with `sub` RK4 steps per sample.
    fn run(
        &self,
        s0: [f64; 2],
        discard: usize,
        keep: usize,
        per: usize,
        sub: usize,
    ) -> (Vec<f64>, Vec<f64>, f64) {
        let dt = self.period() / per as f64;
        let h = dt / sub as f64;
        let mut s = s0;
        let mut t = 0.0;
        let mut xs = Vec::with_capacity(keep * per + 1);
        let mut vs = Vec::with_capacity(keep * per + 1);
        let mut k = 0usize;
        for i in 0..=(discard + keep) * per {
            if i >= discard * per {
                xs.push(s[0]);
                vs.push(s[1]);
            }
            for _ in 0..sub {
                self.rk4(t, &mut s, h);
                k += 1;
                t = k as f64 * h;
            }
        }
        (xs, vs, dt)
    }
}

/// Chaotic parameters: delta 0.3, gamma 0.5, w 1.2 (Guckenheimer and Holmes, Nonlinear
/// Oscillations, Dynamical Systems and Bifurcations of Vector Fields, 1983, sec. 2.2;
/// the standard chaotic set of the two-well Duffing oscillator).
const CHAOTIC: Duffing = Duffing {
    delta: 0.3,
    gamma: 0.5,
    w: 1.2,
};
/// Same oscillator with weak forcing: a small period-1 orbit in one well.
const PERIODIC: Duffing = Duffing {
    delta: 0.3,
    gamma: 0.1,
    w: 1.2,
};

/// Classify the steady response of a Duffing run from its (x, v) Poincare set.
fn classify_duffing(
    d: &Duffing,
    periods: usize,
    lyap: Option<f64>,
    spectrum: bool,
) -> Classification {
    let (x, v, dt) = d.run([1.0, 0.0], 100, periods, 50, 4);
    let o = PoincareOptions::new(dt, d.period());
    let pts = poincare_points(&x, &v, &o).unwrap();
    let px: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let pv: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    let lf = spectrum.then(|| {
        let s = amplitude_spectrum(&x, dt, &SpectrumOptions::default()).unwrap();
        line_fraction(&s, 20, 3).unwrap()
    });
    let input = MotionInput {
        v: Some(&pv),
        lyapunov_per_period: lyap,
        line_fraction: lf,
        ..MotionInput::new(&px, window_stats(&x).unwrap().p2p)
    };
    classify_motion(&input, &ClassifyOptions::default()).unwrap()
}

fn benettin_duffing(d: &Duffing) -> f64 {
    let h = d.period() / 200.0;
    let o = BenettinOptions {
        dt: h,
        steps_per_renormalisation: 20,
        transient_steps: 20_000,
        steps: 200_000,
        ..BenettinOptions::default()
    };
    lyapunov_benettin(|t, s: &mut [f64]| d.rk4(t, s, h), &[1.0, 0.0], &o)
        .unwrap()
        .exponent
}

fn rosenstein_duffing(d: &Duffing) -> f64 {
    // 20 samples per period, 300 periods; delay a quarter period, Theiler window one
    // period, divergence followed over 1.5 periods.
    let (x, _, dt) = d.run([1.0, 0.0], 100, 300, 20, 10);
    lyapunov_rosenstein(&x, &RosensteinOptions::new(dt, 3, 5, 20, 60))
        .unwrap()
        .exponent
}

/// Period-1: the weakly forced Duffing oscillator settles on a small orbit in one well.
/// Its Lyapunov exponents sum to the trace of the Jacobian, -delta (Liouville), and
/// near a stable focus-like orbit they are equal, so the largest is about
/// -delta/2 = -0.15.
#[test]
fn weakly_forced_duffing_is_period_1_with_negative_exponent() {
    let c = classify_duffing(&PERIODIC, 100, None, false);
    assert_eq!(c.motion, Motion::Period(1), "{c:?}");
    let b = benettin_duffing(&PERIODIC);
    assert!((b + 0.15).abs() < 0.01, "Benettin {b}");
    let r = rosenstein_duffing(&PERIODIC);
    assert!(r.abs() < 0.02, "Rosenstein on a periodic record {r}");
}

/// Chaotic: the Duffing set of Guckenheimer and Holmes. Both exponent estimates are
/// positive, the Poincare set is scattered (its cyclic order is not kept) and the
/// spectrum is broadband; it is chaotic with or without the support.
#[test]
fn guckenheimer_holmes_duffing_is_chaotic_with_positive_exponent() {
    let b = benettin_duffing(&CHAOTIC);
    let r = rosenstein_duffing(&CHAOTIC);
    assert!(b > 0.05 && r > 0.05, "Benettin {b}, Rosenstein {r}");
    let per_period = b * CHAOTIC.period();
    for (lyap, spectrum) in [
        (None, false),
        (Some(per_period), false),
        (Some(per_period), true),
    ] {
        let c = classify_duffing(&CHAOTIC, 1000, lyap, spectrum);
        assert_eq!(c.motion, Motion::Chaotic, "{c:?}");
        assert!(c.order_preservation.unwrap() < 0.6, "{c:?}");
        if spectrum {
            assert!(c.line_fraction.unwrap() < 0.9, "{c:?}");
        }
    }
}

fn logistic(r: f64, n: usize) -> Vec<f64> {
    let mut x = 0.3;
    for _ in 0..1000 {
        x = r * x * (1.0 - x);
    }
    (0..n)
        .map(|_| {
            x = r * x * (1.0 - x);
            x
        })
        .collect()
}

/// Period doubling of the logistic map (May 1976, Nature 261:459): a stable 2-cycle
/// for 3 < r < 1 + sqrt(6) = 3.449, a 4-cycle for 3.449 < r < 3.544; chaos at r = 4 with
/// exponent ln 2.
#[test]
fn logistic_map_periods_and_chaos() {
    for (r, n) in [(2.8, 1), (3.2, 2), (3.5, 4), (3.56, 8)] {
        let p = logistic(r, 200);
        let c = classify_motion(&MotionInput::new(&p, 1.0), &ClassifyOptions::default()).unwrap();
        assert_eq!(c.motion, Motion::Period(n), "r = {r}: {c:?}");
    }
    let p = logistic(4.0, 2000);
    let l = lyapunov_benettin(
        |_, x: &mut [f64]| x[0] = 4.0 * x[0] * (1.0 - x[0]),
        &[p[0]],
        &BenettinOptions {
            steps_per_renormalisation: 1,
            steps: 100_000,
            ..BenettinOptions::default()
        },
    )
    .unwrap();
    assert!((l.exponent - std::f64::consts::LN_2).abs() < 0.01, "{l:?}");
    for lyap in [None, Some(l.exponent)] {
        let input = MotionInput {
            lyapunov_per_period: lyap,
            ..MotionInput::new(&p, 1.0)
        };
        let c = classify_motion(&input, &ClassifyOptions::default()).unwrap();
        assert_eq!(c.motion, Motion::Chaotic, "{c:?}");
    }
}

/// A continuous period-2 response (a half-order subharmonic, as after a period-doubling
/// bifurcation) sampled at a non-integer number of samples per period, so the Poincare
/// section is interpolated.
#[test]
fn subharmonic_signal_is_period_2() {
    let dt = 2.0 * PI / 97.3;
    let x: Vec<f64> = (0..97 * 60)
        .map(|i| {
            let t = i as f64 * dt;
            (t + 0.4).cos() + 0.3 * (t / 2.0).cos()
        })
        .collect();
    let p = poincare_samples(&x, &PoincareOptions::new(dt, 2.0 * PI)).unwrap();
    assert!(p.len() >= 59);
    let c = classify_motion(
        &MotionInput::new(&p, window_stats(&x).unwrap().p2p),
        &ClassifyOptions::default(),
    )
    .unwrap();
    assert_eq!(c.motion, Motion::Period(2), "{c:?}");
}

/// Quasi-periodic: two frequencies with the golden-mean ratio (the "most irrational"
/// number; its continued fraction is all ones, so no period up to 32 fits). Sampled at
/// the first period, the Poincare points fill an ellipse in (x, v) and in delay
/// coordinates. The exponent from the record is about 0 and the spectrum is lines.
#[test]
fn golden_mean_two_frequency_signal_is_quasi_periodic() {
    let phi = (1.0 + 5f64.sqrt()) / 2.0;
    let dt = 2.0 * PI / 50.0;
    let n = 50 * 400;
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            t.cos() + 0.4 * (phi * t).cos() + 0.1 * ((1.0 + phi) * t).cos()
        })
        .collect();
    let v: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            -t.sin() - 0.4 * phi * (phi * t).sin() - 0.1 * (1.0 + phi) * ((1.0 + phi) * t).sin()
        })
        .collect();
    let o = PoincareOptions::new(dt, 2.0 * PI);
    let pts = poincare_points(&x, &v, &o).unwrap();
    let px: Vec<f64> = pts.iter().map(|p| p[0]).collect();
    let pv: Vec<f64> = pts.iter().map(|p| p[1]).collect();
    let scale = window_stats(&x).unwrap().p2p;
    let s = amplitude_spectrum(&x, dt, &SpectrumOptions::default()).unwrap();
    let lf = line_fraction(&s, 20, 3).unwrap();
    assert!(lf > 0.999, "{lf}");
    let lyap = lyapunov_rosenstein(&x[..8000], &RosensteinOptions::new(dt, 3, 12, 50, 100))
        .unwrap()
        .exponent;
    assert!(
        lyap.abs() < 0.02,
        "Rosenstein on a quasi-periodic record {lyap}"
    );
    for (v, support) in [(Some(&pv[..]), false), (None, false), (Some(&pv[..]), true)] {
        let input = MotionInput {
            v,
            lyapunov_per_period: support.then_some(lyap * 2.0 * PI),
            line_fraction: support.then_some(lf),
            ..MotionInput::new(&px, scale)
        };
        let c = classify_motion(&input, &ClassifyOptions::default()).unwrap();
        assert_eq!(c.motion, Motion::QuasiPeriodic, "{c:?}");
        assert!(c.order_preservation.unwrap() > 0.99);
    }
}

// ---- the single-DOF backlash oscillator reference (tests/data) ----

fn reference() -> serde_json::Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/sdof_backlash_sweep.json"
    );
    let text = std::fs::read_to_string(path).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn curve(r: &serde_json::Value, dir: &str, key: &str) -> Vec<f64> {
    r["directions"][dir]["steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s[key].as_f64().unwrap())
        .collect()
}

/// The jumps of `tests/data/sdof_backlash_sweep.json` (its `jumps` entries:
/// forward up near 0.91, backward down near 0.83) are the only jumps found in its
/// `rms_ac` curves, at the same steps.
#[test]
fn reference_sweep_jumps_are_found() {
    let r = reference();
    for (dir, d) in [("forward", "up"), ("backward", "down")] {
        let omega = curve(&r, dir, "Omega");
        let rms = curve(&r, dir, "rms_ac");
        let meshes = [MeshCurve {
            name: "mesh".into(),
            values: rms,
        }];
        let g = group_jumps(d, &omega, &meshes, &JumpOptions::default()).unwrap();
        let want = &r["directions"][dir]["jumps"];
        assert_eq!(g.len(), want.as_array().unwrap().len(), "{dir}: {g:?}");
        let w = &want[0];
        assert_eq!(g[0].direction, w["direction"].as_str().unwrap());
        // The steps' Omega are printed to 9 digits, the jumps' to 16.
        assert!((g[0].from - w["from_x"].as_f64().unwrap()).abs() < 1e-8);
        assert!((g[0].to - w["to_x"].as_f64().unwrap()).abs() < 1e-8);
        assert!((g[0].changes[0].from_value - w["from_y"].as_f64().unwrap()).abs() < 1e-6);
        assert!((g[0].changes[0].to_value - w["to_y"].as_f64().unwrap()).abs() < 1e-6);
        assert_eq!(g[0].meshes, vec!["mesh".to_string()]);
    }
}

/// The reference's motion labels are all "P1" (checked here, so a new reference with
/// other labels makes this test say so). Three of its steps are recomputed with a
/// local RK4 of its equation and settings (200 steps per period, 50 transient periods,
/// 50 Poincare periods, RMS over the last 10 at 100 samples per period): the
/// post layer classifies them period-1, matches `rms_ac`, `p2p` and `mean` within 1%,
/// and names the dominant spectral line "1x mesh".
#[test]
fn reference_sweep_steps_recomputed_and_classified() {
    let r = reference();
    for dir in ["forward", "backward"] {
        for s in r["directions"][dir]["steps"].as_array().unwrap() {
            let m: Motion = s["motion"].as_str().unwrap().parse().unwrap();
            assert_eq!(m, Motion::Period(1));
        }
    }
    let p = &r["params"];
    let (zeta, tg, a1) = (
        p["zeta"].as_f64().unwrap(),
        p["Tg"].as_f64().unwrap(),
        p["a"][0].as_f64().unwrap(),
    );
    let steps = r["directions"]["forward"]["steps"].as_array().unwrap();
    // First step (starts at static equilibrium, as the reference does) and two steps
    // far above the hysteresis band, where the response does not depend on the start.
    for i in [0usize, 200, 299] {
        let st = &steps[i];
        let omega = st["Omega"].as_f64().unwrap();
        let period = 2.0 * PI / omega;
        let h = period / 200.0;
        let f = |t: f64, y: [f64; 2]| -> [f64; 2] {
            let lam = y[0];
            let dz = if lam > 1.0 {
                lam - 1.0
            } else if lam < -1.0 {
                lam + 1.0
            } else {
                0.0
            };
            [
                y[1],
                tg - 2.0 * zeta * y[1] - (1.0 + a1 * (omega * t).cos()) * dz,
            ]
        };
        let mut y = [1.0 + tg, 0.0];
        let mut xs = Vec::new();
        let mut vs = Vec::new();
        for k in 0..100 * 200 {
            let t = k as f64 * h;
            if k >= 50 * 200 && k % 2 == 0 {
                xs.push(y[0]);
                vs.push(y[1]);
            }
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
                y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
            }
        }
        let dt = 2.0 * h;
        let last10 = &xs[xs.len() - 1000..];
        let w = window_stats(last10).unwrap();
        for (got, key) in [(w.rms_ac, "rms_ac"), (w.p2p, "p2p"), (w.mean, "mean")] {
            let want = st[key].as_f64().unwrap();
            assert!(
                (got - want).abs() <= 0.01 * want.abs(),
                "step {i} {key}: {got} vs {want}"
            );
        }
        let o = PoincareOptions::new(dt, period);
        let px = poincare_samples(&xs, &o).unwrap();
        let pv = poincare_samples(&vs, &o).unwrap();
        assert_eq!(px.len(), 50);
        let c = classify_motion(
            &MotionInput {
                v: Some(&pv),
                ..MotionInput::new(&px, w.p2p)
            },
            &ClassifyOptions::default(),
        )
        .unwrap();
        assert_eq!(c.motion, Motion::Period(1), "step {i}: {c:?}");
        let spec = amplitude_spectrum(last10, dt, &SpectrumOptions::default()).unwrap();
        let peaks = dominant_peaks(&spec, &PeakOptions::default());
        let base = [BaseFrequency {
            name: "mesh".into(),
            frequency_hz: omega / (2.0 * PI),
        }];
        let orders = assign_orders(&peaks, &base, spec.resolution_hz, &OrderOptions::default());
        assert_eq!(
            orders[0].label.as_deref(),
            Some("1x mesh"),
            "step {i}: {orders:?}"
        );
        assert!((orders[0].frequency_hz - omega / (2.0 * PI)).abs() < 1e-3 * omega);
    }
}

// ---- figures ----

use crate::plot::{
    bifurcation_diagram, phase_portrait, poincare_map, rms_curves, spectrum_plot, time_history,
    BifurcationSet, Direction, Figure, OrderMarker, SweepCurve, Trace,
};

/// Write a figure where a person can look at it (`gear-post-figures` in the system's
/// temporary directory), atomically.
fn keep(name: &str, svg: &str) {
    let dir = std::env::temp_dir().join("gear-post-figures");
    std::fs::create_dir_all(&dir).unwrap();
    crate::post::write_atomic(&dir.join(name), svg.as_bytes()).unwrap();
}

/// Draw twice: the same bytes, a well-formed SVG document, every label in it.
fn check_svg(name: &str, draw: impl Fn() -> String, labels: &[&str]) -> String {
    let a = draw();
    let b = draw();
    assert_eq!(a, b, "{name}: SVG output is not deterministic");
    assert!(
        a.starts_with("<svg") && a.trim_end().ends_with("</svg>"),
        "{name}"
    );
    for l in labels {
        assert!(a.contains(l), "{name}: label '{l}' missing");
    }
    keep(name, &a);
    a
}

#[test]
fn rms_curves_of_the_reference_sweep() {
    let r = reference();
    let curves = vec![
        SweepCurve {
            mesh: "single mesh".into(),
            direction: Direction::Up,
            param: curve(&r, "forward", "Omega"),
            values: curve(&r, "forward", "rms_ac"),
        },
        SweepCurve {
            mesh: "single mesh".into(),
            direction: Direction::Down,
            param: curve(&r, "backward", "Omega"),
            values: curve(&r, "backward", "rms_ac"),
        },
    ];
    let fig = Figure::new(
        "Backlash oscillator: RMS of the dimensionless DTE",
        "Frequency ratio \u{3a9} = \u{3c9}_mesh / \u{3c9}_n (-)",
        "RMS DTE, mean removed (-)",
    );
    let svg = check_svg(
        "rms_reference.svg",
        || rms_curves(&fig, &curves).unwrap(),
        &[
            "Backlash oscillator",
            "Frequency ratio",
            "RMS DTE",
            "up sweep",
            "down sweep",
            "single mesh",
        ],
    );
    assert!(
        svg.contains("stroke-dasharray") || svg.matches("<polyline").count() > 2,
        "down sweep drawn dashed"
    );
    // Ten meshes, two directions: still one legend entry per mesh.
    let many: Vec<SweepCurve> = (0..10)
        .flat_map(|k| {
            let p: Vec<f64> = (0..50).map(|i| 1000.0 + 300.0 * i as f64).collect();
            let v: Vec<f64> = p
                .iter()
                .map(|x| (1.0 + k as f64) * (1.0 + (x / 3000.0).sin().abs()))
                .collect();
            [Direction::Up, Direction::Down].map(|d| SweepCurve {
                mesh: format!("mesh {k}"),
                direction: d,
                param: p.clone(),
                values: v.clone(),
            })
        })
        .collect();
    let svg = check_svg(
        "rms_ten_meshes.svg",
        || {
            rms_curves(
                &Figure::new("Ten meshes", "Input speed (rpm)", "RMS DTE (um)"),
                &many,
            )
            .unwrap()
        },
        &["mesh 0", "mesh 9", "Input speed (rpm)"],
    );
    assert_eq!(
        svg.lines().filter(|l| *l == "mesh 3").count(),
        1,
        "one legend entry per mesh"
    );
}

#[test]
fn bifurcation_diagram_of_the_logistic_map() {
    let rs: Vec<f64> = (0..300).map(|i| 2.8 + 1.2 * i as f64 / 299.0).collect();
    let up = BifurcationSet {
        direction: Direction::Up,
        param: rs.clone(),
        samples: rs.iter().map(|&r| logistic(r, 100)).collect(),
    };
    let fig = Figure::new(
        "Logistic map: period doubling to chaos",
        "Growth rate r (-)",
        "Iterate x_n (-)",
    );
    check_svg(
        "bifurcation_logistic.svg",
        || bifurcation_diagram(&fig, std::slice::from_ref(&up)).unwrap(),
        &["period doubling", "Growth rate r", "Iterate"],
    );
    let down = BifurcationSet {
        direction: Direction::Down,
        ..up.clone()
    };
    check_svg(
        "bifurcation_both.svg",
        || bifurcation_diagram(&fig, &[up.clone(), down.clone()]).unwrap(),
        &["up sweep", "down sweep"],
    );
    assert!(bifurcation_diagram(
        &fig,
        &[BifurcationSet {
            direction: Direction::Up,
            param: vec![1.0],
            samples: vec![]
        }]
    )
    .is_err());
}

#[test]
fn signal_figures_of_the_chaotic_duffing_oscillator() {
    let (x, v, dt) = CHAOTIC.run([1.0, 0.0], 100, 60, 100, 2);
    let t: Vec<f64> = (0..x.len()).map(|i| i as f64 * dt).collect();
    let fig = Figure::new(
        "Duffing oscillator, \u{3b3} = 0.5: time history",
        "Time t (-)",
        "Displacement x (-)",
    );
    let trace = vec![Trace {
        name: "x".into(),
        t: t[..2000].to_vec(),
        y: x[..2000].to_vec(),
    }];
    check_svg(
        "time_history.svg",
        || time_history(&fig, &trace).unwrap(),
        &["time history", "Time t (-)", "Displacement x (-)"],
    );
    let two = vec![
        trace[0].clone(),
        Trace {
            name: "velocity".into(),
            t: t[..2000].to_vec(),
            y: v[..2000].to_vec(),
        },
    ];
    check_svg(
        "time_history_two.svg",
        || time_history(&fig, &two).unwrap(),
        &["velocity"],
    );

    let o = PoincareOptions::new(dt, CHAOTIC.period());
    let pts = poincare_points(&x, &v, &o).unwrap();
    let fig = Figure::new(
        "Duffing oscillator: phase portrait",
        "Displacement x (-)",
        "Velocity dx/dt (-)",
    );
    check_svg(
        "phase_portrait.svg",
        || phase_portrait(&fig, &x, &v, Some(&pts)).unwrap(),
        &[
            "phase portrait",
            "Velocity dx/dt",
            "Poincare section",
            "trajectory",
        ],
    );

    let (x, v, dt) = CHAOTIC.run([1.0, 0.0], 100, 3000, 50, 4);
    let pts = poincare_points(&x, &v, &PoincareOptions::new(dt, CHAOTIC.period())).unwrap();
    let fig = Figure::new(
        "Duffing oscillator: Poincare map (3000 periods)",
        "Displacement x (-)",
        "Velocity dx/dt (-)",
    );
    check_svg(
        "poincare_map.svg",
        || poincare_map(&fig, &pts).unwrap(),
        &["Poincare map"],
    );
    assert!(poincare_map(&fig, &[]).is_err());
}

#[test]
fn spectrum_figure_with_order_markers() {
    // A gear-like DTE: 32 teeth at 25 Hz shaft speed; mesh 800 Hz with its second
    // harmonic, a shaft-order runout and mesh sidebands, plus weak noise-like content.
    let (n, dt) = (8192, 1.0 / 8192.0);
    let x: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 * dt;
            let w = 2.0 * PI;
            3.0 * (w * 800.0 * t).cos()
                + 0.8 * (w * 1600.0 * t).cos()
                + 0.5 * (w * 25.0 * t).cos()
                + 0.3 * (w * 825.0 * t).cos()
                + 0.3 * (w * 775.0 * t).cos()
                + 0.01 * ((i * 7919 % 101) as f64 / 101.0 - 0.5)
        })
        .collect();
    let s = amplitude_spectrum(&x, dt, &SpectrumOptions::default()).unwrap();
    let peaks = dominant_peaks(&s, &PeakOptions::default());
    let bases = [
        BaseFrequency {
            name: "mesh".into(),
            frequency_hz: 800.0,
        },
        BaseFrequency {
            name: "shaft".into(),
            frequency_hz: 25.0,
        },
    ];
    let orders = assign_orders(&peaks, &bases, s.resolution_hz, &OrderOptions::default());
    let labels: Vec<&str> = orders.iter().filter_map(|o| o.label.as_deref()).collect();
    assert_eq!(
        labels,
        vec![
            "1x mesh",
            "2x mesh",
            "1x shaft",
            "1x mesh - 1x shaft",
            "1x mesh + 1x shaft"
        ]
    );
    let markers: Vec<OrderMarker> = orders
        .iter()
        .filter_map(|o| {
            o.label.clone().map(|label| OrderMarker {
                frequency_hz: o.frequency_hz,
                label,
            })
        })
        .collect();
    let fig = Figure::new("Spectrum of the DTE", "Frequency (Hz)", "Amplitude (um)");
    check_svg(
        "spectrum.svg",
        || spectrum_plot(&fig, &s, &markers, Some(2000.0)).unwrap(),
        &[
            "Spectrum of the DTE",
            "Frequency (Hz)",
            "Amplitude (um)",
            "1x mesh",
            "2x mesh",
            "1x shaft",
        ],
    );
}
