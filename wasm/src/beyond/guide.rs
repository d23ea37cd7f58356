//! Detector-guided tracking: a face detector's points, frame by frame, pull
//! the NCC tracker back onto the face.
//!
//! The thesis tracks frame to frame by NCC (ch. 3) and names automatic
//! detection of the feature points as future work (§6.2 (1)). Frame-to-frame
//! matching is precise from one frame to the next but drifts, and a
//! frame-to-frame method cannot notice. A landmark detector (MediaPipe Face
//! Mesh in the page) has no memory, so it does not drift, but it jitters and
//! may miss a face. This module fuses the two, per point, as a complementary
//! filter:
//!
//! `fused = tracked + gain · ((detected + offset) − tracked)`
//!
//! where `tracked` is the NCC result from the previous fused points (so the
//! fusion feeds back into the tracking) and `offset` is the difference
//! between the user's points and the detector's on the reference frame. The
//! offset keeps the user's placement: a point the user dragged 2 px below
//! the detector's lip line stays 2 px below it. The user's points are the
//! definition of the mouth model (§2.1); the detector only says how they move.
//!
//! The detector anchors the tracker. When the two disagree (mean distance
//! over the 26 points above `reject` × MW0), one of them is wrong:
//!
//! * a detection that is no plausible mouth
//!   ([`crate::confidence::shape_plausibility`] below [`MIN_SHAPE`]) is
//!   rejected;
//! * a detection that jumped by more than `reject` × MW0 from the last
//!   plausible detection of the last [`RECENT`] frames while the tracker did
//!   not follow is the detector's own outlier (one wild frame, another face
//!   for a frame): rejected, the NCC result stands. The next detection near
//!   it confirms it, and is taken as below;
//! * otherwise NCC has drifted (onto the cheek, the background): the
//!   detection plus the offset replaces the tracked points for that frame
//!   and the tracker restarts its search from them
//!   ([`GuideUse::Reacquired`]). A detection returning after a stretch
//!   without one is taken at once.
//!
//! A frame without a detection keeps the NCC result.
//!
//! Not in the thesis: the gain is our choice (see [`GuideParams::default`]).

use crate::confidence::shape_plausibility;
use crate::points::{MouthPoints, Pt, N_POINTS};

/// A detection less plausible than this ([`shape_plausibility`]) is rejected.
pub const MIN_SHAPE: f32 = 0.2;
/// A disagreeing detection is compared with the last plausible one of this
/// many frames to tell the detector's outliers from the tracker's drift.
pub const RECENT: u32 = 3;

/// How strongly the detector's points pull.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GuideParams {
    /// Share of the gap between the tracked and the detected point closed
    /// each frame, in [0, 1]: 0 is pure NCC tracking, 1 the detector alone.
    pub gain: f32,
    /// A detection whose mean distance from the tracked points exceeds this
    /// many MW0 (the reference frame's mouth width) is not fused: it
    /// re-acquires the track or is rejected (see the module docs).
    pub reject: f32,
}

impl Default for GuideParams {
    /// Gain 0.85 and rejection at 0.35 MW0, chosen on the fixture clips
    /// against their reference landmarks (`docs/decisions/004-guide-gain.md`).
    fn default() -> Self {
        GuideParams { gain: 0.85, reject: 0.35 }
    }
}

/// The fusion's state: the reference offset, once known.
#[derive(Clone, Debug)]
pub struct Guide {
    params: GuideParams,
    /// User's point − detector's point, per point; `None` until a frame with
    /// a detection has been seen.
    offset: Option<[Pt; N_POINTS]>,
    mw_ref: f32,
    /// The user's points on the reference frame.
    reference: MouthPoints,
    /// The last plausible detection (plus the offset) and how many frames ago.
    last: Option<([Pt; N_POINTS], u32)>,
}

/// What [`Guide::fuse`] made of a frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fusion {
    /// The frame's points.
    pub points: MouthPoints,
    /// What was done with the detection.
    pub used: GuideUse,
    /// Mean distance of the detection (plus the offset) from the tracked
    /// points, in reference MW0; 0 without a usable detection.
    pub gap: f32,
}

/// What [`Guide::fuse`] did with a frame's detection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GuideUse {
    /// No detection for this frame.
    Missing,
    /// The detection was no plausible mouth, or a one-frame jump of the
    /// detector far from the tracked points; the NCC result stands.
    Rejected,
    /// The points were pulled towards it.
    Used,
    /// The tracker had drifted: the detection (plus the offset) replaced the
    /// tracked points, and tracking restarts from it.
    Reacquired,
}

