//! The runtime driven through its C ABI from Rust (spindle-fmi's libloading importer):
//! the built-in test model's failure path (fmi2Discard), logging without format
//! injection, and FMU states moving between instances.

mod fmu_common;

use fmu_common::*;
use spindle_fmi::import::Fmu;
use spindle_fmi::types::{fmi2LastSuccessfulTime, fmi2Status};

fn rig(dir: &std::path::Path) -> Fmu {
    let fmu = export(dir, "rig", &[&model("tests/models/fmu_test_rig.mo")]);
    Fmu::open(&fmu, &dir.join("rig")).unwrap()
}

fn outputs(f: &Fmu) -> Vec<u32> {
    ["x", "v", "xf"].iter().map(|n| f.vr(n).unwrap()).collect()
}

#[test]
fn state_restored_into_a_fresh_instance_repeats_bit_for_bit() {
    let dir = scratch("runtime-state");
    let f = rig(&dir);
    let out = outputs(&f);
    let s = f.instantiate("s", false).unwrap();
    s.setup_experiment(None, 0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    let mut t = 0.0;
    for _ in 0..40 {
        s.do_step(t, 0.01).unwrap();
        t += 0.01;
        s.get_real(&out).unwrap();
    }
    let blob = s.serialize_state().unwrap();
    let t_snap = t;
    let mut first = Vec::new();
    for _ in 0..60 {
        s.do_step(t, 0.01).unwrap();
        t += 0.01;
        first.push(s.get_real(&out).unwrap());
    }
    let o = f.instantiate("o", false).unwrap();
    o.setup_experiment(None, 0.0, None).unwrap();
    o.enter_initialization_mode().unwrap();
    o.exit_initialization_mode().unwrap();
    o.restore_serialized(&blob).unwrap();
    let mut t = t_snap;
    let mut again = Vec::new();
    for _ in 0..60 {
        o.do_step(t, 0.01).unwrap();
        t += 0.01;
        again.push(o.get_real(&out).unwrap());
    }
    let d = first.iter().zip(&again).position(|(a, b)| a != b);
    assert_eq!(d, None, "{:?}", d.map(|i| (&first[i], &again[i])));
    let _ = std::fs::remove_dir_all(&dir);
}
