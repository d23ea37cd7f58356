//! Tracking on the real video models against MediaPipe reference points.
//! Ignored unless asked for (`--include-ignored`): they need ../../shared/fixtures and ffmpeg.

mod common;

use common::{fixtures, load_reference, stats, Frames, Stats};
use talkface::frame::RgbaView;
use talkface::head_motion::Similarity;
use talkface::tracker::{RobustOptions, TrackMode, Tracker, TrackerParams};
use talkface::{Pt, P};

const CLIPS: [&str; 3] = ["d18", "d10", "d3"];
const MODES: [(TrackMode, &str); 4] = [
    (TrackMode::FixedWindow, "fixed"),
    (TrackMode::Thesis, "thesis"),
    (TrackMode::Robust, "robust"),
    (TrackMode::Stabilized, "stabilized"),
];

/// Tracks a clip in one mode; errors over the reference's named points.
fn run(dir: &std::path::Path, clip: &str, mode: TrackMode) -> Stats {
    run_with(dir, clip, TrackerParams { mode, ..TrackerParams::default() })
}

/// Tracks a clip with `params`; errors over the reference's named points. With TRACK_DUMP=dir,
/// TRACK_DEBUG, TRACK_POINTS: pictures, per-frame and per-point errors.
fn run_with(dir: &std::path::Path, clip: &str, params: TrackerParams) -> Stats {
    let mode = params.mode;
    let reference = load_reference(&dir.join(format!("reference/{clip}.json")));
    let (w, h) = (reference.width, reference.height);
    let mut frames = Frames::open(&dir.join(format!("video-models/{clip}.mp4")), w, h).expect("ffmpeg starts");
    let first = frames.next_frame().expect("a first frame").to_vec();
    let start = reference.filled(0).expect("frame 0 has a face");
    let mut tracker = Tracker::new(RgbaView::new("frame", &first, w, h).unwrap(), &start, params).unwrap();
    if let (Ok(dir), TrackMode::Stabilized) = (std::env::var("TRACK_DUMP"), mode) {
        // The head patches picked on the first frame.
        let hm = talkface::head_motion::HeadMotion::new(&RgbaView::new("frame", &first, w, h).unwrap(), &start);
        println!("{clip}: {} head patches, half side {}", hm.anchors().len(), hm.patch_half());
        dump(&format!("{dir}/{clip}-patches.ppm"), &first, w, h, &start, hm.anchors());
    }
    let mut errs = Vec::new();
    let mut per_point = vec![0.0f32; reference.names.len()];
    let mut i = 1;
    let per_frame = std::env::var("TRACK_DEBUG").is_ok();
    // The head estimate against the similarity of the reference's rigid
    // anchors (nose tip, outer eye corners), at the first frame's mouth centre.
    let anchors = common::load_anchors(&dir.join(format!("reference/{clip}.json")));
    let centre = Pt::new((start[P::P8_4].x + start[P::P8_3].x) * 0.5, (start[P::P8_1].y + start[P::P8_2].y) * 0.5);
    let (mut head_errs, mut head_moves) = (Vec::new(), Vec::new());
    while let Some(buf) = frames.next_frame() {
        let t = tracker.track(RgbaView::new("frame", buf, w, h).unwrap()).unwrap();
        let t_head = t.head;
        if let (Some(Some(a0)), Some(Some(ai)), TrackMode::Stabilized) = (anchors.first(), anchors.get(i), mode) {
            let ones = vec![1.0; a0.len()];
            if let Some(s) = Similarity::fit(a0, ai, &ones) {
                head_errs.push(s.apply(centre).dist(t_head.apply(centre)));
                head_moves.push(s.apply(centre).dist(centre));
            }
        }
        if let Some(Some(truth)) = reference.frames.get(i) {
            let mut fe = 0.0;
            for (k, &p) in reference.names.iter().enumerate() {
                let e = t.points[p].dist(truth[k]);
                errs.push(e);
                per_point[k] += e;
                fe += e;
            }
            if let Ok(dir) = std::env::var("TRACK_DUMP") {
                let every: usize = std::env::var("TRACK_DUMP_EVERY").ok().and_then(|v| v.parse().ok()).unwrap_or(10);
                if i % every == 0 {
                    dump(&format!("{dir}/{clip}-{mode:?}-{i:03}.ppm"), buf, w, h, &t.points, truth);
                    if let Some(st) = tracker.stabilized_frame() {
                        let inv = t.head.inverse();
                        let shape_truth: Vec<Pt> =
                            truth.iter().map(|&p| inv.apply(p)).map(|p| Pt::new(p.x + st.pad, p.y + st.pad)).collect();
                        let shape = t.shape_points.translated(st.pad, st.pad);
                        dump(
                            &format!("{dir}/{clip}-stab-{i:03}.ppm"),
                            st.rgba,
                            st.width,
                            st.height,
                            &shape,
                            &shape_truth,
                        );
                    }
                }
            }
            if per_frame {
                let errs_s: Vec<String> = reference
                    .names
                    .iter()
                    .enumerate()
                    .map(|(k, &p)| format!("{}:{:.0}", p.name(), t.points[p].dist(truth[k])))
                    .collect();
                let h = t.head;
                eprintln!(
                    "{clip} {i} mean {:.1} {:?} {} head s {:.3} a {:.1}° t ({:.1}, {:.1}) in {}{}",
                    fe / reference.names.len() as f32,
                    t.state,
                    errs_s.join(" "),
                    h.scale(),
                    h.angle().to_degrees(),
                    h.tx,
                    h.ty,
                    t.head_inliers,
                    if t.head_ok { "" } else { " LOST" }
                );
            }
        }
        i += 1;
    }
    if !head_errs.is_empty() {
        let (s, m) = (stats(&mut head_errs), stats(&mut head_moves));
        println!(
            "{clip} head vs anchors' similarity at the mouth centre: mean {:.2} p95 {:.2} max {:.2} px \
             (the anchors move it by mean {:.1}, max {:.1} px)",
            s.mean, s.p95, s.max, m.mean, m.max
        );
    }
    if std::env::var("TRACK_POINTS").is_ok() {
        let n = (errs.len() / reference.names.len()).max(1) as f32;
        let s: Vec<String> =
            reference.names.iter().zip(&per_point).map(|(p, e)| format!("{}:{:.1}", p.name(), e / n)).collect();
        println!("{clip} {mode:?} per point: {}", s.join(" "));
    }
    stats(&mut errs)
}

