//! Checks `warp::sample_span_fixed` against the per-pixel sampler in the build
//! it is compiled for — in particular the wasm `simd128` path, which the
//! native tests cannot reach:
//!
//! ```text
//! RUSTFLAGS="-C target-feature=+simd128" cargo build --release -p talkface --features selfcheck \
//!     --example span_simd_check --target wasm32-unknown-unknown --target-dir target/simd
//! node wasm/examples/span_simd_check.mjs target/simd/wasm32-unknown-unknown/release/examples/span_simd_check.wasm [--bench]
//! ```
//!
//! The wasm exports `check() -> u32`, the number of mismatching spans (of
//! 20 000 fixed-seed random ones), and `bench(len, reps)` for the timing the
//! script prints with `--bench`; natively `main` prints the mismatches.
#![cfg_attr(target_arch = "wasm32", no_main)]

use talkface::warp::{sample_span_fixed, span_self_check};

/// Spans that differ from the per-pixel sampler, of 20 000 (see [`span_self_check`]).
#[no_mangle]
pub extern "C" fn check() -> u32 {
    span_self_check(20_000).0 as u32
}

#[cfg(not(target_arch = "wasm32"))]
fn main() {
    println!("span mismatches: {}", check());
}

/// Times nothing itself: samples `reps` spans of `len` pixels (a gentle curve
/// across a 512² image) for a caller that times it; returns a checksum.
#[no_mangle]
pub extern "C" fn bench(len: u32, reps: u32) -> u32 {
    use std::sync::OnceLock;
    static IMG: OnceLock<Vec<u8>> = OnceLock::new();
    let data = IMG.get_or_init(|| (0..512 * 512 * 4u32).map(|i| (i.wrapping_mul(2_654_435_761) >> 24) as u8).collect());
    let mut out = vec![0u8; len as usize * 4];
    let mut sum = 0u32;
    for r in 0..reps {
        let p = ((100 << 16) + (r as i32 % 64) * 40_000, (200 << 16) + (r as i32 % 97) * 30_000);
        sample_span_fixed(data, 512, p, (60_000, 3_000), (17, -11), &mut out);
        sum = sum.wrapping_add(out.first().copied().unwrap_or(0) as u32);
    }
    sum
}
