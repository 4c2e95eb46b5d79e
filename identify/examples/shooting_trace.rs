//! Development probe: simulate one window of a class log at the truth from the filtered
//! state and from perturbed ones, print the angle error along it.
use scara_identify::evaluation::{generate, standard_classes};
use scara_identify::filter::{derivative, LowPass};
use scara_models::sim::integrate;
use scara_models::{MassUncertainty, Plant, RobotParams, State};
use nalgebra::Vector2;

fn main() {
    let mut args = std::env::args().skip(1);
    let class = args.next().unwrap();
    let robot: usize = args.next().unwrap().parse().unwrap();
    let start: usize = args.next().unwrap().parse().unwrap();
    let len: usize = args.next().unwrap().parse().unwrap();
    let spec = standard_classes().into_iter().find(|c| c.name == class).unwrap();
    let e = generate(&spec, robot, 1).unwrap();
    let log = &e.log;
    let dt = log.sample_period();
    let f = LowPass::butterworth(4, 25.0, 1.0 / dt).unwrap();
    let qf = [0, 1].map(|i| f.filtfilt(&log.q[i]));
    let v = [0, 1].map(|i| derivative(&qf[i], dt));
    let a = [0, 1].map(|i| derivative(&v[i], dt));
    let alpha = 1.0 - (-dt / 5e-3f64).exp();
    let mut af = [a[0][0], a[1][0]];
    for k in 0..=start { for i in 0..2 { af[i] += alpha * (a[i][k] - af[i]); } }
    let mut truth = e.truth;
    truth.friction.gaussian = RobotParams::default().friction.gaussian;
    let plant = Plant { robot: truth, uncertainty: MassUncertainty::NONE, ..Plant::default() };
    let x0 = State::from([qf[0][start], qf[1][start], v[0][start], v[1][start], af[0], af[1]]);
    let steps = (dt / 1e-4).round() as usize;
    let run = |x0: State| -> Vec<State> {
        let mut x = x0; let mut out = vec![x];
        for k in start..start + len - 1 {
            let tau = Vector2::new(log.tau[0][k], log.tau[1][k]);
            x = integrate(&plant, 0.0, &x, &tau, dt / steps as f64, steps);
            out.push(x);
        }
        out
    };
    let base = run(x0);
    let mut pv = x0; pv[3] += 1e-3;
    let pert = run(pv);
    let mut pa = x0; pa[5] += 1.0;
    let perta = run(pa);
    println!("k   q1err      q2err     v1sim    v2sim   v1log   v2log  af2 | dq2(v2+1e-3) dq2(af2+1)");
    for k in (0..len).step_by((len / 40).max(1)) {
        let s = &base[k];
        println!("{:4} {:+.2e} {:+.2e} {:+.4} {:+.4} {:+.4} {:+.4} {:+.2} | {:+.2e} {:+.2e}", k,
            log.q[0][start + k] - s[0], log.q[1][start + k] - s[1], s[2], s[3], v[0][start + k], v[1][start + k], s[5],
            pert[k][1] - s[1], perta[k][1] - s[1]);
    }
}
