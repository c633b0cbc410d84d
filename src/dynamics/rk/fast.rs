//! RK4's step specialised at set-up for small systems (issue 16, `docs/performance.md`,
//! "Small systems near the machine's limit").
//!
//! For `n <= 8` degrees of freedom (and no load given as a function) [`Rk4`] takes a
//! fused step: the state, the four stages and the accelerations live in arrays whose
//! length is a compile-time constant (`step_small::<N>`, one copy per `N`), the product
//! with `[M^-1 K | M^-1 C]` is unrolled, and nothing is looked up per stage but the
//! time slot of the stage. The arithmetic is that of the general step, operation for
//! operation (same sums in the same order), so with the excitations evaluated directly
//! the two agree bit for bit (tested).
//!
//! What differs is where `sin_cos` of the mesh angles (and of harmonic loads) comes
//! from: a [`Rotor`] per element advances `(sin theta, cos theta)` by the rotation of
//! half a step, `e^{i w h/2}`, from the start of a step to its middle and its end, and is
//! re-seeded by a direct `sin_cos` every [`RESEED_STEPS`] steps and whenever a step does
//! not start where the last one ended. The series then take their harmonics from it
//! ([`MeshLaw::excitation_phasor`], the angle-addition recurrence of `Harmonics`). The
//! round-off of a rotation is a few ulp, so between seeds the phasor drifts by at most
//! some `1e-14`; the direct `theta.cos()` carries the rounding of `theta = w t + phase`
//! itself (about `1e-13` rad at `theta ~ 600`), so the two are equally accurate.

use super::super::system::{
    check_divergence, emit_between, emit_initial, flushed, whole_steps, Clock, LoadTerm, Observer,
    RunStats, Sampling, State, StepEnds,
};
use super::super::{invalid, Result};
use super::resolved::Scalar;
use super::{Rhs, Rk4};

/// Steps between direct evaluations of a rotor's `sin_cos`.
pub(super) const RESEED_STEPS: u32 = 32;

/// Largest system the fused step is compiled for.
pub(super) const MAX_DOF: usize = 8;

/// `(sin theta, cos theta)` of `theta = w t + phase` on the grid of the step, advanced by
/// rotation.
#[derive(Debug, Clone, Copy)]
pub(super) struct Rotor {
    w: f64,
    phase: f64,
    /// The step the rotation below is for.
    h: f64,
    /// `sin_cos(w h / 2)`.
    half: (f64, f64),
    /// The time of `(s, c)`.
    t: f64,
    s: f64,
    c: f64,
    /// Steps left before the next direct evaluation.
    pub(super) left: u32,
}

impl Rotor {
    fn new(w: f64, phase: f64) -> Self {
        Self {
            w,
            phase,
            h: f64::NAN,
            half: (0.0, 1.0),
            t: f64::NAN,
            s: 0.0,
            c: 1.0,
            left: 0,
        }
    }

    /// At the start of a step of (nominal) size `h` from `t`: seeded directly unless the
    /// rotor stands at `t` with seeds left.
    #[inline]
    pub(super) fn start(&mut self, t: f64, h: f64) {
        if t != self.t || h != self.h || self.left == 0 {
            if h != self.h {
                self.h = h;
                self.half = (self.w * (0.5 * h)).sin_cos();
            }
            (self.s, self.c) = (self.w * t + self.phase).sin_cos();
            self.t = t;
            self.left = RESEED_STEPS;
        }
    }

    /// Half a step on, to `t`.
    #[inline(always)]
    pub(super) fn half_step(&mut self, t: f64) {
        let (sh, ch) = self.half;
        let (s, c) = (self.s, self.c);
        self.s = s * ch + c * sh;
        self.c = c * ch - s * sh;
        self.t = t;
    }

    #[inline(always)]
    pub(super) fn base(&self) -> (f64, f64) {
        (self.s, self.c)
    }
}

