//! Reading `modelDescription.xml` (FMI 2.0): the elements the data model holds, each
//! variable's `declaredType` resolved.

use quick_xml::events::Event;
use quick_xml::Reader;

use super::*;

impl ModelDescription {
    /// Gives each variable that names a `declaredType` what it does not declare itself
    /// (a Real's unit and nominal). `declared` holds (variable index, the variable's type
    /// element, the type name). An unknown type, or one of another kind, is an error.
    fn resolve_declared_types(
        &mut self,
        declared: &[(usize, String, String)],
    ) -> Result<(), XmlError> {
        for (index, element, type_name) in declared {
            let Some(v) = self.variables.get(*index) else {
                continue;
            };
            let Some(t) = self.type_definitions.iter().find(|t| &t.name == type_name) else {
                return Err(XmlError(format!(
                    "variable {:?}: declaredType {type_name:?} is not a SimpleType of TypeDefinitions",
                    v.name
                )));
            };
            let same_kind = match element.as_str() {
                "Enumeration" => matches!(t.kind, SimpleTypeKind::Enumeration { .. }),
                e => e == t.kind.element_name(),
            };
            if !same_kind {
                return Err(XmlError(format!(
                    "variable {:?} is {element} but its declaredType {type_name:?} is {}",
                    v.name,
                    t.kind.element_name()
                )));
            }
            if let (
                SimpleTypeKind::Real {
                    unit: type_unit,
                    nominal: type_nominal,
                    ..
                },
                VariableType::Real { unit, nominal, .. },
            ) = (&t.kind, &mut self.variables[*index].ty)
            {
                if unit.is_none() {
                    unit.clone_from(type_unit);
                }
                if nominal.is_none() {
                    *nominal = *type_nominal;
                }
            }
        }
        Ok(())
    }

