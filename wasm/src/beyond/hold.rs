//! Composing safely from a whole track: what to compose on the frames the
//! tracker is not sure of ([`crate::confidence`]) and where no face was found.
//!
//! The thesis composes every tracked frame (ch. 4) and assumes the tracking
//! holds (ch. 3). When it does not, the compositor pastes whatever lies under
//! the points: a sweater, a wall. The rules here, over the whole track
//! (n frames of 26 points, in whatever coordinates the caller composes):
//!
//! 1. A frame is **confident** when its confidence is at least
//!    [`crate::confidence::LOW`] and its points are finite. Confident frames
//!    keep their points.
//! 2. Each run of other frames takes its shapes from its confident
//!    neighbours L (before) and R (after). When both exist and R − L is at
//!    most [`INTERPOLATE`] s, the points go linearly from L's to R's. Else
//!    the run holds the nearest neighbour's shape (L's, or R's at the clip's
//!    start) and, when both exist, cross-fades to R's over its last
//!    [`RAMP`] frames, so that nothing pops. Without any confident frame,
//!    the neutral shape. These frames are **held**.
//! 3. A run of frames without a face longer than [`ABSENT`] s eases to the
//!    neutral shape (the reference frame's, which composes the photo's own
//!    mouth) over its first [`EASE`] s and back over its last [`EASE`] s
//!    (at once where the run starts or ends the clip): **eased**.
//!
//! Each changed frame also names its **source**: the confident frame nearest
//! to it (itself when unchanged, or when there is none), whose image holds a
//! mouth where the points are. The ranges of changed frames are for the
//! warning the page shows.
//!
//! Not in the thesis; the durations are our choice.

use crate::beyond::similarity::Similarity;
use crate::confidence::LOW;
use crate::error::CoreError;
use crate::points::{Pt, N_POINTS};

/// Longest gap (s) between two confident frames that is interpolated.
pub const INTERPOLATE: f32 = 0.5;
/// Frames of the cross-fade at the end of a hold.
pub const RAMP: usize = 3;
/// No face for longer than this (s) eases to the neutral shape …
pub const ABSENT: f32 = 0.5;
/// … over this long (s), and back.
pub const EASE: f32 = 0.2;

/// Numbers per frame (x, y of the 26 points).
const K: usize = 2 * N_POINTS;

/// What [`safe_track`] did with a frame.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Safety {
    /// The frame's own points.
    Own = 0,
    /// Held or interpolated from confident neighbours.
    Held = 1,
    /// Eased towards the neutral shape (no face found for a while).
    Eased = 2,
}

/// The result of [`safe_track`].
#[derive(Clone, Debug, PartialEq)]
pub struct SafeTrack {
    /// The points to compose, 52 numbers a frame.
    pub points: Vec<f32>,
    /// Per frame, what was done ([`Safety`] as its number).
    pub held: Vec<u8>,
    /// Per frame, the confident frame whose image to compose from.
    pub source: Vec<u32>,
    /// Runs of changed frames, `[start, end)`.
    pub ranges: Vec<(usize, usize)>,
}

