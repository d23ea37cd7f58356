//! Backward warping of one quadrilateral of an image into a quadrilateral of
//! another (thesis §4.3.3, Alg. 4.1, Fig. 4.6), with bilinear sampling.
//!
//! For every destination pixel (x', y') in the destination quad A′B′C′D′, the
//! inverse map of A′B′C′D′ (Eq. 4.13–4.15) gives (u, v), the forward map of
//! the source quad ABCD (Eq. 4.2–4.3) gives the source position, and the
//! source is sampled bilinearly (clamped at its border). A pixel is inside
//! when its (u, v) lies in `[0,1]²` grown by [`UV_TOL`] (and, for quads that
//! are not convex, in the quad's polygon: see [`DstQuad`]); only the quad's
//! bounding box, clipped to the buffer, is visited. Pixel (i, j) has its
//! centre at (i, j). Nothing is allocated.

use crate::bilinear::{Coeffs, InverseBilinear, Quad, UV_TOL};
use crate::edges::Rect;
use crate::error::CoreError;
use crate::frame::{RgbaView, MAX_SIDE};

/// A mutable RGBA image (row-major, 4 bytes a pixel), the destination of a warp.
#[derive(Debug)]
pub struct RgbaMut<'a> {
    /// The pixels, `width * height * 4` bytes.
    pub data: &'a mut [u8],
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
}

impl<'a> RgbaMut<'a> {
    /// Checks the buffer length and the dimensions; `what` names the image in the message.
    ///
    /// # Errors
    /// [`CoreError::BufferSize`] when `data` is not `width * height * 4` bytes,
    /// [`CoreError::ImageSize`] for a zero side or one over [`MAX_SIDE`].
    pub fn new(what: &'static str, data: &'a mut [u8], width: usize, height: usize) -> Result<Self, CoreError> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(CoreError::ImageSize { what, width, height });
        }
        let expected = width * height * 4;
        if data.len() != expected {
            return Err(CoreError::BufferSize { what, expected, actual: data.len() });
        }
        Ok(RgbaMut { data, width, height })
    }

    /// The same image, read-only.
    pub fn view(&self) -> RgbaView<'_> {
        RgbaView { data: self.data, width: self.width, height: self.height }
    }
}

/// Bilinear sample of `src` at (x, y), clamped to the image; RGBA in 0..=255.
/// A non-finite position samples the nearest corner (never panics).
#[inline(always)]
pub fn sample_bilinear(src: &RgbaView, x: f32, y: f32) -> [f32; 4] {
    let (w, h) = (src.width, src.height);
    if w == 0 || h == 0 || src.data.len() < w * h * 4 {
        return [0.0; 4];
    }
    let xm = (w - 1) as f32;
    let ym = (h - 1) as f32;
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, xm) };
    let y = if y.is_nan() { 0.0 } else { y.clamp(0.0, ym) };
    let x0 = x as usize; // x ≥ 0: truncation is floor
    let y0 = y as usize;
    let x1 = (x0 + 1).min(w - 1);
    let y1 = (y0 + 1).min(h - 1);
    let fx = x - x0 as f32;
    let fy = y - y0 as f32;
    let d = src.data;
    let (r0, r1) = (y0 * w, y1 * w);
    let px = |i: usize| -> [f32; 4] {
        let p = &d[i * 4..i * 4 + 4];
        [p[0] as f32, p[1] as f32, p[2] as f32, p[3] as f32]
    };
    let (p00, p10, p01, p11) = (px(r0 + x0), px(r0 + x1), px(r1 + x0), px(r1 + x1));
    let (w11, w10) = (fx * fy, fx * (1.0 - fy));
    let (w01, w00) = ((1.0 - fx) * fy, (1.0 - fx) * (1.0 - fy));
    let mut out = [0f32; 4];
    for c in 0..4 {
        out[c] = p00[c] * w00 + p10[c] * w10 + p01[c] * w01 + p11[c] * w11;
    }
    out
}

