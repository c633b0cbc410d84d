use super::*;
use crate::dynamics::{MeshLaw, Stiffness};

/// A uniform cantilever in bending: `elements` Euler-Bernoulli elements (Hermite cubics,
/// consistent mass; e.g. Przemieniecki, "Theory of Matrix Structural Analysis", 1968),
/// clamped at node 0, DOFs `[w_1, theta_1, ..., w_n, theta_n]`.
fn cantilever(elements: usize, ei: f64, rho_a: f64, length: f64) -> (DMatrix<f64>, DMatrix<f64>) {
    let l = length / elements as f64;
    let ke = DMatrix::from_row_slice(
        4,
        4,
        &[
            12.0,
            6.0 * l,
            -12.0,
            6.0 * l, //
            6.0 * l,
            4.0 * l * l,
            -6.0 * l,
            2.0 * l * l, //
            -12.0,
            -6.0 * l,
            12.0,
            -6.0 * l, //
            6.0 * l,
            2.0 * l * l,
            -6.0 * l,
            4.0 * l * l,
        ],
    ) * (ei / l.powi(3));
    let me = DMatrix::from_row_slice(
        4,
        4,
        &[
            156.0,
            22.0 * l,
            54.0,
            -13.0 * l, //
            22.0 * l,
            4.0 * l * l,
            13.0 * l,
            -3.0 * l * l, //
            54.0,
            13.0 * l,
            156.0,
            -22.0 * l, //
            -13.0 * l,
            -3.0 * l * l,
            -22.0 * l,
            4.0 * l * l,
        ],
    ) * (rho_a * l / 420.0);
    let n = 2 * elements;
    let (mut k, mut m) = (DMatrix::zeros(n + 2, n + 2), DMatrix::zeros(n + 2, n + 2));
    for e in 0..elements {
        for a in 0..4 {
            for b in 0..4 {
                k[(2 * e + a, 2 * e + b)] += ke[(a, b)];
                m[(2 * e + a, 2 * e + b)] += me[(a, b)];
            }
        }
    }
    // Clamp node 0: drop its two DOFs.
    (
        k.view((2, 2), (n, n)).into_owned(),
        m.view((2, 2), (n, n)).into_owned(),
    )
}

const EI: f64 = 2.1e11 * 1e-8;
const RHO_A: f64 = 7850.0 * 1e-4;
const LENGTH: f64 = 1.5;

/// Cantilever frequencies (rad/s) from the closed form `beta_n L` of
/// `cos(bL) cosh(bL) = -1` (Blevins, "Formulas for Natural Frequency and Mode Shape",
/// 1979, table 8-1): 1.87510407, 4.69409113, 7.85475744, 10.99554073.
fn cantilever_closed_form() -> [f64; 4] {
    [1.875_104_07, 4.694_091_13, 7.854_757_44, 10.995_540_73]
        .map(|bl: f64| bl * bl * (EI / (RHO_A * LENGTH.powi(4))).sqrt())
}

fn frequencies(m: &DMatrix<f64>, k: &DMatrix<f64>) -> Vec<f64> {
    let (w2, _) = undamped(m, k).unwrap();
    w2.iter().map(|x| x.sqrt()).collect()
}

