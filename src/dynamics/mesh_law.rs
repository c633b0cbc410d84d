//! The scalar force law of one gear mesh (or clearance): time-varying stiffness,
//! static transmission error, damping on the deflection rate, piecewise backlash with
//! a stiffness ratio inside the gap, and a separate back-side stiffness.
//!
//! Everything is a function of the *mesh angle* `theta = w_m t + phase` (radians of the
//! mesh cycle: one mesh period is `2 pi`), so each mesh runs at its own phase. Periodic
//! tables and the rectangular wave use the *cycle fraction* `s = frac(theta / 2 pi)`.
//!
//! The force along the line of action, for deflection `delta = H.q - e(t)`:
//!
//! ```text
//! F = k_d(theta) (delta - (1 - alpha) b)          delta >  b      (drive side)
//! F = alpha k_d(theta) delta                      0 <= delta <= b  (open, inside the gap)
//! F = alpha k_b(theta') delta                     -b <= delta < 0  (open)
//! F = k_b(theta') (delta + (1 - alpha) b)         delta < -b      (back side)
//!   + c delta'                                    (damping on the deflection rate)
//! ```
//!
//! with `b` the half backlash, `alpha` the stiffness ratio inside the gap, `k_d` the
//! drive-side stiffness and `k_b` the back-side stiffness evaluated at the shifted angle
//! `theta' = theta + back_phase`. This is the continuous form of paper 001's eq. (10)
//! from the reading notes in docs/papers.md: paper 001 prints `b alpha`
//! inside the gap, which jumps at `-b`. With `alpha = 0` it is paper 004's eq. (2b) and
//! paper 000's piecewise function. Splitting the gap at `delta = 0` between `k_d` and
//! `k_b` keeps the law continuous when the two sides differ. With `b = 0` the law is
//! linear on each side (`k_d` for `delta >= 0`, `k_b` below).
//!
//! A law may carry a second coordinate, the tilt part of paper 003's helical mesh
//! ([`TiltStiffness`]): a symmetric 2x2 stiffness on the deflection and a tilt coordinate
//! `w = G.q`, switched by the same contact state ([`MeshLaw::force_tilt`]).

use std::f64::consts::TAU;

use super::{invalid, Result};

/// Fraction of the mesh cycle in `[0, 1)` for a mesh angle `theta` (radians).
#[inline]
pub fn cycle_fraction(theta: f64) -> f64 {
    let s = theta / TAU;
    let f = s - s.floor();
    if f >= 1.0 {
        0.0
    } else {
        f
    }
}

/// A periodic function of the cycle fraction given by points, linearly interpolated,
/// wrapping from the last point to the first one of the next cycle.
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicTable {
    s: Vec<f64>,
    y: Vec<f64>,
}

impl PeriodicTable {
    /// Points `(s, y)` with strictly increasing `s` in `[0, 1)`.
    pub fn new(points: &[(f64, f64)]) -> Result<Self> {
        if points.is_empty() {
            return Err(invalid("periodic table", "it has no points"));
        }
        let mut s = Vec::with_capacity(points.len());
        let mut y = Vec::with_capacity(points.len());
        for (i, &(si, yi)) in points.iter().enumerate() {
            if !(si.is_finite() && yi.is_finite()) {
                return Err(invalid(
                    "periodic table",
                    format!("point {} is not finite", i + 1),
                ));
            }
            if !(0.0..1.0).contains(&si) {
                return Err(invalid(
                    "periodic table",
                    format!("point {} has cycle fraction {si}, outside [0, 1)", i + 1),
                ));
            }
            if let Some(&prev) = s.last() {
                if si <= prev {
                    return Err(invalid(
                        "periodic table",
                        format!(
                            "cycle fractions must increase strictly; point {} ({si}) follows {prev}",
                            i + 1
                        ),
                    ));
                }
            }
            s.push(si);
            y.push(yi);
        }
        Ok(Self { s, y })
    }

    /// Values at the uniform fractions `i / n`, `i = 0..n`.
    pub fn uniform(values: &[f64]) -> Result<Self> {
        let n = values.len() as f64;
        let pts: Vec<(f64, f64)> = values
            .iter()
            .enumerate()
            .map(|(i, &v)| (i as f64 / n, v))
            .collect();
        Self::new(&pts)
    }

    /// Value and derivative with respect to the cycle fraction at `s` (any real; wrapped).
    #[inline]
    pub fn eval(&self, s: f64) -> (f64, f64) {
        let n = self.s.len();
        if n == 1 {
            return (self.y[0], 0.0);
        }
        let s = s - s.floor();
        let i = self.s.partition_point(|&x| x <= s);
        // Segment from (s0, y0) to (s1, y1) containing s.
        let (s0, y0, s1, y1) = if i == 0 {
            (self.s[n - 1] - 1.0, self.y[n - 1], self.s[0], self.y[0])
        } else if i == n {
            (self.s[n - 1], self.y[n - 1], self.s[0] + 1.0, self.y[0])
        } else {
            (self.s[i - 1], self.y[i - 1], self.s[i], self.y[i])
        };
        let slope = (y1 - y0) / (s1 - s0);
        (y0 + slope * (s - s0), slope)
    }

    /// Largest tabulated value.
    pub fn max(&self) -> f64 {
        self.y.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// Smallest tabulated value.
    pub fn min(&self) -> f64 {
        self.y.iter().copied().fold(f64::INFINITY, f64::min)
    }

    /// Mean over one cycle of the interpolated function (exact for the piecewise-linear form).
    pub fn mean(&self) -> f64 {
        let n = self.s.len();
        if n == 1 {
            return self.y[0];
        }
        let mut acc = 0.0;
        for i in 0..n {
            let (s0, y0) = (self.s[i], self.y[i]);
            let (s1, y1) = if i + 1 < n {
                (self.s[i + 1], self.y[i + 1])
            } else {
                (self.s[0] + 1.0, self.y[0])
            };
            acc += 0.5 * (y0 + y1) * (s1 - s0);
        }
        acc
    }
}

/// Time-varying mesh stiffness over the mesh cycle, one variant per stiffness model of
/// the language (`src/schema.rs`, `MESH_STIFFNESS`), evaluated at the mesh angle `theta`.
///
/// `helical_analytic` (paper 003) is not a variant here: the lowering samples its linear,
/// moment and tilting parts over one cycle into [`Stiffness::Table`]s; the line part is the
/// law's `stiffness`, the other two its [`TiltStiffness`] on a second coupling vector.
#[derive(Debug, Clone, PartialEq)]
pub enum Stiffness {
    /// `k`.
    Constant(f64),
    /// `k = mean (1 + sum_n a_n cos(n theta + phi_n))` (papers 000, 001); missing phases are 0.
    Harmonic {
        /// Mean stiffness (N/m).
        mean: f64,
        /// Relative amplitudes `a_n` of the harmonics `n = 1, 2, ...`.
        amplitudes: Vec<f64>,
        /// Phases `phi_n` (rad).
        phases: Vec<f64>,
    },
    /// `k = k0 + sum_j a_j cos(j theta) + b_j sin(j theta)` (paper 004, eq. 3).
    Fourier {
        /// Mean stiffness (N/m).
        k0: f64,
        /// Cosine coefficients `a_j` (N/m).
        a: Vec<f64>,
        /// Sine coefficients `b_j` (N/m).
        b: Vec<f64>,
    },
    /// Rectangular wave: `max` for the first `contact_ratio - 1` of each cycle (two pairs
    /// in contact), `min` for the rest.
    Rectangular {
        /// Stiffness with two pairs in contact (N/m).
        max: f64,
        /// Stiffness with one pair in contact (N/m).
        min: f64,
        /// Transverse contact ratio, in [1, 2].
        contact_ratio: f64,
    },
    /// ISO 6336-1 mean stiffness `c_gamma_alpha b` (computed from the geometry by the
    /// lowering) with a relative first-harmonic fluctuation: `mean (1 + fluctuation cos theta)`.
    Iso6336 {
        /// Mean mesh stiffness (N/m).
        mean: f64,
        /// Relative amplitude of the first harmonic.
        fluctuation: f64,
    },
    /// Stiffness over one cycle from a table, interpolated linearly and periodically.
    Table(PeriodicTable),
}

/// `sin(j theta)`, `cos(j theta)` for `j = 1, 2, ...` from one `sin_cos(theta)` by the
/// angle-addition recurrence, re-seeded with a direct `sin_cos` every [`Harmonics::RESEED`]
/// terms. A Fourier series of S terms then costs S / 16 + 1 trigonometric calls instead of
/// S: paper 004's HTE error (10 terms) and stiffness (3) made `sin_cos` 30 % of its
/// 1-DOF sweep. The recurrence is a rotation by `theta`, whose round-off grows linearly
/// with `j` (about `j` ulp, some 4e-15 at most within a re-seed interval).
pub(crate) struct Harmonics {
    theta: f64,
    j: usize,
    s1: f64,
    c1: f64,
    s: f64,
    c: f64,
}

impl Harmonics {
    pub(crate) const RESEED: usize = 16;

