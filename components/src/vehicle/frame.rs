//! `Vehicle.Frame`: the vehicle body as a homogeneous rigid brick with six degrees of
//! freedom, any number of attachment points (rotor bearings, suspension corners), and
//! degrees of freedom that a frame model holds fixed selected by parameter.
//!
//! Ports follow the ground-frame convention of [`crate::rotors::rigid_rotor6`]
//! (`pointPosition[3n]`, `pointVelocity[3n]`, `R[9]` row-major body → ground, `w[3]`
//! out; `pointForce[3n]` in; all ground components, SI). Ground axes are those of ISO
//! 8855: x forward, y left, z up; the body axes coincide with them at zero Cardan
//! angles, and `points` are given in body axes from the mass centre (one row `{x, y, z}`
//! per point; the default is the four suspension corners of a light car at the bottom
//! face, front-left, front-right, rear-left, rear-right).
//!
//! Dynamics (ground components, `I_g = R·I·Rᵀ`, `I` the brick's principal inertia):
//!
//! ```text
//! m·v̇ = Σ F_k + m·g + F_c            I_g·ẇ = Σ s_k × F_k + M − w × I_g·w + M_c
//! q̇ = ½·(0, w) ⊗ q − λ·(|q|² − 1)·q  (the attitude of RigidRotor6)
//! ```
//!
//! A fixed translation (`fixSurge`, `fixSway`, `fixHeave`: along ground x, y, z) holds
//! that velocity component at zero with the reaction force `F_c` along it; a fixed
//! rotation (`fixRoll`, `fixPitch`, `fixYaw`: about ground x, y, z) holds that component
//! of the angular velocity at zero with the reaction moment `M_c` about it. For the
//! small pitch and roll of a ride model (the thesis' 7- and 11-DOF models hold surge,
//! sway and yaw) this holds the yaw angle; at large pitch and roll it holds the yaw
//! *rate* about the ground vertical. The reactions are outputs (`constraintForce`,
//! `constraintMoment`): with yaw fixed, the gyroscopic moment a spinning rotor puts on
//! the frame appears there. A fixed degree of freedom must start at rest (a non-zero
//! initial velocity along it is refused).
//!
//! `pointMoment` gives the moment of each attachment-point force about the mass centre,
//! `(R·s_k) × F_k`: summed over a rotor's bearing points it is the moment the rotor puts
//! on the frame (the gyroscopic moment in a turn).
//!
//! Gravity is off by default, as in the thesis: the frame then moves about its static
//! equilibrium, the springs' preload balancing its weight.

use nalgebra::{Matrix3, Vector3};

use crate::block::{Block, BlockClass, BlockJacobian, BlockType, Feedthrough, Interface, PortSpec};
use crate::body::{quaternion_states, vec3, vector_states, with_loads, with_motion};
use crate::params::{Param, ParamError};
use crate::rotors::rigid_rotor6::{
    cardan_angles, cardan_quaternion, quaternion_rate, rotation, vector3,
};

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<Frame>();

