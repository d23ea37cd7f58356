//! Property tests of the bilinear map and its inverse (thesis §4.3, Eq. 4.1–4.15).
//! A fixed-seed RNG written here keeps the runs reproducible.

use talkface::bilinear::{InverseBilinear, Quad, UV_CLAMP, UV_TOL};
use talkface::Pt;

/// SplitMix64: small, fixed-seed, good enough for test inputs.
struct Rng(u64);
impl Rng {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn f(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.f()
    }
}

fn dist(a: Pt, b: Pt) -> f32 {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt()
}

fn random_convex(rng: &mut Rng) -> Quad {
    loop {
        let cx = rng.range(0.0, 640.0);
        let cy = rng.range(0.0, 480.0);
        let size = rng.range(3.0, 150.0);
        let aspect = rng.range(0.15, 1.0);
        let rot = rng.range(0.0, std::f32::consts::TAU);
        let mut angles = [0f32; 4];
        for (i, a) in angles.iter_mut().enumerate() {
            *a = (i as f32 + rng.range(-0.4, 0.4)) * std::f32::consts::FRAC_PI_2;
        }
        let mut pts = [Pt::default(); 4];
        for (p, &a) in pts.iter_mut().zip(angles.iter()) {
            let r = size * rng.range(0.5, 1.0);
            let (x, y) = (r * a.cos(), r * aspect * a.sin());
            *p = Pt::new(cx + x * rot.cos() - y * rot.sin(), cy + x * rot.sin() + y * rot.cos());
        }
        let q = Quad(pts);
        if q.is_strictly_convex() && q.signed_area2().abs() > 1.0 {
            return q;
        }
    }
}

#[test]
fn inverse_of_forward_is_identity_on_random_convex_quads() {
    let mut rng = Rng(0x7a1f_ace5);
    let mut worst = 0f32;
    let mut n = 0;
    for _ in 0..2000 {
        let q = random_convex(&mut rng);
        let inv = InverseBilinear::new(&q);
        for _ in 0..8 {
            let (u, v) = (rng.f(), rng.f());
            let p = q.forward(u, v);
            let (u2, v2) = inv.map(p.x, p.y);
            let p2 = q.forward(u2, v2);
            worst = worst.max(dist(p, p2));
            assert!(dist(p, p2) < 1e-3, "quad {q:?}: ({u},{v}) -> {p:?} -> ({u2},{v2}) -> {p2:?}");
            assert!(inv.contains(p.x, p.y, UV_TOL).is_some(), "inside point reported outside: {q:?} ({u},{v})");
            n += 1;
        }
    }
    assert!(n >= 1000);
    eprintln!("worst round-trip error over {n} points: {worst:e} px");
}

#[test]
fn parallelograms_rectangles_and_trapezoids_solve_the_linear_case() {
    // E = 0 and H = 0 for every parallelogram; a trapezoid has one of them 0.
    let mut rng = Rng(42);
    for i in 0..600 {
        let o = Pt::new(rng.range(0.0, 500.0), rng.range(0.0, 500.0));
        let e1 = Pt::new(rng.range(-80.0, 80.0), rng.range(-80.0, 80.0));
        let mut e2 = Pt::new(-e1.y * rng.range(0.2, 2.0), e1.x * rng.range(0.2, 2.0));
        if i % 3 == 1 {
            e2 = Pt::new(e2.x + e1.x * 0.3, e2.y + e1.y * 0.3); // shear: parallelogram
        }
        let k = if i % 3 == 2 { rng.range(0.3, 1.7) } else { 1.0 }; // trapezoid: top edge scaled
        let q = Quad::new(
            o,
            Pt::new(o.x + e1.x, o.y + e1.y),
            Pt::new(o.x + e2.x + k * e1.x, o.y + e2.y + k * e1.y),
            Pt::new(o.x + e2.x, o.y + e2.y),
        );
        if q.signed_area2().abs() < 1.0 {
            continue;
        }
        let inv = InverseBilinear::new(&q);
        for _ in 0..5 {
            let (u, v) = (rng.f(), rng.f());
            let p = q.forward(u, v);
            let (u2, v2) = inv.map(p.x, p.y);
            assert!(dist(p, q.forward(u2, v2)) < 1e-3, "{q:?} ({u},{v}) -> ({u2},{v2})");
            assert!((u - u2).abs() < 1e-3 && (v - v2).abs() < 1e-3, "{q:?} ({u},{v}) -> ({u2},{v2})");
        }
    }
}

