//! Figures people put in reports (issue 14, part 5), read back from the files the commands
//! write: the Campbell diagram's order lines stay inside the frame and are labelled at
//! their ends (`1x mesh`, `2x mesh`, `1x shaft`), the legend names the whirl colours, tick
//! labels on each axis differ, the model's title is under every figure, and `--format png`
//! writes PNG files of twice the figure's size. A sweep's RMS legend stays clear of its
//! curves and its parameter axis is in the unit the range was written in; the
//! continuation figure is in µm with one legend entry per bifurcation kind; the map's
//! heat maps name what they map.

#[path = "common/svg.rs"]
mod svg;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use svg::{attr, elements, num, points};

fn gear(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gear"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .env("NO_COLOR", "1")
        .output()
        .expect("run gear")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gear_figures_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch dir");
    d
}

/// The Campbell diagram of `model` over `from..to` as SVG text.
fn campbell_svg(model: &str, from: &str, to: &str, name: &str) -> String {
    let dir = scratch(name);
    let plot = dir.join("campbell.svg");
    let o = gear(&[
        "campbell",
        model,
        "--from",
        from,
        "--to",
        to,
        "--steps",
        "11",
        "--plot",
        plot.to_str().unwrap_or(""),
    ]);
    assert!(o.status.success(), "{o:?}");
    let svg = std::fs::read_to_string(&plot).expect("the plot");
    let _ = std::fs::remove_dir_all(&dir);
    svg
}

/// The plot frame: the black rectangle without fill.
fn frame(svg: &str) -> (f64, f64, f64, f64) {
    let el = elements(svg, "rect")
        .into_iter()
        .map(|(el, _)| el)
        .find(|el| attr(el, "fill") == Some("none") && attr(el, "stroke") == Some("#000000"))
        .expect("the plot rectangle");
    (
        num(el, "x"),
        num(el, "y"),
        num(el, "width"),
        num(el, "height"),
    )
}

/// Tick labels: the texts just left of the frame (y axis) and just below it (x axis).
fn tick_labels(svg: &str, f: (f64, f64, f64, f64)) -> (Vec<String>, Vec<String>) {
    let (fx, fy, fw, fh) = f;
    let texts = elements(svg, "text");
    let y: Vec<String> = texts
        .iter()
        .filter(|(el, t)| {
            let (x, ty) = (num(el, "x"), num(el, "y"));
            x < fx
                && x > fx - 60.0 * 3.0
                && ty >= fy - 30.0
                && ty <= fy + fh + 30.0
                && !t.is_empty()
                && t.parse::<f64>().is_ok()
        })
        .map(|(_, t)| t.to_string())
        .collect();
    let x: Vec<String> = texts
        .iter()
        .filter(|(el, t)| {
            let (tx, ty) = (num(el, "x"), num(el, "y"));
            ty > fy + fh
                && ty < fy + fh + 30.0 * 3.0
                && tx >= fx - 30.0
                && tx <= fx + fw + 60.0
                && t.parse::<f64>().is_ok()
        })
        .map(|(_, t)| t.to_string())
        .collect();
    (x, y)
}

fn distinct(labels: &[String]) -> bool {
    let mut v = labels.to_vec();
    v.sort();
    v.dedup();
    v.len() == labels.len()
}

