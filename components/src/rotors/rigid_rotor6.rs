//! `Rotors.RigidRotor6`: a rigid, axisymmetric rotor with all six degrees of freedom —
//! full nonlinear Newton–Euler dynamics, no small-angle assumption, unbounded spin.
//!
//! # Convention shared by the 3-D multibody blocks
//!
//! Every rigid body (rotor, frame) and every force element between bodies (bearings,
//! suspensions, tyres) follows one convention, so that they connect port to port:
//!
//! - All vectors are in **ground-frame components**, SI. The ground frame is inertial.
//! - A body with `n` attachment points outputs `pointPosition[3n]` and
//!   `pointVelocity[3n]` (point k at elements `3k..3k+3`, ground components), its
//!   orientation `R[9]` (the rotation matrix body → ground, **row-major**:
//!   `v_ground = R·v_body`) and its angular velocity `w[3]`.
//! - A body takes `pointForce[3n]`: the force that the rest of the model applies at each
//!   attachment point (ground components).
//! - A force element between two bodies takes the point motions of both ends (and the
//!   orientation of the carrying body, whose axes define its directions) and outputs the
//!   force on each end; the two forces are equal and opposite.
//!
//! A rotor spins "inside a moving frame" through its bearings: the bearing forces act
//! between the rotor's attachment points and the frame's attachment points, so the frame's
//! motion reaches the rotor only through them (and the rotor's gyroscopic reaction reaches
//! the frame the same way).
//!
//! # Geometry
//!
//! Body axes (the thesis' local frame L): origin at the geometric centre O on the spin
//! axis, `z` along the geometric spin axis, `x` towards the mass centre. The mass centre
//! sits at `(e, 0, 0)`: a static unbalance `m·e` that arises from the geometry (its
//! centrifugal force is not an added input, it follows from the dynamics). The principal
//! axes of inertia (`It, It, Ip`) may be tilted against the body axes by `misalignment`
//! about the body axis `(−sin ψ, cos ψ, 0)`, ψ = `misalignmentPhase` (ψ = 0: the polar
//! axis leans towards `+x`, in the plane of the eccentricity): a dynamic unbalance.
//! Attachment points lie on the spin axis at `(0, 0, pointZ[k])`; for the thesis' two
//! radial bearings A and B and the axial bearing at O that is `pointZ = {−d1, d2, 0}`.
//!
//! # Equations (ground components)
//!
//! ```text
//! ṙ = v                          m·v̇ = Σ F_k + m·g
//! L̇ = Σ s_k × F_k + M + τ·n      s_k = R·(p_k − c),   n = R·e_z
//! w = R·I⁻¹·Rᵀ·L                 q̇ = ½·(0, w) ⊗ q − λ·(|q|² − 1)·q
//! φ̇ = n·w
//! ```
//!
//! with `r, v` the c.g. position and velocity, `L` the angular momentum about the c.g.,
//! `I` the inertia tensor about the c.g. in body axes, `M` the `moment` input, `τ` the
//! axial drive `torque` input, `φ` the accumulated spin angle.
//!
//! # Attitude
//!
//! The attitude state is a unit quaternion `q = (q0, q1, q2, q3)` (body → ground), which
//! has no singular orientation. Normalisation strategy: every use of `q` (the rotation
//! matrix, `w`, all outputs) takes `q/|q|`, so the physics does not depend on the norm;
//! the constraint-stabilising term `−λ·(|q|² − 1)·q` (λ = [`NORM_RATE`]) makes any norm
//! error the integrator commits decay instead of drifting, so `|q|` stays at 1 and the
//! normalisation stays well conditioned. The angular momentum as state makes the
//! torque-free `L` constant for any linear multistep integrator.
//!
//! Steady spin turns `q` and `φ`, so it is no equilibrium of these equations; the block
//! declares that turning, `½·(n·w)·q ⊗ (0, e_z)` and `φ̇ = n·w`, as its spin drift
//! (`Block::spin_drift`). With it subtracted (an axisymmetric rotor: `e` = 0, no misalignment)
//! the equations are those in the frame turning with the spin, in which steady spin is
//! an equilibrium: `spindle campbell` linearises there.
//!
//! # Jacobian
//!
//! The block gives its exact partial derivatives (`Block::jacobian`): the rotation
//! matrix of the normalised quaternion ([`rotation_partials`]), the quaternion rate with
//! its stabilising term ([`quaternion_rate_partials`]), and through `w = R·I⁻¹·Rᵀ·L` the
//! gyroscopic coupling of attitude and momentum; the inputs enter linearly. A rotor
//! among many on one body is then not differenced block by block. The co-rotating
//! linearisation of `spindle campbell` differences the whole system instead, as the
//! spin drift has no analytic Jacobian.
//!
//! # Cardan angles (outputs only)
//!
//! `cardanAngles = [σ, β, ρ]` follow the thesis' x → y′ → z″ sequence:
//! `R = Rx(σ)·Ry(β)·Rz(ρ)` (active rotations; the thesis' `Λ_LG = Rᵀ`), so
//! `sin β = R13`, `σ = atan2(−R23, R33)`, `ρ = atan2(−R12, R11)`; each angle is reported
//! in (−π, π]. At β = ±90° (gimbal lock) only σ ± ρ is defined: the block then reports
//! `ρ = 0` and the whole combined angle in σ (σ + ρ at +90°, σ − ρ at −90°). The outputs
//! stay finite and the dynamics are unaffected (they never use the angles). The
//! unbounded spin angle is the separate output `spinAngle`.
//!
//! # Feedthrough
//!
//! Every output is a function of the states except `cgAcceleration`, which depends
//! directly on `pointForce`. The Assembly orders evaluation by output element, so a
//! rotor wired to force elements (the bearings, which read only its point positions and
//! velocities) forms no algebraic loop: the rotor is evaluated once for its motion
//! outputs and again for its acceleration once the forces are known.

use nalgebra::{Matrix3, Matrix4, Matrix4x3, Quaternion, Vector3};

use crate::block::{
    Block, BlockClass, BlockJacobian, BlockType, Feedthrough, Interface, PortSpec, StateSpec,
};
use crate::body::{quaternion_states, vec3, vector_states, with_loads, with_motion};
use crate::params::{Param, ParamError};

/// Library entry.
pub const TYPE: BlockType = BlockType::of::<RigidRotor6>();

/// Decay rate λ (1/s) of the quaternion's norm error. Any positive value keeps `|q|` at
/// 1; this one lets a norm error decay in 1/(2λ) = 50 ms, far slower than the spin and
/// whirl dynamics, so it neither adds a fast mode nor competes with the physics (which
/// never sees the norm, see the module docs).
pub const NORM_RATE: f64 = 10.0;

