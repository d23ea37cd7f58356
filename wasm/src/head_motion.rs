//! Head motion: the head's similarity transform (scale, rotation,
//! translation) in each frame relative to the first frame of the video model,
//! estimated from skin that does not move when speaking.
//!
//! The thesis assumes a face towards the camera whose head does not move
//! quickly (§1.3.2 (2), (3)) and asks for better feature point tracking as
//! future work (§6.2 (4)); a nod, a turn in the image plane or a step towards
//! the camera otherwise reads as mouth movement.
//!
//! On the first frame, [`HeadMotion::new`] picks up to [`MAX_PATCHES`]
//! textured patches (Shi–Tomasi score, the smaller eigenvalue of the green
//! gradient's structure tensor, on a grid) in the rigid part of the face
//! around the mouth: the nose's lower half, the nostrils and the cheeks
//! beside them, ±0.95 MW0 from the mid-line, up to 0.55 MW0 above the nose
//! base. Never the lips, jaw or chin (the zone ends 0.2 MW0 above the upper
//! lip), nor the eyes (they blink and look around; on the clips they are
//! 0.75–0.85 MW0 above the nose base). Per frame ([`HeadMotion::estimate`]):
//!
//! 1. two predictions: the previous similarity moved on by the last frame's
//!    change (constant velocity), and the previous similarity itself;
//! 2. for each, the frame is resampled into the first frame's head
//!    coordinates through it (bilinear, around the patches only) at half
//!    resolution, and each first-frame patch is searched by γ
//!    ([`crate::ncc`]) over ±[`COARSE_RANGE`] MW0. Because the frame is
//!    resampled and the templates are the first frame's, the estimate does
//!    not drift, and rotation or scale does not weaken the match. A patch
//!    whose first-frame template no longer matches well (γ < 0.8:
//!    expressions, turns out of the image plane) uses the previous accepted
//!    frame's patch, resampled the same way, when that matches better;
//! 3. a similarity is fitted to the patch displacements robustly: every pair
//!    of patches proposes one (the exact two-point solution; with at most 14
//!    patches that is at most 91 hypotheses, so no random sampling is
//!    needed), the one with most inliers (residual ≤ 0.025 MW0) wins, then
//!    least squares over its inliers, twice. The prediction with more inliers
//!    goes on;
//! 4. steps 2–3 again at full resolution, ±2 px with sub-pixel peaks, twice.
//!
//! A frame with fewer than [`MIN_INLIERS`] inliers (or fewer than
//! [`MIN_SHARE`] of the patches), an implausible scale, or a change from the
//! previous frame beyond 6 % in scale or 0.1 rad in rotation keeps the
//! previous estimate and reports `ok = false`.
//!
//! Measured: on synthetic clips (rotation ±8°, scale 0.9–1.1, translation up
//! to 12 px) the estimate maps the mouth within 0.06 px of the truth. On the
//! real clips there is no ground truth for the head; against the similarity
//! of the reference's rigid anchors (nose tip, outer eye corners, which are
//! themselves noisy and move differently from the mouth when the head turns
//! out of plane) it differs at the mouth centre by 3.1 / 5.9 / 7.8 px mean on
//! d18 / d10 / d3, where those anchors move the mouth centre by 4 / 24 / 48 px.
//!
//! After [`HeadMotion::new`], `estimate` allocates nothing.

use crate::edges::Rect;
use crate::error::CoreError;
use crate::frame::{Plane, RgbaView};
use crate::ncc::{Content, Integral, Matcher, Offsets, Template};
use crate::points::{MouthPoints, Pt, P};

/// A similarity transform x' = a·x − b·y + tx, y' = b·x + a·y + ty
/// (scale √(a² + b²), rotation atan2(b, a)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    pub a: f32,
    pub b: f32,
    pub tx: f32,
    pub ty: f32,
}

impl Default for Similarity {
    fn default() -> Self {
        Similarity::IDENTITY
    }
}

impl Similarity {
    pub const IDENTITY: Similarity = Similarity { a: 1.0, b: 0.0, tx: 0.0, ty: 0.0 };

