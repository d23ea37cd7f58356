//! A neutral mouth template, and the 26 points from a box or from a few
//! given points (the user's first placement, a detector's partial landmarks).

use super::{Group, MouthPoints, Pt, ALL, N_POINTS, P};
use crate::error::CoreError;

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
///
/// # Errors
/// [`CoreError::Points`] when the box is not finite or too small for a mouth.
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
///
/// # Errors
/// [`CoreError::Points`] when a point of [`REQUIRED_FOR_FILL`] is missing or not finite, or the
/// given points admit no fit.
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
