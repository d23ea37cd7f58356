//! The mouth shape divisions: the 27 quadrilaterals of §4.1.1 (Fig. 4.1) used
//! to morph the photo into each frame's mouth shape, and the 12 quadrilaterals
//! of §4.4.2 (Fig. 4.9, Eq. 4.16) used to scale the mouth, with the reduced
//! division of Eq. 4.17.
//!
//! Both figures are missing from the text; the divisions below are ours, built
//! from the points the thesis names. Quads are `[A, B, C, D]` =
//! `[T(0,0), T(1,0), T(1,1), T(0,1)]` (see [`crate::bilinear`]); a repeated
//! vertex makes a triangle.
//!
//! ## The 27-quad division (§4.1.1)
//!
//! Numbered as in the thesis: 1–4 upper lip, 5–8 teeth (the region between
//! the inner lips, the only part whose pixels come from the video, §4.1.1),
//! 9–14 lower lip, 15–27 skin around the mouth from the nose base 9.15 and
//! the cheeks 10.8/10.7 down to the chin row. Array index = number − 1.
//!
//! | # | part | A | B | C | D |
//! |---|---|---|---|---|---|
//! | 1 | upper lip | 8.4 | 8.9 | 2.7 | 2.4 |
//! | 2 | upper lip | 8.9 | 8.1 | 2.2 | 2.7 |
//! | 3 | upper lip | 8.1 | 8.10 | 2.6 | 2.2 |
//! | 4 | upper lip | 8.10 | 8.3 | 2.5 | 2.6 |
//! | 5 | teeth (triangle) | 2.4 | 2.7 | 2.9 | 2.4 |
//! | 6 | teeth | 2.7 | 2.2 | 2.3 | 2.9 |
//! | 7 | teeth | 2.2 | 2.6 | 2.8 | 2.3 |
//! | 8 | teeth (triangle) | 2.6 | 2.5 | 2.5 | 2.8 |
//! | 9 | lower lip | 8.4 | 2.4 | 8.8 | P84_88 |
//! | 10 | lower lip | 2.4 | 2.9 | P88_82 | 8.8 |
//! | 11 | lower lip | 2.9 | 2.3 | 8.2 | P88_82 |
//! | 12 | lower lip | 2.8 | 2.3 | 8.2 | P82_87 |
//! | 13 | lower lip | 2.5 | 2.8 | P82_87 | 8.7 |
//! | 14 | lower lip | 8.3 | 2.5 | 8.7 | P87_83 |
//! | 15 | skin | 10.8 | 9.15 | 8.9 | 8.4 |
//! | 16 | skin (kite under the nose) | 9.15 | 8.10 | 8.1 | 8.9 |
//! | 17 | skin | 9.15 | 10.7 | 8.3 | 8.10 |
//! | 18 | skin | 10.8 | 8.4 | P84_88 | P108_84 |
//! | 19 | skin | 10.7 | 8.3 | P87_83 | P107_83 |
//! | 20 | skin | P108_84 | P84_88 | 8.8 | P108_82 |
//! | 21 | skin | P107_83 | P87_83 | 8.7 | P107_87 |
//! | 22 | skin | P108_82 | 8.8 | P84_21 | P108_21 |
//! | 23 | skin | P107_87 | 8.7 | P83_21 | P107_21 |
//! | 24 | skin (triangle) | 8.8 | P88_82 | P84_21 | P84_21 |
//! | 25 | skin (triangle) | 8.7 | P82_87 | P83_21 | P83_21 |
//! | 26 | skin (chin) | P88_82 | 8.2 | 2.1+5 | P84_21 |
//! | 27 | skin (chin) | P82_87 | 8.2 | 2.1+5 | P83_21 |
//!
//! For a well-formed mouth the quads tile exactly (every inner edge is shared
//! by two quads, no overlap, no gap) the polygon 10.8 → 9.15 → 10.7 → P107_83
//! → P107_87 → P107_21 → P83_21 → 2.1+5 → P84_21 → P108_21 → P108_82 →
//! P108_84. `2.1+5` is [`DerivedPoints::chin`]. P108_82 = (10.8.x, P88_82.y)
//! and P107_87 = (10.7.x, P82_87.y) are ours: the cheek line at the height of
//! the lower lip, the same points Eq. 4.16 (7)–(8) make of P108_21/P107_21
//! for the scaling division, so that both divisions share that boundary.
//! The lower lip pairs each inner point with the outer point across the lip
//! (2.4–8.8, 2.9–P88_82, 2.3–8.2), which keeps every lip quad convex from a
//! closed mouth to a wide-open one. 8.6 and 8.5 are not vertices: they lie within a pixel of the chords
//! 8.4–8.9 and 8.10–8.3 (§3.3.4 places them between), and a strip of two
//! quads per half-lip cannot hold all seven outer points.
//!
//! ## The 12-quad scaling division (§4.4.2, Fig. 4.9, Eq. 4.16)
//!
//! A 4 × 3 grid around the mouth box DEBA + EFCB, whose corner cells are
//! triangles: rows are the nose line (10.8, 9.15, 10.7), the box top
//! (P108_84, A, B, C, P107_83), the box bottom (P108_21′, D, E, F, P107_21′)
//! and the chin row (P84_21′, 2.1+5, P83_21′). Primes mark Eq. 4.16's moved
//! points: P108_21′ = (10.8.x, P88_82.y), P107_21′ = (10.7.x, P82_87.y),
//! P84_21′ = (8.8.x − 2, P84_21.y), P83_21′ = (8.7.x + 2, P83_21.y) — except
//! that we keep P84_21′/P83_21′ at the x of P84_21/P83_21, under the mouth
//! corners ([`CHIN_WIDEN`]): the chin quads 9–10 move down rigidly with the
//! lower lip (Alg. 4.2), and a chin only half a mouth wide made the dropped
//! chin look like a narrow tab under the mouth.
//!
//! | # | A | B | C | D | fade (1 at the box, 0 outside) |
//! |---|---|---|---|---|---|
//! | 1 | 10.8 | A | A | P108_84 | u |
//! | 2 | 10.8 | 9.15 | B | A | v |
//! | 3 | 9.15 | 10.7 | C | B | v |
//! | 4 | 10.7 | C | C | P107_83 | u |
//! | 5 | P108_84 | A | D | P108_21′ | u |
//! | 6 | P107_83 | C | F | P107_21′ | u |
//! | 7 | P108_21′ | D | D | P84_21′ | u |
//! | 8 | P107_21′ | F | F | P83_21′ | u |
//! | 9 | D | E | 2.1+5 | P84_21′ | 1 − v |
//! | 10 | E | F | P83_21′ | 2.1+5 | 1 − v |
//! | 11 (DEBA) | A | B | E | D | 1 |
//! | 12 (EFCB) | B | C | F | E | 1 |
//!
//! | 13 (apron) | P108_21′ | P84_21′ | G84 | GL | 1 − v |
//! | 14 (apron) | P84_21′ | 2.1+5 | Gc | G84 | 1 − v |
//! | 15 (apron) | 2.1+5 | P83_21′ | G83 | Gc | 1 − v |
//! | 16 (apron) | P83_21′ | P107_21′ | GR | G83 | 1 − v |
//!
//! Quads 13–16 are ours: an *apron* below the chin row, down to a row GL,
//! G84, Gc, G83, GR (under P108_21′, P84_21′, the chin, P83_21′, P107_21′)
//! that the compositor places at one photo position for the target and for
//! V ([`ScalingPoints::set_apron`]). Alg. 4.2 moves the chin row down with the
//! lower lip; without the apron the edge of the pasted region runs through
//! the jaw and neck right where they moved, and shows. With it the motion
//! fades to nothing at the region's edge (the neck under the chin is
//! compressed, as a dropping chin covers it) and Alg. 4.3 may still cut the
//! region at the moved face contour. The reduced division does not use it.
//!
//! The thesis warps DEBA and EFCB first (Alg. 4.2 step 1.5) and then
//! "quadrilaterals 1 through 10" (step 1.6); when the mouth is narrow it
//! resizes "1, 2, 3, 4, 5, 6, 9 and 10" by Eq. 4.17 and drops 7 and 8, which
//! in this grid are the two jaw triangles, the only cells Eq. 4.17 leaves
//! reaching the face contour. That numbering is why the grid is laid out so.

