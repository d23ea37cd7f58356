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
//! thesis are listed on [`TrackMode::Robust`]) and `Stabilized` (Robust in the head's coordinates:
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

mod chapter3;
mod guided;
mod matching;
mod robust;
mod stabilizer;

use matching::{downsample, fill_green, inside_share, points_rect, same_area, Pyramid, Scratch};
pub use stabilizer::StabilizedFrame;
use stabilizer::Stabilizer;

use crate::closed_mouth::{detect, ClosedMouth};
use crate::confidence::{confidence, shape_plausibility, Evidence};
use crate::edges::{Rect, DEFAULT_EDGE_THRESHOLD};
use crate::error::CoreError;
use crate::frame::{Plane, RgbaView};
use crate::guide::{Guide, GuideParams, GuideUse};
use crate::head_motion::Similarity;
use crate::landmark_head::LandmarkHead;
use crate::mouth_state::{MouthState, StateDetector, DEFAULT_DEAD_BAND};
use crate::ncc::{Content, Integral};
use crate::points::{pixel_scale, MouthPoints, Pt, N_POINTS};
use crate::windows::{robust_windows, scaled_sizes, PointWindow, WindowSet};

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
    /// with these departures, each switched by a field of [`RobustOptions`]
    /// (why each, and what each brings on the real clips:
    /// `docs/decisions/002-robust-departures.md`; the fixture test
    /// `robust_ablation` checks that each one helps):
    ///
    /// 1. **Head motion first.** A large region (nose base to upper lip,
    ///    cheek to cheek) is matched coarse-to-fine (quarter resolution over
    ///    ±0.35 MW0, then ±2 px at half resolution), frame to frame and then
    ///    against the first frame (drift-free, kept when γ ≥ 0.7). Points
    ///    search their ±3 px around the moved position.
    /// 2. **Jaw motion.** The lower lip with the skin below it is matched the
    ///    same way relative to the head (−0.45…+0.5 MW0 vertically). Lower-lip
    ///    points start from there, scaled by 1 − t² across the mouth (the
    ///    opening is lens-shaped); the chin 2.1 from 0.6 of it.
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
    ///    position moved with the head (0.06–0.8 MW0 by point), and the
    ///    corners stay between the upper lip's peaks and the lower lip with a
    ///    height difference following the peaks' tilt.
    /// 7. **Frame border.** A point whose window is mostly outside the frame
    ///    keeps its predicted position instead of sticking to the border.
    /// 8. **Free mid-line.** §3.3.4 balances 2.2, 2.3 and 8.2 at x = 8.1.x;
    ///    that assumes a frontal, symmetric mouth, so these three search
    ///    freely. The side points keep §3.3.4's x rules, which define where
    ///    along the lips they are. Output symmetry is
    ///    `MouthPoints::symmetrized`'s job.
    /// 9. **Lip thickness.** After matching, the inner mid-line points keep
    ///    the first frame's lip thicknesses within ±30 %: 2.2.y − 8.1.y and
    ///    8.2.y − 2.3.y, and 2.3 stays between 2.2 and 8.2. The inner contour
    ///    borders the cavity and teeth, which appear and vanish (§3.1.2); the
    ///    outer contour borders skin and matches steadily. Closed mouths are
    ///    still Alg. 3.4's (run after).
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
    /// similarity, so a nod, a turn in the image plane or a step towards the
    /// camera does not read as mouth movement (`tests/tracking_head.rs`; on
    /// the real clips: `docs/decisions/003-stabilized-mode.md`). The robust
    /// options apply to the inner Robust tracker.
    Stabilized,
    /// Robust tracking pulled each frame towards a face detector's points
    /// ([`crate::guide`], [`Tracker::track_guided`]): the tracker starts with
    /// a guide of [`GuideParams::default`] and no detection on the first
    /// frame; [`Tracker::set_guide`] gives that detection and the gain, and
    /// [`Tracker::set_guide_head`] the head's motion from the detector's rigid
    /// landmarks. Computes exactly what Robust with `set_guide` computes.
    Guided,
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
    /// Which tracking method to run.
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
    /// The 26 points in image coordinates.
    pub points: MouthPoints,
    /// The mouth state of Alg. 3.1.
    pub state: MouthState,
    /// A changed frame of §3.2 (the mouth size changed).
    pub changed: bool,
    /// [S1, S2, S3] of Alg. 3.2 after Alg. 3.4.
    pub closed: [bool; 3],
    /// MW0 = 8.3.x − 8.4.x of the shape points.
    pub mw0: f32,
    /// MH0 = 8.2.y − 8.9.y of the shape points.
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
    /// Whether this frame's head estimate was accepted.
    pub head_ok: bool,
    /// What [`Tracker::track_guided`] did with the frame's detection
    /// (`Missing` from [`Tracker::track`]).
    pub guide: GuideUse,
    /// Mean γ (Eq. 3.1) of this frame's frame-to-frame point matches (1 for
    /// a frame identical to the previous one around the mouth, 0 when no
    /// point could be matched).
    pub ncc: f32,
    /// How much to trust the frame's points, in [0, 1]; below
    /// [`crate::confidence::LOW`] the frame is doubtful. The formula:
    /// [`crate::confidence`].
    pub confidence: f32,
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
            ncc: 1.0,
            confidence: 1.0,
        }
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
    /// Sum and count of this frame's frame-to-frame match γ.
    gamma: (f32, u32),
}

impl Tracker {
    /// Starts tracking from the first frame and its 26 points.
    ///
    /// # Errors
    /// [`CoreError::Points`] when a starting point is not finite, [`CoreError::Parameter`] for a
    /// bad edge threshold; in Stabilized mode also the errors of the stabilised canvas.
    pub fn new(first: RgbaView, points: &MouthPoints, params: TrackerParams) -> Result<Tracker, CoreError> {
        // Guided tracks as Robust does, with a guide from the start.
        let guided = params.mode == TrackMode::Guided;
        let params = if guided { TrackerParams { mode: TrackMode::Robust, ..params } } else { params };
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
            guide: guided.then(|| Guide::new(GuideParams::default(), points, None)),
            guide_head: None,
            gamma: (0.0, 0),
        })
    }

    /// The parameters given to [`Tracker::new`].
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
    ///
    /// # Errors
    /// [`CoreError::FrameSizeChanged`] when the frame's size differs from the first frame's.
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
        self.gamma = (0.0, 0);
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
            let mut out = TrackedFrame {
                mw0: prev_pts.mw0(),
                mh0: prev_pts.mh0(),
                ..TrackedFrame::plain(prev_pts, upd.state, upd.changed, closed)
            };
            out.confidence = self.unguided_confidence(&out);
            return Ok(out);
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
            // Stabilized mode returned above (its inner tracker is Robust); Guided runs as Robust (`new`).
            TrackMode::Robust | TrackMode::Stabilized | TrackMode::Guided => {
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
        let (sum, n) = self.gamma;
        out.ncc = if n > 0 { (sum / n as f32).clamp(-1.0, 1.0) } else { 0.0 };
        out.confidence = self.unguided_confidence(&out);
        Ok(out)
    }

    /// [`crate::confidence`] of a frame tracked without a detector.
    fn unguided_confidence(&self, t: &TrackedFrame) -> f32 {
        let shape = shape_plausibility(&t.points, &self.ref_pts);
        confidence(&Evidence { guide: None, gamma: t.ncc, gap: 0.0, reject: 1.0, shape })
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
}