impl Guide {
    /// `reference`: the user's points on the reference frame; `detected`:
    /// the detector's points there, if it found the face. Parameters out of
    /// range are clamped (gain to [0, 1], rejection to ≥ 0.05 MW0); a
    /// non-finite one takes its default.
    pub fn new(params: GuideParams, reference: &MouthPoints, detected: Option<&MouthPoints>) -> Guide {
        let gain = if params.gain.is_finite() { params.gain.clamp(0.0, 1.0) } else { GuideParams::default().gain };
        let reject = if params.reject.is_finite() { params.reject.max(0.05) } else { GuideParams::default().reject };
        let offset = detected.filter(|d| usable(d)).map(|d| difference(reference, d));
        Guide {
            params: GuideParams { gain, reject },
            offset,
            mw_ref: reference.mw0().abs().max(4.0),
            reference: *reference,
            last: offset.map(|_| (reference.0, 0)),
        }
    }

    /// The parameters in use (clamped as [`Guide::new`] says).
    pub fn params(&self) -> GuideParams {
        self.params
    }

    /// The fused points for this frame from the NCC result `tracked` and the
    /// detector's `detected` (source pixels, same order as `tracked`).
    /// Without a reference detection the first usable one sets the offset
    /// (its frame keeps the tracked points).
    pub fn fuse(&mut self, tracked: &MouthPoints, detected: Option<&MouthPoints>) -> Fusion {
        let keep = |used| Fusion { points: *tracked, used, gap: 0.0 };
        if let Some((_, age)) = self.last.as_mut() {
            *age = age.saturating_add(1);
        }
        let Some(d) = detected.filter(|d| usable(d)) else {
            return keep(GuideUse::Missing);
        };
        let Some(offset) = self.offset else {
            self.offset = Some(difference(tracked, d));
            self.last = Some((tracked.0, 0));
            return keep(GuideUse::Used);
        };
        let mut target = MouthPoints([Pt::new(0.0, 0.0); N_POINTS]);
        for (t, (p, o)) in target.0.iter_mut().zip(d.0.iter().zip(offset.iter())) {
            *t = Pt::new(p.x + o.x, p.y + o.y);
        }
        let gap = self.mean_distance(&target.0, &tracked.0);
        if !(shape_plausibility(&target, &self.reference) >= MIN_SHAPE) {
            return Fusion { gap, ..keep(GuideUse::Rejected) };
        }
        let jumped = match self.last {
            Some((last, age)) if age <= RECENT => !(self.mean_distance(&target.0, &last) <= self.params.reject),
            _ => false,
        };
        self.last = Some((target.0, 0));
        if !(gap <= self.params.reject) {
            if jumped {
                return Fusion { gap, ..keep(GuideUse::Rejected) };
            }
            return Fusion { points: target, used: GuideUse::Reacquired, gap };
        }
        let g = self.params.gain;
        let mut out = *tracked;
        for (q, t) in out.0.iter_mut().zip(target.0.iter()) {
            if q.is_finite() {
                *q = Pt::new(q.x + g * (t.x - q.x), q.y + g * (t.y - q.y));
            } else {
                *q = *t;
            }
        }
        Fusion { points: out, used: GuideUse::Used, gap }
    }

    /// Mean distance of two point sets, in reference MW0 (NaN when not finite).
    fn mean_distance(&self, a: &[Pt; N_POINTS], b: &[Pt; N_POINTS]) -> f32 {
        let sum: f32 = a.iter().zip(b.iter()).map(|(p, q)| p.dist(*q)).sum();
        sum / N_POINTS as f32 / self.mw_ref
    }
}

/// `a − b`, point by point.
fn difference(a: &MouthPoints, b: &MouthPoints) -> [Pt; N_POINTS] {
    let mut o = [Pt::new(0.0, 0.0); N_POINTS];
    for (o, (p, q)) in o.iter_mut().zip(a.0.iter().zip(b.0.iter())) {
        *o = Pt::new(p.x - q.x, p.y - q.y);
    }
    o
}

