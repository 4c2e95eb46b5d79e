//! One campaign run: a robot drawn from the fit, a payload and a scaled reference, under
//! each controller; and the rows of `runs.csv`.

use std::fmt::Write as _;

use anyhow::{anyhow, bail, Context as _, Result};
use nalgebra::DVector;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use scara_models::{
    simulate, Certificate, ControlLaw, ModelBasedPd, Pid, RobustController, StepSettings,
    TrackingMetrics,
};

use crate::envelope::Envelope;
use crate::fit_region::{values, FitRegion, NAMES};
use crate::scenario::{initial_state, last_half};

/// The controllers of a campaign, in the order of the rows.
pub const CONTROLLERS: [&str; 4] = ["pid", "mpd", "nrc-paper", "nrc-tuned"];

/// What every run shares.
pub struct Context<'a> {
    /// The fit the robots are drawn from.
    pub region: &'a FitRegion,
    /// The envelope payloads and references are drawn from.
    pub envelope: &'a Envelope,
    /// MPD on the fit's estimate (the PD part of both NRCs unless the gains file sets its
    /// own).
    pub pd: ModelBasedPd,
    /// NRC with the paper's ρ, γ, ε.
    pub paper: RobustController,
    /// NRC with the tuned gains, if given.
    pub tuned: Option<RobustController>,
    /// Simulated time per closed loop (s).
    pub duration: f64,
    /// The campaign's seed.
    pub seed: u64,
}

/// One row of `runs.csv`: a run under one controller.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    /// Run index (0-based, over the whole campaign).
    pub run: usize,
    /// One of [`CONTROLLERS`].
    pub controller: String,
    /// `ok`, or `diverged` where the simulation left the finite range.
    pub status: String,
    /// Payload (kg).
    pub payload: f64,
    /// Amplitude scale of the reference.
    pub amplitude: f64,
    /// Speed scale of the reference.
    pub speed: f64,
    /// The robot's parameters, in the order of [`NAMES`].
    pub params: [f64; 13],
    /// RMSE per joint over the last half (degrees).
    pub rmse: Option<[f64; 2]>,
    /// MAXE per joint over the last half (degrees).
    pub maxe: Option<[f64; 2]>,
    /// Peak |τ| per joint (N·m).
    pub tau_peak: Option<[f64; 2]>,
    /// Largest ‖Φ‖ (26) along the run (N·m), for the model-based laws.
    pub phi_max: Option<f64>,
    /// NRC's ρ (N·m).
    pub rho: Option<f64>,
    /// Whether ‖Φ‖ ≤ ρ at every sample.
    pub rho_held: Option<bool>,
    /// The certificate's ultimate bound on ‖ê‖ for this plant.
    pub ultimate_bound: Option<f64>,
    /// Largest ‖ê‖ over the last half.
    pub error_final: Option<f64>,
    /// Whether the last half stayed inside the ultimate bound.
    pub bound_held: Option<bool>,
}

impl Row {
    /// `sqrt(rmse1² + rmse2²)` (degrees).
    pub fn rmse_norm(&self) -> Option<f64> {
        self.rmse.map(|r| r[0].hypot(r[1]))
    }
}

/// The per-run generator: the same numbers for `(seed, run)` however the runs are spread
/// over threads and shards.
pub fn run_rng(seed: u64, run: usize) -> ChaCha8Rng {
    let mut key = [0u8; 32];
    key[..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&(run as u64).to_le_bytes());
    key[16..24].copy_from_slice(b"campaign");
    ChaCha8Rng::from_seed(key)
}

