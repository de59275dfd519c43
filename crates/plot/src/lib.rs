//! Line charts written as SVG or PNG, for hydrosteer's tables and reports.
//!
//! This is the only module of the project that names `plotters`. A [`Chart`] is plain data
//! (title, axis labels, named series of points); [`write_chart`] and [`write_panels`] render
//! it to a file whose extension (`.svg` or `.png`) picks the format. Text is drawn with the
//! DejaVu Sans font shipped in `assets/`, so rendering needs no system font library.
//! PNG text is drawn by [`png_text`], which mends plotters' bitmap glyph placement.
//! Files are written atomically: a temporary file in the target folder, renamed when complete.
#![warn(missing_docs)]

use plotters::coord::Shift;
use plotters::element::MultiLineText;
use plotters::prelude::*;
use plotters_backend::{BackendCoord, DrawingErrorKind};
use std::path::Path;
use std::sync::Once;

mod png_text;

/// Why a chart could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The file name ends neither in `.svg` nor in `.png`.
    #[error("{0}: a chart is written as .svg or .png; choose one of those extensions")]
    UnknownFormat(String),
    /// The chart has nothing to draw.
    #[error("{0}: the chart '{1}' has no finite points to draw")]
    Empty(String, String),
    /// Rendering or writing failed.
    #[error("{0}: {1}")]
    Write(String, String),
}

/// One named line of a chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Name in the legend.
    pub label: String,
    /// Points `(x, y)`; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
    /// Drawn dashed (measured data, a baseline, a reference).
    pub dashed: bool,
}

/// A line chart: a title, two axis labels (with units) and any number of series.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title above the plot.
    pub title: String,
    /// Label of the horizontal axis, with its unit.
    pub x_label: String,
    /// Label of the vertical axis, with its unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// The vertical axis reaches zero: for a quantity whose size, not only its ripple, is the
    /// point (a displacement rate of 9500 ± 200 mm³/rad otherwise fills the panel with ripple).
    pub y_from_zero: bool,
}

impl Chart {
    /// An empty chart.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Chart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            y_from_zero: false,
        }
    }

    /// Make the vertical axis reach zero ([`Chart::y_from_zero`]).
    pub fn y_from_zero(mut self) -> Self {
        self.y_from_zero = true;
        self
    }

    /// Add a solid line.
    pub fn line(mut self, label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.series.push(Series {
            label: label.into(),
            points,
            dashed: false,
        });
        self
    }

    /// Add a dashed line.
    pub fn dashed_line(mut self, label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        self.series.push(Series {
            label: label.into(),
            points,
            dashed: true,
        });
        self
    }

    /// Bounds of all finite points, padded by 5 % so lines do not sit on the frame.
    fn bounds(&self) -> Option<((f64, f64), (f64, f64))> {
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter())
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let mut b: Option<(f64, f64, f64, f64)> = None;
        for &(x, y) in pts {
            b = Some(match b {
                None => (x, x, y, y),
                Some((x0, x1, y0, y1)) => (x0.min(x), x1.max(x), y0.min(y), y1.max(y)),
            });
        }
        let (x0, x1, mut y0, mut y1) = b?;
        if self.y_from_zero {
            (y0, y1) = (y0.min(0.0), y1.max(0.0));
        }
        let pad = |lo: f64, hi: f64| {
            let span = hi - lo;
            let p = if span > 0.0 {
                0.05 * span
            } else {
                lo.abs().max(1.0) * 0.05
            };
            (lo - p, hi + p)
        };
        Some((pad(x0, x1), pad(y0, y1)))
    }
}

/// A palette that stays readable with many series and in grey print.
const COLOURS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

const FONT: &str = "sans-serif";
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

fn register_font() {
    REGISTER.call_once(|| {
        // The font ships with the crate; failure would be a corrupt checkout, and a chart
        // without text is still drawn.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES);
    });
}

/// Tick labels for an axis from `lo` to `hi`: as many decimals as the tick spacing (about a
/// tenth of the range) needs, and never "-0.0" for a tick that is zero but for round-off.
fn tick_label(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let step = ((hi - lo).abs() / 10.0).max(f64::MIN_POSITIVE);
    let decimals = (-step.log10().floor()).clamp(0.0, 12.0) as usize;
    let zero = 1e-9 * step;
    move |v: &f64| {
        let v = if v.abs() < zero { 0.0 } else { *v };
        let text = format!("{v:.decimals$}");
        // a small negative that rounds to zero at this precision
        if text
            .trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            text.trim_start_matches('-').to_string()
        } else {
            text
        }
    }
}

