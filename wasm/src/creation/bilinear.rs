//! Bilinear and inverse bilinear maps between the unit square and a
//! quadrilateral (thesis §4.3.1–4.3.2, Eq. 4.1–4.15, after Gomes et al.).
//!
//! A [`Quad`] `[A, B, C, D]` is the image of the unit square with
//! `A = T(0,0)`, `B = T(1,0)`, `C = T(1,1)`, `D = T(0,1)`. The forward map is
//! Eq. 4.2–4.3 with the coefficients of Eq. 4.5–4.12; the inverse solves the
//! quadratics of Eq. 4.13–4.15.
//!
//! The thesis's closed form divides by `E` or `H` (Eq. 4.14–4.15), which are 0
//! for every parallelogram. We use the numerically stable quadratic formula
//! (`q = −(I + sign(I)·√disc)/2`, roots `q/H` and `J/q`), which turns into the
//! linear solution when `H → 0`, pick the root inside `[0,1]²` (with a
//! tolerance), and recover the other parameter by least squares over both
//! coordinates. Collapsed quads (a vertex repeated: the teeth quads at the
//! mouth corners are triangles), concave or self-intersecting quads that a
//! user drags into being fall back to damped Newton steps from the best
//! candidate; the result is clamped and always finite.

use crate::points::Pt;

/// A quadrilateral `[A, B, C, D]` = `[T(0,0), T(1,0), T(1,1), T(0,1)]` (§4.3.1, Fig. 4.4).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Quad(pub [Pt; 4]);

/// Parameters returned for points the inverse cannot place are clamped to this range.
pub const UV_CLAMP: (f32, f32) = (-2.0, 3.0);

/// Tolerance on `(u, v)` for "inside the quad" (shared edges belong to both quads).
pub const UV_TOL: f32 = 1e-4;

/// Largest distance in pixels between `T(u, v)` and the query for `(u, v)` to
/// count as an exact preimage.
const RESIDUAL_TOL: f64 = 1e-4;

impl Quad {
    /// The quad with vertices A = T(0,0), B = T(1,0), C = T(1,1), D = T(0,1).
    pub const fn new(a: Pt, b: Pt, c: Pt, d: Pt) -> Self {
        Quad([a, b, c, d])
    }

    /// Eq. 4.5–4.12: `T1 = a·uv + b·u + c·v + d`, `T2 = e·uv + f·u + g·v + h`.
    pub fn coeffs(&self) -> Coeffs {
        let [p1, p2, p3, p4] = self.0;
        let (a1, a2) = (p1.x as f64, p1.y as f64);
        let (b1, b2) = (p2.x as f64, p2.y as f64);
        let (c1, c2) = (p3.x as f64, p3.y as f64);
        let (d1, d2) = (p4.x as f64, p4.y as f64);
        Coeffs {
            a: c1 - b1 + a1 - d1,
            b: b1 - a1,
            c: d1 - a1,
            d: a1,
            e: c2 - b2 + a2 - d2,
            f: b2 - a2,
            g: d2 - a2,
            h: a2,
        }
    }

    /// The forward map `T(u, v)` (Eq. 4.1–4.3).
    pub fn forward(&self, u: f32, v: f32) -> Pt {
        let (x, y) = self.coeffs().eval(u as f64, v as f64);
        Pt::new(x as f32, y as f32)
    }

    /// `(u, v)` with `T(u, v) = p` (Eq. 4.13–4.15); always finite. Builds an
    /// [`InverseBilinear`]; reuse one when mapping many points.
    pub fn inverse(&self, p: Pt) -> (f32, f32) {
        InverseBilinear::new(self).map(p.x, p.y)
    }

