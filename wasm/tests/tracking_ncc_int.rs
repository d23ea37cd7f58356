//! The integer NCC kernel (8-bit planes, `ncc_int`) against the f32 path and
//! a brute-force γ: same γ maps, same best offsets, defined results at the
//! edges.

use talkface::edges::Rect;
use talkface::frame::Plane;
use talkface::ncc::{Content, Integral, Matcher, Offsets, Template};
use talkface::ncc_int::MAX_INT_PIXELS;

/// xorshift64*, fixed seed.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next() % (hi - lo + 1) as u64) as i64
    }
}

/// A random 8-bit plane, smoothed a little so that peaks are meaningful.
fn random_plane(rng: &mut Rng, w: usize, h: usize) -> Plane {
    let raw: Vec<f32> = (0..w * h).map(|_| rng.range(0, 255) as f32).collect();
    let mut p = Plane::new(w, h);
    for y in 0..h {
        for x in 0..w {
            let x1 = (x + 1).min(w - 1);
            let y1 = (y + 1).min(h - 1);
            let s = raw[y * w + x] + raw[y * w + x1] + raw[y1 * w + x] + raw[y1 * w + x1];
            p.data[y * w + x] = (s / 4.0).round();
        }
    }
    p
}

/// γ of Eq. 1.1 literally, in f64.
fn brute(a: &Plane, b: &Plane, at: (i64, i64), c: Content, dx: i32, dy: i32) -> f64 {
    let (mut wv, mut fv) = (Vec::new(), Vec::new());
    for t in -c.t_start..=c.t_end {
        for s in -c.s_start..=c.s_end {
            let (xa, ya) = (at.0 + s as i64, at.1 + t as i64);
            wv.push(a.get(xa as usize, ya as usize) as f64);
            fv.push(b.get((xa + dx as i64) as usize, (ya + dy as i64) as usize) as f64);
        }
    }
    let n = wv.len() as f64;
    let (wm, fm) = (wv.iter().sum::<f64>() / n, fv.iter().sum::<f64>() / n);
    let num: f64 = wv.iter().zip(&fv).map(|(w, f)| (w - wm) * (f - fm)).sum();
    let ew: f64 = wv.iter().map(|w| (w - wm).powi(2)).sum();
    let ef: f64 = fv.iter().map(|f| (f - fm).powi(2)).sum();
    if ew <= 1e-9 || ef <= 1e-9 {
        0.0
    } else {
        num / (ew * ef).sqrt()
    }
}

/// Searches with both paths and checks the γ maps agree; returns (integer, f32) matches.
fn both(cur: &Plane, integ: &Integral, t: &Template, off: Offsets, what: &str) -> (f32, usize) {
    let mut mi = Matcher::new();
    let mut mf = Matcher::new();
    mf.set_integer_kernel(false);
    let a = mi.search(cur, integ, t, off, true);
    let b = mf.search(cur, integ, t, off, true);
    let (si, _) = mi.scores();
    let (sf, _) = mf.scores();
    assert_eq!(si.len(), sf.len());
    let mut worst = 0.0f32;
    let mut valid = 0;
    for (k, (&x, &y)) in si.iter().zip(sf).enumerate() {
        assert!(x.is_finite() && y.is_finite(), "{what}: NaN at {k}");
        assert_eq!(x < -1.5, y < -1.5, "{what}: candidates differ at {k}: {x} vs {y}");
        if x > -1.5 {
            valid += 1;
            worst = worst.max((x - y).abs());
        }
    }
    assert!(worst <= 1e-5, "{what}: γ maps differ by {worst}");
    assert_eq!(a.valid, b.valid, "{what}");
    if a.valid {
        // Same best offset unless two γ are within the rounding of each other.
        if (a.dx, a.dy) != (b.dx, b.dy) {
            assert!((a.gamma - b.gamma).abs() <= 2e-5, "{what}: best {a:?} vs {b:?}");
        }
    }
    (worst, valid)
}