use crate::bilinear::Quad;
use crate::points::{pixel_scale, DerivedPoints, MouthPoints, Pt, P};

/// A vertex of a division: one of the 26 points or a derived point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum V {
    /// One of the 26 hand-located points.
    M(P),
    /// P84_21 (see [`DerivedPoints`]).
    P84_21,
    /// P83_21.
    P83_21,
    /// P108_21.
    P108_21,
    /// P107_21.
    P107_21,
    /// P108_84.
    P108_84,
    /// P107_83.
    P107_83,
    /// 2.1 moved down 5 thesis pixels (§4.4.1 item 7).
    Chin,
    /// (10.8.x, P88_82.y): see the module doc.
    P108_82,
    /// (10.7.x, P82_87.y).
    P107_87,
}

/// Number of quads in the mouth division of §4.1.1.
pub const N_MOUTH_QUADS: usize = 27;

/// Parts of the mouth division (§2.3.2, Fig. 2.6).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// Quads of the upper lip.
    UpperLip,
    /// The teeth quads 5–8 (the inner mouth).
    Teeth,
    /// Quads of the lower lip.
    LowerLip,
    /// Skin around the lips.
    Skin,
}

/// Array indices of the teeth quads 5–8.
pub const TEETH: std::ops::Range<usize> = 4..8;