    /// Scale `s`, rotation `angle` (radians) about `centre`, then translation (dx, dy).
    pub fn about(centre: Pt, s: f32, angle: f32, dx: f32, dy: f32) -> Similarity {
        let (a, b) = (s * angle.cos(), s * angle.sin());
        Similarity {
            a,
            b,
            tx: centre.x - (a * centre.x - b * centre.y) + dx,
            ty: centre.y - (b * centre.x + a * centre.y) + dy,
        }
    }

    #[inline]
    pub fn apply(&self, p: Pt) -> Pt {
        Pt::new(self.a * p.x - self.b * p.y + self.tx, self.b * p.x + self.a * p.y + self.ty)
    }

    /// `self` after `other`: x ↦ self(other(x)).
    pub fn then_of(&self, other: &Similarity) -> Similarity {
        Similarity {
            a: self.a * other.a - self.b * other.b,
            b: self.b * other.a + self.a * other.b,
            tx: self.a * other.tx - self.b * other.ty + self.tx,
            ty: self.b * other.tx + self.a * other.ty + self.ty,
        }
    }

    /// The inverse; the identity when `self` is degenerate.
    pub fn inverse(&self) -> Similarity {
        let d = self.a * self.a + self.b * self.b;
        if !(d.is_finite() && d > 1e-12) {
            return Similarity::IDENTITY;
        }
        let (a, b) = (self.a / d, -self.b / d);
        Similarity { a, b, tx: -(a * self.tx - b * self.ty), ty: -(b * self.tx + a * self.ty) }
    }

    pub fn scale(&self) -> f32 {
        (self.a * self.a + self.b * self.b).sqrt()
    }

    /// Rotation in radians.
    pub fn angle(&self) -> f32 {
        self.b.atan2(self.a)
    }

    pub fn is_finite(&self) -> bool {
        self.a.is_finite() && self.b.is_finite() && self.tx.is_finite() && self.ty.is_finite()
    }

    /// From `[a, b, tx, ty]` given by a caller (a tracked frame's head, stored and handed back):
    /// refused unless it has 4 finite numbers and scales by 0.1 to 10, so that its inverse is sound.
    pub fn from_slice(h: &[f32]) -> Result<Similarity, CoreError> {
        let [a, b, tx, ty] = <[f32; 4]>::try_from(h).map_err(|_| {
            CoreError::Parameter(format!("the head transform needs 4 numbers [a, b, tx, ty], got {}", h.len()))
        })?;
        let sim = Similarity { a, b, tx, ty };
        if !sim.is_finite() || !(0.1..=10.0).contains(&sim.scale()) {
            return Err(CoreError::Parameter(
                "the head transform is not finite or scales by less than 0.1 or more than 10".into(),
            ));
        }
        Ok(sim)
    }

    /// `[a, b, tx, ty]`, as [`Similarity::from_slice`] reads it.
    pub fn to_array(&self) -> [f32; 4] {
        [self.a, self.b, self.tx, self.ty]
    }

    /// All points mapped.
    pub fn apply_points(&self, m: &MouthPoints) -> MouthPoints {
        let mut out = *m;
        for p in out.0.iter_mut() {
            *p = self.apply(*p);
        }
        out
    }

    /// Weighted least-squares similarity taking `src[i]` to `dst[i]` (weights
    /// `w[i]` ≥ 0); `None` with fewer than two weighted, distinct points.
    pub fn fit(src: &[Pt], dst: &[Pt], w: &[f32]) -> Option<Similarity> {
        let (mut sw, mut sx, mut sy, mut dx, mut dy) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for ((s, d), &wi) in src.iter().zip(dst).zip(w) {
            if wi > 0.0 && s.is_finite() && d.is_finite() {
                let wi = wi as f64;
                sw += wi;
                sx += wi * s.x as f64;
                sy += wi * s.y as f64;
                dx += wi * d.x as f64;
                dy += wi * d.y as f64;
            }
        }
        if sw <= 0.0 {
            return None;
        }
        let (msx, msy, mdx, mdy) = (sx / sw, sy / sw, dx / sw, dy / sw);
        let (mut num_a, mut num_b, mut den) = (0.0f64, 0.0f64, 0.0f64);
        for ((s, d), &wi) in src.iter().zip(dst).zip(w) {
            if wi > 0.0 && s.is_finite() && d.is_finite() {
                let wi = wi as f64;
                let (x, y) = (s.x as f64 - msx, s.y as f64 - msy);
                let (u, v) = (d.x as f64 - mdx, d.y as f64 - mdy);
                num_a += wi * (x * u + y * v);
                num_b += wi * (x * v - y * u);
                den += wi * (x * x + y * y);
            }
        }
        if den <= 1e-9 * sw {
            return None;
        }
        let (a, b) = (num_a / den, num_b / den);
        let s = Similarity {
            a: a as f32,
            b: b as f32,
            tx: (mdx - (a * msx - b * msy)) as f32,
            ty: (mdy - (b * msx + a * msy)) as f32,
        };
        s.is_finite().then_some(s)
    }
}

