//! PNG line plots (plotters, bitmap backend, with the DejaVu Sans font embedded so that
//! no system font is needed).

use std::path::Path;
use std::sync::Once;

use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

/// One named curve.
pub struct Series {
    /// Legend label.
    pub label: String,
    /// Points.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A curve from a label and points.
    pub fn new(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
        }
    }
}

/// A vertical band to shade (e.g. the bypass groove span).
pub struct Band {
    /// Lower x.
    pub from: f64,
    /// Upper x.
    pub to: f64,
    /// Legend label.
    pub label: String,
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

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The legend box every plot uses.
fn draw_legend<'b>(chart: &mut Chart<'b, 'b>) -> anyhow::Result<()> {
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 15))
        .draw()?;
    Ok(())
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
    let root = BitMapBackend::new(path, (1000, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let (x0, x1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y0, y1) = range(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 24))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 15))
        .draw()?;
    for b in bands {
        let style = RGBColor(120, 200, 120).mix(0.18).filled();
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(b.from, y0), (b.to, y1)],
                style,
            )))?
            .label(b.label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], style));
    }
    for (i, s) in series.iter().enumerate() {
        let c = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))?
            .label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    draw_legend(&mut chart)?;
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
        let root = BitMapBackend::new(p, (1000, 650)).into_drawing_area();
        root.fill(&WHITE)?;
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
        let mut chart = ChartBuilder::on(&root)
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
        for b in bands {
            let style = RGBColor(120, 200, 120).mix(0.18).filled();
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(b.from.max(x0), y0), (b.to.min(x1), y1)],
                    style,
                )))?
                .label(b.label.clone())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], style));
        }
        for (i, s) in series.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(
                    s.points.iter().copied().filter(|p| pos(&p.0) && pos(&p.1)),
                    c.stroke_width(2),
                ))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 15))
            .draw()?;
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
    let root = BitMapBackend::new(path, (1200, 650)).into_drawing_area();
    root.fill(&WHITE)?;
    let ymax = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max)
        * 1.15;
    // Negative bars (a correlation, a change) hang below a zero line.
    let ymin = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::min)
        * 1.15;
    let n = categories.len().max(1) as f64;
    let mut chart = ChartBuilder::on(&root)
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
    for (j, (label, vals)) in series.iter().enumerate() {
        let c = COLORS[j % COLORS.len()];
        chart
            .draw_series(
                vals.iter()
                    .enumerate()
                    .filter(|(_, v)| v.is_finite())
                    .map(|(i, v)| {
                        let x0 = i as f64 + 0.1 + j as f64 * width;
                        Rectangle::new([(x0, 0.0), (x0 + width * 0.95, *v)], c.filled())
                    }),
            )?
            .label(label.clone())
            .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], c.filled()));
    }
    draw_legend(&mut chart)?;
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
        let root = BitMapBackend::new(p, (1000, 700)).into_drawing_area();
        root.fill(&WHITE)?;
        let all = || clouds.iter().chain(lines).flat_map(|s| s.points.iter());
        let (x0, x1) = range(all().map(|q| q.0));
        let (y0, y1) = range(all().map(|q| q.1));
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 24))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .label_style(("sans-serif", 15))
            .draw()?;
        for (i, s) in clouds.iter().enumerate() {
            let c = COLORS[i % COLORS.len()];
            chart
                .draw_series(
                    s.points
                        .iter()
                        .filter(|q| q.0.is_finite() && q.1.is_finite())
                        .map(|q| Circle::new(*q, 5, c.mix(0.75).filled())),
                )?
                .label(s.label.clone())
                .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        }
        for (i, s) in lines.iter().enumerate() {
            let c = COLORS[(i + clouds.len()) % COLORS.len()];
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), c.stroke_width(2)))?
                .label(s.label.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
            chart.draw_series(
                s.points
                    .iter()
                    .map(|q| Circle::new(*q, 8, c.stroke_width(2))),
            )?;
        }
        draw_legend(&mut chart)?;
        root.present()?;
        Ok(())
    })
}
