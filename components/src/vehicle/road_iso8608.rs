//! `Vehicle.RoadIso8608`: a random road profile with the displacement power spectral
//! density of ISO 8608, seen by the wheels of a vehicle travelling at a given speed.
//!
//! **Spectrum.** ISO 8608 gives the one-sided displacement PSD as a function of the
//! spatial frequency n (cycles/m)
//!
//! ```text
//! Gd(n) = Gd(n0) · (n / n0)^−2,   n0 = 0.1 cycles/m
//! ```
//!
//! with Gd(n0) the geometric mean of each class (ISO 8608:1995, table 1; unchanged in
//! ISO 8608:2016), in 10⁻⁶ m³:
//!
//! | class | A | B | C | D | E | F | G | H |
//! |---|---|---|---|---|---|---|---|---|
//! | `roadClass` | 1 | 2 | 3 | 4 | 5 | 6 | 7 | 8 |
//! | Gd(n0) | 16 | 64 | 256 | 1024 | 4096 | 16384 | 65536 | 262144 |
//!
//! The class is the number 1–8 (A–H); anything else is a build error on `roadClass`.
//! The profile covers the band `nMin`–`nMax`, by default ISO 8608's classification band
//! 0.011–2.83 cycles/m (wavelengths 91 m to 0.35 m), which is also the band a ride
//! model at 20 m/s needs (0.2–57 Hz).
//!
//! **Profile.** A sum of sinusoids at the harmonics n_k = k/L of a period L with
//! amplitudes √(2·Gd(n_k)·Δn), Δn = 1/L, and independent uniform random phases: its
//! variance in each band Δn is exactly Gd·Δn. It is synthesised once, when the block is
//! built, by an inverse FFT onto a grid of 2¹⁶ points spaced Δx = min(0.05 m,
//! 1/(4·nMax)) (L = 3,277 m with the default band: the profile repeats after 164 s at
//! 20 m/s), together with its exact slope; between grid points height and slope are
//! cubic Hermite interpolants, so the height is continuously differentiable and its
//! rate consistent with it (interpolation error below 0.2 % of the amplitude at the
//! shortest default wavelength).
//!
//! **Randomness.** The phases come from SplitMix64 (Steele, Lea & Flood 2014) seeded
//! with `seed`: a dozen lines implemented here rather than a crate's generator, so that
//! a seed gives the same road on every platform and in every future version (general
//! purpose generators do not promise a stable stream). The same seed gives the same
//! profile; another seed an independent one.
//!
//! **Tracks.** The left and the right track are independent realisations (the phases of
//! the right track follow those of the left in the same stream). Measured roads show
//! coherence between the tracks at long wavelengths; independent tracks overstate the
//! roll input there and are the conservative choice for roll.
//!
//! **Wheels and the moving reference.** The vehicle models live in a reference frame
//! that travels at `speed` along ground x (a Galilean frame, so the dynamics are those of
//! ground axes), which keeps every position state small: at 20 m/s absolute positions
//! would reach hundreds of metres and their relative tolerance would swamp micrometre
//! bearing deflections. The road block therefore gets the travelled distance from the
//! speed: a wheel at `wheels[k] = {x, y}` in the reference frame is at distance
//! `s_k = speed·t + ds + x` along its track (left for y ≥ 0, right for y < 0), where the
//! input `ds` (default 0) is the vehicle's surge displacement in the reference frame and
//! `dv` its rate. A rear wheel a wheelbase l behind a front wheel on the same track thus
//! sees exactly the front profile delayed by l/speed.
//!
//! Outputs per wheel: road height `z_k = h(s_k)` and its rate `ż_k = h′(s_k)·(speed +
//! dv)`, and the same as contact-point position `{x, y, z_k}` and velocity `{0, 0, ż_k}`
//! in ground components of the reference frame, the road end of a corner spring.
//!
//! Deterministic inputs (bump, step, sine) for tests come from the general sources
//! (`Blocks.Sources.Step`, `Sine`, `TimeTable`) wired to the corner springs.

use nalgebra::Complex;
use std::f64::consts::PI;

use crate::block::{Block, BlockClass, BlockType, Feedthrough, Interface, PortSpec};
use crate::params::ParamError;

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<RoadIso8608>();

/// ISO 8608 reference spatial frequency, cycles/m.
pub const N0: f64 = 0.1;

