//! The eigensolver has a bounded cost, and what `gear modes` and `gear campbell` list can be
//! trusted: the same frequencies at the same speed, no round-off artefacts as modes.

use gear::solve::campbell::{campbell, CampbellOptions};
use gear::solve::modes::{modes, ModesOptions};
use std::f64::consts::PI;
#[path = "common/svg.rs"]
mod svg;
use std::path::Path;
use svg::{attr, elements, num, points};

fn split_torque() -> gear::assemble::System {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/split_torque_face_gear.gear");
    let built = gear::pipeline::build_path(&path, &gear::Options::default(), None).unwrap();
    built.system.unwrap()
}

/// A speed as `gear campbell --to` reads it: a quantity in rad/s, then rpm.
fn command_line_rpm(text: &str) -> f64 {
    gear::quantity_arg(text, gear::Dim::SPEED).unwrap() * 60.0 / (2.0 * PI)
}

/// Speed `i` of `steps` from 0 to `to_rpm`, by the Campbell diagram's own formula.
fn campbell_speed(to_rpm: f64, i: usize, steps: usize) -> f64 {
    0.0 + (to_rpm - 0.0) * i as f64 / (steps - 1) as f64
}

/// The Campbell frequencies at one speed (the diagram at `rpm` .. `rpm`) against `gear modes`
/// at that speed: the same eigenproblem (`M^-1 C + s M^-1 G` against `M^-1 (C + s G)`, equal
/// up to round-off), so the same frequencies to 1e-9.
fn campbell_agrees_with_modes(sys: &gear::assemble::System, rpm: f64, count: usize) {
    let opts = CampbellOptions {
        from_rpm: rpm,
        to_rpm: rpm,
        steps: 2,
        count,
        harmonics: 1,
        threads: 1,
    };
    let c = campbell(sys, &opts).unwrap_or_else(|e| panic!("campbell at {rpm} rpm: {e}"));
    let m = modes(
        &sys.at_speed(rpm * 2.0 * PI / 60.0),
        &ModesOptions {
            count: Some(count),
            undamped: false,
        },
    )
    .unwrap();
    let flexible: Vec<f64> = m
        .modes
        .iter()
        .filter(|m| !m.rigid_body)
        .map(|m| m.frequency_hz)
        .collect();
    assert_eq!(c.curves.len(), flexible.len(), "at {rpm} rpm");
    for (curve, f) in c.curves.iter().zip(&flexible) {
        let fc = curve.frequency_hz[0];
        assert!(
            (fc - f).abs() <= 1e-9 * f.max(1.0),
            "at {rpm} rpm: campbell {fc} Hz, modes {f} Hz"
        );
    }
}

/// `gear campbell models/split_torque_face_gear.gear --from 0rpm --to 15000rpm --steps 61` never
/// finished: at speed 54 of 61 (also 45 of 51), 13499.999999999998 rpm (15000 rpm through rad/s
/// and back), faer's multishift real Schur sorted its deflation window forever (see
/// `bounded_real_eigen` in src/solve/modes.rs). Found by solving every speed of `--steps 61` alone.
#[test]
fn split_torque_solves_at_the_speed_that_hung() {
    let sys = split_torque();
    let to = command_line_rpm("15000rpm");
    let rpm = campbell_speed(to, 54, 61);
    assert_eq!(rpm, campbell_speed(to, 45, 51));
    assert_eq!(rpm, 13499.999999999998);
    campbell_agrees_with_modes(&sys, rpm, 24);
}

/// Every step count from 2 to 120 of the split-torque diagram over 0..15000 rpm finishes and
/// agrees with `gear modes` at every speed. The Campbell diagram solves each speed on its own,
/// so every distinct speed of those step counts is solved once (about 4400 speeds: minutes,
/// hence ignored; `cargo test --release --test eigen_trust -- --ignored`).
#[test]
#[ignore]
fn split_torque_campbell_finishes_at_every_step_count() {
    let sys = split_torque();
    let to = command_line_rpm("15000rpm");
    let mut speeds: Vec<f64> = (2..=120)
        .flat_map(|steps| (0..steps).map(move |i| campbell_speed(to, i, steps)))
        .collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    for rpm in speeds {
        campbell_agrees_with_modes(&sys, rpm, 24);
    }
}

/// `gear modes models/split_torque_face_gear.gear --count 24` (8000 rpm) listed four rows of
/// "40.0411 Hz, zeta 1" (and 42.8966 Hz) first: critically damped tilt pairs, |lambda| ~ 611 kHz
/// and 361 kHz, whose imaginary parts are rounding (1 - zeta ~ 2e-9 and 7e-9). They are
/// overdamped modes now: the first vibration mode is the axial one at 68.2785 Hz (row 6 of
/// that listing), and the overdamped modes are the 48 real eigenvalues and the 8 of the pairs.
#[test]
fn split_torque_critically_damped_pairs_are_not_vibration_modes() {
    let sys = split_torque();
    let r = modes(
        &sys,
        &ModesOptions {
            count: Some(24),
            undamped: false,
        },
    )
    .unwrap();
    let flexible: Vec<_> = r.modes.iter().filter(|m| !m.rigid_body).collect();
    assert_eq!(flexible.len(), 24);
    assert!(
        flexible.iter().all(|m| m.damping_ratio < 0.999),
        "{:?}",
        flexible
            .iter()
            .map(|m| (m.frequency_hz, m.damping_ratio))
            .collect::<Vec<_>>()
    );
    assert!((flexible[0].frequency_hz - 68.2785).abs() < 1e-4);
    assert_eq!(r.overdamped_modes.len(), 56);
    let critical = r
        .overdamped_modes
        .iter()
        .filter(|m| (m.undamped_frequency_hz - 611319.5).abs() < 1.0)
        .count();
    assert_eq!(critical, 4);
    assert!(r.overdamped_modes.iter().all(|m| m.frequency_hz == 0.0));
}

