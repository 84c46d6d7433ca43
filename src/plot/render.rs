//! Drawing the chart model with plotters: one panel per chart, stacked into one SVG or
//! PNG image.

use std::ops::Range;
use std::path::Path;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;

use super::legend::{self, LegendBox, Placement};
use super::pixel_text::PixelText;
use super::thin::clip_polyline;
use super::ticks::{log_tick_label, tick_label, ticks, Ticks};
use super::{Axis, Chart, Dash, LegendCorner, Marker, Rgb, Scale, Style};

/// Sizes of the layout in pixels of a chart's nominal size (plotters' font sizes).
const TITLE_FONT: i32 = 22;
const LABEL_FONT: i32 = 13;
const AXIS_FONT: i32 = 15;
/// Dash and gap lengths of `Dash::Dashed` and `Dash::Dotted`.
const DASHED: (i32, i32) = (7, 4);
const DOTTED: (i32, i32) = (2, 3);
/// Both formats are drawn at twice the nominal size: plotters places everything on
/// whole pixels, which makes lines visibly stepped at 1×; the SVG declares the nominal
/// size (its viewBox keeps the drawing), the PNG keeps the pixels — and its bitmap
/// font is then drawn at twice its size, where it reads well.
const OVERSAMPLE: i32 = 2;

pub(super) fn svg(charts: &[Chart]) -> Result<String, String> {
    let (width, height) = stacked_size(charts);
    let mut s = String::new();
    {
        let size = (width * OVERSAMPLE as u32, height * OVERSAMPLE as u32);
        let root = SVGBackend::with_string(&mut s, size).into_drawing_area();
        draw_stacked(charts, root)?;
    }
    // plotters writes `<svg width=".." height=".." viewBox="0 0 .. ..">`: declare
    // the nominal size, keep the oversampled viewBox.
    let Some(open) = s.find("<svg ") else {
        return Err("plotters wrote no <svg> element".into());
    };
    let end = s[open..].find('>').map_or(s.len(), |e| open + e);
    let head = s[open..end]
        .replacen(
            &format!("width=\"{}\"", width * OVERSAMPLE as u32),
            &format!("width=\"{width}\""),
            1,
        )
        .replacen(
            &format!("height=\"{}\"", height * OVERSAMPLE as u32),
            &format!("height=\"{height}\""),
            1,
        );
    s.replace_range(open..end, &head);
    Ok(s)
}

pub(super) fn png(charts: &[Chart], path: &Path) -> Result<(), String> {
    let (width, height) = stacked_size(charts);
    let size = (width * OVERSAMPLE as u32, height * OVERSAMPLE as u32);
    let root = PixelText(BitMapBackend::new(path, size)).into_drawing_area();
    draw_stacked(charts, root)
}

/// The nominal size of the stacked image (the widest chart, the heights added).
fn stacked_size(charts: &[Chart]) -> (u32, u32) {
    let width = charts.iter().map(|c| c.size.0).max().unwrap_or(0);
    let height = charts
        .iter()
        .map(|c| c.size.1)
        .fold(0u32, u32::saturating_add);
    (width.min(1 << 14), height.min(1 << 15))
}

fn draw_stacked<DB: DrawingBackend>(
    charts: &[Chart],
    root: DrawingArea<DB, Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut rest = root.clone();
    for chart in charts {
        let (panel, below) = rest.split_vertically(chart.size.1 as i32 * OVERSAMPLE);
        draw_panel(chart, &panel)?;
        rest = below;
    }
    root.present().map_err(|e| e.to_string())
}

/// A nominal length in drawn pixels.
const fn px(v: i32) -> i32 {
    v * OVERSAMPLE
}

fn font(size: i32) -> FontDesc<'static> {
    ("sans-serif", px(size)).into_font()
}

/// One axis as drawn: its range and ticks in axis space (log10 of the value on a log
/// axis).
struct Frame {
    scale: Scale,
    lo: f64,
    hi: f64,
    ticks: Ticks,
}

