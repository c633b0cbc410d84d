//! Campbell diagram: natural frequencies against the reference speed, tracked by mode-shape
//! correlation, and the critical speeds where a tracked frequency meets an excitation order.
//!
//! # Tracking
//! At every speed the flexible modes come from the damped gyroscopic eigenproblem
//! ([`super::modes`]). Curve `k` starts at the `k`-th mode of the first speed; from one speed to
//! the next, each curve is continued by the candidate mode (among the lowest `count + 8`) whose
//! shape correlates best with the curve's previous shape, by the mass-weighted MAC
//! `|a^H M b|^2 / (a^H M a  b^H M b)`, assigned greedily from the highest MAC down (ties: the
//! closer frequency). Curves that swap frequency order between two speeds cross; curves that
//! come within 2 % of each other without swapping veer.
//!
//! # Excitation orders and critical speeds
//! `1x` of every rotating shaft (shafts turning at the same speed share one order; in a
//! carrier-frame model each member's speed relative to the carrier, at which its unbalance
//! whirls in that frame), and
//! `h x` (h = 1..harmonics) of every mesh frequency `z_p |w_p|` (meshes with the same mesh
//! frequency share one order). A critical speed is where `f_k(S) - c_o S` changes sign between
//! two speeds, located by linear interpolation.
//!
//! Speeds are solved in parallel on scoped threads; the result does not depend on the number of
//! threads. `M^-1 K`, `M^-1 C` and `M^-1 G_unit` are solved once for all speeds
//! (`modes::MassSolved`); each speed then only fills and solves its state matrix.
//!
//! # Example
//! A torsional pair has no gyroscopic terms, so its one vibration mode keeps the
//! frequency `f_n = sqrt(k (r_b1^2 / J_1 + r_b2^2 / J_2)) / 2 pi` (a closed form) at every
//! speed, and the `h x` mesh order (`h z n / 60` Hz at `n` rpm, `z = 20` pinion teeth)
//! meets it at `n = 60 f_n / (h z)` rpm:
//!
//! ```
//! use gear::pipeline::Compiled;
//! use gear::solve::campbell::{campbell, CampbellOptions};
//!
//! let text = "
//! node a { }
//! node b { }
//! gear p { at = a  teeth = 20  module = 2 mm  face_width = 20 mm  mass = 0.5 kg  polar_inertia = 1e-4 kg*m^2 }
//! gear w { at = b  teeth = 40  module = 2 mm  face_width = 20 mm  mass = 2 kg  polar_inertia = 1.6e-3 kg*m^2 }
//! mesh m { pinion = p  gear = w  stiffness = 3e8 N/m }
//! model pair { dofs = torsional  reference = p  speed = 1000 rpm }
//! ";
//! let model = Compiled::from_source("pair.gear", text, &gear::Options::default())
//!     .map_err(|f| format!("{:?}", f.diagnostics))?;
//! let opts = CampbellOptions { from_rpm: 0.0, to_rpm: 20000.0, steps: 11, ..Default::default() };
//! let c = campbell(&model.system, &opts).map_err(|e| e.to_string())?;
//! let (rb1, rb2) = (0.020 * 20f64.to_radians().cos(), 0.040 * 20f64.to_radians().cos());
//! let f_n = (3e8 * (rb1 * rb1 / 1e-4 + rb2 * rb2 / 1.6e-3)).sqrt() / (2.0 * std::f64::consts::PI);
//! assert!(c.curves[0].frequency_hz.iter().all(|f| (f - f_n).abs() < 1e-6 * f_n));
//! // The 1x mesh order (20 / 60 Hz per rpm) crosses the mode at 60 f_n / 20 rpm.
//! let mesh_1x = c.orders.iter().find(|o| (o.hz_per_rpm - 20.0 / 60.0).abs() < 1e-12).ok_or("no 1x mesh order")?;
//! let critical = c.critical_speeds.iter().find(|s| s.order == mesh_1x.order).ok_or("no critical speed")?;
//! assert!((critical.speed_rpm - 60.0 * f_n / 20.0).abs() < 1e-6 * critical.speed_rpm);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use faer::prelude::*;
use serde::Serialize;

use super::modes::{whirl, MassSolved, Whirl};
use super::{m_times, undamped, SolveError};
use crate::assemble::System;
use crate::plot;
use crate::render::number;
use plotters::prelude::*;

const RPM: f64 = 60.0 / (2.0 * std::f64::consts::PI);

pub use crate::analysis::CampbellOptions;

/// One mode followed over the speed range.
#[derive(Debug, Clone, Serialize)]
pub struct Curve {
    /// Curve number (0-based, by frequency at the first speed).
    pub id: usize,
    /// Whirl at the model's reference speed (or the first speed).
    pub whirl: Whirl,
    /// Damped natural frequency at every speed (Hz).
    pub frequency_hz: Vec<f64>,
    /// Damping ratio at every speed.
    pub damping_ratio: Vec<f64>,
    /// Whirl at every speed.
    pub whirl_at: Vec<Whirl>,
}

/// An excitation order drawn on the diagram, e.g. `1x mesh m1`.
#[derive(Debug, Clone, Serialize)]
pub struct ExcitationOrder {
    /// Its name.
    pub order: String,
    /// Excitation frequency per rpm of the reference speed (Hz/rpm).
    pub hz_per_rpm: f64,
}

