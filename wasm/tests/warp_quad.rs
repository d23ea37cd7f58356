//! Alg. 4.1 backward warping of one quad (thesis §4.3.3).

use talkface::bilinear::Quad;
use talkface::warp::{sample_bilinear, warp_quad, RgbaMut};
use talkface::{Pt, RgbaView};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

fn noise(w: usize, h: usize, seed: u64) -> Vec<u8> {
    let mut rng = Rng(seed);
    (0..w * h * 4).map(|_| (rng.next() >> 56) as u8).collect()
}

fn inside_convex(q: &Quad, x: f32, y: f32) -> bool {
    let p = &q.0;
    let mut sign = 0.0f32;
    for i in 0..4 {
        let (a, b) = (p[i], p[(i + 1) % 4]);
        let c = (b.x - a.x) * (y - a.y) - (b.y - a.y) * (x - a.x);
        if c.abs() < 1e-3 {
            continue;
        }
        if sign == 0.0 {
            sign = c.signum();
        } else if c.signum() != sign {
            return false;
        }
    }
    true
}

#[test]
fn warping_a_quad_onto_itself_reproduces_the_source() {
    let (w, h) = (64, 48);
    let src = noise(w, h, 7);
    let view = RgbaView::new("src", &src, w, h).unwrap();
    let q = Quad::new(Pt::new(5.3, 4.1), Pt::new(50.2, 9.7), Pt::new(44.6, 40.9), Pt::new(9.8, 33.0));
    let mut dst = vec![7u8; w * h * 4];
    let mut out = RgbaMut::new("dst", &mut dst, w, h).unwrap();
    let r = warp_quad(&view, &q, &mut out, &q, |_, _| 1.0).unwrap();
    assert!(r.x0 >= 5 && r.x1 <= 51 && r.y0 >= 4 && r.y1 <= 42, "{r:?}");
    let (mut inside, mut outside) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) * 4;
            if inside_convex(&q, x as f32, y as f32) {
                assert_eq!(&dst[i..i + 4], &src[i..i + 4], "pixel ({x},{y})");
                inside += 1;
            } else {
                let strictly_out =
                    !inside_convex(&q, x as f32 + 0.01, y as f32) || !inside_convex(&q, x as f32 - 0.01, y as f32);
                if strictly_out && dst[i..i + 4] == [7, 7, 7, 7] {
                    outside += 1;
                }
            }
        }
    }
    assert!(inside > 1000, "{inside}");
    assert!(outside > 1000, "pixels outside the quad must be left alone: {outside}");
}

#[test]
fn affine_case_matches_the_analytic_map() {
    // Source image: R = 2x + 10, G = 3y + 5 (linear, so bilinear sampling is exact).
    let (w, h) = (100, 80);
    let mut src = vec![255u8; w * h * 4];
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) * 4;
            src[i] = (2 * x + 10).min(255) as u8;
            src[i + 1] = (3 * y + 5).min(255) as u8;
        }
    }
    let view = RgbaView::new("src", &src, w, h).unwrap();
    // Source parallelogram and its image under the affine map M(p) = L·p + t.
    let s = Quad::new(Pt::new(10.0, 10.0), Pt::new(60.0, 14.0), Pt::new(66.0, 60.0), Pt::new(16.0, 56.0));
    let (l11, l12, l21, l22, tx, ty) = (0.8f32, -0.3f32, 0.25f32, 0.9f32, 20.0f32, -2.0f32);
    let m = |p: Pt| Pt::new(l11 * p.x + l12 * p.y + tx, l21 * p.x + l22 * p.y + ty);
    let d = Quad(s.0.map(m));
    let det = l11 * l22 - l12 * l21;
    let m_inv = |p: Pt| {
        let (x, y) = (p.x - tx, p.y - ty);
        Pt::new((l22 * x - l12 * y) / det, (-l21 * x + l11 * y) / det)
    };
    let mut dst = vec![0u8; w * h * 4];
    let mut out = RgbaMut::new("dst", &mut dst, w, h).unwrap();
    warp_quad(&view, &s, &mut out, &d, |_, _| 1.0).unwrap();
    let mut n = 0;
    for y in 0..h {
        for x in 0..w {
            if !inside_convex(&d, x as f32, y as f32) {
                continue;
            }
            let sp = m_inv(Pt::new(x as f32, y as f32));
            let i = (y * w + x) * 4;
            let want_r = 2.0 * sp.x + 10.0;
            let want_g = 3.0 * sp.y + 5.0;
            if want_r > 254.0 || want_g > 254.0 {
                continue;
            }
            assert!((dst[i] as f32 - want_r).abs() <= 0.51, "({x},{y}) R {} vs {want_r}", dst[i]);
            assert!((dst[i + 1] as f32 - want_g).abs() <= 0.51, "({x},{y}) G {} vs {want_g}", dst[i + 1]);
            n += 1;
        }
    }
    assert!(n > 500, "{n}");
}

