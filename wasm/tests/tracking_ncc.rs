//! NCC (Eq. 1.1 / 3.1) against a straightforward brute-force γ.

use talkface::edges::Rect;
use talkface::frame::Plane;
use talkface::ncc::{gamma_at, Content, Integral, Matcher, Offsets, Template};

/// xorshift64*, fixed seed: the test owns its randomness.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: i64, hi: i64) -> i64 {
        lo + (self.next() % (hi - lo + 1) as u64) as i64
    }
}

fn plane(w: usize, h: usize, f: impl Fn(usize, usize) -> f32) -> Plane {
    let mut p = Plane::new(w, h);
    for y in 0..h {
        for x in 0..w {
            p.data[y * w + x] = f(x, y);
        }
    }
    p
}

/// Eq. 1.1 evaluated literally, in f64.
fn brute_gamma(a: &Plane, b: &Plane, at: (i64, i64), c: Content, dx: i32, dy: i32) -> f64 {
    let mut wv = Vec::new();
    let mut fv = Vec::new();
    for t in -c.t_start..=c.t_end {
        for s in -c.s_start..=c.s_end {
            let (xa, ya) = (at.0 + s as i64, at.1 + t as i64);
            let (xb, yb) = (xa + dx as i64, ya + dy as i64);
            wv.push(a.get(xa as usize, ya as usize) as f64);
            fv.push(b.get(xb as usize, yb as usize) as f64);
        }
    }
    let n = wv.len() as f64;
    let wm = wv.iter().sum::<f64>() / n;
    let fm = fv.iter().sum::<f64>() / n;
    let num: f64 = wv.iter().zip(&fv).map(|(w, f)| (w - wm) * (f - fm)).sum();
    let ew: f64 = wv.iter().map(|w| (w - wm).powi(2)).sum();
    let ef: f64 = fv.iter().map(|f| (f - fm).powi(2)).sum();
    if ew <= 1e-9 || ef <= 1e-9 {
        0.0
    } else {
        num / (ew * ef).sqrt()
    }
}

#[test]
fn hand_computed_2x2() {
    // Template [[1,2],[3,4]] (mean 2.5, w' = ±1.5, ±0.5, Σw'² = 5).
    let a = plane(3, 2, |x, y| [[1.0, 2.0, 0.0], [3.0, 4.0, 0.0]][y][x]);
    // Image rows [0,4,2] / [0,1,3]. At dx = 1 the patch is [[4,2],[1,3]]:
    // f' = 1.5, -0.5, -1.5, 0.5, Σw'f' = -2, Σf'² = 5, γ = -2/5 = -0.4.
    // At dx = 0 it is [[0,4],[0,1]]: Σw'f' = -0.5, Σf'² = 10.75, γ = -0.5/√53.75.
    let b = plane(3, 2, |x, y| [[0.0, 4.0, 2.0], [0.0, 1.0, 3.0]][y][x]);
    let mut integ = Integral::new();
    integ.build(&b, Rect { x0: 0, y0: 0, x1: 3, y1: 2 });
    let mut t = Template::new();
    let c = Content { s_start: 0, s_end: 1, t_start: 0, t_end: 1 };
    assert!(t.extract(&a, (0, 0), c));
    let g1 = gamma_at(&b, &integ, &t, 1, 0).unwrap();
    let g0 = gamma_at(&b, &integ, &t, 0, 0).unwrap();
    assert!((g1 - -0.4).abs() < 1e-6, "{g1}");
    assert!((g0 as f64 - -0.5 / 53.75f64.sqrt()).abs() < 1e-6, "{g0}");
    // dx = 2 would leave the image: not a candidate.
    assert!(gamma_at(&b, &integ, &t, 2, 0).is_none());
    let m = Matcher::new().search(&b, &integ, &t, Offsets { dx_min: 0, dx_max: 2, dy_min: 0, dy_max: 0 }, false);
    assert!(m.valid);
    assert_eq!((m.dx, m.dy), (0, 0));
}