    #[cfg(test)]
    pub(crate) fn new(theta: f64) -> Self {
        Self::with_base(theta, theta.sin_cos())
    }

    /// From `sin_cos(theta)` already computed (shared by the series of one angle).
    #[inline]
    pub(crate) fn with_base(theta: f64, (s1, c1): (f64, f64)) -> Self {
        Self {
            theta,
            j: 0,
            s1,
            c1,
            s: 0.0,
            c: 1.0,
        }
    }

    /// `(sin(j theta), cos(j theta))` for the next `j`.
    #[inline]
    pub(crate) fn next_sin_cos(&mut self) -> (f64, f64) {
        self.j += 1;
        if self.j == 1 {
            (self.s, self.c) = (self.s1, self.c1);
        } else if self.j % Self::RESEED == 1 {
            (self.s, self.c) = (self.j as f64 * self.theta).sin_cos();
        } else {
            (self.s, self.c) = (
                self.s * self.c1 + self.c * self.s1,
                self.c * self.c1 - self.s * self.s1,
            );
        }
        (self.s, self.c)
    }
}

/// `(sin(x + phi), cos(x + phi))` from `(sin x, cos x)`; exactly `(sin x, cos x)` for
/// `phi = 0` (no trigonometric call then).
#[inline]
fn shifted(s: f64, c: f64, phi: f64) -> (f64, f64) {
    if phi == 0.0 {
        (s, c)
    } else {
        let (sp, cp) = phi.sin_cos();
        (s * cp + c * sp, c * cp - s * sp)
    }
}

impl Stiffness {
    /// `k(theta)`.
    #[inline]
    pub fn value(&self, theta: f64) -> f64 {
        self.value_cached(theta, &mut None)
    }

    /// [`Stiffness::value`], sharing `sin_cos(theta)` through `base` with the other series
    /// evaluated at the same angle (computed on first use).
    #[inline]
    pub(crate) fn value_cached(&self, theta: f64, base: &mut Option<(f64, f64)>) -> f64 {
        match self {
            Stiffness::Constant(k) => *k,
            Stiffness::Harmonic {
                mean,
                amplitudes,
                phases,
            } => {
                let mut sum = 1.0;
                for (n, &a) in amplitudes.iter().enumerate() {
                    let phi = phases.get(n).copied().unwrap_or(0.0);
                    sum += a * ((n + 1) as f64 * theta + phi).cos();
                }
                mean * sum
            }
            Stiffness::Fourier { k0, a, b } => {
                let mut k = *k0;
                let m = a.len().max(b.len());
                let mut h =
                    Harmonics::with_base(theta, *base.get_or_insert_with(|| theta.sin_cos()));
                for j in 0..m {
                    let (sn, cs) = h.next_sin_cos();
                    k += a.get(j).copied().unwrap_or(0.0) * cs
                        + b.get(j).copied().unwrap_or(0.0) * sn;
                }
                k
            }
            Stiffness::Rectangular {
                max,
                min,
                contact_ratio,
            } => {
                if cycle_fraction(theta) < contact_ratio - 1.0 {
                    *max
                } else {
                    *min
                }
            }
            Stiffness::Iso6336 { mean, fluctuation } => mean * (1.0 + fluctuation * theta.cos()),
            Stiffness::Table(t) => t.eval(cycle_fraction(theta)).0,
        }
    }

    /// [`Stiffness::value`] with `sin_cos(theta)` given as `base` (RK4's phase rotors,
    /// `rk::fast`): the series take their harmonics from it by the angle-addition
    /// recurrence ([`Harmonics`]) instead of calling `cos` per term. A harmonic's own
    /// phase `phi_n` enters by `cos(n theta + phi) = cos(n theta) cos(phi) - sin(n theta)
    /// sin(phi)` (exactly `cos(n theta)` for `phi = 0`). Laws of the cycle fraction
    /// (table, rectangular) use `theta` as [`Stiffness::value`] does.
    #[inline]
    pub(crate) fn value_phasor(&self, theta: f64, base: (f64, f64)) -> f64 {
        match self {
            Stiffness::Harmonic {
                mean,
                amplitudes,
                phases,
            } => {
                let mut sum = 1.0;
                let mut h = Harmonics::with_base(theta, base);
                for (n, &a) in amplitudes.iter().enumerate() {
                    let (sn, cs) = h.next_sin_cos();
                    let phi = phases.get(n).copied().unwrap_or(0.0);
                    sum += a * shifted(sn, cs, phi).1;
                }
                mean * sum
            }
            Stiffness::Fourier { .. } => self.value_cached(theta, &mut Some(base)),
            Stiffness::Iso6336 { mean, fluctuation } => mean * (1.0 + fluctuation * base.1),
            _ => self.value(theta),
        }
    }

    /// Whether [`Stiffness::value`] calls a trigonometric function (a phase rotor pays).
    pub(crate) fn is_trigonometric(&self) -> bool {
        matches!(
            self,
            Stiffness::Harmonic { .. } | Stiffness::Fourier { .. } | Stiffness::Iso6336 { .. }
        )
    }

