//! The compositor's fast map (runs, and the mesh for the reduced division) against its exact per-pixel map, its
//! canvas (only the last region restored), and separate shape points.

mod compose_support;

use compose_support::*;
use talkface::compose::{ComposeInfo, ComposeParams, Compositor};
use talkface::points::MouthPoints;
use talkface::{Pt, RgbaView, P};

fn compositor(photo: &[u8], exact: bool) -> Compositor {
    let view = RgbaView::new("photo", photo, PW, PH).unwrap();
    let params = ComposeParams { exact_map: exact, ..ComposeParams::default() };
    Compositor::new(view, &photo_points(), &video_first(), params).unwrap()
}

fn compose(c: &mut Compositor, frame: &[u8], pts: &MouthPoints) -> (Vec<u8>, ComposeInfo) {
    let mut out = vec![0u8; PW * PH * 4];
    let view = RgbaView::new("frame", frame, VW, VH).unwrap();
    let info = c.compose(view, pts, &mut out).unwrap();
    (out, info)
}

fn narrow(m: &MouthPoints) -> MouthPoints {
    let mut pts = *m;
    let d = 0.15 * pts.mw0();
    for p in [P::P8_4, P::P2_4, P::P84_88, P::P8_6] {
        pts[p].x += d;
    }
    for p in [P::P8_3, P::P2_5, P::P87_83, P::P8_5] {
        pts[p].x -= d;
    }
    pts
}

/// The frames of the tests: opening, a pucker (reduced division), a wider mouth.
fn scenes() -> Vec<(String, MouthPoints)> {
    let mut v: Vec<(String, MouthPoints)> =
        [0.0, 3.0, 8.0, 18.0, 30.0].iter().map(|&n| (format!("jaw drop {n}"), jaw_drop(&video_first(), n))).collect();
    v.push(("pucker".into(), narrow(&video_first())));
    let mut wide = jaw_drop(&video_first(), 12.0);
    wide[P::P8_4].x -= 10.0;
    wide[P::P8_3].x += 10.0;
    wide[P::P2_4].x -= 8.0;
    wide[P::P2_5].x += 8.0;
    v.push(("wide".into(), wide));
    v
}

#[test]
fn the_fast_map_matches_the_exact_map() {
    let photos = [("drawn face", draw_face(PW, PH, &photo_points(), &PHOTO_STYLE)), ("noise", noise_image(PW, PH, 7))];
    for (pname, photo) in photos.iter() {
        let mut fast = compositor(photo, false);
        let mut exact = compositor(photo, true);
        let style = Style { teeth: VIDEO_STYLE.mouth, ..VIDEO_STYLE };
        for (name, pts) in scenes() {
            let frame = draw_face(VW, VH, &pts, &style);
            let (a, ia) = compose(&mut fast, &frame, &pts);
            let (b, ib) = compose(&mut exact, &frame, &pts);
            let st = fast.last_map_stats();
            let r = ia.region;
            let p = psnr(&a, &b, PW, Some(r));
            let worst = a.iter().zip(&b).map(|(x, y)| (*x as i32 - *y as i32).abs()).max().unwrap_or(0);
            eprintln!("{pname}, {name}: fast vs exact PSNR {p:.1} dB over {r:?} (largest difference {worst}); {st:?}");
            assert_eq!(ia.region.width() > 0, ib.region.width() > 0, "{name}");
            // On a face the difference is invisible; on noise (every 0.1 px shows) it is still close.
            let min = if *pname == "noise" { 30.0 } else { 45.0 };
            assert!(p >= min, "{pname}, {name}: {p} dB");
            // (The reduced division's edge is not the identity: it is faded instead, and evaluated finely.)
            assert!(
                ia.scale.reduced || st.interpolated > 2 * (st.exact + st.teeth),
                "{pname}, {name}: most pixels should be interpolated: {st:?}"
            );
        }
    }
}

