//! End-to-end validation of the time response (issue 4) through the whole pipeline:
//! model file -> lowering -> assembly -> `simulate::dynamic_model` -> integrator ->
//! per-mesh statistics. Expected numbers are closed forms (cited at each test) or the
//! behaviour paper 004 reports for the Kahraman-Blankenship benchmark.

use gear::simulate::{dynamic_model, simulate, DynamicModel, Integrator, SimulateOptions};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn build(path: &Path) -> gear::assemble::System {
    let b = gear::pipeline::build_path(path, &gear::Options::default(), None).unwrap();
    assert!(!b.has_errors(), "{:?}", b.diagnostics);
    b.system.unwrap()
}

fn at_rpm(sys: &gear::assemble::System, rpm: f64) -> DynamicModel {
    dynamic_model(sys, rpm * 2.0 * PI / 60.0)
        .unwrap_or_else(|d| panic!("{:?}", d.iter().map(|x| &x.message).collect::<Vec<_>>()))
}

/// The Kahraman-Blankenship model with some lines replaced, in a temporary file.
fn variant(name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(root().join("models/kahraman_spur.gear")).unwrap();
    let dir = std::env::temp_dir().join(format!("gear_simulate_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.gear"));
    std::fs::write(&p, edit(&text)).unwrap();
    p
}

