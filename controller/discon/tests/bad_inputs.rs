//! Bad inputs to the DISCON call: each gives `Err` naming the problem (aviFAIL < 0 through the
//! FFI), writes a finite torque demand, and never panics.

use controller::Config;
use controller_config::ConfigFile;
use controller_discon::{DISCON, Discon, swap::record};
use std::{
    ffi::CString,
    path::PathBuf,
    sync::atomic::{AtomicUsize, Ordering},
};

/// avrSWAP as ROSCO's `ControllerInterface` sizes it.
const SWAP_LEN: usize = 500;

fn set(swap: &mut [f32], r: usize, v: f32) {
    swap[r - 1] = v;
}

fn get(swap: &[f32], r: usize) -> f32 {
    swap[r - 1]
}

/// A GRC configuration file in a scratch folder of this test binary.
fn config_file(name: &str, text: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("discon-bad-inputs");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The GRC configuration in a file of its own (tests run in parallel threads).
fn grc_file() -> PathBuf {
    static NEXT: AtomicUsize = AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    config_file(
        &format!("grc{n}.toml"),
        &ConfigFile::from_config(&Config::GRC).to_toml_string(),
    )
}

/// A swap array for `status` at time `t` with plausible GRC measurements at 1 kHz.
fn swap_at(status: f32, t: f32) -> Vec<f32> {
    let mut s = vec![0.0; SWAP_LEN];
    set(&mut s, record::STATUS, status);
    set(&mut s, record::TIME, t);
    set(&mut s, record::COMM_INTERVAL, 0.001);
    set(&mut s, record::GEN_SPEED, 150.0);
    set(&mut s, record::ROTOR_SPEED, 150.0 / 43.165);
    set(&mut s, record::GEN_TORQUE, 900.0);
    set(&mut s, record::MSG_LEN, 1025.0);
    s
}

/// An initialised instance and the time of its next step.
fn running() -> (Discon, PathBuf) {
    let path = grc_file();
    let mut d = Discon::new();
    d.call(&mut swap_at(0.0, 0.0), path.to_str().unwrap())
        .expect("first call with the GRC configuration");
    (d, path)
}

fn assert_finite_demand(swap: &[f32]) {
    let t = get(swap, record::TORQUE_DEMAND);
    assert!(t.is_finite(), "torque demand {t}");
}

#[test]
fn missing_infile_names_the_path() {
    let mut d = Discon::new();
    let mut s = swap_at(0.0, 0.0);
    let e = d.call(&mut s, "/nonexistent/grc.toml").unwrap_err();
    let m = e.to_string();
    assert!(m.contains("/nonexistent/grc.toml"), "{m}");
    assert!(!d.is_running());
    assert_finite_demand(&s);
    // A time step after the failed first call is refused too.
    let mut s = swap_at(1.0, 0.001);
    let m = d.call(&mut s, "").unwrap_err().to_string();
    assert!(m.contains("avrSWAP(1)"), "{m}");
    assert_finite_demand(&s);
}

#[test]
fn empty_infile_is_refused() {
    let m = Discon::new()
        .call(&mut swap_at(0.0, 0.0), "  ")
        .unwrap_err()
        .to_string();
    assert!(m.contains("accINFILE"), "{m}");
}

#[test]
fn malformed_infile_names_the_key_or_field() {
    let good = ConfigFile::from_config(&Config::GRC).to_toml_string();
    // An unknown key.
    let path = config_file("typo.toml", &good.replace("zeta = ", "zetta = "));
    let m = Discon::new()
        .call(&mut swap_at(0.0, 0.0), path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(m.contains("zetta"), "{m}");
    // A value the controller rejects.
    let path = config_file(
        "rate.toml",
        &good.replace("control_rate_hz = 1000", "control_rate_hz = 5"),
    );
    let m = Discon::new()
        .call(&mut swap_at(0.0, 0.0), path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(m.contains("control_rate_hz"), "{m}");
}

#[test]
fn call_period_other_than_control_rate_is_an_error() {
    let path = grc_file();
    let mut s = swap_at(0.0, 0.0);
    set(&mut s, record::COMM_INTERVAL, 0.002);
    let m = Discon::new()
        .call(&mut s, path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(
        m.contains("avrSWAP(3)") && m.contains("control_rate_hz = 1000"),
        "{m}"
    );
    // Also on a later step.
    let (mut d, path) = running();
    let mut s = swap_at(1.0, 0.0);
    set(&mut s, record::COMM_INTERVAL, 0.01);
    let m = d
        .call(&mut s, path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(m.contains("avrSWAP(3)"), "{m}");
    assert_finite_demand(&s);
}

#[test]
fn time_advancing_at_another_rate_is_an_error() {
    let (mut d, path) = running();
    let p = path.to_str().unwrap();
    d.call(&mut swap_at(1.0, 0.001), p).unwrap();
    d.call(&mut swap_at(1.0, 0.002), p).unwrap();
    // The host skips a period (calls at half the rate from here).
    let mut s = swap_at(1.0, 0.004);
    let m = d.call(&mut s, p).unwrap_err().to_string();
    assert!(m.contains("avrSWAP(2)") && m.contains("0.003"), "{m}");
    assert_finite_demand(&s);
}

#[test]
fn nan_or_negative_speed_is_an_error_with_a_finite_demand() {
    for (r, v, name) in [
        (record::GEN_SPEED, f32::NAN, "avrSWAP(20) generator speed"),
        (record::GEN_SPEED, -1.0, "avrSWAP(20) generator speed"),
        (
            record::GEN_SPEED,
            f32::INFINITY,
            "avrSWAP(20) generator speed",
        ),
        (record::ROTOR_SPEED, f32::NAN, "avrSWAP(21) rotor speed"),
        (record::ROTOR_SPEED, -0.5, "avrSWAP(21) rotor speed"),
        (
            record::GEN_TORQUE,
            f32::NAN,
            "avrSWAP(23) measured generator torque",
        ),
        (
            record::GEN_TORQUE,
            1e6,
            "avrSWAP(23) measured generator torque",
        ),
    ] {
        let (mut d, path) = running();
        let p = path.to_str().unwrap();
        // Some good steps first, so a demand exists.
        let mut last = f32::NAN;
        for k in 1..=20u8 {
            let mut s = swap_at(1.0, f32::from(k) * 0.001);
            d.call(&mut s, p).unwrap();
            last = get(&s, record::TORQUE_DEMAND);
        }
        let mut s = swap_at(1.0, 0.021);
        set(&mut s, r, v);
        let m = d.call(&mut s, p).unwrap_err().to_string();
        assert!(m.contains(name), "{m}");
        assert_eq!(
            get(&s, record::TORQUE_DEMAND).to_bits(),
            last.to_bits(),
            "the last demand is held"
        );
    }
}

#[test]
fn unsupported_status_is_an_error() {
    let (mut d, path) = running();
    let mut s = swap_at(-8.0, 0.0);
    let m = d
        .call(&mut s, path.to_str().unwrap())
        .unwrap_err()
        .to_string();
    assert!(m.contains("avrSWAP(1) = -8"), "{m}");
    assert_finite_demand(&s);
}

#[test]
fn final_call_ends_the_instance() {
    let (mut d, path) = running();
    let p = path.to_str().unwrap();
    d.call(&mut swap_at(1.0, 0.001), p).unwrap();
    d.call(&mut swap_at(-1.0, 0.002), p).unwrap();
    assert!(!d.is_running());
}

/// The exported symbol: aviFAIL and avcMSG (the only test here that touches the library's
/// global instance).
#[test]
fn ffi_reports_failure_in_avifail_and_avcmsg() {
    let mut s = swap_at(0.0, 0.0);
    set(&mut s, record::GEN_TORQUE, f32::NAN);
    let infile = CString::new("/nonexistent/discon.toml").unwrap();
    set(&mut s, record::INFILE_LEN, infile.as_bytes().len() as f32);
    set(&mut s, record::MSG_LEN, 64.0);
    let outname = CString::new("sim").unwrap();
    let mut msg = vec![b'x'; 100];
    let mut fail = 0;
    // SAFETY: every pointer is valid for the sizes avrSWAP(49) and (50) give.
    unsafe {
        DISCON(
            s.as_mut_ptr(),
            &mut fail,
            infile.as_ptr(),
            outname.as_ptr(),
            msg.as_mut_ptr().cast(),
        );
    }
    assert!(fail < 0, "aviFAIL = {fail}");
    let end = msg.iter().position(|&b| b == 0).expect("NUL-terminated");
    assert!(end < 64, "within avrSWAP(49) bytes: {end}");
    let text = String::from_utf8_lossy(&msg[..end]);
    assert!(
        text.contains("accINFILE `/nonexistent/discon.toml`"),
        "{text}"
    );
    assert_eq!(
        msg[64..],
        vec![b'x'; 36],
        "nothing written past avrSWAP(49)"
    );
    assert_eq!(get(&s, record::TORQUE_DEMAND).to_bits(), 0f32.to_bits());
    // Success clears aviFAIL and the message.
    let good = CString::new(grc_file().to_str().unwrap()).unwrap();
    let mut s = swap_at(0.0, 0.0);
    set(&mut s, record::MSG_LEN, 64.0);
    // SAFETY: as above (no avrSWAP(50): `good` is NUL-terminated).
    unsafe {
        DISCON(
            s.as_mut_ptr(),
            &mut fail,
            good.as_ptr(),
            outname.as_ptr(),
            msg.as_mut_ptr().cast(),
        );
    }
    assert_eq!(fail, 0, "{}", String::from_utf8_lossy(&msg));
    assert_eq!(msg[0], 0);
    assert_eq!(get(&s, record::TORQUE_DEMAND).to_bits(), 900f32.to_bits());
    assert_eq!(get(&s, record::GEN_CONTACTOR).to_bits(), 1f32.to_bits());
}
