//! The fit against independent numbers: the closed-form frequencies of a two-inertia
//! chain, the eigenvalue sensitivities against central differences of the eigenvalues,
//! a synthetic recovery on paper 000's model, and an unidentifiable pair.

use super::report::render_for_tests;
use super::solver::{Problem, UNIDENTIFIED};
use super::spec::{fit_spec, FitSpec};
use crate::pipeline::Compiled;
use crate::Options;
use std::f64::consts::PI;

const TWO_MASS: &str = include_str!("../../examples/two_mass_fit.gear");
const SPLIT_TORQUE: &str = include_str!("../../models/split_torque_face_gear.gear");

/// A compiled model and one of its fit blocks (`block`, the model's first when `None`):
/// what every test builds its `Problem` from.
struct Setup<'c> {
    compiled: &'c Compiled,
    spec: FitSpec,
}

impl<'c> Setup<'c> {
    fn new(compiled: &'c Compiled, block: Option<&str>) -> Setup<'c> {
        let spec = fit_spec(&compiled.model, block).unwrap_or_else(|d| panic!("{d:?}"));
        Setup { compiled, spec }
    }

    fn problem(&self) -> Problem<'_> {
        Problem {
            compiled: self.compiled,
            spec: &self.spec,
        }
    }
}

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
    let setup = Setup::new(&c, None);
    let problem = setup.problem();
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
        let setup = Setup::new(c, None);
        let spec = &setup.spec;
        let problem = setup.problem();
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
    let setup = Setup::new(&c, None);
    let spec = &setup.spec;
    assert_eq!(spec.free[0].start, 1.02e9);
    let problem = setup.problem();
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
    let setup = Setup::new(&c, None);
    let spec = &setup.spec;
    let problem = setup.problem();
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!((r.after.values[0] / f1 - 1.0).abs() < 1e-8);
    assert!(r.singular[1] < 1e-12 * r.singular[0], "{:?}", r.singular);
    assert!(
        (r.correlation[(0, 1)].abs() - 1.0).abs() < 1e-9,
        "{}",
        r.correlation[(0, 1)]
    );
    let text = render_for_tests(spec, &r);
    assert!(text.contains("NOT IDENTIFIED"), "{text}");
    assert!(text.contains("correlate at"), "{text}");
}

const SPLIT_TORQUE_FIT: &str = include_str!("../../examples/split_torque_face_gear_fit.gear");

/// Paper 000's model with its doubtful values as params (the fit example) and a fit block
/// `fit` (named `s`) appended, at the overrides `set`.
fn split_with(fit: &str, set: &[(&str, &str)]) -> Compiled {
    let text = format!("{SPLIT_TORQUE_FIT}\n{fit}\n");
    let opts = Options {
        overrides: set
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
    };
    Compiled::from_source("split.gear", &text, &opts)
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics))
}

/// The static derivatives from one solve with the factorised stiffness
/// (`K dq = df - dK q`) against central differences of whole static solves: a mesh
/// stiffness (enters K and the backlash offsets), the input torque (enters f only) and a
/// bearing stiffness (enters K only), for mesh forces and load shares of paper 000's model.
#[test]
fn static_sensitivities_match_central_differences_of_the_static_solve() {
    let c = split_with(
        "fit s { free = [bounds(param = k_mesh, from = 1e8 N/m, to = 2e9 N/m), bounds(param = input_torque, from = 100 N*m, to = 1e4 N*m), bounds(param = k_face_axial, from = 1e5 N/m, to = 1e9 N/m)]
         targets = [mesh_force(mesh = left_input_upper, value = 3e4 N), mesh_force(mesh = left_idler_lower, value = 1e4 N), mesh_force(mesh = tail_upper, value = 1e4 N), load_share(mesh = left_input_upper, value = 0.2), load_share(mesh = tail_lower, value = 0.2)] }",
        &[],
    );
    let setup = Setup::new(&c, Some("s"));
    let spec = &setup.spec;
    let problem = setup.problem();
    let p: Vec<f64> = spec.free.iter().map(|f| f.start).collect();
    let at = problem.evaluate(&p).unwrap();
    let jac = problem.jacobian(&p, &at).unwrap();
    let h = 1e-4;
    for j in 0..p.len() {
        let at_step = |s: f64| {
            let mut q = p.clone();
            q[j] *= (s * h).exp();
            problem.evaluate(&q).unwrap().values
        };
        let (plus, minus) = (at_step(1.0), at_step(-1.0));
        for i in 0..spec.targets.len() {
            let central = (plus[i] - minus[i]) / (2.0 * h);
            let scale = at.values[i].abs();
            assert!(
                ((jac[(i, j)] - central) / scale).abs() < 1e-6,
                "target {}, param {j}: one solve {} central {central} (value {scale})",
                spec.targets[i].label(),
                jac[(i, j)]
            );
        }
    }
}