/// A speed where an excitation order meets a curve.
#[derive(Debug, Clone, Serialize)]
pub struct CriticalSpeed {
    /// The order's name.
    pub order: String,
    /// Reference speed (rpm).
    pub speed_rpm: f64,
    /// Frequency there (Hz).
    pub frequency_hz: f64,
    /// The curve met ([`Curve::id`]).
    pub curve: usize,
    /// The curve's whirl there.
    pub whirl: Whirl,
}

/// Two curves that cross or veer (come close and turn away).
#[derive(Debug, Clone, Serialize)]
pub struct CurveEvent {
    /// `crossing` or `veering`.
    pub kind: String,
    /// The two curves ([`Curve::id`]).
    pub curves: [usize; 2],
    /// Reference speed of the closest approach (rpm).
    pub speed_rpm: f64,
    /// Frequency there (Hz).
    pub frequency_hz: f64,
}

/// The onset speed of instability: the lowest speed at which a mode's damping ratio
/// crosses below zero.
#[derive(Debug, Clone, Serialize)]
pub struct InstabilityOnset {
    /// Reference speed of the onset (rpm).
    pub speed_rpm: f64,
    /// The damped frequency of the mode that goes unstable there (Hz).
    pub frequency_hz: f64,
    /// Whirl of the mode that goes unstable.
    pub whirl: Whirl,
    /// True when a mode is unstable at the first speed already: the onset is at or below
    /// it, outside the range.
    pub at_first_speed: bool,
}

/// A Campbell diagram: the modes' frequencies and damping over a range of reference
/// speeds, the excitation orders and where they meet.
#[derive(Debug, Clone, Serialize)]
pub struct CampbellResult {
    /// The reference speeds (rpm).
    pub speeds_rpm: Vec<f64>,
    /// One curve per mode followed.
    pub curves: Vec<Curve>,
    /// The excitation orders.
    pub orders: Vec<ExcitationOrder>,
    /// Where the orders meet the curves.
    pub critical_speeds: Vec<CriticalSpeed>,
    /// Crossings and veerings of the curves.
    pub events: Vec<CurveEvent>,
    /// Where the rotor goes unstable (JSON key only when it does within the range).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub instability_onset: Option<InstabilityOnset>,
    /// The reference body whose speed is the speed axis (named in the plot).
    #[serde(skip)]
    pub reference: Option<String>,
    /// The model's title, under the plot.
    #[serde(skip)]
    pub title: Option<String>,
    /// The unit the speeds are shown in (text and plot; the JSON stays in rpm).
    #[serde(skip)]
    pub speed_unit: SpeedUnit,
}

/// A unit of speed for display: the one the user wrote the range in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SpeedUnit {
    /// Revolutions per minute.
    #[default]
    Rpm,
    /// Revolutions per second.
    Hz,
    /// Radians per second.
    RadPerS,
}

impl SpeedUnit {
    /// The unit of a speed written on the command line (`3000rpm`, `50 Hz`, `314rad/s`);
    /// rpm for any other.
    pub fn of_text(text: &str) -> SpeedUnit {
        let unit: String = text
            .trim()
            .trim_start_matches(|c: char| c.is_ascii_digit() || "+-.eE".contains(c))
            .chars()
            .filter(|c| !c.is_whitespace())
            .collect();
        match unit.as_str() {
            "Hz" => SpeedUnit::Hz,
            "rad/s" => SpeedUnit::RadPerS,
            _ => SpeedUnit::Rpm,
        }
    }
    /// The unit's symbol.
    pub fn symbol(self) -> &'static str {
        match self {
            SpeedUnit::Rpm => "rpm",
            SpeedUnit::Hz => "Hz",
            SpeedUnit::RadPerS => "rad/s",
        }
    }
    /// A speed in rpm in this unit.
    pub fn from_rpm(self, rpm: f64) -> f64 {
        match self {
            SpeedUnit::Rpm => rpm,
            SpeedUnit::Hz => rpm / 60.0,
            SpeedUnit::RadPerS => rpm / RPM,
        }
    }
}

struct Point {
    freq: f64,
    zeta: f64,
    whirl: Whirl,
    shape: Vec<c64>,
    /// `M shape`.
    m_shape: Vec<c64>,
    /// `shape^H M shape`.
    m_norm: f64,
}

fn solve_speed(
    sys: &System,
    pre: &MassSolved,
    rpm: f64,
    rigid_omega: f64,
    w0: f64,
    keep: usize,
) -> Result<Vec<Point>, SolveError> {
    let s = sys.at_speed(rpm / RPM);
    // Speed-dependent bearings change M^-1 K and M^-1 C at every speed.
    let eig = if sys.is_speed_dependent() {
        MassSolved::new(&s)?.flexible_eigen(s.speed, rigid_omega, w0)?
    } else {
        pre.flexible_eigen(s.speed, rigid_omega, w0)?
    };
    Ok(eig
        .into_iter()
        .take(keep)
        .map(|(l, shape)| {
            let m_shape = m_times(sys, &shape);
            let m_norm = dot(&shape, &m_shape).re;
            Point {
                freq: l.im.abs() / (2.0 * std::f64::consts::PI),
                zeta: if l.norm() > 0.0 {
                    -l.re / l.norm()
                } else {
                    0.0
                },
                whirl: whirl(&s, &shape),
                shape,
                m_shape,
                m_norm,
            }
        })
        .collect())
}

/// What solves the modes at one speed of a Campbell diagram.
struct SpeedSolver<'a> {
    sys: &'a System,
    pre: &'a MassSolved,
    rigid_omega: f64,
    w0: f64,
    keep: usize,
}