    /// Mean over one mesh cycle.
    pub fn mean(&self) -> f64 {
        match self {
            Stiffness::Constant(k) => *k,
            Stiffness::Harmonic { mean, .. } => *mean,
            Stiffness::Fourier { k0, .. } => *k0,
            Stiffness::Rectangular {
                max,
                min,
                contact_ratio,
            } => min + (contact_ratio - 1.0) * (max - min),
            Stiffness::Iso6336 { mean, .. } => *mean,
            Stiffness::Table(t) => t.mean(),
        }
    }

    /// An upper bound of `k` over the cycle (exact for all but multi-term series).
    pub fn max_value(&self) -> f64 {
        match self {
            Stiffness::Constant(k) => *k,
            Stiffness::Harmonic {
                mean, amplitudes, ..
            } => mean * (1.0 + amplitudes.iter().map(|a| a.abs()).sum::<f64>()),
            Stiffness::Fourier { k0, a, b } => {
                let m = a.len().max(b.len());
                k0 + (0..m)
                    .map(|j| {
                        a.get(j)
                            .copied()
                            .unwrap_or(0.0)
                            .hypot(b.get(j).copied().unwrap_or(0.0))
                    })
                    .sum::<f64>()
            }
            Stiffness::Rectangular { max, min, .. } => max.max(*min),
            Stiffness::Iso6336 { mean, fluctuation } => mean * (1.0 + fluctuation.abs()),
            Stiffness::Table(t) => t.max(),
        }
    }

    /// A lower bound of `k` over the cycle.
    pub fn min_value(&self) -> f64 {
        match self {
            Stiffness::Constant(k) => *k,
            Stiffness::Harmonic {
                mean, amplitudes, ..
            } => mean * (1.0 - amplitudes.iter().map(|a| a.abs()).sum::<f64>()),
            Stiffness::Fourier { k0, a, b } => {
                let m = a.len().max(b.len());
                k0 - (0..m)
                    .map(|j| {
                        a.get(j)
                            .copied()
                            .unwrap_or(0.0)
                            .hypot(b.get(j).copied().unwrap_or(0.0))
                    })
                    .sum::<f64>()
            }
            Stiffness::Rectangular { max, min, .. } => max.min(*min),
            Stiffness::Iso6336 { mean, fluctuation } => mean * (1.0 - fluctuation.abs()),
            Stiffness::Table(t) => t.min(),
        }
    }

    /// Checks that the parameters are finite and the stiffness cannot become negative.
    pub fn validate(&self, what: &str) -> Result<()> {
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        let ok = match self {
            Stiffness::Constant(k) => finite(&[*k]),
            Stiffness::Harmonic {
                mean,
                amplitudes,
                phases,
            } => finite(&[*mean]) && finite(amplitudes) && finite(phases),
            Stiffness::Fourier { k0, a, b } => finite(&[*k0]) && finite(a) && finite(b),
            Stiffness::Rectangular {
                max,
                min,
                contact_ratio,
            } => {
                if !(*contact_ratio >= 1.0 && *contact_ratio <= 2.0) {
                    return Err(invalid(
                        what,
                        format!("the contact ratio of a rectangular stiffness must lie in [1, 2], not {contact_ratio}"),
                    ));
                }
                finite(&[*max, *min])
            }
            Stiffness::Iso6336 { mean, fluctuation } => finite(&[*mean, *fluctuation]),
            Stiffness::Table(_) => true,
        };
        if !ok {
            return Err(invalid(what, "a stiffness parameter is not finite"));
        }
        if self.min_value() < 0.0 {
            return Err(invalid(
                what,
                format!(
                    "the stiffness can become negative over the mesh cycle (lower bound {:e}): the fluctuation is larger than the mean",
                    self.min_value()
                ),
            ));
        }
        Ok(())
    }
}

/// Static transmission error `e(theta)` (the models of `MESH_ERROR` in the schema).
#[derive(Debug, Clone, PartialEq, Default)]
pub enum TransmissionError {
    /// No error.
    #[default]
    None,
    /// `e = sum_n e_n cos(n theta + psi_n)` (paper 000); missing phases are 0.
    Harmonic {
        /// Amplitudes `e_n` (m).
        amplitudes: Vec<f64>,
        /// Phases `psi_n` (rad).
        phases: Vec<f64>,
    },
    /// `e = e0 + sum_j a_j cos(j theta) + b_j sin(j theta)`.
    Fourier {
        /// Mean error (m).
        e0: f64,
        /// Cosine coefficients `a_j` (m).
        a: Vec<f64>,
        /// Sine coefficients `b_j` (m).
        b: Vec<f64>,
    },
    /// Parabolic error over each cycle (paper 004's PTE, after Litvin's predesigned
    /// parabolic function): `e(s) = -4 A (s - 1/2)^2`, zero at mid-cycle and `-A` at the
    /// transfer points `s = 0, 1` (peak-to-valley `A`; continuous, kinked at the transfer).
    Parabolic {
        /// Peak-to-valley `A` (m).
        amplitude: f64,
    },
    /// Error over one cycle from a table (paper 004's HTE).
    Table(PeriodicTable),
}

impl TransmissionError {
    /// `e(theta)` and `de/dt` for a mesh running at `omega_m` (`theta' = omega_m`).
    #[inline]
    pub fn eval(&self, theta: f64, omega_m: f64) -> (f64, f64) {
        self.eval_cached(theta, omega_m, &mut None)
    }

    /// [`TransmissionError::eval`] sharing `sin_cos(theta)` through `base`.
    #[inline]
    pub(crate) fn eval_cached(
        &self,
        theta: f64,
        omega_m: f64,
        base: &mut Option<(f64, f64)>,
    ) -> (f64, f64) {
        match self {
            TransmissionError::None => (0.0, 0.0),
            TransmissionError::Harmonic { amplitudes, phases } => {
                let (mut e, mut de) = (0.0, 0.0);
                for (n, &a) in amplitudes.iter().enumerate() {
                    let nn = (n + 1) as f64;
                    let phi = phases.get(n).copied().unwrap_or(0.0);
                    let (sn, cs) = (nn * theta + phi).sin_cos();
                    e += a * cs;
                    de -= a * nn * sn;
                }
                (e, de * omega_m)
            }
            TransmissionError::Fourier { e0, a, b } => {
                let (mut e, mut de) = (*e0, 0.0);
                let m = a.len().max(b.len());
                let mut h =
                    Harmonics::with_base(theta, *base.get_or_insert_with(|| theta.sin_cos()));
                for j in 0..m {
                    let jj = (j + 1) as f64;
                    let (sn, cs) = h.next_sin_cos();
                    let (aj, bj) = (
                        a.get(j).copied().unwrap_or(0.0),
                        b.get(j).copied().unwrap_or(0.0),
                    );
                    e += aj * cs + bj * sn;
                    de += jj * (-aj * sn + bj * cs);
                }
                (e, de * omega_m)
            }
            TransmissionError::Parabolic { amplitude } => {
                let x = cycle_fraction(theta) - 0.5;
                (
                    -4.0 * amplitude * x * x,
                    -8.0 * amplitude * x * omega_m / TAU,
                )
            }
            TransmissionError::Table(t) => {
                let (e, de_ds) = t.eval(cycle_fraction(theta));
                (e, de_ds * omega_m / TAU)
            }
        }
    }

