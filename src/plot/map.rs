//! Map figures: a heat map of a value over two parameters with a colour bar, and a map
//! of classes (the motion class) with jump lines drawn over it.

use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::{backend, finish, linear_chart, plot_err, px, tick, Figure, FONT, S, TICK_SIZE};
use crate::post::PostError;

/// A value on a grid: `z[row][column]` at `(x[column], y[row])`; `None` where there is
/// no value (drawn grey).
pub struct HeatMap<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub z: &'a [Vec<Option<f64>>],
    /// The colour bar's label, with its unit.
    pub colour_label: &'a str,
}

/// Classes on a grid: `class[row][column]` indexes `names` and `colours`.
pub struct ClassMap<'a> {
    pub x: &'a [f64],
    pub y: &'a [f64],
    pub class: &'a [Vec<usize>],
    pub names: &'a [&'a str],
    pub colours: &'a [RGBColor],
    /// Lines over the classes: (row, x, label index into `line_labels`).
    pub lines: &'a [(usize, f64, usize)],
    pub line_labels: &'a [(&'a str, RGBColor)],
}

/// Viridis at five stops (perceptually even, readable in grey scale), linearly between.
const VIRIDIS: [(u8, u8, u8); 5] = [
    (68, 1, 84),
    (59, 82, 139),
    (33, 145, 140),
    (94, 201, 98),
    (253, 231, 37),
];

/// The colour of `t` in [0, 1].
fn viridis(t: f64) -> RGBColor {
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let f = t * (VIRIDIS.len() - 1) as f64;
    let i = (f.floor() as usize).min(VIRIDIS.len() - 2);
    let w = f - i as f64;
    let (a, b) = (VIRIDIS[i], VIRIDIS[i + 1]);
    let mix = |p: u8, q: u8| (p as f64 + (q as f64 - p as f64) * w).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

const MISSING: RGBColor = RGBColor(160, 160, 160);

/// The cell edges of grid values `v` (monotonic): half-way to each neighbour, and as
/// far again beyond the ends.
fn edges(v: &[f64]) -> Vec<(f64, f64)> {
    let n = v.len();
    (0..n)
        .map(|i| {
            let half = |j: usize, k: usize| (v[k] - v[j]) / 2.0;
            let (lo, hi) = match n {
                1 => {
                    let d = if v[0] == 0.0 { 0.5 } else { 0.05 * v[0].abs() };
                    (v[0] - d, v[0] + d)
                }
                _ if i == 0 => (v[0] - half(0, 1), v[0] + half(0, 1)),
                _ if i == n - 1 => (v[i] - half(i - 1, i), v[i] + half(i - 1, i)),
                _ => (v[i] - half(i - 1, i), v[i] + half(i, i + 1)),
            };
            (lo.min(hi), lo.max(hi))
        })
        .collect()
}

fn extent(e: &[(f64, f64)]) -> Result<(f64, f64), PostError> {
    let lo = e.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
    let hi = e.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
    if lo.is_finite() && hi.is_finite() && hi > lo {
        Ok((lo, hi))
    } else {
        Err(PostError::Invalid("map: no finite grid values".into()))
    }
}

/// The corners of cell (row `r`, column `c`), each cell reaching a little (0.2 % of the
/// frame) into its right and upper neighbours, clipped to the frame `fx` x `fy`: cells
/// that only meet leave a hairline of the background between them when rendered.
fn overlapping_cells<'e>(
    ex: &'e [(f64, f64)],
    ey: &'e [(f64, f64)],
    fx: (f64, f64),
    fy: (f64, f64),
) -> impl Fn(usize, usize) -> [(f64, f64); 2] + 'e {
    let (dx, dy) = (2e-3 * (fx.1 - fx.0), 2e-3 * (fy.1 - fy.0));
    move |r, c| {
        [
            (ex[c].0, ey[r].0),
            ((ex[c].1 + dx).min(fx.1), (ey[r].1 + dy).min(fy.1)),
        ]
    }
}