/// [`sample_bilinear`] in fixed point, for the compositor's hot loop: the
/// position is rounded to 1/256 px and the result to a byte (within one level
/// of the float version; a whole-pixel position returns that pixel exactly).
#[inline(always)]
pub fn sample_bilinear_u8(src: &RgbaView, x: f32, y: f32) -> [u8; 4] {
    let (w, h) = (src.width, src.height);
    if w == 0 || h == 0 || src.data.len() < w * h * 4 {
        return [0; 4];
    }
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, (w - 1) as f32) };
    let y = if y.is_nan() { 0.0 } else { y.clamp(0.0, (h - 1) as f32) };
    let (xi, yi) = (x as usize, y as usize);
    let fx = ((x - xi as f32) * 256.0 + 0.5) as u32;
    let fy = ((y - yi as f32) * 256.0 + 0.5) as u32;
    let dx = if xi + 1 < w { 4 } else { 0 };
    let dy = if yi + 1 < h { w * 4 } else { 0 };
    let i = (yi * w + xi) * 4;
    let d = src.data;
    let (Some(a), Some(b)) = (d.get(i..i + 4 + dx), d.get(i + dy..i + dy + 4 + dx)) else {
        return [0; 4];
    };
    let mut out = [0u8; 4];
    for c in 0..4 {
        let top = a[c] as u32 * (256 - fx) + a[c + dx] as u32 * fx;
        let bot = b[c] as u32 * (256 - fx) + b[c + dx] as u32 * fx;
        out[c] = ((top * (256 - fy) + bot * fy + 32768) >> 16) as u8;
    }
    out
}

/// Bilinear sample of the RGBA image `data` (`w` pixels a row) at (x, y)
/// for a position known to lie in `[0, w − 1) × [0, h − 1)`: the four
/// channels at once, two per 32-bit lane pair, with 8-bit fractions (within
/// one level of [`sample_bilinear`]; a whole-pixel position returns that
/// pixel exactly). Returns 0 when the position is outside `data`.
#[inline(always)]
pub fn sample_inner_u32(data: &[u8], w: usize, x: f32, y: f32) -> u32 {
    let (xi, yi) = (x as usize, y as usize);
    let fx = ((x - xi as f32) * 256.0 + 0.5) as u32;
    let fy = ((y - yi as f32) * 256.0 + 0.5) as u32;
    sample_u32_at(data, w, xi, yi, fx, fy)
}

/// The four-channel bilinear sample of [`sample_inner_u32`] at pixel (`xi`, `yi`) with
/// fractions `fx`, `fy` in 1/256 px; 0 when the 2×2 block is outside `data`.
#[inline(always)]
pub fn sample_u32_at(data: &[u8], w: usize, xi: usize, yi: usize, fx: u32, fy: u32) -> u32 {
    let i = (yi * w + xi) * 4;
    let j = i + w * 4;
    let (Some(a), Some(b)) = (data.get(i..i + 8), data.get(j..j + 8)) else {
        return 0;
    };
    let px = |s: &[u8], k: usize| u32::from_le_bytes([s[k], s[k + 1], s[k + 2], s[k + 3]]);
    let (p00, p10, p01, p11) = (px(a, 0), px(a, 4), px(b, 0), px(b, 4));
    const M: u32 = 0x00FF_00FF;
    let lerp = |p: u32, q: u32, f: u32| -> u32 {
        // Each 16-bit lane holds one channel: p·(256 − f) + q·f ≤ 255·256.
        let lo = ((p & M) * (256 - f) + (q & M) * f + 0x0080_0080) >> 8;
        let hi = (((p >> 8) & M) * (256 - f) + ((q >> 8) & M) * f + 0x0080_0080) >> 8;
        (lo & M) | ((hi & M) << 8)
    };
    lerp(lerp(p00, p10, fx), lerp(p01, p11, fx), fy)
}

/// [`sample_u32_at`] at a 16.16 fixed-point position: the integer part is
/// `x >> 16`, the fraction rounded to 1/256 px as `((x & 0xFFFF) + 128) >> 8`
/// (so it may be 256); 0 when the 2×2 block is outside `data`.
#[inline(always)]
pub fn sample_fixed_u32(data: &[u8], w: usize, x: i32, y: i32) -> u32 {
    let (xi, yi) = ((x >> 16) as usize, (y >> 16) as usize);
    let fx = (((x & 0xFFFF) + 128) >> 8) as u32;
    let fy = (((y & 0xFFFF) + 128) >> 8) as u32;
    sample_u32_at(data, w, xi, yi, fx, fy)
}

