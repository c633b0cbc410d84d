//! The fit against independent numbers: the closed-form frequencies of a two-inertia
//! chain, the eigenvalue sensitivities against central differences of the eigenvalues,
//! a synthetic recovery on paper 000's model, and an unidentifiable pair.

use super::report::render_for_tests;
use super::solver::{Problem, UNIDENTIFIED};
use super::spec::fit_spec;
use crate::pipeline::Compiled;
use crate::Options;
use std::f64::consts::PI;

const TWO_MASS: &str = include_str!("../../examples/two_mass_fit.gear");
const SPLIT_TORQUE: &str = include_str!("../../models/split_torque_face_gear.gear");

/// The two frequencies (Hz) of ground -k1- j1 -k2- j2: the roots of
/// `(k1 + k2 - w^2 j1)(k2 - w^2 j2) = k2^2` (Rao, *Mechanical Vibrations*, sec. 5.3).
fn two_mass_hz(k1: f64, k2: f64, j1: f64, j2: f64) -> [f64; 2] {
    let s = (k1 + k2) / j1 + k2 / j2;
    let d = (s * s - 4.0 * k1 * k2 / (j1 * j2)).sqrt();
    [
        ((s - d) / 2.0).sqrt() / (2.0 * PI),
        ((s + d) / 2.0).sqrt() / (2.0 * PI),
    ]
}

/// The two-mass model with its fit block replaced by `fit`.
fn two_mass_with(fit: &str) -> Compiled {
    let head = TWO_MASS.split("fit stiffnesses").next().unwrap_or_default();
    let text = format!("{head}{fit}");
    match Compiled::from_source("two_mass.gear", &text, &Options::default()) {
        Ok(c) => c,
        Err(f) => panic!("{:?}", f.diagnostics),
    }
}

#[test]
fn two_mass_closed_form_frequencies_are_fitted_exactly() {
    let (k1, k2, j1, j2) = (3e5, 1.5e5, 0.02, 0.01);
    let [f1, f2] = two_mass_hz(k1, k2, j1, j2);
    let fit = format!(
        "fit s {{ free = [bounds(param = k1, from = 1e4 N*m/rad, to = 1e7 N*m/rad), bounds(param = k2, from = 1e4 N*m/rad, to = 1e7 N*m/rad)]
         targets = [frequency(mode = 1, value = {f1:.17e} Hz), frequency(mode = 2, value = {f2:.17e} Hz)] }}"
    );
    let c = two_mass_with(&fit);
    let spec = fit_spec(&c.model, None).unwrap();
    let problem = Problem {
        compiled: &c,
        spec: &spec,
    };
    let r = problem.fit(&|_, _| {}).unwrap();
    // The start (k halved) against the closed form too.
    let [s1, s2] = two_mass_hz(1.5e5, 7.5e4, j1, j2);
    assert!(
        (r.before.values[0] / s1 - 1.0).abs() < 1e-10,
        "{} {s1}",
        r.before.values[0]
    );
    assert!((r.before.values[1] / s2 - 1.0).abs() < 1e-10);
    assert!(r.converged);
    assert!(
        (r.params[0] / k1 - 1.0).abs() < 1e-6,
        "k1 = {}",
        r.params[0]
    );
    assert!(
        (r.params[1] / k2 - 1.0).abs() < 1e-6,
        "k2 = {}",
        r.params[1]
    );
}

#[test]
fn frequency_sensitivities_match_central_differences() {
    // A stiffness and an inertia (dK and dM both enter) on the two-mass chain, and the
    // mesh stiffness of paper 000's 198-DOF model.
    let two = two_mass_with(
        "fit s { free = [bounds(param = k2, from = 1e4 N*m/rad, to = 1e7 N*m/rad), bounds(param = j1, from = 1e-3 kg*m^2, to = 1 kg*m^2)]
         targets = [frequency(mode = 1, value = 400 Hz), frequency(mode = 2, value = 900 Hz)] }",
    );
    let targets: String = (2..=14)
        .map(|m| format!("frequency(mode = {m}, value = 100 Hz), "))
        .collect();
    let split_text = format!(
        "{SPLIT_TORQUE}\nfit s {{ free = [bounds(param = k_mesh, from = 1e8 N/m, to = 1e9 N/m)] targets = [{targets}] }}\n"
    );
    let split = Compiled::from_source("split.gear", &split_text, &Options::default())
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    for c in [&two, &split] {
        let spec = fit_spec(&c.model, None).unwrap();
        let problem = Problem {
            compiled: c,
            spec: &spec,
        };
        let p: Vec<f64> = spec.free.iter().map(|f| f.start).collect();
        let at = problem.evaluate(&p).unwrap();
        let jac = problem.jacobian(&p, &at).unwrap();
        let h = 1e-3;
        for j in 0..p.len() {
            let at_step = |s: f64| {
                let mut q = p.clone();
                q[j] *= (s * h).exp();
                problem.evaluate(&q).unwrap().values
            };
            let (plus, minus) = (at_step(1.0), at_step(-1.0));
            for i in 0..spec.targets.len() {
                let central = (plus[i] - minus[i]) / (2.0 * h);
                let scale = at.values[i];
                assert!(
                    ((jac[(i, j)] - central) / scale).abs() < 1e-6,
                    "target {i}, param {j}: analytic {} central {central} (f = {scale} Hz)",
                    jac[(i, j)]
                );
            }
        }
    }
}

