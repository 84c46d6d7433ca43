//! End-to-end checks of the magnetic-bearing rig model `models/amb_rig.mo` built from the
//! rig blocks (Rotors.RigidRotor4, Sensors.EddyCurrent, Electrical.PwmAmplifier,
//! Bearings.MagneticBearing) and the signal library: every documented variant loads and
//! runs, the closed loop levitates, and the nonlinear bearing law agrees with the
//! linearised one for small motion. (Campbell and response numbers are tested with the
//! analyses.)

use std::alloc::{GlobalAlloc, Layout, System as SystemAlloc};
use std::cell::Cell;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use spindle::model::{load_file, Model, Override};
use spindle_components::{
    library, solver_options, BlockJacobian, ParamValue, Simulation, TimeSeries,
};

/// Counts heap allocations per thread, to check that blocks do not allocate while the
/// integrator evaluates them.
struct CountingAlloc;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every request is passed on unchanged to the system allocator (only counted on
// the way), so this allocator keeps the system allocator's guarantees.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        SystemAlloc.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        SystemAlloc.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        SystemAlloc.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: CountingAlloc = CountingAlloc;

fn allocations() -> usize {
    ALLOCATIONS.with(|c| c.get())
}

fn rig() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("models/amb_rig.mo")
}

fn load(overrides: &[(&str, &str)]) -> Model {
    let ov: Vec<Override> = overrides
        .iter()
        .map(|(n, e)| Override {
            name: n.to_string(),
            expr: e.to_string(),
        })
        .collect();
    match load_file(&rig(), &ov) {
        Ok(m) => m,
        Err(d) => panic!("{overrides:?}: {d}"),
    }
}

fn simulate(model: Model, stop: f64, interval: f64) -> TimeSeries {
    let options = solver_options(&model.system, model.experiment.tolerance);
    let mut sim = Simulation::new(model.system, 0.0, options).expect("starts");
    sim.run(stop, interval, None, None).expect("runs")
}