impl SpeedSolver<'_> {
    fn points(&self, rpm: f64) -> Result<Vec<Point>, SolveError> {
        solve_speed(
            self.sys,
            self.pre,
            rpm,
            self.rigid_omega,
            self.w0,
            self.keep,
        )
    }
}

/// The least-damped of `points`.
fn least_damped(points: &[Point]) -> Option<&Point> {
    points.iter().min_by(|a, b| a.zeta.total_cmp(&b.zeta))
}

/// The bisection on the damping ratio stops when the bracket is this small relative to
/// the speed (the text prints six significant digits), or after `ONSET_BISECTIONS`.
const ONSET_TOLERANCE: f64 = 1e-7;
const ONSET_BISECTIONS: usize = 60;

/// The onset of instability: at the first Campbell speed where a mode is unstable
/// (damping ratio below [`UNSTABLE_ZETA`]), bisection between it and the speed before on
/// the sign of the smallest damping ratio of the modes solved there.
fn instability_onset(
    solver: &SpeedSolver<'_>,
    speeds: &[f64],
    points: &[Vec<Point>],
) -> Result<Option<InstabilityOnset>, SolveError> {
    let Some(s) = points
        .iter()
        .position(|p| least_damped(p).is_some_and(|m| m.zeta < UNSTABLE_ZETA))
    else {
        return Ok(None);
    };
    let onset = |rpm: f64, p: &Point, at_first_speed: bool| InstabilityOnset {
        speed_rpm: rpm,
        frequency_hz: p.freq,
        whirl: p.whirl,
        at_first_speed,
    };
    if s == 0 {
        return Ok(least_damped(&points[0]).map(|p| onset(speeds[0], p, true)));
    }
    // zeta_min(lo) >= 0 > zeta_min(hi), kept through the bisection.
    let (mut lo, mut hi) = (speeds[s - 1], speeds[s]);
    if least_damped(&points[s - 1]).is_some_and(|p| p.zeta < 0.0) {
        return Ok(least_damped(&points[s - 1]).map(|p| onset(lo, p, false)));
    }
    let mut at_hi = solver.points(hi)?;
    for _ in 0..ONSET_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi || hi - lo <= ONSET_TOLERANCE * hi.abs().max(lo.abs()) {
            break;
        }
        let at_mid = solver.points(mid)?;
        if least_damped(&at_mid).is_some_and(|p| p.zeta < 0.0) {
            hi = mid;
            at_hi = at_mid;
        } else {
            lo = mid;
        }
    }
    Ok(least_damped(&at_hi).map(|p| onset(hi, p, false)))
}

/// `x^H y`.
fn dot(x: &[c64], y: &[c64]) -> c64 {
    x.iter()
        .zip(y)
        .fold(c64::new(0.0, 0.0), |s, (p, q)| s + p.conj() * q)
}

/// Mass-weighted MAC `|a^H M b|^2 / (a^H M a  b^H M b)`, with `M a`, `M b` computed once per
/// mode (the tracking compares every curve with every candidate).
fn mac(a: &Point, b: &Point) -> f64 {
    let ab = dot(&a.shape, &b.m_shape);
    let (aa, bb) = (a.m_norm, b.m_norm);
    if aa <= 0.0 || bb <= 0.0 {
        0.0
    } else {
        ab.norm_sqr() / (aa * bb)
    }
}

/// Excitation orders of the system (Hz per rpm of the reference speed).
pub(crate) fn excitation_orders(sys: &System, harmonics: usize) -> Vec<ExcitationOrder> {
    let g = &sys.graph;
    let mut shafts: Vec<(f64, Vec<String>)> = Vec::new();
    // In a carrier-frame model the frequencies are those seen from the carrier: a member's
    // unbalance whirls there at its speed relative to the carrier (a planet's spin on its
    // pin, the sun's and ring's less the carrier's; the carrier's own is no harmonic).
    let carrier = g.carrier_frame.as_ref().map_or(0.0, |c| c.ratio);
    let relative = if g.carrier_frame.is_some() {
        " (relative to the carrier)"
    } else {
        ""
    };
    let mut owners: Vec<(String, f64)> = g
        .nodes
        .iter()
        .map(|n| (n.owner.clone(), (n.speed_ratio - carrier).abs()))
        .collect();
    owners.sort_by(|a, b| a.0.cmp(&b.0));
    owners.dedup_by(|a, b| a.0 == b.0);
    for (name, r) in owners {
        if r == 0.0 {
            continue;
        }
        match shafts.iter_mut().find(|(q, _)| (q - r).abs() <= 1e-9 * r) {
            Some(e) => e.1.push(name),
            None => shafts.push((r, vec![name])),
        }
    }
    let mut out: Vec<ExcitationOrder> = shafts
        .into_iter()
        .map(|(r, names)| ExcitationOrder {
            order: format!("1x shaft {}{relative}", group_label(&names, "shafts")),
            hz_per_rpm: r / 60.0,
        })
        .collect();
    let mut meshes: Vec<(f64, Vec<String>)> = Vec::new();
    for m in &g.meshes {
        let c = m.teeth[0] as f64 * m.pinion_relative_ratio().abs();
        if c == 0.0 {
            continue;
        }
        match meshes.iter_mut().find(|(q, _)| (q - c).abs() <= 1e-9 * c) {
            Some(e) => e.1.push(m.name.clone()),
            None => meshes.push((c, vec![m.name.clone()])),
        }
    }
    for (c, names) in meshes {
        for h in 1..=harmonics.max(1) {
            out.push(ExcitationOrder {
                order: format!("{h}x mesh {}", group_label(&names, "meshes")),
                hz_per_rpm: c * h as f64 / 60.0,
            });
        }
    }
    out
}

