//! A turning, bobbing head for the synthetic face: the expressive clip the
//! thesis's tracker was not made for (it assumes a head facing the camera
//! that does not move quickly, §1.3.2 (2)–(3)), with exact truth.
//!
//! A head turn (yaw θ) about the face's vertical axis is drawn as the
//! horizontal foreshortening x' = axis + cos θ · (x − axis) plus a lateral
//! shift (the face swings on the neck), a nod as a vertical shift. Texture
//! and points go through the same map, so the points stay exact. (A real
//! turn also makes the near side larger; the foreshortening is what a
//! frontal template tracker finds hard.)

use super::{MouthPose, ScheduleKind, SynthFace};
use crate::points::{MouthPoints, Pt};

/// The head's pose in one frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HeadTurn {
    /// Yaw in radians (0: facing the camera).
    pub yaw: f32,
    /// Shift after the foreshortening, in pixels (x right, y down).
    pub shift: (f32, f32),
}

impl HeadTurn {
    /// Where the turn takes picture point `p`, the face's axis being at x = `axis`.
    pub fn apply(&self, axis: f32, p: Pt) -> Pt {
        Pt::new(axis + self.yaw.cos() * (p.x - axis) + self.shift.0, p.y + self.shift.1)
    }
}

/// One frame of [`expressive`]: the mouth's pose and the head's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TurnFrame {
    /// The mouth (its `offset` is zero: the head moves by `head`).
    pub pose: MouthPose,
    /// The head.
    pub head: HeadTurn,
}

/// Largest yaw of [`expressive`], radians (20°).
pub const MAX_YAW: f32 = 20.0 * std::f32::consts::PI / 180.0;

/// An expressive clip of `n_frames` at `fps` for `face`: the mouth talks
/// (the `Talking` syllables, every fourth one a wide, narrow "oh" of
/// 0.55 MW0), the head turns ±20° (period 3 s) swinging sideways by 1.5 half
/// mouth widths · sin θ, and bobs by a quarter of the face's height within
/// each 2 s (a 2 s sine whose peak-to-peak is that quarter).
pub fn expressive(face: &SynthFace, n_frames: usize, fps: f32) -> Vec<TurnFrame> {
    let fps = if fps.is_finite() && fps > 0.0 { fps } else { 30.0 };
    let mw = face.mouth_width();
    let tau = std::f32::consts::TAU;
    let bob = 0.125 * face.face_height();
    face.schedule(ScheduleKind::Talking, n_frames)
        .into_iter()
        .enumerate()
        .map(|(i, mut pose)| {
            let t = i as f32 / fps;
            let syl = i / 10;
            if syl % 4 == 3 {
                let shape = (std::f32::consts::PI * (i % 10) as f32 / 10.0).sin();
                pose.open = 0.55 * mw * shape;
                pose.width_scale = 1.0 - 0.25 * shape;
            }
            pose.offset = (0.0, 0.0);
            let yaw = MAX_YAW * (tau * t / 3.0).sin();
            let head = HeadTurn { yaw, shift: (1.5 * face.s * yaw.sin(), bob * (tau * t / 2.0).sin()) };
            TurnFrame { pose, head }
        })
        .collect()
}

impl SynthFace {
    /// Height of the drawn face (forehead to chin at rest), in pixels.
    pub fn face_height(&self) -> f32 {
        // The face ellipse: 1.4 s above the mouth, chin 1.7 s below, and its top 1.3 radii up.
        2.3 * (self.chin_v() + 1.4 * self.s)
    }

    /// x of the face's vertical axis for a pose (the mouth's mid-line).
    pub fn axis(&self, pose: &MouthPose) -> f32 {
        self.cx + pose.offset.0
    }

