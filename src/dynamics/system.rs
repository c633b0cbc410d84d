//! The system description the integrators run on, and what they report.
//!
//! This is the interface the lowering/assembly plugs into: constant `M`, `C` (damping
//! plus gyroscopic: the whole velocity matrix), `K` (linear part without meshes), a list
//! of [`Mesh`]es and [`Clearance`]s (coupling vector + piecewise law), and a [`Load`].
//! Equations: `M q'' + C q' + K q + sum_i w_i F_i = f(t)` (see the module `dynamics`).

use std::f64::consts::FRAC_PI_2;
use std::fmt;
use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use super::mesh_law::{cycle_fraction, Excitation, MeshEval, MeshLaw};
use super::{invalid, DynamicsError, Result};

/// A sparse vector over the degrees of freedom (a mesh coupling vector `H`, a friction
/// direction, a load direction).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Coupling {
    idx: Vec<usize>,
    val: Vec<f64>,
}

impl Coupling {
    /// From `(dof, value)` entries; duplicates are summed, zeros dropped, order sorted.
    pub fn sparse(entries: &[(usize, f64)]) -> Self {
        let mut e: Vec<(usize, f64)> = entries.to_vec();
        e.sort_by_key(|p| p.0);
        let mut out: Vec<(usize, f64)> = Vec::with_capacity(e.len());
        for (i, v) in e {
            match out.last_mut() {
                Some(last) if last.0 == i => last.1 += v,
                _ => out.push((i, v)),
            }
        }
        out.retain(|p| p.1 != 0.0);
        Self {
            idx: out.iter().map(|p| p.0).collect(),
            val: out.iter().map(|p| p.1).collect(),
        }
    }

    /// From a dense vector (its non-zero entries).
    pub fn dense(values: &[f64]) -> Self {
        let entries: Vec<(usize, f64)> = values
            .iter()
            .enumerate()
            .filter(|(_, v)| **v != 0.0)
            .map(|(i, v)| (i, *v))
            .collect();
        Self::sparse(&entries)
    }

    /// A single entry.
    pub fn unit(dof: usize, value: f64) -> Self {
        Self::sparse(&[(dof, value)])
    }

    /// The `(dof, value)` entries.
    pub fn entries(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.idx.iter().copied().zip(self.val.iter().copied())
    }

    /// Number of stored entries.
    pub fn nnz(&self) -> usize {
        self.idx.len()
    }

    /// `self . x` (indices are checked against the system when it is validated).
    #[inline]
    pub fn dot(&self, x: &[f64]) -> f64 {
        let mut s = 0.0;
        for (&i, &v) in self.idx.iter().zip(&self.val) {
            s += v * x[i];
        }
        s
    }

    /// `y += a self`.
    #[inline]
    pub fn axpy(&self, a: f64, y: &mut [f64]) {
        for (&i, &v) in self.idx.iter().zip(&self.val) {
            y[i] += a * v;
        }
    }

    /// Dense copy of length `n`.
    pub fn to_dense(&self, n: usize) -> DVector<f64> {
        let mut d = DVector::zeros(n);
        self.axpy(1.0, d.as_mut_slice());
        d
    }

    fn check(&self, n: usize, what: &str) -> Result<()> {
        if let Some(&i) = self.idx.iter().find(|&&i| i >= n) {
            return Err(invalid(
                what,
                format!("it refers to degree of freedom {i}, but the system has {n}"),
            ));
        }
        if self.val.iter().any(|v| !v.is_finite()) {
            return Err(invalid(what, "an entry is not finite"));
        }
        Ok(())
    }
}

/// Tooth friction of a mesh (paper 001, eqs. 7-9), modelled as a force `eta mu F_n` in the
/// friction direction, `F_n` being the mesh force along the line of action.
///
/// Its generalized force is `eta mu F_n (direction + l_p(s) arm.direction)`: `direction`
/// is the generalized vector of a unit friction force (the friction partner of `H`:
/// paper 001's `a6, -a1, -a2` components for the pinion, opposite for the gear), and the
/// optional arm part carries the moment of the friction force about a gear axis with the
/// time-varying friction arm `l_p(s) = start + s span` over the cycle fraction `s`
/// (paper 001 eq. 9 with `start = sqrt(r_a1^2 - r_b1^2) - eps P_b1` and `span = P_b1`).
/// The sliding direction switches at the pitch point (eq. 8): `eta = -1` for
/// `s < pitch_fraction`, `+1` after. Modelled: the sign of the sliding velocity from
/// kinematics only (rigid-body rolling at the nominal speed, one representative tooth
/// pair per cycle), Coulomb friction without a regularisation, the same form on the back
/// flank. Not modelled: the vibration velocity in the sliding speed, friction on
/// several pairs in contact at once, stick.
#[derive(Debug, Clone, PartialEq)]
pub struct Friction {
    /// Coulomb coefficient `mu >= 0`.
    pub coefficient: f64,
    /// Generalized vector of a unit friction force.
    pub direction: Coupling,
    /// Fraction of the mesh cycle at which the contact passes the pitch point.
    pub pitch_fraction: f64,
    /// Optional moment part with the time-varying friction arm.
    pub arm: Option<FrictionArm>,
}

