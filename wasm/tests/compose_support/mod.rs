//! Helpers shared by the compose tests: a fixed-seed RNG, a synthetic mouth
//! image drawn from 26 points, PSNR.
#![allow(dead_code)]

use talkface::edges::Rect;
use talkface::points::{fit_to_box, MouthPoints};
use talkface::{Pt, P};

pub struct Rng(pub u64);
impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub fn f(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
}

fn in_poly(poly: &[Pt], x: f32, y: f32) -> bool {
    let mut inside = false;
    let n = poly.len();
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + n - 1) % n]);
        if (a.y > y) != (b.y > y) && x < (b.x - a.x) * (y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
    }
    inside
}

/// Colours of a synthetic face.
#[derive(Clone, Copy)]
pub struct Style {
    pub skin: [f32; 3],
    pub lip: [f32; 3],
    pub mouth: [f32; 3],
    pub teeth: [f32; 3],
    pub background: [f32; 3],
    /// Amplitude of the skin texture (0 = flat).
    pub texture: f32,
    pub seed: u64,
}

pub const PHOTO_STYLE: Style = Style {
    skin: [222.0, 178.0, 152.0],
    lip: [190.0, 80.0, 90.0],
    mouth: [40.0, 12.0, 18.0],
    teeth: [235.0, 232.0, 220.0],
    background: [70.0, 90.0, 60.0],
    texture: 10.0,
    seed: 11,
};

pub const VIDEO_STYLE: Style = Style {
    skin: [200.0, 160.0, 140.0],
    lip: [170.0, 95.0, 95.0],
    mouth: [35.0, 15.0, 20.0],
    teeth: [240.0, 240.0, 235.0],
    background: [150.0, 155.0, 160.0],
    texture: 6.0,
    seed: 23,
};

/// A face drawn from mouth points: skin inside an ellipse whose bottom is the
/// chin 2.1 and whose sides pass outside the cheek points, background
/// outside; lips between the outer and inner contours; the inner mouth dark,
/// with a band of upper teeth when it is open more than 6 px.
pub fn draw_face(w: usize, h: usize, m: &MouthPoints, st: &Style) -> Vec<u8> {
    let mut rng = Rng(st.seed);
    let mut img = vec![0u8; w * h * 4];
    let cx = m[P::P8_1].x;
    let hw = m.mw0() * 0.5;
    let chin = m[P::P2_1];
    // Face ellipse: centred 2.2 half-widths above the chin... radii chosen to include cheeks and nose.
    let ry = 3.2 * hw;
    let rx = 2.4 * hw;
    let cy = chin.y - ry;
    let upper: Vec<Pt> =
        [P::P8_4, P::P8_6, P::P8_9, P::P8_1, P::P8_10, P::P8_5, P::P8_3, P::P2_5, P::P2_6, P::P2_2, P::P2_7, P::P2_4]
            .iter()
            .map(|&p| m[p])
            .collect();
    let lower: Vec<Pt> = [
        P::P8_4,
        P::P84_88,
        P::P8_8,
        P::P88_82,
        P::P8_2,
        P::P82_87,
        P::P8_7,
        P::P87_83,
        P::P8_3,
        P::P2_5,
        P::P2_8,
        P::P2_3,
        P::P2_9,
        P::P2_4,
    ]
    .iter()
    .map(|&p| m[p])
    .collect();
    let inner: Vec<Pt> =
        [P::P2_4, P::P2_7, P::P2_2, P::P2_6, P::P2_5, P::P2_8, P::P2_3, P::P2_9].iter().map(|&p| m[p]).collect();
    let open = m[P::P2_3].y - m[P::P2_2].y;
    for y in 0..h {
        for x in 0..w {
            let (fx, fy) = (x as f32, y as f32);
            let e = ((fx - cx) / rx).powi(2) + ((fy - cy) / ry).powi(2);
            let noise = (rng.f() - 0.5) * st.texture;
            let shade = 0.03 * ((fx * 0.11).sin() + (fy * 0.07).cos());
            let mut c = if e <= 1.0 { st.skin } else { st.background };
            c = c.map(|v| v * (1.0 + shade) + noise);
            if in_poly(&inner, fx, fy) {
                c = if open > 6.0 && fy < m[P::P2_2].y + 0.25 * open && (fx - cx).abs() < 0.6 * hw {
                    st.teeth
                } else {
                    st.mouth
                };
            } else if in_poly(&upper, fx, fy) || in_poly(&lower, fx, fy) {
                c = st.lip.map(|v| v + noise * 0.5);
            }
            let i = (y * w + x) * 4;
            for k in 0..3 {
                img[i + k] = c[k].clamp(0.0, 255.0) as u8;
            }
            img[i + 3] = 255;
        }
    }
    img
}

