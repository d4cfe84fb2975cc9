//! Disassembly checks of the control-loop image (`llvm-objdump`): no reachable panic call
//! site (for the error message of the link-time check) and no floating point on the control
//! path.

use std::{path::Path, process::Command};

use anyhow::{Context, Result, bail};

use super::PANIC_CHECK_IMAGE;
use crate::cmd::step;

/// Addresses of calls into panic machinery in an `llvm-objdump -d` listing: `bl`/`b.w` whose
/// target symbol names a panic (`core::panicking::*`, `rust_begin_unwind`, `*panic*`).
pub fn panic_call_sites(disassembly: &str) -> Vec<String> {
    let is_panic = |symbol: &str| symbol.contains("panic") || symbol.contains("rust_begin_unwind");
    let mut inside_panic_machinery = false;
    disassembly
        .lines()
        .filter_map(|line| {
            if let Some(label) = line.strip_suffix(">:") {
                // A function label such as `000025da <core::panicking::panic_fmt>:`.
                inside_panic_machinery = is_panic(label);
                return None;
            }
            if inside_panic_machinery {
                return None;
            }
            let (addr, rest) = line.trim_start().split_once(':')?;
            let mut words = rest.split_whitespace();
            let mnemonic = words.next()?;
            let is_call = ["bl", "b", "b.w", "blx"].contains(&mnemonic);
            let target = rest.split_once('<')?.1;
            (is_call && is_panic(target) && u64::from_str_radix(addr, 16).is_ok())
                .then(|| format!("0x{addr}"))
        })
        .collect()
}

/// The function of the `control-loop` image whose call graph is the periodic control path
/// (`control_period` in `src/bin/control_loop.rs`, kept out of line for this check).
const CONTROL_PATH_ROOT: [&str; 2] = ["control_loop::", "control_period"];

/// Soft-float helpers of compiler-builtins / the ARM EABI: calling one is floating point too.
const SOFT_FLOAT_PREFIXES: [&str; 8] = [
    "__aeabi_f",
    "__aeabi_d",
    "__aeabi_i2",
    "__aeabi_ui2",
    "__aeabi_l2",
    "__aeabi_ul2",
    "compiler_builtins::float",
    "libm::",
];

/// One function of an `llvm-objdump -d --demangle` listing: its label, start address and
/// instruction lines. ARM mapping symbols (`$t` code, `$d` literal pools) do not start a
/// function: their lines belong to the function before them (so a function whose own label the
/// listing shows as `$t` is checked as part of its predecessor: a superset, never less).
struct Function<'a> {
    label: &'a str,
    start: u64,
    lines: Vec<&'a str>,
}

/// Splits a listing into functions (`ADDR <label>:` headers).
fn functions(disassembly: &str) -> Vec<Function<'_>> {
    let mut out: Vec<Function<'_>> = Vec::new();
    for line in disassembly.lines() {
        if let Some(head) = line.strip_suffix(">:")
            && let Some((addr, label)) = head.split_once(" <")
            && let Ok(start) = u64::from_str_radix(addr.trim(), 16)
        {
            if !label.starts_with('$') || out.is_empty() {
                out.push(Function {
                    label,
                    start,
                    lines: Vec::new(),
                });
            }
        } else if let Some(f) = out.last_mut()
            && line.trim_start().split_once(':').is_some()
        {
            f.lines.push(line);
        }
    }
    out
}

/// Mnemonic and operands of an instruction line `  ADDR:  \tMNEMONIC\tOPERANDS`.
fn instruction(line: &str) -> Option<(&str, &str)> {
    let (_, rest) = line.trim_start().split_once(':')?;
    let rest = rest.trim_start();
    let (mnemonic, operands) = rest.split_once(char::is_whitespace).unwrap_or((rest, ""));
    Some((mnemonic, operands.trim()))
}