    /// `(min x, min y, max x, max y)` of the four vertices.
    pub fn bounds(&self) -> (f32, f32, f32, f32) {
        let mut b = (f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
        for p in self.0 {
            b.0 = b.0.min(p.x);
            b.1 = b.1.min(p.y);
            b.2 = b.2.max(p.x);
            b.3 = b.3.max(p.y);
        }
        b
    }

    /// Whether every vertex is finite.
    pub fn is_finite(&self) -> bool {
        self.0.iter().all(|p| p.is_finite())
    }

    /// Twice the signed area (shoelace); positive for clockwise order on screen (y down).
    pub fn signed_area2(&self) -> f32 {
        let q = &self.0;
        let mut s = 0.0;
        for i in 0..4 {
            let (p, n) = (q[i], q[(i + 1) % 4]);
            s += p.x * n.y - n.x * p.y;
        }
        s
    }

    /// Whether (x, y) lies inside the polygon A→B→C→D (crossing number, so a
    /// point on an edge shared by two quads belongs to one of them). For a
    /// convex quad this is the set the bilinear map covers; for a concave one
    /// it excludes the fold that the bilinear image spills past the reflex
    /// vertex; for a self-intersecting one it is the bow tie's two lobes.
    #[inline]
    pub fn polygon_contains(&self, x: f32, y: f32) -> bool {
        let q = &self.0;
        let mut inside = false;
        let mut j = 3;
        for i in 0..4 {
            let (a, b) = (q[i], q[j]);
            if (a.y > y) != (b.y > y) {
                let t = (y - a.y) / (b.y - a.y);
                if x < a.x + t * (b.x - a.x) {
                    inside = !inside;
                }
            }
            j = i;
        }
        inside
    }

    /// True when every turn has the same strict sign: a proper convex quad.
    pub fn is_strictly_convex(&self) -> bool {
        let q = &self.0;
        let mut pos = 0;
        let mut neg = 0;
        for i in 0..4 {
            let (p0, p1, p2) = (q[i], q[(i + 1) % 4], q[(i + 2) % 4]);
            let c = (p1.x - p0.x) as f64 * (p2.y - p1.y) as f64 - (p1.y - p0.y) as f64 * (p2.x - p1.x) as f64;
            if c > 0.0 {
                pos += 1;
            } else if c < 0.0 {
                neg += 1;
            }
        }
        pos == 4 || neg == 4
    }
}

/// The eight coefficients of Eq. 4.5–4.12 (in `f64`).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Coeffs {
    /// Coefficient a of Eq. 4.5–4.12.
    pub a: f64,
    /// Coefficient b of Eq. 4.5–4.12.
    pub b: f64,
    /// Coefficient c of Eq. 4.5–4.12.
    pub c: f64,
    /// Coefficient d of Eq. 4.5–4.12.
    pub d: f64,
    /// Coefficient e of Eq. 4.5–4.12.
    pub e: f64,
    /// Coefficient f of Eq. 4.5–4.12.
    pub f: f64,
    /// Coefficient g of Eq. 4.5–4.12.
    pub g: f64,
    /// Coefficient h of Eq. 4.5–4.12.
    pub h: f64,
}

impl Coeffs {
    /// Eq. 4.2–4.3.
    #[inline]
    pub fn eval(&self, u: f64, v: f64) -> (f64, f64) {
        let uv = u * v;
        (self.a * uv + self.b * u + self.c * v + self.d, self.e * uv + self.f * u + self.g * v + self.h)
    }
}

/// A precomputed inverse bilinear map (§4.3.2) for many queries on one quad.
#[derive(Clone, Copy, Debug)]
pub struct InverseBilinear {
    k: Coeffs,
    /// `H = ag − ce` (Eq. 4.13), the quadratic coefficient for `v`.
    hh: f64,
    /// `E = af − be`, the quadratic coefficient for `u`.
    ee: f64,
    /// Constant parts of I, J, F, G (Eq. 4.13), which are linear in (x, y).
    i0: f64,
    j0: f64,
    f0: f64,
    g0: f64,
    /// Convex with a clear area: the analytic solution is trusted and no
    /// Newton fallback is needed to decide that a point is outside.
    regular: bool,
    /// a, b, c, e, f, g in f32 for [`InverseBilinear::refine`].
    k32: [f32; 6],
}

