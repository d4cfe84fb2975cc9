//! Wind sources: the paper's sweep, steps, Kaimal turbulence, CSV series.

use plant_emulator::wind::{
    KaimalParams, PeriodicSeries, SweepParams, TimeSeries, WindError, WindParams, WindSource,
    WindStep, iec_ntm_sigma_m_s,
};
use rustfft::{FftPlanner, num_complex::Complex};
use std::path::Path;

fn sweep() -> WindSource {
    WindSource::try_from_params(&WindParams::Sweep(SweepParams::paper()), Path::new("."))
        .expect("paper sweep builds")
}

#[test]
fn paper_sweep_timing_and_frequencies() {
    let w = sweep();
    let WindSource::Sweep(s) = &w else {
        panic!("not a sweep: {w:?}")
    };
    assert!((s.end_s() - 570.0).abs() < 1e-9, "end {}", s.end_s());
    for t in [0.0, 25.0, 49.999] {
        assert!((w.speed_m_s(t) - 9.0).abs() < 1e-12, "constant at {t} s");
    }
    // 370-410 s is the 2.2 Hz step (the paper's resonant window).
    for (t, f) in [
        (50.0, 0.6),
        (89.9, 0.6),
        (90.0, 0.8),
        (385.0, 2.2),
        (569.9, 3.0),
    ] {
        assert!(
            (s.frequency_hz(t) - f).abs() < 1e-9,
            "frequency at {t} s: {}",
            s.frequency_hz(t)
        );
    }
    assert!(s.frequency_hz(575.0) == 0.0 && (w.speed_m_s(600.0) - 9.0).abs() < 1e-12);
    // Count upward mean crossings per step: f * 40 cycles.
    let dt = 1e-3;
    for k in 0..13_u32 {
        let t0 = 50.0 + 40.0 * f64::from(k);
        let f = 0.6 + 0.2 * f64::from(k);
        let n = (40.0 / dt) as usize;
        let mut crossings: i64 = 0;
        let mut prev = w.speed_m_s(t0 + 0.5 * dt) - 9.0;
        let (mut vmin, mut vmax) = (f64::MAX, f64::MIN);
        for i in 1..n {
            let v = w.speed_m_s(t0 + (i as f64 + 0.5) * dt);
            vmin = vmin.min(v);
            vmax = vmax.max(v);
            if prev < 0.0 && v - 9.0 >= 0.0 {
                crossings += 1;
            }
            prev = v - 9.0;
        }
        let expected = (f * 40.0).round() as i64;
        assert!(
            (crossings - expected).abs() <= 1,
            "{f} Hz: {crossings} crossings, expected {expected}"
        );
        assert!(
            (vmax - 10.0).abs() < 1e-3 && (vmin - 8.0).abs() < 1e-3,
            "{f} Hz: range {vmin}..{vmax}"
        );
    }
}

#[test]
fn paper_sweep_is_phase_continuous() {
    let w = sweep();
    let eps = 1e-7;
    for k in 0..=13_u32 {
        let tb = 50.0 + 40.0 * f64::from(k);
        let jump = (w.speed_m_s(tb + eps) - w.speed_m_s(tb - eps)).abs();
        assert!(jump < 1e-5, "jump {jump} m/s at {tb} s");
    }
}

/// A wind step to `speed_m_s` at `time_s`.
fn step(time_s: f64, speed_m_s: f64) -> WindStep {
    WindStep { time_s, speed_m_s }
}

#[test]
fn steps_and_constant() {
    let p = WindParams::Steps {
        initial_m_s: 6.0,
        steps: vec![step(10.0, 8.0), step(20.0, 11.0)],
    };
    let w = WindSource::try_from_params(&p, Path::new(".")).expect("steps build");
    for (t, v) in [
        (0.0, 6.0),
        (9.99, 6.0),
        (10.0, 8.0),
        (19.9, 8.0),
        (25.0, 11.0),
    ] {
        assert!(
            (w.speed_m_s(t) - v).abs() < 1e-12,
            "at {t} s: {}",
            w.speed_m_s(t)
        );
    }
    let bad = WindParams::Steps {
        initial_m_s: 6.0,
        steps: vec![step(10.0, 8.0), step(5.0, 9.0)],
    };
    let e = WindSource::try_from_params(&bad, Path::new(".")).expect_err("unsorted steps");
    assert!(e.to_string().contains("steps[1].time_s"), "{e}");
    let c = WindSource::try_from_params(&WindParams::Constant { speed_m_s: 7.5 }, Path::new("."))
        .expect("constant");
    assert!((c.speed_m_s(123.0) - 7.5).abs() < 1e-12);
    assert!(
        WindSource::try_from_params(&WindParams::Constant { speed_m_s: -1.0 }, Path::new("."))
            .is_err()
    );
}

