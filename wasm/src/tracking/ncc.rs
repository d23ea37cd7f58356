//! Image matching by the correlation coefficient γ (thesis §1.2.2 Eq. 1.1,
//! §3.3 Eq. 3.1).
//!
//! A *content window* `w` is cut around a point P of the previous (template)
//! frame, with distances [S_start, S_end, T_start, T_end] from P to its left,
//! right, top and bottom borders ([`Content`]). It is moved over every offset
//! of a range ([`Offsets`]) in the current frame `f`, and
//!
//! ```text
//! γ = Σ (w − w̄)(f − f̄) / sqrt( Σ (w − w̄)² · Σ (f − f̄)² )
//! ```
//!
//! is computed at each offset (Eq. 1.1 with the square misplaced by the PDF
//! restored). The best offset is the largest γ.
//!
//! Cost: the template is made zero-mean once ([`Template`]), so the numerator
//! is Σ w′·f (Σ w′ f̄ = 0). The window sum and sum of squares of `f` come from
//! integral images ([`Integral`]) built once per frame over the area that all
//! searches use, so each offset costs one dot product and O(1) for the
//! denominator.
//!
//! On 8-bit planes (integer values 0..=255, i.e. real frames) the
//! numerator is computed with exact integers instead ([`crate::ncc_int`]):
//! Σ w·f − (Σ w)(Σ f)/n with raw values, the integral builder keeping an i16
//! copy of its area and the template an i16 copy of the window. Planes with
//! other values (resampled frames, pyramid levels) and windows over
//! [`crate::ncc_int::MAX_INT_PIXELS`] pixels use the f32 path, and so does
//! the plain (non-SIMD) wasm build, where the integer loop is not faster
//! ([`crate::ncc_int::INT_KERNEL`]). Both paths give the same γ to f32
//! rounding, |Δγ| < 1e-5 (tests/tracking_ncc_int.rs).
//!
//! Defined results: a flat template or a flat image window (zero variance)
//! has γ = 0, never NaN; among equal γ the offset nearest to (0, 0) wins, so a
//! point on flat skin stays where it is. Offsets whose window leaves the
//! integral area or the image are not candidates.

use crate::frame::Plane;
use crate::ncc_int::{dot_rows, int_sums, to_u8_values, INT_KERNEL, MAX_INT_PIXELS};

pub use super::integral::Integral;

/// Distances from P to the borders of a content window (§3.3, Fig. 3.6):
/// the window spans x ∈ [P.x − s_start, P.x + s_end], y ∈ [P.y − t_start, P.y + t_end].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Content {
    /// S_start: distance from P to the window's left border.
    pub s_start: i32,
    /// S_end: distance from P to the right border.
    pub s_end: i32,
    /// T_start: distance from P to the top border.
    pub t_start: i32,
    /// T_end: distance from P to the bottom border.
    pub t_end: i32,
}

impl Content {
    /// A square window of side `2·half + 1` centred on P.
    pub const fn square(half: i32) -> Self {
        Content { s_start: half, s_end: half, t_start: half, t_end: half }
    }
    /// Width in pixels: S_start + S_end + 1.
    pub fn width(&self) -> i32 {
        self.s_start + self.s_end + 1
    }
    /// Height in pixels: T_start + T_end + 1.
    pub fn height(&self) -> i32 {
        self.t_start + self.t_end + 1
    }
}

/// The offsets (dx, dy) the content window is tried at, inclusive ranges.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Offsets {
    /// Smallest dx.
    pub dx_min: i32,
    /// Largest dx.
    pub dx_max: i32,
    /// Smallest dy.
    pub dy_min: i32,
    /// Largest dy.
    pub dy_max: i32,
}

impl Offsets {
    /// ±r in both directions.
    pub const fn square(r: i32) -> Self {
        Offsets { dx_min: -r, dx_max: r, dy_min: -r, dy_max: r }
    }
    /// The same range moved by (sx, sy).
    pub fn shifted(self, sx: i32, sy: i32) -> Self {
        Offsets {
            dx_min: self.dx_min + sx,
            dx_max: self.dx_max + sx,
            dy_min: self.dy_min + sy,
            dy_max: self.dy_max + sy,
        }
    }
    /// Number of dx values.
    pub fn cols(&self) -> usize {
        (self.dx_max - self.dx_min + 1).max(0) as usize
    }
    /// Number of dy values.
    pub fn rows(&self) -> usize {
        (self.dy_max - self.dy_min + 1).max(0) as usize
    }
}

