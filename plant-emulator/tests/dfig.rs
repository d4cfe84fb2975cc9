//! DFIG model: steady-state torque tracking, power balance, slip sign, step response,
//! integration accuracy and parameter errors.

use plant_emulator::{
    PlantParams, Quantity, Source,
    model::{
        dfig::{DfigError, DfigModel, DfigParams},
        generator_outputs::GeneratorOutputs,
    },
};

const DT_S: f64 = 1e-4;

/// The shipped DFIG parameters (tests/dfig_zoh.rs reads them the same way: test binaries share
/// no module here).
fn params() -> DfigParams {
    PlantParams::grc750()
        .expect("shipped params load")
        .generator
        .dfig
}

fn model() -> DfigModel {
    params().try_build().expect("shipped DFIG params build")
}

fn rpm(n: f64) -> f64 {
    n * std::f64::consts::PI / 30.0
}

/// Runs `seconds` at a constant reference from the steady state at `t0_nm`, returning all outputs.
fn run(
    m: &DfigModel,
    t0_nm: f64,
    t_ref_nm: f64,
    speed: f64,
    seconds: f64,
    dt: f64,
) -> Vec<GeneratorOutputs> {
    let mut s = m.steady_state(t0_nm);
    let n = (seconds / dt).round() as usize;
    (0..n)
        .map(|_| m.step(&mut s, t_ref_nm, speed, dt))
        .collect()
}

#[test]
fn steady_state_tracks_the_torque_reference_sub_and_super_synchronous() {
    let m = model();
    for (t_ref, n_rpm) in [
        (500.0, 900.0),
        (2000.0, 1500.0),
        (2000.0, 2100.0),
        (2800.0, 2500.0),
    ] {
        // Start from a different torque so the controller has to move there.
        let out = run(&m, 0.5 * t_ref, t_ref, rpm(n_rpm), 1.0, DT_S);
        let tail = &out[out.len() - 1000..];
        let mean = tail.iter().map(|o| o.torque_em_nm).sum::<f64>() / tail.len() as f64;
        let ripple = tail
            .iter()
            .map(|o| (o.torque_em_nm - mean).abs())
            .fold(0.0, f64::max);
        assert!(
            (mean - t_ref).abs() < 1e-3 * t_ref,
            "{t_ref} N m at {n_rpm} rpm: mean torque {mean}"
        );
        assert!(
            ripple < 5e-3 * t_ref,
            "{t_ref} N m at {n_rpm} rpm: ripple {ripple} N m"
        );
    }
}

#[test]
fn steady_state_constructor_is_a_fixed_point() {
    let m = model();
    for n_rpm in [1200.0, 1800.0, 2400.0] {
        let mut s = m.steady_state(2500.0);
        let s0 = s;
        let o = m.step(&mut s, 2500.0, rpm(n_rpm), DT_S);
        let drift = (0..2)
            .map(|i| {
                (s.psi_s_wb[i] - s0.psi_s_wb[i]).abs() + (s.psi_r_wb[i] - s0.psi_r_wb[i]).abs()
            })
            .sum::<f64>();
        assert!(drift < 1e-9, "flux drift {drift} Wb at {n_rpm} rpm");
        assert!(
            (o.torque_em_nm - 2500.0).abs() < 1e-6,
            "torque {} at {n_rpm} rpm",
            o.torque_em_nm
        );
        assert!(
            o.stator_reactive_power_var.abs() < 1e-3,
            "stator Q {} var",
            o.stator_reactive_power_var
        );
    }
}

#[test]
fn power_balance_mechanical_equals_grid_plus_copper_losses() {
    let m = model();
    for (t, n_rpm) in [(1500.0, 1300.0), (2500.0, 1800.0), (2788.0, 2570.0)] {
        let w = rpm(n_rpm);
        let out = run(&m, t, t, w, 0.05, DT_S);
        let o = out.last().expect("ran");
        let p_mech = o.torque_em_nm * w;
        assert!(
            (o.grid_power_w - (o.stator_power_w + o.rotor_power_w)).abs() < 1e-6,
            "P_grid {} != P_s {} + P_r {}",
            o.grid_power_w,
            o.stator_power_w,
            o.rotor_power_w
        );
        let residual = p_mech - (o.grid_power_w + o.copper_loss_w);
        assert!(
            residual.abs() < 1e-6 * p_mech,
            "{n_rpm} rpm: P_mech {p_mech} W vs P_grid {} + P_cu {} (residual {residual} W)",
            o.grid_power_w,
            o.copper_loss_w
        );
        let loss_fraction = o.copper_loss_w / p_mech;
        assert!(
            (0.002..0.03).contains(&loss_fraction),
            "copper loss fraction {loss_fraction} at {n_rpm} rpm"
        );
    }
}

