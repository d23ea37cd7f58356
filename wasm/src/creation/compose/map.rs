//! The composed map of one frame, target pixel → point r of V → photo or
//! frame position (thesis §4.4.1 and Alg. 4.2 composed, see [`super`]), and
//! the small numeric helpers its rasterisers share.
//!
//! [`Map::node`] evaluates it exactly at one pixel: the target quad k and its
//! (u, v) by inverting the target's bilinear quad (Eq. 4.13–4.15), r by the
//! forward map of V's scaling quad k (Eq. 4.2–4.3), then [`Sources::at`]:
//! V's quad j holding r, its (u′, v′), and the photo's (or, for teeth, the
//! frame's) quad j at (u′, v′).

use super::N_V;
use crate::bilinear::Coeffs;
use crate::edges::Rect;
use crate::frame::RgbaView;
use crate::quads::{self, N_SCALING_QUADS, TEETH};
use crate::warp::{sample_bilinear_u8, DstQuad};

/// Width in photo pixels of the fade between the video's inner mouth and the lips.
const TEETH_EDGE_PX: f32 = 1.0;

/// The quad (+ 1, 0 for none) and (u, v) of the previous lookup in V, the
/// starting point of the next one's Newton step.
#[derive(Clone, Copy, Default, Debug)]
pub(super) struct LastHit {
    pub(super) quad: u8,
    pub(super) uv: (f32, f32),
}

/// The composed map at one pixel centre, exactly: the target quad, the
/// point r of V, the photo position `s`, and for the teeth the frame
/// position `f` and the frame's weight `w` (0 elsewhere).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct Node {
    /// Target scaling quad + 1 (0: outside the division; then r = s = the pixel).
    pub(super) k: u8,
    /// Whether r lies in one of V's teeth quads.
    pub(super) teeth: bool,
    pub(super) r: (f32, f32),
    pub(super) s: (f32, f32),
    pub(super) f: (f32, f32),
    pub(super) w: f32,
    pub(super) fade: f32,
    /// (u, v) in the target quad and V's lookup, the start of a neighbour's Newton step.
    pub(super) uv: (f32, f32),
    pub(super) hit: LastHit,
}

/// What V's point r takes its colour from: (quad, (u, v)) or nothing (the photo at r).
pub(super) type Place = ((f32, f32), (f32, f32), f32);

/// Where the colour of a point r of V comes from.
pub(super) struct Sources<'a> {
    pub(super) photo: RgbaView<'a>,
    pub(super) frame: RgbaView<'a>,
    /// V's label image; empty when not painted (then [`Sources::locate`] tests the quads).
    pub(super) label: &'a [u8],
    pub(super) win: Rect,
    pub(super) vdst: &'a [DstQuad; N_V],
    pub(super) photo_quads: &'a [Coeffs; N_V],
    pub(super) frame_quads: &'a [Coeffs; N_V],
    pub(super) teeth_weight: f32,
}

