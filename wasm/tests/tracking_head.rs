//! Head-motion compensation (Stabilized mode) on synthetic clips whose whole
//! face moves by a known similarity per frame (rotation up to ±8°, scale
//! 0.9–1.1, translation up to ~12 px), with exact truth.

mod common;

use talkface::frame::RgbaView;
use talkface::head_motion::Similarity;
use talkface::points::{MouthPoints, Pt, ALL};
use talkface::synth::{MouthPose, ScheduleKind, SynthFace};
use talkface::tracker::{TrackMode, Tracker, TrackerParams};

const W: usize = 400;
const N: usize = 70;

/// The head's similarity in frame `i` (identity at 0): ±8°, scale 0.9–1.1, sway 12 × 8 px.
fn head(i: usize, centre: Pt) -> Similarity {
    common::swaying_head(i, centre, 8.0, 0.1, (12.0, 8.0))
}

struct Clip {
    frames: Vec<Vec<u8>>,
    truth: Vec<MouthPoints>,
    /// Points without the head's motion.
    shape: Vec<MouthPoints>,
    sims: Vec<Similarity>,
}

fn clip(still_mouth: bool) -> Clip {
    let face = SynthFace::new(W, W, 5);
    let poses = if still_mouth { vec![MouthPose::default(); N] } else { face.schedule(ScheduleKind::OpenClose, N) };
    let centre = face.points(&MouthPose::default())[talkface::P::P9_15];
    let mut scratch = Vec::new();
    let mut c = Clip { frames: Vec::new(), truth: Vec::new(), shape: Vec::new(), sims: Vec::new() };
    for (i, p) in poses.iter().enumerate() {
        let s = head(i, centre);
        let mut buf = vec![0u8; W * W * 4];
        let pts = face.render_similar(p, &s, &mut scratch, &mut buf);
        c.frames.push(buf);
        c.truth.push(pts);
        c.shape.push(face.points(p));
        c.sims.push(s);
    }
    c
}

struct Run {
    points: Vec<MouthPoints>,
    shape: Vec<MouthPoints>,
    heads: Vec<Similarity>,
}

fn track(c: &Clip, mode: TrackMode) -> Run {
    let params = TrackerParams { mode, ..TrackerParams::default() };
    let mut t = Tracker::new(v(&c.frames[0]), &c.truth[0], params).unwrap();
    let mut r = Run { points: vec![c.truth[0]], shape: vec![c.truth[0]], heads: vec![Similarity::IDENTITY] };
    for f in &c.frames[1..] {
        let o = t.track(v(f)).unwrap();
        r.points.push(o.points);
        r.shape.push(o.shape_points);
        r.heads.push(o.head);
    }
    r
}

fn v(b: &[u8]) -> RgbaView<'_> {
    let n = ((b.len() / 4) as f64).sqrt() as usize;
    RgbaView::new("f", b, n, n).unwrap()
}

fn mean_err(a: &[MouthPoints], b: &[MouthPoints]) -> f32 {
    let mut s = 0.0;
    for (x, y) in a.iter().zip(b) {
        for p in ALL {
            s += x[p].dist(y[p]);
        }
    }
    s / (a.len() * ALL.len()) as f32
}

/// (a) The estimated similarity matches the truth: mapped mouth points within
/// 0.3 px (max over frames and points), scale within 0.003, angle within 0.15°
/// (measured 0.06 px, 0.0004, 0.03°).
#[test]
fn head_similarity_matches_truth() {
    let c = clip(false);
    let r = track(&c, TrackMode::Stabilized);
    let (mut worst_px, mut worst_s, mut worst_a) = (0.0f32, 0.0f32, 0.0f32);
    for (i, (e, t)) in r.heads.iter().zip(&c.sims).enumerate() {
        for p in ALL {
            let q = c.shape[0][p];
            let d = e.apply(q).dist(t.apply(q));
            worst_px = worst_px.max(d);
            assert!(d <= 0.3, "frame {i}: head maps {} {d:.2} px off ({e:?} vs {t:?})", p.name());
        }
        worst_s = worst_s.max((e.scale() - t.scale()).abs());
        worst_a = worst_a.max((e.angle() - t.angle()).abs().to_degrees());
    }
    println!("head: worst {worst_px:.2} px, scale {worst_s:.4}, angle {worst_a:.3}°");
    assert!(worst_s <= 0.003, "scale off by {worst_s}");
    assert!(worst_a <= 0.15, "angle off by {worst_a}°");
}

