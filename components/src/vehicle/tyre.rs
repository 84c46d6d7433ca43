//! `Vehicle.Tyre`: the horizontal tyre forces of the thesis' 15-DOF support —
//! longitudinal and lateral contact stiffness and damping — as a linear stretched-string
//! (first-order relaxation) slip model.
//!
//! The contact patch deflects by `d = [dx, dy]` in wheel axes (x along the wheel's
//! heading, the frame's yaw plus the `steer` angle; y to its left). With `v` the corner
//! velocity in ground axes plus the reference speed `referenceSpeed` along ground x (the
//! vehicle models move in a reference frame travelling at that speed), `vx`, `vy` its
//! components in wheel axes and `vc = referenceSpeed + wheelSpeed` the wheel's
//! circumferential speed,
//!
//! ```text
//! s = [vx − vc, vy]                   slip velocity of the contact
//! ḋ = −s − (|vx| / σ)·d                relaxation over the length σ
//! F = (N / W)·(k·d + c·ḋ)             force on the wheel, wheel axes
//! ```
//!
//! In steady rolling `d = −σ·s/|vx|`, so `Fy = −k_y·σ_y·vy/|vx| = −Cα·α` (cornering
//! stiffness `Cα = k_y·σ_y`) and `Fx = k_x·σ_x·(vc − vx)/|vx| = Cκ·κ` (slip stiffness);
//! at standstill the contact is a spring–damper `k`, `c`, so nothing divides by the
//! speed. The force scales with the normal load `N` (from `Vehicle.QuarterCar`)
//! against the static load `W` and vanishes when the wheel lifts off. Linear: valid for
//! the small slips of ride, moderate acceleration, braking and cornering (below about
//! 0.4 g); there is no friction limit.
//!
//! A prescribed acceleration or braking is a `wheelSpeed` ramp (`Blocks.Sources.Ramp`):
//! the tyres drive the frame towards it through their slip stiffness; a turn is a
//! `steer` angle at the front wheels.

use crate::block::{Block, BlockClass, BlockType, Feedthrough, Interface, PortSpec, StateSpec};
use crate::params::ParamError;

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<Tyre>();

crate::params! {
    /// Parameters of [`Tyre`].
    pub struct TyreParams {
        kx: Real = 200e3, "N/m", "longitudinal contact stiffness (default 200 kN/m: with σx = 0.4 m a \
             slip stiffness Cκ of 80 kN per unit slip, a passenger-car tyre near 3 kN load, Pacejka \
             2012 ch. 1)" => non_negative();
        ky: Real = 150e3, "N/m", "lateral contact stiffness (default 150 kN/m: with σy = 0.4 m a \
             cornering stiffness Cα of 60 kN/rad, Pacejka 2012 ch. 1)" => non_negative();
        cx: Real = 200.0, "N.s/m", "longitudinal contact damping (default 200 N·s/m, rubber \
             hysteresis)" => non_negative();
        cy: Real = 200.0, "N.s/m", "lateral contact damping (default 200 N·s/m)" => non_negative();
        sigmaX: Real = 0.4, "m", "longitudinal relaxation length (default 0.4 m, about the tyre radius \
             … two contact lengths)" => positive();
        sigmaY: Real = 0.4, "m", "lateral relaxation length (default 0.4 m)" => positive();
        staticLoad: Real = 2845.0, "N", "normal load at which k and c hold (default that of \
             Vehicle.QuarterCar)" => positive();
        referenceSpeed: Real = 20.0, "m/s", "speed of the reference frame along ground x (the \
             vehicle speed of Vehicle.RoadIso8608)" => non_negative();
    }
}

// Inputs.
const U_VEL: usize = 0;
const U_R: usize = 3;
const U_N: usize = 12;
const U_STEER: usize = 13;
const U_WHEEL: usize = 14;

/// Built tyre.
pub struct Tyre {
    interface: Interface,
    k: [f64; 2],
    c: [f64; 2],
    sigma: [f64; 2],
    load: f64,
    speed: f64,
}

