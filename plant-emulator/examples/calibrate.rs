//! Print the calibrated low-speed shaft stiffness for `params/grc750.toml`.
//!
//! `cargo run -p plant-emulator --example calibrate`

use plant_emulator::{PlantParams, modal::Modes, model::grc};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let params = PlantParams::grc750()?;
    let k = grc::calibrate_lss_stiffness(&params)?;
    let modes = Modes::of(&grc::high_order_with_lss(&params, k)?)?;
    println!("drivetrain.lss.stiffness_nm_per_rad = {k:.9e}");
    println!("first eigenfrequency = {:.6} Hz", modes.first_elastic_hz());
    println!(
        "file value = {:.6e}",
        params.drivetrain.lss.stiffness_nm_per_rad.value
    );
    Ok(())
}
