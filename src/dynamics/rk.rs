//! Explicit Runge-Kutta integrators on the first-order form `y = [q; v]`,
//! `y' = [v; M^-1 (f - C v - K q - sum w F)]`: classical RK4 with a fixed step (checked
//! against the RK4 stability region) and Dormand-Prince RK4(5) with step-size control
//! and dense output.
//!
//! The right-hand side is precomputed for speed: `[M^-1 K | M^-1 C]` as one `n x 2n`
//! matrix, `M^-1 H_i` (and `M^-1` of the friction directions) per mesh and `M^-1 b_j` per
//! load term, so an evaluation is one matrix-vector product plus `O(n)` per mesh.

use std::f64::consts::TAU;

use nalgebra::{Cholesky, Complex, DMatrix, DVector, Dyn, Schur, SymmetricEigen};

use super::mesh_law::Excitation;
use super::system::{
    check_divergence, emit_between, emit_initial, flush_tiny, whole_steps, Clock, DivergenceCheck,
    Elem, LoadFn, LoadTerm, Observer, RunStats, Sampling, SecondOrderSystem, State, StepEnds,
};
use super::{invalid, DynamicsError, Result};

mod fast;
mod flat;
mod resolved;

/// The first-order right-hand side with its precomputed parts.
struct Rhs<'a> {
    n: usize,
    elems: Vec<Elem<'a>>,
    /// `[M^-1 K | M^-1 C]`, column-major `n x 2n`.
    ab: Vec<f64>,
    minv_h: Vec<Vec<f64>>,
    minv_f: Vec<Option<Vec<f64>>>,
    minv_fa: Vec<Option<Vec<f64>>>,
    /// `M^-1 G` of a mesh's tilt coupling.
    minv_g: Vec<Option<Vec<f64>>>,
    terms: &'a [LoadTerm],
    minv_b: Vec<Vec<f64>>,
    custom: Option<&'a LoadFn>,
    chol: Cholesky<f64, Dyn>,
    fbuf: DVector<f64>,
    evaluations: u64,
    /// The time-dependent data (mesh excitations, friction factors, load values) of the
    /// two most recent times: RK4 evaluates twice at `t + h/2` and its `t + h` is the
    /// next step's `t`, RK45 shares its last stage with the next step (FSAL).
    slots: [TimeSlot; 2],
    next_slot: usize,
}

struct TimeSlot {
    t: f64,
    exc: Vec<Excitation>,
    fr: Vec<(f64, f64)>,
    loads: Vec<f64>,
}

impl TimeSlot {
    fn new(m: usize, terms: usize) -> Self {
        Self {
            t: f64::NAN,
            exc: vec![Excitation::default(); m],
            fr: vec![(0.0, 0.0); m],
            loads: vec![0.0; terms],
        }
    }
}

impl<'a> Rhs<'a> {
    fn new(sys: &'a SecondOrderSystem) -> Result<Self> {
        sys.validate()?;
        let n = sys.ndof();
        let chol = Cholesky::new(sys.mass.clone()).ok_or(DynamicsError::MassNotPositiveDefinite)?;
        let mut kc = DMatrix::zeros(n, 2 * n);
        kc.columns_mut(0, n).copy_from(&sys.stiffness);
        kc.columns_mut(n, n).copy_from(&sys.velocity);
        let ab = chol.solve(&kc);
        let solve = |v: DVector<f64>| -> Vec<f64> { chol.solve(&v).as_slice().to_vec() };
        let elems = sys.elements();
        let elems_len = elems.len();
        let minv_h = elems.iter().map(|e| solve(e.h.to_dense(n))).collect();
        let minv_f = elems
            .iter()
            .map(|e| e.friction.map(|f| solve(f.direction.to_dense(n))))
            .collect();
        let minv_fa = elems
            .iter()
            .map(|e| {
                e.friction
                    .and_then(|f| f.arm.as_ref())
                    .map(|a| solve(a.direction.to_dense(n)))
            })
            .collect();
        let minv_g = elems
            .iter()
            .map(|e| e.tilt.map(|g| solve(g.to_dense(n))))
            .collect();
        let minv_b = sys
            .load
            .terms
            .iter()
            .map(|t| solve(t.coupling.to_dense(n)))
            .collect();
        Ok(Self {
            n,
            elems,
            ab: ab.as_slice().to_vec(),
            minv_h,
            minv_f,
            minv_fa,
            minv_g,
            terms: &sys.load.terms,
            minv_b,
            custom: sys.load.custom.as_ref(),
            chol,
            fbuf: DVector::zeros(n),
            evaluations: 0,
            slots: [
                TimeSlot::new(elems_len, sys.load.terms.len()),
                TimeSlot::new(elems_len, sys.load.terms.len()),
            ],
            next_slot: 0,
        })
    }

