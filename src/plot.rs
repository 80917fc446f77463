//! PNG line plots (plotters, bitmap backend, with the DejaVu Sans font embedded so that
//! no system font is needed).

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

/// One named curve.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
    /// Its own colour (a reference line, an instant); `None`: the next run colour.
    pub color: Option<[u8; 3]>,
}

impl Series {
    /// A run's curve from a label and points: it takes the next of [`RUN_COLORS`], so the
    /// k-th run has the same colour here as in the Rerun recording.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            color: None,
        }
    }

    /// A curve of a fixed colour that takes no run colour (a groove end, an instant).
    pub fn fixed(label: impl Into<String>, points: Vec<(f64, f64)>, rgb: [u8; 3]) -> Self {
        Self {
            label: label.into(),
            points,
            color: Some(rgb),
        }
    }
}

/// Colours of the runs, in run order (Okabe–Ito, distinguishable with colour-blindness),
/// the same in PNGs and in Rerun recordings.
pub const RUN_COLORS: [[u8; 3]; 7] = [
    [230, 159, 0],
    [86, 180, 233],
    [204, 121, 167],
    [0, 158, 115],
    [213, 94, 0],
    [0, 114, 178],
    [240, 228, 66],
];

/// Grey of reference lines (groove ends), and dark grey of marked instants.
pub const REFERENCE_GREY: [u8; 3] = [120, 120, 120];
/// Colour of a standard's instants.
pub const INSTANT_COLOR: [u8; 3] = [40, 40, 40];

/// The colour of each of `series`: its own, else the next run colour.
fn colors<'a>(series: impl IntoIterator<Item = &'a Series>) -> Vec<RGBColor> {
    let mut k = 0;
    series
        .into_iter()
        .map(|s| {
            let [r, g, b] = s.color.unwrap_or_else(|| {
                k += 1;
                RUN_COLORS[(k - 1) % RUN_COLORS.len()]
            });
            RGBColor(r, g, b)
        })
        .collect()
}

/// A titled chart on linear axes over `x` and `y`, its mesh labelled (the line and scatter
/// plots' common frame; `y_label_px` wide for the y tick labels).
fn linear_chart<'a>(
    area: &DrawingArea<BitMapBackend<'a>, plotters::coord::Shift>,
    title: &str,
    x_label: &str,
    y_label: &str,
    x: (f64, f64),
    y: (f64, f64),
    y_label_px: u32,
) -> anyhow::Result<
    ChartContext<
        'a,
        BitMapBackend<'a>,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
> {
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(y_label_px)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .draw()?;
    Ok(chart)
}

/// Shade of a band, and of its legend box.
const BAND_COLOR: RGBColor = RGBColor(120, 200, 120);
const BAND_LEGEND_COLOR: RGBColor = RGBColor(190, 230, 190);

/// Width of the legend panel right of every plot, px: legends off the data.
const LEGEND_W: u32 = 250;

/// How a legend entry is drawn.
#[derive(Clone, Copy)]
enum Mark {
    Line,
    Box,
    Dot,
}

/// The legend, in the order given (run order), in its own panel right of the plot.
fn legend_panel(
    area: &DrawingArea<BitMapBackend, plotters::coord::Shift>,
    entries: &[(String, RGBColor, Mark)],
) -> anyhow::Result<()> {
    let style = TextStyle::from(("sans-serif", 15).into_font());
    let mut y = 60;
    for (label, c, mark) in entries {
        match mark {
            Mark::Line => area.draw(&PathElement::new(
                vec![(8, y + 8), (36, y + 8)],
                c.stroke_width(3),
            ))?,
            Mark::Box => area.draw(&Rectangle::new([(8, y + 2), (36, y + 14)], c.filled()))?,
            Mark::Dot => area.draw(&Circle::new((22, y + 8), 5, c.filled()))?,
        }
        for (i, line) in wrap(label, 26).iter().enumerate() {
            area.draw(&Text::new(
                line.clone(),
                (44, y + 18 * i as i32),
                style.clone(),
            ))?;
        }
        y += 18 * wrap(label, 26).len().max(1) as i32 + 8;
    }
    Ok(())
}

/// A band to shade (e.g. the bypass groove span): an x range (vertical band), or with
/// `across_y` a y range (horizontal band, e.g. the groove span on a position–time plot).
pub struct Band {
    /// Lower end.
    pub from: f64,
    /// Upper end.
    pub to: f64,
    /// Legend label.
    pub label: String,
    /// A range of y, not of x.
    pub across_y: bool,
}

impl Band {
    /// A range of x.
    pub fn x(from: f64, to: f64, label: impl Into<String>) -> Self {
        Self {
            from,
            to,
            label: label.into(),
            across_y: false,
        }
    }

    /// A range of y.
    pub fn y(from: f64, to: f64, label: impl Into<String>) -> Self {
        Self {
            from,
            to,
            label: label.into(),
            across_y: true,
        }
    }
}

static FONT: Once = Once::new();

fn register_font() {
    FONT.call_once(|| {
        // The bytes are a valid TTF shipped by the dejavu crate.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            dejavu::sans::regular(),
        );
    });
}

