//! `Rotors.RigidRotor6` with `Bearings.RadialSpringDamper` / `AxialSpringDamper` against
//! closed forms: rigid-body invariants, gyroscopic precession, the Rasca (2017)
//! validation checks in a fixed frame, and the whirl frequencies of `Rotors.RigidRotor4`.

use std::collections::BTreeMap;
use std::f64::consts::PI;

use nalgebra::{DMatrix, Matrix3, UnitQuaternion, Vector3};
use spindle_components::block::Interface;
use spindle_components::{
    library, Assembly, Block, Feedthrough, ParamValue, Params, PortRef, PortSpec, Signal,
    Simulation, TestBench, TimeSeries,
};
use spindle_solver::{Options, Tolerance};

/// Ntb-5 mass and polar inertia as published (Rasca 2017, table of rotor designs).
const M: f64 = 3.113;
const IP: f64 = 0.02026;
const RPM: f64 = PI / 30.0;

/// Mass, polar and transverse inertia (about the c.g.) of the Ntb-5 rotor from its
/// coaxial cylinders (density 2500 kg/m³): disk l2 × D2, ring l4 × (D2 … D2 + 2·s1)
/// centred on it, two shaft ends l1 × D1 beside the disk. l1 is not printed (it comes
/// from a bearing catalogue); 28 mm makes the shaft ends the ≈0.07 kg the published
/// mass needs.
fn ntb5_geometry() -> (f64, f64, f64) {
    let (rho, l2, d1, d2, l4, s1, l1) = (2500.0, 0.02, 0.02512, 0.1383, 0.04433, 0.03743, 0.028);
    let cylinder = |d: f64, l: f64, di: f64| {
        let m = rho * PI / 4.0 * (d * d - di * di) * l;
        let sq = d * d + di * di;
        (m, m * sq / 8.0, m * (3.0 * sq / 4.0 + l * l) / 12.0)
    };
    let (md, ipd, itd) = cylinder(d2, l2, 0.0);
    let (mr, ipr, itr) = cylinder(d2 + 2.0 * s1, l4, d2);
    let (ms, ips, its) = cylinder(d1, l1, 0.0);
    let arm = l2 / 2.0 + l1 / 2.0;
    (
        md + mr + 2.0 * ms,
        ipd + ipr + 2.0 * ips,
        itd + itr + 2.0 * (its + ms * arm * arm),
    )
}

/// The transverse inertia used throughout: from the geometry, which must reproduce the
/// published mass and polar inertia.
fn ntb5_it() -> f64 {
    let (m, ip, it) = ntb5_geometry();
    assert!((m / M - 1.0).abs() < 2e-3, "geometry mass {m}");
    assert!((ip / IP - 1.0).abs() < 2e-3, "geometry Ip {ip}");
    it
}

fn real(v: f64) -> ParamValue {
    ParamValue::Real(v)
}
fn vector(v: &[f64]) -> ParamValue {
    ParamValue::Vector(v.to_vec())
}

fn rotor_params(extra: &[(&str, ParamValue)]) -> Vec<(String, ParamValue)> {
    let mut p = vec![
        ("m".to_string(), real(M)),
        ("Ip".to_string(), real(IP)),
        ("It".to_string(), real(ntb5_it())),
    ];
    p.extend(extra.iter().map(|(k, v)| (k.to_string(), v.clone())));
    p
}

fn bench(extra: &[(&str, ParamValue)]) -> TestBench {
    let p = rotor_params(extra);
    let p: Vec<(&str, ParamValue)> = p.iter().map(|(k, v)| (k.as_str(), v.clone())).collect();
    TestBench::library("Rotors.RigidRotor6", &p).expect("rotor builds")
}

fn instantiate(name: &str, ty: &str, params: &[(String, ParamValue)]) -> Box<dyn Block> {
    let given: BTreeMap<String, ParamValue> = params.iter().cloned().collect();
    library::instantiate(name, library::find(ty).expect("registered"), &given).expect("builds")
}

/// Row-major 3×3 from nine consecutive columns `prefix[1..9]` of a result at sample `i`.
fn matrix_at(out: &TimeSeries, prefix: &str, i: usize) -> Matrix3<f64> {
    let e: Vec<f64> = (1..=9)
        .map(|k| out.column(&format!("{prefix}[{k}]")).expect("column")[i])
        .collect();
    Matrix3::from_row_slice(&e)
}