/// Mesh forces and load shares of paper 000's model at its own values (k_mesh = 3.4e8
/// N/m, input torque 1900 N*m): targets for a synthetic recovery.
fn static_targets() -> String {
    let truth = split_with("", &[]);
    let statics = crate::solve::static_::static_solve(&truth.system).unwrap();
    let force = |m: &str| statics.meshes.iter().find(|x| x.name == m).unwrap().clone();
    let mut targets = String::new();
    for m in [
        "left_input_upper",
        "left_idler_lower",
        "tail_upper",
        "right_idler_upper",
    ] {
        targets += &format!(
            "mesh_force(mesh = {m}, value = {:.17e} N), ",
            force(m).normal_force_n
        );
    }
    for m in ["left_input_lower", "tail_lower"] {
        targets += &format!(
            "load_share(mesh = {m}, value = {:.17e}), ",
            force(m).load_share
        );
    }
    targets
}

/// Synthetic recovery of static targets alone: mesh forces and load shares of paper
/// 000's model at k_mesh = 3.4e8 N/m and input torque 1900 N*m, started from 2x and
/// 0.25x those values.
#[test]
fn static_targets_recover_their_params() {
    let c = split_with(
        &format!("fit s {{ free = [bounds(param = k_mesh, from = 1e8 N/m, to = 2e9 N/m), bounds(param = input_torque, from = 100 N*m, to = 1e4 N*m)] targets = [{}] }}", static_targets()),
        &[("k_mesh", "6.8e8 N/m"), ("input_torque", "475 N*m")],
    );
    let setup = Setup::new(&c, Some("s"));
    let problem = setup.problem();
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!(r.converged);
    for (v, t) in r.params.iter().zip([3.4e8, 1900.0]) {
        assert!((v / t - 1.0).abs() < 1e-6, "{:?}", r.params);
    }
}

/// Why freeing the face-gear bearings' axial stiffness with the static targets "converged"
/// to 3.23e5 instead of 3.11e6 N/m (session 8): the mesh forces do not depend on it. The
/// five meshes of a face gear share the axial component of their line of action and the
/// tangential one at the same radius, so an axial shift of the face gear changes each of
/// their deflections by the same amount, as a turn about its axis does; the face gear turns
/// freely under its torque load, takes the shift up, and no mesh force changes. The forces
/// at 1e5 and 1e9 N/m are those at 3.11e6 N/m to 1e-9; the weighted Jacobian at the true
/// values has one singular value at round-off (below 1e-9 of the largest), its direction
/// `log k_face_axial` alone, which `gear fit` reports as not identified. Not a local
/// minimum or a stop at a bound: every value of it fits equally well.
#[test]
fn static_targets_do_not_see_the_face_gear_axial_stiffness() {
    let c = split_with(
        &format!("fit s {{ free = [bounds(param = k_mesh, from = 1e8 N/m, to = 2e9 N/m), bounds(param = input_torque, from = 100 N*m, to = 1e4 N*m), bounds(param = k_face_axial, from = 1e5 N/m, to = 1e9 N/m)] targets = [{}] }}", static_targets()),
        &[],
    );
    let setup = Setup::new(&c, Some("s"));
    let problem = setup.problem();
    let truth = [3.4e8, 1900.0, 3.11e6];
    let at = problem.evaluate(&truth).unwrap();
    for (y, t) in at.values.iter().zip(&setup.spec.targets) {
        assert!((y / t.value - 1.0).abs() < 1e-12, "{} {y}", t.label());
    }
    for axial in [1e5, 1e9] {
        let e = problem.evaluate(&[3.4e8, 1900.0, axial]).unwrap();
        for ((y, t), x) in e.values.iter().zip(&setup.spec.targets).zip(&at.values) {
            assert!(
                (y / x - 1.0).abs() < 1e-9,
                "{} at {axial} N/m: {y} {x}",
                t.label()
            );
        }
    }
    let jac = problem.jacobian(&truth, &at).unwrap();
    let (s, v, _) = super::solver::identifiability(&problem.weighted(&jac));
    assert!(s[1] > 1e-2 * s[0], "{s:?}");
    assert!(s[2] < 1e-9 * s[0], "{s:?}");
    assert!((v[(2, 2)].abs() - 1.0).abs() < 1e-9, "{v:?}");
}

