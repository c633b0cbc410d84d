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
    model_with(&[("zeta", "0.02")])
}

/// tests/sweep_models/sdof_backlash.gear with its params overridden.
fn model_with(overrides: &[(&str, &str)]) -> crate::pipeline::Compiled {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/sweep_models/sdof_backlash.gear");
    let opts = crate::Options {
        overrides: overrides
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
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

/// The largest distance of a multiplier of `parent` squared from the nearest multiplier
/// of `child`: at a period doubling the period-2N monodromy is the period-N one squared.
fn squares_apart(parent: &Point, child: &Point) -> f64 {
    assert_eq!(parent.multipliers.len(), child.multipliers.len());
    parent
        .multipliers
        .iter()
        .map(|m1| {
            let sq = m1 * m1;
            child
                .multipliers
                .iter()
                .map(|m2| (m2 - sq).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// A brute-force down sweep of `model` over Omega (RK4, 100 steps per cycle as the
/// continuation, 1000 cycles with 800 discarded, each step from the last one's end
/// state), its steps in the order run.
fn sweep_down(
    model: &crate::pipeline::Compiled,
    from: f64,
    to: f64,
    steps: usize,
) -> Vec<crate::sweep::Step> {
    use crate::sweep::{run_sweep, Direction, SweepSpec};
    let sweep_spec = SweepSpec {
        param: SweepParam::Param("Omega".into()),
        from,
        to,
        steps,
        direction: Direction::Down,
        cycles: 1000,
        discard: 800,
        points_per_cycle: 100,
        integrator: crate::simulate::Integrator::Rk4,
        ..SweepSpec::default()
    };
    let sweep = run_sweep(model, &sweep_spec, None, &|_| {}).unwrap();
    // The steps are kept in ascending order.
    let mut steps = sweep.runs[0].steps.clone();
    steps.sort_by(|a, b| b.value.total_cmp(&a.value));
    steps
}

/// The stable orbit of `family` (`factor` periods of `base`) on the branch `points`
/// whose RMS DTE is nearest `rms` at `v`: its RMS and how far apart (relative, scaled)
/// its start and its state `factor / 2` periods on are.
fn nearest_stable(
    base: &dyn Family,
    factor: usize,
    points: &[Point],
    v: f64,
    rms: f64,
) -> Option<(f64, f64)> {
    let family = Multiple {
        inner: base,
        factor,
    };
    let orbits = stable_orbits_at(&family, points, v);
    let (x, got) = orbits
        .iter()
        .min_by(|a, b| (a.1 - rms).abs().total_cmp(&(b.1 - rms).abs()))?;
    let half = Multiple {
        inner: base,
        factor: factor / 2,
    };
    let setting = half.at(v).ok()?;
    let p = setting.problem();
    let later = p.advance(x, 1).ok()?;
    let apart = scaled_norm(&(&later - x), p.period()) / scaled_norm(x, p.period());
    // The orbit's own multipliers say stable.
    let o = shoot(&family.at(v).ok()?.problem(), x).ok()?;
    let mu = multipliers(&o.run.monodromy)?;
    assert!(mu[0].norm() < 1.0, "{v}: {mu:?}");
    Some((*got, apart))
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

/// The period doublings of `branch`: their index among its bifurcations, and them.
fn doublings(
    branch: &super::super::Branch,
) -> Vec<(usize, &super::super::bifurcation::Bifurcation)> {
    branch
        .bifurcations
        .iter()
        .enumerate()
        .filter(|(_, b)| b.kind == Kind::PeriodDoubling)
        .collect()
}

#[test]
fn a_period_doubling_switches_onto_the_period_two_branch_the_sweep_settles_on() {
    let model = model();
    let spec = spec(1.8, 2.2, 1);
    let r = continue_model(&model, &spec, &|_| {}).unwrap();
    let text = summary(&r);
    let main = &r.branch;
    let found = doublings(main);
    // The two ends of the tongue; the period-2 branch of each its own (neither returns to
    // the period-1 branch at the other).
    assert_eq!(found.len(), 2, "{text}");
    assert!(
        (found[0].1.point.lambda - 1.9068).abs() < 1e-3
            && (found[1].1.point.lambda - 2.0900).abs() < 1e-3
    );
    assert_eq!(r.switched.len(), 2, "{text}");
    // The upper one: past the grazing point (the orbit reaches the backlash) its
    // period-2 branch turns to lower Omega, stable; the lower one's is unstable.
    let (j, pd) = found[1];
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
    let err = squares_apart(&pd.point, start);
    assert!(
        err < 1e-9,
        "mu^2 {err}: {:?} {:?}",
        pd.point.multipliers,
        start.multipliers
    );
    let w_index = r.switched.iter().position(|x| x.bifurcation == j).unwrap() + 1;
    // The JSON names the period and where the branch came from.
    let json: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    let entry = &json["branches"][w_index];
    assert_eq!(entry["period"], 2);
    assert_eq!(entry["from"]["branch"], 0);
    assert_eq!(entry["from"]["bifurcation"], j);
    assert!((entry["from"]["value"].as_f64().unwrap() - pd.point.lambda).abs() < 1e-12);
    // The brute-force sweep of the same model down through the period doubling: its
    // motion class changes from period-1 to period-2 between the two steps that
    // bracket the period doubling.
    let steps = sweep_down(&model, 2.2, 1.95, 6);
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
    let mut checked = 0;
    for s in &steps[k + 1..] {
        let got = s.meshes[0].rms_dte_m;
        assert_eq!(s.meshes[0].motion, Motion::Period(2), "{}", s.value);
        let (rms, apart) = nearest_stable(&family, 2, &b.points, s.value, got)
            .unwrap_or_else(|| panic!("no stable period-2 orbit at {}: {text}", s.value));
        assert!(
            (rms - got).abs() < 1e-4 * got,
            "{}: sweep {got}, branch {rms}",
            s.value
        );
        assert!(apart > 1e-3, "{}: halves {apart}", s.value);
        checked += 1;
    }
    assert!(checked >= 3, "{checked}");
}

/// `--switch-depth 2` on a cascade: the same oscillator with the stiffness variation
/// raised to a1 = 0.5 and zeta = 0.03. Found by brute-force sweeps over Omega 0.4-2.6
/// (a1 0.2-0.7, zeta 0.01-0.05): at a1 = 0.2 no period-4 motion appears, at a1 = 0.5
/// and zeta = 0.03 a down sweep is period-1 above Omega 2.24, period-2 down to 1.92
/// and period-4 below it, its RMS continuous through both changes (two supercritical
/// period doublings). The continuation over 1.7-2.4 finds the period-1 branch's
/// period doubling at about 2.2333, the stable period-2 branch it sheds, that branch's
/// own period doubling at about 1.9199, and from there the period-4 branch.
#[test]
fn depth_two_switches_onto_the_period_four_branch_of_a_cascade() {
    let model = model_with(&[("zeta", "0.03"), ("a1", "0.5")]);
    let spec = spec(1.7, 2.4, 2);
    let r = continue_model(&model, &spec, &|_| {}).unwrap();
    let text = summary(&r);
    let found = doublings(&r.branch);
    let &(j1, pd1) = found
        .iter()
        .find(|(_, b)| (b.point.lambda - 2.2333).abs() < 1e-3)
        .unwrap_or_else(|| panic!("no period doubling near 2.2333: {text}"));
    let i2 = r
        .switched
        .iter()
        .position(|w| w.parent == 0 && w.bifurcation == j1)
        .unwrap_or_else(|| panic!("no switch at {}: {text}", pd1.point.lambda));
    let two = &r.switched[i2];
    assert_eq!(two.multiple, 2);
    assert!(two.branch.stopped.is_none(), "{text}");
    // The period-2 branch leaves the period doubling as a family at fixed Omega (the
    // in-contact system is linear there) and, past its grazing point, runs down in
    // Omega: the parameter never turns back along it (to the corrector's 1e-8), so it
    // has no fold. (A tangent test without a heading carried across the fixed-Omega
    // stretch reported one at its grazing point, 2.233324.)
    for w in two.branch.points.windows(2) {
        assert!(
            w[1].lambda <= w[0].lambda + 1e-8,
            "{} -> {}: {text}",
            w[0].lambda,
            w[1].lambda
        );
    }
    assert!(
        two.branch.bifurcations.iter().all(|b| b.kind != Kind::Fold),
        "{text}"
    );
    // Its own period doubling, and the period-4 branch switched onto there.
    let found2 = doublings(&two.branch);
    assert_eq!(found2.len(), 1, "{text}");
    let (j2, pd2) = found2[0];
    assert!((pd2.point.lambda - 1.9199).abs() < 1e-3, "{text}");
    let four = r
        .switched
        .iter()
        .find(|w| w.parent == i2 + 1 && w.bifurcation == j2)
        .unwrap_or_else(|| panic!("no period-4 branch: {text}"));
    assert_eq!(four.multiple, 4);
    assert!(four.branch.points.len() > 5, "{text}");
    // At the switch point the period-4 multipliers are the period-2 ones squared (the
    // period-2 monodromy integrated over two periods, the period-4 one over four).
    let start = &four.branch.points[0];
    assert!((start.lambda - pd2.point.lambda).abs() < 1e-12);
    let err = squares_apart(&pd2.point, start);
    assert!(
        err < 1e-9,
        "mu^2 {err}: {:?} {:?}",
        pd2.point.multipliers,
        start.multipliers
    );
    // The JSON says period 4, switched from the period-2 branch.
    let json: serde_json::Value = serde_json::from_str(&r.to_json()).unwrap();
    let i4 = r
        .switched
        .iter()
        .position(|w| std::ptr::eq(w, four))
        .unwrap()
        + 1;
    assert_eq!(json["branches"][i4]["period"], 4);
    assert_eq!(json["branches"][i4]["from"]["branch"], i2 + 1);
    // The brute-force down sweep from the period-2 range through the second doubling:
    // period-2 at 1.95, period-4 at 1.90, 1.85 and 1.80 (the period-4 branch has no
    // further period doubling above 1.7: its largest multiplier stays inside the circle),
    // each period-4 step a stable orbit of the period-4 branch with the same RMS DTE to
    // 1e-4 (relative), whose halves (the state two mesh periods on) differ: no period-2
    // orbit.
    let steps = sweep_down(&model, 1.95, 1.8, 4);
    use crate::post::Motion;
    assert_eq!(
        steps[0].meshes[0].motion,
        Motion::Period(2),
        "{}",
        steps[0].value
    );
    let family = family_of(&model, &spec).unwrap();
    for s in &steps[1..] {
        let got = s.meshes[0].rms_dte_m;
        assert_eq!(s.meshes[0].motion, Motion::Period(4), "{}", s.value);
        let (rms, apart) = nearest_stable(&family, 4, &four.branch.points, s.value, got)
            .unwrap_or_else(|| panic!("no stable period-4 orbit at {}: {text}", s.value));
        assert!(
            (rms - got).abs() < 1e-4 * got,
            "{}: sweep {got}, branch {rms}",
            s.value
        );
        assert!(apart > 1e-3, "{}: halves {apart}", s.value);
    }
}
