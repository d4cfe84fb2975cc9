//! Shared test code: `f64` reference blocks and the linear two-mass closed-loop model.
#![allow(dead_code, clippy::cast_precision_loss, clippy::float_cmp)]

pub mod two_mass;

/// `f64` direct-form-I biquad (reference for the integer one).
#[derive(Debug, Clone, Copy, Default)]
pub struct BiquadF64 {
    pub ba: [f64; 5],
    x: [f64; 2],
    y: [f64; 2],
}

impl BiquadF64 {
    pub fn new(ba: [f64; 5]) -> Self {
        Self {
            ba,
            ..Self::default()
        }
    }

    pub fn at_rest(ba: [f64; 5], x0: f64) -> Self {
        Self {
            ba,
            x: [x0, x0],
            y: [0.0, 0.0],
        }
    }

    pub fn step(&mut self, x: f64) -> f64 {
        let [b0, b1, b2, a1, a2] = self.ba;
        let y = b0 * x + b1 * self.x[0] + b2 * self.x[1] - a1 * self.y[0] - a2 * self.y[1];
        self.x = [x, self.x[0]];
        self.y = [y, self.y[0]];
        y
    }
}

/// Magnitude and phase of a biquad at `f_hz`.
pub fn biquad_response(ba: [f64; 5], f_hz: f64, fs: f64) -> (f64, f64) {
    let w = 2.0 * std::f64::consts::PI * f_hz / fs;
    let (c1, s1) = (w.cos(), -w.sin());
    let (c2, s2) = ((2.0 * w).cos(), -(2.0 * w).sin());
    let nr = ba[0] + ba[1] * c1 + ba[2] * c2;
    let ni = ba[1] * s1 + ba[2] * s2;
    let dr = 1.0 + ba[3] * c1 + ba[4] * c2;
    let di = ba[3] * s1 + ba[4] * s2;
    let mag = ((nr * nr + ni * ni) / (dr * dr + di * di)).sqrt();
    (mag, ni.atan2(nr) - di.atan2(dr))
}

/// Centre frequency (where the phase crosses zero / gain peaks) of a band-pass, by golden
/// section on the magnitude between `lo` and `hi`.
pub fn peak_frequency(ba: [f64; 5], fs: f64, mut lo: f64, mut hi: f64) -> (f64, f64) {
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..200 {
        let a = hi - g * (hi - lo);
        let b = lo + g * (hi - lo);
        if biquad_response(ba, a, fs).0 > biquad_response(ba, b, fs).0 {
            hi = b;
        } else {
            lo = a;
        }
    }
    let f = 0.5 * (lo + hi);
    (f, biquad_response(ba, f, fs).0)
}

/// Analog band-pass (5) magnitude at `f_hz`.
pub fn analog_bandpass(f0: f64, zeta: f64, f_hz: f64) -> f64 {
    let r = f_hz / f0;
    2.0 * zeta * r / ((1.0 - r * r).powi(2) + (2.0 * zeta * r).powi(2)).sqrt()
}

/// Small deterministic PRNG (xorshift64*), for reproducible test signals.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }

    pub fn next_u64(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x >> 12;
        x ^= x << 25;
        x ^= x >> 27;
        self.0 = x;
        x.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// Uniform in [-1, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}