    /// Draws `pose` as [`SynthFace::render`] does, then turns the head by
    /// `head` (see the module docs): out(x) = picture(turn⁻¹(x)), bilinear,
    /// clamped at the border. `scratch` holds the picture before the turn.
    /// Returns the exact points turned alike.
    pub fn render_turned(
        &self,
        pose: &MouthPose,
        head: &HeadTurn,
        scratch: &mut Vec<u8>,
        out: &mut [u8],
    ) -> MouthPoints {
        let (w, h) = (self.width, self.height);
        scratch.resize(w * h * 4, 0);
        let pts = self.render(pose, scratch);
        let axis = self.axis(pose);
        let c = head.yaw.cos().max(0.05);
        let sample = |x: f32, y: f32, ch: usize| -> f32 {
            let (x, y) = (x.clamp(0.0, (w - 1) as f32), y.clamp(0.0, (h - 1) as f32));
            let (x0, y0) = (x as usize, y as usize);
            let (x1, y1) = ((x0 + 1).min(w - 1), (y0 + 1).min(h - 1));
            let (ax, ay) = (x - x0 as f32, y - y0 as f32);
            let v = |xx: usize, yy: usize| scratch[(yy * w + xx) * 4 + ch] as f32;
            let top = v(x0, y0) + (v(x1, y0) - v(x0, y0)) * ax;
            let bot = v(x0, y1) + (v(x1, y1) - v(x0, y1)) * ax;
            top + (bot - top) * ay
        };
        for (y, row) in out.chunks_exact_mut(w * 4).take(h).enumerate() {
            let sy = y as f32 - head.shift.1;
            for (x, px) in row.chunks_exact_mut(4).enumerate() {
                let sx = axis + (x as f32 - head.shift.0 - axis) / c;
                for (ch, v) in px.iter_mut().enumerate().take(3) {
                    *v = (sample(sx, sy, ch) + 0.5) as u8;
                }
                px[3] = 255;
            }
        }
        let mut moved = pts;
        for p in moved.0.iter_mut() {
            *p = head.apply(axis, *p);
        }
        moved
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::P;

    #[test]
    fn the_turned_picture_moves_with_its_points() {
        let face = SynthFace::new(200, 200, 3);
        let pose = MouthPose { open: 10.0, ..MouthPose::default() };
        let (mut scratch, mut still, mut turned) = (Vec::new(), vec![0u8; 200 * 200 * 4], vec![0u8; 200 * 200 * 4]);
        let p0 = face.render(&pose, &mut still);
        let head = HeadTurn { yaw: MAX_YAW, shift: (6.0, -9.0) };
        let p1 = face.render_turned(&pose, &head, &mut scratch, &mut turned);
        let c = MAX_YAW.cos();
        assert!((p1.mw0() - c * p0.mw0()).abs() < 1e-3);
        assert!((p1[P::P8_2].y - p0[P::P8_2].y + 9.0).abs() < 1e-4);
        // The inner mouth's dark pixel is where the turned points say.
        let g = |img: &[u8], p: Pt| img[((p.y.round() as usize) * 200 + p.x.round() as usize) * 4 + 1];
        let mid = |m: &MouthPoints| Pt::new(m[P::P2_2].x, 0.5 * (m[P::P2_2].y + m[P::P2_3].y));
        assert!((g(&turned, mid(&p1)) as i32 - g(&still, mid(&p0)) as i32).abs() < 12);
        // No turn: the plain picture.
        face.render_turned(&pose, &HeadTurn::default(), &mut scratch, &mut turned);
        assert_eq!(turned, still);
    }

    #[test]
    fn the_expressive_clip_turns_and_bobs_as_documented() {
        let face = SynthFace::new(400, 400, 5);
        let clip = expressive(&face, 150, 30.0);
        let yaw = clip.iter().map(|f| f.head.yaw.abs()).fold(0.0, f32::max);
        assert!((yaw - MAX_YAW).abs() < 0.01, "{yaw}");
        // A quarter of the face's height within 2 s (60 frames).
        let ys: Vec<f32> = clip[..60].iter().map(|f| f.head.shift.1).collect();
        let span = ys.iter().cloned().fold(f32::MIN, f32::max) - ys.iter().cloned().fold(f32::MAX, f32::min);
        assert!((span - 0.25 * face.face_height()).abs() < 0.02 * face.face_height(), "{span}");
        assert!(clip.iter().any(|f| f.pose.open > 0.5 * face.mouth_width()));
    }
}