#[test]
fn slip_sign_rotor_power_flows_to_the_grid_above_synchronous_speed() {
    let m = model();
    let t = 2000.0;
    let sup = *run(&m, t, t, rpm(2100.0), 0.02, DT_S).last().expect("ran");
    let sub = *run(&m, t, t, rpm(1500.0), 0.02, DT_S).last().expect("ran");
    assert!(sup.slip < 0.0, "super-synchronous slip {}", sup.slip);
    assert!(
        sup.rotor_power_w > 0.0,
        "super-sync P_r {}",
        sup.rotor_power_w
    );
    assert!(sub.slip > 0.0, "sub-synchronous slip {}", sub.slip);
    assert!(
        sub.rotor_power_w < 0.0,
        "sub-sync P_r {}",
        sub.rotor_power_w
    );
    // P_r ≈ −s·P_s, exact up to the copper losses.
    for o in [sup, sub] {
        let approx = -o.slip * o.stator_power_w;
        assert!(
            (o.rotor_power_w - approx).abs() < 0.02 * o.stator_power_w,
            "P_r {} vs -s P_s {approx} (s = {})",
            o.rotor_power_w,
            o.slip
        );
        assert!(
            o.stator_power_w > 0.0,
            "stator delivers {}",
            o.stator_power_w
        );
    }
}

#[test]
fn torque_step_response_is_first_order_at_the_current_loop_bandwidth() {
    let m = model();
    let (t0, t1) = (1000.0, 2000.0);
    let out = run(&m, t0, t1, rpm(2000.0), 0.05, DT_S);
    let frac: Vec<f64> = out
        .iter()
        .map(|o| (o.torque_em_nm - t0) / (t1 - t0))
        .collect();
    let t63 = (frac
        .iter()
        .position(|&f| f >= 1.0 - (-1.0_f64).exp())
        .expect("reaches 63 %")
        + 1) as f64
        * DT_S;
    let tau_expected = 1.0 / m.current_loop_bandwidth_rad_s();
    assert!(
        (t63 - tau_expected).abs() < 0.25 * tau_expected,
        "63 % rise time {t63} s vs 1/w_c = {tau_expected} s"
    );
    let overshoot = frac.iter().cloned().fold(f64::MIN, f64::max) - 1.0;
    assert!(overshoot < 0.02, "overshoot {overshoot}");
    let settled = frac[(0.01 / DT_S) as usize..]
        .iter()
        .map(|f| (f - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(settled < 0.02, "error after 10 ms: {settled}");
}

fn step_trajectory(substeps: u32, dt: f64, seconds: f64) -> Vec<f64> {
    let mut p = params();
    p.substeps = substeps;
    let m = p.try_build().expect("builds");
    let mut s = m.steady_state(1000.0);
    let n = (seconds / dt).round() as usize;
    (0..n)
        .map(|k| {
            // A step and then a fast ramp in speed so both inputs move.
            let speed = rpm(1700.0 + 2000.0 * k as f64 * dt);
            m.step(&mut s, 2500.0, speed, dt).torque_em_nm
        })
        .collect()
}

#[test]
fn rk4_at_10_khz_matches_64_substeps() {
    let coarse = step_trajectory(1, DT_S, 0.2);
    let fine = step_trajectory(64, DT_S, 0.2);
    let max_err = coarse
        .iter()
        .zip(&fine)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    println!("DFIG RK4 1 vs 64 substeps at 10 kHz: max torque difference {max_err:.3e} N m");
    assert!(
        max_err < 1e-4,
        "max torque difference {max_err} N m (of 2500)"
    );
}

#[test]
fn ten_khz_tick_agrees_with_a_100_khz_tick() {
    // Here the controller is sampled faster too, so this is the whole discretisation error.
    let coarse = step_trajectory(1, 1e-4, 0.1);
    let fine = step_trajectory(1, 1e-5, 0.1);
    let max_err = coarse
        .iter()
        .enumerate()
        .skip(1)
        .map(|(k, a)| (a - fine[10 * k + 9]).abs())
        .fold(0.0, f64::max);
    let late_err = coarse
        .iter()
        .enumerate()
        .skip(100)
        .map(|(k, a)| (a - fine[10 * k + 9]).abs())
        .fold(0.0, f64::max);
    println!("DFIG 10 kHz vs 100 kHz: max {max_err:.3} N m, after 10 ms {late_err:.4} N m");
    assert!(max_err < 0.05 * 1500.0, "max difference {max_err} N m");
    assert!(
        late_err < 1e-3 * 2500.0,
        "difference after 10 ms {late_err} N m"
    );
}

#[test]
fn invalid_parameters_name_the_field() {
    let mut p = params();
    p.magnetizing_inductance_pu = Quantity::new(-1.0, Source::Assumed, "bad");
    let e = p.try_build().expect_err("negative inductance rejected");
    assert!(
        matches!(
            e,
            DfigError {
                field: "magnetizing_inductance_pu",
                ..
            }
        ),
        "{e:?}"
    );
    assert!(
        e.to_string()
            .contains("generator.dfig.magnetizing_inductance_pu"),
        "{e}"
    );
    let mut p = params();
    p.pole_pairs = Quantity::new(2.5, Source::Assumed, "bad");
    let e = p.try_build().expect_err("fractional pole pairs rejected");
    assert!(e.to_string().contains("pole_pairs"), "{e}");
    let mut p = params();
    p.substeps = 0;
    assert!(p.try_build().is_err(), "zero substeps rejected");
}

#[test]
fn nothing_panics_or_goes_non_finite_on_extreme_inputs() {
    let m = model();
    let mut s = plant_emulator::model::dfig::DfigState::default();
    for k in 0..2000 {
        let t_ref = if k % 2 == 0 { 1e4 } else { -1e4 };
        let o = m.step(&mut s, t_ref, rpm(3000.0), DT_S);
        assert!(
            o.torque_em_nm.is_finite(),
            "torque {} at step {k}",
            o.torque_em_nm
        );
    }
}