#[test]
fn integer_and_f32_paths_agree_on_random_planes() {
    let mut rng = Rng(0x0DDB_A11C_0FFE_E123);
    let mut checked = 0;
    let mut worst = 0.0f32;
    for round in 0..60 {
        let (w, h) = (rng.range(9, 90) as usize, rng.range(9, 70) as usize);
        let a = random_plane(&mut rng, w, h);
        let b = random_plane(&mut rng, w, h);
        let area = if round % 3 == 0 {
            Rect { x0: 0, y0: 0, x1: w, y1: h }
        } else {
            let x0 = rng.range(0, 3) as usize;
            let y0 = rng.range(0, 3) as usize;
            Rect { x0, y0, x1: w - rng.range(0, 3) as usize, y1: h - rng.range(0, 3) as usize }
        };
        let mut integ = Integral::new();
        integ.build(&b, area);
        assert!(integ.pixels().is_some(), "8-bit plane: the integer copy exists");
        // Odd and even widths, not multiples of 8; anchors anywhere, also on the border.
        let c = Content {
            s_start: rng.range(0, 12) as i32,
            s_end: rng.range(0, 12) as i32,
            t_start: rng.range(0, 12) as i32,
            t_end: rng.range(0, 12) as i32,
        };
        let at = (rng.range(0, w as i64 - 1), rng.range(0, h as i64 - 1));
        let mut t = Template::new();
        assert!(t.extract(&a, at, c));
        let r = rng.range(0, 5) as i32;
        let off = Offsets::square(r).shifted(rng.range(-2, 2) as i32, rng.range(-2, 2) as i32);
        let (wst, n) = both(&b, &integ, &t, off, &format!("round {round} {w}x{h} {c:?} at {at:?}"));
        worst = worst.max(wst);
        checked += n;
    }
    assert!(checked > 500, "only {checked} offsets were candidates");
    println!("integer vs f32 path: {checked} offsets, worst |Δγ| = {worst:e}");
}

#[test]
fn integer_path_equals_brute_force() {
    let mut rng = Rng(0x5EED_0000_0000_0042);
    let (w, h) = (61usize, 47usize);
    for round in 0..10 {
        let a = random_plane(&mut rng, w, h);
        let b = random_plane(&mut rng, w, h);
        let mut integ = Integral::new();
        integ.build(&b, Rect { x0: 0, y0: 0, x1: w, y1: h });
        let c = Content {
            s_start: rng.range(1, 13) as i32,
            s_end: rng.range(1, 13) as i32,
            t_start: rng.range(1, 13) as i32,
            t_end: rng.range(1, 13) as i32,
        };
        let at = (rng.range(16, 44), rng.range(16, 30));
        let mut t = Template::new();
        assert!(t.extract(&a, at, c));
        let off = Offsets::square(3);
        let mut m = Matcher::new();
        m.search(&b, &integ, &t, off, false);
        let (scores, _) = m.scores();
        for (k, &g) in scores.iter().enumerate() {
            let dx = off.dx_min + (k % off.cols()) as i32;
            let dy = off.dy_min + (k / off.cols()) as i32;
            let bf = brute(&a, &b, at, c, dx, dy);
            assert!((g as f64 - bf).abs() < 2e-6, "round {round} ({dx},{dy}): {g} vs {bf}");
        }
    }
}

#[test]
fn fractional_planes_use_the_f32_path() {
    let mut rng = Rng(77);
    let (w, h) = (40usize, 36usize);
    let a = random_plane(&mut rng, w, h);
    let mut b = random_plane(&mut rng, w, h);
    let mut integ = Integral::new();
    integ.build(&b, Rect { x0: 0, y0: 0, x1: w, y1: h });
    assert!(integ.pixels().is_some());
    // One resampled value in the area: no integer copy, and the same γ as before to rounding.
    b.data[20 * w + 20] += 0.25;
    integ.build(&b, Rect { x0: 0, y0: 0, x1: w, y1: h });
    assert!(integ.pixels().is_none());
    let mut t = Template::new();
    assert!(t.extract(&a, (20, 18), Content::square(6)));
    both(&b, &integ, &t, Offsets::square(3), "fractional image");
    // A fractional template over an 8-bit image.
    let mut af = a.clone();
    af.data[18 * w + 20] += 0.5;
    b.data[20 * w + 20] -= 0.25;
    integ.build(&b, Rect { x0: 0, y0: 0, x1: w, y1: h });
    assert!(integ.pixels().is_some());
    assert!(t.extract(&af, (20, 18), Content::square(6)));
    both(&b, &integ, &t, Offsets::square(3), "fractional template");
    // Values outside 0..=255 also use the f32 path.
    b.data[3] = 300.0;
    integ.build(&b, Rect { x0: 0, y0: 0, x1: w, y1: h });
    assert!(integ.pixels().is_none());
}

