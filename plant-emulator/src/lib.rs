//! Plant emulator for the GRC 750 kW wind turbine.
//!
//! Table of contents:
//! - the plant itself is the crate `plant-model` (`plant-emulator/model/`), re-exported here:
//!   [`params`], [`model`], [`aero`], [`wind`], [`integrate`], [`modal`], [`campbell`],
//!   [`plant`];
//! - the bench: [`closed_loop`] (the in-process harness), [`discon_host`] (a Bladed-style
//!   DISCON library as the controller), [`on_bus`] (runs over a CAN bus), [`period_loop`] (the
//!   one pacing loop of every run: in-process, lock-step, real time), [`scenario`], [`metrics`], [`output`],
//!   [`loop_analysis`], [`campaign`] (fatigue campaigns), [`sensors`] (the bench's measurement
//!   path: encoder counts, noise, delay), [`tuning`] (SDC gain tuned against the VIC),
//!   [`memory`] (the allocator settings for runs that follow one another).

pub mod campaign;
pub mod closed_loop;
pub mod controller_seam;
pub mod discon_host;
pub mod loop_analysis;
pub mod memory;
pub mod metrics;
pub mod on_bus;
pub mod output;
pub mod period_loop;
pub mod plant_loop;
pub mod scenario;
pub mod sensors;
pub mod slip;
pub mod trace;
pub mod tuning;

// The plant model lives in its own crate (it knows neither the controller nor the protocol);
// its modules are re-exported under their old paths.
pub use plant_model::{ParamsError, PlantParams, Quantity, Source};
pub use plant_model::{aero, campbell, integrate, modal, model, params, plant, wind};
// The bus is the host transport crate's.
pub use can_transport::bus;
