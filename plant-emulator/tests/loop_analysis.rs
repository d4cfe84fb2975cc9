//! Closed-loop first mode with the linearised controller (sign convention check) and the
//! Campbell diagram data.

use plant_emulator::{
    PlantParams,
    campbell::Campbell,
    loop_analysis::{Compensator, LoopConfig, SpeedSensor, VicSign, first_mode},
    modal::Modes,
    model::{drivetrain::Drivetrain, grc, two_mass::TwoMassParams},
};

fn setup() -> (Drivetrain, LoopConfig, f64) {
    let p = PlantParams::grc750().unwrap();
    let dt = grc::high_order(&p).unwrap();
    let aero = p.aero.try_build(p.turbine.rotor_radius_m.value).unwrap();
    let cfg = LoopConfig {
        kopt_nm_s2: aero.k_opt(),
        rotor_speed_rad_s: 22.4 * std::f64::consts::PI / 30.0,
        converter_time_constant_s: 0.01,
        aero_damping_nm_s_per_rad: 0.0,
    };
    let modes = Modes::of(&dt).unwrap();
    let j_tot = modes.referred_inertia_kg_m2(dt.rotor_dof);
    (dt, cfg, j_tot)
}

fn vic(j: f64, sign: VicSign, sensor: SpeedSensor) -> Compensator {
    Compensator::Vic {
        inertia_kg_m2: j,
        sign,
        sensor,
        derivative_time_constant_s: 0.01,
        band: None,
    }
}

#[test]
fn uncompensated_first_mode_is_the_drivetrain_mode_damped_by_the_kopt_law() {
    let (dt, cfg, _) = setup();
    let m = first_mode(&dt, &cfg, &Compensator::None).unwrap();
    assert!(
        (m.natural_hz - 2.24).abs() < 0.02,
        "first mode {} Hz",
        m.natural_hz
    );
    assert!(
        m.damping_ratio > 0.01,
        "k_opt law must add damping, zeta = {}",
        m.damping_ratio
    );
}

#[test]
fn positive_virtual_inertia_lowers_the_first_mode_and_negative_raises_it() {
    // (6)+(7): +J dω/dt on the braking torque adds N·J at the generator (lower frequency);
    // the printed −J dω/dt removes it.
    let (dt, cfg, j_tot) = setup();
    let base = first_mode(&dt, &cfg, &Compensator::None).unwrap();
    let mut last_plus = base.natural_hz;
    for frac in [0.0005, 0.0015] {
        let j = frac * j_tot;
        let plus = first_mode(
            &dt,
            &cfg,
            &vic(j, VicSign::Positive, SpeedSensor::Generator),
        )
        .unwrap();
        let minus = first_mode(
            &dt,
            &cfg,
            &vic(j, VicSign::Negative, SpeedSensor::Generator),
        )
        .unwrap();
        println!(
            "J = {:.2} % J_tot: +J {:.3} Hz (zeta {:.4}), -J {:.3} Hz (zeta {:.4})",
            frac * 100.0,
            plus.natural_hz,
            plus.damping_ratio,
            minus.natural_hz,
            minus.damping_ratio
        );
        assert!(
            plus.natural_hz < last_plus,
            "+J at {frac}: {} Hz not below {last_plus} Hz",
            plus.natural_hz
        );
        last_plus = plus.natural_hz;
        assert!(
            minus.natural_hz > base.natural_hz || minus.damping_ratio < 0.0,
            "-J at {frac}: {} Hz (zeta {}) neither raised nor destabilised",
            minus.natural_hz,
            minus.damping_ratio
        );
    }
}

