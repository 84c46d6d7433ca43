//! `spindle-fmi`: the FMI 2.0 and 3.0 file formats and C ABIs, knowing nothing of the
//! physics.
//!
//! - [`types`]: the C types of `fmi2TypesPlatform.h` / `fmi2FunctionTypes.h` and the list
//!   of the 34 Co-Simulation entry points;
//! - [`description`]: `modelDescription.xml` — data model, writer, reader, and the
//!   standard's consistency rules (`InitialUnknowns`, start values, units…);
//! - [`description3_writer`]: the FMI 3.0 `modelDescription.xml` of an export (Float64
//!   and Boolean scalars and arrays), written and checked against the 3.0 rules;
//! - [`archive`]: the FMU zip archive;
//! - [`atomic_file`]: result files written all or nothing;
//! - [`elf`]: what a Linux loader needs of an FMU binary (symbol versions, exports,
//!   debug sections), read without loading it;
//! - [`uri`]: the `fmuResourceLocation` URI ↔ local path;
//! - [`description3`], [`types3`], [`import3`]: FMI 3.0 descriptions (arrays flattened
//!   to scalars), C types and instances, behind the same [`import::Slave`];
//! - [`import`]: loading an FMU safely (checked archive, description, version, binary
//!   and symbols) and driving Co-Simulation and Model Exchange instances;
//! - [`tempdir`]: the private temporary directory an imported FMU is unpacked into.

pub mod archive;
pub mod atomic_file;
pub mod description;
pub mod description3;
pub mod description3_writer;
pub mod elf;
pub mod import;
pub mod import3;
mod slave;
pub mod tempdir;
pub mod types;
pub mod types3;
pub mod uri;

pub use description::ModelDescription;
pub use types::{FMI2_CS_FUNCTIONS, FMI2_ME_FUNCTIONS};
pub use types3::FMI3_FUNCTIONS;

/// The FMI platform folder of binaries for this build (`binaries/<PLATFORM>/`).
pub const PLATFORM: &str = if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
    "linux64"
} else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
    "win64"
} else if cfg!(target_os = "macos") {
    "darwin64"
} else {
    "linux32"
};

/// The FMI 3.0 platform tuple of binaries for this build (`binaries/<PLATFORM3>/`).
pub const PLATFORM3: &str = if cfg!(all(target_os = "linux", target_arch = "x86_64")) {
    "x86_64-linux"
} else if cfg!(all(target_os = "linux", target_arch = "aarch64")) {
    "aarch64-linux"
} else if cfg!(all(target_os = "windows", target_arch = "x86_64")) {
    "x86_64-windows"
} else if cfg!(all(target_os = "macos", target_arch = "aarch64")) {
    "aarch64-darwin"
} else if cfg!(target_os = "macos") {
    "x86_64-darwin"
} else {
    "x86-linux"
};

/// File extension of the FMU binary on this platform.
pub const LIB_EXTENSION: &str = if cfg!(target_os = "windows") {
    "dll"
} else if cfg!(target_os = "macos") {
    "dylib"
} else {
    "so"
};
