//! modelDescription.xml: writing, well-formedness, reading back, and the rule checks.

use spindle_fmi::archive::{self, Entry};
use spindle_fmi::description::*;

fn sample() -> ModelDescription {
    let mut md = ModelDescription::new("MassSpringDamper", "{0123-abcd}");
    md.description = Some("a \"quoted\" <model> & co".into());
    md.generation_tool = Some("Spindle".into());
    let mut cs = CoSimulation::new("MassSpringDamper");
    cs.can_handle_variable_communication_step_size = true;
    cs.can_get_and_set_fmu_state = true;
    cs.can_serialize_fmu_state = true;
    md.co_simulation = Some(cs);
    md.unit_definitions = vec![
        UnitDefinition {
            name: "N".into(),
            base: [1, 1, -2, 0, 0, 0, 0, 0],
            factor: 1.0,
            offset: 0.0,
        },
        UnitDefinition {
            name: "m".into(),
            base: [0, 1, 0, 0, 0, 0, 0, 0],
            factor: 1.0,
            offset: 0.0,
        },
        UnitDefinition {
            name: "N/m".into(),
            base: [1, 0, -2, 0, 0, 0, 0, 0],
            factor: 1.0,
            offset: 0.0,
        },
    ];
    md.log_categories = vec![("logAll".into(), "everything".into())];
    md.default_experiment = Some(DefaultExperiment {
        start_time: Some(0.0),
        stop_time: Some(2.5),
        tolerance: Some(1e-6),
        step_size: Some(1e-3),
    });
    let real = |unit: &str, start: Option<f64>| VariableType::Real {
        unit: Some(unit.into()),
        start,
        derivative: None,
        nominal: Some(1e-5),
    };
    md.variables = vec![
        ScalarVariable {
            name: "f".into(),
            value_reference: 0,
            description: Some("force".into()),
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: None,
            ty: real("N", Some(0.0)),
        },
        ScalarVariable {
            name: "x".into(),
            value_reference: 1,
            description: None,
            causality: Causality::Output,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real("m", None),
        },
        ScalarVariable {
            name: "spring.c[2]".into(),
            value_reference: 2,
            description: Some("stiffness".into()),
            causality: Causality::Parameter,
            variability: Variability::Tunable,
            initial: Some(Initial::Exact),
            ty: real("N/m", Some(0.1 + 0.2)),
        },
        ScalarVariable {
            name: "mass.flag".into(),
            value_reference: 0,
            description: None,
            causality: Causality::Parameter,
            variability: Variability::Fixed,
            initial: Some(Initial::Exact),
            ty: VariableType::Boolean { start: Some(true) },
        },
        ScalarVariable {
            name: "mass.s".into(),
            value_reference: 3,
            description: None,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: Some(Initial::Calculated),
            ty: real("m", None),
        },
    ];
    md.fill_model_structure();
    md
}

