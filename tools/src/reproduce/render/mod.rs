//! The report of `scara reproduce`: [`Findings`] as Markdown. Nothing here decides a
//! verdict or computes a figure; it only words and formats what the findings hold.

mod setup;

use std::fmt::Write as _;

use scara_models::{ControlLawKind, FrictionModel};

use super::claims::{Claim, Miss, OrderMiss};
use super::findings::{
    CertificateFindings, CertificateRun, CompensationFindings, Findings, Ordering, PayloadFindings,
    SetUp, SineFindings, StepFindings,
};
use crate::markdown::{signed, verdict, Table};
use setup::tidy;

/// The friction compensation as the tables and legends name it.
pub fn compensation_label(c: FrictionModel) -> &'static str {
    match c {
        FrictionModel::None => "none",
        FrictionModel::CoulombViscous => "Coulomb-viscous",
        FrictionModel::Stribeck => "Stribeck (no Gaussian)",
        FrictionModel::StribeckGaussian => "modified Stribeck (full)",
    }
}

/// The whole report; `figures` are the file names of the figures, linked at the end.
pub fn report(f: &Findings, figures: &[&str]) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Reproduction of the paper's simulation study\n");
    let _ = writeln!(
        out,
        "Written by `scara reproduce` ({} {}). Every number below comes from this run; \
         rerun the command to regenerate it.\n",
        env!("CARGO_PKG_NAME"),
        env!("CARGO_PKG_VERSION")
    );
    out += &setup::setup(&f.setup);
    out += &step(&f.step, &f.setup);
    out += &sine(&f.sine, &f.setup);
    out += &payloads(&f.payloads);
    out += &compensation(&f.compensation);
    out += &certificate(&f.certificate);
    let _ = writeln!(out, "## Figures\n");
    for name in figures {
        let _ = writeln!(out, "![{name}]({name})\n");
    }
    out
}

fn show_time(t: Option<f64>) -> String {
    t.map_or("not reached".into(), |t| format!("{t:.3} s"))
}

fn step(f: &StepFindings, s: &SetUp) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## 1. Step response (simulation, Figs. 2–3)\n");
    let mut table = Table::new([
        "controller",
        "joint",
        "rise time",
        "settling time",
        "steady-state band (deg)",
        "paper's band (deg)",
    ]);
    for r in &f.rows {
        let (plo, phi) = r.paper_band;
        table.row([
            r.kind.label().to_owned(),
            (r.joint + 1).to_string(),
            show_time(r.rise),
            show_time(r.settling),
            format!("{:.5} to {:.5}", r.band.0, r.band.1),
            format!("{plo} to {phi}"),
        ]);
    }
    out += &table.render();
    let _ = writeln!(out);

    let Claim { holds, evidence: e } = &f.settling;
    let (pid, mpd, nrc) = (e.times.pid, e.times.mpd, e.times.nrc);
    let _ = writeln!(
        out,
        "{}",
        verdict(
            *holds,
            &format!(
                "the NRC responds in about {} s, PID and MPD in more than {} s.",
                e.paper_nrc, e.paper_others
            ),
            &format!(
                "{} % settling times joint 1 / joint 2: NRC {:.3} / {:.3} s, MPD {:.3} / {:.3} s, \
                 PID {:.3} / {:.3} s (10–90 % rise times in the table){}.",
                tidy(s.settling_band * 100.0),
                nrc[0],
                nrc[1],
                mpd[0],
                mpd[1],
                pid[0],
                pid[1],
                if *holds {
                    ""
                } else {
                    "; the NRC is not the fastest on both joints"
                }
            ),
        )
    );
    let Claim { holds, evidence: b } = &f.band;
    let band = |(lo, hi): (f64, f64)| format!("{}° to {}°", signed(lo), signed(hi));
    let _ = writeln!(
        out,
        "{}",
        verdict(
            *holds,
            &format!(
                "the NRC has the narrowest steady-state error band ({}, against MPD's {} and \
                 PID's {}).",
                band(b.paper.nrc),
                band(b.paper.mpd),
                band(b.paper.pid)
            ),
            &format!(
                "widest band over both joints: NRC {:.5}°, MPD {:.5}°, PID {:.5}°.",
                b.widths.nrc, b.widths.mpd, b.widths.pid
            ),
        )
    );
    let c = &f.cycle;
    let plain = c.uncompensated_band;
    let _ = writeln!(
        out,
        "\nWith full friction compensation the model-based controllers do not come to rest: \
         the compensation, at the measured velocity and θ̈d = 0, and the plant's friction \
         (whose Gaussian term reads the plant's own acceleration) do not cancel near zero \
         velocity, and the NRC's error keeps crossing zero in the steady-state window \
         ({} times on joint 1, {} on joint 2 in {} s, about {:.0} Hz), within the bands \
         above (try a 0.1 ms control period: `scara simulate --reference step \
         --control-period 1e-4 --substep 1e-5`). The same NRC without friction compensation \
         holds a band of {:.5}° to {:.5}° (joint 1) and {:.5}° to {:.5}° (joint 2).\n",
        c.crossings[0],
        c.crossings[1],
        tidy(c.span),
        c.frequency,
        plain[0].0,
        plain[0].1,
        plain[1].0,
        plain[1].1
    );
    out
}

