//! The GRC high-order drivetrain: kinematics, calibration, two-mass derivation.

use plant_emulator::{
    PlantParams,
    modal::{Modes, damped_modes},
    model::{grc, two_mass::TwoMassParams},
};

fn params() -> PlantParams {
    PlantParams::grc750().expect("grc750.toml loads")
}

#[test]
fn rigid_body_mode_gives_the_published_ratio() {
    let p = params();
    let dt = grc::high_order(&p).unwrap();
    let modes = Modes::of(&dt).unwrap();
    let n = modes.rigid_ratio(dt.rotor_dof, dt.generator_dof);
    assert!((n - 81.4907).abs() < 1e-4, "rigid-body ratio {n}");
    let kin = grc::kinematic_ratio(&p.drivetrain);
    assert!((n - kin).abs() < 1e-9 * kin, "modal {n} vs kinematic {kin}");
    // Rigid motion does not deflect any element.
    let theta: Vec<f64> = (0..dt.dof_count()).map(|j| modes.shapes[(j, 0)]).collect();
    let theta_max = theta.iter().fold(0.0_f64, |a, b| a.max(b.abs()));
    for e in &dt.elements {
        let t = e.torque_nm(&theta);
        // Scale: the torque of a one-radian-per-largest-angle twist of that element.
        let scale = e.stiffness * e.torque_arm_m * theta_max;
        assert!(
            t.abs() < 1e-9 * scale,
            "{} loaded by rigid motion: {t} (scale {scale})",
            e.name
        );
    }
    // The ring stands still in the rigid mode; sun turns at the planetary ratio.
    let ring = dt.dof_index("ring").unwrap();
    let sun = dt.dof_index("sun").unwrap();
    assert!(modes.rigid_ratio(0, ring).abs() < 1e-9);
    let ps = modes.rigid_ratio(0, sun);
    assert!((ps - (1.0 + 99.0 / 21.0)).abs() < 1e-8, "sun/carrier {ps}");
}

#[test]
fn first_eigenfrequency_and_6p_crossing_match_the_paper() {
    let dt = grc::high_order(&params()).unwrap();
    let f1 = Modes::of(&dt).unwrap().first_elastic_hz();
    assert!((f1 - 2.24).abs() < 0.001 * 2.24, "f1 = {f1} Hz");
    let rpm_6p = 60.0 * f1 / 6.0;
    assert!((rpm_6p - 22.4).abs() < 0.2, "6P crossing at {rpm_6p} rpm");
}

#[test]
fn calibration_reproduces_the_file_value() {
    let p = params();
    let k = grc::calibrate_lss_stiffness(&p).unwrap();
    let file = p.drivetrain.lss.stiffness_nm_per_rad.value;
    assert!(
        ((k - file) / file).abs() < 1e-4,
        "calibrated {k} vs file {file}"
    );
    let f1 = Modes::of(&grc::high_order_with_lss(&p, k).unwrap())
        .unwrap()
        .first_elastic_hz();
    assert!((f1 - 2.24).abs() < 1e-8, "calibrated f1 = {f1}");
}

#[test]
fn calibration_of_an_unreachable_target_is_an_error() {
    let mut p = params();
    p.turbine.first_eigenfrequency_hz.value = 500.0;
    let err = grc::calibrate_lss_stiffness(&p).unwrap_err().to_string();
    assert!(err.contains("500"), "{err}");
}

#[test]
fn symmetric_and_complex_eigen_solvers_agree() {
    // Independent check of the modal analysis: eigenvalues of the first-order state matrix
    // (nalgebra Schur) against the symmetric generalised eigenproblem.
    let dt = grc::high_order(&params()).unwrap();
    let modes = Modes::of(&dt).unwrap();
    let c = modes.damping_matrix(&dt);
    let damped = damped_modes(&dt.mass_matrix(), &c, &dt.stiffness_matrix());
    assert_eq!(
        damped.len(),
        modes.len() - 1,
        "oscillatory modes {damped:?}"
    );
    for (i, d) in damped.iter().enumerate() {
        let f = modes.frequency_hz(i + 1);
        assert!(
            (d.natural_hz - f).abs() < 1e-5 * f,
            "mode {}: {} vs {f}",
            i + 1,
            d.natural_hz
        );
        assert!(
            (d.damping_ratio - 0.01).abs() < 1e-5,
            "mode {} zeta {}",
            i + 1,
            d.damping_ratio
        );
    }
}

#[test]
fn two_mass_matches_first_mode_and_total_inertia() {
    let dt = grc::high_order(&params()).unwrap();
    let hi = Modes::of(&dt).unwrap();
    let tm = TwoMassParams::from_high_order(&dt).unwrap();
    let two = tm.drivetrain();
    let lo = Modes::of(&two).unwrap();
    assert_eq!(lo.len(), 2);
    let (f_hi, f_lo) = (hi.first_elastic_hz(), lo.first_elastic_hz());
    assert!((f_hi - f_lo).abs() < 1e-9 * f_hi, "{f_hi} vs {f_lo}");
    let (j_hi, j_lo) = (hi.referred_inertia_kg_m2(0), lo.referred_inertia_kg_m2(0));
    assert!((j_hi - j_lo).abs() < 1e-9 * j_hi, "{j_hi} vs {j_lo}");
    assert!(
        (tm.gear_ratio - 81.4907).abs() < 1e-4,
        "N = {}",
        tm.gear_ratio
    );
    assert!(
        (two.modal_damping_ratio - dt.modal_damping_ratio).abs() < 1e-12,
        "zeta {}",
        two.modal_damping_ratio
    );
    // The two-mass stiffness is the series combination of everything, so it is below the LSS.
    assert!(
        tm.stiffness_nm_per_rad < dt.elements[dt.lss_element].stiffness,
        "k_d = {}",
        tm.stiffness_nm_per_rad
    );
}

#[test]
fn gear_geometry_matches_the_published_base_radii() {
    // physics.md: sun, planet, ring base radii 99.4, 184.6, 468.7 mm; IMS 91.6 / 326.4;
    // HSS 53.1 / 212.3 mm.
    let cases = [
        (21.0, 0.010, 7.5, 99.4),
        (39.0, 0.010, 7.5, 184.6),
        (99.0, 0.010, 7.5, 468.7),
        (23.0, 0.00825, 14.0, 91.6),
        (82.0, 0.00825, 14.0, 326.4),
        (22.0, 0.005, 14.0, 53.1),
        (88.0, 0.005, 14.0, 212.3),
    ];
    for (z, m, beta, rb_mm) in cases {
        let g = grc::GearGeometry::new(z, m, 20.0, beta);
        let got = g.base_radius_m * 1e3;
        assert!(
            (got - rb_mm).abs() < 0.06,
            "z={z}: r_b = {got} mm vs {rb_mm}"
        );
    }
}
