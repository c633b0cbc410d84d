//! Periodic orbits by shooting on the model's own integrator: Newton on
//! `r(x0) = phi_T(x0) - x0` with the monodromy `d phi_T / d x0` from the tangent steps
//! ([`crate::dynamics::tangent`]).

use nalgebra::{DMatrix, DVector};

use crate::dynamics::newmark::NewmarkParams;
use crate::dynamics::rk::Rk4Options;
use crate::dynamics::tangent::{NewmarkTangent, Rk4Tangent, TangentStep};
use crate::dynamics::{ContactState, DynamicsError, SecondOrderSystem, State};

/// The Newmark settings of shooting: the defaults with contact-fraction damping
/// ([`NewmarkParams::contact_fraction_damping`]), so that the period map is continuous
/// in the start state when a law damps in contact only (`gap_damping = off`; for other
/// laws it is the plain step, bit for bit).
pub(crate) fn shooting_params() -> NewmarkParams {
    NewmarkParams {
        contact_fraction_damping: true,
        ..NewmarkParams::default()
    }
}

/// Which of the model's fixed-step integrators the orbit is computed with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scheme {
    Rk4,
    Newmark,
}

/// One shooting problem: a system, its integrator and the period as a number of steps.
/// The unknowns are the full state `[q; v]`, or with a [`Reduction`] the coordinates of
/// the state without its free rigid-body motions.
pub(crate) struct PeriodProblem<'a> {
    pub(crate) system: &'a SecondOrderSystem,
    pub(crate) scheme: Scheme,
    /// The time step (the period is `steps * step`).
    pub(crate) step: f64,
    pub(crate) steps: usize,
    pub(crate) reduction: Option<&'a Reduction>,
    /// The time of the start state (the phase of the excitation the orbit starts at; 0
    /// on a branch).
    pub(crate) start_time: f64,
}

/// The free rigid-body motions removed from the unknowns. With `M`-orthonormal rigid modes
/// `R` (`K R = 0` with every mesh at its mean stiffness, `H_i . R = 0`, `C R = 0`) and an
/// `M`-orthonormal basis `Q` of the rest (`Q^T M R = 0`), the deflection coordinates
/// `b = Q^T M q` (and `Q^T M v`) obey equations in which the rigid motion does not appear:
/// shooting on them finds the orbit, whatever the rigid rotation does, and the monodromy
/// `Q^T M Phi Q` (block-wise) has the multipliers without the rigid ones (1, twice per mode).
#[derive(Debug, Clone)]
pub(crate) struct Reduction {
    /// `Q` (`n x (n - r)`).
    basis: DMatrix<f64>,
    /// `Q^T M` (`(n - r) x n`).
    coordinates: DMatrix<f64>,
}

impl Reduction {
    /// The reduction of `sys`, `None` without free rigid-body motions; an error when a
    /// rigid motion is damped or the meshes move it (no isolated orbit then).
    pub(crate) fn of(sys: &SecondOrderSystem) -> Result<Option<Reduction>, String> {
        let n = sys.ndof();
        let mut k = sys.stiffness.clone();
        for m in &sys.meshes {
            let h = m.coupling.to_dense(n);
            k += &h * h.transpose() * m.law.stiffness.mean().abs().max(m.law.max_stiffness());
        }
        for c in &sys.clearances {
            let h = c.coupling.to_dense(n);
            k += &h * h.transpose() * c.law.max_stiffness();
        }
        let chol = nalgebra::Cholesky::new(sys.mass.clone())
            .ok_or("the mass matrix is not positive definite")?;
        let l = chol.l();
        let linv = l
            .clone()
            .try_inverse()
            .ok_or("the mass matrix is singular")?;
        let sym = &linv * &k * linv.transpose();
        let eig = nalgebra::SymmetricEigen::new((&sym + sym.transpose()) * 0.5);
        let largest = eig.eigenvalues.iter().fold(0.0f64, |a, &v| a.max(v.abs()));
        let rigid: Vec<usize> = (0..n)
            .filter(|&i| eig.eigenvalues[i].abs() <= 1e-10 * largest.max(f64::MIN_POSITIVE))
            .collect();
        if rigid.is_empty() {
            return Ok(None);
        }
        let shapes = linv.transpose() * &eig.eigenvectors;
        for &r in &rigid {
            let phi = shapes.column(r);
            let c = &sys.velocity * phi;
            let scale = sys.velocity.amax().max(f64::MIN_POSITIVE) * phi.amax();
            if c.amax() > 1e-9 * scale {
                return Err("the model has a free rigid-body motion that is damped (its speed settles over time): the response is not periodic in the deflection coordinates alone".into());
            }
        }
        let keep: Vec<usize> = (0..n).filter(|i| !rigid.contains(i)).collect();
        let basis = DMatrix::from_fn(n, keep.len(), |i, j| shapes[(i, keep[j])]);
        let coordinates = basis.transpose() * &sys.mass;
        Ok(Some(Reduction { basis, coordinates }))
    }

