//! Validation of the integrators against independent numbers; the source of every
//! expected value is given next to it.

use std::f64::consts::{PI, TAU};

use nalgebra::{DMatrix, DVector, SymmetricEigen};

use super::*;

fn sdof(m: f64, c: f64, k: f64) -> SecondOrderSystem {
    SecondOrderSystem::new(
        DMatrix::from_element(1, 1, m),
        DMatrix::from_element(1, 1, c),
        DMatrix::from_element(1, 1, k),
    )
    .unwrap()
}

/// Least-squares first harmonic over whole periods: `x ~ X cos(w t - phi)`.
fn first_harmonic(ts: &[f64], xs: &[f64], w: f64) -> (f64, f64) {
    let n = ts.len() as f64;
    let a: f64 = ts
        .iter()
        .zip(xs)
        .map(|(t, x)| x * (w * t).cos())
        .sum::<f64>()
        * 2.0
        / n;
    let b: f64 = ts
        .iter()
        .zip(xs)
        .map(|(t, x)| x * (w * t).sin())
        .sum::<f64>()
        * 2.0
        / n;
    (a.hypot(b), b.atan2(a))
}

fn std_dev(xs: &[f64]) -> f64 {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    (xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n).sqrt()
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Integrator {
    Newmark,
    Rk4,
    Rk45,
}

/// Runs `sys` from `state` to `t_end` with one of the integrators, returning the samples.
fn simulate(
    sys: &SecondOrderSystem,
    which: Integrator,
    h: f64,
    state: &mut State,
    t_end: f64,
    sampling: &Sampling,
) -> Result<(Vec<f64>, Vec<Vec<f64>>)> {
    let mut ts = Vec::new();
    let mut qs = Vec::new();
    let mut obs = |t: f64, q: &[f64], _v: &[f64]| {
        ts.push(t);
        qs.push(q.to_vec());
    };
    match which {
        Integrator::Newmark => {
            Newmark::new(sys, h, NewmarkParams::default())?.run(state, t_end, sampling, &mut obs)?
        }
        Integrator::Rk4 => {
            Rk4::new(sys, h, Rk4Options::default())?.run(state, t_end, sampling, &mut obs)?
        }
        Integrator::Rk45 => DormandPrince::new(
            sys,
            Rk45Options {
                rtol: 1e-10,
                atol: 1e-13,
                ..Rk45Options::default()
            },
        )?
        .run(state, t_end, sampling, &mut obs)?,
    };
    Ok((ts, qs))
}

#[test]
fn linear_sdof_harmonic_force_steady_state_all_integrators() {
    // m q'' + c q' + k q = F0 cos(W t), m = 1, k = (2 pi)^2 (w_n = 2 pi), zeta = 0.05,
    // W = 0.8 w_n. Closed form (e.g. Rao, Mechanical Vibrations, sec. 3.4):
    // X = (F0/k) / sqrt((1 - r^2)^2 + (2 zeta r)^2) = 0.0686880..., phase
    // phi = atan2(2 zeta r, 1 - r^2) = 0.218669 rad (response lags the force).
    let (m, wn, zeta, f0, r) = (1.0, TAU, 0.05, 1.0, 0.8);
    let k = m * wn * wn;
    let c = 2.0 * zeta * wn * m;
    let w = r * wn;
    let x_exact = (f0 / k) / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt();
    let phi_exact = (2.0 * zeta * r).atan2(1.0 - r * r);
    let tf = TAU / w; // 1.25
    let t_start = 32.0 * tf; // transient decays as exp(-zeta w_n t) = 3.4e-6 by t = 40
    let t_end = t_start + 8.0 * tf;
    let h = tf / 400.0;
    let sampling = Sampling::Uniform {
        start: t_start,
        interval: tf / 100.0,
    };
    // The same oscillator twice: spring and damper in K and C, or as a constant mesh.
    let mut plain = sdof(m, c, k);
    plain.load.add_harmonic(Coupling::unit(0, 1.0), f0, w, 0.0);
    let mut meshed = sdof(m, 0.0, 0.0);
    meshed
        .add_mesh(Mesh::new(
            "spring",
            Coupling::unit(0, 1.0),
            MeshLaw::new(0.0, Stiffness::Constant(k)).with_damping(c),
        ))
        .unwrap();
    meshed.load = plain.load.clone();
    for (sys, name) in [(&plain, "K, C"), (&meshed, "mesh")] {
        for (which, tol) in [
            // Newmark: frequency distortion (w h)^2 / 12 = 3.2e-5 amplified ~3x near r = 0.8.
            (Integrator::Newmark, 3e-4),
            (Integrator::Rk4, 2e-5),
            (Integrator::Rk45, 2e-5),
        ] {
            let mut s = State::rest(1);
            let (ts, qs) = simulate(sys, which, h, &mut s, t_end, &sampling).unwrap();
            let xs: Vec<f64> = qs.iter().map(|q| q[0]).collect();
            let n = ts.len() - 1; // whole periods: drop the end point
            let (x, phi) = first_harmonic(&ts[..n], &xs[..n], w);
            let ea = (x - x_exact).abs() / x_exact;
            let ep = (phi - phi_exact).abs();
            println!("{name} {which:?}: amplitude {x:.8} (exact {x_exact:.8}, rel err {ea:.2e}), phase {phi:.6} (exact {phi_exact:.6}, err {ep:.2e})");
            assert!(ea < tol, "{name} {which:?}: amplitude error {ea:e}");
            assert!(ep < tol, "{name} {which:?}: phase error {ep:e}");
        }
    }
}

#[test]
fn newmark_average_acceleration_energy_and_period_elongation() {
    // Undamped q'' + w^2 q = 0, w = 2 pi (T = 1), q0 = 1, h = T/20 (w h = 0.314).
    // The trapezoidal rule conserves the energy (w^2 q^2 + v^2)/2 exactly and its
    // discrete frequency satisfies tan(wd h / 2) = w h / 2, i.e. the period elongation
    // Td/T = (w h / 2) / atan(w h / 2) = 1 + (w h)^2/12 + O(h^4) (Hughes, The Finite
    // Element Method, 2000, sec. 9.3; Bathe, Finite Element Procedures, sec. 9.4).
    let w = TAU;
    let sys = sdof(1.0, 0.0, w * w);
    let h = 1.0 / 20.0;
    let mut nm = Newmark::new(&sys, h, NewmarkParams::average_acceleration()).unwrap();
    let mut s = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
    nm.start(&s).unwrap();
    let e0 = 0.5 * (w * w + 0.0);
    let mut qs = vec![1.0];
    let mut worst_e: f64 = 0.0;
    for _ in 0..400 {
        nm.step(&mut s).unwrap();
        let e = 0.5 * (w * w * s.q[0] * s.q[0] + s.v[0] * s.v[0]);
        worst_e = worst_e.max((e - e0).abs() / e0);
        qs.push(s.q[0]);
    }
    println!("energy drift over 400 steps: {worst_e:.2e}");
    assert!(worst_e < 1e-12, "energy drift {worst_e:e}");
    let x = w * h / 2.0;
    let wd = 2.0 * x.atan() / h;
    // The discrete solution is exactly cos(n wd h).
    for (n, q) in qs.iter().enumerate() {
        assert!((q - (n as f64 * wd * h).cos()).abs() < 1e-11, "step {n}");
    }
    // Period from the samples: cos(wd h) = (q_{n+1} + q_{n-1}) / (2 q_n).
    let cosw = (qs[21] + qs[19]) / (2.0 * qs[20]); // q_20 = cos(20 wd h) ~ 0.997
    let td = TAU * h / cosw.acos();
    let elong = td - 1.0;
    let exact = x / x.atan() - 1.0; // 0.008265...
    let first_order = (w * h).powi(2) / 12.0; // 0.008225
    println!("period elongation {elong:.6e} (theory {exact:.6e}, first order {first_order:.6e})");
    assert!((elong - exact).abs() < 1e-10);
    assert!((elong - first_order).abs() < 0.01 * first_order);
}

#[test]
fn decayed_states_are_flushed_to_zero_not_left_subnormal() {
    // A damped oscillator started at 1e-140 m decays by exp(-zeta w t) (zeta = 0.5,
    // w = 2 pi): after about 60 periods it passes 1e-150 (FLUSH_BELOW) and every
    // integrator sets it to zero instead of carrying it down to the subnormal range
    // below 2.2e-308, where arithmetic is two orders of magnitude slower
    // (system::flush_tiny). Above the threshold the motion is untouched: the same run
    // at 1 m scaled down by 1e-140 agrees to rounding.
    let w = TAU;
    let sys = sdof(1.0, w, w * w);
    let h = 1.0 / 50.0;
    let q0 = 1e-140;
    let mut nm = Newmark::new(&sys, h, NewmarkParams::default()).unwrap();
    let mut rk = Rk4::new(&sys, h, Rk4Options::default()).unwrap();
    let mut sn = State::new(0.0, DVector::from_element(1, q0), DVector::zeros(1));
    let mut sr = sn.clone();
    let mut unit = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
    let mut unit_nm = Newmark::new(&sys, h, NewmarkParams::default()).unwrap();
    nm.start(&sn).unwrap();
    unit_nm.start(&unit).unwrap();
    for k in 0..50 * 200 {
        nm.step(&mut sn).unwrap();
        rk.step(&mut sr).unwrap();
        unit_nm.step(&mut unit).unwrap();
        for x in [sn.q[0], sn.v[0], sr.q[0], sr.v[0]] {
            assert!(
                x == 0.0 || x.abs() >= FLUSH_BELOW,
                "step {k}: {x:e} not flushed"
            );
            assert!(!x.is_subnormal());
        }
        if k < 50 && unit.q[0].abs() > 1e-3 {
            let scaled = unit.q[0] * q0;
            assert!((sn.q[0] - scaled).abs() <= 1e-12 * scaled.abs(), "step {k}");
        }
    }
    assert_eq!((sn.q[0], sn.v[0], sr.q[0], sr.v[0]), (0.0, 0.0, 0.0, 0.0));
}

#[test]
fn linear_three_dof_against_modal_superposition() {
    // Chain ground-k1-m1-k2-m2-k3-m3-k4-ground, k2 as a constant mesh H = [1, -1, 0];
    // Rayleigh damping C = a M + b K (the mesh carries b k2). Reference: modal
    // superposition with the eigenpairs of L^-1 K L^-T (nalgebra's symmetric eigen
    // solver, independent of the integrators), zeta_r = (a / w_r + b w_r) / 2.
    let m = [1.0, 2.0, 1.5];
    let (k1, k2, k3, k4) = (100.0, 200.0, 150.0, 50.0);
    let (ra, rb) = (0.1, 1e-3);
    let mm = DMatrix::from_diagonal(&DVector::from_row_slice(&m));
    let klin = DMatrix::from_row_slice(3, 3, &[k1, 0.0, 0.0, 0.0, k3, -k3, 0.0, -k3, k3 + k4]);
    let kfull = &klin + DMatrix::from_row_slice(3, 3, &[k2, -k2, 0.0, -k2, k2, 0.0, 0.0, 0.0, 0.0]);
    let mut sys = SecondOrderSystem::new(mm.clone(), &mm * ra + &klin * rb, klin.clone()).unwrap();
    sys.add_mesh(Mesh::new(
        "k2",
        Coupling::sparse(&[(0, 1.0), (1, -1.0)]),
        MeshLaw::new(0.0, Stiffness::Constant(k2)).with_damping(rb * k2),
    ))
    .unwrap();
    let q0 = DVector::from_row_slice(&[0.01, -0.02, 0.015]);
    let v0 = DVector::from_row_slice(&[0.0, 0.1, 0.0]);
    let linv = DMatrix::from_diagonal(&DVector::from_iterator(3, m.iter().map(|x| 1.0 / x.sqrt())));
    let eig = SymmetricEigen::new(&linv * &kfull * &linv);
    let exact = |t: f64| -> DVector<f64> {
        let mut q = DVector::zeros(3);
        for r in 0..3 {
            let wr = eig.eigenvalues[r].sqrt();
            let phi = &linv * eig.eigenvectors.column(r);
            let eta0 = phi.dot(&(&mm * &q0));
            let deta0 = phi.dot(&(&mm * &v0));
            let z = 0.5 * (ra / wr + rb * wr);
            let wd = wr * (1.0 - z * z).sqrt();
            let eta = (-z * wr * t).exp()
                * (eta0 * (wd * t).cos() + (deta0 + z * wr * eta0) / wd * (wd * t).sin());
            q += phi * eta;
        }
        q
    };
    let t_end = 3.0;
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 0.01,
    };
    // w_max = 23 rad/s; Newmark phase error ~ (w h)^2/12 * w t = 5e-4 at h = 2.5e-4.
    for (which, h, tol) in [
        (Integrator::Newmark, 2.5e-4, 1e-3),
        (Integrator::Rk4, 1e-3, 1e-7),
        (Integrator::Rk45, 0.0, 1e-7),
    ] {
        let mut s = State::new(0.0, q0.clone(), v0.clone());
        let (ts, qs) = simulate(&sys, which, h, &mut s, t_end, &sampling).unwrap();
        assert_eq!(ts.len(), 301);
        let scale = 0.03;
        let mut worst: f64 = 0.0;
        for (t, q) in ts.iter().zip(&qs) {
            let e = exact(*t);
            for i in 0..3 {
                worst = worst.max((q[i] - e[i]).abs() / scale);
            }
        }
        println!("{which:?}: largest error / amplitude = {worst:.2e}");
        assert!(worst < tol, "{which:?}: {worst:e}");
    }
}

