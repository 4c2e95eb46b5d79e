//! End-to-end tests of the `scara` program: what a user runs, what it writes, and how it
//! fails on bad input.

mod common;
use common::{assert_one_line_error, stderr};

use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn scara(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scara"))
        .args(args)
        .output()
        .expect("scara runs")
}

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_owned).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

#[test]
fn simulate_writes_trajectory_and_plot() {
    let dir = scratch("sim");
    let (csv_path, png) = (dir.join("run.csv"), dir.join("run.png"));
    let o = scara(&[
        "simulate",
        "--controller",
        "nrc",
        "--reference",
        "sine",
        "--duration",
        "2",
        "--out",
        csv_path.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("RMSE") && stdout.contains("MAXE"),
        "{stdout}"
    );

    let (header, rows) = read_csv(&csv_path);
    assert_eq!(
        header,
        ["time", "q1", "q2", "dq1", "dq2", "qd1", "qd2", "tau1", "tau2"]
    );
    assert_eq!(
        rows.len(),
        2001,
        "one row per 1 ms control period, ends included"
    );
    assert!((rows[1][0] - 1e-3).abs() < 1e-12);
    // The paper's initial error ê(0) = [0.1, 0.1, 0, 0].
    assert!((rows[0][1] - rows[0][5] - 0.1).abs() < 1e-12);
    // Tracking: after 1.5 s the error is far below the initial 0.1 rad.
    let late = rows.iter().filter(|r| r[0] > 1.5);
    assert!(late.map(|r| (r[1] - r[5]).abs()).fold(0.0, f64::max) < 5e-3);

    let bytes = fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    assert!(bytes.len() > 10_000, "a real plot, not an empty image");
    // Nothing else is left behind (no temporary files).
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 2);
}

