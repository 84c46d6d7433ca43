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
        let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
        root.fill(&WHITE).map_err(e)?;
        let ((x0, x1), (y0, y1)) = self.ranges();
        let mut chart = ChartBuilder::on(&root)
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
        root.present().map_err(e)?;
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
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "svg" => {
                let s = self.to_svg()?;
                std::fs::write(path, s).map_err(|e| format!("{}: {e}", path.display()))
            }
            "png" => {
                let root = BitMapBackend::new(path, self.size).into_drawing_area();
                self.draw(root)
            }
            other => Err(format!(
                "cannot write a plot as `.{other}`: use a file name ending in .svg or .png"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
