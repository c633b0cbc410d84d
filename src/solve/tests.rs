use super::campbell::{campbell, CampbellOptions};
use super::modes::{modes, ModesOptions, Whirl};
use super::static_::{static_solve, Flank};
use super::*;
use crate::assemble::assemble;
use crate::lower::tests::graph;
use crate::test_models;
use std::f64::consts::PI;

fn system(src: &str) -> System {
    assemble(&graph(src), None).unwrap()
}

/// ROSS 3.1.0 first 8 damped frequencies (Hz) and whirl kinds, from
/// tests/data/ross_rotor.json (`expected.speeds[*].first_modes`), the same copy as
/// `elements::validation`. B backward, F forward, T torsional, D degenerate pair at rest.
const ROSS: [(f64, [f64; 8], [char; 8]); 4] = [
    (
        0.0,
        [
            15.32487, 15.32487, 47.189518, 47.189518, 121.7536, 121.7536, 123.241579, 175.648008,
        ],
        ['D', 'D', 'D', 'D', 'D', 'D', 'T', 'D'],
    ),
    (
        2000.0,
        [
            15.251356, 15.396332, 46.082631, 48.284949, 116.171253, 123.241579, 127.081397,
            174.568522,
        ],
        ['B', 'F', 'B', 'F', 'B', 'T', 'F', 'B'],
    ),
    (
        5000.0,
        [
            15.137126, 15.49979, 44.408638, 49.899476, 107.541713, 123.241579, 134.437295,
            172.77506,
        ],
        ['B', 'F', 'B', 'F', 'B', 'T', 'F', 'B'],
    ),
    (
        10000.0,
        [
            14.935797, 15.6627, 41.613728, 52.490824, 93.397484, 123.241579, 144.744088, 169.256513,
        ],
        ['B', 'F', 'B', 'F', 'B', 'T', 'F', 'B'],
    ),
];

#[test]
fn ross_rotor_end_to_end() {
    // models/ross_rotor.gear through compile -> lower -> assemble -> modes. The file allows
    // 0.5 %; the element library alone reaches 6.5e-8, so the pipeline must too (5e-7).
    let base = system(test_models::ROSS);
    let mut worst: f64 = 0.0;
    for (rpm, freqs, kinds) in ROSS {
        let s = base.at_speed(rpm * PI / 30.0);
        let r = modes(&s, &ModesOptions::default()).unwrap();
        let rigid: Vec<_> = r.modes.iter().filter(|m| m.rigid_body).collect();
        assert_eq!(rigid.len(), 2, "axial translation and torsion are free");
        let flex: Vec<_> = r.modes.iter().filter(|m| !m.rigid_body).collect();
        for (i, (m, want)) in flex.iter().zip(freqs).enumerate() {
            let rel = (m.frequency_hz - want).abs() / want;
            worst = worst.max(rel);
            assert!(
                rel < 5e-7,
                "{rpm} rpm mode {i}: {} vs {want}",
                m.frequency_hz
            );
            let got = match (m.whirl, kinds[i]) {
                (_, 'T') => {
                    assert!(m.description.contains("torsion"), "{}", m.description);
                    'T'
                }
                (Whirl::None, 'D') => 'D',
                (Whirl::Forward, _) => 'F',
                (Whirl::Backward, _) => 'B',
                (Whirl::None, _) => 'N',
            };
            assert_eq!(got, kinds[i], "{rpm} rpm mode {i} at {} Hz", m.frequency_hz);
        }
    }
    eprintln!("ROSS through the pipeline: worst relative error {worst:.2e}");
    // Undamped option at rest gives the same spectrum.
    let u = modes(
        &base.at_speed(0.0),
        &ModesOptions {
            count: Some(8),
            undamped: true,
        },
    )
    .unwrap();
    let flex: Vec<f64> = u
        .modes
        .iter()
        .filter(|m| !m.rigid_body)
        .map(|m| m.frequency_hz)
        .collect();
    for (got, want) in flex.iter().zip(ROSS[0].1) {
        assert!((got - want).abs() / want < 5e-7, "{got} vs {want}");
    }
}