#[test]
fn step_reports_rise_and_settling_time() {
    let o = scara(&[
        "simulate",
        "--controller",
        "pid",
        "--reference",
        "step",
        "--duration",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("settling time (2 % band)"), "{stdout}");
}

#[test]
fn unknown_controller_is_one_line_and_writes_nothing() {
    let dir = scratch("badctl");
    let out = dir.join("run.csv");
    let o = scara(&[
        "simulate",
        "--controller",
        "lqr",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "lqr");
    assert!(stderr(&o).contains("pid"), "lists the possible values");
    assert!(!out.exists());
}

#[test]
fn negative_duration_is_one_line_and_writes_nothing() {
    let dir = scratch("negdur");
    let out = dir.join("run.csv");
    let o = scara(&[
        "simulate",
        "--duration",
        "-1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "--duration");
    assert!(!out.exists());
}

#[test]
fn malformed_robot_file_names_file_and_line_and_keeps_old_output() {
    let dir = scratch("badrobot");
    let robot = dir.join("robot.toml");
    fs::write(&robot, "m1 = 0.5\nm2 = \"heavy\"\n").unwrap();
    let out = dir.join("run.csv");
    fs::write(&out, "previous contents").unwrap();
    let o = scara(&[
        "simulate",
        "--robot",
        robot.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "robot.toml");
    assert!(stderr(&o).contains("line 2"), "{}", stderr(&o));
    assert_eq!(fs::read_to_string(&out).unwrap(), "previous contents");
}

#[test]
fn invalid_robot_value_names_the_field() {
    let dir = scratch("negmass");
    let robot = dir.join("robot.toml");
    fs::write(&robot, "m4 = -3.0\n").unwrap();
    let o = scara(&[
        "simulate",
        "--robot",
        robot.to_str().unwrap(),
        "--duration",
        "0.1",
    ]);
    assert_one_line_error(&o, "m4");
    // Said once, not once per layer of the error.
    assert_eq!(stderr(&o).matches("outside its range").count(), 1);
}

#[test]
fn endless_or_huge_runs_are_refused_up_front_in_short_words() {
    let start = std::time::Instant::now();
    for (args, needle) in [
        (&["--duration", "1e12"][..], "duration"),
        (&["--duration", "1e6"][..], "duration"),
        (&["--substep", "1e-300"][..], "1e-300"),
        (
            &["--control-period", "1e-300", "--substep", "1e-300"][..],
            "control_period",
        ),
    ] {
        let mut all = vec!["simulate"];
        all.extend_from_slice(args);
        let o = scara(&all);
        assert_one_line_error(&o, needle);
        assert!(stderr(&o).len() < 200, "a short line: {}", stderr(&o));
    }
    assert!(start.elapsed().as_secs_f64() < 30.0, "refused, not run");
}

#[test]
fn a_run_that_leaves_the_finite_range_fails_and_writes_nothing() {
    // Every value in range, but a stiff arm (1e4 N·m·s/rad of viscous friction on grams)
    // that RK4 at the default step cannot follow: the run is refused, not printed as NaN.
    let dir = scratch("stiff");
    let robot = dir.join("robot.toml");
    fs::write(
        &robot,
        "m1 = 0.001\nm2 = 0.001\nm3 = 0.001\nm4 = 0.001\nI1 = 1e-6\nI2 = 1e-6\n\
         [friction]\nfv1 = 1e4\nfv2 = 1e4\n",
    )
    .unwrap();
    let out = dir.join("run.csv");
    let o = scara(&[
        "simulate",
        "--robot",
        robot.to_str().unwrap(),
        "--duration",
        "1",
        "--uncertainty",
        "none",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "left the finite range");
    assert!(!out.exists());
    // A replayed trajectory beyond the signal ranges is refused before the run.
    let traj = dir.join("traj.csv");
    fs::write(&traj, "time,qd1,qd2\n0,0,0\n1e-9,1000,0\n2,1000,0\n").unwrap();
    let o = scara(&["simulate", "--trajectory", traj.to_str().unwrap()]);
    assert_one_line_error(&o, "dqd1");
}

#[test]
fn outputs_are_written_together_and_only_to_files() {
    let dir = scratch("together");
    let (csv_path, png) = (dir.join("h.csv"), dir.join("nodir").join("p.png"));
    let o = scara(&[
        "simulate",
        "--duration",
        "0.5",
        "--out",
        csv_path.to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "nodir");
    assert!(!csv_path.exists(), "the CSV is not left behind");
    assert_eq!(fs::read_dir(&dir).unwrap().count(), 0, "no temporary file");
    // An output path that exists and is not a regular file (here a folder) is refused.
    let o = scara(&[
        "simulate",
        "--duration",
        "0.5",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "not a regular file");
    assert!(dir.is_dir());
}

#[test]
fn two_value_options_take_the_comma_form() {
    let dir = scratch("comma");
    let out = dir.join("traj.csv");
    let o = scara(&[
        "excite",
        "--out",
        out.to_str().unwrap(),
        "--duration",
        "4",
        "--position-limit",
        "1.5,1.2",
        "--velocity-limit",
        "1.0,1.0",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(out.is_file());
    let o = scara(&[
        "excite",
        "--out",
        out.to_str().unwrap(),
        "--position-limit",
        "1.5",
    ]);
    assert_one_line_error(&o, "--position-limit");
}

#[test]
fn a_trajectory_with_a_repeated_column_is_refused() {
    let dir = scratch("dupcol");
    let traj = dir.join("traj.csv");
    fs::write(&traj, "time,qd1,qd2,qd2\n0,0,0,0\n1,0,0,0\n").unwrap();
    let o = scara(&["simulate", "--trajectory", traj.to_str().unwrap()]);
    assert_one_line_error(&o, "qd2");
    assert!(stderr(&o).contains("twice"), "{}", stderr(&o));
}

#[test]
fn fitted_params_change_the_run_and_bad_keys_are_rejected() {
    let dir = scratch("params");
    let (a, b) = (dir.join("a.csv"), dir.join("b.csv"));
    let params = dir.join("fitted.toml");
    fs::write(
        &params,
        "m4 = 3.6\nfc1 = 0.25\n[fit]\nstatus = \"converged\"\n",
    )
    .unwrap();
    let base = [
        "simulate",
        "--controller",
        "mpd",
        "--duration",
        "1",
        "--out",
    ];
    assert!(scara(&[&base[..], &[a.to_str().unwrap()]].concat())
        .status
        .success());
    let o = scara(
        &[
            &base[..],
            &[b.to_str().unwrap(), "--params", params.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, ra) = read_csv(&a);
    let (_, rb) = read_csv(&b);
    assert!(
        (ra[500][7] - rb[500][7]).abs() > 1e-3,
        "torque differs with a heavier m4"
    );

    fs::write(&params, "m5 = 1.0\n").unwrap();
    let o = scara(&["simulate", "--params", params.to_str().unwrap()]);
    assert_one_line_error(&o, "m5");
}

#[test]
fn the_gaussian_form_is_chosen_by_name() {
    let dir = scratch("gaussian");
    let run = |form: &str| {
        let path = dir.join(format!("{form}.csv"));
        let o = scara(&[
            "simulate",
            "--controller",
            "pid",
            // Past the first reversal (t = π/2), where the forms part ways.
            "--duration",
            "3",
            "--gaussian",
            form,
            "--out",
            path.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        read_csv(&path).1
    };
    let (odd, printed) = (run("odd"), run("printed"));
    let differ = odd
        .iter()
        .zip(&printed)
        .any(|(a, b)| (a[1] - b[1]).abs() > 1e-6);
    assert!(differ, "the two forms give the same run");
    let o = scara(&["simulate", "--gaussian", "even", "--duration", "1"]);
    assert_one_line_error(&o, "--gaussian");
    assert_eq!(o.status.code(), Some(2));
    // A robot file names it too, and the FMU packager carries it as the start value.
    let robot = dir.join("robot.toml");
    fs::write(&robot, "[friction]\ngaussian = \"printed\"\n").unwrap();
    let out = dir.join("fmu");
    let o = scara(&[
        "fmu",
        "--out",
        out.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let archive = fs::read(out.join("ScaraPlant.fmu")).unwrap();
    let mut zip = zip::ZipArchive::new(std::io::Cursor::new(archive)).unwrap();
    let mut text = String::new();
    std::io::Read::read_to_string(
        &mut zip.by_name("resources/start_values.toml").unwrap(),
        &mut text,
    )
    .unwrap();
    assert!(text.contains("gaussian = 2"), "{text}");
}

#[test]
fn trajectory_file_is_replayed() {
    let dir = scratch("replay");
    let traj = dir.join("traj.csv");
    let mut text = String::from("time,qd1,qd2\n");
    for k in 0..=200 {
        let t = k as f64 * 0.01;
        text.push_str(&format!(
            "{t},{},{}\n",
            0.2 * (t).sin(),
            -0.1 * (2.0 * t).sin()
        ));
    }
    fs::write(&traj, text).unwrap();
    let out = dir.join("run.csv");
    let o = scara(&[
        "simulate",
        "--trajectory",
        traj.to_str().unwrap(),
        "--duration",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (_, rows) = read_csv(&out);
    let k = 1000; // t = 1 s
    assert!(
        (rows[k][5] - 0.2 * 1f64.sin()).abs() < 1e-6,
        "reference is the replayed file"
    );
    assert!((rows[k][1] - rows[k][5]).abs() < 1e-3, "and is tracked");

    fs::write(&traj, "time,qd1,qd2\n0,0,0\n0.01,abc,0\n").unwrap();
    let o = scara(&["simulate", "--trajectory", traj.to_str().unwrap()]);
    assert_one_line_error(&o, "line 3");
    assert!(stderr(&o).contains("qd1"));
}

#[test]
fn reproduce_writes_report_and_figures() {
    let dir = scratch("reproduce");
    let o = scara(&["reproduce", "--out", dir.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    for needle in [
        "## 1. Step response",
        "Table 3",
        "hardware",
        "| 1 kg | 2 | MAXE | 1.0100 |",
        "Stability certificate",
        "ρ = 2 bounds",
    ] {
        assert!(report.contains(needle), "report lacks {needle:?}");
    }
    // Every verdict is stated one way or the other.
    assert!(
        report.matches("**Agrees.**").count() + report.matches("**Does not agree.**").count() >= 8
    );
    // One per claim: the step's two, the sinusoid's, one per payload, the payload growth,
    // Table 3's ordering in each form, and ρ.
    assert_eq!(
        report.matches("**Agrees.**").count() + report.matches("**Does not agree.**").count(),
        10
    );
    // The set-up states the gains of the laws that ran.
    assert!(
        report.contains("PID Kp = [120, 95], Ki = [0.1, 0.1], Kd = [20, 22]; MPD and NRC S = diag(1, 1), P = diag(260, 195), D = diag(37, 25); NRC ρ = 2, γ = 1.55, ε = 1.5."),
        "gains"
    );
    let pngs: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    assert_eq!(pngs.len(), 9);
    for p in pngs {
        let name = p.file_name().unwrap().to_str().unwrap().to_owned();
        assert!(report.contains(&name), "{name} is linked from the report");
        assert!(
            fs::metadata(&p).unwrap().len() > 10_000,
            "{name} is a real figure"
        );
    }
}

#[test]
fn reproduce_states_the_robot_it_ran() {
    let dir = scratch("reproduce-robot");
    let robot = dir.join("robot.toml");
    fs::write(&robot, "m4 = 3.2\n[friction]\ngaussian = \"printed\"\n").unwrap();
    let out = dir.join("out");
    let o = scara(&[
        "reproduce",
        "--out",
        out.to_str().unwrap(),
        "--robot",
        robot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let report = fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "- Plant: the given robot (m1 = 0.5, m2 = 0.5, m4 = 3.2 kg)",
        "in the printed form (section 4 says why and shows the other)",
        "| joint | compensation | hardware | simulation, printed form | simulation, odd form |",
        "| printed | ",
    ] {
        assert!(report.contains(needle), "report lacks {needle:?}");
    }
}

#[test]
fn demo_identifies_packages_and_runs_the_fmus() {
    let dir = scratch("demo");
    let o = scara(&["demo", "--out", dir.to_str().unwrap(), "--duration", "4"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "logs/train.csv",
        "logs/validate.csv",
        "logs/truth.toml",
        "fitted.toml",
        "identify/report.md",
        "fmu/ScaraPlant.fmu",
        "fmu/ScaraController.fmu",
        "fmu/ScaraReference.fmu",
        "fmu/ScaraClosedLoop.ssp",
        "fmu/ScaraClosedLoop.fmu",
        "demo_tracking.png",
    ] {
        assert!(dir.join(f).is_file(), "{f} missing");
    }
    let fitted = fs::read_to_string(dir.join("fitted.toml")).unwrap();
    let m4: f64 = fitted
        .lines()
        .find_map(|l| l.strip_prefix("m4 = "))
        .expect("m4 in fitted.toml")
        .trim()
        .parse()
        .unwrap();
    assert!((m4 - 3.35).abs() < 0.05 * 3.35, "m4 = {m4}, truth 3.35");
    assert!(
        fitted.contains("gaussian = \"odd\""),
        "the fitted file names the form it fitted: {fitted}"
    );
    // The values are corrected on twins, and the report says what the intervals carry.
    assert!(fitted.contains("uncorrected = "), "{fitted}");
    let identify_report = fs::read_to_string(dir.join("identify/report.md")).unwrap();
    assert!(
        identify_report.contains("the correction over √3"),
        "{identify_report}"
    );

    // The loop through the FMUs reproduces the in-process loop.
    let report = fs::read_to_string(dir.join("report.md")).unwrap();
    let gap: f64 = report
        .split("differs from it by at most ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .expect("FMU gap stated")
        .parse()
        .unwrap();
    assert!(gap < 1e-9, "FMU loop differs from in-process by {gap} rad");
}

#[test]
fn demo_rejects_a_negative_duration() {
    let dir = scratch("demo-bad");
    let o = scara(&["demo", "--out", dir.to_str().unwrap(), "--duration", "-2"]);
    assert_one_line_error(&o, "--duration");
    assert!(
        !dir.join("logs").exists(),
        "nothing is written before the check"
    );
}

#[test]
fn fmu_with_bad_params_writes_no_archive() {
    let dir = scratch("fmu-bad");
    let params = dir.join("fitted.toml");
    fs::write(&params, "m4 = -1.0\n").unwrap();
    let out = dir.join("fmu");
    let o = scara(&[
        "fmu",
        "--out",
        out.to_str().unwrap(),
        "--params",
        params.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "m4");
    assert!(!out.join("ScaraPlant.fmu").exists());
}

#[test]
fn identify_refuses_a_bad_log_and_writes_nothing() {
    let dir = scratch("identify-bad");
    let logs = dir.join("logs");
    let o = scara(&[
        "synth",
        "--out",
        logs.to_str().unwrap(),
        "--duration",
        "5",
        "--seed",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = fs::read_to_string(logs.join("train.csv")).unwrap();
    let out = dir.join("fitted.toml");

    // A renamed column.
    let bad = dir.join("renamed.csv");
    fs::write(&bad, text.replacen("tau2", "torque2", 1)).unwrap();
    let o = scara(&[
        "identify",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "tau2");
    assert!(stderr(&o).contains("renamed.csv"));

    // A cell that is not a number, on line 50.
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let mut cells: Vec<String> = lines[49].split(',').map(str::to_owned).collect();
    cells[1] = "abc".into();
    lines[49] = cells.join(",");
    let bad = dir.join("cell.csv");
    fs::write(&bad, lines.join("\n") + "\n").unwrap();
    let o = scara(&[
        "identify",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "line 50");

    // A log whose torques are all zero: the fit runs, but to values the model refuses
    // (masses at zero): a non-zero exit that says so, and no file.
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let (t1, t2) = (
        header.iter().position(|h| *h == "tau1").unwrap(),
        header.iter().position(|h| *h == "tau2").unwrap(),
    );
    let zeroed: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == 0 {
                return l.to_owned();
            }
            let mut c: Vec<&str> = l.split(',').collect();
            (c[t1], c[t2]) = ("0", "0");
            c.join(",")
        })
        .collect();
    let bad = dir.join("zero.csv");
    fs::write(&bad, zeroed.join("\n") + "\n").unwrap();
    let o = scara(&[
        "identify",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_one_line_error(&o, "nothing written");

    assert!(!out.exists(), "no fitted file after a refused log");
    let leftovers: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("fitted"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn identify_names_undetermined_parameters_and_model_error_one_line_each() {
    let dir = scratch("identify-checks");
    let stdout = |o: &Output| String::from_utf8_lossy(&o.stdout).into_owned();
    let synth = |name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let mut args = vec![
            "synth",
            "--out",
            out.to_str().unwrap(),
            "--duration",
            "10",
            "--seed",
            "3",
        ];
        args.extend_from_slice(extra);
        let o = scara(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        out.join("train.csv")
    };
    // A plant with the printed Gaussian form, fitted with the odd one: model error.
    let printed = synth("printed", &["--gaussian", "printed"]);
    let fitted = dir.join("printed.toml");
    let o = scara(&[
        "identify",
        printed.to_str().unwrap(),
        "--out",
        fitted.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    let lines: Vec<&str> = text.lines().collect();
    let residual = lines
        .iter()
        .filter(|l| l.starts_with("model error (residual): joint "))
        .count();
    assert!(residual >= 1, "{text}");
    // Each undetermined parameter on one line: its name, its reason, an experiment.
    let flagged: Vec<&&str> = lines
        .iter()
        .filter(|l| l.starts_with("not determined: "))
        .collect();
    assert!(!flagged.is_empty(), "{text}");
    for l in &flagged {
        assert!(l.contains("; to determine it: "), "{l}");
    }
    assert!(flagged.iter().any(|l| l.contains("scara excite")), "{text}");
    let toml = fs::read_to_string(&fitted).unwrap();
    assert!(toml.contains("determined = false"), "{toml}");

    // The same experiment on a plant of the fitted form: no model error.
    let odd = synth("odd", &[]);
    let o = scara(&[
        "identify",
        odd.to_str().unwrap(),
        "--out",
        dir.join("odd.toml").to_str().unwrap(),
        "--offset",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(
        text.lines().any(|l| l.starts_with("no model error found")),
        "{text}"
    );
    assert!(!text.contains("model error ("), "{text}");
    assert!(text.contains("torque offset = "), "{text}");
}
