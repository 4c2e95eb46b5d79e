//! The experiment classes of the evaluation matrix, the true robots, and the logs they
//! write.
//!
//! A class fixes a controller, a kind of trajectory, how the log is recorded and, for the
//! mismatch classes, one way in which the plant or the log departs from the fit's model.
//! The true robots are the same in every class (robot `k` is drawn from the seed and `k`
//! alone): differences between classes then come from the classes, not from the draw.
//! Trajectories and noise are drawn per class and robot.

use nalgebra::Vector2;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use scara_models::{
    ControlLaw, ControlLawKind, GaussianForm, NominalModel, Pid, Reference, ReferenceSample,
    RobotParams,
};

use super::plant::{
    plant_state, quantise, run_closed_loop, AccelerationSign, EvaluationPlant, LoopTiming, LuGre,
    PlantFriction, VelocitySign,
};
use super::trajectories::{random_fourier, FourierPeak, PointToPoint};
use crate::error::IdentifyError;
use crate::excite::ExciteSettings;
use crate::log::{ExperimentLog, LogOptions};
use crate::params::{Estimate, NP};

/// The controller that closes the loop in a class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ControllerSpec {
    /// PID with the paper's gains `Kp = [120, 95]`, `Ki = [0.1, 0.1]`, `Kd = [20, 22]`.
    PidPaper,
    /// A softer PID: `Kp = [40, 30]`, `Ki = [0.05, 0.05]`, `Kd = [8, 7]` (N·m/rad,
    /// N·m/(rad·s), N·m·s/rad): a third of the paper's stiffness, tracking errors of a
    /// few hundredths of a radian, so the log's motion departs visibly from the reference.
    PidSoft,
    /// Model-based PD with the paper's gains and nominal model, full friction compensated.
    Mpd,
    /// The paper's robust controller with its gains and nominal model, full friction
    /// compensated.
    Nrc,
}

impl ControllerSpec {
    /// The control law, with the paper's nominal robot and friction as its model.
    pub fn law(self) -> ControlLaw {
        let nominal = NominalModel::default();
        match self {
            ControllerSpec::PidPaper => ControlLaw::paper(ControlLawKind::Pid, nominal),
            ControllerSpec::PidSoft => ControlLaw::Pid(Pid {
                kp: Vector2::new(40.0, 30.0),
                ki: Vector2::new(0.05, 0.05),
                kd: Vector2::new(8.0, 7.0),
                integral: Vector2::zeros(),
            }),
            ControllerSpec::Mpd => ControlLaw::paper(ControlLawKind::Mpd, nominal),
            ControllerSpec::Nrc => ControlLaw::paper(ControlLawKind::Nrc, nominal),
        }
    }

    /// Short label for tables.
    pub fn label(self) -> &'static str {
        match self {
            ControllerSpec::PidPaper => "PID (paper gains)",
            ControllerSpec::PidSoft => "PID (soft gains)",
            ControllerSpec::Mpd => "MPD, nominal friction",
            ControllerSpec::Nrc => "NRC, nominal friction",
        }
    }

    /// Whether the law is a PID (the output-error refinement simulates only those).
    pub fn is_pid(self) -> bool {
        matches!(self, ControllerSpec::PidPaper | ControllerSpec::PidSoft)
    }
}

/// The kind of reference trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TrajectorySpec {
    /// Slow, gentle Fourier series: base 0.05–0.1 Hz, five harmonics, each joint's peak
    /// reference velocity 0.25 rad/s.
    GentleFourier,
    /// Fast Fourier series: base 0.25–0.3 Hz, five harmonics of equal weight, each
    /// joint's peak reference acceleration 12 rad/s² (unless the joint range cuts it).
    FastFourier,
    /// Quintic point-to-point moves to random targets within the joint ranges, up to
    /// 1.2 rad/s and 6 rad/s², with dwells at rest of 0.4–1.0 s.
    PointToPoint,
    /// `scara synth`'s fixed excitation ([`crate::standard_excitation`], variant
    /// `robot % 2`): for the baseline class only, which repeats synth's setup.
    SynthExcitation,
}

