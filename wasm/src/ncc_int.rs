//! Integer correlation kernel for [`crate::ncc`] (the numerator of Eq. 1.1 /
//! 3.1 on 8-bit planes).
//!
//! Real frames hold integer green values 0..=255. On them the numerator is
//! computed from raw values, Σ w·f − (Σ w)(Σ f)/n, where Σ w·f is an exact
//! integer: it fits an i32 while n · 255² < 2³¹ (windows up to
//! [`MAX_INT_PIXELS`] pixels). Σ w comes from the template and Σ f from the
//! integral images, both exact in f64, so the integer path is at least as
//! precise as the f32 one it replaces.
//!
//! [`dot_rows`] gives Σ w·f for a row of consecutive offsets. Template rows
//! are i16, zero-padded to a multiple of 8 (the pitch), so that each step is
//! one 8-wide dot product. With `simd128` in wasm that is
//! `i32x4.dot_i16x8_s`: 8 multiply-adds per instruction where f32 needs a
//! multiply and an add per 4. Up to 8 offsets share each template load, and
//! each offset gets one horizontal sum at the end. Elsewhere (native, the
//! plain wasm build) a portable version of the same loop, which LLVM
//! vectorises where the target allows.
//!
//! The plain wasm build (no SIMD) uses [`dot_rows_packed`] instead: two
//! offsets per 64-bit multiply-add, on a copy of the area where each entry
//! holds a pixel and its right neighbour, `f[x] | f[x+1] << 32`. All values
//! are ≥ 0 and each sum stays below 2³¹, so the low half never carries into
//! the high one (SIMD within a register).

/// True where [`dot_rows_packed`] is the kernel to use (wasm without simd128).
pub const USE_PACKED: bool = cfg!(all(target_arch = "wasm32", not(target_feature = "simd128")));

/// `packed[i] = img[i] | img[i + 1] << 32` for the area copy `img` (values 0..=255).
pub fn pack_pairs(img: &[i16], packed: &mut Vec<u64>) {
    packed.clear();
    packed.extend(img.windows(2).map(|p| (p[0] as u16 as u64) | ((p[1] as u16 as u64) << 32)));
    packed.push(img.last().map_or(0, |&v| v as u16 as u64));
}

/// [`dot_rows`] on the packed copy: `t` rows of `pitch` values of which the
/// first `tw` are used; values of `t` and the image are 0..=255 and
/// `th · tw ≤ MAX_INT_PIXELS`. Same bounds rule as [`dot_rows`].
#[allow(clippy::too_many_arguments)]
pub fn dot_rows_packed(
    t: &[i16],
    pitch: usize,
    tw: usize,
    th: usize,
    packed: &[u64],
    stride: usize,
    base: usize,
    out: &mut [i32],
) {
    let n = out.len();
    if n == 0 {
        return;
    }
    out.fill(0);
    if th == 0 || tw == 0 || tw > pitch {
        return;
    }
    let mut i = 0;
    while i < n {
        // Up to 8 offsets: 4 packed accumulators (offsets i + 2q, i + 2q + 1).
        let g = (n - i).min(8);
        let q = g.div_ceil(2);
        let mut acc = [0u64; 4];
        for j in 0..th {
            let (Some(trow), Some(irow)) =
                (t.get(j * pitch..j * pitch + tw), packed.get(base + i + j * stride..))
            else {
                break;
            };
            let Some(irow) = irow.get(..tw + 2 * q - 1) else { break };
            if q == 4 {
                for (k, &tv) in trow.iter().enumerate() {
                    let tv = tv as u16 as u64;
                    acc[0] = acc[0].wrapping_add(tv.wrapping_mul(irow[k]));
                    acc[1] = acc[1].wrapping_add(tv.wrapping_mul(irow[k + 2]));
                    acc[2] = acc[2].wrapping_add(tv.wrapping_mul(irow[k + 4]));
                    acc[3] = acc[3].wrapping_add(tv.wrapping_mul(irow[k + 6]));
                }
            } else {
                for (k, &tv) in trow.iter().enumerate() {
                    let tv = tv as u16 as u64;
                    for (a, iv) in acc.iter_mut().zip(irow[k..].iter().step_by(2)).take(q) {
                        *a = a.wrapping_add(tv.wrapping_mul(*iv));
                    }
                }
            }
        }
        for (pair, a) in out[i..i + g].chunks_mut(2).zip(acc.iter()) {
            pair[0] = (*a & 0xFFFF_FFFF) as u32 as i32;
            if let Some(hi) = pair.get_mut(1) {
                *hi = (*a >> 32) as u32 as i32;
            }
        }
        i += g;
    }
}