#[test]
fn written_description_is_valid_and_reads_back_identically() {
    let md = sample();
    assert_eq!(md.check(), Vec::<String>::new());
    assert_eq!(
        md.initial_unknowns
            .iter()
            .map(|u| u.index)
            .collect::<Vec<_>>(),
        vec![2]
    );
    let xml = md.to_xml();
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    assert!(
        xml.contains("&quot;quoted&quot; &lt;model&gt; &amp; co"),
        "{xml}"
    );
    let back = ModelDescription::from_xml(&xml).unwrap();
    assert_eq!(back, md);
    // 0.1 + 0.2 is not 0.3: the start value must survive bit for bit.
    match &back.variable("spring.c[2]").unwrap().ty {
        VariableType::Real { start: Some(s), .. } => {
            assert_eq!(s.to_bits(), (0.1f64 + 0.2).to_bits())
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn model_exchange_with_derivatives_reads_back_identically() {
    // One FMU with both interfaces: `ModelExchange` first (the schema's order), a
    // state `mass.s` (index 5) and its derivative `der(mass.s)` in `Derivatives`.
    let mut md = sample();
    let mut me = ModelExchange::new("MassSpringDamper");
    me.completed_integrator_step_not_needed = true;
    me.can_not_use_memory_management_functions = true;
    md.model_exchange = Some(me);
    md.number_of_event_indicators = 2;
    md.variables.push(ScalarVariable {
        name: "der(mass.s)".into(),
        value_reference: 4,
        description: None,
        causality: Causality::Local,
        variability: Variability::Continuous,
        initial: Some(Initial::Calculated),
        ty: VariableType::Real {
            unit: None,
            start: None,
            derivative: Some(5),
            nominal: None,
        },
    });
    md.derivatives = vec![Unknown::new(6)];
    md.fill_model_structure();
    assert_eq!(md.check(), Vec::<String>::new());
    let unknowns: Vec<usize> = md.initial_unknowns.iter().map(|u| u.index).collect();
    assert_eq!(
        unknowns,
        vec![2, 5, 6],
        "the output, the state and its derivative"
    );
    let xml = md.to_xml();
    let (me_at, cs_at) = (
        xml.find("<ModelExchange").expect("ModelExchange written"),
        xml.find("<CoSimulation").unwrap(),
    );
    assert!(me_at < cs_at, "{xml}");
    assert!(
        xml.contains("completedIntegratorStepNotNeeded=\"true\""),
        "{xml}"
    );
    assert!(xml.contains("numberOfEventIndicators=\"2\""), "{xml}");
    assert_eq!(ModelDescription::from_xml(&xml).unwrap(), md);
}

#[test]
fn check_finds_the_usual_exporter_mistakes() {
    let mut md = sample();
    md.initial_unknowns.clear();
    assert!(md.check().iter().any(|p| p.contains("InitialUnknowns")));

    let mut md = sample();
    md.outputs.clear();
    assert!(md.check().iter().any(|p| p.contains("Outputs")));

    let mut md = sample();
    md.variables[0].ty = VariableType::Real {
        unit: Some("furlong".into()),
        start: None,
        derivative: None,
        nominal: None,
    };
    let p = md.check();
    assert!(p.iter().any(|p| p.contains("furlong")), "{p:?}");
    assert!(p.iter().any(|p| p.contains("start")), "{p:?}");

    let mut md = sample();
    md.variables[2].value_reference = 1;
    assert!(md
        .check()
        .iter()
        .any(|p| p.contains("share value reference")));

    let mut md = sample();
    md.variables[2].variability = Variability::Continuous;
    assert!(md.check().iter().any(|p| p.contains("not allowed")));

    let mut md = sample();
    md.variables[1].name = "x y".into();
    assert!(md.check().iter().any(|p| p.contains("structured")));
}

#[test]
fn structured_names() {
    for ok in [
        "x",
        "rotor.m",
        "sensor[4].y",
        "a.b[1,2]",
        "der(x)",
        "_a1.b_2[10]",
        "counter.'pre(n)'",
        "counter.'$event1'",
        "der(counter.'$event1')",
        "a.'b.c'.d[2]",
        "'it\\'s'",
    ] {
        assert!(is_structured_name(ok), "{ok}");
    }
    for bad in [
        "", "1x", "a..b", "a[]", "a[x]", "a b", "a.", "a[1", "''", "a.'b", "a.'b'c", "'a'b'",
        "a.$b",
    ] {
        assert!(!is_structured_name(bad), "{bad}");
    }
}

#[test]
fn malformed_xml_is_an_error_not_a_panic() {
    for bad in [
        "",
        "<fmiModelDescription",
        "<other/>",
        "<fmiModelDescription fmiVersion=\"2.0\"/>",
        "<fmiModelDescription fmiVersion=\"2.0\" modelName=\"m\" guid=\"g\"><ModelVariables>",
    ] {
        assert!(ModelDescription::from_xml(bad).is_err(), "{bad:?} accepted");
    }
}

#[test]
fn archive_round_trip_and_layout() {
    let dir = std::env::temp_dir().join(format!("spindle-fmi-archive-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fmu = dir.join("t.fmu");
    let entries = vec![
        Entry::file("modelDescription.xml", sample().to_xml()),
        Entry::executable("binaries/linux64/m.so", vec![0x7f, b'E', b'L', b'F']),
        Entry::file("resources/model.mo", "model M end M;"),
    ];
    archive::pack(&fmu, &entries).unwrap();
    let back = archive::read_all(&fmu).unwrap();
    assert_eq!(back, entries);
    let out = dir.join("x");
    archive::unpack(&fmu, &out).unwrap();
    assert_eq!(
        std::fs::read_to_string(out.join("resources/model.mo")).unwrap(),
        "model M end M;"
    );
    assert!(archive::pack(&dir.join("bad.fmu"), &[Entry::file("../evil", "x")]).is_err());
    assert!(archive::pack(&dir.join("bad.fmu"), &[Entry::file("a\\b", "x")]).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A description whose variables get units through `TypeDefinitions`, with `types`
/// as the `SimpleType`s and `vars` as the `ScalarVariable`s.
fn typed_description(types: &str, vars: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Typed" guid="{{1}}">
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="mm"><BaseUnit m="1" factor="0.001"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <TypeDefinitions>{types}</TypeDefinitions>
  <ModelVariables>{vars}</ModelVariables>
  <ModelStructure/>
</fmiModelDescription>"#
    )
}

const TYPES: &str = r#"
    <SimpleType name="Position" description="a length">
      <Real quantity="Length" unit="m" displayUnit="mm" nominal="0.01"/>
    </SimpleType>
    <SimpleType name="Velocity"><Real unit="m/s"/></SimpleType>
    <SimpleType name="Count"><Integer quantity="Number"/></SimpleType>
    <SimpleType name="Switch"><Boolean/></SimpleType>
    <SimpleType name="Label"><String/></SimpleType>
    <SimpleType name="Mode">
      <Enumeration>
        <Item name="off" value="1"/>
        <Item name="on" value="2" description="running"/>
      </Enumeration>
    </SimpleType>"#;

fn real_unit_and_nominal(md: &ModelDescription, name: &str) -> (Option<String>, Option<f64>) {
    let v = md.variables.iter().find(|v| v.name == name).unwrap();
    match &v.ty {
        VariableType::Real { unit, nominal, .. } => (unit.clone(), *nominal),
        other => panic!("{name} is {other:?}"),
    }
}

#[test]
fn declared_types_give_units_and_nominals_the_variable_does_not_declare() {
    let vars = r#"
    <ScalarVariable name="x" valueReference="0" causality="output"><Real declaredType="Position"/></ScalarVariable>
    <ScalarVariable name="xMm" valueReference="1" causality="output"><Real declaredType="Position" unit="mm" nominal="5"/></ScalarVariable>
    <ScalarVariable name="w" valueReference="2" causality="output"><Real declaredType="Velocity"/></ScalarVariable>
    <ScalarVariable name="plain" valueReference="3" causality="output"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="output"><Integer declaredType="Count"/></ScalarVariable>
    <ScalarVariable name="on" valueReference="0" causality="output"><Boolean declaredType="Switch"/></ScalarVariable>
    <ScalarVariable name="mode" valueReference="1" causality="output"><Enumeration declaredType="Mode"/></ScalarVariable>"#;
    let md = ModelDescription::from_xml(&typed_description(TYPES, vars)).unwrap();
    // The type's unit and nominal where the variable has none; the variable's own win.
    assert_eq!(
        real_unit_and_nominal(&md, "x"),
        (Some("m".into()), Some(0.01))
    );
    assert_eq!(
        real_unit_and_nominal(&md, "xMm"),
        (Some("mm".into()), Some(5.0))
    );
    assert_eq!(real_unit_and_nominal(&md, "w"), (Some("m/s".into()), None));
    assert_eq!(real_unit_and_nominal(&md, "plain"), (None, None));
    let names: Vec<&str> = md
        .type_definitions
        .iter()
        .map(|t| t.name.as_str())
        .collect();
    assert_eq!(
        names,
        ["Position", "Velocity", "Count", "Switch", "Label", "Mode"]
    );
    assert_eq!(
        md.type_definitions[0],
        SimpleType {
            name: "Position".into(),
            description: Some("a length".into()),
            kind: SimpleTypeKind::Real {
                quantity: Some("Length".into()),
                unit: Some("m".into()),
                display_unit: Some("mm".into()),
                nominal: Some(0.01),
            },
        }
    );
    let SimpleTypeKind::Enumeration { items, .. } = &md.type_definitions[5].kind else {
        panic!("Mode is {:?}", md.type_definitions[5].kind);
    };
    assert_eq!(
        items
            .iter()
            .map(|i| (i.name.as_str(), i.value))
            .collect::<Vec<_>>(),
        [("off", 1), ("on", 2)]
    );
    assert_eq!(items[1].description.as_deref(), Some("running"));
    // Written and read back, the types and the effective units are kept.
    assert_eq!(ModelDescription::from_xml(&md.to_xml()).unwrap(), md);
    // The type's unit must be defined like a variable's.
    let undefined = TYPES.replace(r#"unit="m/s""#, r#"unit="furlong""#);
    let md = ModelDescription::from_xml(&typed_description(&undefined, "")).unwrap();
    assert!(
        md.check()
            .iter()
            .any(|p| p == "unit \"furlong\" of type \"Velocity\" is not defined"),
        "{:?}",
        md.check()
    );
}

#[test]
fn an_unknown_or_mismatched_declared_type_is_an_error_naming_variable_and_type() {
    let unknown = r#"<ScalarVariable name="h" valueReference="0" causality="output"><Real declaredType="Height"/></ScalarVariable>"#;
    let err = ModelDescription::from_xml(&typed_description(TYPES, unknown)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "modelDescription.xml: variable \"h\": declaredType \"Height\" is not a SimpleType of TypeDefinitions"
    );
    let mismatched = r#"<ScalarVariable name="h" valueReference="0" causality="output"><Real declaredType="Count"/></ScalarVariable>"#;
    let err = ModelDescription::from_xml(&typed_description(TYPES, mismatched)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "modelDescription.xml: variable \"h\" is Real but its declaredType \"Count\" is Integer"
    );
}

#[test]
fn reference_bouncing_ball_variables_carry_their_declared_types_units() {
    let fmu = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../tests/data/fmus/reference-fmus/BouncingBall.fmu"
    );
    let xml = archive::read_entry(std::path::Path::new(fmu), "modelDescription.xml").unwrap();
    let md = ModelDescription::from_xml(std::str::from_utf8(&xml).unwrap()).unwrap();
    let units: Vec<(&str, Option<&str>)> = md
        .variables
        .iter()
        .map(|v| match &v.ty {
            VariableType::Real { unit, .. } => (v.name.as_str(), unit.as_deref()),
            _ => (v.name.as_str(), None),
        })
        .collect();
    assert_eq!(
        units,
        [
            ("time", None),
            ("h", Some("m")),
            ("der(h)", Some("m/s")),
            ("v", Some("m/s")),
            ("der(v)", Some("m/s2")),
            ("g", Some("m/s2")),
            ("e", None),
            ("v_min", Some("m/s")),
        ]
    );
}
