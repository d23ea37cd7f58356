//! Scaling of the mouth size by the real-face model (thesis §4.4.2, Alg. 4.2,
//! Eq. 4.18–4.21), and the frame of the virtual-mouth image (§4.4.1).
//!
//! ## What the thesis does
//! V is the photo warped to the frame's mouth shape, in frame coordinates
//! (§4.4.1). Alg. 4.2 then warps V back into the photo with the mouth box
//! (DEBA + EFCB of Eq. 4.16) moved by `Mx`, `My`: the upper lip up by `My/3`,
//! the lower lip and the chin down, the corners out by `Mx/2` each.
//!
//! ## What we do, and why
//! * **V in photo coordinates, relative to the first frame.** We build V's
//!   mouth as the photo's points moved as the frame's points moved since the
//!   first frame, less the head's translation ([`head_shift`]), in the
//!   photo's pixels: `Ṽᵢ = Pᵢ + S·(Fᵢ − F0ᵢ − t)` with
//!   `S = MW0_photo / MW0_first` ([`relative_points`]). At the first frame
//!   V is then the photo itself, so a video that does not move leaves the
//!   photo untouched; the thesis's V (the frame's absolute shape) would
//!   impose the video person's lip shape on the photo even at rest. V keeps
//!   the photo's outline (the compositor builds its 27 quads with
//!   `quads::mouth_quads_in_outline`), and the scaling division of V is the
//!   photo's around V's mouth box, so the composed map is the identity all
//!   along the pasted region's edge.
//! * **Eq. 4.18** is kept: `Rx = (MW0_v − dMW0)/dMW0`, `Ry = (MH0_v − dMH0)/dMH0`.
//! * **Eq. 4.20/4.21 are garbled in the text.** We take `Mx = Rx·MW0` (the
//!   photo's width changes by the video's ratio; each corner moves `Mx/2`,
//!   as steps 1.4.3–1.4.4 say, so the printed `/2` of Eq. 4.20 would halve
//!   the widening) and `My = (MH0_v − dMH0)·MW0/dMW0` (the video's change of
//!   mouth height, measured in mouth widths, in the photo's size: the
//!   printed form `(Ry+1)·MW0·MH0_v/MW0_v − MH0` is not 0 at the first frame
//!   unless both mouths have the same aspect ratio). Both are 0 at the first frame.
//! * **Step 1.4.2** says the lower lip and chin move by `My/3` like the upper
//!   lip, which loses a third of `My`; we move them by `2·My/3`, so that the
//!   mouth height changes by `My` and the upper lip takes a third of it, as
//!   the paragraph before Eq. 4.17 says. D and F move out with A and C, so
//!   the mouth corners move by the full `Mx/2`.
//! * `Mx` and `My` are clamped so the moved box stays inside the division
//!   (a crossed or absurd frame cannot fold the quads); when the upper lip
//!   has no room to rise by `My/3` (the nose base is close), the lower lip
//!   takes the rest, so the opening is kept.

use crate::points::{MouthPoints, Pt, P};
use crate::quads::{well_formed, ScalingPoints};

/// Alg. 4.2 step 1.6: the reduced division is used when `MW0_v < 0.85·dMW0`.
pub const REDUCE_BELOW: f32 = 0.85;

/// Largest displacement of a point of Ṽ from the photo's, in photo mouth widths.
pub const MAX_SHIFT_MW0: f32 = 1.5;

/// The scaling of one frame (Eq. 4.18–4.21), in photo pixels.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MouthScale {
    /// Rx of Eq. 4.18: the relative change of the video's mouth width.
    pub rx: f32,
    /// Ry of Eq. 4.18: the relative change of the video's mouth height.
    pub ry: f32,
    /// Total change of the mouth width; each corner moves `mx/2`.
    pub mx: f32,
    /// Total change of the mouth height; the upper lip moves up `my/3`, the lower lip and chin down `2·my/3`.
    pub my: f32,
    /// `MW0_v < reduce_below · dMW0`: use the reduced division (Eq. 4.17).
    pub reduced: bool,
}

impl MouthScale {
    /// No change: the photo's own mouth.
    pub const IDENTITY: MouthScale = MouthScale { rx: 0.0, ry: 0.0, mx: 0.0, my: 0.0, reduced: false };
}

