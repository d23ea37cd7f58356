//! The mouth divisions (§4.1.1, §4.4.2): rasterised coverage checks.

mod compose_support;

use talkface::bilinear::{InverseBilinear, Quad, UV_TOL};
use talkface::points::{fill_from_partial, fit_to_box, MouthPoints};
use talkface::quads::{
    self, mouth_outline, mouth_quads, part, well_formed, Part, ScalingPoints, N_SCALING_QUADS, TEETH,
};
use talkface::warp::DstQuad;
use talkface::{Pt, P};

fn point_in_polygon(poly: &[Pt], x: f32, y: f32) -> bool {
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

fn dist_to_polygon(poly: &[Pt], x: f32, y: f32) -> f32 {
    let n = poly.len();
    let mut best = f32::INFINITY;
    for i in 0..n {
        let (a, b) = (poly[i], poly[(i + 1) % n]);
        let (dx, dy) = (b.x - a.x, b.y - a.y);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 { (((x - a.x) * dx + (y - a.y) * dy) / l2).clamp(0.0, 1.0) } else { 0.0 };
        let (px, py) = (a.x + t * dx, a.y + t * dy);
        best = best.min(((x - px).powi(2) + (y - py).powi(2)).sqrt());
    }
    best
}

fn area(poly: &[Pt]) -> f32 {
    let n = poly.len();
    (0..n).map(|i| poly[i].x * poly[(i + 1) % n].y - poly[(i + 1) % n].x * poly[i].y).sum::<f32>().abs() * 0.5
}

/// Every pixel centre at least `margin` inside `outline` is covered by one of `quads`.
fn assert_covered(name: &str, outline: &[Pt], quads: &[Quad], margin: f32) -> usize {
    let invs: Vec<InverseBilinear> = quads.iter().map(InverseBilinear::new).collect();
    let (mut x0, mut y0, mut x1, mut y1) = (f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
    for p in outline {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    let mut n = 0;
    for y in y0.floor() as i32..=y1.ceil() as i32 {
        for x in x0.floor() as i32..=x1.ceil() as i32 {
            let (fx, fy) = (x as f32, y as f32);
            if !point_in_polygon(outline, fx, fy) || dist_to_polygon(outline, fx, fy) < margin {
                continue;
            }
            n += 1;
            assert!(
                invs.iter().any(|q| q.contains(fx, fy, UV_TOL).is_some()),
                "{name}: pixel ({x},{y}) inside the outline is covered by no quad"
            );
        }
    }
    assert!(n > 100, "{name}: only {n} pixels tested");
    n
}

fn template() -> MouthPoints {
    fit_to_box(200.0, 300.0, 320.0, 345.0).unwrap()
}

/// The template with the jaw dropped by `n` px and the upper inner lip raised by n/5.
fn opened(m: &MouthPoints, n: f32) -> MouthPoints {
    let mut o = compose_support::jaw_drop(m, n);
    for p in [P::P2_7, P::P2_2, P::P2_6] {
        o[p].y -= n / 5.0;
    }
    o
}

fn mouths() -> Vec<(&'static str, MouthPoints)> {
    let t = template();
    let filled = fill_from_partial(&[
        (P::P8_4, Pt::new(223.3, 376.6)),
        (P::P8_3, Pt::new(292.8, 378.9)),
        (P::P8_1, Pt::new(257.7, 363.5)),
        (P::P8_2, Pt::new(257.9, 398.4)),
        (P::P2_2, Pt::new(257.7, 375.4)),
        (P::P2_3, Pt::new(257.9, 381.1)),
        (P::P8_9, Pt::new(247.7, 361.8)),
        (P::P8_10, Pt::new(268.0, 362.2)),
        (P::P2_1, Pt::new(258.8, 436.7)),
    ])
    .unwrap();
    let wide = fill_from_partial(&[
        (P::P8_4, Pt::new(190.0, 340.0)),
        (P::P8_3, Pt::new(296.0, 342.0)),
        (P::P8_1, Pt::new(243.0, 322.0)),
        (P::P8_2, Pt::new(243.0, 400.0)),
        (P::P2_2, Pt::new(243.0, 334.0)),
        (P::P2_3, Pt::new(243.0, 392.0)),
        (P::P2_1, Pt::new(244.0, 460.0)),
    ])
    .unwrap();
    vec![
        ("template", t),
        ("small template", fit_to_box(50.0, 60.0, 90.0, 75.0).unwrap()),
        ("open 12 px", opened(&t, 12.0)),
        ("open 40 px", opened(&t, 40.0)),
        ("filled photo-like", well_formed(&filled)),
        ("filled wide open", well_formed(&wide)),
    ]
}

#[test]
fn well_formed_leaves_good_mouths_alone_and_uncrosses_lips() {
    let t = template();
    assert_eq!(well_formed(&t), t);
    assert_eq!(well_formed(&opened(&t, 30.0)), opened(&t, 30.0));
    let mut bad = t;
    bad[P::P2_3].y = bad[P::P2_2].y - 6.0; // inner lips crossed
    bad[P::P2_9].y = bad[P::P8_8].y + 10.0; // inner lower lip below the outer one
    let w = well_formed(&bad);
    assert!(w[P::P2_3].y >= w[P::P2_2].y);
    assert!(w[P::P2_9].y < bad[P::P8_8].y + 2.0 && w[P::P2_9].y < bad[P::P88_82].y);
    assert!(w[P::P2_9].y >= w[P::P2_7].y);
}

#[test]
fn the_27_quads_cover_the_outline_on_closed_and_open_mouths() {
    for (name, m) in mouths() {
        let q = mouth_quads(&m);
        let outline = mouth_outline(&m);
        if !name.starts_with("filled") {
            // Synthetic mouths keep every proper quad convex; filled ones may
            // have a nearly flat or slightly reflex vertex.
            for (i, qq) in q.iter().enumerate() {
                let collapsed = [4, 7, 23, 24].contains(&i);
                assert!(collapsed || qq.is_strictly_convex(), "{name}: quad {} folds: {qq:?}", i + 1);
            }
        }
        assert_covered(name, &outline, &q, 0.02);
        // The division tiles without overlap for well-formed mouths.
        let sum: f32 = q.iter().map(|q| q.signed_area2().abs() * 0.5).sum();
        let a = area(&outline);
        assert!((sum - a).abs() < 0.01 * a, "{name}: quads {sum} vs outline {a}");
    }
}

#[test]
fn teeth_quads_are_exactly_the_inner_mouth() {
    for (name, m) in mouths() {
        let q = mouth_quads(&m);
        let inner: Vec<Pt> =
            [P::P2_4, P::P2_7, P::P2_2, P::P2_6, P::P2_5, P::P2_8, P::P2_3, P::P2_9].iter().map(|&p| m[p]).collect();
        let mut n = 0;
        for y in 250..500 {
            for x in 0..400 {
                let (fx, fy) = (x as f32, y as f32);
                let d = dist_to_polygon(&inner, fx, fy);
                if d < 0.5 {
                    continue;
                }
                let hit = |i: usize| DstQuad::new(&q[i]).hit(fx, fy).is_some();
                let in_teeth = TEETH.clone().any(hit);
                let in_other = (0..27).filter(|i| !TEETH.contains(i)).any(hit);
                if point_in_polygon(&inner, fx, fy) {
                    n += 1;
                    assert!(
                        in_teeth && !in_other,
                        "{name}: inner-mouth pixel ({x},{y}) teeth {in_teeth} other {in_other}"
                    );
                } else {
                    assert!(!in_teeth, "{name}: pixel ({x},{y}) outside the inner lips is in a teeth quad");
                }
            }
        }
        if name.starts_with("open") || name.contains("wide") {
            assert!(n > 200, "{name}: {n}");
        }
        assert_eq!(part(5), Part::Teeth);
        assert_eq!(part(0), Part::UpperLip);
        assert_eq!(part(13), Part::LowerLip);
        assert_eq!(part(14), Part::Skin);
    }
}

#[test]
fn the_scaling_division_covers_its_outline_full_and_reduced() {
    for (name, m) in mouths() {
        let full = ScalingPoints::from_points(&m);
        for sp in [full, full.reduced(&m)] {
            let q = sp.quads();
            let active: Vec<Quad> = (0..N_SCALING_QUADS).filter(|&i| sp.is_active(i)).map(|i| q[i]).collect();
            assert_eq!(active.len(), if sp.reduced { 10 } else { 16 });
            let (o, n) = sp.outline();
            let label = format!("{name} (reduced: {})", sp.reduced);
            assert_covered(&label, &o[..n], &active, 0.02);
            // The mouth (outer lip contour) lies inside DEBA ∪ EFCB.
            let box_q = [q[quads::DEBA], q[quads::EFCB]];
            let invs: Vec<InverseBilinear> = box_q.iter().map(InverseBilinear::new).collect();
            // The peaks 8.9/8.10 sit on the box's top edge (Eq. 4.16 puts B 1 px lower).
            for p in [P::P8_1, P::P8_2, P::P2_2, P::P2_3, P::P8_8, P::P8_7, P::P2_4, P::P2_5, P::P2_7, P::P2_9] {
                assert!(
                    invs.iter().any(|q| q.contains(m[p].x, m[p].y, 1e-3).is_some()),
                    "{label}: {} outside the mouth box",
                    p.name()
                );
            }
            // Proper quads do not fold.
            for (i, qq) in q.iter().enumerate() {
                if sp.is_active(i) && ![0, 3, 6, 7].contains(&i) {
                    assert!(qq.is_strictly_convex(), "{label}: scaling quad {} is not convex: {qq:?}", i + 1);
                }
            }
        }
    }
}

#[test]
fn fade_is_one_on_the_box_and_zero_outside() {
    let m = template();
    let sp = ScalingPoints::from_points(&m);
    let q = sp.quads();
    for (i, qi) in q.iter().enumerate().take(10) {
        // The centre of each ring quad fades half way.
        let inv = InverseBilinear::new(qi);
        let (cx, cy) = {
            let c = qi.forward(0.5, 0.5);
            (c.x, c.y)
        };
        let (u, v) = inv.map(cx, cy);
        let w = quads::scaling_fade(i, u, v);
        assert!(w > 0.2 && w < 0.8, "quad {}: centre fade {w}", i + 1);
    }
    // A on the box: fade 1 in quads 1, 2 and 5; 10.8 outside: fade 0.
    for i in [0, 1, 4] {
        let inv = InverseBilinear::new(&q[i]);
        let (u, v) = inv.map(sp.a.x, sp.a.y);
        assert!((quads::scaling_fade(i, u, v) - 1.0).abs() < 1e-3, "quad {}", i + 1);
    }
    for i in [0, 1] {
        let inv = InverseBilinear::new(&q[i]);
        let (u, v) = inv.map(sp.p10_8.x, sp.p10_8.y);
        assert!(quads::scaling_fade(i, u, v) < 1e-3, "quad {}", i + 1);
    }
    assert_eq!(quads::scaling_fade(quads::DEBA, 0.3, 0.3), 1.0);
}
