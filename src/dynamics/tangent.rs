//! Tangent steps (issue 13): the model's own fixed-step integrators ([`Rk4`], [`Newmark`])
//! advanced together with the sensitivity of the state to the start state, so that a
//! period of steps gives the monodromy matrix of the discrete map the integrator
//! actually computes (not of the continuous flow).
//!
//! Every mesh and clearance law is piecewise linear in its deflection (drive side, gap,
//! back side). Within one contact state the force is linear in `(q, v)`: its tangent is
//! `dF = k_t (H.dq + kx/k_t G.dq) + c_t H.dv` with the `k_t` and `c_t` of that state
//! ([`MeshEval::tangent_stiffness`], [`MeshEval::tangent_damping`]). The tangent of a step
//! uses the contact state of each element at each point the step evaluates the law
//! (every RK4 stage; the Newmark end point), which is the derivative of the step map
//! wherever no deflection sits exactly on a contact boundary.
//!
//! The tangent is carried as `2n x 2n` matrices `[dq; dv]` (and, for Newmark, the
//! acceleration's `da`) with respect to the start state `(q0, v0)`. The state itself is
//! advanced by the integrator's own `step`, so the orbit is bit for bit that of a
//! `simulate` or `sweep` run; the tangent re-evaluates the stages beside it.

use nalgebra::{Cholesky, DMatrix, DVector, Dyn};

use super::linalg::SmallLu;

use super::contact_fraction::FractionTerms;
use super::mesh_law::ContactState;
use super::newmark::{Newmark, NewmarkParams};
use super::rk::{Rk4, Rk4Options};
use super::system::{SecondOrderSystem, State};
use super::{DynamicsError, Result};

/// The linearisation of `M q'' + C q' + K q + N(t, q, v) = f(t)` at one point: the
/// tangent stiffness `K + dN/dq` and damping `C + dN/dv`.
pub(crate) struct Linearised {
    pub(crate) stiffness: DMatrix<f64>,
    pub(crate) damping: DMatrix<f64>,
}

impl Linearised {
    fn new(n: usize) -> Self {
        Self {
            stiffness: DMatrix::zeros(n, n),
            damping: DMatrix::zeros(n, n),
        }
    }

    /// The tangent of `sys` at `(t, q, v)`; `states` (one per mesh then clearance) receives
    /// the contact state of each element.
    pub(crate) fn at(
        &mut self,
        sys: &SecondOrderSystem,
        t: f64,
        q: &[f64],
        v: &[f64],
        states: &mut [ContactState],
    ) {
        self.stiffness.copy_from(&sys.stiffness);
        self.damping.copy_from(&sys.velocity);
        for (i, e) in sys.elements().iter().enumerate() {
            let x = e.law.excitation(t);
            let w = e.tilt.map_or(0.0, |g| g.dot(q));
            let (ev, tl) = e.law.force_tilt(&x, e.h.dot(q), w, e.h.dot(v));
            if let Some(s) = states.get_mut(i) {
                *s = ev.state;
            }
            // The generalized force is w_F F + G M with w_F = H + em (H_f + arm H_fa):
            // dF = k_t H.dq + kx G.dq + c_t H.dv, dM = kx H.dq + kg G.dq.
            let (em, arm) = e.friction.map_or((0.0, 0.0), |f| f.factors(x.theta));
            let mut force_dirs: Vec<(usize, f64)> = e.h.entries().collect();
            if let Some(f) = e.friction {
                force_dirs.extend(f.direction.entries().map(|(j, a)| (j, em * a)));
                if let Some(a) = &f.arm {
                    force_dirs.extend(a.direction.entries().map(|(j, b)| (j, em * arm * b)));
                }
            }
            for &(r, wr) in &force_dirs {
                for (c, hc) in e.h.entries() {
                    self.stiffness[(r, c)] += wr * ev.tangent_stiffness * hc;
                    self.damping[(r, c)] += wr * ev.tangent_damping * hc;
                }
                if let Some(g) = e.tilt {
                    for (c, gc) in g.entries() {
                        self.stiffness[(r, c)] += wr * tl.cross_stiffness * gc;
                    }
                }
            }
            if let Some(g) = e.tilt {
                for (r, gr) in g.entries() {
                    for (c, hc) in e.h.entries() {
                        self.stiffness[(r, c)] += gr * tl.cross_stiffness * hc;
                    }
                    for (c, gc) in g.entries() {
                        self.stiffness[(r, c)] += gr * tl.tilt_stiffness * gc;
                    }
                }
            }
        }
    }
}