use V::M;
const P84: V = M(P::P8_4);
const P83: V = M(P::P8_3);
const P89: V = M(P::P8_9);
const P81: V = M(P::P8_1);
const P810: V = M(P::P8_10);
const P2_4: V = M(P::P2_4);
const P2_7: V = M(P::P2_7);
const P2_2: V = M(P::P2_2);
const P2_6: V = M(P::P2_6);
const P2_5: V = M(P::P2_5);
const P2_9: V = M(P::P2_9);
const P2_3: V = M(P::P2_3);
const P2_8: V = M(P::P2_8);
const Q84_88: V = M(P::P84_88);
const P88: V = M(P::P8_8);
const Q88_82: V = M(P::P88_82);
const P82: V = M(P::P8_2);
const Q82_87: V = M(P::P82_87);
const P87: V = M(P::P8_7);
const Q87_83: V = M(P::P87_83);
const P108: V = M(P::P10_8);
const P107: V = M(P::P10_7);
const P915: V = M(P::P9_15);

/// The 27 quads of §4.1.1 (see the table in the module doc).
pub const MOUTH_QUADS: [[V; 4]; N_MOUTH_QUADS] = [
    // 1–4 upper lip
    [P84, P89, P2_7, P2_4],
    [P89, P81, P2_2, P2_7],
    [P81, P810, P2_6, P2_2],
    [P810, P83, P2_5, P2_6],
    // 5–8 teeth
    [P2_4, P2_7, P2_9, P2_4],
    [P2_7, P2_2, P2_3, P2_9],
    [P2_2, P2_6, P2_8, P2_3],
    [P2_6, P2_5, P2_5, P2_8],
    // 9–14 lower lip
    [P84, P2_4, P88, Q84_88],
    [P2_4, P2_9, Q88_82, P88],
    [P2_9, P2_3, P82, Q88_82],
    [P2_8, P2_3, P82, Q82_87],
    [P2_5, P2_8, Q82_87, P87],
    [P83, P2_5, P87, Q87_83],
    // 15–27 skin
    [P108, P915, P89, P84],
    [P915, P810, P81, P89],
    [P915, P107, P83, P810],
    [P108, P84, Q84_88, V::P108_84],
    [P107, P83, Q87_83, V::P107_83],
    [V::P108_84, Q84_88, P88, V::P108_82],
    [V::P107_83, Q87_83, P87, V::P107_87],
    [V::P108_82, P88, V::P84_21, V::P108_21],
    [V::P107_87, P87, V::P83_21, V::P107_21],
    [P88, Q88_82, V::P84_21, V::P84_21],
    [P87, Q82_87, V::P83_21, V::P83_21],
    [Q88_82, P82, V::Chin, V::P84_21],
    [Q82_87, P82, V::Chin, V::P83_21],
];

