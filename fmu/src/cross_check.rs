//! The FMI cross-check tree (the layout of the `modelica/fmi-cross-check` repository, as
//! `fmpy.cross_check.validate_vendor_repo` checks it):
//!
//! ```text
//! fmus/2.0/cs/<platform>/scara/<version>/<Model>/<Model>.fmu
//!                                               /<Model>_ref.csv   outputs, from the FMU
//!                                               /<Model>_in.csv    inputs (models with any)
//!                                               /<Model>_ref.opt   StepSize, StartTime, StopTime, RelTol
//!                                               /ReadMe.txt
//! fmus/2.0/me/...                                                 the Model Exchange FMUs
//! README.md
//! ```
//!
//! Each `_ref.csv` is what the FMU's own code gives (an [`Instance`] of the model, the code
//! the binary exports) when driven as fmpy's co-simulation loop drives it: inputs set at
//! each communication point from `_in.csv`, then `fmi2DoStep`, then the outputs recorded
//! at the new point (and once after initialization).

use std::path::{Path, PathBuf};

use scara_models::RobotParams;

use crate::description::VERSION;
use crate::error::FmuError;
use crate::instance::Instance;
use crate::model::FmuModel;
use crate::models::ReferenceFmu;
use crate::package::{
    closed_loop_model, controller_model, fmu_archive, plant_model, platform, Staged,
};
use crate::variables::{format_real, Causality};

/// The tool name in the tree's paths.
pub const TOOL: &str = "scara";

/// The communication step of every reference run (s).
pub const STEP: f64 = 1e-3;

/// The stop time of every reference run (s).
pub const STOP_TIME: f64 = 2.0;

/// The relative tolerance written into `_ref.opt` (the co-simulation FMUs have no
/// tolerance-controlled solver; fmpy reads it and passes it on).
pub const REL_TOL: f64 = 1e-6;

/// One model of the tree: its files, ready to write.
#[derive(Debug, Clone)]
pub struct Entry {
    /// The model identifier.
    pub model: &'static str,
    /// The `.fmu` archive.
    pub fmu: Vec<u8>,
    /// `_ref.csv`.
    pub reference: String,
    /// `_in.csv`, for a model with inputs.
    pub inputs: Option<String>,
    /// `_ref.opt`.
    pub options: String,
    /// `ReadMe.txt`.
    pub readme: String,
}

