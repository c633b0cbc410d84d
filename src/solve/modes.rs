//! Natural frequencies and modes.
//!
//! Damped (default): the first-order form `Q' = A Q` with
//! `A = [0 I; -M^-1 K  -M^-1 (C + speed G_unit)]` (paper 000), solved for all eigenpairs with
//! faer's general eigensolver. A pair `lambda = sigma +- i w_d` is one mode: frequency
//! `w_d / 2 pi` (damped), damping ratio `-sigma / |lambda|`; a real eigenvalue is an overdamped
//! mode at 0 Hz, and so is each eigenvalue of a pair critically damped to round-off
//! (`CRITICAL_DAMPING_ROUNDOFF`). The eigensolver has a bounded cost (`bounded_real_eigen`);
//! when it cannot converge the error (`E1005`) names the speed. Rigid-body modes are the zero eigenvalues of the undamped problem (threshold
//! in [`super::Undamped`]); they are reported once each with `rigid_body: true` and their
//! near-zero state-space eigenvalues (`|lambda| < sqrt(threshold)`) are dropped.
//!
//! Undamped (`undamped: true`): `K x = w^2 M x` by Cholesky of M and the symmetric eigensolver;
//! no gyroscopic or damping terms, whirl `none`.
//!
//! Whirl: with `q = Re(u e^{i w t})`, each spinning node's orbit in its own frame turns
//! counter-clockwise about its axis when `Im(conj(u_x) u_y) < 0` (same for the tilt pair
//! `(ry, -rx)`). Weighting every node by its mass (tilt by its diametral inertia) and by the
//! sign of its own spin gives a forward (in the sense of each node's spin) or backward measure;
//! modes with less than 5 % of their kinetic energy in lateral motion of spinning nodes, or a
//! planar orbit (|measure| < 1 % of the lateral energy), are `none`.

use faer::prelude::*;
use faer::{Mat, Side};
use serde::Serialize;

use super::{
    describe, kinetic_shares, strain_shares, undamped, EnergyShare, ItemShare, SolveError,
};
use crate::assemble::System;
use crate::render::number;

pub use crate::analysis::ModesOptions;

/// Direction of a rotor mode's whirl relative to the rotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Whirl {
    /// With the rotation.
    Forward,
    /// Against the rotation.
    Backward,
    /// No whirl (torsional, axial, or no rotation).
    None,
}

impl Whirl {
    /// `forward`, `backward` or `none`.
    pub fn name(self) -> &'static str {
        match self {
            Whirl::Forward => "forward",
            Whirl::Backward => "backward",
            Whirl::None => "none",
        }
    }
}

/// One mode.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Mode number (1-based, by frequency).
    pub index: usize,
    /// Damped natural frequency (Hz).
    pub frequency_hz: f64,
    /// `|lambda| / 2 pi` (Hz).
    pub undamped_frequency_hz: f64,
    /// Damping ratio `-Re(lambda) / |lambda|`.
    pub damping_ratio: f64,
    /// Logarithmic decrement `-2 pi Re(lambda) / Im(lambda)`: the natural log of the ratio
    /// of two successive peaks of the free vibration (negative: the amplitude grows);
    /// `None` for an overdamped mode, which does not oscillate.
    pub log_decrement: Option<f64>,
    /// Whirl direction.
    pub whirl: Whirl,
    /// A rigid-body motion (zero frequency).
    pub rigid_body: bool,
    /// A real eigenvalue: a mode damped beyond oscillation (frequency 0, listed last).
    pub overdamped: bool,
    /// The motion in words, from the energy shares.
    pub description: String,
    /// Kinetic energy shares by component and motion, largest first.
    pub kinetic_energy: Vec<EnergyShare>,
    /// Strain energy shares by model item, largest first.
    pub strain_energy: Vec<ItemShare>,
    /// Displacement part of the eigenvector on the system DOFs (not serialised).
    #[serde(skip)]
    pub shape: Vec<c64>,
    /// The shape per DOF, divided by its largest entry (`--shapes`; JSON key `shape`).
    #[serde(rename = "shape", skip_serializing_if = "Option::is_none")]
    pub shape_table: Option<Vec<ShapeEntry>>,
}

