//! The expressive synthetic clip with exact truth (`talkface::synth::turn`): the head turns ±20°
//! and bobs by a quarter of the face's height within 2 s while the mouth talks. A simulated
//! detector reports the truth with a constant bias, seeded noise, missed frames and a few wild
//! frames; guided tracking must stay on the mouth (mean ≤ 1.5 px, no frame above 0.25 MW0), and
//! re-acquire it when NCC has lost it.

mod common;
use common::Noise;

use talkface::confidence::LOW;
use talkface::frame::RgbaView;
use talkface::guide::{GuideParams, GuideUse};
use talkface::points::{MouthPoints, Pt};
use talkface::synth::turn::{expressive, HeadTurn, TurnFrame};
use talkface::synth::SynthFace;
use talkface::tracker::{TrackMode, TrackedFrame, Tracker, TrackerParams};

const W: usize = 400;
const N: usize = 150;
const FPS: f32 = 30.0;
/// The simulated detector: noise amplitude (px, uniform in ±NOISE per axis), constant bias.
const NOISE: f32 = 0.8;
const BIAS: (f32, f32) = (1.5, -1.0);

/// What the detector does on a frame.
#[derive(Clone, Copy, PartialEq)]
enum Det {
    Good,
    Missed,
    /// Another mouth-shaped thing `dx` px to the side (a one-frame jump).
    Elsewhere(f32),
    /// Points scattered around the mouth.
    Scattered,
}

fn detect(truth: &MouthPoints, what: Det, noise: &mut Noise) -> Option<MouthPoints> {
    let mut d = *truth;
    let (shift, scatter) = match what {
        Det::Missed => return None,
        Det::Good => (0.0, 0.0),
        Det::Elsewhere(dx) => (dx, 0.0),
        Det::Scattered => (0.0, 30.0),
    };
    for p in d.0.iter_mut() {
        *p = Pt::new(
            p.x + BIAS.0 + shift + NOISE * noise.next() + scatter * noise.next(),
            p.y + BIAS.1 + NOISE * noise.next() + scatter * noise.next(),
        );
    }
    Some(d)
}

/// Runs a tracker over `clip`; `det(i)` says what the detector does on frame i (None: no guide);
/// `extra(i)` is a head shift added to the clip's. Returns each frame's result and truth.
fn run(
    clip: &[TurnFrame],
    det: Option<&dyn Fn(usize) -> Det>,
    extra: &dyn Fn(usize) -> (f32, f32),
) -> Vec<(TrackedFrame, MouthPoints)> {
    let face = SynthFace::new(W, W, 5);
    let (mut scratch, mut buf) = (Vec::new(), vec![0u8; W * W * 4]);
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let render = |i: usize, scratch: &mut Vec<u8>, buf: &mut Vec<u8>| {
        let f = clip[i];
        let (ex, ey) = extra(i);
        let head = HeadTurn { shift: (f.head.shift.0 + ex, f.head.shift.1 + ey), ..f.head };
        face.render_turned(&f.pose, &head, scratch, buf)
    };
    let first = render(0, &mut scratch, &mut buf);
    let params = TrackerParams { mode: TrackMode::Robust, ..TrackerParams::default() };
    let mut t = Tracker::new(RgbaView::new("f", &buf, W, W).unwrap(), &first, params).unwrap();
    if let Some(det) = det {
        let d0 = detect(&first, det(0), &mut noise);
        t.set_guide(GuideParams::default(), d0.as_ref()).unwrap();
    }
    let mut out = Vec::new();
    for i in 1..clip.len() {
        let truth = render(i, &mut scratch, &mut buf);
        let d = det.and_then(|det| detect(&truth, det(i), &mut noise));
        let r = t.track_guided(RgbaView::new("f", &buf, W, W).unwrap(), d.as_ref()).unwrap();
        out.push((r, truth));
    }
    out
}