/// A short name for the items sharing one excitation frequency: the item itself, two
/// joined by `+`, or the first with a count (`left_input_upper and 9 more meshes`).
fn group_label(names: &[String], what: &str) -> String {
    match names {
        [] => String::new(),
        [one] => one.clone(),
        [a, b] => format!("{a}+{b}"),
        [first, rest @ ..] => format!("{first} and {} more {what}", rest.len()),
    }
}

/// Campbell diagram of `sys` over `opts.from_rpm ..= opts.to_rpm`.
pub fn campbell(sys: &System, opts: &CampbellOptions) -> Result<CampbellResult, SolveError> {
    let steps = opts.steps.max(2);
    let speeds: Vec<f64> = (0..steps)
        .map(|i| opts.from_rpm + (opts.to_rpm - opts.from_rpm) * i as f64 / (steps - 1) as f64)
        .collect();
    let und = undamped(sys).map_err(|e| super::in_context(e, sys))?;
    let rigid_omega = und.rigid_threshold.sqrt();
    let w0 = und.state_scale();
    let keep = opts.count + 8;
    // M^-1 K, M^-1 C, M^-1 G_unit once for all speeds.
    let pre = MassSolved::new(sys)?;
    let pre = &pre;
    let solver = SpeedSolver {
        sys,
        pre,
        rigid_omega,
        w0,
        keep,
    };
    let points = solve_speeds(&solver, &speeds, opts.threads)?;
    let ncurves = opts
        .count
        .min(points.iter().map(|p| p.len()).min().unwrap_or(0));
    let curves = track_curves(&points, ncurves);
    let orders = excitation_orders(sys, opts.harmonics);
    let critical = critical_speeds(&orders, &curves, &speeds);
    let events = curve_events(&curves, &speeds);
    let instability_onset = instability_onset(&solver, &speeds, &points)?;
    Ok(CampbellResult {
        speeds_rpm: speeds,
        curves,
        orders,
        critical_speeds: critical,
        events,
        instability_onset,
        reference: sys.graph.reference.clone(),
        title: sys.graph.title.clone(),
        speed_unit: SpeedUnit::Rpm,
    })
}

/// The eigenvalues and modes at every speed, `threads` workers (0: up to two) over
/// contiguous chunks of `speeds`, in speed order.
fn solve_speeds(
    solver: &SpeedSolver,
    speeds: &[f64],
    threads: usize,
) -> Result<Vec<Vec<Point>>, SolveError> {
    let steps = speeds.len();
    let threads = if threads == 0 {
        std::thread::available_parallelism()
            .map(|n| n.get().min(2))
            .unwrap_or(1)
    } else {
        threads
    };
    let mut results: Vec<Option<Result<Vec<Point>, SolveError>>> =
        (0..steps).map(|_| None).collect();
    std::thread::scope(|scope| {
        let chunk = steps.div_ceil(threads);
        let handles: Vec<_> = speeds
            .chunks(chunk)
            .map(|sp| scope.spawn(move || sp.iter().map(|&r| solver.points(r)).collect::<Vec<_>>()))
            .collect();
        let mut i = 0;
        for h in handles {
            for r in h.join().unwrap_or_default() {
                results[i] = Some(r);
                i += 1;
            }
        }
    });
    let mut points: Vec<Vec<Point>> = Vec::with_capacity(steps);
    for r in results {
        points.push(r.ok_or_else(|| {
            SolveError::Numerical(super::SolverError::new(
                crate::diagnostics::codes::EIGEN_NO_CONVERGENCE,
                "a Campbell worker failed",
            ))
        })??);
    }
    Ok(points)
}

/// The `ncurves` curves through the points of every speed: each curve follows, from one
/// speed to the next, the mode of the largest MAC (then nearest frequency), each mode
/// taken once; a curve's whirl is the one it has at most speeds.
fn track_curves(points: &[Vec<Point>], ncurves: usize) -> Vec<Curve> {
    let steps = points.len();
    // Tracking.
    let mut idx: Vec<Vec<usize>> = vec![(0..ncurves).collect()];
    for s in 1..steps {
        let prev = &idx[s - 1];
        let cands = &points[s];
        let mut pairs: Vec<(f64, f64, usize, usize)> = Vec::new();
        for (c, &pi) in prev.iter().enumerate() {
            let a = &points[s - 1][pi];
            for (j, b) in cands.iter().enumerate() {
                let df = (a.freq - b.freq).abs() / a.freq.max(b.freq).max(1e-12);
                pairs.push((mac(a, b), df, c, j));
            }
        }
        pairs.sort_by(|x, y| {
            y.0.total_cmp(&x.0)
                .then(x.1.total_cmp(&y.1))
                .then(x.2.cmp(&y.2))
                .then(x.3.cmp(&y.3))
        });
        let mut assigned = vec![usize::MAX; prev.len()];
        let mut used = vec![false; cands.len()];
        for (_, _, c, j) in pairs {
            if assigned[c] == usize::MAX && !used[j] {
                assigned[c] = j;
                used[j] = true;
            }
        }
        idx.push(assigned);
    }
    (0..ncurves)
        .map(|c| {
            let pts: Vec<&Point> = (0..steps).map(|s| &points[s][idx[s][c]]).collect();
            let whirl_at: Vec<Whirl> = pts.iter().map(|p| p.whirl).collect();
            let (f, b) = whirl_at.iter().fold((0, 0), |(f, b), w| match w {
                Whirl::Forward => (f + 1, b),
                Whirl::Backward => (f, b + 1),
                Whirl::None => (f, b),
            });
            let label = if f == 0 && b == 0 {
                Whirl::None
            } else if f > b {
                Whirl::Forward
            } else if b > f {
                Whirl::Backward
            } else {
                whirl_at[steps - 1]
            };
            Curve {
                id: c,
                whirl: label,
                frequency_hz: pts.iter().map(|p| p.freq).collect(),
                damping_ratio: pts.iter().map(|p| p.zeta).collect(),
                whirl_at,
            }
        })
        .collect()
}

