//! `Vehicle.QuarterCar`: one corner of the thesis' 11- and 15-DOF frame support — a
//! suspension spring–damper between a frame corner and an unsprung wheel mass, and a
//! radial tyre spring–damper from the wheel to the road that can lift off.
//!
//! The wheel moves along ground z only (the small pitch and roll of a ride model); its
//! state is its displacement `zw` from the static equilibrium and its velocity `vw`.
//! Like the frame, the corner moves about its static equilibrium with gravity left out:
//! the static loads (the sprung mass on the suspension, sprung and unsprung mass on the
//! tyre, `staticLoad`) balance the weight, and only their changes appear, except where
//! the tyre lifts off. With `z0` the corner's height at static equilibrium, `zc`, `vc`
//! the corner's vertical position and velocity and `zr`, `vr` the road's,
//!
//! ```text
//! Δ = zc − z0 − zw                    suspension extension
//! δ = zr − zw                         tyre compression beyond the static one
//! N = max(0, W + kt·δ + ct·δ̇)         contact force, W = staticLoad: it never pulls
//! mw·v̇w = (N − W) + ks·Δ + cs·Δ̇        force on the frame corner: −(ks·Δ + cs·Δ̇) along z
//! ```
//!
//! A tyre that leaves the road is behaviour, not an error: the zero crossing
//! `contact` (W + kt·δ + ct·δ̇) stops the integrator at lift-off and at touch-down, and
//! between them the wheel flies under its weight and the suspension force. The
//! horizontal tyre forces of the 15-DOF model (`Vehicle.Tyre`) enter as `tyreForce`
//! and are passed to the frame corner: the wheel is rigid horizontally in the frame, and
//! the horizontal forces act at the corner point (the roll and pitch centres at the
//! corners' height).
//!
//! **Lumped corner (option (a), the thesis' 7-DOF model).** With `lumped = true` there
//! is no wheel mass: one spring–damper (`ks`, `cs`: tyre and suspension in series) runs
//! from the corner to the road, with no states, and the road contact lifts off the same
//! way: `N = max(0, W − ks·Δ − cs·Δ̇)` with `Δ = zc − z0 − zr`, force on the corner
//! `N − W` (the static load `W` is then the sprung load of the corner). The wheel
//! outputs follow the road.
//!
//! Default values (the thesis prints none) are those of a light car of 1,160 kg, a
//! quarter of its 1,000 kg sprung mass on each corner: see the parameter descriptions.

use crate::block::{Block, BlockClass, BlockType, Feedthrough, Interface, PortSpec, StateSpec};
use crate::params::ParamError;

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<QuarterCar>();

crate::params! {
    /// Parameters of [`QuarterCar`].
    pub struct QuarterCarParams {
        mw: Real = 40.0, "kg", "unsprung (wheel, hub, brake, half axle) mass (default 40 kg: \
             unsprung/sprung ≈ 0.15 on a light car, Gillespie 1992 ch. 5)" => positive();
        ks: Real = 20e3, "N/m", "suspension stiffness at the wheel (default 20 kN/m: a 250 kg \
             quarter rides at 1.4 Hz, the 1–1.5 Hz of passenger cars, Gillespie 1992 ch. 5)" => non_negative();
        cs: Real = 1500.0, "N.s/m", "suspension damping at the wheel (default 1500 N·s/m: 34 % of \
             critical on the 250 kg quarter, within the 20–40 % of passenger cars)" => non_negative();
        kt: Real = 200e3, "N/m", "radial tyre stiffness (default 200 kN/m, a passenger-car tyre, \
             Wong 2008 ch. 1: wheel hop at 11.8 Hz)" => positive();
        ct: Real = 100.0, "N.s/m", "radial tyre damping (default 100 N·s/m: a few per cent of \
             critical on the wheel, rubber hysteresis)" => non_negative();
        staticLoad: Real = 2845.0, "N", "static wheel load W, which the tyre carries at rest \
             (default (250 + 40) kg · 9.81 m/s²)" => non_negative();
        z0: Real = -0.25, "m", "height of the frame corner at static equilibrium (default that of \
             Vehicle.Frame's corners at rest: the bottom face, 0.25 m below the mass centre)";
        zw0: Real = 0.0, "m", "initial wheel displacement from static equilibrium";
        vw0: Real = 0.0, "m/s", "initial wheel velocity";
        lumped: Bool = false, "1", "one spring–damper (ks, cs) from corner to road, no wheel mass \
             (the thesis' 7-DOF support)" => structural();
    }
}