impl TrajectorySpec {
    /// Short label for tables.
    pub fn label(self) -> &'static str {
        match self {
            TrajectorySpec::GentleFourier => "gentle Fourier",
            TrajectorySpec::FastFourier => "fast Fourier",
            TrajectorySpec::PointToPoint => "point-to-point + dwells",
            TrajectorySpec::SynthExcitation => "scara synth's excitation",
        }
    }
}

/// How a departure from the fit's model enters a class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mismatch {
    /// None: the plant is the fit's model (odd Gaussian form, smooth signs), the log
    /// records what happened.
    None,
    /// The plant's Gaussian term has the printed form; the fit fits the odd one.
    PrintedGaussian,
    /// The plant's friction uses the exact `sgn(v)` (Stribeck part and Gaussian
    /// amplitude), not `tanh(v/1e-3)`; `sgn(a)` keeps its ramp.
    ExactVelocitySign,
    /// LuGre pre-sliding friction whose sliding friction is the robot's Stribeck curve
    /// (no Gaussian reversal term): `d, c, l` have no true value.
    LuGre(LuGre),
    /// The torque columns lag the angle columns by one log sample.
    TorqueDelay,
    /// A constant offset per joint on the logged torque, magnitude 0.02–0.05 N·m, random
    /// sign (a current-sensor bias).
    TorqueOffset,
}

impl Mismatch {
    /// Short label for tables.
    pub fn label(&self) -> &'static str {
        match self {
            Mismatch::None => "none",
            Mismatch::PrintedGaussian => "printed Gaussian form in the plant",
            Mismatch::ExactVelocitySign => "exact sgn(v) in the plant",
            Mismatch::LuGre(_) => "LuGre plant (σ0 = 2000, σ1 = 10)",
            Mismatch::TorqueDelay => "torque logged 1 sample late",
            Mismatch::TorqueOffset => "torque offset 0.02–0.05 N·m",
        }
    }

    /// Whether this is the no-mismatch case, to which the accuracy targets apply.
    pub fn is_none(&self) -> bool {
        matches!(self, Mismatch::None)
    }
}

/// How a class's log is recorded.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LoggingSpec {
    /// Sample rate of the log (Hz); the controller runs at 1 kHz regardless.
    pub rate: f64,
    /// Encoder resolution: `2^encoder_bits` counts per revolution.
    pub encoder_bits: u32,
    /// Standard deviation of the white Gaussian noise on each logged torque (N·m).
    pub torque_noise: f64,
    /// Whether the log has the reference columns `qd1, qd2`.
    pub reference_columns: bool,
    /// Length of the log (s).
    pub duration: f64,
}

impl LoggingSpec {
    /// Counts per revolution of the encoder.
    pub fn counts(&self) -> u64 {
        1u64 << self.encoder_bits
    }
}

/// One experiment class of the matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClassSpec {
    /// Name used on the command line and in tables.
    pub name: &'static str,
    /// The controller.
    pub controller: ControllerSpec,
    /// The trajectory.
    pub trajectory: TrajectorySpec,
    /// How the log is recorded.
    pub logging: LoggingSpec,
    /// What departs from the fit's model.
    pub mismatch: Mismatch,
}

/// The control period of every class (s): the controllers run at 1 kHz.
pub const CONTROL_PERIOD: f64 = 1e-3;

impl ClassSpec {
    /// Check the class's settings; the error names the class and the setting.
    pub fn validate(&self) -> Result<(), IdentifyError> {
        let bad = |what: &str, reason: String| IdentifyError::InvalidSetting {
            name: format!("class {}: {what}", self.name),
            reason,
        };
        let l = &self.logging;
        if !(l.rate.is_finite() && (100.0..=20_000.0).contains(&l.rate)) {
            return Err(bad(
                "rate",
                format!("{} Hz is outside 100–20000 Hz", l.rate),
            ));
        }
        if !(4..=30).contains(&l.encoder_bits) {
            return Err(bad(
                "encoder bits",
                format!("2^{} counts is outside 2^4–2^30", l.encoder_bits),
            ));
        }
        if !(l.torque_noise.is_finite() && l.torque_noise >= 0.0) {
            return Err(bad("torque noise", "must be zero or positive".to_owned()));
        }
        if !(l.duration.is_finite() && (2.0..=600.0).contains(&l.duration)) {
            return Err(bad(
                "duration",
                format!("{} s is outside 2–600 s", l.duration),
            ));
        }
        self.timing()
            .steps()
            .map_err(|e| bad("timing", e.to_string()))?;
        Ok(())
    }

