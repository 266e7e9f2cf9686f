//! Plots as PNG with plotters: axes with units, legends, linear or log scales.
//!
//! Text is drawn with DejaVu Sans, embedded in the binary by the `dejavu`
//! crate and registered with plotters on first use: nothing is loaded at run time.

use plotters::coord::combinators::IntoLogRange;
use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::OnceLock;

use crate::Failure;

/// Line colours, in order (colour-blind safe, Okabe-Ito).
pub const COLORS: [RGBColor; 6] = [
    RGBColor(213, 94, 0),
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
];

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Scale {
    Linear,
    Log,
}

/// One data series of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    pub name: String,
    pub color: RGBColor,
    pub points: Vec<(f64, f64)>,
    /// Draw a marker at each point.
    pub markers: bool,
    /// Vertical bars `(x, low, high)`: the spread around each point.
    pub bars: Vec<(f64, f64, f64)>,
}

impl Series {
    pub fn line(name: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Series {
        Series { name: name.into(), color, points, markers: false, bars: Vec::new() }
    }
    pub fn with_markers(mut self) -> Series {
        self.markers = true;
        self
    }
}

/// A reference line across the panel, dashed, with a legend entry.
#[derive(Debug, Clone)]
pub struct Rule {
    pub label: String,
    /// Vertical (at an x value) or horizontal (at a y value).
    pub vertical: bool,
    pub at: f64,
}

#[derive(Debug, Clone)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub x_scale: Scale,
    pub y_scale: Scale,
    pub series: Vec<Series>,
    pub rules: Vec<Rule>,
    /// On a log y axis, values at or below this are drawn at it (they are 0 or tiny).
    pub y_floor: Option<f64>,
    /// Where the legend goes.
    pub legend: SeriesLabelPosition,
    /// The x axis range, if not fitted to the data.
    pub x_range: Option<(f64, f64)>,
    /// The y axis range, if not fitted to the data.
    pub y_range: Option<(f64, f64)>,
}

impl Panel {
    pub fn new(title: impl Into<String>, x_label: impl Into<String>, y_label: impl Into<String>) -> Panel {
        Panel {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
            series: Vec::new(),
            rules: Vec::new(),
            y_floor: None,
            legend: SeriesLabelPosition::UpperRight,
            x_range: None,
            y_range: None,
        }
    }
}

static FONT: OnceLock<Result<(), String>> = OnceLock::new();

/// Registers the embedded DejaVu Sans as plotters' "sans-serif".
fn register_font() -> Result<(), Failure> {
    FONT.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "the embedded DejaVu Sans font did not parse".to_string())
    })
    .clone()
    .map_err(|e| Failure::Run(format!("{e}\n  fix: this is a bug in tela's build; rebuild tela-cli")))
}

/// Draws `panels` side by side into the PNG at `path`, `size` pixels in all.
pub fn draw(path: &Path, size: (u32, u32), panels: &[Panel]) -> Result<(), Failure> {
    register_font()?;
    let fail = |e: String| {
        Failure::Run(format!(
            "cannot draw the plot `{}`: {e}\n  fix: check that the output directory is writable",
            path.display()
        ))
    };
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| fail(e.to_string()))?;
    let areas = root.split_evenly((1, panels.len().max(1)));
    for (area, p) in areas.iter().zip(panels) {
        let (x0, x1) = extent(p, true);
        let (y0, y1) = extent(p, false);
        let r = match (p.x_scale, p.y_scale) {
            (Scale::Linear, Scale::Linear) => panel(area, p, x0..x1, y0..y1),
            (Scale::Log, Scale::Linear) => panel(area, p, (x0..x1).log_scale(), y0..y1),
            (Scale::Linear, Scale::Log) => panel(area, p, x0..x1, (y0..y1).log_scale()),
            (Scale::Log, Scale::Log) => panel(area, p, (x0..x1).log_scale(), (y0..y1).log_scale()),
        };
        r.map_err(fail)?;
    }
    root.present().map_err(|e| fail(e.to_string()))
}

/// The value a point is drawn at on the y axis (floored on a log axis).
fn y_of(p: &Panel, y: f64) -> f64 {
    match (p.y_scale, p.y_floor) {
        (Scale::Log, Some(f)) => y.max(f),
        _ => y,
    }
}

