//! Builds real FMUs for the tests: the C model in `tests/fixtures/lag.c`, compiled with the
//! system C compiler, and packed (or deliberately mis-packed) with the zip crate.

#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

pub const GUID: &str = "{5b3d0c7e-lag-0001}";

/// A scratch folder under cargo's per-target temp dir, unique per name.
pub fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("fmi-import-tests")
        .join(name);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Compiles `lag.c` into a shared library with extra compiler flags.
pub fn compile_lag(name: &str, flags: &[&str]) -> PathBuf {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/lag.c");
    let out = scratch("bin").join(format!("{name}.so"));
    let status = Command::new("cc")
        .args([
            "-shared", "-fPIC", "-O2", "-Wall", "-Wextra", "-Werror", "-o",
        ])
        .arg(&out)
        .arg(&src)
        .args(flags)
        .arg("-lm")
        .status()
        .expect("run cc");
    assert!(status.success(), "cc failed for {name}");
    out
}

/// The standard build, compiled once per test process.
pub fn lag_binary() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| compile_lag("lag", &[]))
}

/// modelDescription.xml for the lag model.
pub fn model_description(guid: &str, fmi_version: &str, model_identifier: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="{fmi_version}" modelName="lag" guid="{guid}" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="{model_identifier}" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="false"/>
  <LogCategories><Category name="logAll"/><Category name="logStatusError"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.1"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input" variability="continuous"><Real start="0" unit="kW"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="1" causality="output" variability="continuous" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="tau" valueReference="2" causality="parameter" variability="fixed"><Real start="2" unit="s"/></ScalarVariable>
    <ScalarVariable name="discard_at" valueReference="3" causality="parameter" variability="tunable"><Real start="1e9" unit="s"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="bias" valueReference="1" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <ScalarVariable name="live_states" valueReference="2" causality="output" variability="discrete"><Integer/></ScalarVariable>
    <ScalarVariable name="on" valueReference="0" causality="input" variability="discrete"><Boolean start="true"/></ScalarVariable>
    <ScalarVariable name="label" valueReference="0" causality="parameter" variability="tunable"><String start="lag"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs><Unknown index="2" dependencies=""/><Unknown index="5" dependencies=""/><Unknown index="7" dependencies=""/></Outputs>
    <InitialUnknowns><Unknown index="5" dependencies=""/><Unknown index="7" dependencies=""/></InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>"#
    )
}

/// Writes a zip archive with the given entries.
pub fn zip_entries(path: &Path, entries: &[(&str, Vec<u8>)]) {
    let file = std::fs::File::create(path).unwrap();
    let mut zip = zip::ZipWriter::new(file);
    for (name, bytes) in entries {
        zip.start_file(*name, zip::write::SimpleFileOptions::default())
            .unwrap();
        zip.write_all(bytes).unwrap();
    }
    zip.finish().unwrap();
}

/// A complete, valid lag FMU written to `<scratch>/<name>.fmu`.
pub fn lag_fmu(name: &str) -> PathBuf {
    let path = scratch("fmu").join(format!("{name}.fmu"));
    let binary = std::fs::read(lag_binary()).unwrap();
    zip_entries(
        &path,
        &[
            (
                "modelDescription.xml",
                model_description(GUID, "2.0", "lag").into_bytes(),
            ),
            ("binaries/linux64/lag.so", binary),
            ("resources/readme.txt", b"lag test FMU".to_vec()),
        ],
    );
    path
}

/// A lag FMU (without resources) whose binary is compiled with extra flags, written to
/// `<scratch>/<name>.fmu`.
pub fn lag_variant_fmu(name: &str, flags: &[&str]) -> PathBuf {
    let path = scratch("fmu").join(format!("{name}.fmu"));
    let bin = compile_lag(&format!("lag-{name}"), flags);
    zip_entries(
        &path,
        &[
            (
                "modelDescription.xml",
                model_description(GUID, "2.0", "lag").into_bytes(),
            ),
            ("binaries/linux64/lag.so", std::fs::read(bin).unwrap()),
        ],
    );
    path
}

/// Resident set size of this process in bytes, from /proc/self/statm (field 2, in pages).
pub fn rss_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap();
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}
