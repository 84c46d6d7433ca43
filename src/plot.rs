//! Line charts for results and analyses (time responses, Campbell diagrams, frequency
//! responses), written as SVG (text as SVG `<text>`, no fonts needed) or PNG.
//!
//! ```no_run
//! use spindle::plot::LineChart;
//! let chart = LineChart::new("Campbell diagram", "speed (rpm)", "frequency (Hz)")
//!     .series("forward whirl", vec![(0.0, 50.0), (10000.0, 80.0)])
//!     .line("1×", (0.0, 0.0), (10000.0, 166.7))
//!     .marker("critical speed", (6000.0, 100.0));
//! chart.save(std::path::Path::new("campbell.svg")).unwrap();
//! ```

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters_backend::{BackendColor, BackendCoord, DrawingErrorKind};

/// One named curve.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
}

/// An extra straight line (e.g. an excitation order `1×` in a Campbell diagram), drawn
/// dashed in grey.
#[derive(Clone, Debug, PartialEq)]
pub struct StraightLine {
    pub label: String,
    pub from: (f64, f64),
    pub to: (f64, f64),
}

/// A labelled point (e.g. a critical speed).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    pub label: String,
    pub at: (f64, f64),
}

/// A line chart with a title, axis labels (with units), several named series with a
/// legend, extra straight lines and labelled markers.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub lines: Vec<StraightLine>,
    pub markers: Vec<Marker>,
    /// Pixels (width, height).
    pub size: (u32, u32),
    /// Fixed axis ranges; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

impl LineChart {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        LineChart {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            lines: Vec::new(),
            markers: Vec::new(),
            size: (960, 600),
            x_range: None,
            y_range: None,
        }
    }
    pub fn series(mut self, name: &str, points: Vec<(f64, f64)>) -> Self {
        self.series.push(Series {
            name: name.into(),
            points,
        });
        self
    }
    pub fn line(mut self, label: &str, from: (f64, f64), to: (f64, f64)) -> Self {
        self.lines.push(StraightLine {
            label: label.into(),
            from,
            to,
        });
        self
    }
    pub fn marker(mut self, label: &str, at: (f64, f64)) -> Self {
        self.markers.push(Marker {
            label: label.into(),
            at,
        });
        self
    }

    fn ranges(&self) -> ((f64, f64), (f64, f64)) {
        let pts = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .chain(self.lines.iter().flat_map(|l| [l.from, l.to]))
            .chain(self.markers.iter().map(|m| m.at))
            .filter(|(x, y)| x.is_finite() && y.is_finite());
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        for (x, y) in pts {
            xr = (xr.0.min(x), xr.1.max(x));
            yr = (yr.0.min(y), yr.1.max(y));
        }
        let fix = |r: (f64, f64), pad: f64| {
            if !r.0.is_finite() {
                return (0.0, 1.0);
            }
            let span = r.1 - r.0;
            if span <= 1e-300 * r.0.abs().max(1.0) {
                let d = r.0.abs().max(1.0) * 0.05;
                (r.0 - d, r.1 + d)
            } else {
                (r.0 - pad * span, r.1 + pad * span)
            }
        };
        (
            self.x_range.unwrap_or_else(|| fix(xr, 0.0)),
            self.y_range.unwrap_or_else(|| fix(yr, 0.05)),
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        self.draw_panel(&root)?;
        root.present().map_err(|x| x.to_string())
    }

    /// Draws the chart into one area without presenting it, so that several charts can
    /// share one image (see [`save_stacked`]).
    fn draw_panel<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(75)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(e)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .label_style(("sans-serif", 13))
            .axis_desc_style(("sans-serif", 15))
            .light_line_style(RGBColor(235, 235, 235))
            .x_label_formatter(&|v| tick_label(*v, x1 - x0))
            .y_label_formatter(&|v| tick_label(*v, y1 - y0))
            .draw()
            .map_err(e)?;
        for l in &self.lines {
            let grey = RGBColor(120, 120, 120);
            chart
                .draw_series(DashedLineSeries::new(
                    [l.from, l.to],
                    6,
                    4,
                    ShapeStyle::from(&grey).stroke_width(1),
                ))
                .map_err(e)?;
            if !l.label.is_empty() {
                chart
                    .draw_series(std::iter::once(Text::new(
                        l.label.clone(),
                        l.to,
                        ("sans-serif", 13).into_font().color(&grey),
                    )))
                    .map_err(e)?;
            }
        }
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(e)?
                .label(s.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new([(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        for m in &self.markers {
            chart
                .draw_series(std::iter::once(Circle::new(m.at, 4, BLACK.filled())))
                .map_err(e)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    format!(" {}", m.label),
                    m.at,
                    ("sans-serif", 13).into_font(),
                )))
                .map_err(e)?;
        }
        if !self.series.is_empty() {
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font(("sans-serif", 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(e)?;
        }
        Ok(())
    }

    /// The chart as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, self.size).into_drawing_area();
            self.draw(root)?;
        }
        Ok(s)
    }

    /// Writes `.svg` or `.png` (by extension) to `path`.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        match extension(path).as_str() {
            "svg" => {
                let s = self.to_svg()?;
                std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
            }
            "png" => {
                let inner = BitMapBackend::new(path, self.size);
                let root = PixelText(inner).into_drawing_area();
                self.draw(root)
            }
            other => Err(format!(
                "cannot write a plot as `.{other}`: use a file name ending in .svg or .png"
            )),
        }
    }
}