/// Checks that the control path never uses floating point: from the function whose label
/// contains every word of `root`, follows every branch by its target address (`bl`, `b`, `b.w`,
/// conditional branches; a target inside another function pulls that function in) and returns
/// the offending lines: any FPU instruction (every ARMv7E-M FPU mnemonic starts with `v`:
/// `vadd.f32`, `vldr`, `vmov`, `vcvt`, `vpush`, ...), any reached soft-float helper, and any
/// indirect call (`blx rN`, `bx rN` other than `bx lr`), which this inspection cannot follow.
/// Fails when the root is not in the listing.
pub fn control_path_float_use(disassembly: &str, root: &[&str]) -> Result<Vec<String>> {
    let funcs = functions(disassembly);
    // `funcs` is in address order (the listing is); the function holding `addr`.
    let holding = |addr: u64| funcs.iter().rposition(|f| f.start <= addr);
    let start = funcs
        .iter()
        .position(|f| root.iter().all(|w| f.label.contains(w)))
        .with_context(|| format!("no function matching {root:?} in the listing"))?;
    let mut seen = vec![false; funcs.len()];
    let mut todo = vec![start];
    let mut bad = Vec::new();
    while let Some(i) = todo.pop() {
        if std::mem::replace(&mut seen[i], true) {
            continue;
        }
        let f = &funcs[i];
        if SOFT_FLOAT_PREFIXES.iter().any(|p| f.label.contains(p)) {
            bad.push(format!("soft-float routine reached: {}", f.label));
            continue;
        }
        for line in &f.lines {
            let Some((mnemonic, operands)) = instruction(line) else {
                continue;
            };
            if mnemonic.starts_with('v') {
                bad.push(format!("{}: {}", f.label, line.trim()));
                continue;
            }
            let base = mnemonic.split('.').next().unwrap_or(mnemonic);
            let is_branch = base == "b"
                || base == "bl"
                || base == "blx"
                || base == "bx"
                || base == "cbz"
                || base == "cbnz"
                || (base.len() == 3
                    && base.starts_with('b')
                    && !["bic", "bfc", "bfi"].contains(&base));
            if !is_branch {
                continue;
            }
            let target = operands
                .split(|c: char| c == ',' || c.is_whitespace())
                .find_map(|w| w.strip_prefix("0x"))
                .and_then(|hex| u64::from_str_radix(hex, 16).ok());
            match target {
                Some(addr) => {
                    if let Some(j) = holding(addr) {
                        todo.push(j);
                    }
                }
                None if base == "bx" && operands == "lr" => {}
                None if base == "blx" || base == "bx" => {
                    bad.push(format!("indirect call in {}: {}", f.label, line.trim()));
                }
                None => {}
            }
        }
    }
    Ok(bad)
}

/// Disassembles the `control-loop` image and fails when its control path uses floating point
/// (see [`control_path_float_use`]).
pub fn check_no_float(elf: &Path) -> Result<()> {
    let elf_text = elf.to_string_lossy().into_owned();
    let title =
        format!("llvm-objdump -d --demangle {elf_text}: no floating point on the control path");
    step(&title, || no_float_in(&elf_text))
}

/// The body of [`check_no_float`] for the ELF at `elf_text`.
fn no_float_in(elf_text: &str) -> Result<()> {
    let dis = Command::new("llvm-objdump")
        .args(["-d", "--demangle", "--no-show-raw-insn", elf_text])
        .output()
        .context("could not start llvm-objdump (Debian package `llvm`)")?;
    if !dis.status.success() {
        bail!("llvm-objdump failed on {elf_text}");
    }
    let bad = control_path_float_use(&String::from_utf8_lossy(&dis.stdout), &CONTROL_PATH_ROOT)?;
    if !bad.is_empty() {
        bail!(
            "the control path uses floating point ({} sites):\n{}",
            bad.len(),
            bad.join("\n")
        );
    }
    println!(
        "control path (control_period and its callees): no FPU instruction, no soft-float call"
    );
    Ok(())
}

