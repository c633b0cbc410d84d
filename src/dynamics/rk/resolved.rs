//! Mesh and clearance laws resolved at set-up for RK4's fused small-system step (issue
//! 16, `docs/performance.md`, "Small systems near the machine's limit").
//!
//! [`MeshLaw::excitation_phasor`] and [`MeshLaw::force`] handle every law: a back side of
//! its own, a tilt part, friction, phases per harmonic, tables, optional backlash. On the
//! hot path of a one-DOF sweep that generality is most of the cost: the excitation
//! matches over the stiffness and error kinds, looks coefficients up with a default of
//! zero, and builds a whole [`MeshEval`](super::super::mesh_law::MeshEval) for one force. A
//! [`Scalar`] law is chosen once, when [`super::Rk4`] is built, for an element without a
//! back side, tilt part or friction whose stiffness and error are of the forms below; it
//! keeps the coefficients padded to one length, the backlash terms precomputed and the
//! coupling vector dense in an array of the system's size. Its arithmetic is the general
//! law's, operation for operation and in the same order, so the fused step with resolved
//! laws is the fused step with the general ones bit for bit (tested in `rk::fast`).

use super::super::mesh_law::{
    DampingMode, Excitation, Harmonics, MeshLaw, Stiffness, TransmissionError,
};
use super::super::system::Elem;
use super::fast::MAX_DOF;

/// A stiffness series from the phasor `(sin theta, cos theta)`.
#[derive(Debug, Clone, PartialEq)]
enum Series {
    /// `k`.
    Constant(f64),
    /// `mean (1 + sum_n a_n cos(n theta))` (harmonic without phases; ISO 6336's one
    /// harmonic).
    Relative { mean: f64, a: Vec<f64> },
    /// `k0 + sum_j a_j cos(j theta) + b_j sin(j theta)`, `a` and `b` of one length.
    Fourier { k0: f64, a: Vec<f64>, b: Vec<f64> },
}

impl Series {
    /// The series of `s` when it has one of the resolved forms.
    fn of(s: &Stiffness) -> Option<Self> {
        Some(match s {
            Stiffness::Constant(k) => Series::Constant(*k),
            Stiffness::Harmonic {
                mean,
                amplitudes,
                phases,
            } if phases.iter().all(|&p| p == 0.0) => Series::Relative {
                mean: *mean,
                a: amplitudes.clone(),
            },
            Stiffness::Iso6336 { mean, fluctuation } => Series::Relative {
                mean: *mean,
                a: vec![*fluctuation],
            },
            Stiffness::Fourier { k0, a, b } => {
                let (a, b) = padded(a, b);
                Series::Fourier { k0: *k0, a, b }
            }
            _ => return None,
        })
    }

    /// [`Stiffness::value_phasor`]'s arithmetic.
    #[inline(always)]
    fn value(&self, theta: f64, base: (f64, f64)) -> f64 {
        match self {
            Series::Constant(k) => *k,
            Series::Relative { mean, a } => {
                let mut sum = 1.0;
                let mut h = Harmonics::with_base(theta, base);
                for &an in a {
                    let (_, cs) = h.next_sin_cos();
                    sum += an * cs;
                }
                mean * sum
            }
            Series::Fourier { k0, a, b } => {
                let mut k = *k0;
                let mut h = Harmonics::with_base(theta, base);
                for (&aj, &bj) in a.iter().zip(b) {
                    let (sn, cs) = h.next_sin_cos();
                    k += aj * cs + bj * sn;
                }
                k
            }
        }
    }
}

/// A transmission error from the phasor.
#[derive(Debug, Clone, PartialEq)]
enum ErrorSeries {
    /// No error.
    None,
    /// `sum_n e_n cos(n theta)` (harmonic without phases).
    Harmonic(Vec<f64>),
    /// `e0 + sum_j a_j cos(j theta) + b_j sin(j theta)`, `a` and `b` of one length.
    Fourier { e0: f64, a: Vec<f64>, b: Vec<f64> },
    /// Any other form: the law's own [`TransmissionError::eval_phasor`].
    General,
}

impl ErrorSeries {
    fn of(e: &TransmissionError) -> Self {
        match e {
            TransmissionError::None => ErrorSeries::None,
            TransmissionError::Harmonic { amplitudes, phases }
                if phases.iter().all(|&p| p == 0.0) =>
            {
                ErrorSeries::Harmonic(amplitudes.clone())
            }
            TransmissionError::Fourier { e0, a, b } => {
                let (a, b) = padded(a, b);
                ErrorSeries::Fourier { e0: *e0, a, b }
            }
            _ => ErrorSeries::General,
        }
    }

    /// `(e, de/dt)`: [`TransmissionError::eval_phasor`]'s arithmetic.
    #[inline(always)]
    fn eval(&self, law: &MeshLaw, theta: f64, base: (f64, f64)) -> (f64, f64) {
        let omega_m = law.mesh_frequency;
        match self {
            ErrorSeries::None => (0.0, 0.0),
            ErrorSeries::Harmonic(amplitudes) => {
                let (mut e, mut de) = (0.0, 0.0);
                let mut h = Harmonics::with_base(theta, base);
                for (n, &a) in amplitudes.iter().enumerate() {
                    let nn = (n + 1) as f64;
                    let (sn, cs) = h.next_sin_cos();
                    e += a * cs;
                    de -= a * nn * sn;
                }
                (e, de * omega_m)
            }
            ErrorSeries::Fourier { e0, a, b } => {
                let (mut e, mut de) = (*e0, 0.0);
                let mut h = Harmonics::with_base(theta, base);
                for (j, (&aj, &bj)) in a.iter().zip(b).enumerate() {
                    let jj = (j + 1) as f64;
                    let (sn, cs) = h.next_sin_cos();
                    e += aj * cs + bj * sn;
                    de += jj * (-aj * sn + bj * cs);
                }
                (e, de * omega_m)
            }
            ErrorSeries::General => law.error.eval_phasor(theta, omega_m, base),
        }
    }
}