    /// The slot holding the time-dependent data at `t`, computed if needed.
    #[inline]
    fn slot(&mut self, t: f64) -> usize {
        for (i, s) in self.slots.iter().enumerate() {
            if s.t == t {
                return i;
            }
        }
        let i = self.next_slot;
        self.next_slot ^= 1;
        let s = &mut self.slots[i];
        s.t = t;
        for (k, e) in self.elems.iter().enumerate() {
            let x = e.law.excitation(t);
            s.fr[k] = e.friction.map_or((0.0, 0.0), |f| f.factors(x.theta));
            s.exc[k] = x;
        }
        for (v, term) in s.loads.iter_mut().zip(self.terms) {
            *v = term.value(t);
        }
        i
    }

    /// `dy = [v; a(t, q, v)]`.
    #[inline]
    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
        self.evaluations += 1;
        let si = self.slot(t);
        let slot = &self.slots[si];
        let n = self.n;
        let (q, v) = y.split_at(n);
        let (dq, a) = dy.split_at_mut(n);
        dq.copy_from_slice(v);
        // a = -[M^-1 K | M^-1 C] y, with the column length fixed at compile time for
        // small systems (unrolled, no bounds checks).
        match n {
            1 => neg_matvec::<1>(&self.ab, y, a),
            2 => neg_matvec::<2>(&self.ab, y, a),
            3 => neg_matvec::<3>(&self.ab, y, a),
            4 => neg_matvec::<4>(&self.ab, y, a),
            5 => neg_matvec::<5>(&self.ab, y, a),
            6 => neg_matvec::<6>(&self.ab, y, a),
            8 => neg_matvec::<8>(&self.ab, y, a),
            10 => neg_matvec::<10>(&self.ab, y, a),
            12 => neg_matvec::<12>(&self.ab, y, a),
            16 => neg_matvec::<16>(&self.ab, y, a),
            _ => {
                a.fill(0.0);
                for (col, &x) in self.ab.chunks_exact(n).zip(y.iter()) {
                    if x != 0.0 {
                        for (ai, ci) in a.iter_mut().zip(col) {
                            *ai -= ci * x;
                        }
                    }
                }
            }
        }
        self.add_forces(slot, q, v, a);
        if let Some(custom) = self.custom {
            self.fbuf.fill(0.0);
            custom(t, self.fbuf.as_mut_slice());
            self.chol.solve_mut(&mut self.fbuf);
            for (ai, fi) in a.iter_mut().zip(self.fbuf.iter()) {
                *ai += fi;
            }
        }
    }
}

impl Rhs<'_> {
    /// Adds to the acceleration `a` the load terms of `slot` and every element's force at
    /// `(q, v)` with the excitations of `slot`: `M^-1 (sum_j s_j b_j - sum_i w_i F_i)`
    /// (mesh and clearance forces, their tilt moments and friction). The general step
    /// ([`Rhs::eval`]) and the fused one (`rk/fast.rs`) both call it, so their arithmetic
    /// is one.
    #[inline(always)]
    fn add_forces(&self, slot: &TimeSlot, q: &[f64], v: &[f64], a: &mut [f64]) {
        self.add_loads(slot, a);
        for i in 0..self.elems.len() {
            self.add_element_force(i, slot, q, v, a);
        }
    }

    /// Adds `M^-1 sum_j s_j b_j`, the load terms at the time of `slot`, to `a`.
    #[inline(always)]
    fn add_loads(&self, slot: &TimeSlot, a: &mut [f64]) {
        for (&s, b) in slot.loads.iter().zip(&self.minv_b) {
            if s != 0.0 {
                for (ai, bi) in a.iter_mut().zip(b) {
                    *ai += s * bi;
                }
            }
        }
    }

    /// Adds `-M^-1 w_i F_i` of element `i` (its force along `H`, the tilt moment along
    /// `G`, the friction along its directions) at `(q, v)` with the excitation of `slot`.
    #[inline(always)]
    fn add_element_force(&self, i: usize, slot: &TimeSlot, q: &[f64], v: &[f64], a: &mut [f64]) {
        let e = &self.elems[i];
        let ev = match (e.tilt, &self.minv_g[i]) {
            (Some(g), Some(d)) => {
                let (ev, tl) = e
                    .law
                    .force_tilt(&slot.exc[i], e.h.dot(q), g.dot(q), e.h.dot(v));
                for (ai, di) in a.iter_mut().zip(d) {
                    *ai -= tl.moment * di;
                }
                ev
            }
            _ => e.law.force(&slot.exc[i], e.h.dot(q), e.h.dot(v)),
        };
        let f = ev.force;
        if f == 0.0 {
            return;
        }
        for (ai, hi) in a.iter_mut().zip(&self.minv_h[i]) {
            *ai -= f * hi;
        }
        if e.friction.is_some() {
            let (em, arm) = slot.fr[i];
            if let Some(d) = &self.minv_f[i] {
                for (ai, di) in a.iter_mut().zip(d) {
                    *ai -= em * f * di;
                }
            }
            if let Some(d) = &self.minv_fa[i] {
                for (ai, di) in a.iter_mut().zip(d) {
                    *ai -= em * arm * f * di;
                }
            }
        }
    }
}