/// Trace of the monodromy matrix of `x'' + (1 + eps cos(r t)) x = 0` over one period.
fn mathieu_trace(eps: f64, r: f64) -> f64 {
    let mut sys = sdof(1.0, 0.0, 0.0);
    sys.add_mesh(Mesh::new(
        "mathieu",
        Coupling::unit(0, 1.0),
        MeshLaw::new(
            r,
            Stiffness::Harmonic {
                mean: 1.0,
                amplitudes: vec![eps],
                phases: vec![],
            },
        ),
    ))
    .unwrap();
    let period = TAU / r;
    let opts = Rk45Options {
        rtol: 1e-12,
        atol: 1e-14,
        ..Rk45Options::default()
    };
    let mut dp = DormandPrince::new(&sys, opts).unwrap();
    let mut a = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
    dp.run(
        &mut a,
        period,
        &Sampling::None,
        &mut |_: f64, _: &[f64], _: &[f64]| {},
    )
    .unwrap();
    let mut b = State::new(0.0, DVector::zeros(1), DVector::from_element(1, 1.0));
    dp.run(
        &mut b,
        period,
        &Sampling::None,
        &mut |_: f64, _: &[f64], _: &[f64]| {},
    )
    .unwrap();
    a.q[0] + b.v[0]
}

