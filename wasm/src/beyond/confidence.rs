//! How much to trust a tracked frame: a confidence in [0, 1] per frame, and
//! the plausibility of a 26-point shape against the mouth model.
//!
//! The thesis's tracker (ch. 3) cannot tell when it has lost the mouth; its
//! future work asks for more robust tracking (§6.2 (4)). Four pieces of
//! evidence say whether a frame's points are on the mouth:
//!
//! * **s, shape plausibility** ([`shape_plausibility`]): the points against
//!   the reference frame's points (the user's, which define the model,
//!   §2.1). A least-squares similarity takes the reference onto the points;
//!   `r` is the RMS residual after it, in reference MW0. s = 1 for
//!   r ≤ [`RESIDUAL_OK`], falling linearly to 0 at [`RESIDUAL_BAD`]. s = 0
//!   outright when, in the reference's orientation: the corners are not
//!   left/right of the mid-line (8.4.x < 8.1.x < 8.3.x), the upper lip is not
//!   above the lower (8.1.y < 8.2.y, 2.2.y ≤ 2.3.y, 8.1.y ≤ 2.2.y,
//!   2.3.y ≤ 8.2.y, each with [`ORDER_SLACK`] MW0 of slack), the mouth width
//!   relative to the reference's leaves [[`WIDTH_RATIO`].0, [`WIDTH_RATIO`].1],
//!   or the similarity's scale leaves [[`SCALE_RANGE`].0, [`SCALE_RANGE`].1]
//!   or its rotation exceeds [`MAX_ROLL`] (a head does not roll further; an
//!   upside-down mouth is no frame's mouth).
//! * **q, NCC peak quality** ([`ncc_quality`]): the mean γ (Eq. 3.1) of the
//!   frame's frame-to-frame point matches; q = (γ̄ − [`GAMMA_BAD`]) /
//!   ([`GAMMA_OK`] − [`GAMMA_BAD`]), clamped to [0, 1]. A frame identical to
//!   the previous one around the mouth has γ̄ = 1.
//! * **a, agreement** ([`agreement`]): `gap`, the mean distance (reference
//!   MW0) between the detector's points (plus the user's offset) and the NCC
//!   result, before any fusion or re-acquisition; a = 1 − gap / (2·reject),
//!   clamped to [0, 1] (`reject`: [`crate::guide::GuideParams::reject`], so
//!   a ≥ 0.5 while the two agree).
//! * **the detector's verdict** ([`crate::guide::GuideUse`]).
//!
//! They combine as ([`confidence`]):
//!
//! | detection | confidence |
//! |---|---|
//! | used (agrees with NCC) | s · a · (0.7 + 0.3·q) |
//! | re-acquired (NCC had drifted) | s · [`REACQUIRED`] |
//! | missing or rejected | s · [`UNANCHORED`] · q |
//! | no detector at all (not guided) | s · q |
//!
//! A frame is **low** (doubtful) below [`LOW`] = 0.5. With a detector, a
//! frame it did not anchor is always low (UNANCHORED · q < 0.5): NCC alone
//! can drift onto the cheek with a high γ and a perfect shape, and only the
//! detector can tell. A re-acquired frame carries the detector's points,
//! plausible by construction, and is not low. An agreeing frame turns low
//! only when the two disagree by most of `reject` or the shape is strained.
//!
//! Not in the thesis; the constants are our choice.

use crate::guide::GuideUse;
use crate::head_motion::Similarity;
use crate::points::{MouthPoints, N_POINTS, P};

