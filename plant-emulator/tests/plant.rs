//! The assembled plant: steady state on the power curve, the two-mass and high-order models
//! at the 6P resonance, element torques, determinism.

use plant_emulator::{
    PlantParams,
    params::DrivetrainKind,
    plant::{DEFAULT_TICK_S, PlantInputs, PlantModel, PlantState},
};

fn model(kind: DrivetrainKind) -> PlantModel {
    let mut p = PlantParams::grc750().expect("grc750.toml loads");
    p.drivetrain.model = kind;
    PlantModel::new(&p, DEFAULT_TICK_S).expect("plant builds")
}

/// Run the k_opt ω² law (generator speed measured) for `seconds`; return the outputs' means
/// over the last `avg_s` seconds: (rotor speed, aero power, grid power, LSS torque std).
fn run_kopt(
    m: &PlantModel,
    s: &mut PlantState,
    wind: f64,
    seconds: f64,
    avg_s: f64,
) -> (f64, f64, f64, f64) {
    let kopt = m.aero().k_opt();
    let n = m.gear_ratio();
    let ticks = (seconds / DEFAULT_TICK_S) as usize;
    let start_avg = ticks - (avg_s / DEFAULT_TICK_S) as usize;
    let (mut w_sum, mut pa_sum, mut pg_sum, mut t_sum, mut t2_sum, mut count) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    let mut w_rot = m.generator_speed_rad_s(s) / n;
    for k in 0..ticks {
        let out = m.step(
            s,
            &PlantInputs {
                torque_ref_nm: kopt * w_rot * w_rot / n,
                wind_m_s: wind,
                pitch_deg: -3.5,
            },
        );
        w_rot = out.generator_speed_rad_s / n;
        if k >= start_avg {
            w_sum += out.rotor_speed_rad_s;
            pa_sum += out.aero_power_w;
            pg_sum += out.generator.grid_power_w;
            t_sum += out.lss_torque_nm;
            t2_sum += out.lss_torque_nm * out.lss_torque_nm;
            count += 1.0;
        }
    }
    let mean_t = t_sum / count;
    (
        w_sum / count,
        pa_sum / count,
        pg_sum / count,
        (t2_sum / count - mean_t * mean_t).max(0.0).sqrt(),
    )
}

#[test]
fn steady_state_on_the_power_curve() {
    let m = model(DrivetrainKind::HighOrder);
    let kopt = m.aero().k_opt();
    let n = m.gear_ratio();
    for (i, wind) in [3.0, 5.0, 7.0, 9.0, 11.7].into_iter().enumerate() {
        let w_opt = m.aero().optimal_rotor_speed_rad_s(wind);
        // Start 5 % below the optimum and let the k_opt law pull the rotor up to it.
        let w0 = 0.95 * w_opt;
        let mut s = m.steady_state(w0, kopt * w0 * w0 / n);
        let (w, p_aero, p_grid, _) = run_kopt(&m, &mut s, wind, 60.0, 10.0);
        let p_max = m.aero().max_power_w(wind);
        println!(
            "{wind:>5} m/s: rotor {:.3} rpm (opt {:.3}), aero {:.1} kW (Cp_max {:.1} kW), grid {:.1} kW",
            w * 30.0 / std::f64::consts::PI,
            w_opt * 30.0 / std::f64::consts::PI,
            p_aero / 1e3,
            p_max / 1e3,
            p_grid / 1e3
        );
        assert!(
            (w / w_opt - 1.0).abs() < 0.01,
            "{wind} m/s: rotor speed {w} rad/s vs optimum {w_opt}"
        );
        assert!(
            (p_aero / p_max - 1.0).abs() < 0.01,
            "{wind} m/s: aero power {p_aero} W vs Cp_max power {p_max} W"
        );
        assert!(
            p_grid < p_aero && p_grid > 0.9 * p_aero,
            "{wind} m/s: grid power {p_grid} W vs aero {p_aero} W"
        );
        if i == 4 {
            assert!(
                (p_grid / 750e3 - 1.0).abs() < 0.03,
                "rated wind: grid power {p_grid} W"
            );
        }
    }
}

#[test]
fn two_mass_and_high_order_agree_at_the_6p_resonance() {
    // Wind whose optimum rotor speed is the 22.4 rpm resonance: the 6P harmonic then sits on
    // the first eigenfrequency. Same mean load, comparable resonant LSS torque fluctuation.
    let hi = model(DrivetrainKind::HighOrder);
    let lo = model(DrivetrainKind::TwoMass);
    let w_res = 22.4 * std::f64::consts::PI / 30.0;
    let wind = w_res * hi.aero().rotor_radius_m() / hi.aero().lambda_opt();
    let mut stats = Vec::new();
    for m in [&hi, &lo] {
        let t0 = m.aero().k_opt() * w_res * w_res / m.gear_ratio();
        let mut s = m.steady_state(w_res, t0);
        stats.push(run_kopt(m, &mut s, wind, 30.0, 15.0));
    }
    let (h, l) = (stats[0], stats[1]);
    assert!(
        (h.0 / l.0 - 1.0).abs() < 1e-3,
        "mean rotor speed {} vs {}",
        h.0,
        l.0
    );
    let ratio = h.3 / l.3;
    println!(
        "6P resonance at {wind:.3} m/s: LSS torque std high-order {:.1} N m, two-mass {:.1} N m (ratio {ratio:.4})",
        h.3, l.3
    );
    assert!(h.3 > 0.0 && l.3 > 0.0, "no fluctuation: {} / {}", h.3, l.3);
    assert!(
        (ratio - 1.0).abs() < 0.05,
        "LSS torque std high-order {} N m vs two-mass {} N m (ratio {ratio})",
        h.3,
        l.3
    );
}

