//! The HIL pair as the tests run it: `plant-emulator` and `controller-node` as real processes
//! on SocketCAN (optionally with `can-fault-proxy` between them), their statistics and metrics
//! JSON, and the torque-step bound the plant must respect.
//!
//! ```text
//! plant-emulator run SCEN --can vcan0 --mode lockstep --out DIR     (metrics.json "bus")
//!        vcan0  [ <-> can-fault-proxy --a vcan0 --b vcan1 <-> vcan1 ]
//! controller-node --can vcan0|vcan1 --config CTRL.toml --stats FILE (stats JSON)
//! ```
//!
//! Every file goes to a [`scratch::fresh_dir`] (the VM's host file system is read-only).

use std::{
    path::{Path, PathBuf},
    time::Duration,
};

use serde_json::Value;

use crate::{
    HilError,
    bins::{self, Binary},
    json,
    process::{Exit, Process},
};

/// How long a process may take to print its ready line, or to stop after SIGTERM (the VM
/// runs without KVM, several times slower than the host).
pub const START_TIMEOUT: Duration = Duration::from_secs(60);

/// How long a whole emulator run of the HIL tests may take before it counts as hung.
pub const RUN_TIMEOUT: Duration = Duration::from_secs(240);

/// One wire step of a torque on the bus (protocol: N·m × 2 in an `i16`), N·m.
pub const TORQUE_LSB_NM: f64 = 0.5;

/// The scenario file `plant-emulator/scenarios/<name>.toml`.
#[must_use]
pub fn scenario(name: &str) -> PathBuf {
    bins::workspace_root()
        .join("plant-emulator/scenarios")
        .join(format!("{name}.toml"))
}

/// The binary `binary` (its `HIL_*` variable, or built with cargo under the target folder's
/// `tmp/`, which is `CARGO_TARGET_TMPDIR`: the running test executable is
/// `<target>/<profile>/deps/<name>`).
///
/// # Errors
/// As [`bins::locate`].
pub fn binary(binary: Binary) -> Result<PathBuf, HilError> {
    let exe = std::env::current_exe().map_err(|source| HilError::Pipe {
        program: "the running test executable".to_owned(),
        source,
    })?;
    let target = exe.ancestors().nth(3).unwrap_or(Path::new("target"));
    bins::locate(binary, &target.join("tmp"))
}

/// `plant-emulator controller-config SCENARIO --controller CONTROLLER -o OUT`: writes the
/// controller configuration the emulator's in-process run uses and returns it, loaded back
/// with `controller_config::ConfigFile`.
///
/// # Errors
/// [`HilError::Failed`] when the emulator fails, [`HilError::Json`] when the file does not
/// load.
pub fn controller_config(
    scenario: &Path,
    controller: &str,
    out: &Path,
) -> Result<controller::Config, HilError> {
    let emulator = binary(Binary::PlantEmulator)?;
    let args = [
        "controller-config".as_ref(),
        scenario.as_os_str(),
        "--controller".as_ref(),
        controller.as_ref(),
        "-o".as_ref(),
        out.as_os_str(),
    ];
    Process::spawn(&emulator, args, "plant-emulator")?
        .wait(START_TIMEOUT)?
        .success()?;
    controller_config::ConfigFile::load(out).map_err(|e| HilError::Json {
        path: out.display().to_string(),
        reason: e.to_string(),
    })
}

/// The largest torque-reference step the plant may see from one control period to the next
/// under `config`: the rate limit times the period, plus one wire LSB for rounding the
/// reference to the wire (|round(2a) − round(2b)| / 2 ≤ |a − b| + ½), plus one LSB for the
/// measured torque a (re)started controller's rate limit starts from (the plant's torque is
/// rounded to the wire, ½ LSB at most, and follows the held reference within the remaining ½
/// once the converter lag has settled).
#[must_use]
pub fn torque_step_bound_nm(config: &controller::Config) -> f64 {
    let rate_nm_s: f64 = config.torque.max_rate_nm_per_s.to_num();
    rate_nm_s / f64::from(config.control_rate_hz) + 2.0 * TORQUE_LSB_NM
}

/// A JSON file a process wrote, with readers that name the file and field on error.
#[derive(Debug, Clone)]
pub struct JsonFile {
    /// The parsed document.
    pub value: Value,
    /// Where it was read from.
    pub path: PathBuf,
}

