//! The head's motion from a face detector's rigid landmarks.
//!
//! The thesis assumes a head that faces the camera and does not move
//! (§1.3.2); its tracker carries every movement of the points to the photo,
//! so a step towards the camera reads as the mouth widening. In guided
//! tracking ([`crate::guide`]) the detector already finds the face on every
//! frame; its landmarks on parts of the face that do not move when speaking
//! (eye corners, nose bridge and tip, forehead, temples) give the head's
//! similarity, reference frame → this frame, by least squares
//! ([`Similarity::fit`]). The compositor undoes it, so only the mouth's own
//! movement reaches the photo.
//!
//! Not in the thesis: the rejection rules below are our choice. A frame
//! without landmarks, or whose fit is implausible (scale outside
//! [`MIN_SCALE`, `MAX_SCALE`], the landmarks not moving together, a jump from
//! the last accepted frame), keeps the last accepted similarity.
//!
//! No temporal smoothing: the detector's jitter is mostly shared by the whole
//! face, so the mouth points (pulled by the same detector) jitter with the
//! head and undoing the head removes it from the shape as well.

use crate::head_motion::Similarity;
use crate::points::Pt;

/// Plausible head scales against the reference frame.
pub const MIN_SCALE: f32 = 0.5;
/// Largest plausible head scale against the reference frame.
pub const MAX_SCALE: f32 = 2.0;
/// Largest RMS residual of the fit, as a share of the landmarks' RMS spread
/// around their centroid: above it, the landmarks did not move as one rigid
/// head (a wrong face, a half-lost one).
pub const MAX_RESIDUAL: f32 = 0.08;
/// Largest change from the last accepted frame: scale ratio, rotation
/// (radians) and translation (share of the spread).
pub const MAX_STEP_SCALE: f32 = 0.15;
/// Largest rotation (radians) from the last accepted frame.
pub const MAX_STEP_ANGLE: f32 = 0.2;
/// Largest translation from the last accepted frame, as a share of the landmarks' spread.
pub const MAX_STEP_MOVE: f32 = 0.6;

/// The head's similarity frame by frame from the detector's rigid landmarks.
#[derive(Clone, Debug)]
pub struct LandmarkHead {
    reference: Vec<Pt>,
    weights: Vec<f32>,
    /// Centroid of the finite reference landmarks, and their RMS distance from it (px).
    centre: Pt,
    spread: f32,
    last: Similarity,
}

impl LandmarkHead {
    /// `reference`: the landmarks on the reference frame (any number, the
    /// same order on every frame). `None` with fewer than three finite ones
    /// or no spread: then there is no head to follow.
    pub fn new(reference: &[Pt]) -> Option<LandmarkHead> {
        let finite: Vec<Pt> = reference.iter().copied().filter(|p| p.is_finite()).collect();
        if finite.len() < 3 {
            return None;
        }
        let n = finite.len() as f32;
        let cx = finite.iter().map(|p| p.x).sum::<f32>() / n;
        let cy = finite.iter().map(|p| p.y).sum::<f32>() / n;
        let spread = (finite.iter().map(|p| (p.x - cx).powi(2) + (p.y - cy).powi(2)).sum::<f32>() / n).sqrt();
        if !(spread.is_finite() && spread >= 2.0) {
            return None;
        }
        Some(LandmarkHead {
            reference: reference.to_vec(),
            weights: vec![1.0; reference.len()],
            centre: Pt::new(cx, cy),
            spread,
            last: Similarity::IDENTITY,
        })
    }

    /// The head's similarity on a frame with these landmarks (`None`: the
    /// detector found no face), and whether it was accepted; when it was
    /// not, the last accepted similarity (the identity at first) is returned.
    pub fn estimate(&mut self, landmarks: Option<&[Pt]>) -> (Similarity, bool) {
        match landmarks.and_then(|l| self.fit(l)) {
            Some(s) => {
                self.last = s;
                (s, true)
            }
            None => (self.last, false),
        }
    }