impl Sources<'_> {
    /// The label of the window pixel nearest (x, y): `label_at(x.round(), y.round())`
    /// without `round` (a library call in wasm and on baseline x86-64).
    #[inline]
    pub(super) fn label_near(&self, x: f32, y: f32) -> usize {
        self.label_at(x + 0.5, y + 0.5)
    }

    #[inline]
    pub(super) fn label_at(&self, x: f32, y: f32) -> usize {
        let (lx, ly) = (x - self.win.x0 as f32, y - self.win.y0 as f32);
        if !(lx >= 0.0 && ly >= 0.0) {
            return 0;
        }
        // Truncation is the floor here.
        let (lx, ly) = (lx as usize, ly as usize);
        if lx >= self.win.width() || ly >= self.win.height() {
            return 0;
        }
        self.label[ly * self.win.width() + lx] as usize
    }

    /// V's quad and (u, v) at (x, y), `None` outside V's division. `guess`
    /// is a nearby lookup's result (the start of the Newton step).
    #[inline]
    pub(super) fn locate(&self, x: f32, y: f32, guess: LastHit, predicted: bool) -> Option<(usize, (f32, f32))> {
        if self.label.is_empty() {
            // No label image: the guess's quad, then every quad.
            let g = (guess.quad as usize).checked_sub(1).filter(|&j| j < N_V);
            return g
                .into_iter()
                .chain((0..N_V).filter(|&j| Some(j) != g))
                .find_map(|j| self.vdst[j].hit(x, y).map(|uv| (j, uv)));
        }
        let mut found = None;
        let l = self.label_near(x, y);
        if l > 0 {
            let guess = (guess.quad as usize == l).then_some(guess.uv);
            found = self.vdst[l - 1].hit_near_from(x, y, guess, predicted).map(|uv| (l - 1, uv));
        }
        if found.is_none() {
            let mut first = if l > 0 { Some(l - 1) } else { None };
            for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                let m = self.label_at(x.floor() + dx, y.floor() + dy);
                if m == 0 || m == l {
                    continue;
                }
                first.get_or_insert(m - 1);
                if let Some(uv) = self.vdst[m - 1].hit(x, y) {
                    found = Some((m - 1, uv));
                    break;
                }
            }
            if found.is_none() {
                if let Some(j) = first {
                    let (u, v) = self.vdst[j].inv.map(x, y);
                    found = Some((j, (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0))));
                }
            }
        }
        found
    }

    /// §4.4.1 at V's point (x, y): the photo position, the frame position and
    /// the frame's weight (the warp of the photo's quad j, the frame's for
    /// teeth, onto V's quad j; the photo itself outside V's division), and
    /// this lookup's result for the next one's guess.
    #[inline]
    pub(super) fn at(&self, x: f32, y: f32, guess: LastHit) -> (LastHit, Place) {
        self.at_from(x, y, guess, false)
    }

    /// [`Sources::at`]; `predicted`: the guess is an interpolation of nearby lookups.
    #[inline]
    pub(super) fn at_from(&self, x: f32, y: f32, guess: LastHit, predicted: bool) -> (LastHit, Place) {
        if !(x.is_finite() && y.is_finite()) {
            return (LastHit::default(), ((0.0, 0.0), (0.0, 0.0), 0.0));
        }
        let Some((j, (u, v))) = self.locate(x, y, guess, predicted) else {
            return (LastHit::default(), ((x, y), (x, y), 0.0));
        };
        let hit = LastHit { quad: j as u8 + 1, uv: (u, v) };
        (hit, self.place(j, u as f64, v as f64))
    }

    /// §4.4.1 at (u, v) of V's quad j: the photo position, the frame position and the frame's weight.
    #[inline]
    pub(super) fn place(&self, j: usize, u: f64, v: f64) -> Place {
        let Some(pq) = self.photo_quads.get(j) else {
            return ((0.0, 0.0), (0.0, 0.0), 0.0);
        };
        let (sx, sy) = pq.eval(u, v);
        let s = (sx as f32, sy as f32);
        if TEETH.contains(&j) && self.teeth_weight > 0.0 {
            // Teeth quads run from the upper lip (v = 0) to the lower lip
            // (v = 1); within a pixel of either the video's inner mouth fades
            // into the photo's, which anti-aliases the lip edge.
            let k = self.vdst[j].inv.coeffs();
            let (tvx, tvy) = (k.a * u + k.c, k.e * u + k.g);
            // min(v, 1 − v), at least 0 (0 for NaN), by comparisons: `f64::min` is a library call in wasm.
            let m = if v < 1.0 - v { v } else { 1.0 - v };
            let edge_px = if m > 0.0 { m } else { 0.0 } * (tvx * tvx + tvy * tvy).sqrt();
            let w = self.teeth_weight * (edge_px as f32 / TEETH_EDGE_PX).clamp(0.0, 1.0);
            let (fx, fy) = self.frame_quads[j].eval(u, v);
            return (s, (fx as f32, fy as f32), w);
        }
        (s, s, 0.0)
    }

    /// The colour for photo position `s`, frame position `f` and frame weight `w`.
    #[inline]
    pub(super) fn shade(&self, s: (f32, f32), f: (f32, f32), w: f32) -> [u8; 4] {
        if !(w > 0.0) {
            return sample(&self.photo, s);
        }
        let fc = sample(&self.frame, f);
        if w >= 1.0 {
            return fc;
        }
        let pc = sample(&self.photo, s);
        [0, 1, 2, 3].map(|c| {
            let (p, q) = (pc[c] as f32, fc[c] as f32);
            (p + (q - p) * w + 0.5).clamp(0.0, 255.0) as u8
        })
    }
}

/// Bilinear sample at `p`: the four-channel fixed-point sampler where the
/// 2×2 block lies inside `img` (as in the interpolated cells), the clamping one elsewhere.
#[inline(always)]
pub(super) fn sample(img: &RgbaView, p: (f32, f32)) -> [u8; 4] {
    let (pw, ph) = (img.width as f32 - 1.0, img.height as f32 - 1.0);
    if p.0 >= 0.0 && p.1 >= 0.0 && p.0 < pw && p.1 < ph {
        crate::warp::sample_inner_u32(img.data, img.width, p.0, p.1).to_le_bytes()
    } else {
        sample_bilinear_u8(img, p.0, p.1)
    }
}