impl BlockClass for Tyre {
    const NAME: &'static str = "Vehicle.Tyre";
    const DESCRIPTION: &'static str =
        "Horizontal tyre forces: longitudinal and lateral contact stiffness and damping with \
         first-order relaxation (linear slip), scaled by the normal load, steer angle and \
         wheel speed inputs";
    type Params = TyreParams;

    fn build(p: &TyreParams, interface: Interface) -> Result<Box<dyn Block>, ParamError> {
        let interface = interface
            .input(PortSpec::vector(
                "velocity",
                3,
                "m/s",
                "wheel (corner) velocity in the reference frame, ground components",
            ))
            .input(PortSpec::vector(
                "R",
                9,
                "1",
                "frame rotation matrix body → ground, row-major",
            ))
            .input(PortSpec::scalar(
                "normalForce",
                "N",
                "tyre–road normal force",
            ))
            .input(
                PortSpec::scalar("steer", "rad", "steer angle about the vertical")
                    .with_default(0.0),
            )
            .input(
                PortSpec::scalar(
                    "wheelSpeed",
                    "m/s",
                    "circumferential wheel speed less the reference speed",
                )
                .with_default(0.0),
            )
            .output(PortSpec::vector(
                "force",
                2,
                "N",
                "horizontal force [x, y] on the wheel, ground components",
            ))
            .output(PortSpec::vector(
                "slip",
                2,
                "m/s",
                "slip velocity [longitudinal, lateral], wheel axes",
            ))
            .output(PortSpec::scalar(
                "dampingPower",
                "W",
                "power the contact dampers dissipate",
            ))
            .state(StateSpec::new("dx", "m", "longitudinal contact deflection", 0.0).nominal(1e-3))
            .state(StateSpec::new("dy", "m", "lateral contact deflection", 0.0).nominal(1e-3));
        Ok(Box::new(Tyre {
            interface,
            k: [*p.kx, *p.ky],
            c: [*p.cx, *p.cy],
            sigma: [*p.sigmaX, *p.sigmaY],
            load: *p.staticLoad,
            speed: *p.referenceSpeed,
        }))
    }
}

/// Wheel-axis quantities of one evaluation.
struct Contact {
    /// Wheel heading unit vector [cos, sin] in the ground plane.
    heading: [f64; 2],
    slip: [f64; 2],
    rate: [f64; 2],
    /// Force on the wheel, wheel axes.
    force: [f64; 2],
}

impl Tyre {
    fn contact(&self, x: &[f64], u: &[f64]) -> Contact {
        // The body x axis in ground is the first column of R (row-major).
        let yaw = u[U_R + 3].atan2(u[U_R]) + u[U_STEER];
        let (s, c) = yaw.sin_cos();
        let (vgx, vgy) = (self.speed + u[U_VEL], u[U_VEL + 1]);
        let vx = c * vgx + s * vgy;
        let vy = -s * vgx + c * vgy;
        let slip = [vx - (self.speed + u[U_WHEEL]), vy];
        let rate = [0, 1].map(|i| -slip[i] - vx.abs() / self.sigma[i] * x[i]);
        let scale = u[U_N] / self.load;
        let force = [0, 1].map(|i| scale * (self.k[i] * x[i] + self.c[i] * rate[i]));
        Contact {
            heading: [c, s],
            slip,
            rate,
            force,
        }
    }
}