/// A zero-mean content window cut from the template frame.
#[derive(Clone, Debug, Default)]
pub struct Template {
    data: Vec<f32>,
    w: usize,
    h: usize,
    /// The window actually cut (clipped at the image border).
    content: Option<Content>,
    /// Integer pixel of P in the template frame.
    anchor: (i64, i64),
    /// Σ (w − w̄)².
    energy: f64,
    /// The raw window as i16, rows padded with zeros to `pitch` (a multiple
    /// of 8), when the window is all integers 0..=255 (`ints`); `isum` = Σ w.
    idata: Vec<i16>,
    pitch: usize,
    isum: f64,
    ints: bool,
    /// w̄ in f32 (`data` holds w − w̄ unless `ints`, where it stays empty).
    mean: f32,
}

impl Template {
    /// An empty template (filled by [`Template::extract`]).
    pub fn new() -> Self {
        Self::default()
    }

    /// Cuts the window `content` around the pixel `at` of `plane`, clipped to
    /// the plane (a clipped side gets a shorter distance). Returns false, and
    /// leaves an empty template that matches nothing, when nothing of the
    /// window is inside the plane.
    pub fn extract(&mut self, plane: &Plane, at: (i64, i64), content: Content) -> bool {
        self.content = None;
        self.anchor = at;
        let (px, py) = at;
        let (pw, ph) = (plane.width as i64, plane.height as i64);
        let x0 = (px - content.s_start.max(0) as i64).max(0);
        let x1 = (px + content.s_end.max(0) as i64).min(pw - 1);
        let y0 = (py - content.t_start.max(0) as i64).max(0);
        let y1 = (py + content.t_end.max(0) as i64).min(ph - 1);
        if x0 > x1 || y0 > y1 {
            self.w = 0;
            self.h = 0;
            self.data.clear();
            return false;
        }
        let (w, h) = ((x1 - x0 + 1) as usize, (y1 - y0 + 1) as usize);
        self.w = w;
        self.h = h;
        self.data.clear();
        let pitch = w.div_ceil(8) * 8;
        self.pitch = pitch;
        let mut ints = INT_KERNEL && w * h <= MAX_INT_PIXELS;
        self.idata.clear();
        self.idata.resize(if ints { pitch * h } else { 0 }, 0);
        let n = (w * h) as f64;
        let (mut isum, mut isq) = (0i64, 0i64);
        for (j, y) in (y0..=y1).enumerate() {
            if !ints {
                break;
            }
            let row = &plane.data[y as usize * plane.width + x0 as usize..][..w];
            let dst = &mut self.idata[j * pitch..j * pitch + w];
            ints &= to_u8_values(row, dst);
            let (s, q) = int_sums(dst);
            isum += s;
            isq += q;
        }
        self.ints = ints;
        if ints {
            // 8-bit window: exact sums; the zero-mean f32 rows are made only
            // if a search needs the f32 path ([`Template::f32_rows`]). The
            // mean is the one the f32 path below would compute (its row sums
            // are exact on 8-bit rows).
            self.isum = isum as f64;
            self.mean = (self.isum / n) as f32;
            self.energy = (isq as f64 - self.isum * self.isum / n).max(0.0);
        } else {
            let mut sum = 0.0f64;
            for y in y0..=y1 {
                let row = &plane.data[y as usize * plane.width + x0 as usize..][..w];
                self.data.extend_from_slice(row);
                sum += lanes_sum(row, |v| v) as f64;
            }
            let mean = (sum / n) as f32;
            self.mean = mean;
            let mut energy = 0.0f64;
            for row in self.data.chunks_mut(w) {
                for v in row.iter_mut() {
                    *v -= mean;
                }
                energy += lanes_sum(row, |v| v * v) as f64;
            }
            self.energy = energy;
        }
        self.content = Some(Content {
            s_start: (px - x0) as i32,
            s_end: (x1 - px) as i32,
            t_start: (py - y0) as i32,
            t_end: (y1 - py) as i32,
        });
        true
    }