crate::params! {
    /// Parameters of [`Frame`]. The thesis prints no frame values; the defaults are
    /// those of a light car.
    pub struct FrameParams {
        m: Real = 1000.0, "kg", "mass (default 1000 kg: sprung mass of a light car, ≈1150 kg kerb mass \
             less ≈150 kg of wheels and axles)" => positive();
        length: Real = 4.0, "m", "brick length along body x (default 4.0 m, a light car)" => positive();
        width: Real = 1.7, "m", "brick width along body y (default 1.7 m)" => positive();
        height: Real = 0.5, "m", "brick height along body z (default 0.5 m: the body's mass is \
             concentrated low, which gives roll, pitch and yaw inertias of 262, 1354 and 1574 kg·m², \
             near those measured on light cars)" => positive();
        points: Matrix = vec![
            vec![1.25, 0.75, -0.25],
            vec![1.25, -0.75, -0.25],
            vec![-1.25, 0.75, -0.25],
            vec![-1.25, -0.75, -0.25],
        ], "m", "attachment points {x, y, z} in body axes from the mass centre, one row each \
             (default: the suspension corners FL, FR, RL, RR, wheelbase 2.5 m, track 1.5 m, \
             bottom face)" => structural();
        g: Vector = vec![0.0, 0.0, 0.0], "m/s2", "gravitational acceleration, ground components (default \
             none: the frame moves about its static equilibrium)";
        r0: Vector = vec![0.0, 0.0, 0.0], "m", "initial mass-centre position";
        v0: Vector = vec![0.0, 0.0, 0.0], "m/s", "initial mass-centre velocity";
        angles0: Vector = vec![0.0, 0.0, 0.0], "rad", "initial Cardan angles [σ, β, ρ] (x → y′ → z″: roll, \
             pitch, yaw at small angles)";
        w0: Vector = vec![0.0, 0.0, 0.0], "rad/s", "initial angular velocity, ground components";
        fixSurge: Bool = false, "1", "hold the translation along ground x" => structural();
        fixSway: Bool = false, "1", "hold the translation along ground y" => structural();
        fixHeave: Bool = false, "1", "hold the translation along ground z" => structural();
        fixRoll: Bool = false, "1", "hold the rotation about ground x" => structural();
        fixPitch: Bool = false, "1", "hold the rotation about ground y" => structural();
        fixYaw: Bool = false, "1", "hold the rotation about ground z" => structural();
    }
}

// State layout.
const X_R: usize = 0;
const X_Q: usize = 3;
const X_V: usize = 7;
const X_W: usize = 10;
const N_STATES: usize = 13;

/// Built frame.
pub struct Frame {
    interface: Interface,
    m: f64,
    /// Principal inertia about the mass centre, body axes.
    inertia: Matrix3<f64>,
    points: Vec<Vector3<f64>>,
    g: Vector3<f64>,
    fixed_translation: [bool; 3],
    fixed_rotation: [bool; 3],
}

impl BlockClass for Frame {
    const NAME: &'static str = "Vehicle.Frame";
    const DESCRIPTION: &'static str =
        "Vehicle body: homogeneous rigid brick, 6 DOF with a quaternion attitude, \
         attachment points in body axes, degrees of freedom held fixed by parameter \
         (reactions as outputs); ground-frame ports";
    type Params = FrameParams;

    fn build(p: &FrameParams, interface: Interface) -> Result<Box<dyn Block>, ParamError> {
        Ok(Box::new(Frame::new(p, interface)?))
    }
}

/// A 3-vector parameter that must be zero along the fixed axes.
fn at_rest_where_fixed(p: &Param<Vec<f64>>, fixed: [bool; 3]) -> Result<Vector3<f64>, ParamError> {
    let v = vector3(p)?;
    match (0..3).find(|&i| fixed[i] && v[i] != 0.0) {
        Some(i) => Err(p.error(format!(
            "element {} is {} but that degree of freedom is fixed (it must start at rest)",
            i + 1,
            v[i]
        ))),
        None => Ok(v),
    }
}

