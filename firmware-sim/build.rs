//! Puts `memory.x` where the linker finds it, and links with cortex-m-rt's `link.x` only for the
//! board target (TOOLCHAIN.md: only the firmware binary takes `-Tlink.x`).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    if env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("none") {
        if let Err(e) = fs::copy("memory.x", out.join("memory.x")) {
            panic!("copying memory.x to {}: {e}", out.display());
        }
        println!("cargo:rustc-link-search={}", out.display());
        println!("cargo:rustc-link-arg-bins=-Tlink.x");
    }
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
}
