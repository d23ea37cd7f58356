//! The 26-point mouth model (thesis §2.3, Fig. 2.4–2.5), its derived points
//! (§4.4.1 and Eq. 4.16), left/right partners and the symmetry adjustment
//! (§4.2.2, §5.1).
//!
//! ## The 26 hand-located points
//! The thesis's figures are missing from the text, so the set is reconstructed
//! from the points its algorithms name. "Left" is the smaller image x, as in the
//! thesis (8.4 is the left corner, 10.8 the left cheek).
//!
//! | group | points |
//! |---|---|
//! | outer upper lip (7) | 8.4, 8.6, 8.9, 8.1, 8.10, 8.5, 8.3 |
//! | outer lower lip (7) | P84_88, 8.8, P88_82, 8.2, P82_87, 8.7, P87_83 |
//! | inner upper lip (5) | 2.4, 2.7, 2.2, 2.6, 2.5 |
//! | inner lower lip (3) | 2.9, 2.3, 2.8 |
//! | face (4) | 2.1 chin, 10.8 left cheek, 10.7 right cheek, 9.15 nose base |
//!
//! 2.4 and 2.5 (the inner mouth corners of MPEG-4, which MPEG-4's
//! points 2.1–2.9 include) close the inner contour; 9.15 (MPEG-4's nose base, the point the
//! MNS0 unit starts from) bounds the mouth region from above, which §1.3.3
//! says lies "below the nose". They are our choice where the text is silent.
//! The x positions of 8.6/8.5/8.8/8.7 and the P-points follow §3.3.4:
//! 8.6 between 8.4 and 8.9, 8.8 halfway 8.4→8.2, P84_88 at a quarter, P88_82 at
//! three quarters (mirrored on the right).

use crate::error::CoreError;

mod template;

pub use template::{fill_from_partial, fit_to_box, REQUIRED_FOR_FILL, TEMPLATE};

/// Number of hand-located points.
pub const N_POINTS: usize = 26;

/// A point in image pixels (x right, y down).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pt {
    /// Column, in pixels (right is positive).
    pub x: f32,
    /// Row, in pixels (down is positive).
    pub y: f32,
}

impl Pt {
    /// The point (x, y).
    pub const fn new(x: f32, y: f32) -> Self {
        Pt { x, y }
    }
    /// Whether both coordinates are finite numbers.
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
    /// Euclidean distance √((x − o.x)² + (y − o.y)²) to `o`.
    pub fn dist(self, o: Pt) -> f32 {
        ((self.x - o.x).powi(2) + (self.y - o.y).powi(2)).sqrt()
    }
}

/// Identifiers of the 26 points; the discriminant is the index in [`MouthPoints`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum P {
    /// 8.4: left outer corner of the mouth.
    P8_4 = 0,
    /// 8.6: outer upper lip between 8.4 and 8.9.
    P8_6,
    /// 8.9: left peak of the upper lip.
    P8_9,
    /// 8.1: top of the upper lip on the mid-line.
    P8_1,
    /// 8.10: right peak of the upper lip.
    P8_10,
    /// 8.5: outer upper lip between 8.10 and 8.3.
    P8_5,
    /// 8.3: right outer corner of the mouth.
    P8_3,
    /// Outer lower lip between 8.4 and 8.8 (§3.3.4).
    P84_88,
    /// 8.8: outer lower lip, left.
    P8_8,
    /// Outer lower lip between 8.8 and 8.2 (§3.3.4).
    P88_82,
    /// 8.2: bottom of the lower lip on the mid-line.
    P8_2,
    /// Outer lower lip between 8.2 and 8.7 (§3.3.4).
    P82_87,
    /// 8.7: outer lower lip, right.
    P8_7,
    /// Outer lower lip between 8.7 and 8.3 (§3.3.4).
    P87_83,
    /// 2.4: left inner corner of the mouth.
    P2_4,
    /// 2.7: inner upper lip, left.
    P2_7,
    /// 2.2: inner upper lip on the mid-line.
    P2_2,
    /// 2.6: inner upper lip, right.
    P2_6,
    /// 2.5: right inner corner of the mouth.
    P2_5,
    /// 2.9: inner lower lip, left.
    P2_9,
    /// 2.3: inner lower lip on the mid-line.
    P2_3,
    /// 2.8: inner lower lip, right.
    P2_8,
    /// 2.1: the chin.
    P2_1,
    /// 10.8: left cheek.
    P10_8,
    /// 10.7: right cheek.
    P10_7,
    /// 9.15: the nose base.
    P9_15,
}

