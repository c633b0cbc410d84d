//! Newmark-beta, fixed step, with Newton iterations on the piecewise contact laws.
//!
//! With `a0 = 1/(beta h^2)`, `a1 = gamma/(beta h)`, the step solves
//!
//! ```text
//! K^ q1 + sum_i w_i F_i(H_i.q1) = r,   K^ = K + a0 M + a1 C,
//! r = f(t1) + M (a0 q + a2 v + a3 a) + C (a1 q + a4 v + a5 a)
//! ```
//!
//! (Bathe's coefficients). `K^` is constant: it is factorised once (a band LU when the
//! pattern of `K + M + C` is banded, a dense pivoting LU otherwise). The meshes are the
//! low-rank part: with `q* = K^-1 r` and `Z = K^-1 W` (precomputed columns
//! `K^-1 H_i`, and `K^-1` of the friction directions), `q1 = q* - Z F`, so Newton's
//! method on the full system reduces, by the Woodbury identity
//! `(K^ + W D V^T)^-1 = K^-1 - Z D (I + V^T Z D)^-1 V^T K^-1`, to Newton on the `m`
//! projected displacements `u = V^T q1`:
//!
//! ```text
//! u + P F(u) = u*,   P = V^T K^-1 W (m x m, precomputed),   u* = V^T q*,
//! ```
//!
//! with Jacobian `I + P diag(dF/du)`, where `dF/du = k_t + a1 c` (the tangent of the
//! piecewise law plus the damping through `v1 = a1 q1 - ...`; a mesh with a tilt part,
//! paper 003's helical mesh, adds its tilt coordinate `G.q1` as a further row of `u` and the
//! symmetric 2x2 block `[[dF/du, dF/dw], [dM/du, dM/dw]]` to that diagonal). No matrix of size `n` is
//! touched inside the Newton loop; a step costs one band (or dense) solve, the products
//! with `M` and `C`, and `O(n m)` for `q1`. Iterations use a backtracking line search
//! on the residual, which prevents the cycling plain Newton can show on piecewise-linear
//! laws.
//!
//! **Ordering.** When the natural numbering of `K + M + C` is not banded enough for the
//! band path, a reverse Cuthill-McKee ordering of its pattern is tried (the linear part
//! of a geared system without its meshes is a set of shaft chains, whose band RCM
//! recovers). The permutation stays inside the integrator: states, couplings, loads and
//! outputs keep the caller's numbering; each step gathers the two right-hand-side
//! vectors into the new order and scatters the solution back (`O(n)`).
//!
//! **Sub-steps.** A piecewise law whose damping acts only in contact
//! ([`super::DampingMode::InContact`]) has a force that jumps at the contact boundary,
//! and the implicit step equation can then have no root near the boundary for a given
//! step: Newton fails. Such a step is retried as two half steps from the same state
//! (recursively, at most [`NewmarkParams::max_halvings`] times), after which the
//! integration returns to the grid. The half-step integrator is built (factorised) on
//! the first failure only. Every subdivided grid step is counted
//! ([`RunStats::subdivided_steps`], with the deepest halving in
//! [`RunStats::max_halvings`]): the accuracy of those steps is that of the smaller
//! step, never less; no residual tolerance is relaxed.
//!
//! **Boundary.** With the damping only in contact, the step equation can also have no root
//! at any step size: when the rest of the system pushes a mesh into contact and the
//! contact's damping force (`c` times the approach rate) pushes it straight out again, the
//! deflection slides along the contact boundary (paper 000's fitted model at 4730.6 rpm:
//! an idler mesh held on its back flank while Newton cycled between open and closed at
//! every halving down to `h/64`). A step whose Newton iterations fail is then first
//! solved with the law made set-valued at its boundary (Filippov's convexification of
//! the jump): the worst element (then the next, at most [`MAX_PINNED`]) is held on its
//! nearest contact boundary and its force becomes the unknown, accepted only within the
//! law's two one-sided values there and at the same Newton tolerance. Only when that
//! fails is the step halved ([`NewmarkParams::boundary`] off: halving only). Such steps are counted ([`RunStats::boundary_steps`]).

use nalgebra::{DMatrix, DVector, Dyn, LU};

use super::contact_fraction::{self, FractionTerms};
use super::linalg::{
    bandwidth, components, permuted, reverse_cuthill_mckee, Band, BandRows, Blocks, SmallLu,
};
use super::mesh_law::{Excitation, MeshEval};
use super::system::{
    check_divergence, emit_between, emit_initial, flushed, whole_steps, Clock, Coupling,
    DivergenceCheck, Elem, Observer, RunStats, Sampling, SecondOrderSystem, State, StepEnds,
};
use super::{invalid, DynamicsError, Result};

/// The most elements a step pins at their contact boundary when its Newton iterations
/// find no root ([`Newmark`]'s module docs, "Boundary").
pub const MAX_PINNED: usize = 3;

/// How the constant effective stiffness is factorised.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LinearSolver {
    /// Band LU when the band is narrower than a quarter of the system, dense otherwise.
    #[default]
    Auto,
    /// Dense LU with partial pivoting, with `K^-1 [M C]` precomputed.
    Dense,
    /// Band LU without pivoting (falls back to dense if a pivot is tiny).
    Banded,
    /// One dense `K^-1 [M C]` per independent part of the linear system (the connected
    /// components of the pattern of `K + M + C`: shafts, and their axial, torsional and
    /// bending sets); `Auto` picks it for systems of at least [`BLOCKS_MIN_DOF`] DOF when
    /// its products cost fewer than [`BLOCKS_OVER_BAND`] times the band path's stored
    /// terms. Falls back to the band
    /// or dense path when a load is given as a function.
    Blocks,
}

/// The smallest system `Auto` takes the block path for. Below it a step is dominated
/// by the mesh laws, not the linear algebra, and the small shipped models (2-27 DOF)
/// keep the band path's results bit for bit.
pub const BLOCKS_MIN_DOF: usize = 64;

/// `false` when the environment variable `GEAR_NEWMARK_BLOCKS` is `off` (read once per
/// process): `Auto` then keeps the band path, as before the block path existed. It is
/// there to compare the two on a whole command, e.g. a sweep (tests/newmark_blocks.rs,
/// docs/performance.md); they agree to round-off.
fn blocks_from_env() -> bool {
    static CHOICE: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *CHOICE.get_or_init(|| std::env::var("GEAR_NEWMARK_BLOCKS").as_deref() != Ok("off"))
}