const ROSS: &str = include_str!("../../models/ross_rotor.gear");

/// The ROSS rotor with its two bearings' stiffnesses as params `kb0`, `kb6`, its shaft in
/// `elements` Timoshenko elements per segment (the model's 2, or 1: 4 nodes instead of 7,
/// the same disks, bearings and gyroscopic terms, for the tests whose reference is the
/// model itself), and a fit block `fit`.
fn ross_with(fit: &str, set: &[(&str, &str)], elements: usize) -> Compiled {
    let mut text = String::new();
    let mut bearing = "";
    for line in ROSS.lines() {
        if line.starts_with("bearing brg0") {
            bearing = "kb0";
        } else if line.starts_with("bearing brg6") {
            bearing = "kb6";
        }
        let t = line.trim_start();
        if (t.starts_with("kx = ") || t.starts_with("ky = ")) && !bearing.is_empty() {
            text += &format!("  {} = {bearing}\n", &t[..2]);
        } else {
            text += line;
            text.push('\n');
        }
    }
    text = text.replacen(
        "param speed = 0 rpm",
        "param speed = 0 rpm\nparam kb0 = 1e6 N/m\nparam kb6 = 2e6 N/m",
        1,
    );
    // The lateral DOFs alone (axial and torsion do not couple with them): a smaller
    // eigenproblem, the same whirl modes.
    text = text.replacen("model ross {", "model ross {\n  dofs = [x, y, rx, ry]", 1);
    text = text.replacen(
        "elements_per_segment = 2",
        &format!("elements_per_segment = {elements}"),
        1,
    );
    text += fit;
    let opts = Options {
        overrides: set
            .iter()
            .map(|(a, b)| (a.to_string(), b.to_string()))
            .collect(),
    };
    Compiled::from_source("ross.gear", &text, &opts)
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics))
}

const ROSS_FREE: &str = "free = [bounds(param = kb0, from = 1e5 N/m, to = 1.5e6 N/m), bounds(param = kb6, from = 1.5e6 N/m, to = 1e7 N/m)]";

/// Frequencies at 6000 rpm of the gyroscopic ROSS rotor (backward and forward whirl split)
/// computed from the model at kb0 = 1e6, kb6 = 2e6 N/m with the modes solver `gear
/// campbell` uses (the truth), then fitted back from kb0 x0.3 and kb6 x3.
#[test]
fn frequencies_at_a_speed_recover_the_bearings_of_a_gyroscopic_rotor() {
    let probe = ross_with(&format!("fit s {{ {ROSS_FREE} targets = [frequency(mode = 1, value = 1 Hz, speed = 6000 rpm)] }}"), &[], 2);
    // The truth from the Campbell solver directly: one speed, the lowest curves.
    let opts = crate::analysis::CampbellOptions {
        from_rpm: 6000.0,
        to_rpm: 6001.0,
        steps: 2,
        count: 6,
        ..Default::default()
    };
    let camp = crate::solve::campbell::campbell(&probe.system, &opts).unwrap();
    let f: Vec<f64> = (0..4)
        .map(|k| {
            let mut v: Vec<f64> = camp.curves.iter().map(|c| c.frequency_hz[0]).collect();
            v.sort_by(f64::total_cmp);
            v[k]
        })
        .collect();
    // Backward and forward whirl split by the gyroscopic moments of the disks.
    assert!(f[1] > f[0] * (1.0 + 1e-4), "{f:?}");
    let targets: String = (0..4)
        .map(|k| {
            format!(
                "frequency(mode = {}, value = {:.17e} Hz, speed = 6000 rpm), ",
                k + 1,
                f[k]
            )
        })
        .collect();
    let c = ross_with(
        &format!("fit s {{ {ROSS_FREE} targets = [{targets}] }}"),
        &[("kb0", "3e5 N/m"), ("kb6", "6e6 N/m")],
        2,
    );
    let setup = Setup::new(&c, None);
    let problem = setup.problem();
    problem.validate().unwrap();
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!(r.converged);
    assert!((r.params[0] / 1e6 - 1.0).abs() < 1e-6, "{:?}", r.params);
    assert!((r.params[1] / 2e6 - 1.0).abs() < 1e-6, "{:?}", r.params);
}

