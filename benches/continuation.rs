//! Cost of a continuation branch (issue 13's target: the period-1 branch of paper 004's
//! single-DOF backlash oscillator over the frequency ratio 0.5-1.3, through both folds,
//! in under 1 s): `tests/sweep_models/sdof_backlash.gear` with a `type = continue` block,
//! run as `gear run` runs it (shooting with RK4 at 100 steps per period, the monodromy
//! from the tangent steps, pseudo-arclength steps, bifurcations located by bisection).
//! Run with `cargo bench --bench continuation`.

use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use gear::pipeline::Compiled;

const MODEL: &str = include_str!("../tests/sweep_models/sdof_backlash.gear");

const BLOCK: &str = "
analysis branch {
  type = continue
  param = Omega
  from = 0.5
  to = 1.3
  max_points = 400
}
";

fn sdof_branch(c: &mut Criterion) {
    let model = Compiled::from_source(
        "sdof_backlash.gear",
        &format!("{MODEL}{BLOCK}"),
        &Default::default(),
    )
    .unwrap_or_else(|f| panic!("{:?}", f.diagnostics));
    let analyses: Vec<_> = gear::lower::analysis::analyses(&model.model)
        .into_iter()
        .filter(|a| a.analysis.kind() == "continue")
        .collect();
    // The branch must be the one the target names: both folds, the range's end reached.
    let run = || {
        gear::run::run_analyses(
            &model,
            &analyses,
            None,
            &gear::results::NoProgress,
            &mut |_| {},
        )
        .expect("the branch")
    };
    let first = run();
    let json = &first[0].result.as_ref().expect("the block's result").json;
    let doc: serde_json::Value = serde_json::from_str(json).expect("JSON");
    let folds = doc["branches"][0]["bifurcations"]
        .as_array()
        .map_or(0, |b| b.iter().filter(|x| x["kind"] == "fold").count());
    assert_eq!(folds, 2, "{json}");
    let mut group = c.benchmark_group("continuation");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(20));
    group.bench_function("sdof_backlash_branch_0.5-1.3", |b| b.iter(run));
    group.finish();
}

criterion_group!(benches, sdof_branch);
criterion_main!(benches);