/// `a` and `b` padded with zeros to the longer length (the general law's `get(j)
/// .unwrap_or(0.0)`, whose products with zero it keeps).
fn padded(a: &[f64], b: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let m = a.len().max(b.len());
    let pad = |x: &[f64]| {
        let mut v = x.to_vec();
        v.resize(m, 0.0);
        v
    };
    (pad(a), pad(b))
}

/// A scalar mesh or clearance law resolved at set-up: the drive stiffness on both
/// flanks, an error, the backlash with its shift `(1 - alpha) b`, the damping, and the
/// coupling `H` and `M^-1 H` dense over the system's `n <= 8` DOF.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Scalar {
    stiffness: Series,
    error: ErrorSeries,
    /// Half backlash `b` (0: always in contact).
    half: f64,
    /// Stiffness ratio `alpha` inside the gap.
    alpha: f64,
    /// `(1 - alpha) b`.
    shift: f64,
    /// Damping coefficient.
    damping: f64,
    /// No damping inside the gap ([`DampingMode::InContact`]).
    undamped_open: bool,
    /// `H`, zero beyond the system's DOF.
    h: [f64; MAX_DOF],
    /// `M^-1 H`.
    minv_h: [f64; MAX_DOF],
}

impl Scalar {
    /// The resolved form of element `e` with `M^-1 H = minv_h`, or `None` when the
    /// element needs the general law (a back side of its own, a tilt part, friction, a
    /// stiffness of the cycle fraction, harmonics with phases) or the system has more than
    /// [`MAX_DOF`] DOF.
    pub(super) fn of(e: &Elem<'_>, n: usize, minv_h: &[f64]) -> Option<Self> {
        let law = e.law;
        if n > MAX_DOF
            || minv_h.len() != n
            || law.back.is_some()
            || law.tilt.is_some()
            || e.tilt.is_some()
            || e.friction.is_some()
        {
            return None;
        }
        let stiffness = Series::of(&law.stiffness)?;
        let (half, alpha) = law
            .backlash
            .map_or((0.0, 0.0), |b| (b.half, b.inside_ratio));
        let mut h = [0.0; MAX_DOF];
        for (i, v) in e.h.entries() {
            *h.get_mut(i)? = v;
        }
        let mut m = [0.0; MAX_DOF];
        m[..n].copy_from_slice(minv_h);
        Some(Self {
            stiffness,
            error: ErrorSeries::of(&law.error),
            half,
            alpha,
            shift: (1.0 - alpha) * half,
            damping: law.damping,
            undamped_open: law.damping_mode == DampingMode::InContact,
            h,
            minv_h: m,
        })
    }

    /// The excitation of `law` at `t` with `sin_cos` of its angle `base` (from the rotor;
    /// unused by a constant stiffness without error): [`MeshLaw::excitation_phasor`]'s
    /// numbers.
    #[inline(always)]
    pub(super) fn excitation(&self, law: &MeshLaw, t: f64, base: (f64, f64)) -> Excitation {
        let theta = law.angle(t);
        let k = self.stiffness.value(theta, base);
        let (error, error_rate) = self.error.eval(law, theta, base);
        Excitation {
            theta,
            k_drive: k,
            k_back: k,
            error,
            error_rate,
            ..Excitation::default()
        }
    }

    /// `H.x` as the sparse product makes it (the zeros of the dense `H` add exact zeros):
    /// the mesh deflection `H.q`, or its rate `H.v`.
    #[inline(always)]
    pub(super) fn deflection<const N: usize>(&self, x: &[f64; N]) -> f64 {
        let mut u = 0.0;
        for (hi, xi) in self.h.iter().zip(x) {
            u += hi * xi;
        }
        u
    }

    /// Adds `-F M^-1 H` at `(q, v)` to `a`: [`MeshLaw::force`]'s arithmetic, with `H.q`
    /// as the sparse product makes it (the zeros of the dense `H` add exact zeros).
    #[inline(always)]
    pub(super) fn add_force<const N: usize>(
        &self,
        x: &Excitation,
        q: &[f64; N],
        v: &[f64; N],
        a: &mut [f64; N],
    ) {
        self.add_force_with::<N>(x.k_drive, x.error, x.error_rate, q, v, a);
    }

    /// [`Scalar::add_force`] with the excitation's drive stiffness `k_drive`, error and
    /// error rate given as numbers (the flat kernel's, `rk/flat.rs`).
    #[inline(always)]
    pub(super) fn add_force_with<const N: usize>(
        &self,
        k_drive: f64,
        error: f64,
        error_rate: f64,
        q: &[f64; N],
        v: &[f64; N],
        a: &mut [f64; N],
    ) {
        let u = self.deflection::<N>(q);
        let u_dot = self.deflection::<N>(v);
        let delta = u - error;
        let rate = u_dot - error_rate;
        // The contact branch: far from the gap the first test decides (predicted).
        let (d, factor, open) = if self.half == 0.0 {
            (delta, 1.0, false)
        } else if delta > self.half {
            (delta - self.shift, 1.0, false)
        } else if delta < -self.half {
            (delta + self.shift, 1.0, false)
        } else {
            (delta, self.alpha, true)
        };
        let k = factor * k_drive;
        let elastic = k * d;
        let c = if open && self.undamped_open {
            0.0
        } else {
            self.damping
        };
        let f = elastic + c * rate;
        if f == 0.0 {
            return;
        }
        for (ai, mi) in a.iter_mut().zip(&self.minv_h) {
            *ai -= f * mi;
        }
    }
}