/// The acceleration `M^-1 (f(t) - C v - K q - N(t, q, v))`.
fn acceleration(
    sys: &SecondOrderSystem,
    chol: &Cholesky<f64, Dyn>,
    t: f64,
    q: &[f64],
    v: &[f64],
) -> DVector<f64> {
    let n = q.len();
    let mut f = DVector::zeros(n);
    sys.external_force(t, f.as_mut_slice());
    let mut nl = vec![0.0; n];
    sys.add_nonlinear_force(t, q, v, &mut nl);
    let qv = DVector::from_column_slice(q);
    let vv = DVector::from_column_slice(v);
    f -= &sys.stiffness * qv + &sys.velocity * vv + DVector::from_vec(nl);
    chol.solve(&f)
}

/// A fixed-step integrator that also advances the tangent of its step map.
pub(crate) trait TangentStep {
    /// The start of a run at `state` with the tangent the identity.
    fn start(&mut self, state: &State) -> Result<()>;
    /// One step of the state (in place) and of the tangent.
    fn step(&mut self, state: &mut State) -> Result<()>;
    /// `d(q, v)_now / d(q0, v0)`, `2n x 2n`.
    fn tangent(&self) -> &DMatrix<f64>;
    /// The contact state of every element at the end of the last step.
    #[cfg(test)]
    fn contact(&self) -> &[ContactState];
}

/// [`Rk4`] with its tangent: the variational equation integrated with the same stages,
/// `dk_s = J(t_s, y_s) (X + c_s h dk_{s-1})`, `J = [[0, I], [-M^-1 K_t, -M^-1 C_t]]`.
pub(crate) struct Rk4Tangent<'a> {
    sys: &'a SecondOrderSystem,
    rk4: Rk4<'a>,
    chol: Cholesky<f64, Dyn>,
    h: f64,
    lin: Linearised,
    x: DMatrix<f64>,
    states: Vec<ContactState>,
}

impl<'a> Rk4Tangent<'a> {
    pub(crate) fn new(sys: &'a SecondOrderSystem, h: f64, options: Rk4Options) -> Result<Self> {
        let rk4 = Rk4::new(sys, h, options)?;
        let chol = Cholesky::new(sys.mass.clone()).ok_or(DynamicsError::MassNotPositiveDefinite)?;
        let n = sys.ndof();
        Ok(Self {
            sys,
            rk4,
            chol,
            h,
            lin: Linearised::new(n),
            x: DMatrix::identity(2 * n, 2 * n),
            states: vec![ContactState::Drive; sys.meshes.len() + sys.clearances.len()],
        })
    }

    /// `J(t, y) X` for the stage point `y = (q, v)`.
    fn jacobian_times(&mut self, t: f64, y: &DVector<f64>, x: &DMatrix<f64>) -> DMatrix<f64> {
        let n = self.sys.ndof();
        let (q, v) = y.as_slice().split_at(n);
        self.lin.at(self.sys, t, q, v, &mut self.states);
        let xq = x.rows(0, n);
        let xv = x.rows(n, n);
        let force = &self.lin.stiffness * xq + &self.lin.damping * xv;
        let acc = self.chol.solve(&force);
        let mut out = DMatrix::zeros(2 * n, x.ncols());
        out.rows_mut(0, n).copy_from(&xv);
        out.rows_mut(n, n).copy_from(&(-acc));
        out
    }

    fn stage(&self, t: f64, y: &DVector<f64>) -> DVector<f64> {
        let n = self.sys.ndof();
        let (q, v) = y.as_slice().split_at(n);
        let a = acceleration(self.sys, &self.chol, t, q, v);
        let mut k = DVector::zeros(2 * n);
        k.rows_mut(0, n).copy_from_slice(v);
        k.rows_mut(n, n).copy_from(&a);
        k
    }
}