/// How many dense multiply-adds of [`LinearSolver::Blocks`] `Auto` accepts per stored
/// term of the band path (products and substitutions): the dense column products run
/// several times faster per term than the substitutions' chains of gathered, dependent
/// row sums (measured on paper 000's model, docs/performance.md, issue 16).
pub const BLOCKS_OVER_BAND: f64 = 2.5;

/// Newmark parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewmarkParams {
    /// `beta` (1/4: average acceleration, unconditionally stable, no numerical damping).
    pub beta: f64,
    /// `gamma` (1/2: second order, no numerical damping).
    pub gamma: f64,
    /// Relative tolerance on the residual of the projected Newton system.
    pub newton_tolerance: f64,
    /// Newton iterations allowed per step.
    pub max_iterations: usize,
    /// How the effective stiffness is factorised.
    pub linear_solver: LinearSolver,
    /// Whether `Auto` may take the block path ([`LinearSolver::Blocks`]) when it is
    /// cheaper than the band path (default: yes, unless the environment variable
    /// `GEAR_NEWMARK_BLOCKS` is `off`).
    pub blocks: bool,
    /// When a run counts as diverged.
    pub divergence: DivergenceCheck,
    /// How many times a step whose Newton iterations fail may be halved (0: never).
    pub max_halvings: u32,
    /// Try a reverse Cuthill-McKee ordering when the natural one is not banded (Auto only).
    pub reorder: bool,
    /// Weight the damping of a law that damps in contact only by the fraction of the
    /// step spent in contact (the crossing located on the deflection taken linear over
    /// the step), which makes the step map continuous (`contact_fraction` module; what
    /// shooting uses). Default `false`: the plain step of `simulate` and `sweep`.
    pub contact_fraction_damping: bool,
    /// Whether a step whose Newton iterations fail is first solved with the worst meshes
    /// held on their contact boundary (module docs, "Boundary"; default yes). Off: only
    /// halving, as before session 10 (to compare).
    pub boundary: bool,
}

impl Default for NewmarkParams {
    fn default() -> Self {
        Self {
            beta: 0.25,
            gamma: 0.5,
            newton_tolerance: 1e-12,
            max_iterations: 50,
            linear_solver: LinearSolver::Auto,
            blocks: blocks_from_env(),
            divergence: DivergenceCheck::default(),
            max_halvings: 6,
            reorder: true,
            contact_fraction_damping: false,
            boundary: true,
        }
    }
}

impl NewmarkParams {
    /// Average acceleration (trapezoidal rule): `beta = 1/4`, `gamma = 1/2`.
    pub fn average_acceleration() -> Self {
        Self::default()
    }

    /// Linear acceleration: `beta = 1/6`, `gamma = 1/2` (conditionally stable).
    pub fn linear_acceleration() -> Self {
        Self {
            beta: 1.0 / 6.0,
            ..Self::default()
        }
    }
}

enum Linear {
    Band {
        /// The factorised effective stiffness (set-up solves).
        khat: Band,
        /// `perm[k]`: the caller's index of unknown `k` of the band order (`None`: identity).
        perm: Option<Vec<usize>>,
        /// `khat`'s factors, `M` and `C` row by row on their non-zeros, for the step.
        rows: Box<BandRows>,
    },
    Blocks {
        blocks: Box<Blocks>,
        /// `K^-1 b_j` for each load term, on its non-zeros.
        kinv_loads: Vec<Coupling>,
    },
    Dense {
        /// `K^-1 [M C]`, `n x 2n`.
        kinv_mc: DMatrix<f64>,
        /// `K^-1 b_j` for each load term.
        kinv_loads: Vec<DVector<f64>>,
        lu: LU<f64, Dyn, Dyn>,
    },
}

impl Linear {
    fn solve(&self, b: &mut DVector<f64>) {
        match self {
            Linear::Band {
                khat, perm: None, ..
            } => khat.solve(b.as_mut_slice()),
            Linear::Band {
                khat,
                perm: Some(p),
                ..
            } => {
                // Setup only (allocates).
                let mut x: Vec<f64> = p.iter().map(|&i| b[i]).collect();
                khat.solve(&mut x);
                for (k, &i) in p.iter().enumerate() {
                    b[i] = x[k];
                }
            }
            Linear::Blocks { blocks, .. } => blocks.solve(b.as_mut_slice()),
            Linear::Dense { lu, .. } => {
                lu.solve_mut(b);
            }
        }
    }
}

/// What the contact residual of a step reads: the elements, their excitations, the
/// projected compliance `P` with friction (`pe`, row-major), the displacements without
/// contact `u*`, the predictor parts `s` and the Newmark factor `a1`.
struct ResidualInputs<'s, 'a> {
    elems: &'s [Elem<'a>],
    tilt_row: &'s [Option<usize>],
    row_owner: &'s [usize],
    exc: &'s [Excitation],
    pe: &'s [f64],
    ustar: &'s [f64],
    s: &'s [f64],
    a1: f64,
    /// Per element, its deflection at the step's start when its damping is weighted by
    /// the step's contact fraction (`contact_fraction`), else NaN; `None`: no weighting.
    start: Option<&'s [f64]>,
}

/// What it writes: the forces `f`, their derivatives `df` (dF/du), `dx` (dF/dw) and
/// `dg` (dM/dw), the residual `g` and each element's evaluation.
struct ResidualOutputs<'s> {
    f: &'s mut [f64],
    df: &'s mut [f64],
    dx: &'s mut [f64],
    dg: &'s mut [f64],
    g: &'s mut [f64],
    evals: &'s mut [MeshEval],
    fraction: &'s mut [FractionTerms],
}

