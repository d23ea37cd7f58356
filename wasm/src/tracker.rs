//! The feature point tracker (thesis ch. 3, Fig. 3.3): follows the 26 mouth
//! points from the first frame of a video model through the next frames.
//!
//! Per frame, in the order of Alg. 3.1 / Fig. 3.3: the control points 8.4,
//! 8.9, 8.3 and 8.2 are matched first; MW0 and MH0 give the mouth state
//! ([`crate::mouth_state`]); the windows are edited for that state
//! ([`crate::windows`]); all other points are matched, the balanced ones
//! vertically only at the x of §3.3.4; then closed-mouth shapes are detected
//! and corrected ([`crate::closed_mouth`]).
//!
//! Matching uses γ ([`crate::ncc`]) on the green channel: §3.5.1 notes that
//! green separates lips from skin and teeth best, and the thesis does not say
//! which channel its matching used.
//!
//! Four modes ([`TrackMode`]): `FixedWindow` (the baseline), `Thesis`
//! (chapter 3 as written), `Robust` (the default; its departures from the
//! thesis, with the reason and the measured effect of each, are listed on
//! [`TrackMode::Robust`]) and `Stabilized` (Robust in the head's coordinates:
//! the thesis assumes a head facing the camera that does not move quickly,
//! §1.3.2 (2)–(3), and asks for better tracking as future work, §6.2 (4);
//! see [`TrackMode::Stabilized`]). Every mode reports the
//! points in image coordinates and, in [`TrackedFrame::shape_points`], with
//! the head's motion removed (the same points except in Stabilized mode and
//! in guided tracking with the detector's rigid landmarks,
//! [`Tracker::track_guided_head`]).
//!
//! Buffers (planes, pyramids, integral images, templates, the γ map, the edge
//! image) are reused: after the first tracked frame, tracking allocates nothing.

use crate::closed_mouth::{detect, ClosedMouth};
use crate::edges::{Rect, DEFAULT_EDGE_THRESHOLD};
use crate::error::CoreError;
use crate::frame::{Plane, RgbaView};
use crate::guide::{Guide, GuideParams, GuideUse};
use crate::head_motion::{warp_rgba_into, HeadMotion, Similarity};
use crate::landmark_head::LandmarkHead;
use crate::mouth_state::{MouthState, StateDetector, DEFAULT_DEAD_BAND};
use crate::ncc::{Content, Integral, Matcher, Offsets, Template};
use crate::points::{pixel_scale, MouthPoints, Pt, ALL, N_POINTS, P};
use crate::windows::{balanced_x, robust_windows, scaled_sizes, PointWindow, WindowSet};

/// Which tracking method to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackMode {
    /// Frame-to-frame NCC of every point with fixed square windows (35×35
    /// content in a 41×41 search window at the thesis's scale, i.e. ±3 px),
    /// integer offsets, nothing else: the baseline.
    FixedWindow,
    /// Chapter 3 as written: control points first, mouth states (Alg. 3.1),
    /// window editing (§3.3.1–3.3.3), balancing (§3.3.4), closed-mouth
    /// detection and correction (Alg. 3.2–3.4); integer offsets as in the thesis.
    Thesis,
    /// The default. Chapter 3's order, states and closed-mouth correction,
    /// with these departures. Each can be switched off ([`RobustOptions`]);
    /// mean / p95 error in px over the 9 reference points on d18, d10, d3
    /// (`TRACK_ABLATION=1 cargo test --release --test tracking_fixtures`):
    ///
    /// | | d18 | d10 | d3 |
    /// |---|---|---|---|
    /// | all on | 3.82 / 8.4 | 4.66 / 11.5 | 5.91 / 15.8 |
    /// | without 1 | 3.73 / 8.5 | 22.2 / 40.7 | 29.0 / 68.4 |
    /// | without 2 | 5.63 / 27.2 | 5.51 / 15.8 | 6.06 / 16.7 |
    /// | without 3 | 4.56 / 11.3 | 9.54 / 21.0 | 6.29 / 17.2 |
    /// | without 4 | 4.42 / 10.8 | 4.68 / 11.3 | 6.35 / 16.8 |
    /// | without 5 | 4.54 / 9.6 | 8.91 / 17.8 | 6.41 / 16.4 |
    /// | without 6 | 4.13 / 9.1 | 5.98 / 14.2 | 7.68 / 37.0 |
    /// | without 7 | 3.82 / 8.4 | 4.66 / 11.5 | 6.30 / 17.2 |
    /// | without 8 | 3.60 / 8.2 | 5.05 / 12.7 | 6.16 / 16.6 |
    /// | without 9 | 3.85 / 8.4 | 5.42 / 13.2 | 5.90 / 16.0 |
    /// | (FixedWindow) | 10.2 / 32.9 | 24.6 / 49.0 | 26.7 / 48.0 |
    ///
    /// 1. **Head motion first.** A large region (nose base to upper lip,
    ///    cheek to cheek) is matched coarse-to-fine (quarter resolution over
    ///    ±0.35 MW0, then ±2 px at half resolution), frame to frame and then
    ///    against the first frame (drift-free, kept when γ ≥ 0.7). Points
    ///    search their ±3 px around the moved position: the clips move the
    ///    head by up to 16 px a frame, far beyond ±3 px.
    /// 2. **Jaw motion.** The lower lip with the skin below it is matched the
    ///    same way relative to the head (−0.45…+0.5 MW0 vertically; d10
    ///    opens by 26 px in one frame). Lower-lip points start from there,
    ///    scaled by 1 − t² across the mouth (the opening is lens-shaped); the
    ///    chin 2.1 from 0.6 of it (on the clips the chin moves 0.5–0.8 as
    ///    much as the lower lip).
    /// 3. **Windows that hold what moves with the point**
    ///    ([`crate::windows::robust_windows`]): upper-lip points see the skin
    ///    above and the upper lip, lower-lip points the lower lip and the
    ///    skin below; the cavity and teeth stay out. This generalises the
    ///    thesis's own T_end = 0 for the inner upper points and replaces its
    ///    state-dependent editing (the states are still detected and reported).
    /// 4. **Sub-pixel peaks** (quadratic fit of γ): integer offsets cannot
    ///    follow motion slower than 0.5 px a frame and lag.
    /// 5. **Drift control by the first frame.** Each point's first-frame
    ///    template is also searched ±0.07 MW0 around the frame-to-frame
    ///    result (half resolution, then ±1 px) and wins when γ ≥ 0.8 and
    ///    within 0.05 of the frame-to-frame γ.
    /// 6. **Plausibility.** Each point stays in a box around its first-frame
    ///    position moved with the head (0.06–0.8 MW0 by point), and the corners stay
    ///    between the upper lip's peaks and the lower lip with a height
    ///    difference following the peaks' tilt (the corners were the points
    ///    most often lost).
    /// 7. **Frame border.** A point whose window is mostly outside the frame
    ///    keeps its predicted position instead of sticking to the border
    ///    (d3's chin leaves the frame).
    /// 8. **Free mid-line.** §3.3.4 balances 2.2, 2.3 and 8.2 at x = 8.1.x;
    ///    that assumes a frontal, symmetric mouth and costs accuracy on d3's
    ///    turned head (it helps d18 a little, the frontal clip), so these
    ///    three search freely. The side points keep §3.3.4's x rules, which
    ///    define where along the lips they are (on the synthetic clip
    ///    without them they slide along the contour: 4.0 px mean vs 2.1).
    ///    Output symmetry is `MouthPoints::symmetrized`'s job.
    /// 9. **Lip thickness.** After matching, the inner mid-line points keep
    ///    the first frame's lip thicknesses within ±30 %: 2.2.y − 8.1.y and
    ///    8.2.y − 2.3.y, and 2.3 stays between 2.2 and 8.2. The inner contour
    ///    borders the cavity and teeth, which appear and vanish (§3.1.2); the
    ///    outer contour borders skin and matches steadily. On d10, after the
    ///    head moves up, 2.3 slid ~10 px down onto the lower lip (mean 10.5
    ///    px); with the rule 4.3 px (Stabilized 11.0 → 4.1). ±15 % or ±20 %
    ///    measured no better. Closed mouths are still Alg. 3.4's (run after).
    Robust,
    /// Robust tracking in the head's coordinates. Per frame: the head's
    /// similarity relative to the first frame is estimated from rigid skin
    /// (nose and cheeks, [`crate::head_motion`]); the frame is resampled
    /// through it into the first frame's head coordinates around the mouth
    /// (bilinear, on a canvas with a margin of about one MW0 so that the
    /// mouth may leave the frame's area there); Robust tracks the mouth on
    /// that canvas (its frame-border rule maps windows back to the frame);
    /// the points are mapped back. [`TrackedFrame::shape_points`] are the
    /// points without the head's motion and [`TrackedFrame::head`] the
    /// similarity. A nod, a turn in the image plane or a step towards the
    /// camera no longer reads as mouth movement: on a synthetic clip whose
    /// face turns by ±8° and scales by 0.9–1.1 with a still mouth, MW0 / MH0
    /// of the shape points stay within 0.05 px of the first frame's (Robust's
    /// points: 8 px); with the mouth talking, the error falls from 3.2 px
    /// (Robust) to 1.9 px (`tests/tracking_head.rs`).
    ///
    /// On the real clips (mean / p95 / max px over the 9 reference points,
    /// `cargo test --release --test tracking_fixtures -- --nocapture`), where
    /// the heads also turn out of the image plane and the faces change
    /// expression (neither is a similarity), it is level with Robust:
    ///
    /// | | d18 | d10 | d3 |
    /// |---|---|---|---|
    /// | Stabilized | 3.97 / 9.5 / 14.5 | 4.98 / 11.2 / 22.8 | 5.37 / 13.2 / 23.6 |
    /// | Robust | 3.82 / 8.4 / 14.4 | 4.66 / 11.5 / 21.2 | 5.91 / 15.8 / 24.3 |
    ///
    /// Per point (mean px; 8.4 8.3 8.1 8.2 2.2 2.3 8.9 8.10 2.1): d18 4.3 4.0
    /// 2.9 4.7 3.0 5.1 3.0 2.7 6.0; d10 4.2 5.0 5.7 4.8 5.8 4.1 4.9 4.2 6.2;
    /// d3 8.1 3.3 5.1 4.4 5.2 3.6 5.5 4.2 9.0.
    ///
    /// The robust options apply to the inner Robust tracker. Cost: about
    /// 3–6× Robust per frame (the head's patch searches dominate).
    Stabilized,
}