/// Residual accepted by [`InverseBilinear::refine`], in pixels.
const REFINE_TOL: f32 = 1e-4;

impl InverseBilinear {
    /// The inverse map of `q` (Eq. 4.13–4.15), its coefficients prepared once.
    pub fn new(q: &Quad) -> Self {
        let k = q.coeffs();
        let Coeffs { a, b, c, d, e, f, g, h } = k;
        let finite = [a, b, c, d, e, f, g, h].iter().all(|v| v.is_finite());
        let k = if finite { k } else { Coeffs { a: 0.0, b: 0.0, c: 0.0, d: 0.0, e: 0.0, f: 0.0, g: 0.0, h: 0.0 } };
        let Coeffs { a, b, c, d, e, f, g, h } = k;
        let area = (b * g - c * f).abs().max((b * (g + e) - (c + a) * f).abs());
        let size2 = b * b + c * c + f * f + g * g;
        let regular = finite && q.is_strictly_convex() && area > 1e-6 * size2.max(1e-12) && area > 1e-9;
        InverseBilinear {
            k,
            hh: a * g - c * e,
            ee: a * f - b * e,
            i0: a * h - d * e - c * f + b * g,
            j0: b * h - d * f,
            f0: a * h - d * e + c * f - b * g,
            g0: c * h - d * g,
            regular,
            k32: [a as f32, b as f32, c as f32, e as f32, f as f32, g as f32],
        }
    }

    /// The forward coefficients of the quad (Eq. 4.5–4.12).
    pub fn coeffs(&self) -> &Coeffs {
        &self.k
    }

    /// True for a strictly convex quad with non-negligible area.
    pub fn is_regular(&self) -> bool {
        self.regular
    }

    #[inline]
    fn residual2(&self, u: f64, v: f64, x: f64, y: f64) -> f64 {
        let (tx, ty) = self.k.eval(u, v);
        (tx - x) * (tx - x) + (ty - y) * (ty - y)
    }

    /// `u` for a given `v`, by least squares over both coordinates of
    /// `(x − d − c·v, y − h − g·v) = u·(a·v + b, e·v + f)`.
    #[inline]
    fn u_given_v(&self, v: f64, x: f64, y: f64) -> f64 {
        let k = &self.k;
        let (wx, wy) = (k.a * v + k.b, k.e * v + k.f);
        let (rx, ry) = (x - k.d - k.c * v, y - k.h - k.g * v);
        least_squares_scale(rx, ry, wx, wy)
    }

    #[inline]
    fn v_given_u(&self, u: f64, x: f64, y: f64) -> f64 {
        let k = &self.k;
        let (wx, wy) = (k.a * u + k.c, k.e * u + k.g);
        let (rx, ry) = (x - k.d - k.b * u, y - k.h - k.f * u);
        least_squares_scale(rx, ry, wx, wy)
    }

    /// Roots of `p·t² + q·t + r = 0` by the stable formula; a negative
    /// discriminant is treated as 0 (the caller checks the residual).
    #[inline]
    fn roots(p: f64, q: f64, r: f64) -> [Option<f64>; 2] {
        let disc = (q * q - 4.0 * p * r).max(0.0);
        let s = disc.sqrt();
        let big = -0.5 * (q + if q >= 0.0 { s } else { -s });
        let r1 = if big != 0.0 {
            Some(r / big)
        } else if p != 0.0 {
            Some(0.0)
        } else {
            None
        };
        let r2 = if p != 0.0 { Some(big / p) } else { None };
        [r1, r2]
    }