/// The head's estimate for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeadEstimate {
    /// First-frame coordinates → this frame.
    pub sim: Similarity,
    /// Patches that agree with `sim`, of `patches` picked.
    pub inliers: usize,
    pub patches: usize,
    /// Mean γ of the inliers at full resolution.
    pub gamma: f32,
    /// False when this frame kept the previous estimate.
    pub ok: bool,
}

/// Most patches picked.
pub const MAX_PATCHES: usize = 14;
/// Fewest inliers for an estimate to be accepted.
pub const MIN_INLIERS: usize = 4;
/// Fewest inliers as a share of the patches.
pub const MIN_SHARE: f32 = 0.35;
/// Coarse search range (half resolution), in first-frame MW0, around the prediction.
pub const COARSE_RANGE: f32 = 0.22;
/// Least Shi–Tomasi score of a patch (green levels² per pixel), absolute and
/// as a share of the best: smooth skin still has shading that γ can follow,
/// and the robust fit discards the patches that lose it.
const MIN_SCORE: f32 = 0.3;
const MIN_SCORE_SHARE: f32 = 0.005;
/// The patch zone: up from the nose base and to each side of the mid-line, in MW0.
const ZONE_UP: f32 = 0.55;
const ZONE_SIDE: f32 = 0.95;
/// Largest change of scale (relative) and rotation (radians) from one frame to the next.
const MAX_STEP_SCALE: f32 = 0.06;
const MAX_STEP_ANGLE: f32 = 0.1;
/// γ at which the first frame's patch is used without trying the previous frame's,
/// and how much better the previous frame's must be to replace it.
const REF_GAMMA: f32 = 0.8;
const REF_SLACK: f32 = 0.05;
/// γ a patch match needs to take part in the fit.
const MIN_GAMMA: f32 = 0.5;
/// Accepted scales.
const SCALE_RANGE: (f32, f32) = (0.6, 1.6);

/// Green of `img` at (x, y), bilinear, clamped to the image; 0 for an empty image.
#[inline]
fn green_at(img: &RgbaView, x: f32, y: f32) -> f32 {
    let (w, h) = (img.width, img.height);
    if w == 0 || h == 0 {
        return 0.0;
    }
    let xf = if x.is_finite() { x.clamp(0.0, (w - 1) as f32) } else { 0.0 };
    let yf = if y.is_finite() { y.clamp(0.0, (h - 1) as f32) } else { 0.0 };
    let (x0, y0) = (xf as usize, yf as usize);
    let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
    let (fx, fy) = (xf - x0 as f32, yf - y0 as f32);
    if img.data.len() < w * h * 4 {
        return 0.0;
    }
    // In range: xx < w, yy < h (checked length above).
    let g = |xx: usize, yy: usize| img.data[(yy * w + xx) * 4 + 1] as f32;
    let top = g(x0, y0) + (g(x1, y0) - g(x0, y0)) * fx;
    let bot = g(x0, y1) + (g(x1, y1) - g(x0, y1)) * fx;
    top + (bot - top) * fy
}

