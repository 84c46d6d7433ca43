//! Writing `modelDescription.xml` (FMI 2.0) with quick-xml, indented UTF-8.

use std::io::Cursor;

use quick_xml::events::{BytesDecl, BytesStart, Event};
use quick_xml::Writer;

use super::*;

impl ModelDescription {
    /// Writes the XML document (UTF-8, indented).
    pub fn to_xml(&self) -> String {
        let mut w = Writer::new_with_indent(Cursor::new(Vec::new()), b' ', 2);
        self.write(&mut w)
            .expect("writing XML into memory cannot fail");
        String::from_utf8(w.into_inner().into_inner()).expect("quick-xml writes UTF-8")
    }

    fn write(&self, w: &mut Writer<Cursor<Vec<u8>>>) -> std::io::Result<()> {
        w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
        let mut root = BytesStart::new("fmiModelDescription");
        root.push_attribute(("fmiVersion", self.fmi_version.as_str()));
        root.push_attribute(("modelName", self.model_name.as_str()));
        root.push_attribute(("guid", self.guid.as_str()));
        let opt = [
            ("description", &self.description),
            ("author", &self.author),
            ("version", &self.version),
            ("generationTool", &self.generation_tool),
            ("generationDateAndTime", &self.generation_date_and_time),
        ];
        for (k, v) in opt {
            if let Some(v) = v {
                root.push_attribute((k, v.as_str()));
            }
        }
        root.push_attribute((
            "variableNamingConvention",
            self.variable_naming_convention.as_str(),
        ));
        let nei = self.number_of_event_indicators.to_string();
        root.push_attribute(("numberOfEventIndicators", nei.as_str()));
        w.write_event(Event::Start(root))?;

        if let Some(me) = &self.model_exchange {
            let mut e = BytesStart::new("ModelExchange");
            e.push_attribute(("modelIdentifier", me.model_identifier.as_str()));
            e.push_attribute(("needsExecutionTool", b(me.needs_execution_tool)));
            e.push_attribute((
                "completedIntegratorStepNotNeeded",
                b(me.completed_integrator_step_not_needed),
            ));
            e.push_attribute((
                "canBeInstantiatedOnlyOncePerProcess",
                b(me.can_be_instantiated_only_once_per_process),
            ));
            e.push_attribute((
                "canNotUseMemoryManagementFunctions",
                b(me.can_not_use_memory_management_functions),
            ));
            e.push_attribute(("canGetAndSetFMUstate", b(me.can_get_and_set_fmu_state)));
            e.push_attribute(("canSerializeFMUstate", b(me.can_serialize_fmu_state)));
            e.push_attribute((
                "providesDirectionalDerivative",
                b(me.provides_directional_derivative),
            ));
            w.write_event(Event::Empty(e))?;
        }

        if let Some(cs) = &self.co_simulation {
            let mut e = BytesStart::new("CoSimulation");
            e.push_attribute(("modelIdentifier", cs.model_identifier.as_str()));
            e.push_attribute(("needsExecutionTool", b(cs.needs_execution_tool)));
            e.push_attribute((
                "canHandleVariableCommunicationStepSize",
                b(cs.can_handle_variable_communication_step_size),
            ));
            e.push_attribute(("canInterpolateInputs", b(cs.can_interpolate_inputs)));
            let mo = cs.max_output_derivative_order.to_string();
            e.push_attribute(("maxOutputDerivativeOrder", mo.as_str()));
            e.push_attribute(("canRunAsynchronuously", b(cs.can_run_asynchronuously)));
            e.push_attribute((
                "canBeInstantiatedOnlyOncePerProcess",
                b(cs.can_be_instantiated_only_once_per_process),
            ));
            e.push_attribute((
                "canNotUseMemoryManagementFunctions",
                b(cs.can_not_use_memory_management_functions),
            ));
            e.push_attribute(("canGetAndSetFMUstate", b(cs.can_get_and_set_fmu_state)));
            e.push_attribute(("canSerializeFMUstate", b(cs.can_serialize_fmu_state)));
            e.push_attribute((
                "providesDirectionalDerivative",
                b(cs.provides_directional_derivative),
            ));
            w.write_event(Event::Empty(e))?;
        }

        if !self.unit_definitions.is_empty() {
            w.write_event(Event::Start(BytesStart::new("UnitDefinitions")))?;
            for u in &self.unit_definitions {
                let mut e = BytesStart::new("Unit");
                e.push_attribute(("name", u.name.as_str()));
                w.write_event(Event::Start(e))?;
                let mut bu = BytesStart::new("BaseUnit");
                let exps: Vec<String> = u.base.iter().map(|x| x.to_string()).collect();
                for (name, (x, s)) in BASE_UNIT_NAMES.iter().zip(u.base.iter().zip(&exps)) {
                    if *x != 0 {
                        bu.push_attribute((*name, s.as_str()));
                    }
                }
                let f = format_real(u.factor);
                let o = format_real(u.offset);
                if u.factor != 1.0 {
                    bu.push_attribute(("factor", f.as_str()));
                }
                if u.offset != 0.0 {
                    bu.push_attribute(("offset", o.as_str()));
                }
                w.write_event(Event::Empty(bu))?;
                w.write_event(Event::End(quick_xml::events::BytesEnd::new("Unit")))?;
            }
            w.write_event(Event::End(quick_xml::events::BytesEnd::new(
                "UnitDefinitions",
            )))?;
        }

        self.write_type_definitions(w)?;

        if !self.log_categories.is_empty() {
            w.write_event(Event::Start(BytesStart::new("LogCategories")))?;
            for (name, desc) in &self.log_categories {
                let mut e = BytesStart::new("Category");
                e.push_attribute(("name", name.as_str()));
                e.push_attribute(("description", desc.as_str()));
                w.write_event(Event::Empty(e))?;
            }
            w.write_event(Event::End(quick_xml::events::BytesEnd::new(
                "LogCategories",
            )))?;
        }

        if let Some(de) = &self.default_experiment {
            let mut e = BytesStart::new("DefaultExperiment");
            let vals = [
                ("startTime", de.start_time),
                ("stopTime", de.stop_time),
                ("tolerance", de.tolerance),
                ("stepSize", de.step_size),
            ];
            let strs: Vec<(&str, String)> = vals
                .iter()
                .filter_map(|(k, v)| v.map(|v| (*k, format_real(v))))
                .collect();
            for (k, v) in &strs {
                e.push_attribute((*k, v.as_str()));
            }
            w.write_event(Event::Empty(e))?;
        }

        w.write_event(Event::Start(BytesStart::new("ModelVariables")))?;
        for v in &self.variables {
            let mut e = BytesStart::new("ScalarVariable");
            e.push_attribute(("name", v.name.as_str()));
            let vr = v.value_reference.to_string();
            e.push_attribute(("valueReference", vr.as_str()));
            if let Some(d) = &v.description {
                e.push_attribute(("description", d.as_str()));
            }
            e.push_attribute(("causality", v.causality.as_str()));
            e.push_attribute(("variability", v.variability.as_str()));
            if let Some(i) = v.initial {
                e.push_attribute(("initial", i.as_str()));
            }
            w.write_event(Event::Start(e))?;
            let mut t = BytesStart::new(v.ty.type_name());
            match &v.ty {
                VariableType::Real {
                    unit,
                    start,
                    derivative,
                    nominal,
                } => {
                    if let Some(u) = unit {
                        t.push_attribute(("unit", u.as_str()));
                    }
                    if let Some(n) = nominal {
                        t.push_attribute(("nominal", format_real(*n).as_str()));
                    }
                    if let Some(s) = start {
                        t.push_attribute(("start", format_real(*s).as_str()));
                    }
                    if let Some(d) = derivative {
                        t.push_attribute(("derivative", d.to_string().as_str()));
                    }
                }
                VariableType::Integer { start } => {
                    if let Some(s) = start {
                        t.push_attribute(("start", s.to_string().as_str()));
                    }
                }
                VariableType::Boolean { start } => {
                    if let Some(s) = start {
                        t.push_attribute(("start", b(*s)));
                    }
                }
                VariableType::String { start } => {
                    if let Some(s) = start {
                        t.push_attribute(("start", s.as_str()));
                    }
                }
            }
            w.write_event(Event::Empty(t))?;
            w.write_event(Event::End(quick_xml::events::BytesEnd::new(
                "ScalarVariable",
            )))?;
        }
        w.write_event(Event::End(quick_xml::events::BytesEnd::new(
            "ModelVariables",
        )))?;

        w.write_event(Event::Start(BytesStart::new("ModelStructure")))?;
        for (list, tag) in [
            (&self.outputs, "Outputs"),
            (&self.derivatives, "Derivatives"),
            (&self.initial_unknowns, "InitialUnknowns"),
        ] {
            if list.is_empty() {
                continue;
            }
            w.write_event(Event::Start(BytesStart::new(tag)))?;
            for u in list.iter() {
                let mut e = BytesStart::new("Unknown");
                e.push_attribute(("index", u.index.to_string().as_str()));
                if let Some(d) = &u.dependencies {
                    e.push_attribute(("dependencies", join_indices(d).as_str()));
                }
                if let Some(k) = &u.dependencies_kind {
                    e.push_attribute(("dependenciesKind", k.join(" ").as_str()));
                }
                w.write_event(Event::Empty(e))?;
            }
            w.write_event(Event::End(quick_xml::events::BytesEnd::new(tag)))?;
        }
        w.write_event(Event::End(quick_xml::events::BytesEnd::new(
            "ModelStructure",
        )))?;
        w.write_event(Event::End(quick_xml::events::BytesEnd::new(
            "fmiModelDescription",
        )))?;
        Ok(())
    }

