//! The tangent steps against central finite differences of the step map and against the
//! closed-form monodromy `exp(A T)` of a damped linear oscillator.

use nalgebra::{DMatrix, DVector};

use super::super::mesh_law::{ContactState, Stiffness, TransmissionError};
use super::super::newmark::NewmarkParams;
use super::super::rk::Rk4Options;
use super::super::system::{SecondOrderSystem, State};
use super::super::{synthetic, SdofBacklash};
use super::{NewmarkTangent, Rk4Tangent, TangentStep};

fn sdof(omega: f64) -> SecondOrderSystem {
    SdofBacklash {
        zeta: 0.05,
        load: 0.1,
        frequency_ratio: omega,
        stiffness: Stiffness::Harmonic {
            mean: 1.0,
            amplitudes: vec![0.2],
            phases: vec![],
        },
        error: TransmissionError::None,
        inside_ratio: 0.0,
    }
    .system()
    .unwrap()
}

fn rk4(sys: &SecondOrderSystem, h: f64) -> Rk4Tangent<'_> {
    Rk4Tangent::new(sys, h, Rk4Options::default()).unwrap()
}

fn newmark(sys: &SecondOrderSystem, h: f64) -> NewmarkTangent<'_> {
    NewmarkTangent::new(sys, h, NewmarkParams::default()).unwrap()
}

/// `steps` steps from `(t, y)`: the end state, the tangent and the contact states seen.
fn run<S: TangentStep>(
    s: &mut S,
    t: f64,
    y: &[f64],
    steps: usize,
) -> (Vec<f64>, DMatrix<f64>, Vec<Vec<ContactState>>) {
    let n = y.len() / 2;
    let mut st = State::new(
        t,
        DVector::from_column_slice(&y[..n]),
        DVector::from_column_slice(&y[n..]),
    );
    s.start(&st).unwrap();
    let mut seen = Vec::new();
    for _ in 0..steps {
        s.step(&mut st).unwrap();
        seen.push(s.contact().to_vec());
    }
    let mut out = st.q.as_slice().to_vec();
    out.extend_from_slice(st.v.as_slice());
    (out, s.tangent().clone(), seen)
}

/// Largest entry-wise difference between the tangent and central differences of the
/// step map, relative to the largest tangent entry; also checks that no perturbed run
/// crosses a contact boundary the unperturbed run does not (where the map has a kink).
fn fd_error<S: TangentStep>(
    make: &dyn Fn() -> S,
    t: f64,
    y: &[f64],
    steps: usize,
    scale: &[f64],
) -> f64 {
    let (_, tangent, seen) = run(&mut make(), t, y, steps);
    let mut worst: f64 = 0.0;
    let norm = tangent.amax();
    for j in 0..y.len() {
        let eps = 1e-6 * scale[j];
        let mut yp = y.to_vec();
        let mut ym = y.to_vec();
        yp[j] += eps;
        ym[j] -= eps;
        let (fp, _, sp) = run(&mut make(), t, &yp, steps);
        let (fm, _, sm) = run(&mut make(), t, &ym, steps);
        assert_eq!(sp, seen, "perturbation crossed a contact boundary");
        assert_eq!(sm, seen, "perturbation crossed a contact boundary");
        for i in 0..y.len() {
            let fd = (fp[i] - fm[i]) / (2.0 * eps);
            // Compare d y_i / d y_j in the units of the state (scaled columns).
            let err = (fd - tangent[(i, j)]).abs() * scale[j] / scale[i];
            worst = worst.max(err / (norm * scale[j] / scale[i]).max(1e-300));
        }
    }
    worst
}

#[test]
fn sdof_backlash_tangent_matches_finite_differences_in_and_out_of_contact() {
    let sys = sdof(0.9);
    let h = 2.0 * std::f64::consts::PI / 0.9 / 100.0;
    // Drive side (lambda = 1.3 > 1), in the gap (lambda = 0.2) and on the back side
    // (lambda = -1.4), with velocities small enough that 5 steps stay in that state.
    for (y, state) in [
        ([1.3, 0.01], ContactState::Drive),
        ([0.2, 0.05], ContactState::Open),
        ([-1.4, -0.01], ContactState::Back),
    ] {
        for err in [
            fd_error(&|| rk4(&sys, h), 0.3, &y, 5, &[1.0, 1.0]),
            fd_error(&|| newmark(&sys, h), 0.3, &y, 5, &[1.0, 1.0]),
        ] {
            assert!(err < 1e-6, "{state:?}: relative error {err:e}");
        }
        let (_, _, seen) = run(&mut rk4(&sys, h), 0.3, &y, 5);
        assert!(seen.iter().all(|s| s[0] == state));
    }
}