// Input offsets.
const U_POS: usize = 0;
const U_VEL: usize = 3;
const U_ZR: usize = 6;
const U_VR: usize = 7;
const U_TYRE: usize = 8;

// Output offsets.
const Y_FORCE: usize = 0;
const Y_CONTACT: usize = 3;
const Y_WHEEL: usize = 4;
const Y_WHEEL_ACC: usize = 6;
const Y_SUSP: usize = 7;
const Y_TYRE: usize = 8;
const Y_POWER: usize = 9;

/// Built quarter-car corner.
pub struct QuarterCar {
    interface: Interface,
    mw: f64,
    ks: f64,
    cs: f64,
    kt: f64,
    ct: f64,
    load: f64,
    z0: f64,
    lumped: bool,
}

impl BlockClass for QuarterCar {
    const NAME: &'static str = "Vehicle.QuarterCar";
    const DESCRIPTION: &'static str =
        "One corner of a vehicle: suspension spring–damper from the frame corner to an \
         unsprung wheel mass (vertical), radial tyre spring–damper to the road that lifts \
         off (contact force never pulls, a zero crossing); horizontal tyre forces passed \
         to the corner";
    type Params = QuarterCarParams;

    fn build(p: &QuarterCarParams, interface: Interface) -> Result<Box<dyn Block>, ParamError> {
        if *p.ks == 0.0 && *p.cs == 0.0 {
            return Err(p.ks.error(
                "a suspension with zero stiffness and damping leaves the frame unsupported",
            ));
        }
        let interface = interface
            .input(PortSpec::vector(
                "position",
                3,
                "m",
                "frame corner position, ground components",
            ))
            .input(PortSpec::vector(
                "velocity",
                3,
                "m/s",
                "frame corner velocity, ground components",
            ))
            .input(PortSpec::scalar(
                "roadHeight",
                "m",
                "road height under the wheel",
            ))
            .input(
                PortSpec::scalar("roadRate", "m/s", "rate of the road height under the wheel")
                    .with_default(0.0),
            )
            .input(
                PortSpec::vector(
                    "tyreForce",
                    2,
                    "N",
                    "horizontal tyre force [x, y] on the wheel, ground components",
                )
                .with_default(0.0),
            )
            .output(PortSpec::vector(
                "force",
                3,
                "N",
                "force on the frame corner, ground components",
            ))
            .output(PortSpec::scalar(
                "contactForce",
                "N",
                "tyre–road contact force (≥ 0; W at rest)",
            ))
            .output(PortSpec::scalar(
                "wheelPosition",
                "m",
                "wheel displacement from static equilibrium, ground z",
            ))
            .output(PortSpec::scalar(
                "wheelVelocity",
                "m/s",
                "wheel velocity, ground z",
            ))
            .output(PortSpec::scalar(
                "wheelAcceleration",
                "m/s2",
                "wheel acceleration, ground z",
            ))
            .output(PortSpec::scalar(
                "suspensionDeflection",
                "m",
                "suspension extension Δ from static equilibrium",
            ))
            .output(PortSpec::scalar(
                "tyreDeflection",
                "m",
                "tyre compression δ beyond the static one",
            ))
            .output(PortSpec::scalar(
                "dampingPower",
                "W",
                "power dissipated in the suspension and tyre dampers",
            ))
            .with_states(wheel_states(p))
            .zero_crossing(
                "contact",
                "W + kt·δ + ct·δ̇: the tyre leaves (falling) or touches (rising) the road",
            );
        Ok(Box::new(QuarterCar {
            interface,
            mw: *p.mw,
            ks: *p.ks,
            cs: *p.cs,
            kt: *p.kt,
            ct: *p.ct,
            load: *p.staticLoad,
            z0: *p.z0,
            lumped: *p.lumped,
        }))
    }
}