/// The outer boundary of the 27-quad division, clockwise on screen.
pub const MOUTH_OUTLINE: [V; 12] = [
    P108,
    P915,
    P107,
    V::P107_83,
    V::P107_87,
    V::P107_21,
    V::P83_21,
    V::Chin,
    V::P84_21,
    V::P108_21,
    V::P108_82,
    V::P108_84,
];

/// The part a quad (array index 0–26) belongs to.
pub fn part(i: usize) -> Part {
    match i {
        0..=3 => Part::UpperLip,
        4..=7 => Part::Teeth,
        8..=13 => Part::LowerLip,
        _ => Part::Skin,
    }
}

/// The position of a vertex for these points.
pub fn vertex(v: V, m: &MouthPoints, d: &DerivedPoints) -> Pt {
    match v {
        M(p) => m[p],
        V::P84_21 => d.p84_21,
        V::P83_21 => d.p83_21,
        V::P108_21 => d.p108_21,
        V::P107_21 => d.p107_21,
        V::P108_84 => d.p108_84,
        V::P107_83 => d.p107_83,
        V::Chin => d.chin,
        V::P108_82 => Pt::new(m[P::P10_8].x, m[P::P88_82].y),
        V::P107_87 => Pt::new(m[P::P10_7].x, m[P::P82_87].y),
    }
}

/// The points with the lip topology the divisions assume, changed as little
/// as possible: the inner upper lip (2.7, 2.2, 2.6) at least half a thesis
/// pixel below the outer upper contour, the inner lower lip (2.9, 2.3, 2.8)
/// at least as far above the outer lower contour, each inner lower point not
/// above its inner upper partner (crossed pairs meet at their mean), and the
/// inner corners 2.4/2.5 between the outer corners and the inner points.
/// A well-formed mouth is returned unchanged. Filling a wide-open mouth
/// from a few points (`points::fill_from_partial`) can put 2.9 below 8.8;
/// tracking can cross the inner lips.
pub fn well_formed(m: &MouthPoints) -> MouthPoints {
    let s = pixel_scale(m);
    let gap = 0.5 * s;
    let mut o = *m;
    let upper = [m[P::P8_4], m[P::P8_9], m[P::P8_1], m[P::P8_10], m[P::P8_3]];
    let lower = [
        m[P::P8_4],
        m[P::P84_88],
        m[P::P8_8],
        m[P::P88_82],
        m[P::P8_2],
        m[P::P82_87],
        m[P::P8_7],
        m[P::P87_83],
        m[P::P8_3],
    ];
    for p in [P::P2_7, P::P2_2, P::P2_6] {
        if let Some(y) = polyline_y(&upper, o[p].x) {
            o[p].y = o[p].y.max(y + gap);
        }
    }
    for p in [P::P2_9, P::P2_3, P::P2_8] {
        if let Some(y) = polyline_y(&lower, o[p].x) {
            o[p].y = o[p].y.min(y - gap);
        }
    }
    for (up, lo) in [(P::P2_7, P::P2_9), (P::P2_2, P::P2_3), (P::P2_6, P::P2_8)] {
        if o[lo].y < o[up].y {
            let mid = (o[lo].y + o[up].y) * 0.5;
            o[lo].y = mid;
            o[up].y = mid;
        }
    }
    let (l0, l1) = (m[P::P8_4].x + gap, o[P::P2_7].x.min(o[P::P2_9].x) - gap);
    if l0 <= l1 {
        o[P::P2_4].x = o[P::P2_4].x.clamp(l0, l1);
    }
    let (r0, r1) = (o[P::P2_6].x.max(o[P::P2_8].x) + gap, m[P::P8_3].x - gap);
    if r0 <= r1 {
        o[P::P2_5].x = o[P::P2_5].x.clamp(r0, r1);
    }
    o
}

