//! Development probe: the true states of a class log, and simulations of one window from
//! them with the noise-free and the logged torques.
use nalgebra::Vector2;
use scara_identify::evaluation::plant::{plant_state, run_closed_loop, EvaluationPlant};
use scara_identify::evaluation::{generate, standard_classes};
use scara_models::sim::integrate;
use scara_models::{MassUncertainty, Plant, Reference, RobotParams, State};

fn main() {
    let mut args = std::env::args().skip(1);
    let class = args.next().unwrap();
    let robot: usize = args.next().unwrap().parse().unwrap();
    let start: usize = args.next().unwrap().parse().unwrap();
    let len: usize = args.next().unwrap().parse().unwrap();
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
    let xs = samples[start].x;
    let x0 = State::from([xs[0], xs[1], xs[2], xs[3], xs[4], xs[5]]);
    let run = |x0: State, noisy: bool| -> Vec<State> {
        let mut x = x0; let mut out = vec![x];
        for k in start..start + len - 1 {
            let tau = if noisy { Vector2::new(log.tau[0][k], log.tau[1][k]) } else { samples[k].tau };
            x = integrate(&plant, 0.0, &x, &tau, dt / steps as f64, steps);
            out.push(x);
        }
        out
    };
    let clean = run(x0, false);
    let noisy = run(x0, true);
    println!("k   clean: dq1 dq2 vs truth | noisy: dq1 dq2 | true v1 v2 af1 af2 | logged tau - true tau");
    for k in (0..len).step_by((len / 30).max(1)) {
        let t = samples[start + k].x;
        println!("{:4} {:+.1e} {:+.1e} | {:+.1e} {:+.1e} | {:+.4} {:+.4} {:+.2} {:+.2} | {:+.4} {:+.4}", k,
            t[0] - clean[k][0], t[1] - clean[k][1], t[0] - noisy[k][0], t[1] - noisy[k][1], t[2], t[3], t[4], t[5],
            log.tau[0][start + k] - samples[start + k].tau[0], log.tau[1][start + k] - samples[start + k].tau[1]);
    }
}