    fn lift(&self, y: &DVector<f64>) -> DVector<f64> {
        let (n, m) = self.basis.shape();
        let mut x = DVector::zeros(2 * n);
        x.rows_mut(0, n).copy_from(&(&self.basis * y.rows(0, m)));
        x.rows_mut(n, n).copy_from(&(&self.basis * y.rows(m, m)));
        x
    }

    fn project(&self, x: &DVector<f64>) -> DVector<f64> {
        let (n, m) = self.basis.shape();
        let mut y = DVector::zeros(2 * m);
        y.rows_mut(0, m)
            .copy_from(&(&self.coordinates * x.rows(0, n)));
        y.rows_mut(m, m)
            .copy_from(&(&self.coordinates * x.rows(n, n)));
        y
    }

    fn reduce(&self, phi: &DMatrix<f64>) -> DMatrix<f64> {
        let (n, m) = self.basis.shape();
        let mut out = DMatrix::zeros(2 * m, 2 * m);
        for (bi, bj) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
            let block = phi.view((bi * n, bj * n), (n, n));
            let r = &self.coordinates * block * &self.basis;
            out.view_mut((bi * m, bj * m), (m, m)).copy_from(&r);
        }
        out
    }
}

/// The statistics of one element (mesh or clearance) over one period, sampled at the
/// start of every step (the phases a `simulate` run's kept window samples).
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ElementStats {
    pub(crate) rms: f64,
    pub(crate) min: f64,
    pub(crate) max: f64,
    /// Fractions of the samples on the drive side, in the gap and on the back side.
    pub(crate) contact: [f64; 3],
    /// The element has a gap (backlash or clearance): only then do its contact states
    /// change its law, and only then is a change of them a grazing point.
    pub(crate) has_gap: bool,
}

/// One period from a start state.
pub(crate) struct PeriodRun {
    pub(crate) end: DVector<f64>,
    /// `d end / d start` (`2n x 2n`).
    pub(crate) monodromy: DMatrix<f64>,
    pub(crate) elements: Vec<ElementStats>,
}

fn state_index(s: ContactState) -> usize {
    match s {
        ContactState::Drive => 0,
        ContactState::Open => 1,
        ContactState::Back => 2,
    }
}

