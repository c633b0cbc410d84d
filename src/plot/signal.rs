//! Figures of one step's signals: time history, phase portrait, Poincare map and the
//! amplitude spectrum with order markers.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{
    backend, check_xy, color, draw_model_title, finish, glyph_line, legend, legend_corner,
    linear_chart, padded_range, plot_err, px, tick, tick_on, Figure, FONT, LABEL_SIZE, S,
    TICK_SIZE, TITLE_SIZE,
};
use crate::post::{PostError, Spectrum};

/// One named signal against time.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    pub name: String,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
}

fn finite_pairs(x: &[f64], y: &[f64]) -> Vec<(f64, f64)> {
    x.iter()
        .zip(y)
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(&a, &b)| (a, b))
        .collect()
}

fn no_data(what: &str) -> PostError {
    PostError::Invalid(format!("{what}: no finite data"))
}

/// Time history of one or more signals; a legend when there is more than one.
pub fn time_history(fig: &Figure, traces: &[Trace]) -> Result<String, PostError> {
    for t in traces {
        check_xy(&format!("time history of {}", t.name), &t.t, &t.y)?;
    }
    let xr = padded_range(traces.iter().flat_map(|t| t.t.iter().copied()), 0.0)
        .ok_or_else(|| no_data("time history"))?;
    let yr = padded_range(traces.iter().flat_map(|t| t.y.iter().copied()), 0.06)
        .ok_or_else(|| no_data("time history"))?;
    let many = traces.len() > 1;
    let yr = if many {
        (yr.0, yr.1 + 0.15 * (yr.1 - yr.0))
    } else {
        yr
    };
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        let mut chart = linear_chart(&root, fig, xr, yr, 0)?;
        for (k, t) in traces.iter().enumerate() {
            let style = ShapeStyle::from(&color(k)).stroke_width(2 * S);
            let s = chart
                .draw_series(LineSeries::new(finite_pairs(&t.t, &t.y), style))
                .map_err(plot_err)?;
            if many {
                s.label(t.name.as_str()).legend(glyph_line(style));
            }
        }
        if many {
            let pts = traces.iter().flat_map(|t| finite_pairs(&t.t, &t.y));
            legend(&mut chart, legend_corner(pts, xr, yr))?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}

/// Phase portrait: the trajectory `(x, v)` as a thin line and, if given, its Poincare
/// points on top as dots (with a legend).
pub fn phase_portrait(
    fig: &Figure,
    x: &[f64],
    v: &[f64],
    poincare: Option<&[[f64; 2]]>,
) -> Result<String, PostError> {
    check_xy("phase portrait", x, v)?;
    let traj = finite_pairs(x, v);
    let xr =
        padded_range(traj.iter().map(|p| p.0), 0.06).ok_or_else(|| no_data("phase portrait"))?;
    let yr =
        padded_range(traj.iter().map(|p| p.1), 0.06).ok_or_else(|| no_data("phase portrait"))?;
    let yr = if poincare.is_some() {
        (yr.0, yr.1 + 0.15 * (yr.1 - yr.0))
    } else {
        yr
    };
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        let mut chart = linear_chart(&root, fig, xr, yr, 0)?;
        let line = ShapeStyle::from(&color(0)).stroke_width(S);
        let s = chart
            .draw_series(LineSeries::new(traj.iter().copied(), line))
            .map_err(plot_err)?;
        if let Some(p) = poincare {
            s.label("trajectory")
                .legend(glyph_line(line.stroke_width(2 * S)));
            let c = color(2);
            let dots = p.iter().filter(|q| q[0].is_finite() && q[1].is_finite());
            chart
                .draw_series(dots.map(move |q| Circle::new((q[0], q[1]), px(3), c.filled())))
                .map_err(plot_err)?
                .label("Poincare section")
                .legend(move |(x, y)| Circle::new((x + px(12), y), px(4), c.filled()));
            legend(&mut chart, legend_corner(traj.iter().copied(), xr, yr))?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}

/// Poincare map: the section points `(x, v)` as dots (one per drawing pixel).
pub fn poincare_map(fig: &Figure, points: &[[f64; 2]]) -> Result<String, PostError> {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|q| q[0].is_finite() && q[1].is_finite())
        .map(|q| (q[0], q[1]))
        .collect();
    let xr = padded_range(pts.iter().map(|p| p.0), 0.08).ok_or_else(|| no_data("Poincare map"))?;
    let yr = padded_range(pts.iter().map(|p| p.1), 0.08).ok_or_else(|| no_data("Poincare map"))?;
    let radius = if pts.len() > 2000 { S } else { 2 * S };
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        let mut chart = linear_chart(&root, fig, xr, yr, 0)?;
        let c = color(0);
        let mut seen = std::collections::HashSet::new();
        let dots: Vec<(f64, f64)> = pts
            .iter()
            .copied()
            .filter(|p| seen.insert(chart.backend_coord(p)))
            .collect();
        chart
            .draw_series(
                dots.into_iter()
                    .map(move |p| Circle::new(p, radius, c.filled())),
            )
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}

/// A labelled vertical marker on a spectrum ("1x mesh" at the mesh frequency).
#[derive(Debug, Clone, PartialEq)]
pub struct OrderMarker {
    pub frequency_hz: f64,
    pub label: String,
}

/// Amplitude spectrum on a logarithmic amplitude axis (five decades below the
/// largest line), frequencies up to `max_frequency_hz` (all if `None`), with dashed
/// order markers labelled at the top. Markers are labelled in the order given (the
/// most important first); a label that would overlap one already placed is left out
/// (its dashed line is still drawn).
pub fn spectrum_plot(
    fig: &Figure,
    s: &Spectrum,
    markers: &[OrderMarker],
    max_frequency_hz: Option<f64>,
) -> Result<String, PostError> {
    check_xy("spectrum", &s.frequency_hz, &s.amplitude)?;
    let fmax = max_frequency_hz
        .filter(|f| f.is_finite() && *f > 0.0)
        .or_else(|| s.frequency_hz.last().copied())
        .filter(|f| *f > 0.0)
        .ok_or_else(|| PostError::Invalid("spectrum: no frequency range".into()))?;
    let pts: Vec<(f64, f64)> = finite_pairs(&s.frequency_hz, &s.amplitude)
        .into_iter()
        .filter(|p| p.0 > 0.0 && p.0 <= fmax)
        .collect();
    let top = pts.iter().map(|p| p.1).fold(0.0, f64::max);
    if top.is_nan() || top <= 0.0 {
        return Err(PostError::Invalid(
            "spectrum: no positive amplitude to plot".into(),
        ));
    }
    let ylo = top * 1e-5;
    let yhi = top * 6.0;
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        root.fill(&WHITE).map_err(plot_err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&fig.title, (FONT, TITLE_SIZE))
            .margin(px(14))
            // The frequency axis ends on a tick (`fmax`): room for half of a five-digit
            // label right of the frame ("10000" was cut at the figure's edge).
            .margin_right(px(30))
            .margin_bottom(px(14 + fig.footer()))
            .x_label_area_size(px(56))
            .y_label_area_size(px(80))
            .build_cartesian_2d(0.0..fmax, (ylo..yhi).log_scale())
            .map_err(plot_err)?;
        draw_model_title(&root, fig)?;
        chart
            .configure_mesh()
            .x_desc(fig.x_label.as_str())
            .y_desc(fig.y_label.as_str())
            .axis_desc_style((FONT, LABEL_SIZE))
            .label_style((FONT, TICK_SIZE))
            .x_labels(8)
            .y_labels(6)
            .x_label_formatter(&tick_on((0.0, fmax), 8))
            .y_label_formatter(&|v| tick(*v))
            .bold_line_style(ShapeStyle::from(RGBColor(225, 225, 225)).stroke_width(S))
            .light_line_style(TRANSPARENT)
            .axis_style(ShapeStyle::from(BLACK).stroke_width(S))
            .set_all_tick_mark_size(px(5))
            .draw()
            .map_err(plot_err)?;
        let grey = ShapeStyle::from(&RGBColor(130, 130, 130)).stroke_width(S);
        let text = TextStyle::from((FONT, TICK_SIZE * 0.85).into_font())
            .color(&RGBColor(60, 60, 60))
            .transform(FontTransform::Rotate270);
        // Rotated labels read upwards and sit left of their line, or right of it when
        // the line is too close to the left edge of the frame.
        let left_of = text.clone().pos(Pos::new(HPos::Right, VPos::Bottom));
        let right_of = text.pos(Pos::new(HPos::Right, VPos::Top));
        let frame_left = chart.plotting_area().get_pixel_range().0.start;
        let mut placed: Vec<i32> = Vec::new();
        let gap = (TICK_SIZE * 0.85 / 1.24 * 1.3) as i32;
        let shown = markers.iter().filter(|m| {
            m.frequency_hz.is_finite() && m.frequency_hz > 0.0 && m.frequency_hz <= fmax
        });
        for m in shown {
            let line = [(m.frequency_hz, ylo), (m.frequency_hz, yhi)];
            chart
                .draw_series(DashedLineSeries::new(line, px(5), px(4), grey))
                .map_err(plot_err)?;
            let (x, y) = chart.backend_coord(&(m.frequency_hz, yhi));
            if placed.iter().all(|p| (p - x).abs() >= gap) {
                placed.push(x);
                let label = if x - gap < frame_left {
                    Text::new(m.label.clone(), (x + px(3), y + px(6)), right_of.clone())
                } else {
                    Text::new(m.label.clone(), (x - px(3), y + px(6)), left_of.clone())
                };
                root.draw(&label).map_err(plot_err)?;
            }
        }
        let line = ShapeStyle::from(&color(0)).stroke_width(2 * S);
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|&(f, a)| (f, a.max(ylo))),
                line,
            ))
            .map_err(plot_err)?;
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}