/// The Newmark integrator for one system and one step; see the module documentation.
pub struct Newmark<'a> {
    sys: &'a SecondOrderSystem,
    pub(super) elems: Vec<Elem<'a>>,
    h: f64,
    c: [f64; 8],
    params: NewmarkParams,
    linear: Linear,
    mass_lu: LU<f64, Dyn, Dyn>,
    limit: f64,
    // Rows of the projected system: the elements (meshes, clearances), then the tilt
    // coordinates of the meshes with a tilt part. `tilt_row[i]`: the row of element `i`'s
    // tilt coordinate; `row_owner[r - m]`: the element of tilt row `r`.
    pub(super) rows: usize,
    pub(super) tilt_row: Vec<Option<usize>>,
    pub(super) row_owner: Vec<usize>,
    // Per element, K^-1 of H, of the friction direction and of the friction arm direction;
    // per tilt row, K^-1 G; on their non-zeros (the parts of the linear system the
    // element couples), so the Woodbury correction touches only those DOFs.
    pub(super) y_h: Vec<Coupling>,
    pub(super) y_g: Vec<Coupling>,
    pub(super) y_f: Vec<Option<Coupling>>,
    pub(super) y_fa: Vec<Option<Coupling>>,
    /// Whether an element has friction (else `pe` is `p_h`, set once).
    friction: bool,
    /// Work of the block products ([`Blocks::mul_add`]).
    block_work: Vec<f64>,
    // Projections P (row j, column i) = H_j . y_i (G_j for tilt rows), row-major rows x rows;
    // the friction ones have zero tilt columns.
    pub(super) p_h: Vec<f64>,
    pub(super) p_f: Vec<f64>,
    pub(super) p_fa: Vec<f64>,
    // Work.
    a: DVector<f64>,
    /// `[tmp1; tmp2]` of the step (one vector: the products read both halves).
    tmp: DVector<f64>,
    qs: DVector<f64>,
    fbuf: DVector<f64>,
    q_prev: Vec<f64>,
    v_prev: Vec<f64>,
    bq: Vec<f64>,
    bv: Vec<f64>,
    exc: Vec<Excitation>,
    em: Vec<f64>,
    arm: Vec<f64>,
    pe: Vec<f64>,
    ustar: Vec<f64>,
    s: Vec<f64>,
    u: Vec<f64>,
    f: Vec<f64>,
    df: Vec<f64>,
    // Per element: dF/dw and dM/dw of the tilt part.
    dx: Vec<f64>,
    dg: Vec<f64>,
    g: Vec<f64>,
    ut: Vec<f64>,
    ft: Vec<f64>,
    dft: Vec<f64>,
    dxt: Vec<f64>,
    dgt: Vec<f64>,
    gt: Vec<f64>,
    du: Vec<f64>,
    jac: SmallLu,
    evals: Vec<MeshEval>,
    /// Per element with contact-fraction damping, its deflection at the step's start
    /// (NaN for the others); empty without it.
    d0: Vec<f64>,
    /// Per element, the contact-fraction terms of the last step's end point
    /// ([`FractionTerms::NONE`] without weighting): the tangent step reads them.
    pub(super) fraction: Vec<FractionTerms>,
    started: bool,
    newton_total: u64,
    /// The half-step integrator (built on the first Newton failure).
    sub: Option<Box<Newmark<'a>>>,
    /// Halvings of the grid step this integrator runs at (0 for the caller's).
    level: u32,
    subdivided: u64,
    deepest: u32,
    /// Steps solved with elements held on their contact boundary.
    on_boundary: u64,
}

