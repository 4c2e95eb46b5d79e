//! Packaging: the three `.fmu` archives, `ScaraClosedLoop.ssp` of the three, and
//! `ScaraClosedLoop.fmu`, the same closed loop as one FMU.
//!
//! Each FMU holds `modelDescription.xml`, `binaries/<platform>/<modelIdentifier><ext>`
//! (the build target's: [`platform`] is `linux64`, `win64` or `darwin64`, the extension
//! `.so`, `.dll` or `.dylib`) and `resources/start_values.toml`, with forward slashes. Every archive is written to a
//! temporary file in the output directory and renamed into place only once all of them
//! are complete, so an error leaves no half-written archive behind.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use scara_models::RobotParams;
use serde::Serialize;
use zip::write::SimpleFileOptions;

use crate::description::model_description;
use crate::error::FmuError;
use crate::model::FmuModel;
use crate::models::{ClosedLoopFmu, ControllerFmu, PlantFmu, ReferenceFmu};
use crate::start_values;
use crate::variables::Causality;

/// Stop time written into the `DefaultExperiment` of each FMU and of the SSP (s): the
/// paper's 10 s sinusoid.
pub const DEFAULT_STOP_TIME: f64 = 10.0;

/// Name of the closed-loop system archive.
pub const SSP_NAME: &str = "ScaraClosedLoop.ssp";

/// The model identifiers, in the order the closed loop steps them.
pub const MODEL_IDENTIFIERS: [&str; 3] = [
    ReferenceFmu::MODEL_IDENTIFIER,
    ControllerFmu::MODEL_IDENTIFIER,
    PlantFmu::MODEL_IDENTIFIER,
];

/// What [`build_fmus`] wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Packaged {
    /// The `.fmu` files, in [`MODEL_IDENTIFIERS`] order.
    pub fmus: Vec<PathBuf>,
    /// The `.ssp` file.
    pub ssp: PathBuf,
    /// `ScaraClosedLoop.fmu`.
    pub closed_loop: PathBuf,
}

/// The plant with `robot` as its true parameters.
pub fn plant_model(robot: &RobotParams) -> PlantFmu {
    let mut m = PlantFmu::default();
    m.plant.robot = *robot;
    m
}

/// The controller with `robot` as its nominal model.
pub fn controller_model(robot: &RobotParams) -> ControllerFmu {
    let mut m = ControllerFmu::default();
    m.pd.model.robot = *robot;
    m
}

/// The closed loop with `robot` as the plant's true parameters and the controller's
/// nominal model (one set of parameters there).
pub fn closed_loop_model(robot: &RobotParams) -> ClosedLoopFmu {
    let mut m = ClosedLoopFmu::default();
    m.plant.plant.robot = *robot;
    m.start(0.0);
    m
}

/// The FMI 2.0 platform folder of the build target (`binaries/<platform>/`): `linux64`,
/// `win64`, `darwin64` (or the 32-bit `linux32`, `win32`) from the target's operating
/// system and pointer width. On a system FMI 2.0 names no folder for, the folder is the
/// system's name (`std::env::consts::OS`), which no importer looks for.
pub fn platform() -> &'static str {
    const BITS64: bool = cfg!(target_pointer_width = "64");
    if cfg!(target_os = "linux") {
        if BITS64 {
            "linux64"
        } else {
            "linux32"
        }
    } else if cfg!(target_os = "windows") {
        if BITS64 {
            "win64"
        } else {
            "win32"
        }
    } else if cfg!(target_os = "macos") {
        "darwin64"
    } else {
        std::env::consts::OS
    }
}

/// The file name of a model's shared library in the FMU (`<id>.so`, `<id>.dll`,
/// `<id>.dylib`).
pub fn binary_name(model_identifier: &str) -> String {
    format!("{model_identifier}{}", std::env::consts::DLL_SUFFIX)
}

/// Where a model's shared library is in a cargo target directory (`lib<id>.so`,
/// `<id>.dll` or `lib<id>.dylib`, beside the executables where `cargo build` puts it, or
/// in `deps/` where a build of the tests that depend on it leaves it), or in a directory
/// of already renamed binaries ([`binary_name`]).
pub fn find_library(lib_dir: &Path, model_identifier: &str) -> Result<PathBuf, FmuError> {
    let cargo_name = format!(
        "{}{model_identifier}{}",
        std::env::consts::DLL_PREFIX,
        std::env::consts::DLL_SUFFIX
    );
    for path in [
        lib_dir.join(&cargo_name),
        lib_dir.join(binary_name(model_identifier)),
        lib_dir.join("deps").join(&cargo_name),
    ] {
        if path.is_file() {
            return Ok(path);
        }
    }
    Err(FmuError::Io {
        path: lib_dir.join(&cargo_name).display().to_string(),
        message: "the FMU binary is missing; build it with `cargo build --release --workspace`"
            .to_owned(),
    })
}

