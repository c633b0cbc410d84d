//! The periodic orbit a time response settled on, and its Floquet multipliers
//! (`gear simulate --floquet`, `gear sweep --floquet`): shooting from the run's final
//! state, at the phase of the excitation the run ended on, on the run's own fixed-step
//! integrator (RK4 for an `rk45` run, at the run's steps per cycle).
//!
//! The multipliers say what the run saw: all inside the unit circle, a stable period-N
//! orbit; a complex pair on or outside it, a torus around an unstable orbit (a
//! quasi-periodic response, born in a Neimark-Sacker bifurcation); no orbit of period 1
//! or 2 converging from the final state, neither (chaotic, or a longer period).

use nalgebra::{Complex, DVector};
use serde::Serialize;

use super::floquet::{is_real, multipliers, spectral_radius};
use super::model::{setting_of, timing};
use super::shooting::{shoot, Scheme};
use crate::analysis::Integrator;
use crate::simulate::DynamicModel;

/// What shooting from a run's final state found.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct SettledOrbit {
    /// Mesh periods per orbit of the orbit found (`null` when none converged).
    pub period: Option<usize>,
    /// All multipliers inside the unit circle (`null` when no orbit converged).
    pub stable: Option<bool>,
    /// The largest multiplier modulus.
    pub spectral_radius: Option<f64>,
    /// The largest multipliers by modulus, `[re, im]`.
    pub multipliers: Vec<[f64; 2]>,
    /// What the multipliers say, in words.
    pub verdict: String,
}

/// Multipliers reported per orbit, largest first.
const SHOWN: usize = 6;

/// A complex pair counts as on the unit circle within this much of 1 (a torus).
const ON_CIRCLE: f64 = 1e-3;

/// The orbit `dm` settled on: shooting from `end` (its state `(q, v)` at time
/// `end_time`) over `hint` mesh periods first (the motion class's period-n), then 1 and
/// 2; the first stable orbit found, else the first unstable one, else why none converged.
pub(crate) fn settled_orbit(
    dm: &DynamicModel,
    integrator: Integrator,
    points_per_cycle: usize,
    end: (&[f64], &[f64]),
    end_time: f64,
    hint: Option<usize>,
) -> SettledOrbit {
    let none = |verdict: String| SettledOrbit {
        period: None,
        stable: None,
        spectral_radius: None,
        multipliers: Vec::new(),
        verdict,
    };
    let at = format!(
        "{} rpm",
        crate::render::number(dm.speed * 60.0 / std::f64::consts::TAU)
    );
    let (mesh_period, common) = match timing(dm, &at) {
        Ok(t) => t,
        Err(e) => return none(format!("no periodic orbit: {e}")),
    };
    let scheme = match integrator {
        Integrator::Newmark => Scheme::Newmark,
        Integrator::Rk4 | Integrator::Rk45 => Scheme::Rk4,
    };
    let n = dm.system.ndof();
    if end.0.len() != n || end.1.len() != n {
        return none("no periodic orbit: the run's final state is not the system's".into());
    }
    let mut full = DVector::zeros(2 * n);
    full.rows_mut(0, n).copy_from_slice(end.0);
    full.rows_mut(n, n).copy_from_slice(end.1);
    let mut periods: Vec<usize> = hint.into_iter().filter(|&k| k >= 1).collect();
    for k in [1, 2] {
        if !periods.contains(&k) {
            periods.push(k);
        }
    }
    let mut unstable: Option<SettledOrbit> = None;
    let mut failures = Vec::new();
    for k in periods {
        let setting = match setting_of(
            dm.system.clone(),
            dm.speed,
            scheme,
            mesh_period / points_per_cycle as f64,
            points_per_cycle * common * k,
        ) {
            Ok(s) => s,
            Err(e) => return none(format!("no periodic orbit: {e}")),
        };
        let mut p = setting.problem();
        p.start_time = end_time;
        let guess = p.project(&full);
        let orbit = match shoot(&p, &guess) {
            Ok(o) => o,
            Err(e) => {
                failures.push(format!("period {}: {e}", k * common));
                continue;
            }
        };
        let Some(mu) = multipliers(&orbit.run.monodromy) else {
            failures.push(format!(
                "period {}: the multipliers did not converge",
                k * common
            ));
            continue;
        };
        let found = describe(&mu, k * common);
        if found.stable == Some(true) {
            return found;
        }
        unstable.get_or_insert(found);
    }
    unstable.unwrap_or_else(|| {
        none(format!(
            "no periodic orbit of period 1 or 2 converged from the final state (chaotic, or a longer period): {}",
            failures.join("; ")
        ))
    })
}

/// The orbit of period `period` (mesh periods) with multipliers `mu` in words.
pub(crate) fn describe(mu: &[Complex<f64>], period: usize) -> SettledOrbit {
    let r = crate::render::number;
    let radius = spectral_radius(mu);
    let stable = super::floquet::is_stable(mu);
    let pair = mu
        .iter()
        .filter(|m| !is_real(m) && m.im > 0.0)
        .map(|m| m.norm())
        .fold(0.0f64, f64::max);
    let verdict = if !stable && pair >= 1.0 - ON_CIRCLE {
        format!(
            "quasi-periodic (Neimark-Sacker pair |mu|={} on the period-{period} orbit)",
            r(pair)
        )
    } else if stable {
        format!("stable period-{period} orbit (largest |mu| {})", r(radius))
    } else {
        let m = mu.first().copied().unwrap_or_default();
        let kind = if is_real(&m) && m.re < 0.0 {
            "a real multiplier below -1: the orbit has period-doubled"
        } else if is_real(&m) {
            "a real multiplier above +1"
        } else {
            "a complex pair outside the unit circle"
        };
        format!(
            "unstable period-{period} orbit ({kind}, |mu| {}): the run did not settle on it",
            r(radius)
        )
    };
    SettledOrbit {
        period: Some(period),
        stable: Some(stable),
        spectral_radius: Some(radius),
        multipliers: mu.iter().take(SHOWN).map(|m| [m.re, m.im]).collect(),
        verdict,
    }
}

impl SettledOrbit {
    /// One line for a text report.
    pub fn render(&self) -> String {
        let mut s = format!("floquet: {}", self.verdict);
        if !self.multipliers.is_empty() {
            let r = crate::render::number;
            let shown: Vec<String> = self
                .multipliers
                .iter()
                .take(3)
                .map(|[re, im]| {
                    if *im == 0.0 {
                        r(*re)
                    } else {
                        format!(
                            "{} {} {}i",
                            r(*re),
                            if *im < 0.0 { '-' } else { '+' },
                            r(im.abs())
                        )
                    }
                })
                .collect();
            s += &format!("; multipliers {}", shown.join(", "));
        }
        s
    }
}
