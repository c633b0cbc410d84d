//! Shooting, Floquet multipliers and continuation against independent numbers.

use nalgebra::{DMatrix, DVector};

use super::arclength::{ArcOptions, Family, Setting};
use super::bifurcation::Kind;
use super::floquet::{multipliers, spectral_radius};
use super::shooting::{shoot, PeriodProblem, Scheme};
use super::continue_branch;
use crate::dynamics::{Coupling, Mesh, MeshLaw, SdofBacklash, SecondOrderSystem, Stiffness, TransmissionError};

/// `x'' + (delta + eps cos t) x = 0` as a one-DOF system with a "mesh" of stiffness
/// `delta (1 + (eps / delta) cos t)` and no backlash.
fn mathieu(delta: f64, eps: f64) -> SecondOrderSystem {
    let mut sys = SecondOrderSystem::new(
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 1),
        DMatrix::zeros(1, 1),
    )
    .unwrap();
    let law = MeshLaw::new(
        1.0,
        Stiffness::Harmonic {
            mean: delta,
            amplitudes: vec![eps / delta],
            phases: vec![],
        },
    );
    sys.add_mesh(Mesh::new("m", Coupling::unit(0, 1.0), law)).unwrap();
    sys
}

/// Largest Floquet multiplier modulus of the Mathieu equation from shooting (the
/// trivial orbit x = 0) with RK4 at `ppc` steps per period.
fn mathieu_radius(delta: f64, eps: f64, ppc: usize, scheme: Scheme) -> f64 {
    let sys = mathieu(delta, eps);
    let p = PeriodProblem {
        system: &sys,
        scheme,
        step: std::f64::consts::TAU / ppc as f64,
        steps: ppc,
    };
    let orbit = shoot(&p, &DVector::from_vec(vec![1e-3, 0.0])).unwrap();
    assert!(orbit.start.amax() < 1e-12, "the orbit is x = 0");
    spectral_radius(&multipliers(&orbit.run.monodromy).unwrap())
}

