//! Linear two-mass drivetrain + converter lag + controller, in `f64`, for closed-loop modal
//! analysis (sign convention, tuning). States (deviations from the operating point):
//! `[θ_tw, ω_r, ω_g, τ_d, τ_e, controller…]`:
//! * `θ̇_tw = ω_r − ω_g/N` (LSS twist), `J_r ω̇_r = −kθ − c(ω_r − ω_g/N) − d_a ω_r + τ_dist`,
//!   `J_g ω̇_g = (kθ + c(ω_r − ω_g/N))/N − τ_e` (τ_e braking, generator side);
//! * `τ_d`: first-order stand-in for the loop's transport delay (measurement → reference,
//!   1.5 control periods incl. ZOH), `τ_e`: the converter's first-order torque lag;
//! * torque command `2·k_gen·ω_g0·ω_g + τ_comp` (the k·ω² law linearised);
//! * SDC: band-pass (5) states, `τ_comp = G·BPF(ω_g)`;
//!   VIC: filtered differentiator `α = ω_a·(ω_m − z)`, `ż = α`, `τ_comp = σ·J·α`, with
//!   `ω_m = ω_g/N` (generator source) or `ω_r` (rotor source).
//!
//! Aerodynamic damping at the Cp optimum: `∂τ_aero/∂ω_r = −k_opt·ω_r0` (derived from
//! τ = ½ρπR³V²C_q(λ) with C_p'(λ_opt) = 0).
#![allow(dead_code)]

use controller::grc;
use nalgebra::{Complex, DMatrix, DVector};
use std::f64::consts::PI;

/// Drivetrain and loop parameters.
#[derive(Debug, Clone, Copy)]
pub struct Plant {
    pub j_rot: f64,
    pub j_gen: f64,
    pub n: f64,
    pub k: f64,
    pub c: f64,
    pub d_aero: f64,
    pub torque_slope: f64,
    pub lag_s: f64,
    pub delay_s: f64,
}

impl Plant {
    /// The GRC at 9 m/s (ω_r0 = λ_opt·9/R) at a control rate `fs`.
    pub fn grc(fs: f64) -> Self {
        let n = grc::GEAR_RATIO;
        let j_rot = grc::ROTOR_INERTIA_KG_M2;
        let j_gen = grc::GENERATOR_INERTIA_KG_M2;
        let jg_lss = n * n * j_gen;
        let w1 = 2.0 * PI * grc::FIRST_EIGENFREQUENCY_HZ;
        let j_par = j_rot * jg_lss / (j_rot + jg_lss);
        let w_r0 = grc::LAMBDA_OPT * 9.0 / grc::ROTOR_RADIUS_M;
        Self {
            j_rot,
            j_gen,
            n,
            k: w1 * w1 * j_par,
            c: 2.0 * 0.01 * w1 * j_par,
            d_aero: grc::K_OPT_LSS * w_r0,
            torque_slope: 2.0 * grc::K_OPT_GEN * w_r0 * n,
            lag_s: grc::CONVERTER_LAG_S,
            delay_s: 1.5 / fs,
        }
    }
}

/// Source of the VIC's acceleration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    Generator,
    Rotor,
}

/// The compensating controller in the loop.
#[derive(Debug, Clone, Copy)]
pub enum Comp {
    None,
    Sdc {
        gain: f64,
        f0: f64,
        zeta: f64,
    },
    /// `tau_comp = sign * j * alpha_rot`.
    Vic {
        j: f64,
        sign: f64,
        source: Source,
        corner_hz: f64,
    },
}

/// State-space model `ẋ = A x + B τ_dist`, `τ_lss = C x`.
pub struct Loop {
    pub a: DMatrix<f64>,
    pub b: DVector<f64>,
    pub c: DVector<f64>,
}

