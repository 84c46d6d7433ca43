//! Listing and changing the parameters of a built system, rebuilding the blocks (and,
//! where the structure changes, the whole plan) that a change touches.
//!
//! Invariant: a failed change leaves the system as it was.

use super::*;

impl System {
    /// Every parameter of every instance.
    pub fn parameters(&self) -> Vec<ParamInfo> {
        let mut out = Vec::new();
        for inst in &self.def.instances {
            let specs = inst.lib.map(|t| (t.params)()).unwrap_or_default();
            for (name, value) in &inst.block.params().values {
                let spec = specs.iter().find(|s| s.name == name);
                out.push(ParamInfo {
                    path: format!("{}.{}", inst.name, name),
                    value: value.clone(),
                    unit: spec.map_or(String::new(), |s| s.unit.to_string()),
                    description: spec.map_or(String::new(), |s| s.description.to_string()),
                    tunable: spec.is_some_and(|s| s.tunable),
                    settable: inst.lib.is_some(),
                });
            }
        }
        out
    }

    /// Current parameter values of every instance (for snapshots).
    pub(crate) fn param_values(&self) -> Vec<crate::params::Params> {
        self.def
            .instances
            .iter()
            .map(|i| i.block.params().clone())
            .collect()
    }

    /// Changes one parameter (`instance.parameter`) by rebuilding that block with the new
    /// value; refused for non-tunable (structural) parameters when `running`.
    ///
    /// A change that keeps the block's structure (ports, states, zero crossings,
    /// feedthrough) swaps the block in place. A change of structure is refused while
    /// `running`; otherwise the whole system is re-planned (connections re-checked).
    /// New start values of states take effect at the next [`System::initial_values`].
    pub fn set_parameter(
        &mut self,
        path: &str,
        value: ParamValue,
        running: bool,
    ) -> Result<(), AssemblyError> {
        let Some((inst_name, pname)) = path.rsplit_once('.') else {
            return Err(AssemblyError::UnknownInstance {
                name: path.into(),
                suggestion: None,
            });
        };
        let Some(j) = self.def.instances.iter().position(|i| i.name == inst_name) else {
            return Err(AssemblyError::UnknownInstance {
                name: inst_name.into(),
                suggestion: library::nearest(
                    inst_name,
                    self.def.instances.iter().map(|i| i.name.as_str()),
                ),
            });
        };
        let perr = |m: String| AssemblyError::Parameter {
            instance: inst_name.into(),
            parameter: pname.into(),
            message: m,
        };
        let inst = &self.def.instances[j];
        let Some(ty) = inst.lib else {
            return Err(perr(format!(
                "block type `{}` is not in the library, so its parameters cannot be changed",
                inst.block.type_name()
            )));
        };
        let specs = (ty.params)();
        let Some(spec) = specs.iter().find(|s| s.name == pname) else {
            let msg = match library::nearest(pname, specs.iter().map(|s| s.name)) {
                Some(s) => format!("unknown parameter; did you mean `{s}`?"),
                None => "unknown parameter".into(),
            };
            return Err(perr(msg));
        };
        if running && !spec.tunable {
            return Err(perr(
                "is structural and cannot be changed while the simulation runs".into(),
            ));
        }
        let mut given = inst.block.params().values.clone();
        given.insert(pname.into(), value);
        let block: Arc<dyn Block> = library::instantiate(inst_name, ty, &given)
            .map_err(|mut e| e.swap_remove(0))?
            .into();
        let same = structure(block.as_ref()) == structure(inst.block.as_ref());
        if same {
            self.def.instances[j].block = block;
            let bp = &self.plan.blocks[j];
            for (k, s) in self.def.instances[j].block.states().iter().enumerate() {
                self.plan.x_start[bp.x_off + k] = s.start;
            }
            return Ok(());
        }
        if running {
            return Err(perr(
                "this value changes the block's structure (ports, states or feedthrough), \
                 which is not possible while the simulation runs"
                    .into(),
            ));
        }
        let old = std::mem::replace(&mut self.def.instances[j].block, block);
        let mut errs = self.def.rewire();
        let plan = if errs.is_empty() {
            Plan::new(&self.def)
        } else {
            Err(errs.clone())
        };
        match plan {
            Ok(p) => {
                self.scratch = p.scratch();
                self.plan = p;
                Ok(())
            }
            Err(e) => {
                self.def.instances[j].block = old;
                errs = self.def.rewire();
                debug_assert!(errs.is_empty());
                Err(perr(format!(
                    "the new value breaks the assembly: {}",
                    e.first().map_or(String::new(), |e| e.to_string())
                )))
            }
        }
    }

    /// Replaces an instance's parameter set wholesale (same-structure only; used when
    /// restoring a snapshot).
    pub(crate) fn restore_params(&mut self, all: &[crate::params::Params]) -> Result<(), String> {
        for (j, p) in all.iter().enumerate() {
            let Some(inst) = self.def.instances.get(j) else {
                return Err("snapshot has more instances than the system".into());
            };
            if inst.block.params() == p {
                continue;
            }
            let ty = inst.lib.ok_or("snapshot changes a non-library block")?;
            let block: Arc<dyn Block> = (ty.build)(p).map_err(|e| e.to_string())?.into();
            if structure(block.as_ref()) != structure(inst.block.as_ref()) {
                return Err(format!("snapshot changes the structure of `{}`", inst.name));
            }
            self.def.instances[j].block = block;
        }
        Ok(())
    }
}

/// What must stay equal for a block to be swapped in place.
#[derive(PartialEq)]
pub(super) struct Shape {
    pub(super) inputs: Vec<(String, usize)>,
    pub(super) outputs: Vec<(String, usize)>,
    pub(super) states: usize,
    pub(super) zero_crossings: usize,
    pub(super) feedthrough: Feedthrough,
}

pub(super) fn structure(b: &dyn Block) -> Shape {
    let ports =
        |ps: &[crate::block::PortSpec]| ps.iter().map(|p| (p.name.clone(), p.size)).collect();
    Shape {
        inputs: ports(b.inputs()),
        outputs: ports(b.outputs()),
        states: b.states().len(),
        zero_crossings: b.zero_crossing_count(),
        feedthrough: b.feedthrough(),
    }
}
