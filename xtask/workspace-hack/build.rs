//! Empty: cargo applies a package's build-dependencies only when it has a build script, and
//! this crate's build-dependencies pin the features of the proc macros' and build scripts'
//! packages.

fn main() {}
