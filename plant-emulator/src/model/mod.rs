//! Physical models: the drivetrain (general lumped torsional model and its GRC instances)
//! and the generator.

pub mod drivetrain;
pub mod grc;
pub mod two_mass;
