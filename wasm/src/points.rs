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
//! 2.4 and 2.5 (the inner mouth corners of MPEG-4, which the "2.1–2.9"
//! includes) close the inner contour; 9.15 (MPEG-4's nose base, the point the
//! MNS0 unit starts from) bounds the mouth region from above, which §1.3.3
//! says lies "below the nose". They are our choice where the text is silent.
//! The x positions of 8.6/8.5/8.8/8.7 and the P-points follow §3.3.4:
//! 8.6 between 8.4 and 8.9, 8.8 halfway 8.4→8.2, P84_88 at a quarter, P88_82 at
//! three quarters (mirrored on the right).

use crate::error::CoreError;

/// Number of hand-located points.
pub const N_POINTS: usize = 26;

/// A point in image pixels (x right, y down).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Pt {
    pub x: f32,
    pub y: f32,
}

impl Pt {
    pub const fn new(x: f32, y: f32) -> Self {
        Pt { x, y }
    }
    pub fn is_finite(self) -> bool {
        self.x.is_finite() && self.y.is_finite()
    }
    pub fn dist(self, o: Pt) -> f32 {
        ((self.x - o.x).powi(2) + (self.y - o.y).powi(2)).sqrt()
    }
}

/// Identifiers of the 26 points; the discriminant is the index in [`MouthPoints`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum P {
    P8_4 = 0,
    P8_6,
    P8_9,
    P8_1,
    P8_10,
    P8_5,
    P8_3,
    P84_88,
    P8_8,
    P88_82,
    P8_2,
    P82_87,
    P8_7,
    P87_83,
    P2_4,
    P2_7,
    P2_2,
    P2_6,
    P2_5,
    P2_9,
    P2_3,
    P2_8,
    P2_1,
    P10_8,
    P10_7,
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

/// A point's group, for drawing and for filling missing points.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Group {
    OuterUpper,
    OuterLower,
    InnerUpper,
    InnerLower,
    Face,
}

