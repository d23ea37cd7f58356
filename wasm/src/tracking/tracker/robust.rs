//! The Robust mode's departures from chapter 3 (see [`super::TrackMode::Robust`],
//! numbered as there): the head's and the jaw's motion predict where the
//! points are searched (1–2), the first frame's templates control drift (5),
//! and the plausibility and lip-thickness rules (6, 9) bound the result.
//! Lengths are in units of the first frame's MW0.

use super::matching::{match_point, region_shift, Region};
use super::Tracker;
use crate::ncc::{Content, Offsets};
use crate::points::{MouthPoints, Pt, ALL, N_POINTS, P};
use crate::windows::PointWindow;

/// Head search range, frame to frame.
pub(super) const HEAD_RANGE: f32 = 0.35;
/// Head search range against the first frame, around the frame-to-frame estimate.
pub(super) const HEAD_ABS_RANGE: f32 = 0.08;
/// γ (half resolution) needed to accept the first-frame head match.
pub(super) const HEAD_ABS_GAMMA: f32 = 0.7;
/// Jaw region: half width and depth below 8.2.
pub(super) const JAW_HALF_WIDTH: f32 = 0.35;
pub(super) const JAW_BELOW: f32 = 0.3;
/// Jaw search relative to the head: horizontal, up, down.
pub(super) const JAW_RANGE: (f32, f32, f32) = (0.1, 0.45, 0.5);
/// Share of the jaw's motion the chin 2.1 is predicted to follow.
pub(super) const CHIN_SHARE: f32 = 0.6;
/// First-frame templates: search radius, minimum γ, allowed γ deficit.
pub(super) const REF_RADIUS: f32 = 0.07;
pub(super) const REF_MIN_GAMMA: f32 = 0.8;
pub(super) const REF_SLACK: f32 = 0.05;
/// Below this share of its window inside the frame, a point keeps its prediction.
pub(super) const MIN_INSIDE: f32 = 0.7;
/// Corners at least this far below the upper lip's peaks …
pub(super) const CORNER_BELOW_PEAK: f32 = 0.1;
/// … at least this far above the lower lip's 8.8/8.7 …
pub(super) const CORNER_ABOVE_LOWER: f32 = 0.04;
/// … and their height difference within this of the peaks' tilt.
pub(super) const CORNER_ROLL_TOL: f32 = 0.08;
/// The lower lip's thickness at the mid-line stays within this share of
/// the first frame's (either way).
pub(super) const LOWER_LIP_TOL: f32 = 0.3;
/// Likewise for the upper lip (2.2.y − 8.1.y).
pub(super) const UPPER_LIP_TOL: f32 = 0.3;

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

/// Robust mode: corners between the upper lip's peaks and the lower lip,
/// their height difference following the peaks' tilt (see [`super::TrackMode::Robust`] 6).
pub(super) fn plausible_corners(m: &mut MouthPoints) {
    let mw = m.mw0().abs().max(4.0);
    for (c, peak, lower) in [(P::P8_4, P::P8_9, P::P8_8), (P::P8_3, P::P8_10, P::P8_7)] {
        let top = m[peak].y + CORNER_BELOW_PEAK * mw;
        let bottom = (m[lower].y - CORNER_ABOVE_LOWER * mw).max(top);
        m[c].y = m[c].y.clamp(top, bottom);
    }
    let (a, b) = (m[P::P8_9], m[P::P8_10]);
    if (b.x - a.x).abs() > 1.0 {
        let expected = (b.y - a.y) / (b.x - a.x) * (m[P::P8_3].x - m[P::P8_4].x);
        let excess = (m[P::P8_3].y - m[P::P8_4].y) - expected;
        let tol = CORNER_ROLL_TOL * mw;
        if excess.abs() > tol {
            let fix = 0.5 * (excess.abs() - tol) * excess.signum();
            m[P::P8_3].y -= fix;
            m[P::P8_4].y += fix;
        }
    }
}

