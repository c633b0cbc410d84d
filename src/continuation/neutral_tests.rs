//! Why the branch of `models/split_torque_face_gear.gear` (paper 000) has Floquet
//! multipliers of modulus 1.000: the modes of the linear part that no damper touches.

use nalgebra::{DMatrix, SymmetricEigen};

use super::arclength::Family;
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

#[test]
#[ignore = "investigation: prints the modal damping of paper 000's model"]
fn split_torque_undamped_modes() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/split_torque_face_gear.gear");
    let model = crate::pipeline::Compiled::from_path(&path, &crate::Options::default())
        .unwrap()
        .unwrap();
    let rpm = |v: f64| v * std::f64::consts::TAU / 60.0;
    let spec = ContinueSpec {
        from: rpm(8000.0),
        to: rpm(8010.0),
        integrator: crate::analysis::Integrator::Newmark,
        ..Default::default()
    };
    let family = family_of(&model, &spec).unwrap();
    let s = family.at(rpm(8000.0)).unwrap();
    let t = s.step * s.steps as f64;
    for (w, z) in modal_damping(&s.system) {
        eprintln!(
            "w {w:.4e} rad/s  f {:.1} Hz  zeta {z:.3e}  |mu| exact {:.9}  angle {:.4}",
            w / std::f64::consts::TAU,
            (-z * w * t).exp(),
            (w * t * (1.0 - z * z).max(0.0).sqrt()) % std::f64::consts::TAU
        );
    }
}
