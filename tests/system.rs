//! Every shipped model compiles to a system whose matrices have the structure physics
//! demands — M symmetric positive definite, K symmetric positive semi-definite, C
//! symmetric, G skew-symmetric — and whose compiled form is snapshot-tested, so that a
//! change in lowering or assembly shows up as a reviewed diff.

mod common;

use faer::Side;

fn asym(m: &faer::Mat<f64>, skew: bool) -> f64 {
    let n = m.nrows();
    let mut worst: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for i in 0..n {
        for j in 0..n {
            let other = if skew { -m[(j, i)] } else { m[(j, i)] };
            worst = worst.max((m[(i, j)] - other).abs());
            scale = scale.max(m[(i, j)].abs());
        }
    }
    if scale == 0.0 {
        0.0
    } else {
        worst / scale
    }
}

#[test]
fn shipped_models_have_physical_matrices() {
    let models = common::models();
    assert!(models.len() >= 7);
    for path in models {
        let built = gear::pipeline::build_path(&path, &Default::default(), None).unwrap();
        let errors: Vec<&str> = built
            .diagnostics
            .iter()
            .filter(|d| d.is_error())
            .map(|d| d.message.as_str())
            .collect();
        assert!(errors.is_empty(), "{}: {errors:?}", path.display());
        let sys = built
            .system
            .unwrap_or_else(|| panic!("{}: no system", path.display()));
        let name = path.display();
        assert!(asym(&sys.m, false) < 1e-12, "{name}: M is not symmetric");
        if sys.is_cross_coupled() {
            // Cross-coupled bearings (kxy != kyx) make K and C non-symmetric; what stays
            // is G skew and M symmetric positive definite.
            assert!(
                asym(&sys.k, false) > 1e-6,
                "{name}: cross-coupled bearings, yet K is symmetric"
            );
            assert!(
                asym(&sys.g(), true) < 1e-12,
                "{name}: G is not skew-symmetric"
            );
            assert!(
                sys.m.llt(Side::Lower).is_ok(),
                "{name}: M is not positive definite"
            );
            continue;
        }
        assert!(
            asym(&sys.k, false) < 1e-12,
            "{name}: K is not symmetric (the model has no cross-coupled bearing)"
        );
        assert!(
            asym(&sys.c, false) < 1e-12,
            "{name}: C is not symmetric (the model has no cross-coupled bearing)"
        );
        assert!(
            asym(&sys.g(), true) < 1e-12,
            "{name}: G is not skew-symmetric"
        );
        assert!(
            sys.m.llt(Side::Lower).is_ok(),
            "{name}: M is not positive definite"
        );
        // K >= 0: the smallest eigenvalue is zero to round-off (rigid-body modes) or positive.
        let ev = sys.k.self_adjoint_eigenvalues(Side::Lower).unwrap();
        let kmax = ev.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
        let kmin = ev.iter().fold(f64::INFINITY, |a, &b| a.min(b));
        assert!(
            kmin > -1e-9 * kmax,
            "{name}: K has a negative eigenvalue {kmin} (largest {kmax})"
        );
    }
}

#[test]
fn compiled_systems_snapshots() {
    for path in common::models() {
        let built = gear::pipeline::build_path(&path, &Default::default(), None).unwrap();
        let sys = built.system.unwrap();
        let stem = path.file_stem().unwrap().to_string_lossy().into_owned();
        insta::assert_snapshot!(format!("system_{stem}"), sys.snapshot());
    }
}

#[test]
fn split_torque_model_size_and_kinematics() {
    // Paper 000: 33 nodes with 6 DOF each; 10 face-gear meshes; the pinions turn at the
    // reference 8000 rpm and the face gears at 8000 x 23 / 143 = 1286.71 rpm, the upper
    // and lower ones in opposite directions.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/split_torque_face_gear.gear");
    let sys = gear::pipeline::build_path(&path, &Default::default(), None)
        .unwrap()
        .system
        .unwrap();
    assert_eq!(sys.graph.nodes.len(), 33);
    assert_eq!(sys.n(), 198);
    assert_eq!(sys.graph.meshes.len(), 10);
    let ratio = |n: &str| sys.graph.nodes[sys.graph.node_index(n).unwrap()].speed_ratio;
    assert!((ratio("upper_g") + 23.0 / 143.0).abs() < 1e-12);
    assert!((ratio("lower_g") - 23.0 / 143.0).abs() < 1e-12);
    // Mesh frequency of every mesh: 8000 rpm / 60 x 23 teeth = 3066.67 Hz.
    // The summary is what `gear build` prints (its default emit).
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
        .arg("build")
        .arg(&path)
        .output()
        .expect("gear runs");
    assert!(out.status.success());
    let summary = String::from_utf8(out.stdout).unwrap();
    assert_eq!(summary.matches("3066.67").count(), 10, "{summary}");
}

#[test]
fn split_torque_critical_speeds_follow_the_pinion_mesh_order() {
    // Paper 000 (and its reading note in docs/papers.md): the critical speed of
    // a mode of frequency f for the mesh order of the 23-tooth pinion is 60 f / 23 rpm.
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("models/split_torque_face_gear.gear");
    let sys = gear::pipeline::build_path(&path, &Default::default(), None)
        .unwrap()
        .system
        .unwrap();
    let opts = gear::solve::campbell::CampbellOptions {
        from_rpm: 0.0,
        to_rpm: 1000.0,
        steps: 6,
        count: 6,
        harmonics: 1,
        threads: 0,
    };
    let r = gear::solve::campbell::campbell(&sys, &opts).unwrap();
    let v: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    let crit = v["critical_speeds"].as_array().unwrap();
    let mesh: Vec<&serde_json::Value> = crit
        .iter()
        .filter(|c| c["order"].as_str().unwrap().starts_with("1x mesh"))
        .collect();
    assert!(
        !mesh.is_empty(),
        "no mesh-order critical speed below 1000 rpm"
    );
    for c in mesh {
        let (s, f) = (
            c["speed_rpm"].as_f64().unwrap(),
            c["frequency_hz"].as_f64().unwrap(),
        );
        assert!(
            (s - 60.0 * f / 23.0).abs() < 0.01 * s,
            "critical speed {s} rpm for {f} Hz is not 60 f / 23"
        );
    }
}
