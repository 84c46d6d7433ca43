//! Charts of results and analyses — time responses, Campbell diagrams, frequency
//! responses — as SVG (text as SVG `<text>`, no fonts needed) or PNG (a built-in bitmap
//! font), drawn with plotters.
//!
//! One chart model serves every plot: named series with a line style, linear or
//! logarithmic axes, reference lines (such as the 1× line of a Campbell diagram),
//! labelled markers (critical speeds), and several charts stacked into one image.
//! Long series are thinned with [`envelope`] before they are handed over.
//!
//! ```no_run
//! use spindle::plot::{Chart, Rgb};
//! let chart = Chart::new("Campbell diagram", "speed (rpm)", "frequency (Hz)")
//!     .series("forward whirl", vec![(0.0, 50.0), (10000.0, 80.0)])
//!     .reference("1×", vec![(0.0, 0.0), (10000.0, 166.7)])
//!     .marker("critical speed", (6000.0, 100.0), Rgb::RED);
//! chart.save(std::path::Path::new("campbell.svg")).unwrap();
//! ```

mod legend;
mod pixel_text;
mod render;
mod thin;
pub(crate) mod ticks;

use std::path::Path;

pub use thin::envelope;

/// A colour as red, green, blue.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rgb(pub u8, pub u8, pub u8);

impl Rgb {
    pub const BLACK: Rgb = Rgb(0, 0, 0);
    pub const GREY: Rgb = Rgb(85, 85, 85);
    pub const RED: Rgb = Rgb(214, 39, 40);
}

/// The colours given to series in turn: a qualitative palette that prints and reads
/// well.
pub const PALETTE: [Rgb; 10] = [
    Rgb(31, 119, 180),
    Rgb(255, 127, 14),
    Rgb(44, 160, 44),
    Rgb(214, 39, 40),
    Rgb(148, 103, 189),
    Rgb(140, 86, 75),
    Rgb(227, 119, 194),
    Rgb(23, 190, 207),
    Rgb(127, 127, 127),
    Rgb(188, 189, 34),
];

/// How an axis maps values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Scale {
    Linear,
    /// Decades; values that are not positive are left out (they break the line).
    Log,
}

/// One axis: its label (with the unit), scale and an optional fixed range.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    pub label: String,
    pub scale: Scale,
    /// Fixed range in data units; `None` fits the data.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    fn linear(label: &str) -> Self {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
        }
    }
}

/// The stroke of a line, or marks at the points without a line.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Dash {
    Solid,
    Dashed,
    Dotted,
    /// A filled dot at each point (samples that a line would wrongly join).
    Dots,
    /// A cross at each point (samples set apart, e.g. infeasible candidates).
    Crosses,
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Style {
    pub color: Rgb,
    pub dash: Dash,
    /// Stroke width in pixels.
    pub width: u32,
}

impl Style {
    /// A solid line in the `k`-th palette colour.
    pub fn palette(k: usize) -> Self {
        Style {
            color: PALETTE[k % PALETTE.len()],
            dash: Dash::Solid,
            width: 2,
        }
    }
    /// The look of a reference line: thin, dashed, black.
    pub fn reference() -> Self {
        Style {
            color: Rgb::BLACK,
            dash: Dash::Dashed,
            width: 1,
        }
    }
    pub fn dash(mut self, dash: Dash) -> Self {
        self.dash = dash;
        self
    }
}

/// One named curve. Points with a coordinate that is not finite (or not positive on a
/// log axis) break the line.
#[derive(Clone, Debug, PartialEq)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64)>,
    pub style: Style,
}

/// A labelled point (e.g. a critical speed).
#[derive(Clone, Debug, PartialEq)]
pub struct Marker {
    pub label: String,
    pub at: (f64, f64),
    pub color: Rgb,
}

/// The corner of the plot the legend prefers; it takes another, or room is made above
/// the data, where the series pass through that one ([`legend::place`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LegendCorner {
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
}

/// A line chart: a title, two axes, named series with a legend and labelled markers.
#[derive(Clone, Debug, PartialEq)]
pub struct Chart {
    pub title: String,
    pub x: Axis,
    pub y: Axis,
    pub series: Vec<Series>,
    pub markers: Vec<Marker>,
    pub legend: LegendCorner,
    /// Pixels (width, height) of the chart (of each panel when stacked).
    pub size: (u32, u32),
}

