//! Detector-guided tracking (`talkface::guide`) on a synthetic clip with exact
//! truth: the head turns, scales and sways (Robust drifts), and a simulated
//! detector reports the truth with a constant bias, seeded noise, missing
//! frames and two frames on another face.

mod common;
use common::Noise;

use common::stats;
use talkface::frame::RgbaView;
use talkface::guide::{GuideParams, GuideUse};
use talkface::head_motion::Similarity;
use talkface::points::{MouthPoints, Pt, ALL};
use talkface::synth::{ScheduleKind, SynthFace};
use talkface::tracker::{TrackMode, Tracker, TrackerParams};

const W: usize = 400;
const N: usize = 70;
/// The simulated detector: noise amplitude (px, uniform in ±NOISE per axis), constant bias.
const NOISE: f32 = 1.0;
const BIAS: (f32, f32) = (1.5, -1.0);
/// Frames where the detector sees another face (80 px to the right).
const WRONG: [usize; 2] = [23, 51];

fn head(i: usize, centre: Pt) -> Similarity {
    common::swaying_head(i, centre, 6.0, 0.08, (10.0, 7.0))
}

fn detection(truth: &MouthPoints, i: usize, noise: &mut Noise) -> Option<MouthPoints> {
    if i % 17 == 5 {
        return None; // the detector missed this frame
    }
    let shift = if WRONG.contains(&i) { 80.0 } else { 0.0 };
    let mut d = *truth;
    for p in d.0.iter_mut() {
        *p = Pt::new(p.x + BIAS.0 + shift + NOISE * noise.next(), p.y + BIAS.1 + NOISE * noise.next());
    }
    Some(d)
}

struct Result {
    tracked: f32,
    detector: f32,
    used: usize,
    rejected: usize,
    missing: usize,
    reacquired: usize,
}

fn run(gain: Option<f32>) -> Result {
    let face = SynthFace::new(W, W, 5);
    let poses = face.schedule(ScheduleKind::Talking, N);
    let centre = face.points(&poses[0])[talkface::P::P9_15];
    let mut scratch = Vec::new();
    let mut buf = vec![0u8; W * W * 4];
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let first = face.render_similar(&poses[0], &head(0, centre), &mut scratch, &mut buf);
    let params = TrackerParams { mode: TrackMode::Robust, ..TrackerParams::default() };
    let mut t = Tracker::new(RgbaView::new("f", &buf, W, W).unwrap(), &first, params).unwrap();
    let d0 = detection(&first, 0, &mut noise);
    if let Some(g) = gain {
        t.set_guide(GuideParams { gain: g, ..GuideParams::default() }, d0.as_ref()).unwrap();
    }
    let (mut errs, mut det_errs) = (Vec::new(), Vec::new());
    let (mut used, mut rejected, mut missing, mut reacquired) = (0, 0, 0, 0);
    for (i, pose) in poses.iter().enumerate().skip(1) {
        let truth = face.render_similar(pose, &head(i, centre), &mut scratch, &mut buf);
        let det = detection(&truth, i, &mut noise);
        let r = t.track_guided(RgbaView::new("f", &buf, W, W).unwrap(), det.as_ref()).unwrap();
        match r.guide {
            GuideUse::Used => used += 1,
            GuideUse::Rejected => rejected += 1,
            GuideUse::Missing => missing += 1,
            GuideUse::Reacquired => reacquired += 1,
        }
        for p in ALL {
            errs.push(r.points[p].dist(truth[p]));
            if let (Some(d), false) = (det, WRONG.contains(&i)) {
                det_errs.push(d[p].dist(truth[p]));
            }
        }
    }
    Result { tracked: stats(&mut errs).mean, detector: stats(&mut det_errs).mean, used, rejected, missing, reacquired }
}

#[test]
fn guidance_removes_the_drift_and_ignores_wrong_detections() {
    let robust = run(None);
    let guided = run(Some(GuideParams::default().gain));
    println!(
        "synthetic, head turning ±6°, scale ±8 %: robust {:.2} px, guided {:.2} px, detector alone {:.2} px \
         (bias {BIAS:?}, noise ±{NOISE}); detections used {}, rejected {}, missing {}",
        robust.tracked, guided.tracked, guided.detector, guided.used, guided.rejected, guided.missing
    );
    assert_eq!(robust.used, 0);
    assert_eq!(guided.rejected, WRONG.len(), "the two frames on another face are ignored");
    assert_eq!(guided.reacquired, 0, "guided tracking never drifts here");
    assert_eq!(guided.missing, (1..N).filter(|i| i % 17 == 5).count());
    assert_eq!(guided.used + guided.rejected + guided.missing, N - 1);
    // The detector's bias is taken out by the first frame's offset; its noise is
    // partly smoothed by the NCC motion.
    assert!(guided.tracked < 0.6 * guided.detector, "guided {:.2} vs detector {:.2}", guided.tracked, guided.detector);
    assert!(guided.tracked < 0.5 * robust.tracked, "guided {:.2} vs robust {:.2}", guided.tracked, robust.tracked);
}

