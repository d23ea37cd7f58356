//! Tracking benchmarks: `cargo bench -p talkface --bench tracking`. Inputs are
//! synthetic frames made in memory (no file I/O).
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use talkface::edges::Rect;
use talkface::frame::{Plane, RgbaView};
use talkface::ncc::{Content, Integral, Matcher, Offsets, Template};
use talkface::points::P;
use talkface::synth::{schedule, ScheduleKind, SynthFace};
use talkface::tracker::{TrackMode, Tracker, TrackerParams};

const W: usize = 512;
const H: usize = 512;

fn frames(n: usize) -> (Vec<Vec<u8>>, Vec<talkface::MouthPoints>) {
    let face = SynthFace::new(W, H, 3);
    let poses = schedule(ScheduleKind::OpenCloseMoving, n);
    let mut out = Vec::new();
    let mut pts = Vec::new();
    for p in &poses {
        let mut buf = vec![0u8; W * H * 4];
        pts.push(face.render(p, &mut buf));
        out.push(buf);
    }
    (out, pts)
}

fn green(buf: &[u8]) -> Plane {
    let mut p = Plane::new(W, H);
    RgbaView::new("bench", buf, W, H).unwrap().channel_into(1, &mut p);
    p
}

fn bench_ncc(c: &mut Criterion) {
    let (fr, pts) = frames(12);
    let a = green(&fr[10]);
    let b = green(&fr[11]);
    let at = pts[10][P::P8_4];
    let mut integ = Integral::new();
    integ.build(&b, Rect { x0: 0, y0: 0, x1: W, y1: H });
    let mut tpl = Template::new();
    let mut m = Matcher::new();
    c.bench_function("ncc/one point 35 in 41 (template + 49 offsets)", |bch| {
        bch.iter(|| {
            tpl.extract(&a, (at.x.round() as i64, at.y.round() as i64), Content::square(17));
            black_box(m.search(&b, &integ, &tpl, Offsets::square(3), true))
        })
    });
    // The same search on the f32 path (what non-8-bit planes use), for A/B in one run.
    let mut mf = Matcher::new();
    mf.set_integer_kernel(false);
    c.bench_function("ncc/one point 35 in 41, f32 path", |bch| {
        bch.iter(|| {
            tpl.extract(&a, (at.x.round() as i64, at.y.round() as i64), Content::square(17));
            black_box(mf.search(&b, &integ, &tpl, Offsets::square(3), true))
        })
    });
    c.bench_function("ncc/integral images 200x200", |bch| {
        bch.iter(|| integ.build(black_box(&b), Rect { x0: 150, y0: 250, x1: 350, y1: 450 }))
    });
    // A non-8-bit plane (one resampled value) takes the f64 build.
    let mut bf = b.clone();
    bf.data[300 * W + 250] += 0.5;
    c.bench_function("ncc/integral images 200x200, fractional plane", |bch| {
        bch.iter(|| integ.build(black_box(&bf), Rect { x0: 150, y0: 250, x1: 350, y1: 450 }))
    });
}

fn bench_track(c: &mut Criterion) {
    let (fr, pts) = frames(40);
    for (mode, name) in [
        (TrackMode::Stabilized, "stabilized"),
        (TrackMode::Robust, "robust"),
        (TrackMode::Thesis, "thesis"),
        (TrackMode::FixedWindow, "fixed"),
    ] {
        let params = TrackerParams { mode, ..TrackerParams::default() };
        let mut t = Tracker::new(RgbaView::new("f", &fr[0], W, H).unwrap(), &pts[0], params).unwrap();
        let mut i = 1;
        c.bench_function(&format!("track/one frame 512x512, 26 points, {name}"), |bch| {
            bch.iter(|| {
                let r = t.track(RgbaView::new("f", &fr[i], W, H).unwrap()).unwrap();
                i = if i + 1 < fr.len() { i + 1 } else { 1 };
                black_box(r)
            })
        });
    }
}

fn bench_synth(c: &mut Criterion) {
    let face = SynthFace::new(W, H, 3);
    let mut buf = vec![0u8; W * H * 4];
    let pose = talkface::synth::MouthPose { open: 20.0, width_scale: 1.0, offset: (1.5, 0.5) };
    c.bench_function("synth/render 512x512", |bch| bch.iter(|| black_box(face.render(&pose, &mut buf))));
}

criterion_group!(benches, bench_ncc, bench_track, bench_synth);
criterion_main!(benches);