/// A detection with 26 finite points.
fn usable(d: &MouthPoints) -> bool {
    d.0.iter().all(|p| p.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::TEMPLATE;

    fn pts(dx: f32, dy: f32) -> MouthPoints {
        let mut m = MouthPoints([Pt::new(0.0, 0.0); N_POINTS]);
        for (p, &(x, y)) in m.0.iter_mut().zip(TEMPLATE.iter()) {
            *p = Pt::new(x * 50.0 + 200.0 + dx, y * 50.0 + 200.0 + dy);
        }
        m
    }

    #[test]
    fn gain_closes_that_share_of_the_gap() {
        let reference = pts(0.0, 0.0);
        // The detector sees the reference 1 px to the right of the user's points.
        let mut g = Guide::new(GuideParams { gain: 0.5, reject: 1.0 }, &reference, Some(&pts(1.0, 0.0)));
        // Tracked 4 px low; detector says the mouth moved 2 px right.
        let f = g.fuse(&pts(0.0, 4.0), Some(&pts(3.0, 0.0)));
        assert_eq!(f.used, GuideUse::Used);
        // Mean distance from (2, 0) to (0, 4) over MW0 (100 px).
        assert!((f.gap - 20f32.sqrt() / 100.0).abs() < 1e-5, "{}", f.gap);
        for (q, r) in f.points.0.iter().zip(reference.0.iter()) {
            assert!((q.x - (r.x + 1.0)).abs() < 1e-4, "x {} vs {}", q.x, r.x + 1.0);
            assert!((q.y - (r.y + 2.0)).abs() < 1e-4);
        }
    }

    #[test]
    fn missing_broken_or_jumping_detections_leave_the_tracked_points() {
        let reference = pts(0.0, 0.0);
        let mut g = Guide::new(GuideParams::default(), &reference, Some(&reference));
        let tracked = pts(1.0, 1.0);
        let f = g.fuse(&tracked, None);
        assert_eq!((f.points, f.used), (tracked, GuideUse::Missing));
        // MW0 is 100 px here: 60 px away, a frame after a detection near the
        // tracked points, is the detector's jump (another face, an outlier).
        let f = g.fuse(&tracked, Some(&pts(60.0, 0.0)));
        assert_eq!((f.points, f.used), (tracked, GuideUse::Rejected));
        let mut broken = pts(0.0, 0.0);
        broken.0[3] = Pt::new(f32::NAN, 0.0);
        assert_eq!(g.fuse(&tracked, Some(&broken)).used, GuideUse::Missing);
        // Upside down: no mouth, rejected even near the tracked points.
        let mut flipped = reference;
        for p in flipped.0.iter_mut() {
            p.y = 400.0 - p.y;
        }
        assert_eq!(g.fuse(&reference, Some(&flipped)).used, GuideUse::Rejected);
    }

    #[test]
    fn a_confirmed_or_returning_detection_reacquires_a_drifted_track() {
        let reference = pts(0.0, 0.0);
        let mut g = Guide::new(GuideParams::default(), &reference, Some(&reference));
        let drifted = pts(0.0, 60.0);
        // The first far detection after a near one is a jump: rejected; the
        // next one near it confirms it: the track is re-acquired there.
        assert_eq!(g.fuse(&pts(1.0, 0.0), Some(&pts(0.0, 0.0))).used, GuideUse::Used);
        assert_eq!(g.fuse(&drifted, Some(&pts(50.0, 0.0))).used, GuideUse::Rejected);
        let f = g.fuse(&drifted, Some(&pts(51.0, 0.0)));
        assert_eq!((f.points, f.used), (pts(51.0, 0.0), GuideUse::Reacquired));
        assert!((f.gap - (51f32 * 51.0 + 3600.0).sqrt() / 100.0).abs() < 1e-4);
        // After RECENT frames without a detection, a far one is taken at once.
        for _ in 0..RECENT {
            g.fuse(&drifted, None);
        }
        let f = g.fuse(&drifted, Some(&pts(-40.0, 0.0)));
        assert_eq!((f.points, f.used), (pts(-40.0, 0.0), GuideUse::Reacquired));
    }

    #[test]
    fn without_a_reference_detection_the_first_one_sets_the_offset() {
        let reference = pts(0.0, 0.0);
        let mut g = Guide::new(GuideParams { gain: 1.0, reject: 1.0 }, &reference, None);
        let f = g.fuse(&pts(2.0, 0.0), Some(&pts(5.0, 0.0)));
        assert_eq!((f.points, f.used), (pts(2.0, 0.0), GuideUse::Used));
        // Gain 1: the detection plus the offset (−3 px) from then on.
        let f = g.fuse(&pts(9.0, 0.0), Some(&pts(6.0, 1.0)));
        assert!(f.points.0.iter().zip(pts(3.0, 1.0).0.iter()).all(|(a, b)| a.dist(*b) < 1e-4));
    }

    #[test]
    fn out_of_range_parameters_are_clamped() {
        let r = pts(0.0, 0.0);
        let g = Guide::new(GuideParams { gain: 7.0, reject: f32::NAN }, &r, None);
        assert_eq!(g.params(), GuideParams { gain: 1.0, reject: GuideParams::default().reject });
        // NaN is how the page asks for the default gain.
        let g = Guide::new(GuideParams { gain: f32::NAN, reject: 0.01 }, &r, None);
        assert_eq!(g.params(), GuideParams { gain: GuideParams::default().gain, reject: 0.05 });
    }
}