    /// The candidates from the `v` quadratic `H·v² + I·v + J = 0` (Eq. 4.13,
    /// 4.15) and, when `also_u`, from the `u` quadratic `E·u² + F·u + G = 0`
    /// (Eq. 4.14); returns the best by (distance outside [0,1]², residual).
    fn analytic(&self, x: f64, y: f64, also_u: bool) -> Candidate {
        let k = &self.k;
        let mut best = Candidate::NONE;
        let ii = k.e * x - k.a * y + self.i0;
        let jj = k.f * x - k.b * y + self.j0;
        for v in Self::roots(self.hh, ii, jj).into_iter().flatten() {
            let u = self.u_given_v(v, x, y);
            best.consider(u, v, self.residual2(u, v, x, y));
            if best.exact() && best.outside == 0.0 && !also_u {
                // The stable root comes first; an exact root inside [0,1]² is the answer.
                return best;
            }
        }
        if also_u || !best.exact() {
            let ff = k.e * x - k.a * y + self.f0;
            let gg = k.g * x - k.c * y + self.g0;
            for u in Self::roots(self.ee, ff, gg).into_iter().flatten() {
                let v = self.v_given_u(u, x, y);
                best.consider(u, v, self.residual2(u, v, x, y));
            }
        }
        best
    }

    /// Damped Newton (Gauss–Newton with a Levenberg term) on `T(u,v) = p`,
    /// for collapsed, concave or self-intersecting quads; keeps the best iterate.
    fn newton(&self, mut u: f64, mut v: f64, x: f64, y: f64) -> Candidate {
        let k = &self.k;
        let mut best = Candidate::NONE;
        best.consider(u, v, self.residual2(u, v, x, y));
        for _ in 0..12 {
            let (tx, ty) = k.eval(u, v);
            let (rx, ry) = (tx - x, ty - y);
            // Jacobian columns ∂T/∂u, ∂T/∂v.
            let (jux, juy) = (k.a * v + k.b, k.e * v + k.f);
            let (jvx, jvy) = (k.a * u + k.c, k.e * u + k.g);
            // Normal equations (JᵀJ + λI) δ = −Jᵀr.
            let (m11, m12, m22) = (jux * jux + juy * juy, jux * jvx + juy * jvy, jvx * jvx + jvy * jvy);
            let lambda = 1e-9 * (m11 + m22) + 1e-12;
            let (g1, g2) = (jux * rx + juy * ry, jvx * rx + jvy * ry);
            let (a11, a22) = (m11 + lambda, m22 + lambda);
            let det = a11 * a22 - m12 * m12;
            if !(det.is_finite() && det > 0.0) {
                break;
            }
            let du = -(a22 * g1 - m12 * g2) / det;
            let dv = -(a11 * g2 - m12 * g1) / det;
            // Limit the step so a near-singular Jacobian cannot fling us away.
            let step = (du * du + dv * dv).sqrt();
            let scale = if step > 1.0 { 1.0 / step } else { 1.0 };
            u = (u + du * scale).clamp(-4.0, 5.0);
            v = (v + dv * scale).clamp(-4.0, 5.0);
            let r2 = self.residual2(u, v, x, y);
            best.consider(u, v, r2);
            if r2 < RESIDUAL_TOL * RESIDUAL_TOL * 1e-4 {
                break;
            }
        }
        best
    }

    /// Two Newton steps (in `f32`) from a nearby solution `(u0, v0)` (a
    /// neighbouring pixel's): `Some((u, v))` when they reach a preimage within
    /// 0.0001 px.
    /// Much cheaper than solving the quadratic; for a regular quad the
    /// preimage near `[0,1]²` is unique, so it is the same answer.
    #[inline]
    pub fn refine(&self, u0: f32, v0: f32, x: f32, y: f32) -> Option<(f32, f32)> {
        // Two steps without branching (a guess a pixel away converges to
        // float precision in two), then one check.
        self.refine_n::<2>(u0, v0, x, y)
    }

    /// [`InverseBilinear::refine`] with one Newton step, for a start that is
    /// already close (an interpolation of nearby solutions).
    #[inline]
    pub fn refine1(&self, u0: f32, v0: f32, x: f32, y: f32) -> Option<(f32, f32)> {
        self.refine_n::<1>(u0, v0, x, y)
    }