    fn write_type_definitions(&self, w: &mut Writer<Cursor<Vec<u8>>>) -> std::io::Result<()> {
        if self.type_definitions.is_empty() {
            return Ok(());
        }
        w.write_event(Event::Start(BytesStart::new("TypeDefinitions")))?;
        for t in &self.type_definitions {
            let mut e = BytesStart::new("SimpleType");
            e.push_attribute(("name", t.name.as_str()));
            if let Some(d) = &t.description {
                e.push_attribute(("description", d.as_str()));
            }
            w.write_event(Event::Start(e))?;
            let mut k = BytesStart::new(t.kind.element_name());
            match &t.kind {
                SimpleTypeKind::Real {
                    quantity,
                    unit,
                    display_unit,
                    nominal,
                } => {
                    push(&mut k, "quantity", quantity);
                    push(&mut k, "unit", unit);
                    push(&mut k, "displayUnit", display_unit);
                    push(&mut k, "nominal", &nominal.map(format_real));
                    w.write_event(Event::Empty(k))?;
                }
                SimpleTypeKind::Integer { quantity } => {
                    push(&mut k, "quantity", quantity);
                    w.write_event(Event::Empty(k))?;
                }
                SimpleTypeKind::Boolean | SimpleTypeKind::String => {
                    w.write_event(Event::Empty(k))?;
                }
                SimpleTypeKind::Enumeration { quantity, items } => {
                    push(&mut k, "quantity", quantity);
                    w.write_event(Event::Start(k))?;
                    for item in items {
                        let mut e = BytesStart::new("Item");
                        e.push_attribute(("name", item.name.as_str()));
                        e.push_attribute(("value", item.value.to_string().as_str()));
                        push(&mut e, "description", &item.description);
                        w.write_event(Event::Empty(e))?;
                    }
                    w.write_event(Event::End(quick_xml::events::BytesEnd::new("Enumeration")))?;
                }
            }
            w.write_event(Event::End(quick_xml::events::BytesEnd::new("SimpleType")))?;
        }
        w.write_event(Event::End(quick_xml::events::BytesEnd::new(
            "TypeDefinitions",
        )))
    }
}