#[test]
fn torsional_pair_closed_form() {
    // Two inertias coupled through one mesh: w^2 = k (rb1^2/J1 + rb2^2/J2), rb = r cos 20 deg
    // (r = m z / 2), plus one rigid-body rotation.
    let s = system(test_models::TORSIONAL_PAIR);
    let a = 20f64.to_radians();
    let (rb1, rb2) = (0.030 * a.cos(), 0.075 * a.cos());
    let w = (4e8 * (rb1 * rb1 / 0.002 + rb2 * rb2 / 0.05)).sqrt();
    let want = w / (2.0 * PI);
    for undamped in [false, true] {
        let r = modes(
            &s,
            &ModesOptions {
                count: None,
                undamped,
            },
        )
        .unwrap();
        assert_eq!(r.modes.len(), 2);
        assert!(r.modes[0].rigid_body);
        let got = r.modes[1].frequency_hz;
        assert!((got - want).abs() / want < 1e-10, "{got} vs {want}");
        assert_eq!(r.modes[1].whirl, Whirl::None);
    }
    let rigid = rigid_body_modes(&s).unwrap();
    assert_eq!(rigid.len(), 1);
    assert_eq!(rigid[0].nodes, ["n1", "n2"]);
}

#[test]
fn static_spur_pair_force_is_torque_over_base_radius() {
    // t1: 100 N m on the 20-tooth pinion (r = 20 mm): F = T / (r cos 20 deg) on the drive flank;
    // the train's free rotation and both shafts' free axial motions are removed.
    let s = system(test_models::T1);
    let r = static_solve(&s).unwrap();
    let want = 100.0 / (0.020 * 20f64.to_radians().cos());
    let m = &r.meshes[0];
    assert!(
        (m.normal_force_n - want).abs() < 1e-8 * want,
        "{} vs {want}",
        m.normal_force_n
    );
    assert_eq!(m.flank, Flank::Drive);
    assert_eq!(m.load_share, 1.0);
    assert_eq!(r.rigid_body_modes, 3);
    // Reversing both torques puts the contact on the back flank.
    let mut rev = s.clone();
    rev.f.iter_mut().for_each(|v| *v = -*v);
    let r = static_solve(&rev).unwrap();
    assert_eq!(r.meshes[0].flank, Flank::Back);
    assert!((r.meshes[0].normal_force_n + want).abs() < 1e-8 * want);
}

#[test]
fn two_identical_branches_share_the_load_equally() {
    // STAR2: sun -> two identical stars -> ring, a statically indeterminate loop. By symmetry
    // each sun-star mesh carries T_sun / (2 r_b) and each star-ring mesh the same (stars are in
    // torsional equilibrium), all on the drive flank, 50/50 within each stage.
    let s = system(test_models::STAR2);
    let r = static_solve(&s).unwrap();
    let want = 100.0 / (2.0 * 0.020 * 20f64.to_radians().cos());
    for m in &r.meshes {
        assert_eq!(m.flank, Flank::Drive, "{}", m.name);
        assert!(
            (m.load_share - 0.5).abs() < 1e-9,
            "{} share {}",
            m.name,
            m.load_share
        );
        assert!(
            (m.normal_force_n - want).abs() < 1e-6 * want,
            "{} {} vs {want}",
            m.name,
            m.normal_force_n
        );
        assert_eq!(m.group.len(), 2, "{:?}", m.group);
    }
}

#[test]
fn backlash_opens_an_unloaded_mesh() {
    // STAR2 with a large backlash on r2 only: the loop's other branch takes all the load.
    let src = test_models::STAR2.replace(
        "mesh r2 { pinion = st2  gear = ring  stiffness = 3e8 N/m }",
        "mesh r2 { pinion = st2  gear = ring  stiffness = 3e8 N/m  backlash = 1 mm }",
    );
    let r = static_solve(&system(&src)).unwrap();
    let r2 = r.meshes.iter().find(|m| m.name == "r2").unwrap();
    assert_eq!(r2.flank, Flank::Open);
    assert_eq!(r2.normal_force_n, 0.0);
    let r1 = r.meshes.iter().find(|m| m.name == "r1").unwrap();
    assert!((r1.load_share - 1.0).abs() < 1e-12);
}