/// The rotors of a fused RK4: one per element whose law calls a trigonometric function
/// and one per harmonic load term (`None`: evaluated directly, no trigonometry or
/// rotation switched off); and the laws resolved at set-up (`rk/resolved.rs`; `None`: the
/// element's general law).
pub(super) struct Fast {
    pub(super) elems: Vec<Option<Rotor>>,
    pub(super) loads: Vec<Option<Rotor>>,
    laws: Vec<Option<Scalar>>,
    /// Every law resolved (the flat kernel's, `rk/flat.rs`); `None` when some is not.
    /// Taken out for a run and given back.
    all: Option<Vec<Scalar>>,
}

impl Fast {
    /// The fused step's data for `rhs`: rotors when `rotate`, the laws resolved when
    /// `resolve` (which needs `rotate`: a resolved series takes its phasor from a rotor).
    pub(super) fn new(rhs: &Rhs<'_>, terms: &[LoadTerm], rotate: bool, resolve: bool) -> Self {
        let laws = rhs
            .elems
            .iter()
            .zip(&rhs.minv_h)
            .map(|(e, mh)| {
                (rotate && resolve)
                    .then(|| Scalar::of(e, rhs.n, mh))
                    .flatten()
            })
            .collect::<Vec<_>>();
        let all = laws.iter().cloned().collect::<Option<Vec<_>>>();
        Self {
            all,
            laws,
            elems: rhs
                .elems
                .iter()
                .map(|e| {
                    let l = e.law;
                    (rotate && l.is_trigonometric()).then(|| Rotor::new(l.mesh_frequency, l.phase))
                })
                .collect(),
            loads: terms
                .iter()
                .map(|t| {
                    (rotate && !(t.frequency == 0.0 && t.phase == 0.0))
                        .then(|| Rotor::new(t.frequency, t.phase))
                })
                .collect(),
        }
    }

    /// How many laws the flat kernel would carry, when every law is resolved.
    pub(super) fn all_resolved(&self) -> Option<usize> {
        self.all.as_ref().map(Vec::len)
    }

    /// The resolved laws, taken out for a flat run (empty when not all resolved).
    pub(super) fn take_resolved(&mut self) -> Vec<Scalar> {
        self.all.take().unwrap_or_default()
    }

    /// Gives the laws of [`Fast::take_resolved`] back.
    pub(super) fn give_back(&mut self, laws: Vec<Scalar>) {
        self.all = Some(laws);
    }

    #[inline(always)]
    pub(super) fn each(&mut self, mut f: impl FnMut(&mut Rotor)) {
        for r in self.elems.iter_mut().chain(self.loads.iter_mut()).flatten() {
            f(r);
        }
    }
}

impl Rhs<'_> {
    /// The slot already holding time `t`.
    #[inline(always)]
    fn find(&self, t: f64) -> Option<usize> {
        self.slots.iter().position(|s| s.t == t)
    }

    /// Fills the next slot with the time-dependent data at `t`, from the rotors (which
    /// stand at `t`) where there are some.
    #[inline]
    pub(super) fn fill(&mut self, t: f64, fast: &Fast) -> usize {
        let i = self.next_slot;
        self.next_slot ^= 1;
        let s = &mut self.slots[i];
        s.t = t;
        for (k, ((e, r), l)) in self
            .elems
            .iter()
            .zip(&fast.elems)
            .zip(&fast.laws)
            .enumerate()
        {
            if let Some(l) = l {
                // No friction on a resolved law: its factors stay (0, 0).
                s.exc[k] = l.excitation(e.law, t, r.map_or((0.0, 1.0), |r| r.base()));
                continue;
            }
            let x = match r {
                Some(r) => e.law.excitation_phasor(t, r.base()),
                None => e.law.excitation(t),
            };
            s.fr[k] = e.friction.map_or((0.0, 0.0), |f| f.factors(x.theta));
            s.exc[k] = x;
        }
        for ((v, term), r) in s.loads.iter_mut().zip(self.terms).zip(&fast.loads) {
            *v = match r {
                Some(r) => term.amplitude * r.base().1,
                None => term.value(t),
            };
        }
        i
    }

    /// The acceleration at `(q, v)` with the time slot `si` and the resolved `laws`:
    /// [`Rhs::eval`]'s arithmetic in arrays of `N` (no custom load).
    #[inline(always)]
    fn accel<const N: usize>(
        &self,
        laws: &[Option<Scalar>],
        si: usize,
        q: &[f64; N],
        v: &[f64; N],
    ) -> [f64; N] {
        let slot = &self.slots[si];
        let mut a = [0.0f64; N];
        let (kq, kv) = self.ab.split_at(N * N);
        for (col, &x) in kq.chunks_exact(N).zip(q.iter()) {
            if let Ok(col) = <&[f64; N]>::try_from(col) {
                for i in 0..N {
                    a[i] -= col[i] * x;
                }
            }
        }
        for (col, &x) in kv.chunks_exact(N).zip(v.iter()) {
            if let Ok(col) = <&[f64; N]>::try_from(col) {
                for i in 0..N {
                    a[i] -= col[i] * x;
                }
            }
        }
        self.add_loads(slot, &mut a);
        for (i, l) in laws.iter().enumerate() {
            match l {
                Some(l) => l.add_force::<N>(&slot.exc[i], q, v, &mut a),
                None => self.add_element_force(i, slot, q, v, &mut a),
            }
        }
        a
    }
}

