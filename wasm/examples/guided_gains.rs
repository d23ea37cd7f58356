//! A measurement, not a test: detector-guided Robust tracking of the fixture clips at several
//! gains, against their reference landmarks (mean / p95 / max px over the named points).
//!
//! `TRACK_GUIDES=dir cargo run --release -p talkface --example guided_gains`: `dir` holds
//! `{clip}.json` files, `{"frames": [[52 numbers] | null, …]}`, a face detector's 26 points per
//! frame (e.g. Face Mesh from the eval's harness page). `TRACK_GAINS=0,0.5,1` picks the gains;
//! `TRACK_CLIPS=d6,d13` picks other clips. `TRACK_START_DETECTED=1` starts from the detector's
//! frame-0 points instead of the reference's.
//! `TRACK_GUIDES=reference` uses the reference itself, with seeded noise of ±1 px, as a stand-in
//! detector (it cannot show the detector's own errors, only what the guide does with its points).
//! Each run also counts what the guide did (used, rejected, re-acquired) and the low-confidence frames.
//! Needs ../../shared/fixtures and ffmpeg.

#[path = "../tests/common/mod.rs"]
mod common;

use common::{fixtures, load_reference, stats, Frames, Stats};
use talkface::guide::GuideParams;
use talkface::tracker::{Tracker, TrackerParams};
use talkface::{MouthPoints, RgbaView};

const CLIPS: [&str; 3] = ["d18", "d10", "d3"];

/// Detections per frame (`None` where the detector found no face).
type Detections = Vec<Option<MouthPoints>>;

fn run(dir: &std::path::Path, clip: &str, guide: Option<(GuideParams, &Detections)>) -> Stats {
    let reference = load_reference(&dir.join(format!("reference/{clip}.json")));
    let (w, h) = (reference.width, reference.height);
    let mut frames = Frames::open(&dir.join(format!("video-models/{clip}.mp4")), w, h).expect("ffmpeg starts");
    let first = frames.next_frame().expect("a first frame").to_vec();
    let mut start = reference.filled(0).expect("frame 0 has a face");
    if let (Some((_, d)), Ok(_)) = (guide, std::env::var("TRACK_START_DETECTED")) {
        // The detector's own first-frame points as the user's (the reference's frame 0 is
        // Face Mesh's untracked first run, 2–5 px off its later frames).
        start = d.first().copied().flatten().expect("a detection on frame 0");
    }
    let view = RgbaView::new("frame", &first, w, h).unwrap();
    let mut tracker = Tracker::new(view, &start, TrackerParams::default()).unwrap();
    let detected = |i: usize| guide.and_then(|(_, d)| d.get(i).copied().flatten());
    if let Some((gp, _)) = guide {
        tracker.set_guide(gp, detected(0).as_ref()).unwrap();
    }
    let mut errs = Vec::new();
    let mut i = 1;
    let mut uses = [0usize; 4];
    let mut low = 0;
    let (mut gammas, mut min_conf) = (Vec::new(), 1.0f32);
    while let Some(buf) = frames.next_frame() {
        let t = tracker.track_guided(RgbaView::new("frame", buf, w, h).unwrap(), detected(i).as_ref()).unwrap();
        uses[t.guide as usize] += 1;
        low += (t.confidence < talkface::confidence::LOW) as usize;
        if t.guide == talkface::guide::GuideUse::Used {
            min_conf = min_conf.min(t.confidence);
        }
        gammas.push(t.ncc);
        if let Some(Some(truth)) = reference.frames.get(i) {
            errs.extend(reference.names.iter().enumerate().map(|(k, &p)| t.points[p].dist(truth[k])));
        }
        i += 1;
    }
    if guide.is_some() {
        let [missing, rejected, used, reacquired] = uses;
        let g = stats(&mut gammas);
        eprintln!(
            "  {clip}: used {used}, rejected {rejected}, reacquired {reacquired}, missing {missing}, low {low}; \
             lowest confidence of a used frame {min_conf:.2}; NCC mean γ {:.2}, p95 {:.2}",
            g.mean, g.p95
        );
    }
    stats(&mut errs)
}

/// The reference's points, filled to 26, with seeded noise of ±1 px: a stand-in detector.
fn reference_detections(dir: &std::path::Path, clip: &str) -> Detections {
    let reference = load_reference(&dir.join(format!("reference/{clip}.json")));
    let mut z = 0x9e37_79b9_7f4a_7c15u64;
    let mut noise = move || {
        z ^= z << 13;
        z ^= z >> 7;
        z ^= z << 17;
        ((z >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    };
    (0..reference.frames.len())
        .map(|i| {
            reference.filled(i).map(|mut m| {
                for p in m.0.iter_mut() {
                    *p = talkface::Pt::new(p.x + noise(), p.y + noise());
                }
                m
            })
        })
        .collect()
}

fn load_detections(path: &std::path::Path) -> Option<Detections> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    let frames = v["frames"].as_array()?;
    Some(
        frames
            .iter()
            .map(|f| {
                let xy: Vec<f32> = f.as_array()?.iter().filter_map(|x| x.as_f64()).map(|x| x as f32).collect();
                MouthPoints::from_flat(&xy).ok()
            })
            .collect(),
    )
}

fn main() {
    let Ok(gdir) = std::env::var("TRACK_GUIDES") else {
        eprintln!("set TRACK_GUIDES to a folder of {{clip}}.json detections");
        std::process::exit(2);
    };
    let dir = fixtures();
    let gains: Vec<f32> = std::env::var("TRACK_GAINS")
        .ok()
        .map(|v| v.split(',').filter_map(|g| g.parse().ok()).collect())
        .unwrap_or_else(|| vec![0.0, 0.3, 0.5, 0.7, 0.85, 1.0]);
    let clips: Vec<String> = std::env::var("TRACK_CLIPS")
        .map(|v| v.split(',').map(String::from).collect())
        .unwrap_or_else(|_| CLIPS.iter().map(|c| c.to_string()).collect());
    for clip in clips.iter().map(String::as_str) {
        let path = std::path::Path::new(&gdir).join(format!("{clip}.json"));
        let det = if gdir == "reference" { Some(reference_detections(&dir, clip)) } else { load_detections(&path) };
        let Some(det) = det else {
            println!("{clip}: no detections in {}", path.display());
            continue;
        };
        let mut row = format!("{clip}:");
        for &gain in &gains {
            let s = run(&dir, clip, Some((GuideParams { gain, ..GuideParams::default() }, &det)));
            row += &format!("  g{gain:.2} {:5.2}/{:5.2}/{:5.1}", s.mean, s.p95, s.max);
        }
        let plain = run(&dir, clip, None);
        row += &format!("  unguided {:5.2}/{:5.2}/{:5.1}", plain.mean, plain.p95, plain.max);
        println!("{row}");
    }
}
