//! Running commands and timing steps: every step prints `==> <what>` when it starts and
//! `<== <seconds> s  <what>` when it ends; `cargo xtask ci` prints the top-level steps again
//! with their times and the total at the end ([`Timings`]).

use std::{
    env,
    path::{Path, PathBuf},
    process::Command,
    sync::{Mutex, PoisonError},
    time::{Duration, Instant},
};

use anyhow::{Context, Result, bail};

/// The workspace root (the parent of this crate's folder).
pub fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("xtask lives inside the workspace")
        .to_path_buf()
}

/// The workspace's cargo target folder: `CARGO_TARGET_DIR` when set (relative to the root),
/// else `target/` under the root.
pub fn target_dir() -> PathBuf {
    env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .map_or_else(|| root().join("target"), |p| root().join(p))
}

/// Steps finished so far: `(depth, title, wall time)`, in the order they ended.
static FINISHED: Mutex<Vec<(usize, String, Duration)>> = Mutex::new(Vec::new());
/// How many steps are running now (a step inside a step has depth 1, and so on).
static DEPTH: Mutex<usize> = Mutex::new(0);

/// Runs `body` as the step `title`: prints `==> title`, then `<== seconds  title` with its wall
/// time when it ends (also when it fails), and records it for [`Timings::report`].
pub fn step<T>(title: &str, body: impl FnOnce() -> Result<T>) -> Result<T> {
    println!("\n==> {title}");
    let depth = {
        let mut depth = DEPTH.lock().unwrap_or_else(PoisonError::into_inner);
        *depth += 1;
        *depth - 1
    };
    let started = Instant::now();
    let result = body();
    let took = started.elapsed();
    *DEPTH.lock().unwrap_or_else(PoisonError::into_inner) -= 1;
    let verdict = if result.is_ok() { "" } else { " (failed)" };
    println!("<== {:.1} s  {title}{verdict}", took.as_secs_f64());
    FINISHED
        .lock()
        .unwrap_or_else(PoisonError::into_inner)
        .push((depth, title.to_owned(), took));
    result
}

/// Runs a command in the workspace root as a [`step`]; fails when it fails.
pub fn run(program: &str, args: &[&str]) -> Result<()> {
    run_in(&root(), program, args)
}

/// Runs a command in `dir` as a [`step`] (titled with the command line); fails when it fails.
pub fn run_in(dir: &Path, program: &str, args: &[&str]) -> Result<()> {
    run_in_with_env(dir, program, args, &[])
}

/// [`run`] with the variables `env` added to the command's environment (the title shows their
/// names).
pub fn run_with_env(program: &str, args: &[&str], env: &[(&str, PathBuf)]) -> Result<()> {
    run_in_with_env(&root(), program, args, env)
}

/// [`run_in`] with the variables `env` added to the command's environment.
fn run_in_with_env(
    dir: &Path,
    program: &str,
    args: &[&str],
    env: &[(&str, PathBuf)],
) -> Result<()> {
    let mut title = format!("{program} {}", args.join(" "));
    if !env.is_empty() {
        let names: Vec<&str> = env.iter().map(|(k, _)| *k).collect();
        title = format!("{title} (with {})", names.join(", "));
    }
    if dir != root() {
        title = format!("(in {}) {title}", dir.display());
    }
    step(&title, || {
        let status = Command::new(program)
            .args(args)
            .envs(env.iter().map(|(k, v)| (k, v)))
            .current_dir(dir)
            .status()
            .with_context(|| format!("could not start `{program}`"))?;
        if !status.success() {
            bail!("`{program} {}` failed ({status})", args.join(" "));
        }
        Ok(())
    })
}

/// Output of a command, or `None` when it cannot be started or fails.
pub fn output(program: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(program).args(args).output().ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// The step times of one run, printed at its end.
pub struct Timings {
    started: Instant,
}

impl Timings {
    /// Starts the clock of a run.
    pub fn start() -> Self {
        Self {
            started: Instant::now(),
        }
    }

    /// The top-level steps finished since [`Timings::start`] with their wall times, and the
    /// total wall time of the run.
    pub fn report(&self) -> String {
        let finished = FINISHED.lock().unwrap_or_else(PoisonError::into_inner);
        let mut s = String::from("step times (wall clock):\n");
        for (_, title, took) in finished.iter().filter(|(depth, _, _)| *depth == 0) {
            s.push_str(&format!("{:>8.1} s  {title}\n", took.as_secs_f64()));
        }
        s.push_str(&format!(
            "{:>8.1} s  total\n",
            self.started.elapsed().as_secs_f64()
        ));
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_step_is_timed_and_recorded_with_its_depth() {
        let timings = Timings::start();
        let value = step("outer step", || {
            step("inner step", || Ok(()))?;
            Ok(7)
        })
        .unwrap();
        assert_eq!(value, 7);
        let failed = step("failing step", || -> Result<()> { bail!("no") });
        assert!(failed.is_err());
        let report = timings.report();
        assert!(report.contains(" s  outer step\n"), "report:\n{report}");
        assert!(report.contains(" s  failing step\n"), "report:\n{report}");
        assert!(!report.contains("inner step"), "report:\n{report}");
        assert!(report.ends_with(" s  total\n"), "report:\n{report}");
    }
}
