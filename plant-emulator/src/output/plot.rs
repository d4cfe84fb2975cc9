//! Line charts with plotters, each written as PNG and SVG.
//!
//! The bitmap backend draws text with `ab_glyph` from a font embedded in the binary
//! (DejaVu Sans, `DejaVuSans.ttf` beside this file; licence in `DejaVuSans-LICENSE.txt`), so
//! axis labels are readable on any machine, with or without system fonts. Long series are
//! reduced to a min/max envelope per pixel column ([`envelope`]) so peaks survive and the SVG
//! stays small.
//!
//! # Why the PNG draws its lines segment by segment
//! plotters' bitmap backend draws a wide polyline as one polygon with mitred joins and no
//! miter limit: at the near-reversals of an envelope (min, max, min, ...) the miters become
//! spikes hundreds of pixels long, which left the axes and crossed the title (Fig. 15a) and
//! scattered dots outside the frame (Fig. 16b). SVG renderers limit miters, so the SVG was
//! clean. The PNG therefore draws each segment as its own two-point line (no joins); every
//! point lies inside the axis ranges, and `tests/plot_raster.rs` checks that no pixel of a series
//! lies outside the plot area. The legend sits in headroom above the data
//! ([`LEGEND_HEADROOM`]), so it never covers a line.

use super::OutputError;
use plotters::{coord::Shift, prelude::*, style::FontStyle};
use std::{
    fs,
    path::{Path, PathBuf},
    sync::Once,
};

const FONT: &[u8] = include_bytes!("DejaVuSans.ttf");
const FONT_FAMILY: &str = "sans-serif";
const SIZE: (u32, u32) = (1200, 520);
/// Points kept per series after envelope reduction.
const MAX_POINTS: usize = 4000;
/// Extra room above the data, as a fraction of the data's span, where the legend sits.
pub const LEGEND_HEADROOM: f64 = 0.35;

/// Series colours in order: none (black), SDC (blue), VIC (red), then green, orange, purple.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(20, 20, 20),
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
];

/// One line of a chart.
#[derive(Debug, Clone)]
pub struct Series<'a> {
    /// Legend entry.
    pub name: String,
    /// Abscissae.
    pub x: &'a [f64],
    /// Ordinates (same length as `x`).
    pub y: &'a [f64],
    /// Colour.
    pub color: RGBColor,
}

/// A labelled point (e.g. the resonance point R of a Campbell diagram).
#[derive(Debug, Clone)]
pub struct Marker {
    /// Abscissa.
    pub x: f64,
    /// Ordinate.
    pub y: f64,
    /// Label drawn beside it.
    pub label: String,
}

/// A chart: title, axis labels with units, series, optional fixed ranges and markers.
#[derive(Debug, Clone, Default)]
pub struct Chart<'a> {
    /// Title (top).
    pub title: String,
    /// X axis label, with unit.
    pub x_label: String,
    /// Y axis label, with unit.
    pub y_label: String,
    /// The lines, drawn in order (later on top).
    pub series: Vec<Series<'a>>,
    /// X range; default: the data's.
    pub x_range: Option<(f64, f64)>,
    /// Y range; default: the data's, with 5 % margin.
    pub y_range: Option<(f64, f64)>,
    /// Labelled points.
    pub markers: Vec<Marker>,
}

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The font is embedded and known good; a failure would only lose text, not data.
        let _ = plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT);
    });
}

/// Reduce `(x, y)` to at most about `max_points` points: per bucket of consecutive samples,
/// its minimum and maximum in time order. Short series are returned unchanged.
pub fn envelope(x: &[f64], y: &[f64], max_points: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let buckets = (max_points / 2).max(1);
    if n <= max_points {
        return x.iter().zip(y).map(|(a, b)| (*a, *b)).collect();
    }
    let mut out = Vec::with_capacity(2 * buckets + 2);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (a, c) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[a], y[a]));
        if c != a {
            out.push((x[c], y[c]));
        }
    }
    out
}

fn data_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    (lo, hi)
}