    /// Makes room for windows of up to `n` pixels.
    pub fn reserve(&mut self, n: usize) {
        self.data.reserve(n.saturating_sub(self.data.len()));
        // Rows padded to a multiple of 8: at most 7 more per row, and a
        // window of n pixels has at most n rows.
        let m = n + 7 * n.min(4096);
        self.idata.reserve(m.saturating_sub(self.idata.len()));
    }

    /// The zero-mean rows (w × h, f32): `data`, or for an 8-bit window
    /// (where `data` is not kept) made from the i16 copy into `buf`.
    fn f32_rows<'a>(&'a self, buf: &'a mut Vec<f32>) -> &'a [f32] {
        if !self.ints {
            return &self.data;
        }
        buf.clear();
        for row in self.idata.chunks_exact(self.pitch.max(1)).take(self.h) {
            buf.extend(row.iter().take(self.w).map(|&v| v as f32 - self.mean));
        }
        buf
    }

    /// The window as cut, or `None` when the template is empty.
    pub fn content(&self) -> Option<Content> {
        self.content
    }
    /// The pixel P the window was cut around.
    pub fn anchor(&self) -> (i64, i64) {
        self.anchor
    }
    /// True when the template has no variance (γ is 0 everywhere).
    pub fn is_flat(&self) -> bool {
        self.energy <= 1e-6 * (self.w * self.h).max(1) as f64
    }
}

/// The best offset of a search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Match {
    /// Integer offset of the best γ from the template's anchor.
    pub dx: i32,
    /// Integer dy of the best γ.
    pub dy: i32,
    /// Sub-pixel refinement in [−0.5, 0.5]: the vertex of a quadratic fitted
    /// to γ around the best offset (0 when not asked or not a peak).
    pub sub_x: f32,
    /// Sub-pixel refinement of dy in [−0.5, 0.5].
    pub sub_y: f32,
    /// γ at the integer offset; 0 for flat windows; −1 when nothing was searched.
    pub gamma: f32,
    /// False when no offset of the range was inside the image and the integral area.
    pub valid: bool,
}

impl Match {
    /// Offset including the sub-pixel part.
    pub fn offset(&self) -> (f32, f32) {
        (self.dx as f32 + self.sub_x, self.dy as f32 + self.sub_y)
    }
    const NONE: Match = Match { dx: 0, dy: 0, sub_x: 0.0, sub_y: 0.0, gamma: -1.0, valid: false };
}

/// Score of offsets that are not candidates.
const INVALID: f32 = -2.0;

/// Reusable search state (the γ map of the last search).
#[derive(Clone, Debug, Default)]
pub struct Matcher {
    scores: Vec<f32>,
    last: Option<Offsets>,
    /// Numerators of one row of offsets.
    num: Vec<f32>,
    /// Σ w·f of one row of offsets (integer path).
    dots: Vec<i32>,
    /// Never use the integer path (tests and benches compare the two).
    float_only: bool,
    /// Zero-mean f32 rows of an 8-bit template when the f32 path runs.
    tbuf: Vec<f32>,
}

/// `acc[i] += Σ_k t[k] · data[base + i + k]` for every i: one template row
/// against one image row at consecutive offsets, eight offsets at a time so
/// that the compiler vectorises across offsets (no horizontal sums).
#[inline]
fn correlate_row(t: &[f32], data: &[f32], base: usize, acc: &mut [f32]) {
    let n = acc.len();
    let tw = t.len();
    let mut i0 = 0;
    while i0 < n {
        let start = base + i0;
        // Lanes past `n` read real pixels and are discarded.
        if let Some(seg) = data.get(start..start + tw + 7) {
            let mut lane = [0.0f32; 8];
            let mut lane2 = [0.0f32; 8];
            // Two template pixels per step (two independent accumulators).
            let pairs = t.chunks_exact(2);
            let odd = pairs.remainder();
            for (k2, tk) in pairs.enumerate() {
                let k = 2 * k2;
                let (Some(s0), Some(s1)) = (seg[k..].first_chunk::<8>(), seg[k + 1..].first_chunk::<8>()) else {
                    break;
                };
                for c in 0..8 {
                    lane[c] += tk[0] * s0[c];
                    lane2[c] += tk[1] * s1[c];
                }
            }
            if let (Some(&tk), Some(s0)) = (odd.first(), seg[tw - 1..].first_chunk::<8>()) {
                for c in 0..8 {
                    lane[c] += tk * s0[c];
                }
            }
            for c in 0..8 {
                lane[c] += lane2[c];
            }
            for (a, l) in acc[i0..].iter_mut().zip(lane.iter()) {
                *a += *l;
            }
            i0 += 8;
            continue;
        }
        // Near the end of the data: one offset at a time.
        for (i, a) in acc.iter_mut().enumerate().skip(i0) {
            if let Some(seg) = data.get(base + i..base + i + tw) {
                *a += dot(t, seg);
            }
        }
        break;
    }
}

