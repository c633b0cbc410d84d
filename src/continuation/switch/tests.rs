//! Branch switching at a period doubling, against independent numbers: the brute-force
//! sweep of the same model, the period-N multipliers squared, and the orbit's own halves.

use nalgebra::DVector;

use super::super::arclength::{Family, Point};
use super::super::bifurcation::Kind;
use super::super::floquet::multipliers;
use super::super::model::{continue_model, family_of, ContinueResult, ContinueSpec};
use super::super::shooting::{scaled_norm, shoot};
use super::Multiple;
use crate::analysis::SweepParam;

/// tests/sweep_models/sdof_backlash.gear (paper 004's oscillator, a1 = 0.2, Tg = 0.1)
/// with its damping lowered to zeta = 0.02: the period-1 orbit, in contact all along,
/// loses stability in the principal parametric tongue near Omega = 2 omega_n (a
/// multiplier through -1 at Omega ~ 1.907 and back at ~ 2.090).
fn model() -> crate::pipeline::Compiled {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/sweep_models/sdof_backlash.gear");
    let opts = crate::Options {
        overrides: vec![("zeta".into(), "0.02".into())],
    };
    crate::pipeline::Compiled::from_path(&path, &opts)
        .unwrap()
        .unwrap_or_else(|f| panic!("{:?}", f.diagnostics))
}

fn spec(from: f64, to: f64, depth: usize) -> ContinueSpec {
    ContinueSpec {
        param: SweepParam::Param("Omega".into()),
        from,
        to,
        max_points: 300,
        switch_depth: depth,
        ..ContinueSpec::default()
    }
}

/// The orbit of `family` at `v` nearest the branch `points` on a stable segment: Newton
/// at fixed `v` from the state interpolated between the two stable points around it;
/// the first element's RMS DTE of each.
fn stable_orbits_at(family: &dyn Family, points: &[Point], v: f64) -> Vec<(DVector<f64>, f64)> {
    let mut out = Vec::new();
    for w in points.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if !(a.stable && b.stable) || (a.lambda - v) * (b.lambda - v) > 0.0 {
            continue;
        }
        let s = (v - a.lambda) / (b.lambda - a.lambda);
        let guess = &a.x + (&b.x - &a.x) * s;
        let setting = family.at(v).unwrap();
        if let Ok(o) = shoot(&setting.problem(), &guess) {
            out.push((o.start, o.run.elements[0].rms));
        }
    }
    out
}

fn summary(r: &ContinueResult) -> String {
    let mut s = r.render();
    for w in &r.switched {
        for p in &w.branch.points {
            s += &format!(
                "  {:.5} {} {:.6} |mu| {:.6}\n",
                p.lambda,
                p.stable,
                p.elements[0].rms,
                p.multipliers[0].norm()
            );
        }
    }
    s
}