    /// Control period, log period and RK4 step of the class's simulation. The step is
    /// 1e-4 s (the model crate's) or, for LuGre's stiff bristle state, 2.5e-5 s
    /// (`σ0 |v|/g(v)` reaches about 3e4 1/s at 3 rad/s; RK4 is stable to
    /// `h λ ≈ 2.8`); either divides 1 ms and the log periods of 500 Hz to 5 kHz.
    pub fn timing(&self) -> LoopTiming {
        LoopTiming {
            control_period: CONTROL_PERIOD,
            log_period: 1.0 / self.logging.rate,
            step: match self.mismatch {
                Mismatch::LuGre(_) => 2.5e-5,
                _ => 1e-4,
            },
        }
    }

    /// Whether `scara identify --refine` can run on this class's logs: the current
    /// output-error refinement simulates a PID and needs the logged reference.
    pub fn refinable(&self) -> bool {
        self.controller.is_pid() && self.logging.reference_columns
    }

    /// The plant friction of this class.
    pub fn plant_friction(&self) -> PlantFriction {
        match self.mismatch {
            Mismatch::PrintedGaussian => PlantFriction::StribeckGaussian {
                form: GaussianForm::Printed,
                velocity_sign: VelocitySign::Tanh { epsilon: 1e-3 },
                acceleration_sign: AccelerationSign::Ramp { half_width: 0.5 },
            },
            Mismatch::ExactVelocitySign => PlantFriction::StribeckGaussian {
                form: GaussianForm::Odd,
                velocity_sign: VelocitySign::Exact,
                acceleration_sign: AccelerationSign::Ramp { half_width: 0.5 },
            },
            Mismatch::LuGre(p) => PlantFriction::LuGre(p),
            _ => PlantFriction::MODEL_DEFAULT,
        }
    }
}

const fn logging(
    rate: f64,
    encoder_bits: u32,
    torque_noise: f64,
    reference_columns: bool,
    duration: f64,
) -> LoggingSpec {
    LoggingSpec {
        rate,
        encoder_bits,
        torque_noise,
        reference_columns,
        duration,
    }
}