impl<'a> Newmark<'a> {
    /// Prepares the integrator: checks the system, factorises `K^` and precomputes the
    /// low-rank parts. All allocation happens here.
    pub fn new(sys: &'a SecondOrderSystem, step: f64, params: NewmarkParams) -> Result<Self> {
        sys.validate()?;
        if !(step.is_finite() && step > 0.0) {
            return Err(invalid(
                "Newmark step",
                format!("it must be positive and finite, not {step}"),
            ));
        }
        let (beta, gamma) = (params.beta, params.gamma);
        if !(beta > 0.0 && beta.is_finite() && gamma.is_finite() && gamma >= 0.0) {
            return Err(invalid(
                "Newmark parameters",
                format!(
                    "beta must be positive and gamma non-negative (beta = {beta}, gamma = {gamma})"
                ),
            ));
        }
        let h = step;
        let c = [
            1.0 / (beta * h * h),
            gamma / (beta * h),
            1.0 / (beta * h),
            1.0 / (2.0 * beta) - 1.0,
            gamma / beta - 1.0,
            h / 2.0 * (gamma / beta - 2.0),
            h * (1.0 - gamma),
            gamma * h,
        ];
        let n = sys.ndof();
        let khat = &sys.stiffness + &sys.mass * c[0] + &sys.velocity * c[1];
        let mass_lu = sys.mass.clone().lu();
        if !mass_lu.is_invertible() {
            return Err(DynamicsError::MassNotPositiveDefinite);
        }
        let pattern = sys.stiffness.abs() + sys.mass.abs() + sys.velocity.abs();
        let (kl, ku) = bandwidth(&pattern);
        let narrow = |kl: usize, ku: usize| 4 * (kl + ku + 1) <= n;
        let mut perm = None;
        let banded = match params.linear_solver {
            LinearSolver::Dense => false,
            LinearSolver::Banded => true,
            // Blocks: the band (or dense) path is its fallback, chosen as for Auto.
            LinearSolver::Auto | LinearSolver::Blocks if narrow(kl, ku) => true,
            LinearSolver::Auto | LinearSolver::Blocks if params.reorder && n > 1 => {
                let p = reverse_cuthill_mckee(&pattern);
                let (pkl, pku) = bandwidth(&permuted(&pattern, &p));
                // Reordered: worth it when the band step (two band products and one
                // band solve, about 4 n (kl + ku + 1) flops) costs less than half the
                // dense one (the n x 2n product with K^-1 [M C], 4 n^2 flops).
                if narrow(pkl, pku) || 2 * (pkl + pku + 1) <= n {
                    perm = Some(p);
                    true
                } else {
                    false
                }
            }
            LinearSolver::Auto | LinearSolver::Blocks => false,
        };
        let mut linear = None;
        if banded {
            let pm = |a: &DMatrix<f64>| match &perm {
                Some(p) => permuted(a, p),
                None => a.clone(),
            };
            let (khat_p, mass_p, vel_p) = (pm(&khat), pm(&sys.mass), pm(&sys.velocity));
            let (kl, ku) = bandwidth(&(khat_p.abs() + mass_p.abs() + vel_p.abs()));
            let mut kb = Band::from_dense(&khat_p, kl, ku);
            if kb.factor() {
                // M and C each keep their own band (a lumped M is diagonal).
                let (mkl, mku) = bandwidth(&mass_p);
                let (ckl, cku) = bandwidth(&vel_p);
                let (mb, cb) = (
                    Band::from_dense(&mass_p, mkl, mku),
                    Band::from_dense(&vel_p, ckl, cku),
                );
                // The step runs on the non-zeros only: even a chain of full 6x6 node
                // blocks leaves the band of M and C partly empty (measured: 9.2 -> 7.9 us
                // per step on `synthetic::chain(33, 10)`, 10.8 -> 7.3 us on the
                // split-torque model; docs/performance.md).
                let rows = Box::new(BandRows::new(&kb, &mb, &cb, perm.as_deref()));
                linear = Some(Linear::Band {
                    khat: kb,
                    perm: perm.clone(),
                    rows,
                });
            }
        }
        // Blocks: asked for, or cheaper than the band rows found above.
        let blocks_wanted = sys.load.custom.is_none()
            && match (params.linear_solver, &linear) {
                (LinearSolver::Blocks, _) => true,
                (LinearSolver::Auto, Some(Linear::Band { rows, .. }))
                    if params.blocks && n >= BLOCKS_MIN_DOF =>
                {
                    let parts = components(&pattern);
                    let dense: usize = parts.iter().map(|p| 2 * p.len() * p.len()).sum();
                    parts.len() > 1 && (dense as f64) <= BLOCKS_OVER_BAND * rows.terms() as f64
                }
                _ => false,
            };
        if blocks_wanted {
            let parts = components(&pattern);
            if let Some(blocks) = Blocks::new(&khat, &sys.mass, &sys.velocity, &parts) {
                let kinv_loads = sys
                    .load
                    .terms
                    .iter()
                    .map(|t| {
                        let mut b = t.coupling.to_dense(n);
                        blocks.solve(b.as_mut_slice());
                        Coupling::dense(b.as_slice())
                    })
                    .collect();
                linear = Some(Linear::Blocks {
                    blocks: Box::new(blocks),
                    kinv_loads,
                });
            }
        }
        let linear = match linear {
            Some(l) => l,
            None => {
                let lu = khat.clone().lu();
                if !lu.is_invertible() {
                    return Err(DynamicsError::SingularEffectiveStiffness { step: h });
                }
                let mut mc = DMatrix::zeros(n, 2 * n);
                mc.columns_mut(0, n).copy_from(&sys.mass);
                mc.columns_mut(n, n).copy_from(&sys.velocity);
                let kinv_mc = lu
                    .solve(&mc)
                    .ok_or(DynamicsError::SingularEffectiveStiffness { step: h })?;
                let kinv_loads = sys
                    .load
                    .terms
                    .iter()
                    .map(|t| {
                        let mut b = t.coupling.to_dense(n);
                        lu.solve_mut(&mut b);
                        b
                    })
                    .collect();
                Linear::Dense {
                    kinv_mc,
                    kinv_loads,
                    lu,
                }
            }
        };
        let solve_setup = |b: &mut DVector<f64>| linear.solve(b);
        let elems = sys.elements();
        let m = elems.len();
        let mut y_h = Vec::with_capacity(m);
        let mut y_f = Vec::with_capacity(m);
        let mut y_fa = Vec::with_capacity(m);
        for e in &elems {
            let mut y = e.h.to_dense(n);
            solve_setup(&mut y);
            y_h.push(y);
            y_f.push(e.friction.map(|f| {
                let mut y = f.direction.to_dense(n);
                solve_setup(&mut y);
                y
            }));
            y_fa.push(e.friction.and_then(|f| f.arm.as_ref()).map(|a| {
                let mut y = a.direction.to_dense(n);
                solve_setup(&mut y);
                y
            }));
        }
        let mut tilt_row = vec![None; m];
        let mut row_owner = Vec::new();
        let mut y_g = Vec::new();
        for (i, e) in elems.iter().enumerate() {
            if let Some(g) = e.tilt {
                tilt_row[i] = Some(m + row_owner.len());
                row_owner.push(i);
                let mut y = g.to_dense(n);
                solve_setup(&mut y);
                y_g.push(y);
            }
        }
        let rows = m + row_owner.len();
        let row_coupling = |j: usize| match j.checked_sub(m) {
            None => elems[j].h,
            Some(r) => elems[row_owner[r]].tilt.unwrap_or(elems[row_owner[r]].h),
        };
        let mut p_h = vec![0.0; rows * rows];
        let mut p_f = vec![0.0; rows * rows];
        let mut p_fa = vec![0.0; rows * rows];
        for j in 0..rows {
            let cj = row_coupling(j);
            for i in 0..rows {
                if i >= m {
                    p_h[j * rows + i] = cj.dot(y_g[i - m].as_slice());
                    continue;
                }
                p_h[j * rows + i] = cj.dot(y_h[i].as_slice());
                if let Some(y) = &y_f[i] {
                    p_f[j * rows + i] = cj.dot(y.as_slice());
                }
                if let Some(y) = &y_fa[i] {
                    p_fa[j * rows + i] = cj.dot(y.as_slice());
                }
            }
        }
        let limit = sys.deflection_limit(&params.divergence);
        let sparse = |y: &DVector<f64>| Coupling::dense(y.as_slice());
        let friction = elems.iter().any(|e| e.friction.is_some());
        let block_work = match &linear {
            Linear::Blocks { blocks, .. } => vec![0.0; blocks.work_len()],
            _ => Vec::new(),
        };
        Ok(Self {
            sys,
            elems,
            h,
            c,
            params,
            linear,
            mass_lu,
            limit,
            rows,
            tilt_row,
            row_owner,
            y_h: y_h.iter().map(sparse).collect(),
            y_g: y_g.iter().map(sparse).collect(),
            y_f: y_f.iter().map(|y| y.as_ref().map(sparse)).collect(),
            y_fa: y_fa.iter().map(|y| y.as_ref().map(sparse)).collect(),
            friction,
            block_work,
            pe: p_h.clone(),
            p_h,
            p_f,
            p_fa,
            a: DVector::zeros(n),
            tmp: DVector::zeros(2 * n),
            qs: DVector::zeros(n),
            fbuf: DVector::zeros(n),
            q_prev: vec![0.0; n],
            v_prev: vec![0.0; n],
            bq: vec![0.0; n],
            bv: vec![0.0; n],
            exc: vec![Excitation::default(); m],
            em: vec![0.0; m],
            arm: vec![0.0; m],
            ustar: vec![0.0; rows],
            s: vec![0.0; rows],
            u: vec![0.0; rows],
            f: vec![0.0; rows],
            df: vec![0.0; m],
            dx: vec![0.0; m],
            dg: vec![0.0; m],
            g: vec![0.0; rows],
            ut: vec![0.0; rows],
            ft: vec![0.0; rows],
            dft: vec![0.0; m],
            dxt: vec![0.0; m],
            dgt: vec![0.0; m],
            gt: vec![0.0; rows],
            du: vec![0.0; rows],
            jac: SmallLu::new(rows),
            evals: vec![MeshEval::default(); m],
            d0: if params.contact_fraction_damping {
                vec![f64::NAN; m]
            } else {
                Vec::new()
            },
            fraction: vec![FractionTerms::NONE; m],
            started: false,
            newton_total: 0,
            sub: None,
            level: 0,
            subdivided: 0,
            deepest: 0,
            on_boundary: 0,
        })
    }