#[test]
fn sdof_backlash_tangent_through_a_contact_change() {
    // Over 40 steps from the gap the oscillator hits the drive flank: the tangent
    // carries the change of contact state (finite differences agree away from the
    // instant of the impact, which the perturbations here do not move across a step).
    let sys = sdof(0.9);
    let h = 2.0 * std::f64::consts::PI / 0.9 / 100.0;
    let y = [0.5, 0.3];
    let (_, _, seen) = run(&mut rk4(&sys, h), 0.0, &y, 40);
    assert!(seen.iter().any(|s| s[0] == ContactState::Open));
    assert!(seen.iter().any(|s| s[0] == ContactState::Drive));
    for err in [
        fd_error(&|| rk4(&sys, h), 0.0, &y, 40, &[1.0, 1.0]),
        fd_error(&|| newmark(&sys, h), 0.0, &y, 40, &[1.0, 1.0]),
    ] {
        assert!(err < 1e-6, "relative error {err:e}");
    }
}

#[test]
fn eight_dof_face_gear_with_friction_and_clearances_matches_finite_differences() {
    // Paper 001's 8-DOF face-gear pair: one mesh with friction and harmonic error, six
    // bearing clearances (some in contact, some open at this start).
    let sys = synthetic::face_gear_8dof(true);
    let n = sys.ndof();
    let hc: Vec<f64> = sys.meshes[0].coupling.to_dense(n).iter().copied().collect();
    let norm2: f64 = hc.iter().map(|x| x * x).sum();
    let mut y = vec![0.0; 2 * n];
    for i in 0..n {
        y[i] = hc[i] * 1.2e-4 / norm2;
    }
    y[1] = 3e-6; // y_p inside its clearance of 1e-5
    let h = 1e-6;
    let scale: Vec<f64> = (0..2 * n)
        .map(|i| if i < n { 1e-5 } else { 1e-5 * 1e4 })
        .collect();
    let (_, _, seen) = run(&mut rk4(&sys, h), 0.0, &y, 3);
    assert!(seen[0].contains(&ContactState::Open));
    assert!(seen[0].contains(&ContactState::Drive));
    for err in [
        fd_error(&|| rk4(&sys, h), 0.0, &y, 3, &scale),
        fd_error(&|| newmark(&sys, h), 0.0, &y, 3, &scale),
    ] {
        assert!(err < 1e-6, "relative error {err:e}");
    }
}

/// `exp(A T)` of `x'' + 2 zeta w x' + w^2 x = 0` in closed form (underdamped).
fn oscillator_exp(w: f64, zeta: f64, t: f64) -> DMatrix<f64> {
    let wd = w * (1.0 - zeta * zeta).sqrt();
    let (s, c) = (wd * t).sin_cos();
    let e = (-zeta * w * t).exp();
    let r = zeta * w / wd;
    DMatrix::from_row_slice(
        2,
        2,
        &[
            e * (c + r * s),
            e * s / wd,
            -e * w * w * s / wd,
            e * (c - r * s),
        ],
    )
}

#[test]
fn linear_oscillator_monodromy_is_exp_at() {
    let (w, zeta) = (3.0, 0.02);
    let sys = SecondOrderSystem::new(
        DMatrix::from_element(1, 1, 2.0),
        DMatrix::from_element(1, 1, 2.0 * 2.0 * zeta * w),
        DMatrix::from_element(1, 1, 2.0 * w * w),
    )
    .unwrap();
    let period = 1.7;
    let steps = 2000;
    let h = period / steps as f64;
    let exact = oscillator_exp(w, zeta, period);
    let (_, phi, _) = run(&mut rk4(&sys, h), 0.0, &[0.1, 0.0], steps);
    // RK4: global error O((w h)^4) ~ 1e-10 here.
    assert!((&phi - &exact).amax() < 1e-9, "{phi} vs {exact}");
    let (_, phi, _) = run(&mut newmark(&sys, h), 0.0, &[0.1, 0.0], steps);
    // Average acceleration: the phase error is w T (w h)^2 / 12 ~ 6e-6 here.
    let bound = w * period * (w * h).powi(2) / 12.0 * 2.0;
    assert!((&phi - &exact).amax() < bound, "{phi} vs {exact}");
}

