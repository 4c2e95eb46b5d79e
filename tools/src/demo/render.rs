//! The demo's report: [`DemoFindings`] as Markdown.

use std::fmt::Write as _;

use super::findings::{DemoFindings, LoopRun, Settings};
use crate::markdown::Table;

const DEG: f64 = 180.0 / std::f64::consts::PI;

/// The file name of the demo's figure, linked at the end of the report.
pub const FIGURE: &str = "demo_tracking.png";

/// A sampling rate: "1 kHz", "500 Hz".
fn rate_text(hz: f64) -> String {
    let hz = hz.round();
    if hz >= 1000.0 && hz % 1000.0 == 0.0 {
        format!("{} kHz", hz / 1000.0)
    } else {
        format!("{hz} Hz")
    }
}

/// How the logged angles were measured.
fn encoder_text(counts: u64) -> String {
    match counts {
        0 => "exact angles".into(),
        n if n.is_power_of_two() => format!("2^{}-count encoders", n.trailing_zeros()),
        n => format!("{n}-count encoders"),
    }
}

fn run_label(run: LoopRun) -> &'static str {
    match run {
        LoopRun::Fmus => "FMUs: fitted plant, controller with fitted model",
        LoopRun::TruthFitted => "true robot, controller with fitted model",
        LoopRun::TruthPaper => "true robot, controller with the paper's model",
    }
}

fn logs(s: &Settings) -> String {
    format!(
        "`logs/train.csv` and `logs/validate.csv`: {} s closed-loop runs of the true robot \
         under {} on two Fourier excitations, logged at {} with {} and σ = {} N·m torque \
         noise (`scara synth`); `logs/truth.toml` holds the truth.\n",
        s.log_duration,
        s.log_controller.label(),
        rate_text(s.log_rate),
        encoder_text(s.encoder_counts),
        s.torque_noise
    )
}

