//! `gear`'s integrators against the code a user would otherwise write: the same runs as
//! `examples/reference/reference_timing.py` (numpy RK4 loop, scipy `solve_ivp` RK45),
//! printing the same result numbers so that the two can be compared for agreement as
//! well as for time. `cargo run --release --example reference_timing`.
//!
//! Runs (identical in both programs):
//! 1. paper 004's single-DOF backlash oscillator (eq. 4d) with the parameters of
//!    `tests/data/sdof_backlash_sweep.json` (zeta 0.05, T 0.1, k = 1 + 0.2 cos,
//!    half backlash 1), Omega = 0.9, from the static state `lambda = 1 + T`:
//!    RK4 at 200 steps per mesh period for 100 periods (one step of the reference sweep)
//!    and RK45 at rtol 1e-8, atol 1e-10 over the same span;
//! 2. the 8-DOF helical face-gear pair `gear::dynamics::synthetic::face_gear_8dof(false)`
//!    (paper 001's DOF set: one mesh with harmonic stiffness, backlash, harmonic error,
//!    mesh damping and friction switching at the pitch point; bearings; a constant and a
//!    harmonic torque), from rest: RK4 with h = 1e-5 s (100 points per 1 ms mesh period)
//!    for 1000 mesh periods, and RK45 at rtol 1e-6, atol 1e-9 over 100 mesh periods.
//!
//! 3. (Rust only) the floor: the same single-DOF RK4 written by hand in scalars (no library code;
//!    `sdof_rk4_by_hand`), which shows what the dependent chain of four RK4 stages costs
//!    on the machine.
//!
//! Each run prints its wall time (the best of several repetitions) and its CPU time (the
//! mean over them, from `/proc/thread-self/schedstat`, Linux), the number of steps or
//! right-hand-side evaluations, and the RMS of the mesh deflection over its last tenth
//! sampled at 100 points per mesh period.

use std::f64::consts::TAU;
use std::time::Instant;

use gear::dynamics::dimensionless::SdofBacklash;
use gear::dynamics::synthetic::face_gear_8dof;
use gear::dynamics::{
    DormandPrince, Rk4, Rk45Options, Rk4Options, Sampling, SecondOrderSystem, State, Stiffness,
    TransmissionError,
};
use nalgebra::DVector;

/// RMS of the deflection of mesh 0 sampled at `points` per period over the last
/// `keep` periods of `[t0, t0 + periods T]`.
struct Recorder<'a> {
    sys: &'a SecondOrderSystem,
    from: f64,
    sum: f64,
    count: usize,
}

impl Recorder<'_> {
    fn observe(&mut self, t: f64, q: &[f64], v: &[f64]) {
        if t >= self.from {
            let e = self
                .sys
                .element_eval(0, t, q, v)
                .map_or(f64::NAN, |m| m.deflection);
            self.sum += e * e;
            self.count += 1;
        }
    }
    fn rms(&self) -> f64 {
        (self.sum / self.count as f64).sqrt()
    }
}

/// CPU time of this thread (s): the first field of `/proc/thread-self/schedstat`, the
/// time on a CPU in ns (Linux; `None` elsewhere). On a loaded machine the wall time counts
/// the other processes' turns too; the CPU time does not (`time.process_time` in the
/// Python twin).
fn thread_cpu() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = s.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// The best wall time of `reps` runs of `f`, the mean CPU time per run (NaN where not
/// available) and the last run's result. The CPU time is taken over all the runs: the
/// kernel updates `schedstat` at scheduler events, so one run shorter than a time slice
/// can read zero. A run that fits in a slice is timed well by the best wall time.
fn best_of<T>(reps: usize, mut f: impl FnMut() -> T) -> (f64, f64, T) {
    let mut best = f64::INFINITY;
    let mut out = None;
    let c0 = thread_cpu();
    for _ in 0..reps {
        let t = Instant::now();
        let r = f();
        best = best.min(t.elapsed().as_secs_f64());
        out = Some(r);
    }
    let cpu = match (c0, thread_cpu()) {
        (Some(a), Some(b)) => (b - a) / reps as f64,
        _ => f64::NAN,
    };
    (best, cpu, out.expect("at least one repetition"))
}

fn run_rk4(
    sys: &SecondOrderSystem,
    start: &State,
    h: f64,
    steps: usize,
    period: f64,
) -> (f64, f64) {
    let t_end = start.t + h * steps as f64;
    let mut rec = Recorder {
        sys,
        from: t_end - 0.1 * (t_end - start.t) - 1e-12 * t_end,
        sum: 0.0,
        count: 0,
    };
    let mut rk = Rk4::new(sys, h, Rk4Options::default()).expect("stable step");
    let mut s = start.clone();
    let sampling = Sampling::Uniform {
        start: start.t,
        interval: period / 100.0,
    };
    rk.run(
        &mut s,
        t_end,
        &sampling,
        &mut |t: f64, q: &[f64], v: &[f64]| rec.observe(t, q, v),
    )
    .expect("rk4 run");
    (rec.rms(), s.q[0])
}