/// Bilinear samples of `data` (`w` pixels a row) along a span whose 16.16
/// position is stepped by forward differences (the compositor's row segments,
/// §4.3.3): pixel t is [`sample_fixed_u32`] at `p`, then `p += d1; d1 += d2`
/// with wrapping adds. Writes `out.len() / 4` RGBA pixels (a trailing partial
/// pixel is left as it is); a pixel whose 2×2 block is outside `data` is 0.
/// With wasm `simd128` two pixels are lerped at once in 16-bit lanes with
/// the same integer arithmetic, so every build gives the same bytes.
pub fn sample_span_fixed(data: &[u8], w: usize, p: (i32, i32), d1: (i32, i32), d2: (i32, i32), out: &mut [u8]) {
    #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
    {
        if span_simd(data, w, p, d1, d2, out) {
            return;
        }
    }
    span_scalar(data, w, p, d1, d2, out);
}

/// The per-pixel span of [`sample_span_fixed`] (the reference for the SIMD one).
#[inline]
fn span_scalar(data: &[u8], w: usize, p: (i32, i32), d1: (i32, i32), d2: (i32, i32), out: &mut [u8]) {
    let ((mut x, mut y), (mut dx, mut dy)) = (p, d1);
    for o in out.chunks_exact_mut(4) {
        o.copy_from_slice(&sample_fixed_u32(data, w, x, y).to_le_bytes());
        x = x.wrapping_add(dx);
        y = y.wrapping_add(dy);
        dx = dx.wrapping_add(d2.0);
        dy = dy.wrapping_add(d2.1);
    }
}

/// [`sample_span_fixed`] with wasm SIMD, two pixels an iteration; `false`
/// (nothing written) when the sizes are outside the exact 32-bit index range.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[inline]
fn span_simd(data: &[u8], w: usize, p: (i32, i32), d1: (i32, i32), d2: (i32, i32), out: &mut [u8]) -> bool {
    use core::arch::wasm32::*;
    // Pixel indices 4·(yi·w + xi) with |xi|, |yi| < 2¹⁵ and 4·w < 2¹⁵ are exact in i32.
    if w == 0 || w * 4 > i16::MAX as usize || data.len() > i32::MAX as usize {
        return false;
    }
    let row = w * 4;
    // A block at byte index i is inside when 0 ≤ i ≤ lim (as u32, so i < 0 is not).
    let Some(lim) = data.len().checked_sub(row + 8) else {
        let n = out.len() / 4 * 4;
        out.iter_mut().take(n).for_each(|b| *b = 0);
        return true;
    };
    let lim = lim as u32;
    let ((x, y), (dx, dy), (ddx, ddy)) = (p, d1, d2);
    // Lanes (x, y) of pixels t and t + 1, stepped by two pixels.
    let mut pos = i32x4(x, y, x.wrapping_add(dx), y.wrapping_add(dy));
    let mut d = i32x4(dx, dy, dx.wrapping_add(ddx), dy.wrapping_add(ddy));
    let dd = i32x4(ddx, ddy, ddx, ddy);
    let dd2 = i32x4_add(dd, dd);
    let scale = i16x8(4, row as i16, 4, row as i16, 0, 0, 0, 0);
    let (frac, half) = (i32x4_splat(0xFFFF), i32x4_splat(128));
    // Byte indices and fractions of pixels t and t + 1 at `pos`.
    let at = |pos: v128| {
        // 4·xi + row·yi of both pixels (|xi|, |yi| < 2¹⁵ fit i16 lanes).
        let sh = i32x4_shr(pos, 16);
        let ix = i32x4_dot_i16x8(i16x8_narrow_i32x4(sh, sh), scale);
        let (i0, i1) = (i32x4_extract_lane::<0>(ix) as u32, i32x4_extract_lane::<1>(ix) as u32);
        // (fx, fy) of both pixels, then each spread over its pixel's four u16 lanes.
        let f = i32x4_shr(i32x4_add(v128_and(pos, frac), half), 8);
        let fx = i16x8_shuffle::<0, 0, 0, 0, 4, 4, 4, 4>(f, f);
        let fy = i16x8_shuffle::<2, 2, 2, 2, 6, 6, 6, 6>(f, f);
        (i0, i1, fx, fy)
    };
    let mut pairs = out.chunks_exact_mut(8);
    for o in &mut pairs {
        let (i0, i1, fx, fy) = at(pos);
        if i0 <= lim && i1 <= lim {
            // SAFETY: i0, i1 ≤ lim; `o` has 8 bytes; no alignment requirement.
            unsafe { v128_store64_lane::<0>(span_pair(data, row, i0, i1, fx, fy), o.as_mut_ptr() as *mut u64) };
        } else {
            let (x0, x1) = (i32x4_extract_lane::<0>(pos), i32x4_extract_lane::<2>(pos));
            let (y0, y1) = (i32x4_extract_lane::<1>(pos), i32x4_extract_lane::<3>(pos));
            o[..4].copy_from_slice(&sample_fixed_u32(data, w, x0, y0).to_le_bytes());
            o[4..].copy_from_slice(&sample_fixed_u32(data, w, x1, y1).to_le_bytes());
        }
        pos = i32x4_add(pos, i32x4_add(d, i32x4_add(d, dd)));
        d = i32x4_add(d, dd2);
    }
    if let Some(o) = pairs.into_remainder().get_mut(..4) {
        let (i0, _, fx, fy) = at(pos);
        if i0 <= lim {
            // SAFETY: i0 ≤ lim; `o` has 4 bytes; no alignment requirement.
            unsafe { v128_store32_lane::<0>(span_pair(data, row, i0, i0, fx, fy), o.as_mut_ptr() as *mut u32) };
        } else {
            let (x, y) = (i32x4_extract_lane::<0>(pos), i32x4_extract_lane::<1>(pos));
            o.copy_from_slice(&sample_fixed_u32(data, w, x, y).to_le_bytes());
        }
    }
    true
}

