//! `spindle export` options and refusals (no Python needed).

mod fmu_common;
mod venv_common;

use fmu_common::*;
use spindle_fmi::description::{Causality, Variability, VariableType};
use spindle_fmi::ModelDescription;

fn description(fmu: &std::path::Path) -> ModelDescription {
    let xml = spindle_fmi::archive::read_entry(fmu, "modelDescription.xml").unwrap();
    ModelDescription::from_xml(std::str::from_utf8(&xml).unwrap()).unwrap()
}

fn start(md: &ModelDescription, name: &str) -> f64 {
    match &md.variable(name).unwrap_or_else(|| panic!("no {name}")).ty {
        VariableType::Real { start: Some(s), .. } => *s,
        other => panic!("{name}: {other:?}"),
    }
}

#[test]
fn description_lists_interface_parameters_and_states_correctly() {
    let dir = scratch("export-md");
    let rig = model("tests/models/fmu_test_rig.mo");
    let md = description(&export(&dir, "rig", &[&rig]));
    assert_eq!(md.check(), Vec::<String>::new());
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.variable_naming_convention, "structured");
    let cs = md.co_simulation.as_ref().unwrap();
    assert!(
        cs.can_handle_variable_communication_step_size
            && cs.can_get_and_set_fmu_state
            && cs.can_serialize_fmu_state
    );
    assert!(
        !cs.can_interpolate_inputs
            && !cs.provides_directional_derivative
            && !cs.can_be_instantiated_only_once_per_process
    );
    let de = md.default_experiment.as_ref().unwrap();
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size, de.tolerance),
        (Some(0.0), Some(4.0), Some(0.01), Some(1e-8))
    );
    let by = |c| {
        md.variables
            .iter()
            .filter(|v| v.causality == c)
            .map(|v| v.name.as_str())
            .collect::<Vec<_>>()
    };
    assert_eq!(by(Causality::Input), ["command", "bias"]);
    assert_eq!(by(Causality::Output), ["x", "v", "xf", "xd"]);
    assert_eq!(start(&md, "command"), 1.5);
    // A model parameter is fixed (changing it re-elaborates the model); block
    // parameters carry the library's tunability, with their values as start.
    assert_eq!(md.variable("m").unwrap().variability, Variability::Fixed);
    assert_eq!(
        md.variable("springDamper.k1").unwrap().variability,
        Variability::Tunable
    );
    assert_eq!(start(&md, "springDamper.k1"), 8.0);
    assert_eq!(start(&md, "position.y_start"), 0.1);
    assert!(md.variable("filter.w").is_some());
    // Block parameters computed from model parameters (`k = 1/m`, `uMax = fMax`,
    // `uMin = -fMax`, `k2 = c`) are calculated parameters without a start value; a
    // literal (`k1 = 8`) or a library default stays a parameter.
    let calculated = by(Causality::CalculatedParameter);
    assert_eq!(
        calculated,
        ["limit.uMax", "limit.uMin", "springDamper.k2", "invMass.k"]
    );
    for name in &calculated {
        let v = md.variable(name).unwrap();
        assert!(
            matches!(v.ty, VariableType::Real { start: None, .. }),
            "{name}"
        );
    }
    assert_eq!(by(Causality::Parameter)[..3], ["m", "c", "fMax"]);
    // States as locals, calculated, each followed (after all states) by its derivative;
    // InitialUnknowns = the outputs, the calculated parameters, the states and their
    // derivatives, in index order.
    let index =
        |names: &[&str]| -> Vec<usize> { names.iter().map(|n| md.index_of(n).unwrap()).collect() };
    let states = ["velocity.x", "position.x", "filter.x", "filter.xd"];
    let ders = states.map(|s| format!("der({s})"));
    let ders: Vec<&str> = ders.iter().map(String::as_str).collect();
    assert_eq!(by(Causality::Local), [&states[..], &ders[..]].concat());
    for (s, d) in states.iter().zip(&ders) {
        match &md.variable(d).unwrap().ty {
            VariableType::Real { derivative, .. } => {
                assert_eq!(*derivative, md.index_of(s), "{d}")
            }
            other => panic!("{d}: {other:?}"),
        }
    }
    assert_eq!(
        md.derivatives.iter().map(|u| u.index).collect::<Vec<_>>(),
        index(&ders)
    );
    // Model Exchange with the Co-Simulation identifier; the limiter's and the dead
    // zone's two corners each are the event indicators.
    assert_eq!(md.model_exchange.as_ref().unwrap().model_identifier, "rig");
    assert_eq!(md.number_of_event_indicators, 4);
    let outs = index(&["x", "v", "xf", "xd"]);
    let mut unknowns = [
        outs.clone(),
        index(&calculated),
        index(&states),
        index(&ders),
    ]
    .concat();
    unknowns.sort();
    assert_eq!(
        md.initial_unknowns
            .iter()
            .map(|u| u.index)
            .collect::<Vec<_>>(),
        unknowns
    );
    assert_eq!(md.outputs.iter().map(|u| u.index).collect::<Vec<_>>(), outs);
    // Every unit used is defined.
    let sensor = description(&export(&dir, "sensor", &["--block", "Sensors.EddyCurrent"]));
    assert_eq!(sensor.check(), Vec::<String>::new());
    let v = sensor
        .unit_definitions
        .iter()
        .find(|u| u.name == "V")
        .expect("unit V defined");
    assert_eq!(v.base, [1, 2, -3, -1, 0, 0, 0, 0]);
    assert!(sensor.unit_definitions.iter().any(|u| u.name == "V/m"));
    // A state carries the nominal magnitude its block declares (0.1 V for the sensor).
    let state = sensor.variable("dut.v").expect("sensor state exported");
    assert!(
        matches!(state.ty, VariableType::Real { nominal: Some(n), .. } if n == 0.1),
        "{:?}",
        state.ty
    );
    let doc = String::from_utf8(
        spindle_fmi::archive::read_entry(&dir.join("sensor.fmu"), "documentation/index.html")
            .unwrap(),
    )
    .unwrap();
    // The block's parameters under its own names (`gain`, not `dut.gain`).
    assert!(
        doc.contains("<code>gain</code>") && doc.contains("V/m") && doc.contains("sensitivity")
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn overrides_and_interface_change_the_fmu_and_its_guid() {
    let dir = scratch("export-opts");
    let rig = model("tests/models/fmu_test_rig.mo");
    let plain = description(&export(&dir, "a", &[&rig]));
    let again = description(&export(&dir, "b", &[&rig]));
    assert_eq!(plain.guid, again.guid, "same model, same GUID");
    let heavy = description(&export(&dir, "c", &[&rig, "-p", "m=2*2"]));
    assert_ne!(heavy.guid, plain.guid);
    assert_eq!(start(&heavy, "m"), 4.0);
    let inv_mass = heavy.variable("invMass.k").unwrap();
    assert_eq!(inv_mass.causality, Causality::CalculatedParameter);
    // Overriding a calculated block parameter itself makes it a given value.
    let given = description(&export(&dir, "e", &[&rig, "-p", "invMass.k=0.25"]));
    assert_eq!(start(&given, "invMass.k"), 0.25);
    assert_eq!(
        given.variable("invMass.k").unwrap().causality,
        Causality::Parameter
    );
    let io = description(&export(&dir, "d", &[&rig, "--interface", "inputs,outputs"]));
    assert_ne!(io.guid, plain.guid);
    assert_eq!(io.check(), Vec::<String>::new());
    assert!(io
        .variables
        .iter()
        .all(|v| matches!(v.causality, Causality::Input | Causality::Output)));
    assert_eq!(io.variables.len(), 6);
    assert!(
        io.model_exchange.is_none() && io.co_simulation.is_some(),
        "without its states the model cannot be integrated by an importer"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_refuses_bad_requests_with_a_reason() {
    let dir = scratch("export-bad");
    let out = dir.join("x.fmu");
    let out = out.to_str().unwrap();
    let rig = model("tests/models/fmu_test_rig.mo");
    let cases: [(&[&str], &str); 5] = [
        (
            &["export", &rig, "-o", out, "--interface", "inputs,outptus"],
            "did you mean `outputs`",
        ),
        (
            &["export", "--block", "Sensors.EddyCurent", "-o", out],
            "did you mean `Sensors.EddyCurrent`",
        ),
        (&["export", &rig, "-o", "x.zip"], "must end in .fmu"),
        (&["export", "no/such/model.mo", "-o", out], "no such file"),
        (&["export", &rig, "-o", out, "-p", "nonsense"], "name=value"),
    ];
    for (args, want) in cases {
        let o = spindle(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} succeeded");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
    assert!(
        !dir.join("x.fmu").exists(),
        "a failed export left a file behind"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_model_in_equations_passes_export_check_with_its_parameter_set_by_its_own_name() {
    // The compiled block's copy of `mu` is computed from the model's `mu`: it is a
    // calculated parameter, and only `mu` is set.
    let dir = scratch("export-check-equations");
    let vdp = model("models/van_der_pol.mo");
    let out = dir.join("vdp.fmu");
    let o = spindle_ok(&["export", &vdp, "-o", out.to_str().unwrap(), "--check"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("passed"), "{err}");
    let d = description(&out);
    let kind = |name: &str| {
        d.variables
            .iter()
            .find(|v| v.name == name)
            .map(|v| v.causality)
            .unwrap_or_else(|| panic!("no variable {name}"))
    };
    assert_eq!(kind("mu"), Causality::Parameter);
    assert_eq!(kind("VanDerPol.mu"), Causality::CalculatedParameter);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_check_round_trips_every_settable_parameter_and_refuses_a_broken_fmu() {
    let dir = scratch("export-check");
    let rig = model("tests/models/fmu_test_rig.mo");
    let out = dir.join("rig.fmu");
    let o = spindle_ok(&["export", &rig, "-o", out.to_str().unwrap(), "--check"]);
    let err = String::from_utf8_lossy(&o.stderr);
    let settable = description(&out)
        .variables
        .iter()
        .filter(|v| v.causality == Causality::Parameter)
        .count();
    assert!(
        err.contains(&format!(
            "all {settable} settable parameters were set, initialised and read back unchanged"
        )),
        "{err}"
    );
    assert!(err.contains("exports all 34"), "{err}");
    // The same FMU with its binary replaced by a text file fails, naming the binary.
    let mut entries = spindle_fmi::archive::read_all(&out).unwrap();
    for e in &mut entries {
        if e.path.starts_with("binaries/") {
            e.data = b"not a shared library".to_vec();
        }
    }
    let broken = dir.join("broken.fmu");
    spindle_fmi::archive::pack(&broken, &entries).unwrap();
    let report = spindle::fmu::check::check(&broken, &dir.join("scratch"));
    assert!(
        report
            .failures
            .iter()
            .any(|f| f.contains("binaries/linux64/rig.so") && f.contains("not an ELF file")),
        "{report:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