#[test]
fn unbalanced_torque_is_a_diagnostic() {
    let src = test_models::T1.replace("mean = 200 N*m", "mean = 150 N*m");
    match static_solve(&system(&src)) {
        Err(SolveError::Model(d)) => {
            assert_eq!(d[0].code, crate::diagnostics::codes::RIGID_BODY_LOAD);
            assert!(
                d[0].message.contains("`b`") || d[0].message.contains("torsion"),
                "{}",
                d[0].message
            );
        }
        other => panic!("expected a diagnostic, got {other:?}"),
    }
}

#[test]
fn ross_campbell_tracks_whirl_and_finds_critical_speeds() {
    let s = system(test_models::ROSS);
    let opts = CampbellOptions {
        from_rpm: 0.0,
        to_rpm: 10000.0,
        steps: 21,
        count: 9,
        harmonics: 1,
        threads: 2,
    };
    let r = campbell(&s, &opts).unwrap();
    // Tracked curves at 2000, 5000, 10000 rpm (indices 4, 10, 20) are the ROSS spectrum, and
    // each curve keeps one whirl direction.
    for (idx, (rpm, freqs, kinds)) in [4usize, 10, 20].iter().zip(&ROSS[1..]) {
        assert_eq!(r.speeds_rpm[*idx], *rpm);
        let mut got: Vec<(f64, Whirl)> = r
            .curves
            .iter()
            .map(|c| (c.frequency_hz[*idx], c.whirl))
            .collect();
        got.sort_by(|a, b| a.0.total_cmp(&b.0));
        // 9 curves: the ninth is the partner of the 8th mode's pair at rest (175.6 Hz).
        for ((f, w), (want, k)) in got.iter().zip(freqs.iter().zip(kinds)) {
            assert!((f - want).abs() / want < 5e-7, "{rpm}: {f} vs {want}");
            let label = match w {
                Whirl::Forward => 'F',
                Whirl::Backward => 'B',
                Whirl::None => 'T',
            };
            assert_eq!(label, *k, "{rpm} rpm {f} Hz");
        }
    }
    // Synchronous (1x) critical speeds: f = rpm / 60 on the curve, first near 15.3 Hz * 60.
    let sync: Vec<_> = r
        .critical_speeds
        .iter()
        .filter(|c| c.order.starts_with("1x shaft"))
        .collect();
    assert!(!sync.is_empty());
    for c in &sync {
        assert!(
            (c.frequency_hz - c.speed_rpm / 60.0).abs() < 0.01 * c.frequency_hz,
            "{c:?}"
        );
    }
    assert!(
        (sync[0].speed_rpm - 60.0 * 15.3).abs() < 60.0 * 0.2,
        "{:?}",
        sync[0]
    );
    // At rest the isotropic rotor's whirl pairs coincide (degenerate); the split that speed
    // brings is not a crossing (one used to be reported at 8.8e-9 rpm from round-off).
    assert!(!r.events.is_empty());
    for e in &r.events {
        assert!(e.speed_rpm > 1.0, "{e:?}");
    }
    let svg = r.to_svg().unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("Campbell"));
    // Deterministic whatever the thread count.
    let r1 = campbell(&s, &CampbellOptions { threads: 1, ..opts }).unwrap();
    assert_eq!(r1.to_json(), r.to_json());
}

