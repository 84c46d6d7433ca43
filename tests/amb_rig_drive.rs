//! The rig on its own drive (`models/amb_rig_runup.mo`): the brushless DC motor, the
//! spin inertia and the PI speed controller run the levitated rotor up from rest
//! through both rigid-body critical speeds. Checked: the loop stays stable through
//! 7,127 and 12,056 rpm, and the run-up time equals the quadrature
//! ∫ Ip dΩ / (T_motor(Ω) − T_drag(Ω)) of the motor's steady torque-speed line at full
//! duty. (The whole run-up to 50,000 rpm is the example `amb_rig_runup_bench`.)
//!
//! The drop (`models/amb_rig_drop.mo`): after the amplifiers are cut the rotor falls
//! into the catcher bearings. Checked: it never leaves the clearance circle by more than
//! the contact law's penetration at the loads seen, the inner races spin up to rolling,
//! and the energy the rotor and races lose equals the friction and contact-damping work
//! (plus drag) within 1 %; once both journals stay in contact the rotor whirls backward
//! in the conical mode at a steady rate, and the contact loads are the steady-whirl
//! demand of each rigid-body mode at the whirl rates the orbit shows (centripetal,
//! gyroscopic and the bias-flux pull), within the friction and the non-circular orbit's
//! radial acceleration. The per-bearing loads are printed beside the point-mass estimate
//! and the thesis' m·c·ω²/2 per bearing.

use std::f64::consts::PI;
use std::path::Path;

use spindle::model::{load_file, Override};
use spindle_components::{library, solver_options, ParamValue, Simulation, TimeSeries};

const RPM: f64 = std::f64::consts::PI / 30.0;

fn default_of(class: &str, name: &str) -> f64 {
    let ty = library::find(class).expect("registered");
    let spec = (ty.params)()
        .into_iter()
        .find(|s| s.name == name)
        .expect("declared");
    match spec.default {
        Some(ParamValue::Real(v)) => v,
        other => panic!("{class}.{name}: {other:?}"),
    }
}

fn run(model: &str, overrides: &[(&str, &str)], stop: f64) -> TimeSeries {
    run_with(model, overrides, stop, None, 1e-3)
}

fn run_with(
    model: &str,
    overrides: &[(&str, &str)],
    stop: f64,
    rtol: Option<f64>,
    interval: f64,
) -> TimeSeries {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("models")
        .join(model);
    let ov: Vec<Override> = overrides
        .iter()
        .map(|(n, e)| Override {
            name: n.to_string(),
            expr: e.to_string(),
        })
        .collect();
    let m = load_file(&path, &ov).unwrap_or_else(|d| panic!("{d}"));
    let options = solver_options(&m.system, rtol.unwrap_or(m.experiment.tolerance));
    let mut sim = Simulation::new(m.system, 0.0, options).expect("starts");
    sim.record_event_samples(false);
    sim.run(stop, interval, None, None).expect("runs")
}

/// The first time a column reaches `level` (linear between samples).
fn first_crossing(out: &TimeSeries, name: &str, level: f64) -> Option<f64> {
    let c = out.column(name)?;
    (1..c.len()).find(|&k| c[k] >= level).map(|k| {
        let (t0, t1) = (out.time[k - 1], out.time[k]);
        t0 + (t1 - t0) * (level - c[k - 1]) / (c[k] - c[k - 1])
    })
}

