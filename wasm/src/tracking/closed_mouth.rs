//! Detection of closed-mouth shapes (thesis §3.4, Alg. 3.2) and correction of
//! the inner-mouth points of a closed mouth (§3.5.3, Alg. 3.4) with the
//! green-channel edge image of Alg. 3.3 ([`crate::edges`]).
//!
//! Alg. 3.2: h1 = |2.7.y − 2.9.y|, h2 = |2.6.y − 2.8.y|, h3 = |2.2.y − 2.3.y|;
//! S_i = (h_i ≤ 1 px). Alg. 3.4 then checks, with `white_pixels`, that no edge
//! separates the two points (they lie on the same closed lips) and makes
//! them meet; where an edge separates them the flag is cleared.
//!
//! Choices where the text is silent or garbled:
//! - **The 1 px** of Eq. 3.2–3.4 was at the thesis's 640×480 (an 80 px mouth);
//!   we scale it by [`crate::points::pixel_scale`] of the first frame (so a
//!   100 px mouth uses 1.25 px), never below 1 px.
//! - **Steps 2.1.1–2.1.3** came out of the PDF twice and differently
//!   ("2.6.y = 2.0", "2.6.y = 2.9.y", "2.8.y = 2.9.y"). What makes sense, and
//!   what step 2.1.1 says, is that the inner upper point of each side meets
//!   its lower partner: 2.7.y = 2.9.y and 2.6.y = 2.8.y. We apply it to each
//!   side whose segment has no white pixel (the text's "or" would otherwise
//!   flatten an open side too), and clear S1/S2 when neither side qualified
//!   (step 2.2). Moving the upper point (not the lower one) follows §3.1.2:
//!   on closing, the inner upper points are the ones pulled upwards by the
//!   revealed skin and wrinkles.
//! - **Step 3** is as written: 2.2 and 2.3 both go to their average.
//! - **white_pixels(p1, p2)** counts edge pixels on the vertical segment at
//!   the mean x of the two points (after balancing, §3.3.4, they share x).

use crate::edges::{edge_binary, white_pixels_vertical, Rect};
use crate::frame::RgbaView;
use crate::points::{MouthPoints, P};

/// Alg. 3.2: the flags [S1, S2, S3] for closeness threshold `max_h` (px).
pub fn detect(m: &MouthPoints, max_h: f32) -> [bool; 3] {
    let h = |a: P, b: P| (m[a].y - m[b].y).abs();
    let ok = |v: f32| v.is_finite() && v <= max_h;
    [ok(h(P::P2_7, P::P2_9)), ok(h(P::P2_6, P::P2_8)), ok(h(P::P2_2, P::P2_3))]
}

/// The rectangle of the edge image Alg. 3.4 needs: the inner-mouth points with
/// a 2 px margin, clipped to the image.
pub fn inner_rect(m: &MouthPoints, width: usize, height: usize) -> Rect {
    let pts = [P::P2_7, P::P2_9, P::P2_6, P::P2_8, P::P2_2, P::P2_3];
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for p in pts {
        let q = m[p];
        if q.is_finite() {
            x0 = x0.min(q.x);
            y0 = y0.min(q.y);
            x1 = x1.max(q.x);
            y1 = y1.max(q.y);
        }
    }
    if x0 > x1 {
        return Rect { x0: 0, y0: 0, x1: 0, y1: 0 };
    }
    Rect::from_corners_clipped(x0, y0, x1, y1, 2.0, width, height)
}