impl Frame {
    /// Builds the frame from validated parameters.
    pub fn new(p: &FrameParams, interface: Interface) -> Result<Self, ParamError> {
        let points = p
            .points
            .iter()
            .map(|row| match row.as_slice() {
                [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
                _ => Err(p.points.error("every row must be {x, y, z}")),
            })
            .collect::<Result<Vec<_>, _>>()?;
        if points.is_empty() {
            return Err(p.points.error("needs at least one attachment point"));
        }
        let (l2, w2, h2) = (p.length.powi(2), p.width.powi(2), p.height.powi(2));
        let inertia =
            Matrix3::from_diagonal(&Vector3::new(w2 + h2, l2 + h2, l2 + w2)) * (*p.m / 12.0);
        let fixed_translation = [*p.fixSurge, *p.fixSway, *p.fixHeave];
        let fixed_rotation = [*p.fixRoll, *p.fixPitch, *p.fixYaw];
        let a = vector3(&p.angles0)?;
        let q = cardan_quaternion([a.x, a.y, a.z]);
        let mut x0 = [0.0; N_STATES];
        x0[X_R..X_R + 3].copy_from_slice(vector3(&p.r0)?.as_slice());
        x0[X_Q..X_Q + 4].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        x0[X_V..X_V + 3].copy_from_slice(at_rest_where_fixed(&p.v0, fixed_translation)?.as_slice());
        x0[X_W..X_W + 3].copy_from_slice(at_rest_where_fixed(&p.w0, fixed_rotation)?.as_slice());
        let n = points.len();
        Ok(Self {
            interface: declare(interface, n, &x0),
            m: *p.m,
            inertia,
            points,
            g: vector3(&p.g)?,
            fixed_translation,
            fixed_rotation,
        })
    }

    fn point_count(&self) -> usize {
        self.points.len()
    }

    /// Linear and angular acceleration and the reaction force and moment of the fixed
    /// degrees of freedom.
    fn accelerations(&self, x: &[f64], u: &[f64]) -> [Vector3<f64>; 4] {
        let rot = rotation(&x[X_Q..X_Q + 4]);
        let w = Vector3::from_column_slice(&x[X_W..X_W + 3]);
        let n = self.point_count();
        let force = |k: usize| Vector3::from_column_slice(&u[3 * k..3 * k + 3]);
        let total: Vector3<f64> = (0..n).map(force).sum::<Vector3<f64>>() + self.m * self.g;
        let mut acc = total / self.m;
        let mut reaction = Vector3::zeros();
        for i in (0..3).filter(|&i| self.fixed_translation[i]) {
            acc[i] = 0.0;
            reaction[i] = -total[i];
        }
        let inertia = rot * self.inertia * rot.transpose();
        let moment = (0..n)
            .map(|k| (rot * self.points[k]).cross(&force(k)))
            .sum::<Vector3<f64>>()
            + Vector3::from_column_slice(&u[3 * n..3 * n + 3])
            - w.cross(&(inertia * w));
        let alpha = self.constrained_angular_acceleration(&inertia, &moment);
        let moment_reaction = inertia * alpha - moment;
        [acc, alpha, reaction, moment_reaction]
    }

    /// Solves `I·α = M + M_c` with `α_i = 0` and `M_c` along the fixed rotation axes:
    /// the free rows give `I_ff·α_f = M_f`, solved as the 3 × 3 system whose fixed rows
    /// and columns are those of the identity (with a zero moment there), so that no
    /// matrix of variable size is built per evaluation.
    fn constrained_angular_acceleration(
        &self,
        inertia: &Matrix3<f64>,
        moment: &Vector3<f64>,
    ) -> Vector3<f64> {
        let fixed = self.fixed_rotation;
        let a = Matrix3::from_fn(|r, c| match (fixed[r] || fixed[c], r == c) {
            (false, _) => inertia[(r, c)],
            (true, true) => 1.0,
            (true, false) => 0.0,
        });
        let b = Vector3::from_fn(|r, _| if fixed[r] { 0.0 } else { moment[r] });
        // I_ff is a principal submatrix of a positive definite tensor: always solvable.
        a.cholesky().map_or_else(Vector3::zeros, |c| c.solve(&b))
    }

    /// Position, velocity and force moment about the mass centre of attachment point
    /// `k`, from the attitude `rot`, the mass-centre motion and the point forces `u`.
    fn point_motion(
        &self,
        k: usize,
        rot: &Matrix3<f64>,
        [r, v, w]: [&Vector3<f64>; 3],
        u: &[f64],
    ) -> [Vector3<f64>; 3] {
        let lever = rot * self.points[k];
        let f = Vector3::from_column_slice(&u[3 * k..3 * k + 3]);
        [r + lever, v + w.cross(&lever), lever.cross(&f)]
    }

    /// The outputs of the body as a whole (`r` to `kineticEnergy`, contiguous after the
    /// point motions).
    fn body_outputs(&self, x: &[f64], u: &[f64]) -> [f64; BODY_OUTPUTS] {
        let rot = rotation(&x[X_Q..X_Q + 4]);
        let v = Vector3::from_column_slice(&x[X_V..X_V + 3]);
        let w = Vector3::from_column_slice(&x[X_W..X_W + 3]);
        let [acc, _, force_c, moment_c] = self.accelerations(x, u);
        let rows: [f64; 9] = std::array::from_fn(|i| rot[(i / 3, i % 3)]);
        let energy =
            0.5 * (self.m * v.norm_squared() + w.dot(&(rot * self.inertia * rot.transpose() * w)));
        let mut y = [0.0; BODY_OUTPUTS];
        let mut o = 0;
        for part in [
            &x[X_R..X_R + 3],
            v.as_slice(),
            acc.as_slice(),
            &rows,
            w.as_slice(),
            &cardan_angles(&rot),
            force_c.as_slice(),
            moment_c.as_slice(),
            &[energy],
        ] {
            y[o..o + part.len()].copy_from_slice(part);
            o += part.len();
        }
        y
    }
}

impl Frame {
    /// The linear map `A` of `α = A·M` under the held rotations (the solution of
    /// [`Frame::constrained_angular_acceleration`] for each unit moment).
    fn angular_map(&self, inertia: &Matrix3<f64>) -> Matrix3<f64> {
        let mut a = Matrix3::zeros();
        for c in 0..3 {
            let alpha = self.constrained_angular_acceleration(inertia, &Vector3::ith(c, 1.0));
            a.set_column(c, &alpha);
        }
        a
    }

