//! Closed-loop modal analysis of the two-mass model: the VIC sign convention and the SDC/VIC
//! tuning (README "Sign convention" and "Tuning note" tables come from this file's output:
//! `cargo test -p controller --test sign_convention -- --nocapture`).
#![allow(clippy::cast_precision_loss)]

mod common;

use common::two_mass::{Comp, Plant, Source, build, gain_at, max_real, modes, peak};
use controller::{Config, config::GRC_J_HIGH_KG_M2, grc};

const FS: f64 = 1000.0;

fn vic(j: f64, sign: f64, source: Source) -> Comp {
    Comp::Vic {
        j,
        sign,
        source,
        corner_hz: Config::GRC.vic.accel_corner_hz.to_num(),
    }
}

fn first_mode(p: &Plant, c: Comp) -> common::two_mass::Mode {
    let m = modes(&build(p, c), 0.5, 6.0);
    // The drivetrain mode is the least damped pair in the band (the SDC adds its own pair).
    *m.iter()
        .min_by(|a, b| a.zeta.total_cmp(&b.zeta))
        .expect("a mode between 0.5 and 6 Hz")
}

#[test]
fn eigenvalue_table_and_sign() {
    let p = Plant::grc(FS);
    let base = first_mode(&p, Comp::None);
    println!(
        "two-mass GRC at 9 m/s, fs = {FS} Hz: J_rot = {:.4e}, J_gen = {}, k = {:.4e} N·m/rad",
        p.j_rot, p.j_gen, p.k
    );
    println!("| J (% J_tot) | sign | acceleration | f_d (Hz) | ζ | max Re(λ) (1/s) |");
    println!("|---|---|---|---|---|---|");
    println!(
        "| 0 | - | - | {:.3} | {:.4} | {:.3} |",
        base.freq_hz,
        base.zeta,
        max_real(&build(&p, Comp::None))
    );
    let j_high = GRC_J_HIGH_KG_M2;
    let mut results = Vec::new();
    for source in [Source::Generator, Source::Rotor] {
        for (sign, name) in [(1.0, "+J·α (add)"), (-1.0, "−J·α (remove, as printed)")] {
            for frac in [1.0 / 3.0, 1.0] {
                let c = vic(j_high * frac, sign, source);
                let l = build(&p, c);
                let mr = max_real(&l);
                let m = first_mode(&p, c);
                println!(
                    "| {:.3} | {name} | {source:?} | {:.3} | {:.4} | {:.3} |",
                    0.15 * frac,
                    m.freq_hz,
                    m.zeta,
                    mr
                );
                results.push((source, sign, frac, m, mr));
            }
        }
    }
    // The shipped convention: hub acceleration, −J·α as printed. Stable at both
    // levels, the mode moves down, and the damping does not drop.
    for &(source, sign, frac, m, mr) in &results {
        if source == Source::Rotor && sign < 0.0 {
            assert!(mr < 0.0, "remove/rotor J={frac}: unstable, max Re = {mr}");
            assert!(
                m.freq_hz < base.freq_hz,
                "remove/rotor J={frac}: mode moved up: {} Hz",
                m.freq_hz
            );
            assert!(
                m.zeta >= base.zeta,
                "remove/rotor J={frac}: damping fell to {}",
                m.zeta
            );
        }
    }
    // The alternative convention: generator acceleration, +J·α. Stable at both levels, the mode
    // moves down, and the damping does not drop.
    for &(source, sign, frac, m, mr) in &results {
        if source == Source::Generator && sign > 0.0 {
            assert!(mr < 0.0, "add/generator J={frac}: unstable, max Re = {mr}");
            assert!(
                m.freq_hz < base.freq_hz - 0.05,
                "add/generator J={frac}: mode did not move down: {} Hz",
                m.freq_hz
            );
            assert!(
                m.zeta >= base.zeta,
                "add/generator J={frac}: damping fell to {}",
                m.zeta
            );
        }
    }
    // Removing inertia moves the mode up and costs damping (or stability) at J_high.
    let remove_high = results
        .iter()
        .find(|r| r.0 == Source::Generator && r.1 < 0.0 && r.2 > 0.5)
        .expect("row present");
    assert!(
        remove_high.4 >= 0.0 || remove_high.3.zeta < base.zeta,
        "remove/generator at J_high unexpectedly better damped: ζ = {}, max Re = {}",
        remove_high.3.zeta,
        remove_high.4
    );
}

