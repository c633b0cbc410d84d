use super::*;
use crate::lower::tests::graph;
use crate::test_models;

fn system(src: &str) -> System {
    assemble(&graph(src), None)
        .unwrap_or_else(|d| panic!("{:?}", d.iter().map(|d| &d.message).collect::<Vec<_>>()))
}

fn sym_eigenvalues(a: &Mat<f64>) -> Vec<f64> {
    let e = a.self_adjoint_eigenvalues(faer::Side::Lower).unwrap();
    e.to_vec()
}

#[test]
fn structure_of_every_model() {
    // M symmetric positive definite, K symmetric positive semi-definite, C symmetric, G
    // skew-symmetric, for every test model and models/ross_rotor.gear.
    for (name, src) in test_models::ALL {
        let s = system(src);
        let n = s.n();
        let g = s.g_unit.clone();
        let scale = |m: &Mat<f64>| {
            (0..n)
                .flat_map(|i| (0..n).map(move |j| (i, j)))
                .map(|(i, j)| m[(i, j)].abs())
                .fold(0.0, f64::max)
        };
        for i in 0..n {
            for j in 0..n {
                assert_eq!(s.m[(i, j)], s.m[(j, i)], "{name} M");
                assert_eq!(s.k[(i, j)], s.k[(j, i)], "{name} K");
                assert_eq!(s.c[(i, j)], s.c[(j, i)], "{name} C");
                assert_eq!(g[(i, j)], -g[(j, i)], "{name} G");
            }
        }
        let em = sym_eigenvalues(&s.m);
        assert!(em[0] > 0.0, "{name}: M not positive definite ({})", em[0]);
        assert!(s.m.llt(faer::Side::Lower).is_ok(), "{name}");
        let ek = sym_eigenvalues(&s.k);
        assert!(
            ek[0] >= -1e-9 * scale(&s.k),
            "{name}: K has eigenvalue {}",
            ek[0]
        );
    }
}

#[test]
fn massless_dof_is_a_diagnostic_naming_the_node() {
    let src = format!("{}\nnode lonely {{ position = [0 mm, 200 mm, 0 mm] }}\nbearing bl {{ at = lonely  kx = 1e6 N/m }}\n", test_models::T1);
    let e = assemble(&graph(&src), None).unwrap_err();
    assert_eq!(e.len(), 1);
    assert_eq!(e[0].code, codes::MASSLESS_DOF);
    assert!(
        e[0].message.contains("`lonely`") && e[0].message.contains("x, y, z, rx, ry, rz"),
        "{}",
        e[0].message
    );
}

#[test]
fn gyroscopic_matrix_scales_with_each_rotor_speed() {
    // t1: gear g2 turns at -1/2 of g1; its rotor's G entry is -1/2 J_p2 per rad/s of reference.
    let s = system(test_models::T1);
    let gr = &s.graph;
    let g2 = gr.bodies.iter().find(|b| b.name == "g2").unwrap();
    let node = g2.node;
    let (rx, ry) = (
        gr.dofs.index(node, 3).unwrap(),
        gr.dofs.index(node, 4).unwrap(),
    );
    // Shaft elements add their own polar inertia, so compare against the shaft-only system.
    let mut no_g2 = gr.clone();
    no_g2.elements.retain(|e| e.name != "g2");
    let s0 = assemble(&no_g2, None).unwrap();
    let d = s.g_unit[(rx, ry)] - s0.g_unit[(rx, ry)];
    assert!(
        (d - (-0.5 * g2.jp)).abs() < 1e-12 * g2.jp,
        "{d} vs {}",
        -0.5 * g2.jp
    );
}

#[test]
fn snapshot_is_deterministic_and_stable() {
    let a = system(test_models::T1).snapshot();
    let b = system(test_models::T1).snapshot();
    assert_eq!(a, b);
    assert!(
        a.contains("dofs 36 (6 per node: x y z rx ry rz)"),
        "{}",
        &a[..300]
    );
    insta::assert_snapshot!("ross_rotor_system", system(test_models::ROSS).snapshot());
    insta::assert_snapshot!(
        "torsional_pair_system",
        system(test_models::TORSIONAL_PAIR).snapshot()
    );
}

#[test]
fn matrix_market_and_dofs_csv() {
    let s = system(test_models::TORSIONAL_PAIR);
    let mm = matrix_market(&s.sparse.k);
    assert!(
        mm.starts_with("%%MatrixMarket matrix coordinate real general\n2 2 4\n"),
        "{mm}"
    );
    assert_eq!(s.dofs_csv(), "index,node,dof\n0,n1,rz\n1,n2,rz\n");
}