fn vector_at(out: &TimeSeries, prefix: &str, i: usize) -> Vector3<f64> {
    Vector3::from_fn(|k, _| out.column(&format!("{prefix}[{}]", k + 1)).expect("column")[i])
}

/// Inertia tensor about the c.g. in body axes, principal axes tilted by χ about body y.
fn body_inertia(it: f64, ip: f64, chi: f64) -> Matrix3<f64> {
    let p = nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), chi);
    p.matrix() * Matrix3::from_diagonal(&Vector3::new(it, it, ip)) * p.matrix().transpose()
}

#[test]
fn ntb5_default_inertia_is_the_geometry() {
    let ty = library::find("Rotors.RigidRotor6").unwrap();
    let it = (ty.params)()
        .into_iter()
        .find(|p| p.name == "It")
        .and_then(|p| p.default)
        .unwrap();
    let ParamValue::Real(it) = it else { panic!() };
    assert!((it / ntb5_it() - 1.0).abs() < 1e-3);
}

#[test]
fn torque_free_rotor_conserves_energy_and_momentum_over_1000_revolutions() {
    // 60,000 rpm with a wobble (transverse angular velocity 10 % of the spin, so the
    // axis nutates by ~3°), an eccentric mass centre and misaligned principal axes, so
    // that the body-axis inertia tensor is full and the c.g. is off the spin axis.
    let om = 60_000.0 * RPM;
    let (e, chi) = (1e-4, 0.005);
    let mut b = bench(&[
        ("spin0", real(om)),
        ("w0", vector(&[0.1 * om, 0.0, 0.0])),
        ("v0", vector(&[0.3, -0.2, 0.1])),
        ("e", real(e)),
        ("misalignment", real(chi)),
    ]);
    b.input("pointForce", Signal::constant(0.0))
        .tolerance(1e-10, 1e-12)
        .interval(1.0 / 1000.0);
    let revolutions = 1000.0;
    let out = b.run(revolutions * 2.0 * PI / om).expect("runs");
    let inertia = body_inertia(ntb5_it(), IP, chi);
    let momentum = |i: usize| {
        let r = matrix_at(&out, "R", i);
        r * inertia * r.transpose() * vector_at(&out, "w", i)
    };
    let energy = out.column("kineticEnergy").unwrap();
    let (e0, l0) = (energy[0], momentum(0));
    let v0 = vector_at(&out, "cgVelocity", 0);
    assert!(l0.x.abs() > 0.05 * l0.norm(), "the wobble is in the test");
    let (mut de, mut dl) = (0.0f64, 0.0f64);
    for (i, energy) in energy.iter().enumerate() {
        de = de.max((energy - e0).abs() / e0);
        dl = dl.max((momentum(i) - l0).norm() / l0.norm());
        let v = vector_at(&out, "cgVelocity", i);
        assert!((v - v0).norm() < 1e-9, "free c.g. at {}", out.time[i]);
    }
    assert!(de < 1e-6, "kinetic energy drift {de}");
    assert!(dl < 1e-6, "angular momentum drift {dl}");
    // The axis really nutates: its direction changes by the cone angle It·w⊥/L.
    let tilt = |i: usize| matrix_at(&out, "R", i)[(2, 2)].acos();
    let swing = (0..out.time.len()).map(tilt).fold(0.0, f64::max);
    assert!(swing > 0.02, "nutation {swing}");
    println!(
        "1000 revolutions at 60,000 rpm: {} steps, energy drift {de:.2e}, momentum drift {dl:.2e}",
        out.stats.steps
    );
}