#[test]
fn campbell_order_lines_are_clipped_labelled_and_the_legend_names_the_whirls() {
    // The Kahraman pair (torsional): 1x shaft, 1x, 2x and 3x mesh orders; the ROSS rotor:
    // forward and backward whirl and its one shaft order.
    for (model, to, want) in [
        (
            "models/kahraman_spur.gear",
            "6000rpm",
            &["1x shaft", "1x mesh", "2x mesh", "3x mesh"][..],
        ),
        ("models/ross_rotor.gear", "10000rpm", &["1x shaft"][..]),
    ] {
        let svg = campbell_svg(model, "0rpm", to, "campbell");
        let (fx, fy, fw, fh) = frame(&svg);
        let inside = |(x, y): (f64, f64)| {
            x >= fx - 1.0 && x <= fx + fw + 1.0 && y >= fy - 1.0 && y <= fy + fh + 1.0
        };
        let texts = elements(&svg, "text");
        for label in want {
            // The label at the line's end: inside the frame, in the colour of its order.
            let (el, _) = texts
                .iter()
                .find(|(el, t)| *t == *label && inside((num(el, "x"), num(el, "y"))))
                .unwrap_or_else(|| panic!("{model}: no label `{label}` inside the plot"));
            let colour = attr(el, "fill").expect("label colour");
            let lines: Vec<Vec<(f64, f64)>> = elements(&svg, "polyline")
                .iter()
                .filter(|(l, _)| attr(l, "stroke") == Some(colour))
                .map(|(l, _)| points(l))
                .filter(|p| p.iter().any(|q| q.0 < fx + fw))
                .collect();
            assert!(
                !lines.is_empty(),
                "{model}: no line in the colour of `{label}`"
            );
            for p in lines.iter().flatten() {
                assert!(inside(*p), "{model}: `{label}` leaves the frame at {p:?}");
            }
        }
        // The legend right of the frame names the whirl colours (or their absence).
        let legend: Vec<&str> = texts
            .iter()
            .filter(|(el, _)| num(el, "x") > fx + fw)
            .map(|(_, t)| *t)
            .collect();
        assert!(
            legend.iter().any(|t| t.contains("whirl")),
            "{model}: legend {legend:?}"
        );
        let (x, y) = tick_labels(&svg, (fx, fy, fw, fh));
        assert!(x.len() >= 3 && y.len() >= 3, "{model}: ticks {x:?} {y:?}");
        assert!(distinct(&x) && distinct(&y), "{model}: ticks {x:?} {y:?}");
        assert!(svg.contains("model: "), "{model}: no model title");
        assert!(
            svg.contains("speed of "),
            "{model}: the reference body is not named"
        );
    }
}

