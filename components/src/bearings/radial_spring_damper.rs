//! `Bearings.RadialSpringDamper`: a radial bearing between a carrying body (end `_a`,
//! e.g. the frame) and a rotor (end `_b`), as two linear spring–dampers across the
//! bearing axis, with stiffness and damping per direction in the carrier's axes (the
//! thesis' K_x, K_y, r_x, r_y).
//!
//! Ports follow the ground-frame convention of [`crate::rotors::rigid_rotor6`]: the
//! inputs are the motions of the carrier point and the rotor point (ground components)
//! and the carrier's orientation `R_a` (body → ground, row-major); the outputs are the
//! force on the carrier point `force_a` and the force on the rotor point `force_b =
//! −force_a`. The bearing axes are the carrier's axes turned by the Cardan angles
//! `orientation` (x → y′ → z″), `B = R_a·Rx(σ)·Ry(β)·Rz(ρ)`, with the bearing axis along
//! the third of them. In bearing axes,
//!
//! ```text
//! d = Bᵀ·(p_b − p_a),   ḋ = Bᵀ·(v_b − v_a)
//! f = −[kx·dx + rx·ḋx,  ky·dy + ry·ḋy,  0],   force_b = B·f
//! ```
//!
//! `ḋ` is the relative velocity of the two points resolved in the bearing axes; the
//! transport term `−ω_a × d` of a rotating carrier is left out, as it is of the order
//! of a deflection (micrometres) times the carrier's angular velocity (rad/s) against
//! the rotor's whirl velocities. Outputs also give the deflection `d` and the power
//! `rx·ḋx² + ry·ḋy²` the dampers dissipate (the rotor's self-discharge through this
//! bearing).
//!
//! A zero stiffness or damping in one direction is allowed and means exactly that (a
//! pure damper, a pure spring, or a free direction); a bearing with every stiffness and
//! damping zero transmits nothing and is refused when built. Negative values are
//! refused by the parameter ranges. No value leads to a division, so no input gives NaN.

use nalgebra::{Matrix3, Vector3};

use crate::block::{Block, BlockClass, BlockJacobian, BlockType, Feedthrough, Interface, PortSpec};
use crate::params::{Param, ParamError};
use crate::rotors::rigid_rotor6::cardan_matrix;

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<RadialSpringDamper>();

crate::params! {
    /// Parameters of [`RadialSpringDamper`].
    pub struct RadialSpringDamperParams {
        kx: Real = 1e6, "N/m", "stiffness along the bearing x axis (not printed in the thesis; default \
             1e6 N/m: two such bearings carry the 3.113 kg Ntb-5 rotor at 127 Hz, below its \
             1 kHz spin)" => non_negative();
        ky: Real = 1e6, "N/m", "stiffness along the bearing y axis (default as kx)" => non_negative();
        rx: Real = 100.0, "N.s/m", "damping along the bearing x axis (default 100 N·s/m, 4 % of critical \
             with the default stiffness and the Ntb-5 rotor on two bearings)" => non_negative();
        ry: Real = 100.0, "N.s/m", "damping along the bearing y axis (default as rx)" => non_negative();
        orientation: Vector = vec![0.0, 0.0, 0.0], "rad", "Cardan angles [σ, β, ρ] (x → y′ → z″) of the \
             bearing axes in the carrier's axes; the bearing axis is the third";
    }
}

// Flat input offsets, shared by the radial and the axial bearing.
const U_POS_A: usize = 0;
const U_VEL_A: usize = 3;
const U_R_A: usize = 6;
const U_POS_B: usize = 15;
const U_VEL_B: usize = 18;

/// A linear spring–damper per bearing axis between two points: the one implementation of
/// the radial and the axial bearing.
pub(crate) struct AxisSpringDamper {
    interface: Interface,
    k: Vector3<f64>,
    r: Vector3<f64>,
    /// Bearing axes in the carrier's axes.
    mount: Matrix3<f64>,
}

impl AxisSpringDamper {
    /// From stiffness and damping per bearing axis and the mounting angles; refuses a
    /// spring–damper that transmits nothing (reported on `stiffness`).
    pub(crate) fn boxed(
        interface: Interface,
        k: [f64; 3],
        r: [f64; 3],
        orientation: &Param<Vec<f64>>,
        stiffness: &Param<f64>,
    ) -> Result<Box<dyn Block>, ParamError> {
        let angles: [f64; 3] = orientation.as_slice().try_into().map_err(|_| {
            orientation.error(format!("needs 3 elements, got {}", orientation.len()))
        })?;
        if k.iter().chain(&r).all(|v| *v == 0.0) {
            return Err(stiffness.error(
                "every stiffness and damping of this bearing is zero: it transmits no force \
                 (remove it, or give a stiffness or damping)",
            ));
        }
        Ok(Box::new(Self {
            interface: interface
                .with_inputs(Self::inputs())
                .with_outputs(Self::outputs()),
            k: Vector3::from(k),
            r: Vector3::from(r),
            mount: cardan_matrix(angles),
        }))
    }