/// The y of a polyline (x increasing) at `x`, or `None` outside its x range
/// or where it is not monotone there.
fn polyline_y(pts: &[Pt], x: f32) -> Option<f32> {
    pts.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        if b.x > a.x && x >= a.x && x <= b.x {
            Some(a.y + (b.y - a.y) * (x - a.x) / (b.x - a.x))
        } else {
            None
        }
    })
}

/// The 27 quads of §4.1.1 for these points.
pub fn mouth_quads(m: &MouthPoints) -> [Quad; N_MOUTH_QUADS] {
    let d = DerivedPoints::from_points(m);
    let mut out = [Quad::default(); N_MOUTH_QUADS];
    for (q, spec) in out.iter_mut().zip(MOUTH_QUADS.iter()) {
        *q = Quad(spec.map(|v| vertex(v, m, &d)));
    }
    out
}

/// The 27 quads with the mouth and chin of `inner` inside the nose line and
/// cheek lines of `outline`: 10.8, 9.15, 10.7 and the derived points on the
/// cheek lines (P108_84, P108_82, P108_21 and their mirrors) come from
/// `outline`; the lips, the teeth and the chin row (P84_21, 2.1+5, P83_21)
/// from `inner`. With [`mouth_apron`] below, the compositor builds V so
/// (§4.4.1) with the photo as `outline`: V is then the photo all along its
/// edge, wherever the video moves the mouth and the chin.
pub fn mouth_quads_in_outline(inner: &MouthPoints, outline: &MouthPoints) -> [Quad; N_MOUTH_QUADS] {
    let di = DerivedPoints::from_points(inner);
    let d_o = DerivedPoints::from_points(outline);
    let pick = |v: V| match v {
        M(p) if !matches!(p, P::P10_8 | P::P10_7 | P::P9_15) => inner[p],
        V::P84_21 | V::P83_21 | V::Chin => vertex(v, inner, &di),
        _ => vertex(v, outline, &d_o),
    };
    let mut out = [Quad::default(); N_MOUTH_QUADS];
    for (q, spec) in out.iter_mut().zip(MOUTH_QUADS.iter()) {
        *q = Quad(spec.map(pick));
    }
    out
}

/// Number of quads in [`mouth_apron`].
pub const N_MOUTH_APRON: usize = 4;

/// An apron of ours below the 27-quad division (see the scaling division's
/// apron): from its bottom row P108_21 → P84_21 → 2.1+5 → P83_21 → P107_21
/// (cheek-line corners from `outline`, the rest from `inner`, as in
/// [`mouth_quads_in_outline`]) down to a row at `y`, straight under those
/// five points. `y` is kept 1 px below the bottom row.
pub fn mouth_apron(inner: &MouthPoints, outline: &MouthPoints, y: f32) -> [Quad; N_MOUTH_APRON] {
    let di = DerivedPoints::from_points(inner);
    let d_o = DerivedPoints::from_points(outline);
    let row = [d_o.p108_21, di.p84_21, di.chin, di.p83_21, d_o.p107_21];
    let y = row.iter().fold(y, |acc, p| acc.max(p.y + 1.0));
    let g = row.map(|p| Pt::new(p.x, y));
    [
        Quad::new(row[0], row[1], g[1], g[0]),
        Quad::new(row[1], row[2], g[2], g[1]),
        Quad::new(row[2], row[3], g[3], g[2]),
        Quad::new(row[3], row[4], g[4], g[3]),
    ]
}