#[test]
fn three_by_three_by_hand() {
    // Source 3×3, red channel:
    //   0  30  60
    //  90 120 150
    // 180 210 240
    let mut src = vec![255u8; 3 * 3 * 4];
    for k in 0..9 {
        src[k * 4] = (30 * k) as u8;
    }
    let view = RgbaView::new("src", &src, 3, 3).unwrap();
    // Destination 5×5; the whole source square (0,0)-(2,2) onto (0,0)-(4,4):
    // destination (x, y) samples the source at (x/2, y/2).
    let s = Quad::new(Pt::new(0.0, 0.0), Pt::new(2.0, 0.0), Pt::new(2.0, 2.0), Pt::new(0.0, 2.0));
    let d = Quad::new(Pt::new(0.0, 0.0), Pt::new(4.0, 0.0), Pt::new(4.0, 4.0), Pt::new(0.0, 4.0));
    let mut dst = vec![0u8; 5 * 5 * 4];
    let mut out = RgbaMut::new("dst", &mut dst, 5, 5).unwrap();
    warp_quad(&view, &s, &mut out, &d, |_, _| 1.0).unwrap();
    let red = |x: usize, y: usize| dst[(y * 5 + x) * 4];
    assert_eq!(red(0, 0), 0);
    assert_eq!(red(1, 0), 15); // (0 + 30) / 2
    assert_eq!(red(2, 0), 30);
    assert_eq!(red(1, 1), 60); // (0 + 30 + 90 + 120) / 4
    assert_eq!(red(4, 4), 240);
    assert_eq!(red(3, 4), 225); // (210 + 240) / 2
    assert_eq!(red(2, 3), 165); // (120 + 210) / 2
}

#[test]
fn weight_blends_and_zero_weight_leaves_pixels() {
    let (w, h) = (20, 20);
    let src = vec![200u8; w * h * 4];
    let view = RgbaView::new("src", &src, w, h).unwrap();
    let q = Quad::new(Pt::new(2.0, 2.0), Pt::new(17.0, 2.0), Pt::new(17.0, 17.0), Pt::new(2.0, 17.0));
    let mut dst = vec![100u8; w * h * 4];
    let mut out = RgbaMut::new("dst", &mut dst, w, h).unwrap();
    // Left half α = 0.5, right half α = 0.
    warp_quad(&view, &q, &mut out, &q, |u, _| if u < 0.5 { 0.5 } else { 0.0 }).unwrap();
    assert_eq!(dst[(10 * w + 4) * 4], 150);
    assert_eq!(dst[(10 * w + 15) * 4], 100);
    assert_eq!(dst[0], 100);
}

#[test]
fn absurd_quads_do_not_panic() {
    let (w, h) = (16, 16);
    let src = noise(w, h, 3);
    let view = RgbaView::new("src", &src, w, h).unwrap();
    let mut dst = vec![0u8; w * h * 4];
    let quads = [
        Quad([Pt::new(8.0, 8.0); 4]),
        Quad::new(Pt::new(0.0, 0.0), Pt::new(15.0, 15.0), Pt::new(15.0, 0.0), Pt::new(0.0, 15.0)),
        Quad::new(Pt::new(-1e9, 0.0), Pt::new(1e9, 0.0), Pt::new(1e9, 1e9), Pt::new(-1e9, 1e9)),
        Quad::new(Pt::new(f32::NAN, 0.0), Pt::new(3.0, 0.0), Pt::new(3.0, 3.0), Pt::new(0.0, 3.0)),
        Quad::new(Pt::new(1.0, 1.0), Pt::new(14.0, 1.0), Pt::new(1.0, 1.0), Pt::new(14.0, 14.0)),
    ];
    for dq in quads.iter() {
        for sq in quads.iter() {
            let mut out = RgbaMut::new("dst", &mut dst, w, h).unwrap();
            let _ = warp_quad(&view, sq, &mut out, dq, |_, _| 1.0);
        }
    }
    assert!(sample_bilinear(&view, 1e30, -1e30).iter().all(|v| v.is_finite()));
}
