//! Aerodynamics: the rescaled Cp surface, k_opt, rated wind, blade-passing harmonics.

use plant_emulator::{
    PlantParams, Quantity, Source,
    aero::{AeroError, AeroModel, tower_shadow_harmonic},
};
use std::f64::consts::PI;

fn params() -> PlantParams {
    PlantParams::grc750().expect("shipped params load")
}

fn aero() -> AeroModel {
    let p = params();
    p.aero
        .try_build(p.turbine.rotor_radius_m.value)
        .expect("shipped aero builds")
}

const FINE_PITCH_DEG: f64 = -3.5;

#[test]
fn cp_surface_optimum_is_where_the_parameters_say() {
    let a = aero();
    let (mut best_l, mut best_cp) = (0.0, f64::MIN);
    for i in 0..=20_000_u32 {
        let l = 2.0 + f64::from(i) * 0.0005;
        let cp = a.cp(l, FINE_PITCH_DEG);
        if cp > best_cp {
            best_cp = cp;
            best_l = l;
        }
    }
    println!(
        "Cp surface: lambda_opt {best_l:.4}, Cp_max {best_cp:.5}, k_opt {:.1} N m/(rad/s)^2, \
         3P {:.4}, 6P {:.4}",
        a.k_opt(),
        a.harmonic_3p(),
        a.harmonic_6p()
    );
    assert!(
        (best_l - a.lambda_opt()).abs() < 2e-3,
        "lambda at max {best_l}"
    );
    assert!((best_cp - a.cp_max()).abs() < 1e-9, "Cp max {best_cp}");
    assert!(
        (0.42..=0.48).contains(&best_cp),
        "plausible Cp_max {best_cp}"
    );
    assert!(a.lambda_opt() >= 6.4, "lambda_opt {}", a.lambda_opt());
}

#[test]
fn optimum_speed_at_9_m_s_is_above_the_6p_resonance() {
    let a = aero();
    let rpm = a.optimal_rotor_speed_rad_s(9.0) * 30.0 / PI;
    let resonance = params().turbine.resonance_6p_rotor_speed_rpm.value;
    println!("omega_opt(9 m/s) = {rpm:.2} rpm (6P resonance {resonance} rpm)");
    assert!(rpm > 22.5, "omega_opt(9 m/s) = {rpm} rpm");
}

#[test]
fn k_opt_law_holds_the_optimum_in_steady_state() {
    let a = aero();
    let r = a.rotor_radius_m();
    let expected = 0.5 * 1.225 * PI * r.powi(5) * a.cp_max() / a.lambda_opt().powi(3);
    assert!(
        (a.k_opt() - expected).abs() < 1e-9 * expected,
        "k_opt {} vs {expected}",
        a.k_opt()
    );
    for v in [3.0, 6.0, 9.0, 11.7] {
        let w = a.optimal_rotor_speed_rad_s(v);
        let t_aero = a.mean_torque_nm(v, w, FINE_PITCH_DEG);
        let t_law = a.k_opt() * w * w;
        assert!(
            (t_aero - t_law).abs() < 1e-9 * t_law,
            "{v} m/s: aero {t_aero} N m vs k_opt w^2 {t_law} N m"
        );
    }
}