/// The Campbell SVG of the split-torque model (0..15000 rpm, 16 speeds): every order line is
/// clipped to the plot rectangle (it used to run from the origin to the top-right corner for
/// every order steeper than the plot's diagonal), orders with different frequencies per rpm are
/// drawn with different slopes, every critical-speed dot lies on the line of its order (same
/// colour), and the orders, the whirl legend and the reference body are labelled.
#[test]
fn split_torque_campbell_svg_order_lines_are_clipped_and_labelled() {
    let sys = split_torque();
    let r = campbell(
        &sys,
        &CampbellOptions {
            from_rpm: 0.0,
            to_rpm: 15000.0,
            steps: 16,
            count: 12,
            harmonics: 2,
            threads: 0,
        },
    )
    .unwrap();
    let svg = r.to_svg().unwrap();
    let frame = elements(&svg, "rect")
        .into_iter()
        .map(|(el, _)| el)
        .find(|el| attr(el, "fill") == Some("none") && attr(el, "stroke") == Some("#000000"))
        .expect("the plot rectangle");
    let (fx, fy) = (num(frame, "x"), num(frame, "y"));
    let (fw, fh) = (num(frame, "width"), num(frame, "height"));
    let inside =
        |x: f64, y: f64| x >= fx - 1.0 && x <= fx + fw + 1.0 && y >= fy - 1.0 && y <= fy + fh + 1.0;
    let texts = elements(&svg, "text");
    let lines = elements(&svg, "polyline");
    let mut slopes: Vec<(f64, f64)> = Vec::new();
    for o in &r.orders {
        let (label, _) = texts
            .iter()
            .find(|(_, t)| t.trim() == o.order)
            .unwrap_or_else(|| panic!("no label for order {}", o.order));
        let colour = attr(label, "fill").unwrap();
        // Labels at the line ends overlapped where several orders leave the top close
        // together: each order is named in the legend right of the frame instead.
        assert!(
            num(label, "x") > fx + fw,
            "the label of order {} is not in the legend",
            o.order
        );
        let segments: Vec<[(f64, f64); 2]> = lines
            .iter()
            .filter(|(el, _)| attr(el, "stroke") == Some(colour))
            .map(|(el, _)| {
                let p = points(el);
                assert_eq!(p.len(), 2, "order {} drawn as {el}", o.order);
                [p[0], p[1]]
            })
            // The legend's glyph of the order lies wholly right of the frame.
            .filter(|[a, b]| !(a.0 > fx + fw + 1.0 && b.0 > fx + fw + 1.0))
            .collect();
        assert_eq!(segments.len(), 1, "order {}", o.order);
        let [a, b] = segments[0];
        assert!(
            inside(a.0, a.1) && inside(b.0, b.1),
            "order {} leaves the plot: {a:?} {b:?}",
            o.order
        );
        let slope = (a.1 - b.1) / (b.0 - a.0);
        slopes.push((o.hz_per_rpm, slope));
        for cs in r.critical_speeds.iter().filter(|c| c.order == o.order) {
            let dot = elements(&svg, "circle")
                .into_iter()
                .map(|(el, _)| {
                    (
                        num(el, "cx"),
                        num(el, "cy"),
                        attr(el, "fill").map(str::to_string),
                    )
                })
                .filter(|d| d.2.as_deref() == Some(colour))
                .map(|(x, y, _)| (x, y))
                .collect::<Vec<_>>();
            assert!(!dot.is_empty(), "no dot for the critical speed {cs:?}");
            // Distance of every dot of this colour to the order line (pixels are whole).
            for (x, y) in dot {
                let (dx, dy) = (b.0 - a.0, b.1 - a.1);
                let d = ((x - a.0) * dy - (y - a.1) * dx).abs() / (dx * dx + dy * dy).sqrt();
                assert!(d <= 2.5, "dot ({x}, {y}) is {d} px off order {}", o.order);
            }
        }
    }
    for (i, (ci, si)) in slopes.iter().enumerate() {
        for (cj, sj) in &slopes[i + 1..] {
            if (ci - cj).abs() > 1e-9 * ci.max(*cj) {
                assert!(
                    (si - sj).abs() > 1e-3 * si.abs().max(sj.abs()),
                    "orders at {ci} and {cj} Hz/rpm drawn at one slope"
                );
            }
        }
    }
    assert!(!r.critical_speeds.is_empty());
    for label in ["whirl", "speed of left_input_pinion (rpm)"] {
        assert!(svg.contains(label), "{label}");
    }
}