#[test]
fn windows_too_large_for_i32_use_the_f32_path() {
    // 183² > MAX_INT_PIXELS: the f32 path, same result as forcing it.
    let side = 183usize;
    assert!(side * side > MAX_INT_PIXELS);
    let mut rng = Rng(9);
    let a = random_plane(&mut rng, side + 8, side + 8);
    let mut integ = Integral::new();
    integ.build(&a, Rect { x0: 0, y0: 0, x1: side + 8, y1: side + 8 });
    let mut t = Template::new();
    assert!(t.extract(&a, (95, 95), Content::square(91)));
    let (_, n) = both(&a, &integ, &t, Offsets::square(2), "large window");
    assert_eq!(n, 25);
    let m = Matcher::new().search(&a, &integ, &t, Offsets::square(2), false);
    assert_eq!((m.dx, m.dy), (0, 0));
    assert!(m.gamma > 0.9999);
}

#[test]
fn flat_windows_are_zero_and_nothing_is_nan() {
    let (w, h) = (30usize, 30usize);
    let mut rng = Rng(3);
    let tex = random_plane(&mut rng, w, h);
    let flat = Plane { data: vec![128.0; w * h], width: w, height: h };
    let mut integ = Integral::new();
    // Flat template over a textured image, textured template over a flat image.
    for (src, cur) in [(&flat, &tex), (&tex, &flat), (&flat, &flat)] {
        integ.build(cur, Rect { x0: 0, y0: 0, x1: w, y1: h });
        let mut t = Template::new();
        assert!(t.extract(src, (15, 15), Content::square(5)));
        let mut m = Matcher::new();
        let r = m.search(cur, &integ, &t, Offsets::square(3), true);
        assert!(r.valid);
        assert_eq!((r.dx, r.dy, r.gamma), (0, 0, 0.0));
        assert!(m.scores().0.iter().all(|&g| g == 0.0));
    }
    // Black and white extremes: exact, finite.
    let bw =
        Plane { data: (0..w * h).map(|i| if (i / 7) % 2 == 0 { 0.0 } else { 255.0 }).collect(), width: w, height: h };
    integ.build(&bw, Rect { x0: 0, y0: 0, x1: w, y1: h });
    let mut t = Template::new();
    assert!(t.extract(&bw, (14, 14), Content::square(9)));
    both(&bw, &integ, &t, Offsets::square(4), "black and white");
}

#[test]
fn tiny_images_do_not_panic() {
    let mut rng = Rng(11);
    for (w, h) in [(1usize, 1usize), (2, 1), (1, 3), (3, 2), (8, 1), (9, 9)] {
        let a = random_plane(&mut rng, w, h);
        let mut integ = Integral::new();
        for area in [
            Rect { x0: 0, y0: 0, x1: w, y1: h },
            Rect { x0: 0, y0: 0, x1: 0, y1: 0 },
            Rect { x0: 5, y0: 5, x1: 50, y1: 50 },
        ] {
            integ.build(&a, area);
            for c in [
                Content::square(0),
                Content::square(1),
                Content::square(4),
                Content { s_start: 0, s_end: 9, t_start: 2, t_end: 0 },
            ] {
                for at in [(0i64, 0i64), (w as i64 - 1, h as i64 - 1), (-1, 0), (w as i64, 0)] {
                    let mut t = Template::new();
                    t.extract(&a, at, c);
                    for off in [
                        Offsets::square(0),
                        Offsets::square(3),
                        Offsets { dx_min: 2, dx_max: -2, dy_min: 0, dy_max: 0 },
                    ] {
                        let mut m = Matcher::new();
                        let r = m.search(&a, &integ, &t, off, true);
                        assert!(r.gamma.is_finite() && r.sub_x.is_finite() && r.sub_y.is_finite());
                        assert!(m.scores().0.iter().all(|g| g.is_finite()));
                        both(&a, &integ, &t, off, "tiny");
                    }
                }
            }
        }
    }
}
