//! Development probe: one class log, separable fit, multiple shooting; prints truth,
//! estimates, standard errors.
use std::time::Instant;

use scara_identify::evaluation::{generate, standard_classes, true_values};
use scara_identify::{identify, refine_by_shooting, FitSettings, ShootingSettings, PARAM_NAMES};
use scara_models::RobotParams;

fn main() {
    let mut args = std::env::args().skip(1);
    let class = args.next().unwrap_or("baseline-synth".into());
    let robot: usize = args.next().map(|s| s.parse().unwrap()).unwrap_or(0);
    let window: f64 = args.next().map(|s| s.parse().unwrap()).unwrap_or(0.25);
    let extra: Vec<String> = args.collect();
    let spec = standard_classes().into_iter().find(|c| c.name == class).unwrap();
    let e = generate(&spec, robot, 1).unwrap();
    let truth = true_values(&e.truth, &spec.mismatch);
    let fit = FitSettings::default();
    let t0 = Instant::now();
    let id = identify(std::slice::from_ref(&e.log), None, &RobotParams::default(), &fit, &|_, _| {}).unwrap();
    let t_sep = t0.elapsed().as_secs_f64();
    let mut s = ShootingSettings { window, ..ShootingSettings::default() };
    for x in &extra {
        let (k, v) = x.split_once('=').unwrap();
        match k {
            "cp" => s.control_period = Some(v.parse().unwrap()),
            "rounds" => s.rounds = v.parse().unwrap(),
            "iter" => s.iterations = v.parse().unwrap(),
            "steptol" => s.step_tolerance = v.parse().unwrap(),
            "huber" => s.huber_k = v.parse().unwrap(),
            "h" => s.difference_step = v.parse().unwrap(),
            "maxstep" => s.max_step = v.parse().unwrap(),
            "fromtruth" => {}
            _ => panic!("{k}"),
        }
    }
    let mut start = id.report.clone();
    if extra.iter().any(|x| x.starts_with("fromtruth")) {
        let mut t = e.truth;
        t.friction.gaussian = RobotParams::default().friction.gaussian;
        let mut est = scara_identify::Estimate::of(&t);
        est.nonlinear = est.nonlinear.canonical().0;
        start.estimate = est;
    }
    let t1 = Instant::now();
    let r = refine_by_shooting(std::slice::from_ref(&e.log), &RobotParams::default(), &start, &s, &fit, &|_, _| {}).unwrap();
    let t_sh = t1.elapsed().as_secs_f64();
    let sh = r.shooting.as_ref().unwrap();
    println!("{class} r{robot} window {window}: separable {t_sep:.2} s, shooting {t_sh:.2} s; {} rounds, {} iterations, {} sims, {} windows, {} noisy, {} huber, {} dropped; rms {:.2e},{:.2e} -> {:.2e},{:.2e}; scale {:.2e},{:.2e}; status {}",
        sh.rounds, sh.iterations, sh.simulations, sh.windows, sh.noise_weighted, sh.down_weighted, sh.dropped,
        sh.rms_angle.0[0], sh.rms_angle.0[1], sh.rms_angle.1[0], sh.rms_angle.1[1], sh.scale[0], sh.scale[1], sh.status.name());
    let sep = id.report.estimate.values();
    println!("{:5} {:>10} {:>8} {:>8} {:>8} {:>7} {:>8}", "par", "truth", "sep%", "shoot%", "se%", "z", "sepz");
    let mut cov = 0;
    for (k, p) in r.parameters.iter().enumerate() {
        let t = truth[k].unwrap_or(f64::NAN);
        let z = (p.value - t) / p.std_error;
        let zs = (sep[k] - t) / id.report.parameters[k].std_error;
        if z.abs() <= 1.96 { cov += 1; }
        println!("{:5} {:>10.5} {:>+8.2} {:>+8.2} {:>8.2} {:>+7.2} {:>+8.2}", PARAM_NAMES[k], t, 100.0*(sep[k]-t)/t, 100.0*(p.value-t)/t, 100.0*p.std_error/t.abs(), z, zs);
    }
    println!("covered {cov}/13");
}