impl P {
    pub const fn index(self) -> usize {
        self as usize
    }
    pub const fn name(self) -> &'static str {
        NAMES[self as usize]
    }
    pub fn from_name(name: &str) -> Option<P> {
        NAMES.iter().position(|n| *n == name).map(|i| ALL[i])
    }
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

    pub fn to_flat(&self) -> Vec<f32> {
        self.0.iter().flat_map(|p| [p.x, p.y]).collect()
    }

    /// Mouth width MW0 = 8.3.x − 8.4.x (Alg. 3.1 step 1.2).
    pub fn mw0(&self) -> f32 {
        self[P::P8_3].x - self[P::P8_4].x
    }

    /// Mouth height MH0 = 8.2.y − 8.9.y (Alg. 3.1 step 1.2).
    pub fn mh0(&self) -> f32 {
        self[P::P8_2].y - self[P::P8_9].y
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
    pub p84_21: Pt,
    pub p83_21: Pt,
    pub p108_21: Pt,
    pub p107_21: Pt,
    pub p108_84: Pt,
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

/// The template: a neutral closed mouth in mouth coordinates, where the
/// corners are at (−1, 0) and (1, 0). Measured as the mean shape of the
/// frontal faces we have (lips, chin at 1.68 half-widths below), with the
/// unmeasured points placed by §3.3.4's x rules.
pub const TEMPLATE: [(f32, f32); N_POINTS] = [
    (-1.0, 0.0),    // 8.4
    (-0.65, -0.17), // 8.6
    (-0.29, -0.30), // 8.9
    (0.0, -0.25),   // 8.1
    (0.29, -0.30),  // 8.10
    (0.65, -0.17),  // 8.5
    (1.0, 0.0),     // 8.3
    (-0.75, 0.25),  // P84_88
    (-0.5, 0.40),   // 8.8
    (-0.25, 0.48),  // P88_82
    (0.0, 0.50),    // 8.2
    (0.25, 0.48),   // P82_87
    (0.5, 0.40),    // 8.7
    (0.75, 0.25),   // P87_83
    (-0.85, 0.02),  // 2.4
    (-0.45, 0.04),  // 2.7
    (0.0, 0.05),    // 2.2
    (0.45, 0.04),   // 2.6
    (0.85, 0.02),   // 2.5
    (-0.45, 0.06),  // 2.9
    (0.0, 0.07),    // 2.3
    (0.45, 0.06),   // 2.8
    (0.0, 1.68),    // 2.1
    (-1.8, -0.55),  // 10.8
    (1.8, -0.55),   // 10.7
    (0.0, -0.65),   // 9.15
];

/// Top and bottom of the lips in template coordinates (8.9 and 8.2), used to
/// fit the template to a box drawn around the lips.
const TEMPLATE_LIP_TOP: f32 = -0.30;
const TEMPLATE_LIP_BOTTOM: f32 = 0.50;

/// The template fitted to a box drawn tightly around the lips, corners at its
/// left and right edges: x scales with the box width, y with its height.
pub fn fit_to_box(x0: f32, y0: f32, x1: f32, y1: f32) -> Result<MouthPoints, CoreError> {
    if ![x0, y0, x1, y1].iter().all(|v| v.is_finite()) {
        return Err(CoreError::Points("the mouth box has a non-finite coordinate".into()));
    }
    let (x0, x1) = (x0.min(x1), x0.max(x1));
    let (y0, y1) = (y0.min(y1), y0.max(y1));
    if x1 - x0 < 4.0 || y1 - y0 < 2.0 {
        return Err(CoreError::Points("the mouth box is too small: drag a box around the lips".into()));
    }
    let hw = (x1 - x0) * 0.5;
    let cx = (x0 + x1) * 0.5;
    let sy = (y1 - y0) / (TEMPLATE_LIP_BOTTOM - TEMPLATE_LIP_TOP);
    let cy = y0 - TEMPLATE_LIP_TOP * sy;
    let mut pts = [Pt::default(); N_POINTS];
    for (i, p) in pts.iter_mut().enumerate() {
        let (tx, ty) = TEMPLATE[i];
        // Lips follow the box; the face points (chin, cheeks, nose) keep the
        // template's proportion to the mouth width, which varies less than lip thickness.
        let y_scale = if ALL[i].group() == Group::Face { hw } else { sy };
        *p = Pt::new(cx + tx * hw, cy + ty * y_scale);
    }
    if !pts.iter().all(|p| p.is_finite()) {
        return Err(CoreError::Points("the mouth box is too large".into()));
    }
    Ok(MouthPoints(pts))
}

/// Points that a partial point set must contain.
pub const REQUIRED_FOR_FILL: [P; 4] = [P::P8_4, P::P8_3, P::P8_1, P::P8_2];

/// Completes a partial point set: the template is fitted to the given points
/// by least-squares affine transform, the given points are kept exactly, and
/// each missing point is the fitted template point moved by the fit's error at
/// the given points it depends on (its "anchors": an inner lower lip point
/// follows 2.3, an outer lower lip point follows 8.2 and the corners, …), so
/// that an open mouth in the given points opens the filled ones too.
pub fn fill_from_partial(given: &[(P, Pt)]) -> Result<MouthPoints, CoreError> {
    for req in REQUIRED_FOR_FILL {
        if !given.iter().any(|(p, _)| *p == req) {
            return Err(CoreError::Points(format!(
                "a partial point set needs at least 8.4, 8.3, 8.1 and 8.2; {} is missing",
                req.name()
            )));
        }
    }
    for (p, v) in given {
        if !v.is_finite() {
            return Err(CoreError::Points(format!("point {} is not a finite number", p.name())));
        }
    }
    let affine = fit_affine(given).ok_or_else(|| {
        CoreError::Points("the given points are collinear or repeated: cannot fit the mouth template".into())
    })?;
    let mut known: [Option<Pt>; N_POINTS] = [None; N_POINTS];
    for &(p, v) in given {
        known[p.index()] = Some(v);
    }
    let predicted: Vec<Pt> = TEMPLATE.iter().map(|&(x, y)| affine.apply(x, y)).collect();
    let residual = |p: P| -> Option<Pt> {
        known[p.index()].map(|v| Pt::new(v.x - predicted[p.index()].x, v.y - predicted[p.index()].y))
    };
    let mut pts = [Pt::default(); N_POINTS];
    for (i, &p) in ALL.iter().enumerate() {
        if let Some(v) = known[i] {
            pts[i] = v;
            continue;
        }
        let mut dx = 0.0;
        let mut dy = 0.0;
        let mut wsum = 0.0;
        for &(a, w) in anchors(p) {
            if let Some(r) = residual(a) {
                dx += w * r.x;
                dy += w * r.y;
                wsum += w;
            }
        }
        let base = predicted[i];
        pts[i] = if wsum > 0.0 { Pt::new(base.x + dx / wsum, base.y + dy / wsum) } else { base };
    }
    Ok(MouthPoints(pts))
}

/// Which given points a missing point follows when filling (see [`fill_from_partial`]).
fn anchors(p: P) -> &'static [(P, f32)] {
    use P::*;
    match p {
        P8_6 => &[(P8_9, 0.5), (P8_4, 0.5)],
        P8_5 => &[(P8_10, 0.5), (P8_3, 0.5)],
        P8_9 => &[(P8_1, 1.0)],
        P8_10 => &[(P8_1, 1.0)],
        P84_88 => &[(P8_4, 0.5), (P8_2, 0.5)],
        P8_8 => &[(P8_2, 0.7), (P8_4, 0.3)],
        P88_82 => &[(P8_2, 1.0)],
        P82_87 => &[(P8_2, 1.0)],
        P8_7 => &[(P8_2, 0.7), (P8_3, 0.3)],
        P87_83 => &[(P8_3, 0.5), (P8_2, 0.5)],
        P2_4 => &[(P8_4, 1.0)],
        P2_5 => &[(P8_3, 1.0)],
        P2_7 | P2_6 => &[(P2_2, 1.0)],
        P2_2 => &[(P8_1, 1.0)],
        P2_9 | P2_8 => &[(P2_3, 1.0)],
        P2_3 => &[(P2_2, 1.0)],
        P2_1 => &[(P8_2, 1.0)],
        _ => &[],
    }
}

