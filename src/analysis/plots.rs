//! SVG line charts for the analyses (Campbell diagram, response curves): labelled axes
//! with units, nice ticks, grid, legend, reference lines and labelled markers.
//! Self-contained (plain SVG text), so it needs no drawing backend or fonts.

use std::fmt::Write;

/// A polyline series. Points with non-finite coordinates break the line.
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub color: String,
    /// SVG dash array, e.g. `"6,4"`; empty for a solid line.
    pub dash: String,
    pub width: f64,
}

impl Series {
    pub fn new(name: &str, x: Vec<f64>, y: Vec<f64>, color: &str) -> Self {
        Self {
            name: name.into(),
            x,
            y,
            color: color.into(),
            dash: String::new(),
            width: 1.6,
        }
    }
    pub fn dashed(mut self, dash: &str) -> Self {
        self.dash = dash.into();
        self
    }
}

/// A labelled point marker (e.g. a critical speed).
#[derive(Clone, Debug)]
pub struct Marker {
    pub x: f64,
    pub y: f64,
    pub label: String,
    pub color: String,
}

#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    pub markers: Vec<Marker>,
    /// Logarithmic y axis (non-positive values are dropped).
    pub log_y: bool,
    /// Fixed ranges; `None`: from the data.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
    pub width: f64,
    pub height: f64,
}

/// A qualitative palette that prints and reads well.
pub const PALETTE: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf",
    "#7f7f7f", "#bcbd22",
];

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// "Nice" tick positions covering [lo, hi] with about `target` intervals.
pub fn nice_ticks(lo: f64, hi: f64, target: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / target.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 2.5, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() * step;
    let mut v = Vec::new();
    let mut k = 0;
    loop {
        let t = start + k as f64 * step;
        if t > hi + 1e-9 * step {
            break;
        }
        v.push(if t.abs() < 1e-12 * step { 0.0 } else { t });
        k += 1;
        if k > 1000 {
            break;
        }
    }
    v
}

fn fmt_tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if (1e-3..1e6).contains(&a) {
        let s = format!("{v:.6}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        s.to_string()
    } else {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        if (m.abs() - 1.0).abs() < 1e-9 {
            format!("{}1e{e}", if v < 0.0 { "−" } else { "" })
        } else {
            format!("{m:.2}e{e}")
        }
    }
}

