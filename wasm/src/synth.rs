//! A synthetic video model with exact ground truth, for tests, benchmarks and
//! the browser example clip.
//!
//! A frontal face is drawn procedurally: textured skin (low-frequency lighting,
//! blotches and fine pores from fixed-seed value noise), a nose with nostrils
//! and a shadow under it, a philtrum, eyes and brows, a jaw line over a
//! shadowed neck, and a mouth whose shape is driven per frame by [`MouthPose`].
//! The lips are darker and redder than the skin, with a green contrast of
//! about 45–60 levels so that the green-channel Sobel of Alg. 3.3 (§3.5.2) finds
//! them at t = 100 as it does on real mouths; the inner mouth is dark, the
//! upper teeth show as a band under the upper lip when the mouth opens, and the
//! jaw (chin, lower lip) drops with the opening as in a real "ah".
//!
//! Every contour is an analytic function of the face coordinates, so the 26
//! points of [`crate::points`] are exact: corners where the lip contours meet,
//! 2.2/2.3 on the inner contours at the mid-line, 8.9/8.10 on the upper lip's
//! peaks, 2.1 at the bottom of the jaw line, 9.15 at the nose base, and the x
//! of the other points at the §3.3.4 rules. Pixel centres are at integer
//! coordinates. A pose's `offset` moves the whole head (texture included) by a
//! sub-pixel amount, because the texture is sampled in face coordinates with
//! bilinear interpolation.
//!
//! `render` does not allocate; the noise tables are made once in `new`.
//! [`turn`] turns and bobs the head (the expressive clip).

use crate::edges::Rect;
use crate::frame::RgbaView;
use crate::head_motion::{warp_rgba_into, Similarity};
use crate::points::{MouthPoints, Pt, N_POINTS, P};

pub mod turn;

/// The per-frame parameters of the drawn mouth.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MouthPose {
    /// Inner gap at the mid-line, 2.3.y − 2.2.y, in pixels (0 = closed).
    pub open: f32,
    /// Mouth width relative to the face's neutral mouth (1 = neutral).
    pub width_scale: f32,
    /// Global head translation in pixels.
    pub offset: (f32, f32),
}

impl Default for MouthPose {
    fn default() -> Self {
        MouthPose { open: 0.0, width_scale: 1.0, offset: (0.0, 0.0) }
    }
}

/// The standard schedules of [`schedule`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ScheduleKind {
    /// Closed → open "ah" → closed, repeated; head still; constant width.
    OpenClose,
    /// As `OpenClose`, with a smooth head translation of a few pixels
    /// (at most about 1 px per frame).
    OpenCloseMoving,
    /// Varied openings and widths ("ah", "oo", small syllables), small head motion.
    Talking,
}

/// Side of the noise tables (a power of two, they wrap).
const NT: usize = 256;

/// A procedural face; see the module docs.
#[derive(Clone, Debug)]
pub struct SynthFace {
    width: usize,
    height: usize,
    /// Mouth centre (mid-point of the corners) at offset (0, 0).
    cx: f32,
    cy: f32,
    /// Neutral half mouth width in pixels (MW0 / 2).
    s: f32,
    /// Fine (pores) and coarse (blotches) noise in [-1, 1], NT × NT each.
    fine: Vec<f32>,
    coarse: Vec<f32>,
    /// Skin tint varies a little per seed.
    skin: [f32; 3],
}

/// Fraction of the opening taken by the upper lip (the rest is the jaw).
const UPPER_SHARE: f32 = 0.25;
/// The inner contour spans t ∈ [-TI, TI] (t = u / half-width); 2.4/2.5 sit at ±TI.
const TI: f32 = 0.85;