fn replace_line(text: &str, starts: &str, with: &str) -> String {
    text.lines()
        .map(|l| {
            if l.trim_start().starts_with(starts) {
                with.to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

fn linear_pair(error: &str) -> PathBuf {
    variant("linear", |t| {
        let t = replace_line(t, "stiffness = fourier", "  stiffness = 3.2075e8 N/m");
        let t = replace_line(&t, "backlash = backlash_total", &format!("  {error}"));
        t
    })
}

/// Scalar data of a torsional pair (no linear stiffness besides the mesh, diagonal
/// mass): equivalent mass `1 / sum_i h_i^2 / m_i` on the line of action, mesh
/// stiffness, mesh damping.
fn sdof(dm: &DynamicModel) -> (f64, f64, f64) {
    let s = &dm.system;
    let n = s.ndof();
    assert!(n <= 2 && s.stiffness.iter().all(|k| *k == 0.0));
    let mut flex = 0.0;
    for i in 0..n {
        let mut e = vec![0.0; n];
        e[i] = 1.0;
        let h = s.meshes[0].coupling.dot(&e);
        flex += h * h / s.mass[(i, i)];
    }
    let me = 1.0 / flex;
    let k = s.meshes[0].law.stiffness.mean();
    (me, k, s.meshes[0].law.damping)
}

/// Linear pair, constant stiffness, harmonic transmission error `e = A sin(w t)` at the
/// mesh frequency: with `x = H q`, `m x'' + c (x - e)' + k (x - e) = F`, the DTE
/// `delta = x - e` obeys `m delta'' + c delta' + k delta = F + m w^2 e`, whose steady
/// state is `F/k` plus a harmonic of amplitude
/// `X = m w^2 A / sqrt((k - m w^2)^2 + (c w)^2)` (the textbook base-excited oscillator,
/// e.g. Rao, Mechanical Vibrations, sec. 3.6): RMS `X / sqrt 2`, peak-to-peak `2 X`.
#[test]
fn linear_pair_harmonic_error_matches_closed_form() {
    let amp = 10e-6;
    let path = linear_pair("error = harmonic(amplitude = 10 um)");
    let sys = build(&path);
    for rpm in [1500.0, 3000.0, 4500.0] {
        let dm = at_rpm(&sys, rpm);
        let (m, k, c) = sdof(&dm);
        let w = dm.meshes[0].mesh_frequency;
        let x = m * w * w * amp / ((k - m * w * w).powi(2) + (c * w).powi(2)).sqrt();
        for integrator in [Integrator::Newmark, Integrator::Rk4, Integrator::Rk45] {
            let opts = SimulateOptions {
                integrator,
                cycles: 600,
                keep_cycles: 50,
                points_per_cycle: 100,
                tolerance: 1e-9,
                ..SimulateOptions::default()
            };
            let r = simulate(&dm, None, &opts).unwrap();
            let me = &r.meshes[0];
            let rel = (me.rms_dte_m - x / 2f64.sqrt()).abs() / (x / 2f64.sqrt());
            let rel_p2p = (me.p2p_dte_m - 2.0 * x).abs() / (2.0 * x);
            // Newmark average acceleration at 100 points per cycle: frequency error
            // (w h)^2/12 = 3.3e-4, amplified near resonance (3000 rpm is close to the
            // linear natural frequency: X/A = 1.7), hence 5e-3 for Newmark.
            let tol = if integrator == Integrator::Newmark {
                5e-3
            } else {
                2e-3
            };
            assert!(
                rel < tol && rel_p2p < 1.5 * tol,
                "{rpm} rpm {integrator:?}: rms {} vs {} (rel {rel:e}), p2p rel {rel_p2p:e}",
                me.rms_dte_m,
                x / 2f64.sqrt()
            );
            // No backlash: never open (a negative DTE counts as back-side contact,
            // same stiffness, so the law stays linear).
            assert_eq!(me.contact.open, 0.0);
        }
    }
}

/// From the static equilibrium, a constant-stiffness model without error has no
/// transient at all: the DTE stays at `F/k` over the whole run (keep = all cycles).
#[test]
fn static_equilibrium_start_has_no_transient() {
    let path = linear_pair("// no error");
    let sys = build(&path);
    let dm = at_rpm(&sys, 3000.0);
    let (_, k, _) = sdof(&dm);
    let opts = SimulateOptions {
        cycles: 50,
        keep_cycles: 50,
        ..SimulateOptions::default()
    };
    let r = simulate(&dm, None, &opts).unwrap();
    let me = &r.meshes[0];
    let f = dm.meshes[0].static_force_n.unwrap();
    assert!((me.mean_dte_m - f / k).abs() < 1e-9 * (f / k));
    assert!(me.p2p_dte_m < 1e-9 * me.mean_dte_m, "p2p {}", me.p2p_dte_m);
    // From rest, the same model rings (a check that the test can see a transient).
    let rest = simulate(
        &dm,
        None,
        &SimulateOptions {
            from_rest: true,
            ..opts
        },
    )
    .unwrap();
    assert!(rest.meshes[0].p2p_dte_m > 0.5 * me.mean_dte_m);
}

/// Newmark with a fine step and RK45 at a tight tolerance agree on the backlash model
/// (Kahraman-Blankenship with Fourier stiffness and backlash), through the pipeline.
#[test]
fn newmark_and_rk45_agree_on_the_backlash_model() {
    let sys = build(&root().join("models/kahraman_spur.gear"));
    for rpm in [2000.0, 3600.0] {
        let dm = at_rpm(&sys, rpm);
        let run = |integrator, ppc| {
            simulate(
                &dm,
                None,
                &SimulateOptions {
                    integrator,
                    cycles: 300,
                    keep_cycles: 20,
                    points_per_cycle: ppc,
                    tolerance: 1e-10,
                    ..SimulateOptions::default()
                },
            )
            .unwrap()
        };
        let a = run(Integrator::Newmark, 800);
        let b = run(Integrator::Rk45, 100);
        let (ra, rb) = (a.meshes[0].rms_dte_m, b.meshes[0].rms_dte_m);
        assert!(
            (ra - rb).abs() < 2e-3 * rb,
            "{rpm} rpm: newmark {ra:e} rk45 {rb:e}"
        );
        let (oa, ob) = (a.meshes[0].contact.open, b.meshes[0].contact.open);
        assert!((oa - ob).abs() < 0.01, "{rpm} rpm: open {oa} vs {ob}");
    }
}

struct Sweep {
    rpm: Vec<f64>,
    up: Vec<f64>,
    down: Vec<f64>,
    open_up: Vec<f64>,
    open_down: Vec<f64>,
}

/// RMS DTE against speed, 500-4000 rpm, up then down, each speed started from the
/// previous speed's end state (continuation, as paper 004, sec. 4). RK4 as the paper.
fn kahraman_sweep(points: usize) -> Sweep {
    let sys = build(&root().join("models/kahraman_spur.gear"));
    let rpm: Vec<f64> = (0..points)
        .map(|i| 500.0 + 3500.0 * i as f64 / (points - 1) as f64)
        .collect();
    let opts = SimulateOptions {
        integrator: Integrator::Rk4,
        cycles: 200,
        keep_cycles: 10,
        points_per_cycle: 100,
        ..SimulateOptions::default()
    };
    let run = |order: Vec<f64>| {
        let mut prev: Option<(Vec<f64>, Vec<f64>)> = None;
        let mut out = Vec::new();
        for s in order {
            let dm = at_rpm(&sys, s);
            let start = prev.as_ref().map(|(q, v)| (q.as_slice(), v.as_slice()));
            let r = simulate(&dm, start, &opts).unwrap();
            out.push((r.meshes[0].rms_dte_m, r.meshes[0].contact.open));
            prev = r.end_state.clone();
        }
        out
    };
    let up = run(rpm.clone());
    let mut down = run(rpm.iter().rev().copied().collect());
    down.reverse();
    Sweep {
        rpm,
        up: up.iter().map(|x| x.0).collect(),
        down: down.iter().map(|x| x.0).collect(),
        open_up: up.iter().map(|x| x.1).collect(),
        open_down: down.iter().map(|x| x.1).collect(),
    }
}

/// The figure of docs/validation.md: the same sweep as the command line runs it (`gear
/// sweep`, RK4, continuation up and down), its RMS figure and the test's table copied
/// into docs/figures.
fn write_kahraman_figure(table: &str) {
    let out = std::env::temp_dir().join(format!("gear_kahraman_figure_{}", std::process::id()));
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(["sweep", "models/kahraman_spur.gear", "--param", "speed"])
        .args(["--from", "500rpm", "--to", "4000rpm", "--steps", "21"])
        .args([
            "--direction",
            "both",
            "--integrator",
            "rk4",
            "--cycles",
            "200",
        ])
        .args(["--discard", "190", "--points-per-cycle", "100", "--out"])
        .arg(&out)
        .current_dir(root())
        .status()
        .unwrap();
    assert!(status.success(), "gear sweep: {status}");
    let dir = root().join("docs/figures");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(out.join("rms.svg"), dir.join("kahraman_rms_sweep.svg")).unwrap();
    std::fs::write(dir.join("kahraman_rms_sweep.txt"), table).unwrap();
}

/// Paper 004 (Samani, Molaie, Pellicano 2019, Fig. 7 and sec. 4) reproduces the
/// Kahraman-Blankenship result: the RMS DTE has its primary resonance with contact
/// loss and a softening jump, the up and down sweeps following different branches over
/// a band of speeds below the linear resonance (hysteresis). Checked here, in the
/// primary region (>= 2000 rpm): the down sweep's peak is inside the region and several
/// times the level at 4000 rpm, with contact loss; somewhere the down sweep (on the
/// large-amplitude branch) exceeds the up sweep by more than 50 % (softening: the
/// resonant branch leans to lower speeds), and all such speeds lie below the speed
/// where the up sweep jumps; above the peak the two sweeps agree to 1 %.
#[test]
fn kahraman_blankenship_primary_resonance_and_softening_jump() {
    let s = kahraman_sweep(21);
    let mut table = String::from("rpm up_um down_um open_up open_down\n");
    for i in 0..s.rpm.len() {
        table.push_str(&format!(
            "{:.0} {:.3} {:.3} {:.3} {:.3}\n",
            s.rpm[i],
            s.up[i] * 1e6,
            s.down[i] * 1e6,
            s.open_up[i],
            s.open_down[i]
        ));
    }
    eprintln!("{table}");
    if std::env::var_os("GEAR_WRITE_FIGURES").is_some() {
        write_kahraman_figure(&table);
    }
    let n = s.rpm.len();
    let lo = (0..n).find(|&i| s.rpm[i] >= 2000.0).unwrap();
    let peak = (lo..n)
        .max_by(|&a, &b| s.down[a].total_cmp(&s.down[b]))
        .unwrap();
    assert!(peak > lo && peak < n - 1, "peak at the edge: {table}");
    assert!(s.down[peak] > 3.0 * s.down[n - 1], "{table}");
    assert!(
        s.open_down[peak] > 0.2,
        "no contact loss at the peak: {table}"
    );
    let band: Vec<usize> = (lo..n).filter(|&i| s.down[i] > 1.5 * s.up[i]).collect();
    assert!(!band.is_empty(), "no hysteresis: {table}");
    // The up sweep jumps onto the resonant branch above the band.
    let jump_up = (lo + 1..n)
        .find(|&i| s.up[i] > 2.0 * s.up[i - 1])
        .expect("no upward jump");
    assert!(band.iter().all(|&i| i < jump_up), "{table}");
    for i in jump_up..n {
        assert!(
            (s.up[i] - s.down[i]).abs() < 0.01 * s.up[i],
            "{} rpm: sweeps disagree above the jump: {table}",
            s.rpm[i]
        );
    }
}

/// `gear simulate --json` has the shape issue 4 fixes.
#[test]
fn cli_json_shape() {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
        .args([
            "simulate",
            root().join("models/kahraman_spur.gear").to_str().unwrap(),
            "--speed",
            "3000rpm",
            "--cycles",
            "40",
            "--keep",
            "10",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!((v["speed_rpm"].as_f64().unwrap() - 3000.0).abs() < 1e-6);
    assert_eq!(v["integrator"], "newmark");
    let meshes = v["meshes"].as_array().unwrap();
    assert_eq!(meshes.len(), 1);
    let m = &meshes[0];
    assert_eq!(m["name"], "spur_mesh");
    for k in ["rms_dte_m", "p2p_dte_m", "dynamic_factor"] {
        assert!(m[k].as_f64().unwrap() > 0.0, "{k}: {m}");
    }
    let c = &m["contact"];
    let total: f64 = ["drive", "open", "back"]
        .iter()
        .map(|k| c[*k].as_f64().unwrap())
        .sum();
    assert!((total - 1.0).abs() < 1e-12, "{c}");
}

/// Paper 000's run on the split-torque model (fixed-step Newmark, 100 points per mesh
/// cycle) converges, reporting any subdivided steps, and agrees with a 4x finer grid.
#[test]
fn split_torque_newmark_at_100_points_per_cycle() {
    let path = root().join("models/split_torque_face_gear.gear");
    let sys = build(&path);
    let dm = dynamic_model(&sys, sys.speed).unwrap();
    let run = |ppc| {
        simulate(
            &dm,
            None,
            &SimulateOptions {
                cycles: 60,
                keep_cycles: 20,
                points_per_cycle: ppc,
                ..SimulateOptions::default()
            },
        )
        .unwrap()
    };
    let a = run(100);
    assert!(a.subdivided_steps * 100 < a.steps, "{}", a.subdivided_steps);
    let b = run(400);
    for (x, y) in a.meshes.iter().zip(&b.meshes) {
        assert!(
            (x.rms_dte_m - y.rms_dte_m).abs() < 0.05 * y.rms_dte_m,
            "{}: {} vs {}",
            x.name,
            x.rms_dte_m,
            y.rms_dte_m
        );
    }
}

/// Median time per Newmark step on the split-torque model (release build):
/// `cargo test --release --test simulate -- --ignored --nocapture split_torque_step_time`.
#[test]
#[ignore]
fn split_torque_step_time() {
    use gear::dynamics::{Newmark, NewmarkParams, State};
    let path = root().join("models/split_torque_face_gear.gear");
    let sys = build(&path);
    let dm = dynamic_model(&sys, sys.speed).unwrap();
    let period = 2.0 * PI / dm.meshes[0].mesh_frequency;
    let h = period / 100.0;
    let mut nm = Newmark::new(&dm.system, h, NewmarkParams::default()).unwrap();
    eprintln!(
        "ndof {} banded {} reordered {} band {:?}",
        dm.system.ndof(),
        nm.is_banded(),
        nm.is_reordered(),
        nm.band()
    );
    let n = dm.system.ndof();
    {
        let sy = &dm.system;
        let pat = sy.stiffness.abs() + sy.mass.abs() + sy.velocity.abs();
        let deg: Vec<usize> = (0..n)
            .map(|i| (0..n).filter(|&j| j != i && pat[(i, j)] != 0.0).count())
            .collect();
        let mut comp = vec![usize::MAX; n];
        let mut nc = 0;
        for s0 in 0..n {
            if comp[s0] != usize::MAX {
                continue;
            }
            let mut st = vec![s0];
            comp[s0] = nc;
            while let Some(v) = st.pop() {
                for w in 0..n {
                    if pat[(v, w)] != 0.0 && comp[w] == usize::MAX {
                        comp[w] = nc;
                        st.push(w);
                    }
                }
            }
            nc += 1;
        }
        let sizes: Vec<usize> = (0..nc)
            .map(|c| comp.iter().filter(|&&x| x == c).count())
            .collect();
        eprintln!(
            "components {nc} sizes {sizes:?} max degree {:?}",
            deg.iter().max()
        );
    }
    let q0 = nalgebra::DVector::from_vec(dm.static_state.clone().unwrap());
    let mut s = State::new(0.0, q0, nalgebra::DVector::zeros(n));
    nm.start(&s).unwrap();
    let block = 500;
    let mut per_step = Vec::new();
    let t_all = std::time::Instant::now();
    for _ in 0..100 {
        let t = std::time::Instant::now();
        for _ in 0..block {
            nm.step(&mut s).unwrap();
        }
        per_step.push(t.elapsed().as_secs_f64() / block as f64);
    }
    let total = t_all.elapsed().as_secs_f64();
    per_step.sort_by(f64::total_cmp);
    eprintln!(
        "50000 steps (500 cycles x 100 points): {total:.3} s, median {:.2} us/step, min {:.2}, max {:.2}; subdivided {:?}",
        per_step[50] * 1e6,
        per_step[0] * 1e6,
        per_step[99] * 1e6,
        nm.subdivisions()
    );
}

// ---------------------------------------------------------------- clearances, friction,
// dimensionless output (issue 4 items 1 and 3 through `simulate`)

/// A shipped model with some text replaced, in a temporary file.
fn model_variant(file: &str, name: &str, edit: impl Fn(&str) -> String) -> PathBuf {
    let text = std::fs::read_to_string(root().join(file)).unwrap();
    let dir = std::env::temp_dir().join(format!("gear_simulate_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(format!("{name}.gear"));
    std::fs::write(&p, edit(&text)).unwrap();
    p
}

fn clearance_deflection(dm: &DynamicModel, name: &str, q: &[f64]) -> f64 {
    let c = dm
        .system
        .clearances
        .iter()
        .find(|c| c.name == name)
        .unwrap_or_else(|| panic!("no clearance {name}"));
    c.coupling.dot(q)
}

/// GTF star gearbox (paper 002 model): each spline carries a torque fixed by statics —
/// the input spline the input torque T = 20 kN*m, the output spline the fan torque
/// T z_r / z_s = 61.25 kN*m. With the clearance given as a length at the radius r, the
/// coordinate is r (rz_from - rz_to) with stiffness k_t / r^2, so the static start has
/// `|deflection| = T r / k_t + c / 2`: 20e3 * 0.045 / 2e7 + 20e-6 = 65e-6 m and
/// 61.25e3 * 0.08 / 5e7 + 25e-6 = 123e-6 m. While the splines stay engaged the law is
/// the linear spring plus a constant offset force, so the mesh DTE must be the one of
/// the same model without the clearances (linear splines in K) to round-off: a check
/// that the linear part was removed from K exactly as it was put back.
#[test]
fn spline_clearance_static_start_and_linear_equivalence() {
    let file = "models/gtf_star_gearbox.gear";
    let sys = build(&root().join(file));
    let dm = at_rpm(&sys, 9000.0);
    assert_eq!(dm.clearances.len(), 2);
    let q0 = dm.static_state.clone().unwrap();
    let d_in = clearance_deflection(&dm, "input_spline_joint", &q0);
    let d_out = clearance_deflection(&dm, "output_spline_joint", &q0);
    assert!((d_in.abs() - 65e-6).abs() < 1e-12, "{d_in}");
    assert!((d_out.abs() - 123e-6).abs() < 1e-12, "{d_out}");
    let lin_path = model_variant(file, "gtf_linear_splines", |t| {
        t.lines()
            .filter(|l| !l.trim_start().starts_with("clearance = "))
            .collect::<Vec<_>>()
            .join("\n")
    });
    let sys_l = build(&lin_path);
    let dm_l = at_rpm(&sys_l, 9000.0);
    assert!(dm_l.clearances.is_empty());
    let opts = SimulateOptions {
        integrator: Integrator::Rk4,
        cycles: 40,
        keep_cycles: 20,
        points_per_cycle: 64,
        ..SimulateOptions::default()
    };
    let r = simulate(&dm, None, &opts).unwrap();
    let rl = simulate(&dm_l, None, &opts).unwrap();
    for (a, b) in r.meshes.iter().zip(&rl.meshes) {
        let rel = (a.rms_dte_m - b.rms_dte_m).abs() / b.rms_dte_m;
        assert!(rel < 1e-7, "{}: {} vs {}", a.name, a.rms_dte_m, b.rms_dte_m);
        assert!((a.mean_dte_m - b.mean_dte_m).abs() < 1e-7 * b.mean_dte_m.abs());
    }
    // Engaged all the time, on the side the static load chose.
    assert_eq!(r.clearances.len(), 2);
    for c in &r.clearances {
        let side = if c.mean_deflection > 0.0 {
            c.contact.positive
        } else {
            c.contact.negative
        };
        assert_eq!((side, c.contact.open), (1.0, 0.0), "{}", c.name);
    }
}

/// Helical face gear (paper 001 model): each gear is held only by its bearing and the
/// mesh, and the mesh force is fixed by the torques, so every bearing force is fixed by
/// statics. With a dead zone of half-width b along each axis, each bearing deflection is
/// the linear one moved out by b on its own side: `d = d_lin + b sign(d_lin)`, b = 20 um,
/// and the static mesh force is unchanged.
#[test]
fn bearing_clearance_static_start_is_offset_by_the_clearance() {
    let file = "models/helical_face_gear.gear";
    let sys = build(&root().join(file));
    let dm = at_rpm(&sys, 9000.0);
    let lin_path = model_variant(file, "hfg_linear_bearings", |t| {
        t.lines()
            .filter(|l| {
                let l = l.trim_start();
                !(l.starts_with("clearance") || l.starts_with("axial_clearance"))
            })
            .collect::<Vec<_>>()
            .join("\n")
    });
    let sys_l = build(&lin_path);
    let dm_l = at_rpm(&sys_l, 9000.0);
    assert_eq!(dm.clearances.len(), 6);
    let (q, ql) = (
        dm.static_state.clone().unwrap(),
        dm_l.static_state.clone().unwrap(),
    );
    for c in &dm.system.clearances {
        let (d, dl) = (c.coupling.dot(&q), c.coupling.dot(&ql));
        assert!(
            dl.abs() > 20e-6 * 0.01,
            "{}: linear deflection {dl}",
            c.name
        );
        let want = dl + 20e-6 * dl.signum();
        assert!(
            (d - want).abs() < 1e-6 * want.abs(),
            "{}: {d} vs {want}",
            c.name
        );
    }
    let (f, fl) = (
        dm.meshes[0].static_force_n.unwrap(),
        dm_l.meshes[0].static_force_n.unwrap(),
    );
    assert!((f - fl).abs() < 1e-9 * fl, "{f} vs {fl}");
}

/// Friction on a placed spur pair (examples/spur_pair.gear, m 2 mm, z 20/40, alpha 20
/// deg, mu = 0.1): the generalized friction force is `eta mu F D`, and its moment on the
/// pinion is `eta mu F r_p sin alpha` (friction at the pitch point, paper 001 eq. 12),
/// r_p sin 20 = 6.840403 mm, with `eta = -1` before the pitch point (0.856767 of the mesh
/// cycle, by hand: see `simulate::nonlinear`'s spur test) and `+1` after (eq. 8). Checked
/// on the generalized force at the static state, with and without friction.
#[test]
fn spur_friction_torque_switches_at_the_pitch_point() {
    let path = model_variant("examples/spur_pair.gear", "spur_friction", |t| {
        t.replace(
            "  stiffness = 3e8 N/m\n",
            "  stiffness = 3e8 N/m\n  friction = 0.1\n",
        )
    });
    let sys = build(&path);
    let dm = at_rpm(&sys, 3000.0);
    let sys0 = build(&root().join("examples/spur_pair.gear"));
    let dm0 = at_rpm(&sys0, 3000.0);
    let q = dm.static_state.clone().unwrap();
    let v = vec![0.0; q.len()];
    let wm = dm.meshes[0].mesh_frequency;
    let pinion_rz = sys
        .graph
        .dofs
        .index(sys.graph.meshes[0].nodes[0], 5)
        .unwrap();
    // The switch itself: the friction torque before and after the pitch point has
    // opposite signs and the same size for the same normal force.
    let tq = |frac: f64| {
        let t = frac * 2.0 * PI / wm;
        let mut f = vec![0.0; q.len()];
        let mut f0 = vec![0.0; q.len()];
        dm.system.add_nonlinear_force(t, &q, &v, &mut f);
        dm0.system.add_nonlinear_force(t, &q, &v, &mut f0);
        (f[pinion_rz] - f0[pinion_rz]) / dm.system.element_eval(0, t, &q, &v).unwrap().force
    };
    let want = 0.1 * 0.006840402866513375;
    let recess = tq(0.95).signum();
    for (frac, eta) in [(0.3, -1.0), (0.85, -1.0), (0.86, 1.0), (0.95, 1.0)] {
        let per_newton = tq(frac);
        assert!(
            (per_newton.abs() - want).abs() < 1e-9 * want,
            "{frac}: {per_newton}"
        );
        // The sign of the moment depends on the sense of rotation; the switch does not.
        assert_eq!(per_newton.signum(), eta * recess, "{frac}");
    }
}

/// Dimensionless output (issue 4 item 3) on the Kahraman-Blankenship pair: the
/// dimensionless RMS and peak-to-peak DTE are the dimensional ones over the half
/// backlash b = 0.05 mm (the model's 0.1 mm total), and the time axis is t omega_n with
/// omega_n = sqrt(k_m / m_e) computed here from the assembled inertias and mesh vector
/// (`sdof`: m_e = 1 / sum h_i^2 / m_i) — independently of `MeshScales`.
#[test]
fn dimensionless_output_scales_by_backlash_and_natural_frequency() {
    let sys = build(&root().join("models/kahraman_spur.gear"));
    let dm = at_rpm(&sys, 3000.0);
    let (me, k, _) = sdof(&dm);
    let wn = (k / me).sqrt();
    let opts = SimulateOptions {
        integrator: Integrator::Rk4,
        cycles: 60,
        keep_cycles: 10,
        ..SimulateOptions::default()
    };
    let r = simulate(&dm, None, &opts).unwrap();
    let scales = gear::simulate::dimensionless_scales(&dm).unwrap();
    let mut d = r.clone();
    d.make_dimensionless(&scales);
    let b = 0.05e-3;
    let (m, md) = (&r.meshes[0], &d.meshes[0]);
    assert!((md.rms_dte.unwrap() - m.rms_dte_m / b).abs() < 1e-12 * md.rms_dte.unwrap());
    assert!((md.p2p_dte.unwrap() - m.p2p_dte_m / b).abs() < 1e-12 * md.p2p_dte.unwrap());
    assert_eq!(md.rms_dte_m, m.rms_dte_m); // DESIGN.md's keys keep their values
    let s = d.dimensionless.unwrap();
    assert!((s.omega_n - wn).abs() < 1e-9 * wn);
    assert!((s.frequency_ratio - dm.meshes[0].mesh_frequency / wn).abs() < 1e-9);
    for (t, tau) in r.time.iter().zip(&d.time).step_by(97) {
        assert!((tau - t * wn).abs() < 1e-9 * tau.abs().max(1.0));
    }
    for (x, l) in r.dte[0].iter().zip(&d.dte[0]).step_by(97) {
        assert!((l - x / b).abs() < 1e-12 * l.abs().max(1.0));
    }
    assert!(d
        .to_csv()
        .starts_with("tau,spur_mesh_dte,spur_mesh_force\n"));
    let json = serde_json::to_value(&d).unwrap();
    assert!(json["meshes"][0]["rms_dte"].is_number());
    assert!(json["meshes"][0]["rms_dte_m"].is_number());
    assert!(json["dimensionless"]["omega_n"].is_number());
}

/// The helical face gear's 8-DOF mass matrix is diagonal: m_e = 1 / sum_i h_i^2 / M_ii
/// over translations and rotations (not paper 001's eq. 15, which keeps only the
/// rotations and the pitch radii, so the model's `Omega` and this frequency ratio differ).
#[test]
fn dimensionless_scales_of_the_helical_face_gear() {
    let sys = build(&root().join("models/helical_face_gear.gear"));
    let dm = at_rpm(&sys, 9000.0);
    let s = &dm.system;
    let n = s.ndof();
    for i in 0..n {
        for j in 0..n {
            if i != j {
                assert_eq!(s.mass[(i, j)], 0.0);
            }
        }
    }
    let h = s.meshes[0].coupling.to_dense(n);
    let me = 1.0 / (0..n).map(|i| h[i] * h[i] / s.mass[(i, i)]).sum::<f64>();
    let wn = (6e8 / me).sqrt(); // K_m = 6e8 N/m, the model's mean mesh stiffness
    let scales = gear::simulate::dimensionless_scales(&dm).unwrap();
    assert!((scales.omega_n - wn).abs() < 1e-9 * wn);
    assert!((scales.half_backlash - 50e-6).abs() < 1e-15);
}

/// Multi-mesh models and meshes without backlash have no dimensionless form: E1004.
#[test]
fn dimensionless_form_is_refused_with_a_diagnostic() {
    let sys = build(&root().join("models/gtf_star_gearbox.gear"));
    let dm = at_rpm(&sys, 9000.0);
    let e = gear::simulate::dimensionless_scales(&dm).unwrap_err();
    assert_eq!(e.code.0, "E1004");
    assert!(e.message.contains("exactly one mesh"), "{}", e.message);
    let path = linear_pair("// no backlash");
    let sys = build(&path);
    let dm = at_rpm(&sys, 3000.0);
    let e = gear::simulate::dimensionless_scales(&dm).unwrap_err();
    assert_eq!(e.code.0, "E1004");
    assert!(e.message.contains("no backlash"), "{}", e.message);
}

/// `gear simulate --dimensionless --json --out DIR`: the dimensionless keys next to
/// DESIGN.md's, rms_dte = rms_dte_m / b (b = 0.05 mm), a `tau` CSV and the plots; and
/// exit code 1 with E1004 on the ten-mesh GTF model.
#[test]
fn cli_dimensionless() {
    let dir = std::env::temp_dir().join(format!("gear_cli_dimless_{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
        .args([
            "simulate",
            root().join("models/kahraman_spur.gear").to_str().unwrap(),
            "--speed",
            "3000rpm",
            "--integrator",
            "rk4",
            "--cycles",
            "40",
            "--keep",
            "10",
            "--dimensionless",
            "--json",
            "--out",
            dir.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let m = &v["meshes"][0];
    let (r, rm) = (
        m["rms_dte"].as_f64().unwrap(),
        m["rms_dte_m"].as_f64().unwrap(),
    );
    assert!((r - rm / 0.05e-3).abs() < 1e-9 * r, "{r} vs {rm}");
    assert!(m["p2p_dte"].as_f64().unwrap() > 0.0);
    assert!(v["dimensionless"]["frequency_ratio"].as_f64().unwrap() > 0.0);
    let csv = std::fs::read_to_string(dir.join("time_history.csv")).unwrap();
    assert!(csv.starts_with("tau,"));
    let svg = std::fs::read_to_string(dir.join("dte.svg")).unwrap();
    assert!(svg.contains("DTE / b"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
        .args([
            "simulate",
            root()
                .join("models/gtf_star_gearbox.gear")
                .to_str()
                .unwrap(),
            "--cycles",
            "2",
            "--keep",
            "1",
            "--dimensionless",
        ])
        .env("NO_COLOR", "1")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("E1004"));
}

/// Regression: the paper 001 model with friction (its sign jumps at every mesh-cycle
/// boundary, so exactly at the end of a run of whole cycles), e_r = 40 um, no torque
/// ripple, Omega = 0.27, RK45 at rtol 1e-8: 70 cycles used to loop for ever on the last
/// step (rejected near `t_end`, then snapped back to the same size). Found running the
/// paper 001 sweep (it hung at Omega = 0.27 in both directions); the run must finish at
/// `t_end` with a finite result.
#[test]
fn rk45_last_step_on_a_friction_switch_terminates() {
    let opts = gear::Options {
        overrides: vec![
            ("e_r".into(), "40um".into()),
            ("T_e1".into(), "0N*m".into()),
            ("T_e2".into(), "0N*m".into()),
            ("Omega".into(), "0.27".into()),
        ],
    };
    let b = gear::pipeline::build_path(&root().join("models/helical_face_gear.gear"), &opts, None)
        .unwrap();
    assert!(!b.has_errors(), "{:?}", b.diagnostics);
    let sys = b.system.unwrap();
    let dm = dynamic_model(&sys, sys.speed).unwrap();
    let o = SimulateOptions {
        integrator: Integrator::Rk45,
        cycles: 70,
        keep_cycles: 10,
        points_per_cycle: 300,
        tolerance: 1e-8,
        ..SimulateOptions::default()
    };
    let r = simulate(&dm, None, &o).unwrap();
    let rms = r.meshes[0].rms_dte_m;
    assert!(rms.is_finite() && rms > 0.0);
    // The run reaches its end: the last sample of the half-open window [t_keep, t_end) is
    // one step before it.
    let t_end = 70.0 * 2.0 * PI / dm.meshes[0].mesh_frequency;
    assert!((r.time.last().unwrap() + r.step_s - t_end).abs() < 1e-12);
    assert_eq!(r.time.len(), 10 * 300);
}

/// A rectangular stiffness with `max = min` is a constant stiffness: it simulates (it used
/// to fail, the contact ratio being rebuilt from the mean as 0 / 0) and gives the DTE of the
/// constant law of the same value.
#[test]
fn rectangular_stiffness_with_max_equal_to_min_is_the_constant_law() {
    let error = "error = harmonic(amplitude = 10 um)";
    let constant = linear_pair(error);
    let rectangular = variant("rectangular_flat", |t| {
        let t = replace_line(
            t,
            "stiffness = fourier",
            "  stiffness = rectangular(max = 3.2075e8 N/m, min = 3.2075e8 N/m)",
        );
        replace_line(&t, "backlash = backlash_total", &format!("  {error}"))
    });
    let opts = SimulateOptions {
        cycles: 100,
        keep_cycles: 20,
        points_per_cycle: 50,
        ..SimulateOptions::default()
    };
    let rms = |path: &Path| {
        let sys = build(path);
        let dm = at_rpm(&sys, 3000.0);
        simulate(&dm, None, &opts).unwrap().meshes[0].rms_dte_m
    };
    let (a, b) = (rms(&constant), rms(&rectangular));
    assert!(a > 0.0 && (a - b).abs() <= 1e-12 * a, "{a} vs {b}");
}

/// W1015: the linear single-DOF mesh (zeta omega_n = 0.05 /s, Omega = 1 rad/s) with 10
/// discarded cycles: the transient is at exp(-0.05 * 20 pi) = 4 % of its start; it falls
/// below 1 % after ln(100) / 0.05 / (2 pi) = 14.7 -> 15 cycles and to 1e-6 after 44.
#[test]
fn simulate_warns_when_the_response_has_not_settled() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/sweep_models/sdof_linear.gear");
    let run = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
            .arg("simulate")
            .arg(&path)
            .args(["--integrator", "rk4"])
            .args(args)
            .output()
            .expect("gear runs")
    };
    let out = run(&["--cycles", "60", "--keep", "50"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("warning[W1015]") && err.contains("needs 15") && err.contains("44"),
        "{err}"
    );
    let out = run(&["--discard", "auto", "--keep", "50"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success() && !err.contains("W1015"), "{err}");
    assert!(String::from_utf8_lossy(&out.stdout).contains("94 mesh cycles"));
    let out = run(&["--set", "zeta=1e-12", "--discard", "auto"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("error[E1015]"));
}

/// `discard = auto` in a simulate block (`gear run`) discards as `--discard auto`
/// does: for the linear single-DOF mesh (zeta omega_n = 0.05 /s at Omega = 1 rad/s) the
/// decay to 1e-6 takes ln(1e6) / 0.05 / (2 pi) = 43.98 -> 44 cycles, so with the 50 kept
/// cycles of its default the run integrates 94.
#[test]
fn discard_auto_in_a_simulate_block() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/sweep_models/sdof_linear.gear"),
    )
    .unwrap();
    let (head, _) = base
        .split_once("analysis sweep")
        .expect("the model's sweep block");
    let text = format!(
        "{head}analysis response {{\n  type = simulate\n  integrator = rk4\n  points_per_cycle = 100\n  discard = auto\n}}\n"
    );
    let dir = std::env::temp_dir().join(format!("gear-auto-block-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("auto.gear");
    std::fs::write(&file, &text).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(["run", file.to_str().unwrap()])
        .output()
        .expect("gear runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("94 mesh cycles"), "{stdout}");
    std::fs::remove_dir_all(&dir).ok();
}