    fn fit(&mut self, cur: &[Pt]) -> Option<Similarity> {
        if cur.len() != self.reference.len() {
            return None;
        }
        let mut used = 0;
        for ((w, r), c) in self.weights.iter_mut().zip(&self.reference).zip(cur) {
            *w = if r.is_finite() && c.is_finite() { 1.0 } else { 0.0 };
            used += (*w > 0.0) as usize;
        }
        if used < 3 {
            return None;
        }
        let s = Similarity::fit(&self.reference, cur, &self.weights)?;
        let scale = s.scale();
        if !(MIN_SCALE..=MAX_SCALE).contains(&scale) {
            return None;
        }
        let mut sq = 0.0f32;
        for ((w, r), c) in self.weights.iter().zip(&self.reference).zip(cur) {
            if *w > 0.0 {
                let p = s.apply(*r);
                sq += (p.x - c.x).powi(2) + (p.y - c.y).powi(2);
            }
        }
        let residual = (sq / used as f32).sqrt() / scale;
        if !(residual <= MAX_RESIDUAL * self.spread) {
            return None;
        }
        let step = s.then_of(&self.last.inverse());
        // How far the head's centre moved since the last accepted frame, in reference pixels.
        let moved = s.apply(self.centre).dist(self.last.apply(self.centre)) / self.last.scale().max(1e-3);
        let plausible = (step.scale().ln()).abs() <= (1.0 + MAX_STEP_SCALE).ln()
            && step.angle().abs() <= MAX_STEP_ANGLE
            && moved <= MAX_STEP_MOVE * self.spread;
        plausible.then_some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn face() -> Vec<Pt> {
        vec![
            Pt::new(100.0, 100.0),
            Pt::new(140.0, 100.0),
            Pt::new(180.0, 100.0),
            Pt::new(220.0, 100.0),
            Pt::new(160.0, 150.0),
            Pt::new(160.0, 60.0),
        ]
    }

    #[test]
    fn recovers_a_known_similarity() {
        let mut h = LandmarkHead::new(&face()).unwrap();
        let truth = Similarity::about(Pt::new(160.0, 110.0), 1.1, 0.08, 5.0, -3.0);
        let moved: Vec<Pt> = face().iter().map(|&p| truth.apply(p)).collect();
        let (s, ok) = h.estimate(Some(&moved));
        assert!(ok);
        for p in face() {
            assert!(s.apply(p).dist(truth.apply(p)) < 1e-3);
        }
    }

    #[test]
    fn missing_or_wrong_landmarks_keep_the_last_head() {
        let mut h = LandmarkHead::new(&face()).unwrap();
        let first = Similarity::about(Pt::new(160.0, 110.0), 1.05, 0.0, 2.0, 0.0);
        let moved: Vec<Pt> = face().iter().map(|&p| first.apply(p)).collect();
        assert!(h.estimate(Some(&moved)).1);
        // No face, the wrong count, a non-rigid jumble, a jump across the frame.
        assert_eq!(h.estimate(None), (h.last, false));
        assert!(!h.estimate(Some(&moved[..3])).1);
        let mut jumble = moved.clone();
        jumble[0] = Pt::new(300.0, 20.0);
        assert!(!h.estimate(Some(&jumble)).1);
        let far: Vec<Pt> = moved.iter().map(|p| Pt::new(p.x + 200.0, p.y)).collect();
        let (s, ok) = h.estimate(Some(&far));
        assert!(!ok);
        assert_eq!(s, first_fit(&moved));
        // NaN landmarks are left out of the fit, not fatal.
        let mut holes = moved.clone();
        holes[1] = Pt::new(f32::NAN, f32::NAN);
        assert!(h.estimate(Some(&holes)).1);
    }

    fn first_fit(moved: &[Pt]) -> Similarity {
        let mut h = LandmarkHead::new(&face()).unwrap();
        h.estimate(Some(moved)).0
    }

    #[test]
    fn degenerate_references_give_no_head() {
        assert!(LandmarkHead::new(&[]).is_none());
        assert!(LandmarkHead::new(&[Pt::new(1.0, 1.0); 5]).is_none());
        assert!(LandmarkHead::new(&[Pt::new(f32::NAN, 0.0), Pt::new(0.0, 0.0), Pt::new(10.0, 0.0)]).is_none());
    }
}