    /// The step size.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// `out <- K^-1 (M t1 + C t2)` with the factorised effective stiffness, `t12` holding
    /// `t1` then `t2` (the linear part of a step without loads; the tangent steps of
    /// [`super::tangent`] push their columns through it). Allocation-free.
    /// `work` is at least [`Self::mc_work_len`] long (the block path's products).
    pub(super) fn solve_mc(&self, t12: &[f64], out: &mut [f64], work: &mut [f64]) {
        match &self.linear {
            Linear::Band { rows, .. } => {
                out.fill(0.0);
                rows.solve_with(t12, out);
            }
            Linear::Blocks { blocks, .. } => {
                out.fill(0.0);
                blocks.mul_add(t12, out, work);
            }
            Linear::Dense { kinv_mc, .. } => {
                let n = out.len();
                let t = nalgebra::DVectorView::from_slice(t12, 2 * n);
                let mut o = nalgebra::DVectorViewMut::from_slice(out, n);
                o.gemv(1.0, kinv_mc, &t, 0.0);
            }
        }
    }

    /// The length of the work buffer [`Self::solve_mc`] needs.
    pub(super) fn mc_work_len(&self) -> usize {
        match &self.linear {
            Linear::Blocks { blocks, .. } => blocks.work_len(),
            _ => 0,
        }
    }

    /// Whether the effective stiffness uses the band solver.
    pub fn is_banded(&self) -> bool {
        matches!(self.linear, Linear::Band { .. })
    }

    /// Whether the linear step runs as one dense product per independent part
    /// ([`LinearSolver::Blocks`]).
    pub fn is_blocks(&self) -> bool {
        matches!(self.linear, Linear::Blocks { .. })
    }

    /// The sizes of the independent parts the block path runs on (`None` on another
    /// path).
    pub fn block_sizes(&self) -> Option<Vec<usize>> {
        match &self.linear {
            Linear::Blocks { blocks, .. } => Some(blocks.sizes()),
            _ => None,
        }
    }

    /// Whether the band solver runs on a reverse Cuthill-McKee ordering.
    pub fn is_reordered(&self) -> bool {
        matches!(self.linear, Linear::Band { perm: Some(_), .. })
    }

    /// Lower and upper bandwidth of the factorised effective stiffness (band path).
    pub fn band(&self) -> Option<(usize, usize)> {
        match &self.linear {
            Linear::Band { khat, .. } => Some(khat.bandwidths()),
            Linear::Blocks { .. } | Linear::Dense { .. } => None,
        }
    }

    /// Grid steps subdivided so far (since the last [`Newmark::run`]) and the deepest halving.
    pub fn subdivisions(&self) -> (u64, u32) {
        (self.subdivided, self.deepest)
    }

    /// The acceleration consistent with the current state (after [`Newmark::start`]).
    pub fn acceleration(&self) -> &DVector<f64> {
        &self.a
    }

    /// The meshes and clearances as evaluated at the end of the last step (meshes first).
    pub fn last_evaluations(&self) -> &[MeshEval] {
        &self.evals
    }

    /// Computes the initial acceleration from the equations of motion at `state`.
    pub fn start(&mut self, state: &State) -> Result<()> {
        let n = self.sys.ndof();
        state.check_dimension(n)?;
        check_divergence(
            &self.elems,
            state.t,
            state.q.as_slice(),
            state.v.as_slice(),
            self.limit,
        )?;
        let sys = self.sys;
        self.a.fill(0.0);
        sys.load.add_to(state.t, self.a.as_mut_slice());
        self.a.gemv(-1.0, &sys.velocity, &state.v, 1.0);
        self.a.gemv(-1.0, &sys.stiffness, &state.q, 1.0);
        self.fbuf.fill(0.0);
        sys.add_nonlinear_force(
            state.t,
            state.q.as_slice(),
            state.v.as_slice(),
            self.fbuf.as_mut_slice(),
        );
        self.a -= &self.fbuf;
        self.mass_lu.solve_mut(&mut self.a);
        self.started = true;
        Ok(())
    }

    /// One step from `state` (advanced in place). Call [`Newmark::start`] first. A step
    /// whose Newton iterations fail is replaced by two half steps (module docs).
    pub fn step(&mut self, state: &mut State) -> Result<()> {
        match self.step_once(state) {
            Err(DynamicsError::NewtonFailed { .. }) if self.level < self.params.max_halvings => {
                self.halve(state)
            }
            r => r,
        }
    }

    fn halve(&mut self, state: &mut State) -> Result<()> {
        if self.sub.is_none() {
            let mut s = Newmark::new(self.sys, 0.5 * self.h, self.params)?;
            s.level = self.level + 1;
            self.sub = Some(Box::new(s));
        }
        let t1 = state.t + self.h;
        let Some(sub) = self.sub.as_deref_mut() else {
            unreachable!()
        };
        sub.a.copy_from(&self.a);
        sub.started = true;
        let n0 = sub.newton_total;
        sub.step(state)?;
        sub.step(state)?;
        state.t = t1;
        self.a.copy_from(&sub.a);
        self.evals.copy_from_slice(&sub.evals);
        self.fraction.copy_from_slice(&sub.fraction);
        self.newton_total += sub.newton_total - n0;
        self.on_boundary += std::mem::take(&mut sub.on_boundary);
        // Count steps of this level; nested halvings only deepen.
        self.subdivided += 1;
        self.deepest = self.deepest.max(sub.level).max(sub.deepest);
        Ok(())
    }