/// The arm-dependent part of the friction direction: `l_p(s) = start + s span`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrictionArm {
    /// Coupling vector of the direction the arm's variable part follows.
    pub direction: Coupling,
    /// Arm at the start of the contact path (m).
    pub start: f64,
    /// Change of the arm along the path, per unit of path fraction `s` (m).
    pub span: f64,
}

/// The pinion geometry the sliding direction of paper 001's friction follows from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinionGeometry {
    /// Addendum (tip) radius `r_a1` (m).
    pub addendum_radius: f64,
    /// Base radius `r_b1` (m).
    pub base_radius: f64,
    /// Base pitch `p_b1 = 2 pi r_b1 / z_1` (m).
    pub base_pitch: f64,
    /// Transverse contact ratio `eps` (plain).
    pub contact_ratio: f64,
    /// Pressure angle `alpha_n` (rad; the transverse one for a helical pair).
    pub pressure_angle: f64,
}

impl Friction {
    /// Friction with a constant direction switching at `pitch_fraction`.
    pub fn new(coefficient: f64, direction: Coupling, pitch_fraction: f64) -> Self {
        Self {
            coefficient,
            direction,
            pitch_fraction,
            arm: None,
        }
    }

    /// Paper 001's geometry: the pitch fraction and the friction arm from the pinion's
    /// `geometry` (addendum radius `r_a1`, base radius `r_b1`, base pitch `p_b1`, the
    /// contact ratio `eps` and the pressure angle `alpha_n`): `l_p(s) = sqrt(r_a1^2 -
    /// r_b1^2) - eps p_b1 + s p_b1`, `eta = sign(l_p - r_b1 tan alpha_n)`.
    pub fn from_pinion_geometry(
        coefficient: f64,
        direction: Coupling,
        arm_direction: Option<Coupling>,
        geometry: &PinionGeometry,
    ) -> Result<Self> {
        let &PinionGeometry {
            addendum_radius,
            base_radius,
            base_pitch,
            contact_ratio,
            pressure_angle,
        } = geometry;
        if !(addendum_radius > base_radius && base_radius > 0.0 && base_pitch > 0.0) {
            return Err(invalid(
                "friction geometry",
                "it needs addendum radius > base radius > 0 and a positive base pitch",
            ));
        }
        let start =
            (addendum_radius.powi(2) - base_radius.powi(2)).sqrt() - contact_ratio * base_pitch;
        let pitch = base_radius * pressure_angle.tan();
        Ok(Self {
            coefficient,
            direction,
            pitch_fraction: (pitch - start) / base_pitch,
            arm: arm_direction.map(|d| FrictionArm {
                direction: d,
                start,
                span: base_pitch,
            }),
        })
    }

    /// Sliding sign `eta` at mesh angle `theta`.
    #[inline]
    pub fn sliding_sign(&self, theta: f64) -> f64 {
        if cycle_fraction(theta) < self.pitch_fraction {
            -1.0
        } else {
            1.0
        }
    }

    /// `(eta mu, l_p)` at mesh angle `theta` (`l_p = 0` without an arm part).
    #[inline]
    pub fn factors(&self, theta: f64) -> (f64, f64) {
        let em = self.sliding_sign(theta) * self.coefficient;
        let arm = self
            .arm
            .as_ref()
            .map_or(0.0, |a| a.start + cycle_fraction(theta) * a.span);
        (em, arm)
    }

    fn check(&self, n: usize, what: &str) -> Result<()> {
        if !(self.coefficient.is_finite() && self.coefficient >= 0.0) {
            return Err(invalid(
                what,
                "the friction coefficient must be finite and non-negative",
            ));
        }
        if !self.pitch_fraction.is_finite() {
            return Err(invalid(what, "the pitch-point fraction must be finite"));
        }
        self.direction
            .check(n, &format!("{what} (friction direction)"))?;
        if let Some(a) = &self.arm {
            if !(a.start.is_finite() && a.span.is_finite()) {
                return Err(invalid(what, "the friction arm must be finite"));
            }
            a.direction
                .check(n, &format!("{what} (friction arm direction)"))?;
        }
        Ok(())
    }
}

