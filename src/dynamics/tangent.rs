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

use nalgebra::{Cholesky, DMatrix, DVector, Dyn, LU};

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
pub(crate) struct NewmarkTangent<'a> {
    sys: &'a SecondOrderSystem,
    newmark: Newmark<'a>,
    c: [f64; 6],
    lin: Linearised,
    dq: DMatrix<f64>,
    dv: DMatrix<f64>,
    da: DMatrix<f64>,
    x: DMatrix<f64>,
    states: Vec<ContactState>,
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
        Ok(Self {
            sys,
            newmark,
            c,
            lin: Linearised::new(n),
            dq: DMatrix::zeros(n, 2 * n),
            dv: DMatrix::zeros(n, 2 * n),
            da: DMatrix::zeros(n, 2 * n),
            x: DMatrix::identity(2 * n, 2 * n),
            states: vec![ContactState::Drive; sys.meshes.len() + sys.clearances.len()],
        })
    }

    fn singular(&self) -> DynamicsError {
        DynamicsError::SingularEffectiveStiffness {
            step: self.newmark.step_size(),
        }
    }
}

impl TangentStep for NewmarkTangent<'_> {
    fn start(&mut self, state: &State) -> Result<()> {
        self.newmark.start(state)?;
        let n = self.sys.ndof();
        self.dq = DMatrix::zeros(n, 2 * n);
        self.dv = DMatrix::zeros(n, 2 * n);
        self.dq.columns_mut(0, n).fill_with_identity();
        self.dv.columns_mut(n, n).fill_with_identity();
        self.lin.at(
            self.sys,
            state.t,
            state.q.as_slice(),
            state.v.as_slice(),
            &mut self.states,
        );
        let force = &self.lin.stiffness * &self.dq + &self.lin.damping * &self.dv;
        let chol =
            Cholesky::new(self.sys.mass.clone()).ok_or(DynamicsError::MassNotPositiveDefinite)?;
        self.da = -chol.solve(&force);
        self.x = DMatrix::identity(2 * n, 2 * n);
        Ok(())
    }

    fn step(&mut self, state: &mut State) -> Result<()> {
        self.newmark.step(state)?;
        let n = self.sys.ndof();
        let c = self.c;
        self.lin.at(
            self.sys,
            state.t,
            state.q.as_slice(),
            state.v.as_slice(),
            &mut self.states,
        );
        let m = &self.sys.mass;
        let kt = &self.lin.stiffness;
        let ct = &self.lin.damping;
        let t1 = &self.dq * c[0] + &self.dv * c[2] + &self.da * c[3];
        let t2 = &self.dq * c[1] + &self.dv * c[4] + &self.da * c[5];
        let rhs = m * &t1 + ct * &t2;
        let keff = kt + m * c[0] + ct * c[1];
        let dq1 = LU::new(keff).solve(&rhs).ok_or_else(|| self.singular())?;
        self.da = &dq1 * c[0] - t1;
        self.dv = &dq1 * c[1] - t2;
        self.dq = dq1;
        self.x.rows_mut(0, n).copy_from(&self.dq);
        self.x.rows_mut(n, n).copy_from(&self.dv);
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