/// The outline polygon of the 27-quad division.
pub fn mouth_outline(m: &MouthPoints) -> [Pt; 12] {
    let d = DerivedPoints::from_points(m);
    MOUTH_OUTLINE.map(|v| vertex(v, m, &d))
}

/// Number of quads in the scaling division: the 12 of Fig. 4.9 and our 4-quad apron.
pub const N_SCALING_QUADS: usize = 16;
/// Array indices of the apron quads 13–16.
pub const APRON: std::ops::Range<usize> = 12..16;
/// Array index of DEBA (quad 11).
pub const DEBA: usize = 10;
/// Array index of EFCB (quad 12).
pub const EFCB: usize = 11;
/// Array indices of the jaw triangles 7 and 8, dropped by the reduced division (Alg. 4.2 step 1.6.1).
pub const JAW: [usize; 2] = [6, 7];

/// The vertices of the scaling division (Eq. 4.16, Fig. 4.9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScalingPoints {
    /// A: upper left of the mouth box (Eq. 4.16 (1)).
    pub a: Pt,
    /// B: upper middle of the mouth box.
    pub b: Pt,
    /// C: upper right of the mouth box.
    pub c: Pt,
    /// D: lower left of the mouth box.
    pub d: Pt,
    /// E: lower middle of the mouth box.
    pub e: Pt,
    /// F: lower right of the mouth box.
    pub f: Pt,
    /// The left cheek 10.8.
    pub p10_8: Pt,
    /// The nose base 9.15.
    pub p9_15: Pt,
    /// The right cheek 10.7.
    pub p10_7: Pt,
    /// P108_84 (see [`DerivedPoints`]).
    pub p108_84: Pt,
    /// P107_83.
    pub p107_83: Pt,
    /// P108_21 with y = P88_82.y (Eq. 4.16 (7)).
    pub p108_21: Pt,
    /// P107_21 with y = P82_87.y (Eq. 4.16 (8)).
    pub p107_21: Pt,
    /// P84_21 with x = 8.8.x − 2 (Eq. 4.16 (9)), moved out by [`CHIN_WIDEN`].
    pub p84_21: Pt,
    /// P83_21 with x = 8.7.x + 2 (Eq. 4.16 (10)), moved out by [`CHIN_WIDEN`].
    pub p83_21: Pt,
    /// 2.1 moved down 5 thesis pixels (the chin vertex of §4.4.1).
    pub chin: Pt,
    /// The apron's bottom row (ours, see the module doc): under P108_21′,
    /// P84_21′, the chin, P83_21′ and P107_21′.
    pub gl: Pt,
    /// The apron's bottom row under P84_21′.
    pub g84: Pt,
    /// The apron's bottom row under the chin.
    pub gc: Pt,
    /// The apron's bottom row under P83_21′.
    pub g83: Pt,
    /// The apron's bottom row under P107_21′.
    pub gr: Pt,
    /// Built by Eq. 4.17 (narrow mouth): the jaw triangles are not used.
    pub reduced: bool,
}

