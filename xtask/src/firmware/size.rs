//! Section sizes of the images (`llvm-size -A -d`): flash and static RAM.

use std::{collections::BTreeMap, path::Path, process::Command};

use anyhow::{Context, Result, bail};

use crate::cmd::step;

/// Flash and static RAM of an ELF from `llvm-size -A -d` output.
///
/// Flash counts `.vector_table`, `.text`, `.rodata` and `.data` (its load image is in flash);
/// RAM counts `.data`, `.bss` and `.uninit`.
pub fn parse_llvm_size(output: &str) -> Result<(u64, u64)> {
    let mut sections = BTreeMap::new();
    for line in output.lines() {
        let mut words = line.split_whitespace();
        if let (Some(name), Some(size)) = (words.next(), words.next())
            && name.starts_with('.')
            && let Ok(size) = size.parse::<u64>()
        {
            sections.insert(name.to_owned(), size);
        }
    }
    if !sections.contains_key(".text") {
        bail!("llvm-size output has no .text section:\n{output}");
    }
    let sum = |names: &[&str]| names.iter().filter_map(|n| sections.get(*n)).sum::<u64>();
    Ok((
        sum(&[".vector_table", ".text", ".rodata", ".data"]),
        sum(&[".data", ".bss", ".uninit"]),
    ))
}

/// Flash and RAM of every image in `elf_dir`: `(image, gated, flash_bytes, ram_bytes)`, with
/// the allocated sections printed (`gated` is passed through from `images`).
pub fn image_sizes<'a>(
    elf_dir: &Path,
    images: &[(&'a str, bool)],
) -> Result<Vec<(&'a str, bool, u64, u64)>> {
    let mut sizes = Vec::new();
    for &(image, gated) in images {
        let elf = elf_dir.join(image);
        let elf_text = elf.to_string_lossy().into_owned();
        let text = step(&format!("llvm-size -A -d {elf_text}"), || {
            let out = Command::new("llvm-size")
                .args(["-A", "-d", &elf_text])
                .output()
                .context("could not start `llvm-size` (Debian package `llvm`)")?;
            if !out.status.success() {
                bail!("llvm-size failed on {elf_text}");
            }
            Ok(String::from_utf8_lossy(&out.stdout).into_owned())
        })?;
        // The allocated sections only; the debug sections do not go to the target.
        for line in text.lines().filter(|l| {
            [
                ".vector_table",
                ".text",
                ".rodata",
                ".data",
                ".bss",
                ".uninit",
            ]
            .iter()
            .any(|s| l.split_whitespace().next() == Some(s))
        }) {
            println!("{line}");
        }
        let (flash, ram) = parse_llvm_size(&text)?;
        sizes.push((image, gated, flash, ram));
    }

    Ok(sizes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn llvm_size_sums_flash_and_ram() {
        let text = "qemu  :\nsection              size         addr\n\
                    .vector_table        1024            0\n.text               9000         1024\n\
                    .rodata              1000        10024\n.data                  16    536870912\n\
                    .bss                 3000    536870928\n.uninit                 0    536873928\n\
                    .debug_info        100000            0\nTotal 114040\n";
        assert_eq!(parse_llvm_size(text).unwrap(), (11040, 3016));
        assert!(parse_llvm_size("nothing\n").is_err());
    }
}