/// x' = a·x + b·y + c, y' = d·x + e·y + f.
#[derive(Clone, Copy, Debug)]
struct Affine {
    a: f32,
    b: f32,
    c: f32,
    d: f32,
    e: f32,
    f: f32,
}

impl Affine {
    fn apply(&self, x: f32, y: f32) -> Pt {
        Pt::new(self.a * x + self.b * y + self.c, self.d * x + self.e * y + self.f)
    }
}

/// Least-squares affine map from template coordinates to the given points.
fn fit_affine(given: &[(P, Pt)]) -> Option<Affine> {
    // Normal equations of [tx ty 1] · [a b c]ᵀ = x (and likewise for y), in f64.
    let mut m = [[0f64; 3]; 3];
    let mut bx = [0f64; 3];
    let mut by = [0f64; 3];
    for &(p, v) in given {
        let (tx, ty) = TEMPLATE[p.index()];
        let row = [tx as f64, ty as f64, 1.0];
        for i in 0..3 {
            for j in 0..3 {
                m[i][j] += row[i] * row[j];
            }
            bx[i] += row[i] * v.x as f64;
            by[i] += row[i] * v.y as f64;
        }
    }
    let sx = solve3(m, bx)?;
    let sy = solve3(m, by)?;
    let out =
        Affine { a: sx[0] as f32, b: sx[1] as f32, c: sx[2] as f32, d: sy[0] as f32, e: sy[1] as f32, f: sy[2] as f32 };
    let finite = [out.a, out.b, out.c, out.d, out.e, out.f].iter().all(|v| v.is_finite());
    // A usable fit spans a mouth at least 2 px wide and does not flatten it.
    let half_width = (out.a * out.a + out.d * out.d).sqrt();
    let area = (out.a * out.e - out.b * out.d).abs();
    (finite && half_width >= 1.0 && area >= 0.05).then_some(out)
}

/// Solves a 3×3 system by Cramer's rule; `None` when it is singular.
fn solve3(m: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: &[[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(&m);
    let scale = m.iter().flatten().fold(0f64, |a, v| a.max(v.abs())).max(1e-12);
    if d.abs() < 1e-9 * scale.powi(3) {
        return None;
    }
    let mut out = [0f64; 3];
    for (k, o) in out.iter_mut().enumerate() {
        let mut mk = m;
        for i in 0..3 {
            mk[i][k] = b[i];
        }
        *o = det(&mk) / d;
    }
    Some(out)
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
        for i in 0..N_POINTS {
            assert_eq!(s.0[i].y, m.0[i].y, "y of {} must be kept", NAMES[i]);
        }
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
        for i in 0..N_POINTS {
            assert!(filled.0[i].dist(full.0[i]) < 0.5, "{}: {:?} vs {:?}", NAMES[i], filled.0[i], full.0[i]);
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