fn newmark_with(
    sys: &SecondOrderSystem,
    h: f64,
    solver: super::super::newmark::LinearSolver,
) -> NewmarkTangent<'_> {
    let params = NewmarkParams {
        linear_solver: solver,
        ..NewmarkParams::default()
    };
    NewmarkTangent::new(sys, h, params).unwrap()
}

/// A state of `sys` with every mesh loaded on its drive flank by `deflection` (m) and a
/// small velocity, so that a few steps keep the contact states.
fn loaded_state(sys: &SecondOrderSystem, deflection: f64) -> Vec<f64> {
    let n = sys.ndof();
    let mut y = vec![0.0; 2 * n];
    for m in &sys.meshes {
        let h: Vec<f64> = m.coupling.to_dense(n).iter().copied().collect();
        let norm2: f64 = h.iter().map(|x| x * x).sum();
        for i in 0..n {
            y[i] += h[i] * deflection / norm2;
            y[n + i] += 1e-3 * h[i] * deflection / norm2;
        }
    }
    y
}

#[test]
fn banded_newmark_tangent_matches_finite_differences_on_a_meshed_chain() {
    // The band path (Woodbury on the band LU of K^) against central differences of the
    // step map: 8 nodes (48 DOF), three backlash meshes with error, gyroscopic damping.
    use super::super::newmark::LinearSolver;
    let sys = synthetic::chain(8, 3);
    let n = sys.ndof();
    let y = loaded_state(&sys, 6e-5);
    let h = 2.0 * std::f64::consts::PI / 900.0 / 50.0;
    assert!(newmark_with(&sys, h, LinearSolver::Banded)
        .newmark
        .is_banded());
    let scale: Vec<f64> = (0..2 * n)
        .map(|i| if i < n { 1e-5 } else { 1e-5 * 900.0 })
        .collect();
    let err = fd_error(
        &|| newmark_with(&sys, h, LinearSolver::Banded),
        0.1,
        &y,
        4,
        &scale,
    );
    assert!(err < 1e-6, "relative error {err:e}");
}

#[test]
fn banded_and_dense_newmark_tangents_agree_on_the_split_torque_sized_chain() {
    // 198 DOF and ten meshes (the size of paper 000's model), 30 steps: the band path
    // with its reverse Cuthill-McKee order and the dense LU path compute the same
    // derivative through different factorisations.
    use super::super::newmark::LinearSolver;
    let sys = synthetic::chain(33, 10);
    let y = loaded_state(&sys, 6e-5);
    let h = 2.0 * std::f64::consts::PI / 900.0 / 100.0;
    let mut band = newmark_with(&sys, h, LinearSolver::Auto);
    assert!(band.newmark.is_banded());
    let mut dense = newmark_with(&sys, h, LinearSolver::Dense);
    assert!(!dense.newmark.is_banded());
    let (ya, ta, sa) = run(&mut band, 0.0, &y, 30);
    let (yb, tb, sb) = run(&mut dense, 0.0, &y, 30);
    assert_eq!(sa, sb);
    let yscale = ya.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    let ydiff = ya
        .iter()
        .zip(&yb)
        .fold(0.0f64, |a, (p, q)| a.max((p - q).abs()));
    assert!(ydiff <= 1e-9 * yscale, "states differ by {ydiff:e}");
    let diff = (&ta - &tb).amax() / ta.amax();
    assert!(diff < 1e-9, "tangents differ by {diff:e} (relative)");
}

#[test]
fn helical_tilt_mesh_tangent_matches_finite_differences() {
    // The tilt rows of the projected system (paper 003's helical mesh: the moment
    // stiffness and tilting stiffness of `models/helical_pair.gear`).
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/helical_pair.gear");
    let compiled = crate::pipeline::Compiled::from_path(&path, &crate::Options::default())
        .unwrap()
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    let dm = crate::simulate::dynamic_model(&compiled.system, 300.0).unwrap();
    let sys = dm.system;
    assert!(sys.meshes.iter().any(|m| m.tilt.is_some()), "no tilt mesh");
    let n = sys.ndof();
    let mut y = dm.static_state.clone().unwrap_or_else(|| vec![0.0; 2 * n]);
    y.resize(2 * n, 0.0);
    let size = y[..n].iter().fold(1e-7f64, |a, v| a.max(v.abs()));
    let h = 1e-5;
    let scale: Vec<f64> = (0..2 * n)
        .map(|i| if i < n { size } else { size * 1e3 })
        .collect();
    let err = fd_error(&|| newmark(&sys, h), 0.0, &y, 4, &scale);
    assert!(err < 1e-6, "relative error {err:e}");
}