/// Targets computed from paper 000's model itself, the mesh stiffness started 3x too
/// stiff and the input torque at 0.4 of its value: both come back.
#[test]
fn synthetic_recovery_on_the_split_torque_model() {
    let probe_text = format!(
        "{SPLIT_TORQUE}\nfit s {{ free = [bounds(param = k_mesh, from = 1e8 N/m, to = 2e9 N/m), bounds(param = input_torque, from = 100 N*m, to = 1e4 N*m)]
         targets = [{}] }}\n",
        "frequency(mode = 1, value = 1 Hz)"
    );
    let truth = Compiled::from_source("split.gear", &probe_text, &Options::default())
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    let (k_true, t_true) = (3.4e8, 1900.0);
    // The true values of the targets: the model's own modes and mesh forces.
    let modes = crate::solve::undamped(&truth.system).unwrap();
    let statics = crate::solve::static_::static_solve(&truth.system).unwrap();
    let meshes = [
        "left_input_upper",
        "left_idler_lower",
        "tail_upper",
        "right_input_lower",
    ];
    let mut targets = String::new();
    for m in [2, 6, 10, 13, 18, 26] {
        let f = modes.omega2[m - 1].sqrt() / (2.0 * PI);
        // `mode` counts the flexible modes (the model has one rigid-body mode).
        targets += &format!("frequency(mode = {}, value = {f:.17e} Hz), ", m - 1);
    }
    for name in meshes {
        let f = statics
            .meshes
            .iter()
            .find(|x| x.name == name)
            .unwrap()
            .normal_force_n;
        targets += &format!("mesh_force(mesh = {name}, value = {f:.17e} N), ");
    }
    let text = format!(
        "{SPLIT_TORQUE}\nfit s {{ free = [bounds(param = k_mesh, from = 1e8 N/m, to = 2e9 N/m), bounds(param = input_torque, from = 100 N*m, to = 1e4 N*m)]
         targets = [{targets}] }}\n"
    );
    let opts = Options {
        overrides: vec![
            ("k_mesh".into(), "1.02e9 N/m".into()),
            ("input_torque".into(), "760 N*m".into()),
        ],
    };
    let c = Compiled::from_source("split.gear", &text, &opts)
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    let spec = fit_spec(&c.model, None).unwrap();
    assert_eq!(spec.free[0].start, 1.02e9);
    let problem = Problem {
        compiled: &c,
        spec: &spec,
    };
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!(r.converged);
    assert!(
        (r.params[0] / k_true - 1.0).abs() < 1e-6,
        "k_mesh = {}",
        r.params[0]
    );
    assert!(
        (r.params[1] / t_true - 1.0).abs() < 1e-6,
        "input_torque = {}",
        r.params[1]
    );
    let smax = r.singular[0];
    assert!(
        r.singular.iter().all(|s| *s > UNIDENTIFIED * smax),
        "{:?}",
        r.singular
    );
}

/// One frequency cannot tell the two springs apart: the Jacobian has rank 1, its second
/// singular value is zero (to round-off) and the two log stiffnesses correlate at +-1.
#[test]
fn one_frequency_does_not_identify_two_springs() {
    let [f1, _] = two_mass_hz(3e5, 1.5e5, 0.02, 0.01);
    let c = two_mass_with(&format!(
        "fit s {{ free = [bounds(param = k1, from = 1e4 N*m/rad, to = 1e7 N*m/rad), bounds(param = k2, from = 1e4 N*m/rad, to = 1e7 N*m/rad)]
         targets = [frequency(mode = 1, value = {f1:.17e} Hz)] }}"
    ));
    let spec = fit_spec(&c.model, None).unwrap();
    let problem = Problem {
        compiled: &c,
        spec: &spec,
    };
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!((r.after.values[0] / f1 - 1.0).abs() < 1e-8);
    assert!(r.singular[1] < 1e-12 * r.singular[0], "{:?}", r.singular);
    assert!(
        (r.correlation[(0, 1)].abs() - 1.0).abs() < 1e-9,
        "{}",
        r.correlation[(0, 1)]
    );
    let text = render_for_tests(&spec, &r);
    assert!(text.contains("NOT IDENTIFIED"), "{text}");
    assert!(text.contains("correlate at"), "{text}");
}