/// One DOF of a mode shape: `value = re + i im`, the largest entry of the mode `1 + 0 i`
/// (real for undamped modes; for damped ones the phase of each DOF against it).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ShapeEntry {
    /// Node name.
    pub node: String,
    /// DOF name (`x`, `y`, `z`, `rx`, `ry`, `rz`).
    pub dof: &'static str,
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

/// `shape / shape[largest]`, entries below 1e-12 of the largest set to zero (round-off).
pub(crate) fn shape_entries(sys: &System, shape: &[c64]) -> Vec<ShapeEntry> {
    let g = &sys.graph;
    let big = shape.iter().copied().fold(c64::new(0.0, 0.0), |a, v| {
        if v.norm() > a.norm() * (1.0 + 1e-9) {
            v
        } else {
            a
        }
    });
    shape
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let (node, d) = g.dofs.labels[i];
            let r = if big.norm() > 0.0 { *v / big } else { *v };
            let tidy = |x: f64| if x.abs() <= 1e-12 { 0.0 } else { x };
            ShapeEntry {
                node: g.nodes[node].name.clone(),
                dof: crate::lower::DOF_NAMES[d],
                re: tidy(r.re),
                im: tidy(r.im),
            }
        })
        .collect()
}

/// Result of [`modes`].
#[derive(Debug, Clone, Serialize)]
pub struct ModesResult {
    /// Reference speed the modes were computed at (rpm).
    pub speed_rpm: f64,
    /// Whether damping and gyroscopic terms were left out.
    pub undamped: bool,
    /// Vibration and rigid-body modes, sorted by frequency.
    pub modes: Vec<Mode>,
    /// Modes damped beyond oscillation (real eigenvalue pairs), by |lambda|.
    pub overdamped_modes: Vec<Mode>,
    /// Indices of the modes with a negative damping ratio: their free vibration grows,
    /// the rotor is unstable at this speed (JSON key only when there is one).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub unstable_modes: Vec<usize>,
}

const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

/// Raw state-space eigenpairs of the flexible modes, ascending in frequency (shared with the
/// Campbell diagram): `(lambda, displacement shape)`.
///
/// The state is scaled as `[q, q' / w0]` (same eigenvalues): without it the eigenvalues of
/// `[0 I; -M^-1 K 0]` have a condition number of about `|lambda| / 2`, which cost 3e-8 relative
/// accuracy on a 2 kHz torsional pair; with `w0` the geometric mean of the lowest flexible and the
/// highest undamped frequency the condition is near 1 in the middle of the spectrum.
pub(crate) fn flexible_eigen(
    sys: &System,
    rigid_omega: f64,
    w0: f64,
) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
    flexible_eigen_of(sys, rigid_omega, w0, true)
}

/// The eigenvalues of [`flexible_eigen`] alone (no shapes): the same eigenvalues, bit for
/// bit (the QR iteration without Schur vectors does the same arithmetic on the active
/// window), in the same order, at about a third of the cost (the sweep's slowest mode,
/// `simulate::slowest_mode`, needs no shape).
pub(crate) fn flexible_eigenvalues(sys: &System) -> Result<Vec<c64>, SolveError> {
    let und = undamped(sys)?;
    let eig = flexible_eigen_of(sys, und.rigid_threshold.sqrt(), und.state_scale(), false)?;
    Ok(eig.into_iter().map(|(l, _)| l).collect())
}

fn flexible_eigen_of(
    sys: &System,
    rigid_omega: f64,
    w0: f64,
    shapes: bool,
) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
    let llt = mass_llt(sys)?;
    let d = &sys.c + sys.g();
    let mk = llt.solve(&sys.k);
    let md = llt.solve(&d);
    let md = |i, j| md[(i, j)];
    state_eigen(sys.n(), &mk, md, (rigid_omega, w0, sys.speed), shapes)
}