/// A gear mesh: name (for messages), coupling vector `H`, force law, friction, and for a
/// law with a tilt part ([`super::TiltStiffness`]) the tilt coupling `G` (`w = G.q`).
#[derive(Debug, Clone, PartialEq)]
pub struct Mesh {
    /// Mesh name, for messages.
    pub name: String,
    /// Coupling vector `H`: the mesh deflection is `H.q`.
    pub coupling: Coupling,
    /// Force law of the deflection.
    pub law: MeshLaw,
    /// Tooth friction, when modelled.
    pub friction: Option<Friction>,
    /// Tilt coupling `G` (`w = G.q`), for a law with a tilt part.
    pub tilt: Option<Coupling>,
}

impl Mesh {
    /// A mesh without friction.
    pub fn new(name: impl Into<String>, coupling: Coupling, law: MeshLaw) -> Self {
        Self {
            name: name.into(),
            coupling,
            law,
            friction: None,
            tilt: None,
        }
    }

    /// Sets the tilt coupling `G` (the law needs a tilt part, see [`MeshLaw::with_tilt`]).
    pub fn with_tilt(mut self, coupling: Coupling) -> Self {
        self.tilt = Some(coupling);
        self
    }

    /// Adds friction.
    pub fn with_friction(mut self, friction: Friction) -> Self {
        self.friction = Some(friction);
        self
    }
}

/// A bearing or spline clearance: the same piecewise law with a constant stiffness, on a
/// coupling vector (a single DOF for a per-axis bearing clearance, a relative rotation
/// times the radius for a spline flank clearance).
#[derive(Debug, Clone, PartialEq)]
pub struct Clearance {
    /// Clearance name, for messages.
    pub name: String,
    /// Coupling vector: the deflection across the clearance is its dot product with `q`.
    pub coupling: Coupling,
    /// Force law of the deflection (a dead zone).
    pub law: MeshLaw,
}

impl Clearance {
    /// Stiffness `k`, damping `c`, half clearance `half`, stiffness ratio `inside_ratio` inside.
    pub fn new(
        name: impl Into<String>,
        coupling: Coupling,
        k: f64,
        c: f64,
        half: f64,
        inside_ratio: f64,
    ) -> Self {
        Self {
            name: name.into(),
            coupling,
            law: MeshLaw::clearance(k, c, half, inside_ratio),
        }
    }
}

/// One load term: `amplitude cos(frequency t + phase)` along `coupling` (frequency 0 and
/// phase 0: a constant load).
#[derive(Debug, Clone, PartialEq)]
pub struct LoadTerm {
    /// Direction the load acts along (generalised forces per unit amplitude).
    pub coupling: Coupling,
    /// Amplitude (N or N m).
    pub amplitude: f64,
    /// Angular frequency (rad/s).
    pub frequency: f64,
    /// Phase (rad).
    pub phase: f64,
}

impl LoadTerm {
    /// The term's value at time `t` (s).
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        if self.frequency == 0.0 && self.phase == 0.0 {
            self.amplitude
        } else {
            self.amplitude * (self.frequency * t + self.phase).cos()
        }
    }
}

/// A user load function `f(t)`, adding into the force vector.
pub type LoadFn = Arc<dyn Fn(f64, &mut [f64]) + Send + Sync>;

/// The external load `f(t)`: a sum of harmonic terms and an optional custom function.
#[derive(Clone, Default)]
pub struct Load {
    /// Harmonic terms.
    pub terms: Vec<LoadTerm>,
    /// A load of one's own, added to the terms.
    pub custom: Option<LoadFn>,
}

impl fmt::Debug for Load {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Load")
            .field("terms", &self.terms)
            .field("custom", &self.custom.as_ref().map(|_| "Fn(t, f)"))
            .finish()
    }
}

impl PartialEq for Load {
    fn eq(&self, other: &Self) -> bool {
        self.terms == other.terms && self.custom.is_none() && other.custom.is_none()
    }
}

impl Load {
    /// A constant load (force or torque) along `coupling`.
    pub fn add_constant(&mut self, coupling: Coupling, value: f64) {
        self.terms.push(LoadTerm {
            coupling,
            amplitude: value,
            frequency: 0.0,
            phase: 0.0,
        });
    }