#[test]
fn mathieu_first_instability_tongue() {
    // x'' + w_n^2 (1 + eps cos(W t)) x = 0 with w_n = 1, eps = 0.1. With z = W t / 2 it is
    // Mathieu's y'' + (a - 2 q cos 2z) y = 0, a = 4 / r^2, |q| = a eps / 2 (r = W / w_n).
    // The first tongue lies between b1(q) and a1(q); Abramowitz & Stegun 20.2.25:
    // a1 = 1 + q - q^2/8 - q^3/64 - q^4/1536, b1 = 1 - q - q^2/8 + q^3/64 - q^4/1536.
    // To first order: r = 2 -+ eps/2 (Nayfeh & Mook, Nonlinear Oscillations, sec. 5.2).
    let eps = 0.1;
    let boundary = |sign: f64| -> f64 {
        // Solve a = 1 + s q - q^2/8 - s q^3/64 - q^4/1536 with q = a eps / 2 by fixed point.
        let mut a: f64 = 1.0;
        for _ in 0..200 {
            let q = a * eps / 2.0;
            a = 1.0 + sign * q - q * q / 8.0 - sign * q.powi(3) / 64.0 - q.powi(4) / 1536.0;
        }
        2.0 / a.sqrt()
    };
    let (r_lo_series, r_hi_series) = (boundary(1.0), boundary(-1.0));
    // Numerical boundary: |trace| = 2, by bisection on r.
    let find = |mut stable: f64, mut unstable: f64| -> f64 {
        for _ in 0..40 {
            let mid = 0.5 * (stable + unstable);
            if mathieu_trace(eps, mid).abs() > 2.0 {
                unstable = mid;
            } else {
                stable = mid;
            }
        }
        0.5 * (stable + unstable)
    };
    assert!(
        mathieu_trace(eps, 2.0).abs() > 2.0,
        "r = 2 must be unstable"
    );
    assert!(
        mathieu_trace(eps, 1.9).abs() < 2.0,
        "r = 1.9 must be stable"
    );
    assert!(
        mathieu_trace(eps, 2.1).abs() < 2.0,
        "r = 2.1 must be stable"
    );
    let r_lo = find(1.9, 2.0);
    let r_hi = find(2.1, 2.0);
    println!(
        "tongue: [{r_lo:.6}, {r_hi:.6}]; A&S series [{r_lo_series:.6}, {r_hi_series:.6}]; first order [{}, {}]",
        2.0 - eps / 2.0,
        2.0 + eps / 2.0
    );
    assert!((r_lo - r_lo_series).abs() < 1e-4);
    assert!((r_hi - r_hi_series).abs() < 1e-4);
    assert!((r_lo - (2.0 - eps / 2.0)).abs() < eps * eps);
    assert!((r_hi - (2.0 + eps / 2.0)).abs() < eps * eps);

    // Newmark sees the same: growth inside the tongue, bounded outside.
    let grow = |r: f64| -> f64 {
        let mut sys = sdof(1.0, 0.0, 0.0);
        sys.add_mesh(Mesh::new(
            "mathieu",
            Coupling::unit(0, 1.0),
            MeshLaw::new(
                r,
                Stiffness::Harmonic {
                    mean: 1.0,
                    amplitudes: vec![eps],
                    phases: vec![],
                },
            ),
        ))
        .unwrap();
        let period = TAU / r;
        let mut s = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
        let mut peak: f64 = 0.0;
        Newmark::new(&sys, period / 200.0, NewmarkParams::default())
            .unwrap()
            .run(
                &mut s,
                60.0 * period,
                &Sampling::EveryStep,
                &mut |_: f64, q: &[f64], _: &[f64]| peak = peak.max(q[0].abs()),
            )
            .unwrap();
        peak
    };
    // Floquet exponent at r = 2 is eps/4 = 0.025: exp(0.025 * 60 pi) = 111.
    assert!(grow(2.0) > 30.0);
    assert!(grow(1.9) < 3.0);
    assert!(grow(2.1) < 3.0);
}

#[test]
fn divergence_names_the_mesh_and_time() {
    // The Mathieu oscillator in its tongue with a deflection limit of 10.
    let mut sys = sdof(1.0, 0.0, 0.0);
    sys.add_mesh(Mesh::new(
        "pinion-gear",
        Coupling::unit(0, 1.0),
        MeshLaw::new(
            2.0,
            Stiffness::Harmonic {
                mean: 1.0,
                amplitudes: vec![0.3],
                phases: vec![],
            },
        ),
    ))
    .unwrap();
    let params = NewmarkParams {
        divergence: DivergenceCheck {
            max_deflection: Some(10.0),
        },
        ..NewmarkParams::default()
    };
    let mut s = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
    let err = Newmark::new(&sys, 0.01, params)
        .unwrap()
        .run(
            &mut s,
            1000.0,
            &Sampling::None,
            &mut |_: f64, _: &[f64], _: &[f64]| {},
        )
        .unwrap_err();
    let msg = err.to_string();
    println!("{msg}");
    assert!(matches!(err, DynamicsError::Diverged { time, .. } if time > 1.0 && time < 1000.0));
    assert!(msg.contains("pinion-gear") && msg.contains("diverged at t ="));
    // NaN from an unstable explicit step is caught as well (stability check off).
    let sys = sdof(1.0, 0.0, 1e4);
    let mut s = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
    let err = Rk4::new(
        &sys,
        0.05,
        Rk4Options {
            check_stability: false,
            ..Rk4Options::default()
        },
    )
    .unwrap()
    .run(
        &mut s,
        1e4,
        &Sampling::None,
        &mut |_: f64, _: &[f64], _: &[f64]| {},
    )
    .unwrap_err();
    assert!(matches!(err, DynamicsError::Diverged { .. }), "{err}");
}