    /// The inputs of both bearing blocks, in order.
    pub(crate) fn inputs() -> Vec<PortSpec> {
        let v = |name: &str, size: usize, unit: &str, what: &str| {
            PortSpec::vector(name, size, unit, what)
        };
        vec![
            v(
                "position_a",
                3,
                "m",
                "carrier point position, ground components",
            ),
            v(
                "velocity_a",
                3,
                "m/s",
                "carrier point velocity, ground components",
            ),
            v(
                "R_a",
                9,
                "1",
                "carrier orientation, rotation matrix body → ground, row-major",
            ),
            v(
                "position_b",
                3,
                "m",
                "rotor point position, ground components",
            ),
            v(
                "velocity_b",
                3,
                "m/s",
                "rotor point velocity, ground components",
            ),
        ]
    }

    /// The outputs of both bearing blocks, in order.
    pub(crate) fn outputs() -> Vec<PortSpec> {
        vec![
            PortSpec::vector(
                "force_a",
                3,
                "N",
                "force on the carrier point, ground components",
            ),
            PortSpec::vector(
                "force_b",
                3,
                "N",
                "force on the rotor point (= −force_a), ground components",
            ),
            PortSpec::vector(
                "deflection",
                3,
                "m",
                "rotor point relative to the carrier point, bearing axes",
            ),
            PortSpec::scalar("dissipatedPower", "W", "power dissipated by the dampers"),
        ]
    }

    /// `[force_a, force_b, deflection, dissipatedPower]` from the flat inputs.
    pub(crate) fn eval(&self, u: &[f64], y: &mut [f64]) {
        let v3 = |i: usize| Vector3::from_column_slice(&u[i..i + 3]);
        // Row-major R_a into nalgebra's column-major storage.
        let r_a = Matrix3::from_row_slice(&u[U_R_A..U_R_A + 9]);
        let axes = r_a * self.mount;
        let d = axes.transpose() * (v3(U_POS_B) - v3(U_POS_A));
        let d_dot = axes.transpose() * (v3(U_VEL_B) - v3(U_VEL_A));
        let f = -(self.k.component_mul(&d) + self.r.component_mul(&d_dot));
        let force_b = axes * f;
        y[0..3].copy_from_slice((-force_b).as_slice());
        y[3..6].copy_from_slice(force_b.as_slice());
        y[6..9].copy_from_slice(d.as_slice());
        y[9] = self.r.dot(&d_dot.component_mul(&d_dot));
    }