/// Eq. 4.18–4.21 (see the module doc for our reading of 4.20/4.21).
/// `photo` is the input image's points, `first` the video's first frame, `frame` the current one.
pub fn mouth_scale(photo: &MouthPoints, first: &MouthPoints, frame: &MouthPoints, reduce_below: f32) -> MouthScale {
    let (mw0, dmw0, mw0v) = (photo.mw0(), first.mw0(), frame.mw0());
    let (dmh0, mh0v) = (first.mh0(), frame.mh0());
    let safe = |num: f32, den: f32| {
        if den.abs() > 1e-3 && num.is_finite() {
            num / den
        } else {
            0.0
        }
    };
    let rx = safe(mw0v - dmw0, dmw0);
    let ry = safe(mh0v - dmh0, dmh0);
    let mx = rx * mw0;
    let my = safe((mh0v - dmh0) * mw0, dmw0);
    let fin = |v: f32| if v.is_finite() { v } else { 0.0 };
    MouthScale { rx: fin(rx), ry: fin(ry), mx: fin(mx), my: fin(my), reduced: mw0v < reduce_below * dmw0 }
}

/// `Mx`, `My` clamped so that the box of `sp` moved by Alg. 4.2 step 1.4
/// keeps at least 30 % of its size, its corners do not pass 70 % of the way
/// to the cheek points, and it opens by at most [`MAX_SHIFT_MW0`] widths.
pub fn clamp_scale(s: MouthScale, sp: &ScalingPoints) -> MouthScale {
    let width = (sp.c.x - sp.a.x).max(0.0);
    let height = (sp.e.y.max(sp.d.y).max(sp.f.y) - sp.b.y.min(sp.a.y).min(sp.c.y)).max(0.0);
    let room_x = ((sp.a.x - sp.p10_8.x).min(sp.p10_7.x - sp.c.x)).max(0.0);
    let mx_hi = 2.0 * 0.7 * room_x;
    let mx_lo = -0.7 * width;
    let my_hi = MAX_SHIFT_MW0 * width;
    let my_lo = -0.7 * height;
    MouthScale { mx: s.mx.clamp(mx_lo.min(0.0), mx_hi.max(0.0)), my: s.my.clamp(my_lo.min(0.0), my_hi.max(0.0)), ..s }
}

/// Alg. 4.2 step 1.4: the photo's scaling points with the box moved by `s`
/// (clamp it first with [`clamp_scale`]).
pub fn target_points(sp: &ScalingPoints, s: &MouthScale) -> ScalingPoints {
    let mut t = *sp;
    // The upper lip rises a third of My but at most 70 % of the way to the
    // nose base; the lower lip takes the rest.
    let room_up = (sp.a.y.min(sp.b.y).min(sp.c.y) - sp.p9_15.y).max(0.0);
    let up = if s.my > 0.0 { (s.my / 3.0).min(0.7 * room_up) } else { s.my / 3.0 };
    let (hx, down) = (s.mx * 0.5, s.my - up);
    for p in [&mut t.a, &mut t.b, &mut t.c] {
        p.y -= up;
    }
    for p in [&mut t.d, &mut t.e, &mut t.f, &mut t.chin, &mut t.p84_21, &mut t.p83_21] {
        p.y += down;
    }
    t.a.x -= hx;
    t.d.x -= hx;
    t.c.x += hx;
    t.f.x += hx;
    t
}

/// The mouth shape of the virtual-mouth image V in photo coordinates: the
/// photo's points moved as the frame's moved relative to the first frame,
/// scaled by `MW0_photo / MW0_first` (see the module doc). Each
/// displacement is limited to [`MAX_SHIFT_MW0`] photo mouth widths and the
/// result is made [`well_formed`]. All three inputs should be well formed.
pub fn relative_points(photo: &MouthPoints, first: &MouthPoints, frame: &MouthPoints) -> MouthPoints {
    let mw = photo.mw0().abs();
    let s = if first.mw0().abs() > 1e-3 { mw / first.mw0().abs() } else { 1.0 };
    let lim = MAX_SHIFT_MW0 * mw;
    let (tx, ty) = head_shift(first, frame);
    let mut out = *photo;
    for (i, o) in out.0.iter_mut().enumerate() {
        let (dx, dy) = (frame.0[i].x - first.0[i].x - tx, frame.0[i].y - first.0[i].y - ty);
        let (mut dx, mut dy) = (s * dx, s * dy);
        if !(dx.is_finite() && dy.is_finite()) {
            dx = 0.0;
            dy = 0.0;
        }
        let len = (dx * dx + dy * dy).sqrt();
        if len > lim && len > 0.0 {
            dx *= lim / len;
            dy *= lim / len;
        }
        *o = Pt::new(o.x + dx, o.y + dy);
    }
    well_formed(&out)
}

