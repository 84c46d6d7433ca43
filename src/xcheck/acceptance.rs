//! The FMI cross-check's acceptance test of a result against a reference, as fmpy's
//! cross-check validation defines it:
//!
//! - the result has at least two samples, starts at or before the start time and reaches
//!   the stop time, and contains every signal of the reference;
//! - for each signal the reference is resampled (linear interpolation, the first of
//!   samples at equal times kept) onto [`BAND_SAMPLES`] uniform points from start to stop
//!   time; a band of ± [`BAND_HALF_WIDTH`] of the resampled signal's range (of its
//!   magnitude, or 0.5 when it is constant zero, for a constant signal) is laid around it,
//!   widened by a running minimum/maximum over [`FILTER_SAMPLES`] band samples so that a
//!   result slightly early or late at a jump is not an outlier;
//! - the result's samples between start and stop time that lie outside the band
//!   (interpolated at their times) are outliers; more than [`MAX_OUTLIER_FRACTION`] of all
//!   of the result's samples outlying in any one signal fails the result.

/// Uniform samples of the band between start and stop time.
pub const BAND_SAMPLES: usize = 1000;
/// Width of the running minimum/maximum that widens the band in time, in band samples
/// (odd: centred on each sample).
pub const FILTER_SAMPLES: usize = 21;
/// Half-width of the band as a fraction of the reference signal's range.
pub const BAND_HALF_WIDTH: f64 = 0.1;
/// Largest accepted fraction of a signal's samples outside its band.
pub const MAX_OUTLIER_FRACTION: f64 = 0.1;

/// A table of signals over time: `time` strictly the first column.
#[derive(Clone, Debug, PartialEq)]
pub struct Signals {
    pub time: Vec<f64>,
    /// (name, values), each as long as `time`.
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Signals {
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
    }
}

/// Why a result fails the acceptance test.
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    TooFewSamples(usize),
    StartsLate { first: f64, start: f64 },
    EndsEarly { last: f64, stop: f64 },
    MissingSignal(String),
    Outliers { signal: String, fraction: f64 },
}

impl std::fmt::Display for Rejection {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Rejection::TooFewSamples(n) => {
                write!(f, "the result has {n} samples, at least two are needed")
            }
            Rejection::StartsLate { first, start } => write!(
                f,
                "the result starts at {first} s, after the start time {start} s"
            ),
            Rejection::EndsEarly { last, stop } => write!(
                f,
                "the result ends at {last} s, before the stop time {stop} s"
            ),
            Rejection::MissingSignal(name) => {
                write!(f, "the result lacks the reference signal `{name}`")
            }
            Rejection::Outliers { signal, fraction } => write!(
                f,
                "{:.1} % of the samples of `{signal}` lie outside the band (at most {} % allowed)",
                100.0 * fraction,
                100.0 * MAX_OUTLIER_FRACTION
            ),
        }
    }
}

/// The acceptance test of `result` against `reference` over `[start, stop]`; on success
/// the largest outlier fraction of any signal.
pub fn accept(
    result: &Signals,
    reference: &Signals,
    start: f64,
    stop: f64,
) -> Result<f64, Rejection> {
    let n = result.time.len();
    if n < 2 {
        return Err(Rejection::TooFewSamples(n));
    }
    if result.time[0] > start {
        return Err(Rejection::StartsLate {
            first: result.time[0],
            start,
        });
    }
    if result.time[n - 1] < stop {
        return Err(Rejection::EndsEarly {
            last: result.time[n - 1],
            stop,
        });
    }
    let mut worst: f64 = 0.0;
    for (name, reference_values) in &reference.columns {
        let values = result
            .column(name)
            .ok_or_else(|| Rejection::MissingSignal(name.clone()))?;
        let band = Band::around(&reference.time, reference_values, start, stop);
        let fraction = band.outlier_fraction(&result.time, values);
        if fraction > MAX_OUTLIER_FRACTION {
            return Err(Rejection::Outliers {
                signal: name.clone(),
                fraction,
            });
        }
        worst = worst.max(fraction);
    }
    Ok(worst)
}

/// The tolerance band around one reference signal, on a uniform time grid.
#[derive(Clone, Debug)]
pub struct Band {
    pub time: Vec<f64>,
    pub lower: Vec<f64>,
    pub upper: Vec<f64>,
}

