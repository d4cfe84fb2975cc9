//! The binaries of other workspace packages that the HIL tests spawn, in one list, and the
//! executables cargo reports in its JSON messages.
//!
//! `cargo xtask hil` builds every [`Binary`] on the host and passes their paths to the tests in
//! the [`Binary::env_var`] variables; `system_tests::bins::locate` reads those variables, or
//! builds a missing binary itself with [`Binary::cargo_args`]. Both read cargo's
//! `--message-format=json` output with [`executables`] (the `cargo_metadata` crate's message
//! types, so neither hand-parses JSON). [`identity`] is the bit-identity check of a bus run
//! against the in-process run that both use.

pub mod identity;

use std::path::PathBuf;

use cargo_metadata::{Message, TargetKind};

/// A binary of another workspace package that the HIL tests run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Binary {
    /// `controller-node` (package `controller-node`): the controller on a SocketCAN bus.
    ControllerNode,
    /// `plant-emulator` (package `plant-emulator`): the plant, in-process or on SocketCAN.
    PlantEmulator,
    /// `canlog` (package `protocol`, feature `std`): the frame decode tool.
    Canlog,
    /// `qemu-slcan` (the firmware workspace `controller/firmware`, target
    /// `thumbv7em-none-eabihf`): the Cortex-M4F controller image for QEMU mps2-an386 that
    /// speaks SLCAN on its UART.
    QemuSlcan,
    /// `discon-node` (package `discon-host`): a DISCON library (ROSCO) on a SocketCAN bus.
    DisconNode,
}

impl Binary {
    /// Every binary, in a fixed order.
    pub const ALL: [Self; 5] = [
        Self::ControllerNode,
        Self::PlantEmulator,
        Self::Canlog,
        Self::QemuSlcan,
        Self::DisconNode,
    ];

    /// The executable's name (`controller-node`, `plant-emulator`, `canlog`, `qemu-slcan`,
    /// `discon-node`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Self::ControllerNode => "controller-node",
            Self::PlantEmulator => "plant-emulator",
            Self::Canlog => "canlog",
            Self::QemuSlcan => "qemu-slcan",
            Self::DisconNode => "discon-node",
        }
    }

    /// The environment variable that names a built executable: `HIL_CONTROLLER_NODE`,
    /// `HIL_PLANT_EMULATOR`, `HIL_CANLOG`, `HIL_QEMU_SLCAN`, `HIL_DISCON_NODE`.
    #[must_use]
    pub const fn env_var(self) -> &'static str {
        match self {
            Self::ControllerNode => "HIL_CONTROLLER_NODE",
            Self::PlantEmulator => "HIL_PLANT_EMULATOR",
            Self::Canlog => "HIL_CANLOG",
            Self::QemuSlcan => "HIL_QEMU_SLCAN",
            Self::DisconNode => "HIL_DISCON_NODE",
        }
    }

    /// The folder, relative to the workspace root, that cargo must run in to build it: the
    /// root, or `controller/firmware` for the image (its own workspace, whose
    /// `.cargo/config.toml`, read from the current folder, sets the ARM target and linker
    /// script).
    #[must_use]
    pub const fn dir(self) -> &'static str {
        match self {
            Self::ControllerNode | Self::PlantEmulator | Self::Canlog | Self::DisconNode => ".",
            Self::QemuSlcan => "controller/firmware",
        }
    }

    /// The cargo arguments after `build` that build it (without `--target-dir`).
    ///
    /// The host binaries use the workspace's `test` profile (optimised, with debug assertions
    /// and overflow checks): unoptimised, the emulator runs the plant far slower than the
    /// tests' time budget allows, and after `cargo test` these are the artifacts already built,
    /// so `cargo xtask ci` compiles the workspace once rather than again in `release`.
    #[must_use]
    pub fn cargo_args(self) -> Vec<&'static str> {
        const TEST_PROFILE: [&str; 2] = ["--profile", "test"];
        let mut args = match self {
            Self::ControllerNode => vec!["--package", "controller-node"],
            Self::PlantEmulator => vec!["--package", "plant-emulator"],
            Self::Canlog => vec!["--package", "protocol", "--features", "std"],
            // Optimised as `cargo xtask fil` builds it: the instruction budget is for release.
            Self::QemuSlcan => vec!["--release"],
            Self::DisconNode => vec!["--package", "discon-host"],
        };
        if self != Self::QemuSlcan {
            args.extend(TEST_PROFILE);
        }
        args.extend(["--bin", self.name()]);
        args
    }

    /// The index of `self` in [`Binary::ALL`].
    #[must_use]
    pub const fn index(self) -> usize {
        match self {
            Self::ControllerNode => 0,
            Self::PlantEmulator => 1,
            Self::Canlog => 2,
            Self::QemuSlcan => 3,
            Self::DisconNode => 4,
        }
    }
}