/// `a = -AB y` for `N` rows and `2N` columns (column-major `ab`).
#[inline(always)]
fn neg_matvec<const N: usize>(ab: &[f64], y: &[f64], a: &mut [f64]) {
    let mut acc = [0.0f64; N];
    for (col, &x) in ab.chunks_exact(N).zip(y.iter()) {
        let col: &[f64; N] = match col.try_into() {
            Ok(c) => c,
            Err(_) => return,
        };
        for i in 0..N {
            acc[i] -= col[i] * x;
        }
    }
    a[..N].copy_from_slice(&acc);
}

/// The RK4 stability limit of a system linearised with every mesh and clearance at its
/// largest stiffness.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StabilityLimit {
    /// Largest `|lambda|` among the eigenvalues of the first-order state matrix
    /// (the highest natural frequency, rad per time unit, for light damping).
    pub omega_max: f64,
    /// The eigenvalue that limits the step.
    pub critical_eigenvalue: Complex<f64>,
    /// Largest stable RK4 step (infinite for a system without stiffness).
    pub max_step: f64,
}

/// RK4 amplification factor `R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`.
fn rk4_amplification(z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    (one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0)))).norm()
}

/// Distance from the origin to the boundary of the RK4 stability region along the
/// direction `d` (unit complex number in the closed left half-plane).
fn rk4_ray_limit(d: Complex<f64>) -> f64 {
    let dr = 1e-3;
    let mut r = dr;
    while r < 4.0 {
        if rk4_amplification(d * r) > 1.0 + 1e-13 {
            let (mut lo, mut hi) = (r - dr, r);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if rk4_amplification(d * mid) > 1.0 + 1e-13 {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return lo;
        }
        r += dr;
    }
    4.0
}

/// The RK4 stability limit of `sys`: eigenvalues of
/// `[[0, I], [-M^-1 K_max, -M^-1 C_max]]` with `K_max = K + sum k_max,i H_i H_i^T` (a mesh
/// with a tilt part: its 2x2 law at the stiffest sample, `MeshLaw::stiffest_tilt_matrix`) and
/// `C_max = C + sum c_i H_i H_i^T` (friction left out), and for each the largest `h` with
/// `|R(h lambda)| <= 1`. Falls back to power iteration on `M^-1 K_max` (undamped
/// limit `2 sqrt 2 / omega_max`) if the eigenvalue iteration fails.
pub fn stability_limit(sys: &SecondOrderSystem) -> Result<StabilityLimit> {
    sys.validate()?;
    let n = sys.ndof();
    let mut k = sys.stiffness.clone();
    let mut c = sys.velocity.clone();
    for e in sys.elements() {
        let d = e.h.to_dense(n);
        match (e.tilt, e.law.stiffest_tilt_matrix()) {
            (Some(g), Some([kl, kx, kg])) => {
                // The 2x2 law at its stiffest sample: [H G] [[k, k_x], [k_x, k_g]] [H G]^T.
                let gd = g.to_dense(n);
                k += &d * d.transpose() * kl
                    + (&d * gd.transpose() + &gd * d.transpose()) * kx
                    + &gd * gd.transpose() * kg;
            }
            _ => k += &d * d.transpose() * e.law.max_stiffness(),
        }
        c += &d * d.transpose() * e.law.damping;
    }
    let chol = Cholesky::new(sys.mass.clone()).ok_or(DynamicsError::MassNotPositiveDefinite)?;
    let mk = chol.solve(&k);
    let mc = chol.solve(&c);
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    a.view_mut((0, n), (n, n)).fill_with_identity();
    a.view_mut((n, 0), (n, n)).copy_from(&(-mk));
    a.view_mut((n, n), (n, n)).copy_from(&(-mc));
    if let Some(schur) = Schur::try_new(a, 1e-14, 100_000) {
        let eig = schur.complex_eigenvalues();
        let omega_max = eig.iter().map(|l| l.norm()).fold(0.0, f64::max);
        let mut best = StabilityLimit {
            omega_max,
            critical_eigenvalue: Complex::new(0.0, 0.0),
            max_step: f64::INFINITY,
        };
        for l in eig.iter() {
            let r = l.norm();
            if r <= 1e-12 * omega_max || !r.is_finite() {
                continue;
            }
            // Growing physical modes are not a property of the step; treat round-off
            // right of the imaginary axis as on it.
            if l.re > 1e-9 * r {
                continue;
            }
            let d = Complex::new(l.re.min(0.0), l.im);
            let d = d / d.norm();
            let hmax = rk4_ray_limit(d) / r;
            if hmax < best.max_step {
                best.max_step = hmax;
                best.critical_eigenvalue = *l;
            }
        }
        return Ok(best);
    }
    // Fallback: symmetric eigenvalues of L^-1 K_max L^-T.
    let l = chol.l();
    let linv = l
        .clone()
        .try_inverse()
        .ok_or(DynamicsError::MassNotPositiveDefinite)?;
    let sym = &linv * &k * linv.transpose();
    let sym = (&sym + sym.transpose()) * 0.5;
    let w2 = SymmetricEigen::new(sym)
        .eigenvalues
        .iter()
        .copied()
        .fold(0.0, f64::max);
    let omega = w2.max(0.0).sqrt();
    Ok(StabilityLimit {
        omega_max: omega,
        critical_eigenvalue: Complex::new(0.0, omega),
        max_step: if omega > 0.0 {
            8f64.sqrt() / omega
        } else {
            f64::INFINITY
        },
    })
}

/// RK4 options.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk4Options {
    /// Refuse steps beyond the linearised stability limit (see [`stability_limit`]).
    pub check_stability: bool,
    /// When a run counts as diverged.
    pub divergence: DivergenceCheck,
}

