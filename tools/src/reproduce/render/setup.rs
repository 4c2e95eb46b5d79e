//! The report's set-up section, read from the laws and scenarios that ran, and the small
//! helpers that put numbers into prose.

use std::f64::consts::PI;
use std::fmt::Write as _;

use nalgebra::Vector2;
use scara_models::{FrictionModel, ModelBasedPd, SignFunction, Sinusoid, Window};

use super::compensation_label;
use crate::reproduce::findings::SetUp;

/// A number as Rust prints it, after rounding away the last bits of a unit conversion
/// (`π/18` rad is `10°`, not `10.000000000000002°`).
pub(super) fn tidy(x: f64) -> String {
    let r = (x * 1e9).round() / 1e9;
    format!("{}", r + 0.0)
}

/// `[a, b]`.
fn pair(v: Vector2<f64>) -> String {
    format!("[{}, {}]", v[0], v[1])
}

/// `diag(a, b)`.
fn diag(v: Vector2<f64>) -> String {
    format!("diag({}, {})", v[0], v[1])
}

/// A time as a multiple of π where it is one (`2π`, `π`), else plainly.
fn in_pi(t: f64) -> String {
    let k = t / PI;
    if (k - k.round()).abs() < 1e-9 && k.round() != 0.0 {
        match k.round() as i64 {
            1 => "π".into(),
            k => format!("{k}π"),
        }
    } else {
        tidy(t)
    }
}

/// A small count in words.
fn count_word(n: f64) -> String {
    const WORDS: [&str; 10] = [
        "one", "two", "three", "four", "five", "six", "seven", "eight", "nine", "ten",
    ];
    let k = n.round();
    if (n - k).abs() < 1e-9 && (1.0..=10.0).contains(&k) {
        WORDS[k as usize - 1].into()
    } else {
        tidy(n)
    }
}

/// Degrees on the two joints: "10° on both joints", or each.
fn on_joints(deg: [f64; 2]) -> String {
    if deg[0] == deg[1] {
        format!("{}° on both joints", tidy(deg[0]))
    } else {
        format!("{}° and {}° on joints 1 and 2", tidy(deg[0]), tidy(deg[1]))
    }
}

fn sign_text(sign: SignFunction) -> String {
    match sign {
        SignFunction::Exact => "the exact sign".into(),
        SignFunction::Smooth {
            epsilon,
            accel_epsilon,
        } => format!(
            "tanh(v/ε) with ε = {epsilon} rad/s, and sgn(a) in the Gaussian amplitude ramped \
             over |a| < {accel_epsilon} rad/s²"
        ),
    }
}

fn window_text(w: Window) -> String {
    format!("t ∈ [{}, {}] s", in_pi(w.start), in_pi(w.end))
}

fn pd_gains(pd: &ModelBasedPd) -> String {
    format!("S = {}, P = {}, D = {}", diag(pd.s), diag(pd.p), diag(pd.d))
}

fn sinusoid_text(s: &Sinusoid) -> String {
    if *s == Sinusoid::default() {
        return "(π/6) sin t on both joints (30° amplitude, as on the paper's hardware)".into();
    }
    let deg = 180.0 / PI;
    format!(
        "θd = offset + amplitude · sin(ω t + phase) with amplitude {}°, ω = {} rad/s, phase \
         {} rad, offset {}° on joints 1 and 2",
        pair(s.amplitude.map(|a| (a * deg * 1e9).round() / 1e9)),
        pair(s.omega),
        pair(s.phase),
        pair(s.offset.map(|a| (a * deg * 1e9).round() / 1e9)),
    )
}

