//! The GRC 750 kW high-order drivetrain instance (12 DOF), built from [`PlantParams`].
//!
//! # Topology (Girsang et al. 2013, Fig. 4)
//!
//! rotor —LSS— carrier ⇒ 3 planets ⇒ sun (ring on its housing coupling) —sun shaft— IMS wheel
//! ⇒ IMS pinion —intermediate shaft— HSS wheel ⇒ HSS pinion —HSS + coupling— generator.
//!
//! # Planetary stage
//!
//! Purely torsional planetary model of Lin & Parker (J. Vib. Acoust. 121, 1999, the
//! rotational-only reduction of their eq. (1)–(5); equivalently Kahraman, Mech. Mach. Theory
//! 29, 1994): absolute rotations of carrier `θ_c`, planets `θ_n`, sun `θ_s`, ring `θ_r`; the
//! sun–planet and ring–planet mesh deflections along the transverse lines of action are
//!
//! ```text
//! δ_sn = r_bs θ_s + r_bp θ_n − a cos α_t θ_c        (external mesh)
//! δ_rn = r_br θ_r − r_bp θ_n − a cos α_t θ_c        (internal mesh)
//! ```
//!
//! with `a = r_s + r_p` the centre distance and `α_t` the transverse pressure angle
//! (`a cos α_t = r_bs + r_bp = r_br − r_bp`). The planets' orbital mass adds `N m_p a²` to the
//! carrier inertia. With the ring held, zero deflection gives `θ_s = (1 + z_r/z_s) θ_c`.
//!
//! Each mesh spring is `k_gear cos²β` on `δ` with `k_gear = c_γ · b` (mesh stiffness per face
//! width times face width), i.e. Girsang et al. (2) referred to the driving gear.
//!
//! # Inertias
//!
//! Gears are steel discs at their pitch radius `r = m_n z / (2 cos β)` and assumed face width
//! (planets hollow, ring an annulus, carrier a disc); the rotor inertia comes from the blade
//! mass with an assumed mass distribution (see the notes in `params/grc750.toml`).

use crate::{
    model::drivetrain::{Drivetrain, Element, ElementKind, Inertia},
    params::{DrivetrainParams, ParallelStageParams, ParamsError, PlantParams},
};
use std::f64::consts::PI;

/// DOF names of the high-order model, in index order.
pub const DOF_NAMES: [&str; 12] = [
    "rotor",
    "carrier",
    "planet 1",
    "planet 2",
    "planet 3",
    "ring",
    "sun",
    "ims wheel",
    "ims pinion",
    "hss wheel",
    "hss pinion",
    "generator",
];

/// Geometry of one helical gear.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GearGeometry {
    /// Pitch radius `m_n z / (2 cos β)`, m.
    pub pitch_radius_m: f64,
    /// Base radius `r cos α_t`, m.
    pub base_radius_m: f64,
    /// Transverse pressure angle `atan(tan α_n / cos β)`, rad.
    pub transverse_pressure_angle_rad: f64,
}

impl GearGeometry {
    /// Geometry from tooth count, normal module (m), normal pressure angle and helix angle (deg).
    pub fn new(teeth: f64, normal_module_m: f64, pressure_deg: f64, helix_deg: f64) -> Self {
        let beta = helix_deg.to_radians();
        let alpha_t = (pressure_deg.to_radians().tan() / beta.cos()).atan();
        let r = normal_module_m * teeth / (2.0 * beta.cos());
        Self {
            pitch_radius_m: r,
            base_radius_m: r * alpha_t.cos(),
            transverse_pressure_angle_rad: alpha_t,
        }
    }
}

/// Inertia of a solid steel disc, kg·m².
fn disc_inertia(density: f64, width: f64, radius: f64) -> f64 {
    0.5 * density * PI * width * radius.powi(4)
}

/// Inertia of a steel annulus, kg·m².
fn annulus_inertia(density: f64, width: f64, inner: f64, outer: f64) -> f64 {
    0.5 * density * PI * width * (outer.powi(4) - inner.powi(4))
}

/// Rotor inertia about the shaft axis from blade and hub masses, kg·m².
///
/// Each blade (length `L = R − r_hub`) has its centroid at `L/3` (linear taper) and radius of
/// gyration `g L` about its root; parallel-axis shift to the rotor axis:
/// `J_blade = m (r_hub² + 2 r_hub L/3 + (g L)²)`. Hub: `(m_rotor − n m_blade)(g_hub r_hub)²`.
pub fn rotor_inertia_kg_m2(params: &PlantParams) -> f64 {
    let r = &params.drivetrain.rotor;
    let n = params.turbine.blade_count.value;
    let rh = r.hub_radius_m.value;
    let len = params.turbine.rotor_radius_m.value - rh;
    let g = r.blade_gyration_fraction.value;
    let blade = r.blade_mass_kg.value * (rh * rh + 2.0 * rh * len / 3.0 + (g * len).powi(2));
    let hub_mass = r.rotor_mass_kg.value - n * r.blade_mass_kg.value;
    let hub = hub_mass * (r.hub_gyration_fraction.value * rh).powi(2);
    n * blade + hub
}