#[test]
fn constant_transverse_moment_precesses_at_m_over_ip_omega() {
    // Spin Ω about z, a constant moment M about x: the spin axis turns towards x about
    // the y axis at Ω_p = M/(Ip·Ω).
    let om = 6000.0;
    let precession = 0.1;
    let moment = precession * IP * om;
    let mut b = bench(&[("spin0", real(om))]);
    b.input("pointForce", Signal::constant(0.0))
        .input("moment[1]", Signal::constant(moment))
        .tolerance(1e-9, 1e-12)
        .interval(1e-3);
    let t_end = 0.2;
    let out = b.run(t_end).expect("runs");
    // Least-squares slope of the axis angle in the x–z plane (averages the nutation).
    let samples: Vec<(f64, f64)> = (0..out.time.len())
        .map(|i| {
            let r = matrix_at(&out, "R", i);
            (out.time[i], r[(0, 2)].atan2(r[(2, 2)]))
        })
        .collect();
    let n = samples.len() as f64;
    let (st, sa) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, y)| (a + t, b + y));
    let (mt, ma) = (st / n, sa / n);
    let num: f64 = samples.iter().map(|(t, y)| (t - mt) * (y - ma)).sum();
    let den: f64 = samples.iter().map(|(t, _)| (t - mt).powi(2)).sum();
    let rate = num / den;
    println!("precession {rate} rad/s, M/(Ip·Ω) = {precession} rad/s");
    assert!(
        (rate / precession - 1.0).abs() < 0.01,
        "precession {rate} rad/s vs M/(Ip·Ω) = {precession}"
    );
    // It stays in the x–z plane: no motion about x.
    let off_plane = (0..out.time.len())
        .map(|i| matrix_at(&out, "R", i)[(1, 2)].abs())
        .fold(0.0, f64::max);
    assert!(
        off_plane < 0.01 * precession * t_end,
        "off-plane {off_plane}"
    );
}

/// A carrying body with prescribed motion: it turns about the ground z axis at a
/// constant `yaw_rate` (zero: the fixed frame of the thesis' validation runs), its
/// attachment points given in its own axes.
struct PrescribedFrame {
    interface: Interface,
    points: Vec<Vector3<f64>>,
    yaw_rate: f64,
}

impl PrescribedFrame {
    fn new(points: &[[f64; 3]], yaw_rate: f64) -> Self {
        let n = points.len();
        let port = |name: &str, size: usize, unit: &str| PortSpec::vector(name, size, unit, name);
        Self {
            interface: Interface::new("Test.PrescribedFrame", &Params::default())
                .output(port("pointPosition", 3 * n, "m"))
                .output(port("pointVelocity", 3 * n, "m/s"))
                .output(port("R", 9, "1"))
                .output(port("w", 3, "rad/s")),
            points: points.iter().map(|p| Vector3::from(*p)).collect(),
            yaw_rate,
        }
    }
}

impl Block for PrescribedFrame {
    fn interface(&self) -> &Interface {
        &self.interface
    }
    fn feedthrough(&self) -> Feedthrough {
        Feedthrough::None
    }
    fn outputs_eval(&self, t: f64, _x: &[f64], _u: &[f64], y: &mut [f64]) {
        let n = self.points.len();
        let w = Vector3::new(0.0, 0.0, self.yaw_rate);
        let rot = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), self.yaw_rate * t);
        for (k, p) in self.points.iter().enumerate() {
            let at = rot * p;
            y[3 * k..3 * k + 3].copy_from_slice(at.as_slice());
            y[3 * (n + k)..3 * (n + k) + 3].copy_from_slice(w.cross(&at).as_slice());
        }
        for i in 0..9 {
            y[6 * n + i] = rot[(i / 3, i % 3)];
        }
        y[6 * n + 9..6 * n + 12].copy_from_slice(w.as_slice());
    }
}

/// Connects `count` elements `from[a..]` → `to[b..]`.
fn wire(asm: &mut Assembly, from: (&str, &str, usize), to: (&str, &str, usize), count: usize) {
    for k in 0..count {
        asm.connect(
            PortRef::element(from.0, from.1, from.2 + k),
            PortRef::element(to.0, to.1, to.2 + k),
        )
        .unwrap_or_else(|e| panic!("{e}"));
    }
}

/// Bearing A at −d, B at +d on the spin axis, the axial bearing at the centre.
const D: f64 = 0.038;

/// The thesis' validation set-up: the rotor in a fixed frame on radial bearings A and B
/// (stiffness/damping `radial`) and an axial bearing at O (`axial`).
fn fixed_frame_rig(rotor: &[(&str, ParamValue)], radial: [f64; 4], axial: [f64; 2]) -> Simulation {
    let frame = PrescribedFrame::new(&[[0.0, 0.0, -D], [0.0, 0.0, D], [0.0; 3]], 0.0);
    rig(rotor, radial, axial, frame, [0.0; 3])
}