/// The head's translation in the video since the first frame, estimated as
/// the mean displacement of the points that ride on the upper jaw: the mouth
/// corners and the outer upper lip (8.4, 8.9, 8.1, 8.10, 8.3). The lower lip
/// and chin move with the jaw and are left out. Subtracted from the frame's
/// motion so that a video whose head drifts does not drag the photo's mouth
/// (the thesis assumes a still head, §1.3.2); the upper lip's own small
/// rise when the mouth opens goes with it, and Alg. 4.2's `My/3` restores it.
pub fn head_shift(first: &MouthPoints, frame: &MouthPoints) -> (f32, f32) {
    let ids = [P::P8_4, P::P8_9, P::P8_1, P::P8_10, P::P8_3];
    let (mut sx, mut sy) = (0.0, 0.0);
    for p in ids {
        sx += frame[p].x - first[p].x;
        sy += frame[p].y - first[p].y;
    }
    let n = ids.len() as f32;
    let (tx, ty) = (sx / n, sy / n);
    if tx.is_finite() && ty.is_finite() {
        (tx, ty)
    } else {
        (0.0, 0.0)
    }
}

/// The inner opening 2.3.y − 2.2.y (0 or more).
pub fn inner_gap(m: &MouthPoints) -> f32 {
    (m[P::P2_3].y - m[P::P2_2].y).max(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::fit_to_box;

    #[test]
    fn first_frame_gives_no_scaling() {
        let photo = fit_to_box(100.0, 100.0, 170.0, 130.0).unwrap();
        let first = fit_to_box(300.0, 200.0, 400.0, 240.0).unwrap();
        let s = mouth_scale(&photo, &first, &first, REDUCE_BELOW);
        assert_eq!(s, MouthScale::IDENTITY);
        assert_eq!(relative_points(&photo, &first, &first), photo);
        // A head that only moves leaves V's mouth where the photo's is.
        let moved = relative_points(&photo, &first, &first.translated(13.0, -7.0));
        for (a, b) in moved.0.iter().zip(photo.0.iter()) {
            assert!(a.dist(*b) < 1e-3);
        }
    }

    #[test]
    fn opening_is_measured_in_the_photos_mouth_width() {
        let photo = fit_to_box(100.0, 100.0, 170.0, 130.0).unwrap(); // MW0 70
        let first = fit_to_box(300.0, 200.0, 440.0, 240.0).unwrap(); // MW0 140
        let mut frame = first;
        frame[P::P8_2].y += 20.0;
        frame[P::P8_4].x -= 7.0;
        frame[P::P8_3].x += 7.0;
        let s = mouth_scale(&photo, &first, &frame, REDUCE_BELOW);
        assert!((s.my - 10.0).abs() < 1e-4, "{s:?}");
        assert!((s.rx - 0.1).abs() < 1e-5 && (s.mx - 7.0).abs() < 1e-4, "{s:?}");
        assert!(!s.reduced);
        let sp = ScalingPoints::from_points(&photo);
        let t = target_points(&sp, &clamp_scale(s, &sp));
        assert!(((t.e.y - t.b.y) - (sp.e.y - sp.b.y) - 10.0).abs() < 1e-3);
        assert!(((t.c.x - t.a.x) - (sp.c.x - sp.a.x) - 7.0).abs() < 1e-3);
        assert!((sp.b.y - t.b.y - 10.0 / 3.0).abs() < 1e-3);
        // Narrow mouth: reduced division.
        let mut narrow = first;
        narrow[P::P8_3].x -= 30.0;
        assert!(mouth_scale(&photo, &first, &narrow, REDUCE_BELOW).reduced);
    }

    #[test]
    fn absurd_frames_are_clamped() {
        let photo = fit_to_box(100.0, 100.0, 170.0, 130.0).unwrap();
        let first = fit_to_box(300.0, 200.0, 440.0, 240.0).unwrap();
        let far = first.translated(1e6, -1e6);
        let r = relative_points(&photo, &first, &far);
        for (p, q) in r.0.iter().zip(photo.0.iter()) {
            assert!(p.dist(*q) <= MAX_SHIFT_MW0 * photo.mw0() + 1e-2);
        }
        let mut huge = first;
        huge[P::P8_2].y += 1e5;
        let sp = ScalingPoints::from_points(&photo);
        let s = clamp_scale(mouth_scale(&photo, &first, &huge, REDUCE_BELOW), &sp);
        assert!(s.my <= MAX_SHIFT_MW0 * (sp.c.x - sp.a.x) + 1e-3);
        let t = target_points(&sp, &s);
        assert!(t.b.y > sp.p9_15.y, "the upper lip stays below the nose");
        assert!(((t.e.y - t.b.y) - (sp.e.y - sp.b.y) - s.my).abs() < 1e-2, "the opening is kept");
        let mut point = first;
        point.0 = [Pt::new(5.0, 5.0); crate::points::N_POINTS];
        let s = clamp_scale(mouth_scale(&photo, &first, &point, REDUCE_BELOW), &sp);
        assert!(s.mx.is_finite() && s.my.is_finite() && s.reduced);
        let t = target_points(&sp, &s);
        assert!(t.c.x > t.a.x && t.e.y > t.b.y);
    }
}