/// The wheel's two states, none for a lumped corner.
fn wheel_states(p: &QuarterCarParams) -> Vec<StateSpec> {
    if *p.lumped {
        return Vec::new();
    }
    vec![
        StateSpec::new(
            "zw",
            "m",
            "wheel displacement from static equilibrium",
            *p.zw0,
        )
        .nominal(1e-2),
        StateSpec::new("vw", "m/s", "wheel velocity", *p.vw0).nominal(1e-1),
    ]
}

/// Forces of one evaluation.
struct Forces {
    /// Suspension force on the wheel (up), ks·Δ + cs·Δ̇.
    suspension: f64,
    /// Contact force before clamping.
    contact_unclamped: f64,
    extension: f64,
    extension_rate: f64,
    compression: f64,
    compression_rate: f64,
}

impl Forces {
    fn contact(&self) -> f64 {
        self.contact_unclamped.max(0.0)
    }
}

impl QuarterCar {
    /// The wheel's position and velocity: its states, or the road's for a lumped corner.
    fn wheel(&self, x: &[f64], u: &[f64]) -> (f64, f64) {
        if self.lumped {
            (u[U_ZR], u[U_VR])
        } else {
            (x[0], x[1])
        }
    }

    fn forces(&self, x: &[f64], u: &[f64]) -> Forces {
        let (zw, vw) = self.wheel(x, u);
        let extension = u[U_POS + 2] - self.z0 - zw;
        let extension_rate = u[U_VEL + 2] - vw;
        let compression = u[U_ZR] - zw;
        let compression_rate = u[U_VR] - vw;
        let suspension = self.ks * extension + self.cs * extension_rate;
        let contact_unclamped = if self.lumped {
            self.load - suspension
        } else {
            self.load + self.kt * compression + self.ct * compression_rate
        };
        Forces {
            suspension,
            contact_unclamped,
            extension,
            extension_rate,
            compression,
            compression_rate,
        }
    }

    fn wheel_acceleration(&self, f: &Forces) -> f64 {
        (f.contact() - self.load + f.suspension) / self.mw
    }
}

impl Block for QuarterCar {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    /// Every output but the wheel's position and velocity depends on the inputs.
    fn feedthrough(&self) -> Feedthrough {
        let inputs = [U_POS + 2, U_VEL + 2, U_ZR, U_VR];
        let mut pairs = vec![(Y_FORCE, U_TYRE), (Y_FORCE + 1, U_TYRE + 1)];
        for out in [Y_FORCE + 2, Y_CONTACT, Y_WHEEL_ACC, Y_SUSP, Y_TYRE, Y_POWER] {
            pairs.extend(inputs.iter().map(|&i| (out, i)));
        }
        Feedthrough::Pairs(pairs)
    }

    fn outputs_eval(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let f = self.forces(x, u);
        let in_contact = f.contact_unclamped > 0.0;
        y[Y_FORCE] = u[U_TYRE];
        y[Y_FORCE + 1] = u[U_TYRE + 1];
        y[Y_FORCE + 2] = if self.lumped {
            f.contact() - self.load
        } else {
            -f.suspension
        };
        y[Y_CONTACT] = f.contact();
        let (zw, vw) = self.wheel(x, u);
        y[Y_WHEEL] = zw;
        y[Y_WHEEL + 1] = vw;
        y[Y_WHEEL_ACC] = if self.lumped {
            0.0
        } else {
            self.wheel_acceleration(&f)
        };
        y[Y_SUSP] = f.extension;
        y[Y_TYRE] = f.compression;
        let tyre_power = if in_contact && !self.lumped {
            self.ct * f.compression_rate.powi(2)
        } else {
            0.0
        };
        let suspension_power = if in_contact || !self.lumped {
            self.cs * f.extension_rate.powi(2)
        } else {
            0.0
        };
        y[Y_POWER] = suspension_power + tyre_power;
    }