/// The departures of [`TrackMode::Robust`] (also used by
/// [`TrackMode::Stabilized`]'s inner tracker), each on by default; switching
/// one off measures what it brings (numbers 1–9 as on [`TrackMode::Robust`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RobustOptions {
    /// 1: head motion first.
    pub head_motion: bool,
    /// 2: jaw motion for the lower lip and chin.
    pub jaw_motion: bool,
    /// 3: windows holding what moves with each point (else the thesis's
    /// windows with their state editing).
    pub point_windows: bool,
    /// 4: sub-pixel peaks.
    pub subpixel: bool,
    /// 5: drift control by the first frame's templates.
    pub first_frame: bool,
    /// 6: plausibility box and corner rules.
    pub plausibility: bool,
    /// 7: points whose window leaves the frame keep their prediction.
    pub border: bool,
    /// 8: 2.2, 2.3 and 8.2 searched freely (else balanced at 8.1.x as §3.3.4).
    pub free_midline: bool,
    /// 9: the lips' mid-line thicknesses (2.2.y − 8.1.y, 8.2.y − 2.3.y) near
    /// the first frame's, and 2.3 between 2.2 and 8.2.
    pub lip_thickness: bool,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            head_motion: true,
            jaw_motion: true,
            point_windows: true,
            subpixel: true,
            first_frame: true,
            plausibility: true,
            border: true,
            free_midline: true,
            lip_thickness: true,
        }
    }
}

/// Tracking parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// Alg. 3.3's edge threshold t for the closed-mouth correction (100 in the thesis).
    pub edge_threshold: f32,
    pub mode: TrackMode,
    /// Alg. 3.1's dead band in pixels (see [`crate::mouth_state`]).
    pub dead_band: f32,
    /// Robust mode's departures (ignored by the other modes).
    pub robust: RobustOptions,
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams {
            edge_threshold: DEFAULT_EDGE_THRESHOLD,
            mode: TrackMode::Robust,
            dead_band: DEFAULT_DEAD_BAND,
            robust: RobustOptions::default(),
        }
    }
}

/// The result of one tracked frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackedFrame {
    pub points: MouthPoints,
    pub state: MouthState,
    /// A changed frame of §3.2 (the mouth size changed).
    pub changed: bool,
    /// [S1, S2, S3] of Alg. 3.2 after Alg. 3.4.
    pub closed: [bool; 3],
    pub mw0: f32,
    pub mh0: f32,
    /// The points with the head's motion removed, in the first frame's head
    /// coordinates (Stabilized mode); `points` in the other modes.
    pub shape_points: MouthPoints,
    /// The head's similarity, first frame → this frame (Stabilized mode;
    /// the identity in the other modes).
    pub head: Similarity,
    /// Head patches agreeing with `head`, and whether this frame's estimate
    /// was accepted (else the previous one was kept). 0 / true in the other modes.
    pub head_inliers: u32,
    pub head_ok: bool,
    /// What [`Tracker::track_guided`] did with the frame's detection
    /// (`Missing` from [`Tracker::track`]).
    pub guide: GuideUse,
}

impl TrackedFrame {
    fn plain(points: MouthPoints, state: MouthState, changed: bool, closed: [bool; 3]) -> Self {
        TrackedFrame {
            points,
            state,
            changed,
            closed,
            mw0: 0.0,
            mh0: 0.0,
            shape_points: points,
            head: Similarity::IDENTITY,
            head_inliers: 0,
            head_ok: true,
            guide: GuideUse::Missing,
        }
    }
}

/// Stabilized mode: the head estimator, the inner Robust tracker that sees
/// the frames resampled into the first frame's head coordinates, and the
/// resampled frame. The resampled frame is a canvas with a margin of `pad`
/// pixels around the first frame's area: when the head moves up or away, the
/// mouth in first-frame coordinates can reach beyond the frame's border
/// while it is still inside the frame.
#[derive(Clone, Debug)]
struct Stabilizer {
    head: HeadMotion,
    inner: Tracker,
    buf: Vec<u8>,
    pad: f32,
    canvas_w: usize,
    canvas_h: usize,
}

impl Stabilizer {
    fn new(first: RgbaView, points: &MouthPoints, params: TrackerParams) -> Result<Stabilizer, CoreError> {
        let head = HeadMotion::new(&first, points);
        let mw = points.mw0().abs().max(4.0);
        // A multiple of 4: the inner tracker's half and quarter resolutions
        // keep the phase they have on the frame.
        let pad = (4.0 * (mw / 4.0).round()).clamp(8.0, 512.0);
        let (cw, ch) = (first.width + 2 * pad as usize, first.height + 2 * pad as usize);
        let mut buf = vec![0u8; cw * ch * 4];
        let to_frame = Similarity { a: 1.0, b: 0.0, tx: -pad, ty: -pad };
        warp_rgba_into(&first, &to_frame, Rect { x0: 0, y0: 0, x1: cw, y1: ch }, &mut buf, cw);
        let moved = points.translated(pad, pad);
        let canvas = RgbaView::new("stabilised frame", &buf, cw, ch)?;
        let inner = Tracker::new(canvas, &moved, TrackerParams { mode: TrackMode::Robust, ..params })?;
        Ok(Stabilizer { head, inner, buf, pad, canvas_w: cw, canvas_h: ch })
    }

