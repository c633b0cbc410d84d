//! The flat RK4 kernel (issue 16, `docs/performance.md`, "Small systems near the
//! machine's limit"): the fused step of `rk/fast.rs` for a system whose every mesh and
//! clearance law is resolved at set-up (`rk/resolved.rs`) and that has at most
//! [`MAX_LAWS`] laws and [`MAX_LOADS`] load terms. Per run, `[M^-1 K | M^-1 C]` and the
//! load directions `M^-1 b` are copied into arrays of the compile-time size `N`, the
//! time-dependent numbers of a stage time (each law's stiffness, error and error rate,
//! each load's value) live in a small array instead of the time slots, and the values at
//! the end of a step are carried as the next step's first stage (the slots' `t + h` is
//! the next step's `t`). The arithmetic is that of the fused step, operation for
//! operation in the same order, so the two agree bit for bit (tested in `rk::fast`).

use super::super::mesh_law::Excitation;
use super::super::system::{
    check_divergence, emit_between, flushed, Observer, RunStats, Sampling, State, StepEnds,
};
use super::super::{invalid, Result};
use super::fast::{ArrayStart, Fast};
use super::resolved::Scalar;
use super::{Rhs, Rk4};

/// Most laws the flat kernel carries.
pub(super) const MAX_LAWS: usize = 4;

/// Most load terms the flat kernel carries.
pub(super) const MAX_LOADS: usize = 4;

/// The time-dependent numbers at one stage time: per law `(k, e, de/dt)`, per load term
/// its value.
#[derive(Clone, Copy)]
struct Stage {
    laws: [(f64, f64, f64); MAX_LAWS],
    loads: [f64; MAX_LOADS],
}

/// An observer that hands a sample falling exactly on the step's end `t1` the
/// excitations there ([`Observer::observe_excited`]).
struct Excited<'o, 'x, O: ?Sized> {
    obs: &'o mut O,
    t1: f64,
    x: &'x [Excitation],
}

impl<O: Observer + ?Sized> Observer for Excited<'_, '_, O> {
    #[inline]
    fn observe(&mut self, t: f64, q: &[f64], v: &[f64]) {
        if t == self.t1 {
            self.obs.observe_excited(t, q, v, self.x);
        } else {
            self.obs.observe(t, q, v);
        }
    }
}

impl Stage {
    const ZERO: Self = Self {
        laws: [(0.0, 0.0, 0.0); MAX_LAWS],
        loads: [0.0; MAX_LOADS],
    };
}

/// Whether the state `(q, v)` passes `check_divergence`: every entry finite and every
/// law's deflection `H.q` finite and within `limit` (the same products, so the same
/// decision; the general check then words the error).
#[inline(always)]
fn within<const N: usize>(laws: &[Scalar], q: &[f64; N], v: &[f64; N], limit: f64) -> bool {
    let mut ok = true;
    for (&a, &b) in q.iter().zip(v) {
        ok &= a.is_finite() & b.is_finite();
    }
    for l in laws {
        let u = l.deflection::<N>(q);
        ok &= u.is_finite() & (u.abs() <= limit);
    }
    ok
}

/// The per-run constants in arrays of `N`.
struct Consts<'f, const N: usize> {
    /// Columns of `M^-1 K`.
    kq: [[f64; N]; N],
    /// Columns of `M^-1 C`.
    kv: [[f64; N]; N],
    /// `M^-1 b` per load term.
    b: [[f64; N]; MAX_LOADS],
    /// The resolved laws, in element order.
    laws: &'f [Scalar],
    loads: usize,
}

impl<'f, const N: usize> Consts<'f, N> {
    fn new(rhs: &Rhs<'_>, laws: &'f [Scalar]) -> Self {
        let mut kq = [[0.0; N]; N];
        let mut kv = [[0.0; N]; N];
        for (j, col) in rhs.ab.chunks_exact(N).enumerate() {
            if j < N {
                kq[j].copy_from_slice(col);
            } else if let Some(c) = kv.get_mut(j - N) {
                c.copy_from_slice(col);
            }
        }
        let mut b = [[0.0; N]; MAX_LOADS];
        for (bj, m) in b.iter_mut().zip(&rhs.minv_b) {
            bj.copy_from_slice(m);
        }
        Self {
            kq,
            kv,
            b,
            laws,
            loads: rhs.minv_b.len(),
        }
    }

