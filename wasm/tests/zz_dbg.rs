use talkface::compose::{ComposeParams, Compositor};
use talkface::points::fit_to_box;
use talkface::RgbaView;
#[test]
fn dbg() {
    let (w, h) = (512, 512);
    let photo_pts = fit_to_box(206.0, 330.0, 306.0, 362.0).unwrap();
    let first = fit_to_box(196.0, 320.0, 316.0, 356.0).unwrap();
    let photo = vec![128u8; w*h*4];
    let view = RgbaView::new("photo", &photo, w, h).unwrap();
    let mut comp = Compositor::new(view, &photo_pts, &first, ComposeParams::default()).unwrap();
    let mut out = vec![0u8; w * h * 4];
    let fview = RgbaView::new("frame", &photo, w, h).unwrap();
    let t = std::time::Instant::now();
    let info = comp.compose(fview, &first, &mut out).unwrap();
    eprintln!("{:?} {:?}", t.elapsed(), info);
    let t = std::time::Instant::now();
    for _ in 0..200 { comp.compose(fview, &first, &mut out).unwrap(); }
    eprintln!("{:?}", t.elapsed()/200);
}