/// Write `ScaraPlant.fmu`, `ScaraController.fmu`, `ScaraReference.fmu`,
/// `ScaraClosedLoop.ssp` and `ScaraClosedLoop.fmu` into `out_dir` (created if needed). `robot` gives the start
/// values of the plant's parameters and of the controller's nominal model; the binaries
/// come from `lib_dir` (the cargo target directory, e.g. `target/release`).
pub fn build_fmus(
    out_dir: &Path,
    robot: &RobotParams,
    lib_dir: &Path,
) -> Result<Packaged, FmuError> {
    build_fmus_with_gains(out_dir, robot, None, lib_dir)
}

/// [`build_fmus`], with the controller's gains (NRC's ρ, γ, ε and the `S`, `P`, `D` of
/// MPD and NRC) as start values in place of the paper's where `gains` is given; its
/// nominal model is ignored (`robot` is the model).
pub fn build_fmus_with_gains(
    out_dir: &Path,
    robot: &RobotParams,
    gains: Option<&scara_models::RobustController>,
    lib_dir: &Path,
) -> Result<Packaged, FmuError> {
    let mut controller = controller_model(robot);
    let mut loop_model = closed_loop_model(robot);
    if let Some(g) = gains {
        g.validate().map_err(|e| FmuError::StartValues {
            file: "controller gains".to_owned(),
            message: e.to_string(),
        })?;
        // The controller FMU and the closed loop's controller alike.
        for c in [&mut controller, &mut loop_model.controller] {
            (c.rho, c.gamma, c.epsilon) = (g.rho, g.gamma, g.epsilon);
            (c.pd.s, c.pd.p, c.pd.d) = (g.pd.s, g.pd.p, g.pd.d);
        }
        loop_model.start(0.0);
    }
    robot.validate().map_err(|e| FmuError::StartValues {
        file: "robot parameters".to_owned(),
        message: e.to_string(),
    })?;
    // Build every archive in memory first: a missing binary then leaves nothing on disk,
    // not even the output folder.
    let archives = [
        fmu_archive(&ReferenceFmu::default(), lib_dir)?,
        fmu_archive(&controller, lib_dir)?,
        fmu_archive(&plant_model(robot), lib_dir)?,
    ];
    let closed_loop = fmu_archive(&loop_model, lib_dir)?;
    std::fs::create_dir_all(out_dir).map_err(|e| FmuError::io(out_dir, e))?;
    let mut staged = Staged::default();
    let result = (|| {
        let mut fmus = Vec::new();
        for (id, bytes) in MODEL_IDENTIFIERS.iter().zip(&archives) {
            fmus.push(staged.write(out_dir, &format!("{id}.fmu"), bytes)?);
        }
        let ssp = ssp_archive(&archives)?;
        let ssp = staged.write(out_dir, SSP_NAME, &ssp)?;
        let closed_loop = staged.write(
            out_dir,
            &format!("{}.fmu", ClosedLoopFmu::MODEL_IDENTIFIER),
            &closed_loop,
        )?;
        Ok(Packaged {
            fmus,
            ssp,
            closed_loop,
        })
    })();
    match result {
        Ok(p) => {
            staged.commit()?;
            Ok(p)
        }
        Err(e) => {
            staged.discard();
            Err(e)
        }
    }
}

/// Files written under temporary names, renamed together at the end.
#[derive(Default)]
pub(crate) struct Staged {
    files: Vec<(PathBuf, PathBuf)>,
}

impl Staged {
    pub(crate) fn write(
        &mut self,
        dir: &Path,
        name: &str,
        bytes: &[u8],
    ) -> Result<PathBuf, FmuError> {
        let target = dir.join(name);
        let temp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
        self.files.push((temp.clone(), target.clone()));
        let mut f = File::create(&temp).map_err(|e| FmuError::io(&temp, e))?;
        f.write_all(bytes).map_err(|e| FmuError::io(&temp, e))?;
        f.sync_all().map_err(|e| FmuError::io(&temp, e))?;
        Ok(target)
    }

    pub(crate) fn commit(&mut self) -> Result<(), FmuError> {
        for (temp, target) in std::mem::take(&mut self.files) {
            std::fs::rename(&temp, &target).map_err(|e| FmuError::io(&target, e))?;
        }
        Ok(())
    }

    pub(crate) fn discard(&mut self) {
        for (temp, _) in std::mem::take(&mut self.files) {
            let _ = std::fs::remove_file(temp);
        }
    }
}

fn zip_error(what: &str, e: impl std::fmt::Display) -> FmuError {
    FmuError::Io {
        path: what.to_owned(),
        message: e.to_string(),
    }
}