    /// The exact partial derivatives with respect to the inputs: the point forces and
    /// the moment enter the accelerations and reactions linearly.
    fn input_jacobian(&self, x: &[f64], jac: &mut dyn BlockJacobian) {
        let n = self.point_count();
        let l = Layout::of(n);
        let rot = rotation(&x[X_Q..X_Q + 4]);
        let inertia = rot * self.inertia * rot.transpose();
        let map = self.angular_map(&inertia);
        let held = inertia * map - Matrix3::identity();
        for k in 0..=n {
            // s × F = [s]× F for a point force; the moment input enters as itself
            let lever = match self.points.get(k) {
                Some(p) => (rot * p).cross_matrix(),
                None => Matrix3::identity(),
            };
            let (alpha, reaction) = (map * lever, held * lever);
            for c in 0..3 {
                let i = 3 * k + c;
                if k < n {
                    if self.fixed_translation[c] {
                        jac.dy_du(l.reaction + c, i, -1.0);
                    } else {
                        jac.dy_du(l.acc + c, i, 1.0 / self.m);
                        jac.dx_du(X_V + c, i, 1.0 / self.m);
                    }
                }
                for r in 0..3 {
                    if alpha[(r, c)] != 0.0 {
                        jac.dx_du(X_W + r, i, alpha[(r, c)]);
                    }
                    if reaction[(r, c)] != 0.0 {
                        jac.dy_du(l.reaction + 3 + r, i, reaction[(r, c)]);
                    }
                    // the point's own moment about the mass centre, (R·p) × F
                    if k < n && lever[(r, c)] != 0.0 {
                        jac.dy_du(l.energy + 1 + 3 * k + r, i, lever[(r, c)]);
                    }
                }
            }
        }
    }

    /// The partial derivatives with respect to the states. The body outputs and the
    /// derivatives by forward differences of the frame's own functions (13 evaluations,
    /// each linear in the number of points); the point motions exactly in the
    /// mass-centre position, velocity and angular velocity, and through the difference
    /// quotient of the rotation matrix in the attitude quaternion. Nothing is allocated.
    fn state_jacobian(&self, t: f64, x: &[f64], u: &[f64], jac: &mut dyn BlockJacobian) {
        let n = self.point_count();
        let body0 = 6 * n;
        let rot = rotation(&x[X_Q..X_Q + 4]);
        let w = Vector3::from_column_slice(&x[X_W..X_W + 3]);
        let y0 = self.body_outputs(x, u);
        let mut d0 = [0.0; N_STATES];
        self.derivatives(t, x, u, &mut d0);
        let mut xp = [0.0; N_STATES];
        xp.copy_from_slice(&x[..N_STATES]);
        for (s, spec) in self.interface.states.iter().enumerate() {
            let h = f64::EPSILON.sqrt() * x[s].abs().max(spec.nominal);
            let h = (x[s] + h) - x[s];
            xp[s] = x[s] + h;
            let y1 = self.body_outputs(&xp, u);
            let mut d1 = [0.0; N_STATES];
            self.derivatives(t, &xp, u, &mut d1);
            if (X_Q..X_Q + 4).contains(&s) {
                let drot = (rotation(&xp[X_Q..X_Q + 4]) - rot) / h;
                self.point_attitude_rows(s, &drot, &w, u, jac);
            }
            xp[s] = x[s];
            for (o, (a, b)) in y1.iter().zip(&y0).enumerate() {
                if a != b {
                    jac.dy_dx(body0 + o, s, (a - b) / h);
                }
            }
            for (d, (a, b)) in d1.iter().zip(&d0).enumerate() {
                if a != b {
                    jac.dx_dx(d, s, (a - b) / h);
                }
            }
        }
        for k in 0..n {
            let lever = rot * self.points[k];
            for c in 0..3 {
                jac.dy_dx(3 * k + c, X_R + c, 1.0);
                jac.dy_dx(3 * (n + k) + c, X_V + c, 1.0);
                // ∂(w × lever)/∂w_c = e_c × lever
                let column = Vector3::ith(c, 1.0).cross(&lever);
                for (r, &v) in column.iter().enumerate() {
                    if v != 0.0 {
                        jac.dy_dx(3 * (n + k) + r, X_W + c, v);
                    }
                }
            }
        }
    }

