//! Contact-fraction damping: the step map of [`super::Newmark`] made continuous for a
//! law whose damping acts only in contact ([`DampingMode::InContact`], `gap_damping =
//! off`), for shooting (issue 13).
//!
//! With the damping force `c delta'` switched on and off at the gap's edges `|delta| = b`,
//! the fixed-step Newmark map evaluates it at the step's end only: a step that ends just
//! inside the gap has no damping impulse, one that ends just outside has all of
//! `c delta' h`. The period map is then discontinuous in the start state (by the jump of
//! `c delta'` over a step), and Newton on a periodic orbit cannot converge across it.
//!
//! Here the step locates the event: the deflection is taken linear over the step, from
//! its start value `delta0` to its end value `delta1`, and the fraction `w` of the step it
//! spends outside the gap `[-b, b]` (`theta` of the crossing, `w = 1 - theta` when it
//! enters contact) weights the damping: the step's damping force is `w c delta1'`. `w`
//! is continuous in `delta0` and `delta1` (0 at an entry that has just not happened, 1
//! at a separation that has just not happened), so the map is continuous and piecewise
//! smooth, and its tangent carries the event time's dependence on the start state
//! (`dw / d delta0`, the analogue of the saltation matrix) and on the end state
//! (`dw / d delta1`, in the step's own Newton Jacobian).
//!
//! The elastic force is continuous across the gap's edges already (the implicit step
//! evaluates it at the end point). A step that starts and ends on the same side of an
//! edge keeps the law's own force bit for bit. The model's physics is the same (damping
//! only while the teeth touch); what changes is the time-step error of the steps that
//! cross an edge, which is now that of the located crossing instead of an all-or-nothing
//! impulse. `simulate` and `sweep` keep the plain step; only shooting uses this
//! ([`super::NewmarkParams::contact_fraction_damping`]).

use super::mesh_law::{ContactState, DampingMode, MeshEval, MeshLaw};

/// What the weighting of one element's damping adds to its force's derivatives at the
/// end of a step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct FractionTerms {
    /// The fraction `w` of the step outside the gap (1: the law's own damping).
    pub(crate) weight: f64,
    /// `c delta1' dw/d delta1` (N/m): added to the force's tangent stiffness.
    pub(crate) d_end: f64,
    /// `c delta1' dw/d delta0` (N/m): the force's derivative by the start deflection.
    pub(crate) d_start: f64,
}

impl FractionTerms {
    /// The terms of a law whose damping is not weighted.
    pub(crate) const NONE: FractionTerms = FractionTerms {
        weight: 1.0,
        d_end: 0.0,
        d_start: 0.0,
    };
}

/// Whether `law`'s damping is weighted: damping in contact only, across a gap.
pub(crate) fn applies(law: &MeshLaw) -> bool {
    law.damping_mode == DampingMode::InContact && law.half_backlash() > 0.0 && law.damping != 0.0
}

/// The fraction of the segment from `d0` to `d1` outside `[-b, b]` and its derivatives
/// by `d0` and `d1`: `(w, dw/dd0, dw/dd1)`. A segment of zero length counts by its end.
pub(crate) fn outside_fraction(b: f64, d0: f64, d1: f64) -> (f64, f64, f64) {
    let (lo, hi) = if d0 <= d1 { (d0, d1) } else { (d1, d0) };
    let len = hi - lo;
    let (a, c) = (lo.max(-b), hi.min(b));
    if len == 0.0 || c <= a {
        let w = if len == 0.0 && d1.abs() <= b {
            0.0
        } else {
            1.0
        };
        return (w, 0.0, 0.0);
    }
    if lo > -b && hi < b {
        // Inside the gap over the whole step.
        return (0.0, 0.0, 0.0);
    }
    let inside = c - a;
    // d inside / d lo, d inside / d hi.
    let (i_lo, i_hi) = (
        if lo > -b { -1.0 } else { 0.0 },
        if hi < b { 1.0 } else { 0.0 },
    );
    let w = 1.0 - inside / len;
    let w_hi = -i_hi / len + inside / (len * len);
    let w_lo = -i_lo / len - inside / (len * len);
    if d0 <= d1 {
        (w, w_lo, w_hi)
    } else {
        (w, w_hi, w_lo)
    }
}

/// Weights the damping of `ev` (the law's evaluation at the step's end) by the fraction
/// of the step outside the gap, from start deflection `d0` (m); returns the terms the
/// step's Jacobian and tangent add. `ev` keeps its contact state (the end point's).
pub(crate) fn reweight(law: &MeshLaw, ev: &mut MeshEval, d0: f64) -> FractionTerms {
    // A step that starts and ends in contact on the same flank crosses no edge.
    if ev.state != ContactState::Open && law.contact_state(d0) == ev.state {
        return FractionTerms::NONE;
    }
    let (w, w0, w1) = outside_fraction(law.half_backlash(), d0, ev.deflection);
    let c = law.damping;
    let rate = ev.deflection_rate;
    ev.force += (c * w - ev.tangent_damping) * rate;
    ev.tangent_damping = c * w;
    FractionTerms {
        weight: w,
        d_end: c * rate * w1,
        d_start: c * rate * w0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fraction against a fine count of the segment's points (an independent
    /// measure of the time outside the gap), and its derivatives against central
    /// differences.
    #[test]
    fn fraction_and_derivatives_match_a_count_and_differences() {
        let b = 1.0;
        let cases = [
            (0.5, 1.5),
            (1.5, 0.5),
            (-1.5, 0.2),
            (0.2, -1.5),
            (-2.0, 2.0),
            (2.0, -1.25),
            (0.1, 0.9),
            (1.2, 3.0),
        ];
        for (d0, d1) in cases {
            let (w, w0, w1) = outside_fraction(b, d0, d1);
            let k = 200_000;
            let out = (0..k)
                .filter(|&j| {
                    let d = d0 + (d1 - d0) * (j as f64 + 0.5) / k as f64;
                    d.abs() > b
                })
                .count() as f64
                / k as f64;
            assert!((w - out).abs() < 1e-4, "{d0} {d1}: {w} vs {out}");
            let e = 1e-6;
            let fd0 =
                (outside_fraction(b, d0 + e, d1).0 - outside_fraction(b, d0 - e, d1).0) / (2.0 * e);
            let fd1 =
                (outside_fraction(b, d0, d1 + e).0 - outside_fraction(b, d0, d1 - e).0) / (2.0 * e);
            assert!((w0 - fd0).abs() < 1e-6, "{d0} {d1}: {w0} vs {fd0}");
            assert!((w1 - fd1).abs() < 1e-6, "{d0} {d1}: {w1} vs {fd1}");
        }
    }

    /// Continuity at the gap's edge: an end point just inside and just outside give the
    /// same weight (0 on entry, 1 on separation).
    #[test]
    fn weight_is_continuous_at_the_edge() {
        let b = 1.0;
        let e = 1e-12;
        assert!(outside_fraction(b, 0.5, b + e).0 < 1e-10);
        assert_eq!(outside_fraction(b, 0.5, b - e).0, 0.0);
        assert!(outside_fraction(b, 1.5, b - e).0 > 1.0 - 1e-10);
        assert_eq!(outside_fraction(b, 1.5, b + e).0, 1.0);
    }
}
