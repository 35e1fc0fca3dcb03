//! Puts the memory layout of the selected board into the linker search path as
//! `memory.x` (cortex-m-rt's `link.x` includes it).
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("OUT_DIR"));
    let qemu = env::var_os("CARGO_FEATURE_QEMU").is_some();
    let stm32 = env::var_os("CARGO_FEATURE_STM32G431").is_some();
    let src = match (stm32, qemu) {
        (true, true) => panic!("features `stm32g431` and `qemu` are exclusive"),
        (false, true) => "memory-qemu.x",
        _ => "memory.x",
    };
    fs::copy(src, out.join("memory.x")).expect("copy memory layout");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=memory-qemu.x");
    println!("cargo:rerun-if-changed=build.rs");
}
