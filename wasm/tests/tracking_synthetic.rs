//! Tracking on synthetic clips with exact ground truth (`talkface::synth`).

mod common;

use common::{stats, Stats};
use talkface::frame::RgbaView;
use talkface::mouth_state::MouthState;
use talkface::points::{MouthPoints, Pt, ALL};
use talkface::synth::{MouthPose, ScheduleKind, SynthFace};
use talkface::tracker::{TrackMode, TrackedFrame, Tracker, TrackerParams};
use talkface::CoreError;

const W: usize = 512;
const H: usize = 512;
const N: usize = 120;

struct Run {
    poses: Vec<MouthPose>,
    truth: Vec<MouthPoints>,
    tracked: Vec<TrackedFrame>,
    err: Stats,
    mw0: f32,
}

fn run(kind: ScheduleKind, mode: TrackMode) -> Run {
    let face = SynthFace::new(W, H, 11);
    let poses = face.schedule(kind, N);
    let mut buf = vec![0u8; W * H * 4];
    let first = face.render(&poses[0], &mut buf);
    let params = TrackerParams { mode, ..TrackerParams::default() };
    let mut t = Tracker::new(RgbaView::new("f", &buf, W, H).unwrap(), &first, params).unwrap();
    let mut truth = vec![first];
    let mut tracked = Vec::new();
    let mut errs = Vec::new();
    for pose in &poses[1..] {
        let gt = face.render(pose, &mut buf);
        let r = t.track(RgbaView::new("f", &buf, W, H).unwrap()).unwrap();
        for p in ALL {
            errs.push(r.points[p].dist(gt[p]));
        }
        truth.push(gt);
        tracked.push(r);
    }
    Run { poses, truth, tracked, err: stats(&mut errs), mw0: face.mouth_width() }
}

/// The state the schedule implies: opening while the gap grows, closing
/// while it shrinks, kept while it holds (the first frame is opening, §3.3.2).
fn implied_states(poses: &[MouthPose]) -> Vec<MouthState> {
    let mut s = MouthState::Opening;
    let mut out = vec![s];
    for w in poses.windows(2) {
        if w[1].open > w[0].open + 1e-3 {
            s = MouthState::Opening;
        } else if w[1].open < w[0].open - 1e-3 {
            s = MouthState::Closing;
        }
        out.push(s);
    }
    out
}

#[test]
fn synthetic_accuracy_per_mode() {
    // Bounds: measured × ~1.5 (numbers printed below), for the modes that follow the clip.
    type Case = (ScheduleKind, TrackMode, Option<(f32, f32)>);
    let cases: [Case; 6] = [
        (ScheduleKind::OpenClose, TrackMode::Robust, Some((BOUND_STILL_MEAN, BOUND_STILL_MAX))),
        (ScheduleKind::OpenCloseMoving, TrackMode::Robust, Some((BOUND_MOVING_MEAN, BOUND_MOVING_MAX))),
        (ScheduleKind::OpenClose, TrackMode::Thesis, None),
        (ScheduleKind::OpenCloseMoving, TrackMode::Thesis, None),
        (ScheduleKind::OpenClose, TrackMode::FixedWindow, None),
        (ScheduleKind::OpenCloseMoving, TrackMode::FixedWindow, None),
    ];
    let mut means = Vec::new();
    for (kind, mode, bound) in cases {
        let r = run(kind, mode);
        means.push((kind, mode, r.err.mean));
        println!(
            "synthetic {kind:?} {mode:?}: mean {:.2} p95 {:.2} max {:.2} px over 26 points × {} frames (MW0 {:.0})",
            r.err.mean,
            r.err.p95,
            r.err.max,
            N - 1,
            r.mw0
        );
        if std::env::var("TRACK_POINTS").is_ok() {
            let mut per = vec![(0.0f32, 0.0f32); 26];
            for (k, t) in r.tracked.iter().enumerate() {
                for p in ALL {
                    let d = t.points[p];
                    let g = r.truth[k + 1][p];
                    let e = if std::env::var("TRACK_AXIS").as_deref() == Ok("x") {
                        (d.x - g.x).abs()
                    } else if std::env::var("TRACK_AXIS").as_deref() == Ok("y") {
                        (d.y - g.y).abs()
                    } else {
                        d.dist(g)
                    };
                    per[p.index()].0 += e / (N - 1) as f32;
                    per[p.index()].1 = per[p.index()].1.max(e);
                }
            }
            let s: Vec<String> =
                ALL.iter().map(|p| format!("{}:{:.1}/{:.0}", p.name(), per[p.index()].0, per[p.index()].1)).collect();
            println!("  per point mean/max: {}", s.join(" "));
        }
        if let Some((mean, max)) = bound {
            assert!(r.err.mean <= mean, "{kind:?} {mode:?}: mean error {:.2} > {mean}", r.err.mean);
            assert!(r.err.max <= max, "{kind:?} {mode:?}: worst error {:.2} > {max}", r.err.max);
        }
    }
    // Robust must beat the thesis and the baseline on both clips.
    for kind in [ScheduleKind::OpenClose, ScheduleKind::OpenCloseMoving] {
        let of = |m: TrackMode| means.iter().find(|(k, mm, _)| *k == kind && *mm == m).map(|x| x.2).unwrap();
        assert!(
            of(TrackMode::Robust) < of(TrackMode::Thesis) && of(TrackMode::Robust) < of(TrackMode::FixedWindow),
            "{kind:?}: {means:?}"
        );
    }
}