impl ScalingPoints {
    /// Eq. 4.16. The thesis's pixel offsets (1, 2, 3, 5) are in its 640×480
    /// pixels and are scaled by [`pixel_scale`]. C takes its y from 8.10
    /// (the mirror of 8.9, which the thesis uses for A, B and C alike) and B
    /// from the mean of both peaks, so a tilted mouth keeps its box.
    pub fn from_points(m: &MouthPoints) -> Self {
        let s = pixel_scale(m);
        let dp = DerivedPoints::from_points(m);
        let top = (m[P::P8_9].y + m[P::P8_10].y) * 0.5;
        ScalingPoints {
            a: Pt::new(m[P::P8_4].x - 3.0 * s, m[P::P8_9].y),
            b: Pt::new(m[P::P8_1].x, top + s),
            c: Pt::new(m[P::P8_3].x + 3.0 * s, m[P::P8_10].y),
            d: Pt::new(m[P::P8_4].x, m[P::P8_2].y),
            e: Pt::new(m[P::P8_2].x, m[P::P8_2].y + 3.0 * s),
            f: Pt::new(m[P::P8_3].x, m[P::P8_2].y),
            p10_8: m[P::P10_8],
            p9_15: m[P::P9_15],
            p10_7: m[P::P10_7],
            p108_84: dp.p108_84,
            p107_83: dp.p107_83,
            p108_21: Pt::new(dp.p108_21.x, m[P::P88_82].y),
            p107_21: Pt::new(dp.p107_21.x, m[P::P82_87].y),
            p84_21: Pt::new(lerp(m[P::P8_8].x - 2.0 * s, dp.p84_21.x, CHIN_WIDEN), dp.p84_21.y),
            p83_21: Pt::new(lerp(m[P::P8_7].x + 2.0 * s, dp.p83_21.x, CHIN_WIDEN), dp.p83_21.y),
            chin: dp.chin,
            gl: Pt::default(),
            g84: Pt::default(),
            gc: Pt::default(),
            g83: Pt::default(),
            gr: Pt::default(),
            reduced: false,
        }
        .with_default_apron(m)
    }

    /// The apron's bottom row half a mouth width below the chin row.
    fn with_default_apron(mut self, m: &MouthPoints) -> Self {
        let y = self.chin_row_bottom() + 0.5 * m.mw0().abs();
        self.set_apron(y);
        self
    }

    /// The lowest point of the chin row.
    pub fn chin_row_bottom(&self) -> f32 {
        self.chin.y.max(self.p84_21.y).max(self.p83_21.y)
    }

    /// Places the apron's bottom row at `y` (at least 1 px below the chin
    /// row), under the cheek-line, chin-row and chin points.
    pub fn set_apron(&mut self, y: f32) {
        let y = y.max(self.chin_row_bottom() + 1.0);
        self.gl = Pt::new(self.p108_21.x, y);
        self.g84 = Pt::new(self.p84_21.x, y);
        self.gc = Pt::new(self.chin.x, y);
        self.g83 = Pt::new(self.p83_21.x, y);
        self.gr = Pt::new(self.p107_21.x, y);
    }

    /// These points with the outer ring (10.8, 9.15, 10.7 and the cheek-line
    /// points) taken from `other`: the compositor's division of V, which keeps
    /// the photo's ring around V's mouth box and chin row.
    pub fn with_ring_of(&self, other: &ScalingPoints) -> Self {
        ScalingPoints {
            p10_8: other.p10_8,
            p9_15: other.p9_15,
            p10_7: other.p10_7,
            p108_84: other.p108_84,
            p107_83: other.p107_83,
            p108_21: other.p108_21,
            p107_21: other.p107_21,
            ..*self
        }
    }

    /// Eq. 4.17, the reduced division for a narrow mouth (Alg. 4.2 step
    /// 1.6.1): the cheek points move a third of the way out from the mouth
    /// corners, 5 px above them, and the chin row up to a quarter of the way
    /// from 8.2 to 2.1. Two additions of ours: P108_21′/P107_21′ move in with
    /// the cheek points (the thesis leaves them on the cheek line, which would
    /// fold quads 5 and 6), and the cheek points are kept 2 px above A and C
    /// so that quads 2 and 3 stay convex.
    pub fn reduced(&self, m: &MouthPoints) -> Self {
        let s = pixel_scale(m);
        let mut r = *self;
        let (c4, c3) = (m[P::P8_4], m[P::P8_3]);
        r.p10_8 = Pt::new(c4.x - (c4.x - self.p10_8.x) / 3.0, (self.p108_84.y - 5.0 * s).min(self.a.y - 2.0 * s));
        r.p108_84.x = r.p10_8.x;
        r.p108_21.x = r.p10_8.x;
        r.p10_7 = Pt::new(c3.x + (self.p10_7.x - c3.x) / 3.0, (self.p107_83.y - 5.0 * s).min(self.c.y - 2.0 * s));
        r.p107_83.x = r.p10_7.x;
        r.p107_21.x = r.p10_7.x;
        let y = m[P::P8_2].y + (m[P::P2_1].y - m[P::P8_2].y) / 4.0;
        r.p84_21.y = y;
        r.p83_21.y = y;
        r.chin.y = y + 2.0 * s;
        r.reduced = true;
        r
    }

