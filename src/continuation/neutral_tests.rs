//! Why the branch of `models/split_torque_face_gear.gear` (paper 000) has Floquet
//! multipliers of modulus 1.000: the modes of the linear part that no damper touches.

use nalgebra::{DMatrix, SymmetricEigen};

use super::arclength::{Family, Setting};
use super::model::{family_of, ContinueSpec};

/// The undamped modes of `sys` with every mesh at its mean stiffness and its damping in
/// contact: (natural frequency rad/s, modal damping ratio), all modes, ascending.
fn modal_damping(sys: &crate::dynamics::SecondOrderSystem) -> Vec<(f64, f64)> {
    let n = sys.ndof();
    let mut k = sys.stiffness.clone();
    let mut c = sys.velocity.clone();
    for m in &sys.meshes {
        let h = m.coupling.to_dense(n);
        k += &h * h.transpose() * m.law.stiffness.mean();
        c += &h * h.transpose() * m.law.damping;
    }
    let l = nalgebra::Cholesky::new(sys.mass.clone()).unwrap().l();
    let linv = l.try_inverse().unwrap();
    let sym = &linv * &k * linv.transpose();
    let eig = SymmetricEigen::new((&sym + sym.transpose()) * 0.5);
    let shapes: DMatrix<f64> = linv.transpose() * &eig.eigenvectors;
    let mut out: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let phi = shapes.column(i);
            let w = eig.eigenvalues[i].max(0.0).sqrt();
            let ci = (phi.transpose() * &c * phi)[(0, 0)];
            (w, if w > 0.0 { ci / (2.0 * w) } else { f64::NAN })
        })
        .collect();
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// Paper 000's model (`models/split_torque_face_gear.gear`, Newmark) as the speed
/// continuation sets it up over `range` (rpm), at `at` rpm.
pub(super) fn paper000_setting(range: (f64, f64), at: f64) -> Setting {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/split_torque_face_gear.gear");
    let model = crate::pipeline::Compiled::from_path(&path, &crate::Options::default())
        .unwrap()
        .unwrap();
    let rpm = |v: f64| v * std::f64::consts::TAU / 60.0;
    let spec = ContinueSpec {
        from: rpm(range.0),
        to: rpm(range.1),
        integrator: crate::analysis::Integrator::Newmark,
        ..Default::default()
    };
    family_of(&model, &spec).unwrap().at(rpm(at)).unwrap()
}

#[test]
fn split_torque_unit_multipliers_are_an_undamped_mode_not_the_rigid_rotation() {
    // Paper 000's model at 8000 rpm (no reduction), every mesh at its mean stiffness
    // and with its contact damping: the modal damping ratios phi^T C phi / (2 w) of the
    // modes of (M, K). Exactly one mode has w ~ 0: the rigid rotation of the closed
    // drive line, which the shooting's reduction removes (`Reduction::of`). Five modes
    // at 21.9 kHz (one per pinion shaft: the five are identical) have a damping ratio of
    // round-off size: no damper (bearings without spin damping, meshes along their line
    // of action) touches their shapes, so their multipliers lie on the unit circle,
    // exp(i w T) exactly, and Newmark's average-acceleration rule keeps an undamped
    // mode's multiplier on it too. That is where the branch's |mu| = 1.000 comes from.
    let s = paper000_setting((8000.0, 8010.0), 8000.0);
    let modes = modal_damping(&s.system);
    let rigid: Vec<_> = modes.iter().filter(|m| m.0 < 1.0).collect();
    assert_eq!(rigid.len(), 1, "{rigid:?}");
    let undamped: Vec<_> = modes
        .iter()
        .filter(|m| m.0 >= 1.0 && m.1.abs() < 1e-12)
        .collect();
    assert_eq!(undamped.len(), 5, "{undamped:?}");
    for (w, _) in &undamped {
        let f = w / std::f64::consts::TAU;
        assert!((f - 21894.4).abs() < 1.0, "{f} Hz");
    }
    // Every other elastic mode is damped (ratio above 1e-9).
    assert!(modes
        .iter()
        .filter(|m| m.0 >= 1.0 && m.1.abs() >= 1e-12)
        .all(|m| m.1 > 1e-9));
}