/// Where each curve meets each excitation order (by linear interpolation between
/// speeds), in speed order.
fn critical_speeds(
    orders: &[ExcitationOrder],
    curves: &[Curve],
    speeds: &[f64],
) -> Vec<CriticalSpeed> {
    let steps = speeds.len();
    let mut critical = Vec::new();
    for o in orders {
        for c in curves {
            for s in 1..steps {
                let g0 = c.frequency_hz[s - 1] - o.hz_per_rpm * speeds[s - 1].abs();
                let g1 = c.frequency_hz[s] - o.hz_per_rpm * speeds[s].abs();
                if g0 == 0.0 || g0.signum() != g1.signum() && g1 != 0.0 {
                    let t = if g0 == g1 { 0.0 } else { g0 / (g0 - g1) };
                    let rpm = speeds[s - 1] + t * (speeds[s] - speeds[s - 1]);
                    let f = c.frequency_hz[s - 1] + t * (c.frequency_hz[s] - c.frequency_hz[s - 1]);
                    critical.push(CriticalSpeed {
                        order: o.order.clone(),
                        speed_rpm: rpm,
                        frequency_hz: f,
                        curve: c.id,
                        whirl: c.whirl,
                    });
                }
            }
        }
    }
    critical.sort_by(|a, b| {
        a.speed_rpm
            .total_cmp(&b.speed_rpm)
            .then(a.order.cmp(&b.order))
            .then(a.curve.cmp(&b.curve))
    });
    critical
}

/// Crossings and veerings between curves: a sign change of two curves' difference, or
/// (for a pair that never crosses) a local minimum of their relative gap below 2 %.
fn curve_events(curves: &[Curve], speeds: &[f64]) -> Vec<CurveEvent> {
    let steps = speeds.len();
    let ncurves = curves.len();
    let mut events = Vec::new();
    for a in 0..ncurves {
        for b in a + 1..ncurves {
            let (fa, fb) = (&curves[a].frequency_hz, &curves[b].frequency_hz);
            let mut crossed = false;
            for s in 1..steps {
                let (d0, d1) = (fa[s - 1] - fb[s - 1], fa[s] - fb[s]);
                // Two curves that coincide to round-off at a speed (a degenerate pair of an
                // axisymmetric rotor or an equally spaced planetary at rest) only split
                // there: their difference's sign is noise, not a crossing.
                let coincide = d0.abs() <= 1e-9 * fa[s - 1].abs().max(fb[s - 1].abs());
                if !coincide && d0.signum() != d1.signum() {
                    crossed = true;
                    let t = d0 / (d0 - d1);
                    events.push(CurveEvent {
                        kind: "crossing".into(),
                        curves: [a, b],
                        speed_rpm: speeds[s - 1] + t * (speeds[s] - speeds[s - 1]),
                        frequency_hz: fa[s - 1] + t * (fa[s] - fa[s - 1]),
                    });
                }
            }
            if !crossed && steps >= 3 {
                let gap: Vec<f64> = (0..steps)
                    .map(|s| (fa[s] - fb[s]).abs() / (0.5 * (fa[s] + fb[s])).max(1e-12))
                    .collect();
                for s in 1..steps - 1 {
                    // Curves that coincide to round-off (a degenerate pair) neither
                    // cross nor veer: their gap's local minima are noise.
                    if gap[s] < 0.02
                        && gap[s] > 1e-9
                        && gap[s] < gap[s - 1]
                        && gap[s] <= gap[s + 1]
                        && gap[0] > 2.0 * gap[s]
                        && gap[steps - 1] > 2.0 * gap[s]
                    {
                        events.push(CurveEvent {
                            kind: "veering".into(),
                            curves: [a, b],
                            speed_rpm: speeds[s],
                            frequency_hz: 0.5 * (fa[s] + fb[s]),
                        });
                    }
                }
            }
        }
    }
    events.sort_by(|x, y| {
        x.speed_rpm
            .total_cmp(&y.speed_rpm)
            .then(x.curves.cmp(&y.curves))
    });
    events
}

impl InstabilityOnset {
    /// The line of the text output, the speed in `unit` (already converted).
    fn render(&self, unit: &str) -> String {
        if self.at_first_speed {
            format!(
                "unstable from the first speed on: at {} {unit} a {} whirl mode at {} Hz has a negative damping ratio (the onset of instability is at or below this speed)\n",
                number(self.speed_rpm),
                self.whirl.name(),
                number(self.frequency_hz)
            )
        } else {
            format!(
                "onset of instability at {} {unit}: above it a {} whirl mode at {} Hz has a negative damping ratio and grows (the rotor is unstable)\n",
                number(self.speed_rpm),
                self.whirl.name(),
                number(self.frequency_hz)
            )
        }
    }
}