    /// [`TransmissionError::eval`] with `sin_cos(theta)` given as `base` (see
    /// [`Stiffness::value_phasor`]).
    #[inline]
    pub(crate) fn eval_phasor(&self, theta: f64, omega_m: f64, base: (f64, f64)) -> (f64, f64) {
        match self {
            TransmissionError::Harmonic { amplitudes, phases } => {
                let (mut e, mut de) = (0.0, 0.0);
                let mut h = Harmonics::with_base(theta, base);
                for (n, &a) in amplitudes.iter().enumerate() {
                    let nn = (n + 1) as f64;
                    let (sn, cs) = h.next_sin_cos();
                    let phi = phases.get(n).copied().unwrap_or(0.0);
                    let (sn, cs) = shifted(sn, cs, phi);
                    e += a * cs;
                    de -= a * nn * sn;
                }
                (e, de * omega_m)
            }
            TransmissionError::Fourier { .. } => self.eval_cached(theta, omega_m, &mut Some(base)),
            _ => self.eval(theta, omega_m),
        }
    }

    /// Whether [`TransmissionError::eval`] calls a trigonometric function.
    pub(crate) fn is_trigonometric(&self) -> bool {
        matches!(
            self,
            TransmissionError::Harmonic { .. } | TransmissionError::Fourier { .. }
        )
    }

    /// Largest `|e|` over the cycle (an upper bound for series).
    pub fn max_abs(&self) -> f64 {
        match self {
            TransmissionError::None => 0.0,
            TransmissionError::Harmonic { amplitudes, .. } => {
                amplitudes.iter().map(|a| a.abs()).sum()
            }
            TransmissionError::Fourier { e0, a, b } => {
                e0.abs()
                    + a.iter().map(|x| x.abs()).sum::<f64>()
                    + b.iter().map(|x| x.abs()).sum::<f64>()
            }
            TransmissionError::Parabolic { amplitude } => amplitude.abs(),
            TransmissionError::Table(t) => t.max().abs().max(t.min().abs()),
        }
    }

    fn validate(&self, what: &str) -> Result<()> {
        let finite = |xs: &[f64]| xs.iter().all(|x| x.is_finite());
        let ok = match self {
            TransmissionError::None | TransmissionError::Table(_) => true,
            TransmissionError::Harmonic { amplitudes, phases } => {
                finite(amplitudes) && finite(phases)
            }
            TransmissionError::Fourier { e0, a, b } => finite(&[*e0]) && finite(a) && finite(b),
            TransmissionError::Parabolic { amplitude } => amplitude.is_finite(),
        };
        if ok {
            Ok(())
        } else {
            Err(invalid(
                what,
                "a transmission-error parameter is not finite",
            ))
        }
    }
}

/// Piecewise backlash: half backlash `b` and stiffness ratio `alpha` inside the gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Backlash {
    /// Half of the total backlash, `b >= 0`.
    pub half: f64,
    /// Stiffness ratio inside the gap, `0 <= alpha < 1` (paper 001; 0 = no contact).
    pub inside_ratio: f64,
}

/// Back-side contact (paper 003): its own stiffness (the drive-side model when `None`)
/// evaluated at the mesh angle shifted by `phase`.
#[derive(Debug, Clone, PartialEq)]
pub struct BackSide {
    /// The back flank's stiffness (the drive flank's when `None`).
    pub stiffness: Option<Stiffness>,
    /// Shift of the mesh angle for the back flank (rad).
    pub phase: f64,
}

/// When the mesh damping acts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DampingMode {
    /// Always, also inside the gap (papers 001 and 004 write `c delta'` unconditionally).
    #[default]
    Always,
    /// Only while the teeth touch (drive or back side).
    InContact,
}

/// Contact state of a mesh at one evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ContactState {
    /// Drive-side flank in contact (`delta > b`).
    #[default]
    Drive,
    /// Inside the backlash gap (`|delta| <= b`).
    Open,
    /// Back-side flank in contact (`delta < -b`).
    Back,
}

/// The time-dependent part of a mesh law at one time: evaluated once per time, shared
/// by every deflection tried at that time (Newton iterations).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Excitation {
    /// Mesh angle `theta = w_m t + phase`.
    pub theta: f64,
    /// Drive-side stiffness `k_d(theta)`.
    pub k_drive: f64,
    /// Back-side stiffness `k_b(theta + back_phase)`.
    pub k_back: f64,
    /// Transmission error `e`.
    pub error: f64,
    /// `de/dt`.
    pub error_rate: f64,
    /// Cross and tilt stiffness of the [`TiltStiffness`] part on the drive side and the
    /// back side (0 without one).
    pub kx_drive: f64,
    /// Tilt stiffness on the drive side.
    pub kg_drive: f64,
    /// Cross stiffness on the back side.
    pub kx_back: f64,
    /// Tilt stiffness on the back side.
    pub kg_back: f64,
}

/// The second coordinate of a mesh whose load is spread along contact lines (paper 003,
/// `docs/helical_mesh.md`). Besides the line-of-action deflection `delta = H.q - e` at the
/// mesh's reference point, the mesh has a tilt coordinate `w = G.q`: the relative tilt of
/// the two gears about the normal of the plane of action times a reference length (so that
/// `w` is a length and all stiffnesses are in N/m). The elastic law in contact is the
/// symmetric 2x2 form
///
/// ```text
/// F = k (d) + k_x w,      M = k_x d + k_g w,
/// ```
///
/// with `d` the deflection the scalar law uses (`delta - (1 - alpha) b` on the drive side,
/// `delta + (1 - alpha) b` on the back side, `delta` in the gap), the whole multiplied by
/// `alpha` inside the gap and by 1 in contact: the contact state is decided by `delta`
/// alone (paper 003's Heaviside functions on `p`), so the tilt terms switch with it.
/// `F` acts along `H`, `M` along `G`. `[[k, k_x], [k_x, k_g]]` must be positive
/// semi-definite over the cycle on each side. The back side uses the same `k_x`, `k_g`
/// at the back-side angle, times `back_scale`.
#[derive(Debug, Clone, PartialEq)]
pub struct TiltStiffness {
    /// Cross stiffness `k_x` (N/m when `w` is a length; may be negative).
    pub cross: Stiffness,
    /// Tilt stiffness `k_g`.
    pub tilt: Stiffness,
    /// Factor on both for the back side (the ratio of back-side to drive-side line stiffness).
    pub back_scale: f64,
}

/// The tilt part of a mesh law evaluated at one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TiltEval {
    /// Generalized force `M` along the tilt coupling `G`.
    pub moment: f64,
    /// `dF/dw` (= `dM/d delta`, the law is symmetric).
    pub cross_stiffness: f64,
    /// `dM/dw`.
    pub tilt_stiffness: f64,
}

/// Where the piecewise law stands for one deflection.
#[derive(Debug, Clone, Copy)]
struct ContactTerms {
    /// The deflection the elastic force is proportional to.
    d: f64,
    /// 1 in contact, `alpha` inside the gap.
    factor: f64,
    /// The back-side stiffness applies.
    back: bool,
    state: ContactState,
}