/// The rotor in a carrying `frame` on radial bearings A and B and an axial bearing at
/// O, the bearing axes turned by `orientation` in the frame's axes.
fn rig(
    rotor: &[(&str, ParamValue)],
    radial: [f64; 4],
    axial: [f64; 2],
    frame: PrescribedFrame,
    orientation: [f64; 3],
) -> Simulation {
    let asm = rig_assembly(rotor, radial, axial, frame, orientation);
    let options = Options {
        rtol: 1e-9,
        atol: Tolerance::Scalar(1e-10),
        ..Options::default()
    };
    Simulation::new(asm.build().expect("rig assembles"), 0.0, options).expect("starts")
}

/// The assembly of [`rig`].
fn rig_assembly(
    rotor: &[(&str, ParamValue)],
    radial: [f64; 4],
    axial: [f64; 2],
    frame: PrescribedFrame,
    orientation: [f64; 3],
) -> Assembly {
    let mut asm = Assembly::new();
    let mut p = rotor.to_vec();
    p.push(("pointZ", vector(&[-D, D, 0.0])));
    asm.add_block(
        "rotor",
        instantiate("rotor", "Rotors.RigidRotor6", &rotor_params(&p)),
    )
    .unwrap();
    asm.add_block("frame", Box::new(frame)).unwrap();
    let names = ["kx", "ky", "rx", "ry"];
    let turned = ("orientation".to_string(), vector(&orientation));
    let radial_p: Vec<(String, ParamValue)> = names
        .iter()
        .zip(radial)
        .map(|(n, v)| (n.to_string(), real(v)))
        .chain([turned.clone()])
        .collect();
    let axial_p = vec![
        ("kz".to_string(), real(axial[0])),
        ("rz".to_string(), real(axial[1])),
        turned,
    ];
    let bearings = [
        ("bearingA", "Bearings.RadialSpringDamper", &radial_p),
        ("bearingB", "Bearings.RadialSpringDamper", &radial_p),
        ("bearingO", "Bearings.AxialSpringDamper", &axial_p),
    ];
    for (k, (name, ty, params)) in bearings.into_iter().enumerate() {
        asm.add_block(name, instantiate(name, ty, params)).unwrap();
        wire(
            &mut asm,
            ("frame", "pointPosition", 3 * k),
            (name, "position_a", 0),
            3,
        );
        wire(
            &mut asm,
            ("frame", "pointVelocity", 3 * k),
            (name, "velocity_a", 0),
            3,
        );
        asm.connect(PortRef::new("frame", "R"), PortRef::new(name, "R_a"))
            .unwrap();
        wire(
            &mut asm,
            ("rotor", "pointPosition", 3 * k),
            (name, "position_b", 0),
            3,
        );
        wire(
            &mut asm,
            ("rotor", "pointVelocity", 3 * k),
            (name, "velocity_b", 0),
            3,
        );
        wire(
            &mut asm,
            (name, "force_b", 0),
            ("rotor", "pointForce", 3 * k),
            3,
        );
    }
    asm
}

#[test]
fn rotor_on_bearings_is_not_an_algebraic_loop() {
    // The rotor's c.g. acceleration depends on the bearing forces, the forces on the
    // rotor's point positions and velocities, which depend on states only: no output
    // element feeds back, so nothing is torn and the unknowns are the 14 rotor states.
    let frame = PrescribedFrame::new(&[[0.0, 0.0, -D], [0.0, 0.0, D], [0.0; 3]], 0.0);
    let asm = rig_assembly(
        &[("r0", vector(&[1e-3, 0.0, 0.0]))],
        [1e6, 1e6, 200.0, 200.0],
        [1e6, 200.0],
        frame,
        [0.0; 3],
    );
    let sys = asm.build().expect("rig assembles");
    assert!(
        sys.algebraic_loops().is_empty(),
        "{:?}",
        sys.algebraic_loops()
    );
    assert_eq!(sys.tear_count(), 0);
    assert_eq!(sys.state_count(), 14);
    // The c.g. acceleration output is the bearing force over the mass at any instant.
    let mut sim = Simulation::new(
        sys,
        0.0,
        Options {
            rtol: 1e-10,
            atol: Tolerance::Scalar(1e-13),
            ..Options::default()
        },
    )
    .expect("starts");
    let out = sim.run(0.02, 1e-4, None, None).expect("runs at atol 1e-13");
    for i in 0..out.time.len() {
        let force = ["bearingA", "bearingB", "bearingO"]
            .iter()
            .map(|b| vector_at(&out, &format!("{b}.force_b"), i))
            .sum::<Vector3<f64>>();
        let acc = vector_at(&out, "rotor.cgAcceleration", i);
        assert!(
            (acc - force / M).norm() <= 1e-12 * force.norm().max(1.0),
            "{acc} vs {force}"
        );
    }
}