/// Mean distance of the 26 points from the truth.
fn error(t: &TrackedFrame, truth: &MouthPoints) -> f32 {
    t.points.0.iter().zip(truth.0.iter()).map(|(a, b)| a.dist(*b)).sum::<f32>() / 26.0
}

fn clip() -> (Vec<TurnFrame>, f32) {
    let face = SynthFace::new(W, W, 5);
    (expressive(&face, N, FPS), face.mouth_width())
}

/// Missed frames, two jumps to another mouth-shaped thing, two scattered detections.
fn noisy_detector(i: usize) -> Det {
    match i {
        _ if i % 23 == 7 => Det::Missed,
        41 | 117 => Det::Elsewhere(if i == 41 { 70.0 } else { -55.0 }),
        66 | 100 => Det::Scattered,
        _ => Det::Good,
    }
}

#[test]
fn guided_tracking_follows_a_turning_bobbing_talking_head() {
    let (clip, mw) = clip();
    let guided = run(&clip, Some(&noisy_detector), &|_| (0.0, 0.0));
    let robust = run(&clip, None, &|_| (0.0, 0.0));
    let errs = |r: &[(TrackedFrame, MouthPoints)]| r.iter().map(|(t, p)| error(t, p)).collect::<Vec<_>>();
    let (g, rb) = (errs(&guided), errs(&robust));
    let mean = |e: &[f32]| e.iter().sum::<f32>() / e.len() as f32;
    let max = |e: &[f32]| e.iter().cloned().fold(0.0, f32::max);
    let count = |u: GuideUse| guided.iter().filter(|(t, _)| t.guide == u).count();
    println!(
        "expressive synthetic (±20° yaw, bob ¼ face height, MW0 {mw:.0} px, {} frames): guided mean {:.2} px, \
         worst frame {:.2} px; robust mean {:.2} px, worst frame {:.2} px; used {}, rejected {}, missing {}, \
         reacquired {}",
        N - 1,
        mean(&g),
        max(&g),
        mean(&rb),
        max(&rb),
        count(GuideUse::Used),
        count(GuideUse::Rejected),
        count(GuideUse::Missing),
        count(GuideUse::Reacquired),
    );
    let low: Vec<usize> =
        guided.iter().enumerate().filter(|(_, (t, _))| t.confidence < LOW).map(|(i, _)| i + 1).collect();
    println!("low-confidence frames: {low:?}");
    assert!(mean(&g) <= 1.5, "guided mean {:.2} px", mean(&g));
    assert!(max(&g) <= 0.25 * mw, "guided worst frame {:.2} px", max(&g));
    // Robust alone, on the same clip, is worse: the documentation of why the detector anchors.
    assert!(mean(&rb) > 2.0 * mean(&g), "robust {:.2} vs guided {:.2}", mean(&rb), mean(&g));
    assert_eq!(count(GuideUse::Rejected), 4, "the two jumps and the two scattered detections");
    assert_eq!(count(GuideUse::Missing), (1..N).filter(|i| i % 23 == 7).count());
    // Every frame the detector anchored is confident; every other one is low.
    for (t, _) in &guided {
        assert_eq!(t.confidence >= LOW, matches!(t.guide, GuideUse::Used | GuideUse::Reacquired), "{t:?}");
    }
}