impl PeriodProblem<'_> {
    pub(crate) fn ndof(&self) -> usize {
        self.system.ndof()
    }

    pub(crate) fn period(&self) -> f64 {
        self.step * self.steps as f64
    }

    /// The full state of the unknowns `y`.
    pub(crate) fn lift(&self, y: &DVector<f64>) -> DVector<f64> {
        self.reduction.map_or_else(|| y.clone(), |r| r.lift(y))
    }

    /// The unknowns of the full state `x`.
    pub(crate) fn project(&self, x: &DVector<f64>) -> DVector<f64> {
        self.reduction.map_or_else(|| x.clone(), |r| r.project(x))
    }

    /// One period from the unknowns `y` (the state `x0 = [q0; v0]` at `t = 0`), with the
    /// monodromy, both in the unknowns' coordinates.
    pub(crate) fn run(&self, y: &DVector<f64>) -> Result<PeriodRun, DynamicsError> {
        let x0 = self.lift(y);
        let mut run = self.run_full(&x0)?;
        if let Some(r) = self.reduction {
            run.end = r.project(&run.end);
            run.monodromy = r.reduce(&run.monodromy);
        }
        Ok(run)
    }

    fn run_full(&self, x0: &DVector<f64>) -> Result<PeriodRun, DynamicsError> {
        match self.scheme {
            Scheme::Rk4 => {
                let mut s = Rk4Tangent::new(self.system, self.step, Rk4Options::default())?;
                self.run_with(&mut s, x0)
            }
            Scheme::Newmark => {
                let mut s = NewmarkTangent::new(self.system, self.step, shooting_params())?;
                self.run_with(&mut s, x0)
            }
        }
    }

    fn run_with<S: TangentStep>(
        &self,
        stepper: &mut S,
        x0: &DVector<f64>,
    ) -> Result<PeriodRun, DynamicsError> {
        let n = self.ndof();
        let mut state = State::new(
            self.start_time,
            x0.rows(0, n).into_owned(),
            x0.rows(n, n).into_owned(),
        );
        let count = self.system.meshes.len() + self.system.clearances.len();
        let mut samples = vec![Vec::with_capacity(self.steps); count];
        let mut states = vec![[0usize; 3]; count];
        stepper.start(&state)?;
        for k in 0..self.steps {
            let (q, v) = (state.q.as_slice(), state.v.as_slice());
            for (i, (s, c)) in samples.iter_mut().zip(states.iter_mut()).enumerate() {
                if let Some(e) = self.system.element_eval(i, state.t, q, v) {
                    s.push(e.deflection);
                    c[state_index(e.state)] += 1;
                }
            }
            // The grid times of `simulate`: t = k h, not an accumulated sum.
            stepper.step(&mut state)?;
            state.t = self.start_time + (k + 1) as f64 * self.step;
        }
        let gaps: Vec<bool> = self
            .system
            .elements()
            .iter()
            .map(|e| e.law.half_backlash() > 0.0)
            .collect();
        let elements = samples
            .iter()
            .zip(&states)
            .zip(gaps)
            .map(|((x, c), has_gap)| stats_of(x, c, has_gap))
            .collect();
        let mut end = DVector::zeros(2 * n);
        end.rows_mut(0, n).copy_from(&state.q);
        end.rows_mut(n, n).copy_from(&state.v);
        Ok(PeriodRun {
            end,
            monodromy: stepper.tangent().clone(),
            elements,
        })
    }

    /// The end state of one period without the tangent (`k` periods: settling).
    pub(crate) fn advance(
        &self,
        y: &DVector<f64>,
        periods: usize,
    ) -> Result<DVector<f64>, DynamicsError> {
        use crate::dynamics::{Newmark, Rk4};
        let x0 = self.lift(y);
        let n = self.ndof();
        let mut state = State::new(
            self.start_time,
            x0.rows(0, n).into_owned(),
            x0.rows(n, n).into_owned(),
        );
        let total = self.steps * periods;
        match self.scheme {
            Scheme::Rk4 => {
                let mut s = Rk4::new(self.system, self.step, Rk4Options::default())?;
                for k in 0..total {
                    s.step(&mut state)?;
                    state.t = self.start_time + ((k + 1) % self.steps) as f64 * self.step;
                }
            }
            Scheme::Newmark => {
                let mut s = Newmark::new(self.system, self.step, shooting_params())?;
                s.start(&state)?;
                for k in 0..total {
                    s.step(&mut state)?;
                    state.t = self.start_time + ((k + 1) % self.steps) as f64 * self.step;
                }
            }
        }
        let mut end = DVector::zeros(2 * n);
        end.rows_mut(0, n).copy_from(&state.q);
        end.rows_mut(n, n).copy_from(&state.v);
        Ok(self.project(&end))
    }
}

/// What [`PeriodProblem::sample`] calls at the start of every step: time, `q`, `v`.
type StepObserver<'o> = dyn FnMut(f64, &[f64], &[f64]) + 'o;

