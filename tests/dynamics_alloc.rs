//! No allocation inside the step loops of the integrators (issue 4), checked with a
//! counting global allocator. One test function, so no other test allocates meanwhile.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use gear::dynamics::synthetic::{chain, chain_reduced, face_gear_8dof};
use gear::dynamics::{
    DormandPrince, LinearSolver, Newmark, NewmarkParams, Rk4, Rk45Options, Rk4Options, Sampling,
    State,
};

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.load(Ordering::Relaxed)
}

#[test]
fn step_loops_do_not_allocate() {
    // Newmark, banded and dense, 198 DOF with 10 meshes: steps and a sampled run.
    let sys = chain(33, 10);
    for solver in [LinearSolver::Banded, LinearSolver::Dense] {
        let params = NewmarkParams {
            linear_solver: solver,
            ..NewmarkParams::default()
        };
        let mut nm = Newmark::new(&sys, 1e-5, params).unwrap();
        let mut s = State::rest(sys.ndof());
        nm.start(&s).unwrap();
        let before = allocations();
        for _ in 0..500 {
            nm.step(&mut s).unwrap();
        }
        assert_eq!(allocations() - before, 0, "Newmark {solver:?} step");
        let mut samples: Vec<f64> = Vec::with_capacity(2000); // 1516 samples
        let sampling = Sampling::Uniform {
            start: s.t,
            interval: 3.3e-6,
        };
        let t_end = s.t + 500.0 * 1e-5;
        let before = allocations();
        let stats = nm
            .run(
                &mut s,
                t_end,
                &sampling,
                &mut |_: f64, q: &[f64], _: &[f64]| samples.push(q[0]),
            )
            .unwrap();
        assert_eq!(allocations() - before, 0, "Newmark {solver:?} run");
        assert_eq!(stats.samples, 1516);
    }

    // Newmark's block path (`LinearSolver::Blocks`, which Auto picks for a linear part of
    // independent shafts): six 30-DOF chains coupled by ten meshes.
    let shafts = gear::dynamics::synthetic::shafts(6, 5, 10);
    let mut nm = Newmark::new(&shafts, 1e-5, NewmarkParams::default()).unwrap();
    assert!(nm.is_blocks());
    let mut s = State::rest(shafts.ndof());
    nm.start(&s).unwrap();
    let before = allocations();
    for _ in 0..500 {
        nm.step(&mut s).unwrap();
    }
    assert_eq!(allocations() - before, 0, "Newmark block step");
    let t_end = s.t + 500.0 * 1e-5;
    let mut samples: Vec<f64> = Vec::with_capacity(600);
    let before = allocations();
    nm.run(
        &mut s,
        t_end,
        &Sampling::EveryStep,
        &mut |_: f64, q: &[f64], _: &[f64]| samples.push(q[0]),
    )
    .unwrap();
    assert_eq!(allocations() - before, 0, "Newmark block run");

    // Newmark and RK4 on the same chain reduced by Craig-Bampton (`reduction =
    // craig_bampton(modes = 20)`): the reduced system is dense within each part.
    let reduced = chain_reduced(33, 10, 20).expect("the chain reduces");
    assert!(reduced.ndof() < sys.ndof(), "{}", reduced.ndof());
    let mut nm = Newmark::new(&reduced, 1e-5, NewmarkParams::default()).unwrap();
    let mut s = State::rest(reduced.ndof());
    nm.start(&s).unwrap();
    let before = allocations();
    for _ in 0..500 {
        nm.step(&mut s).unwrap();
    }
    assert_eq!(allocations() - before, 0, "Newmark step, reduced");
    let mut rk = Rk4::new(&reduced, 1e-6, Rk4Options::default()).unwrap();
    let mut s = State::rest(reduced.ndof());
    let before = allocations();
    for _ in 0..500 {
        rk.step(&mut s).unwrap();
    }
    assert_eq!(allocations() - before, 0, "RK4 step, reduced");

    // RK4 and RK45 on the 8-DOF face-gear model with friction and clearances (RK4's fused
    // small-system step with its phase rotors, `rk/fast.rs`).
    let sys = face_gear_8dof(true);
    let mut rk = Rk4::new(&sys, 1e-5, Rk4Options::default()).unwrap();
    assert!(rk.is_fused(), "8 DOF take the fused step");
    // The six clearances take the laws resolved at set-up, the mesh (friction) its own.
    assert_eq!(rk.resolved_laws(), 6, "resolved clearance laws");
    assert!(
        !rk.is_flat(),
        "the mesh with friction keeps the fused run loop"
    );
    let mut s = State::rest(8);
    let mut samples: Vec<f64> = Vec::with_capacity(20_000);
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 1e-5 / 3.0,
    };
    let before = allocations();
    rk.run(
        &mut s,
        0.05,
        &sampling,
        &mut |_: f64, q: &[f64], _: &[f64]| {
            if samples.len() < samples.capacity() {
                samples.push(q[0])
            }
        },
    )
    .unwrap();
    for _ in 0..1000 {
        rk.step(&mut s).unwrap();
    }
    assert_eq!(allocations() - before, 0, "RK4");

    let mut dp = DormandPrince::new(&sys, Rk45Options::default()).unwrap();
    let mut s = State::rest(8);
    samples.clear();
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 1e-5,
    };
    let before = allocations();
    let stats = dp
        .run(
            &mut s,
            0.02,
            &sampling,
            &mut |_: f64, q: &[f64], _: &[f64]| {
                if samples.len() < samples.capacity() {
                    samples.push(q[0])
                }
            },
        )
        .unwrap();
    assert_eq!(allocations() - before, 0, "RK45");
    assert!(stats.steps > 100, "{stats:?}");

    tilt_law_step_loops_do_not_allocate();
    sdof_fused_run_does_not_allocate();
}