#[test]
fn rk4_refuses_unstable_steps_and_names_the_largest_stable_one() {
    // Undamped: RK4 is stable on the imaginary axis up to |h lambda| = 2 sqrt 2
    // (Hairer & Wanner, Solving ODEs II, sec. IV.2, fig. 2.1). w = 10 -> h_max = 0.28284.
    let sys = sdof(1.0, 0.0, 100.0);
    let lim = rk::stability_limit(&sys).unwrap();
    assert!((lim.max_step - 8f64.sqrt() / 10.0).abs() < 1e-9, "{lim:?}");
    let err = Rk4::new(&sys, 0.3, Rk4Options::default()).err().unwrap();
    let msg = err.to_string();
    println!("{msg}");
    assert!(msg.contains("2.828427e-1"), "{msg}");
    assert!(Rk4::new(&sys, 0.28, Rk4Options::default()).is_ok());
    // The refused step does blow up, the accepted one does not.
    let peak = |h: f64| {
        let mut s = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
        let mut rk = Rk4::new(
            &sys,
            h,
            Rk4Options {
                check_stability: false,
                ..Default::default()
            },
        )
        .unwrap();
        for _ in 0..2000 {
            rk.step(&mut s).unwrap();
        }
        s.q[0].abs().max(s.v[0].abs() / 10.0)
    };
    assert!(peak(0.2835) > 1.1);
    assert!(peak(0.2825) <= 1.0);
    // A mesh at its largest stiffness sets the limit: k = 100 (1 + 0.44) -> w = 12.
    let mut sys = sdof(1.0, 0.0, 0.0);
    sys.add_mesh(Mesh::new(
        "m",
        Coupling::unit(0, 1.0),
        MeshLaw::new(
            3.0,
            Stiffness::Harmonic {
                mean: 100.0,
                amplitudes: vec![0.44],
                phases: vec![],
            },
        ),
    ))
    .unwrap();
    let lim = rk::stability_limit(&sys).unwrap();
    assert!((lim.max_step - 8f64.sqrt() / 12.0).abs() < 1e-9, "{lim:?}");
    // Damping moves the eigenvalue into the left half-plane: zeta = 0.5 -> arg = 120 deg.
    let sys = sdof(1.0, 10.0, 100.0);
    let lim = rk::stability_limit(&sys).unwrap();
    assert!(lim.max_step > 8f64.sqrt() / 10.0 * 0.8 && lim.max_step.is_finite());
}

#[test]
fn dormand_prince_dense_output_hits_requested_times() {
    // Undamped w = 3, q = cos(3 t): samples at irregular times from the dense output.
    let sys = sdof(1.0, 0.0, 9.0);
    let times = vec![0.0, 0.0137, 0.5, 0.777, 1.0, 2.5, 3.1, 4.0];
    for (rtol, tol) in [(1e-6, 1e-4), (1e-10, 1e-8)] {
        let mut dp = DormandPrince::new(
            &sys,
            Rk45Options {
                rtol,
                atol: rtol * 1e-3,
                max_step: Some(1.0),
                ..Default::default()
            },
        )
        .unwrap();
        let mut got = Vec::new();
        let mut s = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
        let stats = dp
            .run(
                &mut s,
                4.0,
                &Sampling::Times(times.clone()),
                &mut |t: f64, q: &[f64], v: &[f64]| got.push((t, q[0], v[0])),
            )
            .unwrap();
        assert_eq!(got.len(), times.len());
        for ((t, q, v), te) in got.iter().zip(&times) {
            assert_eq!(t, te);
            assert!((q - (3.0 * t).cos()).abs() < tol, "t {t}: {q}");
            assert!((v + 3.0 * (3.0 * t).sin()).abs() < 3.0 * tol, "t {t}: {v}");
        }
        assert!(stats.steps > 5 && stats.steps < 2000, "{stats:?}");
    }
}

fn backlash_oscillator(omega: f64) -> SdofBacklash {
    // The single-DOF oscillator of tests/data/sdof_backlash_sweep.json
    // ('equation', 'params'): zeta 0.05, Tg 0.1, k = 1 + 0.2 cos(Omega tau), dead zone 1.
    SdofBacklash {
        zeta: 0.05,
        load: 0.1,
        frequency_ratio: omega,
        stiffness: Stiffness::Fourier {
            k0: 1.0,
            a: vec![0.2],
            b: vec![0.0],
        },
        error: TransmissionError::None,
        inside_ratio: 0.0,
    }
}

/// Std dev of the deflection over the last `rms_periods` of `periods` periods
/// (100 samples per period), from `state` (updated), with the given integrator.
fn rms_dte(
    osc: &SdofBacklash,
    which: Integrator,
    steps_per_period: f64,
    periods: f64,
    rms_periods: f64,
    state: &mut State,
) -> f64 {
    let sys = osc.system().unwrap();
    let period = TAU / osc.frequency_ratio;
    state.t = 0.0;
    let t_end = periods * period;
    let sampling = Sampling::Uniform {
        start: (periods - rms_periods) * period,
        interval: period / 100.0,
    };
    let (_, qs) = simulate(
        &sys,
        which,
        period / steps_per_period,
        state,
        t_end,
        &sampling,
    )
    .unwrap();
    let n = (100.0 * rms_periods) as usize;
    let xs: Vec<f64> = qs.iter().take(n).map(|q| q[0]).collect();
    std_dev(&xs)
}

#[test]
fn backlash_oscillator_newmark_and_rk45_agree() {
    // On the upper (impacting) branch at Omega = 0.96 and on the non-impacting branch at
    // Omega = 1.3; the two integrators are independent, agreement to 1e-3 is the test.
    for (omega, start) in [(0.96, 1.35), (1.3, 1.1)] {
        let osc = backlash_oscillator(omega);
        let mut a = State::new(0.0, DVector::from_element(1, start), DVector::zeros(1));
        let mut b = a.clone();
        let r_nm = rms_dte(&osc, Integrator::Newmark, 2000.0, 150.0, 10.0, &mut a);
        let r_dp = rms_dte(&osc, Integrator::Rk45, 0.0, 150.0, 10.0, &mut b);
        let rel = (r_nm - r_dp).abs() / r_dp;
        println!("Omega {omega}: RMS DTE Newmark {r_nm:.8}, RK45 {r_dp:.8}, rel diff {rel:.2e}");
        assert!(rel < 1e-3, "Omega {omega}: {rel:e}");
    }
}

struct SweepPoint {
    omega: f64,
    rms: f64,
}

fn reference() -> serde_json::Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/sdof_backlash_sweep.json"
    );
    let text = std::fs::read_to_string(path).expect("tests/data/sdof_backlash_sweep.json");
    serde_json::from_str(&text).expect("reference JSON")
}