    /// `amplitude cos(frequency t + phase)` along `coupling`.
    pub fn add_harmonic(&mut self, coupling: Coupling, amplitude: f64, frequency: f64, phase: f64) {
        self.terms.push(LoadTerm {
            coupling,
            amplitude,
            frequency,
            phase,
        });
    }

    /// Mass unbalance `m e` on a shaft spinning at `omega`: the rotating force
    /// `m e omega^2 (cos(omega t + phase), sin(omega t + phase))` on DOFs `x` and `y`.
    pub fn add_unbalance(&mut self, x: usize, y: usize, m_e: f64, omega: f64, phase: f64) {
        let f = m_e * omega * omega;
        self.add_harmonic(Coupling::unit(x, 1.0), f, omega, phase);
        self.add_harmonic(Coupling::unit(y, 1.0), f, omega, phase - FRAC_PI_2);
    }

    /// Adds `f(t)` into `out`.
    #[inline]
    pub fn add_to(&self, t: f64, out: &mut [f64]) {
        for term in &self.terms {
            term.coupling.axpy(term.value(t), out);
        }
        if let Some(c) = &self.custom {
            c(t, out);
        }
    }

    /// Shortest period among the harmonic terms.
    pub(crate) fn shortest_period(&self) -> Option<f64> {
        self.terms
            .iter()
            .filter(|t| t.frequency != 0.0)
            .map(|t| std::f64::consts::TAU / t.frequency.abs())
            .reduce(f64::min)
    }
}

/// Position, velocity and time.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// Time (s).
    pub t: f64,
    /// Displacements.
    pub q: DVector<f64>,
    /// Velocities.
    pub v: DVector<f64>,
}

impl State {
    /// A state at time `t`.
    pub fn new(t: f64, q: DVector<f64>, v: DVector<f64>) -> Self {
        Self { t, q, v }
    }

    /// At rest at the origin.
    pub fn rest(n: usize) -> Self {
        Self::new(0.0, DVector::zeros(n), DVector::zeros(n))
    }

    /// An error unless `q` and `v` both have `n` entries (the initial state of a run).
    pub(crate) fn check_dimension(&self, n: usize) -> Result<()> {
        if self.q.len() != n || self.v.len() != n {
            return Err(DynamicsError::Dimension {
                what: "the initial state".into(),
                expected: n,
                found: self.q.len().min(self.v.len()),
            });
        }
        Ok(())
    }
}

/// Receives the samples of a run.
pub trait Observer {
    /// One sample: time `t`, displacements `q`, velocities `v`.
    fn observe(&mut self, t: f64, q: &[f64], v: &[f64]);

    /// One sample at the end of a step together with the excitations the integrator
    /// evaluated at that time, one per mesh then clearance in the order of
    /// [`SecondOrderSystem::element_eval`] (RK4's flat kernel hands them over; an observer
    /// that evaluates the mesh laws can take them with
    /// [`SecondOrderSystem::element_eval_with`] instead of evaluating the excitation
    /// again). By default [`Observer::observe`].
    fn observe_excited(&mut self, t: f64, q: &[f64], v: &[f64], excitations: &[Excitation]) {
        let _ = excitations;
        self.observe(t, q, v);
    }
}

impl<F: FnMut(f64, &[f64], &[f64])> Observer for F {
    fn observe(&mut self, t: f64, q: &[f64], v: &[f64]) {
        self(t, q, v)
    }
}

/// When a run hands states to its [`Observer`]. Fixed-step integrators interpolate
/// between steps (cubic Hermite in `q`, `v`) unless a sample falls on a step; RK45
/// uses its dense output.
#[derive(Debug, Clone, PartialEq)]
pub enum Sampling {
    /// No samples.
    None,
    /// After every step (for fixed steps) or every accepted step (RK45).
    EveryStep,
    /// `start + k interval` for `k = 0, 1, ...` within the run.
    Uniform {
        /// First sample time.
        start: f64,
        /// Time between samples.
        interval: f64,
    },
    /// Increasing times.
    Times(Vec<f64>),
}

/// Walks through the sample times of a run.
pub(crate) struct Clock<'s> {
    sampling: &'s Sampling,
    k: usize,
    t_end: f64,
    slack: f64,
}

