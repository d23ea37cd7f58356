//! Matching helpers of the tracker: one point's template searched by γ
//! (§3.3, Eq. 3.1), a large region searched coarse-to-fine, the frames'
//! green planes and pyramids, and the rectangles the searches read.

use crate::edges::Rect;
use crate::frame::{Plane, RgbaView};
use crate::ncc::{Content, Integral, Matcher, Offsets, Template};
use crate::points::{MouthPoints, Pt};

/// Matching scratch: template and γ map.
#[derive(Clone, Debug, Default)]
pub(super) struct Scratch {
    pub(super) tpl: Template,
    pub(super) matcher: Matcher,
}

/// Half- and quarter-resolution planes of a frame, for coarse-to-fine search.
#[derive(Clone, Debug, Default)]
pub(super) struct Pyramid {
    pub(super) half: Plane,
    pub(super) quarter: Plane,
}

/// The match of one point.
#[derive(Clone, Copy, Debug)]
pub(super) struct PointMatch {
    pub(super) pos: Pt,
    pub(super) gamma: f32,
}

pub(super) fn round_i(v: f32) -> i64 {
    if v.is_finite() {
        v.round().clamp(-1e9, 1e9) as i64
    } else {
        0
    }
}

/// Cuts the template `content` around `from` in `src` and searches it in
/// `cur` (whose integral images are `integ`) at the offsets `off` moved by
/// `pred − from` (rounded). The result is `from` plus the best offset.
#[allow(clippy::too_many_arguments)]
pub(super) fn match_point(
    sc: &mut Scratch,
    integ: &Integral,
    src: &Plane,
    cur: &Plane,
    from: Pt,
    content: Content,
    pred: Pt,
    off: Offsets,
    subpixel: bool,
) -> Option<PointMatch> {
    if !from.is_finite() || !pred.is_finite() {
        return None;
    }
    if !sc.tpl.extract(src, (round_i(from.x), round_i(from.y)), content) {
        return None;
    }
    let sx = round_i(pred.x - from.x).clamp(-100_000, 100_000) as i32;
    let sy = round_i(pred.y - from.y).clamp(-100_000, 100_000) as i32;
    let m = sc.matcher.search(cur, integ, &sc.tpl, off.shifted(sx, sy), subpixel);
    if !m.valid {
        return None;
    }
    let (dx, dy) = m.offset();
    Some(PointMatch { pos: Pt::new(from.x + dx, from.y + dy), gamma: m.gamma })
}

/// 2×2 box downsampling of `src` over `r` into `dst` (sized to half of
/// `src`); returns the covered rectangle of `dst`.
pub(super) fn downsample(src: &Plane, r: Rect, dst: &mut Plane) -> Rect {
    let (dw, dh) = (src.width / 2, src.height / 2);
    if dst.width != dw || dst.height != dh {
        dst.resize(dw, dh);
    }
    let d = Rect { x0: r.x0 / 2, y0: r.y0 / 2, x1: (r.x1 / 2).min(dw), y1: (r.y1 / 2).min(dh) };
    for y in d.y0..d.y1 {
        let a = &src.data[2 * y * src.width..][..src.width];
        let b = &src.data[(2 * y + 1) * src.width..][..src.width];
        let row = &mut dst.data[y * dw..][..dw];
        for x in d.x0..d.x1 {
            row[x] = 0.25 * (a[2 * x] + a[2 * x + 1] + b[2 * x] + b[2 * x + 1]);
        }
    }
    d
}

/// A large region for [`region_shift`]: its centre and the distances to its
/// left, right, top and bottom borders, in full-resolution pixels.
#[derive(Clone, Copy, Debug)]
pub(super) struct Region {
    pub(super) at: Pt,
    pub(super) left: f32,
    pub(super) right: f32,
    pub(super) up: f32,
    pub(super) down: f32,
}