fn sine(f: &SineFindings, s: &SetUp) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "## 2. Sinusoid tracking (simulation, Figs. 4–9)\n");
    let mut table = Table::new(["controller", "joint", "RMSE (deg)", "MAXE (deg)"]);
    for kind in ControlLawKind::ALL {
        let e = f.errors.get(kind);
        for i in 0..2 {
            table.row([
                kind.label().to_owned(),
                (i + 1).to_string(),
                format!("{:.5}", e.rmse[i]),
                format!("{:.5}", e.maxe[i]),
            ]);
        }
    }
    out += &table.render();
    let _ = writeln!(out);
    let Claim { holds, evidence: e } = &f.smallest;
    let (pid, mpd, nrc) = (e.rmse.pid, e.rmse.mpd, e.rmse.nrc);
    let _ = writeln!(
        out,
        "{}",
        verdict(
            *holds,
            "the NRC has the smallest steady-state error (shown in figures only).",
            &format!(
                "RMSE joint 1 / joint 2: NRC {:.5} / {:.5}°, MPD {:.5} / {:.5}°, PID {:.5} / \
                 {:.5}°; the NRC improves on the MPD by at most {:.2} %.",
                nrc[0], nrc[1], mpd[0], mpd[1], pid[0], pid[1], e.mpd_gap
            ),
        )
    );
    let _ = writeln!(
        out,
        "\nWhy NRC and MPD are so close here: with ε = {} the robust term −β/(η + ε) is \
         about (γ²ρ⁴/ε)‖σ‖²σ for small σ, cubic in the error; at the errors this simulation \
         reaches it is orders of magnitude below the PD terms.\n",
        s.nrc.epsilon
    );
    out
}

fn miss_text(m: &Miss) -> String {
    format!(
        "joint {} {} {:.5}° against {} {:.5}°",
        m.joint + 1,
        m.metric.label(),
        m.nrc,
        m.other.label(),
        m.value
    )
}