    /// The acceleration at `(q, v)` with the numbers `x` of the stage time: the fused
    /// step's `accel` (matrix columns, load terms, then the laws, in that order).
    #[inline(always)]
    fn accel(&self, x: &Stage, q: &[f64; N], v: &[f64; N]) -> [f64; N] {
        let mut a = [0.0f64; N];
        for (col, &qj) in self.kq.iter().zip(q) {
            for i in 0..N {
                a[i] -= col[i] * qj;
            }
        }
        for (col, &vj) in self.kv.iter().zip(v) {
            for i in 0..N {
                a[i] -= col[i] * vj;
            }
        }
        for (&s, b) in x.loads.iter().zip(&self.b).take(self.loads) {
            if s != 0.0 {
                for i in 0..N {
                    a[i] += s * b[i];
                }
            }
        }
        for (l, &(k, e, er)) in self.laws.iter().zip(&x.laws) {
            l.add_force_with::<N>(k, e, er, q, v, &mut a);
        }
        a
    }
}

impl Rhs<'_> {
    /// The numbers at `t` from the rotors (which stand at `t`) into `x`: the fused step's
    /// `fill` without the slot.
    #[inline(always)]
    fn stage(&self, t: f64, fast: &Fast, laws: &[Scalar], x: &mut Stage) {
        for ((xl, (e, r)), l) in x
            .laws
            .iter_mut()
            .zip(self.elems.iter().zip(&fast.elems))
            .zip(laws)
        {
            let ex = l.excitation(e.law, t, r.map_or((0.0, 1.0), |r| r.base()));
            *xl = (ex.k_drive, ex.error, ex.error_rate);
        }
        for ((v, term), r) in x.loads.iter_mut().zip(self.terms).zip(&fast.loads) {
            *v = match r {
                Some(r) => term.amplitude * r.base().1,
                None => term.value(t),
            };
        }
    }

    /// The numbers of the time slot already holding `t` (the first stage of a run that
    /// starts where the last one ended), else from the rotors.
    fn first_stage(&self, t: f64, fast: &Fast, laws: &[Scalar]) -> Stage {
        let mut x = Stage::ZERO;
        let Some(slot) = self.slots.iter().find(|s| s.t == t) else {
            self.stage(t, fast, laws, &mut x);
            return x;
        };
        for (xl, ex) in x.laws.iter_mut().zip(&slot.exc) {
            *xl = (ex.k_drive, ex.error, ex.error_rate);
        }
        for (v, s) in x.loads.iter_mut().zip(&slot.loads) {
            *v = *s;
        }
        x
    }
}

