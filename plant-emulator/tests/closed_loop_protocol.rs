//! The in-process closed loop: every period's frames cross the bus and are accepted, the
//! turbine settles on its region-2 optimum, and the controller's torque reaches the plant.

use controller::Strategy;
use plant_emulator::{closed_loop, metrics::Stats, scenario::Scenario};
use std::path::Path;

fn load(name: &str) -> Scenario {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    Scenario::from_toml_file(dir.join(name)).expect("scenario")
}

#[test]
fn every_period_exchanges_two_valid_frames() {
    let mut s = load("const9.toml");
    s.duration_s = 5.0;
    let model = closed_loop::plant_model(&s).expect("plant");
    let r = closed_loop::run(&s, &model, Strategy::Vic, &mut |_| {}).expect("run");
    let f = r.metrics.frames;
    let pre =
        closed_loop::preroll_periods(&closed_loop::controller_config(&s, &model, Strategy::Vic))
            as u64;
    let periods = 5000 + pre;
    assert_eq!(f.sent, 2 * periods, "frames sent: {f:?}");
    assert_eq!(f.measurements_accepted, periods, "{f:?}");
    assert_eq!(f.references_accepted, periods, "{f:?}");
    assert_eq!(
        (f.controller_rejected, f.references_missing),
        (0, 0),
        "{f:?}"
    );
    // The reference the plant used is the controller's: region-2 torque k_opt ω² within
    // the protocol's 0.5 N·m resolution plus the torque law's rate limit.
    let n = model.gear_ratio();
    let k_gen = model.aero().k_opt() / (n * n * n);
    let i = r.trace.time_s.len() - 1;
    let w_gen = r.trace.gen_speed_rpm[i] * std::f64::consts::PI / 30.0;
    let law = k_gen * w_gen * w_gen;
    let got = r.trace.torque_ref_nm[i] - r.trace.torque_comp_nm[i];
    assert!(
        (got - law).abs() < 0.02 * law,
        "torque reference {got} N·m vs k_opt ω² = {law} N·m"
    );
}

#[test]
fn const9_accelerates_through_the_resonance_to_its_optimum() {
    let s = load("const9.toml");
    let model = closed_loop::plant_model(&s).expect("plant");
    let r = closed_loop::run(&s, &model, Strategy::None, &mut |_| {}).expect("run");
    let t = &r.trace;
    assert!(
        (t.rotor_speed_rpm[0] - 22.1).abs() < 0.01,
        "start {} rpm",
        t.rotor_speed_rpm[0]
    );
    let w_opt = model.aero().optimal_rotor_speed_rad_s(9.0) * 30.0 / std::f64::consts::PI;
    let tail = Stats::of(&t.rotor_speed_rpm[t.rotor_speed_rpm.len() - 5000..]);
    assert!(
        (tail.mean - w_opt).abs() < 0.1,
        "final speed {} rpm, optimum {w_opt} rpm",
        tail.mean
    );
    let crossed = t.rotor_speed_rpm.iter().position(|&w| w >= 22.4);
    assert!(
        crossed.is_some_and(|i| t.time_s[i] < 10.0),
        "22.4 rpm crossed at sample {crossed:?}"
    );
}

/// A lost torque-reference frame costs the plant that one period, not also the next: the
/// reference's alive counter tolerates gaps (`closed_loop::REFERENCE_MAX_DELTA`).
#[test]
fn a_lost_reference_costs_one_period() {
    use controller::{Controller, Node};
    use plant_emulator::{
        bus::memory::Frame,
        closed_loop::{PlantLoop, Reception},
    };
    use protocol::Message;

    let mut s = load("const9.toml");
    s.duration_s = 0.05;
    let model = closed_loop::plant_model(&s).expect("plant");
    let config = closed_loop::controller_config(&s, &model, Strategy::Vic);
    let mut node = Node::new(Controller::new(config.try_build().expect("config")));
    let mut plant = PlantLoop::new(&s, &model, &config).expect("plant loop");
    let lost = [5usize, 40, 41, 42];
    let mut receptions = Vec::new();
    for k in 0..plant.total_periods() {
        let m = plant.measurement();
        let r = node.step(&m);
        let frame: Frame = Message::TorqueReference(r).to_frame().expect("frame");
        if !lost.contains(&k) {
            receptions.push((k, plant.offer(&frame)));
        }
        plant.close_reference_window();
        plant.step_period();
    }
    let not_fresh: Vec<_> = receptions
        .iter()
        .filter(|(_, r)| *r != Reception::Fresh)
        .collect();
    assert!(
        not_fresh.is_empty(),
        "references after a gap of up to 3 must be accepted: {not_fresh:?}"
    );
    let c = plant.counts();
    assert_eq!(
        (c.references_missing, c.frames_rejected),
        (lost.len() as u64, 0),
        "(missing, rejected): {c:?}"
    );
}