impl JsonFile {
    /// Reads `path`.
    ///
    /// # Errors
    /// [`HilError::Json`].
    pub fn read(path: &Path) -> Result<Self, HilError> {
        Ok(Self {
            value: json::read(path)?,
            path: path.to_owned(),
        })
    }

    /// The unsigned integer at `pointer`.
    ///
    /// # Errors
    /// [`HilError::Json`] naming the pointer.
    pub fn u64(&self, pointer: &str) -> Result<u64, HilError> {
        json::u64_at(&self.value, pointer, &self.path)
    }

    /// The number at `pointer`.
    ///
    /// # Errors
    /// [`HilError::Json`] naming the pointer.
    pub fn f64(&self, pointer: &str) -> Result<f64, HilError> {
        json::f64_at(&self.value, pointer, &self.path)
    }

    /// The string at `pointer`.
    ///
    /// # Errors
    /// [`HilError::Json`] naming the pointer.
    pub fn str(&self, pointer: &str) -> Result<&str, HilError> {
        json::at(&self.value, pointer, &self.path, "string", Value::as_str)
    }

    /// The boolean at `pointer`.
    ///
    /// # Errors
    /// [`HilError::Json`] naming the pointer.
    pub fn bool(&self, pointer: &str) -> Result<bool, HilError> {
        json::at(&self.value, pointer, &self.path, "boolean", Value::as_bool)
    }
}

/// The set-up every HIL run of the pair repeats: a fresh scratch folder, the const9 scenario,
/// the controller configuration the in-process run uses (written to `ctrl.toml` there), its
/// torque-step bound and pre-roll, and the emulator's lock-step arguments with its own
/// `candump -L` log (`bus.candump`).
///
/// ```no_run
/// # fn main() -> Result<(), system_tests::HilError> {
/// use system_tests::rig::Rig;
/// let rig = Rig::new("hil-example", "vic")?;
/// let node = rig.start_node("vcan0", Some(5000.0), "node.json")?;
/// let emulator = rig.start_emulator("vcan0", "1", "5000", &[])?;
/// let (_, metrics) = emulator.finish()?;
/// let stats = node.stop()?;
/// # Ok(()) }
/// ```
#[derive(Debug, Clone)]
pub struct Rig {
    /// The run's scratch folder.
    pub dir: PathBuf,
    /// The scenario file.
    pub scenario: PathBuf,
    /// The strategy name both sides run (`none`, `sdc`, `vic`).
    pub controller: String,
    /// The controller configuration file (`<dir>/ctrl.toml`).
    pub config_path: PathBuf,
    /// The configuration it holds.
    pub config: controller::Config,
    /// [`torque_step_bound_nm`] of the configuration.
    pub bound_nm: f64,
    /// The controller's pre-roll in periods (measurements before the traced run starts).
    pub preroll: usize,
}

impl Rig {
    /// The rig of scenario const9 with `controller`, in a fresh folder `name`.
    ///
    /// # Errors
    /// As [`scratch::fresh_dir`] and [`controller_config`].
    pub fn new(name: &str, controller: &str) -> Result<Self, HilError> {
        let dir = crate::scratch::fresh_dir(name)?;
        let scenario = scenario("const9");
        let config_path = dir.join("ctrl.toml");
        let config = controller_config(&scenario, controller, &config_path)?;
        Ok(Self {
            bound_nm: torque_step_bound_nm(&config),
            preroll: plant_emulator::closed_loop::preroll_periods(&config),
            dir,
            scenario,
            controller: controller.to_owned(),
            config_path,
            config,
        })
    }

    /// The emulator's `candump -L` log (`<dir>/bus.candump`).
    #[must_use]
    pub fn log(&self) -> PathBuf {
        self.dir.join("bus.candump")
    }

    /// The emulator's output folder (`<dir>/out`).
    #[must_use]
    pub fn out(&self) -> PathBuf {
        self.dir.join("out")
    }

    /// [`ControllerNode::start`] on `iface` with the rig's configuration, statistics to `<dir>/stats`.
    ///
    /// # Errors
    /// As [`ControllerNode::start`].
    pub fn start_node(
        &self,
        iface: &str,
        missing_after_ms: Option<f64>,
        stats: &str,
    ) -> Result<ControllerNode, HilError> {
        ControllerNode::start(
            iface,
            &self.config_path,
            missing_after_ms,
            &self.dir.join(stats),
        )
    }