impl Frame {
    /// Fits the axis to `data` (fraction `pad` of the span added on both sides of a
    /// linear axis; whole decades on a log axis) unless it has a fixed range.
    fn fit(axis: &Axis, data: impl Iterator<Item = f64>, pad: f64) -> Frame {
        let to_axis = |v: f64| axis_value(axis.scale, v);
        let fixed = axis.range.and_then(|(a, b)| {
            let (a, b) = (to_axis(a)?, to_axis(b)?);
            (b > a).then_some((a, b))
        });
        let (lo, hi) = fixed.unwrap_or_else(|| {
            let (lo, hi) = data
                .filter_map(to_axis)
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                    (lo.min(v), hi.max(v))
                });
            match axis.scale {
                Scale::Linear => padded(lo, hi, pad),
                Scale::Log => decades(lo, hi),
            }
        });
        Frame {
            scale: axis.scale,
            lo,
            hi,
            ticks: ticks(axis.scale, lo, hi),
        }
    }

    /// The same axis with `fraction` of its span added above (room for the legend).
    fn with_headroom(self, fraction: f64) -> Frame {
        if fraction <= 0.0 {
            return self;
        }
        let hi = self.lo + (self.hi - self.lo) * (1.0 + fraction);
        let hi = match self.scale {
            Scale::Linear => hi,
            Scale::Log => hi.ceil(),
        };
        Frame {
            scale: self.scale,
            lo: self.lo,
            hi,
            ticks: ticks(self.scale, self.lo, hi),
        }
    }

    /// A value's position along the axis, 0 at `lo` and 1 at `hi`.
    fn fraction(&self, v: f64) -> Option<f64> {
        axis_value(self.scale, v).map(|a| (a - self.lo) / (self.hi - self.lo))
    }

    fn coord(&self) -> AxisCoord {
        AxisCoord {
            linear: (self.lo..self.hi).into(),
            ticks: self.ticks.clone(),
        }
    }

    fn label(&self, t: f64) -> String {
        match self.scale {
            Scale::Linear => tick_label(t, self.hi - self.lo),
            Scale::Log => log_tick_label(t),
        }
    }
}

/// A linear plotters coordinate in axis space with our own ticks (plotters' own would
/// put log-axis labels between decades and cannot be told the minor grid).
struct AxisCoord {
    linear: RangedCoordf64,
    ticks: Ticks,
}

impl Ranged for AxisCoord {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        self.linear.map(value, limit)
    }
    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.ticks.minor.clone()
        } else {
            self.ticks.major.clone()
        }
    }
    fn range(&self) -> Range<f64> {
        self.linear.range()
    }
}

/// A data value in axis space; `None` where the axis cannot show it.
fn axis_value(scale: Scale, v: f64) -> Option<f64> {
    match scale {
        Scale::Linear => v.is_finite().then_some(v),
        Scale::Log => (v.is_finite() && v > 0.0).then(|| v.log10()),
    }
}

fn padded(lo: f64, hi: f64, pad: f64) -> (f64, f64) {
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-300 * lo.abs().max(1.0) {
        let d = lo.abs().max(1.0) * 0.05;
        (lo - d, hi + d)
    } else {
        (lo - pad * span, hi + pad * span)
    }
}

fn decades(lo: f64, hi: f64) -> (f64, f64) {
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let (lo, hi) = (lo.floor(), hi.ceil());
    if hi > lo {
        (lo, hi)
    } else {
        (lo - 1.0, hi + 1.0)
    }
}

fn color(c: Rgb) -> RGBColor {
    RGBColor(c.0, c.1, c.2)
}

