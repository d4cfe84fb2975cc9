//! Hub-height wind inputs: constant, the paper's sinusoidal sweep, steps, turbulent (Kaimal)
//! and a CSV time series, behind one [`WindSource`] with `speed_m_s(t_s)`.
//!
//! Every source is built once (validated, series synthesised or read) and then evaluated
//! without allocation. The wind is a single hub-height point speed acting on the whole rotor:
//! no rotor-effective-wind (spatial) filtering is applied, so high-frequency turbulence is
//! somewhat overstated for the rotor torque.

use rand_chacha::{
    ChaCha20Rng,
    rand_core::{Rng, SeedableRng},
};
use rustfft::{FftPlanner, num_complex::Complex};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Errors found while building a [`WindSource`].
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WindError {
    /// A parameter is outside its valid range.
    #[error("wind.{field} {reason}, got {value}")]
    Invalid {
        /// Field name, e.g. `sweep.dwell_s`.
        field: String,
        /// Why the value is rejected.
        reason: &'static str,
        /// The rejected value.
        value: f64,
    },
    /// The CSV file could not be opened.
    #[error("cannot read wind file {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The CSV file has a bad line.
    #[error("{path}:{line}: {reason}")]
    Csv {
        /// The file (or the name given to the reader).
        path: PathBuf,
        /// 1-based line number in the file.
        line: u64,
        /// What is wrong with the line.
        reason: String,
    },
}

/// Largest wind speed accepted anywhere in a wind input, m/s. Assumed: the IEC 61400-1
/// class I reference (10-min extreme) wind speed `V_ref` = 50 m/s; the GRC 750 kW cuts out at
/// 25 m/s, and far above `V_ref` the Cp model leaves its table and the plant's outputs stop
/// being finite.
pub const MAX_WIND_M_S: f64 = 50.0;

/// Whether `v` is a wind speed in `0 ..= MAX_WIND_M_S`.
fn wind_speed_ok(v: f64) -> bool {
    (0.0..=MAX_WIND_M_S).contains(&v)
}

fn invalid(field: &str, reason: &'static str, value: f64) -> WindError {
    WindError::Invalid {
        field: field.to_owned(),
        reason,
        value,
    }
}

fn check(field: &str, value: f64, ok: bool, reason: &'static str) -> Result<f64, WindError> {
    if value.is_finite() && ok {
        Ok(value)
    } else {
        Err(invalid(field, reason, value))
    }
}

/// Sinusoidal sweep: constant mean first, then a sinusoid whose frequency steps up.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepParams {
    /// Mean wind speed, m/s. Paper: 9.
    pub mean_m_s: f64,
    /// Sinusoid amplitude, m/s. Paper: 1.
    pub amplitude_m_s: f64,
    /// Time at constant mean before the sweep starts, s. Paper: 50.
    pub hold_s: f64,
    /// First frequency, Hz. Paper: 0.6.
    pub start_hz: f64,
    /// Last frequency, Hz. Paper: 3.0.
    pub stop_hz: f64,
    /// Frequency increment, Hz. Paper: 0.2.
    pub step_hz: f64,
    /// Time spent at each frequency, s. Paper: 40.
    pub dwell_s: f64,
}

impl SweepParams {
    /// The sweep of the paper's Fig. 14: 9 ± 1 m/s, 50 s constant, 0.6 → 3.0 Hz in 0.2 Hz
    /// steps of 40 s (570 s in all).
    pub fn paper() -> Self {
        Self {
            mean_m_s: 9.0,
            amplitude_m_s: 1.0,
            hold_s: 50.0,
            start_hz: 0.6,
            stop_hz: 3.0,
            step_hz: 0.2,
            dwell_s: 40.0,
        }
    }
}

/// One step of a step sequence: from `time_s` on, the wind is `speed_m_s`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindStep {
    /// Time of the step, s.
    pub time_s: f64,
    /// Wind speed from then on, m/s.
    pub speed_m_s: f64,
}

