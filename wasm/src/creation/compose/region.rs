//! The mouth region of one frame and its paste (thesis §4.4.3–4.4.5): in
//! the full case Alg. 4.3 cuts the target division at the face contour and
//! Alg. 4.4 fills and smooths the cut ([`crate::mouth_region`]); the kept
//! mask is feathered and V″ pasted over the output with that alpha.

use super::paint::box_bounds;
use super::Compositor;
use crate::bilinear::Quad;
use crate::edges::{edge_binary_from, Rect};
use crate::frame::RgbaView;
use crate::mouth_region;
use crate::points::P;
use crate::quads::N_SCALING_QUADS;

impl Compositor {
    /// The pasting alpha over R1 into `alpha`: Alg. 4.3–4.4 in the full case
    /// (`reduced` false, with `extract`), the division itself otherwise,
    /// feathered. `tq` are the target division's quads.
    pub(super) fn region_alpha(&mut self, r1: Rect, tq: &[Quad; N_SCALING_QUADS], reduced: bool) {
        let (ww, wh) = (self.win.width(), self.win.height());
        let p = self.photo_pts;
        let (w1, h1) = (r1.width(), r1.height());
        let extract = self.params.extract && !reduced;
        self.extracted = extract;
        if extract {
            let view = RgbaView { data: &self.vbuf, width: ww, height: wh };
            let margin = 2.0 * self.ps;
            let (bx0, by0, bx1, by1) = box_bounds(tq);
            let ox = (self.win.x0 + r1.x0) as f32;
            let oy = (self.win.y0 + r1.y0) as f32;
            let r2 = Rect::from_corners_clipped(bx0 - ox, by0 - oy, bx1 - ox, by1 - oy, margin, w1, h1);
            let corner_y = (p[P::P8_4].y + p[P::P8_3].y) * 0.5 - oy;
            let side_start = if corner_y.is_finite() { corner_y.clamp(0.0, h1 as f32) as usize } else { 0 };
            // Alg. 4.3's scans start below R2 and at the corners' row: no edges are needed above.
            let first_row = if r2.height() > 0 && r2.width() > 0 { side_start.min(r2.y1) } else { side_start };
            edge_binary_from(&view, r1, self.params.edge_threshold, r1.y0 + first_row, &mut self.edges);
            mouth_region::extract(&mut self.edges, w1, h1, r2, side_start, self.params.h_edge, &mut self.bprime);
            let k =
                if self.params.smooth_k > 0 { self.params.smooth_k } else { (3.0 * self.ps).round().max(1.0) as usize };
            mouth_region::fill_and_smooth(&self.bprime, w1, h1, k, &mut self.keep);
            for (y, krow) in self.keep.chunks_exact_mut(w1.max(1)).take(h1).enumerate() {
                let row = (y + r1.y0) * ww + r1.x0;
                for (k, &t) in krow.iter_mut().zip(&self.inside[row..row + w1]) {
                    *k &= (t != 0) as u8;
                }
            }
        } else {
            self.keep.clear();
            for y in 0..h1 {
                let row = (y + r1.y0) * ww + r1.x0;
                self.keep.extend(self.inside[row..row + w1].iter().map(|&t| (t != 0) as u8));
            }
        }
        let fw = if self.params.feather_px > 0.0 { self.params.feather_px } else { (6.0 * self.ps).max(3.0) };
        mouth_region::feather(&self.keep, w1, h1, fw, &mut self.dist, &mut self.alpha);
    }

    /// Pastes V″ over `out` (photo-sized RGBA) with the alpha of
    /// [`Compositor::region_alpha`] (times the fade with `reduced`):
    /// `out + (V″ − out) · alpha`, rounded, a run of opaque pixels copied.
    /// Returns the bounding box of the pixels written and their number.
    pub(super) fn paste(&self, out: &mut [u8], r1: Rect, reduced: bool) -> (Rect, usize) {
        let ww = self.win.width();
        let (w1, h1) = (r1.width(), r1.height());
        let mut region = Rect { x0: usize::MAX, y0: usize::MAX, x1: 0, y1: 0 };
        let mut pasted = 0;
        for y in 0..h1 {
            let wy = y + r1.y0;
            let gy = wy + self.win.y0;
            let gx0 = r1.x0 + self.win.x0;
            let orow = &mut out[(gy * self.pw + gx0) * 4..(gy * self.pw + gx0 + w1) * 4];
            let vrow = &self.vbuf[(wy * ww + r1.x0) * 4..(wy * ww + r1.x0 + w1) * 4];
            let arow = &self.alpha[y * w1..(y + 1) * w1];
            let frow = &self.fade[wy * ww + r1.x0..wy * ww + r1.x0 + w1];
            let (mut first, mut last) = (usize::MAX, 0);
            let alpha_at = |x: usize| arow[x] * if reduced { frow[x] } else { 1.0 };
            let mut x = 0;
            while x < w1 {
                let a = alpha_at(x);
                if a.is_nan() || a <= 0.0 {
                    x += 1;
                    continue;
                }
                first = first.min(x);
                if a >= 1.0 {
                    // A run of opaque pixels: one copy.
                    let start = x;
                    x += 1;
                    while x < w1 && alpha_at(x) >= 1.0 {
                        x += 1;
                    }
                    orow[start * 4..x * 4].copy_from_slice(&vrow[start * 4..x * 4]);
                    pasted += x - start;
                    last = x - 1;
                    continue;
                }
                let (o, n) = (&mut orow[x * 4..x * 4 + 4], &vrow[x * 4..x * 4 + 4]);
                for ch in 0..4 {
                    let old = o[ch] as f32;
                    o[ch] = (old + (n[ch] as f32 - old) * a + 0.5).clamp(0.0, 255.0) as u8;
                }
                pasted += 1;
                last = x;
                x += 1;
            }
            if first != usize::MAX {
                region.x0 = region.x0.min(gx0 + first);
                region.x1 = region.x1.max(gx0 + last + 1);
                region.y0 = region.y0.min(gy);
                region.y1 = region.y1.max(gy + 1);
            }
        }
        (region, pasted)
    }
}