impl TangentStep for Rk4Tangent<'_> {
    fn start(&mut self, _state: &State) -> Result<()> {
        let n2 = self.x.nrows();
        self.x = DMatrix::identity(n2, n2);
        Ok(())
    }

    fn step(&mut self, state: &mut State) -> Result<()> {
        let n = self.sys.ndof();
        let (t, h) = (state.t, self.h);
        let mut y = DVector::zeros(2 * n);
        y.rows_mut(0, n).copy_from(&state.q);
        y.rows_mut(n, n).copy_from(&state.v);
        let k1 = self.stage(t, &y);
        let y2 = &y + &k1 * (0.5 * h);
        let k2 = self.stage(t + 0.5 * h, &y2);
        let y3 = &y + &k2 * (0.5 * h);
        let k3 = self.stage(t + 0.5 * h, &y3);
        let y4 = &y + &k3 * h;
        let x = self.x.clone();
        let d1 = self.jacobian_times(t, &y, &x);
        let d2 = self.jacobian_times(t + 0.5 * h, &y2, &(&x + &d1 * (0.5 * h)));
        let d3 = self.jacobian_times(t + 0.5 * h, &y3, &(&x + &d2 * (0.5 * h)));
        let d4 = self.jacobian_times(t + h, &y4, &(&x + &d3 * h));
        self.x = x + (d1 + (d2 + d3) * 2.0 + d4) * (h / 6.0);
        self.rk4.step(state)?;
        // The contact states at the step's end, for the orbit's statistics.
        let (q, v) = (state.q.as_slice(), state.v.as_slice());
        for (i, s) in self.states.iter_mut().enumerate() {
            if let Some(e) = self.sys.element_eval(i, state.t, q, v) {
                *s = e.state;
            }
        }
        Ok(())
    }

    fn tangent(&self) -> &DMatrix<f64> {
        &self.x
    }

    #[cfg(test)]
    fn contact(&self) -> &[ContactState] {
        &self.states
    }
}

/// [`Newmark`] with its tangent. With Bathe's coefficients `c0..c5`, the step
/// `a1 = c0 q1 - (c0 q + c2 v + c3 a)`, `v1 = c1 q1 - (c1 q + c4 v + c5 a)` and the
/// equation of motion at `t1` give
///
/// ```text
/// (K_t + c0 M + c1 C_t) dq1 = M (c0 dq + c2 dv + c3 da) + C_t (c1 dq + c4 dv + c5 da)
/// ```
///
/// with `K_t`, `C_t` linearised at the end point (its contact states); `da` starts as
/// the tangent of the consistent start acceleration, `-M^-1 (K_t dq0 + C_t dv0)`.
/// A step the integrator subdivided (Newton failure at a contact boundary) gets the
/// tangent of the whole step, which is then first-order accurate only.
///
/// **How it is solved.** The meshes and clearances are the low-rank part of `K_t` and
/// `C_t`: `K_t + c0 M + c1 C_t = K^ + W D V^T` and `C_t = C + W D_c V^T`, with `K^` the
/// integrator's constant, already factorised effective stiffness, `V` the measured
/// directions (`H_i`, the tilt directions `G_i`), `W` the force directions (`H_i` plus
/// the friction directions, `G_i`), `D_c = diag(c_t)` and `D` the small block matrix of
/// `k_t + c1 c_t` (with the tilt's 2x2 blocks). By the Woodbury identity each of the
/// `2n` tangent columns costs what the integrator's own step costs: one product with
/// `M` and `C` and one band solve with `K^` (`b = K^-1 (M t1 + C t2)`), then with
/// `Z = K^-1 W`, `P = V^T Z` (the integrator's precomputed columns and projections) and
/// `s = V^T t2`:
///
/// ```text
/// (I + P D) u = V^T b + P D_c s,   dq1 = b + Z (D_c s - D u)
/// ```
///
/// The `rows x rows` matrix `I + P D` is factorised once per step. No `n x n` matrix is
/// formed or factorised in a step, and a step allocates nothing.
pub(crate) struct NewmarkTangent<'a> {
    sys: &'a SecondOrderSystem,
    newmark: Newmark<'a>,
    c: [f64; 6],
    lin: Linearised,
    /// `d(q, v) / d(q0, v0)`: rows `0..n` are `dq`, rows `n..2n` are `dv`; column `j`
    /// is contiguous, so each column is advanced in place.
    x: DMatrix<f64>,
    /// `da / d(q0, v0)`, `n x 2n`.
    da: DMatrix<f64>,
    states: Vec<ContactState>,
    work: LowRankWork,
}

/// The per-step small matrices and the per-column buffers of [`NewmarkTangent`].
struct LowRankWork {
    /// `[t1; t2]` of one column.
    t12: Vec<f64>,
    /// `K^-1 (M t1 + C t2)` of one column.
    b: Vec<f64>,
    /// Work of the block path's products ([`Newmark::solve_mc`]).
    block: Vec<f64>,
    /// Per element: friction factors `em`, `arm` at the step's end.
    em: Vec<f64>,
    arm: Vec<f64>,
    /// Per element: `c_t` (the diagonal of `D_c`).
    ct: Vec<f64>,
    /// Per element: the force's derivative by the start deflection (contact-fraction
    /// damping, `super::contact_fraction`; 0 without it), and per column that
    /// deflection's tangent `H.dq0`.
    d_start: Vec<f64>,
    g0: Vec<f64>,
    /// `D`, row-major `rows x rows`.
    d: Vec<f64>,
    /// `P`, row-major `rows x rows`.
    p: Vec<f64>,
    /// `I + P D`, factorised.
    lu: SmallLu,
    /// Per column: `s`, `D_c s`, `u` and `D_c s - D u`.
    s: Vec<f64>,
    ds: Vec<f64>,
    u: Vec<f64>,
    e: Vec<f64>,
}