/// Turbulent hub-height wind with the IEC 61400-1 Kaimal spectrum (longitudinal component).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct KaimalParams {
    /// Mean hub-height wind speed, m/s.
    pub mean_m_s: f64,
    /// Turbulence intensity `σ/V` (e.g. IEC class A normal turbulence at 9 m/s:
    /// `0.16 (0.75·9 + 5.6)/9 = 0.22`, see [`iec_ntm_sigma_m_s`]).
    pub turbulence_intensity: f64,
    /// Hub height, m (sets the integral length scale). GRC: 55 (assumed).
    pub hub_height_m: f64,
    /// Length of the synthesised (periodic) record, s.
    pub duration_s: f64,
    /// Sample rate of the record, Hz; the series is linearly interpolated between samples.
    pub sample_rate_hz: f64,
    /// Random seed: the same seed gives the same series, bit for bit.
    pub seed: u64,
}

impl KaimalParams {
    /// Longitudinal integral length scale `L_u = 8.1 Λ1`, `Λ1 = 0.7 min(z, 60 m)`
    /// (IEC 61400-1 ed. 3, 6.3 and annex B), m.
    pub fn length_scale_m(&self) -> f64 {
        8.1 * 0.7 * self.hub_height_m.min(60.0)
    }

    /// Checks every field and returns the record's sample count (16 ..= 2^24), without
    /// synthesising the series (that is [`PeriodicSeries::kaimal`]).
    pub fn check(&self) -> Result<usize, WindError> {
        check(
            "kaimal.mean_m_s",
            self.mean_m_s,
            self.mean_m_s > 0.0 && wind_speed_ok(self.mean_m_s),
            "must be in (0, 50] m/s",
        )?;
        check(
            "kaimal.turbulence_intensity",
            self.turbulence_intensity,
            (0.0..1.0).contains(&self.turbulence_intensity),
            "must be in [0, 1)",
        )?;
        check(
            "kaimal.hub_height_m",
            self.hub_height_m,
            self.hub_height_m > 0.0,
            "must be > 0",
        )?;
        check(
            "kaimal.sample_rate_hz",
            self.sample_rate_hz,
            self.sample_rate_hz > 0.0,
            "must be > 0",
        )?;
        check(
            "kaimal.duration_s",
            self.duration_s,
            self.duration_s > 0.0,
            "must be > 0",
        )?;
        let n_f = (self.duration_s * self.sample_rate_hz).round();
        if !(16.0..=16_777_216.0).contains(&n_f) {
            return Err(invalid(
                "kaimal.duration_s",
                "times sample_rate_hz must give 16 ..= 2^24 samples",
                self.duration_s,
            ));
        }
        Ok(n_f as usize)
    }

    /// Standard deviation `σ = TI·V`, m/s.
    pub fn sigma_m_s(&self) -> f64 {
        self.turbulence_intensity * self.mean_m_s
    }

    /// One-sided Kaimal PSD `S(f) = 4σ² (L/V) / (1 + 6 f L/V)^(5/3)`, (m/s)²/Hz.
    pub fn psd(&self, f_hz: f64) -> f64 {
        let lv = self.length_scale_m() / self.mean_m_s;
        let s = self.sigma_m_s();
        4.0 * s * s * lv / (1.0 + 6.0 * f_hz * lv).powf(5.0 / 3.0)
    }
}

/// IEC 61400-1 normal turbulence model: `σ1 = I_ref (0.75 V_hub + 5.6)`, m/s
/// (`i_ref` = 0.16 / 0.14 / 0.12 for classes A / B / C).
pub fn iec_ntm_sigma_m_s(i_ref: f64, hub_wind_m_s: f64) -> f64 {
    i_ref * (0.75 * hub_wind_m_s + 5.6)
}

/// A wind input as written in a scenario file (`kind = "constant" | "sweep" | ...`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum WindParams {
    /// Constant wind.
    Constant {
        /// Wind speed, m/s.
        speed_m_s: f64,
    },
    /// Sinusoidal sweep.
    Sweep(SweepParams),
    /// Piecewise constant steps.
    Steps {
        /// Wind before the first step, m/s.
        initial_m_s: f64,
        /// Steps in increasing time.
        steps: Vec<WindStep>,
    },
    /// Turbulent Kaimal wind.
    Kaimal(KaimalParams),
    /// A CSV file `time_s,wind_m_s` (optional header line, `#` comments).
    Csv {
        /// Path, relative to the scenario file's directory unless absolute.
        path: PathBuf,
    },
}

