//! Edge detection by the Sobel operator and bi-level thresholding in the green
//! channel (thesis §3.5.1–3.5.2, Alg. 3.3, Eq. 3.5–3.6, Fig. 3.17).
//!
//! The green value of lips and the inner mouth is much lower than that of skin
//! and teeth (§3.5.1), so edges of the green channel outline the mouth. Used by
//! the closed-mouth correction (Alg. 3.4) and the mouth-region extraction (Alg. 4.3).

use crate::frame::RgbaView;

/// The thesis's threshold `t` (§3.5.2: "t = 100 in this study"; §5.1 also uses 190).
pub const DEFAULT_EDGE_THRESHOLD: f32 = 100.0;

/// An axis-aligned pixel rectangle, `x0..x1` × `y0..y1` (end exclusive).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Rect {
    /// First column.
    pub x0: usize,
    /// First row.
    pub y0: usize,
    /// Column after the last.
    pub x1: usize,
    /// Row after the last.
    pub y1: usize,
}

impl Rect {
    /// x1 − x0, 0 when empty.
    pub fn width(&self) -> usize {
        self.x1.saturating_sub(self.x0)
    }
    /// y1 − y0, 0 when empty.
    pub fn height(&self) -> usize {
        self.y1.saturating_sub(self.y0)
    }
    /// The rectangle spanned by two corners given in float pixels, grown by
    /// `margin` and clipped to a `width` × `height` image.
    pub fn from_corners_clipped(ax: f32, ay: f32, bx: f32, by: f32, margin: f32, width: usize, height: usize) -> Rect {
        let clip = |v: f32, hi: usize| -> usize {
            if v.is_nan() {
                0
            } else {
                v.clamp(0.0, hi as f32) as usize
            }
        };
        Rect {
            x0: clip(ax.min(bx) - margin, width),
            y0: clip(ay.min(by) - margin, height),
            x1: clip(ax.max(bx) + margin + 1.0, width),
            y1: clip(ay.max(by) + margin + 1.0, height),
        }
    }
}

/// Eq. 3.5, the Sobel magnitude |Gy| + |Gx| of the green channel at (x, y),
/// with z1…z9 the 3×3 neighbourhood in row order; the image border is
/// replicated so every pixel has one.
#[inline]
pub fn sobel_green(img: &RgbaView, x: usize, y: usize) -> f32 {
    let (xi, yi) = (x as isize, y as isize);
    let g = |dx: isize, dy: isize| img.pixel_clamped(xi + dx, yi + dy)[1] as f32;
    let (z1, z2, z3) = (g(-1, -1), g(0, -1), g(1, -1));
    let (z4, z6) = (g(-1, 0), g(1, 0));
    let (z7, z8, z9) = (g(-1, 1), g(0, 1), g(1, 1));
    ((z7 + 2.0 * z8 + z9) - (z1 + 2.0 * z2 + z3)).abs() + ((z3 + 2.0 * z6 + z9) - (z1 + 2.0 * z4 + z7)).abs()
}

/// Alg. 3.3 over the rectangle `r`: `out[(y - r.y0) * r.width() + (x - r.x0)]`
/// is 1 where the Sobel magnitude exceeds `t` (Eq. 3.6), else 0. `out` is
/// resized and reused.
pub fn edge_binary(img: &RgbaView, r: Rect, t: f32, out: &mut Vec<u8>) {
    edge_binary_from(img, r, t, r.y0, out)
}

/// Columns per chunk of [`edge_binary_from`]'s row buffers (on the stack).
const CHUNK: usize = 256;