/// Gd(n0) of classes A–H (geometric means, ISO 8608 table 1), m³.
pub const GD_N0: [f64; 8] = [
    16e-6, 64e-6, 256e-6, 1024e-6, 4096e-6, 16384e-6, 65536e-6, 262144e-6,
];

/// Grid points of the synthesised profile (a power of two for the FFT).
const GRID: usize = 1 << 16;

crate::params! {
    /// Parameters of [`RoadIso8608`].
    pub struct RoadIso8608Params {
        roadClass: Real = 3.0, "1", "ISO 8608 road class as a number: 1 = A (very good) … 8 = H \
             (very poor); default 3 = C (average)";
        seed: Real = 1.0, "1", "seed of the random phases (a whole number 0 … 2⁵³): the same seed \
             gives the same road" => non_negative();
        speed: Real = 20.0, "m/s", "vehicle speed, the speed of the reference frame (default 20 m/s, \
             the thesis)" => non_negative();
        wheels: Matrix = vec![
            vec![1.25, 0.75],
            vec![1.25, -0.75],
            vec![-1.25, 0.75],
            vec![-1.25, -0.75],
        ], "m", "wheel contact points {x, y} in the reference frame, one row each; y ≥ 0 runs on the \
             left track, y < 0 on the right (default FL, FR, RL, RR of Vehicle.Frame: wheelbase \
             2.5 m, track 1.5 m)" => structural();
        nMin: Real = 0.011, "1/m", "lowest spatial frequency of the profile (cycles/m; default ISO \
             8608's 0.011)" => positive();
        nMax: Real = 2.83, "1/m", "highest spatial frequency of the profile (cycles/m; default ISO \
             8608's 2.83)" => positive();
        s0: Real = 0.0, "m", "travelled distance at time zero";
    }
}

/// SplitMix64: a 64-bit state advanced by a constant, finalised by two xor-shift-
/// multiply rounds (Steele, Lea & Flood, OOPSLA 2014).
pub struct SplitMix64(u64);

impl SplitMix64 {
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1) from the top 53 bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// In-place radix-2 FFT, `sign` −1 forward, +1 inverse (unnormalised); `a.len()` a
/// power of two.
pub(crate) fn fft(a: &mut [Complex<f64>], sign: f64) {
    let n = a.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            a.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let step = Complex::from_polar(1.0, sign * 2.0 * PI / len as f64);
        for chunk in a.chunks_mut(len) {
            let mut w = Complex::new(1.0, 0.0);
            let (lo, hi) = chunk.split_at_mut(len / 2);
            for (x, y) in lo.iter_mut().zip(hi.iter_mut()) {
                let t = *y * w;
                *y = *x - t;
                *x += t;
                w *= step;
            }
        }
        len <<= 1;
    }
}

/// One track: heights and slopes on a periodic grid.
pub struct Track {
    dx: f64,
    height: Vec<f64>,
    slope: Vec<f64>,
}

impl Track {
    /// Synthesises a track of PSD `gd0·(n/N0)^−2` over `[n_min, n_max]`, phases from
    /// `rng`.
    fn synthesise(gd0: f64, n_min: f64, n_max: f64, dx: f64, rng: &mut SplitMix64) -> Self {
        let length = GRID as f64 * dx;
        let dn = 1.0 / length;
        let mut h = vec![Complex::new(0.0, 0.0); GRID];
        let mut slope = h.clone();
        for k in 1..GRID / 2 {
            let n = k as f64 * dn;
            if n < n_min || n > n_max {
                continue;
            }
            let amplitude = (2.0 * gd0 * (n / N0).powi(-2) * dn).sqrt();
            let c = Complex::from_polar(amplitude, 2.0 * PI * rng.next_f64());
            h[k] = c;
            slope[k] = c * Complex::new(0.0, 2.0 * PI * n);
        }
        fft(&mut h, 1.0);
        fft(&mut slope, 1.0);
        Self {
            dx,
            height: h.iter().map(|c| c.re).collect(),
            slope: slope.iter().map(|c| c.re).collect(),
        }
    }

    /// Period of the profile, m.
    pub fn length(&self) -> f64 {
        GRID as f64 * self.dx
    }