/// Half the peak-to-peak value of a column over `t0 ≤ t ≤ t1`.
fn half_range(ts: &TimeSeries, name: &str, t0: f64, t1: f64) -> f64 {
    let c = ts
        .column(name)
        .unwrap_or_else(|| panic!("no column {name}"));
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for (t, v) in ts.time.iter().zip(c) {
        if *t >= t0 && *t <= t1 {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    0.5 * (hi - lo)
}

#[test]
fn the_rig_has_the_documented_interface() {
    let m = load(&[]);
    assert_eq!(m.name, "AmbRig");
    let ins: Vec<&str> = m.system.inputs().iter().map(|v| v.name.as_str()).collect();
    assert_eq!(ins, ["omega"]);
    // The spin-speed input starts at the `rpm` parameter.
    assert!((m.system.input_values()[0] - 30_000.0 * std::f64::consts::PI / 30.0).abs() < 1e-9);
    let outs: Vec<&str> = m.system.outputs().iter().map(|v| v.name.as_str()).collect();
    for k in 1..=4 {
        for base in ["sensorVoltage", "sensorPosition", "coilCurrent"] {
            let name = format!("{base}[{k}]");
            assert!(outs.contains(&name.as_str()), "{name} missing in {outs:?}");
        }
    }
    let n = m.system.state_count();
    assert!((30..=50).contains(&n), "{n} states");
    assert!(m.experiment.stop > 0.0);
}

#[test]
fn every_variant_loads_and_runs() {
    let variants: &[&[(&str, &str)]] = &[
        &[],
        &[("useNotch", "true")],
        &[("runoutTIR", "0.0005*inch")],
        &[("runoutTIR", "0.001*inch")],
        &[("usePLM", "true")],
        &[("usePLM", "true"), ("plmPhase", "180*deg")],
        &[("nonlinearBearings", "true")],
        &[("noisePP", "0.05*V")],
        &[("eResidual", "0.000120*inch")],
    ];
    for v in variants {
        let ts = simulate(load(v), 0.005, 1e-5);
        for k in 1..=4 {
            let i = half_range(&ts, &format!("coilCurrent[{k}]"), 0.0, 0.005);
            assert!(i.is_finite() && i < 10.0, "{v:?}: current {i}");
        }
    }
}

#[test]
fn the_closed_loop_levitates_from_an_offset() {
    // No unbalance, rotor started 20 µm off centre in Y and tilted: the controller pulls
    // it back to the centre (the loop's sign and static stiffness are right).
    let m = load(&[
        ("eResidual", "0"),
        ("rotor.y0", "20e-6"),
        ("rotor.thetaY0", "1e-4"),
    ]);
    let ts = simulate(m, 0.2, 1e-4);
    assert!(ts.at("rotor.y", 0.0) > 19e-6);
    assert!(ts.max_abs("rotor.y", 0.15, 0.2) < 0.01 * 20e-6);
    assert!(ts.max_abs("rotor.thetaY", 0.15, 0.2) < 0.01 * 1e-4);
    assert!(ts.max_abs("rotor.z", 0.15, 0.2) < 0.01 * 20e-6);
}

#[test]
fn nonlinear_bearings_agree_with_the_linearised_ones_for_small_motion() {
    let lin = simulate(load(&[]), 0.1, 1e-5);
    let nl = simulate(load(&[("nonlinearBearings", "true")]), 0.1, 1e-5);
    for k in [1, 2] {
        let name = format!("coilCurrent[{k}]");
        let a = half_range(&lin, &name, 0.08, 0.1);
        let b = half_range(&nl, &name, 0.08, 0.1);
        assert!(a > 1e-3, "{name}: {a}");
        assert!(
            (a - b).abs() < 0.01 * a,
            "{name}: linear {a}, nonlinear {b}"
        );
    }
}

#[test]
fn preload_loss_changes_the_current_by_amps_at_50000_rpm() {
    // Thesis ch. III: the PLM eccentricity changes the bearing currents by amps.
    let base = simulate(load(&[("rpm", "50000")]), 0.1, 5e-6);
    let plm = simulate(load(&[("rpm", "50000"), ("usePLM", "true")]), 0.1, 5e-6);
    let a = half_range(&base, "coilCurrent[1]", 0.08, 0.1);
    let b = half_range(&plm, "coilCurrent[1]", 0.08, 0.1);
    assert!(b - a > 0.5, "residual {a} A, with PLM {b} A");
    assert!(b < 10.0);
}

struct NullJac;
impl BlockJacobian for NullJac {
    fn dy_du(&mut self, _: usize, _: usize, _: f64) {}
    fn dy_dx(&mut self, _: usize, _: usize, _: f64) {}
    fn dx_du(&mut self, _: usize, _: usize, _: f64) {}
    fn dx_dx(&mut self, _: usize, _: usize, _: f64) {}
}

#[test]
fn rig_blocks_do_not_allocate_while_evaluated() {
    let real = |v: f64| ParamValue::Real(v);
    let cases: Vec<(&str, Vec<(&str, ParamValue)>)> = vec![
        (
            "Rotors.RigidRotor4",
            vec![
                ("e", real(1e-6)),
                (
                    "plmSpeed",
                    ParamValue::Vector(vec![0.0, 2000.0, 4000.0, 6000.0]),
                ),
                (
                    "plmEccentricity",
                    ParamValue::Vector(vec![0.0, 0.0, 5e-6, 1e-5]),
                ),
            ],
        ),
        (
            "Sensors.EddyCurrent",
            vec![("runout", real(1e-5)), ("noisePeakToPeak", real(0.05))],
        ),
        ("Electrical.PwmAmplifier", vec![]),
        (
            "Bearings.MagneticBearing",
            vec![("nonlinear", ParamValue::Bool(true))],
        ),
    ];
    for (ty, params) in cases {
        let t = library::find(ty).expect("registered");
        let given: BTreeMap<String, ParamValue> = params
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        let a0 = allocations();
        let b = library::instantiate("dut", t, &given).expect("builds");
        assert!(allocations() > a0, "the allocation counter counts");
        let nx = b.states().len();
        let nu: usize = b.inputs().iter().map(|p| p.size).sum();
        let ny: usize = b.outputs().iter().map(|p| p.size).sum();
        let x: Vec<f64> = (0..nx).map(|k| 1e-6 * (k as f64 + 1.0)).collect();
        let u: Vec<f64> = (0..nu).map(|k| 5000.0 / (k as f64 + 1.0)).collect();
        let (mut y, mut dx, mut g) = (vec![0.0; ny], vec![0.0; nx], vec![0.0; 8]);
        let mut jac = NullJac;
        let before = allocations();
        for k in 0..1000 {
            let t = k as f64 * 1e-5;
            b.outputs_eval(t, &x, &u, &mut y);
            b.derivatives(t, &x, &u, &mut dx);
            b.jacobian(t, &x, &u, &mut jac);
            b.zero_crossings(t, &x, &u, &mut g[..b.zero_crossing_count()]);
        }
        let n = allocations() - before;
        assert_eq!(n, 0, "{ty} allocated {n} times in 1000 evaluations");
        assert!(y.iter().chain(&dx).all(|v| v.is_finite()));
    }
}

#[test]
fn a_run_up_passes_the_critical_speeds() {
    // 0 → 15,000 rpm in 1.5 s (slow against the modes' build-up time, ~1/(ζ·ω) = 25 ms):
    // the unbalance orbit at sensor A peaks at the cylindrical critical speed (7,127 rpm,
    // reached a little later on a run-up) and again near the conical one (12,056 rpm;
    // with ζ ≈ 0.1 the steady unbalance response at sensor A peaks near 13,000 rpm).
    let m = load(&[("rpm", "0"), ("rpmEnd", "15000"), ("runUpDuration", "1.5")]);
    let ts = simulate(m, 1.5, 1e-4);
    let c = ts.column("sensorPosition[1]").unwrap();
    let rpm_at = |t: f64| t / 1.5 * 15_000.0;
    let peak_in = |lo: f64, hi: f64| {
        ts.time
            .iter()
            .zip(c)
            .filter(|(t, _)| rpm_at(**t) >= lo && rpm_at(**t) <= hi)
            .fold((0.0, 0.0), |(bt, bv), (t, v)| {
                if v.abs() > bv {
                    (*t, v.abs())
                } else {
                    (bt, bv)
                }
            })
    };
    let (t1, a1) = peak_in(3_000.0, 10_000.0);
    assert!(
        (7_000.0..7_900.0).contains(&rpm_at(t1)),
        "first peak at {} rpm",
        rpm_at(t1)
    );
    let (t2, a2) = peak_in(10_000.0, 15_000.0);
    assert!(
        (11_900.0..14_000.0).contains(&rpm_at(t2)),
        "second peak at {} rpm",
        rpm_at(t2)
    );
    // Resonant peaks: the first well above the response away from it, the second a local
    // maximum of the orbit envelope, above the valley between the criticals and above the
    // response at the end of the run-up.
    let (_, low) = peak_in(4_000.0, 4_500.0);
    let envelope = |from: f64| peak_in(from, from + 200.0).1;
    let valley = (0..13)
        .map(|k| envelope(9_400.0 + 200.0 * k as f64))
        .fold(f64::INFINITY, f64::min);
    let (_, end) = peak_in(14_800.0, 15_000.0);
    assert!(
        a1 > 4.0 * low && a1 > 2.0 * valley,
        "{a1} vs {low}, {valley}"
    );
    assert!(a2 > 1.2 * valley && a2 > end, "{a2} vs {valley}, {end}");
}