crate::params! {
    /// Parameters of [`RigidRotor6`]. Defaults: the Rasca (2017) Ntb-5 rotor.
    pub struct RigidRotor6Params {
        m: Real = 3.113, "kg", "rotor mass (default: Ntb-5 rotor, 3.113 kg)" => positive();
        It: Real = 0.01059, "kg.m2", "transverse moment of inertia about the c.g. (default: Ntb-5 from its \
             cylinders — disk, ring and 28 mm shaft ends — 0.01059 kg·m²)" => positive();
        Ip: Real = 0.02026, "kg.m2", "polar moment of inertia (default: Ntb-5, 400 kJ at 60,000 rpm); at \
             most 2·It (a rigid body's principal moments obey the triangle inequality)" => positive();
        e: Real = 0.0, "m", "eccentricity: distance of the mass centre from the geometric spin axis \
             (static unbalance m·e), along the body x axis" => non_negative();
        misalignment: Real = 0.0, "rad", "tilt of the principal axes against the body axes (dynamic \
             unbalance)" => range(-std::f64::consts::FRAC_PI_2, std::f64::consts::FRAC_PI_2);
        misalignmentPhase: Real = 0.0, "rad", "direction of the misalignment tilt axis: body axis \
             (−sin ψ, cos ψ, 0); 0 tilts the polar axis towards +x";
        pointZ: Vector = vec![-0.038, 0.038], "m", "axial positions of the attachment points on the spin \
             axis, from the geometric centre along body z (default: Ntb-5 bearings A and B at \
             ∓(l1 + l2/2))" => structural();
        g: Vector = vec![0.0, 0.0, 0.0], "m/s2", "gravitational acceleration, ground components (default \
             none: the thesis balances gravity by the bearing preload)";
        r0: Vector = vec![0.0, 0.0, 0.0], "m", "initial position of the geometric centre O";
        v0: Vector = vec![0.0, 0.0, 0.0], "m/s", "initial velocity of the geometric centre O";
        angles0: Vector = vec![0.0, 0.0, 0.0], "rad", "initial Cardan angles [σ, β, ρ] (x → y′ → z″)";
        w0: Vector = vec![0.0, 0.0, 0.0], "rad/s", "initial angular velocity besides the spin, ground \
             components";
        spin0: Real = 0.0, "rad/s", "initial spin speed about the spin axis (added to w0)";
    }
}

// State layout.
const X_R: usize = 0;
const X_Q: usize = 3;
const X_V: usize = 7;
const X_L: usize = 10;
const X_PHI: usize = 13;
const N_STATES: usize = 14;

/// Built rotor.
pub struct RigidRotor6 {
    interface: Interface,
    m: f64,
    /// Inverse inertia tensor about the c.g., body axes.
    inertia_inv: Matrix3<f64>,
    /// Mass centre in body axes, `(e, 0, 0)`.
    cg: Vector3<f64>,
    point_z: Vec<f64>,
    g: Vector3<f64>,
}

impl BlockClass for RigidRotor6 {
    const NAME: &'static str = "Rotors.RigidRotor6";
    const DESCRIPTION: &'static str =
        "Rigid axisymmetric rotor, 6 DOF, nonlinear Newton–Euler with a quaternion \
         attitude; eccentric mass centre and misaligned principal axes (static and \
         dynamic unbalance), axial drive torque, attachment points on the spin axis; \
         ground-frame ports";
    type Params = RigidRotor6Params;

    fn build(p: &RigidRotor6Params, interface: Interface) -> Result<Box<dyn Block>, ParamError> {
        Ok(Box::new(RigidRotor6::new(p, interface)?))
    }
}

/// A 3-vector parameter, or an error naming it.
pub(crate) fn vector3(p: &Param<Vec<f64>>) -> Result<Vector3<f64>, ParamError> {
    match p.as_slice() {
        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
        v => Err(p.error(format!("needs 3 elements, got {}", v.len()))),
    }
}

/// Rotation matrix body → ground of the Cardan angles `[σ, β, ρ]` (x → y′ → z″):
/// `Rx(σ)·Ry(β)·Rz(ρ)`, active rotations.
pub fn cardan_matrix(angles: [f64; 3]) -> Matrix3<f64> {
    cardan_quaternion(angles).to_rotation_matrix().into_inner()
}

/// The unit quaternion (body → ground) of the Cardan angles `[σ, β, ρ]`.
pub fn cardan_quaternion([s, b, r]: [f64; 3]) -> nalgebra::UnitQuaternion<f64> {
    use nalgebra::UnitQuaternion as Uq;
    Uq::from_axis_angle(&Vector3::x_axis(), s)
        * Uq::from_axis_angle(&Vector3::y_axis(), b)
        * Uq::from_axis_angle(&Vector3::z_axis(), r)
}

/// Below this |cos β| the Cardan angles are at gimbal lock (see the module docs).
const GIMBAL_LOCK: f64 = 1e-12;

/// Cardan angles `[σ, β, ρ]` of a rotation matrix body → ground (inverse of
/// [`cardan_matrix`]); finite everywhere, gimbal lock reported as in the module docs.
pub fn cardan_angles(r: &Matrix3<f64>) -> [f64; 3] {
    let beta = r[(0, 2)].clamp(-1.0, 1.0).asin();
    if r[(0, 0)].hypot(r[(0, 1)]) < GIMBAL_LOCK {
        return [r[(2, 1)].atan2(r[(1, 1)]), beta, 0.0];
    }
    let sigma = (-r[(1, 2)]).atan2(r[(2, 2)]);
    let rho = (-r[(0, 1)]).atan2(r[(0, 0)]);
    [sigma, beta, rho]
}

/// Rotation matrix of a quaternion of any non-zero norm (it is normalised first; a zero
/// quaternion, which the stabilised kinematics never reach, reads as the identity).
pub fn rotation(q: &[f64]) -> Matrix3<f64> {
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    match nalgebra::UnitQuaternion::try_new(q, f64::MIN_POSITIVE) {
        Some(u) => u.to_rotation_matrix().into_inner(),
        None => Matrix3::identity(),
    }
}

/// Rate of the attitude quaternion `q = (q0, q1, q2, q3)` (body → ground) at angular
/// velocity `w` (ground components), with the norm-stabilising term of the module docs:
/// `q̇ = ½·(0, w) ⊗ q − λ·(|q|² − 1)·q`.
pub fn quaternion_rate(q: &[f64], w: &Vector3<f64>) -> [f64; 4] {
    let q = Quaternion::new(q[0], q[1], q[2], q[3]);
    let q_dot =
        Quaternion::from_parts(0.0, *w) * q * 0.5 - q * (NORM_RATE * (q.norm_squared() - 1.0));
    [q_dot.w, q_dot.i, q_dot.j, q_dot.k]
}