impl Chart {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Chart {
            title: title.into(),
            x: Axis::linear(x_label),
            y: Axis::linear(y_label),
            series: Vec::new(),
            markers: Vec::new(),
            legend: LegendCorner::UpperRight,
            size: (960, 600),
        }
    }
    /// A series in the next palette colour.
    pub fn series(self, name: &str, points: Vec<(f64, f64)>) -> Self {
        let style = Style::palette(self.series.len());
        self.styled(name, points, style)
    }
    pub fn styled(mut self, name: &str, points: Vec<(f64, f64)>, style: Style) -> Self {
        self.series.push(Series {
            name: name.into(),
            points,
            style,
        });
        self
    }
    /// A reference line (e.g. an excitation order `1×`), drawn thin and dashed.
    pub fn reference(self, name: &str, points: Vec<(f64, f64)>) -> Self {
        self.styled(name, points, Style::reference())
    }
    pub fn marker(mut self, label: &str, at: (f64, f64), color: Rgb) -> Self {
        self.markers.push(Marker {
            label: label.into(),
            at,
            color,
        });
        self
    }
    pub fn log_y(mut self) -> Self {
        self.y.scale = Scale::Log;
        self
    }
    pub fn x_range(mut self, from: f64, to: f64) -> Self {
        self.x.range = Some((from, to));
        self
    }
    pub fn y_range(mut self, from: f64, to: f64) -> Self {
        self.y.range = Some((from, to));
        self
    }
    pub fn legend_at(mut self, corner: LegendCorner) -> Self {
        self.legend = corner;
        self
    }

    /// The chart as an SVG document.
    pub fn to_svg(&self) -> Result<String, String> {
        render::svg(std::slice::from_ref(self))
    }

    /// Writes `.svg` or `.png` (by extension) to `path`.
    pub fn save(&self, path: &Path) -> Result<(), String> {
        save_stacked(std::slice::from_ref(self), path)
    }
}