/// A zip archive of `(path, bytes)` entries, in memory.
fn zip_archive(name: &str, entries: &[(String, Vec<u8>)]) -> Result<Vec<u8>, FmuError> {
    let mut zip = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    for (path, bytes) in entries {
        debug_assert!(!path.contains('\\'));
        zip.start_file(path.as_str(), options)
            .map_err(|e| zip_error(name, e))?;
        zip.write_all(bytes).map_err(|e| zip_error(name, e))?;
    }
    Ok(zip.finish().map_err(|e| zip_error(name, e))?.into_inner())
}

/// The `.fmu` archive of `model`, its binary taken from `lib_dir`.
pub fn fmu_archive<M: FmuModel>(model: &M, lib_dir: &Path) -> Result<Vec<u8>, FmuError> {
    let id = M::MODEL_IDENTIFIER;
    let library = find_library(lib_dir, id)?;
    let binary = std::fs::read(&library).map_err(|e| FmuError::io(&library, e))?;
    zip_archive(
        &format!("{id}.fmu"),
        &[
            (
                "modelDescription.xml".to_owned(),
                model_description(model, DEFAULT_STOP_TIME).into_bytes(),
            ),
            (
                format!("binaries/{}/{}", platform(), binary_name(id)),
                binary,
            ),
            (
                format!("resources/{}", start_values::FILE_NAME),
                start_values::to_toml(model).into_bytes(),
            ),
        ],
    )
}

#[derive(Serialize)]
#[serde(rename = "ssd:SystemStructureDescription")]
struct Ssd {
    #[serde(rename = "@xmlns:ssd")]
    xmlns_ssd: &'static str,
    #[serde(rename = "@xmlns:ssc")]
    xmlns_ssc: &'static str,
    #[serde(rename = "@version")]
    version: &'static str,
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "ssd:System")]
    system: System,
    #[serde(rename = "ssd:DefaultExperiment")]
    default_experiment: SsdExperiment,
}

#[derive(Serialize)]
struct System {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@description")]
    description: &'static str,
    #[serde(rename = "ssd:Elements")]
    elements: Elements,
    #[serde(rename = "ssd:Connections")]
    connections: Connections,
}

#[derive(Serialize)]
struct Elements {
    #[serde(rename = "ssd:Component")]
    components: Vec<Component>,
}

#[derive(Serialize)]
struct Component {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@type")]
    kind: &'static str,
    #[serde(rename = "@source")]
    source: String,
    #[serde(rename = "ssd:Connectors")]
    connectors: Connectors,
}

#[derive(Serialize)]
struct Connectors {
    #[serde(rename = "ssd:Connector")]
    connectors: Vec<Connector>,
}

#[derive(Serialize)]
struct Connector {
    #[serde(rename = "@name")]
    name: &'static str,
    #[serde(rename = "@kind")]
    kind: &'static str,
    #[serde(rename = "ssc:Real")]
    real: (),
}

#[derive(Serialize)]
struct Connections {
    #[serde(rename = "ssd:Connection")]
    connections: Vec<Connection>,
}

#[derive(Serialize)]
struct Connection {
    #[serde(rename = "@startElement")]
    start_element: &'static str,
    #[serde(rename = "@startConnector")]
    start_connector: &'static str,
    #[serde(rename = "@endElement")]
    end_element: &'static str,
    #[serde(rename = "@endConnector")]
    end_connector: &'static str,
}

#[derive(Serialize)]
struct SsdExperiment {
    #[serde(rename = "@startTime")]
    start_time: f64,
    #[serde(rename = "@stopTime")]
    stop_time: f64,
}

/// The SSD component of a model: its inputs and outputs as connectors.
fn component<M: FmuModel>(name: &'static str) -> Component {
    let connectors = M::table()
        .variables()
        .filter_map(|v| match v.causality {
            Causality::Input => Some(("input", v.name)),
            Causality::Output => Some(("output", v.name)),
            _ => None,
        })
        .map(|(kind, name)| Connector {
            name,
            kind,
            real: (),
        })
        .collect();
    Component {
        name,
        kind: "application/x-fmu-sharedlibrary",
        source: format!("resources/{}.fmu", M::MODEL_IDENTIFIER),
        connectors: Connectors { connectors },
    }
}

