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
use plotters::prelude::*;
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

/// The corner where the legend hides the least of the lines: the one whose legend-sized box
/// (estimated from the labels' length and number against a 900 × 560 panel) holds the fewest
/// points of the series, each segment sampled at eight points so that a sparse line crossing
/// the box counts too. Ties keep the first of upper right, upper left, lower right, lower left.
fn legend_corner(chart: &Chart, bounds: ((f64, f64), (f64, f64))) -> Corner {
    let count = legend_counts(chart, bounds);
    let best = (0..4).min_by_key(|&k| (count[k], k)).unwrap_or(0);
    CORNERS[best]
}

const CORNERS: [Corner; 4] = [
    Corner::UpperRight,
    Corner::UpperLeft,
    Corner::LowerRight,
    Corner::LowerLeft,
];

/// Line points (segments sampled) inside the legend's box at each of [`CORNERS`].
fn legend_counts(chart: &Chart, ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64))) -> [usize; 4] {
    let labels: Vec<&str> = chart
        .series
        .iter()
        .map(|s| s.label.as_str())
        .filter(|l| !l.is_empty())
        .collect();
    let longest = labels.iter().map(|l| l.chars().count()).max().unwrap_or(0);
    // 13 px text ≈ 7 px a character, 40 px of key and margins; 18 px a row (plot ≈ 810 × 470)
    let w = ((longest as f64 * 7.0 + 40.0) / 810.0).min(1.0);
    let h = ((labels.len() as f64 * 18.0 + 12.0) / 470.0).min(1.0);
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
    let mut ctx = ChartBuilder::on(area)
        .caption(&chart.title, (FONT, 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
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
                // the key drawn as the line is: two dashes for a dashed series
                let dashed = s.dashed;
                anno.label(s.label.as_str()).legend(move |(x, y)| {
                    let key = ShapeStyle::from(&colour).stroke_width(2);
                    // offsets from the key's anchor; a solid key is one piece drawn twice
                    let (a, b) = if dashed {
                        (((0, 0), (7, 0)), ((11, 0), (18, 0)))
                    } else {
                        (((0, 0), (18, 0)), ((0, 0), (18, 0)))
                    };
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![a.0, a.1], key)
                        + PathElement::new(vec![b.0, b.1], key)
                });
            }
            first = false;
        }
    }
    if chart.series.iter().any(|s| !s.label.is_empty()) {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .position(legend_corner(chart, ((x0, x1), (y0, y1))).position())
            .draw()
            .map_err(|e| err(&e))?;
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

    #[test]
    fn legend_goes_where_the_lines_are_not() {
        // a rising line fills the lower left and upper right: the legend goes upper left
        let rising = Chart::new("r", "x", "y").line("a", vec![(0.0, 0.0), (1.0, 1.0)]);
        let b = rising.bounds().unwrap();
        assert_eq!(legend_corner(&rising, b), Corner::UpperLeft);
        // a falling one: upper right is free
        let falling = Chart::new("f", "x", "y").line("a", vec![(0.0, 1.0), (1.0, 0.0)]);
        let b = falling.bounds().unwrap();
        assert_eq!(legend_corner(&falling, b), Corner::UpperRight);
        // a line along the top with a notch down the middle: a lower corner, the right one
        let top = Chart::new("t", "x", "y").line(
            "a",
            vec![(0.0, 1.0), (0.45, 1.0), (0.5, 0.0), (0.55, 1.0), (1.0, 1.0)],
        );
        let b = top.bounds().unwrap();
        assert_eq!(legend_corner(&top, b), Corner::LowerRight);
        // A gap (non-finite point) is not drawn, so it hides nothing: a line broken by one
        // counts as its two pieces, not as the line joined across the gap. Ten 60-character
        // labels make the box 57 % × 41 % of the plot, so the join from (0.3, 1) to (1, 0.3)
        // crosses the upper-right box while both pieces stay out of it.
        let label = |k: usize| format!("{k}{}", "x".repeat(59));
        let with_labels = |mut c: Chart, from: usize| {
            for k in from..10 {
                c = c.line(label(k), Vec::new());
            }
            c
        };
        let pieces = [vec![(0.0, 1.0), (0.3, 1.0)], vec![(1.0, 0.3), (1.0, 0.0)]];
        let mut gap = pieces[0].clone();
        gap.push((f64::NAN, f64::NAN));
        gap.extend(&pieces[1]);
        let joined: Vec<(f64, f64)> = gap.iter().copied().filter(|p| p.0.is_finite()).collect();
        let one =
            |pts: Vec<(f64, f64)>| with_labels(Chart::new("g", "x", "y").line(label(0), pts), 1);
        let two = with_labels(
            Chart::new("g", "x", "y")
                .line(label(0), pieces[0].clone())
                .line(label(1), pieces[1].clone()),
            2,
        );
        let b = one(joined.clone()).bounds().unwrap();
        let (counted_gap, counted_two) = (legend_counts(&one(gap), b), legend_counts(&two, b));
        assert_eq!(counted_gap, counted_two);
        assert_eq!(counted_two[0], 0, "{counted_two:?}");
        assert!(legend_counts(&one(joined), b)[0] > 0);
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