/// Continuation: each Omega starts from the previous end state; the first from the
/// static equilibrium lam = 1 + Tg (the reference's 'continuation' rule).
fn sweep(
    omegas: &[f64],
    which: Integrator,
    transient: f64,
    rms_periods: f64,
    spp: f64,
) -> Vec<SweepPoint> {
    let first = backlash_oscillator(omegas[0]);
    let (q, v) = first.static_state();
    let mut state = State::new(0.0, q, v);
    omegas
        .iter()
        .map(|&omega| {
            let osc = backlash_oscillator(omega);
            let rms = rms_dte(
                &osc,
                which,
                spp,
                transient + rms_periods,
                rms_periods,
                &mut state,
            );
            SweepPoint { omega, rms }
        })
        .collect()
}

/// Largest upward (or downward) jump of the RMS between neighbours: (omega before, after).
fn jump(points: &[SweepPoint], up: bool) -> (f64, f64) {
    let mut best = (0.0, 0.0, 0.0);
    for w in points.windows(2) {
        let d = if up {
            w[1].rms - w[0].rms
        } else {
            w[0].rms - w[1].rms
        };
        if d > best.0 {
            best = (d, w[0].omega, w[1].omega);
        }
    }
    (best.1, best.2)
}

fn compare_sweep(
    stride: usize,
    transient: f64,
    which: Integrator,
    spp: f64,
    tol: f64,
) -> (f64, f64) {
    let r = reference();
    let mut worst = (0.0f64, 0.0f64);
    for (d, dir) in ["forward", "backward"].iter().enumerate() {
        let steps = r["directions"][dir]["steps"].as_array().expect("steps");
        let picked: Vec<&serde_json::Value> = steps.iter().step_by(stride).collect();
        let omegas: Vec<f64> = picked
            .iter()
            .map(|s| s["Omega"].as_f64().unwrap_or(f64::NAN))
            .collect();
        let pts = sweep(&omegas, which, transient, 10.0, spp);
        let mut dir_worst: f64 = 0.0;
        for (p, s) in pts.iter().zip(&picked) {
            let rref = s["rms_ac"].as_f64().unwrap_or(f64::NAN);
            let rel = (p.rms - rref).abs() / rref;
            dir_worst = dir_worst.max(rel);
            assert!(
                rel < tol,
                "{dir} Omega {}: rms {} vs reference {rref} ({rel:.2e})",
                p.omega,
                p.rms
            );
        }
        let (from, to) = jump(&pts, d == 0);
        let rj = &r["directions"][dir]["jumps"][0];
        let (jf, jt) = (
            rj["from_x"].as_f64().unwrap_or(f64::NAN),
            rj["to_x"].as_f64().unwrap_or(f64::NAN),
        );
        println!("{dir} ({which:?}, every {stride}th step): jump between Omega {from:.4} and {to:.4}; largest rel RMS error {dir_worst:.2e}");
        if d == 0 {
            // Reference: forward jump up from 0.90268 to 0.91070 ('jumps'); the coarse
            // grid must bracket it.
            assert!(
                from <= jf + 1e-9 && to >= jt - 1e-9 && to - from < 0.06,
                "forward jump {from} -> {to}"
            );
            worst.0 = dir_worst;
        } else {
            // Reference: backward jump down from 0.83846 to 0.83043.
            assert!(
                from >= jf - 1e-9 && to <= jt + 1e-9 && from - to < 0.06,
                "backward jump {from} -> {to}"
            );
            worst.1 = dir_worst;
        }
    }
    worst
}

#[test]
fn sdof_backlash_sweep_coarse() {
    // Every 6th Omega of the reference sweep, 50 transient + 10 RMS periods each, RK4 at
    // 200 steps per period (as the reference). Tolerance 1.5 % on the RMS.
    compare_sweep(6, 50.0, Integrator::Rk4, 200.0, 0.015);
}

#[test]
#[ignore = "full resolution (300 Omegas per direction); run with --ignored"]
fn sdof_backlash_sweep_full_resolution() {
    let (f, b) = compare_sweep(1, 90.0, Integrator::Rk4, 200.0, 0.015);
    println!("RK4 full resolution: worst rel RMS error forward {f:.2e}, backward {b:.2e}");
    let (f, b) = compare_sweep(1, 90.0, Integrator::Newmark, 400.0, 0.015);
    println!("Newmark 400 steps/period full resolution: worst rel RMS error forward {f:.2e}, backward {b:.2e}");
    let (f, b) = compare_sweep(1, 90.0, Integrator::Rk45, 0.0, 0.015);
    println!(
        "RK45 (rtol 1e-10) full resolution: worst rel RMS error forward {f:.2e}, backward {b:.2e}"
    );
}

#[test]
fn friction_force_by_hand_and_newmark_matches_rk45() {
    // Two DOFs, mesh H = [1, -1], friction direction [0.3, 0.2], mu = 0.1, switching at
    // s = 0.4. At t = 0.0 (s = 0.05 < 0.4): eta = -1; at theta = 2 pi 0.5: eta = +1.
    let mut sys = SecondOrderSystem::new(
        DMatrix::from_diagonal(&DVector::from_row_slice(&[1.0, 2.0])),
        DMatrix::from_row_slice(2, 2, &[0.4, 0.0, 0.0, 0.3]),
        DMatrix::from_row_slice(2, 2, &[50.0, 0.0, 0.0, 80.0]),
    )
    .unwrap();
    let law = MeshLaw::new(7.0, Stiffness::Constant(1000.0))
        .with_phase(0.05 * TAU)
        .with_damping(2.0)
        .with_backlash(1e-3, 0.0);
    let fr = Friction::new(0.1, Coupling::dense(&[0.3, 0.2]), 0.4);
    sys.add_mesh(Mesh::new("m", Coupling::sparse(&[(0, 1.0), (1, -1.0)]), law).with_friction(fr))
        .unwrap();
    sys.load.add_constant(Coupling::unit(0, 1.0), 5.0);
    // By hand at t = 0, q = (0.006, 0.001), v = 0: delta = 0.005 > b: F = 1000 (0.005 - 0.001) = 4;
    // generalized force = 4 [1, -1] - 0.1 * 4 [0.3, 0.2] = [3.88, -4.08].
    let mut g = [0.0; 2];
    sys.add_nonlinear_force(0.0, &[0.006, 0.001], &[0.0, 0.0], &mut g);
    assert!(
        (g[0] - 3.88).abs() < 1e-12 && (g[1] + 4.08).abs() < 1e-12,
        "{g:?}"
    );
    let f = sys.meshes[0].friction.as_ref().unwrap();
    assert_eq!(f.sliding_sign(0.5 * TAU), 1.0);
    assert_eq!(f.sliding_sign(0.39 * TAU), -1.0);
    // Time response: Newmark (fine step) vs RK45 (tight), through contact loss and friction switching.
    let t_end = 3.0;
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 0.05,
    };
    let mut a = State::rest(2);
    let mut b = State::rest(2);
    let (_, qa) = simulate(&sys, Integrator::Newmark, 1e-4, &mut a, t_end, &sampling).unwrap();
    let (_, qb) = simulate(&sys, Integrator::Rk45, 0.0, &mut b, t_end, &sampling).unwrap();
    let scale = qb
        .iter()
        .map(|q| q[0].abs().max(q[1].abs()))
        .fold(0.0, f64::max);
    let worst = qa
        .iter()
        .zip(&qb)
        .map(|(x, y)| (x[0] - y[0]).abs().max((x[1] - y[1]).abs()))
        .fold(0.0, f64::max)
        / scale;
    println!("friction model: Newmark vs RK45 largest difference / amplitude = {worst:.2e}");
    assert!(worst < 1e-4, "{worst:e}");
}