/// The matrix's classes: first a baseline that repeats `scara synth`'s setup (PID with
/// the paper's gains on its fixed 0.1 Hz Fourier excitation, 1 kHz, 2^17 counts,
/// σ = 0.005 N·m, reference logged, 20 s) on the matrix's robots and plant, so that the
/// other rows can be read against the case the fit was developed on; then six without
/// mismatch that differ from one another and from synth's setup in controller,
/// trajectory, rate, resolution, noise and columns; then five with one mismatch each.
pub fn standard_classes() -> Vec<ClassSpec> {
    use ControllerSpec::*;
    use TrajectorySpec::*;
    let class = |name, controller, trajectory, logging, mismatch| ClassSpec {
        name,
        controller,
        trajectory,
        logging,
        mismatch,
    };
    vec![
        class(
            "baseline-synth",
            PidPaper,
            SynthExcitation,
            logging(1000.0, 17, 0.005, true, 20.0),
            Mismatch::None,
        ),
        class(
            "pid-fast",
            PidPaper,
            FastFourier,
            logging(1000.0, 16, 0.01, true, 20.0),
            Mismatch::None,
        ),
        class(
            "pid-soft-gentle",
            PidSoft,
            GentleFourier,
            logging(1000.0, 18, 0.002, true, 40.0),
            Mismatch::None,
        ),
        class(
            "pid-p2p-5k",
            PidPaper,
            PointToPoint,
            logging(5000.0, 20, 0.001, false, 30.0),
            Mismatch::None,
        ),
        class(
            "mpd-gentle",
            Mpd,
            GentleFourier,
            logging(1000.0, 17, 0.005, false, 30.0),
            Mismatch::None,
        ),
        class(
            "nrc-fast-500",
            Nrc,
            FastFourier,
            logging(500.0, 14, 0.02, false, 20.0),
            Mismatch::None,
        ),
        class(
            "nrc-p2p-coarse",
            Nrc,
            PointToPoint,
            logging(2000.0, 12, 0.05, true, 30.0),
            Mismatch::None,
        ),
        class(
            "x-printed-form",
            PidPaper,
            FastFourier,
            logging(1000.0, 17, 0.005, true, 20.0),
            Mismatch::PrintedGaussian,
        ),
        class(
            "x-exact-sign",
            Mpd,
            GentleFourier,
            logging(1000.0, 17, 0.005, false, 20.0),
            Mismatch::ExactVelocitySign,
        ),
        class(
            "x-lugre",
            PidPaper,
            PointToPoint,
            logging(1000.0, 18, 0.002, true, 30.0),
            Mismatch::LuGre(LuGre::default()),
        ),
        class(
            "x-delay",
            Nrc,
            FastFourier,
            logging(2000.0, 16, 0.01, false, 20.0),
            Mismatch::TorqueDelay,
        ),
        class(
            "x-offset",
            PidSoft,
            GentleFourier,
            logging(1000.0, 17, 0.005, true, 30.0),
            Mismatch::TorqueOffset,
        ),
    ]
}

/// A 64-bit mix of `parts` (SplitMix64 steps): independent, reproducible seeds for each
/// robot, class and purpose from one matrix seed.
pub fn mix_seed(parts: &[u64]) -> u64 {
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    for &p in parts {
        h ^= p;
        h = h.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = h;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        h = z ^ (z >> 31);
    }
    h
}

/// FNV-1a of a name: a class's stream of random numbers does not depend on its position
/// in the list, so adding or removing classes leaves the others' logs unchanged.
fn name_hash(name: &str) -> u64 {
    name.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

const ROBOT_STREAM: u64 = 1;
const TRAJECTORY_STREAM: u64 = 2;
const NOISE_STREAM: u64 = 3;

/// True robot `index` of the matrix with `seed`: the paper's robot with `m1, m2, m4` and
/// every friction value (`fc, fs, fv` of both joints, `ωs, d, c, l`) multiplied by factors
/// uniform in [0.7, 1.3], redrawn per joint until `fs ≥ 1.1 fc` (so that every robot has
/// a Stribeck hump from which `ωs` can be read). Geometry and CAD inertias are the paper's:
/// the fit knows them.
pub fn draw_truth(seed: u64, index: usize) -> RobotParams {
    let mut rng = ChaCha8Rng::seed_from_u64(mix_seed(&[seed, ROBOT_STREAM, index as u64]));
    let mut factor = || rng.random_range(0.7..=1.3);
    let mut robot = RobotParams::default();
    robot.m1 *= factor();
    robot.m2 *= factor();
    robot.m4 *= factor();
    let f = &mut robot.friction;
    for (fc, fs) in [(&mut f.fc1, &mut f.fs1), (&mut f.fc2, &mut f.fs2)] {
        let (c0, s0) = (*fc, *fs);
        loop {
            (*fc, *fs) = (c0 * factor(), s0 * factor());
            if *fs >= 1.1 * *fc {
                break;
            }
        }
    }
    f.fv1 *= factor();
    f.fv2 *= factor();
    f.ws *= factor();
    f.d *= factor();
    f.c *= factor();
    f.l *= factor();
    robot
}

/// The true values in the order of [`crate::PARAM_NAMES`], as the fit would report them
/// (`c ≥ d`), `None` where the class's plant has no such parameter (`d, c, l` of LuGre).
pub fn true_values(robot: &RobotParams, mismatch: &Mismatch) -> [Option<f64>; NP] {
    let mut e = Estimate::of(robot);
    e.nonlinear = e.nonlinear.canonical().0;
    let v = e.values();
    let mut out = v.map(Some);
    if matches!(mismatch, Mismatch::LuGre(_)) {
        for k in NP - 3..NP {
            out[k] = None;
        }
    }
    out
}

/// The reference of a class's experiment.
#[derive(Debug, Clone, PartialEq)]
pub enum ClassReference {
    /// A Fourier series.
    Fourier(scara_models::FourierSeries),
    /// Point-to-point moves.
    PointToPoint(PointToPoint),
}

impl Reference for ClassReference {
    fn sample(&self, t: f64) -> ReferenceSample {
        match self {
            ClassReference::Fourier(f) => f.sample(t),
            ClassReference::PointToPoint(p) => p.sample(t),
        }
    }
}

/// Largest `|θ̇|` and `|θ̈|` of each joint, of the reference and of the true motion
/// (rad/s, rad/s²). The true motion's peak acceleration is mostly the short spikes of
/// friction switching at reversals, not the trajectory's.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionPeaks {
    /// Peak true velocity per joint (rad/s).
    pub velocity: [f64; 2],
    /// Peak true acceleration per joint (rad/s²).
    pub acceleration: [f64; 2],
    /// Peak reference velocity per joint (rad/s).
    pub reference_velocity: [f64; 2],
    /// Peak reference acceleration per joint (rad/s²).
    pub reference_acceleration: [f64; 2],
}