/// Writes several charts stacked vertically into one `.svg` or `.png`; each keeps its
/// own title, axes and legend (used to give every unit its own y axis).
pub fn save_stacked(charts: &[Chart], path: &Path) -> Result<(), String> {
    if charts.is_empty() {
        return Err("nothing to plot".into());
    }
    match Format::of(path)? {
        Format::Svg => {
            let s = render::svg(charts)?;
            std::fs::write(path, s).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
        Format::Png => {
            render::png(charts, path).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }
    }
}

/// Checks that a plot can be written to `path` (by its extension), so that a command
/// can refuse a wrong name before a long run rather than after it.
pub fn check_path(path: &Path) -> Result<(), String> {
    Format::of(path).map(|_| ())
}

enum Format {
    Svg,
    Png,
}

impl Format {
    fn of(path: &Path) -> Result<Format, String> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match ext.as_str() {
            "svg" => Ok(Format::Svg),
            "png" => Ok(Format::Png),
            other => Err(format!(
                "cannot write a plot as `.{other}`: use a file name ending in .svg or .png"
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("spindle-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn stacked_panels_share_one_svg() {
        let dir = scratch("stacked");
        let path = dir.join("p.svg");
        let a = Chart::new("voltages", "time (s)", "V").series("v", vec![(0.0, 1.0), (1.0, 2.0)]);
        let b = Chart::new("currents", "time (s)", "A").series("i", vec![(0.0, 0.5), (1.0, 0.1)]);
        save_stacked(&[a, b], &path).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains("voltages") && svg.contains("currents"));
        assert!(save_stacked(&[], &path).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn svg_has_title_labels_legend_and_markers() {
        let c = Chart::new("Step response", "time (s)", "y (1)")
            .series("lag.y", vec![(0.0, 0.0), (1.0, 0.63), (2.0, 0.86)])
            .series("u", vec![(0.0, 1.0), (2.0, 1.0)])
            .reference("1×", vec![(0.0, 0.0), (2.0, 1.0)])
            .marker("τ", (1.0, 0.63), Rgb::RED);
        let s = c.to_svg().unwrap();
        assert!(s.starts_with("<svg"), "{}", &s[..50]);
        for text in ["Step response", "time (s)", "y (1)", "lag.y", "1×", "τ"] {
            assert!(s.contains(text), "missing {text}");
        }
        assert!(s.matches("<polyline").count() >= 2);
    }

    #[test]
    fn dots_and_crosses_mark_points_without_a_line() {
        let chart = Chart::new("c", "x", "y")
            .styled(
                "ok",
                vec![(1.0, 1.0), (2.0, 2.0)],
                Style::palette(0).dash(Dash::Dots),
            )
            .styled(
                "bad",
                vec![(1.5, 1.5)],
                Style::palette(1).dash(Dash::Crosses),
            );
        let svg = chart.to_svg().unwrap();
        assert!(
            svg.matches("<circle").count() >= 3,
            "two dots and the legend's"
        );
        let lines = Chart::new("c", "x", "y")
            .styled("ok", vec![(1.0, 1.0), (2.0, 2.0)], Style::palette(0))
            .styled("bad", vec![(1.5, 1.5)], Style::palette(1))
            .to_svg()
            .unwrap();
        assert!(
            svg.matches("<polyline").count() < lines.matches("<polyline").count(),
            "no line joins the marks"
        );
    }

    #[test]
    fn log_axis_svg_has_decade_labels_dashes_and_markers() {
        let c = Chart::new("T", "speed (rpm)", "amplitude (m)")
            .log_y()
            .styled(
                "mode 1",
                vec![(0.0, 1e-7), (1.0, 2e-6), (2.0, 0.0), (3.0, 5e-7)],
                Style::palette(0),
            )
            .styled(
                "backward",
                vec![(0.0, 1e-6), (3.0, 1e-6)],
                Style::palette(1).dash(Dash::Dashed),
            )
            .reference("1×", vec![(0.0, 1e-7), (3.0, 3e-6)])
            .marker("7127 rpm", (1.0, 2e-6), Rgb::RED);
        let s = c.to_svg().unwrap();
        for needle in [
            "1×",
            "speed (rpm)",
            "amplitude (m)",
            "mode 1",
            "7127 rpm",
            "1e-7",
            "1e-6",
        ] {
            assert!(s.contains(needle), "{needle} missing");
        }
        // The zero breaks the solid line in two; the dashed line is drawn in pieces.
        let blue = s.matches("stroke=\"#1F77B4\"").count();
        let orange = s.matches("stroke=\"#FF7F0E\"").count();
        assert!(blue >= 3, "legend sample + two runs: {blue}");
        assert!(orange > 5, "dashes: {orange}");
    }

    #[test]
    fn degenerate_data_does_not_fail() {
        let c = Chart::new("flat", "x", "y").series("c", vec![(1.0, 2.0), (1.0, 2.0)]);
        assert!(c.to_svg().is_ok());
        let c = Chart::new("nan", "x", "y").series("c", vec![(f64::NAN, 2.0)]);
        assert!(c.to_svg().is_ok());
        let c = Chart::new("log of nothing", "x", "y")
            .log_y()
            .series("c", vec![(0.0, 0.0), (1.0, -1.0)]);
        assert!(c.to_svg().is_ok());
        assert!(c.save(Path::new("x.jpeg")).is_err());
        // Spans that overflow, and a log axis over 600 decades, still draw.
        let c = Chart::new("huge", "x", "y").series("c", vec![(0.0, 1e308), (1.0, -1e308)]);
        assert!(c.to_svg().is_ok());
        let c = Chart::new("wide", "x", "y")
            .log_y()
            .series("c", vec![(0.0, 1e-300), (1.0, 1e300)]);
        assert!(c.to_svg().is_ok());
        assert!(check_path(Path::new("a.jpeg")).is_err());
        assert!(check_path(Path::new("a.PNG")).is_ok());
    }

    #[test]
    fn png_is_written_with_text_and_without_system_fonts() {
        let dir = scratch("plot");
        let p = dir.join("c.png");
        Chart::new("PNG", "time (s)", "y (1)")
            .series("a", vec![(0.0, 0.0), (1.0, 1.0)])
            .save(&p)
            .unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