impl Context<'_> {
    /// The controllers run, with their names.
    pub fn laws(&self) -> Vec<(&'static str, ControlLaw)> {
        let mut laws = vec![
            (CONTROLLERS[0], ControlLaw::Pid(Pid::default())),
            (CONTROLLERS[1], ControlLaw::Mpd(self.pd)),
            (CONTROLLERS[2], ControlLaw::Nrc(self.paper)),
        ];
        if let Some(t) = self.tuned {
            laws.push((CONTROLLERS[3], ControlLaw::Nrc(t)));
        }
        laws
    }

    /// Run `index`: draw the robot and condition, run every controller.
    pub fn run(&self, index: usize) -> Result<Vec<Row>> {
        let mut rng = run_rng(self.seed, index);
        let robot = (0..1000)
            .find_map(|_| {
                let z = DVector::from_fn(13, |_, _| StandardNormal.sample(&mut rng));
                self.region.robot(&self.region.at(&z))
            })
            .ok_or_else(|| {
                anyhow!(
                    "run {index}: 1000 draws from the fit's covariance gave no valid robot (negative friction or masses)"
                )
            })?;
        let u: [f64; 3] = [rng.random(), rng.random(), rng.random()];
        let condition = self.envelope.condition(u);
        let plant = self.envelope.plant(robot, &condition);
        let reference = self.envelope.reference(&condition);
        let x0 = initial_state(&reference);
        let window = last_half(self.duration);
        let mut rows = Vec::new();
        for (name, law) in self.laws() {
            let mut row = Row {
                run: index,
                controller: name.to_owned(),
                status: "ok".into(),
                payload: condition.payload,
                amplitude: condition.amplitude,
                speed: condition.speed,
                params: values(&robot),
                rmse: None,
                maxe: None,
                tau_peak: None,
                phi_max: None,
                rho: None,
                rho_held: None,
                ultimate_bound: None,
                error_final: None,
                bound_held: None,
            };
            let mut running = law;
            let run = match simulate(
                &plant,
                &mut running,
                &reference,
                StepSettings::default(),
                x0,
                self.duration,
            ) {
                Ok(run) => run,
                Err(_) => {
                    row.status = "diverged".into();
                    rows.push(row);
                    continue;
                }
            };
            let t = run.times();
            let m = TrackingMetrics::new(&t, [&run.errors(0), &run.errors(1)], window)
                .with_context(|| format!("run {index}, {name}"))?;
            row.rmse = Some(m.rmse_deg);
            row.maxe = Some(m.maxe_deg);
            row.tau_peak = Some(run.samples.iter().fold([0.0f64; 2], |p, s| {
                [p[0].max(s.tau[0].abs()), p[1].max(s.tau[1].abs())]
            }));
            let nrc = match law {
                ControlLaw::Nrc(c) => Some(c),
                _ => None,
            };
            if let ControlLaw::Mpd(pd) | ControlLaw::Nrc(RobustController { pd, .. }) = law {
                let c = Certificate::evaluate(
                    &plant,
                    &nrc.unwrap_or(RobustController { pd, ..self.paper }),
                    &run,
                );
                row.phi_max = Some(c.phi_max);
                if nrc.is_some() {
                    row.rho = Some(c.rho);
                    row.rho_held = Some(c.rho_holds());
                    row.ultimate_bound = Some(c.ultimate_bound);
                    row.error_final = Some(c.error_norm_final);
                    row.bound_held = Some(c.error_norm_final <= c.ultimate_bound);
                }
            }
            rows.push(row);
        }
        Ok(rows)
    }
}

/// The header of `runs.csv`.
pub fn header() -> String {
    let mut h = vec![
        "run",
        "controller",
        "status",
        "payload",
        "amplitude_scale",
        "speed_scale",
    ];
    h.extend(NAMES);
    h.extend([
        "rmse1_deg",
        "rmse2_deg",
        "maxe1_deg",
        "maxe2_deg",
        "tau_peak1",
        "tau_peak2",
        "phi_max",
        "rho",
        "rho_held",
        "ultimate_bound",
        "error_final",
        "bound_held",
    ]);
    h.join(",")
}

/// A row as one CSV line (no newline), each number in its shortest exact form.
pub fn line(r: &Row) -> String {
    let mut b = ryu::Buffer::new();
    let mut s = format!("{},{},{}", r.run, r.controller, r.status);
    let mut num = |s: &mut String, v: Option<f64>| {
        s.push(',');
        if let Some(v) = v {
            s.push_str(b.format(v));
        }
    };
    for v in [r.payload, r.amplitude, r.speed]
        .into_iter()
        .chain(r.params)
    {
        num(&mut s, Some(v));
    }
    for pair in [r.rmse, r.maxe, r.tau_peak] {
        num(&mut s, pair.map(|p| p[0]));
        num(&mut s, pair.map(|p| p[1]));
    }
    num(&mut s, r.phi_max);
    num(&mut s, r.rho);
    let _ = write!(
        s,
        ",{}",
        r.rho_held.map_or(String::new(), |b| b.to_string())
    );
    num(&mut s, r.ultimate_bound);
    num(&mut s, r.error_final);
    let _ = write!(
        s,
        ",{}",
        r.bound_held.map_or(String::new(), |b| b.to_string())
    );
    s
}