/// Σ f(v) over a row, with eight accumulators so that the compiler
/// vectorises it (rows are short: f32 partial sums are exact enough, the
/// caller adds rows in f64).
#[inline]
fn lanes_sum(row: &[f32], f: impl Fn(f32) -> f32) -> f32 {
    let mut acc = [0.0f32; 8];
    let chunks = row.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += f(c[k]);
        }
    }
    let mut s = (acc[0] + acc[4]) + (acc[1] + acc[5]) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for &v in rest {
        s += f(v);
    }
    s
}

/// Σ a·b, with eight accumulators so that the compiler vectorises it.
#[inline]
fn dot(a: &[f32], b: &[f32]) -> f32 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0f32; 8];
    let ca = a.chunks_exact(8);
    let cb = b.chunks_exact(8);
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for k in 0..8 {
            acc[k] += x[k] * y[k];
        }
    }
    let mut s = (acc[0] + acc[4]) + (acc[1] + acc[5]) + ((acc[2] + acc[6]) + (acc[3] + acc[7]));
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// γ of `tpl` at offset (dx, dy) in `cur`, or `None` when the window is not
/// inside the image and the integral area.
pub fn gamma_at(cur: &Plane, integ: &Integral, tpl: &Template, dx: i32, dy: i32) -> Option<f32> {
    let c = tpl.content?;
    let (ax, ay) = tpl.anchor;
    let x0 = ax + dx as i64 - c.s_start as i64;
    let y0 = ay + dy as i64 - c.t_start as i64;
    let (w, h) = (tpl.w as i64, tpl.h as i64);
    if x0 < 0 || y0 < 0 || x0 + w > cur.width as i64 || y0 + h > cur.height as i64 {
        return None;
    }
    let (s, q) = integ.rect_sums(x0, y0, x0 + w, y0 + h)?;
    let n = (w * h) as f64;
    let var = q - s * s / n;
    if tpl.is_flat() || var <= 1e-6 * n {
        return Some(0.0);
    }
    let mut num = 0.0f32;
    let mut buf = Vec::new();
    let tdata = tpl.f32_rows(&mut buf);
    for j in 0..tpl.h {
        let row = &cur.data[(y0 as usize + j) * cur.width + x0 as usize..][..tpl.w];
        num += dot(&tdata[j * tpl.w..][..tpl.w], row);
    }
    let g = num as f64 / (tpl.energy * var).sqrt();
    Some(g.clamp(-1.0, 1.0) as f32)
}

impl Matcher {
    /// A matcher with no γ map yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// With `false`, searches always use the f32 path, even on 8-bit planes
    /// (for tests and benches that compare the two paths).
    pub fn set_integer_kernel(&mut self, on: bool) {
        self.float_only = !on;
    }