#[test]
fn steady_state_has_no_start_up_transient() {
    // A balanced operating point (aero torque = N · generator torque, no harmonics at zero
    // azimuth average) holds the LSS torque at its static value.
    let m = model(DrivetrainKind::HighOrder);
    let n = m.gear_ratio();
    let t_em = 2000.0;
    let s = m.steady_state(2.0, t_em);
    let lss = m.lss_torque_nm(&s);
    assert!(
        (lss - n * t_em).abs() < 1e-6 * n * t_em,
        "static LSS torque {lss} vs {}",
        n * t_em
    );
    let mut torques = vec![0.0; m.drivetrain().elements.len()];
    m.element_torques_nm(&s, &mut torques);
    let names: Vec<&str> = m.element_names().collect();
    let hss = names.iter().position(|&x| x == "hss shaft").unwrap();
    assert!(
        (torques[hss] - t_em).abs() < 1e-6 * t_em,
        "static HSS torque {} vs {t_em}",
        torques[hss]
    );
    assert!(
        (torques[0] - n * t_em).abs() < 1e-6 * n * t_em,
        "LSS element torque {} (damping-free static value)",
        torques[0]
    );
}

#[test]
fn runs_are_bit_for_bit_reproducible() {
    let m = model(DrivetrainKind::HighOrder);
    let run = || {
        let mut s = m.steady_state(2.3, 1500.0);
        let mut last = None;
        for k in 0..20_000_u32 {
            let out = m.step(
                &mut s,
                &PlantInputs {
                    torque_ref_nm: 1500.0 + f64::from(k % 100),
                    wind_m_s: 9.0,
                    pitch_deg: -3.5,
                },
            );
            last = Some(out);
        }
        let o = last.unwrap();
        [
            o.lss_torque_nm.to_bits(),
            o.generator_speed_rad_s.to_bits(),
            o.azimuth_rad.to_bits(),
        ]
    };
    assert_eq!(run(), run());
}

#[test]
fn bad_tick_is_a_typed_error() {
    let p = PlantParams::grc750().unwrap();
    let err = PlantModel::new(&p, -1e-4).unwrap_err().to_string();
    assert_eq!(err, "integrator: dt_s must be > 0, got -0.0001");
}

#[test]
fn step_with_wind_samples_the_source_at_tick_time() {
    use plant_emulator::{plant::Plant, wind::WindSource};
    let p = PlantParams::grc750().unwrap();
    let mut a = Plant::new(&p, DEFAULT_TICK_S).unwrap();
    let mut b = a.clone();
    a.reset(2.3, 1500.0);
    b.reset(2.3, 1500.0);
    let wind = WindSource::Constant(8.0);
    for _ in 0..1000 {
        let oa = a.step_with_wind(1500.0, &wind, -3.5);
        let ob = b.step(&PlantInputs {
            torque_ref_nm: 1500.0,
            wind_m_s: 8.0,
            pitch_deg: -3.5,
        });
        assert_eq!(oa, ob);
    }
    assert_eq!(a.state().ticks(), 1000);
}

#[test]
fn blade_passing_phasor_follows_the_azimuth() {
    // The plant rotates a cos/sin 3ψ phasor instead of evaluating cos(3ψ) per tick: every
    // tick's aero torque equals the aero model evaluated at the previous tick's azimuth and
    // rotor speed. 200 s at 10 kHz is ~75 revolutions (each wrap re-syncs the phasor).
    let m = model(DrivetrainKind::HighOrder);
    let aero = m.aero().clone();
    let mut s = m.steady_state(2.3, 1500.0);
    let (mut w_prev, mut az_prev) = (m.rotor_speed_rad_s(&s), s.azimuth_rad());
    let mut worst = 0.0_f64;
    for k in 0..2_000_000_u32 {
        let wind = 9.0 + 0.5 * (f64::from(k) * 1e-4).sin();
        let out = m.step(
            &mut s,
            &PlantInputs {
                torque_ref_nm: 1500.0,
                wind_m_s: wind,
                pitch_deg: -3.5,
            },
        );
        let direct = aero.aero_torque_nm(wind, w_prev, az_prev, -3.5);
        worst = worst.max((out.aero_torque_nm - direct).abs() / direct.abs());
        (w_prev, az_prev) = (out.rotor_speed_rad_s, out.azimuth_rad);
    }
    println!("aero torque from the phasor vs cos(3ψ): worst relative difference {worst:.2e}");
    assert!(worst < 1e-12, "relative difference {worst:.3e}");
}