fn mass_llt(sys: &System) -> Result<faer::linalg::solvers::Llt<f64>, SolveError> {
    sys.m
        .llt(Side::Lower)
        .map_err(|_| super::not_positive_mass())
}

/// The speed-independent parts of the state matrix, `M^-1 K`, `M^-1 C` and `M^-1 G_unit`,
/// solved once for a sweep over speeds (the Campbell diagram): at speed `s`,
/// `M^-1 (C + s G_unit) = M^-1 C + s M^-1 G_unit`; with a rotating carrier also
/// `M^-1 K(s) = M^-1 K_rest + s^2 M^-1 K_centripetal`.
pub(crate) struct MassSolved {
    mk: Mat<f64>,
    mc: Mat<f64>,
    mg: Mat<f64>,
    /// `M^-1 K_centripetal` per (rad/s)^2 of the reference speed (carrier frame).
    m_centripetal: Option<Mat<f64>>,
}

impl MassSolved {
    pub(crate) fn new(sys: &System) -> Result<Self, SolveError> {
        let llt = mass_llt(sys)?;
        Ok(MassSolved {
            mk: llt.solve(sys.k_rest()),
            mc: llt.solve(&sys.c),
            mg: llt.solve(&sys.g_unit),
            m_centripetal: sys
                .carrier_frame
                .as_ref()
                .map(|cf| llt.solve(&cf.centripetal_unit)),
        })
    }

    /// [`flexible_eigen`] at reference speed `speed` (rad/s).
    pub(crate) fn flexible_eigen(
        &self,
        speed: f64,
        rigid_omega: f64,
        w0: f64,
    ) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
        let (mc, mg) = (&self.mc, &self.mg);
        let mk = match &self.m_centripetal {
            Some(mcf) => std::borrow::Cow::Owned(&self.mk + mcf * faer::Scale(speed * speed)),
            None => std::borrow::Cow::Borrowed(&self.mk),
        };
        state_eigen(
            self.mk.nrows(),
            &mk,
            |i, j| mc[(i, j)] + speed * mg[(i, j)],
            (rigid_omega, w0, speed),
            true,
        )
    }
}

/// Largest `1 - zeta` of a complex pair that is a double real root split by rounding, not a
/// vibration mode. A critically damped pair (a double real eigenvalue, e.g. a light tilt DOF
/// behind a stiff, damped bearing) comes out of floating point as `sigma +- i delta` with
/// `delta ~ sqrt(eps cond) |lambda|`, i.e. `zeta = 1 - O(eps cond)`: 1e-6 covers a condition up
/// to 1e10, and no physical vibration is that close to critical (at `zeta = 1 - 1e-6` the
/// motion decays by e^-4400 within one damped period). Such a pair is listed with the
/// overdamped modes (its two eigenvalues as two real ones), never as a vibration mode.
pub(crate) const CRITICAL_DAMPING_ROUNDOFF: f64 = 1e-6;

