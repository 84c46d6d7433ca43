//! Compiles the C side of the FMI 2.0 logger (`src/logger_shim.c`): the variadic
//! `fmi2CallbackLogger` that stable Rust cannot define.

fn main() {
    println!("cargo:rerun-if-changed=src/logger_shim.c");
    cc::Build::new()
        .file("src/logger_shim.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("spindle_fmi_logger_shim");
}