/// All point ids in index order.
pub const ALL: [P; N_POINTS] = [
    P::P8_4,
    P::P8_6,
    P::P8_9,
    P::P8_1,
    P::P8_10,
    P::P8_5,
    P::P8_3,
    P::P84_88,
    P::P8_8,
    P::P88_82,
    P::P8_2,
    P::P82_87,
    P::P8_7,
    P::P87_83,
    P::P2_4,
    P::P2_7,
    P::P2_2,
    P::P2_6,
    P::P2_5,
    P::P2_9,
    P::P2_3,
    P::P2_8,
    P::P2_1,
    P::P10_8,
    P::P10_7,
    P::P9_15,
];

/// The thesis's names, in index order; these are the keys of `.face.json` files.
pub const NAMES: [&str; N_POINTS] = [
    "8.4", "8.6", "8.9", "8.1", "8.10", "8.5", "8.3", "P84_88", "8.8", "P88_82", "8.2", "P82_87", "8.7", "P87_83",
    "2.4", "2.7", "2.2", "2.6", "2.5", "2.9", "2.3", "2.8", "2.1", "10.8", "10.7", "9.15",
];

/// Left/right partners (left = smaller x first), mirrored by the symmetry adjustment.
pub const PARTNERS: [(P, P); 10] = [
    (P::P8_4, P::P8_3),
    (P::P8_6, P::P8_5),
    (P::P8_9, P::P8_10),
    (P::P84_88, P::P87_83),
    (P::P8_8, P::P8_7),
    (P::P88_82, P::P82_87),
    (P::P2_4, P::P2_5),
    (P::P2_7, P::P2_6),
    (P::P2_9, P::P2_8),
    (P::P10_8, P::P10_7),
];

/// Points on the mid-line: symmetry puts their x on the axis.
pub const MIDLINE: [P; 6] = [P::P8_1, P::P8_2, P::P2_2, P::P2_3, P::P2_1, P::P9_15];

/// The points whose x difference is the mouth width MW0 (from, to: MW0 = to.x − from.x, Alg. 3.1 step 1.2).
pub const MW0_POINTS: (P, P) = (P::P8_4, P::P8_3);
/// The points whose y difference is the mouth height MH0 (from, to: MH0 = to.y − from.y, Alg. 3.1 step 1.2).
pub const MH0_POINTS: (P, P) = (P::P8_9, P::P8_2);

/// A point's group, for drawing and for filling missing points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    /// The outer contour of the upper lip (7 points).
    OuterUpper,
    /// The outer contour of the lower lip (7 points).
    OuterLower,
    /// The inner contour of the upper lip (5 points).
    InnerUpper,
    /// The inner contour of the lower lip (3 points).
    InnerLower,
    /// The chin, the cheeks and the nose base (4 points).
    Face,
}

impl P {
    /// Index in [`MouthPoints`] (and in [`ALL`], [`NAMES`]).
    pub const fn index(self) -> usize {
        self as usize
    }
    /// The thesis's name, e.g. `"8.4"` (see [`NAMES`]).
    pub const fn name(self) -> &'static str {
        NAMES[self as usize]
    }
    /// The point named `name` (as in [`NAMES`]), `None` for an unknown name.
    pub fn from_name(name: &str) -> Option<P> {
        NAMES.iter().position(|n| *n == name).map(|i| ALL[i])
    }
    /// The point's group (contour or face).
    pub fn group(self) -> Group {
        match self.index() {
            0..=6 => Group::OuterUpper,
            7..=13 => Group::OuterLower,
            14..=18 => Group::InnerUpper,
            19..=21 => Group::InnerLower,
            _ => Group::Face,
        }
    }
    /// The mirrored partner, or `None` for mid-line points.
    pub fn partner(self) -> Option<P> {
        PARTNERS.iter().find_map(|&(l, r)| {
            if l == self {
                Some(r)
            } else if r == self {
                Some(l)
            } else {
                None
            }
        })
    }
}

/// The 26 points of one image, indexed by [`P`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MouthPoints(pub [Pt; N_POINTS]);

impl std::ops::Index<P> for MouthPoints {
    type Output = Pt;
    fn index(&self, p: P) -> &Pt {
        &self.0[p.index()]
    }
}