/// The "Set-up" section.
pub(super) fn setup(s: &SetUp) -> String {
    let mut out = String::new();
    let p = &s.plant;
    let robot = &p.robot;
    let _ = writeln!(out, "## Set-up\n");
    let friction = match p.friction {
        FrictionModel::StribeckGaussian => format!(
            "the modified Stribeck model with the Gaussian reversal term (16)–(17) with `l`, \
             in the {} form (section 4 says why and shows the other)",
            robot.friction.gaussian.name()
        ),
        other => format!("{} friction", compensation_label(other)),
    };
    let u = &p.uncertainty;
    let sin = if u.omega == 1.0 {
        "sin t".to_owned()
    } else {
        format!("sin({} t)", u.omega)
    };
    let masses = if u.dm1 == u.dm2 {
        format!("Δm1 = Δm2 = {} {sin}", u.dm1)
    } else {
        format!("Δm1 = {} {sin}, Δm2 = {} {sin}", u.dm1, u.dm2)
    };
    let _ = writeln!(
        out,
        "- Plant: {} (m1 = {}, m2 = {}, m4 = {} kg), friction: {friction}, sgn(v) evaluated as \
         {}, acceleration read through a first-order filter of τa = {} s; masses vary as \
         {masses}, Δm4 = {} {sin} kg (59)–(60); the payload is unknown to the controllers.",
        if s.paper_robot {
            "the paper's Table 1"
        } else {
            "the given robot"
        },
        robot.m1,
        robot.m2,
        robot.m4,
        sign_text(p.sign),
        p.accel_filter_tau,
        u.dm4
    );
    let _ = writeln!(
        out,
        "- Integration: RK4 with {} s steps under a zero-order hold of {} s (the control period).",
        s.steps.substep, s.steps.control_period
    );
    let mpd = pd_gains(&s.mpd);
    let nrc = pd_gains(&s.nrc.pd);
    let model_based = if mpd == nrc {
        format!("MPD and NRC {mpd}; NRC")
    } else {
        format!("MPD {mpd}; NRC {nrc},")
    };
    let compensation = s.nrc.pd.model.compensation;
    let _ = writeln!(
        out,
        "- Controllers with {}: PID Kp = {}, Ki = {}, Kd = {}; {model_based} ρ = {}, γ = {}, \
         ε = {}. MPD and NRC compensate the {} friction model unless stated, evaluated at the \
         measured velocity and the desired acceleration, with sgn(v) as {}.",
        if s.paper_gains {
            "the paper's gains"
        } else {
            "these gains"
        },
        pair(s.pid.kp),
        pair(s.pid.ki),
        pair(s.pid.kd),
        s.nrc.rho,
        s.nrc.gamma,
        s.nrc.epsilon,
        match compensation {
            FrictionModel::StribeckGaussian => "full",
            other => compensation_label(other),
        },
        sign_text(s.nominal_sign)
    );
    let deg = 180.0 / PI;
    let (initial, target) = (s.step.initial * deg, s.step.target * deg);
    let rest = if initial == Vector2::zeros() {
        "0".to_owned()
    } else {
        format!("[{}°, {}°]", tidy(initial[0]), tidy(initial[1]))
    };
    let _ = writeln!(
        out,
        "- Step (52): {} from rest at {rest}, {} s; steady-state band over {}; settling time \
         into a {} % band of the step; rise time 10–90 %.",
        on_joints([target[0] - initial[0], target[1] - initial[1]]),
        tidy(s.step_duration),
        window_text(s.step_window),
        tidy(s.settling_band * 100.0)
    );
    let period = 2.0 * PI / s.sine.omega[0];
    let over = if s.sine_window.end == s.sine_duration {
        let n = (s.sine_window.end - s.sine_window.start) / period;
        format!("over the last {} periods, ", count_word(n))
    } else {
        "over ".to_owned()
    };
    let e0 = s.sine_initial_error.map(tidy);
    let _ = writeln!(
        out,
        "- Sinusoid (53): {} from ê(0) = [{}]; {:.3} s ({} periods); RMSE and MAXE (61)–(62) \
         {over}{}.",
        sinusoid_text(&s.sine),
        e0.join(", "),
        s.sine_duration,
        count_word(s.sine_duration / period),
        window_text(s.sine_window)
    );
    let _ = writeln!(
        out,
        "\nThe paper's Tables 2–5 are **hardware results** from a physical robot with backlash, \
         encoder quantisation and current loops that this simulation does not have. They stand \
         beside the simulated figures for comparison, not as targets: the model is not tuned to \
         them.\n"
    );
    out
}