/// The kinematic gear ratio (generator speed / rotor speed) from the tooth counts.
pub fn kinematic_ratio(d: &DrivetrainParams) -> f64 {
    let p = &d.planetary;
    (1.0 + p.ring_teeth.value / p.sun_teeth.value)
        * (d.ims.wheel_teeth.value / d.ims.pinion_teeth.value)
        * (d.hss.wheel_teeth.value / d.hss.pinion_teeth.value)
}

fn parallel_mesh(
    name: &str,
    s: &ParallelStageParams,
    wheel: usize,
    pinion: usize,
) -> (Element, GearGeometry, GearGeometry) {
    let (an, b) = (s.normal_pressure_angle_deg.value, s.helix_angle_deg.value);
    let gw = GearGeometry::new(s.wheel_teeth.value, s.normal_module_m.value, an, b);
    let gp = GearGeometry::new(s.pinion_teeth.value, s.normal_module_m.value, an, b);
    let k =
        s.mesh_stiffness_n_per_m_per_m.value * s.face_width_m.value * b.to_radians().cos().powi(2);
    let e = Element {
        name: name.to_owned(),
        kind: ElementKind::Mesh,
        stiffness: k,
        coefficients: vec![(wheel, gw.base_radius_m), (pinion, -gp.base_radius_m)],
        torque_arm_m: gw.base_radius_m,
    };
    (e, gw, gp)
}

fn shaft(name: &str, k: f64, a: usize, b: usize) -> Element {
    Element {
        name: name.to_owned(),
        kind: ElementKind::Shaft,
        stiffness: k,
        coefficients: vec![(a, 1.0), (b, -1.0)],
        torque_arm_m: 1.0,
    }
}

/// Build the GRC high-order drivetrain from a (validated) parameter set.
pub fn high_order(params: &PlantParams) -> Result<Drivetrain, ParamsError> {
    high_order_with_lss(params, params.drivetrain.lss.stiffness_nm_per_rad.value)
}