    /// One Newton step from a close start, accepted within `tol` px.
    #[inline(always)]
    pub fn refine1_within(&self, u0: f32, v0: f32, x: f32, y: f32, tol: f32) -> Option<(f32, f32)> {
        self.refine_tol::<1>(u0, v0, x, y, tol)
    }

    #[inline(always)]
    fn refine_n<const N: usize>(&self, u0: f32, v0: f32, x: f32, y: f32) -> Option<(f32, f32)> {
        self.refine_tol::<N>(u0, v0, x, y, REFINE_TOL)
    }

    #[inline(always)]
    fn refine_tol<const N: usize>(&self, u0: f32, v0: f32, x: f32, y: f32, tol: f32) -> Option<(f32, f32)> {
        // In f32, relative to vertex A so that the numbers stay small.
        let [a, b, c, e, f, g] = self.k32;
        let (x, y) = ((x as f64 - self.k.d) as f32, (y as f64 - self.k.h) as f32);
        let (mut u, mut v) = (u0, v0);
        for _ in 0..N {
            let uv = u * v;
            let (rx, ry) = (a * uv + b * u + c * v - x, e * uv + f * u + g * v - y);
            let (jux, juy) = (a * v + b, e * v + f);
            let (jvx, jvy) = (a * u + c, e * u + g);
            let inv = 1.0 / (jux * jvy - jvx * juy);
            u -= (rx * jvy - ry * jvx) * inv;
            v -= (jux * ry - juy * rx) * inv;
        }
        let uv = u * v;
        let (rx, ry) = (a * uv + b * u + c * v - x, e * uv + f * u + g * v - y);
        // NaN (a singular step) fails the comparison.
        (rx * rx + ry * ry <= tol * tol).then_some((u, v))
    }

    /// `(u, v)` with `T(u, v) = (x, y)`; the root inside `[0,1]²` when there
    /// is one, the nearest exact preimage otherwise, and for points no
    /// preimage reaches (outside a degenerate quad) the best Newton iterate.
    /// Clamped to [`UV_CLAMP`]; never NaN.
    pub fn map(&self, x: f32, y: f32) -> (f32, f32) {
        let (x, y) = (x as f64, y as f64);
        if !(x.is_finite() && y.is_finite()) {
            return (0.5, 0.5);
        }
        let mut best = self.analytic(x, y, !self.regular);
        if !best.exact() || (!self.regular && best.outside > UV_TOL as f64) {
            let start =
                if best.u.is_finite() { (best.u.clamp(-1.0, 2.0), best.v.clamp(-1.0, 2.0)) } else { (0.5, 0.5) };
            let n = self.newton(start.0, start.1, x, y);
            best.merge(n);
            if !self.regular && !best.inside() {
                best.merge(self.newton(0.5, 0.5, x, y));
            }
        }
        best.clamped()
    }

    /// `Some((u, v))` when `(x, y)` lies in the quad: an exact preimage with
    /// `(u, v)` in `[0,1]²` grown by `tol`. Fast for regular quads.
    #[inline]
    pub fn contains(&self, x: f32, y: f32, tol: f32) -> Option<(f32, f32)> {
        let (xd, yd) = (x as f64, y as f64);
        if !(xd.is_finite() && yd.is_finite()) {
            return None;
        }
        let tol = tol as f64;
        let best = self.analytic(xd, yd, !self.regular);
        if best.exact() && best.outside <= tol {
            return Some(best.clamped());
        }
        if self.regular {
            return None;
        }
        let mut b = best;
        let start = if best.u.is_finite() { (best.u.clamp(-0.5, 1.5), best.v.clamp(-0.5, 1.5)) } else { (0.5, 0.5) };
        b.merge(self.newton(start.0, start.1, xd, yd));
        if !(b.exact() && b.outside <= tol) {
            b.merge(self.newton(0.5, 0.5, xd, yd));
        }
        (b.exact() && b.outside <= tol).then(|| b.clamped())
    }
}

