//! Puts `memory.x` and `device.x` where the linker finds them (cortex-m-rt's `link.x`
//! includes both).

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    if let Err(e) = fs::write(out.join("memory.x"), include_bytes!("memory.x")) {
        println!("cargo::error=cannot write memory.x: {e}");
        return;
    }
    // cortex-m-rt's `device` feature includes `device.x` (a device crate's weak handler
    // names): src/vectors.rs names none, so it is empty.
    if let Err(e) = fs::write(out.join("device.x"), b"/* no named interrupt handlers */\n") {
        println!("cargo::error=cannot write device.x: {e}");
        return;
    }
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