impl Band {
    pub fn around(reference_time: &[f64], reference: &[f64], start: f64, stop: f64) -> Band {
        let time = uniform_grid(start, stop, BAND_SAMPLES);
        let (t, y) = first_of_equal_times(reference_time, reference);
        let resampled: Vec<f64> = time.iter().map(|&x| interpolate(&t, &y, x)).collect();
        let half_width = band_half_width(&resampled);
        let lower = running_extremum(&resampled, FILTER_SAMPLES, f64::min)
            .into_iter()
            .map(|v| v - half_width)
            .collect();
        let upper = running_extremum(&resampled, FILTER_SAMPLES, f64::max)
            .into_iter()
            .map(|v| v + half_width)
            .collect();
        Band { time, lower, upper }
    }

    /// Samples of `values` at `time` within the band's time span and outside its limits,
    /// as a fraction of all samples.
    pub fn outlier_fraction(&self, time: &[f64], values: &[f64]) -> f64 {
        let (first, last) = (self.time[0], self.time[self.time.len() - 1]);
        let outliers = time
            .iter()
            .zip(values)
            .filter(|&(&t, &y)| {
                t >= first
                    && t <= last
                    && (y < interpolate(&self.time, &self.lower, t)
                        || y > interpolate(&self.time, &self.upper, t))
            })
            .count();
        outliers as f64 / time.len().max(1) as f64
    }
}

fn uniform_grid(start: f64, stop: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| {
            if i + 1 == n {
                stop
            } else {
                start + (stop - start) * i as f64 / (n - 1) as f64
            }
        })
        .collect()
}

/// At an event a result has two samples at one time; the one before the event is the
/// reference's value there.
fn first_of_equal_times(time: &[f64], values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut t = Vec::with_capacity(time.len());
    let mut y = Vec::with_capacity(time.len());
    for (&ti, &yi) in time.iter().zip(values) {
        if t.last().is_none_or(|&last| ti > last) {
            t.push(ti);
            y.push(yi);
        }
    }
    (t, y)
}