/// Sweep with precomputed segment phases.
#[derive(Debug, Clone, PartialEq)]
pub struct Sweep {
    mean_m_s: f64,
    amplitude_m_s: f64,
    hold_s: f64,
    dwell_s: f64,
    /// `(frequency_hz, phase at segment start in cycles)` per segment.
    segments: Vec<(f64, f64)>,
}

impl Sweep {
    /// Validates the parameters.
    pub fn try_new(p: &SweepParams) -> Result<Self, WindError> {
        check(
            "sweep.mean_m_s",
            p.mean_m_s,
            wind_speed_ok(p.mean_m_s),
            "must be in 0 ..= 50 m/s",
        )?;
        check(
            "sweep.amplitude_m_s",
            p.amplitude_m_s,
            p.amplitude_m_s >= 0.0 && wind_speed_ok(p.mean_m_s + p.amplitude_m_s),
            "must be >= 0 with mean_m_s + amplitude_m_s <= 50 m/s",
        )?;
        check("sweep.hold_s", p.hold_s, p.hold_s >= 0.0, "must be >= 0")?;
        check(
            "sweep.start_hz",
            p.start_hz,
            p.start_hz > 0.0,
            "must be > 0",
        )?;
        check(
            "sweep.stop_hz",
            p.stop_hz,
            p.stop_hz >= p.start_hz,
            "must be >= start_hz",
        )?;
        check("sweep.step_hz", p.step_hz, p.step_hz > 0.0, "must be > 0")?;
        check("sweep.dwell_s", p.dwell_s, p.dwell_s > 0.0, "must be > 0")?;
        let n = ((p.stop_hz - p.start_hz) / p.step_hz + 1e-9).floor() + 1.0;
        if n > 10_000.0 {
            return Err(invalid(
                "sweep.step_hz",
                "gives more than 10000 frequency steps",
                p.step_hz,
            ));
        }
        let mut phase = 0.0;
        let segments = (0..n as usize)
            .map(|k| {
                let f = p.start_hz + k as f64 * p.step_hz;
                let seg = (f, phase);
                phase += f * p.dwell_s;
                seg
            })
            .collect();
        Ok(Self {
            mean_m_s: p.mean_m_s,
            amplitude_m_s: p.amplitude_m_s,
            hold_s: p.hold_s,
            dwell_s: p.dwell_s,
            segments,
        })
    }

    /// End of the sweep, s (after it the wind returns to the mean).
    pub fn end_s(&self) -> f64 {
        self.hold_s + self.dwell_s * self.segments.len() as f64
    }

    /// Excitation frequency at `t_s`, Hz (0 outside the sweep).
    pub fn frequency_hz(&self, t_s: f64) -> f64 {
        self.segment(t_s).map_or(0.0, |(_, f, _)| f)
    }

    fn segment(&self, t_s: f64) -> Option<(f64, f64, f64)> {
        if t_s.is_nan() || t_s < self.hold_s {
            return None;
        }
        // Not negative here (t_s >= hold_s), so the cast truncates as `floor` would (without
        // a libm call per physics tick on x86-64's baseline, which has no rounding instruction).
        let k = ((t_s - self.hold_s) / self.dwell_s) as usize;
        let &(f, phase0) = self.segments.get(k)?;
        Some((self.hold_s + k as f64 * self.dwell_s, f, phase0))
    }

    /// Wind speed at `t_s`, m/s.
    #[inline]
    pub fn speed_m_s(&self, t_s: f64) -> f64 {
        match self.segment(t_s) {
            None => self.mean_m_s,
            Some((t0, f, phase0)) => {
                let cycles = phase0 + f * (t_s - t0);
                let frac = cycles - floor(cycles);
                self.mean_m_s + self.amplitude_m_s * (2.0 * core::f64::consts::PI * frac).sin()
            }
        }
    }
}

/// `x.floor()`, the same value: by an integer round trip for `+0 <= x < 2^52` (exact there),
/// by `floor` otherwise (negative, `-0`, huge, NaN). On x86-64's baseline (no SSE4.1
/// `roundsd`) `floor` is a libm call, and the sweep evaluates it every physics tick.
#[inline(always)]
fn floor(x: f64) -> f64 {
    if x.is_sign_positive() && x < 4_503_599_627_370_496.0 {
        (x as u64) as f64
    } else {
        x.floor()
    }
}