    /// Height and slope at distance `s` (cubic Hermite between grid points, periodic).
    pub fn at(&self, s: f64) -> (f64, f64) {
        let g = (s / self.dx).rem_euclid(GRID as f64);
        let i = (g.floor() as usize).min(GRID - 1);
        let j = (i + 1) % GRID;
        let t = g - i as f64;
        let (h0, h1) = (self.height[i], self.height[j]);
        let (m0, m1) = (self.slope[i] * self.dx, self.slope[j] * self.dx);
        let (t2, t3) = (t * t, t * t * t);
        let h = (2.0 * t3 - 3.0 * t2 + 1.0) * h0
            + (t3 - 2.0 * t2 + t) * m0
            + (-2.0 * t3 + 3.0 * t2) * h1
            + (t3 - t2) * m1;
        let dh = (6.0 * t2 - 6.0 * t) * h0
            + (3.0 * t2 - 4.0 * t + 1.0) * m0
            + (-6.0 * t2 + 6.0 * t) * h1
            + (3.0 * t2 - 2.0 * t) * m1;
        (h, dh / self.dx)
    }
}

/// Built road.
pub struct RoadIso8608 {
    interface: Interface,
    speed: f64,
    s0: f64,
    /// Wheel contact points {x, y} and their track (0 left, 1 right).
    wheels: Vec<(f64, f64, usize)>,
    tracks: [Track; 2],
}

impl BlockClass for RoadIso8608 {
    const NAME: &'static str = "Vehicle.RoadIso8608";
    const DESCRIPTION: &'static str =
        "Random road of ISO 8608 class A–H (displacement PSD Gd(n0)·(n/n0)^−2, sum of \
         sinusoids, seeded), independent left and right tracks, height and rate at each \
         wheel of a vehicle at constant speed (rear wheels see the front profile delayed)";
    type Params = RoadIso8608Params;

    fn build(p: &RoadIso8608Params, interface: Interface) -> Result<Box<dyn Block>, ParamError> {
        Ok(Box::new(RoadIso8608::new(p, interface)?))
    }
}

/// Gd(n0) of a class given as 1–8, or the error on the parameter.
fn class_gd0(p: &RoadIso8608Params) -> Result<f64, ParamError> {
    let c = *p.roadClass;
    if c.fract() != 0.0 || !(1.0..=8.0).contains(&c) {
        return Err(p.roadClass.error(format!(
            "{c} is not an ISO 8608 class: give 1 … 8 for A … H"
        )));
    }
    Ok(GD_N0[c as usize - 1])
}

impl RoadIso8608 {
    /// Builds and synthesises the road from validated parameters.
    pub fn new(p: &RoadIso8608Params, interface: Interface) -> Result<Self, ParamError> {
        let gd0 = class_gd0(p)?;
        let seed = *p.seed;
        if seed.fract() != 0.0 || seed > 2f64.powi(53) {
            return Err(p.seed.error("must be a whole number from 0 to 2⁵³"));
        }
        if *p.nMin >= *p.nMax {
            return Err(p
                .nMax
                .error(format!("must be above nMin = {} cycles/m", *p.nMin)));
        }
        let dx = (0.25 / *p.nMax).min(0.05);
        if *p.nMin * GRID as f64 * dx < 4.0 {
            return Err(p.nMin.error(format!(
                "the profile's period of {:.0} m resolves spatial frequencies from {:.3e} \
                 cycles/m on; raise nMin or lower nMax",
                GRID as f64 * dx,
                4.0 / (GRID as f64 * dx)
            )));
        }
        let wheels = p
            .wheels
            .iter()
            .map(|row| match row.as_slice() {
                [x, y] => Ok((*x, *y, usize::from(*y < 0.0))),
                _ => Err(p.wheels.error("every row must be {x, y}")),
            })
            .collect::<Result<Vec<_>, _>>()?;
        if wheels.is_empty() {
            return Err(p.wheels.error("needs at least one wheel"));
        }
        let mut rng = SplitMix64::new(seed as u64);
        let left = Track::synthesise(gd0, *p.nMin, *p.nMax, dx, &mut rng);
        let right = Track::synthesise(gd0, *p.nMin, *p.nMax, dx, &mut rng);
        let n = wheels.len();
        let interface = interface
            .input(PortSpec::scalar("ds", "m", "vehicle surge displacement in the reference frame").with_default(0.0))
            .input(PortSpec::scalar("dv", "m/s", "vehicle surge velocity in the reference frame").with_default(0.0))
            .output(PortSpec::vector("height", n, "m", "road height under each wheel"))
            .output(PortSpec::vector("heightRate", n, "m/s", "rate of the road height under each wheel"))
            .output(PortSpec::vector(
                "contactPosition",
                3 * n,
                "m",
                "road point under each wheel {x, y, height} [x1, y1, z1, x2, …], ground components of the reference frame",
            ))
            .output(PortSpec::vector(
                "contactVelocity",
                3 * n,
                "m/s",
                "velocity of the road point under each wheel {0, 0, heightRate} [x1, y1, z1, x2, …]",
            ))
            .output(PortSpec::scalar("distance", "m", "travelled distance s0 + speed·t + ds"));
        Ok(Self {
            interface,
            speed: *p.speed,
            s0: *p.s0,
            wheels,
            tracks: [left, right],
        })
    }