/// The dense assembly this module used before the sparse one (an independent computation to
/// compare with): accumulate every projected element matrix into dense arrays in element
/// order, then symmetrise in place (`G`: skew part, zero diagonal).
fn dense_reference(graph: &ElementGraph) -> [Mat<f64>; 4] {
    let n = graph.dofs.len();
    let kept = &graph.dofs.kept;
    let nk = kept.len();
    let mut out: [Mat<f64>; 4] = std::array::from_fn(|_| Mat::zeros(n, n));
    for e in &graph.elements {
        let ne = e.nodes.len();
        let mut p = DMatrix::<f64>::zeros(6 * ne, nk * ne);
        let mut idx = Vec::new();
        let mut group = Vec::new();
        for (a, &node) in e.nodes.iter().enumerate() {
            let t = lift6(&graph.nodes[node].frame);
            for r in 0..6 {
                for (j, &d) in kept.iter().enumerate() {
                    p[(6 * a + r, nk * a + j)] = t[(r, d)];
                }
            }
            idx.extend((0..nk).map(|j| node * nk + j));
            group.extend(kept.iter().map(|&d| 2 * a + d / 3));
        }
        for (target, mat) in out.iter_mut().zip([&e.m, &e.c, &e.g, &e.k]) {
            if let Some(mat) = mat {
                // The element's round-off couplings are dropped as the assembly drops
                // them: the rule has its own test
                // (`round_trip_of_an_angled_element_keeps_the_local_zeros`); this
                // reference checks the accumulation, the pattern and the symmetry.
                let r = super::without_roundoff_couplings(p.transpose() * mat * &p, &group);
                for (a, &ia) in idx.iter().enumerate() {
                    for (b, &ib) in idx.iter().enumerate() {
                        target[(ia, ib)] += r[(a, b)];
                    }
                }
            }
        }
    }
    for (w, mat) in out.iter_mut().enumerate() {
        for i in 0..n {
            if w == 2 {
                mat[(i, i)] = 0.0;
            }
            for j in 0..i {
                if w == 2 {
                    let v = 0.5 * (mat[(i, j)] - mat[(j, i)]);
                    mat[(i, j)] = v;
                    mat[(j, i)] = -v;
                } else {
                    let v = 0.5 * (mat[(i, j)] + mat[(j, i)]);
                    mat[(i, j)] = v;
                    mat[(j, i)] = v;
                }
            }
        }
    }
    out
}

/// Matrix Market text of a dense matrix, written column by column (the former output).
fn dense_matrix_market(m: &Mat<f64>) -> String {
    let mut entries = Vec::new();
    for j in 0..m.ncols() {
        for i in 0..m.nrows() {
            if m[(i, j)] != 0.0 {
                entries.push(format!("{} {} {:e}", i + 1, j + 1, m[(i, j)]));
            }
        }
    }
    format!(
        "%%MatrixMarket matrix coordinate real general\n{} {} {}\n{}\n",
        m.nrows(),
        m.ncols(),
        entries.len(),
        entries.join("\n")
    )
}

fn shipped_and_test_systems() -> Vec<(String, System)> {
    let mut out: Vec<(String, System)> = test_models::ALL
        .iter()
        .map(|(name, src)| (name.to_string(), system(src)))
        .collect();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models");
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "gear"))
        .collect();
    paths.sort();
    for p in paths {
        let built = crate::pipeline::build_path(&p, &Default::default(), None).unwrap();
        let sys = built
            .system
            .unwrap_or_else(|| panic!("{}: no system", p.display()));
        out.push((p.display().to_string(), sys));
    }
    out
}