#[test]
fn equals_brute_force_on_random_data() {
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    let (w, h) = (64usize, 56usize);
    for round in 0..12 {
        let a = {
            let mut p = Plane::new(w, h);
            for v in p.data.iter_mut() {
                *v = (rng.unit() * 255.0).floor() as f32;
            }
            p
        };
        // b: a shifted by a random amount plus noise, so the peak is meaningful.
        let (sx, sy) = (rng.range(-3, 3), rng.range(-3, 3));
        let mut b = Plane::new(w, h);
        for y in 0..h {
            for x in 0..w {
                let xs = (x as i64 - sx).clamp(0, w as i64 - 1) as usize;
                let ys = (y as i64 - sy).clamp(0, h as i64 - 1) as usize;
                b.data[y * w + x] = a.get(xs, ys) * 0.7 + (rng.unit() * 60.0) as f32 + 10.0;
            }
        }
        let mut integ = Integral::new();
        // Partial area in some rounds: the search must respect it.
        let area = if round % 2 == 0 {
            Rect { x0: 0, y0: 0, x1: w, y1: h }
        } else {
            Rect { x0: 3, y0: 2, x1: w - 1, y1: h - 4 }
        };
        integ.build(&b, area);
        let c = Content {
            s_start: rng.range(1, 9) as i32,
            s_end: rng.range(0, 9) as i32,
            t_start: rng.range(0, 9) as i32,
            t_end: rng.range(1, 9) as i32,
        };
        let at = (rng.range(16, 46), rng.range(16, 38));
        let mut t = Template::new();
        assert!(t.extract(&a, at, c));
        let off = Offsets::square(4);
        let mut best = (f64::MIN, 0, 0);
        for dy in off.dy_min..=off.dy_max {
            for dx in off.dx_min..=off.dx_max {
                let x0 = at.0 + dx as i64 - c.s_start as i64;
                let y0 = at.1 + dy as i64 - c.t_start as i64;
                let inside = x0 >= area.x0 as i64
                    && y0 >= area.y0 as i64
                    && x0 + c.width() as i64 <= area.x1 as i64
                    && y0 + c.height() as i64 <= area.y1 as i64;
                let g = gamma_at(&b, &integ, &t, dx, dy);
                if !inside {
                    assert!(g.is_none());
                    continue;
                }
                let bf = brute_gamma(&a, &b, at, c, dx, dy);
                let g = g.expect("inside offsets are candidates") as f64;
                assert!((g - bf).abs() < 1e-4, "round {round} ({dx},{dy}): {g} vs {bf}");
                if bf > best.0 {
                    best = (bf, dx, dy);
                }
            }
        }
        let mut matcher = Matcher::new();
        let m = matcher.search(&b, &integ, &t, off, true);
        assert_eq!((m.dx, m.dy), (best.1, best.2), "round {round}");
        // The whole γ map equals γ computed offset by offset.
        let (scores, _) = matcher.scores();
        for (k, &sc) in scores.iter().enumerate() {
            let dx = off.dx_min + (k % off.cols()) as i32;
            let dy = off.dy_min + (k / off.cols()) as i32;
            match gamma_at(&b, &integ, &t, dx, dy) {
                Some(g) => assert!((g - sc).abs() < 1e-4, "round {round} ({dx},{dy}): map {sc} vs {g}"),
                None => assert!(sc < -1.5),
            }
        }
        assert!((m.gamma as f64 - best.0).abs() < 1e-4);
        if area.x0 == 0 {
            assert_eq!((m.dx as i64, m.dy as i64), (sx, sy), "round {round}: true shift");
        }
    }
}

#[test]
fn subpixel_peak_of_a_shifted_smooth_image() {
    let blob = |x: f64, y: f64| {
        100.0
            + 80.0 * (-((x - 30.0).powi(2) + (y - 28.0).powi(2)) / 60.0).exp()
            + 30.0 * (x * 0.21).sin() * (y * 0.17).cos()
    };
    let a = plane(64, 64, |x, y| blob(x as f64, y as f64) as f32);
    let b = plane(64, 64, |x, y| blob(x as f64 - 1.3, y as f64 + 0.6) as f32);
    let mut integ = Integral::new();
    integ.build(&b, Rect { x0: 0, y0: 0, x1: 64, y1: 64 });
    let mut t = Template::new();
    t.extract(&a, (30, 30), Content::square(8));
    let m = Matcher::new().search(&b, &integ, &t, Offsets::square(3), true);
    let (ox, oy) = m.offset();
    assert!((ox - 1.3).abs() < 0.15 && (oy + 0.6).abs() < 0.15, "{ox} {oy}");
}

#[test]
fn template_is_clipped_at_the_border() {
    let a = plane(20, 20, |x, y| (x * 7 + y * 13 % 5) as f32);
    let mut t = Template::new();
    assert!(t.extract(&a, (1, 18), Content::square(5)));
    let c = t.content().unwrap();
    assert_eq!((c.s_start, c.s_end, c.t_start, c.t_end), (1, 5, 5, 1));
    assert!(!t.extract(&a, (-30, 5), Content::square(5)));
    let mut integ = Integral::new();
    integ.build(&a, Rect { x0: 0, y0: 0, x1: 20, y1: 20 });
    let m = Matcher::new().search(&a, &integ, &t, Offsets::square(3), true);
    assert!(!m.valid);
}