    /// The exact partial derivatives of [`Self::eval`]. With `A = R_a·M`, `S = A·K·Aᵀ`
    /// and `S_r = A·r·Aᵀ`, `force_b = −S·Δp − S_r·Δv` is linear in the points' motions.
    /// `A` depends linearly on `R_a` (`∂A/∂R_ij = e_i·(row j of M)`), so the product
    /// rule gives the orientation columns: `∂d/∂R_ij = Δp_i·Mᵀe_j`,
    /// `∂force_b/∂R_ij = e_i·(M·f)_j + A·∂f/∂R_ij`, `∂P/∂R_ij = 2·Δv_i·(M·r·ḋ)_j`.
    fn eval_jacobian(&self, u: &[f64], jac: &mut dyn BlockJacobian) {
        let v3 = |i: usize| Vector3::from_column_slice(&u[i..i + 3]);
        let axes = Matrix3::from_row_slice(&u[U_R_A..U_R_A + 9]) * self.mount;
        let (dp, dv) = (v3(U_POS_B) - v3(U_POS_A), v3(U_VEL_B) - v3(U_VEL_A));
        let d_dot = axes.transpose() * dv;
        let f = -(self.k.component_mul(&(axes.transpose() * dp)) + self.r.component_mul(&d_dot));
        let stiffness = axes * Matrix3::from_diagonal(&self.k) * axes.transpose();
        let damping = axes * Matrix3::from_diagonal(&self.r) * axes.transpose();
        let power_grad = 2.0 * axes * self.r.component_mul(&d_dot);
        // Each point motion enters through its difference: +1 for the rotor point, −1 for
        // the carrier point.
        for (col, sign) in [(U_POS_A, -1.0), (U_POS_B, 1.0)] {
            for r in 0..3 {
                for c in 0..3 {
                    let kf = sign * stiffness[(r, c)];
                    jac.dy_du(r, col + c, kf);
                    jac.dy_du(3 + r, col + c, -kf);
                    jac.dy_du(6 + r, col + c, sign * axes[(c, r)]);
                }
            }
        }
        for (col, sign) in [(U_VEL_A, -1.0), (U_VEL_B, 1.0)] {
            for r in 0..3 {
                for c in 0..3 {
                    let rf = sign * damping[(r, c)];
                    jac.dy_du(r, col + c, rf);
                    jac.dy_du(3 + r, col + c, -rf);
                }
                jac.dy_du(9, col + r, sign * power_grad[r]);
            }
        }
        let mount_f = self.mount * f;
        let mount_r_d_dot = self.mount * self.r.component_mul(&d_dot);
        for i in 0..3 {
            for j in 0..3 {
                let col = U_R_A + 3 * i + j;
                let row_j = self.mount.row(j).transpose();
                let dd = dp[i] * row_j;
                let df = -(self.k.component_mul(&dd) + self.r.component_mul(&(dv[i] * row_j)));
                let mut dforce_b = axes * df;
                dforce_b[i] += mount_f[j];
                for r in 0..3 {
                    jac.dy_du(r, col, -dforce_b[r]);
                    jac.dy_du(3 + r, col, dforce_b[r]);
                    jac.dy_du(6 + r, col, dd[r]);
                }
                jac.dy_du(9, col, 2.0 * dv[i] * mount_r_d_dot[j]);
            }
        }
    }
}

/// See the module documentation.
pub struct RadialSpringDamper;

impl BlockClass for RadialSpringDamper {
    const NAME: &'static str = "Bearings.RadialSpringDamper";
    const DESCRIPTION: &'static str =
        "Radial bearing between a carrier point and a rotor point: linear spring–dampers \
         along the two radial axes of the carrier (Kx, Ky, rx, ry), equal and opposite \
         forces in ground components";
    type Params = RadialSpringDamperParams;

    fn build(
        p: &RadialSpringDamperParams,
        interface: Interface,
    ) -> Result<Box<dyn Block>, ParamError> {
        AxisSpringDamper::boxed(
            interface,
            [*p.kx, *p.ky, 0.0],
            [*p.rx, *p.ry, 0.0],
            &p.orientation,
            &p.kx,
        )
    }
}