    /// The point motions' derivatives in quaternion component `s`, from `drot`, the
    /// derivative of the rotation matrix in it: the lever arms change by `drot·p`.
    fn point_attitude_rows(
        &self,
        s: usize,
        drot: &Matrix3<f64>,
        w: &Vector3<f64>,
        u: &[f64],
        jac: &mut dyn BlockJacobian,
    ) {
        let n = self.point_count();
        let moment0 = Layout::of(n).energy + 1;
        for (k, p) in self.points.iter().enumerate() {
            let dlever = drot * p;
            let f = Vector3::from_column_slice(&u[3 * k..3 * k + 3]);
            for (o, d) in [
                (3 * k, dlever),
                (3 * (n + k), w.cross(&dlever)),
                (moment0 + 3 * k, dlever.cross(&f)),
            ] {
                for (c, &v) in d.iter().enumerate() {
                    if v != 0.0 {
                        jac.dy_dx(o + c, s, v);
                    }
                }
            }
        }
    }
}

/// Outputs of the body as a whole: `r`, `v`, `acceleration`, `R`, `w`, `cardanAngles`,
/// `constraintForce`, `constraintMoment`, `kineticEnergy`.
const BODY_OUTPUTS: usize = 31;

/// Output offsets for `n` points.
struct Layout {
    acc: usize,
    reaction: usize,
    energy: usize,
}

impl Layout {
    fn of(n: usize) -> Self {
        let acc = 6 * n + 6;
        let reaction = acc + 3 + 9 + 3 + 3;
        Self {
            acc,
            reaction,
            energy: reaction + 6,
        }
    }
}

/// Ports and states. Nominal magnitudes: a ride's heave, roll and pitch are centimetres
/// and centiradians, their rates tenths of m/s and rad/s; quaternion components are of
/// order one.
fn declare(interface: Interface, n: usize, x0: &[f64; N_STATES]) -> Interface {
    with_motion(with_loads(interface, n, "frame"), n)
        .output(PortSpec::vector(
            "cardanAngles",
            3,
            "rad",
            "Cardan angles [σ, β, ρ], x → y′ → z″, each in (−π, π]",
        ))
        .output(vec3(
            "constraintForce",
            "N",
            "reaction force holding the fixed translations",
        ))
        .output(vec3(
            "constraintMoment",
            "N.m",
            "reaction moment holding the fixed rotations",
        ))
        .output(PortSpec::scalar("kineticEnergy", "J", "kinetic energy"))
        .output(crate::body::per_point(
            "pointMoment",
            n,
            "N.m",
            "moments of the attachment-point forces about the mass centre",
        ))
        .with_states(vector_states(
            "r",
            "m",
            "mass-centre position",
            &x0[X_R..X_R + 3],
            1e-2,
        ))
        .with_states(quaternion_states(&x0[X_Q..X_Q + 4]))
        .with_states(vector_states(
            "v",
            "m/s",
            "mass-centre velocity",
            &x0[X_V..X_V + 3],
            1e-1,
        ))
        .with_states(vector_states(
            "w",
            "rad/s",
            "angular velocity",
            &x0[X_W..X_W + 3],
            1e-1,
        ))
}

impl Block for Frame {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    /// The acceleration and the reactions depend directly on the forces and the moment.
    fn feedthrough(&self) -> Feedthrough {
        let n = self.point_count();
        let l = Layout::of(n);
        let rows = (l.acc..l.acc + 3).chain(l.reaction..l.reaction + 6);
        let moments =
            (0..3 * n).flat_map(|o| (0..3).map(move |e| (l.energy + 1 + o, 3 * (o / 3) + e)));
        Feedthrough::Pairs(
            rows.flat_map(|o| (0..3 * n + 3).map(move |i| (o, i)))
                .chain(moments)
                .collect(),
        )
    }