/// An independent monodromy of the Mathieu equation: the trace of the fundamental
/// matrix over 2 pi by classical RK4 on the 2x2 matrix equation, written out here,
/// with 20000 steps (error ~ 1e-15). The tongue boundary is where |trace| = 2.
fn mathieu_trace_reference(delta: f64, eps: f64) -> f64 {
    let steps = 20_000;
    let h = std::f64::consts::TAU / steps as f64;
    let f = |t: f64, y: [f64; 4]| -> [f64; 4] {
        let k = delta + eps * t.cos();
        // Columns (x, x') of the two fundamental solutions.
        [y[1], -k * y[0], y[3], -k * y[2]]
    };
    let mut y = [1.0, 0.0, 0.0, 1.0];
    for i in 0..steps {
        let t = i as f64 * h;
        let k1 = f(t, y);
        let a = |y: [f64; 4], k: [f64; 4], s: f64| [y[0] + s * k[0], y[1] + s * k[1], y[2] + s * k[2], y[3] + s * k[3]];
        let k2 = f(t + h / 2.0, a(y, k1, h / 2.0));
        let k3 = f(t + h / 2.0, a(y, k2, h / 2.0));
        let k4 = f(t + h, a(y, k3, h));
        for j in 0..4 {
            y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    y[0] + y[3]
}

/// Bisection for the boundary delta in [lo, hi] where `unstable(delta)` changes.
fn boundary(lo: f64, hi: f64, unstable: &dyn Fn(f64) -> bool) -> f64 {
    let (mut a, mut b) = (lo, hi);
    let ua = unstable(a);
    assert_ne!(ua, unstable(b), "no boundary in [{lo}, {hi}]");
    for _ in 0..40 {
        let m = 0.5 * (a + b);
        if unstable(m) == ua {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

#[test]
fn mathieu_first_tongue_from_floquet_multipliers() {
    // The first (period-doubling) tongue of x'' + (delta + eps cos t) x = 0 at eps = 0.1.
    // Classical transition curves (e.g. Nayfeh & Mook, Nonlinear Oscillations, 1979,
    // sec. 5.4): delta = 1/4 -+ eps/2 - eps^2/8 + O(eps^3) = 0.19875 and 0.29875; the
    // independent trace integration above gives the exact boundaries.
    let eps = 0.1;
    let ours = |d: f64| mathieu_radius(d, eps, 400, Scheme::Rk4) > 1.0 + 1e-12;
    let reference = |d: f64| mathieu_trace_reference(d, eps).abs() > 2.0;
    for (lo, hi, classical) in [(0.15, 0.25, 0.19875), (0.25, 0.35, 0.29875)] {
        let b_ours = boundary(lo, hi, &ours);
        let b_ref = boundary(lo, hi, &reference);
        assert!((b_ours - b_ref).abs() < 1e-6, "{b_ours} vs {b_ref}");
        assert!((b_ref - classical).abs() < 2e-4, "{b_ref} vs {classical}");
    }
    // Inside the tongue the largest multiplier is real and negative (period doubling).
    let sys = mathieu(0.25, eps);
    let p = PeriodProblem {
        system: &sys,
        scheme: Scheme::Rk4,
        step: std::f64::consts::TAU / 400.0,
        steps: 400,
    };
    let o = shoot(&p, &DVector::from_vec(vec![0.0, 0.0])).unwrap();
    let mu = multipliers(&o.run.monodromy).unwrap();
    assert!(mu[0].re < -1.0 && mu[0].im.abs() < 1e-9, "{mu:?}");
    // Newmark's (average acceleration) tongue lies within its phase error of RK4's.
    let nm = |d: f64| mathieu_radius(d, eps, 400, Scheme::Newmark) > 1.0 + 1e-12;
    assert!((boundary(0.25, 0.35, &nm) - 0.29875).abs() < 2e-3);
}

/// The paper-004 oscillator of `tests/sweep_models/sdof_backlash.gear` (zeta 0.05,
/// T = 0.1, a1 = 0.2) at the frequency ratio lambda, RK4 at 100 steps per period.
struct Sdof {
    scheme: Scheme,
}

impl Family for Sdof {
    fn at(&self, lambda: f64) -> Result<Setting, String> {
        let system = SdofBacklash {
            zeta: 0.05,
            load: 0.1,
            frequency_ratio: lambda,
            stiffness: Stiffness::Harmonic {
                mean: 1.0,
                amplitudes: vec![0.2],
                phases: vec![],
            },
            error: TransmissionError::None,
            inside_ratio: 0.0,
        }
        .system()
        .map_err(|e| e.to_string())?;
        Ok(Setting {
            system,
            scheme: self.scheme,
            step: std::f64::consts::TAU / lambda / 100.0,
            steps: 100,
            speed: lambda,
        })
    }
}

#[test]
fn sdof_backlash_branch_turns_through_two_folds() {
    let opts = ArcOptions {
        from: 0.5,
        to: 1.3,
        start: 0.5,
        max_points: 400,
        settle_periods: 100,
    };
    let guess = DVector::from_vec(vec![1.1, 0.0]);
    let b = continue_branch(&Sdof { scheme: Scheme::Rk4 }, &opts, &guess, 1.0, &|_| {}).unwrap();
    assert!(b.stopped.is_none(), "{:?}", b.stopped);
    let last = b.points.last().unwrap();
    assert!(last.lambda > 1.25, "reached {}", last.lambda);
    let folds: Vec<f64> = b
        .bifurcations
        .iter()
        .filter(|f| f.kind == Kind::Fold)
        .map(|f| f.point.lambda)
        .collect();
    for p in &b.points {
        eprintln!("{:.6} rms {:.6} stable {} mu {:.4}", p.lambda, p.elements[0].rms, p.stable, p.multipliers[0].norm());
    }
    for f in &b.bifurcations {
        eprintln!("{} at {:.6} mu {:?}", f.kind.name(), f.point.lambda, f.multiplier);
    }
    assert_eq!(folds.len(), 2, "{folds:?}");
}