/// Damped frequency and decay rate of a ringing signal, from its zero crossings: their
/// spacing is half the damped period, and the slope at successive crossings decays as
/// e^(−σt).
fn ringing(time: &[f64], x: &[f64], v: &[f64]) -> (f64, f64) {
    let mut crossings = Vec::new();
    for i in 1..x.len() {
        if x[i - 1] != 0.0 && x[i - 1].signum() != x[i].signum() {
            let s = x[i - 1] / (x[i - 1] - x[i]);
            let t = time[i - 1] + s * (time[i] - time[i - 1]);
            let slope = (v[i - 1] + s * (v[i] - v[i - 1])).abs();
            crossings.push((t, slope.ln()));
        }
    }
    assert!(crossings.len() > 10, "{} crossings", crossings.len());
    let (first, last) = (crossings[0], crossings[crossings.len() - 1]);
    let half_period = (last.0 - first.0) / (crossings.len() - 1) as f64;
    let sigma = -(last.1 - first.1) / (last.0 - first.0);
    (PI / half_period, sigma)
}

/// Runs the rig and returns (damped frequency, decay rate) of c.g. coordinate `axis`.
fn ring(sim: &mut Simulation, axis: usize, t_end: f64, dt: f64) -> (f64, f64) {
    let out = sim.run(t_end, dt, None, None).expect("runs");
    let x = out
        .column(&format!("rotor.cgPosition[{}]", axis + 1))
        .unwrap();
    let v = out
        .column(&format!("rotor.cgVelocity[{}]", axis + 1))
        .unwrap();
    ringing(&out.time, x, v)
}

fn assert_second_order(measured: (f64, f64), k: f64, c: f64, what: &str) {
    let sigma = c / (2.0 * M);
    let wd = (k / M - sigma * sigma).sqrt();
    println!(
        "{what}: ω_d {} vs {wd} rad/s, σ {} vs {sigma} 1/s",
        measured.0, measured.1
    );
    assert!(
        (measured.0 / wd - 1.0).abs() < 0.01,
        "{what}: frequency {} vs {wd}",
        measured.0
    );
    assert!(
        (measured.1 / sigma - 1.0).abs() < 0.01,
        "{what}: decay {} vs {sigma}",
        measured.1
    );
}

#[test]
fn displaced_rotor_rings_with_twice_the_radial_and_once_the_axial_bearing() {
    let (kx, ky, rx, ry) = (1e5, 2e5, 20.0, 30.0);
    let (kz, rz) = (3e5, 40.0);
    // x at rest, y spinning (the translation of a symmetric rotor does not feel the spin).
    let cases: [(usize, f64, f64, f64, &str); 3] = [
        (0, 0.0, 2.0 * kx, 2.0 * rx, "x"),
        (1, 3000.0, 2.0 * ky, 2.0 * ry, "y"),
        (2, 0.0, kz, rz, "z"),
    ];
    for (axis, spin, k, c, what) in cases {
        let mut r0 = [0.0; 3];
        r0[axis] = 1e-3;
        let mut sim = fixed_frame_rig(
            &[("r0", vector(&r0)), ("spin0", real(spin))],
            [kx, ky, rx, ry],
            [kz, rz],
        );
        let period = 2.0 * PI / (k / M).sqrt();
        let measured = ring(&mut sim, axis, 12.0 * period, period / 400.0);
        assert_second_order(measured, k, c, what);
    }
}