fn range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-9);
    (lo - pad, hi + pad)
}

/// Draw `series` into a PNG at `path`.
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    bands: &[Band],
) -> anyhow::Result<()> {
    crate::output::write_with(path, |p| {
        draw_lines(p, title, x_label, y_label, series, bands)
    })
}

fn draw_lines(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    bands: &[Band],
) -> anyhow::Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (1000 + LEGEND_W, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot_area, legend_area) = root.split_horizontally(1000);
    let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = range(
        series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .chain(
                bands
                    .iter()
                    .filter(|b| b.across_y)
                    .flat_map(|b| [b.from, b.to]),
            ),
    );
    let mut chart = linear_chart(&plot_area, title, x_label, y_label, (x0, x1), (y0, y1), 70)?;
    let mut entries = Vec::new();
    let band_c = BAND_COLOR;
    for b in bands {
        let corners = if b.across_y {
            [(x0, b.from), (x1, b.to)]
        } else {
            [(b.from, y0), (b.to, y1)]
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            corners,
            band_c.mix(0.18).filled(),
        )))?;
    }
    let cs = colors(series);
    for (s, c) in series.iter().zip(&cs) {
        chart.draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))?;
        entries.push((s.label.clone(), *c, Mark::Line));
    }
    entries.extend(
        bands
            .iter()
            .map(|b| (b.label.clone(), BAND_LEGEND_COLOR, Mark::Box)),
    );
    legend_panel(&legend_area, &entries)?;
    root.present()?;
    Ok(())
}

/// Draw `series` on log–log axes (points with x or y ≤ 0 are left out), `bands` shaded.
pub fn log_log_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    bands: &[Band],
) -> anyhow::Result<()> {
    crate::output::write_with(path, |p| {
        register_font();
        let root = BitMapBackend::new(p, (1000 + LEGEND_W, 650)).into_drawing_area();
        root.fill(&WHITE)?;
        let (plot_area, legend_area) = root.split_horizontally(1000);
        let pos = |v: &f64| *v > 0.0 && v.is_finite();
        // Decades around the data: the linear range's padding would reach below zero.
        let log_range = |vals: Vec<f64>| {
            let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = vals.iter().copied().fold(0.0f64, f64::max);
            if lo.is_finite() && hi > lo {
                (lo / 1.5, hi * 1.5)
            } else {
                (0.1, 10.0)
            }
        };
        let xs: Vec<f64> = series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .filter(pos)
            .collect();
        let ys: Vec<f64> = series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.1))
            .filter(pos)
            .collect();
        let (x0, x1) = log_range(xs);
        let (y0, y1) = log_range(ys);
        // Eight decades of PSD at most: below that lies numerical floor, not ride.
        let y0 = y0.max(y1 * 1e-8);
        let mut chart = ChartBuilder::on(&plot_area)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .label_style(("sans-serif", 15))
            .draw()?;
        let mut entries = Vec::new();
        for b in bands {
            chart.draw_series(std::iter::once(Rectangle::new(
                [(b.from.max(x0), y0), (b.to.min(x1), y1)],
                BAND_COLOR.mix(0.18).filled(),
            )))?;
        }
        let cs = colors(series);
        for (s, c) in series.iter().zip(&cs) {
            chart.draw_series(LineSeries::new(
                s.points.iter().copied().filter(|p| pos(&p.0) && pos(&p.1)),
                c.stroke_width(2),
            ))?;
            entries.push((s.label.clone(), *c, Mark::Line));
        }
        entries.extend(
            bands
                .iter()
                .map(|b| (b.label.clone(), BAND_LEGEND_COLOR, Mark::Box)),
        );
        legend_panel(&legend_area, &entries)?;
        root.present()?;
        Ok(())
    })
}

/// Grouped bar chart: for each category, one bar per series (values as given).
pub fn bar_plot(
    path: &Path,
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[(String, Vec<f64>)],
) -> anyhow::Result<()> {
    crate::output::write_with(path, |p| draw_bars(p, title, y_label, categories, series))
}