impl Block for AxisSpringDamper {
    fn interface(&self) -> &Interface {
        &self.interface
    }
    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::All
    }
    fn outputs_eval(&self, _t: f64, _x: &[f64], u: &[f64], y: &mut [f64]) {
        self.eval(u, y);
    }
    fn jacobian(&self, _t: f64, _x: &[f64], u: &[f64], jac: &mut dyn BlockJacobian) -> bool {
        self.eval_jacobian(u, jac);
        true
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::params::ParamValue;
    use crate::rotors::test_support::{build, check_feedthrough, params_with, real};

    /// Inputs with the carrier rotated by `angles`, carrier point at `pa` moving at `va`,
    /// rotor point at `pb` moving at `vb`.
    pub(crate) fn inputs(
        angles: [f64; 3],
        pa: [f64; 3],
        va: [f64; 3],
        pb: [f64; 3],
        vb: [f64; 3],
    ) -> Vec<f64> {
        let r = cardan_matrix(angles);
        let mut u = Vec::with_capacity(21);
        u.extend(pa);
        u.extend(va);
        u.extend(
            (0..3)
                .flat_map(|i| (0..3).map(move |j| (i, j)))
                .map(|(i, j)| r[(i, j)]),
        );
        u.extend(pb);
        u.extend(vb);
        u
    }

    #[test]
    fn force_per_direction_in_the_carrier_axes() {
        let b = build(
            &TYPE,
            &[
                real("kx", 1000.0),
                real("ky", 3000.0),
                real("rx", 10.0),
                real("ry", 20.0),
            ],
        );
        // Carrier turned 90° about ground z: its x axis is ground y, its y is ground −x.
        let u = inputs(
            [0.0, 0.0, std::f64::consts::FRAC_PI_2],
            [1.0, 2.0, 3.0],
            [0.1, 0.0, 0.0],
            [1.0 + 1e-3, 2.0 + 2e-3, 3.5],
            [0.1, 0.5, 7.0],
        );
        let mut y = [0.0; 10];
        b.outputs_eval(0.0, &[], &u, &mut y);
        // Bearing axes: dx = ground Δy = 2e-3, dy = −ground Δx = −1e-3, ḋx = 0.5, ḋy = 0.
        let (fx, fy) = (-(1000.0 * 2e-3 + 10.0 * 0.5), -(3000.0 * -1e-3));
        let expect_b = [-fy, fx, 0.0]; // back to ground: B·f
        for i in 0..3 {
            assert!((y[3 + i] - expect_b[i]).abs() < 1e-12, "{y:?}");
            assert!((y[i] + y[3 + i]).abs() < 1e-15, "equal and opposite");
        }
        assert!((y[6] - 2e-3).abs() < 1e-15 && (y[7] + 1e-3).abs() < 1e-15);
        assert!(
            (y[8] - 0.5).abs() < 1e-15,
            "axial deflection reported, not resisted"
        );
        assert!((y[9] - 10.0 * 0.25).abs() < 1e-12);
        check_feedthrough(b.as_ref(), 0.0, &[], &u);
    }

    /// Asserts the analytic Jacobian of a bearing equals central differences of its
    /// outputs at a general carrier attitude. Every output is at most quadratic in any one
    /// input, so central differences carry no truncation error: what is left is the
    /// round-off of the outputs, ε times the size of the terms summed in a row, over the
    /// step h of that column (a margin of 64 covers the few operations per term).
    pub(crate) fn assert_jacobian_matches_differences(b: &dyn Block) {
        use crate::rotors::test_support::{fd_jacobian_h, sizes, DenseJac};
        let u = inputs(
            [0.7, -0.4, 2.1],
            [0.3, -1.2, 0.8],
            [0.5, 0.2, -0.1],
            [0.3 + 2e-3, -1.2 - 1e-3, 0.8 + 1.5e-3],
            [0.1, 0.9, -0.6],
        );
        let floor = 1e-3;
        let (ny, _, nu) = sizes(b);
        let mut exact = DenseJac::new(ny, 0, nu);
        assert!(b.jacobian(0.0, &[], &u, &mut exact));
        let fd = fd_jacobian_h(b, 0.0, &[], &u, floor);
        for r in 0..ny {
            let terms = (0..nu)
                .map(|c| (fd.get(r, c) * u[c].abs().max(floor)).abs())
                .fold(0.0, f64::max);
            for c in 0..nu {
                let h = 1e-6 * u[c].abs().max(floor);
                let tol = 64.0 * f64::EPSILON * terms / h;
                let (e, f) = (exact.get(r, c), fd.get(r, c));
                assert!(
                    (e - f).abs() <= tol,
                    "row {r}, column {c}: {e} vs {f} (±{tol})"
                );
            }
        }
    }

    #[test]
    fn jacobian_matches_differences_at_a_general_attitude() {
        let b = build(
            &TYPE,
            &[
                real("kx", 1e5),
                real("ky", 3e5),
                real("rx", 40.0),
                real("ry", 70.0),
                ("orientation", ParamValue::Vector(vec![0.2, -0.3, 0.5])),
            ],
        );
        assert_jacobian_matches_differences(b.as_ref());
    }

    #[test]
    fn zero_stiffness_is_a_damper_and_all_zero_is_refused() {
        let b = build(&TYPE, &[real("kx", 0.0), real("ky", 0.0)]);
        let u = inputs(
            [0.3, 0.2, 0.1],
            [0.0; 3],
            [0.0; 3],
            [1e-3, 1e-3, 0.0],
            [0.0; 3],
        );
        let mut y = [0.0; 10];
        b.outputs_eval(0.0, &[], &u, &mut y);
        // No stiffness, no relative velocity: no force, no power, a finite deflection.
        assert!(y[0..6].iter().chain(&y[9..]).all(|v| *v == 0.0), "{y:?}");
        assert!(y[6..9].iter().all(|v| v.is_finite()) && y[6] != 0.0);
        let p = params_with(
            &TYPE,
            &[
                real("kx", 0.0),
                real("ky", 0.0),
                real("rx", 0.0),
                real("ry", 0.0),
            ],
        );
        let err = (TYPE.build)(&p).err().unwrap();
        assert_eq!(err.parameter, Some("kx"));
        assert!(err.message.contains("transmits no force"), "{err}");
        let p = params_with(&TYPE, &[("orientation", ParamValue::Vector(vec![0.0]))]);
        assert_eq!(
            (TYPE.build)(&p).err().unwrap().parameter,
            Some("orientation")
        );
    }
}