/// Resamples `frame` over `r` of `out` (an RGBA buffer `out_w` wide):
/// out(x, y) = frame(sim(x, y)), bilinear, clamped to the frame. Pixels
/// outside `r` are left as they are.
pub fn warp_rgba_into(frame: &RgbaView, sim: &Similarity, r: Rect, out: &mut [u8], out_w: usize) {
    let (w, h) = (frame.width, frame.height);
    if w == 0 || h == 0 || out_w == 0 || frame.data.len() < w * h * 4 {
        return;
    }
    let out_h = out.len() / 4 / out_w;
    let (x1, y1) = (r.x1.min(out_w), r.y1.min(out_h));
    let (wm, hm) = ((w - 1) as f32, (h - 1) as f32);
    for y in r.y0..y1 {
        let row = &mut out[(y * out_w + r.x0.min(x1)) * 4..(y * out_w + x1) * 4];
        // sim is affine along the row.
        let s0 = sim.apply(Pt::new(r.x0 as f32, y as f32));
        let (du, dv) = (sim.a, sim.b);
        for (i, px) in row.chunks_exact_mut(4).enumerate() {
            let u = s0.x + du * i as f32;
            let v = s0.y + dv * i as f32;
            let uf = if u.is_finite() { u.clamp(0.0, wm) } else { 0.0 };
            let vf = if v.is_finite() { v.clamp(0.0, hm) } else { 0.0 };
            let (xa, ya) = (uf as usize, vf as usize);
            let (xb, yb) = ((xa + 1).min(w - 1), (ya + 1).min(h - 1));
            let (fx, fy) = (uf - xa as f32, vf - ya as f32);
            let (i00, i01) = ((ya * w + xa) * 4, (ya * w + xb) * 4);
            let (i10, i11) = ((yb * w + xa) * 4, (yb * w + xb) * 4);
            // In range: xa, xb < w and ya, yb < h, and data holds w·h·4 bytes.
            let d = frame.data;
            let (p00, p01, p10, p11) = (&d[i00..i00 + 4], &d[i01..i01 + 4], &d[i10..i10 + 4], &d[i11..i11 + 4]);
            for c in 0..4 {
                let top = p00[c] as f32 + (p01[c] as f32 - p00[c] as f32) * fx;
                let bot = p10[c] as f32 + (p11[c] as f32 - p10[c] as f32) * fx;
                px[c] = (top + (bot - top) * fy + 0.5) as u8;
            }
        }
    }
}

/// Shi–Tomasi score of the patch of half side `half` centred at (cx, cy) of `g`.
fn corner_score(g: &Plane, cx: usize, cy: usize, half: usize) -> f32 {
    let (w, h) = (g.width, g.height);
    if cx < half + 1 || cy < half + 1 || cx + half + 1 >= w || cy + half + 1 >= h {
        return 0.0;
    }
    let (mut sxx, mut syy, mut sxy) = (0.0f64, 0.0f64, 0.0f64);
    for y in cy - half..=cy + half {
        for x in cx - half..=cx + half {
            let gx = 0.5 * (g.get(x + 1, y) - g.get(x - 1, y)) as f64;
            let gy = 0.5 * (g.get(x, y + 1) - g.get(x, y - 1)) as f64;
            sxx += gx * gx;
            syy += gy * gy;
            sxy += gx * gy;
        }
    }
    let tr = 0.5 * (sxx + syy);
    let det = sxx * syy - sxy * sxy;
    let n = ((2 * half + 1) * (2 * half + 1)) as f64;
    ((tr - (tr * tr - det).max(0.0).sqrt()) / n) as f32
}

/// Per-frame head estimation; see the module docs.
#[derive(Clone, Debug)]
pub struct HeadMotion {
    /// Patch centres on the first frame.
    anchors: Vec<Pt>,
    /// First-frame templates, full and half resolution.
    tpl: Vec<Template>,
    tpl_h: Vec<Template>,
    /// The previous accepted frame's patches, resampled into first-frame
    /// coordinates (frame-to-frame matching survives slow changes of
    /// appearance: expressions, turns out of the image plane, light).
    ptpl: Vec<Template>,
    ptpl_h: Vec<Template>,
    have_prev: bool,
    /// Patch half side (full resolution).
    half: i32,
    /// The frame resampled into first-frame coordinates (only `area` filled),
    /// full and half resolution, with their integral images.
    stab: Plane,
    stab_h: Plane,
    integ: Integral,
    integ_h: Integral,
    matcher: Matcher,
    /// Area of `stab` the searches use (first-frame coordinates).
    area: Rect,
    /// Scratch per patch: matched positions in first-frame coordinates, γ, weights.
    dst: Vec<Pt>,
    gamma: Vec<f32>,
    weight: Vec<f32>,
    mapped: Vec<Pt>,
    coarse_range: i32,
    /// Inlier threshold, full-resolution pixels.
    tol: f32,
    sim: Similarity,
    prev_sim: Similarity,
    last: HeadEstimate,
}