/// The rules of the module docs on shapes (points without the head's motion).
fn safe_shapes(
    points: &[f32],
    confidence: &[f32],
    found: &[u8],
    fps: f32,
    neutral: &[f32],
) -> Result<SafeTrack, CoreError> {
    let n = confidence.len();
    if points.len() != n * K || found.len() != n {
        return Err(CoreError::Parameter(format!(
            "safe track: {} numbers of points and {} face flags for {n} confidences (need {} and {n})",
            points.len(),
            found.len(),
            n * K
        )));
    }
    if !(fps.is_finite() && fps > 0.0 && fps <= 1000.0) {
        return Err(CoreError::Parameter(format!("safe track: {fps} frames/s is not a frame rate")));
    }
    if neutral.len() != K || !neutral.iter().all(|v| v.is_finite()) {
        return Err(CoreError::Parameter("safe track: the neutral shape needs 52 finite numbers".into()));
    }
    let frame = |i: usize| &points[i * K..(i + 1) * K];
    let ok: Vec<bool> = (0..n).map(|i| confidence[i] >= LOW && frame(i).iter().all(|v| v.is_finite())).collect();
    let mut out =
        SafeTrack { points: points.to_vec(), held: vec![0; n], source: (0..n as u32).collect(), ranges: Vec::new() };
    let interp_frames = (INTERPOLATE * fps).round().max(1.0) as usize;
    for (a, b) in runs(&ok, false) {
        let (l, r) = (a.checked_sub(1), (b < n).then_some(b));
        for i in a..b {
            let dst = &mut out.points[i * K..(i + 1) * K];
            match (l, r) {
                (Some(l), Some(r)) if r - l <= interp_frames => {
                    lerp_into(dst, frame(l), frame(r), (i - l) as f32 / (r - l) as f32);
                }
                (Some(l), Some(r)) => {
                    let ramp = RAMP.min(b - a);
                    let k = (i + ramp + 1).saturating_sub(b);
                    lerp_into(dst, frame(l), frame(r), k as f32 / (ramp + 1) as f32);
                }
                (Some(h), None) | (None, Some(h)) => dst.copy_from_slice(frame(h)),
                (None, None) => dst.copy_from_slice(neutral),
            }
            out.held[i] = Safety::Held as u8;
            out.source[i] = nearest(i, l, r) as u32;
        }
    }
    let face: Vec<bool> = found.iter().map(|&f| f != 0).collect();
    let absent = (ABSENT * fps).round() as usize;
    let ease = (EASE * fps).round().max(1.0);
    for (a, b) in runs(&face, false) {
        if b - a <= absent {
            continue;
        }
        for i in a..b {
            let up = if a == 0 { 1.0 } else { ((i - a + 1) as f32 / ease).min(1.0) };
            let down = if b == n { 1.0 } else { ((b - i) as f32 / ease).min(1.0) };
            let dst = &mut out.points[i * K..(i + 1) * K];
            let own = dst.to_vec();
            lerp_into(dst, &own, neutral, up.min(down));
            out.held[i] = Safety::Eased as u8;
        }
    }
    let changed: Vec<bool> = out.held.iter().map(|&h| h != 0).collect();
    out.ranges = runs(&changed, true);
    Ok(out)
}

/// Applies the rules of the module docs. `points`: 52 numbers a frame;
/// `confidence` and `found` (non-zero: the detector found the face): one a
/// frame; `neutral`: the 52 numbers of the neutral shape, in the reference
/// frame's coordinates.
///
/// With `heads` (4 numbers a frame, [`Similarity::from_slice`], mapping each
/// frame's shape to the frame) the rules apply to the shapes, the points with
/// the head's motion undone, and each changed frame's result is put back with
/// its own head: a held mouth keeps following the head, and the compositor,
/// which undoes the head again, composes exactly the safe shape. A frame whose
/// head is no sound similarity counts as not moved.
///
/// # Errors
/// [`CoreError::Parameter`] when the lengths disagree (`heads` included),
/// `fps` is not a positive number or `neutral` is not 52 finite numbers.
pub fn safe_track(
    points: &[f32],
    heads: Option<&[f32]>,
    confidence: &[f32],
    found: &[u8],
    fps: f32,
    neutral: &[f32],
) -> Result<SafeTrack, CoreError> {
    let Some(heads) = heads else {
        return safe_shapes(points, confidence, found, fps, neutral);
    };
    let n = confidence.len();
    if heads.len() != 4 * n || points.len() != n * K {
        return Err(CoreError::Parameter(format!(
            "safe track: {} head numbers and {} numbers of points for {n} frames (need {} and {})",
            heads.len(),
            points.len(),
            4 * n,
            n * K
        )));
    }
    let still = Similarity { a: 1.0, b: 0.0, tx: 0.0, ty: 0.0 };
    let sims: Vec<Similarity> = heads.chunks_exact(4).map(|h| Similarity::from_slice(h).unwrap_or(still)).collect();
    let mut shapes = points.to_vec();
    for (f, sim) in shapes.chunks_exact_mut(K).zip(sims.iter()) {
        map_frame(f, &sim.inverse());
    }
    let mut out = safe_shapes(&shapes, confidence, found, fps, neutral)?;
    for (i, (f, sim)) in out.points.chunks_exact_mut(K).zip(sims.iter()).enumerate() {
        if out.held[i] == Safety::Own as u8 {
            f.copy_from_slice(&points[i * K..(i + 1) * K]);
        } else {
            map_frame(f, sim);
        }
    }
    Ok(out)
}