impl PeriodProblem<'_> {
    /// One period from the unknowns `y` without the tangent, `observe` called with the
    /// full state `(t, q, v)` at the start of every step (the samples of
    /// [`ElementStats`]).
    pub(crate) fn sample(
        &self,
        y: &DVector<f64>,
        observe: &mut StepObserver<'_>,
    ) -> Result<(), DynamicsError> {
        use crate::dynamics::{Newmark, Rk4};
        let x0 = self.lift(y);
        let n = self.ndof();
        let mut state = State::new(
            self.start_time,
            x0.rows(0, n).into_owned(),
            x0.rows(n, n).into_owned(),
        );
        // Boxed: the fixed-size RK4 of small systems and Newmark differ in size by a
        // kilobyte; one allocation per sampled period is nothing.
        enum Stepper<'a> {
            Rk4(Box<Rk4<'a>>),
            Newmark(Box<Newmark<'a>>),
        }
        let mut s = match self.scheme {
            Scheme::Rk4 => Stepper::Rk4(Box::new(Rk4::new(
                self.system,
                self.step,
                Rk4Options::default(),
            )?)),
            Scheme::Newmark => {
                let mut s = Newmark::new(self.system, self.step, shooting_params())?;
                s.start(&state)?;
                Stepper::Newmark(Box::new(s))
            }
        };
        for k in 0..self.steps {
            observe(state.t, state.q.as_slice(), state.v.as_slice());
            match &mut s {
                Stepper::Rk4(s) => s.step(&mut state)?,
                Stepper::Newmark(s) => s.step(&mut state)?,
            }
            state.t = self.start_time + (k + 1) as f64 * self.step;
        }
        Ok(())
    }
}

fn stats_of(x: &[f64], c: &[usize; 3], has_gap: bool) -> ElementStats {
    let cnt = x.len().max(1) as f64;
    let mean = x.iter().sum::<f64>() / cnt;
    let rms = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / cnt).sqrt();
    let (min, max) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let total = (c[0] + c[1] + c[2]).max(1) as f64;
    ElementStats {
        rms,
        min,
        max,
        contact: [
            c[0] as f64 / total,
            c[1] as f64 / total,
            c[2] as f64 / total,
        ],
        has_gap,
    }
}

/// The size of a shooting residual relative to the state: displacements and velocities
/// times `T / 2 pi` in one unit.
pub(crate) fn scaled_norm(x: &DVector<f64>, period: f64) -> f64 {
    let n = x.len() / 2;
    let w = period / std::f64::consts::TAU;
    let q = x.rows(0, n).amax();
    let v = x.rows(n, n).amax() * w;
    q.max(v)
}

/// A converged periodic orbit.
pub(crate) struct Orbit {
    pub(crate) start: DVector<f64>,
    pub(crate) run: PeriodRun,
}

/// Why shooting failed, in words.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum ShootError {
    Dynamics(DynamicsError),
    Singular,
    NotConverged { iterations: usize, residual: f64 },
}

impl std::fmt::Display for ShootError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ShootError::Dynamics(e) => write!(f, "{e}"),
            ShootError::Singular => write!(
                f,
                "the shooting Jacobian (monodromy minus identity) is singular: a multiplier is exactly 1 (a free rigid-body motion, or a fold of the branch)"
            ),
            ShootError::NotConverged {
                iterations,
                residual,
            } => write!(
                f,
                "Newton's method on the periodic orbit did not converge in {iterations} iterations (relative residual {residual:.3e}); start nearer the orbit (run more cycles) or use a smaller step"
            ),
        }
    }
}

impl From<DynamicsError> for ShootError {
    fn from(e: DynamicsError) -> Self {
        ShootError::Dynamics(e)
    }
}

/// Relative residual at which an orbit counts as converged.
pub(crate) const TOLERANCE: f64 = 1e-10;
/// Newton iterations allowed.
pub(crate) const MAX_ITERATIONS: usize = 30;

/// Newton on `phi_T(x0) - x0 = 0` from `guess`.
pub(crate) fn shoot(p: &PeriodProblem<'_>, guess: &DVector<f64>) -> Result<Orbit, ShootError> {
    let mut x = guess.clone();
    let period = p.period();
    let mut last = f64::INFINITY;
    // Relative to the guess as well: the orbit may be the trivial x = 0.
    let floor = scaled_norm(guess, period).max(f64::MIN_POSITIVE);
    for _ in 0..MAX_ITERATIONS {
        let run = p.run(&x)?;
        let r = &run.end - &x;
        let scale = scaled_norm(&x, period).max(floor);
        let rel = scaled_norm(&r, period) / scale;
        if rel <= TOLERANCE {
            return Ok(Orbit { start: x, run });
        }
        last = rel;
        let n2 = x.len();
        let j = &run.monodromy - DMatrix::identity(n2, n2);
        let dx = j.lu().solve(&(-r)).ok_or(ShootError::Singular)?;
        if !dx.iter().all(|v| v.is_finite()) {
            return Err(ShootError::Singular);
        }
        x += dx;
    }
    Err(ShootError::NotConverged {
        iterations: MAX_ITERATIONS,
        residual: last,
    })
}