#[test]
fn a_period_doubling_switches_onto_the_period_two_branch_the_sweep_settles_on() {
    use crate::sweep::{run_sweep, Direction, SweepSpec};
    let model = model();
    let spec = spec(1.8, 2.2, 1);
    let r = continue_model(&model, &spec, &|_| {}).unwrap();
    let text = summary(&r);
    let main = &r.branch;
    let doublings: Vec<(usize, f64)> = main
        .bifurcations
        .iter()
        .enumerate()
        .filter(|(_, b)| b.kind == Kind::PeriodDoubling)
        .map(|(j, b)| (j, b.point.lambda))
        .collect();
    // The two ends of the tongue; the period-2 branch of each its own (neither returns to
    // the period-1 branch at the other).
    assert_eq!(doublings.len(), 2, "{text}");
    assert!((doublings[0].1 - 1.9068).abs() < 1e-3 && (doublings[1].1 - 2.0900).abs() < 1e-3);
    assert_eq!(r.switched.len(), 2, "{text}");
    // The upper one: past the grazing point (the orbit reaches the backlash) its
    // period-2 branch turns to lower Omega, stable; the lower one's is unstable.
    let (j, _) = doublings[1];
    let pd = &main.bifurcations[j];
    let w = r.switched.iter().find(|w| w.bifurcation == j).unwrap();
    assert_eq!((w.multiple, w.parent), (2, 0));
    let b = &w.branch;
    assert!(b.points.len() > 5, "{text}");
    assert!(b.stopped.is_none(), "{text}");
    // The branch begins at the period doubling: there the period-2 monodromy is the
    // square of the period-1 one, so its multipliers are the period-1 multipliers
    // squared (two monodromies integrated separately, over one and two periods).
    let start = &b.points[0];
    assert!((start.lambda - pd.point.lambda).abs() < 1e-12);
    assert_eq!(start.multipliers.len(), pd.point.multipliers.len());
    for m1 in &pd.point.multipliers {
        let sq = m1 * m1;
        let err = start
            .multipliers
            .iter()
            .map(|m2| (m2 - sq).norm())
            .fold(f64::INFINITY, f64::min);
        assert!(err < 1e-9, "mu^2 {sq} not among {:?}", start.multipliers);
    }
    let w_index = r.switched.iter().position(|x| x.bifurcation == j).unwrap() + 1;
    // The JSON names the period and where the branch came from.
    let json: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    let entry = &json["branches"][w_index];
    assert_eq!(entry["period"], 2);
    assert_eq!(entry["from"]["branch"], 0);
    assert_eq!(entry["from"]["bifurcation"], j);
    assert!((entry["from"]["value"].as_f64().unwrap() - pd.point.lambda).abs() < 1e-12);
    // The brute-force sweep of the same model down through the period doubling (RK4,
    // 100 steps per cycle as the continuation, each step from the last one's end
    // state): its motion class changes from period-1 to period-2 between the two steps
    // that bracket the period doubling.
    let sweep_spec = SweepSpec {
        param: SweepParam::Param("Omega".into()),
        from: 2.2,
        to: 1.95,
        steps: 6,
        direction: Direction::Down,
        cycles: 1000,
        discard: 800,
        points_per_cycle: 100,
        integrator: crate::simulate::Integrator::Rk4,
        ..SweepSpec::default()
    };
    let sweep = run_sweep(&model, &sweep_spec, None, &|_| {}).unwrap();
    // In the order run (the steps are kept in ascending order).
    let mut steps: Vec<_> = sweep.runs[0].steps.iter().collect();
    steps.sort_by(|a, b| b.value.total_cmp(&a.value));
    let k = steps
        .windows(2)
        .position(|s| s[0].value > pd.point.lambda && pd.point.lambda >= s[1].value)
        .unwrap();
    use crate::post::Motion;
    assert_eq!(
        steps[k].meshes[0].motion,
        Motion::Period(1),
        "{}",
        steps[k].value
    );
    assert_eq!(
        steps[k + 1].meshes[0].motion,
        Motion::Period(2),
        "{}",
        steps[k + 1].value
    );
    // Past the point every settled period-2 step of the sweep is a stable orbit of the
    // switched branch: the same RMS DTE to 1e-4 (relative), and its two halves (the
    // state one mesh period on against the start) differ by far more than the
    // shooting tolerance, so it is no period-1 orbit.
    let family = family_of(&model, &spec).unwrap();
    let doubled = Multiple {
        inner: &family,
        factor: 2,
    };
    let mut checked = 0;
    for s in &steps[k + 1..] {
        let got = s.meshes[0].rms_dte_m;
        assert_eq!(s.meshes[0].motion, Motion::Period(2), "{}", s.value);
        let orbits = stable_orbits_at(&doubled, &b.points, s.value);
        let (x, rms) = orbits
            .iter()
            .min_by(|a, b| (a.1 - got).abs().total_cmp(&(b.1 - got).abs()))
            .unwrap_or_else(|| panic!("no stable period-2 orbit at {}: {text}", s.value));
        assert!(
            (rms - got).abs() < 1e-4 * got,
            "{}: sweep {got}, branch {rms}",
            s.value
        );
        let one = family.at(s.value).unwrap();
        let p = one.problem();
        let half = p.advance(x, 1).unwrap();
        let apart = scaled_norm(&(&half - x), p.period()) / scaled_norm(x, p.period());
        assert!(apart > 1e-3, "{}: halves {apart}", s.value);
        // And the period-2 multipliers of that orbit say stable.
        let o = shoot(&doubled.at(s.value).unwrap().problem(), x).unwrap();
        let mu = multipliers(&o.run.monodromy).unwrap();
        assert!(mu[0].norm() < 1.0, "{}: {mu:?}", s.value);
        checked += 1;
    }
    assert!(checked >= 3, "{checked}");
}