    fn derivatives(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        if self.lumped {
            return;
        }
        let f = self.forces(x, u);
        dx[0] = x[1];
        dx[1] = self.wheel_acceleration(&f);
    }

    fn zero_crossings(&self, _t: f64, x: &[f64], u: &[f64], g: &mut [f64]) {
        g[0] = self.forces(x, u).contact_unclamped;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotors::test_support::{build, params_with, real};
    use crate::testbench::{Signal, TestBench};
    use nalgebra::Matrix4;

    /// Derivatives of the block's wheel and of a sprung mass `ms` on its corner,
    /// states [zs, vs, zw, vw].
    fn two_mass_rhs(b: &dyn Block, ms: f64, s: &[f64; 4]) -> [f64; 4] {
        let mut u = [0.0; 10];
        u[U_POS + 2] = -0.25 + s[0];
        u[U_VEL + 2] = s[1];
        let mut y = [0.0; 10];
        let mut dx = [0.0; 2];
        b.outputs_eval(0.0, &s[2..], &u, &mut y);
        b.derivatives(0.0, &s[2..], &u, &mut dx);
        [s[1], y[Y_FORCE + 2] / ms, dx[0], dx[1]]
    }

    #[test]
    fn two_mass_natural_frequencies_match_the_closed_form() {
        // Undamped quarter car: ms·mw·ω⁴ − (ms·(ks + kt) + mw·ks)·ω² + ks·kt = 0.
        let (ms, mw, ks, kt) = (250.0, 40.0, 20e3, 200e3);
        let b = build(&TYPE, &[real("cs", 0.0), real("ct", 0.0)]);
        let h = 1e-6;
        let a = Matrix4::from_fn(|r, c| {
            let mut plus = [0.0; 4];
            let mut minus = [0.0; 4];
            plus[c] = h;
            minus[c] = -h;
            (two_mass_rhs(b.as_ref(), ms, &plus)[r] - two_mass_rhs(b.as_ref(), ms, &minus)[r])
                / (2.0 * h)
        });
        let mut found: Vec<f64> = a.complex_eigenvalues().iter().map(|l| l.im.abs()).collect();
        found.sort_by(f64::total_cmp);
        let (p, q) = (ms * (ks + kt) + mw * ks, ms * mw);
        let disc = (p * p - 4.0 * q * ks * kt).sqrt();
        let body = ((p - disc) / (2.0 * q)).sqrt();
        let hop = ((p + disc) / (2.0 * q)).sqrt();
        for (got, expect) in [(found[0], body), (found[2], hop)] {
            assert!((got / expect - 1.0).abs() < 1e-6, "{got} vs {expect}");
        }
        // The light-car defaults: body ≈ 1.35 Hz, wheel hop ≈ 11.8 Hz.
        assert!((body / (2.0 * std::f64::consts::PI) - 1.35).abs() < 0.01);
        assert!((hop / (2.0 * std::f64::consts::PI) - 11.8).abs() < 0.1);
    }

    #[test]
    fn a_large_bump_lifts_the_wheel_off_and_the_contact_never_pulls() {
        // Corner held at rest; a 5 cm bump of 0.5 m at 20 m/s (a 25 ms half-sine) throws
        // the 40 kg wheel up faster than the 2845 N static load can hold it down.
        let mut bench = TestBench::library("Vehicle.QuarterCar", &[("ct", 0.0)]).unwrap();
        let (height, duration) = (0.05, 0.025);
        let bump = move |t: f64| {
            if (0.01..0.01 + duration).contains(&t) {
                height * (std::f64::consts::PI * (t - 0.01) / duration).sin()
            } else {
                0.0
            }
        };
        let rate = move |t: f64| {
            if (0.01..0.01 + duration).contains(&t) {
                let w = std::f64::consts::PI / duration;
                height * w * (w * (t - 0.01)).cos()
            } else {
                0.0
            }
        };
        bench
            .input("position[3]", Signal::constant(-0.25))
            .input("roadHeight", Signal::function(bump))
            .input("roadRate", Signal::function(rate))
            .interval(1e-4);
        let out = bench.run(0.5).unwrap();
        let contact = out.column("contactForce").unwrap();
        assert!(contact.iter().all(|&f| f >= 0.0));
        let flying = contact.iter().filter(|&&f| f == 0.0).count();
        assert!(flying > 50, "{flying} samples in the air");
        let crossings = bench.events().iter().filter(|e| !e.time_event).count();
        assert!(crossings >= 2, "lift-off and touch-down: {crossings}");
        // In the air only the weight and the suspension act on the wheel:
        // mw·a = −W + ks·Δ + cs·Δ̇ with Δ̇ = −vw (W/mw = 71 m/s²).
        let acc = out.column("wheelAcceleration").unwrap();
        let susp = out.column("suspensionDeflection").unwrap();
        let vw = out.column("wheelVelocity").unwrap();
        for i in (0..contact.len()).filter(|&i| contact[i] == 0.0) {
            let expect = (-2845.0 + 20e3 * susp[i] - 1500.0 * vw[i]) / 40.0;
            assert!(
                (acc[i] - expect).abs() < 1e-6 * 71.0,
                "{} vs {expect}",
                acc[i]
            );
        }
        // Settles back to static equilibrium.
        assert!(
            out.last("wheelPosition").abs() < 1e-4,
            "{}",
            out.last("wheelPosition")
        );
        assert!((out.last("contactForce") / 2845.0 - 1.0).abs() < 0.01);
    }

    #[test]
    fn the_suspension_force_reaches_the_frame_and_the_tyre_forces_pass_through() {
        let b = build(&TYPE, &[]);
        let mut u = [0.0; 10];
        u[U_POS + 2] = -0.25 + 0.01;
        u[U_VEL + 2] = 0.1;
        u[U_TYRE] = 300.0;
        u[U_TYRE + 1] = -40.0;
        let mut y = [0.0; 10];
        b.outputs_eval(0.0, &[0.0, 0.0], &u, &mut y);
        assert_eq!(&y[..2], &[300.0, -40.0]);
        assert!((y[Y_FORCE + 2] + (20e3 * 0.01 + 1500.0 * 0.1)).abs() < 1e-9);
        assert!((y[Y_POWER] - 1500.0 * 0.01).abs() < 1e-12);
        assert_eq!(y[Y_CONTACT], 2845.0);
    }

    #[test]
    fn a_lumped_corner_is_one_spring_damper_to_the_road_that_lifts_off() {
        let b = build(
            &TYPE,
            &[
                ("lumped", crate::params::ParamValue::Bool(true)),
                real("staticLoad", 2450.0),
            ],
        );
        assert!(b.states().is_empty());
        let mut u = [0.0; 10];
        u[U_POS + 2] = -0.25 - 0.02;
        u[U_VEL + 2] = 0.1;
        u[U_ZR] = 0.01;
        let mut y = [0.0; 10];
        b.outputs_eval(0.0, &[], &u, &mut y);
        // Compressed by 3 cm, extending at 0.1 m/s.
        let expect = 20e3 * 0.03 - 1500.0 * 0.1;
        assert!((y[Y_FORCE + 2] - expect).abs() < 1e-9, "{}", y[Y_FORCE + 2]);
        assert!((y[Y_CONTACT] - 2450.0 - expect).abs() < 1e-9);
        // Lifted 20 cm: the corner feels only the lost static load.
        u[U_POS + 2] = -0.25 + 0.2;
        b.outputs_eval(0.0, &[], &u, &mut y);
        assert_eq!(
            (y[Y_CONTACT], y[Y_FORCE + 2], y[Y_POWER]),
            (0.0, -2450.0, 0.0)
        );
        let mut g = [0.0];
        b.zero_crossings(0.0, &[], &u, &mut g);
        assert!(g[0] < 0.0);
    }

    #[test]
    fn a_suspension_that_carries_nothing_is_refused() {
        let p = params_with(&TYPE, &[real("ks", 0.0), real("cs", 0.0)]);
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("ks"));
    }
}