impl Rk4<'_> {
    /// Whether [`Rk4::run`] takes the flat kernel (`rk/flat.rs`): the fused step with every
    /// mesh and clearance law resolved at set-up, at most four of them and at most four
    /// load terms. [`Rk4::step`] takes the fused step.
    pub fn is_flat(&self) -> bool {
        self.flat
            && self
                .fast
                .as_ref()
                .and_then(Fast::all_resolved)
                .is_some_and(|l| l <= MAX_LAWS)
            && self.rhs.terms.len() <= MAX_LOADS
    }

    /// [`Rk4::run`] on the flat kernel; the caller has checked [`Rk4::is_flat`].
    pub(super) fn run_flat<const N: usize, O: Observer + ?Sized>(
        &mut self,
        state: &mut State,
        t_end: f64,
        sampling: &Sampling,
        obs: &mut O,
    ) -> Result<RunStats> {
        let (t0, nominal, limit) = (state.t, self.h, self.limit);
        let ArrayStart {
            steps,
            mut clock,
            mut stats,
            mut q,
            mut v,
            every,
        } = ArrayStart::<N>::new(state, t_end, nominal, sampling, &self.rhs, limit, obs)?;
        let mut next = clock.peek();
        let Some(fast) = self.fast.as_mut() else {
            return Err(invalid(
                "RK4",
                "the flat kernel runs on the fused step, which is not set up",
            ));
        };
        let rhs = &mut self.rhs;
        let laws = fast.take_resolved();
        let consts = Consts::<N>::new(rhs, &laws);
        let mut t = t0;
        // The first stage's numbers (the last stage's of the step before), the middle's,
        // the end's: `ends[cur]` is this step's start, `ends[cur ^ 1]` its end.
        let mut ends = [Stage::ZERO; 2];
        let mut cur = 0;
        let mut mid = Stage::ZERO;
        let mut done = Ok(());
        for k in 0..steps {
            let t1 = t0 + (k + 1) as f64 * nominal;
            let h = t1 - t;
            let th = t + 0.5 * h;
            let half = 0.5 * h;
            fast.each(|r| r.start(t, nominal));
            if k == 0 {
                ends[cur] = rhs.first_stage(t, fast, &laws);
            }
            let (q0, v0) = (q, v);
            let a1 = consts.accel(&ends[cur], &q, &v);
            let (mut q2, mut v2) = ([0.0f64; N], [0.0f64; N]);
            for i in 0..N {
                q2[i] = q[i] + half * v[i];
                v2[i] = v[i] + half * a1[i];
            }
            fast.each(|r| r.half_step(th));
            rhs.stage(th, fast, &laws, &mut mid);
            let a2 = consts.accel(&mid, &q2, &v2);
            let (mut q3, mut v3) = ([0.0f64; N], [0.0f64; N]);
            for i in 0..N {
                q3[i] = q[i] + half * v2[i];
                v3[i] = v[i] + half * a2[i];
            }
            let a3 = consts.accel(&mid, &q3, &v3);
            let (mut q4, mut v4) = ([0.0f64; N], [0.0f64; N]);
            for i in 0..N {
                q4[i] = q[i] + h * v3[i];
                v4[i] = v[i] + h * a3[i];
            }
            fast.each(|r| {
                r.half_step(t1);
                r.left -= 1;
            });
            cur ^= 1;
            rhs.stage(t1, fast, &laws, &mut ends[cur]);
            let a4 = consts.accel(&ends[cur], &q4, &v4);
            let h6 = h / 6.0;
            for i in 0..N {
                q[i] = flushed(q[i] + h6 * (v[i] + 2.0 * (v2[i] + v3[i]) + v4[i]));
                v[i] = flushed(v[i] + h6 * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]));
            }
            stats.steps += 1;
            if !within(&laws, &q, &v, limit) {
                if let Err(e) = check_divergence(&rhs.elems, t1, &q, &v, limit) {
                    t = t1;
                    done = Err(e);
                    break;
                }
            }
            if every || next.is_some_and(|ts| ts <= t1 || clock.same(ts, t1)) {
                let step = StepEnds {
                    t0: t,
                    t1,
                    q0: &q0,
                    v0: &v0,
                    q1: &q,
                    v1: &v,
                };
                // The excitations of the step's end, from the rotors that stand there
                // (stage 4's numbers), for a sample that falls on it.
                let mut x = [Excitation::default(); MAX_LAWS];
                for ((xi, (e, r)), l) in x
                    .iter_mut()
                    .zip(rhs.elems.iter().zip(&fast.elems))
                    .zip(&laws)
                {
                    *xi = l.excitation(e.law, t1, r.map_or((0.0, 1.0), |r| r.base()));
                }
                let mut excited = Excited {
                    obs: &mut *obs,
                    t1,
                    x: &x[..laws.len()],
                };
                let buffer = (&mut self.bq[..], &mut self.bv[..]);
                emit_between(&mut clock, &step, buffer, &mut excited, &mut stats);
                next = clock.peek();
            }
            t = t1;
        }
        rhs.evaluations += 4 * stats.steps;
        // Leave the slots as the fused step would: the end time's numbers (the next
        // step's first stage), the other slot emptied.
        if stats.steps > 0 {
            let i = rhs.fill(t, fast);
            rhs.slots[i ^ 1].t = f64::NAN;
        }
        fast.give_back(laws);
        state.t = t;
        done?;
        state.q.as_mut_slice().copy_from_slice(&q);
        state.v.as_mut_slice().copy_from_slice(&v);
        self.y[..N].copy_from_slice(&q);
        self.y[N..].copy_from_slice(&v);
        stats.rhs_evaluations = 4 * stats.steps;
        Ok(stats)
    }
}