fn kaimal_params(seed: u64) -> KaimalParams {
    KaimalParams {
        mean_m_s: 9.0,
        turbulence_intensity: iec_ntm_sigma_m_s(0.14, 9.0) / 9.0,
        hub_height_m: 55.0,
        duration_s: 3600.0,
        sample_rate_hz: 20.0,
        seed,
    }
}

/// Welch PSD (Hann window, 50 % overlap), one-sided, (m/s)²/Hz.
fn welch(x: &[f64], fs: f64, seg: usize) -> Vec<f64> {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let win: Vec<f64> = (0..seg)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / seg as f64).cos())
        .collect();
    let u: f64 = win.iter().map(|w| w * w).sum();
    let fft = FftPlanner::new().plan_fft_forward(seg);
    let mut psd = vec![0.0; seg / 2 + 1];
    let mut count = 0_usize;
    let mut start = 0;
    while start + seg <= x.len() {
        let mut buf: Vec<Complex<f64>> = (0..seg)
            .map(|i| Complex::new((x[start + i] - mean) * win[i], 0.0))
            .collect();
        fft.process(&mut buf);
        for (k, p) in psd.iter_mut().enumerate() {
            let scale = if k == 0 || k == seg / 2 { 1.0 } else { 2.0 };
            *p += scale * buf[k].norm_sqr() / (fs * u);
        }
        count += 1;
        start += seg / 2;
    }
    psd.iter().map(|p| p / count as f64).collect()
}

#[test]
fn kaimal_series_has_the_target_spectrum_and_standard_deviation() {
    let p = kaimal_params(7);
    let s = PeriodicSeries::kaimal(&p).expect("kaimal builds");
    let x = s.samples_m_s();
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let std = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt();
    println!(
        "Kaimal: mean {mean:.4} m/s, std {std:.4} m/s, target sigma {:.4} m/s (TI {:.4}), L {:.1} m",
        p.sigma_m_s(),
        p.turbulence_intensity,
        p.length_scale_m()
    );
    assert!((mean - 9.0).abs() < 1e-9, "mean {mean}");
    // The record lacks the variance below 1/T and above Nyquist: a few percent.
    assert!(
        (std / p.sigma_m_s() - 1.0).abs() < 0.05,
        "std {std} vs sigma {}",
        p.sigma_m_s()
    );
    let seg = 4096;
    let fs = s.sample_rate_hz();
    let psd = welch(x, fs, seg);
    // Compare in octave bands from 0.01 Hz to 5 Hz.
    let mut f_lo = 0.01;
    while f_lo < 5.0 {
        let f_hi = 2.0 * f_lo;
        let (mut got, mut want) = (0.0, 0.0);
        for (k, pk) in psd.iter().enumerate() {
            let f = k as f64 * fs / seg as f64;
            if f >= f_lo && f < f_hi {
                got += pk;
                want += p.psd(f);
            }
        }
        let ratio = got / want;
        println!("band {f_lo:.3}-{f_hi:.3} Hz: PSD ratio {ratio:.3}");
        assert!(
            (0.7..1.3).contains(&ratio),
            "band {f_lo}-{f_hi} Hz: PSD ratio {ratio}"
        );
        f_lo = f_hi;
    }
}

#[test]
fn kaimal_series_is_reproducible_with_its_seed() {
    let mut p = kaimal_params(42);
    p.duration_s = 600.0;
    let a = PeriodicSeries::kaimal(&p).expect("a");
    let b = PeriodicSeries::kaimal(&p).expect("b");
    assert!(
        a.samples_m_s()
            .iter()
            .zip(b.samples_m_s())
            .all(|(x, y)| x.to_bits() == y.to_bits()),
        "same seed, different series"
    );
    p.seed = 43;
    let c = PeriodicSeries::kaimal(&p).expect("c");
    let diff = a
        .samples_m_s()
        .iter()
        .zip(c.samples_m_s())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(diff > 0.1, "another seed differs by only {diff} m/s");
    // Interpolation and periodic wrap.
    let fs = a.sample_rate_hz();
    let s = a.samples_m_s();
    let mid = a.speed_m_s(10.5 / fs);
    assert!(
        (mid - 0.5 * (s[10] + s[11])).abs() < 1e-12,
        "interpolated {mid}"
    );
    assert!(
        (a.speed_m_s(600.0 + 3.0 / fs) - s[3]).abs() < 1e-9,
        "periodic wrap"
    );
}

#[test]
fn kaimal_rejects_bad_parameters() {
    let mut p = kaimal_params(1);
    p.turbulence_intensity = 1.5;
    let e = PeriodicSeries::kaimal(&p).expect_err("TI 1.5");
    assert!(e.to_string().contains("kaimal.turbulence_intensity"), "{e}");
    let mut p = kaimal_params(1);
    p.duration_s = 0.1;
    assert!(PeriodicSeries::kaimal(&p).is_err(), "too short");
}

