//! Adds defmt's linker script to this image's link (it places the `.defmt` section of the log
//! strings' interned indices, which the host decoder reads from the ELF).
//!
//! `rustc-link-arg-bins` of this package only: the QEMU images of the parent package link no
//! defmt and get no `-Tdefmt.x`.

fn main() {
    println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
    println!("cargo:rerun-if-changed=build.rs");
}
