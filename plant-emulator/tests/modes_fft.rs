//! Eigenfrequencies seen in simulated free responses (FFT) against the eigenvalue analysis.

use plant_emulator::{
    PlantParams,
    integrate::{ModalState, ModalZoh},
    modal::Modes,
    model::grc,
    plant::{DEFAULT_TICK_S, PlantInputs, PlantModel},
};
use rustfft::{FftPlanner, num_complex::Complex};

/// Hann-windowed amplitude spectrum of `x` sampled at `fs`.
fn spectrum(x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let mut buf: Vec<Complex<f64>> = x
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let w = 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos();
            Complex::new((v - mean) * w, 0.0)
        })
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    buf[..n / 2].iter().map(|c| c.norm()).collect()
}

/// Frequency of the largest bin in `[lo, hi]` Hz, refined by a parabola through log
/// magnitudes (Hann window: error well below a tenth of a bin).
fn peak_hz(spec: &[f64], fs: f64, n: usize, lo: f64, hi: f64) -> f64 {
    let df = fs / n as f64;
    let (a, b) = ((lo / df) as usize, ((hi / df) as usize).min(spec.len() - 2));
    let k = (a.max(1)..=b)
        .max_by(|&i, &j| spec[i].total_cmp(&spec[j]))
        .unwrap();
    let (l, c, r) = (spec[k - 1].ln(), spec[k].ln(), spec[k + 1].ln());
    let delta = 0.5 * (l - r) / (l - 2.0 * c + r);
    (k as f64 + delta) * df
}

#[test]
fn every_eigenfrequency_appears_in_the_free_response() {
    // Undamped drivetrain released from a state with energy in every mode; a mixed physical
    // velocity signal (DOF-dependent weights so no mode cancels) sampled at 10 kHz.
    let mut dt = grc::high_order(&PlantParams::grc750().unwrap()).unwrap();
    dt.modal_damping_ratio = 0.0;
    let modes = Modes::of(&dt).unwrap();
    let nm = modes.len();
    let zoh = ModalZoh::<1>::new(
        &modes.omega_rad_s,
        &modes.damping_ratio,
        &vec![[0.0]; nm],
        DEFAULT_TICK_S,
    )
    .unwrap();
    let mut s = ModalState::zeros(nm);
    for i in 1..nm {
        s.q[i] = 1.0 / modes.omega_rad_s[i];
    }
    let weights: Vec<f64> = (0..dt.dof_count())
        .map(|j| dt.dofs[j].inertia_kg_m2.sqrt() * (1.0 + 0.37 * j as f64))
        .collect();
    let n = 1 << 17;
    let mut x = Vec::with_capacity(n);
    for _ in 0..n {
        zoh.step(&mut s, &[0.0]);
        let v: f64 = (0..dt.dof_count())
            .map(|j| weights[j] * (1..nm).map(|i| modes.shapes[(j, i)] * s.v[i]).sum::<f64>())
            .sum();
        x.push(v);
    }
    let fs = 1.0 / DEFAULT_TICK_S;
    let spec = spectrum(&x);
    let mut checked = 0;
    for i in 1..nm {
        let f = modes.frequency_hz(i);
        if i > 1 && (f - modes.frequency_hz(i - 1)).abs() < 1e-6 * f {
            continue; // repeated planet mode: one spectral line
        }
        // Search band: 1 % of f, but at most 40 % of the gap to the nearest other mode.
        let gap = (1..nm)
            .map(|k| (modes.frequency_hz(k) - f).abs())
            .filter(|&d| d > 1e-6 * f)
            .fold(f64::INFINITY, f64::min);
        let half_band = (0.01 * f).min(0.4 * gap);
        let got = peak_hz(&spec, fs, n, f - half_band, f + half_band);
        let tol = (2e-4 * f).max(0.01);
        assert!(
            (got - f).abs() < tol,
            "mode {i}: FFT peak {got} Hz vs eigenvalue {f} Hz"
        );
        checked += 1;
    }
    assert_eq!(checked, 10, "distinct eigenfrequencies checked");
}

#[test]
fn plant_lss_torque_rings_at_the_first_eigenfrequency() {
    // The full plant (shipped generator model, aero off: no wind) released from a pre-twisted
    // state with zero torque reference: the LSS torque rings at the first mode.
    let p = PlantParams::grc750().unwrap();
    let m = PlantModel::new(&p, DEFAULT_TICK_S).unwrap();
    let mut s = m.steady_state(2.3, 3000.0);
    let n = 1 << 17;
    let mut x = Vec::with_capacity(n);
    for _ in 0..n {
        let out = m.step(
            &mut s,
            &PlantInputs {
                torque_ref_nm: 0.0,
                wind_m_s: 0.0,
                pitch_deg: -3.5,
            },
        );
        x.push(out.lss_torque_nm);
    }
    let spec = spectrum(&x);
    let got = peak_hz(&spec, 1.0 / DEFAULT_TICK_S, n, 0.5, 10.0);
    let f1 = m.modes().first_elastic_hz();
    assert!(
        (got - f1).abs() < 0.01,
        "LSS torque spectrum peak {got} Hz vs first eigenfrequency {f1} Hz"
    );
}
