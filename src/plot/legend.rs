//! Where the legend goes so that it covers no data: the first corner of the plot whose
//! legend box no series passes through (the chart's preferred corner first), and where
//! every corner has data, headroom added above the data for the legend to sit in.
//!
//! Everything here is in plot fractions: (0, 0) the lower left and (1, 1) the upper
//! right corner of the plotting area.

use super::LegendCorner;

/// The legend's box as fractions of the plotting area, and its margin to the frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LegendBox {
    pub width: f64,
    pub height: f64,
    pub margin: f64,
}

/// The corner where the legend sits, and the fraction of the y span to add above the
/// data first (0 when a corner is free).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    pub corner: LegendCorner,
    pub headroom: f64,
}

/// Corners in the order they are tried after the preferred one.
const ORDER: [LegendCorner; 4] = [
    LegendCorner::UpperRight,
    LegendCorner::UpperLeft,
    LegendCorner::LowerRight,
    LegendCorner::LowerLeft,
];

/// Places the legend clear of `polylines` (each a series in plot fractions, `None`
/// where a point cannot be shown), trying `preferred` first.
pub fn place(
    polylines: &[Vec<Option<(f64, f64)>>],
    legend: LegendBox,
    preferred: LegendCorner,
) -> Placement {
    let corners = std::iter::once(preferred).chain(ORDER.into_iter().filter(|c| *c != preferred));
    for corner in corners {
        let rect = corner_rect(corner, legend);
        if !polylines.iter().any(|p| crosses(p, rect)) {
            return Placement {
                corner,
                headroom: 0.0,
            };
        }
    }
    // No corner is free: scale the data into the part of the height below the legend.
    let top = polylines
        .iter()
        .flatten()
        .flatten()
        .map(|p| p.1)
        .fold(0.0f64, f64::max)
        .clamp(0.0, 1.0);
    let room = 1.0 - legend.height - 2.0 * legend.margin;
    let headroom = if room > 0.2 {
        (top / room - 1.0).max(0.0)
    } else {
        0.0
    };
    let upper = matches!(
        preferred,
        LegendCorner::UpperLeft | LegendCorner::UpperRight
    );
    Placement {
        corner: if upper {
            preferred
        } else {
            LegendCorner::UpperRight
        },
        headroom,
    }
}

/// A rectangle `(x0, y0, x1, y1)` in plot fractions.
type Rect = (f64, f64, f64, f64);

fn corner_rect(corner: LegendCorner, l: LegendBox) -> Rect {
    let (m, w, h) = (l.margin, l.width, l.height);
    let (x0, x1) = match corner {
        LegendCorner::UpperLeft | LegendCorner::LowerLeft => (m, m + w),
        LegendCorner::UpperRight | LegendCorner::LowerRight => (1.0 - m - w, 1.0 - m),
    };
    let (y0, y1) = match corner {
        LegendCorner::LowerLeft | LegendCorner::LowerRight => (m, m + h),
        LegendCorner::UpperLeft | LegendCorner::UpperRight => (1.0 - m - h, 1.0 - m),
    };
    (x0, y0, x1, y1)
}

/// Whether a polyline has a point in `r` or a segment through it.
fn crosses(line: &[Option<(f64, f64)>], r: Rect) -> bool {
    let inside = |p: (f64, f64)| p.0 >= r.0 && p.0 <= r.2 && p.1 >= r.1 && p.1 <= r.3;
    if line.iter().flatten().any(|&p| inside(p)) {
        return true;
    }
    line.windows(2).any(|w| match (w[0], w[1]) {
        (Some(a), Some(b)) => segment_meets_rect(a, b, r),
        _ => false,
    })
}

/// Liang–Barsky: whether the segment a–b has a part inside `r`.
fn segment_meets_rect(a: (f64, f64), b: (f64, f64), r: Rect) -> bool {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - r.0),
        (dx, r.2 - a.0),
        (-dy, a.1 - r.1),
        (dy, r.3 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return false;
            }
        } else {
            let t = q / p;
            if p < 0.0 {
                t0 = t0.max(t);
            } else {
                t1 = t1.min(t);
            }
            if t0 > t1 {
                return false;
            }
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOX: LegendBox = LegendBox {
        width: 0.2,
        height: 0.1,
        margin: 0.01,
    };

    fn line(points: &[(f64, f64)]) -> Vec<Option<(f64, f64)>> {
        points.iter().copied().map(Some).collect()
    }

    #[test]
    fn a_rising_curve_leaves_the_upper_left_corner_free() {
        // A first-order step response: low on the left, at the top on the right.
        let step = line(
            &(0..=100)
                .map(|k| {
                    let t = k as f64 / 100.0;
                    (t, 0.95 * (1.0 - (-5.0 * t).exp()))
                })
                .collect::<Vec<_>>(),
        );
        let p = place(&[step], BOX, LegendCorner::UpperRight);
        assert_eq!(p.corner, LegendCorner::UpperLeft);
        assert_eq!(p.headroom, 0.0);
    }

    #[test]
    fn a_segment_through_the_box_counts_though_no_point_is_in_it() {
        // Two points only, the line between them crossing the upper right box.
        let diagonal = line(&[(0.5, 0.5), (1.0, 1.0)]);
        assert!(crosses(
            &diagonal,
            corner_rect(LegendCorner::UpperRight, BOX)
        ));
        assert!(!crosses(
            &diagonal,
            corner_rect(LegendCorner::UpperLeft, BOX)
        ));
        let p = place(&[diagonal], BOX, LegendCorner::UpperRight);
        assert_eq!(p.corner, LegendCorner::UpperLeft);
    }

    #[test]
    fn with_every_corner_taken_the_data_move_below_the_legend() {
        // A horizontal band across the whole plot, touching all four corner boxes.
        let top = line(&[(0.0, 0.96), (1.0, 0.96)]);
        let bottom = line(&[(0.0, 0.04), (1.0, 0.04)]);
        let p = place(&[top, bottom], BOX, LegendCorner::UpperRight);
        assert_eq!(p.corner, LegendCorner::UpperRight);
        // After scaling by 1/(1 + headroom) the top line lies under the legend box.
        let scaled = 0.96 / (1.0 + p.headroom);
        assert!(
            scaled <= 1.0 - BOX.height - 2.0 * BOX.margin + 1e-12,
            "{scaled}"
        );
        assert!(p.headroom > 0.0);
    }
}