/// Below this a frame is doubtful (held by [`crate::beyond::hold`]).
pub const LOW: f32 = 0.5;
/// Shape residual (reference MW0) up to which the shape is fully plausible.
pub const RESIDUAL_OK: f32 = 0.25;
/// Shape residual (reference MW0) at which plausibility reaches 0.
pub const RESIDUAL_BAD: f32 = 0.6;
/// Slack of the lip-order rules, in reference MW0.
pub const ORDER_SLACK: f32 = 0.05;
/// Mouth width over the reference's (after the similarity is undone).
pub const WIDTH_RATIO: (f32, f32) = (0.5, 1.7);
/// Scale of the similarity reference → points.
pub const SCALE_RANGE: (f32, f32) = (0.4, 2.5);
/// Largest rotation (radians, about 57°) of the similarity reference → points.
pub const MAX_ROLL: f32 = 1.0;
/// Mean γ at which the NCC quality is 0 …
pub const GAMMA_BAD: f32 = 0.4;
/// … and 1.
pub const GAMMA_OK: f32 = 0.85;
/// Confidence factor of a re-acquired frame (the detector alone).
pub const REACQUIRED: f32 = 0.6;
/// Confidence factor of a frame without a usable detection, times q.
pub const UNANCHORED: f32 = 0.45;