#[test]
fn craig_bampton_of_a_cantilever_keeps_its_low_frequencies() {
    let (k, m) = cantilever(40, EI, RHO_A, LENGTH);
    let n = k.nrows();
    // Boundary: the tip's deflection and slope, and the mid-span deflection.
    let boundary = vec![n / 2 - 2, n - 2, n - 1];
    let exact = cantilever_closed_form();
    let full = frequencies(&m, &k);
    for (f, e) in full.iter().zip(exact) {
        // The 40-element model itself: within 1e-5 of the closed form for these four
        // (its discretisation error is largest at the fourth, 4.0e-6).
        assert!((f - e).abs() / e < 1e-5, "full {f} vs closed form {e}");
    }
    let mut last = f64::INFINITY;
    // The largest relative error of the first four frequencies against the full model,
    // measured 2.18e-2, 5.29e-3 and 4.64e-4: each bound is about twice that.
    for (modes, bound) in [(2, 4e-2), (4, 1e-2), (8, 1e-3)] {
        let b = craig_bampton(&m, &k, &boundary, modes).unwrap();
        assert_eq!(b.reduced_dofs(), 3 + modes);
        let red = frequencies(&b.project_matrix(&m), &b.project_matrix(&k));
        let worst = (0..4)
            .map(|i| (red[i] - full[i]) / full[i])
            .fold(0.0f64, |a, e| {
                // Rayleigh-Ritz: a reduced model is never softer than the full one.
                assert!(
                    e > -1e-12,
                    "{modes} modes: reduced below the full model by {e}"
                );
                a.max(e.abs())
            });
        let to_closed = (0..4)
            .map(|i| ((red[i] - exact[i]) / exact[i]).abs())
            .fold(0.0f64, f64::max);
        assert!(
            to_closed < worst + 1e-5,
            "{modes} modes: {to_closed} from the closed form"
        );
        eprintln!("craig_bampton({modes}): first four frequencies within {worst:.2e} of the full model, {to_closed:.2e} of the closed form");
        assert!(
            worst < last,
            "{modes} modes: {worst} not better than {last}"
        );
        assert!(worst < bound, "{modes} modes: {worst}");
        last = worst;
    }
    // The estimate compares exactly those frequencies against the full model's.
    let b = craig_bampton(&m, &k, &boundary, 8).unwrap();
    let est = estimate(Reduction::CraigBampton { modes: 8 }, &b, &m, &k).unwrap();
    assert!(est.modes_compared >= 4, "{est:?}");
    // Its range ends at the first interior mode left out (3982 Hz here), and the
    // frequencies next to it are far off (measured 1.39 at the eleventh): the largest
    // error over the range is at least that of the first four.
    assert!(est.max_relative_error >= last, "{est:?}");
    assert_eq!(
        (est.full_dofs, est.reduced_dofs, est.boundary_dofs),
        (n, 11, 3)
    );
}

#[test]
fn craig_bampton_is_exact_for_static_loads_at_the_boundary() {
    let (k, m) = cantilever(30, EI, RHO_A, LENGTH);
    let n = k.nrows();
    let boundary = vec![n / 3, n - 2, n - 1];
    let b = craig_bampton(&m, &k, &boundary, 3).unwrap();
    let mut f = DVector::zeros(n);
    f[n - 2] = 1000.0; // tip force
    f[n / 3] = -400.0; // force at a node a third of the way along
    f[n - 1] = 50.0; // tip moment
    let full = k.clone().cholesky().unwrap().solve(&f);
    let kr = b.project_matrix(&k);
    let p = kr.cholesky().unwrap().solve(&(b.t.transpose() * &f));
    let x = &b.t * p;
    for i in 0..n {
        assert!(
            (x[i] - full[i]).abs() <= 1e-10 * full.amax(),
            "DOF {i}: {} vs {}",
            x[i],
            full[i]
        );
    }
    // And the tip deflection under a tip force alone is P L^3 / (3 EI) (closed form).
    let mut tip = DVector::zeros(n);
    tip[n - 2] = 1000.0;
    let p = b
        .project_matrix(&k)
        .cholesky()
        .unwrap()
        .solve(&(b.t.transpose() * &tip));
    let w = (&b.t * p)[n - 2];
    let closed = 1000.0 * LENGTH.powi(3) / (3.0 * EI);
    assert!((w - closed).abs() / closed < 1e-10, "{w} vs {closed}");
}