impl HeadMotion {
    /// Picks the patches on the first frame (`first`) from its 26 points.
    pub fn new(first: &RgbaView, points: &MouthPoints) -> HeadMotion {
        let (w, h) = (first.width, first.height);
        let mut g = Plane::new(w, h);
        first.channel_into(1, &mut g);
        let mw = points.mw0().abs().max(4.0);
        let half = ((0.09 * mw).round() as i32).clamp(4, 16);
        let hu = half as usize;
        let mid = points.midline_x();
        let mid = if mid.is_finite() { mid } else { points[P::P9_15].x };
        let nose = points[P::P9_15];
        let upper = points[P::P8_9].y.min(points[P::P8_10].y).min(points[P::P8_1].y);
        // The rigid zone: the nose's lower half and the cheeks beside it, down
        // to the nose base (never nearer than 0.2 MW0 to the upper lip's
        // top). The eyes (about 0.75–0.85 MW0 above the nose base on the
        // clips) blink and look around, so the zone stops below them.
        let y_top = nose.y - ZONE_UP * mw;
        let y_bot = (nose.y + 0.08 * mw).min(upper - 0.2 * mw - half as f32);
        let (x_lo, x_hi) = (mid - ZONE_SIDE * mw, mid + ZONE_SIDE * mw);
        let step = hu.max(2);
        let mut cands: Vec<(f32, usize, usize)> = Vec::new();
        if y_bot.is_finite() && y_top.is_finite() && x_lo.is_finite() {
            let clampu = |v: f32, hi: usize| v.clamp(0.0, hi as f32) as usize;
            let (ya, yb) = (clampu(y_top, h), clampu(y_bot, h));
            let (xa, xb) = (clampu(x_lo, w), clampu(x_hi, w));
            let mut y = ya;
            while y <= yb {
                let mut x = xa;
                while x <= xb {
                    let s = corner_score(&g, x, y, hu);
                    if s > 0.0 {
                        cands.push((s, x, y));
                    }
                    x += step;
                }
                y += step;
            }
        }
        cands.sort_by(|a, b| b.0.total_cmp(&a.0));
        let best = cands.first().map(|c| c.0).unwrap_or(0.0);
        let min_d = 2.5 * half as f32;
        let mut anchors: Vec<Pt> = Vec::with_capacity(MAX_PATCHES);
        for &(s, x, y) in &cands {
            if anchors.len() >= MAX_PATCHES || s < MIN_SCORE_SHARE * best || s < MIN_SCORE {
                break;
            }
            let p = Pt::new(x as f32, y as f32);
            if anchors.iter().all(|a| a.dist(p) >= min_d) {
                anchors.push(p);
            }
        }
        let content = Content::square(half);
        // Coarse templates cover twice the patch's side (more texture at half resolution).
        let hh = half;
        let mut half_plane = Plane::new(w / 2, h / 2);
        for y in 0..h / 2 {
            for x in 0..w / 2 {
                half_plane.data[y * (w / 2) + x] = 0.25
                    * (g.get(2 * x, 2 * y)
                        + g.get(2 * x + 1, 2 * y)
                        + g.get(2 * x, 2 * y + 1)
                        + g.get(2 * x + 1, 2 * y + 1));
            }
        }
        let mut tpl = Vec::with_capacity(anchors.len());
        let mut tpl_h = Vec::with_capacity(anchors.len());
        for a in &anchors {
            let mut t = Template::new();
            t.extract(&g, (a.x as i64, a.y as i64), content);
            tpl.push(t);
            let mut t = Template::new();
            t.extract(&half_plane, ((a.x / 2.0) as i64, (a.y / 2.0) as i64), Content::square(hh));
            tpl_h.push(t);
        }
        let (ptpl, ptpl_h) = (tpl.clone(), tpl_h.clone());
        let coarse_range = ((COARSE_RANGE * mw / 2.0).ceil() as i32).max(2);
        // The searched area: the patches with their windows and searches.
        let reach = (2 * coarse_range + half + 4) as f32;
        let area = if anchors.is_empty() {
            Rect { x0: 0, y0: 0, x1: 0, y1: 0 }
        } else {
            let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
            for a in &anchors {
                x0 = x0.min(a.x);
                y0 = y0.min(a.y);
                x1 = x1.max(a.x);
                y1 = y1.max(a.y);
            }
            Rect::from_corners_clipped(x0, y0, x1, y1, reach, w, h)
        };
        let mut integ = Integral::new();
        integ.reserve(area.width() + 2, area.height() + 2);
        let mut integ_h = Integral::new();
        integ_h.reserve(area.width() / 2 + 2, area.height() / 2 + 2);
        let mut matcher = Matcher::new();
        let side = (2 * coarse_range + 1) as usize;
        matcher.reserve(side * side + 64);
        let n = anchors.len();
        HeadMotion {
            anchors,
            tpl,
            tpl_h,
            ptpl,
            ptpl_h,
            have_prev: false,
            half,
            stab: Plane::new(w, h),
            stab_h: Plane::new(w / 2, h / 2),
            integ,
            integ_h,
            matcher,
            area,
            dst: vec![Pt::new(0.0, 0.0); n],
            gamma: vec![0.0; n],
            weight: vec![0.0; n],
            mapped: vec![Pt::new(0.0, 0.0); n],
            coarse_range,
            tol: (0.025 * mw).max(1.0),
            sim: Similarity::IDENTITY,
            prev_sim: Similarity::IDENTITY,
            last: HeadEstimate { sim: Similarity::IDENTITY, inliers: n, patches: n, gamma: 1.0, ok: true },
        }
    }