/// A tick label with as many digits as the axis span needs: micrometre orbits must not
/// all read "0.0". Scientific notation outside 1e-3..1e5.
fn tick_label(v: f64, span: f64) -> String {
    if !v.is_finite() || v.abs() <= 1e-9 * span.abs() {
        return "0".into();
    }
    let scale = v.abs().max(span.abs());
    if !(1e-3..1e5).contains(&scale) {
        let exp = scale.log10().floor();
        let digits = (exp - (span.abs() / 10.0).log10().floor()).clamp(0.0, 6.0) as usize;
        return format!("{v:.digits$e}");
    }
    let decimals = (-(span.abs() / 10.0).log10().floor()).clamp(0.0, 9.0) as usize;
    format!("{v:.decimals$}")
}

/// Writes several charts stacked vertically into one `.svg` or `.png`; each keeps its
/// own title, axes and legend (used to give every unit its own y axis).
pub fn save_stacked(charts: &[LineChart], path: &Path) -> Result<(), String> {
    let Some(first) = charts.first() else {
        return Err("nothing to plot".into());
    };
    let size = (
        first.size.0,
        first.size.1.saturating_mul(charts.len() as u32),
    );
    fn draw_all<DB: DrawingBackend>(
        charts: &[LineChart],
        root: DrawingArea<DB, Shift>,
    ) -> Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        for (chart, area) in charts.iter().zip(root.split_evenly((charts.len(), 1))) {
            chart.draw_panel(&area)?;
        }
        root.present().map_err(|x| x.to_string())
    }
    match extension(path).as_str() {
        "svg" => {
            let mut s = String::new();
            draw_all(
                charts,
                SVGBackend::with_string(&mut s, size).into_drawing_area(),
            )?;
            std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
        }
        "png" => draw_all(
            charts,
            PixelText(BitMapBackend::new(path, size)).into_drawing_area(),
        ),
        other => Err(format!(
            "cannot write a plot as `.{other}`: use a file name ending in .svg or .png"
        )),
    }
}

fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase()
}

/// Thins a long series for drawing without hiding oscillations: the points are cut into
/// `buckets` runs and each run keeps its first, smallest, largest and last point, so the
/// envelope of a fast oscillation survives. Short series are returned unchanged.
pub fn envelope(points: &[(f64, f64)], buckets: usize) -> Vec<(f64, f64)> {
    if buckets == 0 || points.len() <= 4 * buckets {
        return points.to_vec();
    }
    let run = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(4 * buckets);
    for chunk in points.chunks(run) {
        let lo = chunk
            .iter()
            .copied()
            .fold(chunk[0], |a, p| if p.1 < a.1 { p } else { a });
        let hi = chunk
            .iter()
            .copied()
            .fold(chunk[0], |a, p| if p.1 > a.1 { p } else { a });
        let (a, b) = if lo.0 <= hi.0 { (lo, hi) } else { (hi, lo) };
        for p in [chunk[0], a, b, chunk[chunk.len() - 1]] {
            if out.last() != Some(&p) {
                out.push(p);
            }
        }
    }
    out
}

// ------------------------------------------------------------------ PNG text

