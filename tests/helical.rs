//! Paper 003's analytic helical mesh (`helical_analytic`, `docs/helical_mesh.md`) through the
//! whole pipeline on `models/helical_pair.gear`: the lowered parts, the linear stiffness with
//! its moment and tilt part, and the time response against the quasi-static deflection.

use gear::simulate::{dynamic_model, simulate, Integrator, SimulateOptions};
use std::f64::consts::PI;
use std::path::PathBuf;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `models/helical_pair.gear` with lines replaced, in a temporary file.
fn variant(name: &str, edits: &[(&str, &str)]) -> PathBuf {
    let text = std::fs::read_to_string(root().join("models/helical_pair.gear")).unwrap();
    let text = text
        .lines()
        .map(|l| {
            match edits
                .iter()
                .find(|(starts, _)| l.trim_start().starts_with(starts))
            {
                Some((_, with)) => with.to_string(),
                None => l.to_string(),
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    let dir = std::env::temp_dir().join(format!("gear_helical_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.gear"));
    std::fs::write(&p, text).unwrap();
    p
}

fn build(path: &std::path::Path) -> (gear::assemble::System, gear::model::Model) {
    let b = gear::pipeline::build_path(path, &gear::Options::default(), None).unwrap();
    assert!(!b.has_errors(), "{:?}", b.diagnostics);
    (b.system.unwrap(), b.model.unwrap())
}

#[test]
fn helical_pair_lowering_has_the_three_parts() {
    let path = variant(
        "unit",
        &[(
            "stiffness = helical_analytic",
            "  stiffness = helical_analytic(unit_stiffness = 1e10 N/m^2, alpha_k = 0.8, samples = 256)",
        )],
    );
    let (sys, _) = build(&path);
    let me = &sys.graph.meshes[0];
    let hp = me.helical.as_ref().expect("helical parts");
    assert_eq!(hp.k_l.len(), 256);
    // k_mean is the mean of the sampled k_l (what the time response runs on).
    assert!((me.k_mean - hp.k_l_mean()).abs() < 1e-9 * me.k_mean);
    // Independent number: the mean over a cycle of sum_i K(u_i) l(u_i) is
    // (1/p_bt) int_0^{eps_gamma p_bt} K(u) l(u) du over one pair's engagement, with paper
    // 003's printed l(u) (case eps_alpha >= eps_beta) and parabola k(u), by the midpoint rule
    // on 200000 points. Geometry of the model: m_n 3 mm, z 25/40, alpha_n 20 deg, beta 20
    // deg, b 40 mm, standard centre distance, addendum 1.
    let (mn, beta, an, b) = (3e-3f64, 20f64.to_radians(), 20f64.to_radians(), 40e-3);
    let alpha_t = (an.tan() / beta.cos()).atan();
    let beta_b = (beta.tan() * alpha_t.cos()).atan();
    let (r1, r2) = (
        mn * 25.0 / (2.0 * beta.cos()),
        mn * 40.0 / (2.0 * beta.cos()),
    );
    let (rb1, rb2) = (r1 * alpha_t.cos(), r2 * alpha_t.cos());
    let (ra1, ra2) = (r1 + mn, r2 + mn);
    let g_alpha =
        (ra1 * ra1 - rb1 * rb1).sqrt() + (ra2 * ra2 - rb2 * rb2).sqrt() - (r1 + r2) * alpha_t.sin();
    let p_bt = PI * mn * alpha_t.cos() / beta.cos();
    let (ea, eb) = (g_alpha / p_bt, b * beta.sin() / (PI * mn));
    let eg = ea + eb;
    assert!(ea >= eb, "{ea} {eb}");
    let l = |u: f64| {
        if u <= eb * p_bt {
            u / beta_b.sin()
        } else if u <= ea * p_bt {
            b / beta_b.cos()
        } else {
            (eg * p_bt - u) / beta_b.sin()
        }
    };
    let k = |u: f64| {
        let x = u / p_bt;
        4.0 * (0.8 - 1.0) / (eg * eg) * x * x - 4.0 * (0.8 - 1.0) / eg * x + 0.8
    };
    let npts = 200_000;
    let du = eg * p_bt / npts as f64;
    let integral: f64 = (0..npts)
        .map(|i| {
            let u = (i as f64 + 0.5) * du;
            1e10 * k(u) * l(u) * du
        })
        .sum();
    let want = integral / p_bt;
    println!(
        "helical_pair: eps_alpha {ea:.6}, eps_beta {eb:.6}, mean k_l {:.6e} N/m vs {want:.6e}",
        me.k_mean
    );
    assert!((me.k_mean - want).abs() < 1e-4 * want);
    // And mean(k_l) lies between alpha_k and 1 times unit x L_mean, L_mean = b eps_alpha /
    // cos(beta_b) (ISO 6336-1; Maatar & Velex 1996).
    let l_mean = b * ea / beta_b.cos();
    assert!(me.k_mean < 1e10 * l_mean && me.k_mean > 0.8e10 * l_mean);
    // The tilt part exists (placed gears) with e normal to the line of action.
    let g = hp.g.expect("tilt coupling");
    let e = [g[3] / hp.rho, g[4] / hp.rho, g[5] / hp.rho];
    let n = me.line_of_action.unwrap();
    let dot: f64 = (0..3).map(|i| e[i] * n[i]).sum();
    let norm: f64 = e.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(dot.abs() < 1e-12 && (norm - 1.0).abs() < 1e-12);
    // The plane of action contains the axis z: e has no axial component, and it is the
    // paper's e = (-cos a_t, sin a_t, 0) up to sign for a path of contact along
    // (sin a_t, cos a_t, 0); here the path of contact is along the transverse part of n.
    assert!(e[2].abs() < 1e-12);
    let t = [n[0], n[1]];
    assert!((e[0] * t[0] + e[1] * t[1]).abs() < 1e-12);
    // Here the path of contact is along (sin a_t, cos a_t, 0) (the pinion at the origin,
    // the gear on +x), so e = +-(-cos a_t, sin a_t, 0): paper 003's Pi.
    let s = e[1].signum();
    assert!((e[0] + s * alpha_t.cos()).abs() < 1e-9 && (e[1] - s * alpha_t.sin()).abs() < 1e-9);
    assert!((t[0] / t[1] - alpha_t.tan()).abs() < 1e-9);
    // Cauchy-Schwarz: k_a^2 <= k_l k_t at every sample.
    for j in 0..256 {
        assert!(hp.k_a[j].powi(2) <= hp.k_l[j] * hp.k_t[j] * (1.0 + 1e-12));
    }
}

#[test]
fn helical_pair_time_response_follows_the_quasi_static_deflection() {
    // No transmission error, no unbalance, 100 rpm: the mesh frequency (41.7 Hz) is far
    // below the lowest coupled mode (~4 kHz), so the DTE must follow the quasi-static
    // deflection delta(u) = H.q(u) with K(u) q(u) = f, K(u) the system with the mesh at
    // its phase-u parts k_l(u), k_a(u), k_t(u): computed independently, by the static
    // solver, one linear solve per table point. Under a constant transmitted force F the
    // line part alone would give delta - b = F / k_l(u).
    let path = variant(
        "quasi_static",
        &[
            ("error = harmonic", ""),
            ("param U =", "param U = 1e-9 g*mm"),
        ],
    );
    let (sys, _) = build(&path);
    let rpm = 100.0;
    let dm = dynamic_model(&sys, rpm * 2.0 * PI / 60.0).unwrap();
    let opts = SimulateOptions {
        integrator: Integrator::Newmark,
        cycles: 8,
        points_per_cycle: 1024,
        keep_cycles: 2,
        ..SimulateOptions::default()
    };
    let r = simulate(&dm, None, &opts).unwrap();
    let dte = &r.dte[0];
    // Quasi-static curve at the 256 table points (every 4th sample; mesh phase 0).
    let hp = sys.graph.meshes[0].helical.clone().unwrap();
    let sm0 = sys.meshes[0].clone();
    let n = sys.n();
    let mut qs = Vec::new();
    for j in 0..256 {
        let mut s = sys.clone();
        let mut me = sm0.clone();
        me.k = hp.k_l[j];
        let t = me.tilt.as_mut().unwrap();
        t.k_cross = hp.k_a[j] / hp.rho;
        t.k_tilt = hp.k_t[j] / (hp.rho * hp.rho);
        for a in 0..n {
            for c in 0..n {
                s.k[(a, c)] += me.stiffness_entry(a, c) - sm0.stiffness_entry(a, c);
            }
        }
        s.meshes[0] = me;
        let st = gear::solve::static_::static_solve(&s).unwrap();
        qs.push(st.meshes[0].deflection_m);
    }
    let (lo, hi) = qs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    let p2p = hi - lo;
    let mut worst = 0.0f64;
    for (k, d) in dte.iter().enumerate().take(2 * 1024) {
        let j = k % 1024;
        if j % 4 == 0 {
            worst = worst.max((d - qs[j / 4]).abs());
        }
    }
    let f = sys.meshes[0].k * (qs[0] - sys.meshes[0].half_backlash);
    println!(
        "quasi-static DTE {:.4}..{:.4} um (p2p {:.4} um), simulated p2p {:.4} um, worst difference {:.3e} um; F/k_l(u) p2p {:.4} um",
        lo * 1e6,
        hi * 1e6,
        p2p * 1e6,
        r.meshes[0].p2p_dte_m * 1e6,
        worst * 1e6,
        {
            let v: Vec<f64> = hp.k_l.iter().map(|k| f / k).collect();
            (v.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
                - v.iter().cloned().fold(f64::INFINITY, f64::min))
                * 1e6
        }
    );
    // The stiffness fluctuates, so does the DTE, at the mesh period.
    // (The deflection includes the half backlash, 40 um: the elastic part is hi - b.)
    let elastic = hi - sys.meshes[0].half_backlash;
    assert!(
        p2p > 0.05 * elastic,
        "quasi-static fluctuation {p2p:e} of {elastic:e}"
    );
    assert!(worst < 0.03 * p2p, "worst {worst:e} vs p2p {p2p:e}");
    assert!((r.meshes[0].p2p_dte_m - p2p).abs() < 0.05 * p2p);
    // Periodic at the mesh period: cycle 1 of the kept window repeats cycle 0.
    let rep = (0..1024)
        .map(|k| (dte[k] - dte[k + 1024]).abs())
        .fold(0.0, f64::max);
    assert!(rep < 0.01 * p2p, "{rep:e}");
}

#[test]
fn static_mesh_force_balances_the_input_torque_with_the_tilt_part() {
    // Moment balance of the pinion about its axis: the tilt coupling has no component on
    // the spin (e lies in the transverse plane), so the line-of-action force alone carries
    // the torque: F = T1 / (r_b1 cos(beta_b)) with r_b1 = R1 cos(alpha_t), R1 = m_n z1 /
    // (2 cos beta). Model: T1 = 100 N m, m_n 3 mm, z1 25, alpha_n 20 deg, beta 20 deg.
    // The static solver's force is k_l (d - b) + k_x w: without the cross term it would
    // not balance.
    let (sys, _) = build(&root().join("models/helical_pair.gear"));
    let (mn, beta, an) = (3e-3f64, 20f64.to_radians(), 20f64.to_radians());
    let alpha_t = (an.tan() / beta.cos()).atan();
    let beta_b = (beta.tan() * alpha_t.cos()).atan();
    let rb1 = mn * 25.0 / (2.0 * beta.cos()) * alpha_t.cos();
    let want = 100.0 / (rb1 * beta_b.cos());
    let st = gear::solve::static_::static_solve(&sys).unwrap();
    let f = st.meshes[0].normal_force_n;
    println!("static mesh force {f:.6} N, T1 / (r_b1 cos beta_b) = {want:.6} N");
    assert!((f - want).abs() < 1e-6 * want, "{f} vs {want}");
    // The tilt coordinate is not zero: the moment part is loaded.
    let w = sys.meshes[0].tilt_coordinate(
        &(0..sys.n())
            .map(|i| {
                let (node, dof) = sys.graph.dofs.labels[i];
                let d = &st.nodes[node];
                if dof < 3 {
                    d.translation_m[dof]
                } else {
                    d.rotation_rad[dof - 3]
                }
            })
            .collect::<Vec<_>>(),
    );
    assert!(w.abs() > 0.0);
}

#[test]
fn back_side_is_the_phase_shifted_copy_scaled_by_back_stiffness() {
    // backlash(back_phase = 180 deg, back_stiffness = 5e8 N/m): at t = 0 (cycle fraction
    // 0) the back side reads the tables at fraction 0.5 (index 128 of 256), the line part
    // scaled to the mean 5e8 N/m and the tilt parts by the same factor.
    let path = variant(
        "back",
        &[(
            "backlash = backlash(",
            "  backlash = backlash(total = backlash_total, back_phase = 180 deg, back_stiffness = 5e8 N/m)",
        )],
    );
    let (sys, _) = build(&path);
    let dm = dynamic_model(&sys, 3000.0 * 2.0 * PI / 60.0).unwrap();
    let law = &dm.system.meshes[0].law;
    let hp = sys.graph.meshes[0].helical.as_ref().unwrap();
    let scale = 5e8 / sys.graph.meshes[0].k_mean;
    let x = law.excitation(0.0);
    let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-9 * b.abs().max(1.0), "{a} vs {b}");
    close(x.k_drive, hp.k_l[0]);
    close(x.k_back, hp.k_l[128] * scale);
    close(x.kx_drive, hp.k_a[0] / hp.rho);
    close(x.kx_back, hp.k_a[128] / hp.rho * scale);
    close(x.kg_back, hp.k_t[128] / (hp.rho * hp.rho) * scale);
    assert!(dm.system.meshes[0].tilt.is_some());
}