    /// [`Emulator::start`] on `iface` in lock step for `duration_s` with the reference
    /// time-out `reference_timeout_ms`, logging to [`Rig::log`], then `extra` arguments.
    ///
    /// # Errors
    /// As [`Emulator::start`].
    pub fn start_emulator(
        &self,
        iface: &str,
        duration_s: &str,
        reference_timeout_ms: &str,
        extra: &[&str],
    ) -> Result<Emulator, HilError> {
        let mut args = vec!["--reference-timeout-ms", reference_timeout_ms];
        args.extend_from_slice(extra);
        self.start_emulator_in(iface, "lockstep", duration_s, &args)
    }

    /// [`Emulator::start`] on `iface` with `--mode MODE` (`lockstep`, `realtime`) for
    /// `duration_s`, logging to [`Rig::log`], then `extra` arguments.
    ///
    /// # Errors
    /// As [`Emulator::start`].
    pub fn start_emulator_in(
        &self,
        iface: &str,
        mode: &str,
        duration_s: &str,
        extra: &[&str],
    ) -> Result<Emulator, HilError> {
        let log = self.log().display().to_string();
        let mut args = vec![
            "--mode",
            mode,
            "--duration",
            duration_s,
            "--candump-log",
            &log,
        ];
        args.extend_from_slice(extra);
        Emulator::start(&self.scenario, &self.controller, iface, &self.out(), &args)
    }

    /// [`DisconNode::start`] on `iface` with `library` and its `infile`, its outputs named
    /// `<dir>/discon`.
    ///
    /// # Errors
    /// As [`DisconNode::start`].
    pub fn start_discon_node(
        &self,
        iface: &str,
        library: &Path,
        infile: &Path,
    ) -> Result<DisconNode, HilError> {
        DisconNode::start(iface, library, infile, &self.dir.join("discon"))
    }
}

/// A running `discon-node`: a DISCON library (ROSCO, or this project's own) behind the
/// protocol as a CAN node.
pub struct DisconNode {
    process: Process,
}

impl DisconNode {
    /// Starts `discon-node --can IFACE --discon LIBRARY --discon-infile INFILE --outname
    /// OUTNAME` and waits for its ready line.
    ///
    /// # Errors
    /// As [`Process::spawn`] and [`Process::wait_for_prefix`].
    pub fn start(
        iface: &str,
        library: &Path,
        infile: &Path,
        outname: &Path,
    ) -> Result<Self, HilError> {
        let node = binary(Binary::DisconNode)?;
        let args: Vec<String> = vec![
            "--can".into(),
            iface.into(),
            "--discon".into(),
            library.display().to_string(),
            "--discon-infile".into(),
            infile.display().to_string(),
            "--outname".into(),
            outname.display().to_string(),
        ];
        let mut process = Process::spawn(&node, &args, "discon-node")?;
        process.wait_for_prefix(&format!("discon-node: ready on {iface}"), START_TIMEOUT)?;
        Ok(Self { process })
    }

    /// SIGTERM, exit 0 expected; its exit (the counters are on stderr).
    ///
    /// # Errors
    /// [`HilError::Failed`] on a non-zero exit.
    pub fn stop(self) -> Result<Exit, HilError> {
        self.process.terminate(START_TIMEOUT)?.success()
    }
}

/// A running `controller-node`.
pub struct ControllerNode {
    process: Process,
    stats: PathBuf,
}

/// The arguments `--can IFACE --config CONFIG --stats STATS` that every start of
/// `controller-node` in the tests begins with.
pub fn node_args(iface: &str, config: &Path, stats: &Path) -> Vec<String> {
    vec![
        "--can".into(),
        iface.into(),
        "--config".into(),
        config.display().to_string(),
        "--stats".into(),
        stats.display().to_string(),
    ]
}

impl ControllerNode {
    /// Starts `controller-node --can IFACE --config CONFIG --stats STATS
    /// [--missing-after-ms MS]` and waits for its ready line.
    ///
    /// # Errors
    /// As [`Process::spawn`] and [`Process::wait_for_prefix`].
    pub fn start(
        iface: &str,
        config: &Path,
        missing_after_ms: Option<f64>,
        stats: &Path,
    ) -> Result<Self, HilError> {
        let ms = missing_after_ms.map(|ms| ms.to_string());
        let extra: Vec<&str> = ms
            .as_deref()
            .map(|ms| vec!["--missing-after-ms", ms])
            .unwrap_or_default();
        Self::start_with(iface, config, stats, &extra)
    }