/// Wraps a pixel backend and draws text with a built-in 5×7 bitmap font, so that PNG
/// output needs no system fonts (plotters' own text rendering would need fontconfig).
struct PixelText<B>(B);

/// Rows (top to bottom) of the glyphs for ASCII 32..=126, bit 4 = leftmost column.
const FONT_5X7: [[u8; 7]; 95] = [
    [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00], // ' '
    [0x04, 0x04, 0x04, 0x04, 0x04, 0x00, 0x04], // '!'
    [0x0a, 0x0a, 0x00, 0x00, 0x00, 0x00, 0x00], // '"'
    [0x0a, 0x0a, 0x1f, 0x0a, 0x1f, 0x0a, 0x0a], // '#'
    [0x04, 0x0f, 0x14, 0x0e, 0x05, 0x1e, 0x04], // '$'
    [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03], // '%'
    [0x0c, 0x12, 0x14, 0x08, 0x15, 0x12, 0x0d], // '&'
    [0x0c, 0x04, 0x08, 0x00, 0x00, 0x00, 0x00], // "'"
    [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02], // '('
    [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08], // ')'
    [0x00, 0x04, 0x15, 0x0e, 0x15, 0x04, 0x00], // '*'
    [0x00, 0x04, 0x04, 0x1f, 0x04, 0x04, 0x00], // '+'
    [0x00, 0x00, 0x00, 0x00, 0x0c, 0x04, 0x08], // ','
    [0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00], // '-'
    [0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c], // '.'
    [0x00, 0x01, 0x02, 0x04, 0x08, 0x10, 0x00], // '/'
    [0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e], // '0'
    [0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e], // '1'
    [0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f], // '2'
    [0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e], // '3'
    [0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02], // '4'
    [0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e], // '5'
    [0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e], // '6'
    [0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08], // '7'
    [0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e], // '8'
    [0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c], // '9'
    [0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x0c, 0x00], // ':'
    [0x00, 0x0c, 0x0c, 0x00, 0x0c, 0x04, 0x08], // ';'
    [0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02], // '<'
    [0x00, 0x00, 0x1f, 0x00, 0x1f, 0x00, 0x00], // '='
    [0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08], // '>'
    [0x0e, 0x11, 0x01, 0x02, 0x04, 0x00, 0x04], // '?'
    [0x0e, 0x11, 0x01, 0x0d, 0x15, 0x15, 0x0e], // '@'
    [0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11], // 'A'
    [0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e], // 'B'
    [0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e], // 'C'
    [0x1c, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1c], // 'D'
    [0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f], // 'E'
    [0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10], // 'F'
    [0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f], // 'G'
    [0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11], // 'H'
    [0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e], // 'I'
    [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c], // 'J'
    [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11], // 'K'
    [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f], // 'L'
    [0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11], // 'M'
    [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11], // 'N'
    [0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e], // 'O'
    [0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10], // 'P'
    [0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d], // 'Q'
    [0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11], // 'R'
    [0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e], // 'S'
    [0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04], // 'T'
    [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e], // 'U'
    [0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04], // 'V'
    [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a], // 'W'
    [0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11], // 'X'
    [0x11, 0x11, 0x0a, 0x04, 0x04, 0x04, 0x04], // 'Y'
    [0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f], // 'Z'
    [0x0e, 0x08, 0x08, 0x08, 0x08, 0x08, 0x0e], // '['
    [0x00, 0x10, 0x08, 0x04, 0x02, 0x01, 0x00], // '\\'
    [0x0e, 0x02, 0x02, 0x02, 0x02, 0x02, 0x0e], // ']'
    [0x04, 0x0a, 0x11, 0x00, 0x00, 0x00, 0x00], // '^'
    [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f], // '_'
    [0x08, 0x04, 0x02, 0x00, 0x00, 0x00, 0x00], // '`'
    [0x00, 0x00, 0x0e, 0x01, 0x0f, 0x11, 0x0f], // 'a'
    [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x1e], // 'b'
    [0x00, 0x00, 0x0e, 0x10, 0x10, 0x11, 0x0e], // 'c'
    [0x01, 0x01, 0x0d, 0x13, 0x11, 0x11, 0x0f], // 'd'
    [0x00, 0x00, 0x0e, 0x11, 0x1f, 0x10, 0x0e], // 'e'
    [0x06, 0x09, 0x08, 0x1c, 0x08, 0x08, 0x08], // 'f'
    [0x00, 0x0f, 0x11, 0x11, 0x0f, 0x01, 0x0e], // 'g'
    [0x10, 0x10, 0x16, 0x19, 0x11, 0x11, 0x11], // 'h'
    [0x04, 0x00, 0x0c, 0x04, 0x04, 0x04, 0x0e], // 'i'
    [0x02, 0x00, 0x06, 0x02, 0x02, 0x12, 0x0c], // 'j'
    [0x10, 0x10, 0x12, 0x14, 0x18, 0x14, 0x12], // 'k'
    [0x0c, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e], // 'l'
    [0x00, 0x00, 0x1a, 0x15, 0x15, 0x11, 0x11], // 'm'
    [0x00, 0x00, 0x16, 0x19, 0x11, 0x11, 0x11], // 'n'
    [0x00, 0x00, 0x0e, 0x11, 0x11, 0x11, 0x0e], // 'o'
    [0x00, 0x00, 0x1e, 0x11, 0x1e, 0x10, 0x10], // 'p'
    [0x00, 0x00, 0x0d, 0x13, 0x0f, 0x01, 0x01], // 'q'
    [0x00, 0x00, 0x16, 0x19, 0x10, 0x10, 0x10], // 'r'
    [0x00, 0x00, 0x0e, 0x10, 0x0e, 0x01, 0x1e], // 's'
    [0x08, 0x08, 0x1c, 0x08, 0x08, 0x09, 0x06], // 't'
    [0x00, 0x00, 0x11, 0x11, 0x11, 0x13, 0x0d], // 'u'
    [0x00, 0x00, 0x11, 0x11, 0x11, 0x0a, 0x04], // 'v'
    [0x00, 0x00, 0x11, 0x11, 0x15, 0x15, 0x0a], // 'w'
    [0x00, 0x00, 0x11, 0x0a, 0x04, 0x0a, 0x11], // 'x'
    [0x00, 0x00, 0x11, 0x11, 0x0f, 0x01, 0x0e], // 'y'
    [0x00, 0x00, 0x1f, 0x02, 0x04, 0x08, 0x1f], // 'z'
    [0x02, 0x04, 0x04, 0x08, 0x04, 0x04, 0x02], // '{'
    [0x04, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04], // '|'
    [0x08, 0x04, 0x04, 0x02, 0x04, 0x04, 0x08], // '}'
    [0x00, 0x00, 0x08, 0x15, 0x02, 0x00, 0x00], // '~'
];

