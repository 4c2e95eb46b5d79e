//! Step-halving study of the plant: how much the angles move when the RK4 step is halved
//! from the default 1e-4 s, for the arm driven open loop, for joints held by small torques,
//! for random constant torques, and for the NRC sinusoid in closed loop; for both forms of
//! the Gaussian term and with the exact or the ramped sign of the acceleration.
//!
//! `cargo run --release -p scara-models --example convergence`
//! (the figures quoted in docs/MODEL.md section 1.1).

use nalgebra::Vector2;
use scara_models::plant::{angles, state, Plant};
use scara_models::sim::integrate;
use scara_models::{
    simulate, ControlLaw, ControlLawKind, FrictionParams, GaussianForm, NominalModel, RobotParams,
    SignFunction, Sinusoid, StepSettings,
};

/// Angles every millisecond for 2 s from rest at `q0` under the constant torque `tau`.
fn open_loop(plant: &Plant, q0: Vector2<f64>, tau: Vector2<f64>, h: f64) -> Vec<Vector2<f64>> {
    let n = (1e-3 / h).round() as usize;
    let mut x = state(q0, Vector2::zeros());
    (0..2000)
        .map(|k| {
            x = integrate(plant, k as f64 * 1e-3, &x, &tau, h, n);
            angles(&x)
        })
        .collect()
}

fn largest_gap(a: &[Vector2<f64>], b: &[Vector2<f64>]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).amax())
        .fold(0.0, f64::max)
}

/// Largest change of the angles when the step is halved, and when it is halved again.
fn halvings(plant: &Plant, q0: Vector2<f64>, tau: Vector2<f64>) -> (f64, f64) {
    let h = StepSettings::default().substep;
    let runs: Vec<_> = [h, h / 2.0, h / 4.0]
        .iter()
        .map(|&h| open_loop(plant, q0, tau, h))
        .collect();
    (
        largest_gap(&runs[0], &runs[1]),
        largest_gap(&runs[1], &runs[2]),
    )
}

fn plant(form: GaussianForm, sign: SignFunction) -> Plant {
    Plant {
        robot: RobotParams {
            friction: FrictionParams {
                gaussian: form,
                ..FrictionParams::default()
            },
            ..RobotParams::default()
        },
        sign,
        ..Plant::default()
    }
}

fn main() {
    let ramped = SignFunction::default();
    let exact_sa = match ramped {
        // The exact sign of the acceleration: a ramp far narrower than any step resolves.
        SignFunction::Smooth { epsilon, .. } => SignFunction::Smooth {
            epsilon,
            accel_epsilon: 1e-12,
        },
        SignFunction::Exact => SignFunction::Exact,
    };
    println!(
        "largest change of the angles (rad) when the 1e-4 s step is halved, then halved again\n"
    );
    println!("| plant | case | 1e-4 → 5e-5 s | 5e-5 → 2.5e-5 s |");
    println!("|---|---|---|---|");
    let cases = [
        ("driven, τ = [2, 0] N·m", [2.0, 0.0], 0.0),
        ("driven, τ = [−2, 0] N·m, θ2(0) = 0.7", [-2.0, 0.0], 0.7),
        ("held, τ = [0.3, 0] N·m", [0.3, 0.0], 0.0),
        ("held, τ = [0.2, −0.3] N·m", [0.2, -0.3], 0.0),
        (
            "held, τ = [−0.25, 0.35] N·m, θ2(0) = 1.2",
            [-0.25, 0.35],
            1.2,
        ),
        ("joint 2 slips in bursts, τ = [0, 0.4] N·m", [0.0, 0.4], 0.0),
    ];
    for (label, form, sign) in [
        ("odd, ramped sgn(a) (default)", GaussianForm::Odd, ramped),
        ("odd, exact sgn(a)", GaussianForm::Odd, exact_sa),
        ("printed, ramped sgn(a)", GaussianForm::Printed, ramped),
        ("printed, exact sgn(a)", GaussianForm::Printed, exact_sa),
    ] {
        let p = plant(form, sign);
        for (case, tau, q20) in cases {
            let (a, b) = halvings(&p, Vector2::new(0.0, q20), Vector2::from(tau));
            println!("| {label} | {case} | {a:.1e} | {b:.1e} |");
        }
    }

    // Random constant torques below 0.6 / 0.8 N·m from random θ2, default plant.
    let p = Plant::default();
    let mut seed: u64 = 7;
    let mut uniform = |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    let mut gaps: Vec<f64> = (0..60)
        .map(|_| {
            let tau = Vector2::new(uniform(-0.6, 0.6), uniform(-0.8, 0.8));
            let q0 = Vector2::new(0.0, uniform(-1.6, 1.6));
            halvings(&p, q0, tau).0
        })
        .collect();
    gaps.sort_by(f64::total_cmp);
    println!(
        "\n60 random constant torques (|τ1| < 0.6, |τ2| < 0.8 N·m, random θ2(0)), default \
         plant, 1e-4 → 5e-5 s: median {:.1e}, 90th percentile {:.1e}, largest {:.1e} rad",
        gaps[30], gaps[54], gaps[59]
    );

    // The NRC sinusoid in closed loop, 4 s, across the reversals at π/2 and 3π/2.
    let run = |substep: f64| {
        let mut c = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default());
        let x0 = state(
            Vector2::new(0.1, 0.1),
            Vector2::repeat(std::f64::consts::FRAC_PI_6),
        );
        let steps = StepSettings {
            control_period: 1e-3,
            substep,
        };
        simulate(&p, &mut c, &Sinusoid::default(), steps, x0, 4.0)
            .expect("valid settings")
            .samples
            .iter()
            .map(|s| angles(&s.x))
            .collect::<Vec<_>>()
    };
    let (coarse, fine, finer) = (run(2e-4), run(1e-4), run(5e-5));
    println!(
        "NRC sinusoid, closed loop, 4 s: 2e-4 → 1e-4 s {:.1e} rad, 1e-4 → 5e-5 s {:.1e} rad",
        largest_gap(&coarse, &fine),
        largest_gap(&fine, &finer)
    );
}
