//! Stabilized mode ([`super::TrackMode::Stabilized`]): Robust tracking on
//! frames resampled into the first frame's head coordinates
//! ([`crate::head_motion`]).

use super::{TrackMode, TrackedFrame, Tracker, TrackerParams};
use crate::edges::Rect;
use crate::error::CoreError;
use crate::frame::RgbaView;
use crate::head_motion::{warp_rgba_into, HeadMotion, Similarity};
use crate::points::MouthPoints;

/// Stabilized mode: the head estimator, the inner Robust tracker that sees
/// the frames resampled into the first frame's head coordinates, and the
/// resampled frame. The resampled frame is a canvas with a margin of `pad`
/// pixels around the first frame's area: when the head moves up or away, the
/// mouth in first-frame coordinates can reach beyond the frame's border
/// while it is still inside the frame.
#[derive(Clone, Debug)]
pub(super) struct Stabilizer {
    pub(super) head: HeadMotion,
    pub(super) inner: Tracker,
    pub(super) buf: Vec<u8>,
    pub(super) pad: f32,
    pub(super) canvas_w: usize,
    pub(super) canvas_h: usize,
}

impl Stabilizer {
    pub(super) fn new(first: RgbaView, points: &MouthPoints, params: TrackerParams) -> Result<Stabilizer, CoreError> {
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

    pub(super) fn track(&mut self, frame: RgbaView) -> Result<TrackedFrame, CoreError> {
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
    /// The canvas's pixels, `width * height * 4` bytes.
    pub rgba: &'a [u8],
    /// Width of the canvas in pixels.
    pub width: usize,
    /// Height of the canvas in pixels.
    pub height: usize,
    /// The margin in pixels on every side.
    pub pad: f32,
}