/// Eigenpairs of the scaled state matrix `[0 w0 I; -M^-1 K / w0  -M^-1 D]`, `md(i, j)` the
/// entries of `M^-1 D`, `(rigid_omega, w0, speed)`: eigenvalues below `rigid_omega`
/// (rad/s) left out, the scale `w0` (rad/s), the reference speed (rad/s; named in the
/// error). Without `shapes` every shape is empty (eigenvalues only).
fn state_eigen(
    n: usize,
    mk: &Mat<f64>,
    md: impl Fn(usize, usize) -> f64,
    (rigid_omega, w0, speed): (f64, f64, f64),
    shapes: bool,
) -> Result<Vec<(c64, Vec<c64>)>, SolveError> {
    let mut a = Mat::<f64>::zeros(2 * n, 2 * n);
    for i in 0..n {
        a[(i, n + i)] = w0;
        for j in 0..n {
            a[(n + i, j)] = -mk[(i, j)] / w0;
            a[(n + i, n + j)] = -md(i, j);
        }
    }
    let (s, u) = bounded_real_eigen(a.as_ref(), shapes).map_err(|e| no_convergence(speed, &e))?;
    let mut out = Vec::new();
    let mut k = 0;
    while k < 2 * n {
        let lam = s[k];
        // A complex pair is stored as columns `k` (real part) and `k + 1` (imaginary part) of
        // the eigenvector of `lambda = s[k]`, as LAPACK does.
        let pair = lam.im != 0.0 && k + 1 < 2 * n;
        let step = if pair { 2 } else { 1 };
        let mut shape: Vec<c64> = match &u {
            Some(u) => (0..n)
                .map(|i| c64::new(u[(i, k)], if pair { u[(i, k + 1)] } else { 0.0 }))
                .collect(),
            None => Vec::new(),
        };
        k += step;
        if lam.norm() < rigid_omega {
            continue;
        }
        if lam.im < 0.0 {
            // The eigenvector of the conjugate, positive-frequency eigenvalue.
            shape.iter_mut().for_each(|x| *x = x.conj());
        }
        normalise(&mut shape);
        let real = lam.im.abs() <= 1e-9 * lam.norm();
        let critical = -lam.re >= (1.0 - CRITICAL_DAMPING_ROUNDOFF) * lam.norm();
        if !pair {
            out.push((lam, shape));
        } else if real || critical {
            // The two eigenvalues of a (double) real root, each an overdamped mode.
            let mut other: Vec<c64> = shape.iter().map(|x| x.conj()).collect();
            normalise(&mut other);
            out.push((c64::new(lam.re, 0.0), shape));
            out.push((c64::new(lam.re, 0.0), other));
        } else {
            // One mode per conjugate pair: the eigenvalue with positive imaginary part.
            out.push((c64::new(lam.re, lam.im.abs()), shape));
        }
    }
    // Oscillating modes first, by damped frequency; overdamped modes (real eigenvalues,
    // e.g. a light tilt DOF behind a heavily damped bearing) after them, by |lambda|, so
    // that they never push the vibration modes out of a `--count`.
    out.sort_by(|a, b| {
        let (ra, rb) = (a.0.im == 0.0, b.0.im == 0.0);
        ra.cmp(&rb)
            .then(a.0.im.total_cmp(&b.0.im))
            .then(a.0.norm().total_cmp(&b.0.norm()))
    });
    Ok(out)
}

/// Why [`bounded_real_eigen`] gave no result.
#[derive(Debug, Clone, PartialEq)]
enum EigenTrouble {
    /// The state matrix has an infinite or NaN entry.
    NotFinite,
    /// The QR iteration stopped at its iteration limit with eigenvalues it did not reach.
    NoConvergence { unconverged: usize },
}