/// A sampled series `(time_s, speed_m_s)` with linear interpolation, held at the ends.
#[derive(Debug, Clone, PartialEq)]
pub struct TimeSeries {
    times_s: Vec<f64>,
    speeds_m_s: Vec<f64>,
}

impl TimeSeries {
    /// Builds a series; times must increase strictly and speeds be finite and >= 0.
    pub fn try_new(times_s: Vec<f64>, speeds_m_s: Vec<f64>) -> Result<Self, WindError> {
        if times_s.len() != speeds_m_s.len() || times_s.is_empty() {
            return Err(invalid(
                "series",
                "needs as many speeds as times, at least one",
                times_s.len() as f64,
            ));
        }
        for (i, (&t, &v)) in times_s.iter().zip(&speeds_m_s).enumerate() {
            check("series.time_s", t, true, "must be finite")?;
            check(
                "series.speed_m_s",
                v,
                wind_speed_ok(v),
                "must be in 0 ..= 50 m/s",
            )?;
            if i > 0 && t <= times_s[i - 1] {
                return Err(invalid("series.time_s", "must increase strictly", t));
            }
        }
        Ok(Self {
            times_s,
            speeds_m_s,
        })
    }

    /// Wind speed at `t_s`, m/s.
    #[inline]
    pub fn speed_m_s(&self, t_s: f64) -> f64 {
        let i = self.times_s.partition_point(|&t| t <= t_s);
        if i == 0 {
            return self.speeds_m_s[0];
        }
        if i >= self.times_s.len() {
            return self.speeds_m_s[self.speeds_m_s.len() - 1];
        }
        let (t0, t1) = (self.times_s[i - 1], self.times_s[i]);
        let (v0, v1) = (self.speeds_m_s[i - 1], self.speeds_m_s[i]);
        v0 + (v1 - v0) * (t_s - t0) / (t1 - t0)
    }

    /// Reads `time_s,wind_m_s` rows from CSV text. An optional first line that is not numeric
    /// is a header; `#` starts a comment line. `name` labels errors (usually the path).
    pub fn from_csv_reader(reader: impl std::io::Read, name: &Path) -> Result<Self, WindError> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .from_reader(reader);
        let err = |line: u64, reason: String| WindError::Csv {
            path: name.to_owned(),
            line,
            reason,
        };
        let mut times = Vec::new();
        let mut speeds = Vec::new();
        let mut last_line = 0;
        for (index, rec) in rdr.records().enumerate() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(last_line + 1, |p| p.line());
                err(line, e.to_string())
            })?;
            let line = rec.position().map_or(last_line + 1, |p| p.line());
            last_line = line;
            if rec.len() == 1 && rec[0].is_empty() {
                continue;
            }
            if rec.len() != 2 {
                return Err(err(
                    line,
                    format!("expected 2 fields (time_s,wind_m_s), found {}", rec.len()),
                ));
            }
            let t = rec[0].parse::<f64>();
            if index == 0 && t.is_err() {
                continue; // header line
            }
            let t = t.map_err(|_| err(line, format!("time_s is not a number: {:?}", &rec[0])))?;
            let v = rec[1]
                .parse::<f64>()
                .map_err(|_| err(line, format!("wind_m_s is not a number: {:?}", &rec[1])))?;
            if !t.is_finite() {
                return Err(err(line, format!("time_s must be finite, got {t}")));
            }
            if !wind_speed_ok(v) {
                return Err(err(
                    line,
                    format!("wind_m_s must be in 0 ..= {MAX_WIND_M_S} m/s, got {v}"),
                ));
            }
            if let Some(&prev) = times.last()
                && t <= prev
            {
                return Err(err(
                    line,
                    format!("time_s must increase strictly, got {t} after {prev}"),
                ));
            }
            times.push(t);
            speeds.push(v);
        }
        if times.len() < 2 {
            return Err(err(
                last_line,
                format!("needs at least 2 data rows, found {}", times.len()),
            ));
        }
        Self::try_new(times, speeds)
    }

    /// Reads a CSV file (see [`TimeSeries::from_csv_reader`]).
    pub fn from_csv_path(path: &Path) -> Result<Self, WindError> {
        let file = std::fs::File::open(path).map_err(|source| WindError::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_csv_reader(std::io::BufReader::new(file), path)
    }
}