    /// The patch centres picked on the first frame.
    pub fn anchors(&self) -> &[Pt] {
        &self.anchors
    }

    /// Patch half side in pixels.
    pub fn patch_half(&self) -> i32 {
        self.half
    }

    /// The last estimate.
    pub fn last(&self) -> HeadEstimate {
        self.last
    }

    /// Estimates the head's similarity in `frame` (same size as the first).
    pub fn estimate(&mut self, frame: &RgbaView) -> HeadEstimate {
        let n = self.anchors.len();
        if n < MIN_INLIERS || frame.width != self.stab.width || frame.height != self.stab.height {
            self.last = HeadEstimate { sim: self.sim, inliers: 0, patches: n, gamma: 0.0, ok: false };
            return self.last;
        }
        // 1. Two predictions: constant velocity and the previous estimate.
        let vel = self.sim.then_of(&self.prev_sim.inverse());
        let moving = vel.then_of(&self.sim);
        // 2–3. Coarse, half resolution, from each; the one with more inliers
        // (then higher γ) goes on.
        let mut coarse: Option<(Similarity, usize, f32)> = None;
        for pred in [moving, self.sim] {
            if !(pred.is_finite() && in_range(pred.scale())) {
                continue;
            }
            let Some((r, k, g)) = self.pass(frame, &pred, true, self.coarse_range) else { continue };
            if coarse.is_none_or(|(_, bk, bg)| k > bk || (k == bk && g > bg)) {
                coarse = Some((pred.then_of(&r), k, g));
            }
        }
        // 4. Fine, full resolution, twice.
        let mut best = None;
        if let Some((mut cur, _, _)) = coarse {
            let (mut inliers, mut gamma) = (0, 0.0);
            for _ in 0..2 {
                if let Some((r, k, g)) = self.pass(frame, &cur, false, 2) {
                    cur = cur.then_of(&r);
                    inliers = k;
                    gamma = g;
                }
            }
            best = Some((cur, inliers, gamma));
        }
        let (cur, inliers, gamma) = best.unwrap_or((self.sim, 0, 0.0));
        let step = cur.then_of(&self.sim.inverse());
        let min_in = MIN_INLIERS.max((MIN_SHARE * n as f32).ceil() as usize);
        let ok = inliers >= min_in
            && cur.is_finite()
            && in_range(cur.scale())
            && (step.scale() - 1.0).abs() <= MAX_STEP_SCALE
            && step.angle().abs() <= MAX_STEP_ANGLE;
        // A lost frame keeps the previous estimate, with no velocity.
        self.prev_sim = self.sim;
        if ok {
            self.sim = cur;
            self.refresh_prev(frame);
        }
        self.last = HeadEstimate { sim: self.sim, inliers, patches: n, gamma, ok };
        self.last
    }