    fn step_once(&mut self, state: &mut State) -> Result<()> {
        if !self.started {
            return Err(invalid(
                "Newmark run",
                "start() must be called before step()",
            ));
        }
        let c = self.c;
        let t1 = state.t + self.h;
        let n = self.sys.ndof();
        // tmp1 = a0 q + a2 v + a3 a ; tmp2 = a1 q + a4 v + a5 a.
        {
            let (q, v, a) = (state.q.as_slice(), state.v.as_slice(), self.a.as_slice());
            let (t1s, t2s) = self.tmp.as_mut_slice().split_at_mut(n);
            for i in 0..n {
                t1s[i] = c[0] * q[i] + c[2] * v[i] + c[3] * a[i];
                t2s[i] = c[1] * q[i] + c[4] * v[i] + c[5] * a[i];
            }
        }
        // q* = K^-1 (f(t1) + M tmp1 + C tmp2).
        match &self.linear {
            Linear::Band { rows, .. } => {
                let qs = self.qs.as_mut_slice();
                qs.fill(0.0);
                self.sys.load.add_to(t1, qs);
                rows.solve_with(self.tmp.as_slice(), qs);
            }
            Linear::Blocks { blocks, kinv_loads } => {
                let qs = self.qs.as_mut_slice();
                qs.fill(0.0);
                for (term, y) in self.sys.load.terms.iter().zip(kinv_loads) {
                    y.axpy(term.value(t1), qs);
                }
                blocks.mul_add(self.tmp.as_slice(), qs, &mut self.block_work);
            }
            Linear::Dense {
                kinv_mc,
                kinv_loads,
                lu,
            } => {
                self.qs.gemv(1.0, kinv_mc, &self.tmp, 0.0);
                for (term, y) in self.sys.load.terms.iter().zip(kinv_loads) {
                    self.qs.axpy(term.value(t1), y, 1.0);
                }
                if let Some(custom) = &self.sys.load.custom {
                    self.fbuf.fill(0.0);
                    custom(t1, self.fbuf.as_mut_slice());
                    lu.solve_mut(&mut self.fbuf);
                    self.qs += &self.fbuf;
                }
            }
        }
        let m = self.elems.len();
        if m > 0 {
            self.solve_contacts(t1, state)?;
            // q1 = q* - sum_i F_i (y_h + em (y_f + arm y_fa)).
            // On the non-zeros of each column: the same sums as a dense `axpy` (a skipped
            // zero term changes no sum but the sign of a zero, which the update below
            // flushes to +0).
            let qs = self.qs.as_mut_slice();
            for i in 0..m {
                let fi = self.f[i];
                if fi == 0.0 {
                    continue;
                }
                self.y_h[i].axpy(-fi, qs);
                if let Some(y) = &self.y_f[i] {
                    y.axpy(-fi * self.em[i], qs);
                }
                if let Some(y) = &self.y_fa[i] {
                    y.axpy(-fi * self.em[i] * self.arm[i], qs);
                }
            }
            for (r, y) in self.y_g.iter().enumerate() {
                let fr = self.f[m + r];
                if fr != 0.0 {
                    y.axpy(-fr, qs);
                }
            }
        }
        // a1 = a0 q1 - tmp1, v1 = a1 q1 - tmp2, with tiny entries flushed
        // ([`super::system::flush_tiny`]: decayed DOF would otherwise turn subnormal).
        {
            let q1 = self.qs.as_slice();
            let (t1s, t2s) = self.tmp.as_slice().split_at(n);
            let a = self.a.as_mut_slice();
            let v = state.v.as_mut_slice();
            let q = state.q.as_mut_slice();
            for i in 0..n {
                a[i] = flushed(c[0] * q1[i] - t1s[i]);
                v[i] = flushed(c[1] * q1[i] - t2s[i]);
                q[i] = flushed(q1[i]);
            }
        }
        state.t = t1;
        check_divergence(
            &self.elems,
            t1,
            state.q.as_slice(),
            state.v.as_slice(),
            self.limit,
        )
    }

    /// Evaluates every element at projected displacements `u` (tilt coordinates in the
    /// rows after the elements) into `f`, the derivatives `df` (dF/du), `dx` (dF/dw =
    /// dM/du) and `dg` (dM/dw), and the residual `g = u + P F - u*`; returns
    /// `max_j |g_j| / scale_j`.
    fn residual(inputs: &ResidualInputs<'_, '_>, u: &[f64], out: ResidualOutputs<'_>) -> f64 {
        let &ResidualInputs {
            elems,
            tilt_row,
            exc,
            s,
            a1,
            start,
            ..
        } = inputs;
        let ResidualOutputs {
            f,
            df,
            dx,
            dg,
            g,
            evals,
            fraction,
        } = out;
        let m = elems.len();
        for i in 0..m {
            let mut ev = match tilt_row[i] {
                None => elems[i].law.force(&exc[i], u[i], a1 * u[i] - s[i]),
                Some(r) => {
                    let (ev, tl) = elems[i]
                        .law
                        .force_tilt(&exc[i], u[i], u[r], a1 * u[i] - s[i]);
                    dx[i] = tl.cross_stiffness;
                    dg[i] = tl.tilt_stiffness;
                    f[r] = tl.moment;
                    ev
                }
            };
            let d0 = start.map_or(f64::NAN, |d| d[i]);
            let terms = if d0.is_nan() {
                FractionTerms::NONE
            } else {
                contact_fraction::reweight(elems[i].law, &mut ev, d0)
            };
            f[i] = ev.force;
            df[i] = ev.tangent_stiffness + a1 * ev.tangent_damping + terms.d_end;
            evals[i] = ev;
            fraction[i] = terms;
        }
        Self::residual_rows(inputs, u, f, g)
    }

    /// The residual rows `g = u + P F - u*` at given forces `f`; returns
    /// `max_j |g_j| / scale_j`.
    fn residual_rows(inputs: &ResidualInputs<'_, '_>, u: &[f64], f: &[f64], g: &mut [f64]) -> f64 {
        let &ResidualInputs {
            elems,
            row_owner,
            exc,
            pe,
            ustar,
            ..
        } = inputs;
        let m = elems.len();
        let rows = u.len();
        let mut worst = 0.0f64;
        for j in 0..rows {
            let mut r = u[j] - ustar[j];
            let row = &pe[j * rows..(j + 1) * rows];
            for i in 0..rows {
                r += row[i] * f[i];
            }
            g[j] = r;
            let owner = if j < m { j } else { row_owner[j - m] };
            let scale = u[j].abs()
                + ustar[j].abs()
                + elems[owner].law.half_backlash()
                + exc[owner].error.abs();
            let rel = if r == 0.0 {
                0.0
            } else if scale > 0.0 {
                r.abs() / scale
            } else {
                f64::INFINITY
            };
            worst = worst.max(rel);
        }
        worst
    }