/// Critical speeds of the two-inertia chain (torsional, no speed dependence): the mode at
/// `f` meets the order `n` of the reference at `60 f / n` rpm exactly; fitting two of them
/// recovers both springs (the start halved).
#[test]
fn critical_speeds_of_the_torsional_chain_are_60_f_over_the_order() {
    let (k1, k2, j1, j2) = (3e5, 1.5e5, 0.02, 0.01);
    let [f1, f2] = two_mass_hz(k1, k2, j1, j2);
    let fit = format!(
        "fit s {{ free = [bounds(param = k1, from = 1e4 N*m/rad, to = 1e7 N*m/rad), bounds(param = k2, from = 1e4 N*m/rad, to = 1e7 N*m/rad)]
         targets = [critical_speed(mode = 1, order = 2, value = {:.17e} rpm), critical_speed(mode = 2, order = 3, of = n2, value = {:.17e} rpm)] }}",
        60.0 * f1 / 2.0,
        60.0 * f2 / 3.0
    );
    let c = two_mass_with(&fit);
    let setup = Setup::new(&c, None);
    let problem = setup.problem();
    problem.validate().unwrap();
    // The start: k halved, its closed-form frequencies.
    let [s1, s2] = two_mass_hz(1.5e5, 7.5e4, j1, j2);
    let at = problem.evaluate(&[1.5e5, 7.5e4]).unwrap();
    assert!(
        (at.values[0] / (30.0 * s1) - 1.0).abs() < 1e-9,
        "{} {}",
        at.values[0],
        30.0 * s1
    );
    assert!((at.values[1] / (20.0 * s2) - 1.0).abs() < 1e-9);
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!(r.converged);
    assert!((r.params[0] / k1 - 1.0).abs() < 1e-6, "{:?}", r.params);
    assert!((r.params[1] / k2 - 1.0).abs() < 1e-6, "{:?}", r.params);
}

/// The forward critical speed of the ROSS rotor at 1x against the crossing of its
/// Campbell curve with the 1x line on a fine grid (linear interpolation over 2 rpm steps,
/// 1e-5 relative), and its recovery from the bearings started 3x off; one critical speed
/// alone leaves a combination of the two bearings unidentified. The shaft is in one element
/// per segment (4 nodes): both references are this model itself (its Campbell curves, its
/// own critical speeds), so the coarser shaft checks the same and costs a quarter (3.5 s
/// against 16 s wall under load with the model's 7 nodes).
#[test]
fn critical_speed_of_a_gyroscopic_rotor_matches_the_campbell_crossing() {
    let probe = ross_with(
        &format!("fit s {{ {ROSS_FREE} targets = [critical_speed(mode = 2, value = 1000 rpm)] }}"),
        &[],
        1,
    );
    let setup = Setup::new(&probe, None);
    let problem = setup.problem();
    let at = problem.evaluate(&[1e6, 2e6]).unwrap();
    let rpm = at.values[0];
    let opts = crate::analysis::CampbellOptions {
        from_rpm: rpm - 20.0,
        to_rpm: rpm + 20.0,
        steps: 21,
        count: 4,
        harmonics: 1,
        ..Default::default()
    };
    let camp = crate::solve::campbell::campbell(&probe.system, &opts).unwrap();
    let near = camp
        .critical_speeds
        .iter()
        .filter(|c| c.order.starts_with("1x shaft"))
        .map(|c| c.speed_rpm)
        .min_by(|a, b| (a - rpm).abs().total_cmp(&(b - rpm).abs()))
        .unwrap();
    assert!(
        ((near - rpm) / rpm).abs() < 1e-5,
        "secant {rpm} rpm, Campbell {near} rpm"
    );
    // Two critical speeds (the forward mode at 1x and the second forward mode at 0.5x)
    // identify both bearings.
    let probe2 = ross_with(
        &format!("fit s {{ {ROSS_FREE} targets = [critical_speed(mode = 2, value = 1000 rpm), critical_speed(mode = 4, order = 0.5, value = 1000 rpm), frequency(mode = 1, value = 1 Hz)] }}"),
        &[],
        1,
    );
    let setup2 = Setup::new(&probe2, None);
    let truth = setup2.problem().evaluate(&[1e6, 2e6]).unwrap();
    let targets = format!(
        "critical_speed(mode = 2, value = {:.17e} rpm), critical_speed(mode = 4, order = 0.5, value = {:.17e} rpm), frequency(mode = 1, value = {:.17e} Hz)",
        truth.values[0], truth.values[1], truth.values[2]
    );
    let c = ross_with(
        &format!("fit s {{ {ROSS_FREE} targets = [{targets}] }}"),
        &[("kb0", "3e5 N/m"), ("kb6", "6e6 N/m")],
        1,
    );
    let setup = Setup::new(&c, None);
    let problem = setup.problem();
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!(r.converged);
    assert!((r.params[0] / 1e6 - 1.0).abs() < 1e-6, "{:?}", r.params);
    assert!((r.params[1] / 2e6 - 1.0).abs() < 1e-6, "{:?}", r.params);
}

