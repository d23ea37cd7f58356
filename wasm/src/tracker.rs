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
//! Three modes ([`TrackMode`]):
//! - `FixedWindow`: frame-to-frame matching of every point with the initial
//!   square windows (35 in 41 at the thesis's scale), integer offsets. The baseline.
//! - `Thesis`: ch. 3 as written (states, window editing, balancing,
//!   closed-mouth correction), integer offsets like the thesis.
//! - `Robust` (default): the thesis's steps plus the departures listed on
//!   [`TrackMode::Robust`], each kept because it measurably helped.
//!
//! Buffers (planes, integral images, templates, the γ map, the edge image)
//! are reused: after the first tracked frame, tracking allocates nothing.

use crate::closed_mouth::ClosedMouth;
use crate::edges::{Rect, DEFAULT_EDGE_THRESHOLD};
use crate::error::CoreError;
use crate::frame::{Plane, RgbaView};
use crate::mouth_state::{MouthState, StateDetector, DEFAULT_DEAD_BAND};
use crate::ncc::{Content, Integral, Matcher, Offsets, Template};
use crate::points::{pixel_scale, MouthPoints, Pt, ALL, N_POINTS, P};
use crate::windows::{balanced_x, robust_windows, scaled_sizes, PointWindow, WindowSet};

/// Which tracking method to run (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TrackMode {
    /// Frame-to-frame NCC with fixed square windows: the baseline.
    FixedWindow,
    /// Chapter 3 as written.
    Thesis,
    /// The thesis's steps with drift control; see [`crate::tracker`] docs
    /// and `ROBUST.md`-style notes on [`Tracker`].
    Robust,
}

/// Tracking parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// Alg. 3.3's edge threshold t for the closed-mouth correction (100 in the thesis).
    pub edge_threshold: f32,
    pub mode: TrackMode,
    /// Alg. 3.1's dead band in pixels (see [`crate::mouth_state`]).
    pub dead_band: f32,
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams { edge_threshold: DEFAULT_EDGE_THRESHOLD, mode: TrackMode::Robust, dead_band: DEFAULT_DEAD_BAND }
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
}

/// Matching scratch: integral images, template, γ map.
#[derive(Clone, Debug, Default)]
struct Scratch {
    integ: Integral,
    tpl: Template,
    matcher: Matcher,
}

/// Half- and quarter-resolution planes of a frame, for coarse-to-fine search.
#[derive(Clone, Debug, Default)]
struct Pyramid {
    half: Plane,
    quarter: Plane,
}

/// 2×2 box downsampling of `src` over `r` (in `src` pixels) into `dst`
/// (sized to half of `src`); returns the covered rectangle of `dst`.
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

/// Coarse-to-fine search of a large region: the window `content` around
/// `from` (full-resolution pixels) of the previous pyramid is searched in the
/// current one around `from + pred` within ±`range` (full-resolution), first
/// at quarter resolution, then refined by ±2 at half resolution. Returns the
/// region's displacement in full-resolution pixels and γ at half resolution.
#[allow(clippy::too_many_arguments)]
fn region_shift(
    sc: &mut Scratch,
    prev: &Pyramid,
    cur: &Pyramid,
    integ_q: &Integral,
    integ_h: &Integral,
    from: Pt,
    content: (f32, f32, f32, f32),
    pred: (f32, f32),
    range: (f32, f32, f32, f32),
) -> Option<((f32, f32), f32)> {
    let (l, r, u, d) = content;
    let q = |v: f32, k: f32| ((v / k).round() as i32).max(1);
    let cq = Content { s_start: q(l, 4.0), s_end: q(r, 4.0), t_start: q(u, 4.0), t_end: q(d, 4.0) };
    let fq = Pt::new(from.x / 4.0, from.y / 4.0);
    let pq = Pt::new(fq.x + pred.0 / 4.0, fq.y + pred.1 / 4.0);
    let (rl, rr, ru, rd) = range;
    let off_q = Offsets { dx_min: -q(rl, 4.0), dx_max: q(rr, 4.0), dy_min: -q(ru, 4.0), dy_max: q(rd, 4.0) };
    let mq = match_point_with(sc, integ_q, &prev.quarter, &cur.quarter, fq, cq, pq, off_q, true)?;
    let shift_q = ((mq.pos.x - fq.x) * 4.0, (mq.pos.y - fq.y) * 4.0);
    let ch = Content { s_start: q(l, 2.0), s_end: q(r, 2.0), t_start: q(u, 2.0), t_end: q(d, 2.0) };
    let fh = Pt::new(from.x / 2.0, from.y / 2.0);
    let ph = Pt::new(fh.x + shift_q.0 / 2.0, fh.y + shift_q.1 / 2.0);
    let mh = match_point_with(sc, integ_h, &prev.half, &cur.half, fh, ch, ph, Offsets::square(2), true)?;
    Some((((mh.pos.x - fh.x) * 2.0, (mh.pos.y - fh.y) * 2.0), mh.gamma))
}