    /// Starts `controller-node --can IFACE --config CONFIG --stats STATS EXTRA...` and waits
    /// for its ready line, exactly `controller-node: ready on IFACE`.
    ///
    /// # Errors
    /// As [`Process::spawn`] and [`Process::wait_for_prefix`].
    pub fn start_with(
        iface: &str,
        config: &Path,
        stats: &Path,
        extra: &[&str],
    ) -> Result<Self, HilError> {
        let node = binary(Binary::ControllerNode)?;
        let mut args = node_args(iface, config, stats);
        args.extend(extra.iter().map(|a| (*a).to_owned()));
        let mut process = Process::spawn(&node, &args, "controller-node")?;
        // The whole line: the node names the interface it opened and nothing else.
        let ready = format!("controller-node: ready on {iface}");
        process.wait_for_line(&format!("`{ready}`"), START_TIMEOUT, |line| line == ready)?;
        Ok(Self {
            process,
            stats: stats.to_owned(),
        })
    }

    /// SIGTERM, exit 0 expected, and the statistics JSON it wrote.
    ///
    /// # Errors
    /// [`HilError::Failed`] on a non-zero exit, [`HilError::Json`] on a missing file.
    pub fn stop(self) -> Result<JsonFile, HilError> {
        Ok(self.terminate()?.1)
    }

    /// SIGTERM, exit 0 expected: its exit (stderr holds the `stopped` line) and the
    /// statistics JSON it wrote.
    ///
    /// # Errors
    /// As [`ControllerNode::stop`].
    pub fn terminate(self) -> Result<(Exit, JsonFile), HilError> {
        let exit = self.process.terminate(START_TIMEOUT)?.success()?;
        Ok((exit, JsonFile::read(&self.stats)?))
    }

    /// SIGKILL (`kill -9`): no statistics are written.
    ///
    /// # Errors
    /// As [`Process::kill`].
    pub fn kill(self) -> Result<Exit, HilError> {
        self.process.kill()
    }
}

/// A running `plant-emulator run ... --can IFACE`.
pub struct Emulator {
    process: Process,
    out: PathBuf,
}

impl Emulator {
    /// Starts `plant-emulator run SCENARIO --controller CONTROLLER --can IFACE --out OUT
    /// --no-plots EXTRA...` and waits for `plant-emulator: running on IFACE`.
    ///
    /// # Errors
    /// As [`Process::spawn`] and [`Process::wait_for_prefix`].
    pub fn start(
        scenario: &Path,
        controller: &str,
        iface: &str,
        out: &Path,
        extra: &[&str],
    ) -> Result<Self, HilError> {
        let emulator = binary(Binary::PlantEmulator)?;
        let mut args: Vec<String> = vec![
            "run".into(),
            scenario.display().to_string(),
            "--controller".into(),
            controller.into(),
            "--can".into(),
            iface.into(),
            "--out".into(),
            out.display().to_string(),
            "--no-plots".into(),
        ];
        args.extend(extra.iter().map(|a| (*a).to_owned()));
        let mut process = Process::spawn(&emulator, &args, "plant-emulator")?;
        process.wait_for_prefix(
            &format!("plant-emulator: running on {iface}"),
            START_TIMEOUT,
        )?;
        Ok(Self {
            process,
            out: out.to_owned(),
        })
    }

    /// Waits for the run to end by itself (exit 0 expected) and returns its metrics JSON.
    ///
    /// # Errors
    /// [`HilError::NoReadyLine`] when it runs past [`RUN_TIMEOUT`], [`HilError::Failed`] on a
    /// non-zero exit, [`HilError::Json`] on a missing file.
    pub fn finish(self) -> Result<(Exit, JsonFile), HilError> {
        let exit = self.process.wait(RUN_TIMEOUT)?.success()?;
        let metrics = JsonFile::read(&self.out.join("metrics.json"))?;
        Ok((exit, metrics))
    }
}

/// The CAN-id keys of the proxy's per-id statistics and of the node's frames: the measurement
/// (plant → controller) and the torque reference (controller → plant), as 3 hex digits.
#[must_use]
pub fn id_key(id: protocol::MessageId) -> String {
    match id.id() {
        embedded_can::Id::Standard(s) => format!("{:03X}", s.as_raw()),
        embedded_can::Id::Extended(e) => format!("{:08X}", e.as_raw()),
    }
}