pub fn build(p: &Plant, comp: Comp) -> Loop {
    let extra = match comp {
        Comp::None => 0,
        Comp::Sdc { .. } => 2,
        Comp::Vic { .. } => 1,
    };
    let n_states = 5 + extra;
    let mut a = DMatrix::<f64>::zeros(n_states, n_states);
    let (th, wr, wg, td, te) = (0, 1, 2, 3, 4);
    // Twist.
    a[(th, wr)] = 1.0;
    a[(th, wg)] = -1.0 / p.n;
    // Rotor.
    a[(wr, th)] = -p.k / p.j_rot;
    a[(wr, wr)] = (-p.c - p.d_aero) / p.j_rot;
    a[(wr, wg)] = p.c / p.n / p.j_rot;
    // Generator.
    a[(wg, th)] = p.k / p.n / p.j_gen;
    a[(wg, wr)] = p.c / p.n / p.j_gen;
    a[(wg, wg)] = -p.c / (p.n * p.n) / p.j_gen;
    a[(wg, te)] = -1.0 / p.j_gen;
    // Lags: torque command -> delay stand-in -> converter.
    a[(td, td)] = -1.0 / p.delay_s;
    a[(te, td)] = 1.0 / p.lag_s;
    a[(te, te)] = -1.0 / p.lag_s;
    // Torque command row (into td): slope·ω_g + τ_comp.
    let mut cmd = DVector::<f64>::zeros(n_states);
    cmd[wg] = p.torque_slope;
    match comp {
        Comp::None => {}
        Comp::Sdc { gain, f0, zeta } => {
            let (x1, x2) = (5, 6);
            let w0 = 2.0 * PI * f0;
            a[(x1, x2)] = 1.0;
            a[(x2, x1)] = -w0 * w0;
            a[(x2, x2)] = -2.0 * zeta * w0;
            a[(x2, wg)] = 1.0;
            cmd[x2] += gain * 2.0 * zeta * w0;
        }
        Comp::Vic {
            j,
            sign,
            source,
            corner_hz,
        } => {
            let z = 5;
            let wa = 2.0 * PI * corner_hz;
            // α = wa·(ω_m − z); ż = α.
            let mut alpha = DVector::<f64>::zeros(n_states);
            match source {
                Source::Generator => alpha[wg] = wa / p.n,
                Source::Rotor => alpha[wr] = wa,
            }
            alpha[z] = -wa;
            for i in 0..n_states {
                a[(z, i)] = alpha[i];
                cmd[i] += sign * j * alpha[i];
            }
        }
    }
    for i in 0..n_states {
        a[(td, i)] += cmd[i] / p.delay_s;
    }
    let mut b = DVector::<f64>::zeros(n_states);
    b[wr] = 1.0 / p.j_rot;
    let mut c = DVector::<f64>::zeros(n_states);
    c[th] = p.k;
    c[wr] = p.c;
    c[wg] = -p.c / p.n;
    Loop { a, b, c }
}

/// A mode: frequency (Hz, damped) and damping ratio.
#[derive(Debug, Clone, Copy)]
pub struct Mode {
    pub freq_hz: f64,
    pub natural_hz: f64,
    pub zeta: f64,
    pub re: f64,
}

/// Complex eigenvalues with positive imaginary part between `lo_hz` and `hi_hz`.
pub fn modes(l: &Loop, lo_hz: f64, hi_hz: f64) -> Vec<Mode> {
    let ev = l.a.complex_eigenvalues();
    let mut out: Vec<Mode> = ev
        .iter()
        .filter(|e| e.im > 2.0 * PI * lo_hz && e.im < 2.0 * PI * hi_hz)
        .map(|e| {
            let wn = e.norm();
            Mode {
                freq_hz: e.im / (2.0 * PI),
                natural_hz: wn / (2.0 * PI),
                zeta: -e.re / wn,
                re: e.re,
            }
        })
        .collect();
    out.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    out
}

/// Largest real part of all eigenvalues (stability: < 0), ignoring none.
pub fn max_real(l: &Loop) -> f64 {
    l.a.complex_eigenvalues()
        .iter()
        .map(|e| e.re)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// |τ_lss / τ_dist| at `f_hz` (LSS torque per rotor disturbance torque).
pub fn gain_at(l: &Loop, f_hz: f64) -> f64 {
    let n = l.a.nrows();
    let jw = Complex::new(0.0, 2.0 * PI * f_hz);
    let m = DMatrix::<Complex<f64>>::from_fn(n, n, |i, j| {
        let d = if i == j { jw } else { Complex::new(0.0, 0.0) };
        d - Complex::new(l.a[(i, j)], 0.0)
    });
    let b = DVector::<Complex<f64>>::from_fn(n, |i, _| Complex::new(l.b[i], 0.0));
    let x = m
        .lu()
        .solve(&b)
        .expect("jωI − A is regular on the imaginary axis for a stable loop");
    let y: Complex<f64> = (0..n).map(|i| x[i] * l.c[i]).sum();
    y.norm()
}

/// Peak of |τ_lss/τ_dist| over [lo, hi] Hz (grid of `steps`), as (f, gain).
pub fn peak(l: &Loop, lo: f64, hi: f64, steps: usize) -> (f64, f64) {
    (0..=steps)
        .map(|i| lo + (hi - lo) * i as f64 / steps as f64)
        .map(|f| (f, gain_at(l, f)))
        .fold((0.0, 0.0), |acc, x| if x.1 > acc.1 { x } else { acc })
}