    fn solve_contacts(&mut self, t1: f64, state: &State) -> Result<()> {
        let m = self.elems.len();
        let a1 = self.c[1];
        let h = self.h;
        let n = self.sys.ndof();
        for i in 0..m {
            let e = &self.elems[i];
            self.exc[i] = e.law.excitation(t1);
            let (em, arm) = match e.friction {
                Some(fr) => fr.factors(self.exc[i].theta),
                None => (0.0, 0.0),
            };
            self.em[i] = em;
            self.arm[i] = arm;
            self.ustar[i] = e.h.dot(self.qs.as_slice());
            self.s[i] = e.h.dot(&self.tmp.as_slice()[n..]);
            if !self.d0.is_empty() && contact_fraction::applies(e.law) {
                self.d0[i] = e.h.dot(state.q.as_slice()) - e.law.excitation(state.t).error;
            }
            // Predictor: Taylor expansion of the last state.
            self.u[i] = e.h.dot(state.q.as_slice())
                + h * e.h.dot(state.v.as_slice())
                + 0.5 * h * h * e.h.dot(self.a.as_slice());
            if let (Some(r), Some(g)) = (self.tilt_row[i], e.tilt) {
                self.ustar[r] = g.dot(self.qs.as_slice());
                self.s[r] = g.dot(&self.tmp.as_slice()[n..]);
                self.u[r] = g.dot(state.q.as_slice())
                    + h * g.dot(state.v.as_slice())
                    + 0.5 * h * h * g.dot(self.a.as_slice());
            }
        }
        let rows = self.rows;
        // Without friction `pe` is `p_h` (set at construction).
        if self.friction {
            let p = [&self.p_h[..], &self.p_f[..], &self.p_fa[..]];
            projection_with_friction(p, (m, rows), &self.em, &self.arm, &mut self.pe);
        }
        let tol = self.params.newton_tolerance;
        let inputs = ResidualInputs {
            elems: &self.elems,
            tilt_row: &self.tilt_row,
            row_owner: &self.row_owner,
            exc: &self.exc,
            pe: &self.pe,
            ustar: &self.ustar,
            s: &self.s,
            a1,
            start: (!self.d0.is_empty()).then_some(&self.d0[..]),
        };
        let mut norm = Self::residual(
            &inputs,
            &self.u,
            ResidualOutputs {
                f: &mut self.f,
                df: &mut self.df,
                dx: &mut self.dx,
                dg: &mut self.dg,
                g: &mut self.g,
                evals: &mut self.evals,
                fraction: &mut self.fraction,
            },
        );
        let mut it = 0;
        let mut failed = false;
        while norm > tol {
            if it >= self.params.max_iterations {
                failed = true;
                break;
            }
            it += 1;
            // Jacobian I + P D, D = dF/du: diagonal, with the symmetric 2x2 block
            // [[df, dx], [dx, dg]] of a mesh and its tilt row.
            for j in 0..rows {
                let pj = &self.pe[j * rows..(j + 1) * rows];
                for i in 0..m {
                    let mut v = pj[i] * self.df[i];
                    if let Some(r) = self.tilt_row[i] {
                        v += pj[r] * self.dx[i];
                        self.jac.a[j * rows + r] = pj[i] * self.dx[i]
                            + pj[r] * self.dg[i]
                            + if r == j { 1.0 } else { 0.0 };
                    }
                    self.jac.a[j * rows + i] = v + if i == j { 1.0 } else { 0.0 };
                }
            }
            if !self.jac.factor() {
                failed = true;
                break;
            }
            for j in 0..rows {
                self.du[j] = -self.g[j];
            }
            self.jac.solve(&mut self.du);
            // Backtracking line search on the scaled residual.
            let mut lam = 1.0;
            loop {
                for j in 0..rows {
                    self.ut[j] = self.u[j] + lam * self.du[j];
                }
                let nt = Self::residual(
                    &inputs,
                    &self.ut,
                    ResidualOutputs {
                        f: &mut self.ft,
                        df: &mut self.dft,
                        dx: &mut self.dxt,
                        dg: &mut self.dgt,
                        g: &mut self.gt,
                        evals: &mut self.evals,
                        fraction: &mut self.fraction,
                    },
                );
                if nt <= (1.0 - 1e-4 * lam) * norm || lam < 1e-3 || nt <= tol {
                    std::mem::swap(&mut self.u, &mut self.ut);
                    std::mem::swap(&mut self.f, &mut self.ft);
                    std::mem::swap(&mut self.df, &mut self.dft);
                    std::mem::swap(&mut self.dx, &mut self.dxt);
                    std::mem::swap(&mut self.dg, &mut self.dgt);
                    std::mem::swap(&mut self.g, &mut self.gt);
                    norm = nt;
                    break;
                }
                lam *= 0.5;
            }
        }
        self.newton_total += it as u64;
        if failed {
            if self.params.boundary && self.solve_on_boundary() {
                self.on_boundary += 1;
                return Ok(());
            }
            let worst = (0..rows)
                .max_by(|&x, &y| self.g[x].abs().total_cmp(&self.g[y].abs()))
                .unwrap_or(0);
            let worst = if worst < m {
                worst
            } else {
                self.row_owner[worst - m]
            };
            return Err(DynamicsError::NewtonFailed {
                time: t1,
                mesh: self.elems[worst].name.to_string(),
                iterations: it,
            });
        }
        Ok(())
    }