/// A uniformly sampled periodic series (the synthesised turbulence).
#[derive(Debug, Clone, PartialEq)]
pub struct PeriodicSeries {
    sample_rate_hz: f64,
    samples_m_s: Vec<f64>,
}

impl PeriodicSeries {
    /// Samples, m/s (the series repeats after `len / sample_rate_hz` seconds).
    pub fn samples_m_s(&self) -> &[f64] {
        &self.samples_m_s
    }

    /// Sample rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// Wind speed at `t_s` (linear interpolation, periodic), m/s, never negative.
    #[inline]
    pub fn speed_m_s(&self, t_s: f64) -> f64 {
        let n = self.samples_m_s.len();
        let x = t_s * self.sample_rate_hz;
        // Inside the first period `rem_euclid` is the identity: skip its `fmod` (a libm call
        // per physics tick). The cast truncates a value that is not negative, as `floor`.
        let x = if (0.0..n as f64).contains(&x) {
            x
        } else {
            x.rem_euclid(n as f64)
        };
        let i = (x as usize).min(n - 1);
        let frac = x - i as f64;
        let j = if i + 1 == n { 0 } else { i + 1 };
        let v = self.samples_m_s[i] + (self.samples_m_s[j] - self.samples_m_s[i]) * frac;
        v.max(0.0)
    }

    /// Synthesises a Kaimal series by inverse FFT of the target amplitude spectrum with
    /// uniformly random phases (the random-phase method TurbSim uses): bin `k` of the
    /// `N`-point record has amplitude `sqrt(2 S(f_k) Δf)`, `Δf = 1/T`, so the record's variance
    /// is `Σ S(f_k) Δf` (the Kaimal variance minus what lies below `1/T` and above Nyquist).
    /// Phases come from ChaCha20 seeded with `seed`, so the series is reproducible everywhere.
    pub fn kaimal(p: &KaimalParams) -> Result<Self, WindError> {
        let n = p.check()?;
        let record_s = n as f64 / p.sample_rate_hz;
        let df = 1.0 / record_s;
        let mut rng = ChaCha20Rng::seed_from_u64(p.seed);
        let mut spectrum = vec![Complex::new(0.0, 0.0); n];
        for k in 1..n.div_ceil(2) {
            let amp = (2.0 * p.psd(k as f64 * df) * df).sqrt();
            let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
            let phi = 2.0 * core::f64::consts::PI * u;
            let c = Complex::from_polar(0.5 * amp, phi);
            spectrum[k] = c;
            spectrum[n - k] = c.conj();
        }
        FftPlanner::new().plan_fft_inverse(n).process(&mut spectrum);
        let samples_m_s = spectrum.iter().map(|c| p.mean_m_s + c.re).collect();
        Ok(Self {
            sample_rate_hz: p.sample_rate_hz,
            samples_m_s,
        })
    }
}

/// Piecewise constant steps.
#[derive(Debug, Clone, PartialEq)]
pub struct Steps {
    initial_m_s: f64,
    steps: Vec<WindStep>,
}

impl Steps {
    /// Validates the step list (times strictly increasing, speeds finite and >= 0).
    pub fn try_new(initial_m_s: f64, steps: Vec<WindStep>) -> Result<Self, WindError> {
        check(
            "steps.initial_m_s",
            initial_m_s,
            wind_speed_ok(initial_m_s),
            "must be in 0 ..= 50 m/s",
        )?;
        for (i, s) in steps.iter().enumerate() {
            check(
                &format!("steps[{i}].time_s"),
                s.time_s,
                true,
                "must be finite",
            )?;
            check(
                &format!("steps[{i}].speed_m_s"),
                s.speed_m_s,
                wind_speed_ok(s.speed_m_s),
                "must be in 0 ..= 50 m/s",
            )?;
            if i > 0 && s.time_s <= steps[i - 1].time_s {
                return Err(invalid(
                    &format!("steps[{i}].time_s"),
                    "must be greater than the previous step's",
                    s.time_s,
                ));
            }
        }
        Ok(Self { initial_m_s, steps })
    }