fn draw_bars(
    path: &Path,
    title: &str,
    y_label: &str,
    categories: &[String],
    series: &[(String, Vec<f64>)],
) -> anyhow::Result<()> {
    register_font();
    let root = BitMapBackend::new(path, (1200 + LEGEND_W, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let (plot_area, legend_area) = root.split_horizontally(1200);
    // The scale: up to the largest value, but no more than three times the median
    // magnitude (one outlier does not squash every other bar; it is marked with its value).
    let mut mags: Vec<f64> = series
        .iter()
        .flat_map(|s| s.1.iter().map(|v| v.abs()))
        .filter(|v| v.is_finite())
        .collect();
    mags.sort_by(f64::total_cmp);
    let median = mags.get(mags.len() / 2).copied().unwrap_or(1.0);
    let cap = if median > 0.0 {
        3.0 * median
    } else {
        f64::INFINITY
    };
    let ymax = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        .min(cap)
        * 1.15;
    // Negative bars (a correlation, a change) hang below a zero line.
    let ymin = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::min)
        .max(-cap)
        * 1.15;
    let n = categories.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&plot_area)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(90)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..n, ymin..ymax.max(ymin + 1e-9))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(0)
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .draw()?;
    // Category names under their groups, the unit (from " [") on a second line: the
    // mesh's own labels sit at round tick positions, not at the groups' centres.
    let style = TextStyle::from(("sans-serif", 12).into_font()).pos(
        plotters::style::text_anchor::Pos::new(
            plotters::style::text_anchor::HPos::Center,
            plotters::style::text_anchor::VPos::Top,
        ),
    );
    for (i, name) in categories.iter().enumerate() {
        let (px, py) = chart.backend_coord(&(i as f64 + 0.5, ymin));
        let (head, tail) = match name.find(" [") {
            Some(k) => (&name[..k], &name[k + 1..]),
            None => (name.as_str(), ""),
        };
        let mut lines = wrap(head, 16);
        if !tail.is_empty() {
            lines.push(tail.to_string());
        }
        for (line, text) in lines.iter().enumerate() {
            root.draw(&Text::new(
                text.clone(),
                (px, py + 8 + 15 * line as i32),
                style.clone(),
            ))?;
        }
    }
    let k = series.len().max(1) as f64;
    let width = 0.8 / k;
    let mut entries = Vec::new();
    for (j, (label, vals)) in series.iter().enumerate() {
        let [r, g, b] = RUN_COLORS[j % RUN_COLORS.len()];
        let c = RGBColor(r, g, b);
        chart.draw_series(vals.iter().enumerate().filter(|(_, v)| v.is_finite()).map(
            |(i, v)| {
                let x0 = i as f64 + 0.1 + j as f64 * width;
                Rectangle::new(
                    [(x0, 0.0), (x0 + width * 0.95, v.clamp(ymin, ymax))],
                    c.filled(),
                )
            },
        ))?;
        // A bar beyond the scale (an outlier the scale was not stretched for) carries its
        // value at the top.
        for (i, v) in vals
            .iter()
            .enumerate()
            .filter(|(_, v)| **v > ymax || **v < ymin)
        {
            let x = i as f64 + 0.1 + (j as f64 + 0.5) * width;
            let (px, py) = chart.backend_coord(&(x, v.clamp(ymin, ymax)));
            root.draw(&Text::new(
                format!("{v:.0}↑"),
                (px - 12, py - 16),
                ("sans-serif", 13).into_font(),
            ))?;
        }
        entries.push((label.clone(), c, Mark::Box));
    }
    legend_panel(&legend_area, &entries)?;
    root.present()?;
    Ok(())
}

/// Words of `text` in lines of at most `width` characters (a longer word stands alone).
fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for w in text.split_whitespace() {
        match lines.last_mut() {
            Some(l) if l.chars().count() + 1 + w.chars().count() <= width => {
                l.push(' ');
                l.push_str(w);
            }
            _ => lines.push(w.to_string()),
        }
    }
    lines
}

/// Points of each cloud as dots and each line as a polyline, into a PNG at `path` (an
/// objective scatter with its Pareto front drawn through it).
pub fn scatter_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    clouds: &[Series],
    lines: &[Series],
) -> anyhow::Result<()> {
    crate::output::write_with(path, |p| {
        register_font();
        let root = BitMapBackend::new(p, (1000 + LEGEND_W, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let (plot_area, legend_area) = root.split_horizontally(1000);
        let all = || clouds.iter().chain(lines).flat_map(|s| s.points.iter());
        let (x0, x1) = range(all().map(|q| q.0));
        let (y0, y1) = range(all().map(|q| q.1));
        let mut chart = linear_chart(&plot_area, title, x_label, y_label, (x0, x1), (y0, y1), 80)?;
        let mut entries = Vec::new();
        let cs = colors(clouds.iter().chain(lines));
        for (s, c) in clouds.iter().zip(&cs) {
            // One dot per pixel it lands on (a run's 15,000 samples of an F–V loop fall on
            // a few thousand pixels; drawing each was most of the PNG's cost): the same
            // picture but for where dots on one pixel would have stacked their alpha.
            let mut seen = std::collections::HashSet::new();
            let dots: Vec<(f64, f64)> = {
                let area = chart.plotting_area();
                s.points
                    .iter()
                    .filter(|q| q.0.is_finite() && q.1.is_finite())
                    .filter(|q| seen.insert(area.map_coordinate(q)))
                    .copied()
                    .collect()
            };
            chart.draw_series(dots.iter().map(|q| Circle::new(*q, 3, c.mix(0.6).filled())))?;
            entries.push((s.label.clone(), *c, Mark::Dot));
        }
        for (s, c) in lines.iter().zip(&cs[clouds.len()..]) {
            chart.draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))?;
            chart.draw_series(
                s.points
                    .iter()
                    .map(|q| Circle::new(*q, 8, c.stroke_width(2))),
            )?;
            entries.push((s.label.clone(), *c, Mark::Line));
        }
        legend_panel(&legend_area, &entries)?;
        root.present()?;
        Ok(())
    })
}
