//! Similarity transforms of the image plane (scale, rotation, translation):
//! the head's motion between frames ([`crate::head_motion`],
//! [`crate::landmark_head`]), fitted by least squares.

use crate::error::CoreError;
use crate::points::{MouthPoints, Pt};

/// A similarity transform x' = a·x − b·y + tx, y' = b·x + a·y + ty
/// (scale √(a² + b²), rotation atan2(b, a)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Similarity {
    /// Scale times the cosine of the rotation.
    pub a: f32,
    /// Scale times the sine of the rotation.
    pub b: f32,
    /// Translation in x, pixels.
    pub tx: f32,
    /// Translation in y, pixels.
    pub ty: f32,
}

impl Default for Similarity {
    fn default() -> Self {
        Similarity::IDENTITY
    }
}

impl Similarity {
    /// The identity: a = 1, b = tx = ty = 0.
    pub const IDENTITY: Similarity = Similarity { a: 1.0, b: 0.0, tx: 0.0, ty: 0.0 };

    /// Scale `s`, rotation `angle` (radians) about `centre`, then translation (dx, dy).
    pub fn about(centre: Pt, s: f32, angle: f32, dx: f32, dy: f32) -> Similarity {
        let (a, b) = (s * angle.cos(), s * angle.sin());
        Similarity {
            a,
            b,
            tx: centre.x - (a * centre.x - b * centre.y) + dx,
            ty: centre.y - (b * centre.x + a * centre.y) + dy,
        }
    }

    /// The image of `p`: (a·x − b·y + tx, b·x + a·y + ty).
    #[inline]
    pub fn apply(&self, p: Pt) -> Pt {
        Pt::new(self.a * p.x - self.b * p.y + self.tx, self.b * p.x + self.a * p.y + self.ty)
    }

    /// `self` after `other`: x ↦ self(other(x)).
    pub fn then_of(&self, other: &Similarity) -> Similarity {
        Similarity {
            a: self.a * other.a - self.b * other.b,
            b: self.b * other.a + self.a * other.b,
            tx: self.a * other.tx - self.b * other.ty + self.tx,
            ty: self.b * other.tx + self.a * other.ty + self.ty,
        }
    }

    /// The inverse; the identity when `self` is degenerate.
    pub fn inverse(&self) -> Similarity {
        let d = self.a * self.a + self.b * self.b;
        if !(d.is_finite() && d > 1e-12) {
            return Similarity::IDENTITY;
        }
        let (a, b) = (self.a / d, -self.b / d);
        Similarity { a, b, tx: -(a * self.tx - b * self.ty), ty: -(b * self.tx + a * self.ty) }
    }

    /// The scale √(a² + b²).
    pub fn scale(&self) -> f32 {
        (self.a * self.a + self.b * self.b).sqrt()
    }

    /// Rotation in radians.
    pub fn angle(&self) -> f32 {
        self.b.atan2(self.a)
    }

    /// Whether all four parameters are finite numbers.
    pub fn is_finite(&self) -> bool {
        self.a.is_finite() && self.b.is_finite() && self.tx.is_finite() && self.ty.is_finite()
    }

    /// From `[a, b, tx, ty]` given by a caller (a tracked frame's head, stored and handed back).
    ///
    /// # Errors
    /// Unless it has 4 finite numbers and scales by 0.1 to 10 (so that its inverse is sound).
    pub fn from_slice(h: &[f32]) -> Result<Similarity, CoreError> {
        let [a, b, tx, ty] = <[f32; 4]>::try_from(h).map_err(|_| {
            CoreError::Parameter(format!("the head transform needs 4 numbers [a, b, tx, ty], got {}", h.len()))
        })?;
        let sim = Similarity { a, b, tx, ty };
        if !sim.is_finite() || !(0.1..=10.0).contains(&sim.scale()) {
            return Err(CoreError::Parameter(
                "the head transform is not finite or scales by less than 0.1 or more than 10".into(),
            ));
        }
        Ok(sim)
    }

    /// `[a, b, tx, ty]`, as [`Similarity::from_slice`] reads it.
    pub fn to_array(&self) -> [f32; 4] {
        [self.a, self.b, self.tx, self.ty]
    }

    /// All points mapped.
    pub fn apply_points(&self, m: &MouthPoints) -> MouthPoints {
        let mut out = *m;
        for p in out.0.iter_mut() {
            *p = self.apply(*p);
        }
        out
    }

    /// Weighted least-squares similarity taking `src[i]` to `dst[i]` (weights
    /// `w[i]` ≥ 0); `None` with fewer than two weighted, distinct points.
    pub fn fit(src: &[Pt], dst: &[Pt], w: &[f32]) -> Option<Similarity> {
        let (mut sw, mut sx, mut sy, mut dx, mut dy) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for ((s, d), &wi) in src.iter().zip(dst).zip(w) {
            if wi > 0.0 && s.is_finite() && d.is_finite() {
                let wi = wi as f64;
                sw += wi;
                sx += wi * s.x as f64;
                sy += wi * s.y as f64;
                dx += wi * d.x as f64;
                dy += wi * d.y as f64;
            }
        }
        if sw <= 0.0 {
            return None;
        }
        let (msx, msy, mdx, mdy) = (sx / sw, sy / sw, dx / sw, dy / sw);
        let (mut num_a, mut num_b, mut den) = (0.0f64, 0.0f64, 0.0f64);
        for ((s, d), &wi) in src.iter().zip(dst).zip(w) {
            if wi > 0.0 && s.is_finite() && d.is_finite() {
                let wi = wi as f64;
                let (x, y) = (s.x as f64 - msx, s.y as f64 - msy);
                let (u, v) = (d.x as f64 - mdx, d.y as f64 - mdy);
                num_a += wi * (x * u + y * v);
                num_b += wi * (x * v - y * u);
                den += wi * (x * x + y * y);
            }
        }
        if den <= 1e-9 * sw {
            return None;
        }
        let (a, b) = (num_a / den, num_b / den);
        let s = Similarity {
            a: a as f32,
            b: b as f32,
            tx: (mdx - (a * msx - b * msy)) as f32,
            ty: (mdy - (b * msx + a * msy)) as f32,
        };
        s.is_finite().then_some(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_head_from_a_slice_is_checked() {
        let s = Similarity::about(Pt::new(10.0, 20.0), 1.1, 0.1, 3.0, -2.0);
        assert_eq!(Similarity::from_slice(&s.to_array()), Ok(s));
        assert!(Similarity::from_slice(&[1.0, 0.0, 0.0]).is_err());
        assert!(Similarity::from_slice(&[f32::NAN, 0.0, 0.0, 0.0]).is_err());
        assert!(Similarity::from_slice(&[0.0, 0.0, 0.0, 0.0]).is_err(), "degenerate: no inverse");
        assert!(Similarity::from_slice(&[20.0, 0.0, 0.0, 0.0]).is_err());
    }
}