/// Partial derivatives `∂R/∂q_i` (i = 0…3) of [`rotation`], which normalises `q` first.
///
/// With `s = |q|²` and the quadratic form `P(q) = (q0² − |q_v|²)·I + 2·q_v·q_vᵀ +
/// 2·q0·[q_v]×` (`[a]×` the cross-product matrix), `R = P/s` for any non-zero norm, so
/// `∂R/∂q_i = (∂P/∂q_i − 2·q_i·R)/s` with `∂P/∂q0 = 2·(q0·I + [q_v]×)` and
/// `∂P/∂q_a = 2·(−q_a·I + e_a·q_vᵀ + q_v·e_aᵀ + q0·[e_a]×)`. The normalisation makes
/// `Σ q_i·∂R/∂q_i = 0`: changing the norm alone turns nothing. Zero for the zero
/// quaternion, which [`rotation`] reads as the identity.
pub fn rotation_partials(q: &[f64]) -> [Matrix3<f64>; 4] {
    let s = q[..4].iter().map(|c| c * c).sum::<f64>();
    if s.sqrt() <= f64::MIN_POSITIVE {
        return [Matrix3::zeros(); 4];
    }
    let rot = rotation(q);
    let qv = Vector3::new(q[1], q[2], q[3]);
    let mut partials = [(Matrix3::identity() * q[0] + qv.cross_matrix()) * 2.0; 4];
    for (a, d) in partials.iter_mut().enumerate().skip(1) {
        let e = Vector3::ith(a - 1, 1.0);
        *d = (Matrix3::identity() * -q[a]
            + e * qv.transpose()
            + qv * e.transpose()
            + e.cross_matrix() * q[0])
            * 2.0;
    }
    for (i, d) in partials.iter_mut().enumerate() {
        *d = (*d - rot * (2.0 * q[i])) / s;
    }
    partials
}

/// Partial derivatives of [`quaternion_rate`]: `∂q̇/∂q` at fixed `w`, and `∂q̇/∂w`.
///
/// `(0, w) ⊗ q = (−w·q_v, q0·w + w × q_v)` is linear in `q`, with the matrix
/// `Ω(w) = [0, −wᵀ; w, [w]×]`, and linear in `w`, with `[−q_vᵀ; q0·I − [q_v]×]`; the
/// stabilising term adds `−λ·((|q|² − 1)·I + 2·q·qᵀ)` to `∂q̇/∂q`.
pub fn quaternion_rate_partials(q: &[f64], w: &Vector3<f64>) -> (Matrix4<f64>, Matrix4x3<f64>) {
    let qv = Vector3::new(q[1], q[2], q[3]);
    let mut omega = Matrix4::zeros();
    let mut by_w = Matrix4x3::zeros();
    let spin = w.cross_matrix();
    let carried = Matrix3::identity() * q[0] - qv.cross_matrix();
    for a in 0..3 {
        omega[(0, a + 1)] = -w[a];
        omega[(a + 1, 0)] = w[a];
        by_w[(0, a)] = -qv[a];
        for b in 0..3 {
            omega[(a + 1, b + 1)] = spin[(a, b)];
            by_w[(a + 1, b)] = carried[(a, b)];
        }
    }
    let q4 = nalgebra::Vector4::new(q[0], q[1], q[2], q[3]);
    let norm = Matrix4::identity() * (q4.norm_squared() - 1.0) + q4 * q4.transpose() * 2.0;
    (omega * 0.5 - norm * NORM_RATE, by_w * 0.5)
}

/// Rate of the Cardan angles `[σ, β, ρ]` of [`cardan_angles`] when the rotation matrix
/// `r` moves at `d` (one `∂R/∂q_i`), on the branch [`cardan_angles`] takes:
/// `∂atan2(y, x) = (x·∂y − y·∂x)/(x² + y²)`, `∂asin(z) = ∂z/√(1 − z²)`. At gimbal lock
/// β is at its extreme ±90° and has no derivative: its rate is reported as zero.
fn cardan_rates(r: &Matrix3<f64>, d: &Matrix3<f64>) -> [f64; 3] {
    let atan2_rate = |y: f64, x: f64, dy: f64, dx: f64| {
        let den = x * x + y * y;
        if den > 0.0 {
            (x * dy - y * dx) / den
        } else {
            0.0
        }
    };
    if r[(0, 0)].hypot(r[(0, 1)]) < GIMBAL_LOCK {
        let sigma = atan2_rate(r[(2, 1)], r[(1, 1)], d[(2, 1)], d[(1, 1)]);
        return [sigma, 0.0, 0.0];
    }
    let cos_beta = (1.0 - r[(0, 2)].clamp(-1.0, 1.0).powi(2)).sqrt();
    let beta = if cos_beta > 0.0 {
        d[(0, 2)] / cos_beta
    } else {
        0.0
    };
    let sigma = atan2_rate(-r[(1, 2)], r[(2, 2)], -d[(1, 2)], d[(2, 2)]);
    let rho = atan2_rate(-r[(0, 1)], r[(0, 0)], -d[(0, 1)], d[(0, 0)]);
    [sigma, beta, rho]
}

/// The kinematic quantities of one state vector.
struct Motion {
    r: Vector3<f64>,
    v: Vector3<f64>,
    rot: Matrix3<f64>,
    l: Vector3<f64>,
    w: Vector3<f64>,
}

/// How the kinematic quantities move with the attitude and momentum states.
struct MotionPartials {
    /// `∂R/∂q_i`.
    rot: [Matrix3<f64>; 4],
    /// `∂w/∂q_i`.
    w: [Vector3<f64>; 4],
    /// `∂w/∂L = R·I⁻¹·Rᵀ`, the inverse inertia tensor in ground axes.
    w_l: Matrix3<f64>,
}

/// Output offsets for `n` attachment points (the order of [`RigidRotor6::declare`]).
struct Layout {
    cg: usize,
    acc: usize,
    rot: usize,
    w: usize,
    spin: usize,
    spin_angle: usize,
    energy: usize,
    momentum: usize,
    cardan: usize,
}

impl Layout {
    fn of(n: usize) -> Self {
        let cg = 6 * n;
        Self {
            cg,
            acc: cg + 6,
            rot: cg + 9,
            w: cg + 18,
            spin: cg + 21,
            spin_angle: cg + 22,
            energy: cg + 23,
            momentum: cg + 24,
            cardan: cg + 27,
        }
    }
}

impl RigidRotor6 {
    /// Builds the rotor from validated parameters.
    pub fn new(p: &RigidRotor6Params, interface: Interface) -> Result<Self, ParamError> {
        if *p.Ip > 2.0 * *p.It {
            return Err(p.Ip.error(format!(
                "Ip = {} kg·m² exceeds 2·It = {} kg·m²: no rigid body has these principal \
                 moments",
                *p.Ip,
                2.0 * *p.It
            )));
        }
        if p.pointZ.is_empty() {
            return Err(p.pointZ.error("needs at least one attachment point"));
        }
        let (sp, cp) = p.misalignmentPhase.sin_cos();
        let tilt_axis = nalgebra::Unit::new_normalize(Vector3::new(-sp, cp, 0.0));
        let principal = nalgebra::Rotation3::from_axis_angle(&tilt_axis, *p.misalignment);
        let d_inv = Matrix3::from_diagonal(&Vector3::new(1.0 / *p.It, 1.0 / *p.It, 1.0 / *p.Ip));
        let inertia_inv = principal.matrix() * d_inv * principal.matrix().transpose();
        let mut rotor = Self {
            interface,
            m: *p.m,
            inertia_inv,
            cg: Vector3::new(*p.e, 0.0, 0.0),
            point_z: p.pointZ.to_vec(),
            g: vector3(&p.g)?,
        };
        let x0 = rotor.initial_state(p)?;
        rotor.interface = rotor.declare(rotor.interface.clone(), &x0);
        Ok(rotor)
    }