impl<'a> NewmarkTangent<'a> {
    pub(crate) fn new(sys: &'a SecondOrderSystem, h: f64, params: NewmarkParams) -> Result<Self> {
        let newmark = Newmark::new(sys, h, params)?;
        let (beta, gamma) = (params.beta, params.gamma);
        let c = [
            1.0 / (beta * h * h),
            gamma / (beta * h),
            1.0 / (beta * h),
            1.0 / (2.0 * beta) - 1.0,
            gamma / beta - 1.0,
            h / 2.0 * (gamma / beta - 2.0),
        ];
        let n = sys.ndof();
        let m = newmark.elems.len();
        let rows = newmark.rows;
        let block_work = newmark.mc_work_len();
        Ok(Self {
            sys,
            newmark,
            c,
            lin: Linearised::new(n),
            x: DMatrix::identity(2 * n, 2 * n),
            da: DMatrix::zeros(n, 2 * n),
            states: vec![ContactState::Drive; sys.meshes.len() + sys.clearances.len()],
            work: LowRankWork {
                t12: vec![0.0; 2 * n],
                b: vec![0.0; n],
                block: vec![0.0; block_work],
                em: vec![0.0; m],
                arm: vec![0.0; m],
                ct: vec![0.0; m],
                d_start: vec![0.0; m],
                g0: vec![0.0; m],
                d: vec![0.0; rows * rows],
                p: vec![0.0; rows * rows],
                lu: SmallLu::new(rows),
                s: vec![0.0; rows],
                ds: vec![0.0; rows],
                u: vec![0.0; rows],
                e: vec![0.0; rows],
            },
        })
    }

    fn singular(&self) -> DynamicsError {
        DynamicsError::SingularEffectiveStiffness {
            step: self.newmark.step_size(),
        }
    }

    /// The element tangents at the end of the step (`t`, `q`, `v`) into `D`, `D_c`, `P`,
    /// the friction factors and the contact states; factorises `I + P D`.
    fn linearise_elements(&mut self, t: f64, q: &[f64], v: &[f64]) -> Result<()> {
        let nm = &self.newmark;
        let w = &mut self.work;
        let (m, rows) = (nm.elems.len(), nm.rows);
        let c1 = self.c[1];
        w.d.fill(0.0);
        for (i, e) in nm.elems.iter().enumerate() {
            let x = e.law.excitation(t);
            let tilt = e.tilt.map_or(0.0, |g| g.dot(q));
            let (ev, tl) = e.law.force_tilt(&x, e.h.dot(q), tilt, e.h.dot(v));
            if let Some(s) = self.states.get_mut(i) {
                *s = ev.state;
            }
            let (em, arm) = e.friction.map_or((0.0, 0.0), |f| f.factors(x.theta));
            w.em[i] = em;
            w.arm[i] = arm;
            // With contact-fraction damping the step weighted the damping by the fraction
            // of the step in contact: its tangent has that weight, the weight's
            // derivative by the end deflection and, per column, by the start one.
            let terms = nm.fraction[i];
            let (ct, d_end) = if terms == FractionTerms::NONE {
                (ev.tangent_damping, 0.0)
            } else {
                (e.law.damping * terms.weight, terms.d_end)
            };
            w.ct[i] = ct;
            w.d_start[i] = terms.d_start;
            w.d[i * rows + i] = ev.tangent_stiffness + c1 * ct + d_end;
            if let Some(r) = nm.tilt_row[i] {
                w.d[i * rows + r] = tl.cross_stiffness;
                w.d[r * rows + i] = tl.cross_stiffness;
                w.d[r * rows + r] = tl.tilt_stiffness;
            }
        }
        let p = [&nm.p_h[..], &nm.p_f[..], &nm.p_fa[..]];
        super::newmark::projection_with_friction(p, (m, rows), &w.em, &w.arm, &mut w.p);
        // I + P D.
        for j in 0..rows {
            for i in 0..rows {
                let mut a = if i == j { 1.0 } else { 0.0 };
                for k in 0..rows {
                    a += w.p[j * rows + k] * w.d[k * rows + i];
                }
                w.lu.a[j * rows + i] = a;
            }
        }
        if rows > 0 && !w.lu.factor() {
            return Err(self.singular());
        }
        Ok(())
    }