fn draw_panel<DB: DrawingBackend>(
    chart: &Chart,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let points = chart
        .series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .chain(chart.markers.iter().map(|m| m.at))
        .filter(|&(px, py)| {
            axis_value(chart.x.scale, px).is_some() && axis_value(chart.y.scale, py).is_some()
        });
    let x = Frame::fit(&chart.x, points.clone().map(|p| p.0), 0.0);
    let y = Frame::fit(&chart.y, points.map(|p| p.1), 0.05);
    let area = titled(area, &chart.title)?;
    let placement = legend_placement(chart, &area, &x, &y)?;
    let y = y.with_headroom(placement.headroom);
    let mut ctx = ChartBuilder::on(&area)
        .margin(px(12))
        .margin_right(px(28))
        .x_label_area_size(px(45))
        .y_label_area_size(px(75))
        .build_cartesian_2d(x.coord(), y.coord())
        .map_err(e)?;
    ctx.configure_mesh()
        .x_desc(&chart.x.label)
        .y_desc(&chart.y.label)
        .label_style(font(LABEL_FONT))
        .axis_desc_style(font(AXIS_FONT))
        .set_all_tick_mark_size(px(5))
        .axis_style(RGBColor(51, 51, 51).stroke_width(px(1) as u32))
        .bold_line_style(RGBColor(220, 220, 220).stroke_width(px(1) as u32))
        .light_line_style(RGBColor(243, 243, 243).stroke_width(px(1) as u32))
        .x_label_formatter(&|v| x.label(*v))
        .y_label_formatter(&|v| y.label(*v))
        .draw()
        .map_err(e)?;
    ctx.draw_series(std::iter::once(Rectangle::new(
        [(x.lo, y.lo), (x.hi, y.hi)],
        RGBColor(51, 51, 51).stroke_width(px(1) as u32),
    )))
    .map_err(e)?;

    draw_lines(&mut ctx, chart, &x, &y)?;
    draw_markers(&mut ctx, &area, chart, &x, &y)?;

    if chart.series.iter().any(|s| !s.name.is_empty()) {
        ctx.configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(RGBColor(153, 153, 153))
            .label_font(font(LABEL_FONT))
            .margin(px(8))
            .legend_area_size(px(32))
            .position(match placement.corner {
                LegendCorner::UpperLeft => SeriesLabelPosition::UpperLeft,
                LegendCorner::UpperRight => SeriesLabelPosition::UpperRight,
                LegendCorner::LowerLeft => SeriesLabelPosition::LowerLeft,
                LegendCorner::LowerRight => SeriesLabelPosition::LowerRight,
            })
            .draw()
            .map_err(e)?;
    }
    Ok(())
}