    /// Resamples the frame through the accepted estimate and cuts the
    /// frame-to-frame templates from it.
    fn refresh_prev(&mut self, frame: &RgbaView) {
        let sim = self.sim;
        self.resample(frame, &sim, true);
        self.resample(frame, &sim, false);
        let c = Content::square(self.half);
        for i in 0..self.anchors.len() {
            let a = self.anchors[i];
            self.ptpl[i].extract(&self.stab, (a.x as i64, a.y as i64), c);
            self.ptpl_h[i].extract(&self.stab_h, ((a.x / 2.0) as i64, (a.y / 2.0) as i64), c);
        }
        self.have_prev = true;
    }

    /// `frame` resampled through `sim` into `stab` (or `stab_h`) over the area;
    /// returns the area at that resolution.
    fn resample(&mut self, frame: &RgbaView, sim: &Similarity, coarse: bool) -> Rect {
        let k = if coarse { 2usize } else { 1 };
        let a = self.area;
        let r = Rect { x0: a.x0 / k, y0: a.y0 / k, x1: a.x1 / k, y1: a.y1 / k };
        let plane = if coarse { &mut self.stab_h } else { &mut self.stab };
        let pw = plane.width;
        let (x1, y1) = (r.x1.min(pw), r.y1.min(plane.height));
        let kf = k as f32;
        // Half resolution samples at the centre of each 2×2 block.
        let off = if coarse { 0.5 } else { 0.0 };
        for y in r.y0..y1 {
            let s0 = sim.apply(Pt::new(r.x0 as f32 * kf + off, y as f32 * kf + off));
            let (du, dv) = (sim.a * kf, sim.b * kf);
            let row = &mut plane.data[y * pw + r.x0.min(x1)..y * pw + x1];
            for (i, v) in row.iter_mut().enumerate() {
                *v = green_at(frame, s0.x + du * i as f32, s0.y + dv * i as f32);
            }
        }
        r
    }

    /// One search-and-fit pass through `sim`: the residual similarity in
    /// first-frame coordinates, the inlier count and their mean γ.
    fn pass(
        &mut self,
        frame: &RgbaView,
        sim: &Similarity,
        coarse: bool,
        range: i32,
    ) -> Option<(Similarity, usize, f32)> {
        let k = if coarse { 2usize } else { 1 };
        let r = self.resample(frame, sim, coarse);
        if coarse {
            self.integ_h.build(&self.stab_h, r);
        } else {
            self.integ.build(&self.stab, r);
        }
        let off = Offsets::square(range);
        for i in 0..self.anchors.len() {
            let (plane, integ, tpl, ptpl) = if coarse {
                (&self.stab_h, &self.integ_h, &self.tpl_h[i], &self.ptpl_h[i])
            } else {
                (&self.stab, &self.integ, &self.tpl[i], &self.ptpl[i])
            };
            let mut m = self.matcher.search(plane, integ, tpl, off, true);
            if self.have_prev && !(m.valid && m.gamma >= REF_GAMMA) {
                // The first frame's patch no longer matches well: the previous frame's.
                let mp = self.matcher.search(plane, integ, ptpl, off, true);
                if mp.valid && (!m.valid || mp.gamma > m.gamma + REF_SLACK) {
                    m = mp;
                }
            }
            let (dx, dy) = m.offset();
            let at = self.anchors[i];
            let kf = k as f32;
            if m.valid && m.gamma >= MIN_GAMMA {
                self.dst[i] = Pt::new(at.x + dx * kf, at.y + dy * kf);
                self.gamma[i] = m.gamma;
            } else {
                self.dst[i] = at;
                self.gamma[i] = -1.0;
            }
        }
        let tol = self.tol * k as f32;
        let fit = self.robust_fit(tol)?;
        let (mut cnt, mut gs) = (0usize, 0.0f32);
        for i in 0..self.anchors.len() {
            if self.weight[i] > 0.0 {
                cnt += 1;
                gs += self.gamma[i];
            }
        }
        (cnt >= MIN_INLIERS).then_some((fit, cnt, gs / cnt.max(1) as f32))
    }