impl CampbellResult {
    /// The result as the JSON `gear campbell --json` prints.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).unwrap_or_default()
    }

    /// CSV: `speed_rpm,curve_0_hz,...`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("speed_rpm");
        for c in &self.curves {
            s.push_str(&format!(",curve_{}_{}_hz", c.id, c.whirl.name()));
        }
        s.push('\n');
        for (i, r) in self.speeds_rpm.iter().enumerate() {
            s.push_str(&number(*r));
            for c in &self.curves {
                s.push(',');
                s.push_str(&crate::render::significant(c.frequency_hz[i], 9));
            }
            s.push('\n');
        }
        s
    }

    /// The same result with its speeds in [`CampbellResult::speed_unit`] instead of rpm
    /// (the orders per unit of it), for the text and the plot.
    fn in_shown_unit(&self) -> CampbellResult {
        let k = self.speed_unit.from_rpm(1.0);
        let mut r = self.clone();
        for v in &mut r.speeds_rpm {
            *v *= k;
        }
        for o in &mut r.orders {
            o.hz_per_rpm /= k;
        }
        for c in &mut r.critical_speeds {
            c.speed_rpm *= k;
        }
        for e in &mut r.events {
            e.speed_rpm *= k;
        }
        if let Some(o) = &mut r.instability_onset {
            o.speed_rpm *= k;
        }
        r
    }

    /// Text: the curves at the first and last speed, then the critical speeds; speeds in
    /// the unit the range was written in ([`CampbellResult::speed_unit`]).
    pub fn render(&self) -> String {
        let unit = self.speed_unit.symbol();
        let shown = self.in_shown_unit();
        let this = &shown;
        let (a, b) = (
            this.speeds_rpm[0],
            this.speeds_rpm[this.speeds_rpm.len() - 1],
        );
        let mut s = format!(
            "campbell {} .. {} {unit}, {} speeds\n",
            number(a),
            number(b),
            this.speeds_rpm.len()
        );
        s.push_str(&format!(
            "{:>5}  {:<8}  {:>12}  {:>12}\n",
            "curve",
            "whirl",
            format!("Hz @{}", number(a)),
            format!("Hz @{}", number(b))
        ));
        for c in &self.curves {
            s.push_str(&format!(
                "{:>5}  {:<8}  {:>12}  {:>12}\n",
                c.id,
                c.whirl.name(),
                number(c.frequency_hz[0]),
                number(*c.frequency_hz.last().unwrap_or(&0.0))
            ));
        }
        s.push_str("critical speeds\n");
        for c in &this.critical_speeds {
            s.push_str(&format!(
                "  {:>12} {unit}  {:>12} Hz  curve {:>3} ({})  {}\n",
                number(c.speed_rpm),
                number(c.frequency_hz),
                c.curve,
                c.whirl.name(),
                c.order
            ));
        }
        for e in &this.events {
            s.push_str(&format!(
                "  {} of curves {} and {} near {} {unit}, {} Hz\n",
                e.kind,
                e.curves[0],
                e.curves[1],
                number(e.speed_rpm),
                number(e.frequency_hz)
            ));
        }
        if let Some(o) = &this.instability_onset {
            s.push_str(&o.render(unit));
        }
        s
    }

    /// The points of the curves where the mode is unstable: damping ratio below
    /// [`UNSTABLE_ZETA`] (an undamped model's modes have damping ratios of round-off size,
    /// either sign, and are not unstable).
    fn unstable_points(&self) -> Vec<(f64, f64)> {
        self.curves
            .iter()
            .flat_map(|c| {
                self.speeds_rpm
                    .iter()
                    .zip(&c.frequency_hz)
                    .zip(&c.damping_ratio)
                    .filter(|(_, &z)| z < UNSTABLE_ZETA)
                    .map(|((&s, &f), _)| (s, f))
            })
            .collect()
    }

    /// The legend right of the frame: whirl colours, unstable and critical markers, then
    /// every order in its own colour (those past the rows the figure has room for counted in
    /// the last row).
    fn legend_entries(&self, unstable: bool) -> Vec<(String, plot::Glyph, RGBColor)> {
        use plot::{Glyph, S};
        let mut entries: Vec<(String, Glyph, RGBColor)> = Vec::new();
        for w in [Whirl::Forward, Whirl::Backward, Whirl::None] {
            if self.curves.iter().any(|c| c.whirl == w) {
                let st = ShapeStyle::from(&whirl_color(w)).stroke_width(2 * S);
                entries.push((whirl_text(w).into(), Glyph::Line(st), BLACK));
            }
        }
        if unstable {
            let st = ShapeStyle::from(&MAGENTA).stroke_width(2 * S);
            entries.push((
                "unstable (damping ratio < 0)".into(),
                Glyph::Cross(st),
                BLACK,
            ));
        }
        if let Some(o) = self
            .instability_onset
            .as_ref()
            .filter(|o| !o.at_first_speed)
        {
            let st = ShapeStyle::from(&MAGENTA).stroke_width(2 * S);
            entries.push((
                format!(
                    "onset of instability {} {}",
                    number(o.speed_rpm),
                    self.speed_unit.symbol()
                ),
                Glyph::Line(st),
                BLACK,
            ));
        }
        if !self.critical_speeds.is_empty() {
            let grey = RGBColor(80, 80, 80);
            entries.push(("critical speed".into(), Glyph::Dot(grey), BLACK));
        }
        // Rows the figure's height has room for (22 px each), the last one kept for a count.
        const ROWS: usize = 22;
        let room = ROWS.saturating_sub(entries.len() + 1);
        let named = if self.orders.len() <= room + 1 {
            self.orders.len()
        } else {
            room
        };
        for (i, o) in self.orders.iter().take(named).enumerate() {
            let c = order_color(i);
            entries.push((
                o.order.clone(),
                Glyph::Line(ShapeStyle::from(&c).stroke_width(S)),
                c,
            ));
        }
        if named < self.orders.len() {
            let grey = RGBColor(150, 150, 150);
            entries.push((
                format!("{} more orders (CSV, JSON)", self.orders.len() - named),
                Glyph::Line(ShapeStyle::from(&grey).stroke_width(S)),
                BLACK,
            ));
        }
        entries
    }

    /// SVG Campbell plot: curves coloured by whirl (blue forward, red backward, grey for
    /// modes without whirl), every excitation order as its own thin line clipped to the plot
    /// and labelled at its end (`1x mesh`, `2x mesh`, `1x shaft`; a label that would overlap
    /// one already placed is left to the legend), the critical speeds as dots in the colour
    /// of their order, unstable points as crosses, the reference body and the speed unit
    /// named on the speed axis, the model's title under the figure. The legend sits right of
    /// the frame and names every order in its own colour.
    pub fn to_svg(&self) -> Result<String, String> {
        use crate::plot::{self, px, Figure, S};
        let this = self.in_shown_unit();
        let finite = |v: &&f64| v.is_finite();
        let x0 = this
            .speeds_rpm
            .iter()
            .filter(finite)
            .cloned()
            .fold(f64::INFINITY, f64::min);
        let x1 = this
            .speeds_rpm
            .iter()
            .filter(finite)
            .cloned()
            .fold(f64::NEG_INFINITY, f64::max);
        let (x0, x1) = if x0 <= x1 { (x0, x1) } else { (0.0, 1.0) };
        let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
        let ymax = this
            .curves
            .iter()
            .flat_map(|c| c.frequency_hz.iter())
            .filter(finite)
            .cloned()
            .fold(1.0, f64::max)
            * 1.1;
        let unit = self.speed_unit.symbol();
        let x_label = match &this.reference {
            Some(r) => format!("speed of {r} ({unit})"),
            None => format!("reference speed ({unit})"),
        };
        let unstable = this.unstable_points();
        let entries = this.legend_entries(!unstable.is_empty());
        let legend_w =
            plot::outside_legend_size(entries.iter().map(|e| e.0.as_str())).0 / S as i32 + 24;
        let fig = Figure {
            width: 700 + legend_w as u32,
            height: 600,
            ..Figure::new("Campbell diagram", &x_label, "frequency (Hz)")
        }
        .of_model(this.title.as_deref());
        let mut svg = String::new();
        let e = |e: crate::post::PostError| e.to_string();
        {
            let root = plot::backend(&mut svg, &fig);
            let mut chart =
                plot::linear_chart(&root, &fig, (x0, x1), (0.0, ymax), legend_w).map_err(e)?;
            let err = |e: DrawingAreaErrorKind<_>| e.to_string();
            // The plot rectangle, drawn: order lines stay inside it.
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0, 0.0), (x1, ymax)],
                    BLACK.stroke_width(S),
                )))
                .map_err(err)?;
            for (i, o) in this.orders.iter().enumerate() {
                let c = order_color(i);
                for (a, b) in order_segments(o.hz_per_rpm, (x0, x1), ymax) {
                    chart
                        .draw_series(LineSeries::new(
                            [(a, o.hz_per_rpm * a.abs()), (b, o.hz_per_rpm * b.abs())],
                            c.stroke_width(S),
                        ))
                        .map_err(err)?;
                }
            }
            for c in &this.curves {
                let pts: Vec<(f64, f64)> = this
                    .speeds_rpm
                    .iter()
                    .cloned()
                    .zip(c.frequency_hz.iter().cloned())
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                chart
                    .draw_series(LineSeries::new(
                        pts,
                        whirl_color(c.whirl).stroke_width(2 * S),
                    ))
                    .map_err(err)?;
            }
            if !unstable.is_empty() {
                chart
                    .draw_series(
                        unstable
                            .into_iter()
                            .map(|p| Cross::new(p, px(5), MAGENTA.stroke_width(2 * S))),
                    )
                    .map_err(err)?;
            }
            if let Some(o) = this
                .instability_onset
                .as_ref()
                .filter(|o| !o.at_first_speed)
            {
                // The onset: a vertical line across the frame.
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        [(o.speed_rpm, 0.0), (o.speed_rpm, ymax)],
                        MAGENTA.stroke_width(2 * S),
                    )))
                    .map_err(err)?;
            }
            for (i, o) in this.orders.iter().enumerate() {
                let c = order_color(i);
                chart
                    .draw_series(
                        this.critical_speeds
                            .iter()
                            .filter(|cs| cs.order == o.order && cs.frequency_hz <= ymax)
                            .map(|cs| {
                                Circle::new((cs.speed_rpm, cs.frequency_hz), px(4), c.filled())
                            }),
                    )
                    .map_err(err)?;
            }
            this.label_order_ends(&root, &chart, (x0, x1), ymax)?;
            let (xs, ys) = chart.plotting_area().get_pixel_range();
            plot::outside_legend_coloured(&root, (xs.end + px(12), ys.start), &entries)
                .map_err(e)?;
            root.present().map_err(err)?;
        }
        Ok(plot::finish(svg, &fig))
    }

    /// A short label at the end of every order line inside the frame, in the order's
    /// colour: below the top edge where the line leaves through it, above the line at the
    /// right edge otherwise. Labels that would overlap one already placed are skipped (the
    /// legend names every order).
    fn label_order_ends(
        &self,
        root: &plot::Area<'_>,
        chart: &plot::LinearChart<'_, '_>,
        x: (f64, f64),
        ymax: f64,
    ) -> Result<(), String> {
        use plot::px;
        use plotters::style::text_anchor::{HPos, Pos, VPos};
        let short = short_order_labels(&self.orders);
        let mut placed: Vec<[i32; 4]> = Vec::new();
        let (xs, ys) = chart.plotting_area().get_pixel_range();
        for (i, o) in self.orders.iter().enumerate() {
            let Some(&(_, b)) = order_segments(o.hz_per_rpm, x, ymax).first() else {
                continue;
            };
            let (bx, by) = chart.backend_coord(&(b, o.hz_per_rpm * b.abs()));
            let at_top = by <= ys.start + px(2);
            let w = px(8) * short[i].chars().count() as i32 + px(4);
            let h = px(15);
            // Box (left, top, right, bottom) in drawing units, and the text's anchor.
            let (bx0, by0, anchor) = if at_top {
                (
                    bx - px(4) - w,
                    ys.start + px(4),
                    Pos::new(HPos::Left, VPos::Top),
                )
            } else {
                (
                    xs.end - px(4) - w,
                    by - px(4) - h,
                    Pos::new(HPos::Left, VPos::Top),
                )
            };
            let bx0 = bx0.max(xs.start + px(2));
            let rect = [bx0, by0, bx0 + w, by0 + h];
            let overlaps =
                |r: &[i32; 4]| rect[0] < r[2] && r[0] < rect[2] && rect[1] < r[3] && r[1] < rect[3];
            if placed.iter().any(overlaps) {
                continue;
            }
            placed.push(rect);
            // A light box under the label keeps it readable where it crosses a curve.
            root.draw(&Rectangle::new(
                [(rect[0], rect[1]), (rect[2], rect[3])],
                WHITE.mix(0.8).filled(),
            ))
            .map_err(|e| e.to_string())?;
            let colour = order_color(i);
            let style = TextStyle::from((plot::FONT, plot::TICK_SIZE).into_font())
                .color(&colour)
                .pos(anchor);
            root.draw(&Text::new(short[i].clone(), (bx0 + px(2), by0), style))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

/// Damping ratios below this mark an unstable mode (one threshold with `gear modes`).
const UNSTABLE_ZETA: f64 = super::modes::UNSTABLE_DAMPING_RATIO;

const MAGENTA: RGBColor = RGBColor(200, 0, 200);

fn whirl_color(w: Whirl) -> RGBColor {
    match w {
        Whirl::Forward => BLUE,
        Whirl::Backward => RED,
        Whirl::None => RGBColor(60, 60, 60),
    }
}

fn whirl_text(w: Whirl) -> &'static str {
    match w {
        Whirl::Forward => "forward whirl",
        Whirl::Backward => "backward whirl",
        Whirl::None => "no whirl (torsion, axial)",
    }
}

/// The labels at the order lines' ends: `1x mesh`, `2x mesh`, `1x shaft` (the order's
/// first two words), with the first item named where two orders would read the same
/// (`1x shaft lower_shaft`).
fn short_order_labels(orders: &[ExcitationOrder]) -> Vec<String> {
    let two = |o: &ExcitationOrder| o.order.split(' ').take(2).collect::<Vec<_>>().join(" ");
    orders
        .iter()
        .map(|o| {
            let short = two(o);
            if orders.iter().filter(|p| two(p) == short).count() > 1 {
                let item = o
                    .order
                    .split(' ')
                    .nth(2)
                    .and_then(|w| w.split('+').next())
                    .unwrap_or("");
                format!("{short} {item}")
            } else {
                short
            }
        })
        .collect()
}

/// The visible parts of the order line `f = hz_per_rpm |speed|` over the speed range `x`
/// with frequencies `0..=ymax`: one segment per sign of the speed, each ending where the line
/// leaves the top of the plot (none where it starts above it).
fn order_segments(hz_per_rpm: f64, x: (f64, f64), ymax: f64) -> Vec<(f64, f64)> {
    if !(hz_per_rpm > 0.0 && ymax > 0.0) || x.1 <= x.0 {
        return Vec::new();
    }
    let reach = ymax / hz_per_rpm;
    let mut out = Vec::new();
    if x.1 > 0.0 {
        let (a, b) = (x.0.max(0.0), x.1.min(reach));
        if b > a {
            out.push((a, b));
        }
    }
    if x.0 < 0.0 {
        let (a, b) = (x.0.max(-reach), x.1.min(0.0));
        if b > a {
            out.push((a, b));
        }
    }
    out
}

/// The colour of order `i`: the figures' palette, darker on each further round, so that every
/// order line and its critical speeds have a colour of their own.
fn order_color(i: usize) -> plotters::style::RGBColor {
    let c = crate::plot::color(i);
    let k = 0.65f64.powi((i / crate::plot::PALETTE.len()) as i32);
    let f = |v: u8| (v as f64 * k).round() as u8;
    plotters::style::RGBColor(f(c.0), f(c.1), f(c.2))
}
