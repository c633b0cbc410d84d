//! A synthetic model for tests and benchmarks (not part of the modelling API): a chain of
//! 6-DOF nodes with banded `M`, `C` (Rayleigh plus gyroscopic) and `K`, and meshes with
//! harmonic stiffness, backlash and transmission error between distant nodes.

use nalgebra::DMatrix;

use super::mesh_law::{MeshLaw, Stiffness, TransmissionError};
use super::system::{Coupling, Mesh, SecondOrderSystem};

/// A synthetic shaft-like system: `nodes` 6-DOF nodes in a chain (6x6 blocks), Rayleigh
/// damping plus a skew gyroscopic part, and `meshes` meshes between distant nodes.
pub fn chain(nodes: usize, meshes: usize) -> SecondOrderSystem {
    chain_of_parts(nodes, meshes, nodes)
}

/// `parts` separate chains ("shafts") of `nodes` 6-DOF nodes each, built as [`chain`]
/// builds one (the chains numbered one after the other), coupled only by the `meshes`
/// meshes: a linear part of independent blocks, as a geared system's shafts are without
/// their meshes (the case of `LinearSolver::Blocks`).
pub fn shafts(parts: usize, nodes: usize, meshes: usize) -> SecondOrderSystem {
    chain_of_parts(parts * nodes, meshes, nodes.max(1))
}

/// A chain of `nodes` nodes without the links between node `a` and `a + 1` where
/// `a + 1` is a multiple of `part`.
fn chain_of_parts(nodes: usize, meshes: usize, part: usize) -> SecondOrderSystem {
    let n = 6 * nodes;
    let mut m = DMatrix::<f64>::zeros(n, n);
    let mut k = DMatrix::<f64>::zeros(n, n);
    let mut g = DMatrix::<f64>::zeros(n, n);
    for a in 0..nodes {
        for d in 0..6 {
            let i = 6 * a + d;
            m[(i, i)] = if d < 3 { 2.0 + 0.1 * a as f64 } else { 0.01 };
            k[(i, i)] += 1e5;
        }
        // Gyroscopic coupling of the two tilts of a node.
        let (i, j) = (6 * a + 3, 6 * a + 4);
        g[(i, j)] = 0.05;
        g[(j, i)] = -0.05;
        if a + 1 < nodes && (a + 1) % part != 0 {
            for d in 0..6 {
                for e in 0..6 {
                    let s = if d == e {
                        3e6
                    } else {
                        2e5 / (1.0 + (d + e) as f64)
                    };
                    let (i, j) = (6 * a + d, 6 * (a + 1) + e);
                    let (ii, jj) = (6 * a + e, 6 * (a + 1) + d);
                    k[(i, j)] -= s;
                    k[(jj, ii)] -= s;
                    if d == e {
                        k[(i, i)] += s;
                        k[(j, j)] += s;
                    }
                }
            }
        }
    }
    // Keep K symmetric positive definite: diagonal dominance.
    for i in 0..n {
        let off: f64 = (0..n).filter(|&j| j != i).map(|j| k[(i, j)].abs()).sum();
        k[(i, i)] = k[(i, i)].max(off * 1.01);
    }
    let c = &m * 5.0 + &k * 1e-5 + g;
    let mut sys =
        SecondOrderSystem::new(m, c, k).expect("synthetic matrices are square and finite");
    for i in 0..meshes {
        let a = (3 * i + 1) % nodes;
        let b = (nodes - 1 - 2 * i) % nodes;
        let b = if b == a { (a + 3) % nodes } else { b };
        let h = Coupling::sparse(&[
            (6 * a, 0.34),
            (6 * a + 1, 0.94),
            (6 * a + 5, 0.05),
            (6 * b, -0.34),
            (6 * b + 1, -0.94),
            (6 * b + 5, 0.08),
        ]);
        let law = MeshLaw::new(
            900.0 + 10.0 * i as f64,
            Stiffness::Harmonic {
                mean: 2e8,
                amplitudes: vec![0.1, 0.02],
                phases: vec![0.0, 0.3],
            },
        )
        .with_phase(0.37 * i as f64)
        .with_backlash(3e-5, 0.0)
        .with_error(TransmissionError::Harmonic {
            amplitudes: vec![1.8e-5],
            phases: vec![0.1 * i as f64],
        })
        .with_damping(1200.0);
        sys.add_mesh(Mesh::new(format!("mesh{i}"), h, law))
            .expect("synthetic mesh is valid");
    }
    sys.load.add_constant(Coupling::unit(5, 1.0), 50.0);
    sys.load
        .add_harmonic(Coupling::unit(6 * (nodes - 1) + 5, 1.0), 5.0, 300.0, 0.0);
    sys
}