/// The SDOF backlash oscillator with its damping in contact only (`gap_damping = off`).
fn sdof_contact_damping(omega: f64) -> SecondOrderSystem {
    let mut sys = sdof(omega);
    sys.meshes[0].law.damping_mode = super::super::DampingMode::InContact;
    sys
}

fn fraction_params() -> NewmarkParams {
    NewmarkParams {
        contact_fraction_damping: true,
        ..NewmarkParams::default()
    }
}

/// One Newmark step of `sys` from `(t, y)` with `params`: the end state.
fn one_step(
    sys: &SecondOrderSystem,
    h: f64,
    params: NewmarkParams,
    t: f64,
    y: [f64; 2],
) -> [f64; 2] {
    let mut nm = super::super::Newmark::new(sys, h, params).unwrap();
    let mut st = State::new(
        t,
        DVector::from_vec(vec![y[0]]),
        DVector::from_vec(vec![y[1]]),
    );
    nm.start(&st).unwrap();
    nm.step(&mut st).unwrap();
    [st.q[0], st.v[0]]
}

#[test]
fn contact_fraction_step_is_continuous_where_the_plain_step_jumps() {
    // One step entering contact (the half backlash is 1): from q0 in the gap moving at
    // v0 = 1, the step ends on the drive flank when q0 > about 1 - h. Along q0 the plain
    // step's end velocity jumps where the end point crosses the edge: the trapezoidal
    // damping impulse (h/2) c v1 switches on at once, c = 2 zeta = 0.1, h = 0.07, v1 ~ 1,
    // and the end state shares it about equally between velocity and the implicit
    // correction: about 1.7e-3 in v1. The contact-fraction step's changes by what the
    // spacing of q0 (1e-4) gives, times a derivative of order 1.
    let sys = sdof_contact_damping(0.9);
    let h = 2.0 * std::f64::consts::PI / 0.9 / 100.0;
    let jumps = |params: NewmarkParams| {
        let ends: Vec<[f64; 2]> = (0..=400)
            .map(|j| one_step(&sys, h, params, 0.0, [0.9 + 1e-4 * j as f64, 1.0]))
            .collect();
        ends.windows(2)
            .map(|w| (w[1][1] - w[0][1]).abs())
            .fold(0.0f64, f64::max)
    };
    let plain = jumps(NewmarkParams::default());
    let fraction = jumps(fraction_params());
    println!("largest change of v1: plain {plain:e}, contact fraction {fraction:e}");
    assert!(plain > 1e-3, "plain step: largest change of v1 {plain:e}");
    assert!(
        fraction < 3e-4,
        "contact-fraction step: largest change of v1 {fraction:e}"
    );
}

#[test]
fn contact_fraction_tangent_matches_finite_differences_across_contact_changes() {
    // 40 steps from the gap onto the drive flank and, from the drive flank, back into
    // the gap: the step that crosses an edge weights the damping by its fraction in
    // contact, and the tangent carries that weight's dependence on the start and end
    // deflections (without it, finite differences and tangent differ by the damping
    // impulse's derivative, about 0.1/h relative).
    let sys = sdof_contact_damping(0.9);
    let h = 2.0 * std::f64::consts::PI / 0.9 / 100.0;
    let make = || NewmarkTangent::new(&sys, h, fraction_params()).unwrap();
    for y in [[0.5, 0.3], [1.3, -0.4]] {
        let (_, _, seen) = run(&mut make(), 0.0, &y, 40);
        assert!(seen.iter().any(|s| s[0] == ContactState::Open), "{y:?}");
        assert!(seen.iter().any(|s| s[0] == ContactState::Drive), "{y:?}");
        let err = fd_error(&make, 0.0, &y, 40, &[1.0, 1.0]);
        assert!(err < 1e-6, "{y:?}: relative error {err:e}");
    }
}

#[test]
fn contact_fraction_step_is_the_plain_step_without_a_crossing() {
    // Whole steps on the drive flank, in the gap and on the back side: the same bits.
    let sys = sdof_contact_damping(0.9);
    let h = 2.0 * std::f64::consts::PI / 0.9 / 100.0;
    for y in [[1.3, 0.01], [0.2, 0.05], [-1.4, -0.01]] {
        assert_eq!(
            one_step(&sys, h, NewmarkParams::default(), 0.3, y),
            one_step(&sys, h, fraction_params(), 0.3, y),
            "{y:?}"
        );
    }
}
