//! Integral images of the sum and the sum of squares of a plane over an area
//! (the denominator of γ, Eq. 1.1 / 3.1, in O(1) per offset; see [`crate::ncc`]).

use crate::edges::Rect;
use crate::frame::Plane;
use crate::ncc_int::{to_u8_values, INT_KERNEL, MAX_INT_PIXELS, PAD};

/// Integral images of the sum and the sum of squares of a plane over an area.
#[derive(Clone, Debug)]
pub struct Integral {
    pub(super) area: Rect,
    /// (w + 1) × (h + 1), row-major; entry (i, j) = Σ over area x < x0 + i, y < y0 + j.
    sum: Vec<f64>,
    sq: Vec<f64>,
    /// The area's pixels as i16 (w × h, then [`PAD`] zeros) when they are all
    /// integers 0..=255 (`ints`), for the integer kernel.
    pix: Vec<i16>,
    ints: bool,
    /// Running sums of one row (Σ f, then Σ f²), integer build.
    run: Vec<i32>,
}

impl Default for Integral {
    fn default() -> Self {
        Integral {
            area: Rect { x0: 0, y0: 0, x1: 0, y1: 0 },
            sum: Vec::new(),
            sq: Vec::new(),
            pix: Vec::new(),
            ints: false,
            run: Vec::new(),
        }
    }
}

impl Integral {
    /// Empty integral images (sized by [`Integral::build`] or [`Integral::reserve`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Makes room for areas up to `w` × `h` so that building them later does not allocate.
    pub fn reserve(&mut self, w: usize, h: usize) {
        let n = (w + 1) * (h + 1);
        self.sum.reserve(n.saturating_sub(self.sum.len()));
        self.sq.reserve(n.saturating_sub(self.sq.len()));
        let m = w * h + PAD;
        self.pix.reserve(m.saturating_sub(self.pix.len()));
        self.run.reserve((2 * w).saturating_sub(self.run.len()));
    }

    /// The area's pixels as i16 (row stride = area width, [`PAD`] zeros at
    /// the end) when they are all integers 0..=255.
    pub fn pixels(&self) -> Option<&[i16]> {
        self.ints.then_some(&self.pix[..])
    }

    /// The area the sums cover (clipped to the plane by [`Integral::build`]).
    pub fn area(&self) -> Rect {
        self.area
    }

    /// Builds the sums of `plane` over `area` (clipped to the plane), reusing the buffers.
    pub fn build(&mut self, plane: &Plane, area: Rect) {
        let a = Rect {
            x0: area.x0.min(plane.width),
            y0: area.y0.min(plane.height),
            x1: area.x1.min(plane.width),
            y1: area.y1.min(plane.height),
        };
        let (w, h) = (a.width(), a.height());
        self.area = a;
        let stride = w + 1;
        // Every entry is written below except the first row and column: set
        // those to zero, leave the rest (no clearing of the whole buffer).
        self.sum.resize(stride * (h + 1), 0.0);
        self.sq.resize(stride * (h + 1), 0.0);
        self.sum[..stride].fill(0.0);
        self.sq[..stride].fill(0.0);
        for j in 1..=h {
            self.sum[j * stride] = 0.0;
            self.sq[j * stride] = 0.0;
        }
        // The i16 copy, checking that every value is an integer 0..=255.
        // (Not in builds without the integer kernel; stops at the first
        // value that is not, e.g. on resampled planes.)
        let mut ints = INT_KERNEL;
        if ints {
            self.pix.resize(w * h + PAD, 0);
            for j in 0..h {
                let src = &plane.data[(a.y0 + j) * plane.width + a.x0..][..w];
                if !to_u8_values(src, &mut self.pix[j * w..(j + 1) * w]) {
                    ints = false;
                    break;
                }
            }
            self.pix[w * h..].fill(0);
        }
        self.ints = ints;

        // Integer running sums of a row fit an i32 while w · 255² < 2³¹.
        // Only in wasm, where it is the faster loop; natively (x86-64) the
        // f64 loop below is (docs/decisions/005-ncc-kernels.md).
        if ints && w <= MAX_INT_PIXELS && cfg!(target_arch = "wasm32") {
            // The running sums along a row are an integer chain (exact, a
            // quarter of the latency of an f64 one) into `run`; adding the
            // previous row is then a separate, vectorised pass.
            self.run.resize(2 * w, 0);
            for j in 0..h {
                let src = &self.pix[j * w..(j + 1) * w];
                let (run_s, run_q) = self.run.split_at_mut(w);
                let (mut rs, mut rq) = (0i32, 0i32);
                for ((s, q), &v) in run_s.iter_mut().zip(run_q.iter_mut()).zip(src) {
                    let v = v as i32;
                    rs += v;
                    rq += v * v;
                    *s = rs;
                    *q = rq;
                }
                let (prev_s, cur_s) = self.sum.split_at_mut((j + 1) * stride);
                let (prev_q, cur_q) = self.sq.split_at_mut((j + 1) * stride);
                let prev_s = &prev_s[j * stride + 1..(j + 1) * stride];
                let prev_q = &prev_q[j * stride + 1..(j + 1) * stride];
                for ((c, p), &r) in cur_s[1..stride].iter_mut().zip(prev_s).zip(run_s.iter()) {
                    *c = p + r as f64;
                }
                for ((c, p), &r) in cur_q[1..stride].iter_mut().zip(prev_q).zip(run_q.iter()) {
                    *c = p + r as f64;
                }
            }
            return;
        }
        for j in 0..h {
            let src = &plane.data[(a.y0 + j) * plane.width + a.x0..][..w];
            let (prev_s, cur_s) = self.sum.split_at_mut((j + 1) * stride);
            let (prev_q, cur_q) = self.sq.split_at_mut((j + 1) * stride);
            let prev_s = &prev_s[j * stride + 1..(j + 1) * stride];
            let prev_q = &prev_q[j * stride + 1..(j + 1) * stride];
            let mut rs = 0.0f64;
            let mut rq = 0.0f64;
            let rows =
                cur_s[1..stride].iter_mut().zip(cur_q[1..stride].iter_mut()).zip(prev_s.iter().zip(prev_q.iter()));
            for (((cs, cq), (ps, pq)), &v) in rows.zip(src.iter()) {
                let v = v as f64;
                rs += v;
                rq += v * v;
                *cs = ps + rs;
                *cq = pq + rq;
            }
        }
    }

    /// (Σ f, Σ f²) over x ∈ [x0, x1), y ∈ [y0, y1) in image coordinates, or
    /// `None` when that rectangle is not inside the area.
    #[inline]
    pub fn rect_sums(&self, x0: i64, y0: i64, x1: i64, y1: i64) -> Option<(f64, f64)> {
        let a = self.area;
        if x0 < a.x0 as i64 || y0 < a.y0 as i64 || x1 > a.x1 as i64 || y1 > a.y1 as i64 || x0 >= x1 || y0 >= y1 {
            return None;
        }
        let stride = a.width() + 1;
        let (i0, i1) = ((x0 - a.x0 as i64) as usize, (x1 - a.x0 as i64) as usize);
        let (j0, j1) = ((y0 - a.y0 as i64) as usize, (y1 - a.y0 as i64) as usize);
        let s = self.sum[j1 * stride + i1] - self.sum[j0 * stride + i1] - self.sum[j1 * stride + i0]
            + self.sum[j0 * stride + i0];
        let q = self.sq[j1 * stride + i1] - self.sq[j0 * stride + i1] - self.sq[j1 * stride + i0]
            + self.sq[j0 * stride + i0];
        Some((s, q))
    }
}