/// An input signal of a reference run: the variable and its value at time `t`.
pub type Signal = (&'static str, fn(f64) -> f64);

fn csv(names: &[&str], rows: &[Vec<f64>]) -> String {
    let mut text = format!("time,{}\n", names.join(","));
    for row in rows {
        let cells: Vec<String> = row.iter().map(|v| format_real(*v)).collect();
        text += &cells.join(",");
        text.push('\n');
    }
    text
}

fn failed(model: &str, e: impl std::fmt::Display) -> FmuError {
    FmuError::Io {
        path: format!("{model} reference run"),
        message: e.to_string(),
    }
}

/// The co-simulation entry of `model`: the archive (binary from `lib_dir`) and the
/// reference run over [`STOP_TIME`] in steps of [`STEP`] with the inputs `signals`.
pub fn co_simulation_entry<M: FmuModel>(
    model: &M,
    lib_dir: &Path,
    signals: &[Signal],
    what: &str,
) -> Result<Entry, FmuError> {
    let id = M::MODEL_IDENTIFIER;
    let vr = |name: &str| {
        M::table()
            .value_reference(name)
            .map(|v| v.0)
            .ok_or_else(|| failed(id, format!("no variable {name}")))
    };
    let input_vrs: Vec<u32> = signals
        .iter()
        .map(|(n, _)| vr(n))
        .collect::<Result<_, _>>()?;
    let outputs: Vec<&str> = M::table()
        .variables()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.name)
        .collect();
    let output_vrs: Vec<u32> = outputs.iter().map(|n| vr(n)).collect::<Result<_, _>>()?;
    let mut i = Instance::new(id, model.clone(), None, false);
    let err = |e: FmuError| failed(id, e);
    let set_inputs = |i: &mut Instance<M>, t: f64| -> Result<(), FmuError> {
        let values: Vec<f64> = signals.iter().map(|(_, f)| f(t)).collect();
        i.set_real(&input_vrs, &values).map(|_| ()).map_err(err)
    };
    let record = |i: &mut Instance<M>, t: f64, rows: &mut Vec<Vec<f64>>| {
        let mut y = vec![0.0; output_vrs.len()];
        i.get_real(&output_vrs, &mut y).map_err(err)?;
        rows.push(std::iter::once(t).chain(y).collect());
        Ok::<(), FmuError>(())
    };
    i.setup_experiment(0.0, Some(STOP_TIME)).map_err(err)?;
    i.enter_initialization_mode().map_err(err)?;
    set_inputs(&mut i, 0.0)?;
    i.exit_initialization_mode().map_err(err)?;
    let steps = (STOP_TIME / STEP).round() as usize;
    let mut rows = Vec::with_capacity(steps + 1);
    let mut inputs = Vec::with_capacity(steps + 1);
    record(&mut i, 0.0, &mut rows)?;
    for k in 0..=steps {
        // As fmpy computes its communication points: start + n · step.
        let t = k as f64 * STEP;
        inputs.push(
            std::iter::once(t)
                .chain(signals.iter().map(|(_, f)| f(t)))
                .collect(),
        );
        if k == steps {
            break;
        }
        set_inputs(&mut i, t)?;
        i.do_step(t, STEP).map_err(err)?;
        record(&mut i, (k + 1) as f64 * STEP, &mut rows)?;
    }
    let input_names: Vec<&str> = signals.iter().map(|(n, _)| *n).collect();
    Ok(Entry {
        model: id,
        fmu: fmu_archive(model, lib_dir)?,
        reference: csv(&outputs, &rows),
        inputs: (!signals.is_empty()).then(|| csv(&input_names, &inputs)),
        options: format!(
            "StepSize,{}\nStartTime,0.0\nStopTime,{}\nRelTol,{}\n",
            format_real(STEP),
            format_real(STOP_TIME),
            format_real(REL_TOL)
        ),
        readme: format!(
            "{id} {VERSION}, exported by scara-fmu ({}).\n\n{}\n\n{what}\n\nThe reference \
             result {id}_ref.csv is the FMU's own code driven as fmpy's co-simulation loop \
             drives it: the inputs of {id}_in.csv (where there are any) set at each \
             communication point, then fmi2DoStep of {} s, then the outputs recorded; \
             written by `scara fmu --cross-check DIR`.\n",
            platform(),
            M::DESCRIPTION,
            format_real(STEP)
        ),
    })
}

/// The co-simulation entries: the three FMUs and the closed loop, each driven by inputs
/// that move it through its range (the plant by torques, the controller by a measured
/// state lagging its reference, the closed loop by a disturbance on joint 1 and a
/// payload).
pub fn co_simulation_entries(robot: &RobotParams, lib_dir: &Path) -> Result<Vec<Entry>, FmuError> {
    let controller_in: &[Signal] = &[
        ("q1", |t| 0.5 * (t - 0.05).sin() + 0.02),
        ("q2", |t| 0.5 * (t - 0.05).sin() - 0.02),
        ("dq1", |t| 0.5 * (t - 0.05).cos()),
        ("dq2", |t| 0.5 * (t - 0.05).cos()),
        ("qd1", |t| 0.5 * t.sin()),
        ("qd2", |t| 0.5 * t.sin()),
        ("dqd1", |t| 0.5 * t.cos()),
        ("dqd2", |t| 0.5 * t.cos()),
        ("ddqd1", |t| -0.5 * t.sin()),
        ("ddqd2", |t| -0.5 * t.sin()),
    ];
    let closed_loop_in: &[Signal] = &[
        ("tau_dist1", |t| 2.0 * (5.0 * t).sin()),
        ("tau_dist2", |_| 0.0),
        ("payload", |_| 0.5),
    ];
    Ok(vec![
        plant_entry(robot, lib_dir)?,
        co_simulation_entry(
            &controller_model(robot),
            lib_dir,
            controller_in,
            "NRC fed a measured state 0.05 s behind a 0.5 sin(t) rad reference, offset by 0.02 rad.",
        )?,
        co_simulation_entry(
            &ReferenceFmu::default(),
            lib_dir,
            &[],
            "The paper's sinusoid (pi/6) sin(t); no inputs.",
        )?,
        co_simulation_entry(
            &closed_loop_model(robot),
            lib_dir,
            closed_loop_in,
            "NRC tracking the paper's sinusoid, with a disturbance 2 sin(5t) N.m on joint 1 \
             and a payload of 0.5 kg.",
        )?,
    ])
}

