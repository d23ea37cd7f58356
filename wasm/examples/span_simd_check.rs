//! Checks `warp::sample_span_fixed` against the per-pixel sampler in the build
//! it is compiled for — in particular the wasm `simd128` path, which the
//! native tests cannot reach:
//!
//! ```text
//! RUSTFLAGS="-C target-feature=+simd128" cargo build --release -p talkface \
//!     --example span_simd_check --target wasm32-unknown-unknown --target-dir target/simd
//! node wasm/examples/span_simd_check.mjs target/simd/wasm32-unknown-unknown/release/examples/span_simd_check.wasm [--bench]
//! ```
//!
//! The wasm exports `check() -> u32`, the number of mismatching spans (of
//! 20 000 fixed-seed random ones), and `bench(len, reps)` for the timing the
//! script prints with `--bench`; natively `main` prints the mismatches.
#![cfg_attr(target_arch = "wasm32", no_main)]

use talkface::warp::{sample_fixed_u32, sample_span_fixed};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn range(&mut self, lo: i64, hi: i64) -> i32 {
        (lo + (self.next() % (hi - lo + 1) as u64) as i64) as i32
    }
}

/// Mismatching spans (whole-pixel bytes and the untouched tail compared).
#[no_mangle]
pub extern "C" fn check() -> u32 {
    let (w, h) = (41usize, 29usize);
    let mut rng = Rng(0x0123_4567_89AB_CDEF);
    let data: Vec<u8> = (0..w * h * 4).map(|_| rng.next() as u8).collect();
    let (wf, hf) = ((w as i64) << 16, (h as i64) << 16);
    let (mut a, mut b) = (vec![0u8; 4 * 64 + 3], vec![0u8; 4 * 64 + 3]);
    let mut bad = 0;
    for k in 0..20_000 {
        let p = if k % 8 == 7 {
            (rng.next() as i32, rng.next() as i32)
        } else {
            (rng.range(-3 << 16, wf + (3 << 16)), rng.range(-3 << 16, hf + (3 << 16)))
        };
        let (d1, d2) = match k % 4 {
            0 => ((rng.range(-1 << 17, 1 << 17), rng.range(-1 << 17, 1 << 17)), (0, 0)),
            1 => (
                (rng.range(-1 << 17, 1 << 17), rng.range(-1 << 16, 1 << 16)),
                (rng.range(-900, 900), rng.range(-900, 900)),
            ),
            2 => ((rng.next() as i32, rng.next() as i32), (rng.next() as i32, rng.next() as i32)),
            _ => ((rng.range(-300, 300), 0), (0, rng.range(-40, 40))),
        };
        let len = rng.range(0, a.len() as i64) as usize;
        // Data cut short now and then: blocks near its end are outside.
        let n = if k % 16 == 5 { rng.range(0, data.len() as i64) as usize } else { data.len() };
        let d = &data[..n];
        a.fill(0xA5);
        b.fill(0xA5);
        sample_span_fixed(d, w, p, d1, d2, &mut a[..len]);
        let ((mut x, mut y), (mut dx, mut dy)) = (p, d1);
        for o in b[..len].chunks_exact_mut(4) {
            o.copy_from_slice(&sample_fixed_u32(d, w, x, y).to_le_bytes());
            x = x.wrapping_add(dx);
            y = y.wrapping_add(dy);
            dx = dx.wrapping_add(d2.0);
            dy = dy.wrapping_add(d2.1);
        }
        bad += (a != b) as u32;
    }
    bad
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
    let data = IMG.get_or_init(|| {
        let mut rng = Rng(7);
        (0..512 * 512 * 4).map(|_| rng.next() as u8).collect()
    });
    let mut out = vec![0u8; len as usize * 4];
    let mut sum = 0u32;
    for r in 0..reps {
        let p = ((100 << 16) + (r as i32 % 64) * 40_000, (200 << 16) + (r as i32 % 97) * 30_000);
        sample_span_fixed(data, 512, p, (60_000, 3_000), (17, -11), &mut out);
        sum = sum.wrapping_add(out.first().copied().unwrap_or(0) as u32);
    }
    sum
}