/// Every frame of a `candump -L` log (the emulator's `--candump-log`), decoded: in log order,
/// `Ok` for a protocol message, `Err` for a frame the decoder rejects.
///
/// # Errors
/// [`HilError::Json`] (naming the file and line) when the file cannot be read or a line is not
/// a `candump -L` line.
pub fn read_candump(
    path: &Path,
) -> Result<Vec<Result<protocol::Message, protocol::DecodeError>>, HilError> {
    let error = |reason: String| HilError::Json {
        path: path.display().to_string(),
        reason,
    };
    let text = std::fs::read_to_string(path).map_err(|e| error(e.to_string()))?;
    let mut out = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let logged = protocol::candump::parse_line(line)
            .map_err(|e| error(format!("line {}: {e:?}: {line:?}", i + 1)))?;
        let frame = match logged.kind {
            protocol::candump::FrameKind::Data => {
                <protocol::ClassicFrame as embedded_can::Frame>::new(logged.id, &logged.data)
            }
            protocol::candump::FrameKind::Remote { dlc } => {
                <protocol::ClassicFrame as embedded_can::Frame>::new_remote(
                    logged.id,
                    usize::from(dlc.unwrap_or(0)),
                )
            }
            protocol::candump::FrameKind::Fd { .. } => None,
        }
        .ok_or_else(|| error(format!("line {}: not a classic CAN frame: {line:?}", i + 1)))?;
        out.push(protocol::Message::from_frame(&frame));
    }
    Ok(out)
}

/// For each of the last `n` measurements of `log`: whether the next torque reference before
/// the following measurement echoes its `seq`. Returns how many were answered so.
#[must_use]
pub fn answered_among_last(
    log: &[Result<protocol::Message, protocol::DecodeError>],
    n: usize,
) -> usize {
    use protocol::Message;
    let positions: Vec<usize> = log
        .iter()
        .enumerate()
        .filter_map(|(i, m)| matches!(m, Ok(Message::Measurement(_))).then_some(i))
        .collect();
    let tail = &positions[positions.len().saturating_sub(n)..];
    tail.iter()
        .enumerate()
        .filter(|&(j, &at)| {
            let Ok(Message::Measurement(m)) = &log[at] else {
                return false;
            };
            let end = tail.get(j + 1).copied().unwrap_or(log.len());
            log[at + 1..end]
                .iter()
                .any(|f| matches!(f, Ok(Message::TorqueReference(r)) if r.echo_seq == m.seq))
        })
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_grc_step_bound_is_30_nm_per_period_plus_two_wire_steps() {
        let bound = torque_step_bound_nm(&controller::Config::GRC);
        assert!((bound - 31.0).abs() < 1e-12, "{bound}");
    }

    #[test]
    fn measurement_and_reference_ids_have_their_candump_keys() {
        assert_eq!(id_key(protocol::Measurement::ID), "110");
        assert_eq!(id_key(protocol::TorqueReference::ID), "100");
    }

    #[test]
    fn answers_are_matched_to_their_measurements() {
        use protocol::{Measurement, Message, TorqueReference};
        let m = |seq| {
            Ok(Message::Measurement(Measurement {
                seq,
                ..Measurement::default()
            }))
        };
        let r = |echo_seq| {
            Ok(Message::TorqueReference(TorqueReference {
                echo_seq,
                torque_ref_raw: 0,
                torque_comp_raw: 0,
                status: protocol::Status::default(),
                alive: protocol::AliveCounter::ZERO,
            }))
        };
        // 1 answered, 2 unanswered, 3 answered late by a stale echo only, 4 answered.
        let log = vec![m(1), r(1), m(2), m(3), r(2), m(4), r(4)];
        assert_eq!(answered_among_last(&log, 4), 2);
        assert_eq!(answered_among_last(&log, 1), 1);
        assert_eq!(answered_among_last(&log, 100), 2);
        assert_eq!(answered_among_last(&[], 3), 0);
    }

    #[test]
    fn the_shipped_scenarios_are_found() {
        for name in ["const9", "sweep", "dwell"] {
            assert!(scenario(name).is_file(), "{}", scenario(name).display());
        }
    }
}