/// The bilinear samples of the 2×2 blocks at byte indices `i0` and `i1` of
/// `data` (rows `row` bytes apart) with fractions `fx`, `fy` (each spread over
/// its pixel's four u16 lanes), as RGBA bytes in the low 8 bytes; the integer
/// arithmetic of [`sample_u32_at`].
///
/// # Safety
/// `i + row + 8 ≤ data.len()` for both indices.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
#[inline(always)]
unsafe fn span_pair(
    data: &[u8],
    row: usize,
    i0: u32,
    i1: u32,
    fx: core::arch::wasm32::v128,
    fy: core::arch::wasm32::v128,
) -> core::arch::wasm32::v128 {
    use core::arch::wasm32::*;
    let (i0, i1, s) = (i0 as usize, i1 as usize, data.as_ptr());
    // SAFETY: bytes i..i + 8 and i + row..i + row + 8 are in `data` (the
    // caller's guarantee); v128 lane loads have no alignment requirement.
    let (a, b) = unsafe {
        let a = v128_load64_lane::<1>(v128_load64_zero(s.add(i0) as *const u64), s.add(i1) as *const u64);
        let b = v128_load64_lane::<1>(v128_load64_zero(s.add(i0 + row) as *const u64), s.add(i1 + row) as *const u64);
        (a, b)
    };
    // Left and right pixels of both blocks' rows, widened to u16.
    let a = i32x4_shuffle::<0, 2, 1, 3>(a, a);
    let b = i32x4_shuffle::<0, 2, 1, 3>(b, b);
    let (al, ar) = (u16x8_extend_low_u8x16(a), u16x8_extend_high_u8x16(a));
    let (bl, br) = (u16x8_extend_low_u8x16(b), u16x8_extend_high_u8x16(b));
    let lerp = |p: v128, q: v128, f: v128| {
        // p·(256 − f) + q·f + 128 ≤ 255·256 + 128 in each u16 lane.
        let (full, round) = (u16x8_splat(256), u16x8_splat(128));
        u16x8_shr(u16x8_add(u16x8_add(u16x8_mul(p, u16x8_sub(full, f)), u16x8_mul(q, f)), round), 8)
    };
    let v = lerp(lerp(al, ar, fx), lerp(bl, br, fx), fy);
    u8x16_narrow_i16x8(v, v)
}

/// The pixels whose centres may lie in `q`: its bounding box grown by a
/// hair, clipped to a `width` × `height` buffer; `None` when empty or not finite.
pub fn quad_rect(q: &Quad, width: usize, height: usize) -> Option<Rect> {
    let (x0, y0, x1, y1) = q.bounds();
    if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
        return None;
    }
    let lo = |v: f32, n: usize| ((v - 1e-3).ceil().max(0.0) as usize).min(n);
    let hi = |v: f32, n: usize| {
        let e = (v + 1e-3).floor() + 1.0;
        if e <= 0.0 {
            0
        } else {
            (e as usize).min(n)
        }
    };
    let r = Rect { x0: lo(x0, width), y0: lo(y0, height), x1: hi(x1, width), y1: hi(y1, height) };
    (r.width() > 0 && r.height() > 0).then_some(r)
}