/// [`edge_binary`] computed only for the rows of `r` from `y_from` (image
/// row) down; the rows above are left 0. The same values as [`sobel_green`],
/// in integers: each image row's green is copied once into a contiguous
/// rolling buffer, the vertical [1, 2, 1] and [−1, 0, 1] sums are formed per
/// column, then the horizontal ones (Eq. 3.5 is separable), in chunks of
/// columns so the buffers stay on the stack.
pub fn edge_binary_from(img: &RgbaView, r: Rect, t: f32, y_from: usize, out: &mut Vec<u8>) {
    let w = r.width();
    out.clear();
    out.resize(w * r.height(), 0);
    let (iw, ih) = (img.width, img.height);
    if iw == 0 || ih == 0 || img.data.len() < iw * ih * 4 || t.is_nan() {
        return;
    }
    // The magnitude is an integer in 0..=2040: `m > t` ⇔ `m > ⌊t⌋` (clamped).
    let thr = t.floor().clamp(-1.0, 2040.0) as i16;
    let ys = r.y0.max(y_from);
    if ys >= r.y1 {
        return;
    }
    let d = img.data;
    let mut rows = [[0u8; CHUNK + 2]; 3];
    let mut v1 = [0i16; CHUNK + 2];
    let mut v2 = [0i16; CHUNK + 2];
    let mut x0 = r.x0;
    while x0 < r.x1 {
        let n = (r.x1 - x0).min(CHUNK);
        // rows[(l + 1) % 3] holds logical row l (l ≥ −1; rows outside the image clamped).
        load_green(d, iw, ih, &mut rows[ys % 3], ys.saturating_sub(1), x0, n);
        load_green(d, iw, ih, &mut rows[(ys + 1) % 3], ys, x0, n);
        for y in ys..r.y1 {
            load_green(d, iw, ih, &mut rows[(y + 2) % 3], y + 1, x0, n);
            let (a, b, c) = (&rows[y % 3][..n + 2], &rows[(y + 1) % 3][..n + 2], &rows[(y + 2) % 3][..n + 2]);
            for ((((s, df), &a), &b), &c) in v1[..n + 2].iter_mut().zip(v2[..n + 2].iter_mut()).zip(a).zip(b).zip(c) {
                let (a, b, c) = (a as i16, b as i16, c as i16);
                *s = a + 2 * b + c;
                *df = c - a;
            }
            let o = &mut out[(y - r.y0) * w + (x0 - r.x0)..(y - r.y0) * w + (x0 - r.x0) + n];
            let (v1, v2) = (&v1[..n + 2], &v2[..n + 2]);
            for (k, o) in o.iter_mut().enumerate() {
                let gy = v2[k] + 2 * v2[k + 1] + v2[k + 2];
                let gx = v1[k + 2] - v1[k];
                *o = (gy.abs() + gx.abs() > thr) as u8;
            }
        }
        x0 += n;
    }
}

/// Green of image row `y` (clamped) at columns `x0 − 1 .. x0 + n + 1`
/// (clamped) into `g`: one row of [`edge_binary_from`]'s rolling buffer.
#[inline(always)]
fn load_green(d: &[u8], iw: usize, ih: usize, g: &mut [u8; CHUNK + 2], y: usize, x0: usize, n: usize) {
    let stride = iw * 4;
    let row = &d[y.min(ih - 1) * stride..(y.min(ih - 1) + 1) * stride];
    let g = &mut g[..n + 2];
    // Columns inside the image: x0 − 1 + j for j in ja..jb.
    let ja = (x0 == 0) as usize;
    let jb = (iw + 1).saturating_sub(x0).clamp(ja, n + 2);
    if ja < jb {
        let px = &row[(x0 + ja - 1) * 4..(x0 + jb - 1) * 4];
        for (o, p) in g[ja..jb].iter_mut().zip(px.chunks_exact(4)) {
            *o = p[1];
        }
    }
    if ja > 0 {
        g[0] = row[1];
    }
    let last = row[stride - 3];
    g[jb..].fill(last);
}