/// `WindSource::check_params` (what scenario validation uses) gives the verdict and the error
/// text that building gives, without synthesising the record.
#[test]
fn checking_wind_params_agrees_with_building_them() {
    let base = Path::new(".");
    let mut cases = vec![
        WindParams::Kaimal(kaimal_params(7)),
        WindParams::Sweep(SweepParams::paper()),
        WindParams::Constant { speed_m_s: 60.0 },
    ];
    for edit in [
        (|p: &mut KaimalParams| p.mean_m_s = 0.0) as fn(&mut KaimalParams),
        |p: &mut KaimalParams| p.turbulence_intensity = 1.0,
        |p: &mut KaimalParams| p.hub_height_m = -1.0,
        |p: &mut KaimalParams| p.sample_rate_hz = f64::NAN,
        |p: &mut KaimalParams| p.duration_s = 0.1,
        |p: &mut KaimalParams| p.duration_s = 1e9,
    ] {
        let mut p = kaimal_params(7);
        edit(&mut p);
        cases.push(WindParams::Kaimal(p));
    }
    let mut rejected = 0;
    for p in &cases {
        let checked = WindSource::check_params(p, base).map_err(|e| e.to_string());
        let built = WindSource::try_from_params(p, base)
            .map(drop)
            .map_err(|e| e.to_string());
        assert_eq!(checked, built, "{p:?}");
        rejected += usize::from(checked.is_err());
    }
    assert_eq!(
        rejected, 7,
        "the constant 60 m/s and the six edited records are rejected"
    );
}

fn csv_err(text: &str) -> (u64, String) {
    match TimeSeries::from_csv_reader(text.as_bytes(), Path::new("mem.csv")) {
        Err(WindError::Csv { line, reason, .. }) => (line, reason),
        other => panic!("expected a CSV error, got {other:?}"),
    }
}

#[test]
fn csv_series_interpolates_and_bad_lines_name_their_number() {
    let ok = "time_s,wind_m_s\n# a comment\n0,8\n10,10\n20,9\n";
    let s = TimeSeries::from_csv_reader(ok.as_bytes(), Path::new("mem.csv")).expect("parses");
    for (t, v) in [
        (-1.0, 8.0),
        (0.0, 8.0),
        (5.0, 9.0),
        (15.0, 9.5),
        (30.0, 9.0),
    ] {
        assert!(
            (s.speed_m_s(t) - v).abs() < 1e-12,
            "at {t}: {}",
            s.speed_m_s(t)
        );
    }
    let (line, reason) = csv_err("time_s,wind_m_s\n0,8\n1,abc\n");
    assert_eq!(line, 3, "{reason}");
    assert!(reason.contains("wind_m_s"), "{reason}");
    let (line, reason) = csv_err("0,8\n1,9\n1,9.5\n");
    assert_eq!(line, 3, "{reason}");
    assert!(reason.contains("increase"), "{reason}");
    let (line, reason) = csv_err("0,8\n1,9,3\n");
    assert_eq!(line, 2, "{reason}");
    let (line, reason) = csv_err("0,8\n1,-2\n");
    assert_eq!(line, 2, "{reason}");
    let (_, reason) = csv_err("time_s,wind_m_s\n0,8\n");
    assert!(reason.contains("at least 2"), "{reason}");
    let e = TimeSeries::from_csv_path(Path::new("/nonexistent/wind.csv")).expect_err("missing");
    assert!(matches!(e, WindError::Io { .. }), "{e:?}");
}

#[test]
fn shipped_sample_csv_and_toml_wind_specs_load() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("data");
    let spec: WindParams =
        toml::from_str("kind = \"csv\"\npath = \"wind_gust.csv\"\n").expect("toml");
    let w = WindSource::try_from_params(&spec, &dir).expect("sample CSV loads");
    assert!(
        (w.speed_m_s(0.0) - 9.0).abs() < 1e-12,
        "start {}",
        w.speed_m_s(0.0)
    );
    let peak = (0..600_u32)
        .map(|i| w.speed_m_s(f64::from(i) * 0.1))
        .fold(f64::MIN, f64::max);
    assert!((peak - 12.0).abs() < 1e-9, "gust peak {peak}");
    let spec: WindParams = toml::from_str(
        "kind = \"sweep\"\nmean_m_s = 9.0\namplitude_m_s = 1.0\nhold_s = 50.0\n\
         start_hz = 0.6\nstop_hz = 3.0\nstep_hz = 0.2\ndwell_s = 40.0\n",
    )
    .expect("sweep toml");
    assert_eq!(spec, WindParams::Sweep(SweepParams::paper()));
    let bad: Result<WindParams, _> = toml::from_str("kind = \"sweep\"\nmean_m_s = 9.0\n");
    assert!(bad.is_err(), "incomplete sweep rejected");
}
