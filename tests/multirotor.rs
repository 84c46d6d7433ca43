//! `models/multirotor_ntb5.mo`, the thesis' 98-rotor Ntb-5 layout (Rasca 2017, table 32):
//! totals from the elaborated model, the layout's geometry, and the yaw torque on the
//! frame during a 2000 rpm/s spin-up.

use std::path::PathBuf;

use spindle::model::{load_file, Model, Override};
use spindle_components::{solver_options, ParamValue, Simulation};

fn model(overrides: &[(&str, &str)]) -> Model {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/multirotor_ntb5.mo");
    let ov: Vec<Override> = overrides
        .iter()
        .map(|(n, e)| Override {
            name: n.to_string(),
            expr: e.to_string(),
        })
        .collect();
    load_file(&path, &ov).unwrap_or_else(|e| panic!("{e}"))
}

/// Every value of parameter `name` over the rotor instances `rotor[i]`, in order.
fn rotor_values(m: &Model, name: &str) -> Vec<ParamValue> {
    let mut v: Vec<(usize, ParamValue)> = m
        .system
        .parameters()
        .into_iter()
        .filter_map(|p| {
            let (inst, par) = p.path.rsplit_once('.')?;
            let i = inst
                .strip_prefix("rotor[")?
                .strip_suffix(']')?
                .parse()
                .ok()?;
            (par == name).then_some((i, p.value))
        })
        .collect();
    v.sort_by_key(|(i, _)| *i);
    v.into_iter().map(|(_, p)| p).collect()
}

fn reals(v: Vec<ParamValue>) -> Vec<f64> {
    v.into_iter()
        .map(|p| match p {
            ParamValue::Real(x) => x,
            other => panic!("{other:?}"),
        })
        .collect()
}

fn within(value: f64, published: f64, tol: f64, what: &str) {
    let rel = value / published - 1.0;
    println!("{what}: {value} vs {published} ({:+.3} %)", rel * 100.0);
    assert!(rel.abs() < tol, "{what}: {value} vs {published}");
}

#[test]
fn ntb5_layout_totals_are_the_thesis_table_32() {
    let m = model(&[]);
    let mass = reals(rotor_values(&m, "m"));
    let ip = reals(rotor_values(&m, "Ip"));
    let spin = reals(rotor_values(&m, "spin0"));
    assert_eq!(mass.len(), 98);
    let total_mass: f64 = mass.iter().sum();
    let energy: f64 = ip.iter().zip(&spin).map(|(i, w)| 0.5 * i * w * w).sum();
    within(energy, 39.2e6, 5e-3, "stored energy at 60,000 rpm (J)");
    within(total_mass, 305.1, 5e-3, "rotor mass (kg)");
    within(energy / total_mass, 128.5e3, 5e-3, "energy density (J/kg)");
    // Alternating transverse rows: half the rotors spin each way, every row one way.
    let om = 60_000.0 * std::f64::consts::PI / 30.0;
    assert_eq!(spin.iter().filter(|w| **w > 0.0).count(), 49);
    for (i, w) in spin.iter().enumerate() {
        let row_sign = if (i / 7) % 2 == 0 { 1.0 } else { -1.0 };
        assert!(
            (w - row_sign * om).abs() < 1e-9 * om,
            "rotor {}: {w}",
            i + 1
        );
    }
}

#[test]
fn ntb5_rotors_fit_the_frame_floor_without_touching() {
    // Rotor centres (r0) inside the 4.0 m × 1.7 m footprint by at least the ring's
    // outer radius (D2/2 + s1 = 0.1066 m), no two closer than its diameter.
    let m = model(&[]);
    let centres: Vec<Vec<f64>> = rotor_values(&m, "r0")
        .into_iter()
        .map(|p| match p {
            ParamValue::Vector(v) => v,
            other => panic!("{other:?}"),
        })
        .collect();
    let radius = 0.1383 / 2.0 + 0.03743;
    for c in &centres {
        assert!(
            c[0].abs() + radius <= 2.0 && c[1].abs() + radius <= 0.85,
            "{c:?}"
        );
        assert!((c[2] + 0.205).abs() < 1e-12, "{c:?}");
    }
    let closest = (0..centres.len())
        .flat_map(|a| (a + 1..centres.len()).map(move |b| (a, b)))
        .map(|(a, b)| (centres[a][0] - centres[b][0]).hypot(centres[a][1] - centres[b][1]))
        .fold(f64::INFINITY, f64::min);
    assert!(closest >= 2.0 * radius, "closest centres {closest} m");
    // Centred: the rotors' mass centre is the frame's (no static pitch or roll moment).
    let mean = |k: usize| centres.iter().map(|c| c[k]).sum::<f64>() / centres.len() as f64;
    assert!(mean(0).abs() < 1e-12 && mean(1).abs() < 1e-12);
}

/// The frame's yaw holding moment at the end of a 2000 rpm/s spin-up from rest, frame
/// held in all six degrees of freedom.
fn yaw_torque_of_spin_up(alternate: bool) -> f64 {
    let alt = if alternate { "true" } else { "false" };
    let m = model(&[
        ("rpm0", "0"),
        ("spinUpRate", "2000*rpm/s"),
        ("fixFrame", "true"),
        ("roadAmplitude", "0"),
        ("alternate", alt),
    ]);
    let index = m
        .system
        .variable_index("frame.constraintMoment[3]")
        .unwrap();
    let options = solver_options(&m.system, 1e-6);
    let mut sim = Simulation::new(m.system, 0.0, options).unwrap();
    // ten time constants of the 5 ms speed controllers: the torque is Ip·α to 5e-5
    sim.advance_to(0.05).unwrap();
    sim.variables()[index]
}

#[test]
fn spin_up_all_one_way_puts_n_ip_alpha_on_the_frame_in_yaw() {
    let alpha = 2000.0 * std::f64::consts::PI / 30.0;
    let expect = 98.0 * 0.02026 * alpha;
    let yaw = yaw_torque_of_spin_up(false);
    within(yaw, expect, 1e-2, "yaw torque, all rotors one way (N·m)");
}

#[test]
fn spin_up_with_alternating_rows_cancels_the_yaw_torque() {
    let alpha = 2000.0 * std::f64::consts::PI / 30.0;
    let one_way = 98.0 * 0.02026 * alpha;
    let yaw = yaw_torque_of_spin_up(true);
    println!(
        "yaw torque, alternating rows: {yaw} N·m ({:.2e} of N·Ip·α)",
        yaw.abs() / one_way
    );
    assert!(yaw.abs() < 1e-2 * one_way, "{yaw} N·m");
}