    /// The left (0) or right (1) track.
    pub fn track(&self, side: usize) -> &Track {
        &self.tracks[side.min(1)]
    }
}

impl Block for RoadIso8608 {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    /// Heights and positions depend on `ds`, rates and velocities on `ds` and `dv`.
    fn feedthrough(&self) -> Feedthrough {
        let n = self.wheels.len();
        let mut pairs = Vec::new();
        for k in 0..n {
            pairs.push((k, 0));
            pairs.extend([(n + k, 0), (n + k, 1)]);
            pairs.push((2 * n + 3 * k + 2, 0));
            pairs.extend([(5 * n + 3 * k + 2, 0), (5 * n + 3 * k + 2, 1)]);
        }
        pairs.push((8 * n, 0));
        Feedthrough::Pairs(pairs)
    }

    fn outputs_eval(&self, t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        let n = self.wheels.len();
        let distance = self.s0 + self.speed * t + u[0];
        let rate = self.speed + u[1];
        for (k, &(x, yw, side)) in self.wheels.iter().enumerate() {
            let (h, slope) = self.tracks[side].at(distance + x);
            y[k] = h;
            y[n + k] = slope * rate;
            y[2 * n + 3 * k..2 * n + 3 * k + 3].copy_from_slice(&[x, yw, h]);
            y[5 * n + 3 * k..5 * n + 3 * k + 3].copy_from_slice(&[0.0, 0.0, slope * rate]);
        }
        y[8 * n] = distance;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;
    use crate::rotors::test_support::{build, construct, params_with, real};

    fn road(overrides: &[(&str, ParamValue)]) -> RoadIso8608 {
        construct(&TYPE, overrides, |p, i| RoadIso8608::new(p, i).unwrap())
    }

    /// Welch estimate of the one-sided PSD of `x` sampled at `dx`: Hann segments of
    /// `len` points overlapping by half; returns (n, G(n)).
    fn welch(x: &[f64], dx: f64, len: usize) -> Vec<(f64, f64)> {
        let window: Vec<f64> = (0..len)
            .map(|i| 0.5 - 0.5 * (2.0 * PI * i as f64 / len as f64).cos())
            .collect();
        let power: f64 = window.iter().map(|w| w * w).sum();
        let mut acc = vec![0.0; len / 2];
        let mut segments = 0;
        let mut start = 0;
        while start + len <= x.len() {
            let mut a: Vec<Complex<f64>> = (0..len)
                .map(|i| Complex::new(x[start + i] * window[i], 0.0))
                .collect();
            fft(&mut a, -1.0);
            for (k, v) in acc.iter_mut().enumerate() {
                *v += a[k].norm_sqr();
            }
            segments += 1;
            start += len / 2;
        }
        acc.iter()
            .enumerate()
            .map(|(k, v)| {
                (
                    k as f64 / (len as f64 * dx),
                    2.0 * dx * v / (power * segments as f64),
                )
            })
            .collect()
    }

    #[test]
    fn welch_psd_of_a_long_track_follows_the_class_spectrum() {
        // Class C on the default band; a 3.2 km track sampled at 0.05 m, Welch segments
        // of 205 m: every bin within the band, away from its edges, within ±30 %.
        let r = road(&[]);
        for side in 0..2 {
            let track = r.track(side);
            let dx = 0.05;
            let x: Vec<f64> = (0..(track.length() / dx) as usize)
                .map(|i| track.at(i as f64 * dx).0)
                .collect();
            let mut checked = 0;
            for (n, g) in welch(&x, dx, 4096) {
                if !(0.03..=2.5).contains(&n) {
                    continue;
                }
                let expect = 256e-6 * (n / N0).powi(-2);
                assert!(
                    (g / expect - 1.0).abs() < 0.3,
                    "track {side}, n = {n}: {g:e} vs {expect:e}"
                );
                checked += 1;
            }
            assert!(checked > 400, "{checked}");
            // The variance is Gd·Δn summed over the harmonics of the band (within 1.3 %
            // of the integral 256e-6·n0²·(1/0.011 − 1/2.83)).
            let var = x.iter().map(|h| h * h).sum::<f64>() / x.len() as f64;
            let dn = 1.0 / track.length();
            let expect: f64 = (1..GRID / 2)
                .map(|k| k as f64 * dn)
                .filter(|n| (0.011..=2.83).contains(n))
                .map(|n| 256e-6 * (n / N0).powi(-2) * dn)
                .sum();
            assert!((var / expect - 1.0).abs() < 1e-3, "{var} vs {expect}");
        }
    }

    #[test]
    fn class_scales_the_spectrum_by_four_per_step() {
        let c = road(&[]);
        let e = road(&[real("roadClass", 5.0)]);
        for s in [0.0, 13.7, 250.1] {
            let (hc, _) = c.track(0).at(s);
            let (he, _) = e.track(0).at(s);
            assert!((he - 4.0 * hc).abs() < 1e-12, "{he} vs {hc}");
        }
    }

    #[test]
    fn rear_wheels_see_the_front_profile_delayed_by_wheelbase_over_speed() {
        let b = build(&TYPE, &[]);
        let n = 4;
        let mut y = vec![0.0; 8 * n + 1];
        let mut y_late = y.clone();
        let delay = 2.5 / 20.0;
        for t in [0.0, 0.31, 1.7] {
            b.outputs_eval(t, &[], &[0.0, 0.0], &mut y);
            b.outputs_eval(t + delay, &[], &[0.0, 0.0], &mut y_late);
            for (front, rear) in [(0, 2), (1, 3)] {
                assert!((y_late[rear] - y[front]).abs() < 1e-12);
                assert!((y_late[n + rear] - y[n + front]).abs() < 1e-12);
            }
            // The left and right tracks are different realisations.
            assert!((y[0] - y[1]).abs() > 1e-6);
        }
    }

    #[test]
    fn height_rate_is_the_derivative_of_the_height() {
        let b = build(&TYPE, &[]);
        let mut y0 = vec![0.0; 33];
        let mut y1 = y0.clone();
        let mut y = y0.clone();
        let (t, h) = (0.437, 1e-6);
        b.outputs_eval(t - h, &[], &[0.0, 0.0], &mut y0);
        b.outputs_eval(t + h, &[], &[0.0, 0.0], &mut y1);
        b.outputs_eval(t, &[], &[0.0, 0.0], &mut y);
        for k in 0..4 {
            let fd = (y1[k] - y0[k]) / (2.0 * h);
            assert!(
                (y[4 + k] - fd).abs() < 1e-6 * (1.0 + fd.abs()),
                "{} vs {fd}",
                y[4 + k]
            );
            assert_eq!(y[8 + 3 * k + 2], y[k]);
            assert_eq!(y[20 + 3 * k + 2], y[4 + k]);
        }
        assert!((y[32] - 20.0 * t).abs() < 1e-12);
    }

    #[test]
    fn same_seed_same_road_other_seed_another() {
        let a = road(&[]);
        let b = road(&[]);
        let c = road(&[real("seed", 2.0)]);
        let mut differ = 0.0f64;
        for i in 0..1000 {
            let s = i as f64 * 1.37;
            assert_eq!(a.track(0).at(s), b.track(0).at(s));
            assert_eq!(a.track(1).at(s), b.track(1).at(s));
            differ = differ.max((a.track(0).at(s).0 - c.track(0).at(s).0).abs());
        }
        assert!(differ > 1e-3, "{differ}");
    }

    #[test]
    fn splitmix64_reproduces_its_published_stream() {
        // First outputs for seed 0 (the reference implementation's test vector).
        let mut r = SplitMix64::new(0);
        assert_eq!(r.next_u64(), 0xE220_A839_7B1D_CDAF);
        assert_eq!(r.next_u64(), 0x6E78_9E6A_A1B9_65F4);
    }

    #[test]
    fn a_class_outside_a_to_h_is_a_build_error() {
        for bad in [0.0, 9.0, 2.5] {
            let p = params_with(&TYPE, &[real("roadClass", bad)]);
            let err = (TYPE.build)(&p).err().unwrap();
            assert_eq!(err.parameter, Some("roadClass"));
            assert!(err.to_string().contains("A … H"), "{err}");
        }
        let p = params_with(&TYPE, &[real("nMin", 3.0)]);
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("nMax"));
        let p = params_with(&TYPE, &[real("seed", 1.5)]);
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("seed"));
    }
}