/// A destination quad ready for per-pixel inside tests.
///
/// Inside means: the inverse map gives (u, v) in `[0,1]²` grown by
/// [`UV_TOL`] — for a regular (convex) quad that is all there is. For a
/// collapsed, concave or self-intersecting quad the pixel must also lie in
/// the quad's polygon, so that the fold of its bilinear image does not spill
/// over its neighbours; (u, v) is then the preimage in `[0,1]²`.
#[derive(Clone, Copy, Debug)]
pub struct DstQuad {
    /// The destination quad.
    pub quad: Quad,
    /// Its inverse bilinear map (Eq. 4.13–4.15).
    pub inv: InverseBilinear,
    /// For a regular quad, its edges as `nx·x + ny·y + c` = signed distance
    /// in pixels, positive inside: a cheap rejection before the inverse map.
    edges: [[f32; 3]; 4],
}

/// Pixels farther than this outside an edge of a regular quad are rejected
/// without solving the inverse map.
const EDGE_REJECT_PX: f32 = 0.01;

impl DstQuad {
    /// The destination quad `quad` with its inverse map and, for a regular quad, its edges.
    pub fn new(quad: &Quad) -> Self {
        let inv = InverseBilinear::new(quad);
        let mut edges = [[0.0; 3]; 4];
        if inv.is_regular() {
            let sign = if quad.signed_area2() > 0.0 { 1.0 } else { -1.0 };
            for (i, e) in edges.iter_mut().enumerate() {
                let (a, b) = (quad.0[i], quad.0[(i + 1) % 4]);
                let (dx, dy) = (b.x - a.x, b.y - a.y);
                let len = (dx * dx + dy * dy).sqrt().max(1e-12);
                // Inside is to the right of a→b for clockwise-on-screen order (sign > 0).
                let (nx, ny) = (-dy / len * sign, dx / len * sign);
                *e = [nx, ny, -(nx * a.x + ny * a.y)];
            }
        }
        DstQuad { quad: *quad, inv, edges }
    }

    /// [`DstQuad::hit`] helped by the (u, v) of a neighbouring pixel: a
    /// Newton step from `guess` replaces the quadratic (for a quad that is not
    /// convex, only when it lands in `[0,1]²`; otherwise the full solve decides).
    #[inline]
    pub fn hit_near(&self, x: f32, y: f32, guess: Option<(f32, f32)>) -> Option<(f32, f32)> {
        self.hit_near_from(x, y, guess, false)
    }

    /// [`DstQuad::hit_near`]; with `predicted` the guess is an interpolation
    /// of nearby solutions, and one Newton step is tried first.
    #[inline]
    pub fn hit_near_from(&self, x: f32, y: f32, guess: Option<(f32, f32)>, predicted: bool) -> Option<(f32, f32)> {
        let Some((u0, v0)) = guess else { return self.hit(x, y) };
        if !self.covers(x, y) {
            return None;
        }
        let solved = if predicted {
            self.inv.refine1(u0, v0, x, y).or_else(|| self.inv.refine(u0, v0, x, y))
        } else {
            self.inv.refine(u0, v0, x, y)
        };
        if let Some((u, v)) = solved {
            let t = UV_TOL;
            if u >= -t && u <= 1.0 + t && v >= -t && v <= 1.0 + t {
                return Some((u, v));
            }
            if self.inv.is_regular() {
                return None;
            }
        }
        self.hit(x, y)
    }

    /// For a regular quad, the x-interval `[lo, hi]` of row `y` that passes
    /// the edge test (empty when `lo > hi`); `None` for other quads (test
    /// each pixel with [`DstQuad::covers`]).
    #[inline]
    pub fn row_span(&self, y: f32) -> Option<(f32, f32)> {
        if !self.inv.is_regular() {
            return None;
        }
        let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
        for e in &self.edges {
            // e0·x + e1·y + e2 ≥ −tol
            let rhs = -EDGE_REJECT_PX - e[1] * y - e[2];
            // (Comparisons rather than `f32::max`/`min`, library calls in wasm.)
            if e[0] > 1e-9 {
                let t = rhs / e[0];
                lo = if t > lo { t } else { lo };
            } else if e[0] < -1e-9 {
                let t = rhs / e[0];
                hi = if t < hi { t } else { hi };
            } else if rhs > 0.0 {
                return Some((1.0, 0.0));
            }
        }
        Some((lo, hi))
    }