    fn outputs_eval(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let n = self.point_count();
        let rot = rotation(&x[X_Q..X_Q + 4]);
        let [r, v, w] = [X_R, X_V, X_W].map(|i| Vector3::from_column_slice(&x[i..i + 3]));
        let moment0 = Layout::of(n).energy + 1;
        for k in 0..n {
            let [position, velocity, moment] = self.point_motion(k, &rot, [&r, &v, &w], u);
            for (o, part) in [
                (3 * k, position),
                (3 * (n + k), velocity),
                (moment0 + 3 * k, moment),
            ] {
                y[o..o + 3].copy_from_slice(part.as_slice());
            }
        }
        y[6 * n..6 * n + BODY_OUTPUTS].copy_from_slice(&self.body_outputs(x, u));
    }

    /// Inputs exactly (they enter linearly), states by differences: a frame carrying N
    /// rotors has 3·(points) inputs, and differencing each would cost N² evaluations.
    fn jacobian(&self, t: f64, x: &[f64], u: &[f64], jac: &mut dyn BlockJacobian) -> bool {
        self.input_jacobian(x, jac);
        self.state_jacobian(t, x, u, jac);
        true
    }

    fn derivatives(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let w = Vector3::from_column_slice(&x[X_W..X_W + 3]);
        let [acc, alpha, _, _] = self.accelerations(x, u);
        dx[X_R..X_R + 3].copy_from_slice(&x[X_V..X_V + 3]);
        dx[X_Q..X_Q + 4].copy_from_slice(&quaternion_rate(&x[X_Q..X_Q + 4], &w));
        dx[X_V..X_V + 3].copy_from_slice(acc.as_slice());
        dx[X_W..X_W + 3].copy_from_slice(alpha.as_slice());
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ParamValue;
    use crate::rotors::test_support::{build, check_feedthrough, eval, params_with};

    fn flag(name: &str) -> (&str, ParamValue) {
        (name, ParamValue::Bool(true))
    }

    fn start(b: &dyn Block) -> Vec<f64> {
        b.states().iter().map(|s| s.start).collect()
    }

    fn y_len(b: &dyn Block) -> usize {
        b.outputs().iter().map(|p| p.size).sum()
    }

    #[test]
    fn brick_inertia_and_a_held_yaw_carry_the_moments() {
        // A moment (Mx, 0, Mz) on a frame whose yaw is held: it rolls at Mx/Ixx with
        // Ixx = m·(w² + h²)/12, and the reaction moment cancels Mz.
        let b = build(
            &TYPE,
            &[
                flag("fixYaw"),
                ("w0", ParamValue::Vector(vec![0.2, 0.0, 0.0])),
            ],
        );
        let x = start(b.as_ref());
        let mut u = vec![0.0; 15];
        u[12] = 50.0;
        u[14] = 7.0;
        let y = eval(b.as_ref(), 0.0, &x, &u);
        let ixx = 1000.0 * (1.7f64.powi(2) + 0.5f64.powi(2)) / 12.0;
        let ny = y.len() - N_STATES;
        let dx = &y[ny..];
        assert!((dx[X_W] - 50.0 / ixx).abs() < 1e-12, "{}", dx[X_W]);
        assert_eq!(dx[X_W + 2], 0.0);
        let l = Layout::of(4);
        assert!((y[l.reaction + 5] + 7.0).abs() < 1e-12);
        assert!(y[l.reaction + 3].abs() < 1e-12);
        assert!((y[l.energy] - 0.5 * ixx * 0.04).abs() < 1e-12);
        // No point forces, no point moments.
        assert!(y[l.energy + 1..l.energy + 13].iter().all(|&m| m == 0.0));
        check_feedthrough(b.as_ref(), 0.0, &x, &u);
    }

    #[test]
    fn jacobian_matches_differences_free_and_held() {
        use crate::rotors::test_support::{fd_jacobian_h, DenseJac};
        let moving = [
            ("w0", ParamValue::Vector(vec![0.2, -0.1, 0.3])),
            ("angles0", ParamValue::Vector(vec![0.05, -0.03, 0.4])),
        ];
        let held = [flag("fixSurge"), flag("fixRoll"), flag("fixYaw")];
        for params in [&moving[..], &held[..]] {
            let b = build(&TYPE, params);
            let x = start(b.as_ref());
            let u: Vec<f64> = (0..15).map(|i| (i as f64 * 0.7).sin() * 30.0).collect();
            let (ny, nx, nu) = (y_len(b.as_ref()), N_STATES, 15);
            let mut exact = DenseJac::new(ny, nx, nu);
            assert!(b.jacobian(0.0, &x, &u, &mut exact));
            let fd = fd_jacobian_h(b.as_ref(), 0.0, &x, &u, 1e-3);
            // Rows that are zero identically (the reaction about a free axis) carry the
            // differences' round-off of the forces (tens of newtons): an absolute floor.
            for r in 0..ny + nx {
                let scale = (0..nu + nx).map(|c| fd.get(r, c).abs()).fold(1.0, f64::max);
                for c in 0..nu + nx {
                    let (e, f) = (exact.get(r, c), fd.get(r, c));
                    assert!(
                        (e - f).abs() <= 1e-4 * scale,
                        "row {r}, column {c}: {e} vs {f}"
                    );
                }
            }
        }
    }

    #[test]
    fn held_translations_report_their_reaction() {
        let b = build(&TYPE, &[flag("fixSurge"), flag("fixSway")]);
        let x = start(b.as_ref());
        // 100 N forward and 40 N up at the front-left corner.
        let mut u = vec![0.0; 15];
        u[0] = 100.0;
        u[2] = 40.0;
        let y = eval(b.as_ref(), 0.0, &x, &u);
        let l = Layout::of(4);
        assert_eq!(y[l.acc], 0.0);
        assert!((y[l.acc + 2] - 0.04).abs() < 1e-15);
        assert!((y[l.reaction] + 100.0).abs() < 1e-12);
        // The off-centre vertical force rolls (y = 0.75) and pitches (x = 1.25) it.
        let ny = y.len() - N_STATES;
        assert!(y[ny + X_W] > 0.0 && y[ny + X_W + 1] < 0.0);
        // Its moment about the mass centre: (1.25, 0.75, −0.25) × (100, 0, 40).
        let m = &y[l.energy + 1..l.energy + 4];
        let expect = [0.75 * 40.0, -0.25 * 100.0 - 1.25 * 40.0, -0.75 * 100.0];
        for i in 0..3 {
            assert!((m[i] - expect[i]).abs() < 1e-12, "{m:?}");
        }
    }

    #[test]
    fn a_fixed_degree_of_freedom_must_start_at_rest() {
        let p = params_with(
            &TYPE,
            &[
                flag("fixHeave"),
                ("v0", ParamValue::Vector(vec![0.0, 0.0, 1.0])),
            ],
        );
        let err = (TYPE.build)(&p).err().unwrap();
        assert_eq!(err.parameter, Some("v0"));
        let p = params_with(
            &TYPE,
            &[("points", ParamValue::Matrix(vec![vec![1.0, 2.0]]))],
        );
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("points"));
    }