impl<'s> Clock<'s> {
    pub(crate) fn new(sampling: &'s Sampling, t0: f64, t_end: f64) -> Result<Self> {
        let slack = 1e-12 * (t_end - t0).abs().max(t0.abs()).max(1e-300);
        let mut c = Self {
            sampling,
            k: 0,
            t_end,
            slack,
        };
        match sampling {
            Sampling::Uniform { start, interval } => {
                if !(interval.is_finite() && *interval > 0.0 && start.is_finite()) {
                    return Err(invalid(
                        "sampling",
                        "the interval must be positive and finite",
                    ));
                }
                if *start < t0 - slack {
                    c.k = ((t0 - slack - start) / interval).ceil().max(0.0) as usize;
                }
            }
            Sampling::Times(ts) => {
                if ts.windows(2).any(|w| w[1] <= w[0]) || ts.iter().any(|t| !t.is_finite()) {
                    return Err(invalid(
                        "sampling",
                        "the sample times must increase strictly",
                    ));
                }
                c.k = ts.partition_point(|&t| t < t0 - slack);
            }
            Sampling::None | Sampling::EveryStep => {}
        }
        Ok(c)
    }

    /// The next sample time not beyond the end of the run.
    #[inline]
    pub(crate) fn peek(&self) -> Option<f64> {
        let t = match self.sampling {
            Sampling::Uniform { start, interval } => start + self.k as f64 * interval,
            Sampling::Times(ts) => *ts.get(self.k)?,
            Sampling::None | Sampling::EveryStep => return None,
        };
        (t <= self.t_end + self.slack).then_some(t)
    }

    #[inline]
    pub(crate) fn advance(&mut self) {
        self.k += 1;
    }

    pub(crate) fn every_step(&self) -> bool {
        matches!(self.sampling, Sampling::EveryStep)
    }

    /// Whether `t` is the same time as `u` for sampling purposes.
    #[inline]
    pub(crate) fn same(&self, t: f64, u: f64) -> bool {
        (t - u).abs() <= self.slack
    }
}

/// Divergence guard: a run stops when a state is not finite or a mesh or clearance
/// deflection `|H.q|` exceeds `max_deflection`. `None`: `1e6` times the largest half
/// backlash or transmission-error amplitude of the system (no amplitude limit when both
/// are zero; non-finite states are always caught).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DivergenceCheck {
    /// Largest deflection allowed (the automatic limit when `None`).
    pub max_deflection: Option<f64>,
}

/// What a run did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunStats {
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps (RK45).
    pub rejected_steps: u64,
    /// Newton iterations in total (Newmark).
    pub newton_iterations: u64,
    /// Grid steps that Newmark replaced by halved sub-steps after a Newton failure.
    pub subdivided_steps: u64,
    /// The deepest halving of those (the smallest step used is `h / 2^max_halvings`).
    pub max_halvings: u32,
    /// Steps (or sub-steps) Newmark solved with a mesh held on its contact boundary
    /// because the step equation had no root (a law whose damping acts only in contact).
    pub boundary_steps: u64,
    /// Evaluations of the right-hand side (RK4, RK45).
    pub rhs_evaluations: u64,
    /// Samples handed to the observer.
    pub samples: u64,
}

/// The assembled second-order system; see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct SecondOrderSystem {
    /// Mass matrix `M` (symmetric positive definite).
    pub mass: DMatrix<f64>,
    /// Velocity matrix `C + G` (damping and gyroscopic).
    pub velocity: DMatrix<f64>,
    /// Linear stiffness `K` without the meshes.
    pub stiffness: DMatrix<f64>,
    /// Gear meshes (nonlinear force laws on coupling vectors).
    pub meshes: Vec<Mesh>,
    /// Bearing and spline clearances.
    pub clearances: Vec<Clearance>,
    /// External load `F(t)`.
    pub load: Load,
}

/// A nonlinear element (mesh or clearance) as the integrators see it.
pub(crate) struct Elem<'a> {
    pub name: &'a str,
    pub h: &'a Coupling,
    pub law: &'a MeshLaw,
    pub friction: Option<&'a Friction>,
    pub tilt: Option<&'a Coupling>,
}

impl SecondOrderSystem {
    /// A system without meshes and loads; checks the shapes.
    pub fn new(
        mass: DMatrix<f64>,
        velocity: DMatrix<f64>,
        stiffness: DMatrix<f64>,
    ) -> Result<Self> {
        let s = Self {
            mass,
            velocity,
            stiffness,
            meshes: Vec::new(),
            clearances: Vec::new(),
            load: Load::default(),
        };
        s.check_matrices()?;
        Ok(s)
    }

    /// Number of degrees of freedom.
    pub fn ndof(&self) -> usize {
        self.mass.nrows()
    }

    /// Adds a mesh after checking it.
    pub fn add_mesh(&mut self, mesh: Mesh) -> Result<()> {
        check_mesh(&mesh, self.ndof())?;
        self.meshes.push(mesh);
        Ok(())
    }

