//! Wall time and peak memory of identification on a long log (issue 8, item 7: a 1,000 s
//! log at 1 kHz, 10^6 rows of both joints, in at most 4 s and 200 MB):
//!
//! ```text
//! cargo run --release -p scara-identify --example scale -- [SECONDS]
//! ```
//!
//! The log (`scara synth` defaults, standard excitation, 1 kHz, `SECONDS` s, 1000 unless
//! given) is synthesised once into the system's temporary folder. A fresh
//! process then reads the CSV and runs the separable fit as `scara identify` does, so that
//! its peak resident memory (`VmHWM` in `/proc/self/status`) counts only the reading and
//! the fit. Run as `scale --fit FILE`, it is that process; `scale --fit FILE --reference`
//! keeps the log's reference columns, which `scara identify` reads only to refine, and
//! `--checks` runs the fit's checks too (the twins and the halves), as `scara identify`
//! does by default. With `SCALE_TRACE` set in the environment, every progress report is
//! printed with the time since the start.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::time::Instant;

use scara_identify::{
    identify, standard_excitation, synthesize, ExperimentLog, FitSettings, LogOptions,
    SynthSettings, PARAM_NAMES,
};
use scara_models::RobotParams;

/// Peak resident set size of this process (MB), from `/proc/self/status`.
fn peak_rss_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

fn fit(path: &Path, reference: bool, checks: bool) {
    let start = Instant::now();
    // As `scara identify` reads a log it will not refine: without the reference columns,
    // unless asked.
    let options = LogOptions {
        reference,
        ..LogOptions::default()
    };
    let log = ExperimentLog::read(path, &options).expect("a valid log");
    let read = start.elapsed().as_secs_f64();
    let rss_read = peak_rss_mb().unwrap_or(f64::NAN);
    // Wall time of each stage of the fit, as its progress reports them.
    let stages: Mutex<Option<(String, Instant)>> = Mutex::new(None);
    let fitted = identify(
        std::slice::from_ref(&log),
        None,
        &RobotParams::default(),
        // The fit alone unless `--checks`, as the scale figures in BENCHMARKS.md were
        // measured: the checks (three simulated twins and five more fits) are not part of
        // them.
        &FitSettings {
            checks: if checks {
                FitSettings::default().checks
            } else {
                None
            },
            ..FitSettings::default()
        },
        &|stage, f| {
            if std::env::var_os("SCALE_TRACE").is_some() {
                println!("    {:.3} {stage} {f:.2}", start.elapsed().as_secs_f64());
            }
            let mut last = stages.lock().expect("stage lock");
            if last.as_ref().is_none_or(|(s, _)| s != stage) {
                if let Some((s, t)) = last.take() {
                    println!("  {s}: {:.2} s", t.elapsed().as_secs_f64());
                }
                *last = Some((stage.to_string(), Instant::now()));
            }
        },
    )
    .expect("the fit runs");
    if let Some((s, t)) = stages.lock().expect("stage lock").take() {
        println!("  {s}: {:.2} s", t.elapsed().as_secs_f64());
    }
    let total = start.elapsed().as_secs_f64();
    let report = &fitted.report;
    println!(
        "rows {}  read {read:.2} s  read + fit {total:.2} s  peak RSS after reading {rss_read:.0} MB, \
         at the end {:.0} MB  status {}  evaluations {}",
        log.len(),
        peak_rss_mb().unwrap_or(f64::NAN),
        report.status.name(),
        report.evaluations
    );
    let values: Vec<String> = PARAM_NAMES
        .iter()
        .zip(&report.parameters)
        .map(|(n, p)| format!("{n} {:.10e} ± {:.4e}", p.value, p.std_error))
        .collect();
    println!("  {}", values.join("\n  "));
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [flag, file, rest @ ..] = args.as_slice() {
        if flag == "--fit" {
            fit(
                Path::new(file),
                rest.iter().any(|a| a == "--reference"),
                rest.iter().any(|a| a == "--checks"),
            );
            return;
        }
    }
    let seconds: f64 = args.first().map_or(1000.0, |s| s.parse().expect("seconds"));
    let path: PathBuf = std::env::temp_dir().join(format!("scara-scale-{seconds}s.csv"));
    if !path.exists() {
        let start = Instant::now();
        let settings = SynthSettings {
            duration: seconds,
            ..SynthSettings::default()
        };
        let log = synthesize(&settings, &standard_excitation(0), "scale.csv").expect("synthesis");
        let mut buf = Vec::new();
        log.write_csv(&mut buf).expect("CSV in memory");
        std::fs::write(&path, buf).expect("a writable temporary folder");
        println!(
            "synthesised {} ({} rows) in {:.1} s",
            path.display(),
            log.len(),
            start.elapsed().as_secs_f64()
        );
    }
    let status = Command::new(std::env::current_exe().expect("own path"))
        .arg("--fit")
        .arg(&path)
        .status()
        .expect("a child process");
    assert!(status.success(), "the fit failed");
}