/// The torques that drive the plant open loop in its reference runs (N·m).
const PLANT_IN: &[Signal] = &[
    ("tau1", |t| 2.0 * (3.0 * t).sin()),
    ("tau2", |t| -1.5 * (2.0 * t).cos()),
];

/// The plant's entry: driven open loop by [`PLANT_IN`].
fn plant_entry(robot: &RobotParams, lib_dir: &Path) -> Result<Entry, FmuError> {
    co_simulation_entry(
        &plant_model(robot),
        lib_dir,
        PLANT_IN,
        "Driven open loop by tau1 = 2 sin(3t), tau2 = -1.5 cos(2t) N.m.",
    )
}

/// The Model Exchange entries of the tree, one per ME-capable FMU, written under
/// `fmus/2.0/me/` by [`write_tree`]: the plant, the one FMU with the interface. Its
/// archive is the same as under `cs/` (one archive, both interfaces). The reference result
/// is the plant's co-simulation solution (RK4 at its default internal step of 1e-4 s, the
/// torques of `_in.csv` held over each millisecond); a tolerance-controlled solver at
/// `RelTol` 1e-6 reproduces it far inside the cross-check's band (fmpy's CVode with
/// linearly interpolated inputs: `tests/python/test_cross_check.py`). The cross-check
/// rules ask for a reference result, not for one from a particular solver; the
/// Reference-FMUs' own ME references are likewise one solver's result.
pub fn model_exchange_entries(robot: &RobotParams, lib_dir: &Path) -> Result<Vec<Entry>, FmuError> {
    let mut plant = plant_entry(robot, lib_dir)?;
    plant.readme += "\nModel Exchange: the same archive and reference result as under cs/ \
                     (the co-simulation RK4 solution, 1e-4 s steps, the torques held over each \
                     millisecond); an ME solver at RelTol 1e-6 (fmpy's CVode) agrees with it \
                     within the cross-check band.\n";
    Ok(vec![plant])
}

/// The folder of one model in the tree.
pub fn model_dir(root: &Path, fmi_type: &str, model: &str) -> PathBuf {
    root.join("fmus")
        .join("2.0")
        .join(fmi_type)
        .join(platform())
        .join(TOOL)
        .join(VERSION)
        .join(model)
}

/// Write the cross-check tree into `root`: the co-simulation entries under `cs`, the
/// Model Exchange ones under `me`, and a README. Every file is staged and renamed into
/// place at the end, so an error leaves no half-written tree. Returns the model folders.
pub fn write_tree(
    root: &Path,
    co_simulation: &[Entry],
    model_exchange: &[Entry],
) -> Result<Vec<PathBuf>, FmuError> {
    let mut staged = Staged::default();
    let mut dirs = Vec::new();
    let result = (|| {
        for (fmi_type, entries) in [("cs", co_simulation), ("me", model_exchange)] {
            for e in entries {
                let dir = model_dir(root, fmi_type, e.model);
                std::fs::create_dir_all(&dir).map_err(|err| FmuError::io(&dir, err))?;
                let id = e.model;
                staged.write(&dir, &format!("{id}.fmu"), &e.fmu)?;
                staged.write(&dir, &format!("{id}_ref.csv"), e.reference.as_bytes())?;
                if let Some(inputs) = &e.inputs {
                    staged.write(&dir, &format!("{id}_in.csv"), inputs.as_bytes())?;
                }
                staged.write(&dir, &format!("{id}_ref.opt"), e.options.as_bytes())?;
                staged.write(&dir, "ReadMe.txt", e.readme.as_bytes())?;
                dirs.push(dir);
            }
        }
        let listed = |entries: &[Entry]| {
            if entries.is_empty() {
                "none yet".to_owned()
            } else {
                entries
                    .iter()
                    .map(|e| e.model)
                    .collect::<Vec<_>>()
                    .join(", ")
            }
        };
        let readme = format!(
            "# scara-fmu {VERSION}: FMI 2.0 cross-check FMUs\n\n\
             The layout of the FMI cross-check repository: \
             `fmus/2.0/<cs|me>/{platform}/{TOOL}/{VERSION}/<Model>/` holds `<Model>.fmu`, \
             the reference result `<Model>_ref.csv`, the inputs `<Model>_in.csv` (for a \
             model with inputs) and the options `<Model>_ref.opt`.\n\n\
             - Co-simulation: {cs}\n- Model Exchange: {me}\n\n\
             Written by `scara fmu --cross-check DIR`. Each reference result is the FMU's \
             own code driven as fmpy's co-simulation loop drives it (inputs set at each \
             communication point, `fmi2DoStep`, outputs recorded). Check the tree with \
             `python -c \"from fmpy.cross_check.validate_vendor_repo import validate_repo; \
             print(validate_repo('DIR'))\"`.\n",
            platform = platform(),
            cs = listed(co_simulation),
            me = listed(model_exchange),
        );
        std::fs::create_dir_all(root).map_err(|err| FmuError::io(root, err))?;
        staged.write(root, "README.md", readme.as_bytes())?;
        Ok(())
    })();
    match result {
        Ok(()) => {
            staged.commit()?;
            Ok(dirs)
        }
        Err(e) => {
            staged.discard();
            Err(e)
        }
    }
}