#[test]
fn gain_zero_is_robust_and_stabilized_refuses_guidance() {
    assert_eq!(run(Some(0.0)).tracked, run(None).tracked);
    let face = SynthFace::new(W, W, 5);
    let mut buf = vec![0u8; W * W * 4];
    let pts = face.render(&face.schedule(ScheduleKind::Talking, 2)[0], &mut buf);
    let params = TrackerParams { mode: TrackMode::Stabilized, ..TrackerParams::default() };
    let mut t = Tracker::new(RgbaView::new("f", &buf, W, W).unwrap(), &pts, params).unwrap();
    assert!(t.set_guide(GuideParams::default(), Some(&pts)).is_err());
}

/// Rigid landmarks of the synthetic face (eye corners, nose, forehead, temples),
/// relative to the mouth's centre, before the head's motion.
const RIGID: [(f32, f32); 8] = [
    (-60.0, -85.0),
    (-25.0, -85.0),
    (25.0, -85.0),
    (60.0, -85.0),
    (0.0, -45.0),
    (0.0, -120.0),
    (-80.0, -60.0),
    (80.0, -60.0),
];

#[test]
fn head_from_rigid_landmarks_leaves_only_the_mouths_own_motion() {
    let face = SynthFace::new(W, W, 5);
    let poses = face.schedule(ScheduleKind::Talking, N);
    let centre = face.points(&poses[0])[talkface::P::P9_15];
    let rigid = |sim: &Similarity, noise: &mut Noise| -> Vec<Pt> {
        RIGID
            .iter()
            .map(|&(x, y)| {
                let p = sim.apply(Pt::new(centre.x + x, centre.y + y));
                Pt::new(p.x + 0.5 * noise.next(), p.y + 0.5 * noise.next())
            })
            .collect()
    };
    let mut scratch = Vec::new();
    let mut buf = vec![0u8; W * W * 4];
    let mut noise = Noise(0x2545_f491_4f6c_dd1d);
    let first = face.render_similar(&poses[0], &head(0, centre), &mut scratch, &mut buf);
    let params = TrackerParams { mode: TrackMode::Robust, ..TrackerParams::default() };
    let mut t = Tracker::new(RgbaView::new("f", &buf, W, W).unwrap(), &first, params).unwrap();
    t.set_guide(GuideParams::default(), detection(&first, 0, &mut noise).as_ref()).unwrap();
    assert!(t.set_guide_head(&rigid(&head(0, centre), &mut noise)).unwrap());
    let (mut with_head, mut without, mut head_err) = (Vec::new(), Vec::new(), Vec::new());
    let mut kept = 0;
    for (i, pose) in poses.iter().enumerate().skip(1) {
        let sim = head(i, centre);
        let truth = face.render_similar(pose, &sim, &mut scratch, &mut buf);
        // The mouth's own shape: the same pose with the reference frame's head.
        let own = head(0, centre).apply_points(&face.points(pose));
        let det = detection(&truth, i, &mut noise);
        let shift = if WRONG.contains(&i) { 80.0 } else { 0.0 };
        let lm: Option<Vec<Pt>> =
            det.map(|_| rigid(&sim, &mut noise).iter().map(|p| Pt::new(p.x + shift, p.y)).collect());
        let r = t.track_guided_head(RgbaView::new("f", &buf, W, W).unwrap(), det.as_ref(), lm.as_deref()).unwrap();
        kept += (!r.head_ok) as usize;
        for p in ALL {
            with_head.push(r.shape_points[p].dist(own[p]));
            without.push(r.points[p].dist(own[p]));
            head_err.push(r.head.apply(own[p]).dist(sim.apply(own[p])));
        }
    }
    let (w, wo, h) = (stats(&mut with_head).mean, stats(&mut without).mean, stats(&mut head_err).mean);
    println!("synthetic, head turning ±6°, scale ±8 %, shifting: the mouth's own shape off by {w:.2} px with the head undone, {wo:.2} px without; head {h:.2} px; {kept} frames kept the last head");
    // Missing frames and the two on another face keep the last head.
    assert_eq!(kept, (1..N).filter(|i| i % 17 == 5).count() + WRONG.len());
    assert!(w < 1.5, "shape error with the head undone {w:.2} px");
    assert!(w < 0.3 * wo, "with {w:.2} vs without {wo:.2} px");
}

#[test]
fn a_head_needs_usable_reference_landmarks_and_not_stabilized() {
    let face = SynthFace::new(W, W, 5);
    let mut buf = vec![0u8; W * W * 4];
    let pts = face.render(&face.schedule(ScheduleKind::Talking, 2)[0], &mut buf);
    let robust = TrackerParams { mode: TrackMode::Robust, ..TrackerParams::default() };
    let mut t = Tracker::new(RgbaView::new("f", &buf, W, W).unwrap(), &pts, robust).unwrap();
    assert!(!t.set_guide_head(&[]).unwrap());
    assert!(!t.set_guide_head(&[Pt::new(f32::NAN, 1.0); 8]).unwrap());
    // Without a head the guided result is the plain one.
    let r = t.track_guided_head(RgbaView::new("f", &buf, W, W).unwrap(), None, None).unwrap();
    assert_eq!(r.head, Similarity::IDENTITY);
    assert_eq!(r.shape_points, r.points);
    let stab = TrackerParams { mode: TrackMode::Stabilized, ..TrackerParams::default() };
    let mut s = Tracker::new(RgbaView::new("f", &buf, W, W).unwrap(), &pts, stab).unwrap();
    assert!(s.set_guide_head(&[Pt::new(1.0, 1.0), Pt::new(50.0, 1.0), Pt::new(20.0, 40.0)]).is_err());
}
