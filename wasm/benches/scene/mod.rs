//! The synthetic scene of the compose bench and `examples/compose_probe.rs`:
//! a face-like image drawn from 26 points, and a mouth opened by n px.
use talkface::points::MouthPoints;
use talkface::P;

/// A face-like test image: skin with texture, lips, a dark inner mouth, background below the chin.
pub fn face(w: usize, h: usize, m: &MouthPoints, seed: u32) -> Vec<u8> {
    let mut img = vec![0u8; w * h * 4];
    let mut s = seed;
    let cx = m[P::P8_1].x;
    let hw = m.mw0() * 0.5;
    let (ry, rx) = (3.2 * hw, 2.4 * hw);
    let cy = m[P::P2_1].y - ry;
    for y in 0..h {
        for x in 0..w {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            let n = (s >> 24) as f32 / 25.0;
            let (fx, fy) = (x as f32, y as f32);
            let inside = ((fx - cx) / rx).powi(2) + ((fy - cy) / ry).powi(2) <= 1.0;
            let mut c = if inside { [220.0, 176.0, 150.0] } else { [70.0, 90.0, 60.0] };
            let lip_top = m[P::P8_1].y;
            let lip_bot = m[P::P8_2].y;
            if (fx - cx).abs()
                < hw * (1.0 - ((fy - (lip_top + lip_bot) * 0.5) / (lip_bot - lip_top)).powi(2) * 2.0).max(0.0)
            {
                c = if fy > m[P::P2_2].y && fy < m[P::P2_3].y { [40.0, 12.0, 18.0] } else { [190.0, 80.0, 90.0] };
            }
            let i = (y * w + x) * 4;
            for k in 0..3 {
                img[i + k] = (c[k] + n).min(255.0) as u8;
            }
            img[i + 3] = 255;
        }
    }
    img
}

/// The mouth opened by `n` px: the lower lip and chin drop, the corners
/// partly.
pub fn open(m: &MouthPoints, n: f32) -> MouthPoints {
    let mut o = *m;
    for p in [P::P2_9, P::P2_3, P::P2_8, P::P2_1, P::P88_82, P::P8_2, P::P82_87] {
        o[p].y += n;
    }
    for p in [P::P8_8, P::P8_7] {
        o[p].y += 0.9 * n;
    }
    for p in [P::P84_88, P::P87_83] {
        o[p].y += 0.6 * n;
    }
    o
}
