//! Print Table III (eigenfrequencies and damping ratios of the GRC drivetrain, free and held
//! by the linearised `k_opt ω²` law) and the two-mass comparison.
//!
//! `cargo run -p plant-emulator --example modal`

use plant_emulator::{
    PlantParams,
    modal::{ModalTable, Modes},
    model::{grc, two_mass::TwoMassParams},
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = PlantParams::grc750()?;
    let dt = grc::high_order(&params)?;
    let kopt = 22_000.0;
    let rotor_speed_rad_s = 22.4 * std::f64::consts::PI / 30.0;
    println!("{}", ModalTable::new(&dt, kopt, rotor_speed_rad_s)?);
    for (d, j) in dt
        .dofs
        .iter()
        .map(|d| (&d.name, d.inertia_kg_m2))
        .enumerate()
    {
        println!("{d:>2} {:<12} {:.4e} kg m^2", j.0, j.1);
    }
    let modes = Modes::of(&dt)?;
    println!("gear ratio {:.6}", modes.rigid_ratio(0, 11));
    let tm = TwoMassParams::from_high_order(&dt)?;
    println!("{tm:?}");
    Ok(())
}