    /// Number of attachment points.
    pub fn point_count(&self) -> usize {
        self.point_z.len()
    }

    /// Inertia tensor about the c.g. in body axes.
    fn inertia(&self) -> Matrix3<f64> {
        self.inertia_inv
            .try_inverse()
            .unwrap_or_else(Matrix3::identity)
    }

    /// States from the initial motion of the geometric centre and the initial attitude.
    fn initial_state(&self, p: &RigidRotor6Params) -> Result<[f64; N_STATES], ParamError> {
        let a = vector3(&p.angles0)?;
        let q = cardan_quaternion([a.x, a.y, a.z]);
        let rot = q.to_rotation_matrix().into_inner();
        let w = vector3(&p.w0)? + *p.spin0 * rot.column(2);
        let lever = rot * self.cg;
        let r = vector3(&p.r0)? + lever;
        let v = vector3(&p.v0)? + w.cross(&lever);
        let l = rot * self.inertia() * rot.transpose() * w;
        let mut x = [0.0; N_STATES];
        x[X_R..X_R + 3].copy_from_slice(r.as_slice());
        x[X_Q..X_Q + 4].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        x[X_V..X_V + 3].copy_from_slice(v.as_slice());
        x[X_L..X_L + 3].copy_from_slice(l.as_slice());
        Ok(x)
    }

    /// Ports and states. Nominal magnitudes: positions 0.1 mm and velocities 1 cm/s are
    /// bearing deflections and their rates at whirl frequencies of tens of Hz to kHz (a
    /// bearing clearance or magnetic air gap is ~0.5 mm); quaternion components are of
    /// order one (a 1e-6 error is a 2 µrad attitude error); the angular momentum's
    /// transverse part, It·(tilt rate), is ~1e-2 N·m·s for mrad tilts whirling at tens of
    /// Hz, while its spin part (127 N·m·s for Ntb-5 at 60,000 rpm) is controlled by the
    /// relative tolerance; the spin angle by its own magnitude (1 rad).
    fn declare(&self, interface: Interface, x0: &[f64; N_STATES]) -> Interface {
        let n = self.point_count();
        let states = [
            vector_states("r", "m", "c.g. position", &x0[X_R..X_R + 3], 1e-4),
            quaternion_states(&x0[X_Q..X_Q + 4]),
            vector_states("v", "m/s", "c.g. velocity", &x0[X_V..X_V + 3], 1e-2),
            vector_states(
                "L",
                "N.m.s",
                "angular momentum about the c.g.,",
                &x0[X_L..X_L + 3],
                1e-2,
            ),
        ]
        .concat();
        let interface = with_loads(interface, n, "rotor").input(
            PortSpec::scalar("torque", "N.m", "axial drive torque about the spin axis")
                .with_default(0.0),
        );
        with_motion(interface, n)
            .output(PortSpec::scalar(
                "spinSpeed",
                "rad/s",
                "angular velocity about the spin axis",
            ))
            .output(PortSpec::scalar(
                "spinAngle",
                "rad",
                "accumulated spin angle (unbounded)",
            ))
            .output(PortSpec::scalar(
                "kineticEnergy",
                "J",
                "kinetic energy, translation and rotation",
            ))
            .output(vec3(
                "angularMomentum",
                "N.m.s",
                "angular momentum about the c.g.",
            ))
            .output(PortSpec::vector(
                "cardanAngles",
                3,
                "rad",
                "Cardan angles [σ, β, ρ], x → y′ → z″, each in (−π, π] (gimbal lock: see docs)",
            ))
            .with_states(states)
            .state(
                StateSpec::new(
                    "phi",
                    "rad",
                    "spin angle: integral of the spin speed",
                    x0[X_PHI],
                )
                .nominal(1.0),
            )
    }

    fn motion(&self, x: &[f64]) -> Motion {
        let rot = rotation(&x[X_Q..X_Q + 4]);
        let l = Vector3::from_column_slice(&x[X_L..X_L + 3]);
        Motion {
            r: Vector3::from_column_slice(&x[X_R..X_R + 3]),
            v: Vector3::from_column_slice(&x[X_V..X_V + 3]),
            w: rot * (self.inertia_inv * (rot.transpose() * l)),
            rot,
            l,
        }
    }

    /// Lever from the c.g. to attachment point `k`, body axes.
    fn arm(&self, k: usize) -> Vector3<f64> {
        Vector3::new(0.0, 0.0, self.point_z[k]) - self.cg
    }

    /// Lever from the c.g. to attachment point `k`, ground components.
    fn lever(&self, rot: &Matrix3<f64>, k: usize) -> Vector3<f64> {
        rot * self.arm(k)
    }

    fn point_force(u: &[f64], k: usize) -> Vector3<f64> {
        Vector3::from_column_slice(&u[3 * k..3 * k + 3])
    }

    fn acceleration(&self, u: &[f64]) -> Vector3<f64> {
        let total: Vector3<f64> = (0..self.point_count())
            .map(|k| Self::point_force(u, k))
            .sum();
        total / self.m + self.g
    }

    /// `∂R/∂q`, and through `w = R·I⁻¹·Rᵀ·L` by the product rule
    /// `∂w/∂q_i = ∂R/∂q_i·I⁻¹·Rᵀ·L + R·I⁻¹·(∂R/∂q_i)ᵀ·L` and `∂w/∂L = R·I⁻¹·Rᵀ`.
    fn motion_partials(&self, x: &[f64], s: &Motion) -> MotionPartials {
        let rot = rotation_partials(&x[X_Q..X_Q + 4]);
        let body_w = self.inertia_inv * (s.rot.transpose() * s.l);
        let w = rot.map(|d| d * body_w + s.rot * (self.inertia_inv * (d.transpose() * s.l)));
        MotionPartials {
            rot,
            w,
            w_l: s.rot * self.inertia_inv * s.rot.transpose(),
        }
    }

    /// Partial derivatives of the spin speed `Ω = w·n`, `n = R·e_z` (also `φ̇`):
    /// `∂Ω/∂q_i = ∂w/∂q_i·n + w·∂R/∂q_i·e_z` and `∂Ω/∂L = nᵀ·R·I⁻¹·Rᵀ`.
    fn spin_partials(s: &Motion, p: &MotionPartials) -> ([f64; 4], Vector3<f64>) {
        let axis = s.rot.column(2);
        let by_q = std::array::from_fn(|i| p.w[i].dot(&axis) + s.w.dot(&p.rot[i].column(2)));
        (by_q, p.w_l * axis)
    }