/// Run-up time from rest to `w1` at full duty on the steady torque-speed line of the
/// motor, against windage: Simpson's rule on Ip / (T_motor − T_drag).
fn quadrature_runup_time(ip: f64, v_bus: f64, windage: f64, w1: f64) -> f64 {
    let m = "Electrical.BldcMotor";
    let (ke, r) = (default_of(m, "Ke"), default_of(m, "R"));
    let f = |w: f64| ip / (ke * (v_bus - ke * w) / (2.0 * r) - windage * w * w);
    let n = 2000;
    let h = w1 / n as f64;
    let mut s = f(0.0) + f(w1);
    for k in 1..n {
        s += f(k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn runup_through_both_critical_speeds_with_the_motor_torque() {
    // A stiff bus (vBus = 240 V: five times the stall torque of the default drive)
    // shortens the run-up through the critical speeds to under three seconds; the physics
    // checked is the same at any bus voltage.
    let v_bus = 240.0;
    let rpm_end = 14_000.0;
    let stop = 2.8;
    let out = run(
        "amb_rig_runup.mo",
        &[
            ("vBus", "240*V"),
            ("rpmTarget", "50000"),
            ("rampTime", "1*s"),
        ],
        stop,
    );
    let ip = 64.8 * 0.453_592_37 * 0.0254 * 0.0254;
    let windage = default_of("Rotors.SpinInertia", "cQuadratic");
    // full duty all the way: the command runs ahead of the torque-limited rotor
    let duty = out.column("duty").unwrap();
    let t_end = first_crossing(&out, "speed", rpm_end * RPM).expect("reaches 14,000 rpm");
    let k_end = out.time.partition_point(|t| *t < t_end);
    assert!(
        duty[5..k_end].iter().all(|d| *d == 1.0),
        "duty left its limit"
    );
    let predicted = quadrature_runup_time(ip, v_bus, windage, rpm_end * RPM);
    assert!(
        (t_end - predicted).abs() < 0.02 * predicted,
        "run-up to {rpm_end} rpm: {t_end} s vs ∫ Ip dΩ/(T − T_drag) = {predicted} s"
    );
    // through both critical speeds with the loop stable: the orbit stays at the
    // unbalance-response scale (micrometres), far inside the 229 µm catcher clearance
    for crit in [7_127.0, 12_056.0] {
        assert!(first_crossing(&out, "speed", crit * RPM).is_some_and(|t| t < t_end));
    }
    let peak = (1..=4)
        .map(|k| out.max_abs(&format!("sensorPosition[{k}]"), 0.0, stop))
        .fold(0.0, f64::max);
    assert!(peak < 20e-6, "largest sensor displacement {peak} m");
    let late = (1..=4)
        .map(|k| out.max_abs(&format!("sensorPosition[{k}]"), t_end, stop))
        .fold(0.0, f64::max);
    assert!(
        late < peak,
        "the orbit grows after the criticals: {late} vs {peak}"
    );
}

fn col<'a>(out: &'a TimeSeries, name: &str) -> &'a [f64] {
    out.column(name)
        .unwrap_or_else(|| panic!("no column {name}"))
}

/// Trapezoidal integral of `f(sample index)` over the samples from `k0`.
fn integral(out: &TimeSeries, k0: usize, f: impl Fn(usize) -> f64) -> f64 {
    (k0 + 1..out.time.len())
        .map(|k| 0.5 * (f(k) + f(k - 1)) * (out.time[k] - out.time[k - 1]))
        .sum()
}

#[test]
fn drop_into_the_catcher_bearings() {
    const INCH: f64 = 0.0254;
    const LB: f64 = 0.453_592_37;
    const LBF: f64 = 4.448_221_615_260_5;
    let rpm = 15_000.0;
    let stop = 0.1;
    // no unbalance: its forcing would be work done from outside the energy balance
    let out = run_with(
        "amb_rig_drop.mo",
        &[("eResidual", "0")],
        stop,
        Some(1e-8),
        1e-5,
    );
    let c = 0.009 * INCH;
    let k_contact = 1e8;
    let (m, it, ip) = (19.6 * LB, 189.9 * LB * INCH * INCH, 64.8 * LB * INCH * INCH);
    let ks = [6900.0, 6160.0, 6900.0, 6160.0].map(|v| v * LBF / INCH);
    let ki = [9.3, 8.8, 9.3, 8.8].map(|v| v * LBF);
    let cat = ["catcher[1]", "catcher[2]"];

    // inside the clearance circle up to the contact penetration, which is what the
    // contact law gives at the loads seen
    let f_peak: Vec<f64> = cat
        .iter()
        .map(|b| out.max_abs(&format!("{b}.fContact"), 0.0, stop))
        .collect();
    for (j, orbit) in ["orbitA", "orbitB"].iter().enumerate() {
        let (y, z) = (
            col(&out, &format!("{orbit}[1]")),
            col(&out, &format!("{orbit}[2]")),
        );
        let pen = col(&out, &format!("penetration[{}]", j + 1));
        for k in 0..y.len() {
            let r = y[k].hypot(z[k]);
            assert!(
                r - c <= pen[k] + 1e-12,
                "{orbit} outside the clearance at t = {}",
                out.time[k]
            );
        }
        let pen_max = out.max_abs(&format!("penetration[{}]", j + 1), 0.0, stop);
        assert!(
            pen_max > 0.0,
            "{orbit}: the rotor never reached the catcher"
        );
        // k·δ ≤ Fn + the damper's share; the damper cannot hold more than a few
        // per cent of the peak load at these speeds
        assert!(
            k_contact * pen_max < 1.1 * f_peak[j],
            "{orbit}: δ = {pen_max}"
        );
        assert!(pen_max < 0.2 * c, "{orbit}: δ = {pen_max} against c = {c}");
    }

    // the races spin up to (nearly) rolling with the journal: Ω·Rj/(Rj + c)
    let rj = 12.5e-3;
    let w_spin = out.last("speed");
    for b in cat {
        let wr = out.last(&format!("{b}.raceSpeed"));
        let rolling = w_spin * rj / (rj + c);
        assert!(
            (wr - rolling).abs() < 0.05 * rolling,
            "{b}: race {wr} vs rolling {rolling}"
        );
    }

    // energy: from 2 ms after the fault (coil currents gone) to the end
    let k0 = out.time.partition_point(|t| *t < 0.012);
    let bp = |k: usize| col(&out, &format!("rotor.bearingPosition[{}]", k + 1));
    let bv = |k: usize| col(&out, &format!("rotor.bearingVelocity[{}]", k + 1));
    let (vy, vz, wy, wz) = (
        col(&out, "rotor.vy"),
        col(&out, "rotor.vz"),
        col(&out, "rotor.omegaY"),
        col(&out, "rotor.omegaZ"),
    );
    let spin = col(&out, "spin.w");
    let races = [col(&out, "catcher[1].wRace"), col(&out, "catcher[2].wRace")];
    let pens = [col(&out, "penetration[1]"), col(&out, "penetration[2]")];
    let j_race = 1e-5;
    let energy = |k: usize| {
        let kinetic = 0.5 * m * (vy[k].powi(2) + vz[k].powi(2))
            + 0.5 * it * (wy[k].powi(2) + wz[k].powi(2))
            + 0.5 * ip * spin[k].powi(2)
            + races
                .iter()
                .map(|w| 0.5 * j_race * w[k].powi(2))
                .sum::<f64>();
        let magnetic: f64 = (0..4).map(|a| -0.5 * ks[a] * bp(a)[k].powi(2)).sum();
        let elastic: f64 = pens.iter().map(|p| 0.5 * k_contact * p[k].powi(2)).sum();
        kinetic + magnetic + elastic
    };
    let last = out.time.len() - 1;
    let lost = energy(k0) - energy(last);
    let pf = [col(&out, "frictionPower[1]"), col(&out, "frictionPower[2]")];
    let pd = [col(&out, "dampingPower[1]"), col(&out, "dampingPower[2]")];
    let friction = integral(&out, k0, |k| pf[0][k] + pf[1][k]);
    let damping = integral(&out, k0, |k| pd[0][k] + pd[1][k]);
    let drag = integral(&out, k0, |k| {
        spin[k] * col(&out, "spin.tauDrag")[k]
            + races.iter().map(|w| 1e-6 * w[k] * w[k]).sum::<f64>()
    });
    let amps: Vec<&[f64]> = (1..=4)
        .map(|a| col(&out, &format!("coilCurrent[{a}]")))
        .collect();
    let control = integral(&out, k0, |k| {
        (0..4).map(|a| ki[a] * amps[a][k] * bv(a)[k]).sum()
    });
    let dissipated = friction + damping + drag - control;
    assert!(lost > 0.0);
    assert!(
        (lost - dissipated).abs() < 0.01 * lost,
        "energy lost {lost} J vs friction {friction} + damping {damping} + drag {drag} − control {control} J"
    );

    println!("  energy lost {lost:.3} J; friction {friction:.3} J, damping {damping:.3} J, drag {drag:.3} J");
    let thesis = m * c * (rpm * RPM).powi(2) / 2.0;
    assert!(
        (thesis / LBF - 563.0).abs() < 1.0,
        "thesis estimate {}",
        thesis / LBF
    );
    whirl_in_the_clearance(&out, stop, thesis);
}

/// 2-vectors in the bearing plane, (y, z).
type V2 = (f64, f64);

fn dot(a: V2, b: V2) -> f64 {
    a.0 * b.0 + a.1 * b.1
}

fn unit(a: V2) -> V2 {
    let r = a.0.hypot(a.1);
    (a.0 / r, a.1 / r)
}

/// The orbit angle atan2(z, y) made continuous.
fn unwrapped_angle(p: &[V2]) -> Vec<f64> {
    let mut out = Vec::with_capacity(p.len());
    let mut prev = 0.0;
    for (k, v) in p.iter().enumerate() {
        let a = v.1.atan2(v.0);
        let next = if k == 0 {
            a
        } else {
            prev + (a - prev + PI).rem_euclid(2.0 * PI) - PI
        };
        out.push(next);
        prev = next;
    }
    out
}

/// The first sample from which `f` stays positive to the end (contact without a
/// bounce), if any.
fn continuous_contact_from(f: &[f64]) -> Option<usize> {
    let k = f.iter().rposition(|v| *v <= 0.0).map_or(0, |k| k + 1);
    (k < f.len()).then_some(k)
}

/// The first sample, from `from` on in steps of `window`, after which the rate of
/// `angle` over every window stays within `tol` (relative) of its mean to the end.
fn steady_whirl_start(
    time: &[f64],
    angle: &[f64],
    from: usize,
    window: f64,
    tol: f64,
) -> Option<usize> {
    let n = time.len();
    let mut starts = vec![from];
    while let Some(&k) = starts.last() {
        let k1 = time.partition_point(|t| *t < time[k] + window);
        if k1 >= n {
            break;
        }
        starts.push(k1);
    }
    let rate = |k0: usize, k1: usize| (angle[k1] - angle[k0]) / (time[k1] - time[k0]);
    (0..starts.len().saturating_sub(1))
        .map(|i| starts[i])
        .find(|&k0| {
            let mean = rate(k0, n - 1);
            starts
                .windows(2)
                .filter(|w| w[0] >= k0)
                .all(|w| (rate(w[0], w[1]) - mean).abs() < tol * mean.abs())
        })
}

/// Whirl in the clearance after the drop. The orbit is not one circular whirl: with both
/// journals held on their catcher circles and LmA ≠ LmB, the rotor whirls backward in
/// the conical mode (the tilt, journals nearly in antiphase) while its centre of gravity
/// traces a rosette. The steady-whirl loads are therefore checked per rigid-body mode,
/// over the span where both journals stay in contact (no bounce) and the conical whirl
/// rate is steady:
///
/// ```text
/// c.g.:  radial load  Σ Fn·(n·e)            = m·⟨R·φ̇²⟩ + ⟨F_mag·e⟩
/// tilt:  radial moment Σ ±L·Fn·(n·e_θ)      = ⟨(It·ψ̇² − Ip·Ω·ψ̇)·Θ⟩ + ⟨M_mag·e_θ⟩
/// ```
///
/// with R, φ the c.g. orbit radius and angle, Θ, ψ the tilt amplitude and angle, e and
/// e_θ their radial directions, and the bias-flux pull of the unpowered bearings
/// F_mag = Σ Ks·x (the coil currents are gone). What the steady form leaves out is
/// the friction (measured from the friction torque, at most Σ|τ|/Rj of force) and the
/// radial acceleration of a non-circular orbit, m·⟨R̈⟩ and It·⟨Θ̈⟩ (measured from the
/// radius rates at the ends of the span): these make the tolerance.
fn whirl_in_the_clearance(out: &TimeSeries, stop: f64, thesis: f64) {
    const INCH: f64 = 0.0254;
    const LB: f64 = 0.453_592_37;
    const LBF: f64 = 4.448_221_615_260_5;
    let (m, it, ip) = (19.6 * LB, 189.9 * LB * INCH * INCH, 64.8 * LB * INCH * INCH);
    let (lm_a, lm_b) = (3.644 * INCH, 3.166 * INCH);
    let l = lm_a + lm_b;
    let ks = [6900.0 * LBF / INCH, 6160.0 * LBF / INCH];
    let c = 0.009 * INCH;
    let rj = 12.5e-3;
    let station = |j: &str| -> Vec<V2> {
        let (y, z) = (
            col(out, &format!("orbit{j}[1]")),
            col(out, &format!("orbit{j}[2]")),
        );
        y.iter().zip(z).map(|(a, b)| (*a, *b)).collect()
    };
    let (a, b) = (station("A"), station("B"));
    let fn_ = [col(out, "contactForce[1]"), col(out, "contactForce[2]")];
    let tau = [
        col(out, "catcher[1].tauFriction"),
        col(out, "catcher[2].tauFriction"),
    ];
    let spin = col(out, "speed");
    let n = out.time.len();

    // both journals in contact from here on
    let k_contact = fn_
        .iter()
        .map(|f| continuous_contact_from(f).expect("the journal ends in contact"))
        .max()
        .expect("two catchers");
    assert!(
        out.time[k_contact] < 0.5 * (stop + 0.01),
        "the rotor bounces until {} s: no steady whirl to check",
        out.time[k_contact]
    );
    let cg: Vec<V2> = (0..n)
        .map(|k| {
            (
                (lm_b * a[k].0 + lm_a * b[k].0) / l,
                (lm_b * a[k].1 + lm_a * b[k].1) / l,
            )
        })
        .collect();
    let tilt: Vec<V2> = (0..n)
        .map(|k| ((a[k].0 - b[k].0) / l, (a[k].1 - b[k].1) / l))
        .collect();
    let (phi, psi) = (unwrapped_angle(&cg), unwrapped_angle(&tilt));

    // steady: from the first 5 ms window after which every window's conical whirl
    // rate is within 5 % of the mean rate to the end
    let k0 = steady_whirl_start(&out.time, &psi, k_contact, 5e-3, 0.05)
        .expect("the conical whirl rate settles");
    let span = out.time[n - 1] - out.time[k0];
    assert!(
        span > 0.3 * (stop - 0.01),
        "the whirl is steady only from {} s",
        out.time[k0]
    );
    let psi_rate = (psi[n - 1] - psi[k0]) / span;
    assert!(
        psi_rate < 0.0,
        "the whirl is not backward: {psi_rate} rad/s"
    );

    let mut sums = [0.0; 6];
    for k in k0 + 1..n {
        let dt = out.time[k] - out.time[k - 1];
        if dt == 0.0 {
            continue;
        }
        let (na, nb) = (unit(a[k]), unit(b[k]));
        let (e, e_t) = (unit(cg[k]), unit(tilt[k]));
        let r = cg[k].0.hypot(cg[k].1);
        let theta = tilt[k].0.hypot(tilt[k].1);
        let (w_cg, w_tilt) = ((phi[k] - phi[k - 1]) / dt, (psi[k] - psi[k - 1]) / dt);
        let f_mag = (
            ks[0] * a[k].0 + ks[1] * b[k].0,
            ks[0] * a[k].1 + ks[1] * b[k].1,
        );
        let m_mag = (
            lm_a * ks[0] * a[k].0 - lm_b * ks[1] * b[k].0,
            lm_a * ks[0] * a[k].1 - lm_b * ks[1] * b[k].1,
        );
        let friction = [tau[0][k].abs() / rj, tau[1][k].abs() / rj];
        let terms = [
            fn_[0][k] * dot(na, e) + fn_[1][k] * dot(nb, e),
            m * r * w_cg * w_cg + dot(f_mag, e),
            lm_a * fn_[0][k] * dot(na, e_t) - lm_b * fn_[1][k] * dot(nb, e_t),
            (it * w_tilt * w_tilt - ip * spin[k] * w_tilt) * theta + dot(m_mag, e_t),
            friction[0] + friction[1],
            lm_a * friction[0] + lm_b * friction[1],
        ];
        for (s, v) in sums.iter_mut().zip(terms) {
            *s += v * dt;
        }
    }
    let [load, demand, moment, moment_demand, friction, friction_moment] = sums.map(|s| s / span);
    // m·⟨R̈⟩ and It·⟨Θ̈⟩ from the radius rates at the ends of the span
    let end_rate = |p: &[V2], k: usize| {
        let dt = out.time[k + 1] - out.time[k - 1];
        (p[k + 1].0.hypot(p[k + 1].1) - p[k - 1].0.hypot(p[k - 1].1)) / dt
    };
    let r_acc = (end_rate(&cg, n - 2) - end_rate(&cg, k0 + 1)) / span;
    let theta_acc = (end_rate(&tilt, n - 2) - end_rate(&tilt, k0 + 1)) / span;
    let tol = friction + m * r_acc.abs();
    let tol_moment = friction_moment + it * theta_acc.abs();
    println!(
        "whirl from {:.4} s: conical {:.1} Hz ({:.2} × spin)",
        out.time[k0],
        psi_rate / (2.0 * PI),
        psi_rate / spin[n - 1]
    );
    println!(
        "  c.g. radial load {load:.0} N vs m·R·φ̇² + bias pull {demand:.0} N (tolerance {tol:.0} N)"
    );
    println!(
        "  tilt moment {moment:.1} N·m vs (It·ψ̇² − Ip·Ω·ψ̇)·Θ + bias pull {moment_demand:.1} N·m \
         (tolerance {tol_moment:.1} N·m)"
    );
    assert!(
        (load - demand).abs() <= tol,
        "c.g. whirl load {load} N vs {demand} N"
    );
    assert!(
        (moment - moment_demand).abs() <= tol_moment,
        "conical whirl moment {moment} N·m vs {moment_demand} N·m"
    );

    // per bearing, for comparison: the mean load, the point-mass estimate
    // m_b·r·ω² + Ks·r of a cylindrical whirl at the journal's own whirl rate, and the
    // thesis' m·c·ω²/2
    let mass_share = [m * lm_b / l, m * lm_a / l];
    for (j, p) in [&a, &b].into_iter().enumerate() {
        let angle = unwrapped_angle(p);
        let w = (angle[n - 1] - angle[k0]) / span;
        let radius: Vec<f64> = p[k0..].iter().map(|v| v.0.hypot(v.1)).collect();
        let r_mean = radius.iter().sum::<f64>() / radius.len() as f64;
        let (r_min, r_max) = radius
            .iter()
            .fold((f64::MAX, 0.0_f64), |(lo, hi), r| (lo.min(*r), hi.max(*r)));
        let mean = integral(out, k0, |k| fn_[j][k]) / span;
        println!(
            "  catcher {}: whirl {:.1} Hz, radius {:.3}–{:.3} c, mean load {mean:.0} N \
             ({:.0} lbf); m_b·r·ω² + Ks·r = {:.0} N; m·c·ω²/2 = {:.0} N ({thesis:.0} N at the spin speed)",
            j + 1,
            w / (2.0 * PI),
            r_min / c,
            r_max / c,
            mean / LBF,
            (mass_share[j] * w * w + ks[j]) * r_mean,
            m * c * w * w / 2.0
        );
    }
}

/// The semi-major axis of the synchronous orbit at sensor A from the harmonic solution
/// of `models/amb_rig.mo` (what `spindle response` plots) at `rpm`.
fn harmonic_orbit_a(rpm: f64) -> f64 {
    use spindle::analysis::driver::response_at;
    use spindle::analysis::harmonic::orbit;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/amb_rig.mo");
    let ov = [Override {
        name: "rpm".into(),
        expr: format!("{rpm:?}"),
    }];
    let mut m = load_file(&path, &ov).unwrap_or_else(|d| panic!("{d}"));
    let h = response_at(&mut m.system, m.experiment.start, None, false).expect("response");
    let y = h.phasor("sensorPosition[1]").expect("yA");
    let z = h.phasor("sensorPosition[3]").expect("zA");
    orbit(y, z).major
}

#[test]
fn runup_orbit_envelope_agrees_with_the_harmonic_response_at_the_peaks() {
    // A run-up following its command ramp at 524 rad/s² (vBus = 240 V so that the motor
    // keeps up): the resonances are swept in about 0.3 s per half-power bandwidth
    // against a modal decay time of 13 ms, so the orbit is quasi-steady and its envelope
    // should be the harmonic amplitude at the instantaneous speed.
    let stop = 2.9;
    let out = run_with(
        "amb_rig_runup.mo",
        &[("vBus", "240*V"), ("rampTime", "10*s")],
        stop,
        None,
        2e-5,
    );
    let speed = col(&out, "speed");
    let (ya, za) = (
        col(&out, "sensorPosition[1]"),
        col(&out, "sensorPosition[3]"),
    );
    for (lo, hi, name) in [
        (5_000.0, 9_500.0, "cylindrical"),
        (10_000.0, 14_000.0, "conical"),
    ] {
        let simulated = (0..speed.len())
            .filter(|&k| (lo * RPM..hi * RPM).contains(&speed[k]))
            .map(|k| ya[k].hypot(za[k]))
            .fold(0.0, f64::max);
        let speeds: Vec<f64> = (0..=((hi - lo) / 25.0) as usize)
            .map(|j| lo + 25.0 * j as f64)
            .collect();
        let amplitudes: Vec<f64> = speeds.iter().map(|r| harmonic_orbit_a(*r)).collect();
        let k_peak = (0..amplitudes.len())
            .max_by(|a, b| amplitudes[*a].total_cmp(&amplitudes[*b]))
            .expect("speeds");
        let harmonic = amplitudes[k_peak];
        // a resonance peak inside the window, and the run-up went past it
        assert!(
            k_peak > 0 && k_peak + 1 < speeds.len(),
            "{name}: no peak inside the window"
        );
        assert!(out.last("speed") > (speeds[k_peak] + 500.0) * RPM);
        println!("{name} peak: run-up {simulated:.4e} m, harmonic {harmonic:.4e} m");
        assert!(
            (simulated - harmonic).abs() < 0.1 * harmonic,
            "{name}: run-up envelope {simulated} m vs harmonic {harmonic} m"
        );
    }
}