fn glyph(c: char) -> [u8; 7] {
    let c = match c {
        '−' | '–' | '—' => '-',
        '×' => 'x',
        '·' => '.',
        'τ' => 't',
        'µ' | 'μ' => 'u',
        'ω' => 'w',
        'θ' => 'o',
        '²' => '2',
        '³' => '3',
        '→' => '>',
        c => c,
    };
    let code = c as u32;
    if (32..=126).contains(&code) {
        FONT_5X7[(code - 32) as usize]
    } else {
        FONT_5X7[('?' as u32 - 32) as usize]
    }
}

fn text_scale(size: f64) -> i32 {
    ((size / 8.0).round() as i32).clamp(1, 8)
}

impl<B: DrawingBackend> DrawingBackend for PixelText<B> {
    type ErrorType = B::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }
    fn draw_line<S: plotters_backend::BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }
    fn draw_rect<S: plotters_backend::BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }
    fn draw_circle<S: plotters_backend::BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: plotters_backend::BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        size: (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, size, src)
    }

    fn estimate_text_size<TStyle: plotters_backend::BackendTextStyle>(
        &self,
        text: &str,
        style: &TStyle,
    ) -> Result<(u32, u32), DrawingErrorKind<Self::ErrorType>> {
        let k = text_scale(style.size());
        let n = text.chars().count() as i32;
        Ok(((n * 6 * k).max(0) as u32, (8 * k) as u32))
    }

    fn draw_text<TStyle: plotters_backend::BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        use plotters_backend::text_anchor::{HPos, VPos};
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let k = text_scale(style.size());
        let width = text.chars().count() as i32 * 6 * k;
        let height = 8 * k;
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -width,
            HPos::Center => -width / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -height / 2,
            VPos::Bottom => -height,
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        for (i, c) in text.chars().enumerate() {
            let rows = glyph(c);
            for (r, bits) in rows.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) == 0 {
                        continue;
                    }
                    for sy in 0..k {
                        for sx in 0..k {
                            let x = i as i32 * 6 * k + col * k + sx + dx;
                            let y = r as i32 * k + sy + dy;
                            let (x, y) = trans.transform(x, y);
                            let (x, y) = (pos.0 + x, pos.1 + y);
                            if x >= 0 && x < w as i32 && y >= 0 && y < h as i32 {
                                self.0.draw_pixel((x, y), color)?;
                            }
                        }
                    }
                }
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tick_labels_resolve_small_spans() {
        assert_eq!(tick_label(2e-6, 8e-6), "2.0e-6");
        assert_ne!(tick_label(2e-6, 8e-6), tick_label(4e-6, 8e-6));
        assert_eq!(tick_label(0.25, 0.5), "0.25");
        assert_eq!(tick_label(1500.0, 3000.0), "1500");
        assert_eq!(tick_label(0.0, 1.0), "0");
        assert_eq!(
            tick_label(-4.2e-22, 5e-6),
            "0",
            "round-off at zero reads as zero"
        );
        assert_eq!(tick_label(2.5e6, 5e6), "2.5e6");
    }

    #[test]
    fn envelope_keeps_the_extremes_of_a_fast_oscillation() {
        // 200 periods sampled 50 times each: far more points than a picture needs.
        let pts: Vec<(f64, f64)> = (0..10_000)
            .map(|i| {
                let t = i as f64 * 1e-4;
                (t, (2.0 * std::f64::consts::PI * 200.0 * t).sin())
            })
            .collect();
        let thin = envelope(&pts, 500);
        assert!(thin.len() <= 2000 && thin.len() < pts.len() / 4);
        let max = thin.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        let min = thin.iter().map(|p| p.1).fold(f64::MAX, f64::min);
        assert!(
            max > 0.99 && min < -0.99,
            "envelope lost the peaks: {min} {max}"
        );
        assert!(thin.windows(2).all(|w| w[0].0 <= w[1].0), "time order kept");
        assert_eq!(thin.first(), pts.first());
        assert_eq!(thin.last(), pts.last());
        assert_eq!(envelope(&pts[..100], 500), pts[..100].to_vec());
    }

    #[test]
    fn stacked_panels_share_one_svg() {
        let dir = std::env::temp_dir().join(format!("spindle-stacked-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.svg");
        let a =
            LineChart::new("voltages", "time (s)", "V").series("v", vec![(0.0, 1.0), (1.0, 2.0)]);
        let b =
            LineChart::new("currents", "time (s)", "A").series("i", vec![(0.0, 0.5), (1.0, 0.1)]);
        save_stacked(&[a, b], &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("voltages") && svg.contains("currents"));
        assert!(save_stacked(&[], &path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn svg_has_title_labels_legend_and_markers() {
        let c = LineChart::new("Step response", "time (s)", "y (1)")
            .series("lag.y", vec![(0.0, 0.0), (1.0, 0.63), (2.0, 0.86)])
            .series("u", vec![(0.0, 1.0), (2.0, 1.0)])
            .line("1×", (0.0, 0.0), (2.0, 1.0))
            .marker("τ", (1.0, 0.63));
        let s = c.to_svg().unwrap();
        assert!(s.starts_with("<svg"), "{}", &s[..50]);
        for text in ["Step response", "time (s)", "y (1)", "lag.y", "1×", "τ"] {
            assert!(s.contains(text), "missing {text}");
        }
        assert!(s.matches("<polyline").count() >= 2);
    }

    #[test]
    fn degenerate_data_does_not_fail() {
        let c = LineChart::new("flat", "x", "y").series("c", vec![(1.0, 2.0), (1.0, 2.0)]);
        assert!(c.to_svg().is_ok());
        let c = LineChart::new("nan", "x", "y").series("c", vec![(f64::NAN, 2.0)]);
        assert!(c.to_svg().is_ok());
        assert!(c.save(Path::new("/tmp/x.jpeg")).is_err());
    }

    #[test]
    fn png_is_written_with_text_and_without_system_fonts() {
        let dir = std::env::temp_dir().join(format!("spindle-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("c.png");
        LineChart::new("PNG", "time (s)", "y (1)")
            .series("a", vec![(0.0, 0.0), (1.0, 1.0)])
            .save(&p)
            .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
