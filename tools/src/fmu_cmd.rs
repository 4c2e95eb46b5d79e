//! `scara fmu`: package the plant, controller and reference as FMI 2.0 co-simulation FMUs,
//! and the closed loop as an SSP of the three and as one FMU.

use std::path::PathBuf;

use anyhow::{Context, Result};

use scara_models::GaussianForm;

use crate::scenario::{gaussian_form, load_robot};

/// Write ScaraPlant.fmu, ScaraController.fmu, ScaraReference.fmu, ScaraClosedLoop.ssp and
/// ScaraClosedLoop.fmu (the closed loop as one FMU).
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("target").required(true).multiple(true).args(["out", "cross_check"])))]
pub struct FmuArgs {
    /// Directory to write the archives into (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Write the FMI cross-check tree here: fmus/2.0/cs/<platform>/scara/<version>/<Model>/
    /// with each FMU, its reference result, inputs and options, and a README.
    #[arg(long, value_name = "DIR")]
    pub cross_check: Option<PathBuf>,
    /// Fitted parameters (TOML, as written by identification): they become the start
    /// values of the plant's parameters and of the controller's nominal model.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Robot description (TOML) to start from instead of the paper's Table 1.
    #[arg(long, value_name = "FILE")]
    pub robot: Option<PathBuf>,
    /// Form of the Gaussian reversal term (start value of the plant's and the
    /// controller's `gaussian`), in place of the robot's.
    #[arg(long, value_parser = gaussian_form())]
    pub gaussian: Option<GaussianForm>,
    /// Gains file (`scara tune`'s output): start values of the controller's rho, gamma,
    /// epsilon and S, P, D.
    #[arg(long, value_name = "FILE")]
    pub gains: Option<PathBuf>,
}

/// Package the FMUs (and/or the cross-check tree). The shared libraries are the ones
/// `cargo build --release --workspace` puts beside the `scara` executable
/// (`lib<modelIdentifier>.so`, `<modelIdentifier>.dll`, `lib<modelIdentifier>.dylib`).
pub fn run(args: &FmuArgs) -> Result<()> {
    let robot = load_robot(args.robot.as_deref(), args.params.as_deref(), args.gaussian)?;
    let exe = std::env::current_exe().context("cannot locate the scara executable")?;
    let lib_dir = exe
        .parent()
        .context("the scara executable has no parent directory")?;
    let gains = match &args.gains {
        Some(path) => Some(
            crate::gains::GainsFile::from_toml_file(path)?
                .apply(&scara_models::RobustController::default())?,
        ),
        None => None,
    };
    if let Some(out) = &args.out {
        let packaged =
            scara_fmu::package::build_fmus_with_gains(out, &robot, gains.as_ref(), lib_dir)?;
        for path in packaged
            .fmus
            .iter()
            .chain([&packaged.ssp, &packaged.closed_loop])
        {
            say!("{}", path.display());
        }
    }
    if let Some(root) = &args.cross_check {
        for dir in scara_fmu::cross_check::build_tree(root, &robot, lib_dir)? {
            say!("{}", dir.display());
        }
    }
    Ok(())
}
