//! The per-frame order of chapter 3 (Fig. 3.3, Alg. 3.1): the control
//! points first, the mouth state and the windows edited for it, the other
//! points (the balanced ones at the x of §3.3.4), then the closed-mouth
//! detection and correction (Alg. 3.2–3.4); and the fixed-window baseline.

use super::matching::match_point;
use super::robust::{consistent_lower_lip, consistent_upper_lip, plausible_corners};
use super::{TrackedFrame, Tracker};
use crate::frame::RgbaView;
use crate::points::{Pt, ALL, N_POINTS, P};
use crate::windows::balanced_x;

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

impl Tracker {
    /// The baseline: every point frame to frame in its fixed window.
    pub(super) fn track_fixed(&mut self) -> TrackedFrame {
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
                if m.gamma.is_finite() {
                    self.gamma.0 += m.gamma;
                    self.gamma.1 += 1;
                }
            }
        }
        let upd = self.detector.update(pts.mw0(), pts.mh0());
        TrackedFrame::plain(pts, upd.state, upd.changed, [false; 3])
    }

    /// Chapter 3 from predicted positions `pred` (the previous points in
    /// Thesis mode); `robust` switches on the Robust mode's departures.
    pub(super) fn track_chapter3(&mut self, frame: &RgbaView, robust: bool, pred: &[Pt; N_POINTS]) -> TrackedFrame {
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