/// A corner of the plot area, for the legend.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Corner {
    UpperRight,
    UpperLeft,
    LowerRight,
    LowerLeft,
}

impl Corner {
    fn position(self) -> SeriesLabelPosition {
        match self {
            Corner::UpperRight => SeriesLabelPosition::UpperRight,
            Corner::UpperLeft => SeriesLabelPosition::UpperLeft,
            Corner::LowerRight => SeriesLabelPosition::LowerRight,
            Corner::LowerLeft => SeriesLabelPosition::LowerLeft,
        }
    }
}

/// Where a chart's legend goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Placement {
    /// In a corner of the plot area, which it hides nothing of.
    Corner(Corner),
    /// In a strip to the right of the plot area: every corner's box would hide line points.
    Outside,
}

// The legend as plotters' series labels lay it out: 13 px text, a 30 px column for the key, a
// 10 px margin round the text, the box inset 5 px from the plot area's corner.
const LEGEND_FONT_PX: u32 = 13;
const LEGEND_KEY_PX: i32 = 30;
const LEGEND_MARGIN_PX: i32 = 10;
const LEGEND_INSET_PX: i32 = 5;
/// Between the plot area's right edge and a legend outside it.
const LEGEND_GAP_PX: i32 = 10;
// Around the plot area, as `draw` builds it.
const PANEL_MARGIN_PX: i32 = 12;
const X_LABEL_AREA_PX: i32 = 40;
const Y_LABEL_AREA_PX: i32 = 64;

/// The legend's entries: the labelled series that have a point to draw (plotters lists a
/// series when its first piece is drawn), with their index for the colour.
fn legend_entries(chart: &Chart) -> Vec<(usize, &Series)> {
    chart
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| {
            !s.label.is_empty() && s.points.iter().any(|(x, y)| x.is_finite() && y.is_finite())
        })
        .collect()
}

/// Width and height in pixels of `text` in the legend's font; a rough 7 px a character if
/// the font cannot lay it out.
fn legend_text_size(text: &str) -> (i32, i32) {
    match (FONT, LEGEND_FONT_PX).into_font().box_size(text) {
        Ok((w, h)) => (w as i32, h as i32),
        Err(_) => (7 * text.chars().count() as i32, LEGEND_FONT_PX as i32),
    }
}

/// Width and height in pixels of the text block of `lines` as plotters' multi-line text lays
/// it out (line pitch 1.25 × the font size).
fn legend_block_size(lines: &[String]) -> (i32, i32) {
    let pitch = f64::from(LEGEND_FONT_PX) * 1.25;
    let (mut w, mut h) = (0, 0);
    for (k, line) in lines.iter().enumerate() {
        let (dx, dy) = legend_text_size(line);
        w = w.max(dx);
        h = h.max((k as f64 * pitch).round() as i32 + dy);
    }
    (w, h)
}

/// Where the legend goes on a plot area of `plot_px` pixels: the corner whose box (the size
/// plotters draws it, from the labels measured in the font) holds the fewest line points, each
/// segment sampled at eight points so that a sparse line crossing the box counts too; ties keep
/// the first of upper right, upper left, lower right, lower left. If even that corner's box
/// would hide a point, outside the plot area: a legend must not hide data.
fn legend_placement(
    chart: &Chart,
    bounds: ((f64, f64), (f64, f64)),
    plot_px: (i32, i32),
) -> Placement {
    let labels: Vec<String> = legend_entries(chart)
        .iter()
        .map(|(_, s)| s.label.clone())
        .collect();
    if labels.is_empty() {
        return Placement::Corner(Corner::UpperRight);
    }
    let (text_w, text_h) = legend_block_size(&labels);
    let box_px = (
        text_w + LEGEND_KEY_PX + 2 * LEGEND_MARGIN_PX + LEGEND_INSET_PX,
        text_h + 2 * LEGEND_MARGIN_PX + LEGEND_INSET_PX,
    );
    let fraction = |b: i32, p: i32| (f64::from(b) / f64::from(p.max(1))).min(1.0);
    let count = legend_counts(
        chart,
        bounds,
        (fraction(box_px.0, plot_px.0), fraction(box_px.1, plot_px.1)),
    );
    let best = (0..4).min_by_key(|&k| (count[k], k)).unwrap_or(0);
    if count[best] == 0 {
        Placement::Corner(CORNERS[best])
    } else {
        Placement::Outside
    }
}