/// Paper 001's helical face-gear pair, 8 DOF `{X_p, Y_p, Z_p, theta_p, X_g, Y_g, Z_g,
/// theta_g}` (eqs. 2, 3, 7, 12), with plausible parameters (the paper leaves masses and
/// stiffnesses out): one mesh with harmonic stiffness, backlash, harmonic error and
/// friction, linear bearings, optionally the six bearing clearances of eq. (11).
pub fn face_gear_8dof(clearances: bool) -> SecondOrderSystem {
    use super::system::{Clearance, Friction};
    let (an, beta) = (20f64.to_radians(), 15f64.to_radians());
    let (a1, a2, a3, a4, a5, a6) = (
        an.sin() * beta.sin(),
        an.sin() * beta.cos(),
        an.cos() * beta.sin(),
        an.cos() * beta.cos(),
        an.sin(),
        an.cos(),
    );
    let (mp, mg, jp, jg, rp, rg) = (2.0, 6.0, 2e-3, 5e-2, 0.04, 0.12);
    let (kb, cb) = (1e8, 500.0);
    let m = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&[
        mp, mp, mp, jp, mg, mg, mg, jg,
    ]));
    let mut k = DMatrix::<f64>::zeros(8, 8);
    let mut c = DMatrix::<f64>::zeros(8, 8);
    for i in [0, 1, 2, 4, 5, 6] {
        if !clearances {
            k[(i, i)] = kb;
        }
        c[(i, i)] = cb;
    }
    let mut sys = SecondOrderSystem::new(m, c, k).expect("8-DOF matrices are valid");
    let h = Coupling::dense(&[a5, a3, a4, a4 * rp, -a5, -a3, -a4, -a4 * rg]);
    let fdir = Coupling::dense(&[a6, -a1, -a2, -a2 * rp, -a6, a1, a2, a2 * rg]);
    let wm = std::f64::consts::TAU * 1000.0;
    let law = MeshLaw::new(
        wm,
        Stiffness::Harmonic {
            mean: 3e8,
            amplitudes: vec![0.2],
            phases: vec![],
        },
    )
    .with_backlash(5e-5, 0.0)
    .with_error(TransmissionError::Harmonic {
        amplitudes: vec![1e-5],
        phases: vec![0.3],
    })
    .with_damping(1000.0);
    sys.add_mesh(Mesh::new("pinion-face", h, law).with_friction(Friction::new(0.05, fdir, 0.45)))
        .expect("8-DOF mesh is valid");
    if clearances {
        for (i, name) in [
            (0, "xp"),
            (1, "yp"),
            (2, "zp"),
            (4, "xg"),
            (5, "yg"),
            (6, "zg"),
        ] {
            sys.add_clearance(Clearance::new(
                format!("bearing-{name}"),
                Coupling::unit(i, 1.0),
                kb,
                0.0,
                1e-5,
                0.05,
            ))
            .expect("8-DOF clearance is valid");
        }
    }
    sys.load.add_constant(Coupling::unit(3, 1.0), 100.0);
    sys.load.add_constant(Coupling::unit(7, 1.0), -300.0);
    sys.load.add_harmonic(
        Coupling::unit(3, 1.0),
        10.0,
        wm / 23.0,
        -std::f64::consts::FRAC_PI_2,
    );
    sys
}

/// [`chain`] reduced by Craig-Bampton (`crate::reduction`) with `modes` fixed-interface
/// modes, every DOF its meshes touch kept: the system the integrators step when a model
/// sets `reduction = craig_bampton(modes = N)`. `None` when the reduction cannot be built
/// (more modes than the interior has).
pub fn chain_reduced(nodes: usize, meshes: usize, modes: usize) -> Option<SecondOrderSystem> {
    use crate::reduction::{basis, reduce_system, touched_dofs, Reduction};
    let full = chain(nodes, meshes);
    let boundary = touched_dofs(&full);
    let b = basis(
        Reduction::CraigBampton { modes },
        &full.mass,
        &full.stiffness,
        &boundary,
    )
    .ok()??;
    reduce_system(&full, &b).ok()
}
