//! The FMI 2.0 importer does not trust the size an FMU reports for its serialized
//! state: `tests/fmu_import_models/faulty.c` built to report 1 TiB, or to write past the
//! size it reported, is refused with a `CallError` naming the function, and the same
//! FMU built without the defect serializes and restores its state.

use std::path::{Path, PathBuf};
use std::process::Command;

use spindle_fmi::import::Fmu;

/// `faulty.c` built with `-DSTATE_FAULT=<fault>` and packed as `dir/state<fault>.fmu`.
fn faulty_fmu(dir: &Path, fault: u8) -> PathBuf {
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fmu_import_models");
    let id = format!("state{fault}");
    let so = dir.join(format!("{id}.so"));
    let o = Command::new("cc")
        .args([
            "-O2",
            "-shared",
            "-fPIC",
            &format!("-DSTATE_FAULT={fault}"),
            "-o",
        ])
        .arg(&so)
        .arg(models.join("faulty.c"))
        .arg("-lm")
        .output()
        .expect("a C compiler (cc) builds the test FMU");
    assert!(
        o.status.success(),
        "cc: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let xml = std::fs::read_to_string(models.join("faulty.xml"))
        .unwrap()
        .replace("@ID@", &id);
    let fmu = dir.join(format!("{id}.fmu"));
    spindle_fmi::archive::pack(
        &fmu,
        &[
            spindle_fmi::archive::Entry::file("modelDescription.xml", xml.into_bytes()),
            spindle_fmi::archive::Entry::executable(
                &format!("binaries/{}/{id}.so", spindle_fmi::PLATFORM),
                std::fs::read(&so).unwrap(),
            ),
        ],
    )
    .unwrap();
    fmu
}

/// The error (or the state's length) of serializing an initialised instance of the FMU
/// built with `fault`.
fn serialize(dir: &Path, fault: u8) -> Result<usize, String> {
    let f = Fmu::load(&faulty_fmu(dir, fault)).unwrap();
    let s = f.instantiate("lag", false).unwrap();
    s.setup_experiment(None, 0.0, None).unwrap();
    s.enter_initialization_mode().unwrap();
    s.exit_initialization_mode().unwrap();
    let bytes = s.serialize_state().map_err(|e| e.to_string())?;
    s.restore_serialized(&bytes).map_err(|e| e.to_string())?;
    Ok(bytes.len())
}

#[test]
fn serialized_state_sizes_from_the_fmu_are_bounded_and_checked() {
    let dir = std::env::temp_dir().join(format!("spindle-state-bounds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let n = serialize(&dir, 0).expect("the sound FMU serializes its state");
    assert!(n > 0);
    let huge = serialize(&dir, 1).unwrap_err();
    assert!(
        huge.contains("fmi2SerializedFMUstateSize") && huge.contains("1099511627776 bytes"),
        "{huge}"
    );
    let overrun = serialize(&dir, 2).unwrap_err();
    assert!(
        overrun.contains("fmi2SerializeFMUstate") && overrun.contains("wrote past the end"),
        "{overrun}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
