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
//! each offset gets one horizontal sum at the end. Natively a portable
//! version of the same loop (LLVM vectorises it).
//!
//! The plain wasm build (no SIMD) keeps the f32 path ([`INT_KERNEL`] is
//! false there): without SIMD a scalar integer loop plus the 8-bit copies is
//! slower than the f32 loop (docs/decisions/005-ncc-kernels.md).

/// Whether searches on 8-bit planes use this kernel (all builds but plain wasm).
pub const INT_KERNEL: bool = !cfg!(all(target_arch = "wasm32", not(target_feature = "simd128")));
/// Largest window (pixels) whose Σ w·f of 0..=255 values fits an i32.
pub const MAX_INT_PIXELS: usize = ((1u64 << 31) / (255 * 255)) as usize - 1;

/// Zeros the image copy needs after its last pixel: a padded template row
/// reads up to 7 values past the window's last column.
pub const PAD: usize = 8;

/// Copies `src` into `dst` as i16 and tells whether every value was an
/// integer in 0..=255 (NaN is not).
#[inline]
pub fn to_u8_values(src: &[f32], dst: &mut [i16]) -> bool {
    let n = src.len().min(dst.len());
    let (src, dst) = (&src[..n], &mut dst[..n]);
    #[allow(unused_mut, unused_assignments)]
    let (mut done, mut ok) = (0, true);
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    {
        use core::arch::wasm32::*;
        let mut bad = i32x4_splat(0);
        let top = i32x4_splat(255);
        for (s8, d8) in src.chunks_exact(8).zip(dst.chunks_exact_mut(8)) {
            // SAFETY: s8 has 8 f32 (32 bytes), d8 8 i16 (16 bytes); v128
            // loads and stores have no alignment requirement.
            unsafe {
                let a = v128_load(s8.as_ptr() as *const v128);
                let b = v128_load(s8.as_ptr().add(4) as *const v128);
                let (qa, qb) = (i32x4_trunc_sat_f32x4(a), i32x4_trunc_sat_f32x4(b));
                let na = f32x4_ne(f32x4_convert_i32x4(qa), a);
                let nb = f32x4_ne(f32x4_convert_i32x4(qb), b);
                let ra = u32x4_gt(qa, top);
                let rb = u32x4_gt(qb, top);
                bad = v128_or(bad, v128_or(v128_or(na, nb), v128_or(ra, rb)));
                v128_store(d8.as_mut_ptr() as *mut v128, i16x8_narrow_i32x4(qa, qb));
            }
        }
        ok = !v128_any_true(bad);
        done = n - n % 8;
    }
    let mut bad = 0u32;
    for (d, &v) in dst[done..].iter_mut().zip(&src[done..]) {
        let q = v as i32;
        bad |= (q as f32 != v) as u32 | ((q as u32) > 255) as u32;
        *d = q as i16;
    }
    ok && bad == 0
}

/// (Σ v, Σ v²) of a row of 0..=255 values (exact: rows have at most
/// [`MAX_INT_PIXELS`] values, so each lane stays below 2³¹).
#[inline]
pub fn int_sums(row: &[i16]) -> (i64, i64) {
    #[allow(unused_mut, unused_assignments)]
    let (mut done, mut s, mut q) = (0, 0i64, 0i64);
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    {
        use core::arch::wasm32::*;
        let (mut vs, mut vq) = (i32x4_splat(0), i32x4_splat(0));
        for c in row.chunks_exact(8) {
            // SAFETY: c has 8 i16 (16 bytes); no alignment requirement.
            let v = unsafe { v128_load(c.as_ptr() as *const v128) };
            vs = i32x4_add(vs, i32x4_extadd_pairwise_i16x8(v));
            vq = i32x4_add(vq, i32x4_dot_i16x8(v, v));
        }
        let h = |v: v128| {
            i32x4_extract_lane::<0>(v) as i64
                + i32x4_extract_lane::<1>(v) as i64
                + i32x4_extract_lane::<2>(v) as i64
                + i32x4_extract_lane::<3>(v) as i64
        };
        s = h(vs);
        q = h(vq);
        done = row.len() - row.len() % 8;
    }
    let (mut ls, mut lq) = ([0i32; 8], [0i32; 8]);
    let rest = &row[done..];
    let chunks = rest.chunks_exact(8);
    let tail = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            let v = c[k] as i32;
            ls[k] += v;
            lq[k] += v * v;
        }
    }
    s += ls.iter().map(|&v| v as i64).sum::<i64>();
    q += lq.iter().map(|&v| v as i64).sum::<i64>();
    for &v in tail {
        s += v as i64;
        q += v as i64 * v as i64;
    }
    (s, q)
}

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
    let fits = pitch.is_multiple_of(8)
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
        // Bounds past the image: the checked path, no panic.
        let mut c = vec![0i32; 10];
        dot_rows(&t, 16, 3, &img, 23, 23 * 5, &mut c);
    }
}