/// Result of matching one point.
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
/// `cur` at the offsets `off` moved by `pred − from` (rounded). With
/// `column`, the result's x is that column (balancing, §3.3.4).
#[allow(clippy::too_many_arguments)]
fn match_point(
    sc: &mut Scratch,
    src: &Plane,
    cur: &Plane,
    from: Pt,
    content: Content,
    pred: Pt,
    off: Offsets,
    subpixel: bool,
) -> Option<PointMatch> {
    let integ = std::mem::take(&mut sc.integ);
    let r = match_point_with(sc, &integ, src, cur, from, content, pred, off, subpixel);
    sc.integ = integ;
    r
}

/// [`match_point`] with the integral images of `cur` given.
#[allow(clippy::too_many_arguments)]
fn match_point_with(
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
    let ax = round_i(from.x);
    let ay = round_i(from.y);
    if !sc.tpl.extract(src, (ax, ay), content) {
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

/// Green channel of `img` over `r` into `plane` (already sized to the image).
fn fill_green(img: &RgbaView, plane: &mut Plane, r: Rect) {
    let w = img.width;
    for y in r.y0..r.y1.min(img.height) {
        let src = &img.data[(y * w + r.x0) * 4..(y * w + r.x1.min(w)) * 4];
        let dst = &mut plane.data[y * w + r.x0..y * w + r.x1.min(w)];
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

/// Robust mode: how far (in first-frame MW0) a point may be from its
/// first-frame position moved with the head: (|dx|, up, down).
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

/// Robust mode: corners stay below the upper lip's peaks and above the
/// lower lip, and their height difference follows the tilt of the peaks.
/// Measured on the reference clips, the corners lie 0.10–0.36 MW0 below the
/// peaks and the corner height difference follows the head's roll.
fn plausible_corners(m: &mut MouthPoints) {
    let mw = m.mw0().abs().max(4.0);
    let lo = knob("PL_LO", 0.06);
    for (c, peak, lower) in [(P::P8_4, P::P8_9, P::P8_8), (P::P8_3, P::P8_10, P::P8_7)] {
        let top = m[peak].y + lo * mw;
        let bottom = (m[lower].y - 0.04 * mw).max(top);
        m[c].y = m[c].y.clamp(top, bottom);
    }
    // Roll: the corners' height difference as the peaks' slope predicts.
    let (a, b) = (m[P::P8_9], m[P::P8_10]);
    if (b.x - a.x).abs() > 1.0 {
        let slope = (b.y - a.y) / (b.x - a.x);
        let expected = slope * (m[P::P8_3].x - m[P::P8_4].x);
        let actual = m[P::P8_3].y - m[P::P8_4].y;
        let tol = knob("PL_ROLL", 0.08) * mw;
        let excess = actual - expected;
        if excess.abs() > tol {
            let fix = (excess.abs() - tol) * excess.signum() * 0.5;
            m[P::P8_3].y -= fix;
            m[P::P8_4].y += fix;
        }
    }
}

/// Development knobs (temporary).
fn knob(name: &str, default: f32) -> f32 {
    std::env::var(format!("TK_{name}")).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Points that move with the jaw (predicted from the chin region in Robust mode).
const JAW: [P; 11] = [
    P::P84_88,
    P::P8_8,
    P::P88_82,
    P::P8_2,
    P::P82_87,
    P::P8_7,
    P::P87_83,
    P::P2_9,
    P::P2_3,
    P::P2_8,
    P::P2_1,
];

/// Points matched first (Alg. 3.1 step 1.1).
const CONTROL: [P; 4] = [P::P8_4, P::P8_9, P::P8_3, P::P8_2];

/// The other points in matching order: the upper lip's 8.1 and 8.10 first
/// (§3.3.4 needs them for the x rules), then the balanced points, then the rest.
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

/// Follows the 26 points through a video model. See the module docs.
#[derive(Clone, Debug)]
pub struct Tracker {
    params: TrackerParams,
    width: usize,
    height: usize,
    prev: Plane,
    cur: Plane,
    reference: Plane,
    prev_pts: MouthPoints,
    ref_pts: MouthPoints,
    sc: Scratch,
    windows: WindowSet,
    fixed: PointWindow,
    detector: StateDetector,
    closed: ClosedMouth,
    /// Reach of a point's matching beyond its position (for the filled area).
    reach: f32,
    /// Robust mode: pyramids of the previous and current frames and the
    /// integral images of the current one's levels.
    prev_pyr: Pyramid,
    cur_pyr: Pyramid,
    integ_h: Integral,
    integ_q: Integral,
    /// |MW0| of the first frame.
    mw_ref: f32,
    /// Robust mode: per-point windows (see [`robust_windows`]).
    robust_win: [PointWindow; N_POINTS],
    /// Robust mode: the first frame's pyramid and the head's displacement
    /// from the first frame.
    ref_pyr: Pyramid,
    head_abs: (f32, f32),
    /// Robust mode: search radius of the first frame's templates around the
    /// frame-to-frame result.
    ref_radius: i32,
}

/// Robust mode: the first frame's template replaces the frame-to-frame match
/// when its γ is at least this …
const REF_MIN_GAMMA: f32 = 0.8;
/// … and at most this much below the frame-to-frame γ.
const REF_SLACK: f32 = 0.05;
/// Robust mode: coarse search ranges per point, in units of the first MW0.
const COARSE_X: f32 = 0.08;
const COARSE_Y: f32 = 0.08;
const COARSE_JAW_Y: f32 = 0.15;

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
        let mut reference = Plane::new(w, h);
        first.channel_into(1, &mut reference);
        let windows = WindowSet::initial(points);
        let (half, margin) = scaled_sizes(points);
        let fixed = PointWindow::with_margin(Content::square(half), margin);
        let detector = StateDetector::new(points.mw0(), points.mh0(), params.dead_band);
        let scale = pixel_scale(points);
        let closed = ClosedMouth::new(scale.max(1.0), params.edge_threshold);
        let max_content = windows
            .windows
            .iter()
            .map(|w| w.content.s_start.max(w.content.s_end).max(w.content.t_start).max(w.content.t_end))
            .max()
            .unwrap_or(half)
            .max(windows.add_y)
            .max(2 * half + 1);
        let mw_ref = points.mw0().abs().max(4.0);
        let local_reach = (max_content + 2 * margin + 4) as f32;
        let reach = match params.mode {
            TrackMode::Robust => local_reach + 0.9 * mw_ref,
            _ => local_reach + 2.0 * margin as f32,
        };
        let mut prev_pyr = Pyramid::default();
        let full = Rect { x0: 0, y0: 0, x1: w, y1: h };
        let hr = downsample(&reference, full, &mut prev_pyr.half);
        downsample(&prev_pyr.half.clone(), hr, &mut prev_pyr.quarter);
        let ref_pyr = prev_pyr.clone();
        let mut robust_win = robust_windows(points, half, margin);
        let ck = knob("CORNER_K", 1.0);
        for p in [P::P8_4, P::P8_3] {
            let h2 = ((half as f32) * ck).round() as i32;
            robust_win[p.index()] = PointWindow::with_margin(Content::square(h2), knob("CORNER_M", margin as f32) as i32);
        }
        Ok(Tracker {
            params,
            width: w,
            height: h,
            prev: reference.clone(),
            cur: Plane::new(w, h),
            reference,
            prev_pts: *points,
            ref_pts: *points,
            sc: Scratch::default(),
            windows,
            fixed,
            detector,
            closed,
            reach,
            prev_pyr,
            cur_pyr: Pyramid::default(),
            integ_h: Integral::new(),
            integ_q: Integral::new(),
            mw_ref,
            ref_pyr,
            robust_win,
            head_abs: (0.0, 0.0),
            ref_radius: ((0.07 * mw_ref).round() as i32).max(2),
        })
    }

    pub fn params(&self) -> &TrackerParams {
        &self.params
    }

    /// Tracks the next frame.
    pub fn track(&mut self, frame: RgbaView) -> Result<TrackedFrame, CoreError> {
        if (frame.width, frame.height) != (self.width, self.height) {
            return Err(CoreError::FrameSizeChanged { expected: (self.width, self.height), actual: (frame.width, frame.height) });
        }
        let area = points_rect(&self.prev_pts, self.reach, self.width, self.height);
        fill_green(&frame, &mut self.cur, area);
        self.sc.integ.build(&self.cur, area);
        let prev_pts = self.prev_pts;
        let mut out = match self.params.mode {
            TrackMode::FixedWindow => self.track_fixed(),
            TrackMode::Thesis => self.track_thesis(&frame, false, &prev_pts.0),
            TrackMode::Robust => {
                let hr = downsample(&self.cur, area, &mut self.cur_pyr.half);
                let qr = downsample(&self.cur_pyr.half, hr, &mut self.cur_pyr.quarter);
                self.integ_h.build(&self.cur_pyr.half, hr);
                self.integ_q.build(&self.cur_pyr.quarter, qr);
                let preds = self.robust_predict();
                self.track_thesis(&frame, true, &preds)
            }
        };
        // Points that cannot be matched keep finite positions.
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
        Ok(out)
    }

    fn track_fixed(&mut self) -> TrackedFrame {
        let prev = self.prev_pts;
        let mut pts = prev;
        for p in ALL {
            let from = prev[p];
            if let Some(m) = match_point(&mut self.sc, &self.prev, &self.cur, from, self.fixed.content, from, self.fixed.offsets(), false) {
                pts[p] = m.pos;
            }
        }
        TrackedFrame {
            points: pts,
            state: self.detector.state(),
            changed: false,
            closed: [false; 3],
            mw0: 0.0,
            mh0: 0.0,
        }
    }

    /// Robust mode: predicted positions from the head's motion (a large
    /// region around the nose base and upper lip) and the jaw's (the chin
    /// region between the lower lip and the chin), both found coarse-to-fine.
    fn robust_predict(&mut self) -> [Pt; N_POINTS] {
        let m = self.prev_pts;
        let mw = self.mw_ref;
        let mut preds = m.0;
        // Head: from the nose tip down to just above the upper lip, cheek to
        // cheek, placed on the first frame's points moved by the head offset.
        let rp = self.ref_pts;
        let hx = (rp[P::P10_8].x + rp[P::P10_7].x) * 0.5;
        let half_w = ((rp[P::P10_7].x - rp[P::P10_8].x) * 0.5).abs().clamp(0.3 * mw, 1.2 * mw);
        let head_ref = Pt::new(hx, rp[P::P9_15].y);
        let (h0x, h0y) = self.head_abs;
        let head_from = Pt::new(head_ref.x + h0x, head_ref.y + h0y);
        let head_content = (half_w, half_w, 0.35 * mw, 0.12 * mw);
        let r = 0.35 * mw;
        let f2f = region_shift(
            &mut self.sc,
            &self.prev_pyr,
            &self.cur_pyr,
            &self.integ_q,
            &self.integ_h,
            head_from,
            head_content,
            (0.0, 0.0),
            (r, r, r, r),
        )
        .map(|(s, _)| s)
        .unwrap_or((0.0, 0.0));
        let mut abs = (h0x + f2f.0, h0y + f2f.1);
        if knob("HEAD_ABS", 1.0) == 1.0 {
            let ra = 0.08 * mw;
            if let Some((sa, g)) = region_shift(
                &mut self.sc,
                &self.ref_pyr,
                &self.cur_pyr,
                &self.integ_q,
                &self.integ_h,
                head_ref,
                head_content,
                abs,
                (ra, ra, ra, ra),
            ) {
                if g >= knob("HEAD_G", 0.7) {
                    abs = sa;
                }
            }
        }
        self.head_abs = abs;
        let head = (abs.0 - h0x, abs.1 - h0y);
        if knob("DBG", 0.0) == 1.0 {
            eprintln!("head {:.1} {:.1}", head.0, head.1);
        }
        // Jaw: the lower lip and the skin below it.
        let lip = m[P::P8_2];
        let inner = m[P::P2_3];
        let jaw_mode = knob("JAW", 1.0);
        let (jaw_from, jaw_content) = if jaw_mode == 1.0 {
            let top = inner.y.min(lip.y - 0.05 * mw);
            let bottom = lip.y + knob("JAW_BELOW", 0.3) * mw;
            let cy = (top + bottom) * 0.5;
            let hh = (bottom - top) * 0.5;
            (Pt::new(lip.x, cy), (knob("JAW_W", 0.35) * mw, knob("JAW_W", 0.35) * mw, hh, hh))
        } else {
            let chin = m[P::P2_1];
            let jh = ((chin.y - lip.y) * 0.5).abs().max(0.1 * mw);
            (Pt::new(lip.x, (lip.y + chin.y) * 0.5), (0.4 * mw, 0.4 * mw, jh + 0.08 * mw, jh + 0.1 * mw))
        };
        let jaw = region_shift(
            &mut self.sc,
            &self.prev_pyr,
            &self.cur_pyr,
            &self.integ_q,
            &self.integ_h,
            jaw_from,
            jaw_content,
            head,
            (0.1 * mw, 0.1 * mw, 0.45 * mw, 0.5 * mw),
        )
        .map(|(s, _)| s)
        .unwrap_or(head);
        let chin_k = knob("CHIN_K", 0.6);
        for p in ALL {
            let s = if p == P::P2_1 {
                (head.0 + chin_k * (jaw.0 - head.0), head.1 + chin_k * (jaw.1 - head.1))
            } else if JAW.contains(&p) {
                jaw
            } else {
                head
            };
            preds[p.index()] = Pt::new(m[p].x + s.0, m[p].y + s.1);
        }
        preds
    }

    /// Robust mode: keeps every point within a plausible box around its
    /// first-frame position moved with the head.
    fn clamp_to_head(&self, pts: &mut MouthPoints) {
        let (hx, hy) = self.head_abs;
        let mw = self.mw_ref;
        let only = knob("HEAD_ONLY", 0.0) == 1.0;
        let k = knob("CLAMP", 1.0);
        for p in ALL {
            let a = Pt::new(self.ref_pts[p].x + hx, self.ref_pts[p].y + hy);
            let (lx, up, down) = limits(p);
            let q = &mut pts[p];
            if only && !JAW.contains(&p) {
                *q = a;
                continue;
            }
            if k > 0.0 {
                q.x = q.x.clamp(a.x - k * lx * mw, a.x + k * lx * mw);
                q.y = q.y.clamp(a.y - k * up * mw, a.y + k * down * mw);
            }
        }
    }

    /// Matches point `p` of the previous frame around `pred`; in Robust mode
    /// also the first frame's template around that result, keeping it when
    /// it matches at least about as well (drift control).
    fn match_one(&mut self, p: P, w: PointWindow, pred: Pt, robust: bool) -> Option<Pt> {
        let from = self.prev_pts[p];
        if !robust {
            return match_point(&mut self.sc, &self.prev, &self.cur, from, w.content, pred, w.offsets(), false).map(|m| m.pos);
        }
        if knob("COARSE", 0.0) == 0.0 {
            // A window mostly outside the frame cannot follow its point out
            // of it: keep the prediction.
            let c = w.content;
            let (fx, fy) = (from.x, from.y);
            let inside_w = ((fx + c.s_end as f32).min(self.width as f32 - 1.0) - (fx - c.s_start as f32).max(0.0)).max(0.0);
            let inside_h = ((fy + c.t_end as f32).min(self.height as f32 - 1.0) - (fy - c.t_start as f32).max(0.0)).max(0.0);
            let frac = inside_w * inside_h / ((c.width() - 1).max(1) * (c.height() - 1).max(1)) as f32;
            if frac < knob("BORDER_FRAC", 0.7) {
                return Some(pred);
            }
            let m = match_point(&mut self.sc, &self.prev, &self.cur, from, w.content, pred, w.offsets(), true)?;
            let r = self.ref_radius;
            let (ml, mr, _, _) = w.margins();
            let near = if ml == 0 && mr == 0 { Offsets { dx_min: 0, dx_max: 0, dy_min: -r, dy_max: r } } else { Offsets::square(r) };
            if knob("REF", 1.0) == 0.0 {
                return Some(m.pos);
            }
            let rf = self.ref_pts[p];
            return match match_point(&mut self.sc, &self.reference, &self.cur, rf, w.content, m.pos, near, true) {
                Some(mr) if mr.gamma >= knob("REF_MIN", REF_MIN_GAMMA) && mr.gamma + knob("REF_SLACK", REF_SLACK) >= m.gamma => Some(mr.pos),
                _ => Some(m.pos),
            };
        }
        // Coarse: half resolution over a wider range, then ±2 px at full resolution.
        let (ml, mr, _, _) = w.margins();
        let vertical_only = ml == 0 && mr == 0;
        let mw = self.mw_ref;
        let (rx, ry) = if JAW.contains(&p) { (COARSE_X * mw, COARSE_JAW_Y * mw) } else { (COARSE_X * mw, COARSE_Y * mw) };
        let hx = if vertical_only { 0 } else { ((rx / 2.0).round() as i32).max(1) };
        let hy = ((ry / 2.0).round() as i32).max(1);
        let c = w.content;
        let half = |v: i32| ((v as f32 / 2.0).round() as i32).max(if v > 0 { 1 } else { 0 });
        let ch = Content { s_start: half(c.s_start), s_end: half(c.s_end), t_start: half(c.t_start), t_end: half(c.t_end) };
        let fh = Pt::new(from.x / 2.0, from.y / 2.0);
        let ph = Pt::new(pred.x / 2.0, pred.y / 2.0);
        let coarse = match_point_with(
            &mut self.sc,
            &self.integ_h,
            &self.prev_pyr.half,
            &self.cur_pyr.half,
            fh,
            ch,
            ph,
            Offsets { dx_min: -hx, dx_max: hx, dy_min: -hy, dy_max: hy },
            true,
        )
        .map(|m| Pt::new(from.x + 2.0 * (m.pos.x - fh.x), from.y + 2.0 * (m.pos.y - fh.y)))
        .unwrap_or(pred);
        let coarse = if vertical_only { Pt::new(pred.x, coarse.y) } else { coarse };
        let fine = if vertical_only { Offsets { dx_min: 0, dx_max: 0, dy_min: -2, dy_max: 2 } } else { Offsets::square(2) };
        let m = match_point(&mut self.sc, &self.prev, &self.cur, from, w.content, coarse, fine, true)?;
        let r = self.ref_radius;
        let near = if vertical_only { Offsets { dx_min: 0, dx_max: 0, dy_min: -r, dy_max: r } } else { Offsets::square(r) };
        let rf = self.ref_pts[p];
        match match_point(&mut self.sc, &self.reference, &self.cur, rf, w.content, m.pos, near, true) {
            Some(mr) if mr.gamma >= REF_MIN_GAMMA && mr.gamma + REF_SLACK >= m.gamma => Some(mr.pos),
            _ => Some(m.pos),
        }
    }

    /// Chapter 3 from predicted positions `pred` (the previous points for the
    /// thesis), with sub-pixel peaks when `robust`.
    fn track_thesis(&mut self, frame: &RgbaView, robust: bool, pred: &[Pt; N_POINTS]) -> TrackedFrame {
        let prev = self.prev_pts;
        let mut pts = prev;
        // Step 1.1: the control points.
        let rw = knob("RWIN", 1.0) == 1.0;
        let win = |t: &Self, p: P| if robust && rw { t.robust_win[p.index()] } else { t.windows.get(p) };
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
        // The other points; balanced ones search vertically at the §3.3.4 x.
        for p in OTHERS {
            let w = win(self, p);
            let column = if robust && knob("BAL", 1.0) == 0.0 { None } else { balanced_x(&pts, p) };
            let pp = pred[p.index()];
            let (w, pred) = match column {
                Some(x) if x.is_finite() => (w.balanced(), Pt::new(x, pp.y)),
                _ => (w, pp),
            };
            if let Some(q) = self.match_one(p, w, pred, robust) {
                pts[p] = q;
                if let Some(x) = column.filter(|x| x.is_finite()) {
                    pts[p].x = x;
                }
            }
        }
        if robust {
            self.clamp_to_head(&mut pts);
            if knob("PLAUS", 1.0) == 1.0 {
                plausible_corners(&mut pts);
            }
        }
        // 8.2 was matched freely for MH0; §3.3.4 puts it at 8.1.x.
        if let Some(x) = balanced_x(&pts, P::P8_2).filter(|x| x.is_finite() && (!robust || knob("BAL", 1.0) == 1.0)) {
            pts[P::P8_2].x = x;
        }
        // Alg. 3.2–3.4, on pairs that moved in this frame (a frame identical
        // to the previous one changes nothing).
        let moved = |a: P, b: P, pts: &MouthPoints| pts[a].dist(prev[a]) > 1e-3 || pts[b].dist(prev[b]) > 1e-3;
        let any_moved = moved(P::P2_7, P::P2_9, &pts) || moved(P::P2_6, P::P2_8, &pts) || moved(P::P2_2, P::P2_3, &pts);
        let closed = if any_moved && (!robust || knob("CLOSED", 1.0) == 1.0) { self.closed.run(frame, &mut pts) } else { crate::closed_mouth::detect(&pts, self.closed.max_h) };
        TrackedFrame { points: pts, state: upd.state, changed: upd.changed, closed, mw0: 0.0, mh0: 0.0 }
    }
}

/// Number of points (re-exported for tests).
pub const POINTS: usize = N_POINTS;
