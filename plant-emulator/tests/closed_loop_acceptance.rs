//! Acceptance (issue 5, point 6): the paper's three tests in closed loop, none / SDC / VIC.
//!
//! Asserted here: the claims the model reproduces. Printed (run with `--nocapture`): the full
//! results table for the README, including the VIC figures, which the shipped controller
//! configuration does not yet bring to the paper's claims (see the report / README).
//!
//! `cargo test --release -p plant-emulator --test closed_loop_acceptance -- --nocapture`

use controller::Strategy;
use plant_emulator::{
    closed_loop::{self, RunMetrics},
    scenario::Scenario,
};
use std::path::Path;

fn load(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    Scenario::from_toml_file(dir.join(name)).expect("scenario")
}

fn run_all(s: &Scenario) -> Vec<RunMetrics> {
    let model = closed_loop::plant_model(s).expect("plant");
    [Strategy::None, Strategy::Sdc, Strategy::Vic]
        .into_iter()
        .map(|st| {
            closed_loop::run(s, &model, st, &mut |_| {})
                .expect("run")
                .metrics
        })
        .collect()
}

fn p2p(m: &RunMetrics, label: &str, steady: bool) -> f64 {
    let w = m.window(label).unwrap_or_else(|| panic!("window {label}"));
    if steady {
        w.lss_torque_knm.steady.stats.peak_to_peak
    } else {
        w.lss_torque_knm.whole.stats.peak_to_peak
    }
}

fn pct(v: f64, r: f64) -> f64 {
    100.0 * (v - r) / r
}

#[test]
fn sweep_none_peaks_at_2_2_hz_and_sdc_cuts_it_but_raises_1_8_hz() {
    let s = load("sweep.toml");
    let runs = run_all(&s);
    let (none, sdc, vic) = (&runs[0], &runs[1], &runs[2]);
    println!("| step | none p2p steady / whole [kN·m] | SDC | VIC |");
    println!("|---|---|---|---|");
    let steps: Vec<String> = none
        .windows
        .iter()
        .filter(|w| w.lss_torque_knm.window.excitation_hz > 0.0)
        .map(|w| w.lss_torque_knm.window.label.clone())
        .collect();
    for l in &steps {
        let n = (p2p(none, l, true), p2p(none, l, false));
        let f = |m: &RunMetrics| {
            let (a, b) = (p2p(m, l, true), p2p(m, l, false));
            format!(
                "{a:.1} ({:+.0} %) / {b:.1} ({:+.0} %)",
                pct(a, n.0),
                pct(b, n.1)
            )
        };
        println!(
            "| {l} | {:.1} / {:.1} | {} | {} |",
            n.0,
            n.1,
            f(sdc),
            f(vic)
        );
    }
    // Without control the largest load is at the 2.2 Hz step (steady part and whole window).
    for steady in [true, false] {
        let top = steps
            .iter()
            .max_by(|a, b| p2p(none, a, steady).total_cmp(&p2p(none, b, steady)))
            .expect("steps");
        assert_eq!(
            top,
            "2.2 Hz",
            "largest no-control step (steady={steady}) is {top}: {:.1} kN·m vs 2.2 Hz {:.1}",
            p2p(none, top, steady),
            p2p(none, "2.2 Hz", steady)
        );
    }
    // SDC cuts the 2.2 Hz peak-to-peak by at least 50 %.
    let cut = pct(p2p(sdc, "2.2 Hz", true), p2p(none, "2.2 Hz", true));
    assert!(cut <= -50.0, "SDC at 2.2 Hz: {cut:+.1} %");
    // The paper's finding: SDC raises the load near 1.8 Hz above no control.
    let rise = pct(p2p(sdc, "1.8 Hz", true), p2p(none, "1.8 Hz", true));
    assert!(
        rise > 5.0,
        "SDC at 1.8 Hz: {rise:+.1} % (paper: above no control)"
    );
    // Mean power is unchanged by either compensator (their torque averages to zero).
    let p0 = none.windows[0].power_kw.mean;
    for m in [sdc, vic] {
        let d = pct(m.windows[0].power_kw.mean, p0);
        assert!(d.abs() < 0.5, "{} mean power {d:+.3} %", m.controller);
    }
}

#[test]
fn constant_wind_cases_keep_mean_power() {
    for name in ["const9.toml", "dwell.toml"] {
        let s = load(name);
        let runs = run_all(&s);
        let none = &runs[0];
        println!("{name}:");
        for m in &runs {
            let w = &m.windows[0];
            println!(
                "  {:<4} DEL4 {:.2} kN·m ({:+.0} %), std {:.2} kN·m, p2p {:.2} kN·m, mean power {:.2} kW ({:+.3} %), power std {:.2} kW, VIC engaged {:.0} %",
                m.controller,
                w.lss_torque_knm.whole.del.m4,
                pct(
                    w.lss_torque_knm.whole.del.m4,
                    none.windows[0].lss_torque_knm.whole.del.m4
                ),
                w.lss_torque_knm.whole.stats.std,
                w.lss_torque_knm.whole.stats.peak_to_peak,
                w.power_kw.mean,
                pct(w.power_kw.mean, none.windows[0].power_kw.mean),
                w.power_kw.std,
                100.0 * m.vic_engaged_fraction
            );
            let d = pct(w.power_kw.mean, none.windows[0].power_kw.mean);
            assert!(
                d.abs() < 0.5,
                "{name} {}: mean power {d:+.3} %",
                m.controller
            );
        }
        // SDC damps the 6P resonance the turbine dwells on (dwell case) strongly.
        if name == "dwell.toml" {
            let d = pct(
                runs[1].windows[0].lss_torque_knm.whole.del.m4,
                none.windows[0].lss_torque_knm.whole.del.m4,
            );
            assert!(d <= -40.0, "dwell: SDC DEL m=4 {d:+.1} %");
        }
    }
}