#[test]
fn tilted_rotor_moves_only_its_two_tilt_angles() {
    let (k, r) = (1e5, 20.0);
    for spin in [0.0, 3000.0] {
        let mut sim = fixed_frame_rig(
            &[
                ("angles0", vector(&[0.01, 0.0, 0.0])),
                ("spin0", real(spin)),
            ],
            [k, k, r, r],
            [k, r],
        );
        let t_end = 0.5;
        let out = sim.run(t_end, 1e-4, None, None).expect("runs");
        for a in 1..=3 {
            let x = out.max_abs(&format!("rotor.cgPosition[{a}]"), 0.0, t_end);
            assert!(x < 1e-12, "spin {spin}: c.g. moved {x} m along axis {a}");
        }
        let sigma = out.max_abs("rotor.cardanAngles[1]", 0.0, t_end);
        let beta = out.max_abs("rotor.cardanAngles[2]", 0.0, t_end);
        assert!(
            (sigma - 0.01).abs() < 1e-6,
            "σ swings at its initial 0.01 rad: {sigma}"
        );
        if spin == 0.0 {
            assert!(beta < 1e-12, "no gyroscopic coupling at rest: β {beta}");
            // At rest the tilt rings at √(2·K·d²/It).
            let theta = out.column("rotor.cardanAngles[1]").unwrap();
            let rate = out.column("rotor.w[1]").unwrap();
            let (wd, decay) = ringing(&out.time, theta, rate);
            let it = ntb5_it();
            let sigma = r * D * D / it;
            let expect = (2.0 * k * D * D / it - sigma * sigma).sqrt();
            assert!((wd / expect - 1.0).abs() < 0.01, "tilt {wd} vs {expect}");
            assert!(
                (decay / sigma - 1.0).abs() < 0.01,
                "tilt decay {decay} vs {sigma}"
            );
        } else {
            assert!(beta > 1e-3, "spinning: the tilt couples into β ({beta})");
        }
    }
}

/// State matrix of `f` at `z0` by central differences with steps `h`.
fn jacobian(f: &dyn Fn(&[f64]) -> Vec<f64>, z0: &[f64], h: &[f64]) -> DMatrix<f64> {
    let n = z0.len();
    let mut a = DMatrix::zeros(n, n);
    for j in 0..n {
        let (mut zp, mut zm) = (z0.to_vec(), z0.to_vec());
        zp[j] += h[j];
        zm[j] -= h[j];
        let (fp, fm) = (f(&zp), f(&zm));
        for i in 0..n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h[j]);
        }
    }
    a
}

/// Positive imaginary parts (rad/s) of the eigenvalues above `floor`, ascending.
fn frequencies(a: DMatrix<f64>, floor: f64) -> Vec<f64> {
    let mut w: Vec<f64> = a
        .complex_eigenvalues()
        .iter()
        .map(|l| l.im)
        .filter(|im| *im > floor)
        .collect();
    w.sort_by(f64::total_cmp);
    w
}