/// The floor of this arithmetic on the machine: paper 004's RK4 written by hand in
/// scalars, line for line the Python float RK4 of the twin (`sdof_rk4`), with the
/// stiffness's `cos` advanced by a rotation of half a step (re-seeded every 32 steps, as
/// `gear`'s rotors are) and the RMS of `lambda` over the last tenth at 100 points per
/// period. No library code, no observer, no divergence check: what is left is the
/// dependent chain of the four stages.
fn sdof_rk4_by_hand(h: f64, steps: usize, period: f64) -> f64 {
    let (zeta, load, a1, omega) = (0.05, 0.1, 0.2, 0.9);
    let rhs = |c: f64, lam: f64, dlam: f64| {
        let k = 1.0 + a1 * c;
        let f = if lam > 1.0 {
            k * (lam - 1.0)
        } else if lam < -1.0 {
            k * (lam + 1.0)
        } else {
            0.0
        };
        load - f - 2.0 * zeta * dlam
    };
    let (sh, ch) = (omega * 0.5 * h).sin_cos();
    let (mut lam, mut dlam) = (1.0 + load, 0.0);
    let t_end = h * steps as f64;
    let start = t_end - 0.1 * t_end - 1e-12 * t_end;
    let every = (period / 100.0 / h).round() as usize;
    let (mut acc, mut cnt) = (0.0, 0usize);
    let (mut s, mut c) = (0.0f64, 1.0f64);
    for i in 0..steps {
        if i % 32 == 0 {
            (s, c) = (omega * (i as f64 * h)).sin_cos();
        }
        let c1 = c;
        (s, c) = (s * ch + c * sh, c * ch - s * sh);
        let c2 = c;
        (s, c) = (s * ch + c * sh, c * ch - s * sh);
        let c4 = c;
        let (k1q, k1v) = (dlam, rhs(c1, lam, dlam));
        let (k2q, k2v) = (
            dlam + 0.5 * h * k1v,
            rhs(c2, lam + 0.5 * h * k1q, dlam + 0.5 * h * k1v),
        );
        let (k3q, k3v) = (
            dlam + 0.5 * h * k2v,
            rhs(c2, lam + 0.5 * h * k2q, dlam + 0.5 * h * k2v),
        );
        let (k4q, k4v) = (dlam + h * k3v, rhs(c4, lam + h * k3q, dlam + h * k3v));
        lam += h / 6.0 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q);
        dlam += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        let t = (i + 1) as f64 * h;
        if (i + 1) % every == 0 && t >= start {
            acc += lam * lam;
            cnt += 1;
        }
    }
    (acc / cnt as f64).sqrt()
}

fn run_rk45(
    sys: &SecondOrderSystem,
    start: &State,
    span: f64,
    period: f64,
    rtol: f64,
    atol: f64,
) -> (f64, u64) {
    let t_end = start.t + span;
    let mut rec = Recorder {
        sys,
        from: t_end - 0.1 * span - 1e-12 * t_end,
        sum: 0.0,
        count: 0,
    };
    let mut dp = DormandPrince::new(
        sys,
        Rk45Options {
            rtol,
            atol,
            ..Default::default()
        },
    )
    .expect("rk45 setup");
    let mut s = start.clone();
    let sampling = Sampling::Uniform {
        start: start.t,
        interval: period / 100.0,
    };
    let e0 = dp.evaluations();
    dp.run(
        &mut s,
        t_end,
        &sampling,
        &mut |t: f64, q: &[f64], v: &[f64]| rec.observe(t, q, v),
    )
    .expect("rk45 run");
    (rec.rms(), dp.evaluations() - e0)
}

fn main() {
    // 1. Single-DOF backlash oscillator, Omega = 0.9.
    let omega = 0.9;
    let sdof = SdofBacklash {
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
    };
    let sys = sdof.system().expect("sdof system");
    let (q0, v0) = sdof.static_state();
    let start = State::new(0.0, q0, v0);
    let period = TAU / omega;
    let (t, c, (rms, _)) = best_of(20, || run_rk4(&sys, &start, period / 200.0, 20_000, period));
    println!(
        "sdof rk4    : 20000 steps in {:.3} ms ({:.1} ns/step), CPU mean {:.3} ms ({:.1} ns/step), rms lambda {:.9}",
        t * 1e3,
        t / 20_000.0 * 1e9,
        c * 1e3,
        c / 20_000.0 * 1e9,
        rms
    );
    let (t, c, rms) = best_of(20, || sdof_rk4_by_hand(period / 200.0, 20_000, period));
    println!(
        "sdof by hand: 20000 steps in {:.3} ms ({:.1} ns/step), CPU mean {:.3} ms ({:.1} ns/step), rms lambda {:.9}",
        t * 1e3,
        t / 20_000.0 * 1e9,
        c * 1e3,
        c / 20_000.0 * 1e9,
        rms
    );
    let (t, c, (rms, evals)) = best_of(20, || {
        run_rk45(&sys, &start, 100.0 * period, period, 1e-8, 1e-10)
    });
    println!(
        "sdof rk45   : {evals} evaluations in {:.3} ms, CPU mean {:.3} ms, rms lambda {:.9}",
        t * 1e3,
        c * 1e3,
        rms
    );

    // 2. The 8-DOF face-gear pair.
    let sys = face_gear_8dof(false);
    let period = 1e-3;
    let start = State::new(0.0, DVector::zeros(8), DVector::zeros(8));
    let (t, c, (rms, q)) = best_of(5, || run_rk4(&sys, &start, 1e-5, 100_000, period));
    println!(
        "8dof rk4    : 100000 steps in {:.3} ms ({:.1} ns/step), CPU mean {:.3} ms ({:.1} ns/step), rms dte {:.9e} m, x_p {:.9e} m",
        t * 1e3,
        t / 100_000.0 * 1e9,
        c * 1e3,
        c / 100_000.0 * 1e9,
        rms,
        q
    );
    let (t, c, (rms, evals)) = best_of(5, || {
        run_rk45(&sys, &start, 100.0 * period, period, 1e-6, 1e-9)
    });
    println!(
        "8dof rk45   : {evals} evaluations in {:.3} ms, CPU mean {:.3} ms, rms dte {:.9e} m",
        t * 1e3,
        c * 1e3,
        rms
    );
}