/// [`high_order`] with the low-speed shaft stiffness (N·m/rad) overridden (for calibration).
pub fn high_order_with_lss(
    params: &PlantParams,
    lss_stiffness_nm_per_rad: f64,
) -> Result<Drivetrain, ParamsError> {
    if !(lss_stiffness_nm_per_rad.is_finite() && lss_stiffness_nm_per_rad > 0.0) {
        return Err(ParamsError::Invalid {
            field: "drivetrain.lss.stiffness_nm_per_rad".into(),
            requirement: "> 0",
            value: lss_stiffness_nm_per_rad,
        });
    }
    let d = &params.drivetrain;
    let rho = d.material.steel_density_kg_m3.value;
    let p = &d.planetary;
    let planets = p.planet_count.value as usize;
    if planets != 3 {
        return Err(ParamsError::Invalid {
            field: "drivetrain.planetary.planet_count".into(),
            requirement: "3 for the GRC high-order instance",
            value: p.planet_count.value,
        });
    }
    let (an, beta_deg, mn) = (
        p.normal_pressure_angle_deg.value,
        p.helix_angle_deg.value,
        p.normal_module_m.value,
    );
    let gs = GearGeometry::new(p.sun_teeth.value, mn, an, beta_deg);
    let gp = GearGeometry::new(p.planet_teeth.value, mn, an, beta_deg);
    let gr = GearGeometry::new(p.ring_teeth.value, mn, an, beta_deg);
    let b = p.face_width_m.value;
    let centre_distance = gs.pitch_radius_m + gp.pitch_radius_m;
    let bore = p.planet_bore_fraction.value;
    let planet_mass = rho * PI * b * gp.pitch_radius_m.powi(2) * (1.0 - bore * bore);
    let planet_j = disc_inertia(rho, b, gp.pitch_radius_m) * (1.0 - bore.powi(4));
    let carrier_j = disc_inertia(rho, p.carrier_thickness_m.value, p.carrier_radius_m.value)
        + 3.0 * planet_mass * centre_distance.powi(2);
    let ring_j = annulus_inertia(
        rho,
        b,
        gr.pitch_radius_m,
        gr.pitch_radius_m + p.ring_rim_thickness_m.value,
    );
    let sun_j = disc_inertia(rho, b, gs.pitch_radius_m);

    let (ims_mesh, g_iw, g_ip) = parallel_mesh("ims mesh", &d.ims, 7, 8);
    let (hss_mesh, g_hw, g_hp) = parallel_mesh("hss mesh", &d.hss, 9, 10);
    let gear_j = |g: &GearGeometry, s: &ParallelStageParams| {
        disc_inertia(rho, s.face_width_m.value, g.pitch_radius_m)
    };
    let inertias = [
        rotor_inertia_kg_m2(params),
        carrier_j,
        planet_j,
        planet_j,
        planet_j,
        ring_j,
        sun_j,
        gear_j(&g_iw, &d.ims),
        gear_j(&g_ip, &d.ims),
        gear_j(&g_hw, &d.hss),
        gear_j(&g_hp, &d.hss),
        d.generator.inertia_kg_m2.value,
    ];
    let dofs = DOF_NAMES
        .iter()
        .zip(inertias)
        .map(|(n, j)| Inertia {
            name: (*n).to_owned(),
            inertia_kg_m2: j,
        })
        .collect();

    let k_planet_mesh =
        p.mesh_stiffness_n_per_m_per_m.value * b * beta_deg.to_radians().cos().powi(2);
    let carrier_arm = centre_distance * gs.transverse_pressure_angle_rad.cos();
    let mut elements = vec![shaft("lss", lss_stiffness_nm_per_rad, 0, 1)];
    for n in 0..3 {
        let planet = 2 + n;
        elements.push(Element {
            name: format!("sun-planet {}", n + 1),
            kind: ElementKind::Mesh,
            stiffness: k_planet_mesh,
            coefficients: vec![
                (6, gs.base_radius_m),
                (planet, gp.base_radius_m),
                (1, -carrier_arm),
            ],
            torque_arm_m: gs.base_radius_m,
        });
        elements.push(Element {
            name: format!("ring-planet {}", n + 1),
            kind: ElementKind::Mesh,
            stiffness: k_planet_mesh,
            coefficients: vec![
                (5, gr.base_radius_m),
                (planet, -gp.base_radius_m),
                (1, -carrier_arm),
            ],
            torque_arm_m: gr.base_radius_m,
        });
    }
    elements.push(Element {
        name: "ring housing".into(),
        kind: ElementKind::Ground,
        stiffness: p.ring_housing_stiffness_nm_per_rad.value,
        coefficients: vec![(5, 1.0)],
        torque_arm_m: 1.0,
    });
    elements.push(shaft(
        "sun shaft",
        d.sun_shaft.stiffness_nm_per_rad.value,
        6,
        7,
    ));
    elements.push(ims_mesh);
    elements.push(shaft(
        "ims shaft",
        d.ims_shaft.stiffness_nm_per_rad.value,
        8,
        9,
    ));
    elements.push(hss_mesh);
    elements.push(shaft(
        "hss shaft",
        d.hss_shaft.stiffness_nm_per_rad.value,
        10,
        11,
    ));
    let _ = (g_ip, g_hw);
    Ok(Drivetrain {
        dofs,
        elements,
        rotor_dof: 0,
        generator_dof: 11,
        lss_element: 0,
        modal_damping_ratio: d.damping.modal_damping_ratio.value,
    })
}

/// Find, by bisection on `log k`, the low-speed shaft stiffness (N·m/rad) that puts the first
/// eigenfrequency of the high-order model at `params.turbine.first_eigenfrequency_hz`.
///
/// The first eigenfrequency rises monotonically with the LSS stiffness (Rayleigh quotient), so
/// bisection on the bracket `[1e4, 1e12]` N·m/rad converges; the result is accurate to a
/// relative `1e-10` in frequency. This is how the `calibrated` value in `params/grc750.toml`
/// was produced (`cargo run -p plant-emulator --example calibrate`).
pub fn calibrate_lss_stiffness(params: &PlantParams) -> Result<f64, ParamsError> {
    let target = params.turbine.first_eigenfrequency_hz.value;
    let f1 = |k: f64| -> Result<f64, ParamsError> {
        let dt = high_order_with_lss(params, k)?;
        Ok(crate::modal::Modes::of(&dt)?.first_elastic_hz())
    };
    let (mut lo, mut hi) = (1e4_f64.ln(), 1e12_f64.ln());
    if f1(lo.exp())? > target || f1(hi.exp())? < target {
        return Err(ParamsError::Model(format!(
            "turbine.first_eigenfrequency_hz = {target} Hz cannot be reached by any LSS stiffness in [1e4, 1e12] N m/rad"
        )));
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        let f = f1(mid.exp())?;
        if ((f - target) / target).abs() < 1e-11 {
            return Ok(mid.exp());
        }
        if f < target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok((0.5 * (lo + hi)).exp())
}
