//! Bumpless (re)start: at the supervisor's prime period (first valid measurement after boot,
//! restart, comm-loss recovery or fault clear) the torque rate limit starts from the measured
//! electromagnetic torque of that measurement, so the reference never steps by more than the
//! rate limit relative to what the converter produces.

use controller::{Config, Controller, Input, Node, PeriodEnd, Strategy, supervisor::Mode};
use embedded_can::Frame;
use protocol::{ClassicFrame, Measurement, Message, TorqueReference};

/// Q16.16 → N·m.
fn nm(q16: i32) -> f64 {
    f64::from(q16) / 65_536.0
}

/// A measurement at `w_rad_s` of generator speed with `torque_nm` measured.
fn input(w_rad_s: f64, torque_nm: f64) -> Input {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    Input {
        gen_speed_raw: (w_rad_s * 128.0).round() as u16,
        rotor_speed_raw: 0,
        torque_em_raw: (torque_nm * 2.0).round() as i16,
    }
}

/// The rate limit of the GRC default, N·m per period.
fn step_max_nm(cfg: &Config) -> f64 {
    cfg.torque.max_rate_nm_per_s.to_num::<f64>() / f64::from(cfg.control_rate_hz)
}

/// Runs `periods` valid measurements at constant speed and measured torque `torque_nm`,
/// asserting that the first reference lies within one rate-limit step of `start_nm` and that no
/// reference steps by more than the rate limit. Returns the last reference (N·m).
fn run_from(c: &mut Controller, cfg: &Config, start_nm: f64, torque_nm: f64, what: &str) -> f64 {
    let step = step_max_nm(cfg);
    let mut last = start_nm;
    for n in 0..3000 {
        let o = c.step(&input(200.0, torque_nm));
        let t = nm(o.torque_ref_q16);
        assert!(
            (t - last).abs() <= step + 1e-9,
            "{what}: period {n}: reference {t:.3} N·m after {last:.3} N·m (step {:.3} > {step})",
            (t - last).abs()
        );
        last = t;
    }
    last
}

#[test]
fn first_reference_starts_from_the_measured_torque() {
    let cfg = Config::GRC;
    let base = nm(cfg.try_build().expect("valid").torque.base_q16(200 << 16));
    for strategy in [Strategy::None, Strategy::Sdc, Strategy::Vic] {
        let mut cfg = cfg;
        cfg.strategy = strategy;
        let mut c = Controller::new(cfg.try_build().expect("valid"));
        // The converter already produces 1200 N·m (node restarted mid-run); the region-2
        // torque at 200 rad/s is `base` (≈ 1516 N·m).
        let o = c.step(&input(200.0, 1200.0));
        let first = nm(o.torque_ref_q16);
        assert!(
            (first - 1200.0).abs() <= step_max_nm(&cfg) + 1e-9,
            "{strategy:?}: first reference {first} N·m, measured 1200 N·m"
        );
        let last = run_from(&mut c, &cfg, first, base, "start");
        assert!(
            (last - base).abs() < 1.0,
            "{strategy:?}: did not reach the region-2 torque {base}: {last}"
        );
    }
}

#[test]
fn measured_torque_outside_the_output_saturation_starts_from_the_limit() {
    let cfg = Config::GRC;
    let max: f64 = cfg.torque.max_torque_nm.to_num();
    let min: f64 = cfg.torque.min_torque_nm.to_num();
    for (measured, limit) in [(8000.0, max), (-2000.0, min)] {
        let mut c = Controller::new(cfg.try_build().expect("valid"));
        let t = nm(c.step(&input(200.0, measured)).torque_ref_q16);
        assert!(
            (t - limit).abs() <= step_max_nm(&cfg) + 1e-9 && (min..=max).contains(&t),
            "measured {measured} N·m: first reference {t} N·m, limit {limit}"
        );
    }
}

#[test]
fn comm_loss_recovery_and_fault_clear_restart_from_the_measured_torque() {
    let cfg = Config::GRC;
    let mut c = Controller::new(cfg.try_build().expect("valid"));
    let base = run_from(&mut c, &cfg, 1516.0, 1516.0, "boot");
    // Communication loss, then the stream comes back while the converter produces 900 N·m
    // (the plant side changed its torque meanwhile).
    for _ in 0..(cfg.supervisor.comm_loss_periods + 50) {
        c.step_missing();
    }
    assert_eq!(c.status().mode, Mode::CommLoss);
    let mut last = nm(c.state().torque.last_torque_nm().to_bits());
    assert!((last - base).abs() < 1.0, "held torque {last}, base {base}");
    let mut primed_at = None;
    for n in 0..cfg.supervisor.recovery_periods {
        let o = c.step(&input(200.0, 900.0));
        last = nm(o.torque_ref_q16);
        if o.status.mode == Mode::Startup {
            primed_at = Some(n);
            break;
        }
    }
    assert!(primed_at.is_some(), "recovery did not restart");
    assert!(
        (last - 900.0).abs() <= step_max_nm(&cfg) + 1e-9,
        "first reference after recovery {last} N·m, measured 900 N·m"
    );
    run_from(&mut c, &cfg, last, 1516.0, "after recovery");

    // Fault: the torque ramps to zero; clear it while the converter still produces 400 N·m.
    c.latch_fault(controller::supervisor::FaultCode::Remote);
    for _ in 0..10 {
        c.step(&input(200.0, 1500.0));
    }
    assert!(c.clear_fault(200 << 16), "fault not cleared");
    let t = nm(c.step(&input(200.0, 400.0)).torque_ref_q16);
    assert!(
        (t - 400.0).abs() <= step_max_nm(&cfg) + 1e-9,
        "first reference after the fault clear {t} N·m, measured 400 N·m"
    );
}

#[test]
fn node_restarted_mid_run_never_steps_the_reference() {
    let cfg = Config::GRC;
    let coefficients = cfg.try_build().expect("valid");
    let step = step_max_nm(&cfg);
    // The plant runs at 1516 N·m; a freshly booted node joins at sequence number 77.
    let mut node = Node::new(Controller::new(coefficients));
    let mut last = 1516.0;
    for k in 0..2500u32 {
        #[allow(clippy::cast_possible_truncation)]
        let m = Measurement::from_si(((77 + k) % 256) as u8, 200.0, 2.45, last);
        let f: ClassicFrame = Message::Measurement(m)
            .to_frame()
            .expect("a measurement fits a frame");
        let answer = node
            .period(Some(&f), PeriodEnd::Tick)
            .expect("a valid measurement is answered");
        assert_eq!(answer.id(), TorqueReference::ID.id());
        let r = match Message::from_frame(&answer) {
            Ok(Message::TorqueReference(r)) => r,
            other => panic!("period {k}: not a torque reference: {other:?}"),
        };
        let t = r.torque_ref_nm();
        assert!(
            (t - last).abs() <= step + 0.5,
            "period {k}: reference {t} N·m after the applied {last} N·m"
        );
        last = t;
    }
}