/// Largest window (pixels) whose Σ w·f of 0..=255 values fits an i32.
pub const MAX_INT_PIXELS: usize = ((1u64 << 31) / (255 * 255)) as usize - 1;

/// Zeros the image copy needs after its last pixel: a padded template row
/// reads up to 7 values past the window's last column.
pub const PAD: usize = 8;

/// `out[i] = Σ_{j < th} Σ_{k < pitch} t[j·pitch + k] · img[base + j·stride + i + k]`
/// for every `i < out.len()`.
///
/// `pitch` is a multiple of 8 and the padding of `t` is zero. Offsets whose
/// reads would leave `img` fall back to a bounds-checked loop (out-of-range
/// values count as 0), so nothing here can panic or read out of bounds.
pub fn dot_rows(t: &[i16], pitch: usize, th: usize, img: &[i16], stride: usize, base: usize, out: &mut [i32]) {
    let n = out.len();
    if n == 0 {
        return;
    }
    if th == 0 || pitch == 0 {
        out.fill(0);
        return;
    }
    // Last index read: row th − 1, offset n − 1, column pitch − 1.
    let fits = pitch % 8 == 0
        && t.len() >= pitch * th
        && (th - 1)
            .checked_mul(stride)
            .and_then(|v| v.checked_add(base + n - 1 + pitch - 1))
            .is_some_and(|last| last < img.len());
    if !fits {
        dot_rows_checked(t, pitch, th, img, stride, base, out);
        return;
    }
    let mut i = 0;
    while i + 8 <= n {
        group::<8>(t, pitch, th, img, stride, base + i, &mut out[i..i + 8]);
        i += 8;
    }
    let rest = &mut out[i..];
    let b = base + i;
    match rest.len() {
        7 => group::<7>(t, pitch, th, img, stride, b, rest),
        6 => group::<6>(t, pitch, th, img, stride, b, rest),
        5 => group::<5>(t, pitch, th, img, stride, b, rest),
        4 => group::<4>(t, pitch, th, img, stride, b, rest),
        3 => group::<3>(t, pitch, th, img, stride, b, rest),
        2 => group::<2>(t, pitch, th, img, stride, b, rest),
        1 => group::<1>(t, pitch, th, img, stride, b, rest),
        _ => {}
    }
}

/// The slow, always-safe version (only used when the caller's bounds are off).
fn dot_rows_checked(t: &[i16], pitch: usize, th: usize, img: &[i16], stride: usize, base: usize, out: &mut [i32]) {
    for (i, o) in out.iter_mut().enumerate() {
        let mut acc = 0i32;
        for j in 0..th {
            for k in 0..pitch {
                let tv = t.get(j * pitch + k).copied().unwrap_or(0) as i32;
                let iv = img.get(base + j * stride + i + k).copied().unwrap_or(0) as i32;
                acc = acc.wrapping_add(tv * iv);
            }
        }
        *o = acc;
    }
}