impl std::ops::IndexMut<P> for MouthPoints {
    fn index_mut(&mut self, p: P) -> &mut Pt {
        &mut self.0[p.index()]
    }
}

impl MouthPoints {
    /// From a flat `[x0, y0, x1, y1, …]` array of 52 finite numbers.
    ///
    /// # Errors
    /// [`CoreError::Points`] when `xy` does not hold 52 numbers or one is not finite.
    pub fn from_flat(xy: &[f32]) -> Result<Self, CoreError> {
        if xy.len() != 2 * N_POINTS {
            return Err(CoreError::Points(format!(
                "expected {} coordinates (26 points), got {}",
                2 * N_POINTS,
                xy.len()
            )));
        }
        let mut pts = [Pt::default(); N_POINTS];
        for (i, p) in pts.iter_mut().enumerate() {
            *p = Pt::new(xy[2 * i], xy[2 * i + 1]);
            if !p.is_finite() {
                return Err(CoreError::Points(format!("point {} is not a finite number", NAMES[i])));
            }
        }
        Ok(MouthPoints(pts))
    }

    /// The points as `[x0, y0, x1, y1, …]` in index order (the inverse of [`MouthPoints::from_flat`]).
    pub fn to_flat(&self) -> Vec<f32> {
        self.0.iter().flat_map(|p| [p.x, p.y]).collect()
    }

    /// Mouth width MW0 = 8.3.x − 8.4.x (Alg. 3.1 step 1.2).
    pub fn mw0(&self) -> f32 {
        self[MW0_POINTS.1].x - self[MW0_POINTS.0].x
    }

    /// Mouth height MH0 = 8.2.y − 8.9.y (Alg. 3.1 step 1.2).
    pub fn mh0(&self) -> f32 {
        self[MH0_POINTS.1].y - self[MH0_POINTS.0].y
    }

    /// Upper lip height 2.2.y − 8.1.y, the thesis's `addX` (§3.3.1).
    pub fn upper_lip_height(&self) -> f32 {
        self[P::P2_2].y - self[P::P8_1].y
    }

    /// Every point moved by (dx, dy).
    pub fn translated(&self, dx: f32, dy: f32) -> Self {
        let mut out = *self;
        for p in out.0.iter_mut() {
            p.x += dx;
            p.y += dy;
        }
        out
    }

    /// The symmetry adjustment of §4.2.2 and §5.1: the x of each left/right
    /// pair is mirrored about the mid-line, the y of every point is kept.
    ///
    /// The thesis does not say where the mid-line is; we take the mean of the
    /// pair midpoints and the mid-line points, so that no single point decides
    /// it. Each pair keeps its own half-width; mid-line points move onto the axis.
    pub fn symmetrized(&self) -> Self {
        let axis = self.midline_x();
        let mut out = *self;
        for &(l, r) in PARTNERS.iter() {
            let half = ((self[r].x - self[l].x) * 0.5).abs();
            out[l].x = axis - half;
            out[r].x = axis + half;
        }
        for &m in MIDLINE.iter() {
            out[m].x = axis;
        }
        out
    }

    /// The x of the mid-line (see [`MouthPoints::symmetrized`]).
    pub fn midline_x(&self) -> f32 {
        let mut sum = 0.0;
        for &(l, r) in PARTNERS.iter() {
            sum += (self[l].x + self[r].x) * 0.5;
        }
        for &m in MIDLINE.iter() {
            sum += self[m].x;
        }
        sum / (PARTNERS.len() + MIDLINE.len()) as f32
    }

    /// [`MouthPoints::midline_x`] as one weight per point: the axis is Σ wᵢ·xᵢ (equal up to
    /// rounding), for callers that compute it themselves (the page's editor).
    pub fn midline_weights() -> [f32; N_POINTS] {
        let n = (PARTNERS.len() + MIDLINE.len()) as f32;
        let mut w = [0.0; N_POINTS];
        for &(l, r) in PARTNERS.iter() {
            w[l.index()] = 0.5 / n;
            w[r.index()] = 0.5 / n;
        }
        for &m in MIDLINE.iter() {
            w[m.index()] = 1.0 / n;
        }
        w
    }