const CORNERS: [Corner; 4] = [
    Corner::UpperRight,
    Corner::UpperLeft,
    Corner::LowerRight,
    Corner::LowerLeft,
];

/// Line points (segments sampled) inside a legend box of `(w, h)` (fractions of the plot
/// area's width and height) at each of [`CORNERS`].
fn legend_counts(
    chart: &Chart,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    (w, h): (f64, f64),
) -> [usize; 4] {
    let (sx, sy) = (
        (x1 - x0).max(f64::MIN_POSITIVE),
        (y1 - y0).max(f64::MIN_POSITIVE),
    );
    let inside = |c: Corner, u: f64, v: f64| match c {
        Corner::UpperRight => u > 1.0 - w && v > 1.0 - h,
        Corner::UpperLeft => u < w && v > 1.0 - h,
        Corner::LowerRight => u > 1.0 - w && v < h,
        Corner::LowerLeft => u < w && v < h,
    };
    let mut count = [0usize; 4];
    let mut add = |u: f64, v: f64| {
        for (k, c) in CORNERS.iter().enumerate() {
            count[k] += usize::from(inside(*c, u, v));
        }
    };
    for s in &chart.series {
        // a non-finite point breaks the line (as `draw` draws it): no segment across the gap
        let mut prev: Option<(f64, f64)> = None;
        for &(x, y) in &s.points {
            if !(x.is_finite() && y.is_finite()) {
                prev = None;
                continue;
            }
            let (u, v) = ((x - x0) / sx, (y - y0) / sy);
            match prev {
                None => add(u, v),
                Some((pu, pv)) => {
                    for j in 1..=8 {
                        let f = j as f64 / 8.0;
                        add(pu + f * (u - pu), pv + f * (v - pv));
                    }
                }
            }
            prev = Some((u, v));
        }
    }
    count
}

/// A legend laid out for the strip to the right of the plot area.
#[derive(Debug)]
struct OutsideLegend {
    /// Text lines, top to bottom; a wrapped label's further lines are indented.
    lines: Vec<String>,
    /// For each entry: its first line, its series' index (the colour) and whether dashed.
    keys: Vec<(usize, usize, bool)>,
    /// The box, in pixels.
    box_px: (i32, i32),
}

impl OutsideLegend {
    /// The strip it needs beside the plot area: the gap and the box.
    fn strip_px(&self) -> i32 {
        LEGEND_GAP_PX + self.box_px.0
    }
}

/// The legend for a strip beside a plot area of `plot_height_px`, in a panel `panel_width_px`
/// wide: the box as wide as the longest label, but the strip at most a third of the panel (a
/// longer label is wrapped at its spaces), or half of it if the wrapped lines would be taller
/// than the plot area.
fn outside_legend(chart: &Chart, panel_width_px: i32, plot_height_px: i32) -> OutsideLegend {
    let entries = legend_entries(chart);
    let fixed = LEGEND_GAP_PX + LEGEND_KEY_PX + 2 * LEGEND_MARGIN_PX;
    let lay_out = |share: i32| {
        let text_max = panel_width_px / share - fixed;
        let (mut lines, mut keys) = (Vec::new(), Vec::new());
        for (i, s) in &entries {
            keys.push((lines.len(), *i, s.dashed));
            lines.extend(wrap_label(&s.label, text_max));
        }
        let (w, h) = legend_block_size(&lines);
        OutsideLegend {
            lines,
            keys,
            box_px: (
                w + LEGEND_KEY_PX + 2 * LEGEND_MARGIN_PX,
                h + 2 * LEGEND_MARGIN_PX,
            ),
        }
    };
    let narrow = lay_out(3);
    if narrow.box_px.1 <= plot_height_px {
        narrow
    } else {
        lay_out(2)
    }
}

