//! The exact modal ZOH integrator: against a fine-step RK4 reference on the same M, C, K,
//! energy conservation (undamped, unforced) and energy balance (undamped, forced).

use nalgebra::{DMatrix, DVector};
use plant_emulator::{
    PlantParams,
    integrate::{ModalState, ModalZoh},
    modal::Modes,
    model::{drivetrain::Drivetrain, grc},
};

const DT_S: f64 = 1e-4;

fn drivetrain(zeta: Option<f64>) -> Drivetrain {
    let mut dt = grc::high_order(&PlantParams::grc750().unwrap()).unwrap();
    if let Some(z) = zeta {
        dt.modal_damping_ratio = z;
    }
    dt
}

/// Modal input gains for u = [aero torque on the rotor, braking torque on the generator].
fn gains(dt: &Drivetrain, modes: &Modes) -> Vec<[f64; 2]> {
    (0..modes.len())
        .map(|i| {
            [
                modes.shapes[(dt.rotor_dof, i)],
                -modes.shapes[(dt.generator_dof, i)],
            ]
        })
        .collect()
}

fn zoh(dt: &Drivetrain, modes: &Modes) -> ModalZoh<2> {
    ModalZoh::new(
        &modes.omega_rad_s,
        &modes.damping_ratio,
        &gains(dt, modes),
        DT_S,
    )
    .unwrap()
}

fn inputs(k: usize) -> [f64; 2] {
    let t = k as f64 * DT_S;
    [
        1.0e5 * (1.0 + 0.2 * (2.0 * std::f64::consts::PI * 2.24 * t).sin()),
        1.2e3 + 300.0 * (2.0 * std::f64::consts::PI * 37.0 * t).sin(),
    ]
}

/// Physical elastic deflection x = Σ_{i≥1} φ_i η_i and velocity v = Σ_i φ_i η̇_i.
fn physical(modes: &Modes, s: &ModalState) -> (DVector<f64>, DVector<f64>) {
    let q = DVector::from_vec(s.q.clone());
    let v = DVector::from_vec(s.v.clone());
    (&modes.shapes * q, &modes.shapes * v)
}

#[test]
fn zoh_matches_rk4_at_1_mhz() {
    let dt = drivetrain(None);
    let modes = Modes::of(&dt).unwrap();
    let z = zoh(&dt, &modes);
    let n = dt.dof_count();
    let m_inv = DMatrix::from_diagonal(&dt.mass_matrix().diagonal().map(|m| 1.0 / m));
    let k = dt.stiffness_matrix();
    let c = modes.damping_matrix(&dt);
    let mut b = DMatrix::zeros(n, 2);
    b[(dt.rotor_dof, 0)] = 1.0;
    b[(dt.generator_dof, 1)] = -1.0;
    let accel =
        |x: &DVector<f64>, v: &DVector<f64>, u: &DVector<f64>| &m_inv * (&b * u - &c * v - &k * x);

    let mut s = ModalState::zeros(n);
    let (mut x, mut v) = (DVector::zeros(n), DVector::zeros(n));
    let sub = 100_u32; // 1 MHz
    let h = DT_S / f64::from(sub);
    let lss = &dt.elements[dt.lss_element];
    let hss = dt.element_index("hss shaft").unwrap();
    let hss = &dt.elements[hss];
    let (mut worst_speed, mut worst_lss, mut worst_hss) = (0.0_f64, 0.0_f64, 0.0_f64);
    let (mut peak_speed, mut peak_lss, mut peak_hss) = (0.0_f64, 0.0_f64, 0.0_f64);
    for tick in 0..2000 {
        let u = inputs(tick);
        z.step(&mut s, &u);
        let uv = DVector::from_row_slice(&u);
        for _ in 0..sub {
            let k1v = accel(&x, &v, &uv);
            let k1x = v.clone();
            let k2v = accel(&(&x + &k1x * (h / 2.0)), &(&v + &k1v * (h / 2.0)), &uv);
            let k2x = &v + &k1v * (h / 2.0);
            let k3v = accel(&(&x + &k2x * (h / 2.0)), &(&v + &k2v * (h / 2.0)), &uv);
            let k3x = &v + &k2v * (h / 2.0);
            let k4v = accel(&(&x + &k3x * h), &(&v + &k3v * h), &uv);
            let k4x = &v + &k3v * h;
            x += (k1x + k2x * 2.0 + k3x * 2.0 + k4x) * (h / 6.0);
            v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        }
        let (xm, vm) = physical(&modes, &s);
        let g = dt.generator_dof;
        worst_speed = worst_speed.max((vm[g] - v[g]).abs());
        peak_speed = peak_speed.max(v[g].abs());
        let (xs, xr): (Vec<f64>, Vec<f64>) =
            (xm.iter().copied().collect(), x.iter().copied().collect());
        worst_lss = worst_lss.max((lss.torque_nm(&xs) - lss.torque_nm(&xr)).abs());
        peak_lss = peak_lss.max(lss.torque_nm(&xr).abs());
        worst_hss = worst_hss.max((hss.torque_nm(&xs) - hss.torque_nm(&xr)).abs());
        peak_hss = peak_hss.max(hss.torque_nm(&xr).abs());
    }
    assert!(peak_lss > 1e4, "LSS torque barely excited: {peak_lss}");
    assert!(
        worst_speed < 1e-7 * peak_speed,
        "generator speed error {worst_speed} rad/s (peak {peak_speed})"
    );
    assert!(
        worst_lss < 1e-7 * peak_lss,
        "LSS torque error {worst_lss} N m (peak {peak_lss})"
    );
    assert!(
        worst_hss < 1e-6 * peak_hss,
        "HSS torque error {worst_hss} N m (peak {peak_hss})"
    );
}