/// Debug only (TRACK_DUMP=dir): the frame with tracked points (red, all 26)
/// and the reference (green).
fn dump(path: &str, rgba: &[u8], w: usize, h: usize, pts: &talkface::MouthPoints, truth: &[talkface::Pt]) {
    use std::io::Write;
    let mut img: Vec<u8> = rgba.chunks(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    let mut mark = |p: talkface::Pt, c: [u8; 3]| {
        for d in -2i32..=2 {
            for (x, y) in [(p.x.round() as i32 + d, p.y.round() as i32), (p.x.round() as i32, p.y.round() as i32 + d)] {
                if x >= 0 && y >= 0 && (x as usize) < w && (y as usize) < h {
                    let i = (y as usize * w + x as usize) * 3;
                    img[i..i + 3].copy_from_slice(&c);
                }
            }
        }
    };
    for &p in truth {
        mark(p, [0, 255, 0]);
    }
    for &p in pts.0.iter() {
        mark(p, [255, 0, 0]);
    }
    let mut f = std::fs::File::create(path).unwrap();
    write!(f, "P6\n{w} {h}\n255\n").unwrap();
    f.write_all(&img).unwrap();
}

#[test]
#[ignore = "needs ../../shared/fixtures and ffmpeg"]
fn tracking_on_video_models() {
    let dir = fixtures();
    let only: Option<String> = std::env::var("TRACK_CLIP").ok();
    let mut table = Vec::new();
    for clip in CLIPS {
        if only.as_deref().is_some_and(|c| c != clip) {
            continue;
        }
        for (mode, name) in MODES {
            if std::env::var("TRACK_MODE").is_ok_and(|m| m != name) {
                continue;
            }
            let s = run(&dir, clip, mode);
            println!("{clip:>4} {name:>7}: mean {:6.2}  p95 {:6.2}  max {:6.2}  (n = {})", s.mean, s.p95, s.max, s.n);
            table.push((clip, mode, s));
        }
    }
    if only.is_some() || std::env::var("TRACK_MODE").is_ok() {
        return;
    }
    println!("clip  mode          mean    p95    max   (px, 9 reference points)");
    for (clip, mode, s) in &table {
        println!("{clip:<5} {:<11} {:6.2} {:6.2} {:6.2}", format!("{mode:?}"), s.mean, s.p95, s.max);
    }
    for clip in CLIPS {
        let get = |m: TrackMode| table.iter().find(|(c, mm, _)| *c == clip && *mm == m).map(|x| x.2).unwrap();
        let (robust, fixed) = (get(TrackMode::Robust), get(TrackMode::FixedWindow));
        let (mean_bound, p95_bound) = ROBUST_BOUNDS.iter().find(|b| b.0 == clip).map(|b| (b.1, b.2)).unwrap();
        assert!(robust.mean <= mean_bound, "{clip}: Robust mean {:.2} > {mean_bound}", robust.mean);
        assert!(robust.p95 <= p95_bound, "{clip}: Robust p95 {:.2} > {p95_bound}", robust.p95);
        assert!(
            robust.mean < fixed.mean && robust.p95 < fixed.p95,
            "{clip}: Robust {robust:?} does not beat FixedWindow {fixed:?}"
        );
        let stab = get(TrackMode::Stabilized);
        assert!(
            stab.mean <= STAB_MARGIN * robust.mean && stab.p95 <= STAB_MARGIN * robust.p95,
            "{clip}: Stabilized {stab:?} worse than Robust {robust:?} by more than {STAB_MARGIN}×"
        );
        assert!(
            stab.mean < fixed.mean && stab.p95 < fixed.p95,
            "{clip}: Stabilized {stab:?} does not beat FixedWindow {fixed:?}"
        );
    }
}

/// The first frame tracked again gives its points back, in every mode.
#[test]
#[ignore = "needs ../../shared/fixtures and ffmpeg"]
fn first_frame_again_is_unchanged() {
    let dir = fixtures();
    for clip in CLIPS {
        let reference = load_reference(&dir.join(format!("reference/{clip}.json")));
        let (w, h) = (reference.width, reference.height);
        let mut frames = Frames::open(&dir.join(format!("video-models/{clip}.mp4")), w, h).expect("ffmpeg starts");
        let first = frames.next_frame().expect("a first frame").to_vec();
        drop(frames);
        let start = reference.filled(0).expect("frame 0 has a face");
        for (mode, _) in MODES {
            let params = TrackerParams { mode, ..TrackerParams::default() };
            let view = RgbaView::new("frame", &first, w, h).unwrap();
            let mut t = Tracker::new(view, &start, params).unwrap();
            for _ in 0..2 {
                let r = t.track(view).unwrap();
                for p in talkface::points::ALL {
                    let d = r.points[p].dist(start[p]);
                    assert!(d <= 0.01, "{clip} {mode:?} {}: moved by {d}", p.name());
                }
            }
        }
    }
}

/// Robust with each departure switched off in turn (numbered as on
/// `TrackMode::Robust`): each one, switched off, makes the mean error worse
/// by at least [`DEPARTURE_GAIN`] on at least one clip.
#[test]
#[ignore = "needs ../../shared/fixtures and ffmpeg"]
fn robust_ablation() {
    let dir = fixtures();
    let all = RobustOptions::default();
    let variants: [(&str, RobustOptions); 9] = [
        ("1 no head motion", RobustOptions { head_motion: false, ..all }),
        ("2 no jaw motion", RobustOptions { jaw_motion: false, ..all }),
        ("3 thesis windows", RobustOptions { point_windows: false, ..all }),
        ("4 integer peaks", RobustOptions { subpixel: false, ..all }),
        ("5 no first frame", RobustOptions { first_frame: false, ..all }),
        ("6 no plausibility", RobustOptions { plausibility: false, ..all }),
        ("7 no border rule", RobustOptions { border: false, ..all }),
        ("8 midline balanced", RobustOptions { free_midline: false, ..all }),
        ("9 no lip thickness", RobustOptions { lip_thickness: false, ..all }),
    ];
    let robust = |opts: RobustOptions| -> Vec<Stats> {
        let params = TrackerParams { mode: TrackMode::Robust, robust: opts, ..TrackerParams::default() };
        CLIPS.iter().map(|clip| run_with(&dir, clip, params)).collect()
    };
    let row = |name: &str, s: &[Stats]| {
        let cells: Vec<String> =
            CLIPS.iter().zip(s).map(|(c, s)| format!("{c} {:5.2}/{:5.2}", s.mean, s.p95)).collect();
        println!("{name:<20}  {}", cells.join("  "));
    };
    let on = robust(all);
    row("all on", &on);
    for (name, opts) in variants {
        let off = robust(opts);
        row(name, &off);
        let worst = off.iter().zip(&on).map(|(off, on)| off.mean / on.mean).fold(0.0f32, f32::max);
        assert!(worst >= DEPARTURE_GAIN, "{name}: at most {worst:.3}× the mean error with it on");
    }
}

/// Each Robust departure's least gain on its best clip (measured: at least
/// 1.06, departure 7 on d3).
const DEPARTURE_GAIN: f32 = 1.02;

/// Stabilized may be this much worse than Robust (mean and p95) on the
/// clips: the clips' heads turn out of the image plane and the faces change
/// expression, which a similarity does not model (measured 1.04 / 1.13 on
/// d18, 1.07 / 0.97 on d10, 0.91 / 0.84 on d3).
const STAB_MARGIN: f32 = 1.2;

/// Robust's (clip, mean, p95) bounds: measured × 1.5 (measured 3.82 / 8.39,
/// 4.66 / 11.49, 5.91 / 15.78 px).
const ROBUST_BOUNDS: [(&str, f32, f32); 3] = [("d18", 5.7, 12.6), ("d10", 7.0, 17.2), ("d3", 8.9, 23.7)];
