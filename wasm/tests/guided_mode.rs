//! `TrackMode::Guided` is Robust tracking with a guide from the start: with the same detections
//! it gives exactly what Robust with `Tracker::set_guide` gives, frame by frame, with and without
//! a detection on the first frame and with frames that have none.

use talkface::guide::{GuideParams, GuideUse};
use talkface::points::MouthPoints;
use talkface::synth::{ScheduleKind, SynthFace};
use talkface::tracker::{TrackMode, TrackedFrame, Tracker, TrackerParams};
use talkface::{Pt, RgbaView};

const SIZE: usize = 320;
const FRAMES: usize = 24;

fn view(f: &[u8]) -> RgbaView<'_> {
    RgbaView::new("frame", f, SIZE, SIZE).unwrap()
}

/// The tracked frames of one run; `set_guide` says whether (and with which first detection) to call it.
fn run(mode: TrackMode, set_guide: Option<bool>) -> Vec<TrackedFrame> {
    let face = SynthFace::new(SIZE, SIZE, 5);
    let poses = face.schedule(ScheduleKind::Talking, FRAMES);
    let mut frame = vec![0u8; SIZE * SIZE * 4];
    let first = face.render(&poses[0], &mut frame);
    let mut tracker =
        Tracker::new(view(&frame), &first, TrackerParams { mode, ..TrackerParams::default() }).expect("tracker");
    let shifted = |p: &MouthPoints| MouthPoints(p.0.map(|q| Pt::new(q.x + 0.6, q.y - 0.3)));
    if let Some(with_first) = set_guide {
        let d = with_first.then(|| shifted(&first));
        tracker.set_guide(GuideParams::default(), d.as_ref()).expect("set_guide");
    }
    let mut out = Vec::new();
    for (i, pose) in poses[1..].iter().enumerate() {
        let truth = face.render(pose, &mut frame);
        // Every fifth frame without a detection.
        let d = (i % 5 != 4).then(|| shifted(&truth));
        out.push(tracker.track_guided(view(&frame), d.as_ref()).expect("track"));
    }
    out
}

#[test]
fn guided_mode_is_robust_with_a_guide() {
    for with_first in [true, false] {
        let robust = run(TrackMode::Robust, Some(with_first));
        let guided = run(TrackMode::Guided, Some(with_first));
        assert_eq!(robust, guided, "with a first detection: {with_first}");
        assert!(guided.iter().filter(|t| t.guide == GuideUse::Used).count() >= FRAMES / 2);
    }
    // Without set_guide, Guided is Robust with a guide that has no first detection.
    assert_eq!(run(TrackMode::Guided, None), run(TrackMode::Robust, Some(false)));
    // And the guide does act: plain Robust differs.
    assert_ne!(run(TrackMode::Robust, None), run(TrackMode::Guided, None));
}