/// Build every entry and write the tree (what `scara fmu --cross-check DIR` does).
pub fn build_tree(
    root: &Path,
    robot: &RobotParams,
    lib_dir: &Path,
) -> Result<Vec<PathBuf>, FmuError> {
    robot.validate().map_err(|e| FmuError::StartValues {
        file: "robot parameters".to_owned(),
        message: e.to_string(),
    })?;
    let cs = co_simulation_entries(robot, lib_dir)?;
    let me = model_exchange_entries(robot, lib_dir)?;
    write_tree(root, &cs, &me)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tree_has_the_cross_check_layout() {
        let libs = std::env::temp_dir().join(format!("scara-xc-libs-{}", std::process::id()));
        let root = std::env::temp_dir().join(format!("scara-xc-tree-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        std::fs::create_dir_all(&libs).unwrap();
        for id in [
            "ScaraPlant",
            "ScaraController",
            "ScaraReference",
            "ScaraClosedLoop",
        ] {
            let name = format!(
                "{}{id}{}",
                std::env::consts::DLL_PREFIX,
                std::env::consts::DLL_SUFFIX
            );
            std::fs::write(libs.join(name), id).unwrap();
        }
        let dirs = build_tree(&root, &RobotParams::default(), &libs).unwrap();
        // Four co-simulation models and the plant again as Model Exchange.
        assert_eq!(dirs.len(), 5);
        let plant = model_dir(&root, "cs", "ScaraPlant");
        assert!(plant.ends_with(format!(
            "fmus/2.0/cs/{}/scara/{VERSION}/ScaraPlant",
            platform()
        )));
        for f in [
            "ScaraPlant.fmu",
            "ScaraPlant_ref.csv",
            "ScaraPlant_in.csv",
            "ScaraPlant_ref.opt",
        ] {
            assert!(plant.join(f).is_file(), "{f}");
        }
        // The reference has no inputs, so no _in.csv; every _ref.csv starts at 0 and
        // ends at the stop time, one row per step.
        let reference = model_dir(&root, "cs", "ScaraReference");
        assert!(!reference.join("ScaraReference_in.csv").exists());
        let csv = std::fs::read_to_string(plant.join("ScaraPlant_ref.csv")).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines[0], "time,q1,q2,dq1,dq2");
        assert_eq!(lines.len(), 2 + (STOP_TIME / STEP).round() as usize);
        assert!(lines.last().unwrap().starts_with("2.0,"));
        let opt = std::fs::read_to_string(plant.join("ScaraPlant_ref.opt")).unwrap();
        assert!(opt.contains("StepSize,0.001") && opt.contains("StopTime,2.0"));
        assert!(root.join("README.md").is_file());
        let me = model_dir(&root, "me", "ScaraPlant");
        for f in ["ScaraPlant.fmu", "ScaraPlant_ref.csv", "ScaraPlant_in.csv"] {
            assert!(me.join(f).is_file(), "me/{f}");
        }
        assert_eq!(
            std::fs::read(me.join("ScaraPlant.fmu")).unwrap(),
            std::fs::read(plant.join("ScaraPlant.fmu")).unwrap()
        );
        std::fs::remove_dir_all(&root).unwrap();
        std::fs::remove_dir_all(&libs).unwrap();
    }
}