#[test]
fn sparse_assembly_equals_dense_assembly_exactly() {
    // Independent computation: the dense accumulation above. Every entry of M, C, G_unit, K
    // must agree bit for bit (same terms summed in the same order), the dense views must be
    // the sparse matrices, the sparse pattern must hold exactly the nonzero entries, and the
    // symmetry must be exact in the sparse form too.
    for (name, s) in shipped_and_test_systems() {
        if s.is_cross_coupled() || s.carrier_frame.is_some() {
            // The dense reference symmetrises K and C; a model with cross-coupled bearings
            // keeps their skew part (`with_skew_part`), tested against the bearing's
            // coefficients in `lower::bearing_law`'s tests. It has no carrier-frame terms
            // either (Coriolis in G, centripetal in K), tested entry by entry in
            // `assemble::carrier_frame`'s tests.
            continue;
        }
        let reference = dense_reference(&s.graph);
        let n = s.n();
        let sp = &s.sparse;
        let pairs = [
            ("M", &sp.m, &s.m),
            ("C", &sp.c, &s.c),
            ("G", &sp.g_unit, &s.g_unit),
            ("K", &sp.k, &s.k),
        ];
        for (((what, sparse, dense), want), nnz) in pairs.into_iter().zip(&reference).zip(sp.nnz())
        {
            let from_sparse = sparse.to_dense();
            let mut nonzero = 0;
            for i in 0..n {
                for j in 0..n {
                    let w = want[(i, j)];
                    assert_eq!(
                        from_sparse[(i, j)].to_bits(),
                        (w + 0.0).to_bits(),
                        "{name} {what}[{i},{j}]: sparse {} vs dense {w}",
                        from_sparse[(i, j)]
                    );
                    assert_eq!(dense[(i, j)], w, "{name} {what}[{i},{j}] dense view");
                    nonzero += usize::from(w != 0.0);
                }
            }
            assert_eq!(nnz, nonzero, "{name} {what}: stored entries");
            let t = sparse.as_ref().transpose().to_col_major().unwrap();
            assert_eq!(
                t.row_idx(),
                sparse.row_idx(),
                "{name} {what}: pattern not symmetric"
            );
            for (a, b) in t.val().iter().zip(sparse.val()) {
                if what == "G" {
                    assert_eq!(*a, -*b, "{name} G not exactly skew");
                } else {
                    assert_eq!(*a, *b, "{name} {what} not exactly symmetric");
                }
            }
        }
        // Matrix Market output is the same text as the former dense writer.
        assert_eq!(
            matrix_market(&sp.k),
            dense_matrix_market(&reference[3]),
            "{name}"
        );
        assert_eq!(
            matrix_market(&s.g_sparse()),
            dense_matrix_market(&s.g()),
            "{name}"
        );
    }
}

#[test]
fn split_torque_matrices_are_sparse() {
    // Paper 000's model: 33 nodes x 6 DOF. A node couples at most to its shaft neighbours,
    // its bearings and its meshes, so K must be far from full (a regression guard on the
    // pattern: the sparse form stores only what the elements touch).
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/split_torque_face_gear.gear");
    let s = crate::pipeline::build_path(&path, &Default::default(), None)
        .unwrap()
        .system
        .unwrap();
    let [nm, _, _, nk] = s.sparse.nnz();
    let n = s.n();
    assert_eq!(n, 198);
    assert!(nk < n * n / 4, "K has {nk} of {} entries", n * n);
    assert!(nm <= nk, "M {nm} K {nk}");
}

/// The frame round trip of an element on an angled axis (`T^T (T K_l T^T) T`, as
/// lowering and assembly compute it for a shaft whose node frames are its own) gives
/// back the local matrix: with the round-off couplings dropped
/// (`without_roundoff_couplings`) its zeros are the local matrix's exact zeros (axial,
/// torsion and bending apart, `G`'s spin row empty), its other entries within 1e-13 of it. The
/// independent number is the local Timoshenko matrix itself. Paper 000's left-input
/// pinion axis (245.455 deg about z) and a skew axis.
#[test]
fn round_trip_of_an_angled_element_keeps_the_local_zeros() {
    use crate::elements::{frame_from_axis, to_global12, Material, ShaftElement, ShaftSection};
    let steel = Material::new(206e9, 79.2e9, 7850.0).unwrap();
    let el = ShaftElement::new(0.03, ShaftSection::solid(0.04).unwrap(), steel).unwrap();
    let g = 245.455f64.to_radians();
    for axis in [[g.cos(), g.sin(), 0.0], [0.3, -0.4, 0.5]] {
        let r = frame_from_axis(&nalgebra::Vector3::from(axis)).unwrap();
        let t = crate::elements::lift12(&r);
        let mut filled = 0;
        for (what, local, global) in [
            ("K", el.stiffness(), to_global12(&el.stiffness(), &r)),
            ("M", el.mass(), to_global12(&el.mass(), &r)),
            ("G", el.gyroscopic(), to_global12(&el.gyroscopic(), &r)),
        ] {
            let back = t.transpose() * global * t;
            let back = DMatrix::from_fn(12, 12, |a, b| back[(a, b)]);
            let raw_zeros = (0..144).filter(|&k| back[k] == 0.0).count();
            let group: Vec<usize> = (0..12).map(|a| a / 3).collect();
            let snapped = without_roundoff_couplings(back, &group);
            let scale = local.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for a in 0..12 {
                for b in 0..12 {
                    let (want, got) = (local[(a, b)], snapped[(a, b)]);
                    assert_eq!(want == 0.0, got == 0.0, "{what} ({a}, {b}): {got:e}");
                    assert!((got - want).abs() <= 1e-13 * scale, "{what} ({a}, {b})");
                }
            }
            filled += (0..144).filter(|&k| local[k] == 0.0).count() - raw_zeros;
        }
        assert!(filled > 0, "the round trip fills zeros in ({axis:?})");
    }
}