/// Robust mode 9: the inner lower lip 2.3 at about the first frame's lip
/// thickness `lower0` above 8.2 (within [`LOWER_LIP_TOL`]), and
/// between 2.2 and 8.2. The lower lip's outer contour (lip against skin) is
/// a steadier match than its inner one, where the cavity and the teeth
/// appear and vanish (§3.1.2).
pub(super) fn consistent_lower_lip(m: &mut MouthPoints, lower0: f32) {
    if !(lower0.is_finite() && lower0 > 0.0) {
        return;
    }
    let lip = m[P::P8_2].y;
    let tol = LOWER_LIP_TOL;
    let (thick, thin) = (lip - lower0 * (1.0 + tol), lip - lower0 * (1.0 - tol));
    let y = m[P::P2_3].y.clamp(thick, thin);
    let y = y.max(m[P::P2_2].y).min(lip);
    if y.is_finite() {
        m[P::P2_3].y = y;
    }
}

/// Robust mode 9: the inner upper lip 2.2 at about the first frame's upper
/// lip thickness `upper0` below 8.1 (within [`UPPER_LIP_TOL`]).
pub(super) fn consistent_upper_lip(m: &mut MouthPoints, upper0: f32) {
    if !(upper0.is_finite() && upper0 > 0.0) {
        return;
    }
    let (top, tol) = (m[P::P8_1].y, UPPER_LIP_TOL);
    let y = m[P::P2_2].y.clamp(top + upper0 * (1.0 - tol), top + upper0 * (1.0 + tol));
    if y.is_finite() {
        m[P::P2_2].y = y;
    }
}

impl Tracker {
    /// Robust mode, steps 1–2: predicted positions from the head's and the
    /// jaw's motion.
    pub(super) fn predict(&mut self) -> [Pt; N_POINTS] {
        let m = self.prev_pts;
        let rp = self.ref_pts;
        let mw = self.mw_ref;
        // Head: nose base to upper lip, cheek to cheek, placed on the first
        // frame's points moved by the head's displacement so far.
        let half_w = ((rp[P::P10_7].x - rp[P::P10_8].x) * 0.5).abs().clamp(0.3 * mw, 1.2 * mw);
        let head_ref = Pt::new((rp[P::P10_8].x + rp[P::P10_7].x) * 0.5, rp[P::P9_15].y);
        let (h0x, h0y) = self.head_abs;
        let head_reg = |at: Pt| Region { at, left: half_w, right: half_w, up: 0.35 * mw, down: 0.12 * mw };
        let r = HEAD_RANGE * mw;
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
        let ra = HEAD_ABS_RANGE * mw;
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
            if g >= HEAD_ABS_GAMMA {
                abs = sa;
            }
        }
        self.head_abs = abs;
        let head = (abs.0 - h0x, abs.1 - h0y);
        // Jaw: the lower lip and the skin below it, relative to the head.
        let (lip, inner) = (m[P::P8_2], m[P::P2_3]);
        let top = inner.y.min(lip.y - 0.05 * mw);
        let bottom = lip.y + JAW_BELOW * mw;
        let hh = (bottom - top) * 0.5;
        let jw = JAW_HALF_WIDTH * mw;
        let jaw_reg = Region { at: Pt::new(lip.x, (top + bottom) * 0.5), left: jw, right: jw, up: hh, down: hh };
        let (jx, ju, jd) = JAW_RANGE;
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
                CHIN_SHARE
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
    /// frame-border rule (see [`super::TrackMode::Robust`] 4, 5, 7).
    pub(super) fn match_one(&mut self, p: P, w: PointWindow, pred: Pt, robust: bool) -> Option<Pt> {
        let from = self.prev_pts[p];
        let opts = self.params.robust;
        if robust && opts.border && self.inside(from, w.content) < MIN_INSIDE {
            return Some(pred);
        }
        let sub = robust && opts.subpixel;
        let m = match_point(&mut self.sc, &self.integ, &self.prev, &self.cur, from, w.content, pred, w.offsets(), sub)?;
        if m.gamma.is_finite() {
            self.gamma.0 += m.gamma;
            self.gamma.1 += 1;
        }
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
            Some(mr) if mr.gamma >= REF_MIN_GAMMA && mr.gamma + REF_SLACK >= m.gamma => Some(mr.pos),
            _ => Some(m.pos),
        }
    }

    /// Robust mode, step 6: each point within its box around the first-frame
    /// position moved with the head.
    pub(super) fn clamp_to_head(&self, pts: &mut MouthPoints) {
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
}