    /// Whether (x, y) is inside, without computing (u, v): the edge test for
    /// a regular quad, the polygon test otherwise.
    #[inline]
    pub fn covers(&self, x: f32, y: f32) -> bool {
        if self.inv.is_regular() {
            // (Comparisons rather than `f32::min`, a library call in wasm; NaN is outside.)
            let d = |e: &[f32; 3]| e[0] * x + e[1] * y + e[2] >= -EDGE_REJECT_PX;
            let [e0, e1, e2, e3] = &self.edges;
            d(e0) & d(e1) & d(e2) & d(e3)
        } else {
            self.quad.polygon_contains(x, y)
        }
    }

    /// `Some((u, v))` when (x, y) is inside (see the type's doc).
    #[inline]
    pub fn hit(&self, x: f32, y: f32) -> Option<(f32, f32)> {
        if self.inv.is_regular() {
            for e in &self.edges {
                if e[0] * x + e[1] * y + e[2] < -EDGE_REJECT_PX {
                    return None;
                }
            }
            self.inv.contains(x, y, UV_TOL)
        } else if self.quad.polygon_contains(x, y) {
            Some(self.inv.map(x, y))
        } else {
            None
        }
    }
}

/// The backward map of Alg. 4.1 from a destination quad to a source quad.
#[derive(Clone, Copy, Debug)]
pub struct QuadMap {
    /// The destination quad (where the pixels are written).
    pub dst: DstQuad,
    /// The source quad's forward map (where they are sampled).
    pub src: Coeffs,
}

impl QuadMap {
    /// Steps 1–2 of Alg. 4.1: coefficients of both quads.
    pub fn new(src: &Quad, dst: &Quad) -> Self {
        QuadMap { dst: DstQuad::new(dst), src: src.coeffs() }
    }

    /// Step 3 for one pixel: `Some((sx, sy, u, v))` when (x, y) lies in the
    /// destination quad, with (sx, sy) the corresponding source position.
    #[inline]
    pub fn source_of(&self, x: f32, y: f32) -> Option<(f32, f32, f32, f32)> {
        let (u, v) = self.dst.hit(x, y)?;
        let (sx, sy) = self.src.eval(u as f64, v as f64);
        Some((sx as f32, sy as f32, u, v))
    }

    /// The source position for (x, y) even outside the destination quad (extrapolated, finite).
    #[inline]
    pub fn source_of_any(&self, x: f32, y: f32) -> (f32, f32) {
        let (u, v) = self.dst.inv.map(x, y);
        let (sx, sy) = self.src.eval(u as f64, v as f64);
        (sx as f32, sy as f32)
    }
}

/// Writes `px` over the destination pixel at byte index `i` with weight `alpha`
/// (Alg. 4.2 step 1.6.2's alpha blending; `alpha ≥ 1` replaces).
#[inline]
pub fn blend_pixel(dst: &mut [u8], i: usize, px: [f32; 4], alpha: f32) {
    let a = if alpha.is_nan() { 0.0 } else { alpha.clamp(0.0, 1.0) };
    if a <= 0.0 {
        return;
    }
    for c in 0..4 {
        let old = dst[i + c] as f32;
        let v = old + (px[c] - old) * a;
        dst[i + c] = (v + 0.5).clamp(0.0, 255.0) as u8;
    }
}