#[test]
fn spur_pair_lateral_torsional_modes_match_hand_built_model() {
    // Hand-built 2-body model (each gear: x, y, rz with mass m_i, J_i, bearing k_b in x and
    // y), mesh along n = (sin a, cos a) at the pitch point: K = K_b + k h h^T with
    // h = [n_x, n_y, r_b1, -n_x, -n_y, r_b2] (pinion at the origin, gear at +x). Compare with
    // the lowered model of the same pair (lumped placed nodes, dofs [x, y, rz]).
    let src = r#"
node a { position = [0 mm, 0 mm, 0 mm] }
node b { position = [60 mm, 0 mm, 0 mm] }
gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
mesh m { pinion = p  gear = w  stiffness = 3e8 N/m }
bearing ba { at = a  kx = 1e8 N/m  ky = 2e8 N/m }
bearing bb { at = b  kx = 1e8 N/m  ky = 2e8 N/m }
model pair { dofs = [x, y, rz]  reference = p  speed = 0 rpm }
"#;
    let s = system(src);
    let al = 20f64.to_radians();
    let (rb1, rb2) = (0.020 * al.cos(), 0.040 * al.cos());
    let h = [al.sin(), al.cos(), rb1, -al.sin(), -al.cos(), rb2];
    let mut k = faer::Mat::<f64>::zeros(6, 6);
    for i in 0..6 {
        for j in 0..6 {
            k[(i, j)] = 3e8 * h[i] * h[j];
        }
    }
    for (i, kb) in [(0, 1e8), (1, 2e8), (3, 1e8), (4, 2e8)] {
        k[(i, i)] += kb;
    }
    let mdiag: [f64; 6] = [0.5, 0.5, 1e-4, 2.0, 2.0, 1.6e-3];
    let a = faer::Mat::from_fn(6, 6, |i, j| k[(i, j)] / (mdiag[i] * mdiag[j]).sqrt());
    let mut want: Vec<f64> = a
        .self_adjoint_eigenvalues(faer::Side::Lower)
        .unwrap()
        .iter()
        .map(|l| l.max(0.0).sqrt() / (2.0 * PI))
        .collect();
    want.sort_by(f64::total_cmp);
    let r = modes(
        &s,
        &ModesOptions {
            count: None,
            undamped: true,
        },
    )
    .unwrap();
    let got: Vec<f64> = r.modes.iter().map(|m| m.frequency_hz).collect();
    assert_eq!(got.len(), 6);
    for (g, w) in got.iter().zip(&want) {
        assert!((g - w).abs() <= 1e-9 * w.max(1.0), "{got:?} vs {want:?}");
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum StarClass {
    /// Central members only rotate, all planets spin alike.
    Rotational,
    /// Central members only translate.
    Translational,
    /// Central members at rest.
    Planet,
    /// Central members both translate and rotate.
    Mixed,
}

/// Undamped modes of a star-gearbox source at rest, grouped by frequency (equal to 1e-6
/// relative), each group with its frequency (Hz), its modes' classes (from the kinetic energy
/// in the central members' translations and rotations, 1e-9 of the total counting as none)
/// and the smallest relative gap to a neighbouring group. Rigid-body modes come first.
fn star_structure(src: &str) -> (usize, Vec<(f64, Vec<StarClass>)>, f64) {
    let model = crate::compile(src).unwrap_or_else(|d| panic!("{:?}", d[0].message));
    let sys = assemble(&crate::lower::lower(&model).unwrap(), Some(0.0)).unwrap();
    let g = &sys.graph;
    let n = sys.n();
    assert_eq!(g.dofs.kept, vec![0, 1, 5], "x, y, rz");
    let central: Vec<usize> = ["input_drive", "sun_node", "ring_node", "fan_node"]
        .iter()
        .map(|s| g.node_index(s).unwrap())
        .collect();
    let stars: Vec<usize> = (1..=5)
        .map(|k| g.node_index(&format!("star{k}_node")).unwrap())
        .collect();
    let und = undamped(&sys).unwrap();
    let classify = |i: usize| -> StarClass {
        let phi: Vec<f64> = (0..n).map(|r| und.shapes[(r, i)]).collect();
        let e: Vec<f64> = (0..n)
            .map(|r| phi[r] * (0..n).map(|c| sys.m[(r, c)] * phi[c]).sum::<f64>())
            .collect();
        let total: f64 = e.iter().sum();
        let share = |dofs: &[usize]| -> f64 {
            central
                .iter()
                .flat_map(|&nd| dofs.iter().map(move |&d| nd * 3 + d))
                .map(|r| e[r])
                .sum::<f64>()
                / total
        };
        let (trans, rot) = (share(&[0, 1]), share(&[2]));
        let tol = 1e-9;
        if trans < tol && rot < tol {
            StarClass::Planet
        } else if trans < tol {
            // Lin & Parker: in a rotational mode all planets move alike (equal spins).
            let rz: Vec<f64> = stars.iter().map(|&s| phi[s * 3 + 2]).collect();
            let big = phi.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            for w in rz.windows(2) {
                assert!(
                    (w[0] - w[1]).abs() < 1e-7 * big,
                    "mode {i}: planet spins {rz:?}"
                );
            }
            StarClass::Rotational
        } else if rot < tol {
            StarClass::Translational
        } else {
            StarClass::Mixed
        }
    };
    let nr = und.rigid_count();
    let f: Vec<f64> = und.omega2[nr..].iter().map(|w| w.sqrt()).collect();
    let mut groups: Vec<Vec<usize>> = vec![vec![nr]];
    let mut gap = f64::INFINITY;
    for i in 1..f.len() {
        let rel = (f[i] - f[i - 1]) / f[i - 1];
        if rel < 1e-6 {
            groups.last_mut().unwrap().push(nr + i);
        } else {
            gap = gap.min(rel);
            groups.push(vec![nr + i]);
        }
    }
    let mut out: Vec<(f64, Vec<StarClass>)> = (0..nr).map(|i| (0.0, vec![classify(i)])).collect();
    for grp in groups {
        let hz = und.omega2[grp[0]].sqrt() / (2.0 * PI);
        out.push((hz, grp.iter().map(|&i| classify(i)).collect()));
    }
    (nr, out, gap)
}

#[test]
fn star_gearbox_modes_have_the_lin_parker_structure() {
    // models/star_gearbox_lateral.gear: N = 5 identical, equally spaced star gears on a fixed
    // carrier, in-plane DOFs x, y, rz on every member; on the axis the LP rotor, the sun, the
    // ring and the fan (c = 4 axisymmetric central members). Lin & Parker (J. Vib. Acoust.
    // 121, 1999) show for such systems (their carrier, ring and sun, each with x, y and a
    // rotation; N planets with 3 DOF) that every mode is one of:
    //  - rotational: central members only rotate, all planets move alike; simple;
    //  - translational: central members only translate; degenerate pairs;
    //  - planet: central members at rest; multiplicity N - 3;
    // with 6 rotational modes, 6 translational pairs and 3 planet frequencies for their 3
    // central members. The counts follow from the dimensions of the three invariant subspaces:
    // rotational = c rotations + 3 in-phase planet motions = c + 3; translational = 2c
    // translations + 2 x 3 planet motions of wavenumber +-1, i.e. c + 3 pairs; planet =
    // 3 (N - 3) DOF, i.e. 3 frequencies. Here c = 4 (the fixed carrier removed, the LP rotor
    // and the fan added): 7 rotational modes (one of them the free rigid-body rotation of the
    // drivetrain), 7 translational pairs, 3 planet frequencies of multiplicity 2; 7 + 14 + 6 =
    // 27 = 3 (4 + 5) DOF.
    let src = include_str!("../../models/star_gearbox_lateral.gear");
    let (nr, groups, gap) = star_structure(src);
    let table: String = groups
        .iter()
        .map(|(hz, c)| format!("{hz:.3} Hz x{} {:?}\n", c.len(), c[0]))
        .collect();
    eprintln!("{table}");
    assert_eq!(nr, 1, "the free rotation of the drivetrain");
    assert_eq!(groups[0].1, vec![StarClass::Rotational]);
    // Distinct frequencies clearly apart, so that the grouping is not a matter of tolerance.
    assert!(
        gap > 1e-4,
        "closest distinct frequencies {gap} apart\n{table}"
    );
    let mut count = std::collections::BTreeMap::new();
    for (hz, classes) in &groups {
        let class = classes[0];
        assert!(
            classes.iter().all(|&c| c == class),
            "{hz} Hz: {classes:?}\n{table}"
        );
        let want = match class {
            StarClass::Rotational => 1,
            StarClass::Translational => 2,
            StarClass::Planet => 5 - 3,
            StarClass::Mixed => panic!("{hz} Hz: a mixed mode\n{table}"),
        };
        assert_eq!(classes.len(), want, "{class:?} at {hz} Hz\n{table}");
        *count.entry(format!("{class:?}")).or_insert(0) += 1;
    }
    assert_eq!(count.get("Rotational"), Some(&7), "{table}");
    assert_eq!(count.get("Translational"), Some(&7), "{table}");
    assert_eq!(count.get("Planet"), Some(&3), "{table}");
    assert_eq!(groups.iter().map(|g| g.1.len()).sum::<usize>(), 27);

    // Control: the structure comes from the symmetry. Moving star 1 by 5 degrees (unequal
    // spacing) must split the translational pairs and mix central translation with rotation.
    let moved = src.replace(
        "use star(p = star1, theta = 0 deg)",
        "use star(p = star1, theta = 5 deg)",
    );
    assert_ne!(moved, src);
    let (_, groups, _) = star_structure(&moved);
    let pairs = groups
        .iter()
        .filter(|(_, c)| c.len() == 2 && c.contains(&StarClass::Translational))
        .count();
    assert_eq!(pairs, 0, "{groups:?}");
    assert!(
        groups.iter().any(|(_, c)| c.contains(&StarClass::Mixed)),
        "{groups:?}"
    );
}

#[test]
fn star_gearbox_shares_the_load_equally() {
    // models/star_gearbox_lateral.gear: five identical, equally spaced stars carry 1/5 of the
    // load each, on the drive flank. Sun torque balance: 20 000 N m = 5 W_n r_s cos(a_n)
    // cos(b), with the sun's transverse pitch radius r_s = m_n z_s / (2 cos b) = 4 mm x 32 /
    // (2 cos 30 deg) and a_n = 20 deg, b = 30 deg (the lever arm of the normal force); the
    // star carries the same normal force at the ring (star torque balance, equal radii).
    let src = include_str!("../../models/star_gearbox_lateral.gear");
    let sys = system(src);
    let r = static_solve(&sys).unwrap();
    let (an, b) = (20f64.to_radians(), 30f64.to_radians());
    let rs = 0.004 * 32.0 / (2.0 * b.cos());
    let want = 20000.0 / (5.0 * rs * an.cos() * b.cos());
    assert_eq!(r.meshes.len(), 10);
    for m in &r.meshes {
        assert_eq!(m.flank, Flank::Drive, "{}", m.name);
        assert!(
            (m.load_share - 0.2).abs() < 1e-9,
            "{}: {}",
            m.name,
            m.load_share
        );
        assert!(
            (m.normal_force_n - want).abs() < 1e-6 * want,
            "{}: {} vs {want}",
            m.name,
            m.normal_force_n
        );
    }
}

/// The eigenvalue-only path of the sweep's slowest mode (`modes::flexible_eigenvalues`,
/// issue 16) against the eigenpair path the modes command takes (checked against ROSS
/// above): the same eigenvalues bit for bit, in the same order, and so the same slowest
/// mode as one taken from the full mode list, on every test model at rest and at speed.
#[test]
fn eigenvalues_alone_are_the_modes_eigenvalues_bit_for_bit() {
    let bits = |l: &faer::c64| (l.re.to_bits(), l.im.to_bits());
    let mut compared = 0;
    for (name, src) in test_models::ALL {
        let base = system(src);
        for speed in [0.0, base.speed, 2.0 * base.speed + 100.0] {
            let s = base.at_speed(speed);
            let und = undamped(&s).unwrap();
            let pairs =
                super::modes::flexible_eigen(&s, und.rigid_threshold.sqrt(), und.state_scale())
                    .unwrap();
            let alone = super::modes::flexible_eigenvalues(&s).unwrap();
            let want: Vec<_> = pairs.iter().map(|(l, _)| bits(l)).collect();
            let got: Vec<_> = alone.iter().map(bits).collect();
            assert_eq!(got, want, "{name} at {speed} rad/s");
            compared += got.len();
            // The slowest mode as it was taken from the whole mode list.
            let listed = modes(&s, &ModesOptions::default()).unwrap();
            let old = listed
                .modes
                .iter()
                .filter(|m| !m.rigid_body && !m.overdamped && m.damping_ratio < 1.0)
                .map(|m| {
                    (
                        m.damping_ratio * 2.0 * PI * m.undamped_frequency_hz,
                        m.frequency_hz,
                        m.damping_ratio,
                    )
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let new = crate::simulate::slowest_mode(&s)
                .map(|m| (m.decay_rate, m.frequency_hz, m.damping_ratio));
            assert_eq!(
                new.map(|m| (m.0.to_bits(), m.1.to_bits(), m.2.to_bits())),
                old.map(|m| (m.0.to_bits(), m.1.to_bits(), m.2.to_bits())),
                "{name} at {speed} rad/s"
            );
        }
    }
    assert!(compared > 100, "{compared} eigenvalues compared");
}
