//! The Newmark integrator alone on the split-torque model at several speeds: time per step
//! without sampling, Newton iterations per step and subdivided steps (the figures of
//! `docs/performance.md`, "Paper 000's full sweep"). `cargo run --release --example newton_probe`.

use gear::dynamics::{Newmark, NewmarkParams, Sampling, State};
fn main() {
    let path = std::path::Path::new("models/split_torque_face_gear.gear");
    let b =
        gear::pipeline::build_path(path, &gear::Options { overrides: vec![] }, None).expect("io");
    let sys = b.system.expect("system");
    for rpm in [500.0, 4000.0, 5500.0, 9500.0, 14000.0] {
        let w = rpm * std::f64::consts::TAU / 60.0;
        let dm = gear::simulate::dynamic_model(&sys, w).expect("dm");
        let wm = dm.meshes[0].mesh_frequency;
        let h = std::f64::consts::TAU / wm / 100.0;
        let mut nm = Newmark::new(&dm.system, h, NewmarkParams::default()).expect("nm");
        let n = dm.system.ndof();
        let q = dm.static_state.clone().unwrap_or(vec![0.0; n]);
        let mut s = State::new(
            0.0,
            nalgebra::DVector::from_vec(q),
            nalgebra::DVector::zeros(n),
        );
        let t = std::time::Instant::now();
        let st = nm
            .run(
                &mut s,
                h * 30000.0,
                &Sampling::None,
                &mut |_: f64, _: &[f64], _: &[f64]| {},
            )
            .expect("run");
        let e = t.elapsed().as_secs_f64();
        println!(
            "{rpm} rpm: {:.2} us/step, newton/step {:.3}, subdivided {}",
            e / 30000.0 * 1e6,
            st.newton_iterations as f64 / st.steps as f64,
            st.subdivided_steps
        );
    }
}