impl Chart {
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            width: 900.0,
            height: 600.0,
            ..Default::default()
        }
    }

    fn data_range(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for (&x, &y) in s.x.iter().zip(&s.y) {
                if !x.is_finite() || !y.is_finite() || (self.log_y && y <= 0.0) {
                    continue;
                }
                xr = (xr.0.min(x), xr.1.max(x));
                yr = (yr.0.min(y), yr.1.max(y));
            }
        }
        let fix = |r: (f64, f64), log: bool| {
            if !r.0.is_finite() {
                if log {
                    (1.0, 10.0)
                } else {
                    (0.0, 1.0)
                }
            } else if r.1 <= r.0 {
                if log {
                    (r.0 / 2.0, r.0 * 2.0)
                } else {
                    (r.0 - 0.5, r.0 + 0.5)
                }
            } else {
                r
            }
        };
        let xr = self.x_range.unwrap_or_else(|| fix(xr, false));
        let yr = self.y_range.unwrap_or_else(|| {
            let r = fix(yr, self.log_y);
            if self.log_y {
                (
                    10f64.powf(r.0.log10().floor()),
                    10f64.powf(r.1.log10().ceil()),
                )
            } else {
                let pad = 0.05 * (r.1 - r.0);
                (
                    if r.0 >= 0.0 {
                        0.0f64.max(r.0 - pad)
                    } else {
                        r.0 - pad
                    },
                    r.1 + pad,
                )
            }
        });
        (xr, yr)
    }

    /// The chart as an SVG document.
    pub fn to_svg(&self) -> String {
        let (w, h) = (self.width, self.height);
        let (ml, mr, mt, mb) = (90.0, 30.0, 50.0, 70.0);
        let (pw, ph) = (w - ml - mr, h - mt - mb);
        let ((x0, x1), (y0, y1)) = self.data_range();
        let (ly0, ly1) = if self.log_y {
            (y0.max(1e-300).log10(), y1.max(1e-300).log10())
        } else {
            (y0, y1)
        };
        let sx = |x: f64| ml + (x - x0) / (x1 - x0) * pw;
        let sy = |y: f64| {
            let v = if self.log_y { y.log10() } else { y };
            mt + ph - (v - ly0) / (ly1 - ly0) * ph
        };
        let mut s = String::new();
        let _ = writeln!(
            s,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="Helvetica, Arial, sans-serif">"#
        );
        let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        let _ = writeln!(
            s,
            r#"<text x="{}" y="28" font-size="18" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            esc(&self.title)
        );
        let _ = writeln!(
            s,
            r#"<defs><clipPath id="plot"><rect x="{ml}" y="{mt}" width="{pw}" height="{ph}"/></clipPath></defs>"#
        );
        // Grid and ticks.
        for t in nice_ticks(x0, x1, 8) {
            let x = sx(t);
            let _ = writeln!(
                s,
                r##"<line x1="{x:.2}" y1="{mt}" x2="{x:.2}" y2="{}" stroke="#e0e0e0"/>"##,
                mt + ph
            );
            let _ = writeln!(
                s,
                r#"<text x="{x:.2}" y="{}" font-size="13" text-anchor="middle">{}</text>"#,
                mt + ph + 18.0,
                fmt_tick(t)
            );
        }
        let yticks: Vec<f64> = if self.log_y {
            let mut v = Vec::new();
            let mut e = ly0.floor() as i32;
            while (e as f64) <= ly1 + 1e-9 {
                v.push(10f64.powi(e));
                e += 1;
            }
            v
        } else {
            nice_ticks(y0, y1, 8)
        };
        if self.log_y {
            // Minor grid at 2..9 × decade.
            for t in &yticks {
                for m in 2..10 {
                    let v = t * m as f64;
                    if v.log10() < ly1 {
                        let y = sy(v);
                        let _ = writeln!(
                            s,
                            r##"<line x1="{ml}" y1="{y:.2}" x2="{}" y2="{y:.2}" stroke="#f2f2f2"/>"##,
                            ml + pw
                        );
                    }
                }
            }
        }
        for t in &yticks {
            let y = sy(*t);
            let _ = writeln!(
                s,
                r##"<line x1="{ml}" y1="{y:.2}" x2="{}" y2="{y:.2}" stroke="#e0e0e0"/>"##,
                ml + pw
            );
            let _ = writeln!(
                s,
                r#"<text x="{}" y="{:.2}" font-size="13" text-anchor="end">{}</text>"#,
                ml - 8.0,
                y + 4.0,
                fmt_tick(*t)
            );
        }
        let _ = writeln!(
            s,
            r##"<rect x="{ml}" y="{mt}" width="{pw}" height="{ph}" fill="none" stroke="#333"/>"##
        );
        let _ = writeln!(
            s,
            r#"<text x="{}" y="{}" font-size="15" text-anchor="middle">{}</text>"#,
            ml + pw / 2.0,
            h - 22.0,
            esc(&self.x_label)
        );
        let _ = writeln!(
            s,
            r#"<text x="22" y="{}" font-size="15" text-anchor="middle" transform="rotate(-90 22 {})">{}</text>"#,
            mt + ph / 2.0,
            mt + ph / 2.0,
            esc(&self.y_label)
        );
        // Series.
        let _ = writeln!(s, r#"<g clip-path="url(#plot)">"#);
        for ser in &self.series {
            let mut d = String::new();
            let mut pen_up = true;
            for (&x, &y) in ser.x.iter().zip(&ser.y) {
                if !x.is_finite() || !y.is_finite() || (self.log_y && y <= 0.0) {
                    pen_up = true;
                    continue;
                }
                let _ = write!(
                    d,
                    "{}{:.2},{:.2} ",
                    if pen_up { "M" } else { "L" },
                    sx(x),
                    sy(y)
                );
                pen_up = false;
            }
            let dash = if ser.dash.is_empty() {
                String::new()
            } else {
                format!(r#" stroke-dasharray="{}""#, ser.dash)
            };
            let _ = writeln!(
                s,
                r#"<path d="{d}" fill="none" stroke="{}" stroke-width="{}"{dash}/>"#,
                ser.color, ser.width
            );
        }
        let mut placed: Vec<(f64, f64)> = Vec::new();
        for m in &self.markers {
            if !(m.x.is_finite() && m.y.is_finite()) {
                continue;
            }
            let (x, y) = (sx(m.x), sy(m.y));
            // Labels of markers that nearly coincide are stacked instead of overprinted.
            let stacked = placed
                .iter()
                .filter(|(px, py)| (px - x).abs() < 60.0 && (py - y).abs() < 14.0)
                .count();
            placed.push((x, y));
            let y_label = y - 7.0 - 15.0 * stacked as f64;
            let _ = writeln!(
                s,
                r##"<circle cx="{x:.2}" cy="{y:.2}" r="5" fill="none" stroke="{}" stroke-width="2"/>"##,
                m.color
            );
            let _ = writeln!(
                s,
                r##"<text x="{:.2}" y="{:.2}" font-size="12" fill="#000">{}</text>"##,
                x + 7.0,
                y_label,
                esc(&m.label)
            );
        }
        let _ = writeln!(s, "</g>");
        // Legend (top-left inside the plot).
        let named: Vec<&Series> = self.series.iter().filter(|s| !s.name.is_empty()).collect();
        if !named.is_empty() {
            let lw = 12.0
                + 40.0
                + 7.5
                    * named
                        .iter()
                        .map(|s| s.name.chars().count())
                        .max()
                        .unwrap_or(0) as f64;
            let lh = 8.0 + 18.0 * named.len() as f64;
            let (lx, ly) = (ml + 10.0, mt + 10.0);
            let _ = writeln!(
                s,
                r##"<rect x="{lx}" y="{ly}" width="{lw}" height="{lh}" fill="white" fill-opacity="0.9" stroke="#999"/>"##
            );
            for (k, ser) in named.iter().enumerate() {
                let y = ly + 16.0 + 18.0 * k as f64;
                let dash = if ser.dash.is_empty() {
                    String::new()
                } else {
                    format!(r#" stroke-dasharray="{}""#, ser.dash)
                };
                let _ = writeln!(
                    s,
                    r#"<line x1="{}" y1="{:.2}" x2="{}" y2="{:.2}" stroke="{}" stroke-width="{}"{dash}/>"#,
                    lx + 8.0,
                    y - 4.0,
                    lx + 40.0,
                    y - 4.0,
                    ser.color,
                    ser.width + 0.4
                );
                let _ = writeln!(
                    s,
                    r#"<text x="{}" y="{y:.2}" font-size="13">{}</text>"#,
                    lx + 46.0,
                    esc(&ser.name)
                );
            }
        }
        let _ = writeln!(s, "</svg>");
        s
    }

    pub fn write_svg(&self, path: &std::path::Path) -> std::io::Result<()> {
        std::fs::write(path, self.to_svg())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_cover_the_range() {
        let t = nice_ticks(0.0, 50000.0, 10);
        assert_eq!(t.first(), Some(&0.0));
        assert_eq!(t.last(), Some(&50000.0));
        assert!(t.windows(2).all(|w| (w[1] - w[0] - 5000.0).abs() < 1e-6));
    }

    #[test]
    fn svg_has_labels_legend_and_markers() {
        let mut c = Chart::new("T", "speed (rpm)", "frequency (Hz)");
        c.series.push(Series::new(
            "mode 1",
            vec![0.0, 1.0],
            vec![1.0, 2.0],
            PALETTE[0],
        ));
        c.series
            .push(Series::new("1×", vec![0.0, 1.0], vec![0.0, 1.0], "#000").dashed("5,4"));
        c.markers.push(Marker {
            x: 0.5,
            y: 1.5,
            label: "7127 rpm".into(),
            color: "#d62728".into(),
        });
        let s = c.to_svg();
        for needle in [
            "speed (rpm)",
            "frequency (Hz)",
            "mode 1",
            "1×",
            "7127 rpm",
            "stroke-dasharray",
        ] {
            assert!(s.contains(needle), "{needle} missing");
        }
    }
}
