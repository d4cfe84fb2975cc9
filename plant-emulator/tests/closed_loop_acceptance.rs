//! Acceptance: the paper's three tests in closed loop, none / SDC / VIC.
//!
//! Asserted here: the claims, with the ONE shipped controller configuration
//! (`controller::Config::GRC`) for all three tests. Printed (run with `--nocapture`): the full
//! results table for the README.
//!
//! `cargo test --release -p plant-emulator --test closed_loop_acceptance -- --nocapture`

use controller::Strategy;
use plant_emulator::{
    closed_loop::{self, RunMetrics, RunResult},
    metrics::rainflow,
    scenario::Scenario,
};
use std::path::Path;

fn load(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    Scenario::from_toml_file(dir.join(name)).expect("scenario")
}

fn run_all(s: &Scenario) -> Vec<RunResult> {
    let model = closed_loop::plant_model(s).expect("plant");
    [Strategy::None, Strategy::Sdc, Strategy::Vic]
        .into_iter()
        .map(|st| closed_loop::run(s, &model, st, &mut |_| {}).expect("run"))
        .collect()
}

/// DEL (m = 4, 1 Hz equivalent) of the LSS torque over `[a, b)` s with its slow trend removed
/// (minus a centred 2 s moving mean, whose gain at 2.24 Hz is 0.07, so the resonant cycles
/// pass nearly unchanged while the torque law's mean rise with speed, which no compensator can
/// or should change, does not count as a load cycle).
fn detrended_del4(tr: &closed_loop::Trace, a: f64, b: f64) -> f64 {
    let dt = tr.dt_s;
    let half = (1.0 / dt).round() as usize;
    let x = &tr.torque_lss_knm;
    let i0 = (a / dt).round() as usize;
    let i1 = ((b / dt).round() as usize).min(x.len());
    let y: Vec<f64> = (i0..i1)
        .map(|i| {
            let (lo, hi) = (i.saturating_sub(half), (i + half + 1).min(x.len()));
            x[i] - x[lo..hi].iter().sum::<f64>() / (hi - lo) as f64
        })
        .collect();
    let cycles = rainflow::count(&y);
    rainflow::damage_equivalent_load(&cycles, 4.0, b - a)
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
    let (none, sdc, vic) = (&runs[0].metrics, &runs[1].metrics, &runs[2].metrics);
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
    // VIC cuts the 2.2 Hz peak-to-peak by at least 50 % (steady part), and at no other step,
    // steady part or whole window, raises it by more than 5 %.
    let cut = pct(p2p(vic, "2.2 Hz", true), p2p(none, "2.2 Hz", true));
    assert!(cut <= -50.0, "VIC at 2.2 Hz: {cut:+.1} %");
    for l in steps.iter().filter(|l| l.as_str() != "2.2 Hz") {
        for steady in [true, false] {
            let d = pct(p2p(vic, l, steady), p2p(none, l, steady));
            assert!(d <= 5.0, "VIC at {l} (steady={steady}): {d:+.1} % vs none");
        }
    }
    // Mean power is unchanged by either compensator (their torque averages to zero).
    let p0 = none.windows[0].power_kw.mean;
    for m in [sdc, vic] {
        let d = pct(m.windows[0].power_kw.mean, p0);
        assert!(d.abs() < 0.5, "{} mean power {d:+.3} %", m.controller);
    }
}

#[test]
fn constant_wind_cases_keep_mean_power_and_cut_the_resonant_del() {
    // (scenario, window, detrended window [s]): the crossing (const9) and the settled dwell.
    for (name, label, (a, b)) in [
        ("const9.toml", "crossing", (0.0, 20.0)),
        ("dwell.toml", "settled", (10.0, 60.0)),
    ] {
        let s = load(name);
        let runs = run_all(&s);
        let none = &runs[0];
        let w0 = none.metrics.window(label).expect("window");
        let del0 = detrended_del4(&none.trace, a, b);
        println!("{name} ({label}, {a}-{b} s):");
        for r in &runs {
            let m = &r.metrics;
            let w = m.window(label).expect("window");
            let del = detrended_del4(&r.trace, a, b);
            println!(
                "  {:<4} DEL4 detrended {del:.2} kN·m ({:+.0} %), DEL4 raw {:.2} kN·m ({:+.0} %), std {:.2} kN·m, p2p {:.2} kN·m, mean power {:.2} kW ({:+.3} %), VIC engaged {:.0} % of the run",
                m.controller,
                pct(del, del0),
                w.lss_torque_knm.whole.del.m4,
                pct(
                    w.lss_torque_knm.whole.del.m4,
                    w0.lss_torque_knm.whole.del.m4
                ),
                w.lss_torque_knm.whole.stats.std,
                w.lss_torque_knm.whole.stats.peak_to_peak,
                w.power_kw.mean,
                pct(w.power_kw.mean, w0.power_kw.mean),
                100.0 * m.vic_engaged_fraction
            );
            // Mean power within 0.5 % of no control, over the window and the whole run.
            for (d, what) in [
                (pct(w.power_kw.mean, w0.power_kw.mean), label),
                (
                    pct(
                        m.windows[0].power_kw.mean,
                        none.metrics.windows[0].power_kw.mean,
                    ),
                    "whole run",
                ),
            ] {
                assert!(
                    d.abs() < 0.5,
                    "{name} {} {what}: mean power {d:+.3} %",
                    m.controller
                );
            }
        }
        let cut = |i: usize| pct(detrended_del4(&runs[i].trace, a, b), del0);
        // SDC cuts the resonant DEL by at least 40 % in both cases.
        assert!(
            cut(1) <= -40.0,
            "{name}: SDC detrended DEL4 {:+.1} %",
            cut(1)
        );
        // VIC: at least 40 % too, in the 9 m/s crossing as where the turbine dwells on the
        // resonance.
        assert!(
            cut(2) <= -40.0,
            "{name}: VIC detrended DEL4 {:+.1} %",
            cut(2)
        );
    }
}