#[test]
fn campbell_in_hz_shows_hz_on_the_speed_axis_and_in_the_text() {
    let dir = scratch("hz");
    let plot = dir.join("c.svg");
    let o = gear(&[
        "campbell",
        "models/ross_rotor.gear",
        "--from",
        "0Hz",
        "--to",
        "150Hz",
        "--steps",
        "6",
        "--plot",
        plot.to_str().unwrap_or(""),
    ]);
    assert!(o.status.success(), "{o:?}");
    let text = String::from_utf8_lossy(&o.stdout);
    // 150 rev/s is 9000 rpm: the text says 150 Hz, not 9000 rpm.
    assert!(text.starts_with("campbell 0 .. 150 Hz, 6 speeds"), "{text}");
    let svg = std::fs::read_to_string(&plot).unwrap_or_default();
    assert!(
        svg.contains("speed of disk1 (Hz)"),
        "x axis of {}",
        plot.display()
    );
    let json = gear(&[
        "campbell",
        "models/ross_rotor.gear",
        "--from",
        "0Hz",
        "--to",
        "150Hz",
        "--steps",
        "6",
        "--json",
    ]);
    let j: serde_json::Value = serde_json::from_slice(&json.stdout).expect("JSON");
    assert_eq!(
        j["speeds_rpm"][5].as_f64(),
        Some(9000.0),
        "the JSON stays in rpm"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The width and height of a PNG file (its IHDR chunk).
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap_or_default();
    assert_eq!(
        &b[..8],
        b"\x89PNG\r\n\x1a\n",
        "{} is no PNG",
        path.display()
    );
    let be = |i: usize| u32::from_be_bytes([b[i], b[i + 1], b[i + 2], b[i + 3]]);
    (be(16), be(20))
}

#[test]
fn format_png_writes_pngs_of_twice_the_figure_size() {
    let dir = scratch("png");
    let out = dir.join("sim");
    let o = gear(&[
        "simulate",
        "models/kahraman_spur.gear",
        "--cycles",
        "30",
        "--keep",
        "10",
        "--out",
        out.to_str().unwrap_or(""),
        "--format",
        "png",
    ]);
    assert!(o.status.success(), "{o:?}");
    for stem in ["dte", "spur_mesh_phase", "spur_mesh_spectrum"] {
        let svg = std::fs::read_to_string(out.join(format!("{stem}.svg"))).unwrap_or_default();
        let w: u32 = svg
            .split("width=\"")
            .nth(1)
            .and_then(|r| r.split('"').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or(0);
        let (pw, _) = png_size(&out.join(format!("{stem}.png")));
        assert_eq!(pw, 2 * w, "{stem}");
        assert!(svg.contains("model: Kahraman"), "{stem}: no model title");
        assert!(
            svg.contains("µm") || stem == "dte_spectrum" || stem.ends_with("spectrum"),
            "{stem}: DTE not in µm"
        );
    }
    let plot = dir.join("campbell.png");
    let c = gear(&[
        "campbell",
        "models/ross_rotor.gear",
        "--from",
        "0rpm",
        "--to",
        "6000rpm",
        "--steps",
        "4",
        "--plot",
        plot.to_str().unwrap_or(""),
    ]);
    assert!(c.status.success(), "{c:?}");
    let (w, h) = png_size(&plot);
    assert!(w > 1400 && h == 1200, "{w} x {h}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The RMS figure of a sweep up and down: its legend box (the grey rectangle) is right of
/// every curve, and no curve (a polyline outside the box, as the legend's own glyphs are
/// inside it) passes through it. The backlash sweep is written in mm: the parameter axis
/// says mm, and its tick labels run over 1000..3000, the values as written; `--detail`
/// takes its values in the same unit.
#[test]
fn sweep_rms_legend_is_clear_of_the_curves_and_the_axis_is_in_the_unit_written() {
    let dir = scratch("rms_legend");
    let out = dir.join("sweep");
    let o = gear(&[
        "sweep",
        "tests/sweep_models/sdof_backlash_map.gear",
        "--param",
        "backlash",
        "--from",
        "1000mm",
        "--to",
        "3000mm",
        "--steps",
        "5",
        "--direction",
        "both",
        "--cycles",
        "16",
        "--discard",
        "10",
        "--points-per-cycle",
        "32",
        "--integrator",
        "rk4",
        "--detail",
        "2000",
        "--out",
        out.to_str().unwrap_or(""),
    ]);
    assert!(o.status.success(), "{o:?}");
    // `--detail 2000` is read in mm, as `--from` was written: the middle step (2000 mm,
    // index 2), not the step nearest 2000 m (the last, with a warning).
    assert!(
        out.join("detail_up_0002").is_dir(),
        "no detail of the 2000 mm step"
    );
    assert!(!out.join("detail_up_0004").exists(), "--detail read in m");
    assert!(
        !String::from_utf8_lossy(&o.stderr).contains("outside"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    // A value outside the range is warned about in the same unit, not in m.
    let far = gear(&[
        "sweep",
        "tests/sweep_models/sdof_backlash_map.gear",
        "--param",
        "backlash",
        "--from",
        "1000mm",
        "--to",
        "3000mm",
        "--steps",
        "3",
        "--cycles",
        "4",
        "--discard",
        "2",
        "--points-per-cycle",
        "16",
        "--integrator",
        "rk4",
        "--detail",
        "5000",
        "--out",
        dir.join("far").to_str().unwrap_or(""),
    ]);
    assert!(far.status.success(), "{far:?}");
    let err = String::from_utf8_lossy(&far.stderr);
    assert!(
        err.contains(
            "warning: --detail 5000 mm is outside the swept range 1000 to 3000 mm; the step at 3000 mm is plotted"
        ),
        "{err}"
    );
    let svg = std::fs::read_to_string(out.join("rms.svg")).expect("rms.svg");
    let boxes: Vec<(f64, f64, f64, f64)> = elements(&svg, "rect")
        .into_iter()
        .filter(|(el, _)| attr(el, "stroke") == Some("#969696"))
        .map(|(el, _)| {
            (
                num(el, "x"),
                num(el, "y"),
                num(el, "width"),
                num(el, "height"),
            )
        })
        .collect();
    assert_eq!(boxes.len(), 1, "one legend box");
    let (bx, by, bw, bh) = boxes[0];
    let inside = |(x, y): (f64, f64)| x > bx && x < bx + bw && y > by && y < by + bh;
    let curves: Vec<Vec<(f64, f64)>> = elements(&svg, "polyline")
        .iter()
        .filter(|(el, _)| attr(el, "stroke") != Some("#000000"))
        .map(|(el, _)| points(el))
        .filter(|p| p.len() >= 2 && !p.iter().all(|q| inside(*q)))
        .collect();
    assert!(!curves.is_empty(), "no curves in rms.svg");
    for c in &curves {
        for w in c.windows(2) {
            for k in 0..=20 {
                let t = k as f64 / 20.0;
                let p = (
                    w[0].0 + t * (w[1].0 - w[0].0),
                    w[0].1 + t * (w[1].1 - w[0].1),
                );
                assert!(!inside(p), "a curve crosses the legend at {p:?}");
            }
        }
        assert!(
            c.iter().all(|p| p.0 < bx),
            "a curve right of the legend's left edge"
        );
    }
    let texts = elements(&svg, "text");
    assert!(
        texts.iter().any(|(_, t)| *t == "backlash (mm)"),
        "x axis label"
    );
    for want in ["1000", "2000", "3000"] {
        assert!(texts.iter().any(|(_, t)| *t == want), "tick {want}");
    }
    assert!(svg.contains("model: "), "no model title");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The continuation figure of paper 004's oscillator over Omega 0.6..1.6 (two folds and
/// two grazings, as `gear continue` reports them): the DTE axis in µm, one legend entry
/// per kind of bifurcation (fold, grazing), each kind its own marker, the model's title.
#[test]
fn continuation_figure_names_each_bifurcation_kind_in_micrometres() {
    let dir = scratch("continue");
    let out = dir.join("c");
    let o = gear(&[
        "continue",
        "tests/sweep_models/sdof_backlash.gear",
        "--param",
        "Omega",
        "--from",
        "0.6",
        "--to",
        "1.6",
        "--out",
        out.to_str().unwrap_or(""),
    ]);
    assert!(o.status.success(), "{o:?}");
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        report.contains("fold") && report.contains("grazing"),
        "{report}"
    );
    let svg = std::fs::read_to_string(out.join("rms_dte.svg")).expect("rms_dte.svg");
    let texts: Vec<&str> = elements(&svg, "text").into_iter().map(|(_, t)| t).collect();
    assert!(texts.contains(&"RMS DTE (µm)"), "{texts:?}");
    assert!(
        texts.contains(&"fold") && texts.contains(&"grazing"),
        "{texts:?}"
    );
    assert!(!texts.contains(&"other bifurcation"), "{texts:?}");
    // Grazing: open circles (no fill), one per grazing on the branch and one in the legend.
    let rings = elements(&svg, "circle")
        .into_iter()
        .filter(|(el, _)| attr(el, "fill") == Some("none"))
        .count();
    let grazings = report.lines().filter(|l| l.starts_with("grazing")).count();
    assert_eq!(rings, grazings + 1, "{report}");
    assert!(
        svg.contains("model: Single-DOF backlash oscillator"),
        "no model title"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A map's heat maps say what they map (both parameters and the sweep direction) and
/// carry the model's title.
#[test]
fn map_heat_maps_name_both_axes_and_the_model() {
    let dir = scratch("map");
    let out = dir.join("m");
    let o = gear(&[
        "map",
        "tests/sweep_models/sdof_backlash_map.gear",
        "--param",
        "Omega",
        "--from",
        "0.6",
        "--to",
        "1.4",
        "--steps",
        "3",
        "--over",
        "backlash",
        "--over-from",
        "0.02m",
        "--over-to",
        "0.2m",
        "--over-steps",
        "2",
        "--cycles",
        "12",
        "--discard",
        "8",
        "--points-per-cycle",
        "32",
        "--integrator",
        "rk4",
        "--out",
        out.to_str().unwrap_or(""),
    ]);
    assert!(o.status.success(), "{o:?}");
    for (file, title) in [
        (
            "map_motion.svg",
            "System motion (Omega x backlash, up sweep)",
        ),
        (
            "map_rms_mesh.svg",
            "RMS DTE of mesh (Omega x backlash, up sweep)",
        ),
    ] {
        let svg = std::fs::read_to_string(out.join(file)).expect(file);
        let texts: Vec<&str> = elements(&svg, "text").into_iter().map(|(_, t)| t).collect();
        assert!(texts.contains(&title), "{file}: {texts:?}");
        assert!(
            texts.contains(&"backlash (m)") && texts.contains(&"Omega"),
            "{file}: {texts:?}"
        );
        assert!(
            svg.contains("model: Single-DOF backlash oscillator"),
            "{file}: no model title"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