/// A candidate preimage, ranked by exactness, then distance outside [0,1]², then residual.
#[derive(Clone, Copy, Debug)]
struct Candidate {
    u: f64,
    v: f64,
    r2: f64,
    outside: f64,
}

impl Candidate {
    const NONE: Candidate = Candidate { u: f64::NAN, v: f64::NAN, r2: f64::INFINITY, outside: f64::INFINITY };

    #[inline]
    fn exact(&self) -> bool {
        self.r2 <= RESIDUAL_TOL * RESIDUAL_TOL
    }

    #[inline]
    fn inside(&self) -> bool {
        self.exact() && self.outside <= UV_TOL as f64
    }

    #[inline]
    fn better_than(&self, o: &Candidate) -> bool {
        match (self.exact(), o.exact()) {
            (true, false) => true,
            (false, true) => false,
            (true, true) => self.outside < o.outside || (self.outside == o.outside && self.r2 < o.r2),
            (false, false) => self.r2 < o.r2,
        }
    }

    #[inline]
    fn consider(&mut self, u: f64, v: f64, r2: f64) {
        if !(u.is_finite() && v.is_finite() && r2.is_finite()) {
            return;
        }
        let out = |t: f64| {
            if t < 0.0 {
                -t
            } else if t > 1.0 {
                t - 1.0
            } else {
                0.0
            }
        };
        let c = Candidate { u, v, r2, outside: out(u).max(out(v)) };
        if c.better_than(self) {
            *self = c;
        }
    }

    fn merge(&mut self, o: Candidate) {
        if o.u.is_finite() && o.better_than(self) {
            *self = o;
        }
    }

    fn clamped(&self) -> (f32, f32) {
        let c = |t: f64| {
            if t.is_finite() {
                (t as f32).clamp(UV_CLAMP.0, UV_CLAMP.1)
            } else {
                0.5
            }
        };
        (c(self.u), c(self.v))
    }
}

/// The `t` minimising |(rx, ry) − t·(wx, wy)|; 0.5 (the middle of the square)
/// when the direction vanishes, as on a collapsed quad.
#[inline]
fn least_squares_scale(rx: f64, ry: f64, wx: f64, wy: f64) -> f64 {
    let ww = wx * wx + wy * wy;
    if ww > 1e-18 {
        (rx * wx + ry * wy) / ww
    } else {
        0.5
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_square_is_identity() {
        let q = Quad::new(Pt::new(0.0, 0.0), Pt::new(1.0, 0.0), Pt::new(1.0, 1.0), Pt::new(0.0, 1.0));
        let (u, v) = q.inverse(Pt::new(0.25, 0.75));
        assert!((u - 0.25).abs() < 1e-6 && (v - 0.75).abs() < 1e-6);
    }

    #[test]
    fn one_newton_step_from_an_interpolated_start() {
        // A skewed quad about 40 × 30 px: the mean of two solutions 8 px
        // apart is close enough for one step; a start far off is refused, not
        // returned unconverged.
        let q = Quad::new(Pt::new(100.0, 200.0), Pt::new(141.0, 195.0), Pt::new(146.0, 233.0), Pt::new(97.0, 226.0));
        let inv = InverseBilinear::new(&q);
        let (a, b) = (inv.map(110.0, 210.0), inv.map(118.0, 210.0));
        let start = ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5);
        let exact = inv.map(114.0, 210.0);
        let (u, v) = inv.refine1(start.0, start.1, 114.0, 210.0).expect("one step suffices");
        assert!((u - exact.0).abs() < 1e-4 && (v - exact.1).abs() < 1e-4, "{u} {v} vs {exact:?}");
        assert_eq!(inv.refine1(0.95, 0.95, 114.0, 210.0), None);
    }

    #[test]
    fn collapsed_to_a_point_is_finite() {
        let p = Pt::new(3.0, 4.0);
        let q = Quad::new(p, p, p, p);
        let (u, v) = q.inverse(Pt::new(10.0, -2.0));
        assert!(u.is_finite() && v.is_finite());
    }
}