impl Rk4<'_> {
    /// How many mesh and clearance laws the fused step resolved at set-up
    /// (`rk/resolved.rs`; 0 for the general step): the others take the general law.
    pub fn resolved_laws(&self) -> usize {
        self.fast
            .as_ref()
            .map_or(0, |f| f.laws.iter().flatten().count())
    }

    /// The fused step from `t` to `t1` for `N = n` degrees of freedom; false when the
    /// system has no fused step (then the general one runs).
    #[inline]
    pub(super) fn step_fused(&mut self, t: f64, t1: f64) -> bool {
        match self.rhs.n {
            1 => self.step_small::<1>(t, t1),
            2 => self.step_small::<2>(t, t1),
            3 => self.step_small::<3>(t, t1),
            4 => self.step_small::<4>(t, t1),
            5 => self.step_small::<5>(t, t1),
            6 => self.step_small::<6>(t, t1),
            7 => self.step_small::<7>(t, t1),
            8 => self.step_small::<8>(t, t1),
            _ => false,
        }
    }

    /// [`Rk4::step_y`] in arrays of `N`: the state copied from and back to `y` around
    /// [`stages`].
    #[inline(always)]
    fn step_small<const N: usize>(&mut self, t: f64, t1: f64) -> bool {
        let nominal = self.h;
        let (Some(fast), rhs) = (self.fast.as_mut(), &mut self.rhs) else {
            return false;
        };
        let (mut q, mut v) = ([0.0f64; N], [0.0f64; N]);
        let (yq, yv) = self.y.split_at_mut(N);
        q.copy_from_slice(yq);
        v.copy_from_slice(&yv[..N]);
        stages::<N>(fast, rhs, nominal, t, t1, &mut q, &mut v);
        yq.copy_from_slice(&q);
        yv[..N].copy_from_slice(&v);
        true
    }

    /// [`Rk4::run`] on the fused step for `n <= MAX_DOF`, the state kept in arrays of
    /// `N` from step to step (no copies into `y` and `prev`, the sample clock asked only
    /// when a sample is due); `None` when the system has no fused step. The same steps,
    /// divergence checks and samples as the general loop, bit for bit.
    pub(super) fn run_fused<O: Observer + ?Sized>(
        &mut self,
        state: &mut State,
        t_end: f64,
        sampling: &Sampling,
        obs: &mut O,
    ) -> Option<Result<RunStats>> {
        self.fast.as_ref()?;
        match self.rhs.n {
            1 => Some(self.run_n::<1, O>(state, t_end, sampling, obs)),
            2 => Some(self.run_n::<2, O>(state, t_end, sampling, obs)),
            3 => Some(self.run_n::<3, O>(state, t_end, sampling, obs)),
            4 => Some(self.run_n::<4, O>(state, t_end, sampling, obs)),
            5 => Some(self.run_n::<5, O>(state, t_end, sampling, obs)),
            6 => Some(self.run_n::<6, O>(state, t_end, sampling, obs)),
            7 => Some(self.run_n::<7, O>(state, t_end, sampling, obs)),
            8 => Some(self.run_n::<8, O>(state, t_end, sampling, obs)),
            _ => None,
        }
    }

    /// The flat kernel (`rk/flat.rs`) where the system fits it, else the fused loop.
    fn run_n<const N: usize, O: Observer + ?Sized>(
        &mut self,
        state: &mut State,
        t_end: f64,
        sampling: &Sampling,
        obs: &mut O,
    ) -> Result<RunStats> {
        if self.is_flat() {
            return self.run_flat::<N, O>(state, t_end, sampling, obs);
        }
        self.run_small::<N, O>(state, t_end, sampling, obs)
    }

    fn run_small<const N: usize, O: Observer + ?Sized>(
        &mut self,
        state: &mut State,
        t_end: f64,
        sampling: &Sampling,
        obs: &mut O,
    ) -> Result<RunStats> {
        let e0 = self.rhs.evaluations;
        let (t0, nominal, limit) = (state.t, self.h, self.limit);
        let ArrayStart {
            steps,
            mut clock,
            mut stats,
            mut q,
            mut v,
            every,
        } = ArrayStart::<N>::new(state, t_end, nominal, sampling, &self.rhs, limit, obs)?;
        // The next sample time (`None`: none left): `emit_between` does nothing before it.
        let mut next = clock.peek();
        let (Some(fast), rhs) = (self.fast.as_mut(), &mut self.rhs) else {
            return Err(invalid("RK4", "the fused step is not set up"));
        };
        let mut t = t0;
        for k in 0..steps {
            let (q0, v0) = (q, v);
            let t1 = t0 + (k + 1) as f64 * nominal;
            stages::<N>(fast, rhs, nominal, t, t1, &mut q, &mut v);
            stats.steps += 1;
            if let Err(e) = check_divergence(&rhs.elems, t1, &q, &v, limit) {
                state.t = t1;
                return Err(e);
            }
            if every || next.is_some_and(|ts| ts <= t1 || clock.same(ts, t1)) {
                let ends = StepEnds {
                    t0: t,
                    t1,
                    q0: &q0,
                    v0: &v0,
                    q1: &q,
                    v1: &v,
                };
                let buffer = (&mut self.bq[..], &mut self.bv[..]);
                emit_between(&mut clock, &ends, buffer, obs, &mut stats);
                next = clock.peek();
            }
            t = t1;
        }
        state.t = t;
        state.q.as_mut_slice().copy_from_slice(&q);
        state.v.as_mut_slice().copy_from_slice(&v);
        self.y[..N].copy_from_slice(&q);
        self.y[N..].copy_from_slice(&v);
        stats.rhs_evaluations = self.rhs.evaluations - e0;
        Ok(stats)
    }
}