/// The mesh law evaluated at one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeshEval {
    /// Deflection `delta = H.q - e`.
    pub deflection: f64,
    /// `delta' = H.q' - e'`.
    pub deflection_rate: f64,
    /// Elastic part of the force.
    pub elastic_force: f64,
    /// Total force along the line of action (elastic + damping).
    pub force: f64,
    /// `dF/d delta`.
    pub tangent_stiffness: f64,
    /// `dF/d delta'`.
    pub tangent_damping: f64,
    /// Contact state.
    pub state: ContactState,
}

/// The scalar force law of one mesh; see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshLaw {
    /// Mesh frequency `w_m` in radians per time unit (`2 pi z n` for `z` teeth at `n` rev/s).
    pub mesh_frequency: f64,
    /// Phase of this mesh (radians of the mesh cycle).
    pub phase: f64,
    /// Drive-side stiffness.
    pub stiffness: Stiffness,
    /// Separate back-side stiffness and its phase shift; `None`: the drive-side stiffness at the same angle.
    pub back: Option<BackSide>,
    /// Static transmission error.
    pub error: TransmissionError,
    /// Damping coefficient on the deflection rate.
    pub damping: f64,
    /// When the damping acts.
    pub damping_mode: DampingMode,
    /// Backlash; `None`: always in contact (linear on each side).
    pub backlash: Option<Backlash>,
    /// Moment and tilt part on a second coordinate (paper 003); `None` for a scalar law.
    pub tilt: Option<TiltStiffness>,
}

impl MeshLaw {
    /// A mesh at `mesh_frequency` with the given drive stiffness, zero phase, no error,
    /// no damping, no backlash.
    pub fn new(mesh_frequency: f64, stiffness: Stiffness) -> Self {
        Self {
            mesh_frequency,
            phase: 0.0,
            stiffness,
            back: None,
            error: TransmissionError::None,
            damping: 0.0,
            damping_mode: DampingMode::Always,
            backlash: None,
            tilt: None,
        }
    }

    /// A clearance law (bearing or spline): constant stiffness `k`, damping `c`, half
    /// clearance `half` and stiffness ratio `inside_ratio` inside it.
    pub fn clearance(k: f64, c: f64, half: f64, inside_ratio: f64) -> Self {
        Self::new(0.0, Stiffness::Constant(k))
            .with_damping(c)
            .with_backlash(half, inside_ratio)
    }

    /// Sets the phase.
    pub fn with_phase(mut self, phase: f64) -> Self {
        self.phase = phase;
        self
    }

    /// Sets the transmission error.
    pub fn with_error(mut self, error: TransmissionError) -> Self {
        self.error = error;
        self
    }

    /// Sets the damping coefficient.
    pub fn with_damping(mut self, c: f64) -> Self {
        self.damping = c;
        self
    }

    /// Sets the backlash (half backlash and stiffness ratio inside the gap).
    pub fn with_backlash(mut self, half: f64, inside_ratio: f64) -> Self {
        self.backlash = Some(Backlash { half, inside_ratio });
        self
    }

    /// Adds the moment and tilt part ([`TiltStiffness`]).
    pub fn with_tilt(mut self, tilt: TiltStiffness) -> Self {
        self.tilt = Some(tilt);
        self
    }

    /// Sets a separate back side.
    pub fn with_back_side(mut self, stiffness: Option<Stiffness>, phase: f64) -> Self {
        self.back = Some(BackSide { stiffness, phase });
        self
    }

