//! Puts `mps2-an386.x` (the QEMU board's memory map) where the linker finds it as `memory.x`
//! when it links this package's own images (cortex-m-rt's `link.x` includes `memory.x`).
//!
//! `rustc-link-arg-bins`, not `rustc-link-search`: a search path would also reach every image
//! that depends on this library, such as the board image, which has its own memory map. For the
//! same reason the source file is not called `memory.x`: the linker runs in this folder and
//! looks in its working directory first.

use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("mps2-an386.x", out.join("memory.x")).expect("mps2-an386.x is readable");
    println!("cargo:rustc-link-arg-bins=-L{}", out.display());
    println!("cargo:rerun-if-changed=mps2-an386.x");
    println!("cargo:rerun-if-changed=build.rs");
}