impl Default for Rk4Options {
    fn default() -> Self {
        Self {
            check_stability: true,
            divergence: DivergenceCheck::default(),
        }
    }
}

/// Classical fourth-order Runge-Kutta with a fixed step.
pub struct Rk4<'a> {
    rhs: Rhs<'a>,
    h: f64,
    limit: f64,
    stability: Option<StabilityLimit>,
    y: Vec<f64>,
    yt: Vec<f64>,
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    prev: Vec<f64>,
    bq: Vec<f64>,
    bv: Vec<f64>,
    /// The fused step's phase rotors, for systems of at most `fast::MAX_DOF` DOF without a
    /// load given as a function (`rk/fast.rs`); `None`: the general step.
    fast: Option<fast::Fast>,
    /// Whether [`Rk4::run`] may take the flat kernel (`rk/flat.rs`) where it applies.
    flat: bool,
}

/// Which step [`Rk4`] takes (tests compare them; [`Rk4::new`] picks `Fused` when it can).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Rk4Kernel {
    /// The general step on `n`-vectors, excitations evaluated directly.
    General,
    /// The fused small-system step with the excitations evaluated directly: bit for bit
    /// the general step.
    #[cfg_attr(not(test), allow(dead_code))]
    FusedDirect,
    /// The fused step with the mesh and load phases advanced by rotation and the general
    /// mesh laws (tests compare it with `Fused` bit for bit).
    #[cfg_attr(not(test), allow(dead_code))]
    FusedGeneralLaws,
    /// The fused step with the phases advanced by rotation and the mesh laws resolved at
    /// set-up (`rk/resolved.rs`) where their form allows.
    Fused,
}

impl<'a> Rk4<'a> {
    /// Prepares RK4 with step `step`; refuses a step beyond the stability limit.
    pub fn new(sys: &'a SecondOrderSystem, step: f64, options: Rk4Options) -> Result<Self> {
        Self::with_kernel(sys, step, options, Rk4Kernel::Fused)
    }

