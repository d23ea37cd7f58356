//! Label images of quads painted by row spans (which target quad k or quad j
//! of V covers each window pixel), and the rectangles the compositor works on.

use super::map::{fmax, fmin};
use crate::bilinear::Quad;
use crate::edges::Rect;
use crate::quads::{self, N_SCALING_QUADS};
use crate::warp::DstQuad;

/// Paints `tag` over the window pixels of `r` that lie in `d` (the first
/// tag painted wins with `first_wins`, the last otherwise). A regular quad's
/// rows are its edge test's spans, untested; a convex one's are tested at
/// the two pixels at each end; other quads pixel by pixel.
pub(super) fn paint(img: &mut [u8], ww: usize, win: Rect, d: &DstQuad, r: Rect, tag: u8, first_wins: bool) {
    let sure = d.inv.is_regular();
    // A collapsed quad (a triangle) or another convex polygon: rows are spans too.
    let convex = !sure && weakly_convex(&d.quad);
    for y in r.y0..r.y1 {
        let gy = (y + win.y0) as f32;
        let (x0, x1) = if convex {
            let (lo, hi) = convex_row_span(&d.quad, gy);
            span_of(lo, hi, 1.0, win.x0, r)
        } else if sure {
            // The edge test's own span (`DstQuad::row_span`, the same
            // inequalities solved for x): no pixel of it needs a test.
            match d.row_span(gy) {
                Some((lo, hi)) => span_of(lo, hi, 0.0, win.x0, r),
                None => (r.x0, r.x0),
            }
        } else {
            (r.x0, r.x1)
        };
        let row = &mut img[y * ww..(y + 1) * ww];
        // Inner pixels of a span need no test: set them by slices.
        let (m0, m1) = if sure {
            (x0, x1)
        } else if convex {
            ((x0 + 2).min(x1), x1.saturating_sub(2).max(x0 + 2).min(x1))
        } else {
            (x1, x1)
        };
        for x in (x0..m0).chain(m1..x1) {
            if !d.covers((x + win.x0) as f32, gy) {
                continue;
            }
            if first_wins && row[x] != 0 {
                continue;
            }
            row[x] = tag;
        }
        if let Some(mid) = row.get_mut(m0..m1) {
            if first_wins {
                for c in mid.iter_mut() {
                    *c = if *c != 0 { *c } else { tag };
                }
            } else {
                mid.fill(tag);
            }
        }
    }
}

/// Whether every vertex of `q` lies on the inner side of every edge of
/// non-zero length (a convex quad, possibly with repeated vertices), with a
/// clear area.
pub(super) fn weakly_convex(q: &Quad) -> bool {
    let area = q.signed_area2();
    if !(area.abs() > 1e-3) {
        return false;
    }
    let sign = area.signum();
    let p = &q.0;
    (0..4).all(|i| {
        let (a, b) = (p[i], p[(i + 1) % 4]);
        let (ex, ey) = (b.x - a.x, b.y - a.y);
        ex.abs() + ey.abs() < 1e-6 || p.iter().all(|v| sign * (ex * (v.y - a.y) - ey * (v.x - a.x)) >= -1e-3)
    })
}

/// The x-interval of row `y` inside the convex polygon `q` (empty when lo > hi).
pub(super) fn convex_row_span(q: &Quad, y: f32) -> (f32, f32) {
    let sign = q.signed_area2().signum();
    let p = &q.0;
    let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
    for i in 0..4 {
        let (a, b) = (p[i], p[(i + 1) % 4]);
        let (ex, ey) = (b.x - a.x, b.y - a.y);
        if ex.abs() + ey.abs() < 1e-6 {
            continue;
        }
        // Inside: sign·(ex·(y − a.y) − ey·(x − a.x)) ≥ 0, i.e. c − dd·x ≥ 0.
        let dd = sign * ey;
        let c = sign * (ex * (y - a.y) + ey * a.x);
        if dd > 1e-9 {
            hi = fmin(hi, c / dd);
        } else if dd < -1e-9 {
            lo = fmax(lo, c / dd);
        } else if c < 0.0 {
            return (1.0, 0.0);
        }
    }
    (lo, hi)
}

/// Window columns of `r` whose centres lie in the photo x-interval [lo, hi]
/// grown by `margin` pixels on each side.
pub(super) fn span_of(lo: f32, hi: f32, margin: f32, win_x0: usize, r: Rect) -> (usize, usize) {
    if lo.is_nan() || hi.is_nan() || lo > hi {
        return (r.x0, r.x0);
    }
    let lo = (lo - win_x0 as f32 - margin).ceil();
    let hi = (hi - win_x0 as f32 + margin).floor() + 1.0;
    let clip = |v: f32| {
        if v.is_nan() {
            r.x0
        } else {
            fmin(fmax(v, r.x0 as f32), r.x1 as f32) as usize
        }
    };
    let (a, b) = (clip(lo), clip(hi));
    (a, b.max(a))
}

/// The pixels of `q` within the window, in window coordinates.
pub(super) fn local_rect(q: &Quad, win: &Rect) -> Option<Rect> {
    let (x0, y0, x1, y1) = q.bounds();
    if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
        return None;
    }
    let clip = |v: f32, lo: usize, hi: usize| (v.clamp(lo as f32, hi as f32) as usize).clamp(lo, hi) - lo;
    let r = Rect {
        x0: clip((x0 - 1e-3).ceil(), win.x0, win.x1),
        y0: clip((y0 - 1e-3).ceil(), win.y0, win.y1),
        x1: clip((x1 + 1e-3).floor() + 1.0, win.x0, win.x1),
        y1: clip((y1 + 1e-3).floor() + 1.0, win.y0, win.y1),
    };
    (r.width() > 0 && r.height() > 0).then_some(r)
}

/// Bounds of the mouth box DEBA ∪ EFCB of a scaling division.
pub(super) fn box_bounds(q: &[Quad; N_SCALING_QUADS]) -> (f32, f32, f32, f32) {
    let (a, b) = (q[quads::DEBA].bounds(), q[quads::EFCB].bounds());
    (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3))
}