/// The plot area in pixels (`x` and `y` ranges, end exclusive), as drawn.
pub type PlotArea = (std::ops::Range<i32>, std::ops::Range<i32>);

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &Chart<'_>,
    points: &[Vec<(f64, f64)>],
    segments: bool,
) -> Result<PlotArea, String> {
    let e = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    root.fill(&WHITE).map_err(e)?;
    let (x0, x1) = chart
        .x_range
        .unwrap_or_else(|| data_range(points.iter().flatten().map(|p| p.0)));
    let (y0, y1) = chart.y_range.unwrap_or_else(|| {
        let (a, b) = data_range(points.iter().flatten().map(|p| p.1));
        let m = 0.05 * (b - a);
        let legend = if chart.series.is_empty() {
            0.0
        } else {
            LEGEND_HEADROOM * (b - a)
        };
        (a - m, b + m + legend)
    });
    let mut c = ChartBuilder::on(root)
        .caption(&chart.title, (FONT_FAMILY, 24))
        .margin(14)
        .x_label_area_size(50)
        .y_label_area_size(80)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(e)?;
    c.configure_mesh()
        .x_desc(&chart.x_label)
        .y_desc(&chart.y_label)
        .label_style((FONT_FAMILY, 16))
        .axis_desc_style((FONT_FAMILY, 18))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(e)?;
    let area = c.plotting_area().get_pixel_range();
    for (s, pts) in chart.series.iter().zip(points) {
        let color = s.color;
        let style = color.stroke_width(2);
        let drawn = if segments {
            c.draw_series(
                pts.windows(2)
                    .map(move |w| PathElement::new(vec![w[0], w[1]], style)),
            )
        } else {
            c.draw_series(LineSeries::new(pts.iter().copied(), style))
        };
        drawn
            .map_err(e)?
            .label(s.name.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
    }
    for m in &chart.markers {
        c.draw_series(std::iter::once(Circle::new((m.x, m.y), 6, BLACK.filled())))
            .map_err(e)?;
        c.draw_series(std::iter::once(Text::new(
            m.label.clone(),
            (m.x, m.y),
            (FONT_FAMILY, 18).into_font().color(&BLACK),
        )))
        .map_err(e)?;
    }
    if !chart.series.is_empty() {
        c.configure_series_labels()
            .label_font((FONT_FAMILY, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(e)?;
    }
    root.present().map_err(e)?;
    Ok(area)
}

/// A chart rasterised in memory as the PNG draws it: RGB bytes, row by row.
#[derive(Debug, Clone)]
pub struct Raster {
    /// Width, px.
    pub width: u32,
    /// Height, px.
    pub height: u32,
    /// `width × height × 3` bytes, RGB.
    pub rgb: Vec<u8>,
    /// The plot area (inside the axes), px.
    pub plot_area: PlotArea,
}

/// Rasterise `chart` exactly as [`write_chart`] draws its PNG.
///
/// # Errors
/// The plotting backend's message.
pub fn rasterise(chart: &Chart<'_>) -> Result<Raster, String> {
    register_font();
    let points = reduced(chart);
    let mut rgb = vec![0u8; (SIZE.0 * SIZE.1 * 3) as usize];
    let plot_area = {
        let root = BitMapBackend::with_buffer(&mut rgb, SIZE).into_drawing_area();
        draw(&root, chart, &points, true)?
    };
    Ok(Raster {
        width: SIZE.0,
        height: SIZE.1,
        rgb,
        plot_area,
    })
}

fn reduced(chart: &Chart<'_>) -> Vec<Vec<(f64, f64)>> {
    chart
        .series
        .iter()
        .map(|s| envelope(s.x, s.y, MAX_POINTS))
        .collect()
}

/// Draw `chart` into `<stem>.png` and `<stem>.svg` (each written to a temporary name and
/// renamed when complete). Returns the two paths.
pub fn write_chart(stem: &Path, chart: &Chart<'_>) -> Result<Vec<PathBuf>, OutputError> {
    register_font();
    let points = reduced(chart);
    let mut written = Vec::new();
    for ext in ["png", "svg"] {
        let path = stem.with_extension(ext);
        // Keep the real extension last: the bitmap encoder picks the format from it.
        let tmp = stem.with_extension(format!("tmp.{ext}"));
        let plot_err = |message: String| OutputError::Plot {
            path: path.clone(),
            message,
        };
        if ext == "png" {
            let root = BitMapBackend::new(&tmp, SIZE).into_drawing_area();
            draw(&root, chart, &points, true).map_err(plot_err)?;
        } else {
            let root = SVGBackend::new(&tmp, SIZE).into_drawing_area();
            draw(&root, chart, &points, false).map_err(plot_err)?;
        }
        fs::rename(&tmp, &path).map_err(|source| OutputError::Io {
            path: path.clone(),
            source,
        })?;
        written.push(path);
    }
    Ok(written)
}