/// Eigenvalues and, with `vectors`, real right eigenvectors of `a` (LAPACK's packing: a
/// complex pair `s[k], s[k + 1] = conj(s[k])`, `s[k].im > 0`, has the eigenvector
/// `u[:, k] + i u[:, k + 1]`), at a bounded cost. Without `vectors` the QR iteration keeps
/// no Schur vectors and updates only the active window: the same eigenvalues.
///
/// faer's default real Schur (multishift QR with aggressive early deflation, used from 75
/// rows up) can loop forever: its deflation window is sorted by a bubble sort that repeats
/// until no swap happens, and faer's block swap never refuses an ill-conditioned swap (LAPACK's
/// `dlaexc` does) but re-standardises each swapped 2x2 block. A critically damped pair (a
/// double real eigenvalue of a light tilt DOF, |lambda| ~ 611 kHz in the split-torque model)
/// turns from one 2x2 block into two 1x1 blocks and back on every swap, so the window is never
/// sorted (the split-torque Campbell diagram at 13500 rpm). The unblocked double-shift QR
/// (`lahqr`, forced by a blocking threshold no matrix reaches) has no such loop: at most
/// `30 max(10, n)` iterations. It stops there with a nonzero status that faer drops, leaving the
/// eigenvalues it did not reach unwritten: they start as NaN, so that they are seen.
fn bounded_real_eigen(
    a: MatRef<'_, f64>,
    vectors: bool,
) -> Result<(Vec<c64>, Option<Mat<f64>>), EigenTrouble> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::linalg::evd::{self, ComputeEigenvectors, EvdParams};
    let n = a.nrows();
    let mut params: faer::Spec<EvdParams, f64> = Default::default();
    params.schur.blocking_threshold = usize::MAX;
    let mut u = vectors.then(|| Mat::<f64>::zeros(n, n));
    // The QR iteration writes each eigenvalue when it deflates; those still NaN afterwards
    // are the ones it did not reach (faer drops the iteration's status).
    let mut s_re = faer::diag::Diag::<f64>::zeros(n);
    let mut s_im = faer::diag::Diag::<f64>::zeros(n);
    s_re.as_mut().column_vector_mut().fill(f64::NAN);
    s_im.as_mut().column_vector_mut().fill(f64::NAN);
    let req = evd::evd_scratch::<f64>(
        n,
        ComputeEigenvectors::No,
        if vectors {
            ComputeEigenvectors::Yes
        } else {
            ComputeEigenvectors::No
        },
        Par::Seq,
        params,
    );
    let mut buf = MemBuffer::new(req);
    evd::evd_real(
        a,
        s_re.as_mut(),
        s_im.as_mut(),
        None,
        u.as_mut().map(|u| u.as_mut()),
        Par::Seq,
        MemStack::new(&mut buf),
        params,
    )
    .map_err(|_| EigenTrouble::NotFinite)?;
    let s: Vec<c64> = (0..n).map(|i| c64::new(s_re[i], s_im[i])).collect();
    let unconverged = s
        .iter()
        .filter(|l| !(l.re.is_finite() && l.im.is_finite()))
        .count();
    if unconverged > 0 {
        return Err(EigenTrouble::NoConvergence { unconverged });
    }
    Ok((s, u))
}

/// The error of an eigenproblem that gave no result at reference speed `speed` (rad/s).
/// The eigensolver's failure at `speed` (rad/s): E1005, as every eigensolver failure, with
/// the speed in the message (the Campbell path has no other place that names it).
fn no_convergence(speed: f64, trouble: &EigenTrouble) -> SolveError {
    let what = match trouble {
        EigenTrouble::NotFinite => {
            "the state matrix has an infinite or undefined entry".to_string()
        }
        EigenTrouble::NoConvergence { unconverged } => {
            format!("{unconverged} eigenvalues did not converge within the QR iteration limit")
        }
    };
    super::no_convergence(
        &format!("{what}, at reference speed {} rpm", number(speed * RPM)),
        Some(speed),
    )
}

/// Scale to unit norm with the largest entry real and positive (a deterministic phase).
pub(crate) fn normalise(v: &mut [c64]) {
    let (mut best, mut bi) = (0.0, 0);
    for (i, x) in v.iter().enumerate() {
        if x.norm() > best * (1.0 + 1e-9) {
            best = x.norm();
            bi = i;
        }
    }
    let norm: f64 = v.iter().map(|x| x.norm_sqr()).sum::<f64>().sqrt();
    if norm == 0.0 {
        return;
    }
    let ph = v[bi].conj() / v[bi].norm();
    for x in v.iter_mut() {
        *x = *x * ph / norm;
    }
}