    /// The step equation when Newton fails because it has no root: a law whose force jumps
    /// at its contact boundary (damping only in contact) leaves no deflection where
    /// `u + P F(u) = u*` holds when the rest of the system pushes a mesh into contact and
    /// the contact's damping force pushes it out again. The solution is then the one of
    /// the law made set-valued at its boundary (Filippov's convexification): the
    /// deflection stays on the boundary and the force takes the value between the open
    /// and the closed side's that the step equation asks for. Pins, one by one (at most
    /// [`MAX_PINNED`]), the element with the largest residual at its nearest contact
    /// boundary, solves by Newton for the other elements' deflections and the pinned ones'
    /// forces, and accepts when the residual meets the Newton tolerance and every pinned
    /// force lies between its law's two one-sided values. Elements with a tilt part, or
    /// without backlash, are not pinned. Allocates (it runs only after a failure).
    fn solve_on_boundary(&mut self) -> bool {
        let (m, rows) = (self.elems.len(), self.rows);
        if rows != m {
            return false;
        }
        let tol = self.params.newton_tolerance;
        // pinned[i]: the boundary deflection (u) element i is held at; x: the unknowns
        // (u of a free element, F of a pinned one).
        let mut pinned: Vec<Option<f64>> = vec![None; m];
        let mut x = self.u.clone();
        let mut xt = x.clone();
        for _ in 0..MAX_PINNED.min(m) {
            let next = (0..m)
                .filter(|&i| pinned[i].is_none() && self.elems[i].law.half_backlash() > 0.0)
                .max_by(|&a, &b| self.g[a].abs().total_cmp(&self.g[b].abs()));
            let Some(j) = next else {
                return false;
            };
            let b = self.elems[j].law.half_backlash();
            let err = self.exc[j].error;
            pinned[j] = Some(err + if self.u[j] - err >= 0.0 { b } else { -b });
            x[j] = self.f[j];
            let mut norm = self.pinned_residual(&pinned, &x);
            let mut it = 0;
            while norm > tol && it < self.params.max_iterations {
                it += 1;
                // Columns: d g / d u_i = e_i + P_i dF_i/du_i (free), P_i (pinned force).
                for jj in 0..rows {
                    let pj = &self.pe[jj * rows..(jj + 1) * rows];
                    for i in 0..m {
                        self.jac.a[jj * rows + i] = match pinned[i] {
                            Some(_) => pj[i],
                            None => pj[i] * self.df[i] + if i == jj { 1.0 } else { 0.0 },
                        };
                    }
                }
                if !self.jac.factor() {
                    break;
                }
                for jj in 0..rows {
                    self.du[jj] = -self.g[jj];
                }
                self.jac.solve(&mut self.du);
                let mut lam = 1.0;
                loop {
                    for i in 0..m {
                        xt[i] = x[i] + lam * self.du[i];
                    }
                    let nt = self.pinned_residual(&pinned, &xt);
                    if nt <= (1.0 - 1e-4 * lam) * norm || lam < 1e-3 || nt <= tol {
                        std::mem::swap(&mut x, &mut xt);
                        norm = nt;
                        break;
                    }
                    lam *= 0.5;
                }
            }
            self.newton_total += it as u64;
            if norm > tol {
                continue;
            }
            // Evaluated at x: every pinned force must lie between its law's one-sided
            // values at the boundary.
            let _ = self.pinned_residual(&pinned, &x);
            let mut inside = true;
            for i in 0..m {
                let Some(ub) = pinned[i] else { continue };
                let (open, closed) = self.one_sided(i, ub);
                let (lo, hi) = (open.force.min(closed.force), open.force.max(closed.force));
                let slack = 1e-9 * (lo.abs() + hi.abs());
                if x[i] < lo - slack || x[i] > hi + slack {
                    inside = false;
                    break;
                }
                self.f[i] = x[i];
                self.evals[i] = MeshEval {
                    force: x[i],
                    ..closed
                };
            }
            return inside;
        }
        false
    }

    /// Evaluates the elements at the deflections of `x` (a pinned element at its boundary,
    /// with the force of `x`) into `u`, `f`, `df`, `g` and `evals`; returns the scaled
    /// residual as [`Self::residual`] does.
    fn pinned_residual(&mut self, pinned: &[Option<f64>], x: &[f64]) -> f64 {
        for (i, p) in pinned.iter().enumerate() {
            self.u[i] = p.unwrap_or(x[i]);
        }
        let inputs = ResidualInputs {
            elems: &self.elems,
            tilt_row: &self.tilt_row,
            row_owner: &self.row_owner,
            exc: &self.exc,
            pe: &self.pe,
            ustar: &self.ustar,
            s: &self.s,
            a1: self.c[1],
            start: (!self.d0.is_empty()).then_some(&self.d0[..]),
        };
        Self::residual(
            &inputs,
            &self.u,
            ResidualOutputs {
                f: &mut self.f,
                df: &mut self.df,
                dx: &mut self.dx,
                dg: &mut self.dg,
                g: &mut self.g,
                evals: &mut self.evals,
                fraction: &mut self.fraction,
            },
        );
        for (i, p) in pinned.iter().enumerate() {
            if p.is_some() {
                self.f[i] = x[i];
            }
        }
        Self::residual_rows(&inputs, &self.u, &self.f, &mut self.g)
    }

    /// Element `i`'s law at deflection `ub` on its contact boundary, on the open side and
    /// on the closed side (a relative `1e-12` beyond it), at the step's velocity there.
    fn one_sided(&self, i: usize, ub: f64) -> (MeshEval, MeshEval) {
        let (law, x) = (&self.elems[i].law, &self.exc[i]);
        let rate = self.c[1] * ub - self.s[i];
        let edge = ub - x.error;
        let closed = ub + 1e-12 * edge;
        let open = ub - 1e-12 * edge;
        (law.force(x, open, rate), law.force(x, closed, rate))
    }

    /// Runs from `state` to `t_end` (a whole number of steps), handing samples to `obs`.
    pub fn run<O: Observer + ?Sized>(
        &mut self,
        state: &mut State,
        t_end: f64,
        sampling: &Sampling,
        obs: &mut O,
    ) -> Result<RunStats> {
        let t0 = state.t;
        let steps = whole_steps(t0, t_end, self.h)?;
        let mut clock = Clock::new(sampling, t0, t_end)?;
        let mut stats = RunStats::default();
        self.start(state)?;
        self.newton_total = 0;
        self.subdivided = 0;
        self.deepest = 0;
        self.on_boundary = 0;
        emit_initial(
            &mut clock,
            t0,
            state.q.as_slice(),
            state.v.as_slice(),
            obs,
            &mut stats,
        );
        for k in 0..steps {
            self.q_prev.copy_from_slice(state.q.as_slice());
            self.v_prev.copy_from_slice(state.v.as_slice());
            let tp = state.t;
            self.step(state)?;
            // Time from the step count, not accumulated.
            state.t = t0 + (k + 1) as f64 * self.h;
            stats.steps += 1;
            let ends = StepEnds {
                t0: tp,
                t1: state.t,
                q0: &self.q_prev,
                v0: &self.v_prev,
                q1: state.q.as_slice(),
                v1: state.v.as_slice(),
            };
            let buffer = (&mut self.bq[..], &mut self.bv[..]);
            emit_between(&mut clock, &ends, buffer, obs, &mut stats);
        }
        stats.newton_iterations = self.newton_total;
        stats.subdivided_steps = self.subdivided;
        stats.max_halvings = self.deepest;
        stats.boundary_steps = self.on_boundary;
        Ok(stats)
    }
}

/// `P` with friction, `pe = p_h + em (p_f + arm p_fa)` in the elements' columns (the
/// first `m` of `rows`; the tilt columns have no friction part), row-major `rows x rows`, from
/// `[p_h, p_f, p_fa]` and each element's friction factor `em` and arm `arm`: what a
/// Newmark step and its tangent solve with.
pub(super) fn projection_with_friction(
    [p_h, p_f, p_fa]: [&[f64]; 3],
    (m, rows): (usize, usize),
    em: &[f64],
    arm: &[f64],
    pe: &mut [f64],
) {
    for j in 0..rows {
        for i in 0..rows {
            let k = j * rows + i;
            pe[k] = if i < m {
                p_h[k] + em[i] * (p_f[k] + arm[i] * p_fa[k])
            } else {
                p_h[k]
            };
        }
    }
}