    /// Adds a clearance after checking it.
    pub fn add_clearance(&mut self, c: Clearance) -> Result<()> {
        let what = format!("clearance `{}`", c.name);
        c.coupling.check(self.ndof(), &what)?;
        c.law.validate(&what)?;
        self.clearances.push(c);
        Ok(())
    }

    fn check_matrices(&self) -> Result<()> {
        let n = self.mass.nrows();
        for (what, m) in [
            ("the mass matrix", &self.mass),
            ("the velocity matrix", &self.velocity),
            ("the stiffness matrix", &self.stiffness),
        ] {
            if m.nrows() != n || m.ncols() != n {
                return Err(DynamicsError::Dimension {
                    what: format!("{what} ({}x{})", m.nrows(), m.ncols()),
                    expected: n,
                    found: if m.nrows() != n { m.nrows() } else { m.ncols() },
                });
            }
            if m.iter().any(|x| !x.is_finite()) {
                return Err(invalid(what, "an entry is not finite"));
            }
        }
        if n == 0 {
            return Err(invalid("system", "it has no degrees of freedom"));
        }
        Ok(())
    }

    /// Checks everything (the integrators call this).
    pub fn validate(&self) -> Result<()> {
        self.check_matrices()?;
        let n = self.ndof();
        for m in &self.meshes {
            check_mesh(m, n)?;
        }
        for c in &self.clearances {
            let what = format!("clearance `{}`", c.name);
            c.coupling.check(n, &what)?;
            c.law.validate(&what)?;
        }
        for (i, t) in self.load.terms.iter().enumerate() {
            t.coupling.check(n, &format!("load term {}", i + 1))?;
            if !(t.amplitude.is_finite() && t.frequency.is_finite() && t.phase.is_finite()) {
                return Err(invalid(format!("load term {}", i + 1), "it is not finite"));
            }
        }
        Ok(())
    }

    pub(crate) fn elements(&self) -> Vec<Elem<'_>> {
        self.elements_iter().collect()
    }

    /// External load `f(t)` into `out` (overwritten).
    pub fn external_force(&self, t: f64, out: &mut [f64]) {
        out.fill(0.0);
        self.load.add_to(t, out);
    }

    /// Adds the generalized mesh and clearance forces `sum_i w_i F_i` at `(t, q, v)` into `out`.
    pub fn add_nonlinear_force(&self, t: f64, q: &[f64], v: &[f64], out: &mut [f64]) {
        for e in self.elements_iter() {
            let x = e.law.excitation(t);
            let m = match e.tilt {
                None => e.law.force(&x, e.h.dot(q), e.h.dot(v)),
                Some(g) => {
                    let (m, tl) = e.law.force_tilt(&x, e.h.dot(q), g.dot(q), e.h.dot(v));
                    g.axpy(tl.moment, out);
                    m
                }
            };
            e.h.axpy(m.force, out);
            if let Some(fr) = e.friction {
                let (em, arm) = fr.factors(x.theta);
                fr.direction.axpy(em * m.force, out);
                if let Some(a) = &fr.arm {
                    a.direction.axpy(em * arm * m.force, out);
                }
            }
        }
    }

    fn elements_iter(&self) -> impl Iterator<Item = Elem<'_>> {
        self.meshes
            .iter()
            .map(|m| Elem {
                name: &m.name,
                h: &m.coupling,
                law: &m.law,
                friction: m.friction.as_ref(),
                tilt: m.tilt.as_ref(),
            })
            .chain(self.clearances.iter().map(|c| Elem {
                name: &c.name,
                h: &c.coupling,
                law: &c.law,
                friction: None,
                tilt: None,
            }))
    }

    /// Mesh `i` (meshes first, then clearances) evaluated at `(t, q, v)`.
    pub fn element_eval(&self, i: usize, t: f64, q: &[f64], v: &[f64]) -> Option<MeshEval> {
        let e = self.elements_iter().nth(i)?;
        Some(eval_element(&e, &e.law.excitation(t), q, v))
    }

    /// [`Self::element_eval`] with the excitation `x` of element `i` at the sample's time
    /// given (as [`Observer::observe_excited`] hands it over) instead of evaluated.
    pub fn element_eval_with(
        &self,
        i: usize,
        x: &Excitation,
        q: &[f64],
        v: &[f64],
    ) -> Option<MeshEval> {
        let e = self.elements_iter().nth(i)?;
        Some(eval_element(&e, x, q, v))
    }

    /// Names of the meshes then the clearances, in the order of [`Self::element_eval`].
    pub fn element_names(&self) -> Vec<&str> {
        self.elements_iter().map(|e| e.name).collect()
    }

    /// Residual `M a + C v + K q + sum w F - f` (for checks).
    pub fn residual(
        &self,
        t: f64,
        q: &DVector<f64>,
        v: &DVector<f64>,
        a: &DVector<f64>,
    ) -> DVector<f64> {
        let mut r = &self.mass * a + &self.velocity * v + &self.stiffness * q;
        self.add_nonlinear_force(t, q.as_slice(), v.as_slice(), r.as_mut_slice());
        let mut f = DVector::zeros(self.ndof());
        self.load.add_to(t, f.as_mut_slice());
        r - f
    }

    /// The deflection limit of [`DivergenceCheck`].
    pub(crate) fn deflection_limit(&self, d: &DivergenceCheck) -> f64 {
        if let Some(m) = d.max_deflection {
            return m;
        }
        let scale = self
            .elements_iter()
            .map(|e| e.law.half_backlash().max(e.law.error.max_abs()))
            .fold(0.0, f64::max);
        if scale > 0.0 {
            1e6 * scale
        } else {
            f64::INFINITY
        }
    }

    /// Shortest excitation period (meshes and harmonic loads), if any.
    pub(crate) fn shortest_period(&self) -> Option<f64> {
        let mesh = self
            .elements_iter()
            .filter(|e| e.law.mesh_frequency != 0.0)
            .map(|e| std::f64::consts::TAU / e.law.mesh_frequency.abs())
            .reduce(f64::min);
        match (mesh, self.load.shortest_period()) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }
}