/// Whirl direction of a mode shape (module docs).
pub fn whirl(sys: &System, u: &[c64]) -> Whirl {
    let g = &sys.graph;
    let kept = &g.dofs.kept;
    let pos = |d: usize| kept.iter().position(|&k| k == d);
    let nk = kept.len();
    let mu = super::m_times(sys, u);
    let mut total = 0.0;
    for (ui, si) in u.iter().zip(&mu) {
        total += (ui.conj() * si).re.max(0.0);
    }
    let (mut w, mut lat) = (0.0, 0.0);
    for (ni, node) in g.nodes.iter().enumerate() {
        let spin = (node.speed_ratio * sys.speed).signum();
        if node.speed_ratio * sys.speed == 0.0 {
            continue;
        }
        let base = ni * nk;
        for (a, b, sign) in [(0usize, 1usize, 1.0), (4, 3, -1.0)] {
            if let (Some(ia), Some(ib)) = (pos(a), pos(b)) {
                let (ua, ub) = (u[base + ia], u[base + ib] * sign);
                let mass = sys.m[(base + ia, base + ia)];
                w += -2.0 * (ua.conj() * ub).im * mass * spin;
                lat += (ua.norm_sqr() + ub.norm_sqr()) * mass;
            }
        }
    }
    if total <= 0.0 || lat < 0.05 * total || w.abs() < 0.01 * lat {
        Whirl::None
    } else if w > 0.0 {
        Whirl::Forward
    } else {
        Whirl::Backward
    }
}

fn make_mode(sys: &System, lam: c64, shape: Vec<c64>, rigid: bool) -> Mode {
    let ke = kinetic_shares(sys, &shape);
    let description = if rigid {
        format!("rigid body: {}", describe(&ke))
    } else {
        describe(&ke)
    };
    Mode {
        index: 0,
        frequency_hz: lam.im.abs() / (2.0 * std::f64::consts::PI),
        undamped_frequency_hz: lam.norm() / (2.0 * std::f64::consts::PI),
        damping_ratio: damping_ratio(lam),
        log_decrement: log_decrement(lam),
        whirl: if rigid {
            Whirl::None
        } else {
            whirl(sys, &shape)
        },
        rigid_body: rigid,
        overdamped: !rigid && lam.im == 0.0 && lam.norm() > 0.0,
        description,
        strain_energy: if rigid {
            Vec::new()
        } else {
            strain_shares(sys, &shape)
        },
        kinetic_energy: ke,
        shape,
        shape_table: None,
    }
}

/// The damping ratio of eigenvalue `lambda = sigma + i w_d`: `-sigma / |lambda|`, 0 at
/// rest.
pub(crate) fn damping_ratio(lam: c64) -> f64 {
    if lam.norm() > 0.0 {
        -lam.re / lam.norm()
    } else {
        0.0
    }
}

/// The logarithmic decrement of eigenvalue `lambda = sigma + i w_d`: `-2 pi sigma / |w_d|`
/// (`2 pi zeta / sqrt(1 - zeta^2)`); 0 at rest (a rigid-body mode), `None` without
/// oscillation.
pub(crate) fn log_decrement(lam: c64) -> Option<f64> {
    if lam.norm() == 0.0 {
        Some(0.0)
    } else if lam.im == 0.0 {
        None
    } else {
        Some(-2.0 * std::f64::consts::PI * lam.re / lam.im.abs())
    }
}

/// Damping ratios below this are a growing mode, in `modes` and the Campbell diagram
/// alike: the eigensolver's round-off on an undamped model gives damping ratios of 1e-12
/// either side of zero, and a mode at `-1e-6` takes 1e5 periods to grow by e.
pub(crate) const UNSTABLE_DAMPING_RATIO: f64 = -1e-6;

/// Whether a mode of damping ratio `zeta` grows.
pub(crate) fn is_unstable(zeta: f64) -> bool {
    zeta < UNSTABLE_DAMPING_RATIO
}

/// Modes of `sys` at its speed.
pub fn modes(sys: &System, opts: &ModesOptions) -> Result<ModesResult, SolveError> {
    modes_at(sys, opts).map_err(|e| super::in_context(e, sys))
}