    /// Every pair's exact similarity as a hypothesis; the most inliers
    /// (residual ≤ `tol`) wins, ties by the smaller sum of residuals; then
    /// least squares over its inliers, twice. Leaves the inliers' weights in
    /// `weight`.
    fn robust_fit(&mut self, tol: f32) -> Option<Similarity> {
        let n = self.anchors.len();
        let mut best: Option<(usize, f32, Similarity)> = None;
        for i in 0..n {
            if self.gamma[i] < MIN_GAMMA {
                continue;
            }
            for j in i + 1..n {
                if self.gamma[j] < MIN_GAMMA {
                    continue;
                }
                let (src, dst) = ([self.anchors[i], self.anchors[j]], [self.dst[i], self.dst[j]]);
                let Some(h) = Similarity::fit(&src, &dst, &[1.0, 1.0]) else { continue };
                if !in_range(h.scale()) {
                    continue;
                }
                let (cnt, sum) = self.score(&h, tol);
                let better = match best {
                    None => true,
                    Some((bc, bs, _)) => cnt > bc || (cnt == bc && sum < bs),
                };
                if better {
                    best = Some((cnt, sum, h));
                }
            }
        }
        let (_, _, mut h) = best?;
        for _ in 0..2 {
            for i in 0..n {
                let e = h.apply(self.anchors[i]).dist(self.dst[i]);
                self.weight[i] = if self.gamma[i] >= MIN_GAMMA && e <= tol { 1.0 } else { 0.0 };
            }
            h = Similarity::fit(&self.anchors, &self.dst, &self.weight)?;
        }
        for i in 0..n {
            let e = h.apply(self.anchors[i]).dist(self.dst[i]);
            self.weight[i] = if self.gamma[i] >= MIN_GAMMA && e <= tol { 1.0 } else { 0.0 };
            self.mapped[i] = h.apply(self.anchors[i]);
        }
        Some(h)
    }

    fn score(&self, h: &Similarity, tol: f32) -> (usize, f32) {
        let (mut cnt, mut sum) = (0usize, 0.0f32);
        for i in 0..self.anchors.len() {
            if self.gamma[i] < MIN_GAMMA {
                continue;
            }
            let e = h.apply(self.anchors[i]).dist(self.dst[i]);
            if e <= tol {
                cnt += 1;
                sum += e;
            }
        }
        (cnt, sum)
    }
}

fn in_range(s: f32) -> bool {
    s.is_finite() && s >= SCALE_RANGE.0 && s <= SCALE_RANGE.1
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_head_from_a_slice_is_checked() {
        let s = Similarity::about(Pt::new(10.0, 20.0), 1.1, 0.1, 3.0, -2.0);
        assert_eq!(Similarity::from_slice(&s.to_array()), Ok(s));
        assert!(Similarity::from_slice(&[1.0, 0.0, 0.0]).is_err());
        assert!(Similarity::from_slice(&[f32::NAN, 0.0, 0.0, 0.0]).is_err());
        assert!(Similarity::from_slice(&[0.0, 0.0, 0.0, 0.0]).is_err(), "degenerate: no inverse");
        assert!(Similarity::from_slice(&[20.0, 0.0, 0.0, 0.0]).is_err());
    }

    #[test]
    fn similarity_algebra() {
        let s = Similarity::about(Pt::new(10.0, 20.0), 1.1, 0.1, 3.0, -2.0);
        let p = Pt::new(5.0, 7.0);
        let q = s.inverse().apply(s.apply(p));
        assert!(q.dist(p) < 1e-4);
        let t = Similarity::about(Pt::new(0.0, 0.0), 0.9, -0.2, 1.0, 1.0);
        let c = s.then_of(&t).apply(p);
        assert!(c.dist(s.apply(t.apply(p))) < 1e-4);
        let src = [Pt::new(0.0, 0.0), Pt::new(10.0, 0.0), Pt::new(0.0, 10.0)];
        let dst = src.map(|p| s.apply(p));
        let f = Similarity::fit(&src, &dst, &[1.0; 3]).unwrap();
        assert!((f.a - s.a).abs() < 1e-4 && (f.b - s.b).abs() < 1e-4 && (f.tx - s.tx).abs() < 1e-3);
        assert!(Similarity::fit(&src[..1], &dst[..1], &[1.0]).is_none());
    }
}