impl Block for Tyre {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::All
    }

    fn outputs_eval(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let k = self.contact(x, u);
        let [c, s] = k.heading;
        let [fx, fy] = k.force;
        y[0] = c * fx - s * fy;
        y[1] = s * fx + c * fy;
        y[2..4].copy_from_slice(&k.slip);
        let scale = u[U_N] / self.load;
        y[4] = scale * (self.c[0] * k.rate[0].powi(2) + self.c[1] * k.rate[1].powi(2));
    }

    fn derivatives(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        dx.copy_from_slice(&self.contact(x, u).rate);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rotors::test_support::build;

    /// Inputs: corner velocity (reference frame), yaw, normal force, steer, wheel speed.
    fn inputs(v: [f64; 2], yaw: f64, n: f64, steer: f64, wheel: f64) -> [f64; 15] {
        let (s, c) = yaw.sin_cos();
        let mut u = [0.0; 15];
        u[U_VEL] = v[0];
        u[U_VEL + 1] = v[1];
        u[U_R..U_R + 9].copy_from_slice(&[c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0]);
        u[U_N] = n;
        u[U_STEER] = steer;
        u[U_WHEEL] = wheel;
        u
    }

    /// The steady deflection (ḋ = 0) and the force there.
    fn steady(b: &dyn Block, u: &[f64; 15]) -> [f64; 5] {
        // ḋ is linear in d: solve each component from two evaluations.
        let mut r0 = [0.0; 2];
        let mut r1 = [0.0; 2];
        b.derivatives(0.0, &[0.0, 0.0], u, &mut r0);
        b.derivatives(0.0, &[1.0, 1.0], u, &mut r1);
        let d = [0, 1].map(|i| -r0[i] / (r1[i] - r0[i]));
        let mut y = [0.0; 5];
        b.outputs_eval(0.0, &d, u, &mut y);
        y
    }

    #[test]
    fn steady_lateral_slip_gives_the_cornering_stiffness() {
        // Heading 30° left, steered 2° further, moving at the reference speed along x:
        // slip angle α = atan(vy/vx) = −32°; linear: Fy = −Cα·vy/|vx| = Cα·tan 32°.
        let b = build(&TYPE, &[]);
        let (yaw, steer) = (30f64.to_radians(), 2f64.to_radians());
        let u = inputs([0.0, 0.0], yaw, 2845.0, steer, 0.0);
        let y = steady(b.as_ref(), &u);
        let heading = yaw + steer;
        let (vx, vy) = (20.0 * heading.cos(), -20.0 * heading.sin());
        let fy = -150e3 * 0.4 * vy / vx;
        // Wheel axes to ground; the longitudinal slip vx − vc drives Fx too.
        let fx = 200e3 * 0.4 * (20.0 - vx) / vx;
        let (c, s) = (heading.cos(), heading.sin());
        assert!((y[0] - (c * fx - s * fy)).abs() < 1e-6 * fy.abs(), "{y:?}");
        assert!((y[1] - (s * fx + c * fy)).abs() < 1e-6 * fy.abs(), "{y:?}");
    }

    #[test]
    fn a_faster_wheel_drives_and_the_force_scales_with_load() {
        let b = build(&TYPE, &[]);
        // 1 % longitudinal slip: Fx = Cκ·κ = 80 kN · 0.01 = 800 N at the static load.
        let u = inputs([0.0, 0.0], 0.0, 2845.0, 0.0, 0.2);
        let y = steady(b.as_ref(), &u);
        assert!((y[0] - 800.0).abs() < 1e-6, "{y:?}");
        assert!(y[1].abs() < 1e-9);
        let u = inputs([0.0, 0.0], 0.0, 2845.0 / 2.0, 0.0, 0.2);
        assert!((steady(b.as_ref(), &u)[0] - 400.0).abs() < 1e-6);
        // Lifted off: no force whatever the deflection.
        let u = inputs([0.0, 0.0], 0.0, 0.0, 0.0, 0.2);
        let mut y = [0.0; 5];
        b.outputs_eval(0.0, &[1e-3, 1e-3], &u, &mut y);
        assert_eq!(&y[..2], &[0.0, 0.0]);
    }

    #[test]
    fn at_standstill_the_contact_is_a_spring() {
        let b = build(
            &TYPE,
            &[crate::rotors::test_support::real("referenceSpeed", 0.0)],
        );
        let u = inputs([0.0, 0.0], 0.0, 2845.0, 0.0, 0.0);
        let mut dx = [0.0; 2];
        b.derivatives(0.0, &[1e-3, -2e-3], &u, &mut dx);
        assert_eq!(dx, [0.0, 0.0]);
        let mut y = [0.0; 5];
        b.outputs_eval(0.0, &[1e-3, -2e-3], &u, &mut y);
        assert!(
            (y[0] - 200.0).abs() < 1e-9 && (y[1] + 300.0).abs() < 1e-9,
            "{y:?}"
        );
    }
}
