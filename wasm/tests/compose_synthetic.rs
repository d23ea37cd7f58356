//! The compositor on synthetic mouths drawn in the test (thesis §4.4).

mod compose_support;

use compose_support::*;
use talkface::compose::{ComposeParams, Compositor};
use talkface::edges::Rect;
use talkface::points::{fit_to_box, MouthPoints, N_POINTS};
use talkface::{CoreError, Pt, RgbaView, P};

fn compositor(photo: &[u8], params: ComposeParams) -> Compositor {
    let view = RgbaView::new("photo", photo, PW, PH).unwrap();
    Compositor::new(view, &photo_points(), &video_first(), params).unwrap()
}

fn compose(c: &mut Compositor, frame: &[u8], pts: &MouthPoints) -> (Vec<u8>, talkface::compose::ComposeInfo) {
    let mut out = vec![0u8; PW * PH * 4];
    let view = RgbaView::new("frame", frame, VW, VH).unwrap();
    let info = c.compose(view, pts, &mut out).unwrap();
    (out, info)
}

fn outside_equal(out: &[u8], photo: &[u8], r: Rect) -> usize {
    let mut n = 0;
    for y in 0..PH {
        for x in 0..PW {
            if x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1 {
                continue;
            }
            let i = (y * PW + x) * 4;
            assert_eq!(&out[i..i + 4], &photo[i..i + 4], "pixel ({x},{y}) outside the region {r:?} changed");
            n += 1;
        }
    }
    n
}

#[test]
fn a_pixels_outside_the_region_are_the_photo_bit_for_bit() {
    for seed in [1u64, 2, 3] {
        let photo = noise_image(PW, PH, seed);
        let mut c = compositor(&photo, ComposeParams::default());
        for n in [0.0, 10.0, 25.0] {
            let pts = jaw_drop(&video_first(), n);
            let frame = draw_face(VW, VH, &pts, &VIDEO_STYLE);
            let (out, info) = compose(&mut c, &frame, &pts);
            let r = info.region;
            if n > 0.0 {
                assert!(info.pasted > 1000, "seed {seed} n {n}: {info:?}");
                let changed = (0..PW * PH).filter(|&i| out[i * 4..i * 4 + 4] != photo[i * 4..i * 4 + 4]).count();
                assert!(changed > 500, "seed {seed} n {n}: the mouth did not change ({changed} px)");
            }
            assert!(r.x1 <= PW && r.y1 <= PH);
            let win = c.window();
            assert!(r.width() == 0 || (r.x0 >= win.x0 && r.x1 <= win.x1 && r.y0 >= win.y0 && r.y1 <= win.y1));
            let checked = outside_equal(&out, &photo, r);
            assert!(checked > PW * PH / 2, "{checked}");
        }
    }
}

#[test]
fn b_a_still_video_leaves_the_photo_as_it_is() {
    let photo = draw_face(PW, PH, &photo_points(), &PHOTO_STYLE);
    let first = video_first();
    let frame = draw_face(VW, VH, &first, &VIDEO_STYLE);
    let mut c = compositor(&photo, ComposeParams::default());
    for _ in 0..3 {
        let (out, info) = compose(&mut c, &frame, &first);
        let whole = psnr(&out, &photo, PW, None);
        let region = psnr(&out, &photo, PW, Some(info.region));
        eprintln!("still video: PSNR {whole:.1} dB whole, {region:.1} dB over the region {:?}", info.region);
        assert!(info.region.width() > 50 && info.region.height() > 50, "{info:?}");
        assert!(whole >= 40.0 && region >= 40.0, "whole {whole} region {region}");
    }
    // The same with a photo whose lips are slightly apart: the photo's own
    // inner mouth must be kept while the video does not open.
    let mut ajar = photo_points();
    ajar[P::P2_3].y += 4.0;
    ajar[P::P2_9].y += 3.0;
    ajar[P::P2_8].y += 3.0;
    let photo2 = draw_face(PW, PH, &ajar, &PHOTO_STYLE);
    let view = RgbaView::new("photo", &photo2, PW, PH).unwrap();
    let mut c2 = Compositor::new(view, &ajar, &first, ComposeParams::default()).unwrap();
    let (out, info) = compose(&mut c2, &frame, &first);
    let region = psnr(&out, &photo2, PW, Some(info.region));
    eprintln!("still video, lips apart: PSNR {region:.1} dB over the region");
    assert!(region >= 40.0, "{region}");
}