    fn track(&mut self, frame: RgbaView) -> Result<TrackedFrame, CoreError> {
        let est = self.head.estimate(&frame);
        let p = self.pad;
        let to_frame = est.sim.then_of(&Similarity { a: 1.0, b: 0.0, tx: -p, ty: -p });
        // Only what the inner tracker reads this frame (plus a pixel for rounding).
        let r = self.inner.read_area();
        let r = Rect {
            x0: r.x0.saturating_sub(1),
            y0: r.y0.saturating_sub(1),
            x1: (r.x1 + 1).min(self.canvas_w),
            y1: (r.y1 + 1).min(self.canvas_h),
        };
        warp_rgba_into(&frame, &to_frame, r, &mut self.buf, self.canvas_w);
        let view = RgbaView { data: &self.buf, width: self.canvas_w, height: self.canvas_h };
        self.inner.frame_map = Some((to_frame, frame.width, frame.height));
        let t = self.inner.track(view)?;
        let shape = t.points.translated(-p, -p);
        Ok(TrackedFrame {
            points: est.sim.apply_points(&shape),
            shape_points: shape,
            head: est.sim,
            head_inliers: est.inliers as u32,
            head_ok: est.ok,
            mw0: shape.mw0(),
            mh0: shape.mh0(),
            ..t
        })
    }
}

/// Stabilized mode's last frame in the first frame's head coordinates: an
/// RGBA canvas with a margin of `pad` pixels on every side (first-frame
/// point (x, y) is canvas pixel (x + pad, y + pad)).
#[derive(Clone, Copy, Debug)]
pub struct StabilizedFrame<'a> {
    pub rgba: &'a [u8],
    pub width: usize,
    pub height: usize,
    pub pad: f32,
}

/// Robust mode constants (see [`TrackMode::Robust`]); lengths are in units
/// of the first frame's MW0.
mod robust {
    /// Head search range, frame to frame.
    pub const HEAD_RANGE: f32 = 0.35;
    /// Head search range against the first frame, around the frame-to-frame estimate.
    pub const HEAD_ABS_RANGE: f32 = 0.08;
    /// γ (half resolution) needed to accept the first-frame head match.
    pub const HEAD_ABS_GAMMA: f32 = 0.7;
    /// Jaw region: half width and depth below 8.2.
    pub const JAW_HALF_WIDTH: f32 = 0.35;
    pub const JAW_BELOW: f32 = 0.3;
    /// Jaw search relative to the head: horizontal, up, down.
    pub const JAW_RANGE: (f32, f32, f32) = (0.1, 0.45, 0.5);
    /// Share of the jaw's motion the chin 2.1 is predicted to follow.
    pub const CHIN_SHARE: f32 = 0.6;
    /// First-frame templates: search radius, minimum γ, allowed γ deficit.
    pub const REF_RADIUS: f32 = 0.07;
    pub const REF_MIN_GAMMA: f32 = 0.8;
    pub const REF_SLACK: f32 = 0.05;
    /// Below this share of its window inside the frame, a point keeps its prediction.
    pub const MIN_INSIDE: f32 = 0.7;
    /// Corners at least this far below the upper lip's peaks …
    pub const CORNER_BELOW_PEAK: f32 = 0.1;
    /// … at least this far above the lower lip's 8.8/8.7 …
    pub const CORNER_ABOVE_LOWER: f32 = 0.04;
    /// … and their height difference within this of the peaks' tilt.
    pub const CORNER_ROLL_TOL: f32 = 0.08;
    /// The lower lip's thickness at the mid-line stays within this share of
    /// the first frame's (either way).
    pub const LOWER_LIP_TOL: f32 = 0.3;
    /// Likewise for the upper lip (2.2.y − 8.1.y).
    pub const UPPER_LIP_TOL: f32 = 0.3;
}

/// Robust mode: how far (first-frame MW0) a point may be from its first-frame
/// position moved with the head, as (|dx|, up, down). Rigid face points
/// barely move; the upper lip moves about ±0.15 MW0 relative to the nose on
/// the clips, the corners ±0.2, the lower lip and chin drop with the jaw.
fn limits(p: P) -> (f32, f32, f32) {
    use P::*;
    match p {
        P9_15 | P10_8 | P10_7 => (0.06, 0.06, 0.06),
        P8_9 | P8_1 | P8_10 | P8_6 | P8_5 => (0.12, 0.15, 0.15),
        P8_4 | P8_3 | P2_4 | P2_5 => (0.2, 0.25, 0.25),
        P2_7 | P2_2 | P2_6 => (0.12, 0.2, 0.2),
        P2_1 => (0.2, 0.15, 0.6),
        _ => (0.2, 0.15, 0.8),
    }
}

/// Points that move with the jaw.
const JAW: [P; 11] =
    [P::P84_88, P::P8_8, P::P88_82, P::P8_2, P::P82_87, P::P8_7, P::P87_83, P::P2_9, P::P2_3, P::P2_8, P::P2_1];

/// Points matched first (Alg. 3.1 step 1.1).
const CONTROL: [P; 4] = [P::P8_4, P::P8_9, P::P8_3, P::P8_2];

/// The other points in matching order: 8.1 and 8.10 first (§3.3.4 needs
/// them for the x rules), then the balanced points, then the rest.
const OTHERS: [P; 22] = [
    P::P8_1,
    P::P8_10,
    P::P8_6,
    P::P8_5,
    P::P84_88,
    P::P8_8,
    P::P88_82,
    P::P82_87,
    P::P8_7,
    P::P87_83,
    P::P2_7,
    P::P2_2,
    P::P2_6,
    P::P2_9,
    P::P2_3,
    P::P2_8,
    P::P2_4,
    P::P2_5,
    P::P2_1,
    P::P10_8,
    P::P10_7,
    P::P9_15,
];

/// Matching scratch: template and γ map.
#[derive(Clone, Debug, Default)]
struct Scratch {
    tpl: Template,
    matcher: Matcher,
}

/// Half- and quarter-resolution planes of a frame, for coarse-to-fine search.
#[derive(Clone, Debug, Default)]
struct Pyramid {
    half: Plane,
    quarter: Plane,
}

/// The match of one point.
#[derive(Clone, Copy, Debug)]
struct PointMatch {
    pos: Pt,
    gamma: f32,
}

fn round_i(v: f32) -> i64 {
    if v.is_finite() {
        v.round().clamp(-1e9, 1e9) as i64
    } else {
        0
    }
}

/// Cuts the template `content` around `from` in `src` and searches it in
/// `cur` (whose integral images are `integ`) at the offsets `off` moved by
/// `pred − from` (rounded). The result is `from` plus the best offset.
#[allow(clippy::too_many_arguments)]
fn match_point(
    sc: &mut Scratch,
    integ: &Integral,
    src: &Plane,
    cur: &Plane,
    from: Pt,
    content: Content,
    pred: Pt,
    off: Offsets,
    subpixel: bool,
) -> Option<PointMatch> {
    if !from.is_finite() || !pred.is_finite() {
        return None;
    }
    if !sc.tpl.extract(src, (round_i(from.x), round_i(from.y)), content) {
        return None;
    }
    let sx = round_i(pred.x - from.x).clamp(-100_000, 100_000) as i32;
    let sy = round_i(pred.y - from.y).clamp(-100_000, 100_000) as i32;
    let m = sc.matcher.search(cur, integ, &sc.tpl, off.shifted(sx, sy), subpixel);
    if !m.valid {
        return None;
    }
    let (dx, dy) = m.offset();
    Some(PointMatch { pos: Pt::new(from.x + dx, from.y + dy), gamma: m.gamma })
}