#[test]
fn hand_computed_quad() {
    // A(0,0) B(4,0) C(6,3) D(0,3): a = 6−4+0−0 = 2, b = 4, c = 0, d = 0,
    // e = 3−0+0−3 = 0, f = 0, g = 3, h = 0, so T(u,v) = (2uv + 4u, 3v).
    let q = Quad::new(Pt::new(0.0, 0.0), Pt::new(4.0, 0.0), Pt::new(6.0, 3.0), Pt::new(0.0, 3.0));
    let k = q.coeffs();
    assert_eq!([k.a, k.b, k.c, k.d, k.e, k.f, k.g, k.h], [2.0, 4.0, 0.0, 0.0, 0.0, 0.0, 3.0, 0.0]);
    // For (3.5, 1.5): H = ag − ce = 6, I = 9, J = −6: 6v² + 9v − 6 = 0, v = (−9 + 15)/12 = 0.5;
    // E = af − be = 0, so the u equation is linear: −15u + 10.5 = 0, u = 0.7.
    let (u, v) = q.inverse(Pt::new(3.5, 1.5));
    assert!((u - 0.7).abs() < 1e-6 && (v - 0.5).abs() < 1e-6, "({u}, {v})");
    let p = q.forward(0.7, 0.5);
    assert!((p.x - 3.5).abs() < 1e-6 && (p.y - 1.5).abs() < 1e-6);
    // Corners.
    for (uv, c) in [((0.0, 0.0), 0), ((1.0, 0.0), 1), ((1.0, 1.0), 2), ((0.0, 1.0), 3)] {
        let p = q.forward(uv.0, uv.1);
        assert!(dist(p, q.0[c]) < 1e-6);
        let (u, v) = q.inverse(q.0[c]);
        assert!((u - uv.0).abs() < 1e-5 && (v - uv.1).abs() < 1e-5, "corner {c}: ({u},{v})");
    }
    // A point outside maps outside [0,1]².
    let inv = InverseBilinear::new(&q);
    assert!(inv.contains(7.0, 1.0, UV_TOL).is_none());
    assert!(inv.contains(-0.5, 1.0, UV_TOL).is_none());
    assert!(inv.contains(0.0, 1.0, UV_TOL).is_some(), "a point on an edge is inside");
}

fn finite_in_range((u, v): (f32, f32)) -> bool {
    u.is_finite() && v.is_finite() && (UV_CLAMP.0..=UV_CLAMP.1).contains(&u) && (UV_CLAMP.0..=UV_CLAMP.1).contains(&v)
}

#[test]
fn degenerate_concave_and_crossed_quads_give_finite_output() {
    let mut rng = Rng(0xdead_beef);
    let mut exact_hits = 0;
    let mut tries = 0;
    for i in 0..3000 {
        let base = Pt::new(rng.range(-100.0, 700.0), rng.range(-100.0, 600.0));
        let s = rng.range(0.0, 120.0);
        let mut pts = [Pt::default(); 4];
        for p in pts.iter_mut() {
            *p = Pt::new(base.x + rng.range(-s, s), base.y + rng.range(-s, s));
        }
        match i % 6 {
            0 => pts[3] = pts[0], // triangle: D = A
            1 => pts[2] = pts[1], // triangle: C = B
            2 => pts = [base; 4], // collapsed to a point
            3 => {
                // all four on one line
                let d = Pt::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0));
                for (k, p) in pts.iter_mut().enumerate() {
                    let t = rng.range(-s, s) + k as f32;
                    *p = Pt::new(base.x + d.x * t, base.y + d.y * t);
                }
            }
            4 => pts.swap(1, 2), // typically self-intersecting (bow tie)
            _ => {}              // random: concave, crossed or convex
        }
        let q = Quad(pts);
        let inv = InverseBilinear::new(&q);
        for _ in 0..6 {
            let p = Pt::new(
                base.x + rng.range(-3.0 * s - 5.0, 3.0 * s + 5.0),
                base.y + rng.range(-3.0 * s - 5.0, 3.0 * s + 5.0),
            );
            assert!(finite_in_range(inv.map(p.x, p.y)), "{q:?} at {p:?}: {:?}", inv.map(p.x, p.y));
            if let Some(uv) = inv.contains(p.x, p.y, UV_TOL) {
                assert!(finite_in_range(uv));
            }
            // Far away and extreme queries.
            assert!(finite_in_range(inv.map(1e30, -1e30)));
            assert!(finite_in_range(inv.map(f32::NAN, 0.0)));
        }
        // Points of the quad itself have an exact preimage, whatever its shape.
        if i % 6 == 4 || i % 6 == 5 || i % 6 <= 1 {
            for _ in 0..4 {
                let (u, v) = (rng.f(), rng.f());
                let p = q.forward(u, v);
                let uv = inv.map(p.x, p.y);
                assert!(finite_in_range(uv));
                tries += 1;
                if dist(q.forward(uv.0, uv.1), p) < 1e-3 {
                    exact_hits += 1;
                }
            }
        }
    }
    // Collapsed and crossed quads are not injective near their folds; nearly all
    // points still get an exact preimage.
    assert!(exact_hits as f32 >= 0.99 * tries as f32, "{exact_hits}/{tries}");
}

#[test]
fn non_finite_vertices_do_not_poison_the_result() {
    let q = Quad::new(Pt::new(f32::NAN, 0.0), Pt::new(1.0, f32::INFINITY), Pt::new(1.0, 1.0), Pt::new(0.0, 1.0));
    let inv = InverseBilinear::new(&q);
    assert!(finite_in_range(inv.map(0.5, 0.5)));
    assert!(inv.contains(0.5, 0.5, UV_TOL).is_none_or(finite_in_range));
}