    /// Reads a `modelDescription.xml` (FMI 2.0).
    pub fn from_xml(text: &str) -> Result<Self, XmlError> {
        let mut reader = Reader::from_str(text);
        reader.config_mut().trim_text(true);
        let mut md = ModelDescription::new("", "");
        let mut seen_root = false;
        let mut stack: Vec<String> = Vec::new();
        let mut current: Option<ScalarVariable> = None;
        let mut current_unit: Option<UnitDefinition> = None;
        let mut current_type: Option<SimpleType> = None;
        // (variable index, its type element, the declaredType), resolved once all is read
        let mut declared: Vec<(usize, String, String)> = Vec::new();
        loop {
            let ev = reader
                .read_event()
                .map_err(|e| XmlError(format!("at byte {}: {e}", reader.buffer_position())))?;
            let (e, empty) = match ev {
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(_) => {
                    let tag = stack.pop().unwrap_or_default();
                    match tag.as_str() {
                        "ScalarVariable" => {
                            if let Some(v) = current.take() {
                                md.variables.push(v);
                            }
                        }
                        "Unit" => {
                            if let Some(u) = current_unit.take() {
                                md.unit_definitions.push(u);
                            }
                        }
                        "SimpleType" => {
                            if let Some(t) = current_type.take() {
                                md.type_definitions.push(t);
                            }
                        }
                        _ => {}
                    }
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let tag: String = AsRef::<str>::as_ref(&e.name()).to_string();
            let mut attrs = HashMap::new();
            for a in e.attributes() {
                let a = a.map_err(|x| XmlError(format!("bad attribute in <{tag}>: {x}")))?;
                let k: String = AsRef::<str>::as_ref(&a.key).to_string();
                let v = a
                    .normalized_value(quick_xml::XmlVersion::Implicit1_0)
                    .map_err(|x| XmlError(format!("bad attribute value in <{tag}>: {x}")))?
                    .into_owned();
                attrs.insert(k, v);
            }
            let get = |k: &str| attrs.get(k).cloned();
            let req = |k: &str| {
                attrs
                    .get(k)
                    .cloned()
                    .ok_or_else(|| XmlError(format!("<{tag}> lacks the attribute {k}")))
            };
            let flag = |k: &str| -> Result<bool, XmlError> {
                attrs.get(k).map(|v| parse_bool(v)).unwrap_or(Ok(false))
            };
            let parent = stack.last().map(String::as_str).unwrap_or("");
            match (parent, tag.as_str()) {
                ("", "fmiModelDescription") => {
                    seen_root = true;
                    md.fmi_version = req("fmiVersion")?;
                    md.model_name = req("modelName")?;
                    md.guid = req("guid")?;
                    md.description = get("description");
                    md.author = get("author");
                    md.version = get("version");
                    md.generation_tool = get("generationTool");
                    md.generation_date_and_time = get("generationDateAndTime");
                    md.variable_naming_convention =
                        get("variableNamingConvention").unwrap_or_else(|| "flat".into());
                    md.number_of_event_indicators = get("numberOfEventIndicators")
                        .map(|s| {
                            s.parse()
                                .map_err(|_| XmlError("bad numberOfEventIndicators".into()))
                        })
                        .transpose()?
                        .unwrap_or(0);
                }
                ("fmiModelDescription", "CoSimulation") => {
                    md.co_simulation = Some(CoSimulation {
                        model_identifier: req("modelIdentifier")?,
                        needs_execution_tool: flag("needsExecutionTool")?,
                        can_handle_variable_communication_step_size: flag(
                            "canHandleVariableCommunicationStepSize",
                        )?,
                        can_interpolate_inputs: flag("canInterpolateInputs")?,
                        max_output_derivative_order: get("maxOutputDerivativeOrder")
                            .map(|s| {
                                s.parse()
                                    .map_err(|_| XmlError("bad maxOutputDerivativeOrder".into()))
                            })
                            .transpose()?
                            .unwrap_or(0),
                        can_run_asynchronuously: flag("canRunAsynchronuously")?,
                        can_be_instantiated_only_once_per_process: flag(
                            "canBeInstantiatedOnlyOncePerProcess",
                        )?,
                        can_not_use_memory_management_functions: flag(
                            "canNotUseMemoryManagementFunctions",
                        )?,
                        can_get_and_set_fmu_state: flag("canGetAndSetFMUstate")?,
                        can_serialize_fmu_state: flag("canSerializeFMUstate")?,
                        provides_directional_derivative: flag("providesDirectionalDerivative")?,
                    });
                }
                ("fmiModelDescription", "ModelExchange") => {
                    md.model_exchange = Some(ModelExchange {
                        model_identifier: req("modelIdentifier")?,
                        needs_execution_tool: flag("needsExecutionTool")?,
                        completed_integrator_step_not_needed: flag(
                            "completedIntegratorStepNotNeeded",
                        )?,
                        can_be_instantiated_only_once_per_process: flag(
                            "canBeInstantiatedOnlyOncePerProcess",
                        )?,
                        can_not_use_memory_management_functions: flag(
                            "canNotUseMemoryManagementFunctions",
                        )?,
                        can_get_and_set_fmu_state: flag("canGetAndSetFMUstate")?,
                        can_serialize_fmu_state: flag("canSerializeFMUstate")?,
                        provides_directional_derivative: flag("providesDirectionalDerivative")?,
                    });
                }
                ("UnitDefinitions", "Unit") => {
                    current_unit = Some(UnitDefinition {
                        name: req("name")?,
                        base: [0; 8],
                        factor: 1.0,
                        offset: 0.0,
                    });
                }
                ("Unit", "BaseUnit") => {
                    if let Some(u) = current_unit.as_mut() {
                        for (i, n) in BASE_UNIT_NAMES.iter().enumerate() {
                            if let Some(x) = attrs.get(*n) {
                                u.base[i] = x
                                    .parse()
                                    .map_err(|_| XmlError(format!("bad BaseUnit {n}=\"{x}\"")))?;
                            }
                        }
                        if let Some(f) = attrs.get("factor") {
                            u.factor = parse_real(f)?;
                        }
                        if let Some(o) = attrs.get("offset") {
                            u.offset = parse_real(o)?;
                        }
                    }
                }
                ("TypeDefinitions", "SimpleType") => {
                    current_type = Some(SimpleType {
                        name: req("name")?,
                        description: get("description"),
                        kind: SimpleTypeKind::String,
                    });
                }
                ("SimpleType", kind) => {
                    if let Some(t) = current_type.as_mut() {
                        t.kind = match kind {
                            "Real" => SimpleTypeKind::Real {
                                quantity: get("quantity"),
                                unit: get("unit"),
                                display_unit: get("displayUnit"),
                                nominal: get("nominal").map(|s| parse_real(&s)).transpose()?,
                            },
                            "Integer" => SimpleTypeKind::Integer {
                                quantity: get("quantity"),
                            },
                            "Boolean" => SimpleTypeKind::Boolean,
                            "String" => SimpleTypeKind::String,
                            "Enumeration" => SimpleTypeKind::Enumeration {
                                quantity: get("quantity"),
                                items: Vec::new(),
                            },
                            other => {
                                return Err(XmlError(format!(
                                    "SimpleType {:?}: unknown type element <{other}>",
                                    t.name
                                )))
                            }
                        };
                    }
                }
                ("Enumeration", "Item") => {
                    if let Some(SimpleType {
                        kind: SimpleTypeKind::Enumeration { items, .. },
                        ..
                    }) = current_type.as_mut()
                    {
                        let name = req("name")?;
                        let value = req("value")?.trim().parse().map_err(|_| {
                            XmlError(format!("Item {name:?}: value is not an integer"))
                        })?;
                        items.push(EnumerationItem {
                            name,
                            value,
                            description: get("description"),
                        });
                    }
                }
                ("LogCategories", "Category") => {
                    md.log_categories
                        .push((req("name")?, get("description").unwrap_or_default()));
                }
                ("fmiModelDescription", "DefaultExperiment") => {
                    let r = |k: &str| attrs.get(k).map(|s| parse_real(s)).transpose();
                    md.default_experiment = Some(DefaultExperiment {
                        start_time: r("startTime")?,
                        stop_time: r("stopTime")?,
                        tolerance: r("tolerance")?,
                        step_size: r("stepSize")?,
                    });
                }
                ("ModelVariables", "ScalarVariable") => {
                    let name = req("name")?;
                    let causality = match get("causality") {
                        Some(c) => Causality::parse(&c)
                            .ok_or_else(|| XmlError(format!("{name}: bad causality {c:?}")))?,
                        None => Causality::Local,
                    };
                    let variability = match get("variability") {
                        Some(c) => Variability::parse(&c)
                            .ok_or_else(|| XmlError(format!("{name}: bad variability {c:?}")))?,
                        None => Variability::Continuous,
                    };
                    let initial = match get("initial") {
                        Some(c) => Some(
                            Initial::parse(&c)
                                .ok_or_else(|| XmlError(format!("{name}: bad initial {c:?}")))?,
                        ),
                        None => None,
                    };
                    let value_reference = req("valueReference")?
                        .parse()
                        .map_err(|_| XmlError(format!("{name}: bad valueReference")))?;
                    current = Some(ScalarVariable {
                        name,
                        value_reference,
                        description: get("description"),
                        causality,
                        variability,
                        initial,
                        ty: VariableType::String { start: None },
                    });
                }
                ("ScalarVariable", ty) => {
                    if let (Some(t), true) = (get("declaredType"), current.is_some()) {
                        declared.push((md.variables.len(), ty.to_string(), t));
                    }
                    if let Some(v) = current.as_mut() {
                        v.ty = match ty {
                            "Real" => VariableType::Real {
                                unit: get("unit"),
                                start: get("start").map(|s| parse_real(&s)).transpose()?,
                                derivative: get("derivative")
                                    .map(|s| {
                                        s.parse().map_err(|_| XmlError("bad derivative".into()))
                                    })
                                    .transpose()?,
                                nominal: get("nominal").map(|s| parse_real(&s)).transpose()?,
                            },
                            "Integer" | "Enumeration" => VariableType::Integer {
                                start: get("start")
                                    .map(|s| {
                                        s.parse().map_err(|_| XmlError("bad Integer start".into()))
                                    })
                                    .transpose()?,
                            },
                            "Boolean" => VariableType::Boolean {
                                start: get("start").map(|s| parse_bool(&s)).transpose()?,
                            },
                            "String" => VariableType::String {
                                start: get("start"),
                            },
                            _ => v.ty.clone(),
                        };
                    }
                }
                ("Outputs" | "Derivatives" | "InitialUnknowns", "Unknown") => {
                    let index = req("index")?
                        .parse()
                        .map_err(|_| XmlError("bad Unknown index".into()))?;
                    let dependencies = get("dependencies")
                        .map(|s| {
                            s.split_whitespace()
                                .map(|x| x.parse().map_err(|_| XmlError("bad dependencies".into())))
                                .collect::<Result<Vec<usize>, _>>()
                        })
                        .transpose()?;
                    let dependencies_kind = get("dependenciesKind")
                        .map(|s| s.split_whitespace().map(String::from).collect());
                    let u = Unknown {
                        index,
                        dependencies,
                        dependencies_kind,
                    };
                    match parent {
                        "Outputs" => md.outputs.push(u),
                        "Derivatives" => md.derivatives.push(u),
                        _ => md.initial_unknowns.push(u),
                    }
                }
                _ => {}
            }
            if !empty {
                stack.push(tag);
            }
        }
        if !seen_root {
            return Err(XmlError("no <fmiModelDescription> element".into()));
        }
        if !stack.is_empty() {
            return Err(XmlError(format!("unclosed <{}>", stack.join("> <"))));
        }
        md.resolve_declared_types(&declared)?;
        Ok(md)
    }
}