/// The start of a run on arrays of `N`, the same for the fused loop and the flat kernel
/// (`rk/flat.rs`): the state copied in and checked, the initial sample handed out.
pub(super) struct ArrayStart<'s, const N: usize> {
    /// Whole steps to `t_end`.
    pub(super) steps: u64,
    pub(super) clock: Clock<'s>,
    pub(super) stats: RunStats,
    pub(super) q: [f64; N],
    pub(super) v: [f64; N],
    /// Whether every step's end is a sample.
    pub(super) every: bool,
}

impl<'s, const N: usize> ArrayStart<'s, N> {
    pub(super) fn new<O: Observer + ?Sized>(
        state: &State,
        t_end: f64,
        h: f64,
        sampling: &'s Sampling,
        rhs: &Rhs<'_>,
        limit: f64,
        obs: &mut O,
    ) -> Result<Self> {
        state.check_dimension(N)?;
        let t0 = state.t;
        let steps = whole_steps(t0, t_end, h)?;
        let mut clock = Clock::new(sampling, t0, t_end)?;
        let mut stats = RunStats::default();
        let (mut q, mut v) = ([0.0f64; N], [0.0f64; N]);
        q.copy_from_slice(state.q.as_slice());
        v.copy_from_slice(state.v.as_slice());
        check_divergence(&rhs.elems, t0, &q, &v, limit)?;
        emit_initial(&mut clock, t0, &q, &v, obs, &mut stats);
        let every = clock.every_step();
        Ok(ArrayStart {
            steps,
            clock,
            stats,
            q,
            v,
            every,
        })
    }
}