    /// [`Rk4::new`] with the step `kernel` (the fused kernels only where they apply).
    pub(crate) fn with_kernel(
        sys: &'a SecondOrderSystem,
        step: f64,
        options: Rk4Options,
        kernel: Rk4Kernel,
    ) -> Result<Self> {
        if !(step.is_finite() && step > 0.0) {
            return Err(invalid(
                "RK4 step",
                format!("it must be positive and finite, not {step}"),
            ));
        }
        let rhs = Rhs::new(sys)?;
        let stability = if options.check_stability {
            let s = stability_limit(sys)?;
            if step > s.max_step {
                return Err(DynamicsError::UnstableStep {
                    step,
                    max_step: s.max_step,
                    omega_max: s.critical_eigenvalue.norm(),
                    frequency: s.critical_eigenvalue.norm() / TAU,
                });
            }
            Some(s)
        } else {
            None
        };
        let n = sys.ndof();
        let fast = (kernel != Rk4Kernel::General
            && n <= fast::MAX_DOF
            && sys.load.custom.is_none())
        .then(|| {
            fast::Fast::new(
                &rhs,
                &sys.load.terms,
                kernel != Rk4Kernel::FusedDirect,
                kernel == Rk4Kernel::Fused,
            )
        });
        Ok(Self {
            rhs,
            h: step,
            limit: sys.deflection_limit(&options.divergence),
            stability,
            y: vec![0.0; 2 * n],
            yt: vec![0.0; 2 * n],
            k1: vec![0.0; 2 * n],
            k2: vec![0.0; 2 * n],
            k3: vec![0.0; 2 * n],
            k4: vec![0.0; 2 * n],
            prev: vec![0.0; 2 * n],
            bq: vec![0.0; n],
            bv: vec![0.0; n],
            fast,
            flat: kernel == Rk4Kernel::Fused,
        })
    }

    /// Whether the fused small-system step runs (`rk/fast.rs`).
    pub fn is_fused(&self) -> bool {
        self.fast.is_some()
    }

    /// The stability limit computed at construction (when checked).
    pub fn stability(&self) -> Option<StabilityLimit> {
        self.stability
    }

