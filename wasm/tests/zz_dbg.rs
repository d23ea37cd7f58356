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
#[test]
fn micro() {
    use talkface::bilinear::Quad;
    use talkface::warp::DstQuad;
    use talkface::Pt;
    let q = Quad::new(Pt::new(10.0, 10.0), Pt::new(110.0, 14.0), Pt::new(104.0, 108.0), Pt::new(6.0, 100.0));
    let d = DstQuad::new(&q);
    let t = std::time::Instant::now();
    let mut n = 0usize; let mut acc = 0f32;
    for _ in 0..20 {
    for y in 0..120 { let mut prev = None; for x in 0..120 { let h = d.hit_near(x as f32, y as f32, prev); prev = h; if let Some((u,v)) = h { n += 1; acc += u + v; } } }
    }
    eprintln!("hit_near: {:.1} ns/call, {n} {acc}", t.elapsed().as_nanos() as f64 / (20.0*14400.0));
    let t = std::time::Instant::now();
    for _ in 0..20 {
    for y in 0..120 { for x in 0..120 { let h = d.hit(x as f32, y as f32); if let Some((u,v)) = h { n += 1; acc += u + v; } } }
    }
    eprintln!("hit: {:.1} ns/call, {n} {acc}", t.elapsed().as_nanos() as f64 / (20.0*14400.0));
}
#[test]
fn micro2() {
    use talkface::bilinear::{Quad, InverseBilinear};
    use talkface::Pt;
    let q = Quad::new(Pt::new(10.0, 10.0), Pt::new(110.0, 14.0), Pt::new(104.0, 108.0), Pt::new(6.0, 100.0));
    let inv = InverseBilinear::new(&q);
    for (name, lo, hi) in [("inside", 30, 80), ("outside", 115, 165)] {
        let t = std::time::Instant::now();
        let mut acc = 0f32; let mut n = 0;
        for _ in 0..50 { for y in lo..hi { for x in lo..hi { if let Some((u,v)) = inv.contains(x as f32, y as f32, 1e-4) { acc += u+v; n+=1; } } } }
        eprintln!("{name}: {:.1} ns/call {n} {acc}", t.elapsed().as_nanos() as f64 / (50.0*2500.0));
        let t = std::time::Instant::now();
        for _ in 0..50 { for y in lo..hi { for x in lo..hi { let (u,v) = inv.map(x as f32, y as f32); acc += u+v; } } }
        eprintln!("{name} map: {:.1} ns/call {acc}", t.elapsed().as_nanos() as f64 / (50.0*2500.0));
    }
}
#[test]
fn micro3() {
    let (w, h) = (181, 173);
    let keep: Vec<u8> = (0..w*h).map(|i| ((i % w) > 5 && (i / w) > 7) as u8).collect();
    let (mut d, mut a) = (Vec::new(), Vec::new());
    talkface::mouth_region::feather(&keep, w, h, 3.0, &mut d, &mut a);
    let t = std::time::Instant::now();
    for _ in 0..200 { talkface::mouth_region::feather(&keep, w, h, 3.0, &mut d, &mut a); }
    eprintln!("feather {:.3} ms {}", t.elapsed().as_secs_f64() * 1e3 / 200.0, a[1000]);
}
