//! The runtime library and the binary inside an exported FMU export all 34 FMI 2.0
//! Co-Simulation functions and the 10 that only Model Exchange has (checked with
//! libloading), the packed FMU has the standard
//! layout, and the shipped binary loads on glibc 2.17 and carries no debug information
//! (read from its ELF dynamic symbol table and section headers).

mod fmu_common;
mod venv_common;

use fmu_common::*;
use spindle_fmi::import::{missing_symbols, Fmu2Library};
use spindle_fmi::{FMI2_CS_FUNCTIONS, FMI2_ME_FUNCTIONS};

#[test]
fn runtime_library_exports_all_44_functions() {
    assert_eq!(FMI2_CS_FUNCTIONS.len(), 34);
    assert_eq!(FMI2_ME_FUNCTIONS.len(), 10);
    let lib = runtime_lib();
    assert_eq!(
        missing_symbols(&lib).unwrap(),
        Vec::<&str>::new(),
        "{}",
        lib.display()
    );
    // Resolving both interfaces fails on the first symbol missing.
    let l = Fmu2Library::open_for(&lib, true, true).unwrap();
    assert!(l.cs.is_some() && l.me.is_some());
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
    assert_eq!(
        md.model_exchange.as_ref().unwrap().model_identifier,
        "Rig_1"
    );
    assert_eq!(md.check(), Vec::<String>::new());

    let unpacked = dir.join("unpacked");
    spindle_fmi::archive::unpack(&fmu, &unpacked).unwrap();
    let so = unpacked.join("binaries/linux64/Rig_1.so");
    assert_eq!(missing_symbols(&so).unwrap(), Vec::<&str>::new());
    // The packed binary is a runtime library, byte for byte: the portable build or,
    // where it is missing or outdated, this build's own.
    let packed = std::fs::read(&so).unwrap();
    assert!(
        packed == std::fs::read(runtime_lib()).unwrap()
            || std::fs::read(portable_runtime_lib()).is_ok_and(|p| p == packed),
        "the packed binary is neither runtime library"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn shipped_binary_needs_at_most_glibc_2_17_and_carries_no_debug_information() {
    let dir = scratch("portable");
    let out = dir.join("Rig.fmu");
    let o = spindle(&[
        "export",
        &model("tests/models/fmu_test_rig.mo"),
        "-o",
        out.to_str().unwrap(),
        "--check",
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "export --check failed:\n{stderr}");
    if stderr.contains("packing this build's own runtime") {
        // No current portable build: export must say so and how to make one; CI
        // (which sets REQUIRE_PORTABLE_ENV after building it) fails here.
        assert!(
            stderr.contains(
                "cargo zigbuild --profile fmu --lib --target x86_64-unknown-linux-gnu.2.17"
            ),
            "{stderr}"
        );
        assert!(
            std::env::var_os(REQUIRE_PORTABLE_ENV).is_none(),
            "{REQUIRE_PORTABLE_ENV} is set but the portable FMU runtime {} is missing or outdated:\n{stderr}",
            portable_runtime_lib().display()
        );
        eprintln!(
            "note: portable FMU runtime not built; only the fallback warning was checked:\n{stderr}"
        );
        let _ = std::fs::remove_dir_all(&dir);
        return;
    }
    let so = spindle_fmi::archive::read_entry(&out, "binaries/linux64/Rig.so").unwrap();
    let info = spindle_fmi::elf::inspect(&so).unwrap();
    let glibc: Vec<&str> = info
        .needed_versions
        .iter()
        .filter(|(_, v)| v.starts_with("GLIBC_"))
        .map(|(_, v)| v.as_str())
        .collect();
    assert!(
        !glibc.is_empty(),
        "no versioned glibc symbol read: {info:?}"
    );
    for v in &glibc {
        let n = spindle_fmi::elf::glibc_version(v);
        assert!(
            n.as_ref().is_none_or(|n| *n <= vec![2, 17]),
            "the binary needs {v} (above glibc 2.17): {glibc:?}"
        );
    }
    assert_eq!(info.debug_sections(), Vec::<&str>::new());
    for f in FMI2_CS_FUNCTIONS.iter().chain(&FMI2_ME_FUNCTIONS) {
        assert!(
            info.exported_functions.iter().any(|e| e == f),
            "{f} not exported"
        );
    }
    // Cross-check the ELF reader with the loader: the same binary loads and has all 34.
    let unpacked = dir.join("so");
    spindle_fmi::archive::unpack(&out, &unpacked).unwrap();
    assert_eq!(
        missing_symbols(&unpacked.join("binaries/linux64/Rig.so")).unwrap(),
        Vec::<&str>::new()
    );
    assert!(stderr.contains("passed, 0 warnings"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn elf_reader_sees_the_glibc_versions_and_debug_sections_of_the_local_build() {
    // This build's own library is linked against this machine's glibc (2.17 or later)
    // and keeps line tables: the reader must see both, and every FMI export.
    let info = spindle_fmi::elf::inspect(&std::fs::read(runtime_lib()).unwrap()).unwrap();
    let (max, name) = info.max_glibc().expect("versioned glibc symbols");
    assert!(max >= vec![2, 17], "{name}");
    assert!(
        info.needed_versions
            .iter()
            .any(|(lib, _)| lib.starts_with("libc.so")),
        "{:?}",
        info.needed_versions
    );
    assert!(info.debug_sections().contains(&".debug_line"));
    for f in FMI2_CS_FUNCTIONS.iter().chain(&FMI2_ME_FUNCTIONS) {
        assert!(
            info.exported_functions.iter().any(|e| e == f),
            "{f} not exported"
        );
    }
}