/// Applies `sim` to one frame's 26 x, y pairs in place (non-finite ones stay so).
fn map_frame(f: &mut [f32], sim: &Similarity) {
    for c in f.chunks_exact_mut(2) {
        let q = sim.apply(Pt::new(c[0], c[1]));
        c[0] = q.x;
        c[1] = q.y;
    }
}

/// Maximal runs `[start, end)` of `flags[i] == value`.
fn runs(flags: &[bool], value: bool) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut start = None;
    for (i, &f) in flags.iter().enumerate() {
        match (f == value, start) {
            (true, None) => start = Some(i),
            (false, Some(s)) => {
                out.push((s, i));
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s) = start {
        out.push((s, flags.len()));
    }
    out
}

/// The nearer of the neighbours `l` < i < `r` (the earlier on a tie); `i` without one.
fn nearest(i: usize, l: Option<usize>, r: Option<usize>) -> usize {
    match (l, r) {
        (Some(l), Some(r)) => {
            if i - l <= r - i {
                l
            } else {
                r
            }
        }
        (Some(h), None) | (None, Some(h)) => h,
        (None, None) => i,
    }
}

/// `dst = a + t · (b − a)`.
fn lerp_into(dst: &mut [f32], a: &[f32], b: &[f32], t: f32) {
    for (d, (x, y)) in dst.iter_mut().zip(a.iter().zip(b.iter())) {
        *d = x + t * (y - x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn with_head_holds_the_shape_and_follows_the_head() {
        // Frame 1 is doubtful; its neighbours' shapes are 10 and 20, and the head moves +100 px in x at frame 1.
        let shapes = track(&[10.0, 0.0, 20.0]);
        let heads = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 100.0, 0.0, 1.0, 0.0, 0.0, 0.0];
        let mut points = shapes.clone();
        for (i, f) in points.chunks_exact_mut(K).enumerate() {
            for c in f.chunks_exact_mut(2) {
                c[0] += heads[4 * i + 2];
            }
        }
        let t = safe_track(&points, Some(&heads), &[1.0, 0.1, 1.0], &[1, 1, 1], 30.0, &[0.0; K]).unwrap();
        assert_eq!(t.held, vec![0, 1, 0]);
        // Interpolated shape 15, put back with frame 1's head: x 115, y 15.
        assert_eq!((t.points[K], t.points[K + 1]), (115.0, 15.0));
        assert_eq!(&t.points[..K], &points[..K]);
        assert!(safe_track(&points, Some(&heads[..8]), &[1.0; 3], &[1; 3], 30.0, &[0.0; K]).is_err());
    }

    /// Frames whose 52 numbers all equal `xs[i]`.
    fn track(xs: &[f32]) -> Vec<f32> {
        xs.iter().flat_map(|&x| [x; K]).collect()
    }

    fn firsts(t: &SafeTrack) -> Vec<f32> {
        t.points.chunks(K).map(|f| f[0]).collect()
    }

    #[test]
    fn a_short_doubtful_run_is_interpolated() {
        let t = safe_track(
            &track(&[0.0, 10.0, 99.0, 98.0, 40.0]),
            None,
            &[1.0, 0.9, 0.2, 0.49, 0.5],
            &[1; 5],
            10.0,
            &[7.0; K],
        )
        .unwrap();
        // Frames 2, 3 between 10 (frame 1) and 40 (frame 4): 20, 30.
        assert_eq!(firsts(&t), vec![0.0, 10.0, 20.0, 30.0, 40.0]);
        assert_eq!(t.held, vec![0, 0, 1, 1, 0]);
        assert_eq!(t.source, vec![0, 1, 1, 4, 4]);
        assert_eq!(t.ranges, vec![(2, 4)]);
    }

    #[test]
    fn a_long_run_holds_and_cross_fades_at_its_end() {
        // 10 frames/s: interpolation up to 5 frames apart; 1..=8 doubtful, 9 apart.
        let mut xs = vec![50.0; 10];
        xs[0] = 0.0;
        xs[9] = 80.0;
        let mut conf = vec![0.0; 10];
        conf[0] = 1.0;
        conf[9] = 1.0;
        let t = safe_track(&track(&xs), None, &conf, &[1; 10], 10.0, &[7.0; K]).unwrap();
        // Held at 0, then RAMP = 3 frames of 1/4, 2/4, 3/4 of the way to 80.
        assert_eq!(firsts(&t), vec![0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 20.0, 40.0, 60.0, 80.0]);
        assert_eq!(t.ranges, vec![(1, 9)]);
        // At the clip's start and end: the one neighbour's shape.
        let t = safe_track(&track(&[1.0, 2.0, 3.0, 4.0]), None, &[0.0, 1.0, 1.0, f32::NAN], &[1; 4], 10.0, &[7.0; K])
            .unwrap();
        assert_eq!(firsts(&t), vec![2.0, 2.0, 3.0, 3.0]);
        // No confident frame at all: the neutral shape; so for non-finite points.
        let mut bad = track(&[1.0, 2.0]);
        bad[K] = f32::NAN;
        let t = safe_track(&bad, None, &[0.1, 1.0], &[1; 2], 10.0, &[7.0; K]).unwrap();
        assert_eq!(firsts(&t), vec![7.0, 7.0]);
        assert_eq!(t.held, vec![1, 1]);
    }

    #[test]
    fn a_face_absent_for_long_eases_to_neutral_and_back() {
        // 10 frames/s: frames 3..=9 without a face (0.7 s > 0.5 s); easing over 2 frames.
        let n = 12;
        let mut found = vec![1u8; n];
        found[3..10].fill(0);
        let t = safe_track(&track(&[10.0; 12]), None, &[1.0; 12], &found, 10.0, &[30.0; K]).unwrap();
        let f = firsts(&t);
        assert_eq!(f[..3], [10.0; 3]);
        assert_eq!(f[3..10], [20.0, 30.0, 30.0, 30.0, 30.0, 30.0, 20.0]);
        assert_eq!(f[10..], [10.0; 2]);
        assert_eq!(t.held[3..10], [2; 7]);
        assert_eq!(t.ranges, vec![(3, 10)]);
        // 0.5 s without a face is not enough; from the clip's start, neutral at once.
        found[3..10].fill(1);
        found[..5].fill(0);
        let t = safe_track(&track(&[10.0; 12]), None, &[1.0; 12], &found, 10.0, &[30.0; K]).unwrap();
        assert_eq!(t.ranges, vec![]);
        found[5] = 0;
        let t = safe_track(&track(&[10.0; 12]), None, &[1.0; 12], &found, 10.0, &[30.0; K]).unwrap();
        assert_eq!(firsts(&t)[..7], [30.0, 30.0, 30.0, 30.0, 30.0, 20.0, 10.0]);
    }

    #[test]
    fn bad_arguments_are_errors() {
        let p = track(&[1.0, 2.0]);
        assert!(safe_track(&p, None, &[1.0], &[1; 2], 10.0, &[0.0; K]).is_err());
        assert!(safe_track(&p, None, &[1.0; 2], &[1; 3], 10.0, &[0.0; K]).is_err());
        assert!(safe_track(&p, None, &[1.0; 2], &[1; 2], 0.0, &[0.0; K]).is_err());
        assert!(safe_track(&p, None, &[1.0; 2], &[1; 2], f32::NAN, &[0.0; K]).is_err());
        assert!(safe_track(&p, None, &[1.0; 2], &[1; 2], 10.0, &[f32::NAN; K]).is_err());
        assert!(safe_track(&p, None, &[1.0; 2], &[1; 2], 10.0, &[0.0; 3]).is_err());
        let empty = safe_track(&[], None, &[], &[], 30.0, &[0.0; K]).unwrap();
        assert!(empty.points.is_empty() && empty.ranges.is_empty());
    }
}