/// 2×2 box downsampling of `src` over `r` into `dst` (sized to half of
/// `src`); returns the covered rectangle of `dst`.
fn downsample(src: &Plane, r: Rect, dst: &mut Plane) -> Rect {
    let (dw, dh) = (src.width / 2, src.height / 2);
    if dst.width != dw || dst.height != dh {
        dst.resize(dw, dh);
    }
    let d = Rect { x0: r.x0 / 2, y0: r.y0 / 2, x1: (r.x1 / 2).min(dw), y1: (r.y1 / 2).min(dh) };
    for y in d.y0..d.y1 {
        let a = &src.data[2 * y * src.width..][..src.width];
        let b = &src.data[(2 * y + 1) * src.width..][..src.width];
        let row = &mut dst.data[y * dw..][..dw];
        for x in d.x0..d.x1 {
            row[x] = 0.25 * (a[2 * x] + a[2 * x + 1] + b[2 * x] + b[2 * x + 1]);
        }
    }
    d
}

/// A large region for [`region_shift`]: its centre and the distances to its
/// left, right, top and bottom borders, in full-resolution pixels.
#[derive(Clone, Copy, Debug)]
struct Region {
    at: Pt,
    left: f32,
    right: f32,
    up: f32,
    down: f32,
}

/// Coarse-to-fine search of a region of `prev` in `cur`: at quarter
/// resolution over `pred` ± `range` (left, right, up, down; full-resolution
/// pixels), then ±2 at half resolution. Returns the region's displacement in
/// full-resolution pixels and γ at half resolution.
#[allow(clippy::too_many_arguments)]
fn region_shift(
    sc: &mut Scratch,
    prev: &Pyramid,
    cur: &Pyramid,
    integ_q: &Integral,
    integ_h: &Integral,
    reg: Region,
    pred: (f32, f32),
    range: (f32, f32, f32, f32),
) -> Option<((f32, f32), f32)> {
    let q = |v: f32, k: f32| if v.is_finite() { ((v / k).round() as i32).clamp(1, 100_000) } else { 1 };
    let content = |k: f32| Content {
        s_start: q(reg.left, k),
        s_end: q(reg.right, k),
        t_start: q(reg.up, k),
        t_end: q(reg.down, k),
    };
    let fq = Pt::new(reg.at.x / 4.0, reg.at.y / 4.0);
    let pq = Pt::new(fq.x + pred.0 / 4.0, fq.y + pred.1 / 4.0);
    let (rl, rr, ru, rd) = range;
    let off_q = Offsets { dx_min: -q(rl, 4.0), dx_max: q(rr, 4.0), dy_min: -q(ru, 4.0), dy_max: q(rd, 4.0) };
    let mq = match_point(sc, integ_q, &prev.quarter, &cur.quarter, fq, content(4.0), pq, off_q, true)?;
    let fh = Pt::new(reg.at.x / 2.0, reg.at.y / 2.0);
    let ph = Pt::new(fh.x + 2.0 * (mq.pos.x - fq.x), fh.y + 2.0 * (mq.pos.y - fq.y));
    let mh = match_point(sc, integ_h, &prev.half, &cur.half, fh, content(2.0), ph, Offsets::square(2), true)?;
    Some((((mh.pos.x - fh.x) * 2.0, (mh.pos.y - fh.y) * 2.0), mh.gamma))
}

/// Green channel of `img` over `r` into `plane` (sized to the image).
fn fill_green(img: &RgbaView, plane: &mut Plane, r: Rect) {
    let w = img.width;
    let (x0, x1) = (r.x0.min(w), r.x1.min(w));
    for y in r.y0..r.y1.min(img.height) {
        let src = &img.data[(y * w + x0) * 4..(y * w + x1) * 4];
        let dst = &mut plane.data[y * w + x0..y * w + x1];
        for (d, px) in dst.iter_mut().zip(src.chunks_exact(4)) {
            *d = px[1] as f32;
        }
    }
}