#[test]
fn the_canvas_is_the_same_frame_as_a_full_copy() {
    let photo = noise_image(PW, PH, 3);
    let mut c = compositor(&photo, false);
    let mut canvas = c.canvas();
    let mut frames: Vec<MouthPoints> = scenes().into_iter().map(|(_, m)| m).collect();
    // A frame that is refused in the middle: the canvas is the photo after it.
    let mut tiny = video_first();
    tiny[P::P8_3].x = tiny[P::P8_4].x + 1.0;
    frames.insert(3, tiny);
    frames.push(video_first().translated(300.0, 0.0));
    for (i, pts) in frames.iter().chain(frames.iter().rev()).enumerate() {
        let frame = draw_face(VW, VH, pts, &VIDEO_STYLE);
        let view = RgbaView::new("frame", &frame, VW, VH).unwrap();
        let mut full = vec![0u8; PW * PH * 4];
        let a = c.compose(view, pts, &mut full);
        let b = c.compose_to(view, pts, pts, &mut canvas);
        match (a, b) {
            (Ok(a), Ok(b)) => {
                assert_eq!(a, b, "frame {i}");
                assert!(canvas.data() == &full[..], "frame {i}: the canvas differs from a full compose");
                assert_eq!(canvas.dirty(), b.region);
            }
            (Err(_), Err(_)) => assert!(canvas.data() == &photo[..], "frame {i}: on Err the canvas is the photo"),
            (a, b) => panic!("frame {i}: {a:?} vs {b:?}"),
        }
    }
    // A canvas of another compositor is reset to this photo first.
    let other_photo = noise_image(PW, PH, 4);
    let mut other = compositor(&other_photo, false);
    let pts = jaw_drop(&video_first(), 20.0);
    let frame = draw_face(VW, VH, &pts, &VIDEO_STYLE);
    let view = RgbaView::new("frame", &frame, VW, VH).unwrap();
    let info = other.compose_to(view, &pts, &pts, &mut canvas).unwrap();
    let mut full = vec![0u8; PW * PH * 4];
    other.compose(view, &pts, &mut full).unwrap();
    assert!(canvas.data() == &full[..], "{info:?}");
}

fn rotated(m: &MouthPoints, c: Pt, deg: f32, t: (f32, f32)) -> MouthPoints {
    let (s, co) = deg.to_radians().sin_cos();
    let mut o = *m;
    for p in o.0.iter_mut() {
        let (dx, dy) = (p.x - c.x, p.y - c.y);
        *p = Pt::new(c.x + co * dx - s * dy + t.0, c.y + s * dx + co * dy + t.1);
    }
    o
}

#[test]
fn shape_points_drive_the_shape_and_frame_points_the_sampling() {
    let photo = draw_face(PW, PH, &photo_points(), &PHOTO_STYLE);
    let style = Style { teeth: VIDEO_STYLE.mouth, ..VIDEO_STYLE };
    // Shape points equal to the frame points: the same as compose, bit for bit.
    let mut c = compositor(&photo, false);
    for (name, pts) in scenes() {
        let frame = draw_face(VW, VH, &pts, &style);
        let view = RgbaView::new("frame", &frame, VW, VH).unwrap();
        let (a, ia) = compose(&mut c, &frame, &pts);
        let copy = pts;
        let mut b = vec![0u8; PW * PH * 4];
        let ib = c.compose_shaped(view, &pts, &copy, &mut b).unwrap();
        assert_eq!(ia, ib, "{name}");
        assert!(a == b, "{name}");
    }
    // The reference frame turned and moved with its points (the same mouth
    // shape): its own points reshape the photo's mouth, the reference
    // points as shape points give the photo back.
    let first = video_first();
    let centre = first[P::P8_1];
    for (deg, t) in [(8.0, (6.0, -4.0)), (-12.0, (-10.0, 8.0)), (0.0, (25.0, 12.0))] {
        let moved = rotated(&first, centre, deg, t);
        let frame = draw_face(VW, VH, &moved, &style);
        let view = RgbaView::new("frame", &frame, VW, VH).unwrap();
        let mut out = vec![0u8; PW * PH * 4];
        let info = c.compose_shaped(view, &moved, &first, &mut out).unwrap();
        let stabilised = psnr(&out, &photo, PW, Some(info.region));
        let (raw, rinfo) = compose(&mut c, &frame, &moved);
        let unstabilised = psnr(&raw, &photo, PW, Some(rinfo.region));
        eprintln!(
            "reference turned {deg}° and moved {t:?}: PSNR against the photo {stabilised:.1} dB with the reference's shape, {unstabilised:.1} dB with the frame's own points"
        );
        assert!(stabilised >= 40.0, "{deg}: {stabilised}");
        if deg != 0.0 {
            assert!(unstabilised < stabilised, "{deg}: {unstabilised} vs {stabilised}");
        }
    }
    // Bad shape points are refused with a message; the output is the photo.
    let mut bad = first;
    bad[P::P2_3].x = f32::NAN;
    let frame = draw_face(VW, VH, &first, &style);
    let view = RgbaView::new("frame", &frame, VW, VH).unwrap();
    let mut out = vec![0u8; PW * PH * 4];
    let e = c.compose_shaped(view, &first, &bad, &mut out).unwrap_err();
    assert!(e.to_string().contains("shape points"), "{e}");
    assert!(out == photo);
}