fn check_mesh(mesh: &Mesh, n: usize) -> Result<()> {
    let what = format!("mesh `{}`", mesh.name);
    mesh.coupling.check(n, &what)?;
    mesh.law.validate(&what)?;
    match (&mesh.tilt, &mesh.law.tilt) {
        (Some(g), Some(_)) => g.check(n, &format!("{what} (tilt coupling)"))?,
        (None, None) => {}
        _ => {
            return Err(invalid(
                what,
                "a tilt coupling needs a law with a tilt part and the reverse",
            ))
        }
    }
    if let Some(f) = &mesh.friction {
        f.check(n, &what)?;
    }
    Ok(())
}

/// State entries below this magnitude are set to zero after every step (`flush_tiny`).
/// Far below anything physical in SI units (a displacement of 1e-150 m, a velocity of
/// 1e-150 m/s), far above the subnormal range (below 2.2e-308).
pub const FLUSH_BELOW: f64 = 1e-150;

/// `x` with entries below [`FLUSH_BELOW`] in magnitude set to zero (NaN is kept).
///
/// Why: a DOF the excitation does not reach (an axial set decoupled from the meshes, say)
/// decays from its start value step after step, and over a continuation sweep it reaches
/// subnormal numbers, on which every multiply costs the processor some hundred cycles.
/// Measured on paper 000's split-torque sweep: five such DOF from 3400 rpm on made
/// every later Newmark step 45 % slower (6.2 -> 8.9 us). Flushing them changes no
/// result that can be told from zero.
#[inline]
pub(crate) fn flush_tiny(x: &mut [f64]) {
    for v in x {
        *v = flushed(*v);
    }
}

/// One entry of [`flush_tiny`], for loops that compute the state entry by entry.
#[inline(always)]
pub(crate) fn flushed(x: f64) -> f64 {
    if x.abs() < FLUSH_BELOW {
        0.0
    } else {
        x
    }
}

/// Element `e`'s law at `(q, v)` with the excitation `x`.
#[inline]
fn eval_element(e: &Elem<'_>, x: &Excitation, q: &[f64], v: &[f64]) -> MeshEval {
    let w = e.tilt.map_or(0.0, |g| g.dot(q));
    e.law.force_tilt(x, e.h.dot(q), w, e.h.dot(v)).0
}