/// SplitMix64.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn noise_table(seed: u64) -> Vec<f32> {
    (0..NT * NT)
        .map(|i| {
            let h = mix(seed ^ (i as u64).wrapping_mul(0x2545_F491_4F6C_DD1D));
            ((h >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
        })
        .collect()
}

/// floor without a libm call (inputs are small, finite pixel coordinates).
#[inline]
fn ffloor(x: f32) -> f32 {
    let i = x as i32 as f32;
    if i > x {
        i - 1.0
    } else {
        i
    }
}

#[inline]
#[allow(clippy::manual_clamp)] // max/min: no panic check, and NaN maps to 0
fn smooth(x: f32) -> f32 {
    x.max(0.0).min(1.0)
}

/// Coverage of a pixel whose centre is `d` pixels inside an edge.
#[inline]
fn cov(d: f32) -> f32 {
    smooth(d + 0.5)
}

#[inline]
fn lerp3(a: [f32; 3], b: [f32; 3], k: f32) -> [f32; 3] {
    [a[0] + (b[0] - a[0]) * k, a[1] + (b[1] - a[1]) * k, a[2] + (b[2] - a[2]) * k]
}

/// The lip contours at one t, in face pixels relative to the mouth centre (y down).
#[derive(Clone, Copy, Debug)]
struct Contours {
    outer_upper: f32,
    inner_upper: f32,
    inner_lower: f32,
    outer_lower: f32,
}

impl SynthFace {
    /// A `width` × `height` face, deterministic from `seed`. The mouth is
    /// 18 % of the smaller side wide (92 px at 512×512), centred horizontally at
    /// 66 % of the height.
    pub fn new(width: usize, height: usize, seed: u64) -> Self {
        let w = width.max(1);
        let h = height.max(1);
        let s = 0.09 * w.min(h) as f32;
        let r = mix(seed ^ 0x5EED);
        let tint = ((r & 0xFF) as f32 / 255.0 - 0.5) * 16.0;
        SynthFace {
            width: w,
            height: h,
            cx: w as f32 * 0.5,
            cy: h as f32 * 0.66,
            s,
            fine: noise_table(mix(seed ^ 1)),
            coarse: noise_table(mix(seed ^ 2)),
            skin: [214.0 + tint, 158.0 + tint * 0.6, 132.0 + tint * 0.4],
        }
    }

    /// Width of the face image in pixels.
    pub fn width(&self) -> usize {
        self.width
    }
    /// Height of the face image in pixels.
    pub fn height(&self) -> usize {
        self.height
    }
    /// Neutral mouth width MW0 in pixels.
    pub fn mouth_width(&self) -> f32 {
        2.0 * self.s
    }

    /// The standard schedule `kind` scaled to this face's mouth.
    pub fn schedule(&self, kind: ScheduleKind, n_frames: usize) -> Vec<MouthPose> {
        schedule_scaled(kind, n_frames, self.mouth_width())
    }

    /// Bilinear value noise with lattice spacing 1 / `inv_scale` pixels (period NT / inv_scale).
    #[inline]
    fn noise(table: &[f32], x: f32, y: f32, inv_scale: f32) -> f32 {
        let fx = x * inv_scale;
        let fy = y * inv_scale;
        let x0 = ffloor(fx);
        let y0 = ffloor(fy);
        let ax = fx - x0;
        let ay = fy - y0;
        // Two's complement wrap: the tables are NT-periodic, NT a power of two.
        let xi = (x0 as i64 as usize) & (NT - 1);
        let yi = (y0 as i64 as usize) & (NT - 1);
        let xj = (xi + 1) & (NT - 1);
        let yj = (yi + 1) & (NT - 1);
        let v00 = table[yi * NT + xi];
        let v10 = table[yi * NT + xj];
        let v01 = table[yj * NT + xi];
        let v11 = table[yj * NT + xj];
        let top = v00 + (v10 - v00) * ax;
        let bot = v01 + (v11 - v01) * ax;
        top + (bot - top) * ay
    }

    /// The lip contours at t = u / half-width for a pose with opening `open`.
    #[inline]
    fn contours(&self, t: f32, open: f32) -> Contours {
        let s = self.s;
        let t2 = (t * t).min(1.0);
        let seam = 0.05 * s * (1.0 - t2);
        // Opening profile of the inner contour (zero beyond ±TI) and of the outer one.
        let g_in = {
            let q = 1.0 - (t / TI) * (t / TI);
            if q > 0.0 {
                q.powf(0.8)
            } else {
                0.0
            }
        };
        let g_out = (1.0 - t2).powf(0.8);
        // Upper lip thickness with a Cupid's bow dip at the mid-line; lower lip fuller.
        let tu = s * (1.0 - t2).powf(0.75) * (0.37 - 0.09 * (-(t / 0.14) * (t / 0.14)).exp());
        let tl = s * 0.42 * (1.0 - t2).powf(0.6);
        let up = UPPER_SHARE * open;
        let down = (1.0 - UPPER_SHARE) * open;
        Contours {
            outer_upper: seam - 0.8 * up * g_out - tu,
            inner_upper: seam - up * g_in,
            inner_lower: seam + down * g_in,
            outer_lower: seam + down * g_out + tl,
        }
    }

    fn jaw_drop(open: f32) -> f32 {
        (1.0 - UPPER_SHARE) * open * 0.95
    }

    /// The exact 26 points for `pose`.
    pub fn points(&self, pose: &MouthPose) -> MouthPoints {
        let hw = self.s * pose.width_scale.max(0.05);
        let open = pose.open.max(0.0);
        let ox = self.cx + pose.offset.0;
        let oy = self.cy + pose.offset.1;
        let at = |t: f32, which: fn(&Contours) -> f32| -> Pt {
            let c = self.contours(t, open);
            Pt::new(ox + t * hw, oy + which(&c))
        };
        let ou = |c: &Contours| c.outer_upper;
        let iu = |c: &Contours| c.inner_upper;
        let il = |c: &Contours| c.inner_lower;
        let ol = |c: &Contours| c.outer_lower;
        let mut m = MouthPoints([Pt::default(); N_POINTS]);
        m[P::P8_4] = Pt::new(ox - hw, oy);
        m[P::P8_3] = Pt::new(ox + hw, oy);
        // 8.9/8.10: the peaks of the bow (the outer upper contour's minima).
        let tp = self.bow_peak_t(open);
        m[P::P8_9] = at(-tp, ou);
        m[P::P8_10] = at(tp, ou);
        // §3.3.4: 8.6 halfway 8.4→8.9, 8.5 halfway 8.10→8.3.
        m[P::P8_6] = at(-(1.0 + tp) * 0.5, ou);
        m[P::P8_5] = at((1.0 + tp) * 0.5, ou);
        m[P::P8_1] = at(0.0, ou);
        m[P::P84_88] = at(-0.75, ol);
        m[P::P8_8] = at(-0.5, ol);
        m[P::P88_82] = at(-0.25, ol);
        m[P::P8_2] = at(0.0, ol);
        m[P::P82_87] = at(0.25, ol);
        m[P::P8_7] = at(0.5, ol);
        m[P::P87_83] = at(0.75, ol);
        m[P::P2_4] = at(-TI, iu);
        m[P::P2_7] = at(-0.5, iu);
        m[P::P2_2] = at(0.0, iu);
        m[P::P2_6] = at(0.5, iu);
        m[P::P2_5] = at(TI, iu);
        m[P::P2_9] = at(-0.5, il);
        m[P::P2_3] = at(0.0, il);
        m[P::P2_8] = at(0.5, il);
        m[P::P2_1] = Pt::new(ox, oy + self.chin_v() + Self::jaw_drop(open));
        m[P::P10_8] = Pt::new(ox - 1.8 * self.s, oy - 0.55 * self.s);
        m[P::P10_7] = Pt::new(ox + 1.8 * self.s, oy - 0.55 * self.s);
        m[P::P9_15] = Pt::new(ox, oy + self.nose_base_v());
        m
    }

    /// t of the upper lip's peaks: the minimum of the outer upper contour on
    /// (0, 0.6), by golden-section search (the contour is unimodal there).
    fn bow_peak_t(&self, open: f32) -> f32 {
        let f = |t: f32| self.contours(t, open).outer_upper;
        let (mut a, mut b) = (0.05f32, 0.6f32);
        let g = 0.618_034f32;
        for _ in 0..40 {
            let c = b - g * (b - a);
            let d = a + g * (b - a);
            if f(c) < f(d) {
                b = d;
            } else {
                a = c;
            }
        }
        (a + b) * 0.5
    }

    fn chin_v(&self) -> f32 {
        1.7 * self.s
    }
    fn nose_base_v(&self) -> f32 {
        -0.8 * self.s
    }

    /// Draws `pose` into `out` (RGBA, width × height × 4; a shorter buffer is
    /// filled as far as it goes) and returns its exact points.
    ///
    /// Two passes: the face (skin, nose, eyes, jaw line, background) row by
    /// row, then the mouth column by column so that the lip contours are
    /// evaluated once per column.
    pub fn render(&self, pose: &MouthPose, out: &mut [u8]) -> MouthPoints {
        let w = self.width;
        let rows = (out.len() / 4 / w).min(self.height);
        let out = &mut out[..rows * w * 4];
        let open = pose.open.max(0.0);
        let ox = self.cx + pose.offset.0;
        let oy = self.cy + pose.offset.1;
        for (y, row) in out.chunks_exact_mut(w * 4).enumerate() {
            self.face_row(y as f32 - oy, ox, open, row);
        }
        self.mouth(pose, out, rows);
        self.points(pose)
    }

    /// Draws `pose` as [`SynthFace::render`] does, then moves the whole
    /// picture by `sim` (picture coordinates → image): out(x) = picture(sim⁻¹(x)),
    /// bilinear, clamped at the border. `scratch` holds the picture before the
    /// move (resized when needed). Returns the exact points moved by `sim`.
    /// With the identity the output equals `render`'s.
    pub fn render_similar(
        &self,
        pose: &MouthPose,
        sim: &Similarity,
        scratch: &mut Vec<u8>,
        out: &mut [u8],
    ) -> MouthPoints {
        let n = self.width * self.height * 4;
        scratch.resize(n, 0);
        let pts = self.render(pose, scratch);
        let view = RgbaView { data: scratch, width: self.width, height: self.height };
        let all = Rect { x0: 0, y0: 0, x1: self.width, y1: self.height };
        warp_rgba_into(&view, &sim.inverse(), all, out, self.width);
        sim.apply_points(&pts)
    }

    /// Pass 1: one row of the face at face row coordinate `v`.
    fn face_row(&self, v: f32, ox: f32, open: f32, row: &mut [u8]) {
        let s = self.s;
        let jaw = Self::jaw_drop(open);
        // Face: an ellipse centred 1.4 s above the mouth whose bottom is the chin.
        let fcy = -1.4 * s;
        let frx = 2.75 * s;
        let fry = self.chin_v() - fcy;
        let bg = [150.0f32, 160.0, 172.0];
        let neck = [150.0f32, 102.0, 86.0];
        let nb = self.nose_base_v();
        let near_nose = v > nb - 0.75 * s && v < -0.2 * s;
        let near_eyes = v > -3.4 * s && v < -2.5 * s;
        let rv = ((v - fcy) / fry).powi(2);
        let inv_frx = 1.0 / frx;
        let inv_3s = 1.0 / (3.0 * s);
        for (xi, px) in row.chunks_exact_mut(4).enumerate() {
            let u = xi as f32 - ox;
            let n_coarse = Self::noise(&self.coarse, u, v, 1.0 / 11.0);
            // Jaw line: lower half of the face ellipse, the chin dropping with the jaw.
            let q = (u * inv_frx) * (u * inv_frx);
            let mut inside_face = 0.0f32;
            let mut edge_shade = 0.0f32;
            if q < 1.0 {
                let half = (1.0 - q).sqrt();
                let bottom = fcy + fry * half + jaw * (1.0 - q) * (1.0 - q);
                let top = fcy - 1.3 * fry * half;
                let d = (bottom - v).min(v - top).min((frx - u.abs()) * 0.9);
                inside_face = cov(d);
                // Darker towards the outline (a round face), shadow on the jaw.
                let r = (q + rv).min(1.5);
                edge_shade = 0.22 * r * r;
            }
            // (Float-to-u8 casts saturate, so colours need no clamping.)
            let mut c = [0.0f32; 3];
            if inside_face > 0.0 {
                // Skin with lighting from the upper left.
                let n_fine = Self::noise(&self.fine, u, v, 1.0 / 1.6);
                let light = 1.0 - 0.06 * u * inv_3s - 0.04 * v * inv_3s - edge_shade;
                let tex = (1.0 + 0.035 * n_coarse + 0.03 * n_fine) * light;
                c = [self.skin[0] * tex, self.skin[1] * tex, self.skin[2] * tex];
                if near_nose && u.abs() < 0.6 * s {
                    let k = 1.0 - Self::nose_dark(u, v, nb, s);
                    c = [c[0] * k, c[1] * k, c[2] * k];
                }
                if near_eyes && u.abs() < 1.65 * s {
                    c = Self::eyes(u, v, s, c);
                }
            }
            if inside_face < 1.0 {
                // Outside the face: background above, a shadowed neck below the jaw.
                let out_c = if v > 0.0 && u.abs() < 2.2 * s {
                    let k = 1.0 + 0.03 * n_coarse;
                    [neck[0] * k, neck[1] * k, neck[2] * k]
                } else {
                    let k = 1.0 + 0.02 * n_coarse;
                    [bg[0] * k, bg[1] * k, bg[2] * k]
                };
                c = lerp3(out_c, c, inside_face);
            }
            px[0] = c[0] as u8;
            px[1] = c[1] as u8;
            px[2] = c[2] as u8;
            px[3] = 255;
        }
    }

    /// Darkening by the nostrils, the shadow under the nose tip and the philtrum.
    #[inline]
    fn nose_dark(u: f32, v: f32, nb: f32, s: f32) -> f32 {
        let dv = v - (nb - 0.12 * s);
        let nos_l = ((u + 0.32 * s) / (0.16 * s)).powi(2) + (dv / (0.08 * s)).powi(2);
        let nos_r = ((u - 0.32 * s) / (0.16 * s)).powi(2) + (dv / (0.08 * s)).powi(2);
        let nostril = (1.0 - nos_l.min(nos_r)).max(0.0).sqrt();
        let tip = ((u / (0.55 * s)).powi(2) + ((v - (nb - 0.25 * s)) / (0.3 * s)).powi(2)).min(1.0);
        let under = if v > nb - 0.1 * s && v < nb + 0.25 * s && u.abs() < 0.5 * s {
            let k = 1.0 - ((v - nb - 0.05 * s) / (0.2 * s)).abs();
            k.max(0.0) * (1.0 - (u / (0.5 * s)).powi(2)).max(0.0)
        } else {
            0.0
        };
        let ph = if v > nb && v < -0.2 * s {
            let ridge = ((u.abs() - 0.1 * s) / (0.04 * s)).powi(2);
            0.05 * (1.0 - ridge).max(0.0)
        } else {
            0.0
        };
        0.55 * nostril + 0.18 * under - 0.06 * (1.0 - tip) + ph
    }

    /// Eyes and brows (far from the mouth; for looks only).
    #[inline]
    fn eyes(u: f32, v: f32, s: f32, mut c: [f32; 3]) -> [f32; 3] {
        for side in [-1.0f32, 1.0] {
            let eu = u - side * 1.05 * s;
            let ev = v + 2.7 * s;
            let e = (eu / (0.42 * s)).powi(2) + (ev / (0.16 * s)).powi(2);
            if e < 1.0 {
                let iris = ((eu / (0.15 * s)).powi(2) + (ev / (0.15 * s)).powi(2)).sqrt();
                c = if iris < 0.45 {
                    [20.0, 16.0, 16.0]
                } else if iris < 1.0 {
                    [70.0, 52.0, 40.0]
                } else {
                    [228.0, 222.0, 215.0]
                };
            }
            let bv = v + 3.25 * s - 0.15 * (eu / (0.5 * s)).powi(2) * s;
            if eu.abs() < 0.55 * s && bv.abs() < 0.07 * s {
                c = [c[0] * 0.45, c[1] * 0.42, c[2] * 0.42];
            }
        }
        c
    }

    /// Pass 2: the lips, the inner mouth with teeth and tongue, and the fold
    /// under the lower lip, blended over the face of pass 1.
    fn mouth(&self, pose: &MouthPose, out: &mut [u8], rows: usize) {
        let s = self.s;
        let w = self.width;
        let hw = s * pose.width_scale.max(0.05);
        let open = pose.open.max(0.0);
        let ox = self.cx + pose.offset.0;
        let oy = self.cy + pose.offset.1;
        let jaw = Self::jaw_drop(open);
        let lip = [176.0f32, 98.0, 96.0];
        let lip_dark = [140.0f32, 68.0, 72.0];
        let lip_light = [200.0f32, 128.0, 124.0];
        let cavity = [58.0f32, 22.0, 28.0];
        let tongue = [150.0f32, 66.0, 74.0];
        let teeth = [226.0f32, 220.0, 204.0];
        let lower_teeth = [205.0f32, 198.0, 182.0];
        let clip = |a: f32, hi: usize| -> usize { a.clamp(0.0, hi as f32) as usize };
        let x0 = clip((ox - hw - 1.0).floor(), w);
        let x1 = clip((ox + hw + 2.0).ceil(), w);
        let y0 = clip((oy - 0.5 * s - open).floor(), rows);
        let y1 = clip((oy + 1.2 * s + open + jaw).ceil(), rows);
        for xi in x0..x1 {
            let u = xi as f32 - ox;
            let t = (u / hw).clamp(-1.0, 1.0);
            let k = self.contours(t, open);
            let corner = cov(hw - u.abs());
            let gap = (k.inner_lower - k.inner_upper).max(0.0);
            let teeth_h = (0.35 * gap).min(0.17 * s);
            let lower_teeth_h = if gap > 0.5 * s { ((gap - 0.5 * s) * 0.2).min(0.06 * s) } else { 0.0 };
            let tooth_gap = {
                let p = (u / (0.19 * s)).rem_euclid(1.0);
                if (p - 0.5).abs() > 0.44 {
                    0.82
                } else {
                    1.0
                }
            };
            let side = 1.0 - 0.35 * (t.abs() / TI).min(1.0).powi(2);
            let tk = tooth_gap * side;
            let tc = [teeth[0] * tk, teeth[1] * tk, teeth[2] * tk];
            let mid_seam = (k.inner_upper + k.inner_lower) * 0.5;
            let fold = k.outer_lower + 0.38 * s + 0.1 * jaw;
            let fold_u = (u / (0.7 * s)).powi(2);
            for yi in y0..y1 {
                let v = yi as f32 - oy;
                let i = (yi * w + xi) * 4;
                let Some(px) = out.get_mut(i..i + 4) else { continue };
                let mut c = [px[0] as f32, px[1] as f32, px[2] as f32];
                let in_lips = cov(v - k.outer_upper) * cov(k.outer_lower - v) * corner;
                if in_lips > 0.0 {
                    // Darker towards the seam, a highlight on the lower lip, lip wrinkles.
                    let lower = v > mid_seam;
                    let (edge, thick) = if lower {
                        (k.inner_lower, (k.outer_lower - k.inner_lower).max(1.0))
                    } else {
                        (k.inner_upper, (k.inner_upper - k.outer_upper).max(1.0))
                    };
                    let depth = ((v - edge).abs() / thick).clamp(0.0, 1.0);
                    let mut lc = lerp3(lip_dark, lip, (depth * 1.6).min(1.0));
                    if lower && depth > 0.35 && depth < 0.65 {
                        lc = lerp3(lc, lip_light, 0.35);
                    }
                    let stria = Self::noise(&self.fine, u * 1.8, v * 0.3, 1.0);
                    let n_fine = Self::noise(&self.fine, u, v, 1.0 / 1.6);
                    // A closed mouth shows a thin dark seam between the lips.
                    let seam = if gap < 2.0 { 0.12 * (-(v - mid_seam) * (v - mid_seam)).exp() } else { 0.0 };
                    let lk = 1.0 + 0.05 * stria + 0.02 * n_fine - seam;
                    lc = [lc[0] * lk, lc[1] * lk, lc[2] * lk];
                    c = lerp3(c, lc, in_lips);
                    let in_mouth = cov(v - k.inner_upper) * cov(k.inner_lower - v) * corner;
                    if in_mouth > 0.0 {
                        let dv = v - k.inner_upper;
                        let mut mc = cavity;
                        if dv > gap * 0.6 {
                            mc = lerp3(cavity, tongue, ((dv - gap * 0.6) / (gap * 0.4 + 1.0)).min(1.0));
                        }
                        if teeth_h > 0.5 {
                            mc = lerp3(mc, tc, cov(teeth_h - dv));
                        }
                        if lower_teeth_h > 0.5 {
                            let tt = cov(lower_teeth_h - (k.inner_lower - v));
                            mc = lerp3(mc, lower_teeth, tt * (1.0 - (t.abs() / TI).min(1.0)));
                        }
                        c = lerp3(c, mc, in_mouth);
                    }
                }
                // Shadow of the lower lip's fold (mentolabial sulcus).
                let fd = ((v - fold) / (0.12 * s)).powi(2) + fold_u;
                if fd < 1.0 && in_lips < 1.0 {
                    let kk = 1.0 - 0.12 * (1.0 - fd) * (1.0 - in_lips);
                    c = [c[0] * kk, c[1] * kk, c[2] * kk];
                }
                px[0] = c[0] as u8;
                px[1] = c[1] as u8;
                px[2] = c[2] as u8;
            }
        }
    }
}

/// Smooth 0→1 ramp over `n` steps (cosine), `i` in 0..=n.
fn ease(i: usize, n: usize) -> f32 {
    let a = i as f32 / n.max(1) as f32;
    0.5 - 0.5 * (std::f32::consts::PI * a).cos()
}

/// The standard schedule `kind` over `n_frames` for the 512×512 face of
/// [`SynthFace::new`] (mouth 92 px wide). Use [`SynthFace::schedule`] for other sizes.
pub fn schedule(kind: ScheduleKind, n_frames: usize) -> Vec<MouthPose> {
    schedule_scaled(kind, n_frames, 0.18 * 512.0)
}

/// Opening (px) of the `OpenClose` cycle at frame `i`: closed 8 frames, opening
/// over 12, open 6, closing over 12 (38 frames a cycle); peak 0.5·MW0.
fn open_close(i: usize, mw: f32) -> f32 {
    let peak = 0.5 * mw;
    match i % 38 {
        0..=7 => 0.0,
        k @ 8..=19 => peak * ease(k - 7, 12),
        20..=25 => peak,
        k => peak * (1.0 - ease(k - 25, 12)),
    }
}

fn schedule_scaled(kind: ScheduleKind, n_frames: usize, mw: f32) -> Vec<MouthPose> {
    let tau = std::f32::consts::TAU;
    (0..n_frames)
        .map(|i| {
            let f = i as f32;
            match kind {
                ScheduleKind::OpenClose => MouthPose { open: open_close(i, mw), ..MouthPose::default() },
                ScheduleKind::OpenCloseMoving => {
                    // A drift of ±6 px in x and ±4 px in y (largest speed ≈ 0.6 px/frame).
                    let sc = mw / 92.0;
                    MouthPose {
                        open: open_close(i, mw),
                        width_scale: 1.0,
                        offset: (
                            6.0 * sc * (tau * f / 64.0).sin(),
                            4.0 * sc * (tau * f / 45.0 + 1.0).sin() - 4.0 * sc * 1f32.sin(),
                        ),
                    }
                }
                ScheduleKind::Talking => {
                    // Syllables of 10 frames with varied peaks; "oo" narrows the mouth.
                    let syl = i / 10;
                    let k = i % 10;
                    let h = mix(syl as u64 ^ 0x7A1C) >> 40;
                    let peak = (0.08 + 0.4 * (h & 0xFF) as f32 / 255.0) * mw;
                    let narrow = if (h >> 8) & 3 == 0 { 0.85 } else { 1.0 };
                    let shape = (std::f32::consts::PI * k as f32 / 10.0).sin();
                    let sc = mw / 92.0;
                    MouthPose {
                        open: if syl == 0 { 0.0 } else { peak * shape },
                        width_scale: if syl == 0 { 1.0 } else { 1.0 + (narrow - 1.0) * shape },
                        offset: (3.0 * sc * (tau * f / 80.0).sin(), 2.0 * sc * (tau * f / 55.0).sin()),
                    }
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deterministic_and_points_on_features() {
        let face = SynthFace::new(256, 256, 7);
        let mut a = vec![0u8; 256 * 256 * 4];
        let mut b = vec![0u8; 256 * 256 * 4];
        let pose = MouthPose { open: 12.0, width_scale: 1.0, offset: (1.5, -0.5) };
        let pa = face.render(&pose, &mut a);
        let pb = face.render(&pose, &mut b);
        assert_eq!(a, b);
        assert_eq!(pa, pb);
        assert!((pa[P::P2_3].y - pa[P::P2_2].y - 12.0).abs() < 1e-3);
        assert!(pa.problems(256, 256).is_empty(), "{:?}", pa.problems(256, 256));
        // Inside the open mouth is dark; the lips are darker green than the skin above them.
        let g = |p: Pt| a[((p.y.round() as usize) * 256 + p.x.round() as usize) * 4 + 1];
        let mid = Pt::new(pa[P::P2_2].x, (pa[P::P2_2].y + pa[P::P2_3].y) * 0.5 + 2.0);
        assert!(g(mid) < 80, "inner mouth green {}", g(mid));
        let lip = Pt::new(pa[P::P8_2].x, (pa[P::P8_2].y + pa[P::P2_3].y) * 0.5);
        let skin = Pt::new(pa[P::P8_1].x, pa[P::P8_1].y - 6.0);
        assert!(g(skin) as i32 - g(lip) as i32 > 35, "skin {} lip {}", g(skin), g(lip));
        let other = SynthFace::new(256, 256, 8);
        let mut c = vec![0u8; 256 * 256 * 4];
        other.render(&pose, &mut c);
        assert_ne!(a, c);
    }

    #[test]
    fn schedules_have_requested_length() {
        for k in [ScheduleKind::OpenClose, ScheduleKind::OpenCloseMoving, ScheduleKind::Talking] {
            let s = schedule(k, 120);
            assert_eq!(s.len(), 120);
            assert!(s.iter().all(|p| p.open >= 0.0 && p.open.is_finite()));
            assert_eq!(s[0].open, 0.0);
        }
    }
}