/// Paper 004's single-DOF oscillator (the fused 1-DOF step with a rotated harmonic
/// stiffness): a sampled run as a sweep step makes it.
fn sdof_fused_run_does_not_allocate() {
    use gear::dynamics::{SdofBacklash, Stiffness, TransmissionError};
    let sdof = SdofBacklash {
        zeta: 0.05,
        load: 0.1,
        frequency_ratio: 0.9,
        stiffness: Stiffness::Harmonic {
            mean: 1.0,
            amplitudes: vec![0.2],
            phases: vec![],
        },
        error: TransmissionError::None,
        inside_ratio: 0.0,
    };
    let sys = sdof.system().unwrap();
    let h = std::f64::consts::TAU / 0.9 / 200.0;
    let mut rk = Rk4::new(&sys, h, Rk4Options::default()).unwrap();
    assert!(rk.is_fused(), "1 DOF takes the fused step");
    assert_eq!(rk.resolved_laws(), 1, "the mesh law resolved at set-up");
    assert!(rk.is_flat(), "1 DOF runs on the flat kernel (rk/flat.rs)");
    let (q, v) = sdof.static_state();
    let mut s = State::new(0.0, q, v);
    let mut samples: Vec<f64> = Vec::with_capacity(10_001);
    let sampling = Sampling::Uniform {
        start: 0.0,
        interval: 2.0 * h,
    };
    let before = allocations();
    rk.run(
        &mut s,
        20_000.0 * h,
        &sampling,
        &mut |_: f64, q: &[f64], _: &[f64]| samples.push(q[0]),
    )
    .unwrap();
    for _ in 0..1000 {
        rk.step(&mut s).unwrap();
    }
    assert_eq!(
        allocations() - before,
        0,
        "RK4, flat 1-DOF run and fused steps"
    );
    assert_eq!(samples.len(), 10_001);
}

/// Paper 003's 2x2 line-and-tilt law (a `helical_analytic` mesh) takes its own paths in
/// Newmark's Newton system and in the RK right-hand side: they must not allocate either.
/// Called from the one `#[test]` of this file (the allocation counter is global, so tests
/// in parallel threads would count each other's allocations).
fn tilt_law_step_loops_do_not_allocate() {
    use gear::dynamics::{
        Coupling, Mesh, MeshLaw, PeriodicTable, SecondOrderSystem, Stiffness, TiltStiffness,
    };
    use nalgebra::{DMatrix, DVector};
    let mut sys = SecondOrderSystem::new(
        DMatrix::identity(2, 2),
        DMatrix::from_diagonal(&DVector::from_row_slice(&[0.6, 0.5])),
        DMatrix::zeros(2, 2),
    )
    .unwrap();
    let table = |v: &[f64]| Stiffness::Table(PeriodicTable::uniform(v).unwrap());
    let law = MeshLaw::new(2.0, table(&[3.0, 3.5, 2.5, 3.2]))
        .with_tilt(TiltStiffness {
            cross: table(&[1.0, -0.5, 0.8, 1.2]),
            tilt: table(&[2.0, 1.5, 2.2, 1.8]),
            back_scale: 1.0,
        })
        .with_backlash(0.2, 0.0);
    sys.add_mesh(Mesh::new("m", Coupling::unit(0, 1.0), law).with_tilt(Coupling::unit(1, 1.0)))
        .unwrap();
    sys.load.add_harmonic(Coupling::unit(0, 1.0), 1.5, 1.3, 0.0);

    let mut nm = Newmark::new(&sys, 0.01, NewmarkParams::default()).unwrap();
    let mut s = State::rest(2);
    nm.start(&s).unwrap();
    let before = allocations();
    for _ in 0..2000 {
        nm.step(&mut s).unwrap();
    }
    assert_eq!(allocations() - before, 0, "Newmark with a tilt part");

    let mut rk = Rk4::new(&sys, 0.01, Rk4Options::default()).unwrap();
    let mut s = State::rest(2);
    let before = allocations();
    for _ in 0..2000 {
        rk.step(&mut s).unwrap();
    }
    assert_eq!(allocations() - before, 0, "RK4 with a tilt part");
}