fn check_grid(x: &[f64], y: &[f64], rows: &[usize]) -> Result<(), PostError> {
    if x.is_empty() || y.is_empty() || rows.len() != y.len() || rows.iter().any(|&n| n != x.len()) {
        return Err(PostError::Invalid(format!(
            "map: a grid of {} x {} values needs {} rows of {}",
            y.len(),
            x.len(),
            y.len(),
            x.len()
        )));
    }
    Ok(())
}

/// Room right of the frame for the colour bar or the legend, in figure pixels.
const RIGHT: i32 = 150;

/// A heat map with a colour bar (linear, from the smallest to the largest value).
pub fn heat_map(fig: &Figure, m: &HeatMap) -> Result<String, PostError> {
    check_grid(m.x, m.y, &m.z.iter().map(Vec::len).collect::<Vec<_>>())?;
    let (ex, ey) = (edges(m.x), edges(m.y));
    let values = m.z.iter().flatten().flatten().copied();
    let lo = values.clone().fold(f64::INFINITY, f64::min);
    let hi = values.fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = match (lo.is_finite(), hi > lo) {
        (false, _) => (0.0, 1.0),
        (true, true) => (lo, hi),
        (true, false) => (
            lo - 0.5 * lo.abs().max(1e-300),
            hi + 0.5 * hi.abs().max(1e-300),
        ),
    };
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        let (fx, fy) = (extent(&ex)?, extent(&ey)?);
        let mut chart = linear_chart(&root, fig, fx, fy, RIGHT)?;
        let cell = overlapping_cells(&ex, &ey, fx, fy);
        for (r, row) in m.z.iter().enumerate() {
            chart
                .draw_series(row.iter().enumerate().map(|(c, z)| {
                    let colour = z.map_or(MISSING, |z| viridis((z - lo) / (hi - lo)));
                    Rectangle::new(cell(r, c), colour.filled())
                }))
                .map_err(plot_err)?;
        }
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        colour_bar(&root, (xr.end + px(24), yr), (lo, hi), m.colour_label)?;
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}

/// The colour bar at `x` (drawing units) over the frame's height `y`: the colours from
/// `lo` (bottom) to `hi` (top), five ticks, the label turned along it.
fn colour_bar(
    root: &super::Area<'_>,
    (x, y): (i32, std::ops::Range<i32>),
    (lo, hi): (f64, f64),
    label: &str,
) -> Result<(), PostError> {
    let w = px(18);
    let bands = 64;
    let h = (y.end - y.start) as f64;
    for i in 0..bands {
        let top = y.start + (h * i as f64 / bands as f64).round() as i32;
        let bottom = y.start + (h * (i + 1) as f64 / bands as f64).round() as i32;
        let t = 1.0 - (i as f64 + 0.5) / bands as f64;
        root.draw(&Rectangle::new(
            [(x, top), (x + w, bottom)],
            viridis(t).filled(),
        ))
        .map_err(plot_err)?;
    }
    root.draw(&Rectangle::new(
        [(x, y.start), (x + w, y.end)],
        ShapeStyle::from(BLACK).stroke_width(S),
    ))
    .map_err(plot_err)?;
    let text =
        TextStyle::from((FONT, TICK_SIZE).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for k in 0..5 {
        let f = k as f64 / 4.0;
        let yy = y.end - (h * f).round() as i32;
        root.draw(&PathElement::new(
            vec![(x + w, yy), (x + w + px(5), yy)],
            ShapeStyle::from(BLACK).stroke_width(S),
        ))
        .map_err(plot_err)?;
        root.draw(&Text::new(
            tick(lo + (hi - lo) * f),
            (x + w + px(8), yy),
            text.clone(),
        ))
        .map_err(plot_err)?;
    }
    let turned = TextStyle::from((FONT, TICK_SIZE).into_font())
        .transform(FontTransform::Rotate270)
        .pos(Pos::new(HPos::Center, VPos::Center));
    root.draw(&Text::new(
        label.to_string(),
        (x + w + px(84), (y.start + y.end) / 2),
        turned,
    ))
    .map_err(plot_err)
}

/// A map of classes with a legend of the classes present and of the kinds of line
/// drawn over them (each line as tall as its row's cell).
pub fn class_map(fig: &Figure, m: &ClassMap) -> Result<String, PostError> {
    check_grid(m.x, m.y, &m.class.iter().map(Vec::len).collect::<Vec<_>>())?;
    let (ex, ey) = (edges(m.x), edges(m.y));
    let colour = |k: usize| m.colours.get(k).copied().unwrap_or(MISSING);
    let mut svg = String::new();
    {
        let root = backend(&mut svg, fig);
        let (fx, fy) = (extent(&ex)?, extent(&ey)?);
        let mut chart = linear_chart(&root, fig, fx, fy, RIGHT)?;
        let cell = overlapping_cells(&ex, &ey, fx, fy);
        for (r, row) in m.class.iter().enumerate() {
            chart
                .draw_series(
                    row.iter()
                        .enumerate()
                        .map(|(c, &k)| Rectangle::new(cell(r, c), colour(k).filled())),
                )
                .map_err(plot_err)?;
        }
        for &(r, x, l) in m.lines {
            let (Some(&(y0, y1)), Some(&(_, c))) = (ey.get(r), m.line_labels.get(l)) else {
                continue;
            };
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(x, y0), (x, y1)],
                    ShapeStyle::from(c).stroke_width(3 * S),
                )))
                .map_err(plot_err)?;
        }
        let (xr, yr) = chart.plotting_area().get_pixel_range();
        let mut present: Vec<usize> = m.class.iter().flatten().copied().collect();
        present.sort_unstable();
        present.dedup();
        let swatches: Vec<(&str, RGBColor, bool)> = present
            .iter()
            .map(|&k| (m.names.get(k).copied().unwrap_or("?"), colour(k), true))
            .chain(
                m.line_labels
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| m.lines.iter().any(|l| l.2 == *i))
                    .map(|(_, &(l, c))| (l, c, false)),
            )
            .collect();
        class_legend(&root, (xr.end + px(16), yr.start), &swatches)?;
        root.present().map_err(plot_err)?;
    }
    Ok(finish(svg, fig))
}