/// `label` in lines at most `max_px` wide, broken at spaces (a word wider than that keeps a
/// line of its own); lines after the first are indented so that entries stay apart.
fn wrap_label(label: &str, max_px: i32) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in label.split(' ').filter(|w| !w.is_empty()) {
        let indent = if lines.is_empty() { "" } else { "   " };
        let candidate = if line.is_empty() {
            format!("{indent}{word}")
        } else {
            format!("{line} {word}")
        };
        if line.is_empty() || legend_text_size(&candidate).0 <= max_px {
            line = candidate;
        } else {
            lines.push(std::mem::take(&mut line));
            line = format!("   {word}");
        }
    }
    if !line.is_empty() || lines.is_empty() {
        lines.push(line);
    }
    lines
}

/// The legend key's two pieces, offsets from its anchor, drawn as the line is: two dashes for a
/// dashed series; a solid key is one piece drawn twice.
fn key_pieces(dashed: bool) -> [[(i32, i32); 2]; 2] {
    if dashed {
        [[(0, 0), (7, 0)], [(11, 0), (18, 0)]]
    } else {
        [[(0, 0), (18, 0)], [(0, 0), (18, 0)]]
    }
}

/// Draw `legend` in `strip` (the area to the right of the plot area, its top the plot area's
/// top), in the style of plotters' series labels.
fn draw_outside_legend<DB: DrawingBackend>(
    strip: &DrawingArea<DB, Shift>,
    legend: &OutsideLegend,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (x0, y0) = (LEGEND_GAP_PX, 0);
    let corners = [(x0, y0), (x0 + legend.box_px.0, y0 + legend.box_px.1)];
    strip.draw(&Rectangle::new(corners, WHITE.filled()))?;
    strip.draw(&Rectangle::new(corners, BLACK))?;
    let mut text = MultiLineText::<BackendCoord, &str>::new(
        (x0 + LEGEND_KEY_PX + LEGEND_MARGIN_PX, y0 + LEGEND_MARGIN_PX),
        (FONT, LEGEND_FONT_PX),
    );
    for line in &legend.lines {
        text.push_line(line.as_str());
    }
    strip.draw(&text)?;
    let boxes = text.compute_line_layout().map_err(|e| {
        DrawingAreaErrorKind::BackendError(DrawingErrorKind::FontError(Box::new(e)))
    })?;
    for &(line, series, dashed) in &legend.keys {
        let ((_, top), (_, bottom)) = boxes[line];
        let (x, y) = (x0 + LEGEND_MARGIN_PX, (top + bottom) / 2);
        let key = ShapeStyle::from(&COLOURS[series % COLOURS.len()]).stroke_width(2);
        for piece in key_pieces(dashed) {
            let at = |(dx, dy): (i32, i32)| (x + dx, y + dy);
            strip.draw(&PathElement::new(vec![at(piece[0]), at(piece[1])], key))?;
        }
    }
    Ok(())
}