/// The longest run of dark pixels on the photo's mid-line below the upper lip's top.
fn dark_gap(out: &[u8]) -> usize {
    let p = photo_points();
    let x = p[P::P8_1].x.round() as usize;
    let y0 = (p[P::P8_1].y - 4.0) as usize;
    let y1 = (p[P::P8_2].y + 40.0) as usize;
    let (mut best, mut run) = (0, 0);
    for y in y0..y1.min(PH) {
        if luma(out, PW, x, y) < 80.0 {
            run += 1;
            best = best.max(run);
        } else {
            run = 0;
        }
    }
    best
}

/// The outer height of the mouth (lips and inner mouth) on the photo's mid-line.
fn mouth_height(out: &[u8]) -> f32 {
    let p = photo_points();
    let x = p[P::P8_1].x.round() as usize;
    let is_mouth = |y: usize| {
        let i = (y * PW + x) * 4;
        out[i] as i32 - out[i + 1] as i32 > 60 || luma(out, PW, x, y) < 80.0
    };
    let y0 = (p[P::P8_1].y - 15.0) as usize;
    let y1 = ((p[P::P8_2].y + 45.0) as usize).min(PH);
    let top = (y0..y1).find(|&y| is_mouth(y)).unwrap_or(y0);
    let bottom = (y0..y1).rev().find(|&y| is_mouth(y)).unwrap_or(y0);
    (bottom - top) as f32
}

#[test]
fn c_opening_the_video_mouth_opens_the_photos_mouth_in_proportion() {
    let photo = draw_face(PW, PH, &photo_points(), &PHOTO_STYLE);
    let style = Style { teeth: VIDEO_STYLE.mouth, ..VIDEO_STYLE };
    let mut c = compositor(&photo, ComposeParams::default());
    let ratio = photo_points().mw0() / video_first().mw0();
    let rest = dark_gap(&photo) as f32;
    let rest_height = mouth_height(&photo);
    let mut last = -1.0f32;
    for n in [0.0f32, 6.0, 12.0, 18.0, 24.0, 30.0, 36.0] {
        let pts = jaw_drop(&video_first(), n);
        let frame = draw_face(VW, VH, &pts, &style);
        let (out, info) = compose(&mut c, &frame, &pts);
        dump(&format!("open_{n}.png"), &out, PW, PH);
        dump(&format!("open_{n}_frame.png"), &frame, VW, VH);
        let gap = dark_gap(&out) as f32;
        let want = rest + n * ratio;
        eprintln!("video opens {n} px: photo gap {gap} px (expected about {want:.1}); {:?}", info.scale);
        assert!(gap > last || n == 0.0, "the gap must grow: {gap} after {last}");
        assert!((gap - want).abs() <= 2.0_f32.max(0.15 * want), "n {n}: gap {gap}, expected {want}");
        // The whole mouth (Alg. 4.2's box) opens by the same amount.
        let grow = mouth_height(&out) - rest_height;
        eprintln!("   mouth height grew {grow} px (expected about {:.1})", n * ratio);
        assert!((grow - n * ratio).abs() <= 2.0_f32.max(0.1 * n * ratio), "n {n}: mouth grew {grow}");
        last = gap;
    }
}