fn modes_at(sys: &System, opts: &ModesOptions) -> Result<ModesResult, SolveError> {
    let und = undamped(sys)?;
    let nr = und.rigid_count();
    let n = sys.n();
    let mut out: Vec<Mode> = (0..nr)
        .map(|i| {
            let mut v: Vec<c64> = (0..n).map(|r| c64::new(und.shapes[(r, i)], 0.0)).collect();
            normalise(&mut v);
            make_mode(sys, c64::new(0.0, 0.0), v, true)
        })
        .collect();
    let flex: Vec<Mode> = if opts.undamped {
        (nr..n)
            .map(|i| {
                let mut v: Vec<c64> = (0..n).map(|r| c64::new(und.shapes[(r, i)], 0.0)).collect();
                normalise(&mut v);
                let w = und.omega2[i].max(0.0).sqrt();
                let mut m = make_mode(sys, c64::new(0.0, w), v, false);
                m.whirl = super::modes::Whirl::None;
                m
            })
            .collect()
    } else {
        flexible_eigen(sys, und.rigid_threshold.sqrt(), und.state_scale())?
            .into_iter()
            .map(|(l, v)| make_mode(sys, l, v, false))
            .collect()
    };
    // Overdamped modes (real eigenvalues) are kept apart: the mode list stays sorted by
    // frequency and `count` counts vibration modes.
    let (mut overdamped, mut flex): (Vec<Mode>, Vec<Mode>) =
        flex.into_iter().partition(|m| m.overdamped);
    if let Some(c) = opts.count {
        flex.truncate(c);
    }
    out.append(&mut flex);
    let first_overdamped = out.len() + 1;
    for (i, m) in overdamped.iter_mut().enumerate() {
        m.index = first_overdamped + i;
    }
    for (i, m) in out.iter_mut().enumerate() {
        m.index = i + 1;
    }
    let unstable_modes = out
        .iter()
        .filter(|m| is_unstable(m.damping_ratio))
        .map(|m| m.index)
        .collect();
    Ok(ModesResult {
        speed_rpm: sys.speed * RPM,
        undamped: opts.undamped,
        modes: out,
        overdamped_modes: overdamped,
        unstable_modes,
    })
}

impl ModesResult {
    /// Deterministic table: index, frequency, damping ratio, whirl, description.
    pub fn render(&self) -> String {
        let mut s = format!(
            "modes at {} rpm ({})\n{:>4}  {:>12}  {:>10}  {:>10}  {:<8}  description\n",
            number(self.speed_rpm),
            if self.undamped {
                "undamped"
            } else {
                "damped, gyroscopic"
            },
            "mode",
            "freq Hz",
            "zeta",
            "log dec",
            "whirl"
        );
        for m in &self.modes {
            s.push_str(&format!(
                "{:>4}  {:>12}  {:>10}  {:>10}  {:<8}  {}\n",
                m.index,
                number(m.frequency_hz),
                number(m.damping_ratio),
                m.log_decrement.map(number).unwrap_or_else(|| "-".into()),
                if m.rigid_body {
                    "rigid"
                } else if m.overdamped {
                    "overdamp"
                } else {
                    m.whirl.name()
                },
                m.description
            ));
        }
        if let Some(line) = self.instability_line() {
            s.push_str(&line);
        }
        if !self.overdamped_modes.is_empty() {
            s.push_str(&format!(
                "{} overdamped modes (real eigenvalues, no oscillation; `overdamped_modes` in --json), the lightest: {}\n",
                self.overdamped_modes.len(),
                self.overdamped_modes.first().map(|m| format!("{} Hz undamped, {}", number(m.undamped_frequency_hz), m.description)).unwrap_or_default()
            ));
        }
        s
    }
    /// Adds every mode's shape table (`shape_entries`).
    pub fn add_shapes(&mut self, sys: &System) {
        for m in self
            .modes
            .iter_mut()
            .chain(self.overdamped_modes.iter_mut())
        {
            m.shape_table = Some(shape_entries(sys, &m.shape));
        }
    }