/// The whole report.
pub fn report(f: &DemoFindings) -> String {
    let s = &f.settings;
    let mut out = String::new();
    let _ = writeln!(out, "# scara demo: identify a robot, then run it as FMUs\n");
    let _ = writeln!(
        out,
        "Written by `scara demo --out {} --seed {} --log-duration {} --duration {}`. The \
         \"true\" robot is built in: the paper's Table 1 geometry with masses and every \
         friction parameter moved by 10–30 %. Nothing below was tuned to it.\n",
        s.out.display(),
        s.seed,
        s.log_duration,
        s.duration
    );
    let _ = writeln!(out, "## 1. Experiment logs\n");
    let _ = writeln!(out, "{}", logs(s));
    let _ = writeln!(out, "## 2. Identified parameters\n");
    let _ = writeln!(
        out,
        "From `scara identify` (full statistics, intervals and plots in \
         [`identify/report.md`](identify/report.md)); `fitted.toml` is the result.\n"
    );
    let mut table = Table::new([
        "parameter",
        "paper's nominal",
        "true",
        "fitted",
        "error of fit",
    ]);
    for p in &f.parameters {
        table.row([
            p.name.to_owned(),
            format!("{:.4}", p.paper),
            format!("{:.4}", p.truth),
            format!("{:.4}", p.fitted),
            format!("{:+.1} %", p.error_percent),
        ]);
    }
    out += &table.render();
    if let Some(status) = &f.fit_status {
        let _ = writeln!(out, "\nFit status: {status}.");
    }
    let _ = writeln!(out, "\n## 3. FMUs\n");
    let _ = writeln!(
        out,
        "`fmu/ScaraPlant.fmu`, `fmu/ScaraController.fmu`, `fmu/ScaraReference.fmu`, \
         `fmu/ScaraClosedLoop.ssp` and `fmu/ScaraClosedLoop.fmu` (the same loop as one FMU) \
         (`scara fmu --params fitted.toml`): the fitted values are the start values of the \
         plant's parameters and of the controller's nominal model.\n"
    );
    let _ = writeln!(out, "## 4. The closed loop through the FMUs\n");
    let law = s.law.label();
    let _ = writeln!(
        out,
        "The three FMUs were loaded from their archives and stepped through their C \
         interface (reference → controller ⇄ plant, {} s communication step) for {} s \
         of the paper's sinusoid under {law}. The same loop run in process (`scara simulate` \
         with `--params fitted.toml`) differs from it by at most {:.2e} rad in the \
         angles and {:.2e} N·m in the torques.\n",
        s.communication_step, s.duration, f.fmu_gap.angle, f.fmu_gap.torque
    );
    let _ = writeln!(
        out,
        "{law} tracking over t ∈ [{}, {}] s, degrees:\n",
        f.window.start, f.window.end
    );
    let mut table = Table::new([
        "run",
        "RMSE joint 1",
        "RMSE joint 2",
        "MAXE joint 1",
        "MAXE joint 2",
    ]);
    for (run, m) in &f.tracking {
        table.row([
            run_label(*run).to_owned(),
            format!("{:.5}", m.rmse_deg[0]),
            format!("{:.5}", m.rmse_deg[1]),
            format!("{:.5}", m.maxe_deg[0]),
            format!("{:.5}", m.maxe_deg[1]),
        ]);
    }
    out += &table.render();
    let b = &f.better;
    let _ = writeln!(
        out,
        "\nOn the true robot, the controller with the identified model tracks {} than with \
         the paper's nominal model (RMSE {:.5} / {:.5}° against {:.5} / {:.5}°).",
        if b.holds { "better" } else { "not better" },
        b.fitted[0],
        b.fitted[1],
        b.paper[0],
        b.paper[1]
    );
    let _ = writeln!(
        out,
        "The FMU plant, as a digital twin of the true robot under the same controller, \
         predicts its angles to within {:.2e} rad ({:.4}°) over the run.\n",
        f.twin_gap,
        f.twin_gap * DEG
    );
    let _ = writeln!(out, "![tracking error]({FIGURE})");
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::demo::findings::{Better, Gap, ParameterRow};
    use scara_models::{ControlLawKind, TrackingMetrics, Window};

    fn findings() -> DemoFindings {
        let window = Window {
            start: 2.0,
            end: 4.0,
        };
        let metrics = |r: f64| TrackingMetrics {
            window,
            rmse_deg: [r, r],
            maxe_deg: [2.0 * r, 2.0 * r],
            band_deg: [(-r, r); 2],
        };
        DemoFindings {
            settings: Settings {
                out: "out/demo".into(),
                seed: 7,
                log_duration: 20.0,
                duration: 4.0,
                log_controller: ControlLawKind::Pid,
                log_rate: 1000.0,
                encoder_counts: 1 << 17,
                torque_noise: 0.005,
                law: ControlLawKind::Nrc,
                communication_step: 1e-3,
            },
            parameters: vec![ParameterRow {
                name: "m4",
                paper: 3.0,
                truth: 3.35,
                fitted: 3.3533,
                error_percent: 0.0985,
            }],
            fit_status: Some("\"converged\"".into()),
            fmu_gap: Gap {
                angle: 6.66e-15,
                torque: 1.92e-10,
            },
            window,
            tracking: vec![
                (LoopRun::Fmus, metrics(0.02)),
                (LoopRun::TruthFitted, metrics(0.019)),
                (LoopRun::TruthPaper, metrics(0.03)),
            ],
            better: Better {
                holds: true,
                fitted: [0.019, 0.019],
                paper: [0.03, 0.03],
            },
            twin_gap: 8.44e-4,
        }
    }

    #[test]
    fn the_report_states_what_ran_and_what_it_found() {
        let text = report(&findings());
        for needle in [
            "Written by `scara demo --out out/demo --seed 7 --log-duration 20 --duration 4`.",
            "20 s closed-loop runs of the true robot under PID on two Fourier excitations, \
             logged at 1 kHz with 2^17-count encoders and σ = 0.005 N·m torque noise",
            "| m4 | 3.0000 | 3.3500 | 3.3533 | +0.1 % |",
            "Fit status: \"converged\".",
            "(reference → controller ⇄ plant, 0.001 s communication step) for 4 s",
            "differs from it by at most 6.66e-15 rad in the angles and 1.92e-10 N·m",
            "NRC tracking over t ∈ [2, 4] s, degrees:",
            "| true robot, controller with the paper's model | 0.03000 | 0.03000 | 0.06000 | 0.06000 |",
            "tracks better than with the paper's nominal model (RMSE 0.01900 / 0.01900° against \
             0.03000 / 0.03000°).",
            "to within 8.44e-4 rad (0.0484°) over the run.",
            "![tracking error](demo_tracking.png)",
        ] {
            assert!(text.contains(needle), "{needle:?} not in\n{text}");
        }
        let mut other = findings();
        other.better.holds = false;
        other.settings.encoder_counts = 0;
        other.settings.log_rate = 500.0;
        other.fit_status = None;
        let text = report(&other);
        assert!(text.contains("tracks not better than"));
        assert!(text.contains("logged at 500 Hz with exact angles and"));
        assert!(!text.contains("Fit status"));
    }

    #[test]
    fn rates_and_encoders_in_words() {
        assert_eq!(rate_text(1000.0000000000001), "1 kHz");
        assert_eq!(rate_text(2000.0), "2 kHz");
        assert_eq!(rate_text(250.0), "250 Hz");
        assert_eq!(encoder_text(1 << 17), "2^17-count encoders");
        assert_eq!(encoder_text(10_000), "10000-count encoders");
        assert_eq!(encoder_text(0), "exact angles");
    }
}