#[test]
fn c_the_chin_moves_down_with_the_lower_lip() {
    let photo = draw_face(PW, PH, &photo_points(), &PHOTO_STYLE);
    let mut c = compositor(&photo, ComposeParams::default());
    let x = photo_points()[P::P8_1].x.round() as usize;
    // The chin edge: the last skin pixel on the mid-line before the background.
    let chin_y = |img: &[u8]| (150..PH).rev().find(|&y| luma(img, PW, x, y) > 150.0).unwrap_or(0) as f32;
    let rest = chin_y(&photo);
    let n = 24.0;
    let pts = jaw_drop(&video_first(), n);
    let frame = draw_face(VW, VH, &pts, &VIDEO_STYLE);
    let (out, _) = compose(&mut c, &frame, &pts);
    let moved = chin_y(&out) - rest;
    let want = n * photo_points().mw0() / video_first().mw0() * 2.0 / 3.0;
    eprintln!("chin moved {moved} px, the lower lip's share of My is {want:.1}");
    assert!(moved > 0.5 * want && moved < 1.5 * want + 1.0, "{moved} vs {want}");
}

#[test]
fn d_absurd_points_never_panic() {
    let photo = draw_face(PW, PH, &photo_points(), &PHOTO_STYLE);
    let first = video_first();
    let frame = draw_face(VW, VH, &first, &VIDEO_STYLE);
    let mut c = compositor(&photo, ComposeParams::default());
    let mut cases: Vec<(&str, MouthPoints)> = Vec::new();
    cases.push(("all on one pixel", MouthPoints([Pt::new(200.0, 170.0); N_POINTS])));
    let mut swapped = first;
    swapped.0.swap(P::P8_4.index(), P::P8_3.index());
    cases.push(("corners swapped", swapped));
    let mut crossed = first;
    for p in [P::P2_9, P::P2_3, P::P2_8, P::P8_2, P::P88_82, P::P82_87] {
        crossed[p].y -= 60.0;
    }
    cases.push(("lower lip above the upper", crossed));
    cases.push(("far outside", first.translated(5000.0, -3000.0)));
    cases.push(("huge", first.translated(1e30, 1e30)));
    let mut stretched = first;
    stretched[P::P2_1].y += 1e6;
    stretched[P::P8_2].y += 1e4;
    cases.push(("chin and lip far below", stretched));
    let mut rng = Rng(99);
    for _ in 0..40 {
        let mut m = first;
        for p in m.0.iter_mut() {
            *p = Pt::new(rng.range(-100.0, 500.0), rng.range(-100.0, 460.0));
        }
        cases.push(("random", m));
    }
    for _ in 0..40 {
        let mut m = first;
        for p in m.0.iter_mut() {
            p.x += rng.range(-25.0, 25.0);
            p.y += rng.range(-25.0, 25.0);
        }
        cases.push(("jittered", m));
    }
    let mut errs = 0;
    for (name, m) in cases {
        let mut out = vec![0u8; PW * PH * 4];
        let view = RgbaView::new("frame", &frame, VW, VH).unwrap();
        match c.compose(view, &m, &mut out) {
            Ok(info) => {
                assert!(info.scale.mx.is_finite() && info.scale.my.is_finite(), "{name}");
                outside_equal(&out, &photo, info.region);
            }
            Err(e) => {
                errs += 1;
                let msg = e.to_string();
                assert!(msg.contains("mouth") || msg.contains("point"), "{name}: unclear message {msg}");
                assert_eq!(out, photo, "{name}: on Err the output is the photo");
            }
        }
    }
    assert!(errs >= 2, "collapsed and swapped mouths must be refused");
    // Non-finite frame points and bad buffers.
    let mut nan = first;
    nan[P::P8_8].x = f32::NAN;
    let mut out = vec![0u8; PW * PH * 4];
    let view = RgbaView::new("frame", &frame, VW, VH).unwrap();
    assert!(matches!(c.compose(view, &nan, &mut out), Err(CoreError::Points(_))));
    let mut short = vec![0u8; 10];
    assert!(matches!(c.compose(view, &first, &mut short), Err(CoreError::BufferSize { .. })));
    let bad_view = RgbaView { data: &frame[..100], width: VW, height: VH };
    assert!(c.compose(bad_view, &first, &mut out).is_err());
}

