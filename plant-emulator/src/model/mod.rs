//! Physical models: the drivetrain (general lumped torsional model and its GRC instances)
//! and the generator.