#[test]
fn rated_power_is_reached_near_11_7_m_s_at_the_grid() {
    let p = params();
    let a = aero();
    let dfig = p.generator.dfig.try_build().expect("dfig");
    let pl = &p.drivetrain.planetary;
    let ratio = (1.0 + pl.ring_teeth.value / pl.sun_teeth.value)
        * (p.drivetrain.ims.wheel_teeth.value / p.drivetrain.ims.pinion_teeth.value)
        * (p.drivetrain.hss.wheel_teeth.value / p.drivetrain.hss.pinion_teeth.value);
    let grid_power = |v: f64| {
        let w = a.optimal_rotor_speed_rad_s(v);
        let t_gen = a.mean_torque_nm(v, w, FINE_PITCH_DEG) / ratio;
        let mut s = dfig.steady_state(t_gen);
        dfig.step(&mut s, t_gen, w * ratio, 1e-4).grid_power_w
    };
    let p_rated = p.turbine.rated_power_w.value;
    let p_117 = grid_power(11.7);
    // Bisection for the wind at which the grid power is rated.
    let (mut lo, mut hi) = (8.0, 14.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if grid_power(mid) < p_rated {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    println!(
        "grid power at 11.7 m/s {:.1} kW; rated at {lo:.3} m/s (aero rated {:.3} m/s)",
        p_117 / 1e3,
        a.wind_for_power_m_s(p_rated)
    );
    assert!((lo - 11.7).abs() < 0.1, "rated wind {lo} m/s");
    assert!(
        (p_117 - p_rated).abs() < 0.01 * p_rated,
        "grid power at 11.7 m/s {p_117} W"
    );
}

#[test]
fn pitching_away_from_fine_pitch_lowers_cp_and_below_it_is_clamped() {
    let a = aero();
    let l = a.lambda_opt();
    let mut prev = a.cp(l, FINE_PITCH_DEG);
    for beta in [0.0, 5.0, 10.0, 20.0] {
        let cp = a.cp(l, beta);
        assert!(cp < prev, "Cp({beta} deg) = {cp} not below {prev}");
        prev = cp;
    }
    let below = a.cp(l, -10.0);
    assert!(
        (below - a.cp_max()).abs() < 1e-12,
        "below the stop Cp {below}"
    );
}

#[test]
fn torque_is_finite_at_standstill_and_zero_without_wind() {
    let a = aero();
    let t0 = a.aero_torque_nm(9.0, 0.0, 0.3, FINE_PITCH_DEG);
    assert!(t0.is_finite() && t0 > 0.0, "standstill torque {t0}");
    assert!(
        a.aero_torque_nm(0.0, 2.0, 0.0, FINE_PITCH_DEG).abs() < 1e-12,
        "no wind"
    );
    let reverse = a.aero_torque_nm(9.0, -1.0, 0.0, FINE_PITCH_DEG);
    assert!(reverse.is_finite(), "reverse rotation torque {reverse}");
}

#[test]
fn raised_cosine_harmonics_match_a_numerical_fourier_series() {
    let (d, u) = (0.05, 1.0 / 3.0);
    let n = 100_000_usize;
    for k in 1..=3u32 {
        // Dip centred at 0 on a period of 1.
        let mut c = 0.0;
        for i in 0..n {
            let x = (i as f64 + 0.5) / n as f64 - 0.5;
            let f = if x.abs() < 0.5 * u {
                0.5 * d * (1.0 + (2.0 * PI * x / u).cos())
            } else {
                0.0
            };
            c += 2.0 * f * (2.0 * PI * f64::from(k) * x).cos() / n as f64;
        }
        let closed = tower_shadow_harmonic(d, u, k);
        assert!(
            (c - closed).abs() < 1e-7,
            "k = {k}: numerical {c} vs closed form {closed}"
        );
    }
    assert!(
        (tower_shadow_harmonic(0.05, 1.0, 1) - 0.025).abs() < 1e-12,
        "k u = 1 limit"
    );
}

#[test]
fn torque_over_azimuth_carries_the_documented_3p_and_6p_amplitudes() {
    let a = aero();
    let (v, w) = (9.0, a.optimal_rotor_speed_rad_s(9.0));
    let mean = a.mean_torque_nm(v, w, FINE_PITCH_DEG);
    let n = 3600_usize;
    let (mut c3, mut s3, mut c6, mut s6, mut avg) = (0.0, 0.0, 0.0, 0.0, 0.0);
    let mut min_at = (f64::MAX, 0.0);
    for i in 0..n {
        let psi = 2.0 * PI * i as f64 / n as f64;
        let t = a.aero_torque_nm(v, w, psi, FINE_PITCH_DEG);
        avg += t / n as f64;
        c3 += 2.0 * t * (3.0 * psi).cos() / n as f64;
        s3 += 2.0 * t * (3.0 * psi).sin() / n as f64;
        c6 += 2.0 * t * (6.0 * psi).cos() / n as f64;
        s6 += 2.0 * t * (6.0 * psi).sin() / n as f64;
        if t < min_at.0 {
            min_at = (t, psi);
        }
    }
    let a3 = (c3 * c3 + s3 * s3).sqrt() / mean;
    let a6 = (c6 * c6 + s6 * s6).sqrt() / mean;
    assert!((avg - mean).abs() < 1e-9 * mean, "mean {avg} vs {mean}");
    assert!((a3 - a.harmonic_3p()).abs() < 1e-9, "3P amplitude {a3}");
    assert!((a6 - a.harmonic_6p()).abs() < 1e-9, "6P amplitude {a6}");
    assert!(
        (0.005..0.05).contains(&a3) && (0.002..0.03).contains(&a6) && a6 < a3,
        "3P {a3}, 6P {a6}"
    );
    // The torque dips when a blade points down (azimuth 60, 180 or 300 deg).
    let deg = min_at.1.to_degrees();
    let off = ((deg - 60.0).rem_euclid(120.0)).min(120.0 - (deg - 60.0).rem_euclid(120.0));
    assert!(off < 0.5, "minimum torque at azimuth {deg} deg");
}

#[test]
fn invalid_aero_parameters_name_the_field() {
    let p = params();
    let r = p.turbine.rotor_radius_m.value;
    let mut bad = p.aero.clone();
    bad.cp_max = Quantity::new(0.7, Source::Calibrated, "above Betz");
    let e = bad.try_build(r).expect_err("Cp above Betz rejected");
    assert!(
        matches!(
            e,
            AeroError {
                field: "cp_max",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("aero.cp_max"), "{e}");
    let mut bad = p.aero.clone();
    bad.tower_shadow_width_deg = Quantity::new(0.0, Source::Assumed, "zero");
    let e = bad.try_build(r).expect_err("zero width rejected");
    assert!(e.to_string().contains("tower_shadow_width_deg"), "{e}");
    let mut bad = p.aero.clone();
    bad.lambda_opt = Quantity::new(f64::NAN, Source::Assumed, "nan");
    let e = bad.try_build(r).expect_err("NaN rejected");
    assert!(e.to_string().contains("lambda_opt"), "{e}");
    assert!(p.aero.try_build(-1.0).is_err(), "negative radius rejected");
}