/// Plausibility in [0, 1] of `points` as the mouth whose reference frame
/// points are `reference` (see the module docs). Never panics; non-finite
/// or degenerate points give 0; a reference that is itself no mouth
/// (non-finite, MW0 ≤ 1 px, or out of order) cannot judge and gives 1.
pub fn shape_plausibility(points: &MouthPoints, reference: &MouthPoints) -> f32 {
    if !points.0.iter().all(|p| p.is_finite()) {
        return 0.0;
    }
    let mw = reference.mw0();
    if !(reference.0.iter().all(|p| p.is_finite()) && mw > 1.0 && ordered(reference, mw)) {
        // A reference that is itself no mouth judges nothing.
        return 1.0;
    }
    let Some(sim) = Similarity::fit(&reference.0, &points.0, &[1.0; N_POINTS]) else {
        return 0.0;
    };
    let k = sim.scale();
    if !(k >= SCALE_RANGE.0 && k <= SCALE_RANGE.1 && sim.angle().abs() <= MAX_ROLL) {
        return 0.0;
    }
    let m = sim.inverse().apply_points(points);
    let ratio = m.mw0() / mw;
    if !(ordered(&m, mw) && ratio >= WIDTH_RATIO.0 && ratio <= WIDTH_RATIO.1) {
        return 0.0;
    }
    let sq: f32 = m.0.iter().zip(reference.0.iter()).map(|(a, b)| (a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sum();
    let r = (sq / N_POINTS as f32).sqrt() / mw;
    unit((RESIDUAL_BAD - r) / (RESIDUAL_BAD - RESIDUAL_OK))
}

/// The lip-order rules of the module docs, with slack from mouth width `mw`.
fn ordered(m: &MouthPoints, mw: f32) -> bool {
    let slack = ORDER_SLACK * mw;
    m[P::P8_4].x < m[P::P8_1].x
        && m[P::P8_1].x < m[P::P8_3].x
        && m[P::P8_1].y < m[P::P8_2].y
        && m[P::P2_2].y <= m[P::P2_3].y + slack
        && m[P::P8_1].y <= m[P::P2_2].y + slack
        && m[P::P2_3].y <= m[P::P8_2].y + slack
}

/// NCC peak quality q in [0, 1] from the mean γ of a frame's point matches.
pub fn ncc_quality(mean_gamma: f32) -> f32 {
    unit((mean_gamma - GAMMA_BAD) / (GAMMA_OK - GAMMA_BAD))
}

/// Agreement a in [0, 1] of the detector and NCC: `gap` and `reject` in
/// reference MW0 (see the module docs).
pub fn agreement(gap: f32, reject: f32) -> f32 {
    unit(1.0 - gap / (2.0 * reject.max(1e-3)))
}

/// What [`confidence`] combines for one frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evidence {
    /// The guide's verdict on the frame's detection; `None` without a guide.
    pub guide: Option<GuideUse>,
    /// Mean γ of the frame-to-frame point matches.
    pub gamma: f32,
    /// Mean distance detection − NCC result, reference MW0 (any value when
    /// there was no usable detection).
    pub gap: f32,
    /// The guide's rejection distance, reference MW0.
    pub reject: f32,
    /// [`shape_plausibility`] of the frame's final points.
    pub shape: f32,
}

/// The frame's confidence in [0, 1] (formula in the module docs).
pub fn confidence(e: &Evidence) -> f32 {
    let s = unit(e.shape);
    let q = ncc_quality(e.gamma);
    let c = match e.guide {
        None => s * q,
        Some(GuideUse::Used) => s * agreement(e.gap, e.reject) * (0.7 + 0.3 * q),
        Some(GuideUse::Reacquired) => s * REACQUIRED,
        Some(GuideUse::Missing | GuideUse::Rejected) => s * UNANCHORED * q,
    };
    unit(c)
}

/// Clamped to [0, 1]; NaN → 0.
fn unit(v: f32) -> f32 {
    if v.is_nan() {
        0.0
    } else {
        v.clamp(0.0, 1.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::points::{Pt, TEMPLATE};

    fn mouth(scale: f32, angle: f32, dx: f32) -> MouthPoints {
        let mut m = MouthPoints([Pt::new(0.0, 0.0); N_POINTS]);
        for (p, &(x, y)) in m.0.iter_mut().zip(TEMPLATE.iter()) {
            *p = Pt::new(x * 60.0 + 200.0, y * 60.0 + 200.0);
        }
        Similarity::about(Pt::new(200.0, 200.0), scale, angle, dx, 0.0).apply_points(&m)
    }

    #[test]
    fn a_moved_mouth_is_plausible_a_broken_one_is_not() {
        let r = mouth(1.0, 0.0, 0.0);
        assert_eq!(shape_plausibility(&r, &r), 1.0);
        assert_eq!(shape_plausibility(&mouth(1.3, 0.4, 50.0), &r), 1.0);
        // Upside down: the upper lip below the lower.
        assert_eq!(shape_plausibility(&mouth(1.0, std::f32::consts::PI, 0.0), &r), 0.0);
        // Corners swapped.
        let mut m = r;
        m.0.swap(P::P8_4.index(), P::P8_3.index());
        assert_eq!(shape_plausibility(&m, &r), 0.0);
        // Points collapsed to one: no similarity.
        assert_eq!(shape_plausibility(&MouthPoints([Pt::new(5.0, 5.0); N_POINTS]), &r), 0.0);
        let mut nan = r;
        nan.0[3].x = f32::NAN;
        assert_eq!(shape_plausibility(&nan, &r), 0.0);
        // A reference that is no mouth judges nothing.
        assert_eq!(shape_plausibility(&r, &m), 1.0);
        assert_eq!(shape_plausibility(&r, &nan), 1.0);
        // Scattered points: a large residual.
        let mut s = r;
        for (i, p) in s.0.iter_mut().enumerate() {
            p.y += if i % 2 == 0 { 40.0 } else { -40.0 } * ((i % 5) as f32 / 4.0);
        }
        assert!(shape_plausibility(&s, &r) < 0.5, "{}", shape_plausibility(&s, &r));
    }

    #[test]
    fn the_table_of_the_module_docs() {
        let e = |guide, gamma, gap, shape| Evidence { guide, gamma, gap, reject: 0.35, shape };
        // Perfect agreement, good NCC, plausible: 1.
        assert_eq!(confidence(&e(Some(GuideUse::Used), 0.95, 0.0, 1.0)), 1.0);
        // gap 0.35 (= reject): a = 0.5; γ 0.625: q = 0.5 → 0.5 · 0.85.
        let c = confidence(&e(Some(GuideUse::Used), 0.625, 0.35, 1.0));
        assert!((c - 0.425).abs() < 1e-5, "{c}");
        assert_eq!(confidence(&e(Some(GuideUse::Reacquired), 0.1, 3.0, 1.0)), REACQUIRED);
        // Missing: below LOW even with perfect NCC.
        assert!(confidence(&e(Some(GuideUse::Missing), 1.0, 0.0, 1.0)) < LOW);
        assert!(confidence(&e(Some(GuideUse::Rejected), 1.0, 0.0, 1.0)) < LOW);
        assert_eq!(confidence(&e(None, 0.85, 0.0, 1.0)), 1.0);
        assert_eq!(confidence(&e(None, f32::NAN, f32::NAN, f32::NAN)), 0.0);
    }
}
