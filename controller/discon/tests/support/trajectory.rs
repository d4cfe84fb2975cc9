//! A recorded closed-loop trajectory: the plant emulator's measurements and the in-process
//! controller node's torque references, one pair per control period, from the controller's
//! first period on (pre-roll included).

use controller::{Config, Controller, Node};
use plant_emulator::{
    bus::memory::Frame,
    closed_loop::{PlantLoop, controller_config, plant_model},
    scenario::Scenario,
};
use protocol::{Measurement, Message, TorqueReference};
use std::path::Path;

/// One control period of the recorded loop.
#[derive(Debug, Clone, Copy)]
pub struct Period {
    /// The measurement the plant sent.
    pub measurement: Measurement,
    /// The in-process node's answer.
    pub reference: TorqueReference,
}

/// Runs `scenario_path` for `seconds` (plus the pre-roll) with `strategy`'s configuration, the
/// in-process controller node answering each measurement; returns the configuration and the
/// periods.
pub fn record(
    scenario_path: &Path,
    strategy: controller::Strategy,
    seconds: f64,
) -> (Config, Vec<Period>) {
    let mut scenario = Scenario::from_toml_file(scenario_path).expect("scenario");
    scenario.duration_s = seconds;
    let model = plant_model(&scenario).expect("plant model");
    let config = controller_config(&scenario, &model, strategy);
    let mut node = Node::new(Controller::new(config.try_build().expect("config")));
    let mut plant = PlantLoop::new(&scenario, &model, &config).expect("plant loop");
    let mut periods = Vec::with_capacity(plant.total_periods());
    while !plant.finished() {
        let measurement = plant.measurement();
        let reference = node.step(&measurement);
        let frame: Frame = Message::TorqueReference(reference)
            .to_frame()
            .expect("reference frame");
        plant.offer(&frame);
        plant.close_reference_window();
        plant.step_period();
        periods.push(Period {
            measurement,
            reference,
        });
    }
    (config, periods)
}
