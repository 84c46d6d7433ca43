//! `Bearings.AxialSpringDamper`: an axial (thrust) bearing between a carrying body (end
//! `_a`) and a rotor (end `_b`): one linear spring–damper along the bearing axis, with
//! the thesis' K_z and r_z.
//!
//! Ports, axes and conventions are those of [`super::radial_spring_damper`] (the same
//! inputs and outputs, the bearing axis the third of the bearing axes `B`):
//!
//! ```text
//! d = Bᵀ·(p_b − p_a),   ḋ = Bᵀ·(v_b − v_a),   f = −[0, 0, kz·dz + rz·ḋz],   force_b = B·f
//! ```
//!
//! A zero `kz` leaves a pure damper; `kz = rz = 0` is refused when built (the bearing
//! would transmit nothing).

use crate::block::{Block, BlockClass, BlockType, Interface};
use crate::params::ParamError;

use super::radial_spring_damper::AxisSpringDamper;

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<AxialSpringDamper>();

crate::params! {
    /// Parameters of [`AxialSpringDamper`].
    pub struct AxialSpringDamperParams {
        kz: Real = 1e6, "N/m", "stiffness along the bearing axis (not printed in the thesis; default \
             1e6 N/m: the 3.113 kg Ntb-5 rotor rings axially at 90 Hz)" => non_negative();
        rz: Real = 100.0, "N.s/m", "damping along the bearing axis (default 100 N·s/m, 3 % of critical \
             with the default stiffness and the Ntb-5 rotor)" => non_negative();
        orientation: Vector = vec![0.0, 0.0, 0.0], "rad", "Cardan angles [σ, β, ρ] (x → y′ → z″) of the \
             bearing axes in the carrier's axes; the bearing axis is the third";
    }
}

/// See the module documentation.
pub struct AxialSpringDamper;

impl BlockClass for AxialSpringDamper {
    const NAME: &'static str = "Bearings.AxialSpringDamper";
    const DESCRIPTION: &'static str =
        "Axial bearing between a carrier point and a rotor point: a linear spring–damper \
         along the carrier's bearing axis (Kz, rz), equal and opposite forces in ground \
         components";
    type Params = AxialSpringDamperParams;

    fn build(
        p: &AxialSpringDamperParams,
        interface: Interface,
    ) -> Result<Box<dyn Block>, ParamError> {
        AxisSpringDamper::boxed(
            interface,
            [0.0, 0.0, *p.kz],
            [0.0, 0.0, *p.rz],
            &p.orientation,
            &p.kz,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bearings::radial_spring_damper::tests::{
        assert_jacobian_matches_differences, inputs,
    };
    use crate::rotors::test_support::{build, params_with, real};

    #[test]
    fn force_along_the_tilted_bearing_axis_only() {
        // Bearing axis tilted by β about the carrier's y: it points along (sin β, 0, cos β).
        let beta = 0.4;
        let b = build(
            &TYPE,
            &[
                real("kz", 2000.0),
                real("rz", 5.0),
                (
                    "orientation",
                    crate::params::ParamValue::Vector(vec![0.0, beta, 0.0]),
                ),
            ],
        );
        let u = inputs(
            [0.0; 3],
            [0.0; 3],
            [0.0; 3],
            [1e-3, 2e-3, 0.0],
            [0.0, 0.0, 0.2],
        );
        let mut y = [0.0; 10];
        b.outputs_eval(0.0, &[], &u, &mut y);
        let axis = [beta.sin(), 0.0, beta.cos()];
        let dz = 1e-3 * axis[0];
        let dz_dot = 0.2 * axis[2];
        let f = -(2000.0 * dz + 5.0 * dz_dot);
        for i in 0..3 {
            assert!((y[3 + i] - f * axis[i]).abs() < 1e-12, "{y:?}");
            assert_eq!(y[i], -y[3 + i]);
        }
        assert!((y[9] - 5.0 * dz_dot * dz_dot).abs() < 1e-12);
    }

    #[test]
    fn jacobian_matches_differences_at_a_general_attitude() {
        let b = build(
            &TYPE,
            &[
                real("kz", 2e5),
                real("rz", 60.0),
                (
                    "orientation",
                    crate::params::ParamValue::Vector(vec![-0.4, 0.6, 0.1]),
                ),
            ],
        );
        assert_jacobian_matches_differences(b.as_ref());
    }

    #[test]
    fn a_bearing_that_transmits_nothing_is_refused() {
        let p = params_with(&TYPE, &[real("kz", 0.0), real("rz", 0.0)]);
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("kz"));
        assert!((TYPE.build)(&params_with(&TYPE, &[real("kz", 0.0)])).is_ok());
    }
}