    /// Warnings about points dragged into nonsense (empty when all is well).
    /// The engine still produces finite output for such points; the UI shows these.
    pub fn problems(&self, width: usize, height: usize) -> Vec<String> {
        let mut out = Vec::new();
        for (i, p) in self.0.iter().enumerate() {
            if !p.is_finite() {
                out.push(format!("point {} is not a number", NAMES[i]));
            } else if p.x < 0.0 || p.y < 0.0 || p.x > width as f32 || p.y > height as f32 {
                out.push(format!("point {} is outside the image", NAMES[i]));
            }
        }
        let mw0 = self.mw0();
        if mw0 < 4.0 {
            out.push(format!("the mouth corners are {mw0:.1} px apart or crossed: 8.4 must be left of 8.3"));
        }
        let outer_top = self[P::P8_1].y;
        let outer_bottom = self[P::P8_2].y;
        if outer_bottom <= outer_top {
            out.push("the lower lip (8.2) is above the upper lip (8.1)".into());
        }
        if self[P::P2_3].y + 1.0 < self[P::P2_2].y {
            out.push("the inner lower lip (2.3) is above the inner upper lip (2.2)".into());
        }
        if self[P::P2_1].y <= outer_bottom {
            out.push("the chin (2.1) is not below the lower lip (8.2)".into());
        }
        if self[P::P9_15].y >= outer_top {
            out.push("the nose base (9.15) is not above the upper lip (8.1)".into());
        }
        if self[P::P10_8].x >= self[P::P8_4].x || self[P::P10_7].x <= self[P::P8_3].x {
            out.push("the cheek points (10.8, 10.7) must lie outside the mouth corners".into());
        }
        for &(l, r) in PARTNERS.iter() {
            if self[l].x > self[r].x {
                out.push(format!("{} is right of its partner {}", l.name(), r.name()));
            }
        }
        out
    }
}

/// Points derived from the 26 for morphing (§4.4.1, Fig. 4.1's blue dots).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DerivedPoints {
    /// P84_21: between 8.4 and the chin 2.1.
    pub p84_21: Pt,
    /// P83_21: between 8.3 and the chin 2.1.
    pub p83_21: Pt,
    /// P108_21: between the left cheek 10.8 and the chin.
    pub p108_21: Pt,
    /// P107_21: between the right cheek 10.7 and the chin.
    pub p107_21: Pt,
    /// P108_84: between the left cheek 10.8 and the corner 8.4.
    pub p108_84: Pt,
    /// P107_83: between the right cheek 10.7 and the corner 8.3.
    pub p107_83: Pt,
    /// 2.1 moved down by 5 px (§4.4.1 item 7), the chin vertex used for warping.
    pub chin: Pt,
}

impl DerivedPoints {
    /// §4.4.1 items (1)–(7). The offsets (1, 2 and 5 px) are the thesis's, at its
    /// 640×480 resolution; we scale them by MW0/80 (a typical 640×480 mouth width)
    /// so that the skin margin keeps its proportion on other resolutions.
    pub fn from_points(m: &MouthPoints) -> Self {
        let s = pixel_scale(m);
        let p84_21 = Pt::new(m[P::P8_4].x - s, m[P::P2_1].y + 2.0 * s);
        let p83_21 = Pt::new(m[P::P8_3].x + s, m[P::P2_1].y + 2.0 * s);
        DerivedPoints {
            p84_21,
            p83_21,
            p108_21: Pt::new(m[P::P10_8].x, p84_21.y),
            p107_21: Pt::new(m[P::P10_7].x, p83_21.y),
            p108_84: Pt::new(m[P::P10_8].x, m[P::P8_4].y),
            p107_83: Pt::new(m[P::P10_7].x, m[P::P8_3].y),
            chin: Pt::new(m[P::P2_1].x, m[P::P2_1].y + 5.0 * s),
        }
    }
}