/// Alg. 4.1: fills the destination quad `dst_quad` of `dst` from the quad
/// `src_quad` of `src`. `weight(u, v)` is the per-pixel alpha in [0, 1]
/// (return 1.0 to replace). Returns the rectangle that was visited, or
/// `None` when the quad misses the buffer. Never allocates.
pub fn warp_quad(
    src: &RgbaView,
    src_quad: &Quad,
    dst: &mut RgbaMut,
    dst_quad: &Quad,
    mut weight: impl FnMut(f32, f32) -> f32,
) -> Option<Rect> {
    let r = quad_rect(dst_quad, dst.width, dst.height)?;
    if !src_quad.is_finite() || dst.data.len() < dst.width * dst.height * 4 {
        return None;
    }
    let map = QuadMap::new(src_quad, dst_quad);
    let w = dst.width;
    for y in r.y0..r.y1 {
        let mut prev = None;
        for x in r.x0..r.x1 {
            let hit = map.dst.hit_near(x as f32, y as f32, prev);
            prev = hit;
            if let Some((u, v)) = hit {
                let (sx, sy) = map.src.eval(u as f64, v as f64);
                let a = weight(u, v);
                if a > 0.0 {
                    blend_pixel(dst.data, (y * w + x) * 4, sample_bilinear(src, sx as f32, sy as f32), a);
                }
            }
        }
    }
    Some(r)
}

/// The compositor's former per-pixel loop, the reference for [`sample_span_fixed`].
#[cfg(any(test, feature = "selfcheck"))]
fn span_reference(data: &[u8], w: usize, p: (i32, i32), d1: (i32, i32), d2: (i32, i32), out: &mut [u8]) {
    let ((mut x, mut y), (mut dx, mut dy)) = (p, d1);
    for o in out.chunks_exact_mut(4) {
        let (xi, yi) = ((x >> 16) as usize, (y >> 16) as usize);
        let (fx, fy) = ((((x & 0xFFFF) + 128) >> 8) as u32, (((y & 0xFFFF) + 128) >> 8) as u32);
        o.copy_from_slice(&sample_u32_at(data, w, xi, yi, fx, fy).to_le_bytes());
        x = x.wrapping_add(dx);
        y = y.wrapping_add(dy);
        dx = dx.wrapping_add(d2.0);
        dy = dy.wrapping_add(d2.1);
    }
}

/// Compares the span with the reference; bytes past the last whole pixel stay untouched.
#[cfg(any(test, feature = "selfcheck"))]
fn check_span(data: &[u8], w: usize, p: (i32, i32), d1: (i32, i32), d2: (i32, i32), len: usize) -> bool {
    let (mut a, mut b) = (vec![0xA5u8; len], vec![0xA5u8; len]);
    sample_span_fixed(data, w, p, d1, d2, &mut a);
    span_reference(data, w, p, d1, d2, &mut b);
    a == b
}

