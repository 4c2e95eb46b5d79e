//! Development probe: per window, the RMS angle error of simulations from the true state at
//! the truth, with clean, logged and low-passed logged torques.
use nalgebra::Vector2;
use scara_identify::evaluation::plant::{plant_state, run_closed_loop, EvaluationPlant};
use scara_identify::evaluation::{generate, standard_classes};
use scara_identify::filter::LowPass;
use scara_models::sim::integrate;
use scara_models::{MassUncertainty, Plant, Reference, RobotParams, State};

fn main() {
    let mut args = std::env::args().skip(1);
    let class = args.next().unwrap();
    let robot: usize = args.next().unwrap().parse().unwrap();
    let window: f64 = args.next().unwrap().parse().unwrap();
    let spec = standard_classes().into_iter().find(|c| c.name == class).unwrap();
    let e = generate(&spec, robot, 1).unwrap();
    let plant8 = EvaluationPlant::new(e.truth, spec.plant_friction());
    let mut controller = spec.controller.law();
    let r0 = e.reference.sample(0.0);
    let samples = run_closed_loop(&plant8, &mut controller, &e.reference, Some(spec.logging.counts()),
        spec.timing(), plant_state(r0.q, r0.dq), spec.logging.duration).unwrap();
    let log = &e.log;
    let dt = log.sample_period();
    let mut truth = e.truth;
    truth.friction.gaussian = RobotParams::default().friction.gaussian;
    let plant = Plant { robot: truth, uncertainty: MassUncertainty::NONE, ..Plant::default() };
    let steps = (dt / 1e-4).round() as usize;
    let len = (window / dt).round() as usize;
    let filtered: Vec<[Vec<f64>; 2]> = [50.0, 150.0].iter().map(|fc| {
        let f = LowPass::butterworth(2, *fc, 1.0 / dt).unwrap();
        [f.filtfilt(&log.tau[0]), f.filtfilt(&log.tau[1])]
    }).collect();
    let sep = scara_identify::identify(std::slice::from_ref(log), None, &RobotParams::default(), &scara_identify::FitSettings::default(), &|_, _| {}).unwrap().report.estimate;
    let psep = Plant { robot: sep.apply(&RobotParams::default()), uncertainty: MassUncertainty::NONE, ..Plant::default() };
    let sim = |plant: &Plant, start: usize, tau: &dyn Fn(usize) -> Vector2<f64>| -> Vec<[f64; 2]> {
        let xs = samples[start].x;
        let mut x = State::from([xs[0], xs[1], xs[2], xs[3], xs[4], xs[5]]);
        let mut out = vec![[x[0], x[1]]];
        for k in start..start + len - 1 {
            x = integrate(plant, 0.0, &x, &tau(k), dt / steps as f64, steps);
            out.push([x[0], x[1]]);
        }
        out
    };
    let diff = |a: &[[f64; 2]], b: &[[f64; 2]]| -> f64 {
        (a.iter().zip(b).map(|(x, y)| (x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2)).sum::<f64>() / (2 * a.len()) as f64).sqrt()
    };
    let rms_of = |start: usize, tau: &dyn Fn(usize) -> Vector2<f64>| -> f64 {
        let xs = samples[start].x;
        let mut x = State::from([xs[0], xs[1], xs[2], xs[3], xs[4], xs[5]]);
        let mut s = 0.0;
        for k in start..start + len - 1 {
            x = integrate(&plant, 0.0, &x, &tau(k), dt / steps as f64, steps);
            let t = samples[k + 1].x;
            s += (t[0] - x[0]).powi(2) + (t[1] - x[1]).powi(2);
        }
        (s / (2 * len) as f64).sqrt()
    };
    let n = samples.len();
    let mut start = 100;
    println!("start  clean    logged   lp50     lp150   minv1  minv2");
    let mut counts = [0usize; 4];
    let mut total = 0;
    while start + len < n - 100 {
        let c = rms_of(start, &|k| samples[k].tau);
        let l = rms_of(start, &|k| Vector2::new(log.tau[0][k], log.tau[1][k]));
        let f50 = rms_of(start, &|k| Vector2::new(filtered[0][0][k], filtered[0][1][k]));
        let f150 = rms_of(start, &|k| Vector2::new(filtered[1][0][k], filtered[1][1][k]));
        let lt = |k: usize| Vector2::new(log.tau[0][k], log.tau[1][k]);
        let ft = |k: usize| Vector2::new(filtered[0][0][k], filtered[0][1][k]);
        let pt = diff(&sim(&plant, start, &lt), &sim(&plant, start, &ft));
        let ps = diff(&sim(&psep, start, &lt), &sim(&psep, start, &ft));
        let truth_q: Vec<[f64; 2]> = (start..start + len).map(|k| [samples[k].x[0], samples[k].x[1]]).collect();
        let es = diff(&sim(&psep, start, &lt), &truth_q);
        let minv = |i: usize| samples[start..start + len].iter().map(|s| s.x[2 + i].abs()).fold(f64::INFINITY, f64::min);
        println!("{start:5} {c:.1e} {l:.1e} {f50:.1e} {f150:.1e} {:.3} {:.3} | pert@truth {pt:.1e} pert@sep {ps:.1e} err@sep {es:.1e}", minv(0), minv(1));
        for (j, v) in [c, l, f50, f150].iter().enumerate() { if *v > 1e-4 { counts[j] += 1; } }
        total += 1;
        start += len;
    }
    println!("windows with RMS > 1e-4 rad: clean {} logged {} lp50 {} lp150 {} of {total}", counts[0], counts[1], counts[2], counts[3]);
}
