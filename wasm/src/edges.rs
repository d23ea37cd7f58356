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
    pub x0: usize,
    pub y0: usize,
    pub x1: usize,
    pub y1: usize,
}

impl Rect {
    pub fn width(&self) -> usize {
        self.x1.saturating_sub(self.x0)
    }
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

/// [`edge_binary`] computed only for the rows of `r` from `y_from` (image
/// row) down; the rows above are left 0. The same values as [`sobel_green`],
/// in integers.
pub fn edge_binary_from(img: &RgbaView, r: Rect, t: f32, y_from: usize, out: &mut Vec<u8>) {
    let w = r.width();
    out.clear();
    out.resize(w * r.height(), 0);
    let (iw, ih) = (img.width, img.height);
    if iw == 0 || ih == 0 || img.data.len() < iw * ih * 4 {
        return;
    }
    let d = img.data;
    let stride = iw * 4;
    for y in r.y0.max(y_from)..r.y1 {
        let (ym, yc, yp) = (y.saturating_sub(1).min(ih - 1), y.min(ih - 1), (y + 1).min(ih - 1));
        let rows = [&d[ym * stride..(ym + 1) * stride], &d[yc * stride..(yc + 1) * stride], &d[yp * stride..(yp + 1) * stride]];
        let out_row = &mut out[(y - r.y0) * w..(y - r.y0 + 1) * w];
        // Green of column x in row k, the border replicated.
        let g = |k: usize, x: usize| rows[k][x.min(iw - 1) * 4 + 1] as i32;
        let sobel = |x: usize| {
            let (xm, xp) = (x.saturating_sub(1), x + 1);
            let (z1, z2, z3) = (g(0, xm), g(0, x), g(0, xp));
            let (z4, z6) = (g(1, xm), g(1, xp));
            let (z7, z8, z9) = (g(2, xm), g(2, x), g(2, xp));
            let gy = (z7 + 2 * z8 + z9) - (z1 + 2 * z2 + z3);
            let gx = (z3 + 2 * z6 + z9) - (z1 + 2 * z4 + z7);
            gy.abs() + gx.abs()
        };
        // Interior columns without clamping: green planes of the three rows side by side.
        let (xs, xe) = (r.x0.max(1), r.x1.min(iw.saturating_sub(1)));
        for x in r.x0..r.x1 {
            if x < xs || x >= xe {
                out_row[x - r.x0] = (sobel(x) as f32 > t) as u8;
            }
        }
        if xs < xe {
            let n = xe - xs;
            let (a, b, c) = (
                &rows[0][(xs - 1) * 4..(xe + 1) * 4],
                &rows[1][(xs - 1) * 4..(xe + 1) * 4],
                &rows[2][(xs - 1) * 4..(xe + 1) * 4],
            );
            let o = &mut out_row[xs - r.x0..xe - r.x0];
            for k in 0..n {
                let q = |s: &[u8], j: usize| s[(k + j) * 4 + 1] as i32;
                let gy = (q(c, 0) + 2 * q(c, 1) + q(c, 2)) - (q(a, 0) + 2 * q(a, 1) + q(a, 2));
                let gx = (q(a, 2) + 2 * q(b, 2) + q(c, 2)) - (q(a, 0) + 2 * q(b, 0) + q(c, 0));
                o[k] = ((gy.abs() + gx.abs()) as f32 > t) as u8;
            }
        }
    }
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
