//! Mode-shape figure: the deflected shafts of one mode, as rotordynamics users draw them:
//! each shaft a line through its nodes (axial position against the deflection in the
//! plane of the mode's largest motion), node markers on it, lumped nodes as markers,
//! bodies (gears, disks) as bars and bearings as triangles at their nodes.

use plotters::prelude::*;

use super::{backend, color, finish, linear_chart, padded_range, plot_err, px, Figure, S};
use crate::post::PostError;

/// One shaft (or lumped node): its nodes' `(axial position, deflection)`, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeLine {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// What sits at a point of the figure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShapeSymbol {
    /// A gear or disk at `(position, deflection)`.
    Body(f64, f64),
    /// A bearing at `(position, deflection)`.
    Bearing(f64, f64),
}

/// The figure of one mode: shaft lines with node markers, body bars, bearing triangles.
pub fn mode_shape_plot(
    fig: &Figure,
    lines: &[ShapeLine],
    symbols: &[ShapeSymbol],
) -> Result<String, PostError> {
    let pts = || lines.iter().flat_map(|l| l.points.iter().copied());
    let xr = padded_range(pts().map(|p| p.0), 0.05)
        .ok_or_else(|| PostError::Invalid("mode shape: no finite data".into()))?;
    let yr = padded_range(pts().map(|p| p.1).chain([0.0]), 0.12)
        .ok_or_else(|| PostError::Invalid("mode shape: no finite data".into()))?;
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        let mut chart = linear_chart(&root, fig, xr, yr, 0)?;
        let grey = ShapeStyle::from(RGBColor(150, 150, 150)).stroke_width(S);
        chart
            .draw_series(LineSeries::new([(xr.0, 0.0), (xr.1, 0.0)], grey))
            .map_err(plot_err)?;
        for (k, l) in lines.iter().enumerate() {
            let c = color(k);
            let style = ShapeStyle::from(&c).stroke_width(2 * S);
            chart
                .draw_series(LineSeries::new(l.points.iter().copied(), style))
                .map_err(plot_err)?;
            chart
                .draw_series(l.points.iter().map(|&p| Circle::new(p, px(3), c.filled())))
                .map_err(plot_err)?;
        }
        let h = 0.06 * (yr.1 - yr.0);
        for s in symbols {
            match *s {
                ShapeSymbol::Body(x, y) => chart
                    .draw_series(std::iter::once(PathElement::new(
                        vec![(x, y - 2.0 * h), (x, y + 2.0 * h)],
                        ShapeStyle::from(&BLACK).stroke_width(4 * S),
                    )))
                    .map(|_| ()),
                ShapeSymbol::Bearing(x, y) => chart
                    .draw_series(std::iter::once(TriangleMarker::new(
                        (x, y - h),
                        px(7),
                        ShapeStyle::from(&RGBColor(90, 90, 90)).filled(),
                    )))
                    .map(|_| ()),
            }
            .map_err(plot_err)?;
        }
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}