/// The mouth with the jaw dropped by `n` px: the inner and outer lower lip
/// and the chin move down, the upper lip stays (the inner opening grows by n).
pub fn jaw_drop(m: &MouthPoints, n: f32) -> MouthPoints {
    let mut o = *m;
    for (p, k) in [
        (P::P2_9, 1.0),
        (P::P2_3, 1.0),
        (P::P2_8, 1.0),
        (P::P2_1, 1.0),
        (P::P84_88, 0.6),
        (P::P8_8, 0.9),
        (P::P88_82, 1.0),
        (P::P8_2, 1.0),
        (P::P82_87, 1.0),
        (P::P8_7, 0.9),
        (P::P87_83, 0.6),
    ] {
        o[p].y += n * k;
    }
    o
}

/// Random texture.
pub fn noise_image(w: usize, h: usize, seed: u64) -> Vec<u8> {
    let mut rng = Rng(seed);
    let mut v: Vec<u8> = (0..w * h * 4).map(|_| (rng.next_u64() >> 56) as u8).collect();
    for px in v.chunks_exact_mut(4) {
        px[3] = 255;
    }
    v
}

/// PSNR (dB) of the RGB channels over `r` (the whole image when `None`); infinite when equal.
pub fn psnr(a: &[u8], b: &[u8], w: usize, r: Option<Rect>) -> f64 {
    let h = a.len() / 4 / w;
    let r = r.unwrap_or(Rect { x0: 0, y0: 0, x1: w, y1: h });
    let mut se = 0f64;
    let mut n = 0usize;
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            let i = (y * w + x) * 4;
            for c in 0..3 {
                let d = a[i + c] as f64 - b[i + c] as f64;
                se += d * d;
                n += 1;
            }
        }
    }
    if n == 0 || se == 0.0 {
        return f64::INFINITY;
    }
    10.0 * (255.0f64 * 255.0 / (se / n as f64)).log10()
}

pub fn luma(img: &[u8], w: usize, x: usize, y: usize) -> f32 {
    let i = (y * w + x) * 4;
    0.299 * img[i] as f32 + 0.587 * img[i + 1] as f32 + 0.114 * img[i + 2] as f32
}

/// Writes an RGBA image as PNG when `TALKFACE_DUMP` names a directory (for looking at results).
pub fn dump(name: &str, img: &[u8], w: usize, h: usize) {
    if let Ok(dir) = std::env::var("TALKFACE_DUMP") {
        let _ = std::fs::create_dir_all(&dir);
        let path = std::path::Path::new(&dir).join(name);
        if let Some(buf) = image::RgbaImage::from_raw(w as u32, h as u32, img.to_vec()) {
            let _ = buf.save(path);
        }
    }
}

/// The synthetic scene of the compose tests: a 320² photo with an 80 px
/// mouth and a 400×360 video whose first frame has a 120 px mouth of
/// another aspect ratio.
pub const PW: usize = 320;
pub const PH: usize = 320;
pub const VW: usize = 400;
pub const VH: usize = 360;

/// The photo's points in the synthetic scene (MW0 80).
pub fn photo_points() -> MouthPoints {
    fit_to_box(120.0, 200.0, 200.0, 226.0).unwrap()
}

/// The video's first-frame points in the synthetic scene (MW0 120).
pub fn video_first() -> MouthPoints {
    fit_to_box(150.0, 150.0, 270.0, 182.0).unwrap()
}