#[test]
fn clearances_and_back_side_newmark_matches_rk45() {
    // Three DOFs: a bearing clearance (b = 2e-4, alpha = 0.05) on DOF 0, a mesh with
    // backlash, separate back-side stiffness and a parabolic error, harmonic load.
    let mut sys = SecondOrderSystem::new(
        DMatrix::from_diagonal(&DVector::from_row_slice(&[1.0, 1.5, 0.8])),
        DMatrix::from_diagonal(&DVector::from_row_slice(&[0.5, 0.2, 0.3])),
        DMatrix::from_row_slice(
            3,
            3,
            &[0.0, 0.0, 0.0, 0.0, 300.0, -100.0, 0.0, -100.0, 100.0],
        ),
    )
    .unwrap();
    let law = MeshLaw::new(
        11.0,
        Stiffness::Rectangular {
            max: 2500.0,
            min: 1800.0,
            contact_ratio: 1.6,
        },
    )
    .with_backlash(1e-3, 0.0)
    .with_back_side(Some(Stiffness::Constant(1500.0)), 0.7)
    .with_error(TransmissionError::Parabolic { amplitude: 2e-4 })
    .with_damping(3.0);
    sys.add_mesh(Mesh::new(
        "m",
        Coupling::sparse(&[(0, 1.0), (1, -1.0)]),
        law,
    ))
    .unwrap();
    sys.add_clearance(Clearance::new(
        "bearing",
        Coupling::unit(0, 1.0),
        4000.0,
        2.0,
        2e-4,
        0.05,
    ))
    .unwrap();
    sys.load.add_harmonic(Coupling::unit(0, 1.0), 8.0, 9.0, 0.0);
    sys.load.add_constant(Coupling::unit(2, 1.0), -1.0);
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 0.05,
    };
    let mut a = State::rest(3);
    let mut b = State::rest(3);
    let (_, qa) = simulate(&sys, Integrator::Newmark, 5e-5, &mut a, 4.0, &sampling).unwrap();
    let (_, qb) = simulate(&sys, Integrator::Rk45, 0.0, &mut b, 4.0, &sampling).unwrap();
    let scale = qb
        .iter()
        .flat_map(|q| q.iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    let worst = qa
        .iter()
        .zip(&qb)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, r)| (p - r).abs()))
        .fold(0.0, f64::max)
        / scale;
    println!("clearance model: Newmark vs RK45 largest difference / amplitude = {worst:.2e}");
    // The rectangular stiffness jumps: both methods are first order across the jumps.
    assert!(worst < 2e-3, "{worst:e}");
}

#[test]
fn newmark_banded_and_dense_paths_agree() {
    let sys = super::synthetic::chain(12, 4);
    let run = |solver: LinearSolver| {
        let params = NewmarkParams {
            linear_solver: solver,
            ..NewmarkParams::default()
        };
        let mut nm = Newmark::new(&sys, 1e-5, params).unwrap();
        assert_eq!(nm.is_banded(), solver == LinearSolver::Banded);
        let mut s = State::rest(sys.ndof());
        nm.run(
            &mut s,
            2e-2,
            &Sampling::None,
            &mut |_: f64, _: &[f64], _: &[f64]| {},
        )
        .unwrap();
        s.q
    };
    let qb = run(LinearSolver::Banded);
    let qd = run(LinearSolver::Dense);
    let scale = qd.amax();
    let diff = (&qb - &qd).amax() / scale;
    println!("banded vs dense: {diff:.2e} (amplitude {scale:e})");
    assert!(scale > 0.0 && diff < 1e-9, "{diff:e}");
    // The residual of the equations of motion after the last step is small (Newton converged).
    let mut nm = Newmark::new(&sys, 1e-5, NewmarkParams::default()).unwrap();
    let mut s = State::rest(sys.ndof());
    nm.run(
        &mut s,
        1e-3,
        &Sampling::None,
        &mut |_: f64, _: &[f64], _: &[f64]| {},
    )
    .unwrap();
    let r = sys.residual(s.t, &s.q, &s.v, nm.acceleration());
    let fscale = 2e8 * 3e-5;
    assert!(r.amax() < 1e-6 * fscale, "residual {}", r.amax());
    assert_eq!(sys.element_names().len(), 4);
}

#[test]
fn newmark_block_path_agrees_with_the_band_path() {
    // Six separate chains ("shafts") coupled only by ten meshes with backlash: the linear
    // part splits into six 30-DOF blocks. The independent number is the band path's
    // solution of the same steps (band LU substitutions, tested against dense LU above);
    // the block path's dense K_p^-1 [M_p C_p] products sum in another order, so the two
    // agree to round-off, not bit for bit.
    let sys = super::synthetic::shafts(6, 5, 10);
    let run = |solver: LinearSolver| {
        let params = NewmarkParams {
            linear_solver: solver,
            ..NewmarkParams::default()
        };
        let mut nm = Newmark::new(&sys, 1e-5, params).unwrap();
        let mut s = State::rest(sys.ndof());
        let mut u0 = Vec::new();
        nm.run(
            &mut s,
            2e-2,
            &Sampling::EveryStep,
            &mut |_: f64, q: &[f64], _: &[f64]| u0.push(q[0]),
        )
        .unwrap();
        (nm.is_blocks(), nm.is_banded(), s.q, u0)
    };
    let (blocks, _, qk, uk) = run(LinearSolver::Blocks);
    let (band_blocks, banded, qb, ub) = run(LinearSolver::Banded);
    let (auto_blocks, _, qa, _) = run(LinearSolver::Auto);
    assert!(blocks && banded && !band_blocks);
    // Six blocks of 30: 2 x 6 x 30^2 = 10 800 dense terms, cheaper than the band path's
    // (a 6x6-block chain's band LU fills its band): Auto takes the blocks.
    assert!(auto_blocks);
    assert_eq!(qa, qk, "Auto runs the block path itself");
    let scale = qb.amax();
    let diff = (&qk - &qb).amax() / scale;
    let worst = uk
        .iter()
        .zip(&ub)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / ub.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    println!("blocks vs band: final state {diff:.2e}, history of q0 {worst:.2e}");
    assert!(scale > 0.0 && diff < 1e-9, "{diff:e}");
    assert!(worst < 1e-9, "{worst:e}");
    // One chain is one block of 198 DOF: Auto keeps the band path.
    let chain = super::synthetic::chain(33, 10);
    let nm = Newmark::new(&chain, 1e-5, NewmarkParams::default()).unwrap();
    assert!(nm.is_banded() && !nm.is_blocks());
}

