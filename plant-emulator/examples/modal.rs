//! Table III (eigenfrequencies and damping ratios of the GRC drivetrain, free and held by the
//! linearised `k_opt ω²` law), the closed-loop first mode with SDC / VIC, the two-mass
//! comparison and the Campbell resonance points.
//!
//! `cargo run -p plant-emulator --example modal [-- campbell.csv]`

use plant_emulator::{
    PlantParams,
    campbell::Campbell,
    loop_analysis::{Compensator, InertiaBand, LoopConfig, SpeedSensor, VicSign, first_mode},
    modal::{ModalTable, Modes},
    model::{grc, two_mass::TwoMassParams},
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = PlantParams::grc750()?;
    let dt = grc::high_order(&params)?;
    let aero = params.aero.try_build(params.turbine.rotor_radius_m.value)?;
    let kopt = aero.k_opt();
    let w_res = params.turbine.resonance_6p_rotor_speed_rpm.value * std::f64::consts::PI / 30.0;
    println!("{}", ModalTable::new(&dt, kopt, w_res)?);

    let modes = Modes::of(&dt)?;
    let j_tot = modes.referred_inertia_kg_m2(dt.rotor_dof);
    println!(
        "total inertia (LSS side) {j_tot:.4e} kg m^2, rotor {:.4e} kg m^2",
        dt.dofs[0].inertia_kg_m2
    );
    let tm = TwoMassParams::from_high_order(&dt)?;
    println!(
        "two-mass: J_rot {:.4e} kg m^2, J_gen {:.3} kg m^2 (HSS), N {:.4}, k_d {:.4e} N m/rad, c_d {:.4e} N m s/rad, f1 {:.4} Hz",
        tm.rotor_inertia_kg_m2,
        tm.generator_inertia_kg_m2,
        tm.gear_ratio,
        tm.stiffness_nm_per_rad,
        tm.damping_nm_s_per_rad,
        Modes::of(&tm.drivetrain())?.first_elastic_hz()
    );

    let cfg = LoopConfig {
        kopt_nm_s2: kopt,
        rotor_speed_rad_s: w_res,
        converter_time_constant_s: params.generator.torque_lag.time_constant_s.value,
        aero_damping_nm_s_per_rad: 0.0,
    };
    println!(
        "\nClosed-loop first mode at {:.1} rpm (converter lag {:.2} ms = generator.torque_lag, derivative filter 10 ms)",
        w_res * 30.0 / std::f64::consts::PI,
        cfg.converter_time_constant_s * 1e3
    );
    println!("{:<44} {:>9} {:>9}", "controller", "f [Hz]", "zeta");
    let row = |name: &str, c: Compensator| -> Result<(), Box<dyn std::error::Error>> {
        let m = first_mode(&dt, &cfg, &c)?;
        println!("{name:<44} {:>9.3} {:>9.4}", m.natural_hz, m.damping_ratio);
        Ok(())
    };
    row("k_opt law only", Compensator::None)?;
    for g in [20.0, 50.0, 100.0] {
        row(
            &format!("SDC G = {g} N m s/rad (generator speed)"),
            Compensator::Sdc {
                gain_nm_s_per_rad: g,
                center_hz: 2.24,
                damping_ratio: 0.25,
                sensor: SpeedSensor::Generator,
            },
        )?;
    }
    for (level, frac) in [("medium", 0.0005), ("high", 0.0015)] {
        for sign in [VicSign::Positive, VicSign::Negative] {
            for sensor in [SpeedSensor::Generator, SpeedSensor::Rotor] {
                row(
                    &format!("VIC J_{level} {sign:?} sign, {sensor:?} accel."),
                    Compensator::Vic {
                        inertia_kg_m2: frac * j_tot,
                        sign,
                        sensor,
                        derivative_time_constant_s: 0.01,
                        band: None,
                    },
                )?;
            }
        }
    }
    // The shipped design (controller::Config::GRC.vic): −J·α of the hub acceleration, 20 Hz
    // derivative filter, band-passed at the mode (ζ 0.25).
    let shipped = controller::Config::GRC.vic;
    for frac in [0.0005, 0.001, 0.0015] {
        row(
            &format!("VIC shipped (band-limited) J = {:.2} %", frac * 100.0),
            Compensator::Vic {
                inertia_kg_m2: frac * j_tot,
                sign: VicSign::Negative,
                sensor: SpeedSensor::Rotor,
                derivative_time_constant_s: 1.0
                    / (2.0 * std::f64::consts::PI * shipped.accel_corner_hz.to_num::<f64>()),
                band: Some(InertiaBand {
                    center_hz: shipped.center_hz.to_num(),
                    damping_ratio: shipped.inertia_band_zeta.to_num(),
                }),
            },
        )?;
    }

    let c = Campbell::sweep(&dt, 3, &[1, 2, 3], kopt, 0.0, 35.0, 70)?;
    println!("\nCampbell resonance points (0-35 rpm):");
    for r in &c.resonances {
        println!(
            "  {}P x mode {} ({:.3} Hz) at {:.2} rpm",
            r.per_rev, r.mode, r.frequency_hz, r.rotor_speed_rpm
        );
    }
    if let Some(path) = std::env::args().nth(1) {
        c.write_csv(std::fs::File::create(&path)?)?;
        println!("Campbell data written to {path}");
    }
    Ok(())
}