/// Piecewise-linear interpolation in increasing `xs`, held constant beyond its ends.
fn interpolate(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    if x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let i = xs.partition_point(|&v| v <= x);
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

fn band_half_width(y: &[f64]) -> f64 {
    let lo = y.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = y.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if lo == hi {
        if lo == 0.0 {
            0.5
        } else {
            lo.abs() * BAND_HALF_WIDTH
        }
    } else {
        (hi - lo) * BAND_HALF_WIDTH
    }
}

/// The extremum of each centred window of `size` samples, the window cut at the ends.
fn running_extremum(y: &[f64], size: usize, pick: fn(f64, f64) -> f64) -> Vec<f64> {
    let half = size / 2;
    (0..y.len())
        .map(|i| {
            let window = &y[i.saturating_sub(half)..(i + half + 1).min(y.len())];
            window.iter().copied().reduce(pick).unwrap_or(f64::NAN)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(t0: f64, t1: f64, n: usize, offset: impl Fn(usize) -> f64) -> Signals {
        let time = uniform_grid(t0, t1, n);
        let y = time
            .iter()
            .enumerate()
            .map(|(i, t)| (2.0 * std::f64::consts::PI * t).sin() + offset(i))
            .collect();
        Signals {
            time,
            columns: vec![("y".into(), y)],
        }
    }

    #[test]
    fn a_result_within_the_band_passes() {
        let reference = sine(0.0, 2.0, 201, |_| 0.0);
        // 5 % of the range (2) off everywhere, on a different grid: inside ±10 %.
        let result = sine(0.0, 2.0, 377, |_| 0.1);
        let worst = accept(&result, &reference, 0.0, 2.0).unwrap();
        assert_eq!(worst, 0.0);
    }

    #[test]
    fn twenty_percent_of_samples_outside_fail() {
        let reference = sine(0.0, 2.0, 201, |_| 0.0);
        // Every fifth sample 0.5 (25 % of the range) off: outside even the widened band,
        // whose running extremum over ±0.02 s moves a sine by at most 2π·0.02 ≈ 0.13.
        let result = sine(0.0, 2.0, 500, |i| if i % 5 == 0 { 0.5 } else { 0.0 });
        match accept(&result, &reference, 0.0, 2.0) {
            Err(Rejection::Outliers { signal, fraction }) => {
                assert_eq!(signal, "y");
                assert!((fraction - 0.2).abs() < 0.01, "{fraction}");
            }
            other => panic!("expected outliers, got {other:?}"),
        }
    }

    #[test]
    fn a_few_outliers_are_tolerated() {
        let reference = sine(0.0, 2.0, 201, |_| 0.0);
        let result = sine(0.0, 2.0, 500, |i| if i % 20 == 0 { 0.5 } else { 0.0 });
        let worst = accept(&result, &reference, 0.0, 2.0).unwrap();
        assert!((worst - 0.05).abs() < 0.005, "{worst}");
    }

    #[test]
    fn a_result_that_stops_early_fails() {
        let reference = sine(0.0, 2.0, 201, |_| 0.0);
        let result = sine(0.0, 1.5, 151, |_| 0.0);
        assert_eq!(
            accept(&result, &reference, 0.0, 2.0),
            Err(Rejection::EndsEarly {
                last: 1.5,
                stop: 2.0
            })
        );
    }

    #[test]
    fn a_result_that_starts_late_or_has_one_sample_fails() {
        let reference = sine(0.0, 2.0, 201, |_| 0.0);
        let late = sine(0.5, 2.0, 151, |_| 0.0);
        assert!(matches!(
            accept(&late, &reference, 0.0, 2.0),
            Err(Rejection::StartsLate { .. })
        ));
        let single = Signals {
            time: vec![2.0],
            columns: vec![("y".into(), vec![0.0])],
        };
        assert_eq!(
            accept(&single, &reference, 0.0, 2.0),
            Err(Rejection::TooFewSamples(1))
        );
    }

    #[test]
    fn a_missing_signal_fails_and_extra_signals_are_ignored() {
        let reference = sine(0.0, 1.0, 101, |_| 0.0);
        let mut result = reference.clone();
        result.columns[0].0 = "z".into();
        assert_eq!(
            accept(&result, &reference, 0.0, 1.0),
            Err(Rejection::MissingSignal("y".into()))
        );
        result.columns.push(reference.columns[0].clone());
        assert_eq!(accept(&result, &reference, 0.0, 1.0), Ok(0.0));
    }

    #[test]
    fn a_step_a_little_late_is_inside_the_widened_band() {
        // The reference, sampled every 10 ms, steps from 0 to 1 at t = 0.5 (two samples
        // there); a result stepping 5 ms later lies outside the ±0.1 band in between, but
        // within the running extremum of 21 band samples (±10 ms at 1 s / 999).
        let mut ref_time: Vec<f64> = (0..=100).map(|i| i as f64 / 100.0).collect();
        ref_time.insert(51, 0.5);
        let ref_y: Vec<f64> = (0..ref_time.len()).map(|i| f64::from(i > 50)).collect();
        let reference = Signals {
            time: ref_time,
            columns: vec![("y".into(), ref_y)],
        };
        let time = uniform_grid(0.0, 1.0, 1001);
        let late: Vec<f64> = time.iter().map(|&t| f64::from(t >= 0.505)).collect();
        let result = Signals {
            time: time.clone(),
            columns: vec![("y".into(), late)],
        };
        assert_eq!(accept(&result, &reference, 0.0, 1.0), Ok(0.0));
        // 50 ms late: outliers from 11 ms after the step (the band's lower limit then
        // exceeds 0) to 50 ms, about 4 % of the samples.
        let very_late: Vec<f64> = time.iter().map(|&t| f64::from(t >= 0.55)).collect();
        let band = Band::around(&reference.time, &reference.columns[0].1, 0.0, 1.0);
        let fraction = band.outlier_fraction(&time, &very_late);
        assert!(fraction > 0.03 && fraction < 0.05, "{fraction}");
    }

    #[test]
    fn a_constant_reference_gets_a_band_of_its_magnitude_or_one_half_at_zero() {
        assert_eq!(band_half_width(&[2.0, 2.0]), 0.2);
        assert_eq!(band_half_width(&[-3.0, -3.0]), 0.30000000000000004);
        assert_eq!(band_half_width(&[0.0, 0.0]), 0.5);
        assert_eq!(band_half_width(&[1.0, 3.0]), 0.2);
    }
}