#[test]
fn d_bad_photo_or_first_frame_points_are_refused_with_a_message() {
    let photo = draw_face(PW, PH, &photo_points(), &PHOTO_STYLE);
    let view = RgbaView::new("photo", &photo, PW, PH).unwrap();
    let tiny = fit_to_box(100.0, 100.0, 105.0, 103.0).unwrap();
    let e = Compositor::new(view, &tiny, &video_first(), ComposeParams::default()).err().unwrap();
    assert!(e.to_string().contains("mouth is 5.0 px wide"), "{e}");
    let e = Compositor::new(view, &photo_points(), &tiny, ComposeParams::default()).err().unwrap();
    assert!(e.to_string().contains("first video frame"), "{e}");
    let outside = photo_points().translated(5000.0, 5000.0);
    assert!(Compositor::new(view, &outside, &video_first(), ComposeParams::default()).is_err());
    let bad = ComposeParams { edge_threshold: f32::NAN, ..ComposeParams::default() };
    assert!(Compositor::new(view, &photo_points(), &video_first(), bad).is_err());
}

#[test]
fn narrow_mouths_use_the_reduced_division() {
    let photo = draw_face(PW, PH, &photo_points(), &PHOTO_STYLE);
    let mut c = compositor(&photo, ComposeParams::default());
    let mut pts = video_first();
    // Pucker: the corners move in by 15 % of the width each.
    let d = 0.15 * pts.mw0();
    for p in [P::P8_4, P::P2_4, P::P84_88, P::P8_6] {
        pts[p].x += d;
    }
    for p in [P::P8_3, P::P2_5, P::P87_83, P::P8_5] {
        pts[p].x -= d;
    }
    let frame = draw_face(VW, VH, &pts, &VIDEO_STYLE);
    let (out, info) = compose(&mut c, &frame, &pts);
    assert!(info.scale.reduced, "{info:?}");
    outside_equal(&out, &photo, info.region);
    // The photo's mouth got narrower: fewer lip pixels on the corner row.
    let y = photo_points()[P::P8_4].y.round() as usize;
    let lips = |img: &[u8]| {
        (0..PW)
            .filter(|&x| {
                let i = (y * PW + x) * 4;
                img[i] as i32 - img[i + 1] as i32 > 70
            })
            .count()
    };
    eprintln!("lip pixels on the corner row: photo {}, output {}", lips(&photo), lips(&out));
    assert!(lips(&out) + 6 < lips(&photo));
}

#[test]
fn only_the_frame_rows_it_names_are_read() {
    // An open mouth (the frame's teeth show), on noise so that any row read shows.
    let photo = noise_image(PW, PH, 11);
    let mut c = compositor(&photo, ComposeParams::default());
    for n in [0.0f32, 12.0, 30.0] {
        let pts = jaw_drop(&video_first(), n);
        let frame = noise_image(VW, VH, 12);
        let (y0, y1) = c.frame_rows(&pts, VH);
        eprintln!("opening {n}: frame rows {y0}..{y1} of {VH}");
        assert!(y0 < y1 && y1 - y0 < VH / 2, "rows {y0}..{y1}");
        let inner = pts[P::P2_2].y.min(pts[P::P2_3].y);
        assert!((y0 as f32) < inner && inner < y1 as f32, "the inner mouth is in the rows");
        let (want, info) = compose(&mut c, &frame, &pts);
        if n > 0.0 {
            assert!(info.teeth_weight > 0.0);
        }
        // Every other row replaced: the same result, bit for bit.
        let mut other = noise_image(VW, VH, 13);
        other[y0 * VW * 4..y1 * VW * 4].copy_from_slice(&frame[y0 * VW * 4..y1 * VW * 4]);
        let (got, _) = compose(&mut c, &other, &pts);
        assert!(want == got, "opening {n}: a row outside {y0}..{y1} changed the result");
        // And the rows named are read (when the teeth show).
        if n >= 12.0 {
            let (moved, _) = compose(&mut c, &noise_image(VW, VH, 14), &pts);
            assert!(moved != want, "opening {n}: the frame's rows were not used");
        }
    }
    assert_eq!(c.frame_rows(&MouthPoints([Pt::new(f32::NAN, 0.0); N_POINTS]), VH), (0, 0));
}