/// Bounding box of the finite points grown by `margin`, clipped to the image.
fn points_rect(m: &MouthPoints, margin: f32, width: usize, height: usize) -> Rect {
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for p in m.0.iter().filter(|p| p.is_finite()) {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    if x0 > x1 {
        return Rect { x0: 0, y0: 0, x1: width, y1: height };
    }
    Rect::from_corners_clipped(x0, y0, x1, y1, margin, width, height)
}

/// True when `a` and `b` hold the same values over `r`.
fn same_area(a: &Plane, b: &Plane, r: Rect) -> bool {
    if a.width != b.width || a.height != b.height {
        return false;
    }
    let (x0, x1) = (r.x0.min(a.width), r.x1.min(a.width));
    (r.y0..r.y1.min(a.height))
        .all(|y| a.data[y * a.width + x0..y * a.width + x1] == b.data[y * b.width + x0..y * b.width + x1])
}

/// Share of a content window around `at` inside a `width` × `height` frame.
fn inside_share(at: Pt, c: Content, width: usize, height: usize) -> f32 {
    let w = ((at.x + c.s_end as f32).min(width as f32 - 1.0) - (at.x - c.s_start as f32).max(0.0)).max(0.0);
    let h = ((at.y + c.t_end as f32).min(height as f32 - 1.0) - (at.y - c.t_start as f32).max(0.0)).max(0.0);
    w * h / ((c.width() - 1).max(1) * (c.height() - 1).max(1)) as f32
}

/// Robust mode: corners between the upper lip's peaks and the lower lip,
/// their height difference following the peaks' tilt (see [`TrackMode::Robust`] 6).
fn plausible_corners(m: &mut MouthPoints) {
    let mw = m.mw0().abs().max(4.0);
    for (c, peak, lower) in [(P::P8_4, P::P8_9, P::P8_8), (P::P8_3, P::P8_10, P::P8_7)] {
        let top = m[peak].y + robust::CORNER_BELOW_PEAK * mw;
        let bottom = (m[lower].y - robust::CORNER_ABOVE_LOWER * mw).max(top);
        m[c].y = m[c].y.clamp(top, bottom);
    }
    let (a, b) = (m[P::P8_9], m[P::P8_10]);
    if (b.x - a.x).abs() > 1.0 {
        let expected = (b.y - a.y) / (b.x - a.x) * (m[P::P8_3].x - m[P::P8_4].x);
        let excess = (m[P::P8_3].y - m[P::P8_4].y) - expected;
        let tol = robust::CORNER_ROLL_TOL * mw;
        if excess.abs() > tol {
            let fix = 0.5 * (excess.abs() - tol) * excess.signum();
            m[P::P8_3].y -= fix;
            m[P::P8_4].y += fix;
        }
    }
}

/// Robust mode 9: the inner lower lip 2.3 at about the first frame's lip
/// thickness `lower0` above 8.2 (within [`robust::LOWER_LIP_TOL`]), and
/// between 2.2 and 8.2. The lower lip's outer contour (lip against skin) is
/// a steadier match than its inner one, where the cavity and the teeth
/// appear and vanish (§3.1.2).
fn consistent_lower_lip(m: &mut MouthPoints, lower0: f32) {
    if !(lower0.is_finite() && lower0 > 0.0) {
        return;
    }
    let lip = m[P::P8_2].y;
    let tol = robust::LOWER_LIP_TOL;
    let (thick, thin) = (lip - lower0 * (1.0 + tol), lip - lower0 * (1.0 - tol));
    let y = m[P::P2_3].y.clamp(thick, thin);
    let y = y.max(m[P::P2_2].y).min(lip);
    if y.is_finite() {
        m[P::P2_3].y = y;
    }
}

/// Robust mode 9: the inner upper lip 2.2 at about the first frame's upper
/// lip thickness `upper0` below 8.1 (within [`robust::UPPER_LIP_TOL`]).
fn consistent_upper_lip(m: &mut MouthPoints, upper0: f32) {
    if !(upper0.is_finite() && upper0 > 0.0) {
        return;
    }
    let (top, tol) = (m[P::P8_1].y, robust::UPPER_LIP_TOL);
    let y = m[P::P2_2].y.clamp(top + upper0 * (1.0 - tol), top + upper0 * (1.0 + tol));
    if y.is_finite() {
        m[P::P2_2].y = y;
    }
}

/// Follows the 26 points through a video model. See the module docs.
#[derive(Clone, Debug)]
pub struct Tracker {
    params: TrackerParams,
    width: usize,
    height: usize,
    /// Green planes of the previous and current frames and of the first frame.
    prev: Plane,
    cur: Plane,
    reference: Plane,
    prev_pts: MouthPoints,
    ref_pts: MouthPoints,
    /// Integral images of `cur` (and, in Robust mode, of its pyramid levels).
    integ: Integral,
    integ_h: Integral,
    integ_q: Integral,
    sc: Scratch,
    windows: WindowSet,
    fixed: PointWindow,
    robust_win: [PointWindow; N_POINTS],
    detector: StateDetector,
    closed: ClosedMouth,
    /// How far beyond the points' bounding box their own searches reach.
    local_reach: f32,
    /// Robust mode: pyramids, the head's displacement from the first frame.
    prev_pyr: Pyramid,
    cur_pyr: Pyramid,
    ref_pyr: Pyramid,
    head_abs: (f32, f32),
    /// |MW0| of the first frame, and the first-frame template search radius.
    mw_ref: f32,
    ref_radius: i32,
    /// Stabilized mode: everything it needs (boxed: it holds a Tracker).
    stab: Option<Box<Stabilizer>>,
    /// Stabilized mode's inner tracker: canvas → video frame for this frame,
    /// and the frame's size (for the frame-border rule, [`TrackMode::Robust`] 7).
    frame_map: Option<(Similarity, usize, usize)>,
    /// Detector-guided tracking ([`Tracker::set_guide`]).
    guide: Option<Guide>,
    /// Guided mode: the head's motion from the detector's rigid landmarks.
    guide_head: Option<LandmarkHead>,
}

impl Tracker {
    /// Starts tracking from the first frame and its 26 points.
    pub fn new(first: RgbaView, points: &MouthPoints, params: TrackerParams) -> Result<Tracker, CoreError> {
        if !points.0.iter().all(|p| p.is_finite()) {
            return Err(CoreError::Points("a starting point is not a finite number".into()));
        }
        if !(params.edge_threshold.is_finite() && params.edge_threshold >= 0.0) {
            return Err(CoreError::Parameter(format!("edge threshold {} must be a number ≥ 0", params.edge_threshold)));
        }
        let (w, h) = (first.width, first.height);
        // Points may lie off the frame, but not further than the largest
        // frame (beyond that the head's and the guide's transforms overflow f32).
        let reach = crate::frame::MAX_SIDE as f32;
        let far = |v: f32, side: usize| v < -reach || v > side as f32 + reach;
        if let Some(i) = points.0.iter().position(|p| far(p.x, w) || far(p.y, h)) {
            return Err(CoreError::Points(format!(
                "point {} lies more than {reach} px outside the {w}×{h} frame",
                crate::points::NAMES[i]
            )));
        }
        // The buffers below are sized by the mouth width: a mouth wider than
        // the frame (and than 1024 px) is no mouth in it and could ask for gigabytes.
        let max_mw = w.max(h).max(1024) as f32;
        if points.mw0().abs() > max_mw {
            return Err(CoreError::Points(format!(
                "the mouth corners (8.4, 8.3) are {:.0} px apart, more than {max_mw} px in a {w}×{h} frame",
                points.mw0().abs()
            )));
        }
        let mut reference = Plane::new(w, h);
        first.channel_into(1, &mut reference);
        let windows = WindowSet::initial(points);
        let (half, margin) = scaled_sizes(points);
        let fixed = PointWindow::with_margin(Content::square(half), margin);
        let robust_win = robust_windows(points, half, margin);
        let detector = StateDetector::new(points.mw0(), points.mh0(), params.dead_band);
        // Alg. 3.2's 1 px at the thesis's scale (see closed_mouth).
        let closed = ClosedMouth::new(pixel_scale(points).max(1.0), params.edge_threshold);
        let max_content = windows
            .windows
            .iter()
            .chain(robust_win.iter())
            .map(|w| w.content.s_start.max(w.content.s_end).max(w.content.t_start).max(w.content.t_end))
            .max()
            .unwrap_or(half)
            .max(2 * half + 1);
        let mw_ref = points.mw0().abs().max(4.0);
        // The points' own searches reach their window plus the search range.
        let extent = |ws: &mut dyn Iterator<Item = &PointWindow>| {
            ws.map(|w| w.content.s_start.max(w.content.s_end).max(w.content.t_start).max(w.content.t_end))
                .max()
                .unwrap_or(half)
        };
        let local = match params.mode {
            TrackMode::Robust => {
                (extent(&mut robust_win.iter()).max(half) + margin) as f32
                    + (robust::REF_RADIUS * mw_ref).max(2.0)
                    + 3.0
            }
            _ => (max_content + 2 * margin + 4) as f32,
        };
        // Room for the largest areas, windows and searches the tracking can
        // use, so that no frame allocates (the mouth may open by about one
        // MW0 and the points' box grow accordingly).
        let bbox = points_rect(points, 0.0, w, h);
        let grow = |extra: f32, cap_w: usize, cap_h: usize, k: usize| {
            let bw = ((bbox.width() as f32 + 0.5 * mw_ref + 2.0 * extra + 4.0) as usize / k + 2).min(cap_w);
            let bh = ((bbox.height() as f32 + mw_ref + 2.0 * extra + 4.0) as usize / k + 2).min(cap_h);
            (bw, bh)
        };
        let mut integ = Integral::new();
        let (lw, lh) = grow(local + 2.0, w, h, 1);
        integ.reserve(lw, lh);
        let mut integ_h = Integral::new();
        let mut integ_q = Integral::new();
        if params.mode == TrackMode::Robust {
            let big = local + 0.75 * mw_ref;
            let (bw, bh) = grow(big, w / 2, h / 2, 2);
            integ_h.reserve(bw, bh);
            let (qw, qh) = grow(big, w / 4, h / 4, 4);
            integ_q.reserve(qw, qh);
        }
        let mut sc = Scratch::default();
        let win_px = ((2 * max_content + 1) * (2 * max_content + 1)) as usize;
        let region_px = ((1.2 * mw_ref + 2.0) * (0.5 * mw_ref + 2.0)) as usize;
        sc.tpl.reserve(win_px.max(region_px));
        let q = (2.0 * robust::HEAD_RANGE * mw_ref / 4.0 + 3.0) as usize;
        let jq = ((robust::JAW_RANGE.1 + robust::JAW_RANGE.2) * mw_ref / 4.0 + 3.0) as usize;
        sc.matcher.reserve((q * q).max(jq * q).max(64 * 64));
        let mut closed = closed;
        closed.reserve(((1.5 * mw_ref + 10.0) * (1.2 * mw_ref + 10.0)) as usize);
        let mut ref_pyr = Pyramid::default();
        let full = Rect { x0: 0, y0: 0, x1: w, y1: h };
        let hr = downsample(&reference, full, &mut ref_pyr.half);
        let mut quarter = Plane::default();
        downsample(&ref_pyr.half, hr, &mut quarter);
        ref_pyr.quarter = quarter;
        let stab = match params.mode {
            TrackMode::Stabilized => Some(Box::new(Stabilizer::new(first, points, params)?)),
            _ => None,
        };
        Ok(Tracker {
            params,
            width: w,
            height: h,
            prev: reference.clone(),
            cur: Plane::new(w, h),
            reference,
            prev_pts: *points,
            ref_pts: *points,
            integ,
            integ_h,
            integ_q,
            sc,
            windows,
            fixed,
            robust_win,
            detector,
            closed,
            local_reach: local,
            prev_pyr: ref_pyr.clone(),
            cur_pyr: Pyramid::default(),
            ref_pyr,
            head_abs: (0.0, 0.0),
            mw_ref,
            ref_radius: ((robust::REF_RADIUS * mw_ref).round() as i32).max(2),
            stab,
            frame_map: None,
            guide: None,
            guide_head: None,
        })
    }

    /// Switches on detector-guided tracking ([`crate::guide`]): from now on
    /// [`Tracker::track_guided`] pulls the points towards a face detector's.
    /// `detected` is the detector's result on the first frame (the frame the
    /// tracker started from), `None` when it found no face there. Not in
    /// Stabilized mode, whose points live in the head's coordinates.
    pub fn set_guide(&mut self, params: GuideParams, detected: Option<&MouthPoints>) -> Result<(), CoreError> {
        if self.stab.is_some() {
            return Err(CoreError::Parameter(
                "detector guidance works with the robust, thesis and fixed modes, not stabilized".into(),
            ));
        }
        self.guide = Some(Guide::new(params, &self.ref_pts, detected));
        Ok(())
    }

    /// [`Tracker::track`], then the fusion with the detector's points for
    /// this frame ([`crate::guide`]); the fused points are where the next
    /// frame's search starts. Without [`Tracker::set_guide`] (or with
    /// `detected` `None`) it is `track`.
    ///
    /// Against the fixtures' reference landmarks (MediaPipe Face Mesh in
    /// Python), with Face Mesh in the page as the detector (its points on
    /// every frame cached from the eval's harness page; `TRACK_GUIDES=dir
    /// cargo test --release --test tracking_fixtures guided_gains`), mean /
    /// p95 px over the 9 named points. Started from the detector's own
    /// frame-0 points, as the page's automatic placement starts
    /// (`TRACK_START_DETECTED=1`):
    ///
    /// | gain | d18 | d10 | d3 |
    /// |---|---|---|---|
    /// | 0 (Robust) | 3.97 / 10.1 | 6.27 / 13.8 | 5.92 / 15.9 |
    /// | 0.5 | 1.10 / 2.36 | 2.06 / 4.51 | 1.71 / 4.05 |
    /// | 0.7 | 0.96 / 1.66 | 1.47 / 2.80 | 1.44 / 2.56 |
    /// | **0.85** | 0.90 / 1.29 | 1.15 / 1.83 | 1.30 / 1.91 |
    /// | 1 (detector alone) | 0.87 / 1.12 | 1.02 / 1.23 | 1.20 / 1.48 |
    ///
    /// Started from the reference's frame 0 instead (Face Mesh's untracked
    /// first run, 2–5 px off its later frames; the offset keeps that error):
    /// 0.77 / 3.87, 1.97 / 3.02, 2.06 / 4.79 at 0.85 (Robust 3.82 / 8.39,
    /// 4.66 / 11.5, 5.91 / 15.8). What is left at gain 1 is the two Face
    /// Mesh implementations' disagreement (a constant 0.6–0.9 px, see
    /// web/src/detect). The gain is below 1 so that NCC's frame-to-frame
    /// motion still smooths the detector's jitter, which this reference
    /// (the same model) cannot show; on the synthetic clip with a noisy,
    /// biased detector (`tests/tracking_guided.rs`) 0.85 gives 0.98 px,
    /// gain 1 1.06, 0.5 1.09, against 2.20 for Robust and 1.91 for the
    /// detector alone (its bias included).
    pub fn track_guided(&mut self, frame: RgbaView, detected: Option<&MouthPoints>) -> Result<TrackedFrame, CoreError> {
        self.track_guided_head(frame, detected, None)
    }

    /// Head-motion compensation for guided tracking (issue 4; thesis §1.3.2
    /// assumes a still head): from now on [`Tracker::track_guided_head`]
    /// gives each frame the head's similarity from the detector's rigid
    /// landmarks ([`crate::landmark_head`]), `reference` being them on the
    /// first frame. Returns false (and compensates nothing) when those are
    /// unusable, e.g. the detector found no face there. Not in Stabilized
    /// mode, which has its own head estimate.
    pub fn set_guide_head(&mut self, reference: &[Pt]) -> Result<bool, CoreError> {
        if self.stab.is_some() {
            return Err(CoreError::Parameter("stabilized mode estimates the head itself".into()));
        }
        self.guide_head = LandmarkHead::new(reference);
        Ok(self.guide_head.is_some())
    }

    /// [`Tracker::track_guided`], and with [`Tracker::set_guide_head`] the
    /// head's similarity from this frame's rigid `landmarks` (`None`: no face
    /// found) in [`TrackedFrame::head`], with [`TrackedFrame::shape_points`]
    /// the points with it undone: what the compositor carries to the photo.
    /// The points themselves stay in frame coordinates, where the detector
    /// (which follows the head) and NCC track them; the thesis's tracking is
    /// unchanged, only what reaches the photo loses the head's motion.
    pub fn track_guided_head(
        &mut self,
        frame: RgbaView,
        detected: Option<&MouthPoints>,
        landmarks: Option<&[Pt]>,
    ) -> Result<TrackedFrame, CoreError> {
        let mut out = self.track_guided_points(frame, detected)?;
        if let Some(h) = self.guide_head.as_mut() {
            let (sim, ok) = h.estimate(landmarks);
            out.head = sim;
            out.head_ok = ok;
            out.shape_points = sim.inverse().apply_points(&out.points);
            out.mw0 = out.shape_points.mw0();
            out.mh0 = out.shape_points.mh0();
        }
        Ok(out)
    }

    fn track_guided_points(
        &mut self,
        frame: RgbaView,
        detected: Option<&MouthPoints>,
    ) -> Result<TrackedFrame, CoreError> {
        let mut out = self.track(frame)?;
        let Some(g) = self.guide.as_mut() else {
            return Ok(out);
        };
        let (fused, used) = g.fuse(&out.points, detected);
        out.guide = used;
        if used == GuideUse::Used {
            out.points = fused;
            out.shape_points = fused;
            out.mw0 = fused.mw0();
            out.mh0 = fused.mh0();
            self.prev_pts = fused;
        }
        Ok(out)
    }

    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// Stabilized mode: the last frame resampled into the first frame's head
    /// coordinates (only the mouth's surroundings, about 1.3 MW0 around the
    /// first frame's points, are updated). The shape points moved by `pad`
    /// are its points. `None` in the other modes.
    pub fn stabilized_frame(&self) -> Option<StabilizedFrame<'_>> {
        self.stab.as_deref().map(|s| StabilizedFrame {
            rgba: &s.buf,
            width: s.canvas_w,
            height: s.canvas_h,
            pad: s.pad,
        })
    }

    /// Tracks the next frame.
    pub fn track(&mut self, frame: RgbaView) -> Result<TrackedFrame, CoreError> {
        if (frame.width, frame.height) != (self.width, self.height) {
            return Err(CoreError::FrameSizeChanged {
                expected: (self.width, self.height),
                actual: (frame.width, frame.height),
            });
        }
        if let Some(st) = self.stab.as_deref_mut() {
            return st.track(frame);
        }
        // Only the area the searches can reach is read; the full-resolution
        // integral images cover only where the points search.
        let area = self.read_area();
        fill_green(&frame, &mut self.cur, area);
        let prev_pts = self.prev_pts;
        // A frame identical to the previous one around the mouth changes
        // nothing. (Balancing and the closed-mouth correction act on motion;
        // applied to the points the user placed on the first frame, they
        // would move them without any motion.)
        let local = points_rect(&prev_pts, self.local_reach, self.width, self.height);
        if same_area(&self.cur, &self.prev, local) {
            let upd = self.detector.update(prev_pts.mw0(), prev_pts.mh0());
            let closed = if self.params.mode == TrackMode::FixedWindow {
                [false; 3]
            } else {
                detect(&prev_pts, self.closed.max_h)
            };
            return Ok(TrackedFrame {
                mw0: prev_pts.mw0(),
                mh0: prev_pts.mh0(),
                ..TrackedFrame::plain(prev_pts, upd.state, upd.changed, closed)
            });
        }
        let mut out = match self.params.mode {
            TrackMode::FixedWindow => {
                self.integ.build(&self.cur, points_rect(&prev_pts, self.local_reach, self.width, self.height));
                self.track_fixed()
            }
            TrackMode::Thesis => {
                self.integ.build(&self.cur, points_rect(&prev_pts, self.local_reach, self.width, self.height));
                self.track_chapter3(&frame, false, &prev_pts.0)
            }
            // Stabilized mode returned above (its inner tracker is Robust).
            TrackMode::Robust | TrackMode::Stabilized => {
                let hr = downsample(&self.cur, area, &mut self.cur_pyr.half);
                let qr = downsample(&self.cur_pyr.half, hr, &mut self.cur_pyr.quarter);
                self.integ_h.build(&self.cur_pyr.half, hr);
                self.integ_q.build(&self.cur_pyr.quarter, qr);
                let preds = self.predict();
                self.integ
                    .build(&self.cur, points_rect(&MouthPoints(preds), self.local_reach, self.width, self.height));
                self.track_chapter3(&frame, true, &preds)
            }
        };
        // Points that could not be matched keep finite positions.
        for (p, q) in out.points.0.iter_mut().zip(prev_pts.0.iter()) {
            if !p.is_finite() {
                *p = *q;
            }
        }
        self.prev_pts = out.points;
        std::mem::swap(&mut self.prev, &mut self.cur);
        std::mem::swap(&mut self.prev_pyr, &mut self.cur_pyr);
        out.mw0 = out.points.mw0();
        out.mh0 = out.points.mh0();
        out.shape_points = out.points;
        Ok(out)
    }

    /// The baseline: every point frame to frame in its fixed window.
    fn track_fixed(&mut self) -> TrackedFrame {
        let prev = self.prev_pts;
        let mut pts = prev;
        let w = self.fixed;
        for p in ALL {
            if let Some(m) = match_point(
                &mut self.sc,
                &self.integ,
                &self.prev,
                &self.cur,
                prev[p],
                w.content,
                prev[p],
                w.offsets(),
                false,
            ) {
                pts[p] = m.pos;
            }
        }
        let upd = self.detector.update(pts.mw0(), pts.mh0());
        TrackedFrame::plain(pts, upd.state, upd.changed, [false; 3])
    }

    /// Robust mode, steps 1–2: predicted positions from the head's and the
    /// jaw's motion.
    fn predict(&mut self) -> [Pt; N_POINTS] {
        let m = self.prev_pts;
        let rp = self.ref_pts;
        let mw = self.mw_ref;
        // Head: nose base to upper lip, cheek to cheek, placed on the first
        // frame's points moved by the head's displacement so far.
        let half_w = ((rp[P::P10_7].x - rp[P::P10_8].x) * 0.5).abs().clamp(0.3 * mw, 1.2 * mw);
        let head_ref = Pt::new((rp[P::P10_8].x + rp[P::P10_7].x) * 0.5, rp[P::P9_15].y);
        let (h0x, h0y) = self.head_abs;
        let head_reg = |at: Pt| Region { at, left: half_w, right: half_w, up: 0.35 * mw, down: 0.12 * mw };
        let r = robust::HEAD_RANGE * mw;
        let f2f = region_shift(
            &mut self.sc,
            &self.prev_pyr,
            &self.cur_pyr,
            &self.integ_q,
            &self.integ_h,
            head_reg(Pt::new(head_ref.x + h0x, head_ref.y + h0y)),
            (0.0, 0.0),
            (r, r, r, r),
        )
        .map(|(s, _)| s)
        .unwrap_or((0.0, 0.0));
        let opts = self.params.robust;
        let f2f = if opts.head_motion { f2f } else { (0.0, 0.0) };
        let mut abs = (h0x + f2f.0, h0y + f2f.1);
        let ra = robust::HEAD_ABS_RANGE * mw;
        if !opts.head_motion {
            // Ablation only: no head estimate.
        } else if let Some((sa, g)) = region_shift(
            &mut self.sc,
            &self.ref_pyr,
            &self.cur_pyr,
            &self.integ_q,
            &self.integ_h,
            head_reg(head_ref),
            abs,
            (ra, ra, ra, ra),
        ) {
            if g >= robust::HEAD_ABS_GAMMA {
                abs = sa;
            }
        }
        self.head_abs = abs;
        let head = (abs.0 - h0x, abs.1 - h0y);
        // Jaw: the lower lip and the skin below it, relative to the head.
        let (lip, inner) = (m[P::P8_2], m[P::P2_3]);
        let top = inner.y.min(lip.y - 0.05 * mw);
        let bottom = lip.y + robust::JAW_BELOW * mw;
        let hh = (bottom - top) * 0.5;
        let jw = robust::JAW_HALF_WIDTH * mw;
        let jaw_reg = Region { at: Pt::new(lip.x, (top + bottom) * 0.5), left: jw, right: jw, up: hh, down: hh };
        let (jx, ju, jd) = robust::JAW_RANGE;
        let jaw = region_shift(
            &mut self.sc,
            &self.prev_pyr,
            &self.cur_pyr,
            &self.integ_q,
            &self.integ_h,
            jaw_reg,
            head,
            (jx * mw, jx * mw, ju * mw, jd * mw),
        )
        .map(|(s, _)| s)
        .unwrap_or(head);
        let jaw = if opts.jaw_motion { jaw } else { head };
        // The lower lip opens like a lens: a point at t = (x − mid-line) /
        // half-width drops by (1 − t²) of the jaw's drop; the chin by CHIN_SHARE.
        let mid = (m[P::P8_4].x + m[P::P8_3].x) * 0.5;
        let hw = (m.mw0() * 0.5).abs().max(2.0);
        let mut preds = m.0;
        for p in ALL {
            let k = if p == P::P2_1 {
                robust::CHIN_SHARE
            } else if JAW.contains(&p) {
                let t = ((m[p].x - mid) / hw).clamp(-1.0, 1.0);
                1.0 - t * t
            } else {
                0.0
            };
            preds[p.index()] = Pt::new(m[p].x + head.0 + k * (jaw.0 - head.0), m[p].y + head.1 + k * (jaw.1 - head.1));
        }
        preds
    }

    /// Matches point `p` of the previous frame around `pred` in window `w`.
    /// Robust mode adds sub-pixel peaks, the first frame's template and the
    /// frame-border rule (see [`TrackMode::Robust`] 4, 5, 7).
    fn match_one(&mut self, p: P, w: PointWindow, pred: Pt, robust: bool) -> Option<Pt> {
        let from = self.prev_pts[p];
        let opts = self.params.robust;
        if robust && opts.border && self.inside(from, w.content) < robust::MIN_INSIDE {
            return Some(pred);
        }
        let sub = robust && opts.subpixel;
        let m = match_point(&mut self.sc, &self.integ, &self.prev, &self.cur, from, w.content, pred, w.offsets(), sub)?;
        if !robust || !opts.first_frame {
            return Some(m.pos);
        }
        // The first frame's template: ±ref_radius at half resolution, then ±1.
        let (ml, mr, _, _) = w.margins();
        let vertical = ml == 0 && mr == 0;
        let rh = (self.ref_radius + 1) / 2;
        let coarse =
            if vertical { Offsets { dx_min: 0, dx_max: 0, dy_min: -rh, dy_max: rh } } else { Offsets::square(rh) };
        let c = w.content;
        let half = |v: i32| (v + 1) / 2;
        let ch =
            Content { s_start: half(c.s_start), s_end: half(c.s_end), t_start: half(c.t_start), t_end: half(c.t_end) };
        let from_ref = self.ref_pts[p];
        let fh = Pt::new(from_ref.x / 2.0, from_ref.y / 2.0);
        let ph = Pt::new(m.pos.x / 2.0, m.pos.y / 2.0);
        let Some(mh) =
            match_point(&mut self.sc, &self.integ_h, &self.ref_pyr.half, &self.cur_pyr.half, fh, ch, ph, coarse, false)
        else {
            return Some(m.pos);
        };
        let guess = Pt::new(from_ref.x + 2.0 * (mh.pos.x - fh.x), from_ref.y + 2.0 * (mh.pos.y - fh.y));
        let fine = if vertical { Offsets { dx_min: 0, dx_max: 0, dy_min: -1, dy_max: 1 } } else { Offsets::square(1) };
        match match_point(&mut self.sc, &self.integ, &self.reference, &self.cur, from_ref, w.content, guess, fine, sub)
        {
            Some(mr) if mr.gamma >= robust::REF_MIN_GAMMA && mr.gamma + robust::REF_SLACK >= m.gamma => Some(mr.pos),
            _ => Some(m.pos),
        }
    }

    /// The area of the next frame that tracking reads (from the previous points).
    fn read_area(&self) -> Rect {
        if self.params.mode == TrackMode::Robust {
            // The head region (nose base to upper lip, cheek to cheek) and the
            // jaw region with their search ranges, and the points' own searches
            // around positions that may have moved with them.
            let mw = self.mw_ref;
            let b = points_rect(&self.prev_pts, 0.0, self.width, self.height);
            let side = self.local_reach + 0.4 * mw;
            let clip = |v: f32, hi: usize| v.clamp(0.0, hi as f32) as usize;
            Rect {
                x0: clip(b.x0 as f32 - side, self.width),
                y0: clip(b.y0 as f32 - self.local_reach - 0.75 * mw, self.height),
                x1: clip(b.x1 as f32 + side, self.width),
                y1: clip(b.y1 as f32 + self.local_reach + 0.4 * mw, self.height),
            }
        } else {
            points_rect(&self.prev_pts, self.local_reach, self.width, self.height)
        }
    }

    /// Share of a window around `at` inside the frame. In Stabilized mode's
    /// inner tracker `at` is on the stabilised canvas and is mapped to the
    /// video frame first (the canvas has no border where the frame has one).
    fn inside(&self, at: Pt, c: Content) -> f32 {
        match self.frame_map {
            None => inside_share(at, c, self.width, self.height),
            Some((s, fw, fh)) => {
                let k = s.scale();
                let sc = |v: i32| ((v as f32 * k).round() as i32).max(0);
                let cs =
                    Content { s_start: sc(c.s_start), s_end: sc(c.s_end), t_start: sc(c.t_start), t_end: sc(c.t_end) };
                inside_share(s.apply(at), cs, fw, fh)
            }
        }
    }

    /// Robust mode, step 6: each point within its box around the first-frame
    /// position moved with the head.
    fn clamp_to_head(&self, pts: &mut MouthPoints) {
        let (hx, hy) = self.head_abs;
        let mw = self.mw_ref;
        for p in ALL {
            let a = Pt::new(self.ref_pts[p].x + hx, self.ref_pts[p].y + hy);
            let (lx, up, down) = limits(p);
            let q = &mut pts[p];
            q.x = q.x.clamp(a.x - lx * mw, a.x + lx * mw);
            q.y = q.y.clamp(a.y - up * mw, a.y + down * mw);
        }
    }

    /// Chapter 3 from predicted positions `pred` (the previous points in
    /// Thesis mode); `robust` switches on the Robust mode's departures.
    fn track_chapter3(&mut self, frame: &RgbaView, robust: bool, pred: &[Pt; N_POINTS]) -> TrackedFrame {
        let prev = self.prev_pts;
        let mut pts = prev;
        let opts = self.params.robust;
        let win =
            |t: &Self, p: P| if robust && opts.point_windows { t.robust_win[p.index()] } else { t.windows.get(p) };
        // Step 1.1: the control points.
        for p in CONTROL {
            let w = win(self, p);
            if let Some(q) = self.match_one(p, w, pred[p.index()], robust) {
                pts[p] = q;
            }
        }
        // Steps 1.2–3: MW0, MH0 and the state; window editing for it.
        let upd = self.detector.update(pts.mw0(), pts.mh0());
        if upd.state != self.windows.state {
            self.windows.apply_state(upd.state);
        }
        // The other points; in Thesis mode the balanced ones search
        // vertically at the §3.3.4 x.
        for p in OTHERS {
            let w = win(self, p);
            // Robust mode balances the side points only (see TrackMode::Robust 8).
            let balanced = !robust || !opts.free_midline || !matches!(p, P::P2_2 | P::P2_3 | P::P8_2);
            let column = if balanced { balanced_x(&pts, p).filter(|x| x.is_finite()) } else { None };
            let pp = pred[p.index()];
            let (w, target) = match column {
                Some(x) => (w.balanced(), Pt::new(x, pp.y)),
                None => (w, pp),
            };
            if let Some(q) = self.match_one(p, w, target, robust) {
                pts[p] = q;
                if let Some(x) = column {
                    pts[p].x = x;
                }
            }
        }
        if robust && opts.plausibility {
            self.clamp_to_head(&mut pts);
            plausible_corners(&mut pts);
        }
        if robust && opts.lip_thickness {
            let lower0 = self.ref_pts[P::P8_2].y - self.ref_pts[P::P2_3].y;
            let upper0 = self.ref_pts[P::P2_2].y - self.ref_pts[P::P8_1].y;
            consistent_upper_lip(&mut pts, upper0);
            consistent_lower_lip(&mut pts, lower0);
        }
        if robust && opts.free_midline {
            // 8.2 keeps its own x.
        } else if let Some(x) = balanced_x(&pts, P::P8_2).filter(|x| x.is_finite()) {
            // 8.2 was matched freely for MH0; §3.3.4 puts it at 8.1.x.
            pts[P::P8_2].x = x;
        }
        // Alg. 3.2–3.4.
        let closed = self.closed.run(frame, &mut pts);
        TrackedFrame::plain(pts, upd.state, upd.changed, closed)
    }
}