/// One experiment of the matrix: the truth and the log it wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Experiment {
    /// The class.
    pub class: ClassSpec,
    /// Index of the true robot.
    pub robot: usize,
    /// The true robot (its `friction.gaussian` is the plant's form).
    pub truth: RobotParams,
    /// The reference followed.
    pub reference: ClassReference,
    /// Torque offset added to the logged torques (N·m; zero but for the offset class).
    pub offset: [f64; 2],
    /// The log, as read back from its CSV text by [`ExperimentLog::from_reader`].
    pub log: ExperimentLog,
    /// Peaks of the true motion.
    pub peaks: MotionPeaks,
}

/// File name of a class's log of robot `robot`.
pub fn log_name(class: &ClassSpec, robot: usize) -> String {
    format!("{}-r{robot:02}.csv", class.name)
}

/// Write the log of robot `robot` in `class` for the matrix `seed`.
pub fn generate(class: &ClassSpec, robot: usize, seed: u64) -> Result<Experiment, IdentifyError> {
    generate_with_noise(class, robot, seed, class.logging.torque_noise)
}

/// [`generate`] with the torque noise `torque_noise` (N·m) in place of the class's: with
/// 0, the noise-free twin of the same experiment (same trajectory, same motion, same
/// quantised angles, since the noise enters the log only, not the loop).
pub fn generate_with_noise(
    class: &ClassSpec,
    robot: usize,
    seed: u64,
    torque_noise: f64,
) -> Result<Experiment, IdentifyError> {
    class.validate()?;
    if !(torque_noise.is_finite() && torque_noise >= 0.0) {
        return Err(IdentifyError::InvalidSetting {
            name: "torque noise".to_owned(),
            reason: "must be zero or positive".to_owned(),
        });
    }
    let mut truth = draw_truth(seed, robot);
    let friction = class.plant_friction();
    if let PlantFriction::StribeckGaussian { form, .. } = friction {
        truth.friction.gaussian = form;
    }
    let stream = name_hash(class.name);
    let mut rng =
        ChaCha8Rng::seed_from_u64(mix_seed(&[seed, TRAJECTORY_STREAM, stream, robot as u64]));
    let limit = ExciteSettings::default().position_limit;
    let duration = class.logging.duration;
    let reference = match class.trajectory {
        TrajectorySpec::GentleFourier => {
            let base = rng.random_range(0.05..=0.1);
            ClassReference::Fourier(random_fourier(
                &mut rng,
                base,
                5,
                1.0,
                FourierPeak::Velocity(0.25),
                limit,
                duration,
            )?)
        }
        TrajectorySpec::FastFourier => {
            let base = rng.random_range(0.25..=0.3);
            ClassReference::Fourier(random_fourier(
                &mut rng,
                base,
                5,
                0.0,
                FourierPeak::Acceleration(12.0),
                limit,
                duration,
            )?)
        }
        TrajectorySpec::SynthExcitation => {
            ClassReference::Fourier(crate::synth::standard_excitation(robot as u64 % 2))
        }
        TrajectorySpec::PointToPoint => ClassReference::PointToPoint(PointToPoint::random(
            &mut rng,
            limit,
            1.2,
            6.0,
            0.6,
            (0.4, 1.0),
            duration,
        )?),
    };
    let offset = match class.mismatch {
        Mismatch::TorqueOffset => [0, 1].map(|_| {
            let magnitude = rng.random_range(0.02..=0.05);
            if rng.random_bool(0.5) {
                magnitude
            } else {
                -magnitude
            }
        }),
        _ => [0.0; 2],
    };
    let plant = EvaluationPlant::new(truth, friction);
    let mut controller = class.controller.law();
    let counts = Some(class.logging.counts());
    let r0 = reference.sample(0.0);
    let samples = run_closed_loop(
        &plant,
        &mut controller,
        &reference,
        counts,
        class.timing(),
        plant_state(r0.q, r0.dq),
        duration,
    )?;
    let mut peaks = MotionPeaks::default();
    for s in &samples {
        for i in 0..2 {
            peaks.velocity[i] = peaks.velocity[i].max(s.x[2 + i].abs());
            peaks.acceleration[i] = peaks.acceleration[i].max(s.acceleration[i].abs());
            peaks.reference_velocity[i] = peaks.reference_velocity[i].max(s.reference.dq[i].abs());
            peaks.reference_acceleration[i] =
                peaks.reference_acceleration[i].max(s.reference.ddq[i].abs());
        }
    }
    let mut noise_rng =
        ChaCha8Rng::seed_from_u64(mix_seed(&[seed, NOISE_STREAM, stream, robot as u64]));
    let normal = Normal::new(0.0, torque_noise.max(f64::MIN_POSITIVE)).map_err(|e| {
        IdentifyError::InvalidSetting {
            name: "torque noise".to_owned(),
            reason: e.to_string(),
        }
    })?;
    let n = samples.len();
    let mut log = ExperimentLog {
        file: log_name(class, robot),
        time: Vec::with_capacity(n),
        q: [Vec::with_capacity(n), Vec::with_capacity(n)],
        dq: None,
        tau: [Vec::with_capacity(n), Vec::with_capacity(n)],
        reference: class
            .logging
            .reference_columns
            .then(|| [Vec::with_capacity(n), Vec::with_capacity(n)]),
        reversals: [0, 0],
    };
    for (k, s) in samples.iter().enumerate() {
        // With the delay, the torque logged with angle k is the one applied at k − 1.
        let applied = match class.mismatch {
            Mismatch::TorqueDelay => samples[k.saturating_sub(1)].tau,
            _ => s.tau,
        };
        log.time.push(s.t);
        for i in 0..2 {
            log.q[i].push(quantise(s.x[i], counts));
            let noise = if torque_noise > 0.0 {
                normal.sample(&mut noise_rng)
            } else {
                0.0
            };
            log.tau[i].push(applied[i] + offset[i] + noise);
            if let Some(r) = log.reference.as_mut() {
                r[i].push(s.reference.q[i]);
            }
        }
    }
    // Through the CSV text and the reader, as a user's log would come in: the same
    // format, precision and checks (sampling, reversals).
    let mut text = Vec::new();
    log.write_csv(&mut text)
        .map_err(|e| IdentifyError::InvalidSetting {
            name: "log".to_owned(),
            reason: e.to_string(),
        })?;
    let log = ExperimentLog::from_reader(text.as_slice(), &log.file, &LogOptions::default())?;
    Ok(Experiment {
        class: *class,
        robot,
        truth,
        reference,
        offset,
        log,
        peaks,
    })
}