#[test]
fn sampling_between_fixed_steps_is_interpolated() {
    // q = cos(2 pi t) with RK4 at h = 1e-3, samples every 0.0123 (not on the steps).
    let sys = sdof(1.0, 0.0, TAU * TAU);
    let mut s = State::new(0.0, DVector::from_element(1, 1.0), DVector::zeros(1));
    let (ts, qs) = simulate(
        &sys,
        Integrator::Rk4,
        1e-3,
        &mut s,
        1.0,
        &Sampling::Uniform {
            start: 0.0,
            interval: 0.0123,
        },
    )
    .unwrap();
    assert_eq!(ts.len(), 82);
    for (t, q) in ts.iter().zip(&qs) {
        // Cubic Hermite error h^4/384 * max|q''''| = 1e-12 * 1558 / 384.
        assert!((q[0] - (TAU * t).cos()).abs() < 1e-9, "t {t}");
    }
    // Spans that are not whole steps are refused with a clear message.
    let err = Rk4::new(&sys, 0.3e-2, Rk4Options::default())
        .unwrap()
        .run(
            &mut s,
            1.0 + 1e-3,
            &Sampling::None,
            &mut |_: f64, _: &[f64], _: &[f64]| {},
        )
        .unwrap_err();
    assert!(err.to_string().contains("whole number of steps"), "{err}");
    let _ = PI;
}

/// Two DOFs: `H = e_0`, `G = e_1`, a mesh with the 2x2 law of paper 003's tilt part
/// (`k = 3`, `k_x = 1`, `k_g = 2`), unit masses, damping, constant load `f = (1, 0.5)`.
fn tilt_pair(half_backlash: f64, time_varying: bool) -> SecondOrderSystem {
    let mut sys = SecondOrderSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::from_diagonal(&DVector::from_row_slice(&[0.6, 0.5])),
        DMatrix::zeros(2, 2),
    )
    .unwrap();
    let (k, kx, kg) = if time_varying {
        // Tables on the same points, positive semi-definite at each (k kg > kx^2).
        (
            Stiffness::Table(PeriodicTable::uniform(&[3.0, 3.5, 2.5, 3.2]).unwrap()),
            Stiffness::Table(PeriodicTable::uniform(&[1.0, -0.5, 0.8, 1.2]).unwrap()),
            Stiffness::Table(PeriodicTable::uniform(&[2.0, 1.5, 2.2, 1.8]).unwrap()),
        )
    } else {
        (
            Stiffness::Constant(3.0),
            Stiffness::Constant(1.0),
            Stiffness::Constant(2.0),
        )
    };
    let mut law = MeshLaw::new(if time_varying { 2.0 } else { 0.0 }, k).with_tilt(TiltStiffness {
        cross: kx,
        tilt: kg,
        back_scale: 1.0,
    });
    if half_backlash > 0.0 {
        law = law.with_backlash(half_backlash, 0.0);
    }
    sys.add_mesh(Mesh::new("m", Coupling::unit(0, 1.0), law).with_tilt(Coupling::unit(1, 1.0)))
        .unwrap();
    sys.load.add_constant(Coupling::unit(0, 1.0), 1.0);
    sys.load.add_constant(Coupling::unit(1, 1.0), 0.5);
    sys
}

#[test]
fn tilt_part_static_deflection_closed_form_all_integrators() {
    // [[3, 1], [1, 2]] q = (1, 0.5): q = (1/5) [[2, -1], [-1, 3]] (1, 0.5) = (0.3, 0.1).
    // With half backlash 0.1 on the line coordinate (drive contact): the law acts on
    // (q0 - 0.1, q1), so q = (0.4, 0.1). Damped runs settle there.
    for (b, want) in [(0.0, [0.3, 0.1]), (0.1, [0.4, 0.1])] {
        let sys = tilt_pair(b, false);
        for which in [Integrator::Newmark, Integrator::Rk4, Integrator::Rk45] {
            let mut st = State::rest(2);
            simulate(&sys, which, 0.01, &mut st, 60.0, &Sampling::None).unwrap();
            for (i, w) in want.iter().enumerate() {
                assert!(
                    (st.q[i] - w).abs() < 1e-6,
                    "{which:?} b={b}: q = {:?}",
                    st.q
                );
            }
        }
    }
}

#[test]
fn tilt_part_time_varying_newmark_matches_rk45() {
    // Time-varying 2x2 law with backlash (contact losses under the tables' variation):
    // the projected 2x2 Newton block of Newmark against the explicit force of RK45.
    let mut sys = tilt_pair(0.05, true);
    sys.load.add_harmonic(Coupling::unit(0, 1.0), 4.0, 3.0, 0.0);
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 0.05,
    };
    let (mut a, mut b) = (State::rest(2), State::rest(2));
    let (_, qa) = simulate(&sys, Integrator::Newmark, 2e-4, &mut a, 20.0, &sampling).unwrap();
    let (_, qb) = simulate(&sys, Integrator::Rk45, 0.0, &mut b, 20.0, &sampling).unwrap();
    let scale = qb
        .iter()
        .flat_map(|q| q.iter().map(|x| x.abs()))
        .fold(0.0, f64::max);
    let worst = qa
        .iter()
        .zip(&qb)
        .flat_map(|(x, y)| x.iter().zip(y).map(|(p, r)| (p - r).abs()))
        .fold(0.0, f64::max)
        / scale;
    println!("tilt part: Newmark vs RK45 largest difference / amplitude = {worst:.2e}");
    // The tilt terms switch with the contact (a jump of k_x w): first order there;
    // measured 4.8e-5.
    assert!(worst < 5e-4, "{worst:e}");
    // Open states were visited after the start (the test exercises the switching).
    let opened = qb.iter().skip(100).any(|q| q[0] < 0.05);
    assert!(opened, "the mesh never opened");
}