    /// Wind speed at `t_s`, m/s.
    #[inline]
    pub fn speed_m_s(&self, t_s: f64) -> f64 {
        let i = self.steps.partition_point(|s| s.time_s <= t_s);
        if i == 0 {
            self.initial_m_s
        } else {
            self.steps[i - 1].speed_m_s
        }
    }
}

/// A wind input, built once and evaluated per tick with [`WindSource::speed_m_s`].
#[derive(Debug, Clone, PartialEq)]
pub enum WindSource {
    /// Constant wind, m/s.
    Constant(f64),
    /// Sinusoidal sweep.
    Sweep(Sweep),
    /// Piecewise constant steps.
    Steps(Steps),
    /// Turbulent series (periodic).
    Turbulent(PeriodicSeries),
    /// Tabulated series (CSV), linearly interpolated, held at its ends.
    Table(TimeSeries),
}

impl WindSource {
    /// Builds a source; relative CSV paths are taken from `base_dir`.
    ///
    /// ```
    /// use plant_model::wind::{SweepParams, WindParams, WindSource};
    /// let w = WindSource::try_from_params(&WindParams::Sweep(SweepParams::paper()), ".".as_ref())?;
    /// assert_eq!(w.speed_m_s(10.0), 9.0);
    /// # Ok::<(), plant_model::wind::WindError>(())
    /// ```
    pub fn try_from_params(p: &WindParams, base_dir: &Path) -> Result<Self, WindError> {
        Ok(match p {
            WindParams::Constant { speed_m_s } => Self::Constant(check(
                "constant.speed_m_s",
                *speed_m_s,
                wind_speed_ok(*speed_m_s),
                "must be in 0 ..= 50 m/s",
            )?),
            WindParams::Sweep(s) => Self::Sweep(Sweep::try_new(s)?),
            WindParams::Steps { initial_m_s, steps } => {
                Self::Steps(Steps::try_new(*initial_m_s, steps.clone())?)
            }
            WindParams::Kaimal(k) => Self::Turbulent(PeriodicSeries::kaimal(k)?),
            WindParams::Csv { path } => {
                Self::Table(TimeSeries::from_csv_path(&base_dir.join(path))?)
            }
        })
    }

    /// Checks `p` as [`Self::try_from_params`] does, with the same errors, but without
    /// synthesising a turbulent record (an FFT of up to 2^24 points); the other sources are
    /// cheap and are built and dropped.
    pub fn check_params(p: &WindParams, base_dir: &Path) -> Result<(), WindError> {
        match p {
            WindParams::Kaimal(k) => k.check().map(drop),
            other => Self::try_from_params(other, base_dir).map(drop),
        }
    }

    /// Wind speed at time `t_s`, m/s. The constant case is inlined into the caller (the
    /// plant loop asks once per physics tick); the others are one call.
    #[inline(always)]
    pub fn speed_m_s(&self, t_s: f64) -> f64 {
        match self {
            Self::Constant(v) => *v,
            varying => varying.varying_speed_m_s(t_s),
        }
    }

    /// [`Self::speed_m_s`] of the sources that vary in time.
    #[inline(never)]
    fn varying_speed_m_s(&self, t_s: f64) -> f64 {
        match self {
            Self::Constant(v) => *v,
            Self::Sweep(s) => s.speed_m_s(t_s),
            Self::Steps(s) => s.speed_m_s(t_s),
            Self::Turbulent(s) => s.speed_m_s(t_s),
            Self::Table(s) => s.speed_m_s(t_s),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::floor;

    #[test]
    fn the_fast_floor_is_floor_bit_for_bit() {
        let two52 = 4_503_599_627_370_496.0_f64;
        let cases = [
            0.0,
            -0.0,
            0.25,
            1.0,
            1.0 - f64::EPSILON / 2.0,
            123_456.789,
            two52 - 0.5,
            two52,
            two52 * 3.0,
            -0.25,
            -3.5,
            f64::MIN_POSITIVE,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for x in cases {
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "{x:e}");
        }
    }
}
