//! The fuzz cases of `tests/prop_engine.rs` (see `tests/proptest_utils`) in
//! the build this is compiled for, above all the wasm one, where a panic
//! aborts (a trap) instead of unwinding. `scripts/fuzz.sh` builds it for
//! `wasm32-unknown-unknown` and runs it with `wasm/examples/fuzz_engine.mjs`:
//!
//! ```text
//! cargo build --release -p talkface --example fuzz_engine --target wasm32-unknown-unknown --target-dir target/fuzz
//! node wasm/examples/fuzz_engine.mjs target/fuzz/wasm32-unknown-unknown/release/examples/fuzz_engine.wasm 1000
//! ```
//!
//! The wasm exports `run_case(seed) -> u32` (0, or 1 when an `Ok` output was
//! non-finite or malformed), `panic_message() -> *const u8`: a
//! NUL-terminated buffer where a panic leaves its message before the trap,
//! for the script to read from memory, and `panic_on_purpose(n)`, an index
//! past the end, with which the script first checks that it sees panics. Natively `main` runs the cases given
//! as `[first] [count]` (a panic stops it).
#![cfg_attr(target_arch = "wasm32", no_main)]

#[path = "../tests/proptest_utils/mod.rs"]
mod proptest_utils;

use std::sync::Once;

/// The last panic's message, NUL-terminated (the rest of it cut).
static mut PANIC_MESSAGE: [u8; 1024] = [0; 1024];
static HOOK: Once = Once::new();

#[no_mangle]
pub extern "C" fn panic_message() -> *const u8 {
    std::ptr::addr_of!(PANIC_MESSAGE) as *const u8
}

/// Panics, so that the host can check that it sees a panic and its message.
#[no_mangle]
pub extern "C" fn panic_on_purpose(n: u32) -> u32 {
    set_hook();
    let v: Vec<u32> = (0..n).collect();
    v[n as usize + 1]
}

/// Runs case `seed`; 1 when it found a non-finite or malformed output.
#[no_mangle]
pub extern "C" fn run_case(seed: u32) -> u32 {
    set_hook();
    let mut log = String::new();
    let f = proptest_utils::run_case(seed as u64, &mut log);
    (!f.bad.is_empty()) as u32
}

/// Keeps each panic's message in [`PANIC_MESSAGE`].
fn set_hook() {
    HOOK.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let msg = info.to_string();
            let n = msg.len().min(1023);
            // SAFETY: single-threaded; the buffer is only read by the host after the trap.
            unsafe {
                let buf = &mut *std::ptr::addr_of_mut!(PANIC_MESSAGE);
                buf[..n].copy_from_slice(&msg.as_bytes()[..n]);
                buf[n] = 0;
            }
        }))
    });
}

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    let args: Vec<u32> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let (first, count) = (args.first().copied().unwrap_or(0), args.get(1).copied().unwrap_or(100));
    let bad: u32 = (first..first + count).map(|seed| run_case(seed)).sum();
    println!("{count} cases from {first}: {bad} with non-finite output");
}