#[test]
fn vic_inertia_shift_matches_the_two_mass_formula() {
    // Two-mass check of the sign argument: with the generator inertia raised by N·J/N² = J/N
    // (HSS side), f = sqrt(k (1/J_rot + 1/(N² J_gen + N J))) / 2π. Lag and derivative filter
    // made fast so only the inertia effect remains.
    let p = PlantParams::grc750().unwrap();
    let tm = TwoMassParams::from_high_order(&grc::high_order(&p).unwrap()).unwrap();
    let dt = tm.drivetrain();
    let cfg = LoopConfig {
        kopt_nm_s2: 0.0,
        rotor_speed_rad_s: 2.3,
        converter_time_constant_s: 1e-5,
        aero_damping_nm_s_per_rad: 0.0,
    };
    let n = tm.gear_ratio;
    let j_tot = tm.rotor_inertia_kg_m2 + n * n * tm.generator_inertia_kg_m2;
    let j = 0.0015 * j_tot;
    let comp = Compensator::Vic {
        inertia_kg_m2: j,
        sign: VicSign::Positive,
        sensor: SpeedSensor::Generator,
        derivative_time_constant_s: 1e-5,
        band: None,
    };
    let got = first_mode(&dt, &cfg, &comp).unwrap();
    let jg = n * n * tm.generator_inertia_kg_m2 + n * j;
    let expect = (tm.stiffness_nm_per_rad * (1.0 / tm.rotor_inertia_kg_m2 + 1.0 / jg)).sqrt()
        / (2.0 * std::f64::consts::PI);
    assert!(
        (got.natural_hz - expect).abs() < 0.002 * expect,
        "closed-loop {} Hz vs two-mass formula {expect} Hz",
        got.natural_hz
    );
}

#[test]
fn sdc_adds_damping_to_the_first_mode() {
    let (dt, cfg, _) = setup();
    let base = first_mode(&dt, &cfg, &Compensator::None).unwrap();
    let sdc = Compensator::Sdc {
        gain_nm_s_per_rad: 200.0,
        center_hz: 2.24,
        damping_ratio: 0.25,
        sensor: SpeedSensor::Generator,
    };
    let m = first_mode(&dt, &cfg, &sdc).unwrap();
    println!(
        "SDC G = 200: {:.3} Hz zeta {:.4} (base {:.3} Hz zeta {:.4})",
        m.natural_hz, m.damping_ratio, base.natural_hz, base.damping_ratio
    );
    assert!(
        m.damping_ratio > base.damping_ratio + 0.01,
        "SDC zeta {} vs base {}",
        m.damping_ratio,
        base.damping_ratio
    );
    let bad = Compensator::Sdc {
        gain_nm_s_per_rad: 200.0,
        center_hz: -1.0,
        damping_ratio: 0.25,
        sensor: SpeedSensor::Generator,
    };
    let err = first_mode(&dt, &cfg, &bad).unwrap_err().to_string();
    assert_eq!(err, "sdc.center_hz must be > 0, got -1");
}

#[test]
fn campbell_6p_crossing_of_the_first_mode_is_at_22_4_rpm() {
    let (dt, cfg, _) = setup();
    let c = Campbell::sweep(&dt, 3, &[1, 2, 3], cfg.kopt_nm_s2, 0.0, 35.0, 70).unwrap();
    let r = c
        .resonances
        .iter()
        .find(|r| r.per_rev == 6 && r.mode == 1)
        .expect("6P crossing of mode 1 in 0-35 rpm");
    assert!(
        (r.rotor_speed_rpm - 22.4).abs() < 0.2,
        "6P crossing at {} rpm",
        r.rotor_speed_rpm
    );
    // 3P meets mode 1 at 44.8 rpm: outside the sweep; 9P at 14.9 rpm: inside.
    assert!(!c.resonances.iter().any(|r| r.per_rev == 3 && r.mode == 1));
    assert!(c.resonances.iter().any(|r| r.per_rev == 9 && r.mode == 1));
    // Held first-mode frequency stays within 1 % of the free one over the sweep.
    for p in &c.points {
        assert!(
            (p.held_hz[0] / p.free_hz[0] - 1.0).abs() < 0.01,
            "{} rpm: held {} Hz vs free {} Hz",
            p.rotor_speed_rpm,
            p.held_hz[0],
            p.free_hz[0]
        );
    }
    let mut csv = Vec::new();
    c.write_csv(&mut csv).unwrap();
    let text = String::from_utf8(csv).unwrap();
    assert_eq!(text.lines().count(), 72, "header + 71 rows");
    assert!(
        text.starts_with("rotor_speed_rpm,3P_hz,6P_hz,9P_hz,free_mode1_hz"),
        "{}",
        &text[..80]
    );
}
