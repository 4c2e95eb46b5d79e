//! scratch
use scara_identify::evaluation::{generate, standard_classes};
use scara_identify::checks::{twin::twin_log, LogNoise};
use scara_identify::{fit, Dataset, FitSettings, LogOptions};
use scara_models::RobotParams;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let class = standard_classes().into_iter().find(|c| c.name == args[1]).unwrap();
    let r: usize = args[2].parse().unwrap();
    let e = generate(&class, r, 1).unwrap();
    let robot = RobotParams::default();
    let s = FitSettings { threads: 1, checks: None, ..FitSettings::default() };
    let t = Instant::now();
    let mut d = Dataset::prepare(std::slice::from_ref(&e.log), &robot, &s).unwrap();
    let rep = fit(&mut d, &s);
    println!("full fit {:.1} s evals {} status {}", t.elapsed().as_secs_f64(), rep.evaluations, rep.status.name());
    let t = Instant::now();
    let mut fitted = rep.estimate.apply(&robot); fitted.friction.gaussian = rep.gaussian;
    let tw = twin_log(&e.log, &fitted, &LogNoise::of(&e.log), 25.0, 1).unwrap();
    println!("twin sim {:.1} s", t.elapsed().as_secs_f64());
    let t = Instant::now();
    let mut d = Dataset::prepare(std::slice::from_ref(&tw), &robot, &s).unwrap();
    let rep2 = fit(&mut d, &s);
    println!("twin fit {:.1} s evals {} status {}", t.elapsed().as_secs_f64(), rep2.evaluations, rep2.status.name());
    let n = e.log.len();
    for (name, range) in [("first", 0..n/2), ("second", n/2..n)] {
        let t = Instant::now();
        let h = e.log.slice(range, name, &LogOptions::default());
        let mut d = Dataset::prepare(std::slice::from_ref(&h), &robot, &s).unwrap();
        let rep3 = fit(&mut d, &s);
        println!("{name} half fit {:.1} s evals {} status {}", t.elapsed().as_secs_f64(), rep3.evaluations, rep3.status.name());
    }
}