    #[test]
    fn frame_displaced_vertically_on_four_corners_rings_with_four_times_their_stiffness() {
        // The thesis' frame check: four vertical spring–dampers (axial bearings with a
        // vertical axis) between the road and the corners; surge, sway and yaw held.
        // Displaced 1 cm in heave it rings with 4k and 4c: ω_d = √(4k/m − σ²), σ = 2c/m.
        use crate::assembly::{Assembly, PortRef};
        use crate::library;
        use crate::simulation::Simulation;
        use std::collections::BTreeMap;
        let (m, k, c) = (1000.0, 2e4, 300.0);
        let mut asm = Assembly::new();
        let given = |pairs: &[(&str, ParamValue)]| -> BTreeMap<String, ParamValue> {
            pairs
                .iter()
                .map(|(n, v)| (n.to_string(), v.clone()))
                .collect()
        };
        let frame = given(&[
            ("m", ParamValue::Real(m)),
            ("r0", ParamValue::Vector(vec![0.0, 0.0, 0.01])),
            flag("fixSurge"),
            flag("fixSway"),
            flag("fixYaw"),
        ]);
        asm.add_from_library("frame", "Vehicle.Frame", frame)
            .unwrap();
        let corner = given(&[("kz", ParamValue::Real(k)), ("rz", ParamValue::Real(c))]);
        // The road: each spring's lower end is the corner's neutral position, at rest.
        let neutral = library::find("Vehicle.Frame")
            .map(|t| (t.params)())
            .unwrap();
        let ParamValue::Matrix(points) = neutral
            .iter()
            .find(|s| s.name == "points")
            .and_then(|s| s.default.clone())
            .unwrap()
        else {
            panic!()
        };
        for (i, p) in points.iter().enumerate() {
            let name = format!("spring{i}");
            asm.add_from_library(&name, "Bearings.AxialSpringDamper", corner.clone())
                .unwrap();
            for (e, &neutral) in p.iter().enumerate() {
                asm.add_input(&format!("road{i}_{e}"), 1, "m", "road point", neutral)
                    .unwrap();
                asm.connect(
                    PortRef::top(&format!("road{i}_{e}")),
                    PortRef::element(&name, "position_a", e),
                )
                .unwrap();
                asm.connect(
                    PortRef::element("frame", "pointPosition", 3 * i + e),
                    PortRef::element(&name, "position_b", e),
                )
                .unwrap();
                asm.connect(
                    PortRef::element("frame", "pointVelocity", 3 * i + e),
                    PortRef::element(&name, "velocity_b", e),
                )
                .unwrap();
                asm.connect(
                    PortRef::element(&name, "force_b", e),
                    PortRef::element("frame", "pointForce", 3 * i + e),
                )
                .unwrap();
            }
            asm.add_input(&format!("roadVel{i}"), 3, "m/s", "road point velocity", 0.0)
                .unwrap();
            asm.connect(
                PortRef::top(&format!("roadVel{i}")),
                PortRef::new(&name, "velocity_a"),
            )
            .unwrap();
            // The road's axes: ground axes (identity, row-major).
            asm.add_input(&format!("roadR{i}"), 9, "1", "road axes", 0.0)
                .unwrap();
            asm.connect(
                PortRef::top(&format!("roadR{i}")),
                PortRef::new(&name, "R_a"),
            )
            .unwrap();
        }
        let mut system = asm.build().unwrap();
        for i in 0..4 {
            let base = system.input_index(&format!("roadR{i}[1]")).unwrap();
            for d in [0, 4, 8] {
                system.set_input(base + d, 1.0);
            }
        }
        let options = spindle_solver::Options {
            rtol: 1e-9,
            atol: spindle_solver::Tolerance::Scalar(1e-12),
            ..Default::default()
        };
        let mut sim = Simulation::new(system, 0.0, options).unwrap();
        let out = sim.run(3.0, 1e-3, None, None).unwrap();
        let z = out.column("frame.cgPosition[3]").unwrap();
        let sigma = 2.0 * c / m;
        let wd = (4.0 * k / m - sigma * sigma).sqrt();
        // Closed form of the released oscillator, and nothing but heave.
        for (i, t) in out.time.iter().enumerate() {
            let expect = 0.01 * (-sigma * t).exp() * ((wd * t).cos() + sigma / wd * (wd * t).sin());
            assert!(
                (z[i] - expect).abs() < 1e-5 * 0.01,
                "t {t}: {} vs {expect}",
                z[i]
            );
        }
        assert!(out.max_abs("frame.w[1]", 0.0, 3.0) < 1e-12);
        assert!(out.max_abs("frame.w[2]", 0.0, 3.0) < 1e-12);
    }
}