/// The area below the chart's title, the title wrapped at word boundaries into as many
/// lines as it needs (never cut).
fn titled<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
) -> Result<DrawingArea<DB, Shift>, String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let style = font(TITLE_FONT);
    let width = area.dim_in_pixel().0 as i64 - i64::from(px(40));
    let fits = |text: &str| -> Result<bool, String> {
        Ok(i64::from(
            area.estimate_text_size(text, &TextStyle::from(style.clone()))
                .map_err(e)?
                .0,
        ) <= width)
    };
    let mut lines: Vec<String> = Vec::new();
    for word in title.split_whitespace() {
        match lines.last_mut() {
            Some(line) if fits(&format!("{line} {word}"))? => {
                line.push(' ');
                line.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    // A margin above the first line, as plotters' own caption keeps.
    let mut below = if lines.is_empty() {
        area.clone()
    } else {
        area.margin(px(8), 0, 0, 0)
    };
    for line in &lines {
        below = below.titled(line, style.clone()).map_err(e)?;
    }
    Ok(below)
}

/// Where the legend covers no data ([`legend::place`]), from the legend's estimated
/// size in the plotting area that the layout below leaves.
fn legend_placement<DB: DrawingBackend>(
    chart: &Chart,
    area: &DrawingArea<DB, Shift>,
    x: &Frame,
    y: &Frame,
) -> Result<Placement, String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let named: Vec<&str> = chart
        .series
        .iter()
        .map(|s| s.name.as_str())
        .filter(|n| !n.is_empty())
        .collect();
    let (w, h) = area.dim_in_pixel();
    // The plotting area: the panel less the label areas and margins of `draw_panel`.
    let plot_w = f64::from(w as i32 - px(75) - px(12) - px(28)).max(1.0);
    let plot_h = f64::from(h as i32 - px(45) - 2 * px(12)).max(1.0);
    let label = font(LABEL_FONT);
    let mut text_w = 0;
    for n in &named {
        text_w = text_w.max(
            area.estimate_text_size(n, &TextStyle::from(label.clone()))
                .map_err(e)?
                .0 as i32,
        );
    }
    let legend = LegendBox {
        width: f64::from(text_w + px(32) + 2 * px(8)) / plot_w,
        height: f64::from(named.len() as i32 * px(LABEL_FONT + 4) + 2 * px(8)) / plot_h,
        margin: f64::from(px(8)) / plot_w.min(plot_h),
    };
    let in_plot = |&(px, py): &(f64, f64)| Some((x.fraction(px)?, y.fraction(py)?));
    let mut lines: Vec<Vec<Option<(f64, f64)>>> = chart
        .series
        .iter()
        .map(|s| s.points.iter().map(in_plot).collect())
        .collect();
    lines.extend(chart.markers.iter().map(|m| vec![in_plot(&m.at)]));
    if named.is_empty() {
        return Ok(Placement {
            corner: chart.legend,
            headroom: 0.0,
        });
    }
    Ok(legend::place(&lines, legend, chart.legend))
}

/// The chart's coordinate system in plotters.
type Plot<'a, DB> = ChartContext<'a, DB, Cartesian2d<AxisCoord, AxisCoord>>;

/// The series, cut to the plot, each listed once in the legend.
fn draw_lines<DB: DrawingBackend>(
    ctx: &mut Plot<'_, DB>,
    chart: &Chart,
    x: &Frame,
    y: &Frame,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    for s in &chart.series {
        if matches!(s.style.dash, Dash::Dots | Dash::Crosses) {
            draw_marks(ctx, s, x, y)?;
            continue;
        }
        let mapped: Vec<Option<(f64, f64)>> = s
            .points
            .iter()
            .map(|&(px, py)| Some((axis_value(x.scale, px)?, axis_value(y.scale, py)?)))
            .collect();
        let mut runs = clip_polyline(&mapped, ((x.lo, x.hi), (y.lo, y.hi)));
        if runs.is_empty() {
            runs.push(Vec::new()); // still listed in the legend
        }
        let stroke = color(s.style.color).stroke_width(px(s.style.width as i32) as u32);
        for (k, run) in runs.into_iter().enumerate() {
            let anno = match dash_pattern(s.style.dash) {
                None => ctx.draw_series(LineSeries::new(run, stroke)),
                Some((on, off)) => ctx.draw_series(DashedLineSeries::new(run, on, off, stroke)),
            }
            .map_err(e)?;
            if k == 0 && !s.name.is_empty() {
                let style = s.style;
                anno.label(s.name.clone())
                    .legend(move |(lx, ly)| legend_sample(style, lx, ly));
            }
        }
    }
    Ok(())
}

/// A series of marks without a line, listed once in the legend.
fn draw_marks<DB: DrawingBackend>(
    ctx: &mut Plot<'_, DB>,
    s: &super::Series,
    x: &Frame,
    y: &Frame,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let inside: Vec<(f64, f64)> = s
        .points
        .iter()
        .filter_map(|&(px, py)| Some((axis_value(x.scale, px)?, axis_value(y.scale, py)?)))
        .filter(|(px, py)| (x.lo..=x.hi).contains(px) && (y.lo..=y.hi).contains(py))
        .collect();
    let size = px(s.style.width as i32 + 2);
    let c = color(s.style.color);
    let named = !s.name.is_empty();
    let at = |lx: i32| lx + px(12);
    if s.style.dash == Dash::Dots {
        let fill = c.filled();
        let anno = ctx
            .draw_series(inside.into_iter().map(|p| Circle::new(p, size, fill)))
            .map_err(e)?;
        if named {
            anno.label(s.name.clone())
                .legend(move |(lx, ly)| Circle::new((at(lx), ly), size, fill));
        }
    } else {
        let stroke = c.stroke_width(px(1) as u32);
        let anno = ctx
            .draw_series(inside.into_iter().map(|p| Cross::new(p, size, stroke)))
            .map_err(e)?;
        if named {
            anno.label(s.name.clone())
                .legend(move |(lx, ly)| Cross::new((at(lx), ly), size, stroke));
        }
    }
    Ok(())
}

/// The markers: a ring at each point and its label beside it.
fn draw_markers<DB: DrawingBackend>(
    ctx: &mut Plot<'_, DB>,
    area: &DrawingArea<DB, Shift>,
    chart: &Chart,
    x: &Frame,
    y: &Frame,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let e = |x: DrawingAreaErrorKind<DB::ErrorType>| x.to_string();
    let plot_right = ctx.backend_coord(&(x.hi, y.hi)).0;
    let shown: Vec<(&Marker, (f64, f64))> = chart
        .markers
        .iter()
        .filter_map(|m| {
            let at = axis_value(x.scale, m.at.0).zip(axis_value(y.scale, m.at.1))?;
            ((x.lo..=x.hi).contains(&at.0) && (y.lo..=y.hi).contains(&at.1)).then_some((m, at))
        })
        .collect();
    // Labels keep clear of every ring and of each other.
    let ring = px(5);
    let mut taken: Vec<PixelBox> = shown
        .iter()
        .map(|(_, at)| {
            let (cx, cy) = ctx.backend_coord(at);
            PixelBox {
                x0: cx - ring,
                y0: cy - ring,
                x1: cx + ring,
                y1: cy + ring,
            }
        })
        .collect();
    for (m, at) in shown {
        let text = font(LABEL_FONT).color(&BLACK);
        let size = area.estimate_text_size(&m.label, &text).map_err(e)?;
        let point = ctx.backend_coord(&at);
        let offset = label_offset(
            point,
            (size.0 as i32, size.1 as i32),
            plot_right,
            &mut taken,
        );
        let stroke = color(m.color).stroke_width(px(2) as u32);
        ctx.draw_series(std::iter::once(
            EmptyElement::at(at)
                + Circle::new((0, 0), ring, stroke)
                + Text::new(m.label.clone(), offset, text),
        ))
        .map_err(e)?;
    }
    Ok(())
}

/// Where a marker's label goes, relative to its point: up and to the right, to the
/// left where it would leave the plot, and moved up a line at a time while it would
/// cover an earlier label (critical speeds of two modes often coincide).
fn label_offset(
    point: (i32, i32),
    (width, height): (i32, i32),
    plot_right: i32,
    taken: &mut Vec<PixelBox>,
) -> (i32, i32) {
    let gap = px(7);
    let dx = if point.0 + gap + width > plot_right {
        -gap - width
    } else {
        gap
    };
    let mut dy = -gap - height;
    let boxed = |dy: i32| PixelBox {
        x0: point.0 + dx,
        y0: point.1 + dy,
        x1: point.0 + dx + width,
        y1: point.1 + dy + height,
    };
    while taken.iter().any(|t| t.overlaps(&boxed(dy))) && dy > -px(400) {
        dy -= height + px(2);
    }
    taken.push(boxed(dy));
    (dx, dy)
}

/// A rectangle in drawn pixels.
struct PixelBox {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

impl PixelBox {
    fn overlaps(&self, o: &PixelBox) -> bool {
        self.x0 < o.x1 && o.x0 < self.x1 && self.y0 < o.y1 && o.y0 < self.y1
    }
}

/// Dash and gap lengths in drawn pixels; `None` for a solid line.
fn dash_pattern(dash: Dash) -> Option<(i32, i32)> {
    match dash {
        Dash::Solid => None,
        Dash::Dashed => Some((px(DASHED.0), px(DASHED.1))),
        Dash::Dotted => Some((px(DOTTED.0), px(DOTTED.1))),
        Dash::Dots | Dash::Crosses => None,
    }
}

/// The short line in the legend, in the series' own stroke (a solid one is a single
/// dash as long as the sample).
fn legend_sample(
    style: Style,
    x: i32,
    y: i32,
) -> DashedPathElement<std::vec::IntoIter<(i32, i32)>, i32> {
    const LENGTH: i32 = px(24);
    let (on, off) = dash_pattern(style.dash).unwrap_or((LENGTH, 1));
    let stroke = color(style.color).stroke_width(px(style.width as i32) as u32);
    DashedPathElement::new(vec![(x, y), (x + LENGTH, y)], on, off, stroke)
}