/// A legend of filled squares (classes) and short lines, top-left corner at `at`.
fn class_legend(
    root: &super::Area<'_>,
    (x0, y0): (i32, i32),
    entries: &[(&str, RGBColor, bool)],
) -> Result<(), PostError> {
    let row = px(22);
    let text =
        TextStyle::from((FONT, TICK_SIZE).into_font()).pos(Pos::new(HPos::Left, VPos::Center));
    for (i, (label, c, square)) in entries.iter().enumerate() {
        let y = y0 + row * i as i32 + row / 2;
        if *square {
            root.draw(&Rectangle::new(
                [(x0, y - px(7)), (x0 + px(14), y + px(7))],
                c.filled(),
            ))
        } else {
            root.draw(&PathElement::new(
                vec![(x0 + px(7), y - px(8)), (x0 + px(7), y + px(8))],
                ShapeStyle::from(*c).stroke_width(3 * S),
            ))
        }
        .map_err(plot_err)?;
        root.draw(&Text::new(
            label.to_string(),
            (x0 + px(22), y),
            text.clone(),
        ))
        .map_err(plot_err)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Cell edges sit half-way between neighbours, and as far beyond the ends; a
    /// descending grid gives the same cells in its own order.
    #[test]
    fn cells_meet_half_way() {
        assert_eq!(
            edges(&[0.0, 1.0, 3.0]),
            vec![(-0.5, 0.5), (0.5, 2.0), (2.0, 4.0)]
        );
        assert_eq!(edges(&[3.0, 1.0]), vec![(2.0, 4.0), (0.0, 2.0)]);
        assert_eq!(viridis(0.0), RGBColor(68, 1, 84));
        assert_eq!(viridis(1.0), RGBColor(253, 231, 37));
    }

    /// A grid of the wrong shape is an error, not a figure.
    #[test]
    fn a_ragged_grid_is_refused() {
        let fig = Figure::new("t", "x", "y");
        let z = vec![vec![Some(1.0)], vec![Some(2.0), None]];
        let m = HeatMap {
            x: &[0.0, 1.0],
            y: &[0.0, 1.0],
            z: &z,
            colour_label: "z",
        };
        assert!(heat_map(&fig, &m).is_err());
    }
}