/// The four RK4 stages from `(t, q, v)` to `t1` in arrays of `N`, [`Rk4::step_y`]'s
/// stages, sums and order; `nominal` is the run's step (the rotors' rotation).
#[inline(always)]
fn stages<const N: usize>(
    fast: &mut Fast,
    rhs: &mut Rhs<'_>,
    nominal: f64,
    t: f64,
    t1: f64,
    q: &mut [f64; N],
    v: &mut [f64; N],
) {
    let h = t1 - t;
    let th = t + 0.5 * h;
    let half = 0.5 * h;
    fast.each(|r| r.start(t, nominal));
    let s1 = match rhs.find(t) {
        Some(i) => i,
        None => rhs.fill(t, fast),
    };
    let a1 = rhs.accel::<N>(&fast.laws, s1, q, v);
    let (mut q2, mut v2) = ([0.0f64; N], [0.0f64; N]);
    for i in 0..N {
        q2[i] = q[i] + half * v[i];
        v2[i] = v[i] + half * a1[i];
    }
    fast.each(|r| r.half_step(th));
    let s2 = rhs.fill(th, fast);
    let a2 = rhs.accel::<N>(&fast.laws, s2, &q2, &v2);
    let (mut q3, mut v3) = ([0.0f64; N], [0.0f64; N]);
    for i in 0..N {
        q3[i] = q[i] + half * v2[i];
        v3[i] = v[i] + half * a2[i];
    }
    let a3 = rhs.accel::<N>(&fast.laws, s2, &q3, &v3);
    let (mut q4, mut v4) = ([0.0f64; N], [0.0f64; N]);
    for i in 0..N {
        q4[i] = q[i] + h * v3[i];
        v4[i] = v[i] + h * a3[i];
    }
    fast.each(|r| {
        r.half_step(t1);
        r.left -= 1;
    });
    let s4 = rhs.fill(t1, fast);
    let a4 = rhs.accel::<N>(&fast.laws, s4, &q4, &v4);
    rhs.evaluations += 4;
    let h6 = h / 6.0;
    for i in 0..N {
        q[i] = flushed(q[i] + h6 * (v[i] + 2.0 * (v2[i] + v3[i]) + v4[i]));
        v[i] = flushed(v[i] + h6 * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]));
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::TAU;

    use nalgebra::{DMatrix, DVector};

    use super::super::super::dimensionless::SdofBacklash;
    use super::super::super::mesh_law::{
        Excitation, MeshLaw, PeriodicTable, Stiffness, TiltStiffness, TransmissionError,
    };
    use super::super::super::synthetic::face_gear_8dof;
    use super::super::super::system::{
        Coupling, Mesh, Observer, Sampling, SecondOrderSystem, State,
    };
    use super::super::{Rk4, Rk4Kernel, Rk4Options};
    use super::Rotor;

    /// Paper 004's oscillator (eq. 4d) at `Omega` with the reference sweep's parameters
    /// (`tests/data/sdof_backlash_sweep.json`) and a stiffness and error of one's choice.
    fn sdof(omega: f64, stiffness: Stiffness, error: TransmissionError) -> SdofBacklash {
        SdofBacklash {
            zeta: 0.05,
            load: 0.1,
            frequency_ratio: omega,
            stiffness,
            error,
            inside_ratio: 0.0,
        }
    }

    /// A two-DOF system with paper 003's tilt part, a harmonic load and a table stiffness.
    fn tilt_system() -> SecondOrderSystem {
        let mut sys = SecondOrderSystem::new(
            DMatrix::identity(2, 2),
            DMatrix::from_diagonal(&DVector::from_row_slice(&[0.6, 0.5])),
            DMatrix::zeros(2, 2),
        )
        .unwrap();
        let table = |v: &[f64]| Stiffness::Table(PeriodicTable::uniform(v).unwrap());
        let law = MeshLaw::new(2.0, table(&[3.0, 3.5, 2.5, 3.2]))
            .with_tilt(TiltStiffness {
                cross: Stiffness::Harmonic {
                    mean: 1.0,
                    amplitudes: vec![0.3, 0.1],
                    phases: vec![0.4],
                },
                tilt: table(&[2.0, 1.5, 2.2, 1.8]),
                back_scale: 1.0,
            })
            .with_error(TransmissionError::Harmonic {
                amplitudes: vec![0.05, 0.02],
                phases: vec![0.0, 1.1],
            })
            .with_backlash(0.2, 0.0);
        sys.add_mesh(Mesh::new("m", Coupling::unit(0, 1.0), law).with_tilt(Coupling::unit(1, 1.0)))
            .unwrap();
        sys.load.add_harmonic(Coupling::unit(0, 1.0), 1.5, 1.3, 0.0);
        sys
    }

    /// The end state and the samples of `steps` steps of `h` with `kernel`.
    fn run(
        sys: &SecondOrderSystem,
        start: &State,
        h: f64,
        steps: usize,
        kernel: Rk4Kernel,
    ) -> (State, Vec<f64>) {
        let mut rk = Rk4::with_kernel(sys, h, Rk4Options::default(), kernel).unwrap();
        assert_eq!(rk.is_fused(), kernel != Rk4Kernel::General);
        let mut s = start.clone();
        let mut samples = Vec::new();
        let sampling = Sampling::Uniform {
            start: start.t,
            interval: 2.0 * h,
        };
        let t_end = start.t + h * steps as f64;
        rk.run(
            &mut s,
            t_end,
            &sampling,
            &mut |_: f64, q: &[f64], v: &[f64]| {
                samples.push(q[0]);
                samples.push(v[0]);
            },
        )
        .unwrap();
        // And a few single steps (the API continuation uses).
        for _ in 0..10 {
            rk.step(&mut s).unwrap();
        }
        (s, samples)
    }

    fn systems() -> Vec<(&'static str, SecondOrderSystem, State, f64)> {
        let omega = 0.9;
        let fourier = Stiffness::Fourier {
            k0: 1.0,
            a: vec![0.2, 0.05],
            b: vec![0.0, 0.03],
        };
        let hte = TransmissionError::Fourier {
            e0: 0.0,
            a: vec![0.1, 0.02],
            b: vec![0.05],
        };
        let mut out = Vec::new();
        for (name, k, e) in [
            (
                "sdof harmonic",
                Stiffness::Harmonic {
                    mean: 1.0,
                    amplitudes: vec![0.2],
                    phases: vec![],
                },
                TransmissionError::None,
            ),
            ("sdof fourier + fourier error", fourier, hte),
            (
                "sdof iso + harmonic error",
                Stiffness::Iso6336 {
                    mean: 1.0,
                    fluctuation: 0.15,
                },
                TransmissionError::Harmonic {
                    amplitudes: vec![0.1, 0.03],
                    phases: vec![],
                },
            ),
            (
                "sdof harmonic with phases + parabolic error",
                Stiffness::Harmonic {
                    mean: 1.0,
                    amplitudes: vec![0.2, 0.05],
                    phases: vec![0.0, 0.7],
                },
                TransmissionError::Parabolic { amplitude: 0.2 },
            ),
        ] {
            let o = sdof(omega, k, e);
            let (q, v) = o.static_state();
            out.push((
                name,
                o.system().unwrap(),
                State::new(0.0, q, v),
                TAU / omega / 200.0,
            ));
        }
        for (name, c) in [("face gear", false), ("face gear + clearances", true)] {
            out.push((name, face_gear_8dof(c), State::rest(8), 1e-5));
        }
        out.push(("tilt", tilt_system(), State::rest(2), 0.01));
        out
    }

    /// The fused step with direct excitations is the general step bit for bit: same
    /// samples, same end state, on every kind of law the fused step handles (1 DOF with
    /// a harmonic or Fourier law, 8 DOF with friction, clearances and a harmonic load,
    /// a tilt part with a table stiffness).
    #[test]
    fn fused_step_is_the_general_step_bit_for_bit() {
        for (name, sys, start, h) in systems() {
            let (a, sa) = run(&sys, &start, h, 20_000, Rk4Kernel::General);
            let (b, sb) = run(&sys, &start, h, 20_000, Rk4Kernel::FusedDirect);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&sa), bits(&sb), "{name}: samples");
            assert_eq!(bits(a.q.as_slice()), bits(b.q.as_slice()), "{name}: q");
            assert_eq!(bits(a.v.as_slice()), bits(b.v.as_slice()), "{name}: v");
            assert_eq!(a.t.to_bits(), b.t.to_bits(), "{name}: t");
        }
    }

    /// The laws the fused step resolves at set-up (`rk/resolved.rs`) are the general laws
    /// bit for bit: the same samples and end state with and without them, on every
    /// system above. The count checks that they were resolved where their form allows
    /// (the face-gear mesh has friction, the tilt law a tilt part, the harmonic law with
    /// phases is left to the general law; the six clearances resolve).
    #[test]
    fn resolved_laws_are_the_general_laws_bit_for_bit() {
        let expected = [1, 1, 1, 0, 0, 6, 0];
        // Where every law resolves, `run` takes the flat kernel (`rk/flat.rs`).
        let flat = [true, true, true, false, false, false, false];
        for (((name, sys, start, h), count), flat) in systems().into_iter().zip(expected).zip(flat)
        {
            let rk = Rk4::new(&sys, h, Rk4Options::default()).unwrap();
            assert_eq!(rk.resolved_laws(), count, "{name}");
            assert_eq!(rk.is_flat(), flat, "{name}");
            let (a, sa) = run(&sys, &start, h, 20_000, Rk4Kernel::FusedGeneralLaws);
            let (b, sb) = run(&sys, &start, h, 20_000, Rk4Kernel::Fused);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&sa), bits(&sb), "{name}: samples");
            assert_eq!(bits(a.q.as_slice()), bits(b.q.as_slice()), "{name}: q");
            assert_eq!(bits(a.v.as_slice()), bits(b.v.as_slice()), "{name}: v");
        }
    }

    /// The flat kernel hands a sample that falls on a step's end the excitations it used
    /// there (`Observer::observe_excited`): the numbers of the rotors, within round-off of
    /// the law evaluated directly at that time, and so the recorded force and deflection
    /// too. A sample between step ends takes `observe`.
    #[test]
    fn samples_on_step_ends_get_the_step_excitations() {
        struct Obs<'s> {
            sys: &'s SecondOrderSystem,
            excited: usize,
            plain: usize,
            worst: f64,
        }
        impl Observer for Obs<'_> {
            fn observe(&mut self, _: f64, _: &[f64], _: &[f64]) {
                self.plain += 1;
            }
            fn observe_excited(&mut self, t: f64, q: &[f64], v: &[f64], x: &[Excitation]) {
                self.excited += 1;
                let direct = self.sys.meshes[0].law.excitation(t);
                let given = self.sys.element_eval_with(0, &x[0], q, v).unwrap();
                let evaluated = self.sys.element_eval(0, t, q, v).unwrap();
                for (a, b) in [
                    (x[0].k_drive, direct.k_drive),
                    (x[0].error, direct.error),
                    (x[0].error_rate, direct.error_rate),
                    (given.force, evaluated.force),
                    (given.deflection, evaluated.deflection),
                ] {
                    self.worst = self.worst.max((a - b).abs() / (1.0 + b.abs()));
                }
            }
        }
        let (name, sys, start, h) = systems().swap_remove(1);
        let mut rk = Rk4::new(&sys, h, Rk4Options::default()).unwrap();
        assert!(rk.is_flat(), "{name}");
        let mut obs = Obs {
            sys: &sys,
            excited: 0,
            plain: 0,
            worst: 0.0,
        };
        let mut s = start.clone();
        // Samples on every other step end and a third of a step after each.
        let times: Vec<f64> = (0..5000)
            .flat_map(|k| {
                let t = 2.0 * k as f64 * h;
                [t, t + h / 3.0]
            })
            .collect();
        rk.run(&mut s, 10_000.0 * h, &Sampling::Times(times), &mut obs)
            .unwrap();
        assert!(obs.excited >= 4000, "{} samples on step ends", obs.excited);
        assert_eq!(obs.plain + obs.excited, 10_000);
        assert!(obs.worst < 1e-13, "{name}: {:e}", obs.worst);
    }

    /// With the phases advanced by rotation the runs differ from the direct ones by
    /// round-off only: after 20 000 steps, 1e-12 of the state's scale on the single-DOF
    /// oscillator (damped, periodic at Omega = 0.9), 1e-10 on the 8-DOF pair starting from
    /// rest (its friction switching and contact changes amplify round-off: measured
    /// 2.1e-12) and the tilt system.
    #[test]
    fn rotated_phases_agree_with_direct_evaluation_to_round_off() {
        for (name, sys, start, h) in systems() {
            let tolerance = if name.starts_with("sdof") {
                1e-12
            } else {
                1e-10
            };
            let (a, sa) = run(&sys, &start, h, 20_000, Rk4Kernel::General);
            let (b, sb) = run(&sys, &start, h, 20_000, Rk4Kernel::Fused);
            let scale = sa.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let worst = sa
                .iter()
                .zip(&sb)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0f64, f64::max);
            assert!(worst <= tolerance * scale, "{name}: {worst:e} of {scale:e}");
            let end = (&a.q - &b.q).amax().max((&a.v - &b.v).amax());
            assert!(end <= tolerance * scale, "{name}: end state {end:e}");
        }
    }

    /// Paper 004's oscillator at Omega = 0.9 from the static state, RK4 at 200 steps per
    /// period for 100 periods: the RMS of lambda over the last tenth at 100 points per
    /// period is 1.078926080, the value the same RK4 written in Python floats gives
    /// (`examples/reference/reference_timing.py`, docs/performance.md).
    #[test]
    fn sdof_rms_is_the_python_reference_value() {
        let o = sdof(
            0.9,
            Stiffness::Fourier {
                k0: 1.0,
                a: vec![0.2],
                b: vec![0.0],
            },
            TransmissionError::None,
        );
        let sys = o.system().unwrap();
        let (q, v) = o.static_state();
        let period = TAU / 0.9;
        let h = period / 200.0;
        let mut rk = Rk4::new(&sys, h, Rk4Options::default()).unwrap();
        assert!(rk.is_fused());
        let mut s = State::new(0.0, q, v);
        let t_end = 20_000.0 * h;
        let from = t_end - 0.1 * t_end - 1e-12 * t_end;
        let (mut sum, mut count) = (0.0, 0usize);
        let sampling = Sampling::Uniform {
            start: 0.0,
            interval: period / 100.0,
        };
        rk.run(
            &mut s,
            t_end,
            &sampling,
            &mut |t: f64, q: &[f64], _: &[f64]| {
                if t >= from {
                    sum += q[0] * q[0];
                    count += 1;
                }
            },
        )
        .unwrap();
        let rms = (sum / count as f64).sqrt();
        assert!((rms - 1.078926080).abs() < 1e-9, "{rms}");
    }

    /// A rotor over 10 000 steps against `sin_cos` of the angle at each time, with the
    /// re-seeding of [`super::RESEED_STEPS`]: within four ulp of `|theta| + 16` (angles up
    /// to 4900 rad here). The direct angle `w t + phase` is itself rounded to half an ulp, at the seed
    /// and at the time compared; the rotations add a few ulp of 1 between seeds.
    #[test]
    fn rotor_follows_the_angle() {
        let (w, phase, h) = (1.7, 0.3, 0.29);
        let mut r = Rotor::new(w, phase);
        let mut t = 0.0f64;
        let mut worst = 0.0f64;
        for k in 0..10_000u32 {
            r.start(t, h);
            let t1 = (k + 1) as f64 * h;
            let th = t + 0.5 * (t1 - t);
            for (ts, last) in [(th, false), (t1, true)] {
                r.half_step(ts);
                if last {
                    r.left -= 1;
                }
                let theta = w * ts + phase;
                let (s, c) = theta.sin_cos();
                // An ulp of the angle, and some for the rotations near the origin.
                let ulp = (theta.abs() + 16.0) * f64::EPSILON;
                worst = worst.max((r.s - s).abs().max((r.c - c).abs()) / ulp);
            }
            t = t1;
        }
        assert!(worst < 4.0, "{worst} ulp of the angle");
    }
}
