//! Numerical core of the time response (issue 4): the nonlinear mesh force law and the
//! time integrators, independent of the model front end.
//!
//! The layer works on a [`SecondOrderSystem`]
//!
//! ```text
//! M q'' + C q' + K q + sum_i w_i(t) F_i(delta_i, delta_i', t) = f(t),
//! delta_i = H_i . q - e_i(t),
//! ```
//!
//! with constant `M`, `C` (damping and gyroscopic matrix together: the whole
//! velocity matrix) and `K` (the linear part, without the meshes), one [`Mesh`] per
//! gear mesh (coupling vector `H_i`, scalar force law [`MeshLaw`], optional
//! [`Friction`]) and one [`Clearance`] per bearing or spline clearance (the same
//! piecewise law with a constant stiffness). `w_i = H_i` without friction; with
//! friction `w_i = H_i + eta mu H_f,i(t)` (see [`Friction`]).
//!
//! Units are whatever the caller uses (SI from the lowering, or the dimensionless
//! form of [`dimensionless`]); messages therefore print times without a unit.
//!
//! Integrators: [`Newmark`] (implicit, fixed step, Newton on the contact laws with
//! the linear part factorised once and the meshes as a low-rank update), [`Rk4`]
//! (explicit, fixed step, refuses unstable steps) and [`DormandPrince`] (adaptive
//! RK4(5) with dense output). All three step without allocating.

mod contact_fraction;
pub mod dimensionless;
mod linalg;
pub mod mesh_law;
pub mod newmark;
pub mod rk;
pub mod synthetic;
pub mod system;
pub(crate) mod tangent;

#[cfg(test)]
mod validation_tests;

pub use dimensionless::{MeshScales, SdofBacklash};
pub use mesh_law::{
    BackSide, Backlash, ContactState, DampingMode, Excitation, MeshEval, MeshLaw, PeriodicTable,
    Stiffness, TiltEval, TiltStiffness, TransmissionError,
};
pub use newmark::{LinearSolver, Newmark, NewmarkParams};
pub use rk::{DormandPrince, Rk4, Rk45Options, Rk4Options, StabilityLimit};
pub use system::{
    Clearance, Coupling, DivergenceCheck, Friction, FrictionArm, Load, LoadFn, LoadTerm, Mesh,
    Observer, PinionGeometry, RunStats, Sampling, SecondOrderSystem, State, FLUSH_BELOW,
};

/// Errors of the dynamics layer, worded for the person running the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// A vector or matrix does not match the number of degrees of freedom.
    #[error("{what} has {found} entries but the system has {expected} degrees of freedom")]
    Dimension {
        /// The vector or matrix.
        what: String,
        /// Degrees of freedom of the system.
        expected: usize,
        /// Entries it has.
        found: usize,
    },
    /// A parameter is out of range or not finite.
    #[error("invalid {what}: {why}")]
    Invalid {
        /// The parameter.
        what: String,
        /// What is wrong with it.
        why: String,
    },
    /// The mass matrix cannot be factorised.
    #[error("the mass matrix is not symmetric positive definite (a degree of freedom without mass or inertia?)")]
    MassNotPositiveDefinite,
    /// The effective stiffness matrix of the implicit scheme is singular.
    #[error("the Newmark effective stiffness K + M/(beta h^2) + gamma C/(beta h) is singular; check the mass matrix and the step {step}")]
    SingularEffectiveStiffness {
        /// The time step.
        step: f64,
    },
    /// RK4 with a step beyond its stability limit.
    #[error("RK4 step {step} is unstable for this system: its stiffest mode (|lambda| = {omega_max:.6e} rad per time unit, {frequency:.6e} cycles per time unit, with every mesh at its largest stiffness) limits the step to {max_step:.6e}; use a step of at most {max_step:.6e}, or the Newmark or RK45 integrator")]
    UnstableStep {
        /// The step asked for.
        step: f64,
        /// The largest stable step.
        max_step: f64,
        /// Largest eigenvalue magnitude of the system (rad per time unit).
        omega_max: f64,
        /// The same as a frequency (cycles per time unit).
        frequency: f64,
    },
    /// The response blew up (non-finite values or a deflection beyond the limit).
    #[error("the response diverged at t = {time:.9e}: mesh `{mesh}` has deflection {deflection:e} (limit {limit:e}); the step may be too large or the system unstable at this speed")]
    Diverged {
        /// Time of the divergence.
        time: f64,
        /// The mesh or clearance whose deflection left the limit.
        mesh: String,
        /// Its deflection.
        deflection: f64,
        /// The limit ([`DivergenceCheck`]).
        limit: f64,
    },
    /// Newton iterations on the contact laws did not converge.
    #[error("the Newton iterations on the contact laws did not converge in {iterations} iterations at t = {time:.9e} (largest residual at mesh `{mesh}`); try a smaller step")]
    NewtonFailed {
        /// Time of the failed step.
        time: f64,
        /// The mesh with the largest residual.
        mesh: String,
        /// Iterations made.
        iterations: usize,
    },
    /// The adaptive step became too small.
    #[error("RK45 step size fell to {step:e} at t = {time:.9e} without meeting the tolerance; the response is probably diverging or the tolerance is too tight")]
    StepSizeTooSmall {
        /// Time reached.
        time: f64,
        /// The step it fell to.
        step: f64,
    },
    /// The adaptive integrator used more steps than allowed.
    #[error("RK45 reached its limit of {max_steps} steps at t = {time:.9e} before the end time")]
    TooManySteps {
        /// Time reached.
        time: f64,
        /// The limit on steps.
        max_steps: u64,
    },
    /// A requested time span does not fit the integrator.
    #[error("invalid time span: {why}")]
    TimeSpan {
        /// What is wrong with it.
        why: String,
    },
}

impl DynamicsError {
    /// The diagnostic code of this error (`docs/errors/CODE.md`).
    pub fn code(&self) -> crate::diagnostics::Code {
        use crate::diagnostics::codes;
        match self {
            DynamicsError::Dimension { .. } | DynamicsError::MassNotPositiveDefinite => {
                codes::INTEGRATOR_SETUP
            }
            // The only invalid inputs a checked model can reach are non-finite matrix
            // entries (overflowing properties) and non-finite or zero steps.
            DynamicsError::Invalid { what, .. } if what.contains("step") => codes::TIME_SPAN,
            DynamicsError::Invalid { .. } => codes::NOT_FINITE_MATRIX,
            DynamicsError::SingularEffectiveStiffness { .. } => codes::SINGULAR_EFFECTIVE_STIFFNESS,
            DynamicsError::UnstableStep { .. } => codes::RK4_STEP,
            DynamicsError::Diverged { .. } => codes::DIVERGED,
            DynamicsError::NewtonFailed { .. } => codes::NEWTON_FAILED,
            DynamicsError::StepSizeTooSmall { .. } => codes::STEP_TOO_SMALL,
            DynamicsError::TooManySteps { .. } => codes::STEP_BUDGET,
            DynamicsError::TimeSpan { .. } => codes::TIME_SPAN,
        }
    }
}

/// Result type of the dynamics layer.
pub type Result<T> = std::result::Result<T, DynamicsError>;

pub(crate) fn invalid(what: impl Into<String>, why: impl Into<String>) -> DynamicsError {
    DynamicsError::Invalid {
        what: what.into(),
        why: why.into(),
    }
}