#[test]
fn a_free_interior_is_refused_with_its_dof() {
    // DOF 0 is grounded and tied to the boundary DOF 1; DOFs 2 and 3 are tied only to
    // each other: with the boundary held they are free to move together.
    let k = DMatrix::from_row_slice(
        4,
        4,
        &[
            2.0, -1.0, 0.0, 0.0, //
            -1.0, 1.0, 0.0, 0.0, //
            0.0, 0.0, 1.0, -1.0, //
            0.0, 0.0, -1.0, 1.0,
        ],
    );
    let m = DMatrix::identity(4, 4);
    assert_eq!(
        craig_bampton(&m, &k, &[1], 1).unwrap_err(),
        ReductionError::FreeInterior { dof: 2 }
    );
    assert_eq!(
        craig_bampton(&m, &k, &[1, 2], 5).unwrap_err(),
        ReductionError::Count {
            asked: 5,
            available: 2
        }
    );
}

#[test]
fn modal_keeps_the_lowest_modes_exactly() {
    let (k, m) = cantilever(20, EI, RHO_A, LENGTH);
    let b = modal(&m, &k, 5).unwrap();
    let red = frequencies(&b.project_matrix(&m), &b.project_matrix(&k));
    let full = frequencies(&m, &k);
    for i in 0..5 {
        assert!((red[i] - full[i]).abs() < 1e-9 * full[i], "{i}");
    }
    assert!(modal(&m, &k, 0).is_err());
}

#[test]
fn parse_reads_every_form_and_refuses_the_rest() {
    assert_eq!(Reduction::parse("none"), Ok(Reduction::None));
    assert_eq!(
        Reduction::parse("modal(40)"),
        Ok(Reduction::Modal { count: 40 })
    );
    assert_eq!(
        Reduction::parse("craig_bampton(modes = 12)"),
        Ok(Reduction::CraigBampton { modes: 12 })
    );
    assert_eq!(
        Reduction::parse("craig_bampton:20"),
        Ok(Reduction::CraigBampton { modes: 20 })
    );
    for bad in [
        "",
        "modal",
        "modal(x)",
        "craig_bampton(count=3)",
        "guyan(2)",
        "modal:",
    ] {
        assert!(Reduction::parse(bad).is_err(), "{bad}");
    }
    let r = Reduction::CraigBampton { modes: 7 };
    assert_eq!(Reduction::parse(&r.text()), Ok(r));
}

/// A chain of four masses with a mesh-like spring between DOFs 0 and 3: the reduced
/// system keeps the coupling on the boundary coordinates, and a static load there gives
/// the full model's deflection.
#[test]
fn reduced_system_keeps_couplings_on_the_boundary() {
    let k = DMatrix::from_row_slice(
        4,
        4,
        &[
            2.0, -1.0, 0.0, 0.0, //
            -1.0, 2.0, -1.0, 0.0, //
            0.0, -1.0, 2.0, -1.0, //
            0.0, 0.0, -1.0, 2.0,
        ],
    ) * 1e6;
    let m = DMatrix::identity(4, 4);
    let mut sys = SecondOrderSystem::new(m.clone(), k.clone() * 1e-4, k.clone()).unwrap();
    let h = Coupling::sparse(&[(0, 1.0), (3, -1.0)]);
    sys.add_mesh(Mesh::new(
        "m",
        h,
        MeshLaw::new(1000.0, Stiffness::Constant(1e5)),
    ))
    .unwrap();
    let boundary = touched_dofs(&sys);
    assert_eq!(boundary, vec![0, 3]);
    let b = craig_bampton(&m, &k, &boundary, 1).unwrap();
    let r = reduce_system(&sys, &b).unwrap();
    assert_eq!(r.ndof(), 3);
    let hr: Vec<(usize, f64)> = r.meshes[0].coupling.entries().collect();
    assert_eq!(hr, vec![(0, 1.0), (1, -1.0)]);
    // A state in the span of T maps back to itself.
    let x = b.expand(&[1e-3, -2e-3, 5e-4]);
    let p = b.coordinates_of(&m, &x).unwrap();
    for (a, e) in p.iter().zip([1e-3, -2e-3, 5e-4]) {
        assert!((a - e).abs() < 1e-15, "{a} vs {e}");
    }
}
