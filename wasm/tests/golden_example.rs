//! Golden test: the built-in example's photo (`public/example/photo.png` with its points)
//! driven by the example's synthetic face (`talkface::synth`, seed 3, 480², the talking
//! schedule), tracked and composed as the page does (`Tracker::track`, then
//! `Compositor::compose_to` with the tracker's shape points). A hash of every tracked point and
//! of every composed frame must stay the same: a refactor that changes what the engine computes
//! fails here. Change the constants only with a change that means to alter the output, and say
//! so in its commit.

use std::path::PathBuf;

use talkface::compose::{ComposeParams, Compositor};
use talkface::guide::GuideParams;
use talkface::points::{fill_from_partial, MouthPoints};
use talkface::synth::{ScheduleKind, SynthFace};
use talkface::tracker::{TrackMode, Tracker, TrackerParams};
use talkface::{Pt, RgbaView, P};

const FRAMES: usize = 60;
const SIZE: usize = 480;

fn example(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../public/example").join(name)
}

fn photo() -> (Vec<u8>, usize, usize, MouthPoints) {
    let img = image::open(example("photo.png")).expect("public/example/photo.png").to_rgba8();
    let (w, h) = (img.width() as usize, img.height() as usize);
    let text = std::fs::read_to_string(example("photo.face.json")).expect("photo.face.json");
    let json: serde_json::Value = serde_json::from_str(&text).expect("photo.face.json is JSON");
    let given: Vec<(P, Pt)> = json["points"]
        .as_object()
        .expect("points")
        .iter()
        .map(|(k, v)| {
            let p = P::from_name(k).expect("a point name");
            (p, Pt::new(v[0].as_f64().unwrap() as f32, v[1].as_f64().unwrap() as f32))
        })
        .collect();
    (img.into_raw(), w, h, fill_from_partial(&given).expect("26 points"))
}

fn view(f: &[u8]) -> RgbaView<'_> {
    RgbaView::new("frame", f, SIZE, SIZE).unwrap()
}

fn fnv(h: u64, bytes: &[u8]) -> u64 {
    bytes.iter().fold(h, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3))
}

fn points_hash(h: u64, p: &MouthPoints) -> u64 {
    p.to_flat().iter().fold(h, |h, v| fnv(h, &v.to_bits().to_le_bytes()))
}

/// (hash of the tracked points, hash of the composed frames) for one tracking mode; `guided`
/// gives the tracker the synthetic face's exact points, moved by a fixed offset, as the
/// detector's. Also checks that the frames are not just the photo, so that the hash can tell.
fn run(mode: TrackMode, guided: bool) -> (u64, u64) {
    let face = SynthFace::new(SIZE, SIZE, 3);
    let poses = face.schedule(ScheduleKind::Talking, FRAMES);
    let mut frame = vec![0u8; SIZE * SIZE * 4];
    let first = face.render(&poses[0], &mut frame);
    let params = TrackerParams { mode, ..TrackerParams::default() };
    let mut tracker = Tracker::new(view(&frame), &first, params).unwrap();
    let shifted = |p: &MouthPoints| MouthPoints(p.0.map(|q| Pt::new(q.x + 0.7, q.y - 0.4)));
    if guided {
        tracker.set_guide(GuideParams::default(), Some(&shifted(&first))).unwrap();
    }
    let (rgba, w, h, photo_points) = photo();
    let mut comp =
        Compositor::new(RgbaView::new("photo", &rgba, w, h).unwrap(), &photo_points, &first, ComposeParams::default())
            .unwrap();
    let mut canvas = comp.canvas();
    let mut most_changed = 0;
    let (mut hp, mut hc) = (0xcbf2_9ce4_8422_2325u64, 0xcbf2_9ce4_8422_2325u64);
    for pose in &poses[1..] {
        let truth = face.render(pose, &mut frame);
        let t = if guided {
            tracker.track_guided(view(&frame), Some(&shifted(&truth))).unwrap()
        } else {
            tracker.track(view(&frame)).unwrap()
        };
        hp = points_hash(hp, &t.points);
        hp = points_hash(hp, &t.shape_points);
        comp.compose_to(view(&frame), &t.points, &t.shape_points, &mut canvas).unwrap();
        hc = fnv(hc, canvas.data());
        let changed = canvas.data().iter().zip(&rgba).filter(|(a, b)| a != b).count();
        most_changed = most_changed.max(changed);
    }
    assert!(most_changed > 2000, "the mouth never moved: at most {most_changed} bytes changed");
    (hp, hc)
}

#[test]
fn the_example_tracks_and_composes_as_before_in_robust_mode() {
    let (points, frames) = run(TrackMode::Robust, false);
    println!("robust: points {points:016x}, frames {frames:016x}");
    assert_eq!((points, frames), (0xd7beed0b8f6b0919, 0xa865d5de5d1a9bf4));
}

#[test]
fn the_example_tracks_and_composes_as_before_in_stabilized_mode() {
    let (points, frames) = run(TrackMode::Stabilized, false);
    println!("stabilized: points {points:016x}, frames {frames:016x}");
    assert_eq!((points, frames), (0x2655364e9e9478b1, 0xb72c24bbcc299cf4));
}

#[test]
fn the_example_tracks_and_composes_as_before_in_guided_mode() {
    let (points, frames) = run(TrackMode::Robust, true);
    println!("guided: points {points:016x}, frames {frames:016x}");
    assert_eq!((points, frames), (0xc94a7fe30fae49d1, 0x57661482d181e34b));
}