#[test]
fn tilt_law_by_hand_and_refused_when_not_semidefinite() {
    // k = 2, k_x = 0.5, k_g = 1, half backlash 0.5, alpha = 0.2; back side scaled by 2.
    let law = MeshLaw::new(1.0, Stiffness::Constant(2.0))
        .with_backlash(0.5, 0.2)
        .with_tilt(TiltStiffness {
            cross: Stiffness::Constant(0.5),
            tilt: Stiffness::Constant(1.0),
            back_scale: 2.0,
        });
    law.validate("mesh `m`").unwrap();
    let x = law.excitation(0.0);
    let close = |a: f64, b: f64| assert!((a - b).abs() < 1e-14, "{a} vs {b}");
    // Drive, u = 1.5, w = 0.4: d = 1.5 - 0.8 * 0.5 = 1.1; F = 2 * 1.1 + 0.5 * 0.4 = 2.4,
    // M = 0.5 * 1.1 + 0.4 = 0.95.
    let (e, t) = law.force_tilt(&x, 1.5, 0.4, 0.0);
    close(e.force, 2.4);
    close(t.moment, 0.95);
    close(t.cross_stiffness, 0.5);
    // Gap, u = 0.25: 0.2 (2 * 0.25 + 0.5 * 0.4) = 0.14; M = 0.2 (0.125 + 0.4) = 0.105.
    let (e, t) = law.force_tilt(&x, 0.25, 0.4, 0.0);
    close(e.force, 0.14);
    close(t.moment, 0.105);
    assert_eq!(e.state, ContactState::Open);
    // Back, u = -1: d = -1 + 0.4 = -0.6, k_x = 1, k_g = 2 (scaled): F = -1.2 + 0.4 = -0.8,
    // M = -0.6 + 0.8 = 0.2.
    let (e, t) = law.force_tilt(&x, -1.0, 0.4, 0.0);
    close(e.force, -0.8);
    close(t.moment, 0.2);
    // k k_g = 2 < k_x^2 = 4: refused.
    let bad = MeshLaw::new(1.0, Stiffness::Constant(2.0)).with_tilt(TiltStiffness {
        cross: Stiffness::Constant(2.0),
        tilt: Stiffness::Constant(1.0),
        back_scale: 1.0,
    });
    let err = bad.validate("mesh `m`").unwrap_err().to_string();
    assert!(err.contains("semi-definite"), "{err}");
    // A tilt coupling without a tilt part in the law is refused by the system.
    let mut sys = SecondOrderSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::zeros(2, 2),
        DMatrix::zeros(2, 2),
    )
    .unwrap();
    let r = sys.add_mesh(
        Mesh::new(
            "m",
            Coupling::unit(0, 1.0),
            MeshLaw::new(1.0, Stiffness::Constant(1.0)),
        )
        .with_tilt(Coupling::unit(1, 1.0)),
    );
    assert!(r.is_err());
}

/// A driver (1 kg on 1000 N/m, forced near its 5 Hz resonance) meshing with backlash
/// against a light, damper-dominated follower (1 g on a 10 N*s/m damper and 1000 N/m):
/// the mesh's damping acts only in contact (paper 000's `gap_damping = off`) and is as
/// large as the follower's damper, so the force jumps at the boundary by as much as the
/// step's compliance along the mesh (set by the damper, `P ~ h / (2 c_b)`) can absorb:
/// some steps' equations have no root, and Newton fails there at the full step. (Halving
/// cures these; paper 000's fitted model at 4730.6 rpm had one that six halvings did not,
/// docs/validation.md.)
fn light_follower(c_mesh: f64) -> SecondOrderSystem {
    let mut sys = SecondOrderSystem::new(
        DMatrix::from_diagonal(&DVector::from_row_slice(&[1.0, 1e-3])),
        DMatrix::from_diagonal(&DVector::from_row_slice(&[1.0, 10.0])),
        DMatrix::from_diagonal(&DVector::from_row_slice(&[1000.0, 1000.0])),
    )
    .unwrap();
    let mut law = MeshLaw::new(50.0, Stiffness::Constant(1e5))
        .with_backlash(1e-3, 0.0)
        .with_damping(c_mesh);
    law.damping_mode = DampingMode::InContact;
    sys.add_mesh(Mesh::new(
        "m",
        Coupling::sparse(&[(0, 1.0), (1, -1.0)]),
        law,
    ))
    .unwrap();
    sys.load
        .add_harmonic(Coupling::unit(0, 1.0), 1.0, TAU * 4.8, 0.0);
    sys
}

#[test]
fn steps_with_no_root_are_solved_on_the_contact_boundary_and_agree_with_finer_steps() {
    let sys = light_follower(10.0);
    let (t_end, keep_from) = (3.0, 2.0);
    // RMS of the mesh deflection q0 - q1 over the last second, and the run's statistics.
    let run_with = |h: f64, params: NewmarkParams| {
        let mut state = State::rest(2);
        let mut du = Vec::new();
        let mut obs = |t: f64, q: &[f64], _v: &[f64]| {
            if t >= keep_from - 1e-12 {
                du.push(q[0] - q[1]);
            }
        };
        let sampling = Sampling::Uniform {
            start: 0.0,
            interval: 1e-3,
        };
        let stats = Newmark::new(&sys, h, params)?.run(&mut state, t_end, &sampling, &mut obs)?;
        let rms = (du.iter().map(|x| x * x).sum::<f64>() / du.len() as f64).sqrt();
        Ok::<_, DynamicsError>((rms, stats))
    };
    let run = |h: f64| run_with(h, NewmarkParams::default()).unwrap_or_else(|e| panic!("{e}"));
    // Without the boundary rule the same steps need halving (measured: 6 steps, two
    // halvings at most); with it none is halved.
    let halving_only = NewmarkParams {
        boundary: false,
        ..NewmarkParams::default()
    };
    let (halved, halved_stats) = run_with(1e-3, halving_only).unwrap_or_else(|e| panic!("{e}"));
    assert!(halved_stats.subdivided_steps > 0, "{halved_stats:?}");
    println!("h = 1e-3, halving only: rms {halved:.6e}, {halved_stats:?}");
    let (coarse, stats) = run(1e-3);
    assert!(
        stats.boundary_steps > 0 && stats.subdivided_steps == 0,
        "{stats:?}"
    );
    println!("h = 1e-3: rms {coarse:.6e}, {stats:?}");
    // Independent check: an 8 times finer fixed step, and RK45 (adaptive, explicit: no
    // step equation to solve, the jump of the law is met by rejecting steps).
    let (fine, fine_stats) = run(1.25e-4);
    println!("h = 1.25e-4: rms {fine:.6e}, {fine_stats:?}");
    let mut b = State::rest(2);
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 1e-3,
    };
    let (ts, qs) = simulate(&sys, Integrator::Rk45, 0.0, &mut b, t_end, &sampling).unwrap();
    let tail: Vec<f64> = ts
        .iter()
        .zip(&qs)
        .filter(|(t, _)| **t >= keep_from - 1e-12)
        .map(|(_, q)| q[0] - q[1])
        .collect();
    let reference = (tail.iter().map(|x| x * x).sum::<f64>() / tail.len() as f64).sqrt();
    println!("rk45: rms {reference:.6e}");
    // Measured: 8.628242e-4 (h = 1e-3), 8.628255e-4 (h/8), 8.628216e-4 (RK45).
    assert!(
        (fine - reference).abs() < 1e-5 * reference,
        "{fine} vs {reference}"
    );
    assert!(
        (coarse - reference).abs() < 1e-5 * reference,
        "{coarse} vs {reference}"
    );
}