/// The geometry of one frame's composed map (target → V → photo or frame).
pub(super) struct Map<'a> {
    pub(super) win: Rect,
    /// Target quad + 1 per window pixel.
    pub(super) tag: &'a [u8],
    pub(super) tdst: &'a [DstQuad; N_SCALING_QUADS],
    pub(super) scoef: &'a [Coeffs; N_SCALING_QUADS],
    pub(super) reduced: bool,
    /// V's teeth quads' bounds, grown; `None` when the frame's pixels are not used.
    pub(super) teeth_box: Option<(f32, f32, f32, f32)>,
    pub(super) src: Sources<'a>,
}

impl Map<'_> {
    #[inline]
    pub(super) fn tag_at(&self, x: i32, y: i32) -> usize {
        let (ww, wh) = (self.win.width() as i32, self.win.height() as i32);
        if x < 0 || y < 0 || x >= ww || y >= wh {
            return 0;
        }
        self.tag[(y * ww + x) as usize] as usize
    }

    /// The exact composed map at window pixel (x, y); `near` is a nearby
    /// node, whose solutions start the Newton steps.
    pub(super) fn node(&self, x: i32, y: i32, near: &Node) -> Node {
        self.node_from(x, y, near, false)
    }

    /// [`Map::node`]; `predicted`: `near` holds an interpolation of nearby
    /// nodes' solutions (see [`predict`]), from which one Newton step is tried first.
    pub(super) fn node_from(&self, x: i32, y: i32, near: &Node, predicted: bool) -> Node {
        let gx = (x + self.win.x0 as i32) as f32;
        let gy = (y + self.win.y0 as i32) as f32;
        let k = self.tag_at(x, y);
        if k == 0 {
            return Node { r: (gx, gy), s: (gx, gy), f: (gx, gy), ..Node::default() };
        }
        let d = &self.tdst[k - 1];
        let (u, v) = if near.k as usize == k && d.inv.is_regular() {
            let (u0, v0) = near.uv;
            predicted
                .then(|| d.inv.refine1(u0, v0, gx, gy))
                .flatten()
                .or_else(|| d.inv.refine(u0, v0, gx, gy))
                .unwrap_or_else(|| d.inv.map(gx, gy))
        } else {
            d.inv.map(gx, gy)
        };
        let (rx, ry) = self.scoef[k - 1].eval(u as f64, v as f64);
        let (rx, ry) = (rx as f32, ry as f32);
        let fade = if self.reduced { smoothstep(quads::scaling_fade(k - 1, u, v)) } else { 1.0 };
        let (hit, (s, f, w)) = self.src.at_from(rx, ry, near.hit, predicted);
        Node {
            uv: (u, v),
            hit,
            k: k as u8,
            teeth: hit.quad > 0 && TEETH.contains(&(hit.quad as usize - 1)),
            r: (rx, ry),
            s,
            f,
            w,
            fade,
        }
    }
}

/// A start for the Newton steps of the node midway between `a` and `b`:
/// `a` with the mean of their (u, v) where both lie in the same quads.
#[inline]
pub(super) fn predict(a: &Node, b: &Node) -> Node {
    let mid = |p: (f32, f32), q: (f32, f32)| ((p.0 + q.0) * 0.5, (p.1 + q.1) * 0.5);
    let mut p = *a;
    if a.k == b.k {
        p.uv = mid(a.uv, b.uv);
    }
    if a.hit.quad == b.hit.quad {
        p.hit.uv = mid(a.hit.uv, b.hit.uv);
    }
    p
}

/// The larger of `a` and `b`, keeping `a` when `b` is NaN (a comparison:
/// `f32::max` is a library call in wasm).
#[inline(always)]
pub(super) fn fmax(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

/// The smaller of `a` and `b`, keeping `a` when `b` is NaN.
#[inline(always)]
pub(super) fn fmin(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

#[inline]
pub(super) fn lerp2(a: (f32, f32), b: (f32, f32), t: f32) -> (f32, f32) {
    (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
}

/// `v` in 16.16 fixed point, rounded half away from zero (as `round`, which
/// is a library call in wasm).
#[inline(always)]
pub(super) fn to_fixed(v: f32) -> i32 {
    let t = v as f64 * 65536.0;
    (t + 0.5f64.copysign(t)) as i32
}

/// [`crate::warp::sample_inner_u32`] at a position in 16.16 fixed point (rounded to
/// 1/256 px as there); 0 outside `data`.
#[inline(always)]
pub(super) fn sample_fixed(data: &[u8], w: usize, x: i32, y: i32) -> u32 {
    let (xi, yi) = ((x >> 16) as usize, (y >> 16) as usize);
    let fx = (((x & 0xFFFF) + 128) >> 8) as u32;
    let fy = (((y & 0xFFFF) + 128) >> 8) as u32;
    crate::warp::sample_u32_at(data, w, xi, yi, fx, fy)
}

#[inline]
pub(super) fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}
