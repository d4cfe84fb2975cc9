//! Rainflow counting, DEL, statistics and spectra against hand-computed cases.

// Hand-computed cases are exact in binary floating point; exact comparison is the test.
#![allow(clippy::float_cmp, clippy::cast_lossless)]

use plant_emulator::metrics::{
    Del, SignalMetrics, Spectrum, Stats, rainflow, sweep_windows, window_metrics,
};

/// Sum the counts per range of `cycles`, sorted by range.
fn histogram(cycles: &[rainflow::Cycle]) -> Vec<(f64, f64)> {
    let mut out: Vec<(f64, f64)> = Vec::new();
    for c in cycles {
        match out.iter_mut().find(|(r, _)| (*r - c.range).abs() < 1e-12) {
            Some(e) => e.1 += c.count,
            None => out.push((c.range, c.count)),
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    out
}

/// ASTM E1049-85 Fig. 6 / Table 4: the sequence -2, 1, -3, 5, -1, 3, -4, 4, -2.
///
/// Hand count (X = latest range, Y = the one before):
/// - [-2, 1, -3]: X = 4 >= Y = 3, Y holds the start: half cycle of 3; start -> 1.
/// - [1, -3, 5]: X = 8 >= Y = 4, Y holds the start: half cycle of 4; start -> -3.
/// - [-3, 5, -1]: X = 6 < 8. [.., -1, 3]: X = 4 < 6.
/// - [.., 3, -4]: X = 7 >= Y = 4 (-1..3): one full cycle of 4; left [-3, 5, -4].
/// - [-3, 5, -4]: X = 9 >= Y = 8, start: half cycle of 8; start -> 5.
/// - [5, -4, 4]: 8 < 9. [.., 4, -2]: 6 < 8. End: half cycles 9, 8, 6.
///
/// Table 4: range 3: 0.5, 4: 1.5, 6: 0.5, 8: 1.0, 9: 0.5.
#[test]
fn astm_e1049_example() {
    let x = [-2.0, 1.0, -3.0, 5.0, -1.0, 3.0, -4.0, 4.0, -2.0];
    let got = histogram(&rainflow::count(&x));
    let want = vec![(3.0, 0.5), (4.0, 1.5), (6.0, 0.5), (8.0, 1.0), (9.0, 0.5)];
    assert_eq!(got, want, "ASTM example counted as {got:?}");
}

#[test]
fn turning_points_collapse_plateaus_and_monotone_runs() {
    let x = [0.0, 1.0, 2.0, 2.0, 3.0, 1.0, 1.0, -1.0, f64::NAN, 0.5];
    let tp = rainflow::turning_points(&x);
    assert_eq!(tp, vec![0.0, 3.0, -1.0, 0.5], "turning points {tp:?}");
}

/// A sine of amplitude A sampled densely over k whole periods: k full cycles of range 2A
/// (the start and end add one half cycle of range A each at most).
#[test]
fn sine_gives_full_cycles_and_del_equals_range() {
    let a = 3.0;
    let k = 20;
    let n = 20_000;
    let x: Vec<f64> = (0..=n)
        .map(|i| a * (2.0 * std::f64::consts::PI * k as f64 * i as f64 / n as f64).sin())
        .collect();
    let cycles = rainflow::count(&x);
    let full: f64 = cycles
        .iter()
        .filter(|c| (c.range - 2.0 * a).abs() < 1e-6)
        .map(|c| c.count)
        .sum();
    assert!(
        (full - (k as f64 - 0.5)).abs() <= 0.5 + 1e-9,
        "cycles of range 2A: {full}"
    );
    // 20 cycles in a 20 s window at 1 Hz equivalent: DEL is the range itself for every m.
    let del = Del::of(&x, k as f64);
    for (m, d) in [(4, del.m4), (8, del.m8), (10, del.m10)] {
        assert!((d - 2.0 * a).abs() < 0.05, "DEL m={m}: {d}");
    }
}

#[test]
fn del_hand_computed() {
    // One full cycle of range 2 and one of range 4 over 2 equivalent cycles, m = 4:
    // ((2^4 + 4^4) / 2)^(1/4) = 136^(1/4).
    let cycles = [
        rainflow::Cycle {
            range: 2.0,
            mean: 0.0,
            count: 1.0,
        },
        rainflow::Cycle {
            range: 4.0,
            mean: 0.0,
            count: 1.0,
        },
    ];
    let d = rainflow::damage_equivalent_load(&cycles, 4.0, 2.0);
    assert!((d - 136f64.powf(0.25)).abs() < 1e-12, "DEL {d}");
    assert_eq!(rainflow::damage_equivalent_load(&[], 4.0, 2.0), 0.0);
}

#[test]
fn stats_hand_computed() {
    let s = Stats::of(&[1.0, 3.0, 5.0, 7.0]);
    assert_eq!(s.n, 4);
    assert!((s.mean - 4.0).abs() < 1e-15, "mean {}", s.mean);
    assert!((s.std - 5f64.sqrt()).abs() < 1e-15, "std {}", s.std);
    assert_eq!((s.min, s.max, s.peak_to_peak), (1.0, 7.0, 6.0));
    assert_eq!(Stats::of(&[]).n, 0);
}

#[test]
fn spectrum_reads_sine_amplitude_and_frequency() {
    let dt = 1e-3;
    let n = 30_000; // 30 s: 1/30 Hz resolution, 2.2 Hz falls on bin 66
    let x: Vec<f64> = (0..n)
        .map(|i| 10.0 + 2.5 * (2.0 * std::f64::consts::PI * 2.2 * i as f64 * dt).sin())
        .collect();
    let s = Spectrum::of(&x, dt);
    let p = s.band_peak(1.9, 2.5).expect("band inside the spectrum");
    assert!((p.freq_hz - 2.2).abs() < 1e-9, "peak at {} Hz", p.freq_hz);
    assert!(
        (p.amplitude - 2.5).abs() < 0.01,
        "amplitude {}",
        p.amplitude
    );
    // The mean is removed: the DC bin is small.
    assert!(s.amplitude[0] < 0.01, "DC {}", s.amplitude[0]);
    let m = SignalMetrics::of(&x, dt, 2.24);
    let mp = m.mode_peak.expect("mode band resolved");
    assert!(
        (mp.freq_hz - 2.2).abs() < 1e-9,
        "mode peak {} Hz",
        mp.freq_hz
    );
    assert!(
        (m.stats.peak_to_peak - 5.0).abs() < 1e-3,
        "p2p {}",
        m.stats.peak_to_peak
    );
}

#[test]
fn sweep_windows_match_the_paper_schedule() {
    let w = sweep_windows(50.0, 0.6, 3.0, 0.2, 40.0, 30.0);
    assert_eq!(w.len(), 14, "windows: {}", w.len());
    assert_eq!(w[0].label, "constant");
    let w22 = w.iter().find(|w| w.label == "2.2 Hz").expect("2.2 Hz step");
    assert_eq!(
        (w22.start_s, w22.steady_start_s, w22.end_s),
        (370.0, 380.0, 410.0)
    );
    assert_eq!(w.last().map(|w| w.end_s), Some(570.0));
}

#[test]
fn window_metrics_pick_the_right_samples() {
    // 0 for t < 10 s, then a 1 Hz square of amplitude 1 (p2p 2) until 20 s.
    let dt = 0.01;
    let x: Vec<f64> = (0..2000)
        .map(|i| {
            let t = i as f64 * dt;
            if t < 10.0 {
                0.0
            } else if (t.fract()) < 0.5 {
                1.0
            } else {
                -1.0
            }
        })
        .collect();
    let w = sweep_windows(10.0, 1.0, 1.0, 1.0, 10.0, 5.0);
    let m = window_metrics(&x, 0.0, dt, &w, 2.24);
    assert_eq!(m.len(), 2);
    assert_eq!(m[0].whole.stats.peak_to_peak, 0.0, "constant window");
    assert_eq!(m[1].whole.stats.peak_to_peak, 2.0, "square window");
    assert_eq!(m[1].steady.stats.n, 500, "steady samples");
}
