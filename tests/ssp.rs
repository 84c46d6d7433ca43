//! SSP packages: a netlist of three FMU blocks (sine → gain → integrator, FMUs Spindle
//! exports here) written by `spindle export --ssp`, run back by `spindle simulate x.ssp`
//! (bit for bit the netlist's run: the same blocks on the same master), read by
//! `spindle ssp info`, run by fmpy's SSP support (equal to rounding of the time grid, and
//! within the FMI cross-check band); a hand-written SSP 2.0 description of the same
//! system with an inline parameter set, and the package unpacked as a bare `.ssd`, run
//! the same; hostile and wrong packages are refused with the file, line and column.

mod fmu_common;
mod venv_common;

use std::io::Write;
use std::path::{Path, PathBuf};

use fmu_common::{export, read_csv, run_fmpy, scratch, spindle, spindle_ok, WORKSPACE};
use spindle::xcheck::acceptance::{accept, Signals};

const STEP: f64 = 0.01;

/// A scratch directory with the FMUs of the chain and the chain exported as `chain.ssp`.
fn setup(test: &str) -> PathBuf {
    let dir = scratch(&format!("ssp-{test}"));
    for (folder, file) in [
        ("tests/models/fmu_block", "SineSource.mo"),
        ("tests/models/fmu_block", "Accumulator.mo"),
        ("tests/models/ssp", "Gain.mo"),
        ("tests/models/ssp", "ChainFmus.mo"),
    ] {
        std::fs::copy(Path::new(WORKSPACE).join(folder).join(file), dir.join(file)).unwrap();
    }
    for name in ["SineSource", "Accumulator", "Gain"] {
        let model = dir.join(format!("{name}.mo"));
        export(&dir, name, &[model.to_str().unwrap()]);
    }
    let ssp = dir.join("chain.ssp");
    let o = spindle_ok(&[
        "export",
        "--ssp",
        ssp.to_str().unwrap(),
        dir.join("ChainFmus.mo").to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("3 components, 3 FMUs, 3 connections, 1 parameter values"),
        "{stderr}"
    );
    assert!(
        stderr.contains("--interval 0.01"),
        "the step is named: {stderr}"
    );
    dir
}

fn run(dir: &Path, file: &Path, out: &str) -> PathBuf {
    let csv = dir.join(out);
    spindle_ok(&[
        "simulate",
        file.to_str().unwrap(),
        "--interval",
        "0.01",
        "--out",
        csv.to_str().unwrap(),
    ]);
    csv
}

#[test]
fn exported_package_runs_bit_for_bit_like_the_netlist() {
    let dir = setup("roundtrip");
    let native = run(&dir, &dir.join("ChainFmus.mo"), "native.csv");
    let package = run(&dir, &dir.join("chain.ssp"), "package.csv");
    let (header, rows) = read_csv(&native);
    assert_eq!(header, ["time", "src.y", "gain.y", "acc.y", "y"]);
    assert_eq!(rows.len(), 101);
    // the gain of 3 arrived through the parameter set: gain.y = 3·src.y one step late
    assert_eq!(rows[2][2], 3.0 * rows[1][1]);
    assert!(rows[100][4] > 0.0, "the integral moves");
    assert_eq!(
        std::fs::read(&native).unwrap(),
        std::fs::read(&package).unwrap(),
        "the package's run is the netlist's, bit for bit"
    );
}

#[test]
fn ssp_info_lists_components_connectors_connections_and_bindings() {
    let dir = setup("info");
    let o = spindle_ok(&["ssp", "info", dir.join("chain.ssp").to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    for expected in [
        "SSP 1.0 system structure `ChainFmus`",
        "default experiment: start 0 s, stop 1 s",
        "gain: FMU resources/Gain.fmu (implementation CoSimulation)",
        "gain.k                       parameter",
        "src.y -> gain.u",
        "acc.y -> y",
        "gain.k = 3  (resources/parameters.ssv)",
    ] {
        assert!(out.contains(expected), "missing {expected:?} in\n{out}");
    }
}

/// `y` at each time of a result CSV.
fn column(csv: &Path, name: &str) -> Vec<(f64, f64)> {
    let (header, rows) = read_csv(csv);
    let k = header.iter().position(|h| h == name).expect(name);
    rows.iter().map(|r| (r[0], r[k])).collect()
}

#[test]
fn fmpy_runs_the_exported_package_like_spindle() {
    let dir = setup("fmpy");
    let ours = run(&dir, &dir.join("chain.ssp"), "spindle.csv");
    let theirs = dir.join("fmpy.csv");
    let o = run_fmpy(
        "ssp.py",
        &[
            dir.join("chain.ssp").to_str().unwrap(),
            theirs.to_str().unwrap(),
            "1",
            &STEP.to_string(),
        ],
    );
    assert!(
        o.status.success(),
        "fmpy: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    // fmpy steps Jacobi like Spindle's master, from zero inputs (the chain's outputs are
    // zero at t = 0 too): the same numbers, except that its clock adds the step up
    // (t += h) where Spindle's is t0 + k·h, so the sine is taken at times a few ulp
    // apart: 1.3e-14 at most measured (gain.y), far below 1e-12.
    for name in ["src.y", "gain.y", "acc.y", "y"] {
        let a = column(&ours, name);
        let b = column(&theirs, name);
        let worst = fmu_common::worst_at_shared_times(&a, &b, 1e-9, |x, y| (x - y).abs());
        println!("{name}: largest difference {worst:.3e}");
        assert!(worst < 1e-12, "{name}: {worst}");
    }
    let signals = |csv: &Path| {
        let (header, rows) = read_csv(csv);
        Signals {
            time: rows.iter().map(|r| r[0]).collect(),
            columns: ["src.y", "gain.y", "y"]
                .iter()
                .map(|n| {
                    let k = header.iter().position(|h| h == n).unwrap();
                    (n.to_string(), rows.iter().map(|r| r[k]).collect())
                })
                .collect(),
        }
    };
    // fmpy's first row is at t = h: judged from there, as the cross-check does
    let fraction = accept(&signals(&ours), &signals(&theirs), STEP, 1.0).expect("within the band");
    assert!(fraction <= 0.0, "no outliers: {fraction}");
}

/// The chain as an SSP 2.0 description written by hand: namespaces of SSP 2.0, other
/// prefixes, the gain bound inline in its own unit-less parameter set with a prefix.
const SSD_2_0: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<d:SystemStructureDescription xmlns:d="http://ssp-standard.org/SSP2/SystemStructureDescription"
    xmlns:c="http://ssp-standard.org/SSP2/SystemStructureCommon"
    xmlns:v="http://ssp-standard.org/SSP2/SystemStructureParameterValues" version="2.0" name="Chain2">
  <d:System name="ChainFmus">
    <d:Connectors>
      <d:Connector name="y" kind="output"><c:Float64/></d:Connector>
    </d:Connectors>
    <d:Elements>
      <d:Component name="src" source="resources/SineSource.fmu">
        <d:Connectors><d:Connector name="y" kind="output"><c:Float64/></d:Connector></d:Connectors>
      </d:Component>
      <d:Component name="gain" source="resources/Gain.fmu">
        <d:Connectors>
          <d:Connector name="u" kind="input"><c:Float64/></d:Connector>
          <d:Connector name="y" kind="output"><c:Float64/></d:Connector>
          <d:Connector name="k" kind="parameter"><c:Float64/></d:Connector>
        </d:Connectors>
        <d:ParameterBindings>
          <d:ParameterBinding prefix="G1.">
            <d:ParameterValues>
              <v:ParameterSet version="2.0" name="gains">
                <v:Parameters><v:Parameter name="G1.k"><v:Float64 value="3"/></v:Parameter></v:Parameters>
              </v:ParameterSet>
            </d:ParameterValues>
          </d:ParameterBinding>
        </d:ParameterBindings>
      </d:Component>
      <d:Component name="acc" source="resources/Accumulator.fmu">
        <d:Connectors>
          <d:Connector name="u" kind="input"><c:Float64/></d:Connector>
          <d:Connector name="y" kind="output"><c:Float64/></d:Connector>
        </d:Connectors>
      </d:Component>
    </d:Elements>
    <d:Connections>
      <d:Connection startElement="src" startConnector="y" endElement="gain" endConnector="u"/>
      <d:Connection startElement="gain" startConnector="y" endElement="acc" endConnector="u"/>
      <d:Connection startElement="acc" startConnector="y" endConnector="y"/>
    </d:Connections>
  </d:System>
  <d:DefaultExperiment startTime="0" stopTime="1"/>
</d:SystemStructureDescription>
"#;

/// The FMUs of the exported package, as (name inside it, bytes).
fn fmus(dir: &Path) -> Vec<(String, Vec<u8>)> {
    ["SineSource", "Gain", "Accumulator"]
        .iter()
        .map(|n| {
            (
                format!("resources/{n}.fmu"),
                std::fs::read(dir.join(format!("{n}.fmu"))).unwrap(),
            )
        })
        .collect()
}

/// A package of `ssd` and the chain's FMUs (and `extra` entries), written with the zip
/// crate directly so that any entry name can be given.
fn package(dir: &Path, name: &str, ssd: &str, extra: &[(&str, &[u8])]) -> PathBuf {
    let path = dir.join(name);
    let mut z = zip::ZipWriter::new(std::fs::File::create(&path).unwrap());
    let options = zip::write::SimpleFileOptions::default();
    z.start_file("SystemStructure.ssd", options).unwrap();
    z.write_all(ssd.as_bytes()).unwrap();
    for (entry, bytes) in fmus(dir) {
        z.start_file(entry, options).unwrap();
        z.write_all(&bytes).unwrap();
    }
    for (entry, bytes) in extra {
        z.start_file(*entry, options).unwrap();
        z.write_all(bytes).unwrap();
    }
    z.finish().unwrap();
    path
}

#[test]
fn ssp_2_0_and_a_bare_ssd_run_like_the_exported_package() {
    let dir = setup("ssp2");
    let reference = std::fs::read(run(&dir, &dir.join("chain.ssp"), "exported.csv")).unwrap();
    let v2 = package(&dir, "chain2.ssp", SSD_2_0, &[]);
    assert_eq!(std::fs::read(run(&dir, &v2, "v2.csv")).unwrap(), reference);
    // the gain given as 6 in a unit of one half (exact in binary), defined by the parameter set
    let halves = SSD_2_0
        .replace(
            "<v:Float64 value=\"3\"/>",
            "<v:Float64 value=\"6\" unit=\"half\"/>",
        )
        .replace(
            "</v:Parameters>\n",
            "</v:Parameters>\n                <v:Units><c:Unit name=\"half\"><c:BaseUnit factor=\"0.5\"/></c:Unit></v:Units>\n",
        );
    assert!(halves.contains("<v:Units>") && halves.contains("unit=\"half\""));
    let converted = package(&dir, "halves.ssp", &halves, &[]);
    assert_eq!(
        std::fs::read(run(&dir, &converted, "halves.csv")).unwrap(),
        reference
    );
    // the exported package unpacked: its SystemStructure.ssd next to resources/
    let bare = dir.join("bare");
    spindle_fmi::archive::unpack(&dir.join("chain.ssp"), &bare).unwrap();
    let ssd = bare.join("SystemStructure.ssd");
    assert_eq!(
        std::fs::read(run(&dir, &ssd, "bare.csv")).unwrap(),
        reference
    );
}

/// Runs `spindle simulate` on a package that must be refused; its standard error.
fn refused(file: &Path) -> String {
    let o = spindle(&[
        "simulate",
        file.to_str().unwrap(),
        "--out",
        file.with_extension("csv").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    assert!(!file.with_extension("csv").exists(), "no result written");
    err
}

#[test]
fn hostile_and_wrong_packages_are_refused_with_file_line_and_column() {
    let dir = setup("hostile");
    // zip-slip: an entry climbing out of the unpack directory
    let slip = package(&dir, "slip.ssp", SSD_2_0, &[("../../evil.txt", b"x")]);
    let err = refused(&slip);
    assert!(
        err.contains("slip.ssp: refused as an SSP package: entry \"../../evil.txt\""),
        "{err}"
    );
    // a component whose FMU is not in the package
    let missing = package(
        &dir,
        "missing.ssp",
        &SSD_2_0.replace("resources/Gain.fmu", "resources/Gian.fmu"),
        &[],
    );
    let err = refused(&missing);
    assert!(
        err.contains("SystemStructure.ssd:13:7: source \"resources/Gian.fmu\": the package has no file resources/Gian.fmu"),
        "{err}"
    );
    // a source leaving the package
    let outside = package(
        &dir,
        "outside.ssp",
        &SSD_2_0.replace("resources/Gain.fmu", "../Gain.fmu"),
        &[],
    );
    assert!(refused(&outside)
        .contains("SystemStructure.ssd:13:7: source \"../Gain.fmu\": `..` leaves the package"));
    // malformed XML: at the end tag that does not match the open one
    let broken = package(
        &dir,
        "broken.ssp",
        &SSD_2_0.replace(
            "<c:Float64/></d:Connector></d:Connectors>\n      </d:Component>",
            "<c:Float64/></d:Connector>\n      </d:Component>",
        ),
        &[],
    );
    let err = refused(&broken);
    assert!(
        err.contains("SystemStructure.ssd:12:7: malformed XML: ill-formed document: expected `</d:Connectors>`"),
        "{err}"
    );
    // an unknown connector on a connection, with the nearest name
    let unknown = package(
        &dir,
        "unknown.ssp",
        &SSD_2_0.replace(
            "endElement=\"gain\" endConnector=\"u\"",
            "endElement=\"gain\" endConnector=\"uu\"",
        ),
        &[],
    );
    let err = refused(&unknown);
    assert!(
        err.contains("SystemStructure.ssd:37:7: connection src.y → gain.uu: component `gain` has no connector `uu` (did you mean `u`?)"),
        "{err}"
    );
    // connected connectors whose units differ in their BaseUnit exponents
    let units = SSD_2_0
        .replace(
            "<d:Connector name=\"y\" kind=\"output\"><c:Float64/></d:Connector></d:Connectors>\n      </d:Component>\n      <d:Component name=\"gain\"",
            "<d:Connector name=\"y\" kind=\"output\"><c:Float64 unit=\"m\"/></d:Connector></d:Connectors>\n      </d:Component>\n      <d:Component name=\"gain\"",
        )
        .replace(
            "<d:Connector name=\"u\" kind=\"input\"><c:Float64/></d:Connector>\n          <d:Connector name=\"y\" kind=\"output\"><c:Float64/></d:Connector>\n          <d:Connector name=\"k\"",
            "<d:Connector name=\"u\" kind=\"input\"><c:Float64 unit=\"speed\"/></d:Connector>\n          <d:Connector name=\"y\" kind=\"output\"><c:Float64/></d:Connector>\n          <d:Connector name=\"k\"",
        )
        .replace(
            "  <d:DefaultExperiment",
            "  <d:Units><c:Unit name=\"speed\"><c:BaseUnit m=\"1\" s=\"-1\"/></c:Unit></d:Units>\n  <d:DefaultExperiment",
        );
    assert!(units.contains("unit=\"speed\""));
    let mismatch = package(&dir, "mismatch.ssp", &units, &[]);
    let err = refused(&mismatch);
    assert!(
        err.contains("SystemStructure.ssd:37:7: connection src.y → gain.u: unit `m` (m=1) does not match unit `speed` (m=1 s=-1)"),
        "{err}"
    );
    // unsupported features are refused by name
    let dictionary = package(
        &dir,
        "dict.ssp",
        &SSD_2_0.replace(
            "    <d:Connections>",
            "    <d:SignalDictionaries/>\n    <d:Connections>",
        ),
        &[],
    );
    assert!(refused(&dictionary)
        .contains("ssd:SignalDictionaries (signal dictionaries, ssb:) are not supported"));
    let nested = package(
        &dir,
        "nested.ssp",
        &SSD_2_0.replace(
            "<d:Elements>",
            "<d:Elements>\n      <d:System name=\"inner\"/>",
        ),
        &[],
    );
    assert!(refused(&nested).contains("the nested ssd:System `inner` is not supported"));
    let sub = package(
        &dir,
        "sub.ssp",
        &SSD_2_0.replace(
            "<d:Component name=\"src\"",
            "<d:Component name=\"src\" type=\"application/x-ssp-package\"",
        ),
        &[],
    );
    assert!(
        refused(&sub).contains("component `src` has type \"application/x-ssp-package\": only FMUs")
    );
    // an FMU parameter the FMU does not have: the language's error, at the parameter
    let param = package(
        &dir,
        "param.ssp",
        &SSD_2_0.replace("name=\"G1.k\"", "name=\"G1.kk\""),
        &[],
    );
    let err = refused(&param);
    assert!(err.contains("SystemStructure.ssd"), "{err}");
    assert!(err.contains("the FMU has no variable `kk`"), "{err}");
}

#[test]
fn a_native_block_in_the_netlist_is_refused_by_the_ssp_export() {
    let dir = setup("native");
    let model = dir.join("Mixed.mo");
    std::fs::write(
        &model,
        "model Mixed \"an FMU and a native gain\"\n  Fmi.CoSimulation src(fmu = \"SineSource.fmu\", communicationStep = 0.01) \"sine\";\n  Blocks.Math.Gain twice(k = 2) \"native\";\n  output Real y \"2·sine\";\nequation\n  connect(src.y, twice.u);\n  connect(twice.y, y);\nend Mixed;\n",
    )
    .unwrap();
    let out = dir.join("mixed.ssp");
    let o = spindle(&[
        "export",
        "--ssp",
        out.to_str().unwrap(),
        model.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains(
            "an SSP holds FMU blocks only; this block is native: `twice` (Blocks.Math.Gain)"
        ),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
}
