//! Compiles the C shim that turns the FMU's variadic, printf-style logger calls into formatted
//! text for Rust (stable Rust can call C-variadic functions but cannot define one).

fn main() {
    println!("cargo:rerun-if-changed=src/logger_shim.c");
    cc::Build::new()
        .file("src/logger_shim.c")
        .warnings(true)
        .extra_warnings(true)
        .compile("fmi_import_logger_shim");
}