fn payloads(f: &PayloadFindings) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "## 3. Payloads: the paper's hardware Tables 2, 4, 5 beside this simulation\n"
    );
    let _ = writeln!(
        out,
        "Degrees. \"hw\" is the paper's hardware figure, \"sim\" this simulation's. The last \
         column is the NRC's improvement over PID / MPD, (other − NRC)/other.\n"
    );
    let mut table = Table::new([
        "payload",
        "joint",
        "metric",
        "PID hw",
        "PID sim",
        "MPD hw",
        "MPD sim",
        "NRC hw",
        "NRC sim",
        "NRC gain hw",
        "NRC gain sim",
    ]);
    for r in &f.rows {
        let (hw, sim) = (&r.hardware, &r.simulation);
        let gain = |g: [f64; 2]| format!("{:.1} % / {:.1} %", g[0], g[1]);
        table.row([
            format!("{} kg", r.payload),
            (r.joint + 1).to_string(),
            r.metric.label().to_owned(),
            format!("{:.4}", hw.pid),
            format!("{:.4}", sim.pid),
            format!("{:.4}", hw.mpd),
            format!("{:.4}", sim.mpd),
            format!("{:.4}", hw.nrc),
            format!("{:.4}", sim.nrc),
            gain(r.hardware_gain),
            gain(r.simulation_gain),
        ]);
    }
    out += &table.render();
    let _ = writeln!(out);
    for Claim { holds, evidence: e } in &f.smaller {
        let mut detail = if e.misses.is_empty() {
            "it does, in both metrics and on both joints.".to_owned()
        } else {
            let misses: Vec<String> = e.misses.iter().map(miss_text).collect();
            format!("the NRC is not smaller in: {}.", misses.join("; "))
        };
        if e.same_as_mpd {
            detail += " NRC and MPD agree within 1 % in every metric.";
        }
        let _ = writeln!(
            out,
            "{}",
            verdict(
                *holds,
                &format!(
                    "at {} kg the NRC has a smaller RMSE and MAXE than PID and MPD on both joints.",
                    e.payload
                ),
                &detail,
            )
        );
    }
    let Claim { holds, evidence: g } = &f.growth;
    let (hw, sim) = (&g.hardware, &g.simulation);
    let _ = writeln!(
        out,
        "{}",
        verdict(
            *holds,
            &format!(
                "with payload the NRC's error grows only a little, the others' a lot (hardware: \
                 joint 2 RMSE {:+.0} % NRC, {:+.0} % MPD, {:+.0} % PID from {} to {} kg).",
                hw.nrc[1], hw.mpd[1], hw.pid[1], g.from, g.to
            ),
            &format!(
                "RMSE growth from {} to {} kg, joint 1 / joint 2: NRC {:+.1} / {:+.1} %, MPD \
                 {:+.1} / {:+.1} %, PID {:+.1} / {:+.1} %.",
                g.from,
                g.to,
                sim.nrc[0],
                sim.nrc[1],
                sim.mpd[0],
                sim.mpd[1],
                sim.pid[0],
                sim.pid[1]
            ),
        )
    );
    let _ = writeln!(out);
    out
}

fn prose_label(c: FrictionModel) -> &'static str {
    match c {
        FrictionModel::None => "none",
        FrictionModel::CoulombViscous => "Coulomb–viscous",
        FrictionModel::Stribeck => "Stribeck",
        FrictionModel::StribeckGaussian => "full",
    }
}

fn order_miss_text(m: &OrderMiss) -> String {
    format!(
        "joint {} {}, {} {:.4}° against {} {:.4}°",
        m.joint + 1,
        m.metric.label(),
        prose_label(m.better),
        m.better_value,
        prose_label(m.worse),
        m.worse_value
    )
}

fn ordering_verdict(c: &Claim<Ordering>) -> String {
    let o = &c.evidence;
    let (full, cv, none) = (o.full.rmse, o.coulomb_viscous.rmse, o.none.rmse);
    let misses: Vec<String> = o.misses.iter().map(order_miss_text).collect();
    verdict(
        c.holds,
        &format!(
            "({} form) the full model beats Coulomb–viscous, which beats no compensation, in \
             RMSE and MAXE on both joints.",
            o.form.name()
        ),
        &format!(
            "RMSE joint 1 / joint 2: full {:.4} / {:.4}°, Coulomb–viscous {:.4} / {:.4}°, \
             none {:.4} / {:.4}°{}.",
            full[0],
            full[1],
            cv[0],
            cv[1],
            none[0],
            none[1],
            if misses.is_empty() {
                String::new()
            } else {
                format!("; the ordering does not hold in: {}", misses.join("; "))
            }
        ),
    )
}