/// (b) A still mouth on a moving head: the shape points' mouth width and
/// height stay at the first frame's (Robust's image points change with the
/// head's scale, by up to 10 %).
#[test]
fn still_mouth_on_moving_head_stays_still() {
    let c = clip(true);
    let (mw, mh) = (c.truth[0].mw0(), c.truth[0].mh0());
    let dev =
        |pts: &[MouthPoints]| pts.iter().map(|m| (m.mw0() - mw).abs().max((m.mh0() - mh).abs())).fold(0.0f32, f32::max);
    let s = track(&c, TrackMode::Stabilized);
    let r = track(&c, TrackMode::Robust);
    let (ds, dr) = (dev(&s.shape), dev(&r.shape));
    println!("MW0 {mw:.1}, MH0 {mh:.1}: max deviation stabilized {ds:.2} px, robust {dr:.2} px");
    assert!(ds <= 1.0, "stabilized shape points moved: MW0/MH0 off by {ds:.2} px");
    assert!(ds < 0.3 * dr, "stabilized {ds:.2} not well below robust {dr:.2}");
    // The shape points are the first frame's, the image points follow the head.
    let e = mean_err(&s.shape, &vec![c.truth[0]; N]);
    assert!(e <= 1.0, "shape points drift by {e:.2} px on average");
}

/// (c) On the moving clip Stabilized tracks the image points better than Robust.
#[test]
fn stabilized_beats_robust_on_moving_head() {
    let c = clip(false);
    let s = track(&c, TrackMode::Stabilized);
    let r = track(&c, TrackMode::Robust);
    let (es, er) = (mean_err(&s.points, &c.truth), mean_err(&r.points, &c.truth));
    let shape = mean_err(&s.shape, &c.shape);
    println!("mean error: stabilized {es:.2} px (shape {shape:.2}), robust {er:.2} px");
    assert!(es < er, "stabilized {es:.2} px not better than robust {er:.2} px");
    assert!(es <= 2.5, "stabilized mean error {es:.2} px");
}

/// Stabilized on a still head: the head stays the identity (within 0.2 px
/// at every mouth point) and the points are as good as Robust's.
#[test]
fn still_head_is_identity() {
    let face = SynthFace::new(320, 320, 9);
    let poses = face.schedule(ScheduleKind::OpenClose, 30);
    let mut frames = Vec::new();
    let mut pts = Vec::new();
    for p in &poses {
        let mut b = vec![0u8; 320 * 320 * 4];
        pts.push(face.render(p, &mut b));
        frames.push(b);
    }
    let params = |mode| TrackerParams { mode, ..TrackerParams::default() };
    let mut s = Tracker::new(v(&frames[0]), &pts[0], params(TrackMode::Stabilized)).unwrap();
    let mut r = Tracker::new(v(&frames[0]), &pts[0], params(TrackMode::Robust)).unwrap();
    let (mut ps, mut pr) = (vec![pts[0]], vec![pts[0]]);
    for f in &frames[1..] {
        let a = s.track(v(f)).unwrap();
        let h = a.head;
        for p in ALL {
            let q = pts[0][p];
            assert!(h.apply(q).dist(q) < 0.2, "head moved {} by {:.2} px: {h:?}", p.name(), h.apply(q).dist(q));
        }
        ps.push(a.points);
        pr.push(r.track(v(f)).unwrap().points);
    }
    let (es, er) = (mean_err(&ps, &pts), mean_err(&pr, &pts));
    println!("still head: stabilized {es:.2} px, robust {er:.2} px");
    assert!(es <= er + 0.2, "stabilized {es:.2} px vs robust {er:.2} px on a still head");
}

/// Garbage frames (flat, noise) never panic and keep finite results.
#[test]
fn stabilized_survives_garbage() {
    let face = SynthFace::new(200, 200, 3);
    let mut b = vec![0u8; 200 * 200 * 4];
    let pts = face.render(&MouthPose::default(), &mut b);
    let params = TrackerParams { mode: TrackMode::Stabilized, ..TrackerParams::default() };
    let mut t = Tracker::new(RgbaView::new("f", &b, 200, 200).unwrap(), &pts, params).unwrap();
    let flat = vec![128u8; 200 * 200 * 4];
    let noise: Vec<u8> = (0..200 * 200 * 4).map(|i| ((i as u64 * 2654435761) >> 7) as u8).collect();
    for f in [&flat, &noise, &b, &flat] {
        let r = t.track(RgbaView::new("f", f, 200, 200).unwrap()).unwrap();
        assert!(r.points.0.iter().chain(r.shape_points.0.iter()).all(|p| p.is_finite()));
        assert!(r.head.is_finite());
    }
}