/// Whirl frequencies of the 6-DOF rotor on radial bearings of stiffness `k` at ±D and an
/// axial bearing `kz`, linearised about steady spin Ω. The reduced state is
/// `[r, n_x, n_y, v, w]` (c.g. position, spin-axis direction, c.g. velocity, angular
/// velocity), whose equations do not depend on the spin angle of an axisymmetric rotor
/// on isotropic bearings; the block's full state is rebuilt from it with zero spin
/// angle and its rates read through the block's own outputs.
fn rotor6_whirl(om: f64, k: f64, kz: f64) -> Vec<f64> {
    let it = ntb5_it();
    let rotor = instantiate(
        "rotor",
        "Rotors.RigidRotor6",
        &rotor_params(&[("pointZ", vector(&[-D, D, 0.0]))]),
    );
    let radial = instantiate(
        "b",
        "Bearings.RadialSpringDamper",
        &[
            ("kx".into(), real(k)),
            ("ky".into(), real(k)),
            ("rx".into(), real(0.0)),
            ("ry".into(), real(0.0)),
        ],
    );
    let axial = instantiate(
        "o",
        "Bearings.AxialSpringDamper",
        &[("kz".into(), real(kz)), ("rz".into(), real(0.0))],
    );
    let ny: usize = rotor.outputs().iter().map(|p| p.size).sum();
    let nx = rotor.states().len();
    let outputs = |x: &[f64]| {
        let mut y = vec![0.0; ny];
        rotor.outputs_eval(0.0, x, &[0.0; 13], &mut y);
        y
    };
    // Output offsets of the 3-point rotor.
    let (pos, vel, r_row, w_out) = (0, 9, 18 + 9, 18 + 18);
    let full_state = |z: &[f64]| {
        let n = Vector3::new(z[3], z[4], (1.0 - z[3] * z[3] - z[4] * z[4]).sqrt());
        let q = UnitQuaternion::rotation_between(&Vector3::z(), &n).unwrap();
        let rot = q.to_rotation_matrix().into_inner();
        let w = Vector3::new(z[8], z[9], z[10]);
        let l = rot * Matrix3::from_diagonal(&Vector3::new(it, it, IP)) * rot.transpose() * w;
        let mut x = vec![0.0; nx];
        x[0..3].copy_from_slice(&z[0..3]);
        x[3..7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
        x[7..10].copy_from_slice(&z[5..8]);
        x[10..13].copy_from_slice(l.as_slice());
        x
    };
    let rates = |z: &[f64]| {
        let x = full_state(z);
        let y = outputs(&x);
        let carrier = |k: usize| {
            let mut u = vec![0.0; 21];
            u[2] = [-D, D, 0.0][k];
            for i in 0..3 {
                u[6 + 4 * i] = 1.0;
            }
            u[15..18].copy_from_slice(&y[pos + 3 * k..pos + 3 * k + 3]);
            u[18..21].copy_from_slice(&y[vel + 3 * k..vel + 3 * k + 3]);
            u
        };
        let mut u = vec![0.0; 13];
        for (k, bearing) in [&radial, &radial, &axial].into_iter().enumerate() {
            let mut f = vec![0.0; 10];
            bearing.outputs_eval(0.0, &[], &carrier(k), &mut f);
            u[3 * k..3 * k + 3].copy_from_slice(&f[3..6]);
        }
        let mut dx = vec![0.0; nx];
        rotor.derivatives(0.0, &x, &u, &mut dx);
        // Rates of the axis direction and of w along the block's own state derivative.
        let eps = 1e-7;
        let shifted = |s: f64| {
            let xs: Vec<f64> = x.iter().zip(&dx).map(|(a, d)| a + s * eps * d).collect();
            outputs(&xs)
        };
        let (yp, ym) = (shifted(1.0), shifted(-1.0));
        let rate = |i: usize| (yp[i] - ym[i]) / (2.0 * eps);
        let mut zd = vec![0.0; 11];
        zd[0..3].copy_from_slice(&dx[0..3]);
        zd[3] = rate(r_row + 2);
        zd[4] = rate(r_row + 5);
        zd[5..8].copy_from_slice(&dx[7..10]);
        for i in 0..3 {
            zd[8 + i] = rate(w_out + i);
        }
        zd
    };
    let mut z0 = vec![0.0; 11];
    z0[10] = om;
    let h = [
        1e-7, 1e-7, 1e-7, 1e-7, 1e-7, 1e-5, 1e-5, 1e-5, 1e-4, 1e-4, 1e-4,
    ];
    frequencies(jacobian(&rates, &z0, &h), 1.0)
}

/// Whirl frequencies of `Rotors.RigidRotor4` with the same rotor on the same bearings.
fn rotor4_whirl(om: f64, k: f64) -> Vec<f64> {
    let rotor = instantiate(
        "rotor",
        "Rotors.RigidRotor4",
        &[
            ("m".into(), real(M)),
            ("It".into(), real(ntb5_it())),
            ("Ip".into(), real(IP)),
            ("LmA".into(), real(D)),
            ("LmB".into(), real(D)),
        ],
    );
    let ny: usize = rotor.outputs().iter().map(|p| p.size).sum();
    let rates = |x: &[f64]| {
        let mut y = vec![0.0; ny];
        rotor.outputs_eval(0.0, x, &[0.0; 5], &mut y);
        let u: Vec<f64> = std::iter::once(om)
            .chain(y[0..4].iter().map(|p| -k * p))
            .collect();
        let mut dx = vec![0.0; x.len()];
        rotor.derivatives(0.0, x, &u, &mut dx);
        dx
    };
    let h = [1e-7, 1e-7, 1e-7, 1e-7, 1e-5, 1e-5, 1e-4, 1e-4, 1e-3];
    frequencies(jacobian(&rates, &[0.0; 9], &h), 1.0)
}

#[test]
fn linearised_whirl_frequencies_equal_those_of_rigid_rotor4() {
    let (k, kz) = (1e6, 3e5);
    let axial = (kz / M).sqrt();
    for rpm in [0.0, 10_000.0, 30_000.0, 60_000.0] {
        let om = rpm * RPM;
        let mut six = rotor6_whirl(om, k, kz);
        let four = rotor4_whirl(om, k);
        let axial_mode = six
            .iter()
            .position(|w| (w / axial - 1.0).abs() < 1e-6)
            .unwrap_or_else(|| panic!("{rpm} rpm: no axial mode {axial} in {six:?}"));
        six.remove(axial_mode);
        assert_eq!(six.len(), four.len(), "{rpm} rpm: {six:?} vs {four:?}");
        for (a, b) in six.iter().zip(&four) {
            assert!((a / b - 1.0).abs() < 1e-3, "{rpm} rpm: {six:?} vs {four:?}");
        }
        // The closed form of the translation: √(2k/m), twice (x and y).
        let translation = (2.0 * k / M).sqrt();
        let hits = six
            .iter()
            .filter(|w| (*w / translation - 1.0).abs() < 1e-6)
            .count();
        assert_eq!(hits, 2, "{rpm} rpm: {six:?}");
    }
}

#[test]
fn rotor_in_a_turning_frame_receives_the_gyroscopic_moment() {
    // Spin axis horizontal along the frame's x (the rotor at β = 90°, the Cardan
    // singularity, which the quaternion attitude does not have), the frame turning about
    // the vertical z at Ω_f: in steady state the bearings turn the angular momentum with
    // the frame, M = Ω_f·ẑ × L, of magnitude Ip·Ω·Ω_f about the horizontal normal to
    // the spin axis.
    let (om, yaw_rate) = (
        std::env::var("OM")
            .map(|v| v.parse().unwrap())
            .unwrap_or(1000.0),
        std::env::var("YR")
            .map(|v| v.parse().unwrap())
            .unwrap_or(0.5),
    );
    let frame = PrescribedFrame::new(&[[-D, 0.0, 0.0], [D, 0.0, 0.0], [0.0; 3]], yaw_rate);
    let mut sim = rig(
        &[
            ("angles0", vector(&[0.0, PI / 2.0, 0.0])),
            ("spin0", real(om)),
            ("w0", vector(&[0.0, 0.0, yaw_rate])),
        ],
        [1e6, 1e6, 200.0, 200.0],
        [1e6, 200.0],
        frame,
        [0.0, PI / 2.0, 0.0],
    );
    let t_end = 0.6;
    let out = sim.run(t_end, 1e-4, None, None).expect("runs");
    let column = |name: &str, i: usize| out.column(name).unwrap()[i];
    let window: Vec<usize> = (0..out.time.len())
        .filter(|&i| out.time[i] >= 0.3)
        .collect();
    let mut along = 0.0;
    for &i in &window {
        let cg = vector_at(&out, "rotor.cgPosition", i);
        let moment: Vector3<f64> = ["bearingA", "bearingB", "bearingO"]
            .iter()
            .enumerate()
            .map(|(k, b)| {
                let p = Vector3::from_fn(|e, _| {
                    column(&format!("rotor.pointPosition[{}]", 3 * k + e + 1), i)
                });
                let f = vector_at(&out, &format!("{b}.force_b"), i);
                (p - cg).cross(&f)
            })
            .sum();
        let n = matrix_at(&out, "rotor.R", i).column(2).into_owned();
        along += moment.dot(&Vector3::z().cross(&n).normalize());
    }
    along /= window.len() as f64;
    let expect = IP * om * yaw_rate;
    println!("gyroscopic moment {along} N·m vs Ip·Ω·Ω_f = {expect} N·m");
    assert!((along / expect - 1.0).abs() < 0.02, "{along} vs {expect}");
    // The Cardan outputs stay finite through the whole run at β = 90°.
    for a in 1..=3 {
        let c = out.column(&format!("rotor.cardanAngles[{a}]")).unwrap();
        assert!(c.iter().all(|v| v.is_finite()));
    }
}