    /// Partial derivatives of the outputs. The point motions `r + R·a_k` and
    /// `v + w × R·a_k` (`a_k` the body-axis arm) give `∂/∂q_i = ∂R/∂q_i·a_k` and
    /// `∂w/∂q_i × R·a_k + w × ∂R/∂q_i·a_k`, `∂/∂L = −[R·a_k]×·R·I⁻¹·Rᵀ`; the kinetic
    /// energy `½·(m·|v|² + Lᵀ·R·I⁻¹·Rᵀ·L)` gives `m·v`, `w` and `½·L·∂w/∂q_i`.
    fn output_jacobian(&self, s: &Motion, p: &MotionPartials, jac: &mut dyn BlockJacobian) {
        let n = self.point_count();
        let o = Layout::of(n);
        for k in 0..n {
            let arm = self.arm(k);
            let lever = s.rot * arm;
            let by_l = -lever.cross_matrix() * p.w_l;
            for c in 0..3 {
                jac.dy_dx(3 * k + c, X_R + c, 1.0);
                jac.dy_dx(3 * (n + k) + c, X_V + c, 1.0);
                for l in 0..3 {
                    jac.dy_dx(3 * (n + k) + c, X_L + l, by_l[(c, l)]);
                }
            }
            for (i, (d_rot, d_w)) in p.rot.iter().zip(&p.w).enumerate() {
                let d_lever = d_rot * arm;
                let d_vel = d_w.cross(&lever) + s.w.cross(&d_lever);
                for c in 0..3 {
                    jac.dy_dx(3 * k + c, X_Q + i, d_lever[c]);
                    jac.dy_dx(3 * (n + k) + c, X_Q + i, d_vel[c]);
                }
            }
        }
        let (spin_q, spin_l) = Self::spin_partials(s, p);
        for c in 0..3 {
            jac.dy_dx(o.cg + c, X_R + c, 1.0);
            jac.dy_dx(o.cg + 3 + c, X_V + c, 1.0);
            for k in 0..n {
                jac.dy_du(o.acc + c, 3 * k + c, 1.0 / self.m);
            }
            jac.dy_dx(o.momentum + c, X_L + c, 1.0);
            jac.dy_dx(o.spin, X_L + c, spin_l[c]);
            jac.dy_dx(o.energy, X_V + c, self.m * s.v[c]);
            jac.dy_dx(o.energy, X_L + c, s.w[c]);
            for l in 0..3 {
                jac.dy_dx(o.w + c, X_L + l, p.w_l[(c, l)]);
            }
        }
        for (i, (d_rot, d_w)) in p.rot.iter().zip(&p.w).enumerate() {
            for e in 0..9 {
                jac.dy_dx(o.rot + e, X_Q + i, d_rot[(e / 3, e % 3)]);
            }
            for (a, rate) in cardan_rates(&s.rot, d_rot).into_iter().enumerate() {
                jac.dy_dx(o.cardan + a, X_Q + i, rate);
            }
            for c in 0..3 {
                jac.dy_dx(o.w + c, X_Q + i, d_w[c]);
            }
            jac.dy_dx(o.spin, X_Q + i, spin_q[i]);
            jac.dy_dx(o.energy, X_Q + i, 0.5 * d_w.dot(&s.l));
        }
        jac.dy_dx(o.spin_angle, X_PHI, 1.0);
    }

    /// Partial derivatives of the state derivatives. The moment
    /// `Σ R·a_k × F_k + M + τ·R·e_z` gives `[R·a_k]×` for each force, `I` and `n` for
    /// the moment and the torque, and `Σ ∂R/∂q_i·a_k × F_k + τ·∂R/∂q_i·e_z` for the
    /// attitude; the quaternion rate depends on `q` directly and through `w`:
    /// `∂q̇/∂q|_w + ∂q̇/∂w·∂w/∂q` and `∂q̇/∂w·∂w/∂L` — the gyroscopic coupling.
    fn derivative_jacobian(
        &self,
        x: &[f64],
        u: &[f64],
        s: &Motion,
        p: &MotionPartials,
        jac: &mut dyn BlockJacobian,
    ) {
        let n = self.point_count();
        let (u_moment, u_torque) = (3 * n, 3 * n + 3);
        let axis = s.rot.column(2);
        for c in 0..3 {
            jac.dx_dx(X_R + c, X_V + c, 1.0);
            jac.dx_du(X_L + c, u_moment + c, 1.0);
            jac.dx_du(X_L + c, u_torque, axis[c]);
        }
        let mut moment_q = [Vector3::zeros(); 4];
        for k in 0..n {
            let arm = self.arm(k);
            let force = Self::point_force(u, k);
            let lever = (s.rot * arm).cross_matrix();
            for r in 0..3 {
                jac.dx_du(X_V + r, 3 * k + r, 1.0 / self.m);
                for c in 0..3 {
                    jac.dx_du(X_L + r, 3 * k + c, lever[(r, c)]);
                }
            }
            for (m, d_rot) in moment_q.iter_mut().zip(&p.rot) {
                *m += (d_rot * arm).cross(&force);
            }
        }
        let torque = u[u_torque];
        let (rate_q, rate_w) = quaternion_rate_partials(&x[X_Q..X_Q + 4], &s.w);
        let rate_l = rate_w * p.w_l;
        let (spin_q, spin_l) = Self::spin_partials(s, p);
        for (i, d_rot) in p.rot.iter().enumerate() {
            let moment = moment_q[i] + torque * d_rot.column(2);
            let rate = rate_q.column(i) + rate_w * p.w[i];
            for c in 0..3 {
                jac.dx_dx(X_L + c, X_Q + i, moment[c]);
            }
            for r in 0..4 {
                jac.dx_dx(X_Q + r, X_Q + i, rate[r]);
            }
            jac.dx_dx(X_PHI, X_Q + i, spin_q[i]);
        }
        for c in 0..3 {
            for r in 0..4 {
                jac.dx_dx(X_Q + r, X_L + c, rate_l[(r, c)]);
            }
            jac.dx_dx(X_PHI, X_L + c, spin_l[c]);
        }
    }
}

impl Block for RigidRotor6 {
    fn interface(&self) -> &Interface {
        &self.interface
    }

    /// Only the c.g. acceleration depends directly on the point forces.
    fn feedthrough(&self) -> Feedthrough {
        let n = self.point_count();
        let acc = Layout::of(n).acc;
        Feedthrough::Pairs(
            (0..3)
                .flat_map(|i| (0..n).map(move |k| (acc + i, 3 * k + i)))
                .collect(),
        )
    }

    fn outputs_eval(&self, _t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
        let s = self.motion(x);
        let n = self.point_count();
        for k in 0..n {
            let lever = self.lever(&s.rot, k);
            y[3 * k..3 * k + 3].copy_from_slice((s.r + lever).as_slice());
            y[3 * (n + k)..3 * (n + k) + 3].copy_from_slice((s.v + s.w.cross(&lever)).as_slice());
        }
        let mut o = 6 * n;
        let mut put = |values: &[f64]| {
            y[o..o + values.len()].copy_from_slice(values);
            o += values.len();
        };
        put(s.r.as_slice());
        put(s.v.as_slice());
        put(self.acceleration(u).as_slice());
        // row by row (nalgebra stores columns)
        put(s.rot.transpose().as_slice());
        put(s.w.as_slice());
        put(&[s.w.dot(&s.rot.column(2))]);
        put(&[x[X_PHI]]);
        put(&[0.5 * (self.m * s.v.norm_squared() + s.w.dot(&s.l))]);
        put(s.l.as_slice());
        put(&cardan_angles(&s.rot));
    }