/// Coarse-to-fine search of a region of `prev` in `cur`: at quarter
/// resolution over `pred` ± `range` (left, right, up, down; full-resolution
/// pixels), then ±2 at half resolution. Returns the region's displacement in
/// full-resolution pixels and γ at half resolution.
#[allow(clippy::too_many_arguments)]
pub(super) fn region_shift(
    sc: &mut Scratch,
    prev: &Pyramid,
    cur: &Pyramid,
    integ_q: &Integral,
    integ_h: &Integral,
    reg: Region,
    pred: (f32, f32),
    range: (f32, f32, f32, f32),
) -> Option<((f32, f32), f32)> {
    let q = |v: f32, k: f32| if v.is_finite() { ((v / k).round() as i32).clamp(1, 100_000) } else { 1 };
    let content = |k: f32| Content {
        s_start: q(reg.left, k),
        s_end: q(reg.right, k),
        t_start: q(reg.up, k),
        t_end: q(reg.down, k),
    };
    let fq = Pt::new(reg.at.x / 4.0, reg.at.y / 4.0);
    let pq = Pt::new(fq.x + pred.0 / 4.0, fq.y + pred.1 / 4.0);
    let (rl, rr, ru, rd) = range;
    let off_q = Offsets { dx_min: -q(rl, 4.0), dx_max: q(rr, 4.0), dy_min: -q(ru, 4.0), dy_max: q(rd, 4.0) };
    let mq = match_point(sc, integ_q, &prev.quarter, &cur.quarter, fq, content(4.0), pq, off_q, true)?;
    let fh = Pt::new(reg.at.x / 2.0, reg.at.y / 2.0);
    let ph = Pt::new(fh.x + 2.0 * (mq.pos.x - fq.x), fh.y + 2.0 * (mq.pos.y - fq.y));
    let mh = match_point(sc, integ_h, &prev.half, &cur.half, fh, content(2.0), ph, Offsets::square(2), true)?;
    Some((((mh.pos.x - fh.x) * 2.0, (mh.pos.y - fh.y) * 2.0), mh.gamma))
}

/// Green channel of `img` over `r` into `plane` (sized to the image).
pub(super) fn fill_green(img: &RgbaView, plane: &mut Plane, r: Rect) {
    let w = img.width;
    let (x0, x1) = (r.x0.min(w), r.x1.min(w));
    for y in r.y0..r.y1.min(img.height) {
        let src = &img.data[(y * w + x0) * 4..(y * w + x1) * 4];
        let dst = &mut plane.data[y * w + x0..y * w + x1];
        for (d, px) in dst.iter_mut().zip(src.chunks_exact(4)) {
            *d = px[1] as f32;
        }
    }
}

/// Bounding box of the finite points grown by `margin`, clipped to the image.
pub(super) fn points_rect(m: &MouthPoints, margin: f32, width: usize, height: usize) -> Rect {
    let (mut x0, mut y0, mut x1, mut y1) = (f32::MAX, f32::MAX, f32::MIN, f32::MIN);
    for p in m.0.iter().filter(|p| p.is_finite()) {
        x0 = x0.min(p.x);
        y0 = y0.min(p.y);
        x1 = x1.max(p.x);
        y1 = y1.max(p.y);
    }
    if x0 > x1 {
        return Rect { x0: 0, y0: 0, x1: width, y1: height };
    }
    Rect::from_corners_clipped(x0, y0, x1, y1, margin, width, height)
}

/// True when `a` and `b` hold the same values over `r`.
pub(super) fn same_area(a: &Plane, b: &Plane, r: Rect) -> bool {
    if a.width != b.width || a.height != b.height {
        return false;
    }
    let (x0, x1) = (r.x0.min(a.width), r.x1.min(a.width));
    (r.y0..r.y1.min(a.height))
        .all(|y| a.data[y * a.width + x0..y * a.width + x1] == b.data[y * b.width + x0..y * b.width + x1])
}

/// Share of a content window around `at` inside a `width` × `height` frame.
pub(super) fn inside_share(at: Pt, c: Content, width: usize, height: usize) -> f32 {
    let w = ((at.x + c.s_end as f32).min(width as f32 - 1.0) - (at.x - c.s_start as f32).max(0.0)).max(0.0);
    let h = ((at.y + c.t_end as f32).min(height as f32 - 1.0) - (at.y - c.t_start as f32).max(0.0)).max(0.0);
    w * h / ((c.width() - 1).max(1) * (c.height() - 1).max(1)) as f32
}