/// How many image pixels one of the thesis's pixels is worth for these points:
/// MW0 / 80, clamped to [0.25, 8]. The thesis's offsets were chosen for a
/// 640×480 video in which the mouth is about 80 px wide.
pub fn pixel_scale(m: &MouthPoints) -> f32 {
    (m.mw0().abs() / 80.0).clamp(0.25, 8.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_are_unique() {
        for (i, &p) in ALL.iter().enumerate() {
            assert_eq!(p.index(), i);
            assert_eq!(P::from_name(p.name()), Some(p));
        }
        let mut names = NAMES.to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), N_POINTS);
    }

    #[test]
    fn partners_are_mutual_and_midline_has_none() {
        for &(l, r) in PARTNERS.iter() {
            assert_eq!(l.partner(), Some(r));
            assert_eq!(r.partner(), Some(l));
            assert!(TEMPLATE[l.index()].0 < 0.0 && TEMPLATE[r.index()].0 > 0.0);
        }
        for &m in MIDLINE.iter() {
            assert_eq!(m.partner(), None);
        }
        assert_eq!(PARTNERS.len() * 2 + MIDLINE.len(), N_POINTS);
    }

    #[test]
    fn symmetry_mirrors_x_and_keeps_y() {
        let mut m = fit_to_box(100.0, 200.0, 180.0, 230.0).unwrap();
        m[P::P8_4].x -= 3.0;
        m[P::P8_4].y += 2.0;
        m[P::P8_1].x += 1.5;
        let s = m.symmetrized();
        let axis = s.midline_x();
        for &(l, r) in PARTNERS.iter() {
            assert!(((s[l].x + s[r].x) * 0.5 - axis).abs() < 1e-4);
        }
        for (i, name) in NAMES.iter().enumerate() {
            assert_eq!(s.0[i].y, m.0[i].y, "y of {name} must be kept");
        }
        let weighted: f32 = MouthPoints::midline_weights().iter().zip(m.0.iter()).map(|(w, p)| w * p.x).sum();
        assert!((weighted - m.midline_x()).abs() < 1e-3, "the weights give the same axis");
        // Symmetric input is a fixed point.
        let t = s.symmetrized();
        for i in 0..N_POINTS {
            assert!((t.0[i].x - s.0[i].x).abs() < 1e-3);
        }
    }

    #[test]
    fn box_fit_puts_corners_on_box_edges() {
        let m = fit_to_box(100.0, 200.0, 180.0, 232.0).unwrap();
        assert_eq!(m[P::P8_4].x, 100.0);
        assert_eq!(m[P::P8_3].x, 180.0);
        assert!((m[P::P8_9].y - 200.0).abs() < 1e-4);
        assert!((m[P::P8_2].y - 232.0).abs() < 1e-4);
        assert!(m.problems(640, 480).is_empty(), "{:?}", m.problems(640, 480));
        assert!(fit_to_box(1.0, 1.0, 2.0, 2.0).is_err());
        assert!(fit_to_box(f32::NAN, 1.0, 50.0, 20.0).is_err());
    }

    #[test]
    fn fill_keeps_given_points_and_reproduces_an_affine_template() {
        let full = fit_to_box(300.0, 400.0, 380.0, 432.0).unwrap();
        let given: Vec<(P, Pt)> = REQUIRED_FOR_FILL.iter().map(|&p| (p, full[p])).collect();
        let filled = fill_from_partial(&given).unwrap();
        for (i, name) in NAMES.iter().enumerate() {
            assert!(filled.0[i].dist(full.0[i]) < 0.5, "{name}: {:?} vs {:?}", filled.0[i], full.0[i]);
        }
        // An opened inner lower lip drags its neighbours along.
        let mut open = given.clone();
        let mut p23 = full[P::P2_3];
        p23.y += 10.0;
        open.push((P::P2_3, p23));
        let filled = fill_from_partial(&open).unwrap();
        assert_eq!(filled[P::P2_3], p23);
        assert!(filled[P::P2_9].y > full[P::P2_9].y + 8.0);
        assert!(filled[P::P2_7].y < full[P::P2_7].y + 2.0);
    }

    #[test]
    fn fill_rejects_missing_and_degenerate_input() {
        assert!(fill_from_partial(&[(P::P8_4, Pt::new(1.0, 1.0))]).is_err());
        let same = Pt::new(5.0, 5.0);
        let given: Vec<(P, Pt)> = REQUIRED_FOR_FILL.iter().map(|&p| (p, same)).collect();
        assert!(fill_from_partial(&given).is_err());
    }

    #[test]
    fn problems_flag_nonsense() {
        let mut m = fit_to_box(100.0, 200.0, 180.0, 230.0).unwrap();
        m.0.swap(0, 6);
        assert!(!m.problems(640, 480).is_empty());
        assert!(MouthPoints::from_flat(&[0.0; 10]).is_err());
        let mut flat = m.to_flat();
        flat[3] = f32::INFINITY;
        assert!(MouthPoints::from_flat(&flat).is_err());
    }
}