/// What a target's artifact is, as far as the HIL tooling cares.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A `[[bin]]` target.
    Bin,
    /// An integration test (`tests/*.rs`).
    Test,
    /// Anything else with an executable (a library's unit tests, a bench, an example).
    Other,
}

/// One artifact with an executable from cargo's JSON messages.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Artifact {
    /// The target's name (`plant-emulator`, `vcan_e2e`).
    pub name: String,
    /// The target's root source file.
    pub src_path: PathBuf,
    /// What kind of target it is.
    pub kind: Kind,
    /// The built executable.
    pub executable: PathBuf,
}

/// The artifacts with an executable in cargo's `--message-format=json` output (`stdout`).
/// Lines that are not cargo messages (a build script's output) are skipped.
#[must_use]
pub fn executables(stdout: &[u8]) -> Vec<Artifact> {
    Message::parse_stream(stdout)
        .filter_map(Result::ok)
        .filter_map(|message| match message {
            Message::CompilerArtifact(artifact) => {
                let executable = artifact.executable?;
                let kinds = &artifact.target.kind;
                let kind = if kinds.contains(&TargetKind::Bin) {
                    Kind::Bin
                } else if kinds.contains(&TargetKind::Test) {
                    Kind::Test
                } else {
                    Kind::Other
                };
                Some(Artifact {
                    name: artifact.target.name,
                    src_path: artifact.target.src_path.into_std_path_buf(),
                    kind,
                    executable: executable.into_std_path_buf(),
                })
            }
            _ => None,
        })
        .collect()
}

/// The executable of the bin target `name` in cargo's JSON output, if it built one.
#[must_use]
pub fn bin_executable(stdout: &[u8], name: &str) -> Option<PathBuf> {
    executables(stdout)
        .into_iter()
        .find(|a| a.kind == Kind::Bin && a.name == name)
        .map(|a| a.executable)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A `compiler-artifact` message as cargo 1.9x prints it, with `target` and `executable`
    /// filled in by the test.
    fn artifact_line(kind: &str, name: &str, src: &str, executable: &str) -> String {
        format!(
            r#"{{"reason":"compiler-artifact","package_id":"path+file:///w/tests#system-tests@0.1.0","manifest_path":"/w/tests/Cargo.toml","target":{{"kind":["{kind}"],"crate_types":["bin"],"name":"{name}","src_path":"{src}","edition":"2024","doc":false,"doctest":false,"test":true}},"profile":{{"opt_level":"3","debuginfo":0,"debug_assertions":false,"overflow_checks":false,"test":true}},"features":["vcan"],"filenames":["{executable}"],"executable":{executable_json},"fresh":false}}"#,
            executable_json = if executable.is_empty() {
                "null".to_owned()
            } else {
                format!("\"{executable}\"")
            }
        )
    }

    #[test]
    fn artifacts_with_executables_are_read_and_other_lines_skipped() {
        let text = [
            artifact_line(
                "test",
                "vcan_frames",
                "/w/tests/tests/vcan_frames.rs",
                "/t/debug/deps/vcan_frames-1a2b",
            ),
            artifact_line("lib", "protocol", "/w/protocol/src/lib.rs", ""),
            "a build script's line".to_owned(),
            artifact_line(
                "bin",
                "plant-emulator",
                "/w/plant-emulator/src/main.rs",
                "/t/release/plant-emulator",
            ),
            r#"{"reason":"build-finished","success":true}"#.to_owned(),
        ]
        .join("\n");
        let found = executables(text.as_bytes());
        assert_eq!(
            found,
            [
                Artifact {
                    name: "vcan_frames".to_owned(),
                    src_path: PathBuf::from("/w/tests/tests/vcan_frames.rs"),
                    kind: Kind::Test,
                    executable: PathBuf::from("/t/debug/deps/vcan_frames-1a2b"),
                },
                Artifact {
                    name: "plant-emulator".to_owned(),
                    src_path: PathBuf::from("/w/plant-emulator/src/main.rs"),
                    kind: Kind::Bin,
                    executable: PathBuf::from("/t/release/plant-emulator"),
                },
            ]
        );
        assert_eq!(
            bin_executable(text.as_bytes(), "plant-emulator"),
            Some(PathBuf::from("/t/release/plant-emulator"))
        );
        assert_eq!(bin_executable(text.as_bytes(), "vcan_frames"), None);
        assert_eq!(bin_executable(text.as_bytes(), "canlog"), None);
    }

    #[test]
    fn every_binary_builds_its_own_bin_and_has_its_own_variable() {
        for binary in Binary::ALL {
            let args = binary.cargo_args();
            assert_eq!(
                args.get(args.len() - 2..),
                Some(&["--bin", binary.name()][..]),
                "{args:?}"
            );
            assert!(binary.env_var().starts_with("HIL_"), "{}", binary.env_var());
            assert_eq!(Binary::ALL[binary.index()], binary);
        }
    }
}