/// Links the control-loop image once more with the undefined symbol defined, then lists where it
/// calls into panic machinery (`llvm-objdump`) and the source chains of those calls
/// (`llvm-addr2line -i`). Only for the error message; the image is removed afterwards.
pub fn explain_panics(firmware: &Path, elf: &Path) -> Result<String> {
    let status = Command::new("cargo")
        .args([
            "rustc",
            "--release",
            "--quiet",
            "--bin",
            PANIC_CHECK_IMAGE,
            "--",
        ])
        .args(["-C", "link-arg=--defsym=control_path_can_panic=0"])
        .current_dir(firmware)
        .status()
        .context("could not start cargo")?;
    if !status.success() {
        bail!("the diagnostic link failed too ({status})");
    }
    let elf_text = elf.to_string_lossy().into_owned();
    let dis = Command::new("llvm-objdump")
        .args(["-d", "--demangle", "--no-show-raw-insn", &elf_text])
        .output()
        .context("could not start llvm-objdump")?;
    let sites = panic_call_sites(&String::from_utf8_lossy(&dis.stdout));
    let mut args = vec!["-f", "-i", "-C", "-e", &elf_text];
    args.extend(sites.iter().map(String::as_str));
    let chains = Command::new("llvm-addr2line")
        .args(&args)
        .output()
        .context("could not start llvm-addr2line")?;
    std::fs::remove_file(elf).ok();
    Ok(format!(
        "call sites: {}\n{}",
        sites.join(" "),
        String::from_utf8_lossy(&chains.stdout)
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn panic_call_sites_are_found_in_a_listing() {
        let listing = "00001234 <foo>:\n    17de:      \tbl\t0x25da <core::panicking::panic_fmt> @ imm = #3576\n\
                       17e2:      \tbl\t0x478 <firmware::main> @ imm = #-4984\n\
                       17e6:      \tb.w\t0x2600 <rust_begin_unwind> @ imm = #1\n\
                       17ea:      \tldr\tr0, [pc, #4] <panic_table>\n\
                       000025da <core::panicking::panic_fmt>:\n\
                       25de:      \tbl\t0x2600 <rust_begin_unwind> @ imm = #1\n";
        assert_eq!(panic_call_sites(listing), ["0x17de", "0x17e6"]);
        assert!(panic_call_sites("    10: \tbl\t0x20 <main>\n").is_empty());
    }

    #[test]
    fn float_use_on_the_control_path_is_found_and_startup_floats_are_not() {
        let listing = "\
00000100 <main>:
     100:      \tvmov\td0, r0, r1
     104:      \tbl\t0x200 <firmware::control_path::ControlPath::period::h1>
00000200 <firmware::control_path::ControlPath::period::h1>:
     200:      \tpush\t{r4, lr}
     202:      \tbl\t0x300 <controller::Controller::step::h2>
     206:      \tbeq\t0x202 <firmware::control_path::ControlPath::period::h1+0x2>
     208:      \tpop\t{r4, pc}
00000300 <controller::Controller::step::h2>:
     300:      \tsmull\tr0, r1, r2, r3
     304:      \tb.w\t0x400 <helper::h3>
00000400 <helper::h3>:
     400:      \tbx\tlr
";
        let root = ["ControlPath", "period"];
        assert!(control_path_float_use(listing, &root).unwrap().is_empty());
        let with_fpu = listing.replace("smull\tr0, r1, r2, r3", "vmul.f32\ts0, s1, s2");
        let bad = control_path_float_use(&with_fpu, &root).unwrap();
        assert_eq!(bad.len(), 1, "found {bad:?}");
        assert!(bad[0].contains("vmul.f32"), "found {bad:?}");
        let tail_fpu = listing.replace("400:      \tbx\tlr", "400:      \tvldr\ts0, [r0]");
        assert_eq!(control_path_float_use(&tail_fpu, &root).unwrap().len(), 1);
        let soft = listing.replace("<helper::h3>", "<__aeabi_dmul>");
        let bad = control_path_float_use(&soft, &root).unwrap();
        assert!(
            bad.iter().any(|b| b.contains("__aeabi_dmul")),
            "found {bad:?}"
        );
        let indirect = listing.replace("smull\tr0, r1, r2, r3", "blx\tr3");
        let bad = control_path_float_use(&indirect, &root).unwrap();
        assert!(bad.iter().any(|b| b.contains("indirect")), "found {bad:?}");
        assert!(control_path_float_use(listing, &["nothing"]).is_err());
    }
}