/// NCC loses the mouth: the head jumps by 0.8 MW0 sideways and 0.3 MW0 down in one frame (beyond
/// the head search's reach) while the detector is absent, then jumps again by 1.4 MW0 while it is
/// present.
#[test]
fn a_drifted_track_is_low_and_reacquired_when_the_detector_returns() {
    let (clip, mw) = clip();
    let (gone, back, jump_back) = (40usize..56, 56usize, 100usize);
    let jump = (0.8 * mw, 0.3 * mw);
    let extra = |i: usize| match i {
        _ if i >= jump_back => (-0.6 * mw, 0.35 * mw),
        _ if i >= gone.start => jump,
        _ => (0.0, 0.0),
    };
    let det = |i: usize| if gone.contains(&i) { Det::Missed } else { Det::Good };
    let r = run(&clip, Some(&det), &extra);
    let at = |i: usize| &r[i - 1];
    let e = |i: usize| error(&at(i).0, &at(i).1);
    let drifted: Vec<usize> = gone.clone().filter(|&i| e(i) > 0.25 * mw).collect();
    println!(
        "drift: frames {gone:?} lost (errors {:.1}…{:.1} px, confidence ≤ {:.2}); back at {back}: {:?}, error {:.2} px; \
         head jumps again at {jump_back}: {:?} then {:?}, errors {:.2}, {:.2} px",
        gone.clone().map(e).fold(f32::MAX, f32::min),
        gone.clone().map(e).fold(0.0, f32::max),
        gone.clone().map(|i| at(i).0.confidence).fold(0.0, f32::max),
        at(back).0.guide,
        e(back),
        at(jump_back).0.guide,
        at(jump_back + 1).0.guide,
        e(jump_back),
        e(jump_back + 1),
    );
    assert!(drifted.len() >= gone.len() - 1, "NCC alone does lose the mouth here: {drifted:?}");
    assert!(gone.clone().all(|i| at(i).0.confidence < LOW), "low while the detector is absent");
    // The first detection after the stretch re-acquires at once.
    assert_eq!(at(back).0.guide, GuideUse::Reacquired);
    assert!(at(back).0.confidence >= LOW);
    for i in back..jump_back {
        assert!(e(i) < 0.05 * mw, "frame {i}: {:.2} px after re-acquiring", e(i));
    }
    // A jump while the detector is present: its first far detection looks like the detector's
    // own jump (rejected), the next one confirms it: re-acquired within one frame.
    assert!([at(jump_back).0.guide, at(jump_back + 1).0.guide].contains(&GuideUse::Reacquired));
    for i in [jump_back, jump_back + 1] {
        let t = &at(i).0;
        assert_eq!(t.confidence < LOW, t.guide == GuideUse::Rejected, "frame {i}: {:?} {}", t.guide, t.confidence);
    }
    for i in jump_back + 2..N {
        assert!(e(i) < 0.05 * mw, "frame {i}: {:.2} px after the second re-acquisition", e(i));
    }
}

/// A key frame (any frame's image and points as the reference) starts a tracker that runs forward
/// or backward from it: frames come in any order.
#[test]
fn a_key_frame_tracks_backward_and_forward() {
    let (clip, mw) = clip();
    let face = SynthFace::new(W, W, 5);
    let (mut scratch, mut buf) = (Vec::new(), vec![0u8; W * W * 4]);
    let mut noise = Noise(0x2545_f491_4f6c_dd1d);
    let key = 60;
    for order in [(0..key).rev().collect::<Vec<_>>(), (key + 1..key + 40).collect()] {
        let truth = face.render_turned(&clip[key].pose, &clip[key].head, &mut scratch, &mut buf);
        let params = TrackerParams { mode: TrackMode::Guided, ..TrackerParams::default() };
        let mut t = Tracker::new(RgbaView::new("key", &buf, W, W).unwrap(), &truth, params).unwrap();
        let d = detect(&truth, Det::Good, &mut noise);
        t.set_guide(GuideParams::default(), d.as_ref()).unwrap();
        let mut worst = 0.0f32;
        for &i in &order {
            let truth = face.render_turned(&clip[i].pose, &clip[i].head, &mut scratch, &mut buf);
            let d = detect(&truth, Det::Good, &mut noise);
            let r = t.track_guided(RgbaView::new("f", &buf, W, W).unwrap(), d.as_ref()).unwrap();
            worst = worst.max(error(&r, &truth));
            assert!(r.confidence >= LOW, "frame {i}: confidence {}", r.confidence);
        }
        println!("key frame {key}, {} frames from it: worst frame {worst:.2} px", order.len());
        assert!(worst < 0.05 * mw, "worst {worst:.2} px");
    }
}
