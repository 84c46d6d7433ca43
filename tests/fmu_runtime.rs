//! The runtime driven through its C ABI from Rust (spindle-fmi's libloading importer):
//! the built-in test model's failure path (fmi2Discard), logging without format
//! injection, and FMU states moving between instances.

mod fmu_common;
mod venv_common;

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

#[test]
fn solver_failure_is_a_discard_with_the_last_successful_time() {
    let dir = scratch("runtime-discard");
    let fmu = export(&dir, "osc", &["--builtin-test-model"]);
    let f = Fmu::open(&fmu, &dir.join("osc")).unwrap();
    let s = f.instantiate("osc1", false).unwrap();
    s.setup_experiment(None, 0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    let fail_at = f.vr("test.failAt").unwrap();
    let x = f.vr("x").unwrap();
    s.set_real(&[fail_at], &[0.05]).unwrap();
    let mut t = 0.0;
    for _ in 0..5 {
        assert_eq!(s.do_step(t, 0.01).unwrap(), fmi2Status::fmi2OK);
        t += 0.01;
    }
    let x_ok = s.get_real(&[x]).unwrap()[0];
    assert_eq!(s.do_step_status(t, 0.01), fmi2Status::fmi2Discard);
    let log = s.take_log();
    assert!(
        log.iter().any(|m| m.instance == "osc1"
            && m.category == "logStatusError"
            && m.status == fmi2Status::fmi2Discard
            && m.message.contains("failAt")),
        "{log:?}"
    );
    let cs = s
        .library()
        .and_then(|l| l.cs.as_ref())
        .expect("Co-Simulation functions");
    let mut last = f64::NAN;
    let mut terminated = 0;
    // SAFETY: valid instance and out-pointers.
    unsafe {
        assert_eq!(
            (cs.fmi2GetRealStatus)(s.component(), fmi2LastSuccessfulTime, &mut last),
            fmi2Status::fmi2OK
        );
        assert_eq!(
            (cs.fmi2GetBooleanStatus)(
                s.component(),
                spindle_fmi::types::fmi2Terminated,
                &mut terminated
            ),
            fmi2Status::fmi2OK
        );
    }
    assert!((last - 0.05).abs() < 1e-12, "{last}");
    assert_eq!(terminated, 1);
    // Values at the last successful time are still readable; stepping on is refused.
    assert_eq!(s.get_real(&[x]).unwrap()[0], x_ok);
    assert_eq!(s.do_step_status(last, 0.01), fmi2Status::fmi2Error);
    s.terminate().unwrap();
    // Reset gives a fresh, working instance.
    s.reset().unwrap();
    s.setup_experiment(None, 0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    assert_eq!(s.do_step(0.0, 0.1).unwrap(), fmi2Status::fmi2OK);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn messages_are_passed_as_data_never_as_a_format() {
    let dir = scratch("runtime-format");
    let fmu = export(&dir, "osc", &["--builtin-test-model"]);
    let f = Fmu::open(&fmu, &dir.join("osc")).unwrap();
    let s = f.instantiate("%s%n%x instance", false).unwrap();
    let cat = std::ffi::CString::new("%n%n%s%s").unwrap();
    let cats = [cat.as_ptr()];
    // SAFETY: valid instance and one category string.
    let st = unsafe {
        (s.library()
            .expect("an FMI 2.0 instance")
            .fmi2SetDebugLogging)(s.component(), 1, 1, cats.as_ptr())
    };
    assert_eq!(st, fmi2Status::fmi2Error);
    let log = s.take_log();
    // The runtime logs with the format "%s" and the text as its argument, so the
    // importer's formatting logger shows the category's `%` signs as they are.
    assert!(
        log.iter()
            .any(|m| m.message.contains("\"%n%n%s%s\"") && m.instance == "%s%n%x instance"),
        "{log:?}"
    );
    // Wrong-state call: logged with the instance name and category.
    assert_eq!(s.do_step_status(0.0, 0.1), fmi2Status::fmi2Error);
    let log = s.take_log();
    assert!(
        log.iter()
            .any(|m| m.category == "logStatusError" && m.message.contains("Instantiated")),
        "{log:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn instantiate_refuses_bad_arguments_without_crashing() {
    let dir = scratch("runtime-refuse");
    let fmu = export(&dir, "osc", &["--builtin-test-model"]);
    let f = Fmu::open(&fmu, &dir.join("osc")).unwrap();
    let lib = f.library().expect("an FMI 2.0 binary");
    let name = std::ffi::CString::new("x").unwrap();
    let guid = std::ffi::CString::new(f.description.guid.clone()).unwrap();
    let bad_guid = std::ffi::CString::new("{not-this-one}").unwrap();
    let uri = std::ffi::CString::new(f.resource_uri()).unwrap();
    let nowhere = std::ffi::CString::new("file:///nonexistent/dir/resources").unwrap();
    let cb = spindle_fmi::types::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    use spindle_fmi::types::{fmi2CoSimulation, fmi2ModelExchange};
    // SAFETY: valid strings and callbacks; NULL where the test says so.
    unsafe {
        let ok = (lib.fmi2Instantiate)(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            &cb,
            0,
            0,
        );
        assert!(!ok.is_null());
        (lib.fmi2FreeInstance)(ok);
        let me = (lib.fmi2Instantiate)(
            name.as_ptr(),
            fmi2ModelExchange,
            guid.as_ptr(),
            uri.as_ptr(),
            &cb,
            0,
            0,
        );
        assert!(!me.is_null(), "the FMU offers Model Exchange too");
        (lib.fmi2FreeInstance)(me);
        for (ty, g, u) in [
            (7, guid.as_ptr(), uri.as_ptr()),
            (fmi2CoSimulation, bad_guid.as_ptr(), uri.as_ptr()),
            (fmi2CoSimulation, guid.as_ptr(), nowhere.as_ptr()),
            (fmi2CoSimulation, std::ptr::null(), uri.as_ptr()),
            (fmi2CoSimulation, guid.as_ptr(), std::ptr::null()),
        ] {
            let c = (lib.fmi2Instantiate)(name.as_ptr(), ty, g, u, &cb, 0, 0);
            assert!(c.is_null());
        }
        assert!((lib.fmi2Instantiate)(
            name.as_ptr(),
            fmi2CoSimulation,
            guid.as_ptr(),
            uri.as_ptr(),
            std::ptr::null(),
            0,
            0
        )
        .is_null());
        // NULL components are refused, not dereferenced.
        assert_eq!(
            (lib.cs.as_ref().unwrap().fmi2DoStep)(std::ptr::null_mut(), 0.0, 0.1, 1),
            fmi2Status::fmi2Error
        );
        assert_eq!((lib.fmi2Reset)(std::ptr::null_mut()), fmi2Status::fmi2Error);
        (lib.fmi2FreeInstance)(std::ptr::null_mut());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// `m` set through FMI before initialisation against `m` baked in with `-p`: the same
/// run to 1e-12, and the instance rebuilds from the text it parsed at instantiation
/// (its unpacked `resources/` are gone by then).
#[test]
fn a_model_parameter_set_before_initialisation_equals_the_override() {
    let dir = scratch("runtime-model-parameter");
    let rig_file = model("tests/models/fmu_test_rig.mo");
    let set = rig(&dir);
    let baked = export(&dir, "baked", &[&rig_file, "-p", "m=3.5"]);
    let baked = Fmu::open(&baked, &dir.join("baked")).unwrap();
    let out_set = outputs(&set);
    let out_baked = outputs(&baked);

    let s = set.instantiate("set", false).unwrap();
    std::fs::remove_dir_all(dir.join("rig").join("resources")).unwrap();
    s.set_real(&[set.vr("m").unwrap()], &[3.5]).unwrap();
    let b = baked.instantiate("baked", false).unwrap();
    for i in [&s, &b] {
        i.setup_experiment(None, 0.0, None).unwrap();
        i.enter_initialization_mode().unwrap();
        i.exit_initialization_mode().unwrap();
    }
    assert_eq!(s.get_real(&[set.vr("m").unwrap()]).unwrap(), [3.5]);
    let mut t = 0.0;
    let mut worst = 0.0_f64;
    for _ in 0..200 {
        s.do_step(t, 0.01).unwrap();
        b.do_step(t, 0.01).unwrap();
        t += 0.01;
        let (x, y) = (
            s.get_real(&out_set).unwrap(),
            b.get_real(&out_baked).unwrap(),
        );
        for (p, q) in x.iter().zip(&y) {
            worst = worst.max((p - q).abs());
        }
    }
    assert!(worst <= 1e-12, "largest difference {worst:e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The handles the importer holds are looked up in the runtime's registry, never
/// followed: a freed, foreign or garbage component is refused with fmi2Error, a second
/// free is harmless, and an FMU state is usable only through the instance that made it.
#[test]
fn stale_foreign_and_garbage_handles_are_refused() {
    use spindle_fmi::types::{fmi2CoSimulation, fmi2FMUstate};
    let dir = scratch("runtime-handles");
    let fmu = export(&dir, "osc", &["--builtin-test-model"]);
    let f = Fmu::open(&fmu, &dir.join("osc")).unwrap();
    let lib = f.library().expect("an FMI 2.0 binary");
    let name = std::ffi::CString::new("raw").unwrap();
    let guid = std::ffi::CString::new(f.description.guid.clone()).unwrap();
    let uri = std::ffi::CString::new(f.resource_uri()).unwrap();
    let cb = spindle_fmi::types::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    let instantiate = || {
        // SAFETY: valid strings and callbacks.
        let c = unsafe {
            (lib.fmi2Instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                uri.as_ptr(),
                &cb,
                0,
                0,
            )
        };
        assert!(!c.is_null());
        c
    };
    let mut on_stack = 0u64;
    let foreign = (&mut on_stack as *mut u64).cast::<std::ffi::c_void>();
    let garbage = 0xdead_beef_usize as *mut std::ffi::c_void;
    // SAFETY: the calls the test is about: handles that are not live instances, which
    // the runtime must refuse without reading through them.
    unsafe {
        let freed = instantiate();
        assert_eq!((lib.fmi2Reset)(freed), fmi2Status::fmi2OK);
        (lib.fmi2FreeInstance)(freed);
        let live = instantiate();
        for c in [freed, foreign, garbage, std::ptr::null_mut()] {
            assert_eq!((lib.fmi2Reset)(c), fmi2Status::fmi2Error, "{c:p}");
            assert_eq!(
                (lib.cs.as_ref().unwrap().fmi2DoStep)(c, 0.0, 0.1, 1),
                fmi2Status::fmi2Error,
                "{c:p}"
            );
            (lib.fmi2FreeInstance)(c);
        }
        assert_eq!(on_stack, 0, "nothing was written through a foreign handle");
        assert_eq!(
            (lib.fmi2Reset)(live),
            fmi2Status::fmi2OK,
            "a live instance is unaffected by the refused calls"
        );
        (lib.fmi2FreeInstance)(live);
    }

    let a = f.instantiate("a", false).unwrap();
    let b = f.instantiate("b", false).unwrap();
    for s in [&a, &b] {
        s.setup_experiment(None, 0.0, None).unwrap();
        s.enter_initialization_mode().unwrap();
        s.exit_initialization_mode().unwrap();
    }
    a.do_step(0.0, 0.1).unwrap();
    let mut st: fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instances and out-pointers; the states passed are the test's subject.
    unsafe {
        assert_eq!(
            (lib.fmi2GetFMUstate)(a.component(), &mut st),
            fmi2Status::fmi2OK
        );
        assert!(!st.is_null());
        let mut n = 0usize;
        assert_eq!(
            (lib.fmi2SetFMUstate)(b.component(), st),
            fmi2Status::fmi2Error
        );
        assert_eq!(
            (lib.fmi2SerializedFMUstateSize)(b.component(), st, &mut n),
            fmi2Status::fmi2Error
        );
        let mut copy = st;
        assert_eq!(
            (lib.fmi2FreeFMUstate)(b.component(), &mut copy),
            fmi2Status::fmi2Error
        );
        assert_eq!(copy, st, "a refused free leaves the handle alone");
        assert!(b
            .take_log()
            .iter()
            .any(|m| m.message.contains("was not made by this instance")));
        assert_eq!((lib.fmi2SetFMUstate)(a.component(), st), fmi2Status::fmi2OK);
        let stale = st;
        assert_eq!(
            (lib.fmi2FreeFMUstate)(a.component(), &mut st),
            fmi2Status::fmi2OK
        );
        assert!(st.is_null());
        assert_eq!(
            (lib.fmi2SetFMUstate)(a.component(), stale),
            fmi2Status::fmi2Error,
            "a freed state"
        );
        let mut again = stale;
        assert_eq!(
            (lib.fmi2FreeFMUstate)(a.component(), &mut again),
            fmi2Status::fmi2Error,
            "a second free of a state"
        );
    }

    // Serialized states: the runtime's own bytes move between instances; cut, padded
    // or foreign bytes are refused with a reason.
    let blob = a.serialize_state().unwrap();
    let garbage_bytes: Vec<u8> = (0..blob.len()).map(|i| (i * 37 % 251) as u8).collect();
    for (bytes, why) in [
        (&blob[..blob.len() - 1], "truncated or padded"),
        (&blob[..10], "too few"),
        (&garbage_bytes[..], "not a serialized FMU state"),
    ] {
        let e = b.restore_serialized(bytes).unwrap_err();
        assert!(e.to_string().contains(why), "{why}: {e}");
    }
    b.restore_serialized(&blob).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