/// The axis range that holds every point (and rule) of the panel.
fn extent(p: &Panel, x_axis: bool) -> (f64, f64) {
    let scale = if x_axis { p.x_scale } else { p.y_scale };
    if let Some(r) = if x_axis { p.x_range } else { p.y_range } {
        return r;
    }
    let mut vals: Vec<f64> = Vec::new();
    for s in &p.series {
        for &(x, y) in &s.points {
            vals.push(if x_axis { x } else { y_of(p, y) });
        }
        if !x_axis {
            for &(_, lo, hi) in &s.bars {
                vals.extend([y_of(p, lo), y_of(p, hi)]);
            }
        }
    }
    for r in &p.rules {
        if r.vertical == x_axis {
            vals.push(r.at);
        }
    }
    if !x_axis {
        vals.extend(p.y_floor.filter(|_| scale == Scale::Log));
    }
    let vals: Vec<f64> = vals.into_iter().filter(|v| v.is_finite() && (scale == Scale::Linear || *v > 0.0)).collect();
    let lo = vals.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = vals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() || !hi.is_finite() {
        return if scale == Scale::Log { (1e-6, 1.0) } else { (0.0, 1.0) };
    }
    match scale {
        Scale::Log => (10f64.powf(lo.log10().floor()), 10f64.powf((hi.log10() + 1e-9).ceil()).max(lo * 10.0)),
        Scale::Linear => {
            let lo = if lo >= 0.0 && !x_axis { 0.0 } else { lo };
            let span = if hi > lo { hi - lo } else { hi.abs().max(1.0) };
            let pad = if x_axis { 0.0 } else { 0.08 * span };
            (lo - if lo == 0.0 { 0.0 } else { pad }, hi + pad.max(if hi == lo { span } else { 0.0 }))
        }
    }
}

fn label(v: f64, scale: Scale) -> String {
    match scale {
        Scale::Log => format!("{v:.0e}"),
        Scale::Linear => {
            let a = v.abs();
            if a != 0.0 && !(1e-3..1e5).contains(&a) {
                format!("{v:.1e}")
            } else {
                let s = format!("{v:.4}");
                let s = s.trim_end_matches('0').trim_end_matches('.');
                if s == "-0" {
                    "0".into()
                } else {
                    s.to_string()
                }
            }
        }
    }
}

fn panel<X, Y>(area: &DrawingArea<BitMapBackend<'_>, Shift>, p: &Panel, x: X, y: Y) -> Result<(), String>
where
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .caption(&p.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(48)
        .y_label_area_size(78)
        .build_cartesian_2d(x, y)
        .map_err(|e| err(&e))?;
    let (xs, ys) = (p.x_scale, p.y_scale);
    chart
        .configure_mesh()
        .x_desc(&p.x_label)
        .y_desc(&p.y_label)
        .x_label_formatter(&|v| label(*v, xs))
        .y_label_formatter(&|v| label(*v, ys))
        .label_style(("sans-serif", 15))
        .axis_desc_style(("sans-serif", 17))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| err(&e))?;
    let (xr, yr) = (chart.x_range(), chart.y_range());
    for s in &p.series {
        let color = s.color;
        let pts: Vec<(f64, f64)> = s.points.iter().map(|&(x, y)| (x, y_of(p, y))).collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(s.name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(3)));
        if s.markers {
            chart.draw_series(pts.iter().map(|&q| Circle::new(q, 4, color.filled()))).map_err(|e| err(&e))?;
        }
        for &(bx, lo, hi) in &s.bars {
            let (lo, hi) = (y_of(p, lo), y_of(p, hi));
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(bx, lo), (bx, hi)], color.stroke_width(2))))
                .map_err(|e| err(&e))?;
        }
    }
    for (k, r) in p.rules.iter().enumerate() {
        let color = RGBColor(90, 90, 90).mix(if k % 2 == 0 { 0.9 } else { 0.55 }).to_rgba();
        let line =
            if r.vertical { vec![(r.at, yr.start), (r.at, yr.end)] } else { vec![(xr.start, r.at), (xr.end, r.at)] };
        chart
            .draw_series(DashedLineSeries::new(line, 8, 6, color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(r.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .position(p.legend.clone())
        .label_font(("sans-serif", 15))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK.mix(0.4))
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}