    /// Tries `tpl` at every offset of `off` in `cur` and returns the best.
    /// With `subpixel`, the peak is refined by a quadratic fit of γ around it.
    pub fn search(&mut self, cur: &Plane, integ: &Integral, tpl: &Template, off: Offsets, subpixel: bool) -> Match {
        let (cols, rows) = (off.cols(), off.rows());
        self.scores.clear();
        self.scores.resize(cols * rows, INVALID);
        self.last = Some(off);
        let mut best = Match::NONE;
        let Some(c) = tpl.content else { return best };
        if cols == 0 || rows == 0 {
            return best;
        }
        // Offsets whose window is inside the integral area (itself inside the
        // image) form a rectangle; the others stay non-candidates.
        let a = integ.area();
        let (ax, ay) = tpl.anchor;
        let (tw, th) = (tpl.w as i64, tpl.h as i64);
        let x_lo = a.x0 as i64 - ax + c.s_start as i64;
        let x_hi = a.x1.min(cur.width) as i64 - tw - ax + c.s_start as i64;
        let y_lo = a.y0 as i64 - ay + c.t_start as i64;
        let y_hi = a.y1.min(cur.height) as i64 - th - ay + c.t_start as i64;
        let dx0 = (off.dx_min as i64).max(x_lo);
        let dx1 = (off.dx_max as i64).min(x_hi);
        let dy0 = (off.dy_min as i64).max(y_lo);
        let dy1 = (off.dy_max as i64).min(y_hi);
        if dx0 > dx1 || dy0 > dy1 || tw == 0 || th == 0 {
            return best;
        }
        let n = (dx1 - dx0 + 1) as usize;
        self.num.clear();
        self.num.resize(n, 0.0);
        self.dots.clear();
        self.dots.resize(n, 0);
        let flat = tpl.is_flat();
        // The integer path: 8-bit template and area (the integral was built
        // from `cur`, as for its sums).
        let pix = if self.float_only || !tpl.ints { None } else { integ.pixels() };
        let aw = a.width();
        // The f32 path's template rows (made for 8-bit templates only when needed).
        let mut tbuf = std::mem::take(&mut self.tbuf);
        let tdata: &[f32] = if pix.is_none() && !flat { tpl.f32_rows(&mut tbuf) } else { &[] };
        let n_px = (tw * th) as f64;
        let mut best_d2 = i64::MAX;
        for dy in dy0..=dy1 {
            // Numerators Σ w′·f of this row of offsets, all dx at once.
            self.num.iter_mut().for_each(|v| *v = 0.0);
            let y0 = (ay + dy - c.t_start as i64) as usize;
            let x0 = (ax + dx0 - c.s_start as i64) as usize;
            if flat {
            } else if let Some(pix) = pix {
                // Window origins are inside the area (see x_lo, y_lo above).
                let base = (y0 - a.y0) * aw + (x0 - a.x0);
                dot_rows(&tpl.idata, tpl.pitch, tpl.h, pix, aw, base, &mut self.dots);
            } else {
                for j in 0..tpl.h {
                    let Some(trow) = tdata.get(j * tpl.w..(j + 1) * tpl.w) else { break };
                    let base = (y0 + j) * cur.width + x0;
                    correlate_row(trow, &cur.data, base, &mut self.num);
                }
            }
            let r = (dy - off.dy_min as i64) as usize;
            for (i, (&numer, &dot)) in self.num.iter().zip(self.dots.iter()).enumerate() {
                let dx = dx0 + i as i64;
                let wx = ax + dx - c.s_start as i64;
                let wy = ay + dy - c.t_start as i64;
                let Some((s1, s2)) = integ.rect_sums(wx, wy, wx + tw, wy + th) else { continue };
                let var = s2 - s1 * s1 / n_px;
                let numer = if pix.is_some() { dot as f64 - tpl.isum * s1 / n_px } else { numer as f64 };
                let g = if flat || var <= 1e-6 * n_px {
                    0.0
                } else {
                    (numer / (tpl.energy * var).sqrt()).clamp(-1.0, 1.0) as f32
                };
                let col = (dx - off.dx_min as i64) as usize;
                self.scores[r * cols + col] = g;
                let d2 = dx * dx + dy * dy;
                let better = !best.valid || g > best.gamma + 1e-6 || (g >= best.gamma - 1e-6 && d2 < best_d2);
                if better {
                    best = Match { dx: dx as i32, dy: dy as i32, sub_x: 0.0, sub_y: 0.0, gamma: g, valid: true };
                    best_d2 = d2;
                }
            }
        }
        self.tbuf = tbuf;
        // γ ≈ 1 (to f32 rounding) is an exact match, e.g. the same frame again:
        // nothing to refine.
        if subpixel && best.valid && best.gamma < 1.0 - 1e-4 {
            let c = (best.dx - off.dx_min) as i64;
            let r = (best.dy - off.dy_min) as i64;
            let at = |dr: i64, dc: i64| -> f32 {
                let (rr, cc) = (r + dr, c + dc);
                if rr < 0 || cc < 0 || rr >= rows as i64 || cc >= cols as i64 {
                    INVALID
                } else {
                    self.scores[rr as usize * cols + cc as usize]
                }
            };
            let (sx, sy) = refine(&at);
            best.sub_x = sx;
            best.sub_y = sy;
        }
        best
    }