/// `SystemStructure.ssd`: reference → controller ⇄ plant, every output of one wired to
/// the input of the same name of the other.
pub fn system_structure() -> String {
    let components = vec![
        component::<ReferenceFmu>("reference"),
        component::<ControllerFmu>("controller"),
        component::<PlantFmu>("plant"),
    ];
    let mut connections = Vec::new();
    for (from, to) in [
        ("reference", "controller"),
        ("plant", "controller"),
        ("controller", "plant"),
    ] {
        let find = |n: &str| {
            components
                .iter()
                .find(|c| c.name == n)
                .expect("component listed above")
        };
        let (a, b) = (find(from), find(to));
        for out in a
            .connectors
            .connectors
            .iter()
            .filter(|c| c.kind == "output")
        {
            if b.connectors
                .connectors
                .iter()
                .any(|c| c.kind == "input" && c.name == out.name)
            {
                connections.push(Connection {
                    start_element: a.name,
                    start_connector: out.name,
                    end_element: b.name,
                    end_connector: out.name,
                });
            }
        }
    }
    let ssd = Ssd {
        xmlns_ssd: "http://ssp-standard.org/SSP1/SystemStructureDescription",
        xmlns_ssc: "http://ssp-standard.org/SSP1/SystemStructureCommon",
        version: "1.0",
        name: "ScaraClosedLoop",
        system: System {
            name: "ScaraClosedLoop",
            description: "SCARA closed loop: reference -> controller <-> plant",
            elements: Elements { components },
            connections: Connections { connections },
        },
        default_experiment: SsdExperiment {
            start_time: 0.0,
            stop_time: DEFAULT_STOP_TIME,
        },
    };
    let mut xml = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
    let mut ser = quick_xml::se::Serializer::new(&mut xml);
    ser.indent(' ', 2);
    ssd.serialize(ser)
        .expect("the SSD structs always serialize");
    xml.push('\n');
    xml
}

/// The `.ssp` archive: `SystemStructure.ssd` and the three FMUs under `resources/`.
fn ssp_archive(fmus: &[Vec<u8>; 3]) -> Result<Vec<u8>, FmuError> {
    let mut entries = vec![(
        "SystemStructure.ssd".to_owned(),
        system_structure().into_bytes(),
    )];
    for (id, bytes) in MODEL_IDENTIFIERS.iter().zip(fmus) {
        entries.push((format!("resources/{id}.fmu"), bytes.clone()));
    }
    zip_archive(SSP_NAME, &entries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Read;

    fn temp_dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("scara-fmu-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn archives_have_the_standard_layout_and_the_parameters() {
        let libs = temp_dir("libs");
        for id in MODEL_IDENTIFIERS
            .iter()
            .chain([&ClosedLoopFmu::MODEL_IDENTIFIER])
        {
            let name = format!(
                "{}{id}{}",
                std::env::consts::DLL_PREFIX,
                std::env::consts::DLL_SUFFIX
            );
            std::fs::write(libs.join(name), id.as_bytes()).unwrap();
        }
        let out = temp_dir("out");
        let robot = RobotParams {
            m4: 3.25,
            ..RobotParams::default()
        };
        let p = build_fmus(&out, &robot, &libs).unwrap();
        assert_eq!(p.fmus.len(), 3);
        let mut zip =
            zip::ZipArchive::new(File::open(out.join("ScaraPlant.fmu")).unwrap()).unwrap();
        let names: Vec<String> = zip.file_names().map(str::to_owned).collect();
        assert_eq!(
            names,
            [
                "modelDescription.xml",
                format!("binaries/{}/{}", platform(), binary_name("ScaraPlant")).as_str(),
                "resources/start_values.toml"
            ]
        );
        let mut xml = String::new();
        zip.by_name("modelDescription.xml")
            .unwrap()
            .read_to_string(&mut xml)
            .unwrap();
        assert!(xml.contains("name=\"m4\""));
        assert!(xml.contains("start=\"3.25\""));
        let mut start = String::new();
        zip.by_name("resources/start_values.toml")
            .unwrap()
            .read_to_string(&mut start)
            .unwrap();
        assert!(start.contains("m4 = 3.25"));
        // The start values give back the GUID written into the XML.
        let mut m = PlantFmu::default();
        start_values::apply(&mut m, &start, "start").unwrap();
        assert!(xml.contains(&crate::description::guid(&m)));
        let ssp = zip::ZipArchive::new(File::open(&p.ssp).unwrap()).unwrap();
        let names: Vec<&str> = ssp.file_names().collect();
        assert!(
            names.contains(&"SystemStructure.ssd") && names.contains(&"resources/ScaraPlant.fmu")
        );
        assert!(system_structure().matches("<ssd:Connection ").count() == 12);
    }

    #[test]
    fn a_missing_binary_leaves_nothing_behind() {
        let libs = temp_dir("partial-libs");
        let cargo_name = |id: &str| {
            format!(
                "{}{id}{}",
                std::env::consts::DLL_PREFIX,
                std::env::consts::DLL_SUFFIX
            )
        };
        std::fs::write(libs.join(cargo_name("ScaraReference")), b"x").unwrap();
        let out = temp_dir("partial-out");
        let e = build_fmus(&out, &RobotParams::default(), &libs).unwrap_err();
        assert!(
            e.to_string().contains(&cargo_name("ScaraController")),
            "{e}"
        );
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
    }
}