/// Two uncoupled torsional oscillators, a disk of 0.01 kg*m^2 on a ground spring each:
/// `ka` under disk a at node `na`, `kb` under disk b at `nb`, with the stiffness under
/// disk a written as `krz_a` (`ka`, or an expression of params declared in `params`).
fn two_oscillators(params: &str, krz_a: &str, fit: &str) -> Compiled {
    let text = format!(
        "param ka = 1e5 N*m/rad
param kb = 4e5 N*m/rad
{params}
model two {{ dofs = torsional reference = da speed = 1000 rpm }}
node na {{}}
node nb {{}}
disk da {{ at = na mass = 1 kg polar_inertia = 0.01 kg*m^2 }}
disk db {{ at = nb mass = 1 kg polar_inertia = 0.01 kg*m^2 }}
bearing ga {{ at = na krz = {krz_a} }}
bearing gb {{ at = nb krz = kb }}
{fit}"
    );
    Compiled::from_source("two.gear", &text, &Options::default())
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics))
}

/// The frequency (Hz) of one oscillator of `two_oscillators` on a spring `k` (N*m/rad).
fn oscillator_hz(k: f64) -> f64 {
    (k / 0.01f64).sqrt() / (2.0 * PI)
}

/// The newer target kinds (a frequency at a speed, a critical speed, a frequency paired by
/// its shape) on a stiffness that two free params give only together, as a product
/// (`ka * scale`) or a sum (`ka + kc`): the weighted Jacobian has a singular value at
/// round-off against the largest, the two params correlate at +-1, and the report says
/// both in words; the third free param (`kb`, its own frequency target) stays identified
/// and uncorrelated. The targets are the closed forms `sqrt(k / J) / 2 pi` (the torsional
/// oscillators have no gyroscopic or damping terms, so a frequency at a speed is the one
/// at rest) and `60 f / n` rpm for the critical speed at order `n` of the reference.
#[test]
fn an_unidentifiable_pair_shows_for_every_newer_target_kind() {
    // The true stiffness under disk a, and that under disk b.
    let (ka_true, kb_true) = (2e5, 5e5);
    let (fa, fb) = (oscillator_hz(ka_true), oscillator_hz(kb_true));
    let kinds = [
        format!("frequency(mode = 1, value = {fa:.17e} Hz, speed = 3000 rpm)"),
        format!(
            "critical_speed(mode = 1, order = 10, value = {:.17e} rpm)",
            6.0 * fa
        ),
        format!(
            "frequency(mode = 1, value = {fa:.17e} Hz, shape = [at(dof = \"na.rz\", value = 1)])"
        ),
    ];
    let pairs = [
        (
            "param scale = 1",
            "ka * scale",
            "bounds(param = scale, from = 0.1, to = 10)",
        ),
        (
            "param kc = 5e4 N*m/rad",
            "ka + kc",
            "bounds(param = kc, from = 1e3 N*m/rad, to = 1e6 N*m/rad)",
        ),
    ];
    for kind in &kinds {
        for (params, krz_a, second) in pairs {
            let c = two_oscillators(
                params,
                krz_a,
                &format!(
                    "fit s {{ free = [bounds(param = ka, from = 1e4 N*m/rad, to = 1e7 N*m/rad), {second}, bounds(param = kb, from = 1e4 N*m/rad, to = 1e7 N*m/rad)]
                     targets = [{kind}, frequency(mode = 2, value = {fb:.17e} Hz)] }}"
                ),
            );
            let setup = Setup::new(&c, None);
            let problem = setup.problem();
            problem.validate().unwrap();
            let r = problem.fit(&|_, _| {}).unwrap();
            let what = format!("{kind} with {krz_a}");
            assert!(r.converged, "{what}");
            let want = setup.spec.targets[0].value;
            assert!(
                (r.after.values[0] / want - 1.0).abs() < 1e-8,
                "{what}: {} against {want}",
                r.after.values[0]
            );
            assert!(
                (r.params[2] / kb_true - 1.0).abs() < 1e-6,
                "{what}: {:?}",
                r.params
            );
            let s = &r.singular;
            assert!(s[1] > 0.1 * s[0], "{what}: {s:?}");
            assert!(s[2] < 1e-8 * s[0], "{what}: {s:?}");
            assert!(
                (r.correlation[(0, 1)] + 1.0).abs() < 1e-6,
                "{what}: {}",
                r.correlation[(0, 1)]
            );
            assert!(
                r.correlation[(0, 2)].abs() < 1e-3,
                "{what}: {}",
                r.correlation[(0, 2)]
            );
            let text = render_for_tests(&setup.spec, &r);
            assert!(
                text.contains("NOT IDENTIFIED: the targets do not determine"),
                "{text}"
            );
            let name = if krz_a.contains("scale") {
                "scale"
            } else {
                "kc"
            };
            assert!(
                text.contains(&format!("`ka` and `{name}` correlate at -1.000")),
                "{text}"
            );
        }
    }
}