    /// Makes room for searches of up to `n` offsets.
    pub fn reserve(&mut self, n: usize) {
        self.scores.reserve(n.saturating_sub(self.scores.len()));
        self.num.reserve(n.saturating_sub(self.num.len()));
    }

    /// The γ map of the last search, row-major over its offsets (dy rows, dx
    /// columns); non-candidates hold −2.
    pub fn scores(&self) -> (&[f32], Option<Offsets>) {
        (&self.scores, self.last)
    }
}

/// Sub-pixel peak from the 3×3 γ neighbourhood `at(dy, dx)` of the best
/// offset: the vertex of the 2-D quadratic through it (the correlation peak of
/// textured windows is often an oblique ridge, which separate 1-D fits get
/// wrong), else 1-D parabolas per axis when a neighbour is missing or the
/// quadratic is not a peak near the centre.
fn refine(at: &dyn Fn(i64, i64) -> f32) -> (f32, f32) {
    let g0 = at(0, 0);
    let n = [at(-1, -1), at(-1, 0), at(-1, 1), at(0, -1), at(0, 1), at(1, -1), at(1, 0), at(1, 1)];
    if n.iter().all(|&v| v > INVALID) {
        let gx = 0.5 * (at(0, 1) - at(0, -1));
        let gy = 0.5 * (at(1, 0) - at(-1, 0));
        let hxx = at(0, 1) - 2.0 * g0 + at(0, -1);
        let hyy = at(1, 0) - 2.0 * g0 + at(-1, 0);
        let hxy = 0.25 * (at(1, 1) - at(1, -1) - at(-1, 1) + at(-1, -1));
        let det = hxx * hyy - hxy * hxy;
        if hxx < 0.0 && det > 1e-12 {
            let dx = -(hyy * gx - hxy * gy) / det;
            let dy = -(hxx * gy - hxy * gx) / det;
            if dx.abs() <= 0.75 && dy.abs() <= 0.75 {
                return (dx.clamp(-0.5, 0.5), dy.clamp(-0.5, 0.5));
            }
        }
    }
    (parabola(at(0, -1), g0, at(0, 1)), parabola(at(-1, 0), g0, at(1, 0)))
}

/// Vertex of the parabola through (−1, a), (0, b), (1, c), in (−0.5, 0.5);
/// 0 when b is not a strict peak or a neighbour is not a candidate.
#[inline]
pub fn parabola(a: f32, b: f32, c: f32) -> f32 {
    if a <= INVALID || c <= INVALID {
        return 0.0;
    }
    let den = a - 2.0 * b + c;
    if den >= -1e-9 || b < a || b < c {
        return 0.0;
    }
    (0.5 * (a - c) / den).clamp(-0.5, 0.5)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::edges::Rect;

    #[test]
    fn flat_windows_give_zero_not_nan() {
        let p = Plane { data: vec![7.0; 400], width: 20, height: 20 };
        let mut integ = Integral::new();
        integ.build(&p, Rect { x0: 0, y0: 0, x1: 20, y1: 20 });
        let mut t = Template::new();
        assert!(t.extract(&p, (10, 10), Content::square(3)));
        assert!(t.is_flat());
        let m = Matcher::new().search(&p, &integ, &t, Offsets::square(2), true);
        assert!(m.valid);
        assert_eq!((m.dx, m.dy, m.gamma), (0, 0, 0.0));
    }

    #[test]
    fn parabola_vertex() {
        // y = -(x - 0.25)^2: a = -1.5625, b = -0.0625, c = -0.5625.
        let v = parabola(-1.5625, -0.0625, -0.5625);
        assert!((v - 0.25).abs() < 1e-5, "{v}");
        assert_eq!(parabola(1.0, 0.0, 1.0), 0.0);
    }
}