    fn derivatives(&self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let s = self.motion(x);
        let n = self.point_count();
        let axis = s.rot.column(2).into_owned();
        let moment = Vector3::from_column_slice(&u[3 * n..3 * n + 3]);
        let torque = u[3 * n + 3];
        let total_moment: Vector3<f64> = (0..n)
            .map(|k| self.lever(&s.rot, k).cross(&Self::point_force(u, k)))
            .sum::<Vector3<f64>>()
            + moment
            + torque * axis;
        dx[X_R..X_R + 3].copy_from_slice(s.v.as_slice());
        dx[X_Q..X_Q + 4].copy_from_slice(&quaternion_rate(&x[X_Q..X_Q + 4], &s.w));
        dx[X_V..X_V + 3].copy_from_slice(self.acceleration(u).as_slice());
        dx[X_L..X_L + 3].copy_from_slice(total_moment.as_slice());
        dx[X_PHI] = s.w.dot(&axis);
    }

    /// Exact partial derivatives, derived in [`rotation_partials`],
    /// [`quaternion_rate_partials`] and the helpers of the outputs and the state
    /// derivatives. The inputs (point forces, moment, torque) enter linearly.
    fn jacobian(&self, _t: f64, x: &[f64], u: &[f64], jac: &mut dyn BlockJacobian) -> bool {
        let s = self.motion(x);
        let p = self.motion_partials(x, &s);
        self.output_jacobian(&s, &p, jac);
        self.derivative_jacobian(x, u, &s, &p, jac);
        true
    }

    /// Turning about the body's own spin axis at the spin rate Ω = w·axis: the attitude
    /// at `½·Ω·q ⊗ k`, the spin angle at Ω. For an axisymmetric rotor (`e` = 0,
    /// `misalignment` = 0) this is a symmetry of the dynamics, so steady spin is an
    /// equilibrium of the co-rotating equations.
    fn spin_drift(&self, x: &[f64], drift: &mut [f64]) {
        let s = self.motion(x);
        let spin = s.w.dot(&s.rot.column(2));
        let q = Quaternion::new(x[X_Q], x[X_Q + 1], x[X_Q + 2], x[X_Q + 3]);
        let turn = q * Quaternion::new(0.0, 0.0, 0.0, 1.0) * (0.5 * spin);
        drift[X_Q..X_Q + 4].copy_from_slice(&[turn.w, turn.i, turn.j, turn.k]);
        drift[X_PHI] = spin;
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::FRAC_PI_2;

    use super::*;
    use crate::params::{ParamSet, ParamValue};
    use crate::rotors::test_support::{build, check_feedthrough, eval, real};

    fn vector<'a>(name: &'a str, v: &[f64]) -> (&'a str, ParamValue) {
        (name, ParamValue::Vector(v.to_vec()))
    }

    fn start(b: &dyn Block) -> Vec<f64> {
        b.states().iter().map(|s| s.start).collect()
    }

    #[test]
    fn cardan_matrix_is_the_thesis_sequence_and_round_trips() {
        let (s, b, r) = (0.3, -0.7, 2.9);
        let m = cardan_matrix([s, b, r]);
        // Λ_LG = Rz(ρ)·Ry(β)·Rx(σ) in the thesis' passive form is the transpose.
        let rx = Matrix3::new(1.0, 0.0, 0.0, 0.0, s.cos(), s.sin(), 0.0, -s.sin(), s.cos());
        let ry = Matrix3::new(b.cos(), 0.0, -b.sin(), 0.0, 1.0, 0.0, b.sin(), 0.0, b.cos());
        let rz = Matrix3::new(r.cos(), r.sin(), 0.0, -r.sin(), r.cos(), 0.0, 0.0, 0.0, 1.0);
        assert!((m.transpose() - rz * ry * rx).norm() < 1e-14);
        let a = cardan_angles(&m);
        assert!((a[0] - s).abs() < 1e-14 && (a[1] - b).abs() < 1e-14 && (a[2] - r).abs() < 1e-14);
    }

