//! Bode plots of a frequency response: amplitude on a logarithmic axis and phase, each
//! against the reference speed, one curve per harmonic order.

use plotters::prelude::*;

use super::{
    backend, color, finish, plot_err, px, tick, Figure, FONT, LABEL_SIZE, S, TICK_SIZE, TITLE_SIZE,
};
use crate::post::PostError;

/// One curve: a label (`order 1`) and its points `(speed, value)`.
#[derive(Debug, Clone, PartialEq)]
pub struct BodeCurve {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// Amplitudes against speed on a logarithmic vertical axis (`log = true`), or phases on
/// a linear one; zero and negative amplitudes are left out of a logarithmic plot.
pub fn bode_plot(fig: &Figure, curves: &[BodeCurve], log: bool) -> Result<String, PostError> {
    let keep = |y: f64| y.is_finite() && (!log || y > 0.0);
    let pts = || {
        curves
            .iter()
            .flat_map(|c| c.points.iter().copied())
            .filter(move |p| p.0.is_finite() && keep(p.1))
    };
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (x, y) in pts() {
        (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
    }
    if x0 > x1 {
        return Err(PostError::Invalid("Bode plot: no finite data".into()));
    }
    if x1 - x0 <= 0.0 {
        (x0, x1) = (x0 - 1.0, x1 + 1.0);
    }
    let (y0, y1) = if log {
        let (a, b) = (y0.log10().floor(), y1.log10().ceil());
        let b = if b <= a { a + 1.0 } else { b };
        (10f64.powf(a), 10f64.powf(b))
    } else {
        (-180.0, 180.0)
    };
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        root.fill(&WHITE).map_err(plot_err)?;
        let builder = |root| {
            let mut b = ChartBuilder::on(root);
            b.caption(&fig.title, (FONT, TITLE_SIZE))
                .margin(px(14))
                .x_label_area_size(px(56))
                .y_label_area_size(px(90));
            b
        };
        if log {
            let mut chart = builder(&root)
                .build_cartesian_2d(x0..x1, (y0..y1).log_scale())
                .map_err(plot_err)?;
            draw_curves(&mut chart, fig, curves, &keep, &|v| format!("{v:.0e}"), 10)?;
        } else {
            let mut chart = builder(&root)
                .build_cartesian_2d(x0..x1, y0..y1)
                .map_err(plot_err)?;
            draw_curves(&mut chart, fig, curves, &keep, &|v| tick(*v), 9)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}

/// The mesh, the curves and the legend of a Bode chart whose vertical axis is `Y` (linear
/// or logarithmic): one body for both, so the two plots cannot drift apart.
fn draw_curves<'a, DB, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, Y>>,
    fig: &Figure,
    curves: &[BodeCurve],
    keep: &dyn Fn(f64) -> bool,
    y_tick: &dyn Fn(&f64) -> String,
    y_labels: usize,
) -> Result<(), PostError>
where
    DB: DrawingBackend + 'a,
    Y: Ranged<ValueType = f64> + plotters::coord::ranged1d::ValueFormatter<f64>,
{
    let style = |k: usize| ShapeStyle::from(&color(k)).stroke_width(2 * S);
    chart
        .configure_mesh()
        .x_desc(fig.x_label.as_str())
        .y_desc(fig.y_label.as_str())
        .axis_desc_style((FONT, LABEL_SIZE))
        .label_style((FONT, TICK_SIZE))
        .x_label_formatter(&|v| tick(*v))
        .y_label_formatter(y_tick)
        .y_labels(y_labels)
        .bold_line_style(ShapeStyle::from(RGBColor(225, 225, 225)).stroke_width(S))
        .light_line_style(TRANSPARENT)
        .axis_style(ShapeStyle::from(BLACK).stroke_width(S))
        .draw()
        .map_err(plot_err)?;
    for (k, c) in curves.iter().enumerate() {
        let p: Vec<(f64, f64)> = c.points.iter().copied().filter(|p| keep(p.1)).collect();
        chart
            .draw_series(LineSeries::new(p, style(k)))
            .map_err(plot_err)?
            .label(c.label.as_str())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + px(24), y)], style(k)));
    }
    legend(chart)
}

fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
) -> Result<(), PostError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .margin(px(10))
        .legend_area_size(px(30))
        .label_font((FONT, TICK_SIZE))
        .background_style(WHITE.mix(0.9))
        .border_style(ShapeStyle::from(RGBColor(150, 150, 150)).stroke_width(S))
        .draw()
        .map_err(plot_err)
}