/// Stops a run on non-finite states or runaway deflections, naming the mesh.
#[inline]
pub(crate) fn check_divergence(
    elems: &[Elem<'_>],
    t: f64,
    q: &[f64],
    v: &[f64],
    limit: f64,
) -> Result<()> {
    let mut worst: Option<(usize, f64)> = None;
    for (i, e) in elems.iter().enumerate() {
        let u = e.h.dot(q);
        if !u.is_finite() || u.abs() > limit {
            worst = Some((i, u));
            break;
        }
    }
    if worst.is_none() {
        let finite = q.iter().chain(v.iter()).all(|x| x.is_finite());
        if finite {
            return Ok(());
        }
    }
    Err(diverged(elems, t, q, limit, worst))
}

#[cold]
fn diverged(
    elems: &[Elem<'_>],
    t: f64,
    q: &[f64],
    limit: f64,
    worst: Option<(usize, f64)>,
) -> DynamicsError {
    match worst {
        Some((i, u)) => DynamicsError::Diverged {
            time: t,
            mesh: elems[i].name.to_string(),
            deflection: u - elems[i].law.excitation(t).error,
            limit,
        },
        None => {
            let dof = q.iter().position(|x| !x.is_finite()).unwrap_or(0);
            DynamicsError::Diverged {
                time: t,
                mesh: format!("(none; degree of freedom {dof} is not finite)"),
                deflection: f64::NAN,
                limit,
            }
        }
    }
}

/// One step of an integrator: the state `(q0, v0)` at `t0` and `(q1, v1)` at `t1`.
pub(crate) struct StepEnds<'s> {
    pub(crate) t0: f64,
    pub(crate) t1: f64,
    pub(crate) q0: &'s [f64],
    pub(crate) v0: &'s [f64],
    pub(crate) q1: &'s [f64],
    pub(crate) v1: &'s [f64],
}

/// Hands the samples in `(t0, t1]` of the step `ends` to the observer, interpolating
/// between its two states with cubic Hermite polynomials (fourth-order accurate in `q`)
/// into `buffer` (displacements, velocities), or using the end state when a sample
/// falls on `t1`.
#[inline]
pub(crate) fn emit_between<O: Observer + ?Sized>(
    clock: &mut Clock<'_>,
    ends: &StepEnds<'_>,
    buffer: (&mut [f64], &mut [f64]),
    obs: &mut O,
    stats: &mut RunStats,
) {
    let StepEnds {
        t0,
        t1,
        q0,
        v0,
        q1,
        v1,
    } = *ends;
    let (bq, bv) = buffer;
    if clock.every_step() {
        obs.observe(t1, q1, v1);
        stats.samples += 1;
        return;
    }
    while let Some(ts) = clock.peek() {
        if clock.same(ts, t1) {
            obs.observe(ts, q1, v1);
        } else if ts > t1 {
            break;
        } else if ts < t0 && !clock.same(ts, t0) {
            // Before this interval (already passed): skip.
            clock.advance();
            continue;
        } else {
            let h = t1 - t0;
            let th = ((ts - t0) / h).clamp(0.0, 1.0);
            let (t2, t3) = (th * th, th * th * th);
            let h00 = 2.0 * t3 - 3.0 * t2 + 1.0;
            let h10 = t3 - 2.0 * t2 + th;
            let h01 = -2.0 * t3 + 3.0 * t2;
            let h11 = t3 - t2;
            let d00 = (6.0 * t2 - 6.0 * th) / h;
            let d10 = 3.0 * t2 - 4.0 * th + 1.0;
            let d01 = -d00;
            let d11 = 3.0 * t2 - 2.0 * th;
            for i in 0..q0.len() {
                bq[i] = h00 * q0[i] + h10 * h * v0[i] + h01 * q1[i] + h11 * h * v1[i];
                bv[i] = d00 * q0[i] + d10 * v0[i] + d01 * q1[i] + d11 * v1[i];
            }
            obs.observe(ts, bq, bv);
        }
        stats.samples += 1;
        clock.advance();
    }
}

/// Emits the samples that fall on the initial time of a run.
pub(crate) fn emit_initial<O: Observer + ?Sized>(
    clock: &mut Clock<'_>,
    t0: f64,
    q: &[f64],
    v: &[f64],
    obs: &mut O,
    stats: &mut RunStats,
) {
    while let Some(ts) = clock.peek() {
        if clock.same(ts, t0) {
            obs.observe(ts, q, v);
            stats.samples += 1;
            clock.advance();
        } else {
            break;
        }
    }
}

/// Number of fixed steps of size `h` from `t0` to `t_end`, refusing spans that are not a
/// whole number of steps.
pub(crate) fn whole_steps(t0: f64, t_end: f64, h: f64) -> Result<u64> {
    let span = t_end - t0;
    if !(span.is_finite() && span >= 0.0) {
        return Err(DynamicsError::TimeSpan {
            why: format!("the end time {t_end} is before the start time {t0}"),
        });
    }
    let n = (span / h).round();
    if (n * h - span).abs() > 1e-9 * span.max(h) {
        return Err(DynamicsError::TimeSpan {
            why: format!(
                "the span {span} is not a whole number of steps of {h} ({} steps); adjust the step or the end time",
                span / h
            ),
        });
    }
    Ok(n as u64)
}