    #[test]
    fn gimbal_lock_reports_the_combined_angle_finitely() {
        for (beta, combined) in [(FRAC_PI_2, 0.3 + 0.5), (-FRAC_PI_2, 0.3 - 0.5)] {
            let a = cardan_angles(&cardan_matrix([0.3, beta, 0.5]));
            assert!(a.iter().all(|v| v.is_finite()));
            assert!((a[0] - combined).abs() < 1e-7, "{a:?}");
            assert!((a[1] - beta).abs() < 1e-7 && a[2] == 0.0, "{a:?}");
        }
        // The rotor itself passes through β = 90° without trouble.
        let b = build(&TYPE, &[vector("angles0", &[0.0, FRAC_PI_2, 0.0])]);
        let y = eval(b.as_ref(), 0.0, &start(b.as_ref()), &[0.0; 10]);
        assert!(y.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn eccentric_spin_gives_point_orbits_and_energy_of_the_geometry() {
        // Spinning about the geometric axis at Ω: the c.g. moves on a circle of radius e
        // about the axis, the energy is ½·(Ip + m·e²)·Ω² only if the spin is about the
        // c.g. — here the axis O is the initial centre, so T = ½·m·(eΩ)² + ½·Ip·Ω².
        let (e, om) = (1e-4, 1000.0);
        let b = build(&TYPE, &[real("e", e), real("spin0", om)]);
        let x = start(b.as_ref());
        let y = eval(b.as_ref(), 0.0, &x, &[0.0; 10]);
        let n = 2;
        let ke = y[6 * n + 6 + 3 + 9 + 3 + 2];
        let p = RigidRotor6Params::from_params(b.params()).unwrap();
        let expect = 0.5 * *p.m * (e * om).powi(2) + 0.5 * *p.Ip * om * om;
        assert!((ke - expect).abs() < 1e-12 * expect, "{ke} vs {expect}");
        // Points on the axis are at rest; the c.g. moves at e·Ω along y.
        for k in 0..3 * n {
            assert!(
                y[3 * n + k].abs() < 1e-12,
                "point velocity {k}: {}",
                y[3 * n + k]
            );
        }
        assert!((y[6 * n + 3 + 1] - e * om).abs() < 1e-12);
        // Unforced, the c.g. accelerates only through gravity (none): the centripetal
        // motion is the spin of the eccentric body, not a force.
        let mut dx = [0.0; N_STATES];
        b.derivatives(0.0, &x, &[0.0; 10], &mut dx);
        assert!(dx[X_V..X_V + 3].iter().all(|a| *a == 0.0));
        assert!((dx[X_PHI] - om).abs() < 1e-12 * om);
    }

    #[test]
    fn misalignment_makes_momentum_leave_the_spin_axis() {
        // Spinning about the geometric axis with principal axes tilted by χ about y:
        // L = I·Ω·e_z has a transverse part (Ip − It)·Ω·sin χ·cos χ along x.
        let (chi, om) = (0.01, 500.0);
        let b = build(&TYPE, &[real("misalignment", chi), real("spin0", om)]);
        let p = RigidRotor6Params::from_params(b.params()).unwrap();
        let x = start(b.as_ref());
        let lx = (*p.Ip - *p.It) * om * chi.sin() * chi.cos();
        assert!((x[X_L] - lx).abs() < 1e-12 * om, "{} vs {lx}", x[X_L]);
        assert!(
            (x[X_L + 2] - om * (*p.It * chi.sin().powi(2) + *p.Ip * chi.cos().powi(2))).abs()
                < 1e-12 * om
        );
    }

    #[test]
    fn forces_at_points_give_force_and_moment_about_the_cg() {
        let b = build(&TYPE, &[]);
        let x = start(b.as_ref());
        // +y force at the +z point (B, z = 0.038) and nothing at A: torque about −x.
        let mut u = [0.0; 10];
        u[4] = 2.0;
        u[9] = 0.5; // drive torque about +z
        let mut dx = [0.0; N_STATES];
        b.derivatives(0.0, &x, &u, &mut dx);
        assert!((dx[X_V + 1] - 2.0 / 3.113).abs() < 1e-12);
        assert!((dx[X_L] + 2.0 * 0.038).abs() < 1e-12);
        assert!((dx[X_L + 2] - 0.5).abs() < 1e-12);
        check_feedthrough(b.as_ref(), 0.0, &x, &u);
    }

    #[test]
    fn bad_parameters_are_refused_with_their_name() {
        let p = crate::rotors::test_support::params_with(&TYPE, &[real("Ip", 0.03)]);
        let err = (TYPE.build)(&p).err().unwrap();
        assert_eq!(err.parameter, Some("Ip"));
        let p = crate::rotors::test_support::params_with(&TYPE, &[vector("pointZ", &[])]);
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("pointZ"));
        let p = crate::rotors::test_support::params_with(&TYPE, &[vector("r0", &[0.0, 1.0])]);
        assert_eq!((TYPE.build)(&p).err().unwrap().parameter, Some("r0"));
    }

    #[test]
    fn steady_spin_about_a_tilted_axis_is_all_spin_drift() {
        // Torque-free spin about the body's own (tilted) axis: the attitude and spin
        // angle move only by the drift, every other state is at rest.
        let b = build(
            &TYPE,
            &[real("spin0", 3000.0), vector("angles0", &[0.2, -0.3, 0.1])],
        );
        let x = start(b.as_ref());
        let (mut dx, mut drift) = ([0.0; N_STATES], [0.0; N_STATES]);
        b.derivatives(0.0, &x, &[0.0; 10], &mut dx);
        b.spin_drift(&x, &mut drift);
        assert!((drift[X_PHI] - 3000.0).abs() < 1e-9, "{}", drift[X_PHI]);
        for (k, (d, s)) in dx.iter().zip(&drift).enumerate() {
            assert!((d - s).abs() < 1e-9, "state {k}: {dx:?} vs {drift:?}");
        }
        assert!(dx[X_Q..X_Q + 4].iter().any(|d| d.abs() > 100.0));
    }

    /// A state off the unit sphere (|q| = 1.004, which the physics must not see) and
    /// general loads: forces of tens of newtons at each point, a moment and a torque.
    fn general_point(b: &dyn Block) -> (Vec<f64>, Vec<f64>) {
        let mut x = start(b);
        for q in &mut x[X_Q..X_Q + 4] {
            *q *= 1.004;
        }
        x[X_PHI] = 0.8;
        let nu = b.inputs().iter().map(|p| p.size).sum::<usize>();
        let u = (0..nu)
            .map(|i| 30.0 * (0.7 * i as f64 + 0.3).sin())
            .collect();
        (x, u)
    }

    #[test]
    fn jacobian_matches_central_differences_at_general_states() {
        use crate::rotors::test_support::check_jacobian_h;
        let cases: [&[(&str, ParamValue)]; 4] = [
            // spinning, tilted, nutating, moving, with static and dynamic unbalance
            &[
                real("spin0", 3000.0),
                vector("angles0", &[0.3, -0.5, 1.2]),
                vector("w0", &[0.4, -0.7, 0.2]),
                vector("r0", &[0.1, 0.2, -0.3]),
                vector("v0", &[0.5, -0.2, 0.1]),
                real("e", 2e-4),
                real("misalignment", 0.02),
                real("misalignmentPhase", 0.7),
                vector("pointZ", &[-0.04, 0.05, 0.0]),
            ],
            // full speed the other way round (60,000 rpm), carried by a turning frame
            &[
                real("spin0", -6283.2),
                vector("angles0", &[0.01, 0.02, -2.0]),
                vector("w0", &[0.3, 0.1, 0.0]),
            ],
            // at rest, tilted, moving: no gyroscopic terms, only the levers
            &[
                vector("angles0", &[-1.0, 0.4, 2.5]),
                vector("v0", &[-3.0, 1.0, 0.2]),
                real("e", 1e-3),
            ],
            // near the Cardan angles' gimbal lock (β = 80°)
            &[
                real("spin0", 500.0),
                vector("angles0", &[0.5, 1.4, -0.3]),
                vector("w0", &[-0.2, 0.5, 0.1]),
            ],
        ];
        for params in cases {
            let b = build(&TYPE, params);
            let (x, u) = general_point(b.as_ref());
            // Steps of 1e-6·max(|value|, 1): every function here is smooth on that scale,
            // and the kinetic energy (4e5 J at full speed) keeps its round-off below 1e-7
            // of its row.
            check_jacobian_h(b.as_ref(), 0.0, &x, &u, 1e-6, 1.0);
        }
    }

    #[test]
    fn jacobian_stays_finite_at_gimbal_lock() {
        use crate::rotors::test_support::{sizes, DenseJac};
        let b = build(
            &TYPE,
            &[
                real("spin0", 100.0),
                vector("angles0", &[0.3, FRAC_PI_2, 0.5]),
            ],
        );
        let (x, u) = general_point(b.as_ref());
        let (ny, nx, nu) = sizes(b.as_ref());
        let mut jac = DenseJac::new(ny, nx, nu);
        assert!(b.jacobian(0.0, &x, &u, &mut jac));
        assert!(jac.m.iter().all(|v| v.is_finite()));
    }

    /// The rotor with its analytic Jacobian hidden: the integrator differences it.
    struct Differenced(Box<dyn Block>);

    impl Block for Differenced {
        fn interface(&self) -> &Interface {
            self.0.interface()
        }
        fn feedthrough(&self) -> Feedthrough {
            self.0.feedthrough()
        }
        fn outputs_eval(&self, t: f64, x: &[f64], u: &[f64], y: &mut [f64]) {
            self.0.outputs_eval(t, x, u, y)
        }
        fn derivatives(&self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
            self.0.derivatives(t, x, u, dx)
        }
    }

    /// `rotor` at 1000 rad/s in two radial bearings and an axial one in a free
    /// `Vehicle.Frame` that tumbles at 0.6 rad/s: the rotor's gyroscopic moment and the
    /// frame's turning reach each other only through the bearings. The rotor starts
    /// 20 µm off centre, so it also whirls.
    fn rotor_in_tumbling_frame(rotor: Box<dyn Block>) -> crate::System {
        use crate::assembly::{Assembly, PortRef};
        use std::collections::BTreeMap;
        let mut asm = Assembly::new();
        let frame = BTreeMap::from([
            (
                "points".to_string(),
                ParamValue::Matrix(vec![
                    vec![0.0, 0.0, -0.038],
                    vec![0.0, 0.0, 0.038],
                    vec![0.0, 0.0, 0.0],
                ]),
            ),
            ("angles0".into(), ParamValue::Vector(vec![0.1, -0.2, 0.3])),
            ("w0".into(), ParamValue::Vector(vec![0.5, -0.3, 0.2])),
        ]);
        asm.add_from_library("frame", "Vehicle.Frame", frame)
            .unwrap();
        asm.add_block("rotor", rotor).unwrap();
        let bearings = [
            ("bearingA", "Bearings.RadialSpringDamper"),
            ("bearingB", "Bearings.RadialSpringDamper"),
            ("bearingO", "Bearings.AxialSpringDamper"),
        ];
        for (k, (name, class)) in bearings.into_iter().enumerate() {
            asm.add_from_library(name, class, BTreeMap::new()).unwrap();
            let wire = |asm: &mut Assembly, a: PortRef, b: PortRef| asm.connect(a, b).unwrap();
            for e in 0..3 {
                let el = |inst: &str, port: &str, i: usize| PortRef::element(inst, port, i);
                for (body, end) in [("frame", "a"), ("rotor", "b")] {
                    let p = 3 * k + e;
                    wire(
                        &mut asm,
                        el(body, "pointPosition", p),
                        el(name, &format!("position_{end}"), e),
                    );
                    wire(
                        &mut asm,
                        el(body, "pointVelocity", p),
                        el(name, &format!("velocity_{end}"), e),
                    );
                    wire(
                        &mut asm,
                        el(name, &format!("force_{end}"), e),
                        el(body, "pointForce", p),
                    );
                }
            }
            wire(
                &mut asm,
                PortRef::new("frame", "R"),
                PortRef::new(name, "R_a"),
            );
        }
        asm.build().unwrap()
    }

    fn tumbling_rotor(analytic: bool) -> Box<dyn Block> {
        let spin = 1000.0;
        let frame_angles = [0.1, -0.2, 0.3];
        let b = build(
            &TYPE,
            &[
                real("spin0", spin),
                real("e", 1e-5),
                vector("angles0", &frame_angles),
                vector("w0", &[0.5, -0.3, 0.2]),
                vector("r0", &[2e-5, -1e-5, 0.0]),
                vector("pointZ", &[-0.038, 0.038, 0.0]),
            ],
        );
        if analytic {
            b
        } else {
            Box::new(Differenced(b))
        }
    }

    /// A dense `∂f/∂y` from a built system.
    struct DenseSink {
        n: usize,
        a: Vec<f64>,
    }

    impl spindle_solver::JacobianSink for DenseSink {
        fn add(&mut self, row: usize, col: usize, value: f64) {
            self.a[row * self.n + col] += value;
        }
    }

    #[test]
    fn system_jacobian_through_the_bearings_matches_central_differences() {
        use spindle_solver::DaeSystem;
        let mut system = rotor_in_tumbling_frame(tumbling_rotor(true));
        let n = system.size();
        let mut y = system.initial_values_at(0.0);
        let mut exact = DenseSink {
            n,
            a: vec![0.0; n * n],
        };
        assert!(system.jacobian(0.0, &y, &mut exact));
        let (mut fp, mut fm) = (vec![0.0; n], vec![0.0; n]);
        let mut fd = vec![0.0; n * n];
        for j in 0..n {
            let (save, h) = (y[j], 1e-6 * y[j].abs().max(1.0));
            y[j] = save + h;
            system.rhs(0.0, &y, &mut fp);
            y[j] = save - h;
            system.rhs(0.0, &y, &mut fm);
            y[j] = save;
            for i in 0..n {
                fd[i * n + j] = (fp[i] - fm[i]) / (2.0 * h);
            }
        }
        // The frame differences its own states forward (to ~1e-8 of a row): 1e-6.
        let names = system.unknown_names();
        for i in 0..n {
            let row = &fd[i * n..(i + 1) * n];
            let scale = row.iter().fold(1e-12, |m: f64, v| m.max(v.abs()));
            for j in 0..n {
                let (a, f) = (exact.a[i * n + j], row[j]);
                assert!(
                    (a - f).abs() <= 1e-6 * scale,
                    "∂{}/∂{}: chain rule {a}, differences {f}",
                    names[i],
                    names[j]
                );
            }
        }
    }

    #[test]
    fn simulation_is_the_same_with_and_without_the_analytic_jacobian() {
        use crate::simulation::{solver_options, Simulation};
        use spindle_solver::DaeSystem;
        let rtol = 1e-8;
        let mut runs = Vec::new();
        for analytic in [true, false] {
            let mut system = rotor_in_tumbling_frame(tumbling_rotor(analytic));
            let (n, y) = (system.size(), system.initial_values_at(0.0));
            let mut probe = DenseSink {
                n,
                a: vec![0.0; n * n],
            };
            // With every block's own Jacobian the system's comes by the chain rule;
            // without the rotor's, the integrator differences the whole system.
            assert_eq!(system.jacobian(0.0, &y, &mut probe), analytic);
            let options = solver_options(&system, rtol);
            let mut sim = Simulation::new(system, 0.0, options).unwrap();
            runs.push(sim.run(0.02, 5e-4, None, None).unwrap());
        }
        let (exact, differenced) = (&runs[0], &runs[1]);
        assert_eq!(exact.names, differenced.names);
        for (k, name) in exact.names.iter().enumerate() {
            let (a, b) = (&exact.columns[k], &differenced.columns[k]);
            let scale = a.iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            let diff = a
                .iter()
                .zip(b)
                .fold(0.0, |m: f64, (p, q)| m.max((p - q).abs()));
            // Columns at round-off zero (the free frame's constraint moment) excepted,
            // both runs agree to well within the integration tolerance.
            if scale > 1e-9 {
                assert!(diff <= rtol * scale, "{name}: differs by {diff} of {scale}");
            }
        }
        // Both Jacobians are far more accurate than Newton's tolerance needs, so the
        // integrator takes the same steps; only the differences cost evaluations.
        let (a, b) = (&exact.stats, &differenced.stats);
        assert!(a.steps.abs_diff(b.steps) * 50 <= b.steps, "{a:?} vs {b:?}");
        assert!(a.rhs_evaluations < b.rhs_evaluations, "{a:?} vs {b:?}");
    }

    #[test]
    fn quaternion_norm_error_decays() {
        let b = build(&TYPE, &[real("spin0", 100.0)]);
        let mut x = start(b.as_ref());
        for q in &mut x[X_Q..X_Q + 4] {
            *q *= 1.01;
        }
        let mut dx = [0.0; N_STATES];
        b.derivatives(0.0, &x, &[0.0; 10], &mut dx);
        let d_norm2: f64 = (0..4).map(|k| 2.0 * x[X_Q + k] * dx[X_Q + k]).sum();
        let norm2: f64 = x[X_Q..X_Q + 4].iter().map(|q| q * q).sum();
        // d|q|²/dt = −2λ·(|q|² − 1)·|q|² (the spin part is norm-preserving).
        assert!((d_norm2 + 2.0 * NORM_RATE * (norm2 - 1.0) * norm2).abs() < 1e-9);
    }
}