    /// Number of right-hand-side evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.rhs.evaluations
    }

    fn step_y(&mut self, t: f64, t1: f64) {
        if self.step_fused(t, t1) {
            return;
        }
        let h = t1 - t;
        let th = t + 0.5 * h;
        let r = &mut self.rhs;
        r.eval(t, &self.y, &mut self.k1);
        for ((yt, y), k) in self.yt.iter_mut().zip(&self.y).zip(&self.k1) {
            *yt = y + 0.5 * h * k;
        }
        r.eval(th, &self.yt, &mut self.k2);
        for ((yt, y), k) in self.yt.iter_mut().zip(&self.y).zip(&self.k2) {
            *yt = y + 0.5 * h * k;
        }
        r.eval(th, &self.yt, &mut self.k3);
        for ((yt, y), k) in self.yt.iter_mut().zip(&self.y).zip(&self.k3) {
            *yt = y + h * k;
        }
        r.eval(t1, &self.yt, &mut self.k4);
        let h6 = h / 6.0;
        for i in 0..self.y.len() {
            self.y[i] += h6 * (self.k1[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        flush_tiny(&mut self.y);
    }

    /// One step from `state` (advanced in place).
    pub fn step(&mut self, state: &mut State) -> Result<()> {
        let n = self.rhs.n;
        if state.q.len() != n || state.v.len() != n {
            return Err(DynamicsError::Dimension {
                what: "the state".into(),
                expected: n,
                found: state.q.len().min(state.v.len()),
            });
        }
        self.y[..n].copy_from_slice(state.q.as_slice());
        self.y[n..].copy_from_slice(state.v.as_slice());
        let t1 = state.t + self.h;
        self.step_y(state.t, t1);
        state.q.as_mut_slice().copy_from_slice(&self.y[..n]);
        state.v.as_mut_slice().copy_from_slice(&self.y[n..]);
        state.t = t1;
        check_divergence(
            &self.rhs.elems,
            state.t,
            &self.y[..n],
            &self.y[n..],
            self.limit,
        )
    }

    /// Runs from `state` to `t_end` (a whole number of steps), handing samples to `obs`.
    pub fn run<O: Observer + ?Sized>(
        &mut self,
        state: &mut State,
        t_end: f64,
        sampling: &Sampling,
        obs: &mut O,
    ) -> Result<RunStats> {
        if let Some(done) = self.run_fused(state, t_end, sampling, obs) {
            return done;
        }
        let n = self.rhs.n;
        state.check_dimension(n)?;
        let t0 = state.t;
        let steps = whole_steps(t0, t_end, self.h)?;
        let mut clock = Clock::new(sampling, t0, t_end)?;
        let mut stats = RunStats::default();
        let e0 = self.rhs.evaluations;
        self.y[..n].copy_from_slice(state.q.as_slice());
        self.y[n..].copy_from_slice(state.v.as_slice());
        check_divergence(&self.rhs.elems, t0, &self.y[..n], &self.y[n..], self.limit)?;
        emit_initial(&mut clock, t0, &self.y[..n], &self.y[n..], obs, &mut stats);
        let mut t = t0;
        for k in 0..steps {
            self.prev.copy_from_slice(&self.y);
            let t1 = t0 + (k + 1) as f64 * self.h;
            self.step_y(t, t1);
            stats.steps += 1;
            if let Err(e) =
                check_divergence(&self.rhs.elems, t1, &self.y[..n], &self.y[n..], self.limit)
            {
                state.t = t1;
                return Err(e);
            }
            let (q0, v0) = self.prev.split_at(n);
            let (q1, v1) = self.y.split_at(n);
            let ends = StepEnds {
                t0: t,
                t1,
                q0,
                v0,
                q1,
                v1,
            };
            let buffer = (&mut self.bq[..], &mut self.bv[..]);
            emit_between(&mut clock, &ends, buffer, obs, &mut stats);
            t = t1;
        }
        state.t = t;
        state.q.as_mut_slice().copy_from_slice(&self.y[..n]);
        state.v.as_mut_slice().copy_from_slice(&self.y[n..]);
        stats.rhs_evaluations = self.rhs.evaluations - e0;
        Ok(stats)
    }
}

/// Options of the adaptive Dormand-Prince integrator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rk45Options {
    /// Relative tolerance.
    pub rtol: f64,
    /// Absolute tolerance (on every component of `[q; v]`).
    pub atol: f64,
    /// First step; `None`: Hairer's starting-step heuristic.
    pub initial_step: Option<f64>,
    /// Largest step; `None`: an eighth of the shortest excitation period (mesh or
    /// harmonic load), or the whole span without excitation.
    pub max_step: Option<f64>,
    /// Step limit per run (accepted and rejected steps).
    pub max_steps: u64,
    /// Smallest step before the run fails (besides the round-off floor of `1e-14 t`);
    /// 0: only that floor.
    pub min_step: f64,
    /// When a run counts as diverged.
    pub divergence: DivergenceCheck,
}

impl Default for Rk45Options {
    fn default() -> Self {
        Self {
            rtol: 1e-6,
            atol: 1e-9,
            initial_step: None,
            max_step: None,
            max_steps: 100_000_000,
            min_step: 0.0,
            divergence: DivergenceCheck::default(),
        }
    }
}

// Dormand-Prince 5(4) tableau (Dormand & Prince 1980; Hairer, Norsett & Wanner,
// Solving ODEs I, table II.5.2) and the dense output of Hairer's DOPRI5 code.
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Dormand-Prince RK4(5): adaptive step with error control `|err_i| <= atol + rtol
/// max(|y_i|, |y_i_new|)` (RMS norm), PI step-size control, and fourth-order dense output
/// so that samples fall at exactly the requested times.
pub struct DormandPrince<'a> {
    rhs: Rhs<'a>,
    opts: Rk45Options,
    limit: f64,
    default_max_step: Option<f64>,
    y: Vec<f64>,
    y1: Vec<f64>,
    yt: Vec<f64>,
    k: [Vec<f64>; 7],
    r: [Vec<f64>; 5],
    bq: Vec<f64>,
    bv: Vec<f64>,
    last_step: Option<f64>,
}

impl<'a> DormandPrince<'a> {
    /// An integrator of `sys`; an error for tolerances or steps out of range.
    pub fn new(sys: &'a SecondOrderSystem, options: Rk45Options) -> Result<Self> {
        if !(options.rtol >= 0.0 && options.atol >= 0.0 && options.rtol + options.atol > 0.0) {
            return Err(invalid(
                "RK45 tolerances",
                "rtol and atol must be non-negative and not both zero",
            ));
        }
        let rhs = Rhs::new(sys)?;
        let n = sys.ndof();
        let z = || vec![0.0; 2 * n];
        Ok(Self {
            rhs,
            opts: options,
            limit: sys.deflection_limit(&options.divergence),
            default_max_step: sys.shortest_period().map(|p| p / 8.0),
            y: z(),
            y1: z(),
            yt: z(),
            k: [z(), z(), z(), z(), z(), z(), z()],
            r: [z(), z(), z(), z(), z()],
            bq: vec![0.0; n],
            bv: vec![0.0; n],
            last_step: None,
        })
    }

