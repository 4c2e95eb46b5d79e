use scara_identify::evaluation::{generate, standard_classes, true_values};
use scara_identify::{identify, FitSettings};
use scara_models::RobotParams;
use std::time::Instant;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let class_names: Vec<&str> = args[1].split(',').collect();
    let robots: Vec<usize> = args[2].split(',').map(|s| s.parse().unwrap()).collect();
    let all = standard_classes();
    for cn in class_names {
        let class = all.iter().find(|c| c.name == cn).unwrap();
        for &r in &robots {
            let e = generate(class, r, 1).unwrap();
            let truth = true_values(&e.truth, &class.mismatch);
            let settings = FitSettings { threads: 1, ..FitSettings::default() };
            let t0 = Instant::now();
            let id = identify(std::slice::from_ref(&e.log), None, &RobotParams::default(), &settings, &|_, _| {}).unwrap();
            let secs = t0.elapsed().as_secs_f64();
            let rep = &id.report;
            let ch = rep.checks.as_ref().unwrap();
            println!("== {cn} r{r}: {:.1} s status {} rms {:.4} {:.4}", secs, rep.status.name(), rep.rms[0], rep.rms[1]);
            println!("  noise {:?} floor {:.5} {:.5}", ch.noise[0], ch.noise_floor[0], ch.noise_floor[1]);
            if let Some(Ok(t)) = &ch.twin { println!("  twin rms {:.4} {:.4} status {} ratio {:?}", t.rms[0], t.rms[1], t.status, ch.residual_ratio()); } else { println!("  twin {:?}", ch.twin.as_ref().map(|t| t.as_ref().err())); }
            println!("  regimes real {:?}", ch.regimes);
            if let Some(Ok(t)) = &ch.twin { println!("  regimes twin {:?}", t.regimes); }
            for f in &ch.findings { println!("  FINDING {}", f.message); }
            let tw = match &ch.twin { Some(Ok(t)) => Some(t), _ => None };
            let hv = match &ch.halves { Some(Ok(h)) => Some(h), _ => None };
            let mut cov_stat = 0; let mut cov_tot = 0; let mut unfl = 0; let mut cov_unfl = 0;
            for (k, p) in rep.parameters.iter().enumerate() {
                let Some(tv) = truth[k] else { continue };
                let err = (p.value - tv) / tv;
                let in_stat = (p.value - tv).abs() <= 1.96 * p.statistical_error;
                let in_tot = (p.value - tv).abs() <= 1.96 * p.std_error;
                cov_stat += in_stat as usize; cov_tot += in_tot as usize;
                if p.determined { unfl += 1; cov_unfl += in_tot as usize; }
                println!("  {:4} err {:+8.2}% se {:7.2}% tot {:7.2}% twinerr {:+8.2}% z {:+6.2} {} {} {}",
                    p.name, 100.0*err, 100.0*p.statistical_error/tv.abs(), 100.0*p.std_error/tv.abs(),
                    tw.map_or(f64::NAN, |t| 100.0*t.error[k]/tv.abs()), hv.map_or(f64::NAN, |h| h.z[k]),
                    if in_stat {"in"} else {"--"}, if in_tot {"IN"} else {"OUT"}, p.reason.as_deref().unwrap_or(""));
            }
            println!("  coverage stat {cov_stat} total {cov_tot} unflagged {cov_unfl}/{unfl}");
            let maxz = hv.map_or(f64::NAN, |h| h.z.iter().fold(0.0f64, |m, z| m.max(z.abs())));
            println!("SUMMARY {cn} r{r} t={secs:.1} ratio={:?} findings={} maxz={maxz:.2} cov_stat={cov_stat} cov_tot={cov_tot} unfl={cov_unfl}/{unfl}", ch.residual_ratio().map(|r| [(r[0]*100.0).round()/100.0, (r[1]*100.0).round()/100.0]), ch.findings.len());
        }
    }
}
