//! Why paper 000's branch stopped at 8098.55 rpm (issue 13), and that the contact-fraction
//! step (`dynamics::contact_fraction`) removes the cause: the period map of the plain
//! fixed-step Newmark is discontinuous in the start state when the mesh damping acts in
//! contact only (`gap_damping = off`), the contact-fraction map is not.

use nalgebra::DVector;

use super::shooting::{scaled_norm, shoot, shooting_params, PeriodProblem};
use crate::dynamics::newmark::NewmarkParams;
use crate::dynamics::{ContactState, Newmark, State};

/// One period of `p` from unknowns `y` with Newmark settings `params`: the residual
/// `phi(y) - y` in the unknowns and the contact state of every element at every step end.
fn period(
    p: &PeriodProblem<'_>,
    params: NewmarkParams,
    y: &DVector<f64>,
) -> (DVector<f64>, Vec<Vec<ContactState>>) {
    let n = p.ndof();
    let x0 = p.lift(y);
    let mut st = State::new(0.0, x0.rows(0, n).into_owned(), x0.rows(n, n).into_owned());
    let mut nm = Newmark::new(p.system, p.step, params).unwrap();
    nm.start(&st).unwrap();
    let count = p.system.meshes.len() + p.system.clearances.len();
    let mut seen = Vec::with_capacity(p.steps);
    for k in 0..p.steps {
        nm.step(&mut st).unwrap();
        st.t = (k + 1) as f64 * p.step;
        let (q, v) = (st.q.as_slice(), st.v.as_slice());
        seen.push(
            (0..count)
                .map(|i| {
                    p.system
                        .element_eval(i, st.t, q, v)
                        .map(|e| e.state)
                        .unwrap_or_default()
                })
                .collect(),
        );
    }
    let mut end = DVector::zeros(2 * n);
    end.rows_mut(0, n).copy_from(&st.q);
    end.rows_mut(n, n).copy_from(&st.v);
    (p.project(&end) - y, seen)
}

/// Along the segment `y + s d`, `s` in `[-1, 1]` (`k + 1` points): the largest and the
/// median change of the residual between neighbouring points (scaled norm, relative to
/// the state), and where the largest is: the first (step, element, before, after)
/// contact state that differs between its two points.
#[allow(clippy::type_complexity)]
fn scan(
    p: &PeriodProblem<'_>,
    params: NewmarkParams,
    y: &DVector<f64>,
    d: &DVector<f64>,
    k: usize,
) -> (f64, f64, Option<(usize, usize, ContactState, ContactState)>) {
    let scale = scaled_norm(y, p.period());
    let runs: Vec<_> = (0..=k)
        .map(|j| {
            let s = -1.0 + 2.0 * j as f64 / k as f64;
            period(p, params, &(y + d * s))
        })
        .collect();
    let mut jumps: Vec<(f64, usize)> = runs
        .windows(2)
        .enumerate()
        .map(|(j, w)| (scaled_norm(&(&w[1].0 - &w[0].0), p.period()) / scale, j))
        .collect();
    jumps.sort_by(|a, b| a.0.total_cmp(&b.0));
    let (largest, at) = jumps[jumps.len() - 1];
    let median = jumps[jumps.len() / 2].0;
    let (a, b) = (&runs[at].1, &runs[at + 1].1);
    let first = a.iter().zip(b).enumerate().find_map(|(step, (x, y))| {
        x.iter()
            .zip(y)
            .position(|(u, v)| u != v)
            .map(|e| (step, e, x[e], y[e]))
    });
    (largest, median, first)
}

#[test]
#[ignore = "paper 000's model at 8098.55 rpm: about a minute of CPU in debug"]
fn paper000_period_map_is_discontinuous_with_the_plain_step_and_continuous_with_the_fraction() {
    // Paper 000's model (198 DOF, ten backlash meshes, gap_damping = off) at the speed
    // where session 9's branch stopped (E1092). The orbit: settled over 300 periods from
    // rest, then shooting on the contact-fraction map. Along a short segment of start
    // states through it (the orbit's own state scaled by 1 +- 2e-3: every mesh's
    // deflection moves, so contact changes move across step ends), the plain map's
    // residual jumps between neighbouring points (a mesh that changes contact at a
    // step end), the contact-fraction map's changes by what the segment's spacing
    // gives.
    let s = super::neutral_tests::paper000_setting((8090.0, 8100.0), 8098.55);
    let p = s.problem();
    let names: Vec<String> = s
        .system
        .element_names()
        .iter()
        .map(|s| s.to_string())
        .collect();
    let zero = DVector::zeros(p.project(&DVector::zeros(2 * p.ndof())).len());
    let settled = p.advance(&zero, 300).unwrap();
    let (r_plain, _) = period(&p, NewmarkParams::default(), &settled);
    let (r_frac, _) = period(&p, shooting_params(), &settled);
    let scale = scaled_norm(&settled, p.period());
    println!(
        "settled: residual plain {:.3e}, fraction {:.3e}",
        scaled_norm(&r_plain, p.period()) / scale,
        scaled_norm(&r_frac, p.period()) / scale
    );
    let orbit = shoot(&p, &settled);
    let y = match &orbit {
        Ok(o) => {
            println!("fraction map: orbit converged");
            o.start.clone()
        }
        Err(e) => {
            println!("fraction map: shooting failed: {e}");
            settled.clone()
        }
    };
    if let Ok(o) = &orbit {
        for (name, e) in names.iter().zip(&o.run.elements) {
            println!(
                "{name}: contact drive/open/back {:?}, min {:.3e} max {:.3e}",
                e.contact, e.min, e.max
            );
        }
    }
    for amp in [2e-3] {
        let d = &y * amp;
        for (label, params) in [
            ("plain", NewmarkParams::default()),
            ("fraction", shooting_params()),
        ] {
            let (largest, median, first) = scan(&p, params, &y, &d, 300);
            let at =
                first.map(|(step, e, a, b)| format!("step {step}, {}: {a:?} -> {b:?}", names[e]));
            println!(
                "+-{amp}: {label}: largest jump {largest:.3e}, median {median:.3e}, at {at:?}"
            );
        }
    }
    assert!(orbit.is_ok(), "{:?}", orbit.err().map(|e| e.to_string()));
    // The orbit goes through the gap on the idler and tail meshes (drive and back side
    // each 37-55 % of the steps, open 8-11 %: session 10's run). A segment of +-3 %
    // moves their crossings across step ends; the plain map's largest change between
    // neighbours (1.26e-5 relative, at left_idler_lower going Open -> Back at step 86 in
    // session 10's run) is 4.6 times its median (2.75e-6, the smooth change), the
    // contact-fraction map's is its median to 0.1 %.
    let d = &y * 3e-2;
    let (plain, plain_median, at) = scan(&p, NewmarkParams::default(), &y, &d, 300);
    let (frac, frac_median, _) = scan(&p, shooting_params(), &y, &d, 300);
    assert!(
        plain > 3.0 * plain_median,
        "plain: {plain:e} vs median {plain_median:e}"
    );
    assert!(at.is_some(), "the plain map's jump is at a contact change");
    assert!(
        frac < 1.01 * frac_median,
        "fraction: {frac:e} vs median {frac_median:e}"
    );
}