    /// The sentence that says the rotor is unstable at this speed, naming the growing
    /// modes; `None` when every mode decays.
    fn instability_line(&self) -> Option<String> {
        let growing: Vec<String> = self
            .modes
            .iter()
            .filter(|m| self.unstable_modes.contains(&m.index))
            .map(|m| {
                format!(
                    "mode {} ({} Hz, {} whirl, damping ratio {}, log decrement {})",
                    m.index,
                    number(m.frequency_hz),
                    m.whirl.name(),
                    number(m.damping_ratio),
                    m.log_decrement.map(number).unwrap_or_else(|| "-".into())
                )
            })
            .collect();
        (!growing.is_empty()).then(|| {
            format!(
                "the rotor is unstable at {} rpm: {} {} a negative damping ratio, so a small disturbance grows without bound (cross-coupled bearing stiffness beyond what the damping carries?)\n",
                number(self.speed_rpm),
                growing.join("; "),
                if growing.len() == 1 { "has" } else { "have" }
            )
        })
    }

    /// The shapes as CSV: one row per DOF (`node,dof`), the real and imaginary part of
    /// every mode (`mode1_re,mode1_im,...`).
    pub fn shapes_csv(&self, sys: &System) -> String {
        let mut s = String::from("node,dof");
        for m in &self.modes {
            s.push_str(&format!(",mode{0}_re,mode{0}_im", m.index));
        }
        s.push('\n');
        let tables: Vec<Vec<ShapeEntry>> = self
            .modes
            .iter()
            .map(|m| shape_entries(sys, &m.shape))
            .collect();
        for i in 0..sys.n() {
            let Some(first) = tables.first() else { break };
            s.push_str(&format!("{},{}", first[i].node, first[i].dof));
            for t in &tables {
                s.push_str(&format!(",{:e},{:e}", t[i].re, t[i].im));
            }
            s.push('\n');
        }
        s
    }
    /// JSON per the CLI contract (`speed_rpm`, `modes[{index, frequency_hz, damping_ratio,
    /// whirl, rigid_body, description, ...}]`).
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod shape_tests {
    use super::*;

    /// A uniform pinned-pinned beam (steel, d = 20 mm, L = 1 m, 20 Timoshenko elements,
    /// lateral bending in one plane: `x` and the tilt `ry`; pins are stiff radial
    /// bearings): the first bending shape is `sin(pi z / L)` (Euler-Bernoulli; shear is
    /// negligible at L/d = 50), MAC > 0.999 over the node deflections.
    #[test]
    fn pinned_pinned_first_bending_shape_is_a_half_sine() {
        let text = "
material steel { E = 206 GPa  nu = 0.3  rho = 7850 kg/m^3 }
shaft beam {
  material = steel
  section = solid(d = 20 mm)
  stations = [a = 0 mm, b = 1000 mm]
  elements_per_segment = 20
}
bearing pa { at = a  kx = 1e12 N/m }
bearing pb { at = b  kx = 1e12 N/m }
model m { dofs = [x, ry] }
";
        let sys = crate::assemble::compile_system(text).expect("beam compiles");
        let opts = ModesOptions {
            count: Some(1),
            undamped: true,
        };
        let r = modes(&sys, &opts).expect("modes");
        let m = r
            .modes
            .iter()
            .find(|m| !m.rigid_body)
            .expect("a bending mode");
        let table = shape_entries(&sys, &m.shape);
        let g = &sys.graph;
        let (mut num, mut aa, mut bb) = (0.0, 0.0, 0.0);
        for (e, (node, _)) in table
            .iter()
            .zip(&g.dofs.labels)
            .filter(|(e, _)| e.dof == "x")
        {
            let z = g.nodes[*node].position[2];
            let exact = (PI_F * z / 1.0).sin();
            num += e.re * exact;
            aa += e.re * e.re;
            bb += exact * exact;
        }
        let mac = num * num / (aa * bb);
        assert!(mac > 0.999, "MAC {mac}");
        // The largest entry is 1 (the shape is normalised to it).
        let largest = table.iter().map(|e| e.re.abs()).fold(0.0, f64::max);
        assert!((largest - 1.0).abs() < 1e-12);
    }

    const PI_F: f64 = std::f64::consts::PI;
}