/// Alg. 3.4 on the binary edge image `b` of rectangle `r`: corrects `m` in
/// place and returns the flags after correction.
pub fn correct(m: &mut MouthPoints, flags: [bool; 3], b: &[u8], r: Rect) -> [bool; 3] {
    let white = |m: &MouthPoints, a: P, c: P| {
        let x = (m[a].x + m[c].x) * 0.5;
        white_pixels_vertical(b, r, x, m[a].y, m[c].y)
    };
    let [mut s1, mut s2, mut s3] = flags;
    if s1 || s2 {
        let left = white(m, P::P2_7, P::P2_9) == 0;
        let right = white(m, P::P2_6, P::P2_8) == 0;
        if left {
            m[P::P2_7].y = m[P::P2_9].y;
        }
        if right {
            m[P::P2_6].y = m[P::P2_8].y;
        }
        // A side is reported closed when its points were made to meet; with
        // neither side, both flags are cleared (step 2.2).
        s1 = left;
        s2 = right;
    }
    if s3 {
        if white(m, P::P2_2, P::P2_3) == 0 {
            let avg = (m[P::P2_2].y + m[P::P2_3].y) * 0.5;
            m[P::P2_2].y = avg;
            m[P::P2_3].y = avg;
        } else {
            s3 = false;
        }
    }
    [s1, s2, s3]
}

/// Alg. 3.2 + 3.3 + 3.4 with a reused edge buffer.
#[derive(Clone, Debug)]
pub struct ClosedMouth {
    /// Alg. 3.2's closeness threshold in pixels (1 px at the thesis's scale).
    pub max_h: f32,
    /// Alg. 3.3's edge threshold t.
    pub edge_threshold: f32,
    edges: Vec<u8>,
}

impl ClosedMouth {
    /// A detector for Alg. 3.2 with `max_h` the closed-mouth height (1 thesis pixel, scaled) and `edge_threshold` Alg. 3.3's t.
    pub fn new(max_h: f32, edge_threshold: f32) -> Self {
        ClosedMouth { max_h, edge_threshold, edges: Vec::new() }
    }

    /// Makes room for edge images of up to `n` pixels.
    pub fn reserve(&mut self, n: usize) {
        self.edges.reserve(n.saturating_sub(self.edges.len()));
    }

    /// Detects closed-mouth shapes in `m` and corrects it on `img`; returns [S1, S2, S3].
    pub fn run(&mut self, img: &RgbaView, m: &mut MouthPoints) -> [bool; 3] {
        let flags = detect(m, self.max_h);
        if !flags.iter().any(|&f| f) {
            return flags;
        }
        let r = inner_rect(m, img.width, img.height);
        edge_binary(img, r, self.edge_threshold, &mut self.edges);
        correct(m, flags, &self.edges, r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::fit_to_box;

    #[test]
    fn detect_thresholds() {
        let mut m = fit_to_box(100.0, 200.0, 180.0, 232.0).unwrap();
        m[P::P2_9].y = m[P::P2_7].y + 0.9;
        m[P::P2_8].y = m[P::P2_6].y + 3.0;
        m[P::P2_3].y = m[P::P2_2].y - 1.0;
        assert_eq!(detect(&m, 1.0), [true, false, true]);
        m[P::P2_3].y = f32::NAN;
        assert_eq!(detect(&m, 1.0), [true, false, false]);
    }

    #[test]
    fn correction_meets_without_edges_and_clears_with_edges() {
        let mut m = fit_to_box(10.0, 10.0, 50.0, 30.0).unwrap();
        let r = Rect { x0: 0, y0: 0, x1: 60, y1: 40 };
        m[P::P2_7].y = 20.0;
        m[P::P2_9].y = 20.8;
        m[P::P2_6].y = 20.0;
        m[P::P2_8].y = 24.0;
        m[P::P2_2].y = 20.0;
        m[P::P2_3].y = 21.0;
        let flags = detect(&m, 1.0);
        assert_eq!(flags, [true, false, true]);
        // No edges anywhere: everything meets.
        let b = vec![0u8; 60 * 40];
        let mut c = m;
        let out = correct(&mut c, flags, &b, r);
        assert_eq!(c[P::P2_7].y, 20.8);
        assert_eq!(c[P::P2_6].y, 24.0);
        assert_eq!(c[P::P2_2].y, 20.5);
        assert_eq!(c[P::P2_3].y, 20.5);
        assert_eq!(out, [true, true, true]);
        // Edges everywhere: nothing moves, flags cleared.
        let b = vec![1u8; 60 * 40];
        let mut c = m;
        assert_eq!(correct(&mut c, flags, &b, r), [false, false, false]);
        assert_eq!(c, m);
    }
}