/// Parse a line of `runs.csv`; `origin` names file and line in errors.
pub fn parse(text: &str, origin: &str) -> Result<Row> {
    let cells: Vec<&str> = text.split(',').collect();
    let n = header().split(',').count();
    if cells.len() != n {
        bail!("{origin}: {} cells, expected {n}", cells.len());
    }
    let names: Vec<String> = header().split(',').map(str::to_owned).collect();
    let float = |k: usize| -> Result<Option<f64>> {
        if cells[k].is_empty() {
            return Ok(None);
        }
        cells[k]
            .parse::<f64>()
            .map(Some)
            .map_err(|_| anyhow!("{origin}: {} = {:?} is not a number", names[k], cells[k]))
    };
    let need = |k: usize| -> Result<f64> {
        float(k)?.ok_or_else(|| anyhow!("{origin}: {} is empty", names[k]))
    };
    let flag = |k: usize| -> Result<Option<bool>> {
        match cells[k] {
            "" => Ok(None),
            "true" => Ok(Some(true)),
            "false" => Ok(Some(false)),
            other => bail!("{origin}: {} = {other:?} is not true or false", names[k]),
        }
    };
    let pair = |k: usize| -> Result<Option<[f64; 2]>> {
        Ok(match (float(k)?, float(k + 1)?) {
            (Some(a), Some(b)) => Some([a, b]),
            _ => None,
        })
    };
    let mut params = [0.0; 13];
    for (i, p) in params.iter_mut().enumerate() {
        *p = need(6 + i)?;
    }
    let controller = cells[1].to_owned();
    if !CONTROLLERS.contains(&controller.as_str()) {
        bail!("{origin}: controller {controller:?} is not one of {CONTROLLERS:?}");
    }
    Ok(Row {
        run: cells[0]
            .parse()
            .map_err(|_| anyhow!("{origin}: run = {:?} is not an index", cells[0]))?,
        controller,
        status: cells[2].to_owned(),
        payload: need(3)?,
        amplitude: need(4)?,
        speed: need(5)?,
        params,
        rmse: pair(19)?,
        maxe: pair(21)?,
        tau_peak: pair(23)?,
        phi_max: float(25)?,
        rho: float(26)?,
        rho_held: flag(27)?,
        ultimate_bound: float(28)?,
        error_final: float(29)?,
        bound_held: flag(30)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_row_reads_back_exactly() {
        let row = Row {
            run: 7,
            controller: "nrc-tuned".into(),
            status: "ok".into(),
            payload: 0.123456789,
            amplitude: 0.7,
            speed: 1.0 / 3.0,
            params: [0.1; 13],
            rmse: Some([0.01, 2e-7]),
            maxe: None,
            tau_peak: Some([12.5, 3.25]),
            phi_max: Some(0.3),
            rho: Some(0.64),
            rho_held: Some(true),
            ultimate_bound: Some(0.5),
            error_final: Some(0.01),
            bound_held: Some(false),
        };
        let text = line(&row);
        assert_eq!(text.split(',').count(), header().split(',').count());
        assert_eq!(parse(&text, "runs.csv, line 2").unwrap(), row);
        let e = parse(&text.replacen("nrc-tuned", "lqr", 1), "runs.csv, line 2")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("runs.csv, line 2: controller"), "{e}");
    }

    #[test]
    fn each_run_has_its_own_stream() {
        let a: u64 = run_rng(1, 0).random();
        let b: u64 = run_rng(1, 1).random();
        let c: u64 = run_rng(2, 0).random();
        assert!(a != b && a != c && b != c);
        assert_eq!(a, run_rng(1, 0).random::<u64>());
    }
}
