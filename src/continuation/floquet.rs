//! Floquet multipliers: the eigenvalues of the monodromy matrix of a periodic orbit.

use nalgebra::{Complex, DMatrix, Schur};

/// The eigenvalues of `monodromy`, largest modulus first (ties: larger real part, then
/// larger imaginary part, so that the order is the same on every run). `None` when the
/// Schur iteration does not converge.
pub(crate) fn multipliers(monodromy: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let schur = Schur::try_new(monodromy.clone(), 1e-15, 100_000)?;
    let mut eig: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
    eig.sort_by(|a, b| {
        b.norm()
            .total_cmp(&a.norm())
            .then(b.re.total_cmp(&a.re))
            .then(b.im.total_cmp(&a.im))
    });
    Some(eig)
}

/// Multipliers within this much of the unit circle (|mu| <= 1 + NEUTRAL) are neutral,
/// not unstable: an undamped mode of the model (a DOF no damper touches, as the five
/// pinion-shaft modes at 21.9 kHz of paper 000's model) keeps its multipliers on the
/// circle under Newmark's average acceleration, and round-off puts them at 1 +- 1e-7.
/// Counted as unstable they made every point of such a branch "unstable" and every
/// round-off crossing a Neimark-Sacker point or a fold. A growth of 1e-6 per period takes
/// a million periods to double an amplitude, far beyond any run's window.
pub(crate) const NEUTRAL: f64 = 1e-6;

/// Whether an orbit with multipliers `mu` is stable: none outside the unit circle by more
/// than [`NEUTRAL`].
pub(crate) fn is_stable(mu: &[Complex<f64>]) -> bool {
    spectral_radius(mu) <= 1.0 + NEUTRAL
}

/// Largest modulus of a set of multipliers (0 for none).
pub(crate) fn spectral_radius(mu: &[Complex<f64>]) -> f64 {
    mu.iter().map(|m| m.norm()).fold(0.0, f64::max)
}

/// Is a multiplier real (up to round-off relative to its size)?
pub(crate) fn is_real(m: &Complex<f64>) -> bool {
    m.im.abs() <= 1e-9 * m.norm().max(1e-300)
}

/// Counts that change at the bifurcations of a periodic orbit: real multipliers beyond
/// +1, real multipliers beyond -1, complex pairs outside the unit circle (each by more
/// than [`NEUTRAL`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Unstable {
    pub(crate) beyond_plus_one: usize,
    pub(crate) beyond_minus_one: usize,
    pub(crate) complex_outside: usize,
}

pub(crate) fn unstable(mu: &[Complex<f64>]) -> Unstable {
    let mut u = Unstable {
        beyond_plus_one: 0,
        beyond_minus_one: 0,
        complex_outside: 0,
    };
    for m in mu {
        if m.norm() <= 1.0 + NEUTRAL {
            continue;
        }
        if is_real(m) {
            if m.re > 0.0 {
                u.beyond_plus_one += 1;
            } else {
                u.beyond_minus_one += 1;
            }
        } else if m.im > 0.0 {
            u.complex_outside += 1;
        }
    }
    u
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An undamped mode's pair a round-off outside the circle (|mu| = 1 + 2e-8, as on paper
    /// 000's model at 8050 rpm) is neutral: the orbit is stable and nothing bifurcates;
    /// a pair at 1 + 1e-4 is a Neimark-Sacker count, a real 1 + 1e-4 a fold's.
    #[test]
    fn an_undamped_pair_on_the_circle_is_neutral_not_unstable() {
        let on = Complex::from_polar(1.0 + 2e-8, 0.119);
        let mu = [on, on.conj(), Complex::new(0.5, 0.0)];
        assert!(is_stable(&mu));
        assert_eq!(
            unstable(&mu),
            Unstable {
                beyond_plus_one: 0,
                beyond_minus_one: 0,
                complex_outside: 0
            }
        );
        let out = Complex::from_polar(1.0 + 1e-4, 0.119);
        let mu = [out, out.conj(), Complex::new(1.0 + 1e-4, 0.0)];
        assert!(!is_stable(&mu));
        let u = unstable(&mu);
        assert_eq!((u.complex_outside, u.beyond_plus_one), (1, 1));
    }

    #[test]
    fn rotation_matrix_has_its_pair() {
        // [[cos a, -sin a], [sin a, cos a]] * r has eigenvalues r e^{+-ia}.
        let (a, r) = (0.7f64, 1.1);
        let m =
            DMatrix::from_row_slice(2, 2, &[r * a.cos(), -r * a.sin(), r * a.sin(), r * a.cos()]);
        let mu = multipliers(&m).unwrap();
        assert!((mu[0].norm() - r).abs() < 1e-14);
        assert!((mu[0].im.abs() - r * a.sin()).abs() < 1e-14);
        assert_eq!(unstable(&mu).complex_outside, 1);
    }
}