#[test]
fn tuning_equal_reduction_at_first_eigenfrequency() {
    let p = Plant::grc(FS);
    let f0 = grc::FIRST_EIGENFREQUENCY_HZ;
    let none = gain_at(&build(&p, Comp::None), f0);
    let vic_gain = gain_at(
        &build(&p, vic(GRC_J_HIGH_KG_M2, 1.0, Source::Generator)),
        f0,
    );
    let target = vic_gain / none;
    // Bisection on G for the same |τ_lss/τ_dist| at f0.
    let sdc = |g: f64| Comp::Sdc {
        gain: g,
        f0,
        zeta: 0.25,
    };
    let (mut lo, mut hi) = (0.0, 5000.0);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if gain_at(&build(&p, sdc(mid)), f0) / none > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let g_equal = 0.5 * (lo + hi);
    let g_cfg: f64 = Config::GRC.sdc.gain_nm_s_per_rad.to_num();
    let (pf_none, pk_none) = peak(&build(&p, Comp::None), 0.5, 4.0, 3500);
    let (pf_vic, pk_vic) = peak(
        &build(&p, vic(GRC_J_HIGH_KG_M2, 1.0, Source::Generator)),
        0.5,
        4.0,
        3500,
    );
    let (pf_sdc, pk_sdc) = peak(&build(&p, sdc(g_cfg)), 0.5, 4.0, 3500);
    println!(
        "|τ_lss/τ_dist| at {f0} Hz: none {none:.3}, VIC(J_high) {vic_gain:.3} (ratio {target:.3})"
    );
    println!("G giving the same reduction: {g_equal:.2} N·m·s/rad (configured {g_cfg})");
    println!(
        "peaks 0.5-4 Hz: none {pk_none:.3} @ {pf_none:.3} Hz, VIC {pk_vic:.3} @ {pf_vic:.3} Hz, SDC {pk_sdc:.3} @ {pf_sdc:.3} Hz"
    );
    for f in [1.6, 1.8, 2.0, 2.2, 2.24, 2.4, 2.6] {
        println!(
            "  f = {f:.2} Hz: none {:.3}, SDC {:.3}, VIC {:.3}",
            gain_at(&build(&p, Comp::None), f),
            gain_at(&build(&p, sdc(g_cfg)), f),
            gain_at(&build(&p, vic(GRC_J_HIGH_KG_M2, 1.0, Source::Generator)), f)
        );
    }
    assert!(
        target < 0.5,
        "VIC at J_high should cut the 2.24 Hz transfer by half or more, ratio {target}"
    );
    // The shipped G is not this linear two-mass figure: it is tuned in closed loop against
    // the shipped (rotor-acceleration, band-limited) VIC on the plant model's sweep, and
    // `plant-emulator`'s acceptance test `sdc_gain_is_tuned_equal_to_the_vic` re-runs that
    // tuning and asserts the shipped value. Here: the same order of magnitude.
    assert!(
        g_cfg > 0.25 * g_equal && g_cfg < 4.0 * g_equal,
        "configured G = {g_cfg} is far from the linear equal-reduction gain {g_equal:.2}"
    );
}

#[test]
fn shipped_convention_is_stable_at_every_control_rate() {
    for fs in [100.0, 250.0, 1000.0, 10_000.0] {
        let p = Plant::grc(fs);
        let base = first_mode(&p, Comp::None);
        for frac in [1.0 / 3.0, 1.0] {
            // The shipped convention: hub acceleration, −J·α (`Config::GRC.vic`).
            let c = vic(GRC_J_HIGH_KG_M2 * frac, -1.0, Source::Rotor);
            let mr = max_real(&build(&p, c));
            let m = first_mode(&p, c);
            println!(
                "fs {fs} Hz, J = {:.3} %: f_d {:.3} Hz, ζ {:.4}, max Re {mr:.3}",
                0.15 * frac,
                m.freq_hz,
                m.zeta
            );
            assert!(
                mr < 0.0,
                "fs {fs}: unstable at J fraction {frac}: max Re {mr}"
            );
            assert!(
                m.freq_hz < base.freq_hz,
                "fs {fs}: mode moved up to {} Hz",
                m.freq_hz
            );
        }
        let sdc = Comp::Sdc {
            gain: Config::GRC.sdc.gain_nm_s_per_rad.to_num(),
            f0: 2.24,
            zeta: 0.25,
        };
        let mr = max_real(&build(&p, sdc));
        assert!(mr < 0.0, "fs {fs}: SDC unstable, max Re {mr}");
    }
}