/// Counts edge pixels (value 1) on the straight segment from (x, ya) to
/// (x, yb) in the binary image `b` of rectangle `r`: the `white_pixels`
/// function of Alg. 3.4, which always runs vertically between two points of
/// nearly the same x. Pixels outside `r` count as not white.
pub fn white_pixels_vertical(b: &[u8], r: Rect, x: f32, ya: f32, yb: f32) -> usize {
    if !(x.is_finite() && ya.is_finite() && yb.is_finite()) {
        return 0;
    }
    let xi = x.round();
    if xi < r.x0 as f32 || xi >= r.x1 as f32 {
        return 0;
    }
    let col = xi as usize - r.x0;
    let (lo, hi) = (ya.min(yb).round(), ya.max(yb).round());
    let mut n = 0;
    let mut y = lo.max(r.y0 as f32);
    while y <= hi && y < r.y1 as f32 {
        n += b[(y as usize - r.y0) * r.width() + col] as usize;
        y += 1.0;
    }
    n
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gray(w: usize, h: usize, f: impl Fn(usize, usize) -> u8) -> Vec<u8> {
        let mut v = vec![255u8; w * h * 4];
        for y in 0..h {
            for x in 0..w {
                v[(y * w + x) * 4 + 1] = f(x, y);
            }
        }
        v
    }

    /// Alg. 3.3 pixel by pixel through [`sobel_green`].
    fn ref_edge_binary_from(img: &RgbaView, r: Rect, t: f32, y_from: usize) -> Vec<u8> {
        let mut out = vec![0u8; r.width() * r.height()];
        for y in r.y0.max(y_from)..r.y1 {
            for x in r.x0..r.x1 {
                out[(y - r.y0) * r.width() + x - r.x0] = (sobel_green(img, x, y) > t) as u8;
            }
        }
        out
    }

    /// Random images (noise, steps, flat areas), rectangles inside, across and
    /// beyond the border, `y_from` above, inside and below them, and
    /// thresholds around the integer magnitudes (fixed seed).
    #[test]
    fn edge_binary_from_matches_sobel_green() {
        let mut seed = 0x5851_f42d_4c95_7f2du64;
        let mut rnd = |n: usize| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed % n.max(1) as u64) as usize
        };
        let mut out = Vec::new();
        for case in 0..400 {
            let (w, h) = match case % 10 {
                0 => (1, 1 + rnd(20)),
                1 => (1 + rnd(20), 1),
                2 => (2, 2),
                3 => (300 + rnd(300), 1 + rnd(6)), // wider than a chunk
                _ => (1 + rnd(64), 1 + rnd(40)),
            };
            let style = rnd(3);
            let amp = [255, 60, 8][rnd(3)];
            let salt = rnd(1 << 30);
            let noise = |x: usize, y: usize| {
                (((x * 73_856_093) ^ (y * 19_349_663) ^ salt).wrapping_mul(2_654_435_761) >> 7) % (amp + 1)
            };
            let data = gray(w, h, |x, y| match style {
                0 => noise(x, y) as u8,
                1 => (if x * 3 + y * 2 > w + h { amp } else { 0 }) as u8,
                _ => ((x * 37 + y * 11) % (amp + 1)) as u8,
            });
            let img = RgbaView::new("test", &data, w, h).unwrap();
            let x0 = rnd(w + 2);
            let y0 = rnd(h + 2);
            let r = match case % 7 {
                0 => Rect { x0: 0, y0: 0, x1: w, y1: h },
                1 => Rect { x0, y0, x1: x0, y1: y0 + 3 },   // empty
                2 => Rect { x0, y0, x1: w + 3, y1: h + 2 }, // beyond the border
                _ => Rect { x0, y0, x1: x0 + rnd(w + 2), y1: y0 + rnd(h + 2) },
            };
            let y_from = match case % 4 {
                0 => 0,
                1 => r.y1 + rnd(3), // beyond the rect
                _ => r.y0 + rnd(r.height() + 1),
            };
            let t = [
                0.0,
                99.0,
                100.0,
                100.5,
                -1.0,
                -3.5,
                2040.0,
                2039.9,
                f32::NAN,
                f32::INFINITY,
                f32::NEG_INFINITY,
                7.0,
                31.999,
            ][rnd(13)];
            edge_binary_from(&img, r, t, y_from, &mut out);
            assert_eq!(
                out,
                ref_edge_binary_from(&img, r, t, y_from),
                "case {case}: {w}×{h}, {r:?}, from {y_from}, t {t}"
            );
        }
    }

    #[test]
    fn sobel_matches_hand_computed_3x3() {
        // Green values
        //  10 20 30
        //  40 50 60
        //  70 80 90
        // Gy = (70+160+90)-(10+40+30) = 240; Gx = (30+120+90)-(10+80+70) = 80.
        let data = gray(3, 3, |x, y| (10 + 10 * x + 30 * y) as u8);
        let img = RgbaView::new("test", &data, 3, 3).unwrap();
        assert_eq!(sobel_green(&img, 1, 1), 320.0);
        // At the corner (0,0) the border is replicated:
        //  10 10 20 / 10 10 20 / 40 40 50 → Gy = 170-50 = 120, Gx = 110-70 = 40.
        assert_eq!(sobel_green(&img, 0, 0), 160.0);
    }

    #[test]
    fn threshold_is_strictly_greater() {
        // A vertical step of 25 gives |Gx| = 4·25 = 100 on the step: not an edge at t = 100.
        let data = gray(6, 4, |x, _| if x < 3 { 0 } else { 25 });
        let img = RgbaView::new("test", &data, 6, 4).unwrap();
        let r = Rect { x0: 0, y0: 0, x1: 6, y1: 4 };
        let mut b = Vec::new();
        edge_binary(&img, r, 100.0, &mut b);
        assert!(b.iter().all(|&v| v == 0));
        edge_binary(&img, r, 99.0, &mut b);
        assert_eq!(b[2], 1);
        assert_eq!(b[3], 1);
        assert_eq!(b[0], 0);
        assert_eq!(white_pixels_vertical(&b, r, 2.0, 0.0, 3.0), 4);
        assert_eq!(white_pixels_vertical(&b, r, 0.0, 0.0, 3.0), 0);
        assert_eq!(white_pixels_vertical(&b, r, 40.0, 0.0, 3.0), 0);
        assert_eq!(white_pixels_vertical(&b, r, f32::NAN, 0.0, 3.0), 0);
    }

    #[test]
    fn rect_clips_to_image() {
        let r = Rect::from_corners_clipped(-5.0, 3.0, 20.0, f32::INFINITY, 2.0, 10, 8);
        assert_eq!(r, Rect { x0: 0, y0: 1, x1: 10, y1: 8 });
    }
}
