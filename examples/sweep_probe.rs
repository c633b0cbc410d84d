//! The sweep's own path (`simulate::dynamic_model` + `simulate::simulate`, as
//! `gear::sweep` calls them) on paper 000's split-torque model, one speed in `STRIDE` of
//! the model's 400, with continuation from the previous end state (as the sweep) or from
//! the static equilibrium: time per Newmark step, subdivided steps, and the state entries
//! that are subnormal or below 1e-200 (which is how the subnormal slowdown of
//! `docs/performance.md` was found).
//!
//! `cargo run --release --example sweep_probe -- [STRIDE] [static] [down]`
//! (defaults: 10, continuation, up).
use gear::simulate::{self, Integrator, SimulateOptions};

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let stride: usize = args
        .first()
        .and_then(|s| s.parse().ok())
        .unwrap_or(10)
        .max(1);
    let continuation = !args.iter().any(|a| a == "static");
    let down = args.iter().any(|a| a == "down");
    let path = std::path::Path::new("models/split_torque_face_gear.gear");
    let b = gear::pipeline::build_path(path, &gear::Options { overrides: vec![] }, None)
        .expect("the shipped model reads");
    let sys = b.system.expect("the shipped model assembles");
    // The model's `speed_sweep` block: 100-15000 rpm in 400 values, 500 cycles of which
    // 100 are kept, 100 points per cycle, Newmark.
    let opts = SimulateOptions {
        integrator: Integrator::Newmark,
        cycles: 500,
        points_per_cycle: 100,
        keep_cycles: 100,
        from_rest: false,
        tolerance: 1e-6,
    };
    let n = 400;
    let mut ks: Vec<usize> = (0..n).step_by(stride).collect();
    if down {
        ks.reverse();
    }
    let mut state: Option<(Vec<f64>, Vec<f64>)> = None;
    let mut total = (0.0, 0u64);
    for k in ks {
        let rpm = 100.0 + (15000.0 - 100.0) * k as f64 / (n - 1) as f64;
        let t0 = std::time::Instant::now();
        let dm = simulate::dynamic_model(&sys, rpm * std::f64::consts::TAU / 60.0)
            .expect("dynamic model");
        let t1 = std::time::Instant::now();
        let start = state
            .as_ref()
            .filter(|_| continuation)
            .map(|(q, v)| (q.as_slice(), v.as_slice()));
        let r = simulate::simulate(&dm, start, &opts).expect("simulate");
        let e = t1.elapsed().as_secs_f64();
        total = (total.0 + e, total.1 + r.steps);
        state = r.end_state.clone();
        let (sub, tiny) = state.as_ref().map_or((0, 0), |(q, v)| {
            let all = || q.iter().chain(v);
            (
                all().filter(|x| x.is_subnormal()).count(),
                all().filter(|x| x.abs() < 1e-200 && **x != 0.0).count(),
            )
        });
        println!(
            "{rpm:8.1} rpm: model {:5.1} ms, run {:.3} s = {:.2} us/step, subdivided {:3}, \
             state entries subnormal {sub}, below 1e-200 {tiny}",
            (t1 - t0).as_secs_f64() * 1e3,
            e,
            e / r.steps as f64 * 1e6,
            r.subdivided_steps,
        );
    }
    println!("mean {:.2} us/step", total.0 / total.1 as f64 * 1e6);
}