/// Two uncoupled torsional oscillators (disk on a ground spring each): a target's shape
/// pairs it by MAC with the oscillator it names, whatever its order; the fit moves the
/// oscillators' frequencies past each other, and the pairing follows (a switch reported)
/// where pairing by order would have fitted the wrong springs.
#[test]
fn shapes_pair_by_mac_and_follow_a_crossing() {
    // Truth: ka = 9e5, kb = 2e5: oscillator a is now the higher one.
    let hz = oscillator_hz;
    let fit = format!(
        "fit s {{ free = [bounds(param = ka, from = 1e4 N*m/rad, to = 1e7 N*m/rad), bounds(param = kb, from = 1e4 N*m/rad, to = 1e7 N*m/rad)]
         targets = [frequency(mode = 1, value = {:.17e} Hz, shape = [at(dof = \"na.rz\", value = 1), at(dof = \"nb.rz\", value = 0)]), frequency(mode = 2, value = {:.17e} Hz, shape = [at(dof = \"nb.rz\", value = 1)])] }}",
        hz(9e5),
        hz(2e5)
    );
    let c = two_oscillators("", "ka", &fit);
    let setup = Setup::new(&c, None);
    let spec = &setup.spec;
    let problem = setup.problem();
    problem.validate().unwrap();
    let before = problem.evaluate(&[1e5, 4e5]).unwrap();
    // At the start oscillator a is the lower mode: the first target pairs with it.
    assert!(
        (before.values[0] / hz(1e5) - 1.0).abs() < 1e-9,
        "{:?}",
        before.values
    );
    assert!((before.values[1] / hz(4e5) - 1.0).abs() < 1e-9);
    let r = problem.fit(&|_, _| {}).unwrap();
    assert!(r.converged);
    assert!((r.params[0] / 9e5 - 1.0).abs() < 1e-6, "{:?}", r.params);
    assert!((r.params[1] / 2e5 - 1.0).abs() < 1e-6, "{:?}", r.params);
    assert_eq!(
        r.after.pairs[0],
        Some(1),
        "a is the higher mode after the fit"
    );
    assert!(!r.switches.is_empty());
    let text = render_for_tests(spec, &r);
    assert!(text.contains("pair switch at iteration"), "{text}");
}

/// A shape entry that is a node, not one DOF, is E1116; an unknown DOF is the probe's
/// E1070; both reported together.
#[test]
fn shape_entries_must_name_one_dof() {
    let c = two_mass_with(
        "fit s { free = [bounds(param = k1, from = 1e4 N*m/rad, to = 1e7 N*m/rad)]
         targets = [frequency(mode = 1, value = 400 Hz, shape = [at(dof = \"n1\", value = 1), at(dof = \"n9.rz\", value = 1)])] }",
    );
    let setup = Setup::new(&c, None);
    let problem = setup.problem();
    let errs = problem.validate().unwrap_err();
    let codes: Vec<&str> = errs.iter().map(|d| d.code.0).collect();
    assert_eq!(codes, ["E1116", "E1070"], "{errs:?}");
}

/// A critical speed excited by a node that does not turn (the fixed ring of the
/// planetary with a rotating carrier: speed ratio 0) is E1118; the carrier's node turns.
#[test]
fn a_critical_speed_needs_a_turning_excitation() {
    let text = format!(
        "{}\nfit s {{ free = [bounds(param = k_bearing, from = 1e6 N/m, to = 1e10 N/m)]
  targets = [critical_speed(mode = 1, of = ring_node, value = 3000 rpm), critical_speed(mode = 1, of = carrier_node, value = 3000 rpm)] }}\n",
        include_str!("../../models/planetary_rotating_carrier.gear")
    );
    let c = Compiled::from_source("planetary.gear", &text, &Options::default())
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    let setup = Setup::new(&c, None);
    let problem = setup.problem();
    let errs = problem.validate().unwrap_err();
    let codes: Vec<&str> = errs.iter().map(|d| d.code.0).collect();
    assert_eq!(codes, ["E1118"], "{errs:?}");
    assert!(
        errs[0].message.contains("`ring_node` does not turn"),
        "{}",
        errs[0].message
    );
}

/// A thin rigid disk (polar inertia `J_p` twice the diametral `J_d`) on a bearing with
/// tilting stiffness `k_t`: its forward conical whirl, `w^2 - (J_p / J_d) W w - k_t / J_d =
/// 0`, stays above `(J_p / J_d) W`, so it never meets the 1x line and the search does not
/// settle (E1117, with the target's span); at 3x it meets the line where `9 W^2 - 6 W^2 =
/// k_t / J_d`, `W = sqrt(k_t / (3 J_d))`, which the search finds.
#[test]
fn a_mode_that_outruns_its_excitation_line_has_no_critical_speed() {
    let model = |order: &str| {
        let text = format!(
            "param kt = 1e5 N*m/rad
node n {{}}
disk d {{ at = n mass = 20 kg polar_inertia = 0.4 kg*m^2 diametral_inertia = 0.2 kg*m^2 }}
bearing b {{ at = n kx = 1e6 N/m ky = 1e6 N/m krx = kt kry = kt }}
model m {{ dofs = [x, y, rx, ry] reference = d speed = 1000 rpm }}
fit s {{ free = [bounds(param = kt, from = 1e4 N*m/rad, to = 1e7 N*m/rad)]
  targets = [critical_speed(mode = 4, order = {order}, value = 3000 rpm)] }}
"
        );
        Compiled::from_source("disk.gear", &text, &Options::default())
            .unwrap_or_else(|f| panic!("{:?}", f.diagnostics))
    };
    let c = model("1");
    let setup = Setup::new(&c, None);
    let problem = setup.problem();
    problem.validate().unwrap();
    let e = problem.evaluate(&[1e5]).unwrap_err();
    assert_eq!(e.code.0, "E1117", "{e:?}");
    assert!(e.message.contains("did not settle"), "{}", e.message);
    assert_eq!(
        e.labels[0].span, setup.spec.targets[0].span,
        "the error points at the target"
    );
    let c3 = model("3");
    let setup3 = Setup::new(&c3, None);
    let rpm = setup3.problem().evaluate(&[1e5]).unwrap().values[0];
    let closed = (1e5f64 / (3.0 * 0.2)).sqrt() * 60.0 / (2.0 * PI);
    assert!(
        (rpm / closed - 1.0).abs() < 1e-9,
        "{rpm} rpm, closed form {closed}"
    );
}