fn energy(dt: &Drivetrain, modes: &Modes, s: &ModalState) -> f64 {
    let (x, v) = physical(modes, s);
    let xs: Vec<f64> = x.iter().copied().collect();
    let vs: Vec<f64> = v.iter().copied().collect();
    dt.potential_energy_j(&xs) + dt.kinetic_energy_j(&vs)
}

fn excited_state(modes: &Modes) -> ModalState {
    let n = modes.len();
    let mut s = ModalState::zeros(n);
    s.v[0] = 30.0; // rigid-body spin
    for i in 1..n {
        // Equal energy (1 J) in every elastic mode, split between q and v.
        s.q[i] = 1.0 / modes.omega_rad_s[i];
        s.v[i] = if i % 2 == 0 { 1.0 } else { -0.5 };
    }
    s
}

#[test]
fn undamped_unforced_energy_is_conserved() {
    let dt = drivetrain(Some(0.0));
    let modes = Modes::of(&dt).unwrap();
    let z = zoh(&dt, &modes);
    let mut s = excited_state(&modes);
    let e0 = energy(&dt, &modes, &s);
    let mut worst = 0.0_f64;
    for tick in 0..100_000 {
        z.step(&mut s, &[0.0, 0.0]);
        if tick % 1000 == 0 {
            worst = worst.max(((energy(&dt, &modes, &s) - e0) / e0).abs());
        }
    }
    worst = worst.max(((energy(&dt, &modes, &s) - e0) / e0).abs());
    // Stated tolerance: 1e-10 relative over 10 s (100 000 ticks).
    assert!(
        worst < 1e-10,
        "relative energy drift {worst:e} (E0 = {e0} J)"
    );
}

#[test]
fn undamped_forced_energy_balance_holds() {
    // With u held over a tick, the work done in the tick is exactly Σ_i f_i Δη_i with the
    // rigid-body displacement Δη_0 = η̇_0 h + f_0 h²/2.
    let dt = drivetrain(Some(0.0));
    let modes = Modes::of(&dt).unwrap();
    let b = gains(&dt, &modes);
    let z = zoh(&dt, &modes);
    let mut s = excited_state(&modes);
    let e0 = energy(&dt, &modes, &s);
    let mut work = 0.0;
    for tick in 0..50_000 {
        let u = inputs(tick);
        let before = s.clone();
        z.step(&mut s, &u);
        for (i, bi) in b.iter().enumerate() {
            let f = bi[0] * u[0] + bi[1] * u[1];
            let d = if i == 0 {
                before.v[0] * DT_S + 0.5 * f * DT_S * DT_S
            } else {
                s.q[i] - before.q[i]
            };
            work += f * d;
        }
    }
    let e1 = energy(&dt, &modes, &s);
    let residual = (e1 - e0 - work).abs() / work.abs().max(e0);
    assert!(
        residual < 1e-9,
        "energy balance residual {residual:e}: dE = {} J, work = {work} J",
        e1 - e0
    );
}