fn compensation(f: &CompensationFindings) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "## 4. Friction compensation inside the NRC: the paper's hardware Table 3 beside this simulation\n"
    );
    let _ = writeln!(
        out,
        "RMSE / MAXE in degrees, {} kg. The paper has no Stribeck-only column.\n",
        f.payload
    );
    let [form, other] = f.forms;
    let mut table = Table::new([
        "joint".to_owned(),
        "compensation".to_owned(),
        "hardware".to_owned(),
        format!("simulation, {} form", form.name()),
        format!("simulation, {} form", other.name()),
    ]);
    let both = |(rmse, maxe): (f64, f64)| format!("{rmse:.4} / {maxe:.4}");
    for r in &f.rows {
        table.row([
            (r.joint + 1).to_string(),
            compensation_label(r.compensation).to_owned(),
            r.hardware.map_or("—".into(), both),
            both(r.simulation[0]),
            both(r.simulation[1]),
        ]);
    }
    out += &table.render();
    let _ = writeln!(out);
    for claim in &f.ordering {
        let _ = writeln!(out, "{}", ordering_verdict(claim));
    }
    let _ = writeln!(
        out,
        "\nThe two forms of the Gaussian reversal term (17): as printed, `fg = s exp(−(v/v_i)²)` \
         is even in (v, a) while the rest of the law is odd, so the friction is not the same in \
         both directions (low when leaving a reversal at positive velocity, doubled when \
         leaving it at negative velocity). The project's default, the odd form \
         `fg = sgn(v) s exp(−(v/v_i)²)`, applies the term to the friction's magnitude, so \
         that F(−v, −a) = −F(v, a), as for any joint with symmetric bearings and gears. The \
         paper's own figures cannot tell which form its hardware had; the simulated table is \
         shown in both. What each form does to the plant alone, from this run:\n"
    );
    let check = &f.checks[0];
    let mut table = Table::new([
        "form".to_owned(),
        "PID on the sinusoid and on its negation, from rest: largest magnitude of θ + θ_mirror \
         (rad)"
            .to_owned(),
        format!(
            "open loop, τ = [{}, {}] N·m for {} s: largest change of θ when the RK4 step is \
             halved from {} s (rad)",
            check.torque[0],
            check.torque[1],
            tidy(check.duration),
            check.substep
        ),
    ]);
    for c in &f.checks {
        table.row([
            c.form.name().to_owned(),
            format!("{:.2e}", c.mirror),
            format!("{:.2e}", c.halving),
        ]);
    }
    out += &table.render();
    let _ = writeln!(
        out,
        "\nIn simulation the compensated model is the plant's own friction law with the same \
         parameters, so full compensation is exact but for the acceleration it reads (θ̈d \
         instead of the plant's filtered acceleration); on hardware the model is only an \
         approximation.\n"
    );
    out
}

fn run_label(r: &CertificateRun) -> String {
    format!(
        "{}, {} kg, {} compensation",
        if r.step { "step" } else { "sinusoid" },
        r.payload,
        match r.compensation {
            FrictionModel::StribeckGaussian => "full",
            FrictionModel::None => "no",
            other => compensation_label(other),
        }
    )
}

