//! Compositing benchmarks: `cargo bench -p talkface --bench compose`.
//! Inputs are made in memory, never read from disk.
use criterion::{black_box, criterion_group, criterion_main, Criterion};
use talkface::bilinear::Quad;
use talkface::compose::{ComposeParams, Compositor};
use talkface::points::fit_to_box;
use talkface::warp::{warp_quad, RgbaMut};
use talkface::{Pt, RgbaView, P};

mod scene;
use scene::{face, open};

fn bench_compose(c: &mut Criterion) {
    let (w, h) = (512, 512);
    let photo_pts = fit_to_box(206.0, 330.0, 306.0, 362.0).unwrap(); // MW0 100
    let first = fit_to_box(196.0, 320.0, 316.0, 356.0).unwrap(); // MW0 120
    let photo = face(w, h, &photo_pts, 1);
    let frame_pts = open(&first, 30.0);
    let frame = face(w, h, &frame_pts, 2);
    let view = RgbaView::new("photo", &photo, w, h).unwrap();
    let mut comp = Compositor::new(view, &photo_pts, &first, ComposeParams::default()).unwrap();
    let mut out = vec![0u8; w * h * 4];
    let fview = RgbaView::new("frame", &frame, w, h).unwrap();
    c.bench_function("compose/512x512 open mouth (MW0 100)", |b| {
        b.iter(|| comp.compose(black_box(fview), black_box(&frame_pts), &mut out).unwrap())
    });
    let mut narrow = first;
    for p in [P::P8_4, P::P2_4, P::P84_88] {
        narrow[p].x += 15.0;
    }
    for p in [P::P8_3, P::P2_5, P::P87_83] {
        narrow[p].x -= 15.0;
    }
    c.bench_function("compose/512x512 narrow mouth (reduced division)", |b| {
        b.iter(|| comp.compose(black_box(fview), black_box(&narrow), &mut out).unwrap())
    });
    c.bench_function("compose/512x512 still (first frame)", |b| {
        b.iter(|| comp.compose(black_box(fview), black_box(&first), &mut out).unwrap())
    });
    // A mouth 70 px wide, as in the woman-frontal fixture.
    let small = fit_to_box(221.0, 360.0, 291.0, 386.0).unwrap();
    let photo2 = face(w, h, &small, 4);
    let view2 = RgbaView::new("photo", &photo2, w, h).unwrap();
    let mut comp2 = Compositor::new(view2, &small, &first, ComposeParams::default()).unwrap();
    c.bench_function("compose/512x512 open mouth (MW0 70)", |b| {
        b.iter(|| comp2.compose(black_box(fview), black_box(&frame_pts), &mut out).unwrap())
    });
}

fn bench_warp(c: &mut Criterion) {
    let (w, h) = (512, 512);
    let src = face(w, h, &fit_to_box(206.0, 330.0, 306.0, 362.0).unwrap(), 3);
    let view = RgbaView::new("src", &src, w, h).unwrap();
    let mut dst = vec![0u8; w * h * 4];
    // A lip-sized quad (about 60 × 40 px) onto a moved, skewed one.
    let sq = Quad::new(Pt::new(200.0, 320.0), Pt::new(262.0, 318.0), Pt::new(258.0, 362.0), Pt::new(204.0, 356.0));
    let dq = Quad::new(Pt::new(190.0, 315.0), Pt::new(258.0, 322.0), Pt::new(262.0, 372.0), Pt::new(196.0, 360.0));
    c.bench_function("warp/one 65x55 quad", |b| {
        b.iter(|| {
            let mut out = RgbaMut::new("dst", &mut dst, w, h).unwrap();
            warp_quad(&view, black_box(&sq), &mut out, black_box(&dq), |_, _| 1.0)
        })
    });
}

criterion_group!(benches, bench_compose, bench_warp);
criterion_main!(benches);