    /// The 12 quads (see the table in the module doc).
    pub fn quads(&self) -> [Quad; N_SCALING_QUADS] {
        let q = |a: Pt, b: Pt, c: Pt, d: Pt| Quad::new(a, b, c, d);
        [
            q(self.p10_8, self.a, self.a, self.p108_84),
            q(self.p10_8, self.p9_15, self.b, self.a),
            q(self.p9_15, self.p10_7, self.c, self.b),
            q(self.p10_7, self.c, self.c, self.p107_83),
            q(self.p108_84, self.a, self.d, self.p108_21),
            q(self.p107_83, self.c, self.f, self.p107_21),
            q(self.p108_21, self.d, self.d, self.p84_21),
            q(self.p107_21, self.f, self.f, self.p83_21),
            q(self.d, self.e, self.chin, self.p84_21),
            q(self.e, self.f, self.p83_21, self.chin),
            q(self.a, self.b, self.e, self.d),
            q(self.b, self.c, self.f, self.e),
            q(self.p108_21, self.p84_21, self.g84, self.gl),
            q(self.p84_21, self.chin, self.gc, self.g84),
            q(self.chin, self.p83_21, self.g83, self.gc),
            q(self.p83_21, self.p107_21, self.gr, self.g83),
        ]
    }

    /// Whether quad `i` takes part (the reduced division drops the jaw
    /// triangles and the apron).
    pub fn is_active(&self, i: usize) -> bool {
        i < N_SCALING_QUADS && !(self.reduced && (JAW.contains(&i) || APRON.contains(&i)))
    }

    /// The outline of the active quads (with the apron in the full division),
    /// clockwise on screen, and how many of the 12 slots are used.
    pub fn outline(&self) -> ([Pt; 12], usize) {
        if self.reduced {
            let o = [
                self.p10_8,
                self.p9_15,
                self.p10_7,
                self.p107_83,
                self.p107_21,
                self.f,
                self.p83_21,
                self.chin,
                self.p84_21,
                self.d,
                self.p108_21,
                self.p108_84,
            ];
            (o, 12)
        } else {
            let o = [
                self.p10_8,
                self.p9_15,
                self.p10_7,
                self.p107_83,
                self.p107_21,
                self.gr,
                self.g83,
                self.gc,
                self.g84,
                self.gl,
                self.p108_21,
                self.p108_84,
            ];
            (o, 12)
        }
    }
}

/// The fade weight of scaling quad `i` at (u, v): 1 on the mouth box, falling
/// linearly to 0 on the division's outer edge (see the table). Used for the
/// alpha blending of the reduced division (Alg. 4.2 step 1.6.2).
#[inline]
pub fn scaling_fade(i: usize, u: f32, v: f32) -> f32 {
    let w = match i {
        0 | 3 | 4 | 5 | 6 | 7 => u,
        1 | 2 => v,
        8 | 9 => 1.0 - v,
        12..=15 => 1.0 - v,
        _ => 1.0,
    };
    w.clamp(0.0, 1.0)
}

/// How far P84_21′/P83_21′ are moved from Eq. 4.16's 8.8.x − 2 / 8.7.x + 2
/// towards the mouth corners' P84_21/P83_21 (0 = the thesis's, 1 = the corners').
pub const CHIN_WIDEN: f32 = 1.0;

fn lerp(a: f32, b: f32, t: f32) -> f32 {
    a + (b - a) * t
}