fn draw<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    name: &str,
) -> Result<(), PlotError>
where
    DB::ErrorType: 'static,
{
    let err = |e: &dyn std::fmt::Display| PlotError::Write(name.to_string(), e.to_string());
    let ((x0, x1), (y0, y1)) = chart
        .bounds()
        .ok_or_else(|| PlotError::Empty(name.to_string(), chart.title.clone()))?;
    // What ChartBuilder's margin and caption do, done here so that the title stays centred on
    // the whole panel when a legend strip takes the right of it.
    let m = PANEL_MARGIN_PX;
    let panel = area
        .margin(m, m, m, m)
        .titled(&chart.title, (FONT, 20))
        .map_err(|e| err(&e))?;
    let (w, h) = panel.dim_in_pixel();
    let (w, h) = (w as i32, h as i32);
    let plot_px = (w - Y_LABEL_AREA_PX, h - X_LABEL_AREA_PX);
    let placement = legend_placement(chart, ((x0, x1), (y0, y1)), plot_px);
    let outside = (placement == Placement::Outside).then(|| outside_legend(chart, w, plot_px.1));
    let (plot_area, strip) = match &outside {
        // the plot area gives up the strip, rather than the legend hiding lines
        Some(legend) => {
            let (left, right) = panel.split_horizontally(w - legend.strip_px());
            (left, Some(right))
        }
        None => (panel, None),
    };
    let mut ctx = ChartBuilder::on(&plot_area)
        .x_label_area_size(X_LABEL_AREA_PX)
        .y_label_area_size(Y_LABEL_AREA_PX)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| err(&e))?;
    let (x_tick, y_tick) = (tick_label(x0, x1), tick_label(y0, y1));
    ctx.configure_mesh()
        .x_label_formatter(&x_tick)
        .y_label_formatter(&y_tick)
        .x_desc(chart.x_label.as_str())
        .y_desc(chart.y_label.as_str())
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 15))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| err(&e))?;
    for (i, s) in chart.series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let style = ShapeStyle::from(&colour).stroke_width(2);
        // Non-finite points split a line into separate runs rather than being joined over.
        let mut runs: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
        for &(x, y) in &s.points {
            if x.is_finite() && y.is_finite() {
                runs.last_mut().expect("runs is never empty").push((x, y));
            } else if !runs.last().expect("runs is never empty").is_empty() {
                runs.push(Vec::new());
            }
        }
        let mut first = true;
        for run in runs.into_iter().filter(|r| !r.is_empty()) {
            let anno = if s.dashed {
                ctx.draw_series(DashedLineSeries::new(run, 8, 5, style))
                    .map_err(|e| err(&e))?
            } else {
                ctx.draw_series(LineSeries::new(run, style))
                    .map_err(|e| err(&e))?
            };
            if first && !s.label.is_empty() {
                let pieces = key_pieces(s.dashed);
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    let key = ShapeStyle::from(&colour).stroke_width(2);
                    EmptyElement::at((x, y))
                        + PathElement::new(pieces[0].to_vec(), key)
                        + PathElement::new(pieces[1].to_vec(), key)
                });
            }
            first = false;
        }
    }
    match (placement, strip, outside) {
        (Placement::Outside, Some(strip), Some(legend)) => {
            draw_outside_legend(&strip, &legend).map_err(|e| err(&e))?;
        }
        (Placement::Corner(corner), ..) if !legend_entries(chart).is_empty() => {
            ctx.configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, LEGEND_FONT_PX))
                .position(corner.position())
                .draw()
                .map_err(|e| err(&e))?;
        }
        _ => {}
    }
    Ok(())
}

/// Write one chart to `path` (`.svg` or `.png`), 900 × 560 pixels.
pub fn write_chart(path: &Path, chart: &Chart) -> Result<(), PlotError> {
    write_panels(path, std::slice::from_ref(chart), 1)
}

/// Write several charts as a grid with `columns` columns (each panel 900 × 560 pixels).
pub fn write_panels(path: &Path, charts: &[Chart], columns: usize) -> Result<(), PlotError> {
    register_font();
    let name = path.display().to_string();
    let columns = columns.max(1).min(charts.len().max(1));
    let rows = charts.len().div_ceil(columns).max(1);
    let size = (900 * columns as u32, 560 * rows as u32);
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    let werr = |e: &dyn std::fmt::Display| PlotError::Write(name.clone(), e.to_string());
    // Everything that can be known wrong is checked before the folder is made, so a failed
    // picture leaves nothing behind (not even an empty output folder).
    if !matches!(ext.as_deref(), Some("svg" | "png")) {
        return Err(PlotError::UnknownFormat(name));
    }
    if let Some(empty) = charts.iter().find(|c| c.bounds().is_none()) {
        return Err(PlotError::Empty(name, empty.title.clone()));
    }
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).map_err(|e| werr(&e))?;
    match ext.as_deref() {
        Some("svg") => {
            let mut svg = String::new();
            {
                let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| werr(&e))?;
                for (panel, chart) in root.split_evenly((rows, columns)).iter().zip(charts) {
                    draw(panel, chart, &name)?;
                }
                root.present().map_err(|e| werr(&e))?;
            }
            let tmp = tempfile::Builder::new()
                .prefix(".hydrosteer-")
                .suffix(".svg")
                .tempfile_in(dir)
                .map_err(|e| werr(&e))?;
            std::fs::write(tmp.path(), svg).map_err(|e| werr(&e))?;
            set_readable(tmp.as_file());
            tmp.persist(path).map_err(|e| werr(&e.error))?;
        }
        Some("png") => {
            // The PNG encoder writes to a path; render to a temporary name, then rename.
            let tmp = tempfile::Builder::new()
                .prefix(".hydrosteer-")
                .suffix(".png")
                .tempfile_in(dir)
                .map_err(|e| werr(&e))?;
            {
                let font = ab_glyph::FontRef::try_from_slice(FONT_BYTES).map_err(|e| werr(&e))?;
                let backend = png_text::PngBackend::new(BitMapBackend::new(tmp.path(), size), font);
                let root = backend.into_drawing_area();
                root.fill(&WHITE).map_err(|e| werr(&e))?;
                for (panel, chart) in root.split_evenly((rows, columns)).iter().zip(charts) {
                    draw(panel, chart, &name)?;
                }
                root.present().map_err(|e| werr(&e))?;
            }
            set_readable(tmp.as_file());
            tmp.persist(path).map_err(|e| werr(&e.error))?;
        }
        _ => return Err(PlotError::UnknownFormat(name)),
    }
    Ok(())
}