/// `G` consecutive offsets at once; bounds were checked by [`dot_rows`].
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[inline(always)]
fn group<const G: usize>(t: &[i16], pitch: usize, th: usize, img: &[i16], stride: usize, base: usize, out: &mut [i32]) {
    use core::arch::wasm32::*;
    let mut acc = [i32x4_splat(0); G];
    let (tp, ip) = (t.as_ptr(), img.as_ptr());
    for j in 0..th {
        let (to, io) = (j * pitch, base + j * stride);
        let mut k = 0;
        while k < pitch {
            // SAFETY: dot_rows checked that t[j·pitch + k + 7] and
            // img[base + j·stride + (G − 1) + k + 7] are in bounds for every
            // j < th, k < pitch (k + 7 ≤ pitch − 1), offset g < G ≤ n;
            // v128_load has no alignment requirement.
            unsafe {
                let tv = v128_load(tp.add(to + k) as *const v128);
                for (g, a) in acc.iter_mut().enumerate() {
                    let iv = v128_load(ip.add(io + g + k) as *const v128);
                    *a = i32x4_add(*a, i32x4_dot_i16x8(tv, iv));
                }
            }
            k += 8;
        }
    }
    for (o, a) in out.iter_mut().zip(acc.iter()) {
        *o = i32x4_extract_lane::<0>(*a)
            .wrapping_add(i32x4_extract_lane::<1>(*a))
            .wrapping_add(i32x4_extract_lane::<2>(*a).wrapping_add(i32x4_extract_lane::<3>(*a)));
    }
}

/// `G` consecutive offsets at once; bounds were checked by [`dot_rows`]
/// (the slicing below cannot fail, it only lets LLVM drop the checks).
#[cfg(not(all(target_arch = "wasm32", target_feature = "simd128")))]
#[inline(always)]
fn group<const G: usize>(t: &[i16], pitch: usize, th: usize, img: &[i16], stride: usize, base: usize, out: &mut [i32]) {
    let mut acc = [[0i32; 8]; G];
    for j in 0..th {
        let (Some(trow), Some(irow)) = (t.get(j * pitch..(j + 1) * pitch), img.get(base + j * stride..)) else {
            return;
        };
        let Some(irow) = irow.get(..pitch + G - 1) else { return };
        for (kc, tc) in trow.chunks_exact(8).enumerate() {
            for (g, a) in acc.iter_mut().enumerate() {
                let Some(ic) = irow[g + 8 * kc..].first_chunk::<8>() else { continue };
                for c in 0..8 {
                    a[c] = a[c].wrapping_add(tc[c] as i32 * ic[c] as i32);
                }
            }
        }
    }
    for (o, a) in out.iter_mut().zip(acc.iter()) {
        *o = a.iter().fold(0i32, |s, &v| s.wrapping_add(v));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_checked_loop() {
        // A 23-wide image, template 11 × 3 padded to 16, 10 offsets.
        let img: Vec<i16> = (0..23 * 6 + PAD).map(|v| if v < 23 * 6 { (v * 37 % 256) as i16 } else { 0 }).collect();
        let mut t = vec![0i16; 16 * 3];
        for j in 0..3 {
            for k in 0..11 {
                t[j * 16 + k] = ((j * 11 + k) * 53 % 256) as i16;
            }
        }
        let mut a = vec![0i32; 10];
        let mut b = vec![0i32; 10];
        dot_rows(&t, 16, 3, &img, 23, 24, &mut a);
        dot_rows_checked(&t, 16, 3, &img, 23, 24, &mut b);
        assert_eq!(a, b);
        assert!(a.iter().any(|&v| v != 0));
        // The packed kernel: the same sums.
        let mut packed = Vec::new();
        pack_pairs(&img, &mut packed);
        for n in [1usize, 2, 3, 7, 8, 9, 10] {
            let mut p = vec![0i32; n];
            dot_rows_packed(&t, 16, 11, 3, &packed, 23, 24, &mut p);
            assert_eq!(p[..], a[..n], "n = {n}");
        }
        // Bounds past the image: the checked path, no panic.
        let mut c = vec![0i32; 10];
        dot_rows(&t, 16, 3, &img, 23, 23 * 5, &mut c);
        dot_rows_packed(&t, 16, 11, 3, &packed, 23, 23 * 5, &mut c);
    }
}