    /// Number of right-hand-side evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.rhs.evaluations
    }

    fn norm(&self, v: &[f64], y0: &[f64], y1: &[f64]) -> f64 {
        let mut s = 0.0;
        for i in 0..v.len() {
            let sk = self.opts.atol + self.opts.rtol * y0[i].abs().max(y1[i].abs());
            let x = v[i] / sk;
            s += x * x;
        }
        (s / v.len() as f64).sqrt()
    }

    fn initial_step(&mut self, t: f64, hmax: f64) -> f64 {
        // Hairer, Norsett & Wanner, Solving ODEs I, section II.4 ("starting step size").
        let d0 = self.norm(&self.y, &self.y, &self.y);
        let d1 = self.norm(&self.k[0], &self.y, &self.y);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 {
            1e-6
        } else {
            0.01 * d0 / d1
        };
        h0 = h0.min(hmax);
        for i in 0..self.y.len() {
            self.yt[i] = self.y[i] + h0 * self.k[0][i];
        }
        let (k0, rest) = self.k.split_at_mut(1);
        self.rhs.eval(t + h0, &self.yt, &mut rest[0]);
        for i in 0..self.y.len() {
            self.y1[i] = rest[0][i] - k0[0][i];
        }
        let d2 = self.norm(&self.y1, &self.y, &self.y) / h0;
        let dm = d1.max(d2);
        let h1 = if dm <= 1e-15 {
            (h0 * 1e-3).max(1e-6)
        } else {
            (0.01 / dm).powf(0.2)
        };
        (100.0 * h0).min(h1).min(hmax)
    }

    /// Runs from `state` to `t_end`, handing samples to `obs` at the requested times
    /// (dense output) or after every accepted step.
    pub fn run<O: Observer + ?Sized>(
        &mut self,
        state: &mut State,
        t_end: f64,
        sampling: &Sampling,
        obs: &mut O,
    ) -> Result<RunStats> {
        let n = self.rhs.n;
        state.check_dimension(n)?;
        let t0 = state.t;
        if t_end.is_nan() || t_end < t0 {
            return Err(DynamicsError::TimeSpan {
                why: format!("the end time {t_end} is before the start time {t0}"),
            });
        }
        let mut clock = Clock::new(sampling, t0, t_end)?;
        let mut stats = RunStats::default();
        let e0 = self.rhs.evaluations;
        self.y[..n].copy_from_slice(state.q.as_slice());
        self.y[n..].copy_from_slice(state.v.as_slice());
        check_divergence(&self.rhs.elems, t0, &self.y[..n], &self.y[n..], self.limit)?;
        emit_initial(&mut clock, t0, &self.y[..n], &self.y[n..], obs, &mut stats);
        let span = t_end - t0;
        if span == 0.0 {
            return Ok(stats);
        }
        let hmax = self
            .opts
            .max_step
            .or(self.default_max_step)
            .unwrap_or(span)
            .min(span);
        let mut t = t0;
        {
            let (k0, _) = self.k.split_at_mut(1);
            self.rhs.eval(t, &self.y, &mut k0[0]);
        }
        let mut h = match self.opts.initial_step.or(self.last_step) {
            Some(h) => h.min(hmax),
            None => self.initial_step(t, hmax),
        };
        let beta = 0.04;
        let expo1 = 0.2 - beta * 0.75;
        let mut errold: f64 = 1e-4;
        let mut rejected = false;
        let len = 2 * n;
        while t < t_end {
            if stats.steps + stats.rejected_steps >= self.opts.max_steps {
                return Err(DynamicsError::TooManySteps {
                    time: t,
                    max_steps: self.opts.max_steps,
                });
            }
            let mut last = false;
            if t + h >= t_end - 1e-13 * span {
                h = t_end - t;
                last = true;
            }
            if h <= 1e-14 * t.abs().max(span) || (h < self.opts.min_step && !last) {
                return Err(DynamicsError::StepSizeTooSmall { time: t, step: h });
            }
            let [k1, k2, k3, k4, k5, k6, k7] = &mut self.k;
            let y = &self.y;
            let yt = &mut self.yt;
            let rhs = &mut self.rhs;
            for i in 0..len {
                yt[i] = y[i] + h * A21 * k1[i];
            }
            rhs.eval(t + C2 * h, yt, k2);
            for i in 0..len {
                yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i]);
            }
            rhs.eval(t + C3 * h, yt, k3);
            for i in 0..len {
                yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
            }
            rhs.eval(t + C4 * h, yt, k4);
            for i in 0..len {
                yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
            }
            rhs.eval(t + C5 * h, yt, k5);
            for i in 0..len {
                yt[i] = y[i]
                    + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
            }
            let tn = if last { t_end } else { t + h };
            rhs.eval(tn, yt, k6);
            let y1 = &mut self.y1;
            for i in 0..len {
                y1[i] = y[i]
                    + h * (A71 * k1[i] + A73 * k3[i] + A74 * k4[i] + A75 * k5[i] + A76 * k6[i]);
            }
            rhs.eval(tn, y1, k7);
            // Error estimate into yt.
            for i in 0..len {
                yt[i] = h
                    * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
            }
            let err = self.norm(&self.yt, &self.y, &self.y1);
            let fac11 = err.powf(expo1);
            // A last step shorter than 1e-11 of the span is taken whatever its error
            // estimate: a right-hand side that jumps exactly at `t_end` (friction switching
            // sign at a mesh-cycle boundary, a rectangular stiffness: runs end on whole
            // cycles) makes the estimate of every step ending there large, and the snap to
            // `t_end` above would otherwise give the rejected step back its old size for
            // ever. The state moves by at most h |y'| over such a step.
            let forced = last && h <= 1e-11 * span && err.is_finite();
            if (err <= 1.0 || forced) && err.is_finite() {
                // Accepted.
                let mut fac = fac11 / errold.powf(beta);
                fac = (fac / 0.9).clamp(0.2, 10.0);
                let mut hnew = h / fac;
                errold = err.max(1e-4);
                stats.steps += 1;
                // (k7, this step's derivative at y1 and the next step's k1, saw the
                // unflushed state: they differ by less than 1e-150 times a stiffness.)
                flush_tiny(&mut self.y1);
                let (q1, v1) = self.y1.split_at(n);
                if let Err(e) = check_divergence(&self.rhs.elems, tn, q1, v1, self.limit) {
                    state.t = tn;
                    return Err(e);
                }
                // Dense output for the samples inside (t, tn].
                if clock.every_step() {
                    obs.observe(tn, q1, v1);
                    stats.samples += 1;
                } else if clock
                    .peek()
                    .is_some_and(|ts| ts <= tn || clock.same(ts, tn))
                {
                    self.prepare_dense(h);
                    while let Some(ts) = clock.peek() {
                        if clock.same(ts, tn) {
                            let (q1, v1) = self.y1.split_at(n);
                            obs.observe(ts, q1, v1);
                        } else if ts > tn {
                            break;
                        } else {
                            let th = ((ts - t) / h).clamp(0.0, 1.0);
                            let th1 = 1.0 - th;
                            for i in 0..n {
                                self.bq[i] = self.dense(i, th, th1);
                                self.bv[i] = self.dense(i + n, th, th1);
                            }
                            obs.observe(ts, &self.bq, &self.bv);
                        }
                        stats.samples += 1;
                        clock.advance();
                    }
                }
                std::mem::swap(&mut self.y, &mut self.y1);
                self.k.swap(0, 6);
                t = tn;
                if rejected {
                    hnew = hnew.min(h);
                }
                rejected = false;
                if !last {
                    self.last_step = Some(h);
                }
                h = hnew.min(hmax);
            } else {
                stats.rejected_steps += 1;
                rejected = true;
                let fac = if err.is_finite() {
                    (fac11 / 0.9).min(5.0)
                } else {
                    5.0
                };
                h /= fac.max(1.0);
            }
        }
        state.t = t;
        state.q.as_mut_slice().copy_from_slice(&self.y[..n]);
        state.v.as_mut_slice().copy_from_slice(&self.y[n..]);
        stats.rhs_evaluations = self.rhs.evaluations - e0;
        Ok(stats)
    }

    fn prepare_dense(&mut self, h: f64) {
        let [k1, _, k3, k4, k5, k6, k7] = &self.k;
        let [r1, r2, r3, r4, r5] = &mut self.r;
        for i in 0..self.y.len() {
            let ydiff = self.y1[i] - self.y[i];
            let bspl = h * k1[i] - ydiff;
            r1[i] = self.y[i];
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k7[i] - bspl;
            r5[i] =
                h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
        }
    }

    #[inline]
    fn dense(&self, i: usize, th: f64, th1: f64) -> f64 {
        let r = &self.r;
        r[0][i] + th * (r[1][i] + th1 * (r[2][i] + th * (r[3][i] + th1 * r[4][i])))
    }
}