/// Temporary files are created private (0600); a picture is an ordinary file.
fn set_readable(file: &std::fs::File) {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = file.set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    #[cfg(not(unix))]
    let _ = file;
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine() -> Chart {
        let pts: Vec<(f64, f64)> = (0..100)
            .map(|i| (i as f64, (i as f64 / 10.0).sin()))
            .collect();
        Chart::new("sine", "t (s)", "y (mm²)")
            .line("a", pts.clone())
            .dashed_line("b", pts.iter().map(|&(x, y)| (x, 0.5 * y)).collect())
    }

    #[test]
    fn tick_labels_by_hand() {
        // a range of about 2: ticks 0.2 apart, one decimal; round-off around zero is 0
        let f = tick_label(-1.0, 1.0);
        assert_eq!(f(&-1.0e-17), "0.0");
        assert_eq!(f(&-0.04), "0.0");
        assert_eq!(f(&0.6), "0.6");
        assert_eq!(f(&-0.6), "-0.6");
        // 160° wide: whole numbers; 0.01 wide: three decimals
        assert_eq!(tick_label(-80.0, 80.0)(&-60.0), "-60");
        assert_eq!(tick_label(0.0, 0.01)(&0.004), "0.004");
    }

    /// The plot area of a 900 × 560 panel with a one-line title.
    const PLOT_PX: (i32, i32) = (900 - 24 - 64, 560 - 24 - 34 - 40);

    #[test]
    fn legend_goes_where_the_lines_are_not() {
        register_font();
        let corner = |c: &Chart| legend_placement(c, c.bounds().unwrap(), PLOT_PX);
        // a rising line fills the lower left and upper right: the legend goes upper left
        let rising = Chart::new("r", "x", "y").line("a", vec![(0.0, 0.0), (1.0, 1.0)]);
        assert_eq!(corner(&rising), Placement::Corner(Corner::UpperLeft));
        // a falling one: upper right is free
        let falling = Chart::new("f", "x", "y").line("a", vec![(0.0, 1.0), (1.0, 0.0)]);
        assert_eq!(corner(&falling), Placement::Corner(Corner::UpperRight));
        // a line along the top with a notch down the middle: a lower corner, the right one
        let top = Chart::new("t", "x", "y").line(
            "a",
            vec![(0.0, 1.0), (0.45, 1.0), (0.5, 0.0), (0.55, 1.0), (1.0, 1.0)],
        );
        assert_eq!(corner(&top), Placement::Corner(Corner::LowerRight));
        // A gap (non-finite point) is not drawn, so it hides nothing: a line broken by one
        // counts as its two pieces, not as the line joined across the gap. With a box 57 % ×
        // 41 % of the plot, the join from (0.3, 1) to (1, 0.3) crosses the upper-right box
        // while both pieces stay out of it.
        let size = (0.57, 0.41);
        let pieces = [vec![(0.0, 1.0), (0.3, 1.0)], vec![(1.0, 0.3), (1.0, 0.0)]];
        let mut gap = pieces[0].clone();
        gap.push((f64::NAN, f64::NAN));
        gap.extend(&pieces[1]);
        let joined: Vec<(f64, f64)> = gap.iter().copied().filter(|p| p.0.is_finite()).collect();
        let one = |pts: Vec<(f64, f64)>| Chart::new("g", "x", "y").line("a", pts);
        let two = Chart::new("g", "x", "y")
            .line("a", pieces[0].clone())
            .line("b", pieces[1].clone());
        let b = one(joined.clone()).bounds().unwrap();
        let counted_gap = legend_counts(&one(gap), b, size);
        let counted_two = legend_counts(&two, b, size);
        assert_eq!(counted_gap, counted_two);
        assert_eq!(counted_two[0], 0, "{counted_two:?}");
        assert!(legend_counts(&one(joined), b, size)[0] > 0);
    }

    /// Lines through all four corners: a rising and a falling diagonal, and a line along the
    /// bottom, with labels as long as the rotary valve's.
    fn dense() -> Chart {
        Chart::new("dense", "angle (deg)", "area (mm²)")
            .line("rising P-LG", vec![(0.0, 0.0), (1.0, 1.0)])
            .dashed_line("falling LS-T", vec![(0.0, 1.0), (1.0, 0.0)])
            .line("floor LS-L", vec![(0.0, 0.0), (1.0, 0.0)])
    }

    #[test]
    fn a_legend_that_would_hide_lines_in_every_corner_goes_outside() {
        register_font();
        let c = dense();
        assert_eq!(
            legend_placement(&c, c.bounds().unwrap(), PLOT_PX),
            Placement::Outside
        );
        // the rotary valve's picture: plateaus at the top left and right, lines along the
        // floor; a corner box is a few points of one line
        let plateaus = Chart::new("v", "x", "y")
            .line("L-T", vec![(-15.0, 19.6), (-9.0, 19.6), (-2.0, 0.0)])
            .line("R-T", vec![(2.0, 0.0), (9.0, 19.6), (15.0, 19.6)])
            .line("LS-L", vec![(-15.0, 0.0), (15.0, 0.0)]);
        assert_eq!(
            legend_placement(&plateaus, plateaus.bounds().unwrap(), PLOT_PX),
            Placement::Outside
        );
        // the sparse sine keeps a corner
        let s = sine();
        assert!(matches!(
            legend_placement(&s, s.bounds().unwrap(), PLOT_PX),
            Placement::Corner(_)
        ));
    }

    #[test]
    fn an_outside_legend_is_as_wide_as_its_longest_label_and_wraps_a_long_one() {
        register_font();
        let short = outside_legend(&dense(), 876, 462);
        let (text_w, _) = legend_text_size("falling LS-T");
        assert_eq!(
            short.box_px.0,
            text_w + LEGEND_KEY_PX + 2 * LEGEND_MARGIN_PX
        );
        assert_eq!(short.lines.len(), 3);
        assert_eq!(short.keys, vec![(0, 0, false), (1, 1, true), (2, 2, false)]);
        // a grid sweep's label: wrapped, the strip within a third of the panel
        let long = "column friction scale = 0.5, kingpin friction scale = 4, relief = 150 bar";
        let grid = Chart::new("g", "x", "y")
            .line(long, vec![(0.0, 0.0), (1.0, 1.0)])
            .line("baseline", vec![(0.0, 1.0), (1.0, 0.0)]);
        let wrapped = outside_legend(&grid, 876, 462);
        assert!(wrapped.strip_px() <= 876 / 3, "{wrapped:?}");
        assert!(wrapped.lines.len() >= 3, "{wrapped:?}");
        assert_eq!(wrapped.keys[1], (wrapped.lines.len() - 1, 1, false));
        let rejoined: Vec<&str> = wrapped.lines[..wrapped.lines.len() - 1]
            .iter()
            .map(|l| l.trim())
            .collect();
        assert_eq!(rejoined.join(" "), long);
    }

    /// `(x, y, text)` of every `<text>` element of an SVG written by plotters.
    fn svg_texts(svg: &str) -> Vec<(f64, f64, String)> {
        let attr = |tag: &str, name: &str| -> f64 {
            let key = format!(" {name}=\"");
            let from = tag.find(&key).unwrap() + key.len();
            let to = from + tag[from..].find('"').unwrap();
            tag[from..to].parse().unwrap()
        };
        svg.split("<text")
            .skip(1)
            .map(|t| {
                let open_end = t.find('>').unwrap();
                let text_end = t.find("</text>").unwrap();
                let tag = &t[..open_end];
                (
                    attr(tag, "x"),
                    attr(tag, "y"),
                    t[open_end + 1..text_end].trim().to_string(),
                )
            })
            .collect()
    }

    /// The right edge of the plot area: the furthest right a grid line of the mesh reaches.
    fn svg_plot_right(svg: &str) -> f64 {
        svg.split("<line")
            .skip(1)
            .filter_map(|t| {
                let key = " x2=\"";
                let from = t.find(key)? + key.len();
                let to = from + t[from..].find('"')?;
                t[from..to].parse::<f64>().ok()
            })
            .fold(f64::MIN, f64::max)
    }

    #[test]
    fn a_dense_charts_legend_is_drawn_right_of_the_plot_area() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("dense.svg");
        write_chart(&p, &dense()).unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        let right = svg_plot_right(&svg);
        assert!(
            right > 500.0 && right < 888.0,
            "plot area's right edge {right}"
        );
        let texts = svg_texts(&svg);
        for label in ["rising P-LG", "falling LS-T", "floor LS-L"] {
            let (x, _, _) = texts
                .iter()
                .find(|t| t.2 == label)
                .unwrap_or_else(|| panic!("no text {label} in {texts:?}"));
            assert!(
                *x > right,
                "{label} at x = {x}, the plot area ends at {right}"
            );
            assert!(*x < 900.0, "{label} at x = {x}, outside the panel");
        }
        // the title stays centred on the panel, not on the narrower plot area
        let (x, _, _) = texts.iter().find(|t| t.2 == "dense").unwrap();
        assert!((x - 450.0).abs() < 2.0, "title at x = {x}");
        // a sparse chart keeps its legend inside, and the plot area its full width
        let p = dir.path().join("sine.svg");
        write_chart(&p, &sine()).unwrap();
        let svg = std::fs::read_to_string(&p).unwrap();
        let right = svg_plot_right(&svg);
        assert!(right >= 886.0, "plot area's right edge {right}");
        let (x, _, _) = svg_texts(&svg).into_iter().find(|t| t.2 == "a").unwrap();
        assert!(
            x < right,
            "legend text at x = {x}, the plot area ends at {right}"
        );
    }

    #[test]
    fn y_from_zero_reaches_zero() {
        let c =
            Chart::new("rate", "x (deg)", "y (mm³/rad)").line("a", vec![(0.0, 9.4), (1.0, 9.6)]);
        let (_, (lo, hi)) = c.bounds().unwrap();
        assert!(lo > 9.0 && hi < 10.0, "{lo} {hi}");
        let (_, (lo, hi)) = c.y_from_zero().bounds().unwrap();
        assert!(lo < 0.0 && lo > -1.0 && hi > 9.6, "{lo} {hi}");
    }

    #[test]
    fn svg_has_title_labels_and_lines() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.svg");
        write_chart(&p, &sine()).unwrap();
        let s = std::fs::read_to_string(&p).unwrap();
        assert!(s.starts_with("<svg"));
        assert!(s.contains("sine") && s.contains("t (s)") && s.contains("mm²"));
        assert!(s.matches("<polyline").count() >= 1);
    }

    #[test]
    fn png_is_written_with_its_signature() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.png");
        write_panels(&p, &[sine(), sine()], 2).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "no temporary left"
        );
    }

    #[test]
    fn empty_chart_and_unknown_format_are_errors() {
        let dir = tempfile::tempdir().unwrap();
        let empty = Chart::new("nothing", "x", "y").line("nan", vec![(f64::NAN, 1.0)]);
        assert!(matches!(
            write_chart(&dir.path().join("e.svg"), &empty),
            Err(PlotError::Empty(..))
        ));
        assert!(matches!(
            write_chart(&dir.path().join("e.pdf"), &sine()),
            Err(PlotError::UnknownFormat(_))
        ));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_failed_picture_does_not_create_its_folder() {
        let dir = tempfile::tempdir().unwrap();
        let empty = Chart::new("nothing", "x", "y");
        let out = dir.path().join("pictures");
        assert!(matches!(
            write_chart(&out.join("e.svg"), &empty),
            Err(PlotError::Empty(..))
        ));
        assert!(matches!(
            write_chart(&out.join("e.pdf"), &sine()),
            Err(PlotError::UnknownFormat(_))
        ));
        assert!(!out.exists(), "the output folder was created for nothing");
    }

    /// A picture is readable by the group and others like any other output, not private
    /// (0600) like the temporary file it is renamed from.
    #[cfg(unix)]
    #[test]
    fn pictures_are_readable_by_others() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        for name in ["c.svg", "c.png"] {
            let p = dir.path().join(name);
            write_chart(&p, &sine()).unwrap();
            let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode & 0o044, 0o044, "{name}: mode {mode:o}");
        }
    }
}