    /// Advances tangent column `j` through the step (after [`Self::linearise_elements`]).
    fn advance_column(&mut self, j: usize) {
        let n = self.sys.ndof();
        let c = self.c;
        let nm = &self.newmark;
        let w = &mut self.work;
        let (m, rows) = (nm.elems.len(), nm.rows);
        // Column-major storage: column `j` of `x` is `[dq_j; dv_j]`, of `da` is `da_j`.
        let (dq, dv) = self.x.as_mut_slice()[2 * n * j..2 * n * (j + 1)].split_at_mut(n);
        let da = &mut self.da.as_mut_slice()[n * j..n * (j + 1)];
        {
            let (t1, t2) = w.t12.split_at_mut(n);
            for i in 0..n {
                t1[i] = c[0] * dq[i] + c[2] * dv[i] + c[3] * da[i];
                t2[i] = c[1] * dq[i] + c[4] * dv[i] + c[5] * da[i];
            }
            for i in 0..m {
                w.g0[i] = if w.d_start[i] == 0.0 {
                    0.0
                } else {
                    nm.elems[i].h.dot(dq)
                };
            }
        }
        nm.solve_mc(&w.t12, &mut w.b, &mut w.block);
        if rows > 0 {
            let t2 = &w.t12[n..];
            let measured = |r: usize| match r.checked_sub(m) {
                None => nm.elems[r].h,
                Some(k) => {
                    let owner = &nm.elems[nm.row_owner[k]];
                    owner.tilt.unwrap_or(owner.h)
                }
            };
            for r in 0..rows {
                let v = measured(r);
                w.s[r] = v.dot(t2);
                w.ds[r] = if r < m {
                    w.ct[r] * w.s[r] - w.d_start[r] * w.g0[r]
                } else {
                    0.0
                };
                w.u[r] = v.dot(&w.b);
            }
            for r in 0..rows {
                let pr = &w.p[r * rows..(r + 1) * rows];
                w.u[r] += pr.iter().zip(&w.ds).map(|(p, d)| p * d).sum::<f64>();
            }
            w.lu.solve(&mut w.u);
            for r in 0..rows {
                let dr = &w.d[r * rows..(r + 1) * rows];
                w.e[r] = w.ds[r] - dr.iter().zip(&w.u).map(|(d, u)| d * u).sum::<f64>();
            }
            for i in 0..m {
                let ei = w.e[i];
                if ei == 0.0 {
                    continue;
                }
                nm.y_h[i].axpy(ei, &mut w.b);
                if let Some(y) = &nm.y_f[i] {
                    y.axpy(ei * w.em[i], &mut w.b);
                }
                if let Some(y) = &nm.y_fa[i] {
                    y.axpy(ei * w.em[i] * w.arm[i], &mut w.b);
                }
            }
            for (k, y) in nm.y_g.iter().enumerate() {
                let er = w.e[m + k];
                if er != 0.0 {
                    y.axpy(er, &mut w.b);
                }
            }
        }
        let (t1, t2) = w.t12.split_at(n);
        for i in 0..n {
            let q1 = w.b[i];
            da[i] = c[0] * q1 - t1[i];
            dv[i] = c[1] * q1 - t2[i];
            dq[i] = q1;
        }
    }
}

impl TangentStep for NewmarkTangent<'_> {
    fn start(&mut self, state: &State) -> Result<()> {
        self.newmark.start(state)?;
        let n = self.sys.ndof();
        self.x = DMatrix::identity(2 * n, 2 * n);
        self.lin.at(
            self.sys,
            state.t,
            state.q.as_slice(),
            state.v.as_slice(),
            &mut self.states,
        );
        // -M^-1 (K_t dq0 + C_t dv0) with dq0 = [I 0], dv0 = [0 I].
        let mut force = DMatrix::zeros(n, 2 * n);
        force.columns_mut(0, n).copy_from(&self.lin.stiffness);
        force.columns_mut(n, n).copy_from(&self.lin.damping);
        let chol =
            Cholesky::new(self.sys.mass.clone()).ok_or(DynamicsError::MassNotPositiveDefinite)?;
        self.da = -chol.solve(&force);
        Ok(())
    }

    fn step(&mut self, state: &mut State) -> Result<()> {
        self.newmark.step(state)?;
        self.linearise_elements(state.t, state.q.as_slice(), state.v.as_slice())?;
        for j in 0..self.x.ncols() {
            self.advance_column(j);
        }
        Ok(())
    }

    fn tangent(&self) -> &DMatrix<f64> {
        &self.x
    }

    #[cfg(test)]
    fn contact(&self) -> &[ContactState] {
        &self.states
    }
}

#[cfg(test)]
mod tests;