// Measured: still 2.06 / 17.5, moving 2.19 / 17.7 (mean / max px).
const BOUND_STILL_MEAN: f32 = 3.1;
const BOUND_STILL_MAX: f32 = 26.0;
const BOUND_MOVING_MEAN: f32 = 3.3;
const BOUND_MOVING_MAX: f32 = 26.0;

#[test]
fn synthetic_states_and_closed_flags() {
    for kind in [ScheduleKind::OpenClose, ScheduleKind::OpenCloseMoving] {
        let r = run(kind, TrackMode::Robust);
        let implied = implied_states(&r.poses);
        // Alg. 3.1 switches on the second changed frame after a turn: at the
        // first one, hDiff and pre_hDiff have opposite signs and wDiff is 0
        // (constant width), so no rule fires and the old state is kept. A
        // difference is allowed while at most one changed frame has passed
        // since the schedule turned.
        let mut lagged = Vec::new();
        for (k, t) in r.tracked.iter().enumerate() {
            let i = k + 1;
            if t.state == implied[i] {
                continue;
            }
            let turn = (1..=i).rev().find(|&j| implied[j] != implied[j - 1]).unwrap_or(0);
            let changed_since = r.tracked[turn.max(1) - 1..i].iter().filter(|f| f.changed).count();
            assert!(turn > 0 && changed_since <= 1, "{kind:?} frame {i}: state {:?}, schedule {:?} ({changed_since} changed frames since the turn at {turn})", t.state, implied[i]);
            lagged.push(i);
        }
        let turns = (1..N).filter(|&j| implied[j] != implied[j - 1]).count();
        println!("{kind:?}: {turns} turns; state lags the schedule at frames {lagged:?}");
        assert!(lagged.len() <= 2 * turns, "{kind:?}: lag at more frames than the turns explain");
        // Closed-mouth flags: S3 on every closed frame, no flag on clearly open ones.
        for (k, t) in r.tracked.iter().enumerate() {
            let i = k + 1;
            let open = r.poses[i].open;
            if open == 0.0 {
                assert!(t.closed[2], "{kind:?} frame {i}: closed mouth without S3 ({:?})", t.closed);
            }
            if open > 0.25 * r.mw0 {
                assert_eq!(t.closed, [false; 3], "{kind:?} frame {i}: open by {open:.0} px but flagged closed");
            }
        }
        let closed_frames = r.poses.iter().filter(|p| p.open == 0.0).count();
        let with_all =
            r.tracked.iter().zip(&r.poses[1..]).filter(|(t, p)| p.open == 0.0 && t.closed == [true; 3]).count();
        println!("{kind:?}: {closed_frames} closed frames, {with_all} of them with S1, S2 and S3");
    }
}

#[test]
fn same_frame_again_returns_the_same_points() {
    let face = SynthFace::new(W, H, 5);
    let mut buf = vec![0u8; W * H * 4];
    let pose = MouthPose { open: 6.0, width_scale: 1.0, offset: (0.3, -0.2) };
    let pts = face.render(&pose, &mut buf);
    for mode in [TrackMode::FixedWindow, TrackMode::Thesis, TrackMode::Robust] {
        let params = TrackerParams { mode, ..TrackerParams::default() };
        let mut t = Tracker::new(RgbaView::new("f", &buf, W, H).unwrap(), &pts, params).unwrap();
        for _ in 0..3 {
            let r = t.track(RgbaView::new("f", &buf, W, H).unwrap()).unwrap();
            for p in ALL {
                assert!(r.points[p].dist(pts[p]) <= 0.01, "{mode:?} {}: {:?} vs {:?}", p.name(), r.points[p], pts[p]);
            }
        }
    }
}

#[test]
fn other_frame_size_is_an_error_and_odd_points_do_not_panic() {
    let face = SynthFace::new(W, H, 5);
    let mut buf = vec![0u8; W * H * 4];
    let pts = face.render(&MouthPose::default(), &mut buf);
    let mut t = Tracker::new(RgbaView::new("f", &buf, W, H).unwrap(), &pts, TrackerParams::default()).unwrap();
    let small = vec![0u8; 256 * 256 * 4];
    let e = t.track(RgbaView::new("f", &small, 256, 256).unwrap()).unwrap_err();
    assert_eq!(e, CoreError::FrameSizeChanged { expected: (W, H), actual: (256, 256) });
    // Points at and beyond the border, in every mode: finite results, no panic.
    for mode in [TrackMode::FixedWindow, TrackMode::Thesis, TrackMode::Robust] {
        let mut odd = pts.translated(-pts[talkface::P::P8_4].x - 10.0, 0.0);
        odd[talkface::P::P2_1] = Pt::new(250.0, 600.0);
        odd[talkface::P::P10_7] = Pt::new(-40.0, -50.0);
        let params = TrackerParams { mode, ..TrackerParams::default() };
        let mut t = Tracker::new(RgbaView::new("f", &buf, W, H).unwrap(), &odd, params).unwrap();
        for _ in 0..3 {
            let r = t.track(RgbaView::new("f", &buf, W, H).unwrap()).unwrap();
            assert!(r.points.0.iter().all(|p| p.is_finite()), "{mode:?}");
        }
        let tiny = vec![128u8; 4 * 4 * 4];
        let mut t = Tracker::new(RgbaView::new("f", &tiny, 4, 4).unwrap(), &pts, params).unwrap();
        let r = t.track(RgbaView::new("f", &tiny, 4, 4).unwrap()).unwrap();
        assert!(r.points.0.iter().all(|p| p.is_finite()));
    }
    let mut bad = pts;
    bad[talkface::P::P8_1].x = f32::NAN;
    assert!(Tracker::new(RgbaView::new("f", &buf, W, H).unwrap(), &bad, TrackerParams::default()).is_err());
}
