//! The runtime library and the binary inside an exported FMU export all 34 FMI 2.0
//! Co-Simulation functions (checked with libloading), and the packed FMU has the
//! standard layout.

mod fmu_common;

use fmu_common::*;
use spindle_fmi::import::{missing_symbols, Fmu2Library};
use spindle_fmi::FMI2_CS_FUNCTIONS;

#[test]
fn runtime_library_exports_all_34_functions() {
    assert_eq!(FMI2_CS_FUNCTIONS.len(), 34);
    let lib = runtime_lib();
    assert_eq!(
        missing_symbols(&lib).unwrap(),
        Vec::<&str>::new(),
        "{}",
        lib.display()
    );
    let l = Fmu2Library::open(&lib).unwrap();
    assert_eq!(l.version(), "2.0");
    // SAFETY: returns a static C string.
    let platform = unsafe { std::ffi::CStr::from_ptr((l.fmi2GetTypesPlatform)()) };
    assert_eq!(platform.to_str().unwrap(), "default");
}

#[test]
fn exported_fmu_has_the_standard_layout_and_a_complete_binary() {
    let dir = scratch("symbols");
    let fmu = export(&dir, "Rig_1", &[&model("tests/models/fmu_test_rig.mo")]);
    let entries = spindle_fmi::archive::read_all(&fmu).unwrap();
    let names: Vec<&str> = entries.iter().map(|e| e.path.as_str()).collect();
    for want in [
        "modelDescription.xml",
        "binaries/linux64/Rig_1.so",
        "resources/spindle.json",
        "resources/model/fmu_test_rig.mo",
        "documentation/index.html",
    ] {
        assert!(names.contains(&want), "{want} missing from {names:?}");
    }
    assert!(names.iter().all(|n| !n.contains('\\')));
    let md =
        spindle_fmi::ModelDescription::from_xml(std::str::from_utf8(&entries[0].data).unwrap())
            .unwrap();
    assert_eq!(md.co_simulation.as_ref().unwrap().model_identifier, "Rig_1");
    assert_eq!(md.check(), Vec::<String>::new());

    let unpacked = dir.join("unpacked");
    spindle_fmi::archive::unpack(&fmu, &unpacked).unwrap();
    let so = unpacked.join("binaries/linux64/Rig_1.so");
    assert_eq!(missing_symbols(&so).unwrap(), Vec::<&str>::new());
    // The packed binary is the runtime, byte for byte.
    assert_eq!(
        std::fs::read(&so).unwrap(),
        std::fs::read(runtime_lib()).unwrap()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