/// [`sample_span_fixed`] against the per-pixel sampler on `spans` fixed-seed
/// random spans (positions near, across and far past a 41 × 29 image, steps
/// from small to any i32, lengths from 0 to 64 pixels plus a partial one,
/// the data cut short now and then): how many differ (whole pixels and the
/// untouched tail), and how many bytes were sampled nonzero. The tests run
/// it natively; `examples/span_simd_check` runs it in the SIMD build, whose
/// path the native tests cannot reach (feature `selfcheck`).
#[cfg(any(test, feature = "selfcheck"))]
pub fn span_self_check(spans: usize) -> (usize, usize) {
    // xorshift64*
    let mut state = 0x0123_4567_89AB_CDEFu64;
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    };
    let (w, h) = (41usize, 29usize);
    let data: Vec<u8> = (0..w * h * 4).map(|_| next() as u8).collect();
    let mut range = move |lo: i64, hi: i64| (lo + (next() % (hi - lo + 1) as u64) as i64) as i32;
    let (wf, hf) = ((w as i64) << 16, (h as i64) << 16);
    let mut a = vec![0u8; 4 * 64 + 3];
    let (mut bad, mut nonzero) = (0, 0);
    let any = i32::MIN as i64..=i32::MAX as i64;
    for k in 0..spans {
        let p = if k % 8 == 7 {
            (range(*any.start(), *any.end()), range(*any.start(), *any.end()))
        } else {
            (range(-3 << 16, wf + (3 << 16)), range(-3 << 16, hf + (3 << 16)))
        };
        let (d1, d2) = match k % 4 {
            0 => ((range(-1 << 17, 1 << 17), range(-1 << 17, 1 << 17)), (0, 0)),
            1 => ((range(-1 << 17, 1 << 17), range(-1 << 16, 1 << 16)), (range(-900, 900), range(-900, 900))),
            2 => (
                (range(*any.start(), *any.end()), range(*any.start(), *any.end())),
                (range(*any.start(), *any.end()), range(*any.start(), *any.end())),
            ),
            _ => ((range(-300, 300), 0), (0, range(-40, 40))),
        };
        let len = range(0, a.len() as i64) as usize;
        let n = if k % 16 == 5 { range(0, data.len() as i64) as usize } else { data.len() };
        let d = &data[..n];
        bad += !check_span(d, w, p, d1, d2, len) as usize;
        sample_span_fixed(d, w, p, d1, d2, &mut a[..len]);
        nonzero += a[..len / 4 * 4].iter().filter(|&&v| v != 0).count();
    }
    (bad, nonzero)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::Pt;

    #[test]
    fn span_matches_per_pixel_sampling() {
        let (bad, nonzero) = span_self_check(20_000);
        assert_eq!(bad, 0, "spans that differ from the per-pixel sampler");
        assert!(nonzero > 100_000, "the spans sampled the image ({nonzero} nonzero bytes)");
    }

    #[test]
    fn span_edge_cases() {
        let (w, h) = (5usize, 4usize);
        let data: Vec<u8> = (0..w * h * 4).map(|i| (i * 7 + 3) as u8).collect();
        let one = 1 << 16;
        // Whole-pixel positions return the pixels exactly, along a row.
        let mut o = [0u8; 12];
        sample_span_fixed(&data, w, (one, 2 * one), (one, 0), (0, 0), &mut o);
        assert_eq!(o[..], data[(2 * w + 1) * 4..(2 * w + 4) * 4]);
        // Half way between two pixels of a row (each channel rounded half up).
        sample_span_fixed(&data, w, (one / 2, 0), (0, 0), (0, 0), &mut o[..4]);
        let mid: Vec<u8> = (0..4).map(|c| (data[c] as u32 + data[4 + c] as u32).div_ceil(2) as u8).collect();
        assert_eq!(o[..4], mid[..]);
        // A block not inside the data is 0: below the last row, before the first.
        sample_span_fixed(&data, w, (0, (h as i32 - 1) * one), (0, -one), (0, 0), &mut o[..8]);
        assert_eq!(o[..4], [0; 4]);
        assert_eq!(o[4..8], data[(2 * w) * 4..(2 * w + 1) * 4]);
        sample_span_fixed(&data, w, (-one, -one), (0, 0), (0, 0), &mut o[..4]);
        assert_eq!(o[..4], [0; 4]);
        let extremes = [i32::MIN, i32::MIN + 1, -1, 0, 1, 0x7FFF, 0x8000, i32::MAX - 1, i32::MAX];
        for &a in &extremes {
            for &b in &extremes {
                assert!(check_span(&data, w, (a, b), (b, a), (a, b), 4 * 9 + 3));
                assert!(check_span(&data, w, (a, 0), (0, b), (b, a), 4 * 6));
            }
        }
        // Data too short for any 2×2 block, empty data, empty and partial output.
        for &(w, n) in &[(5usize, 47usize), (5, 0), (1, 4), (0, 16), (2, 16)] {
            let d = &data[..n];
            for &p in &[(0, 0), (one, 0), (0, one), (-one, -one)] {
                assert!(check_span(d, w, p, (one / 3, one / 5), (7, -9), 4 * 7 + 2), "w {w} n {n} p {p:?}");
            }
        }
        sample_span_fixed(&data, w, (0, 0), (one, 0), (0, 0), &mut []);
    }

    #[test]
    fn sampling_clamps_and_interpolates() {
        let data: Vec<u8> = vec![0, 0, 0, 255, 100, 0, 0, 255];
        let img = RgbaView::new("t", &data, 2, 1).unwrap();
        assert_eq!(sample_bilinear(&img, 0.5, 0.0)[0], 50.0);
        assert_eq!(sample_bilinear(&img, -3.0, 7.0)[0], 0.0);
        assert_eq!(sample_bilinear(&img, 9.0, 0.0)[0], 100.0);
        assert_eq!(sample_bilinear(&img, f32::NAN, f32::INFINITY)[0], 0.0);
    }

    #[test]
    fn rect_of_a_far_quad_is_none() {
        let q = Quad::new(Pt::new(-50.0, -50.0), Pt::new(-40.0, -50.0), Pt::new(-40.0, -40.0), Pt::new(-50.0, -40.0));
        assert!(quad_rect(&q, 10, 10).is_none());
    }
}