    /// Checks every parameter.
    pub fn validate(&self, what: &str) -> Result<()> {
        if !(self.mesh_frequency.is_finite() && self.phase.is_finite()) {
            return Err(invalid(what, "the mesh frequency and phase must be finite"));
        }
        self.stiffness.validate(what)?;
        if let Some(back) = &self.back {
            if !back.phase.is_finite() {
                return Err(invalid(what, "the back-side phase must be finite"));
            }
            if let Some(s) = &back.stiffness {
                s.validate(&format!("{what} (back side)"))?;
            }
        }
        self.error.validate(what)?;
        if let Some(t) = &self.tilt {
            self.validate_tilt(t, what)?;
        }
        if !(self.damping.is_finite() && self.damping >= 0.0) {
            return Err(invalid(
                what,
                format!(
                    "the damping must be finite and non-negative, not {}",
                    self.damping
                ),
            ));
        }
        if let Some(b) = &self.backlash {
            if !(b.half.is_finite() && b.half >= 0.0) {
                return Err(invalid(
                    what,
                    format!(
                        "the half backlash must be finite and non-negative, not {}",
                        b.half
                    ),
                ));
            }
            if !(0.0..1.0).contains(&b.inside_ratio) {
                return Err(invalid(
                    what,
                    format!(
                        "the stiffness ratio inside the gap must lie in [0, 1), not {}",
                        b.inside_ratio
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The tilt part: finite, `k_g >= 0`, and `[[k, k_x], [k_x, k_g]]` positive
    /// semi-definite on both sides at the table points and at 512 points of the cycle.
    fn validate_tilt(&self, t: &TiltStiffness, what: &str) -> Result<()> {
        t.tilt.validate(&format!("{what} (tilt part)"))?;
        let cross_ok = match &t.cross {
            Stiffness::Constant(k) => k.is_finite(),
            Stiffness::Table(_) => true,
            other => other.max_value().is_finite() && other.min_value().is_finite(),
        };
        if !(cross_ok && t.back_scale.is_finite() && t.back_scale >= 0.0) {
            return Err(invalid(what, "a parameter of the tilt part is not finite"));
        }
        for (f, [k, kx, kg]) in self.tilt_samples(t) {
            if k * kg - kx * kx < -1e-9 * (k * kg).abs().max(kx * kx) {
                return Err(invalid(
                    what,
                    format!("the stiffness of its line and tilt parts is not positive semi-definite at cycle fraction {f} (k = {k:e}, k_x = {kx:e}, k_g = {kg:e}: k k_g < k_x^2)"),
                ));
            }
        }
        Ok(())
    }

    /// Half backlash (0 without backlash).
    #[inline]
    pub fn half_backlash(&self) -> f64 {
        self.backlash.map_or(0.0, |b| b.half)
    }

    /// An upper bound of the stiffness on either side over the cycle.
    pub fn max_stiffness(&self) -> f64 {
        let back = self
            .back
            .as_ref()
            .and_then(|b| b.stiffness.as_ref())
            .map_or(0.0, |s| s.max_value());
        self.stiffness.max_value().max(back)
    }

    /// `(cycle fraction, [k, k_x, k_g])` of the tilt part on both sides (drive, then back
    /// at its phase) at 512 points of the cycle and at the points of every table (set-up
    /// checks).
    fn tilt_samples(&self, t: &TiltStiffness) -> Vec<(f64, [f64; 3])> {
        let back_phase = self.back.as_ref().map_or(0.0, |b| b.phase);
        let back_k = self
            .back
            .as_ref()
            .and_then(|b| b.stiffness.as_ref())
            .unwrap_or(&self.stiffness);
        let mut fractions: Vec<f64> = (0..512).map(|i| i as f64 / 512.0).collect();
        for s in [&self.stiffness, &t.cross, &t.tilt] {
            if let Stiffness::Table(tab) = s {
                fractions.extend_from_slice(&tab.s);
            }
        }
        let mut out = Vec::with_capacity(2 * fractions.len());
        for &f in &fractions {
            let th = f * TAU;
            out.push((
                f,
                [
                    self.stiffness.value(th),
                    t.cross.value(th),
                    t.tilt.value(th),
                ],
            ));
            out.push((
                f,
                [
                    back_k.value(th + back_phase),
                    t.back_scale * t.cross.value(th + back_phase),
                    t.back_scale * t.tilt.value(th + back_phase),
                ],
            ));
        }
        out
    }

    /// For a law with a tilt part: the line, cross and tilt stiffness `(k, k_x, k_g)` at the
    /// sample of the cycle (512 points and the table points, both sides) where the largest
    /// eigenvalue of `[[k, k_x], [k_x, k_g]]` is largest (the stability estimate of RK4).
    pub fn stiffest_tilt_matrix(&self) -> Option<[f64; 3]> {
        let t = self.tilt.as_ref()?;
        let mut best = [0.0; 3];
        let mut best_eig = f64::NEG_INFINITY;
        for (_, m) in self.tilt_samples(t) {
            let eig = 0.5 * (m[0] + m[2]) + (0.25 * (m[0] - m[2]).powi(2) + m[1] * m[1]).sqrt();
            if eig > best_eig {
                best_eig = eig;
                best = m;
            }
        }
        Some(best)
    }

    /// Mesh angle at time `t`.
    #[inline]
    pub fn angle(&self, t: f64) -> f64 {
        self.mesh_frequency * t + self.phase
    }

    /// The time-dependent part at time `t`.
    #[inline]
    pub fn excitation(&self, t: f64) -> Excitation {
        let theta = self.angle(t);
        // sin_cos(theta), computed once for every Fourier series at this angle.
        let mut base = None;
        let k_drive = self.stiffness.value_cached(theta, &mut base);
        let (k_back, theta_back) = match &self.back {
            None => (k_drive, theta),
            Some(b) => (
                b.stiffness
                    .as_ref()
                    .unwrap_or(&self.stiffness)
                    .value(theta + b.phase),
                theta + b.phase,
            ),
        };
        let (error, error_rate) = self
            .error
            .eval_cached(theta, self.mesh_frequency, &mut base);
        let (kx_drive, kg_drive, kx_back, kg_back) =
            self.tilt_excitation(theta, theta_back, |s| s.value_cached(theta, &mut base));
        Excitation {
            theta,
            k_drive,
            k_back,
            error,
            error_rate,
            kx_drive,
            kg_drive,
            kx_back,
            kg_back,
        }
    }

    /// The tilt part's `(k_x, k_g)` on the drive side at `theta`, by `drive` (which
    /// evaluates a stiffness there: directly or from a phasor), and on the back side at
    /// `theta_back`, times `back_scale` (the drive side's values when the two angles are
    /// one); zeros without a tilt part. [`MeshLaw::excitation`] and
    /// [`MeshLaw::excitation_phasor`] differ only in `drive`.
    #[inline]
    fn tilt_excitation(
        &self,
        theta: f64,
        theta_back: f64,
        mut drive: impl FnMut(&Stiffness) -> f64,
    ) -> (f64, f64, f64, f64) {
        let Some(t) = &self.tilt else {
            return (0.0, 0.0, 0.0, 0.0);
        };
        let (kx, kg) = (drive(&t.cross), drive(&t.tilt));
        let (kxb, kgb) = if theta_back == theta {
            (kx, kg)
        } else {
            (t.cross.value(theta_back), t.tilt.value(theta_back))
        };
        (kx, kg, t.back_scale * kxb, t.back_scale * kgb)
    }

    /// Whether [`MeshLaw::excitation`] calls a trigonometric function of the mesh angle
    /// (a series stiffness, error or tilt part): RK4's fast path then advances
    /// `sin_cos(theta)` by rotation (`rk::fast`).
    pub(crate) fn is_trigonometric(&self) -> bool {
        self.stiffness.is_trigonometric()
            || self.error.is_trigonometric()
            || self
                .back
                .as_ref()
                .and_then(|b| b.stiffness.as_ref())
                .is_some_and(Stiffness::is_trigonometric)
            || self
                .tilt
                .as_ref()
                .is_some_and(|t| t.cross.is_trigonometric() || t.tilt.is_trigonometric())
    }

    /// [`MeshLaw::excitation`] at time `t` with `sin_cos` of the mesh angle given as `base`
    /// (to round-off, `self.angle(t).sin_cos()`): the drive side, the error and the tilt part
    /// take their harmonics from it ([`Stiffness::value_phasor`]); a back side at a phase
    /// shift is evaluated directly.
    #[inline]
    pub(crate) fn excitation_phasor(&self, t: f64, base: (f64, f64)) -> Excitation {
        let theta = self.angle(t);
        let k_drive = self.stiffness.value_phasor(theta, base);
        let (k_back, theta_back) = match &self.back {
            None => (k_drive, theta),
            Some(b) if b.phase == 0.0 => (
                b.stiffness
                    .as_ref()
                    .map_or(k_drive, |s| s.value_phasor(theta, base)),
                theta,
            ),
            Some(b) => (
                b.stiffness
                    .as_ref()
                    .unwrap_or(&self.stiffness)
                    .value(theta + b.phase),
                theta + b.phase,
            ),
        };
        let (error, error_rate) = self.error.eval_phasor(theta, self.mesh_frequency, base);
        let (kx_drive, kg_drive, kx_back, kg_back) =
            self.tilt_excitation(theta, theta_back, |s| s.value_phasor(theta, base));
        Excitation {
            theta,
            k_drive,
            k_back,
            error,
            error_rate,
            kx_drive,
            kg_drive,
            kx_back,
            kg_back,
        }
    }

    /// The mesh damping coefficient in contact state `state` (none across the gap when
    /// the damping acts in contact only).
    #[inline]
    fn damping_in(&self, state: ContactState) -> f64 {
        match (self.damping_mode, state) {
            (DampingMode::InContact, ContactState::Open) => 0.0,
            _ => self.damping,
        }
    }

    /// Which flank, if any, is in contact at deflection `delta` (m, transmission error
    /// removed), as [`MeshLaw::force`] classifies it.
    pub(crate) fn contact_state(&self, delta: f64) -> ContactState {
        self.contact(delta).state
    }

    /// The piecewise law's state at deflection `delta` (module documentation).
    #[inline]
    fn contact(&self, delta: f64) -> ContactTerms {
        let (b, alpha) = match self.backlash {
            Some(bl) => (bl.half, bl.inside_ratio),
            None => (0.0, 0.0),
        };
        let (d, factor, back, state) = if b == 0.0 {
            if delta >= 0.0 {
                (delta, 1.0, false, ContactState::Drive)
            } else {
                (delta, 1.0, true, ContactState::Back)
            }
        } else if delta > b {
            (delta - (1.0 - alpha) * b, 1.0, false, ContactState::Drive)
        } else if delta < -b {
            (delta + (1.0 - alpha) * b, 1.0, true, ContactState::Back)
        } else {
            (delta, alpha, delta < 0.0, ContactState::Open)
        };
        ContactTerms {
            d,
            factor,
            back,
            state,
        }
    }

    /// The law at projected displacement `u = H.q` and velocity `u_dot = H.q'` (for a law
    /// with a tilt part: at zero tilt coordinate; see [`MeshLaw::force_tilt`]).
    #[inline]
    pub fn force(&self, x: &Excitation, u: f64, u_dot: f64) -> MeshEval {
        let delta = u - x.error;
        let rate = u_dot - x.error_rate;
        let ct = self.contact(delta);
        let k = ct.factor * if ct.back { x.k_back } else { x.k_drive };
        let elastic = k * ct.d;
        let c = self.damping_in(ct.state);
        MeshEval {
            deflection: delta,
            deflection_rate: rate,
            elastic_force: elastic,
            force: elastic + c * rate,
            tangent_stiffness: k,
            tangent_damping: c,
            state: ct.state,
        }
    }

    /// The law with its tilt part ([`TiltStiffness`]) at `u = H.q`, tilt coordinate
    /// `w = G.q` and `u_dot = H.q'`: the force along `H` (elastic, damping and the cross
    /// term) and the generalized force along `G`. Without a tilt part the second is zero.
    #[inline]
    pub fn force_tilt(&self, x: &Excitation, u: f64, w: f64, u_dot: f64) -> (MeshEval, TiltEval) {
        let delta = u - x.error;
        let rate = u_dot - x.error_rate;
        let ct = self.contact(delta);
        let (k, kx, kg) = if ct.back {
            (x.k_back, x.kx_back, x.kg_back)
        } else {
            (x.k_drive, x.kx_drive, x.kg_drive)
        };
        let f = ct.factor;
        let elastic = f * (k * ct.d + kx * w);
        let c = self.damping_in(ct.state);
        (
            MeshEval {
                deflection: delta,
                deflection_rate: rate,
                elastic_force: elastic,
                force: elastic + c * rate,
                tangent_stiffness: f * k,
                tangent_damping: c,
                state: ct.state,
            },
            TiltEval {
                moment: f * (kx * ct.d + kg * w),
                cross_stiffness: f * kx,
                tilt_stiffness: f * kg,
            },
        )
    }

    /// Convenience: excitation and force in one call.
    pub fn eval(&self, t: f64, u: f64, u_dot: f64) -> MeshEval {
        self.force(&self.excitation(t), u, u_dot)
    }
}

#[cfg(test)]
mod harmonics_tests {
    use super::Harmonics;

    #[test]
    fn recurrence_matches_direct_evaluation() {
        // Against sin_cos(j theta) directly, for angles up to 1e5 rad (late times of a
        // long run) and 40 harmonics (two re-seeds).
        for theta in [0.0, 1e-3, 0.7, 2.5, -1.3, 123.456, 98765.4321] {
            let mut h = Harmonics::new(theta);
            for j in 1..=40 {
                let (s, c) = h.next_sin_cos();
                let (se, ce) = (j as f64 * theta).sin_cos();
                // Direct evaluation of sin(j theta) itself carries j theta's rounding
                // (about 1e-16 |j theta|); the recurrence is within a few ulp of 1.
                let tol = 4e-15 + 2e-16 * (j as f64 * theta).abs();
                assert!((s - se).abs() <= tol, "sin {j} x {theta}: {s} vs {se}");
                assert!((c - ce).abs() <= tol, "cos {j} x {theta}: {c} vs {ce}");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const TOL: f64 = 1e-12;

    fn close(a: f64, b: f64) {
        assert!(
            (a - b).abs() <= TOL * (1.0 + b.abs()),
            "{a} != {b} (diff {:e})",
            a - b
        );
    }

    #[test]
    fn harmonic_stiffness_by_hand() {
        // k = 2e8 (1 + 0.2 cos(theta + 0.3) + 0.05 cos(2 theta)), theta = 1.1:
        // cos(1.4) = 0.16996714290024093, cos(2.2) = -0.5885011172553458
        // -> 2e8 (1 + 0.033993428580048 - 0.029425055862767) = 2.00913674543456e8
        let k = Stiffness::Harmonic {
            mean: 2e8,
            amplitudes: vec![0.2, 0.05],
            phases: vec![0.3],
        };
        close(
            k.value(1.1),
            2e8 * (1.0 + 0.2 * 1.4f64.cos() + 0.05 * 2.2f64.cos()),
        );
        close(k.value(1.1), 2.009_136_745_434_563e8);
        close(k.mean(), 2e8);
        close(k.max_value(), 2.5e8);
        close(k.min_value(), 1.5e8);
    }

    #[test]
    fn fourier_stiffness_by_hand() {
        // k0 = 1, a = [0.2, 0.1], b = [0.05]; theta = pi/3:
        // 1 + 0.2 cos(pi/3) + 0.1 cos(2pi/3) + 0.05 sin(pi/3) = 1 + 0.1 - 0.05 + 0.0433012701892 = 1.0933012701892
        let k = Stiffness::Fourier {
            k0: 1.0,
            a: vec![0.2, 0.1],
            b: vec![0.05],
        };
        close(
            k.value(PI / 3.0),
            1.0 + 0.1 - 0.05 + 0.05 * (3f64).sqrt() / 2.0,
        );
        close(k.mean(), 1.0);
    }

    #[test]
    fn rectangular_stiffness_by_hand() {
        // contact ratio 1.6: max for s in [0, 0.6), min for [0.6, 1).
        let k = Stiffness::Rectangular {
            max: 3.0,
            min: 2.0,
            contact_ratio: 1.6,
        };
        close(k.value(0.59 * TAU), 3.0);
        close(k.value(0.61 * TAU), 2.0);
        close(k.value(-0.39 * TAU), 2.0); // s = 0.61 after wrapping
        close(k.value(5.3 * TAU), 3.0); // s = 0.3
        close(k.mean(), 2.0 + 0.6); // 2 + 0.6 * (3 - 2)
    }

    #[test]
    fn iso_and_table_stiffness_by_hand() {
        let k = Stiffness::Iso6336 {
            mean: 1.5e8,
            fluctuation: 0.1,
        };
        close(k.value(PI), 1.35e8);
        // Table (0, 1), (0.5, 3), (0.75, 2): at s = 0.25 -> 2; at s = 0.875 -> halfway
        // between (0.75, 2) and (1.0, 1) = 1.5; mean = 0.5*(1+3)*0.5 + 0.5*(3+2)*0.25 + 0.5*(2+1)*0.25 = 2.0
        let t = PeriodicTable::new(&[(0.0, 1.0), (0.5, 3.0), (0.75, 2.0)]).unwrap();
        let k = Stiffness::Table(t.clone());
        close(k.value(0.25 * TAU), 2.0);
        close(k.value(0.875 * TAU), 1.5);
        close(k.value(-0.125 * TAU), 1.5);
        close(k.mean(), 2.0);
        let (_, slope) = t.eval(0.9);
        close(slope, -4.0);
        // A table not starting at 0 wraps from its last point.
        let t = PeriodicTable::new(&[(0.25, 1.0), (0.75, 3.0)]).unwrap();
        close(t.eval(0.0).0, 2.0);
        close(t.eval(0.5).0, 2.0);
        assert!(PeriodicTable::new(&[(0.5, 1.0), (0.2, 1.0)]).is_err());
        assert!(PeriodicTable::new(&[(1.0, 1.0)]).is_err());
    }

    #[test]
    fn negative_stiffness_is_refused() {
        let k = Stiffness::Harmonic {
            mean: 1.0,
            amplitudes: vec![0.7, 0.5],
            phases: vec![],
        };
        let e = k.validate("mesh `m`").unwrap_err().to_string();
        assert!(e.contains("negative"), "{e}");
    }

    #[test]
    fn transmission_errors_by_hand() {
        let w = 3.0;
        // Harmonic e = 1e-5 cos(theta + 0.5) + 2e-6 cos(2 theta), theta = 0.7:
        // de/dt = -w (1e-5 sin(1.2) + 2 * 2e-6 sin(1.4))
        let e = TransmissionError::Harmonic {
            amplitudes: vec![1e-5, 2e-6],
            phases: vec![0.5],
        };
        let (v, d) = e.eval(0.7, w);
        close(v, 1e-5 * 1.2f64.cos() + 2e-6 * 1.4f64.cos());
        close(d, -w * (1e-5 * 1.2f64.sin() + 4e-6 * 1.4f64.sin()));
        // Fourier e = 1 + 2 cos(theta) + 3 sin(theta) at theta = 0: e = 3, de/dt = 3 w.
        let e = TransmissionError::Fourier {
            e0: 1.0,
            a: vec![2.0],
            b: vec![3.0],
        };
        let (v, d) = e.eval(0.0, w);
        close(v, 3.0);
        close(d, 9.0);
        // Parabolic A = 4: s = 0.25 -> -4*4*(0.0625) = -1; de/ds = -8*4*(-0.25) = 8.
        let e = TransmissionError::Parabolic { amplitude: 4.0 };
        let (v, d) = e.eval(0.25 * TAU, w);
        close(v, -1.0);
        close(d, 8.0 * w / TAU);
        close(e.eval(0.5 * TAU, w).0, 0.0);
        close(e.eval(0.0, w).0, -4.0);
        // Table (0, 0), (0.5, 1): at s = 0.75 the value is 0.5, slope -2.
        let e = TransmissionError::Table(PeriodicTable::new(&[(0.0, 0.0), (0.5, 1.0)]).unwrap());
        let (v, d) = e.eval(0.75 * TAU, w);
        close(v, 0.5);
        close(d, -2.0 * w / TAU);
    }

    #[test]
    fn backlash_law_by_hand_and_continuous() {
        // b = 1e-4, alpha = 0.1, k = 2e8, c = 1000.
        let law = MeshLaw::new(10.0, Stiffness::Constant(2e8))
            .with_backlash(1e-4, 0.1)
            .with_damping(1000.0);
        let x = law.excitation(0.0);
        // Drive: delta = 3e-4: F = 2e8 (3e-4 - 0.9e-4) = 42000, plus c * 0.01 = 10.
        let m = law.force(&x, 3e-4, 0.01);
        close(m.elastic_force, 42000.0);
        close(m.force, 42010.0);
        assert_eq!(m.state, ContactState::Drive);
        // Gap: delta = 0.5e-4: F = 0.1 * 2e8 * 0.5e-4 = 1000.
        let m = law.force(&x, 0.5e-4, 0.0);
        close(m.force, 1000.0);
        close(m.tangent_stiffness, 2e7);
        assert_eq!(m.state, ContactState::Open);
        // Back: delta = -2e-4: F = 2e8 (-2e-4 + 0.9e-4) = -22000.
        let m = law.force(&x, -2e-4, 0.0);
        close(m.force, -22000.0);
        assert_eq!(m.state, ContactState::Back);
        // Continuity at +-b: both sides give alpha k b = 2000.
        // (a jump of 2e8 * 2e-15 = 4e-7 N is the slope across the probe, not a discontinuity).
        let eps = 1e-15;
        let jump =
            |a: f64, b: f64| (law.force(&x, a, 0.0).force - law.force(&x, b, 0.0).force).abs();
        assert!(jump(1e-4 + eps, 1e-4 - eps) < 1e-6);
        assert!(jump(-1e-4 - eps, -1e-4 + eps) < 1e-6);
        // Damping only in contact.
        let mut l2 = law.clone();
        l2.damping_mode = DampingMode::InContact;
        close(l2.force(&x, 0.5e-4, 1.0).force, 1000.0);
        close(
            l2.force(&x, 5e-4, 1.0).force,
            2e8 * (5e-4 - 0.9e-4) + 1000.0,
        );
    }

    #[test]
    fn back_side_stiffness_with_phase_shift() {
        // Drive k = 1 + 0.5 cos(theta); back side k_b = 2 (1 + 0.5 cos(theta + pi/2)).
        // At t = 0 (theta = 0): k_d = 1.5, k_b = 2.
        let drive = Stiffness::Harmonic {
            mean: 1.0,
            amplitudes: vec![0.5],
            phases: vec![],
        };
        let back = Stiffness::Harmonic {
            mean: 2.0,
            amplitudes: vec![0.5],
            phases: vec![],
        };
        let law = MeshLaw::new(1.0, drive.clone())
            .with_backlash(0.5, 0.2)
            .with_back_side(Some(back), PI / 2.0);
        let x = law.excitation(0.0);
        close(x.k_drive, 1.5);
        close(x.k_back, 2.0);
        close(law.force(&x, 1.0, 0.0).force, 1.5 * (1.0 - 0.8 * 0.5));
        close(law.force(&x, -1.0, 0.0).force, 2.0 * (-1.0 + 0.8 * 0.5));
        close(law.force(&x, -0.25, 0.0).force, 0.2 * 2.0 * -0.25);
        // Same model, only a phase shift: at theta = 0 the back side sees cos(pi/2) = 0 -> k_b = 1.
        let law = MeshLaw::new(1.0, drive).with_back_side(None, PI / 2.0);
        let x = law.excitation(0.0);
        close(x.k_back, 1.0);
        close(law.force(&x, -2.0, 0.0).force, -2.0);
        // Own phase and frequency: theta = 2 * 0.5 + 0.3.
        let law = MeshLaw::new(2.0, Stiffness::Constant(1.0)).with_phase(0.3);
        close(law.angle(0.5), 1.3);
    }

    #[test]
    fn error_enters_deflection_and_rate() {
        // e = 1e-5 cos(theta), w_m = 100, at t = 0.01 (theta = 1): delta = u - e, rate = u' - e'.
        let law = MeshLaw::new(100.0, Stiffness::Constant(1e8))
            .with_error(TransmissionError::Harmonic {
                amplitudes: vec![1e-5],
                phases: vec![],
            })
            .with_damping(500.0);
        let m = law.eval(0.01, 2e-5, 0.0);
        close(m.deflection, 2e-5 - 1e-5 * 1f64.cos());
        close(m.deflection_rate, 1e-5 * 100.0 * 1f64.sin());
        close(m.force, 1e8 * m.deflection + 500.0 * m.deflection_rate);
    }
}
