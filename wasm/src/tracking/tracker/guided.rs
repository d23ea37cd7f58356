//! Detector-guided tracking on top of [`Tracker::track`] (thesis §6.2 (1):
//! automatic detection of the feature points): a face detector's points pull
//! the tracked ones ([`crate::guide`]) or, when NCC has drifted, replace them
//! and restart the search from them; its rigid landmarks give the head's
//! motion ([`crate::landmark_head`]). Each frame gets its confidence
//! ([`crate::confidence`]).

use super::{TrackedFrame, Tracker};
use crate::confidence::{confidence, shape_plausibility, Evidence};
use crate::error::CoreError;
use crate::frame::RgbaView;
use crate::guide::{Guide, GuideParams, GuideUse};
use crate::landmark_head::LandmarkHead;
use crate::points::{MouthPoints, Pt, P};

impl Tracker {
    /// Switches on detector-guided tracking ([`crate::guide`]): from now on
    /// [`Tracker::track_guided`] pulls the points towards a face detector's.
    /// `detected` is the detector's result on the first frame (the frame the
    /// tracker started from), `None` when it found no face there. Not in
    /// Stabilized mode, whose points live in the head's coordinates.
    ///
    /// # Errors
    /// [`CoreError::Parameter`] in Stabilized mode.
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
    /// What the default gain brings on the fixture clips:
    /// `docs/decisions/004-guide-gain.md`.
    ///
    /// # Errors
    /// As [`Tracker::track`].
    pub fn track_guided(&mut self, frame: RgbaView, detected: Option<&MouthPoints>) -> Result<TrackedFrame, CoreError> {
        self.track_guided_head(frame, detected, None)
    }

    /// Head-motion compensation for guided tracking (thesis §1.3.2 assumes a
    /// still head): from now on [`Tracker::track_guided_head`]
    /// gives each frame the head's similarity from the detector's rigid
    /// landmarks ([`crate::landmark_head`]), `reference` being them on the
    /// first frame. Returns false (and compensates nothing) when those are
    /// unusable, e.g. the detector found no face there. Not in Stabilized
    /// mode, which has its own head estimate.
    ///
    /// # Errors
    /// [`CoreError::Parameter`] in Stabilized mode.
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
    ///
    /// # Errors
    /// As [`Tracker::track`].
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
        let f = g.fuse(&out.points, detected);
        let reject = g.params().reject;
        out.guide = f.used;
        if matches!(f.used, GuideUse::Used | GuideUse::Reacquired) {
            out.points = f.points;
            out.shape_points = f.points;
            out.mw0 = f.points.mw0();
            out.mh0 = f.points.mh0();
            self.prev_pts = f.points;
        }
        if f.used == GuideUse::Reacquired {
            self.restart_head();
        }
        let shape = shape_plausibility(&out.points, &self.ref_pts);
        out.confidence = confidence(&Evidence { guide: Some(f.used), gamma: out.ncc, gap: f.gap, reject, shape });
        Ok(out)
    }

    /// After a re-acquisition: the head's displacement from the first frame
    /// (Robust mode 1, which also centres the plausibility boxes of 6) from
    /// the rigid points 9.15, 10.8 and 10.7 where they now are.
    fn restart_head(&mut self) {
        let rigid = [P::P9_15, P::P10_8, P::P10_7];
        let (mut dx, mut dy) = (0.0, 0.0);
        for p in rigid {
            dx += self.prev_pts[p].x - self.ref_pts[p].x;
            dy += self.prev_pts[p].y - self.ref_pts[p].y;
        }
        let n = rigid.len() as f32;
        if (dx / n).is_finite() && (dy / n).is_finite() {
            self.head_abs = (dx / n, dy / n);
        }
    }
}