fn certificate(f: &CertificateFindings) -> String {
    let mut out = String::new();
    let base = &f.base;
    let _ = writeln!(out, "## 5. Stability certificate (section III.B)\n");
    let _ = writeln!(
        out,
        "From (31)–(46): V̇ ≤ −λ‖ê‖² + κ with κ = 1/(4γ) + ε, so V decreases outside \
         ‖ê‖ = √(κ/λ), and λ̲‖ê‖² ≤ V ≤ λ̄‖ê‖² confine every solution ultimately to \
         ‖ê‖ ≤ d̄ = √(κ/λ)·√(λ̄/λ̲). The paper's (47)–(51) are garbled in print; this is the \
         bound they state. λ̄ keeps the ½ of V that (35) drops. All of this holds only if \
         ‖Φ‖ ≤ ρ along the run, which the simulation can check, since it knows the true plant.\n"
    );
    let mut table = Table::new(["constant", "value"]);
    for (name, value) in [
        (
            "γ̲ = min λ(M) over angles and masses (kg·m²)",
            base.gamma_low,
        ),
        (
            "γ̄ = max λ(M) over angles and masses (kg·m²)",
            base.gamma_high,
        ),
        ("λ = min(λmin(PS), λmin(D))", base.lambda),
        ("λ̲ (34)", base.lambda_low),
        ("λ̄ (38)", base.lambda_high),
        ("κ = 1/(4γ) + ε", base.kappa),
        ("√(κ/λ): V decreases outside this ‖ê‖", base.decrease_radius),
        ("d̄: predicted ultimate bound on ‖ê‖", base.ultimate_bound),
    ] {
        table.row([name.to_owned(), format!("{value:.4}")]);
    }
    out += &table.render();
    let _ = writeln!(
        out,
        "\nThe constants above are for the {} kg plant; with payload γ̄ and d̄ grow slightly \
         (per-run d̄ below).\n",
        f.payload
    );
    let mut table = Table::new([
        "NRC run",
        "max ‖Φ‖ (N·m)",
        "share of samples with ‖Φ‖ > ρ",
        "max ‖½(∂M/∂t)σ‖ (N·m)",
        "max ‖ê‖",
        "max ‖ê‖, last half",
        "d̄",
    ]);
    for r in &f.runs {
        let c = &r.certificate;
        table.row([
            run_label(r),
            format!("{:.4}", c.phi_max),
            format!("{:.2} %", 100.0 * c.phi_exceed_fraction),
            format!("{:.4}", c.mass_rate_term_max),
            format!("{:.4}", c.error_norm_max),
            format!("{:.2e}", c.error_norm_final),
            format!("{:.2}", c.ultimate_bound),
        ]);
    }
    out += &table.render();
    let _ = writeln!(out);
    let Claim {
        holds,
        evidence: rho,
    } = &f.rho;
    let detail = if *holds {
        "it does in every NRC run.".to_owned()
    } else {
        let fails: Vec<String> = rho
            .failures
            .iter()
            .map(|&k| run_label(&f.runs[k]))
            .collect();
        format!(
            "it does in {} of {} runs; it does not in: {}. There the certificate does not apply.",
            f.runs.len() - fails.len(),
            f.runs.len(),
            fails.join("; ")
        )
    };
    let _ = writeln!(
        out,
        "{}",
        verdict(
            *holds,
            &format!("ρ = {} bounds the uncertainty ‖Φ‖ (27).", rho.rho),
            &detail
        )
    );
    let t = &f.tightness;
    let _ = writeln!(
        out,
        "- The certificate is {}: it predicts ‖ê‖ ≤ {:.2} (rad, rad/s) ultimately, and the \
         runs stay below {:.2e} in their last half, {:.0} times smaller. Most of the gap is \
         the ratio λ̄/λ̲ = {:.0}: λ̲ is set by the smallest eigenvalue of M, λ̄ by the largest \
         gain.",
        if *holds {
            "valid but very conservative"
        } else {
            "valid only where ρ holds, and very conservative"
        },
        t.bound,
        t.worst_final,
        t.ratio,
        t.lambda_ratio
    );
    let size = if f.mass_rate.small {
        "small against ρ in these runs".to_owned()
    } else {
        format!(
            "up to {:.0} % of ρ in these runs",
            100.0 * f.mass_rate.share_of_rho
        )
    };
    let _ = writeln!(
        out,
        "- The masses vary in time, so Ṁ has a part ∂M/∂t that the skew symmetry of Ṁ − 2C \
         (Theorem 1) does not remove; it adds ½(∂M/∂t)σ to Φ. The table shows its size: {size}.\n"
    );
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::reproduce::claims::{ByLaw, Errors, Metric};
    use crate::reproduce::findings::{MassRate, RhoBound, Smallest};
    use scara_models::certificate::Certificate;
    use scara_models::{ControlLaw, GaussianForm, NominalModel, Plant, Trajectory};

    #[test]
    fn the_sine_section_words_the_robust_term_with_the_epsilon_that_ran() {
        let s = setup::tests::paper_setup(|law| {
            if let ControlLaw::Nrc(nrc) = law {
                nrc.epsilon = 0.25;
            }
        });
        let rmse = ByLaw::from_array([[0.5, 0.3], [0.02, 0.01], [0.02, 0.01]]);
        let errors = ByLaw::new(|k| Errors {
            rmse: *rmse.get(k),
            maxe: *rmse.get(k),
        });
        let findings = SineFindings {
            errors,
            smallest: Claim {
                holds: false,
                evidence: Smallest { rmse, mpd_gap: 0.0 },
            },
        };
        let text = sine(&findings, &s);
        assert!(text.contains("with ε = 0.25 the robust term"), "{text}");
        assert!(text.contains("- **Does not agree.** Paper: the NRC has the smallest"));
        assert!(text.contains("| MPD | 2 | 0.01000 | 0.01000 |"), "{text}");
    }

    #[test]
    fn a_failed_ordering_names_the_step_that_fails() {
        let e = |rmse, maxe| Errors { rmse, maxe };
        let claim = Claim {
            holds: false,
            evidence: Ordering {
                form: GaussianForm::Odd,
                none: e([0.0727, 0.1266], [0.1030, 0.1687]),
                coulomb_viscous: e([0.0182, 0.0160], [0.0556, 0.0670]),
                full: e([0.0169, 0.0149], [0.0537, 0.0812]),
                misses: vec![OrderMiss {
                    joint: 1,
                    metric: Metric::Maxe,
                    better: FrictionModel::StribeckGaussian,
                    better_value: 0.0812,
                    worse: FrictionModel::CoulombViscous,
                    worse_value: 0.0670,
                }],
            },
        };
        assert_eq!(
            ordering_verdict(&claim),
            "- **Does not agree.** Paper: (odd form) the full model beats Coulomb–viscous, \
             which beats no compensation, in RMSE and MAXE on both joints. Simulation: RMSE \
             joint 1 / joint 2: full 0.0169 / 0.0149°, Coulomb–viscous 0.0182 / 0.0160°, none \
             0.0727 / 0.1266°; the ordering does not hold in: joint 2 MAXE, full 0.0812° \
             against Coulomb–viscous 0.0670°."
        );
    }

    #[test]
    fn runs_where_rho_fails_are_named_and_the_certificate_qualified() {
        let ControlLaw::Nrc(nrc) = ControlLaw::paper(ControlLawKind::Nrc, NominalModel::default())
        else {
            unreachable!()
        };
        let base = Certificate::evaluate(&Plant::default(), &nrc, &Trajectory { samples: vec![] });
        let run = |step, payload, compensation, exceed| CertificateRun {
            step,
            payload,
            compensation,
            certificate: Certificate {
                phi_exceed_fraction: exceed,
                error_norm_final: 0.04,
                ..base
            },
        };
        let runs = vec![
            run(true, 0.0, FrictionModel::StribeckGaussian, 0.0),
            run(false, 1.0, FrictionModel::None, 0.02),
        ];
        let f = CertificateFindings {
            payload: 0.0,
            base,
            rho: Claim {
                holds: false,
                evidence: RhoBound {
                    rho: 2.0,
                    failures: vec![1],
                },
            },
            tightness: crate::reproduce::claims::tightness(&base, &[runs[0].certificate]),
            mass_rate: MassRate {
                share_of_rho: 0.25,
                small: false,
            },
            runs,
        };
        let text = certificate(&f);
        assert!(
            text.contains("| step, 0 kg, full compensation | "),
            "{text}"
        );
        assert!(
            text.contains("| sinusoid, 1 kg, no compensation | "),
            "{text}"
        );
        assert!(text.contains(
            "- **Does not agree.** Paper: ρ = 2 bounds the uncertainty ‖Φ‖ (27). Simulation: it \
             does in 1 of 2 runs; it does not in: sinusoid, 1 kg, no compensation."
        ));
        assert!(
            text.contains("The certificate is valid only where ρ holds"),
            "{text}"
        );
        assert!(
            text.contains("its size: up to 25 % of ρ in these runs."),
            "{text}"
        );
    }
}