#[cfg(test)]
pub(super) mod tests {
    use super::*;
    use crate::reproduce::study::{cases, find};
    use scara_models::{ControlLaw, RobotParams};

    pub(in crate::reproduce::render) fn paper_setup(change: impl Fn(&mut ControlLaw)) -> SetUp {
        let mut cases = cases(RobotParams::default());
        for c in &mut cases {
            change(&mut c.scenario.law);
        }
        SetUp::new(|s, k| &find(&cases, s, k).scenario)
    }

    #[test]
    fn the_papers_set_up_reads_as_the_paper_states_it() {
        let text = setup(&paper_setup(|_| {}));
        for line in [
            "- Plant: the paper's Table 1 (m1 = 0.5, m2 = 0.5, m4 = 3 kg), friction: the \
             modified Stribeck model",
            "masses vary as Δm1 = Δm2 = 0.05 sin t, Δm4 = 0.3 sin t kg (59)–(60)",
            "- Integration: RK4 with 0.0001 s steps under a zero-order hold of 0.001 s",
            "- Controllers with the paper's gains: PID Kp = [120, 95], Ki = [0.1, 0.1], \
             Kd = [20, 22]; MPD and NRC S = diag(1, 1), P = diag(260, 195), D = diag(37, 25); \
             NRC ρ = 2, γ = 1.55, ε = 1.5. MPD and NRC compensate the full friction model",
            "- Step (52): 10° on both joints from rest at 0, 10 s; steady-state band over \
             t ∈ [5, 10] s; settling time into a 2 % band of the step; rise time 10–90 %.",
            "- Sinusoid (53): (π/6) sin t on both joints (30° amplitude, as on the paper's \
             hardware) from ê(0) = [0.1, 0.1, 0, 0]; 18.850 s (three periods); RMSE and MAXE \
             (61)–(62) over the last two periods, t ∈ [2π, 6π] s.",
        ] {
            assert!(text.contains(line), "{line:?} not in\n{text}");
        }
    }

    #[test]
    fn a_changed_gain_shows_in_the_report() {
        let text = setup(&paper_setup(|law| match law {
            ControlLaw::Pid(pid) => pid.kp[0] = 150.0,
            ControlLaw::Nrc(nrc) => {
                nrc.pd.p[0] = 300.0;
                nrc.rho = 2.5;
            }
            ControlLaw::Mpd(_) => {}
        }));
        assert!(
            text.contains("- Controllers with these gains: PID Kp = [150, 95],"),
            "{text}"
        );
        assert!(
            text.contains(
                "MPD S = diag(1, 1), P = diag(260, 195), D = diag(37, 25); NRC S = diag(1, 1), \
                 P = diag(300, 195), D = diag(37, 25), ρ = 2.5, γ = 1.55, ε = 1.5."
            ),
            "{text}"
        );
    }

    #[test]
    fn numbers_in_prose() {
        assert_eq!(tidy(std::f64::consts::PI / 18.0 * 180.0 / PI), "10");
        assert_eq!(tidy(-0.0), "0");
        assert_eq!(tidy(0.1), "0.1");
        assert_eq!(in_pi(2.0 * PI), "2π");
        assert_eq!(in_pi(PI), "π");
        assert_eq!(in_pi(5.0), "5");
        assert_eq!(in_pi(0.0), "0");
        assert_eq!(count_word(3.0), "three");
        assert_eq!(count_word(2.5), "2.5");
        assert_eq!(count_word(12.0), "12");
        assert_eq!(on_joints([10.0, 10.0]), "10° on both joints");
        assert_eq!(on_joints([10.0, 5.0]), "10° and 5° on joints 1 and 2");
    }
}
