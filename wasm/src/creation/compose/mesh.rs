//! The composed map rasterised by an adaptive mesh (the reduced division's
//! way, and [`super::ComposeParams::exact_map`]'s per-pixel reference); see
//! the module doc of [`super`].

use super::map::{fmax, fmin, lerp2, predict, sample, sample_fixed, to_fixed, LastHit, Map, Node};
use super::MapStats;
use crate::edges::Rect;
use crate::warp::sample_bilinear_u8;

/// Spacing in pixels of the coarsest nodes of the composed map.
pub(super) const MAP_CELL: usize = 16;

/// Largest deviation (px, in either coordinate) of an exact node from the
/// interpolation of its cell's corners for the cell to be interpolated.
pub const MAP_TOL: f32 = 0.25;

/// Margin (px) around V's teeth quads within which cells take the per-pixel
/// teeth path.
pub(super) const TEETH_BOX_MARGIN: f32 = 1.5;

/// Rasterises the composed map into V″ by an adaptive mesh (see the module
/// doc): a cell whose five new nodes (edge midpoints and centre, exact) lie
/// within [`MAP_TOL`] of the interpolation of its corners is filled by
/// interpolating its four quarters; near V's teeth only r is interpolated and
/// the rest is exact per pixel; other cells are split.
pub(super) struct Raster<'m, 'a> {
    pub(super) map: &'m Map<'a>,
    pub(super) stats: MapStats,
    pub(super) vbuf: &'m mut [u8],
    pub(super) fade: &'m mut [f32],
    pub(super) ww: usize,
    pub(super) r1: Rect,
    pub(super) shared: &'m mut [(u32, Node)],
    pub(super) stamp: u32,
    /// Row length of `shared`.
    pub(super) sw: usize,
}

#[inline]
pub(super) fn dev(a: (f32, f32), b: (f32, f32), c: (f32, f32)) -> f32 {
    let (mx, my) = ((b.0 + c.0) * 0.5, (b.1 + c.1) * 0.5);
    let (dx, dy) = ((a.0 - mx).abs(), (a.1 - my).abs());
    // Comparisons rather than `f32::max`, a library call in wasm; NaN in either is infinite.
    if dx >= dy {
        dx
    } else if dy > dx {
        dy
    } else {
        f32::INFINITY
    }
}

/// One row of a cell being filled: window row `y`, the cell's left column
/// `cx`, the clipped columns `x0..x1`, the row's place `ty` down the cell,
/// 1 / cell size, and the fade at the row's left end and its step.
#[derive(Clone, Copy)]
struct CellRow {
    y: i32,
    cx: i32,
    x0: i32,
    x1: i32,
    ty: f32,
    inv: f32,
    fl: f32,
    df: f32,
}

/// Row length of the compositor's shared-node table for the window `win`.
pub(super) fn shared_width(win: Rect) -> usize {
    win.width() / 2 + MAP_CELL
}

impl Raster<'_, '_> {
    /// V″ over R1: exactly at every pixel with `exact`, else by the adaptive
    /// mesh from a [`MAP_CELL`] grid of nodes (kept in `grid`).
    pub(super) fn mesh(&mut self, exact: bool, grid: &mut Vec<Node>) {
        let (r1, ww) = (self.r1, self.ww);
        if exact {
            for y in r1.y0..r1.y1 {
                let mut near = Node::default();
                for x in r1.x0..r1.x1 {
                    if self.map.tag[y * ww + x] != 0 {
                        near = self.map.node(x as i32, y as i32, &near);
                        self.put(x as i32, y as i32, &near);
                    }
                }
            }
            return;
        }
        let g = MAP_CELL;
        let nx = r1.width().div_ceil(g);
        let ny = r1.height().div_ceil(g);
        grid.clear();
        for j in 0..=ny {
            let mut near = Node::default();
            for i in 0..=nx {
                near = self.map.node((r1.x0 + i * g) as i32, (r1.y0 + j * g) as i32, &near);
                grid.push(near);
            }
        }
        self.stats.nodes += grid.len();
        let at = |i: usize, j: usize| grid[j * (nx + 1) + i];
        for j in 0..ny {
            for i in 0..nx {
                let c = [at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1)];
                self.cell((r1.x0 + i * g) as i32, (r1.y0 + j * g) as i32, g as i32, &c);
            }
        }
    }

    /// The exact node at (x, y) (see [`Map::node`]), evaluated once per frame
    /// at even pixels: a cell's right and bottom midpoints are its
    /// neighbours' left and top ones, and both are warm-started from the
    /// same corner node, so sharing them changes no result.
    pub(super) fn shared_node(&mut self, x: i32, y: i32, near: &Node) -> Node {
        // Relative to R1's corner, where the cells start.
        let (rx, ry) = (x - self.r1.x0 as i32, y - self.r1.y0 as i32);
        let slot = if rx >= 0 && ry >= 0 && rx % 2 == 0 && ry % 2 == 0 && ((rx / 2) as usize) < self.sw {
            Some((ry / 2) as usize * self.sw + (rx / 2) as usize)
        } else {
            None
        };
        if let Some(e) = slot.and_then(|i| self.shared.get(i)) {
            if e.0 == self.stamp {
                return e.1;
            }
        }
        let n = self.map.node_from(x, y, near, true);
        self.stats.nodes += 1;
        if let Some(e) = slot.and_then(|i| self.shared.get_mut(i)) {
            *e = (self.stamp, n);
        }
        n
    }

    #[inline(always)]
    pub(super) fn store(&mut self, i: usize, c: [u8; 4]) {
        if let Some(o) = self.vbuf.get_mut(i * 4..i * 4 + 4) {
            o.copy_from_slice(&c);
        }
    }

    /// Writes the exact node `n` at window pixel (x, y).
    #[inline]
    pub(super) fn put(&mut self, x: i32, y: i32, n: &Node) {
        let r = self.r1;
        if x < r.x0 as i32 || y < r.y0 as i32 || x >= r.x1 as i32 || y >= r.y1 as i32 {
            return;
        }
        let i = y as usize * self.ww + x as usize;
        if self.map.tag[i] == 0 {
            return;
        }
        let c = self.map.src.shade(n.s, n.f, n.w);
        self.store(i, c);
        self.fade[i] = n.fade;
        self.stats.exact += 1;
    }

    /// Whether any pixel of the cell lies in the target division.
    pub(super) fn any_inside(&self, cx: i32, cy: i32, g: i32) -> bool {
        let r = self.r1;
        let (x0, x1) = (cx.max(r.x0 as i32) as usize, ((cx + g) as usize).min(r.x1));
        let (y0, y1) = (cy.max(r.y0 as i32) as usize, ((cy + g) as usize).min(r.y1));
        // A sub-cell of the grid's last column or row can lie wholly past R1
        // (and past the window's last pixel).
        if x0 >= x1 {
            return false;
        }
        (y0..y1).any(|y| self.map.tag[y * self.ww + x0..y * self.ww + x1].iter().any(|&t| t != 0))
    }

    /// The cell of size `g` at window pixel (cx, cy) with corner nodes
    /// `c` = [top left, top right, bottom left, bottom right].
    pub(super) fn cell(&mut self, cx: i32, cy: i32, g: i32, c: &[Node; 4]) {
        if c.iter().all(|n| n.k == 0) && !self.any_inside(cx, cy, g) {
            return;
        }
        if g <= 1 {
            self.put(cx, cy, &c[0]);
            return;
        }
        let h = g / 2;
        let m = self.map;
        let (tm, lm) = if g == 2 {
            self.stats.nodes += 2;
            (
                m.node_from(cx + h, cy, &predict(&c[0], &c[1]), true),
                m.node_from(cx, cy + h, &predict(&c[0], &c[2]), true),
            )
        } else {
            (self.shared_node(cx + h, cy, &predict(&c[0], &c[1])), self.shared_node(cx, cy + h, &predict(&c[0], &c[2])))
        };
        let ce = m.node_from(cx + h, cy + h, &predict(&tm, &predict(&c[2], &c[3])), true);
        self.stats.nodes += 1;
        if g == 2 {
            self.put(cx, cy, &c[0]);
            self.put(cx + 1, cy, &tm);
            self.put(cx, cy + 1, &lm);
            self.put(cx + 1, cy + 1, &ce);
            return;
        }
        let rm = self.shared_node(cx + g, cy + h, &predict(&c[1], &c[3]));
        let bm = self.shared_node(cx + h, cy + g, &predict(&c[2], &c[3]));
        let err = |get: fn(&Node) -> (f32, f32)| {
            let mid = |a: &Node, b: &Node| (get(a), get(b));
            let (a, b) = mid(&c[0], &c[3]);
            let (d, e) = mid(&c[1], &c[2]);
            let m = fmax(dev(get(&tm), get(&c[0]), get(&c[1])), dev(get(&lm), get(&c[0]), get(&c[2])));
            let m = fmax(m, dev(get(&rm), get(&c[1]), get(&c[3])));
            let m = fmax(m, dev(get(&bm), get(&c[2]), get(&c[3])));
            fmax(m, dev(get(&ce), ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5), ((d.0 + e.0) * 0.5, (d.1 + e.1) * 0.5)))
        };
        let all = [&c[0], &c[1], &c[2], &c[3], &tm, &lm, &rm, &bm, &ce];
        let teethy = m.teeth_box.is_some_and(|b| {
            let mut rb = (f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
            for n in all {
                rb = (fmin(rb.0, n.r.0), fmin(rb.1, n.r.1), fmax(rb.2, n.r.0), fmax(rb.3, n.r.1));
            }
            all.iter().any(|n| n.teeth) || !(rb.2 < b.0 || rb.0 > b.2 || rb.3 < b.1 || rb.1 > b.3)
        });
        // At g = 4 the quarters are filled from their own exact nodes 2 px
        // apart, so every pixel lies within a pixel of an exact node: across
        // a kink the fill's error is then about half the deviation found at
        // the cell's midpoints, and twice the tolerance keeps it within
        // MAP_TOL. (Larger cells keep MAP_TOL: between nodes 4 px or more
        // apart a thin quad can hide.)
        let tol = if g == 4 { 2.0 * MAP_TOL } else { MAP_TOL };
        let ok = if teethy { err(|n| n.r) } else { err(|n| n.s) } <= tol;
        // Near the teeth, where the photo position passes the check too, the
        // pixels whose r is clear of the teeth quads take it interpolated.
        let photo_ok = teethy && ok && err(|n| n.s) <= tol;
        for q in 0..4 {
            let (x, y, n) = match q {
                0 => (cx, cy, [c[0], tm, lm, ce]),
                1 => (cx + h, cy, [tm, c[1], ce, rm]),
                2 => (cx, cy + h, [lm, ce, c[2], bm]),
                _ => (cx + h, cy + h, [ce, rm, bm, c[3]]),
            };
            if ok {
                self.fill(x, y, h, &n, teethy, photo_ok);
            } else {
                self.cell(x, y, h, &n);
            }
        }
    }

    /// Fills the cell of size `h` at (cx, cy) by interpolating its corner
    /// nodes `n`: the photo position, or with `teeth` V's point r, from
    /// which the rest is exact per pixel.
    pub(super) fn fill(&mut self, cx: i32, cy: i32, h: i32, n: &[Node; 4], teeth: bool, photo_ok: bool) {
        let r = self.r1;
        let (x0, x1) = (cx.max(r.x0 as i32), (cx + h).min(r.x1 as i32));
        let (y0, y1) = (cy.max(r.y0 as i32), (cy + h).min(r.y1 as i32));
        // A quarter of the grid's last column or row can lie wholly past R1
        // (and past the window's last pixel): nothing to fill.
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        let inv = 1.0 / h as f32;
        if h == 2 && !teeth {
            self.fill_quarter(cx, cy, (x0, x1, y0, y1), n);
            return;
        }
        let mut row_guess = n[0].hit;
        for y in y0..y1 {
            let ty = (y - cy) as f32 * inv;
            let (fl, fr) = (n[0].fade + (n[2].fade - n[0].fade) * ty, n[1].fade + (n[3].fade - n[1].fade) * ty);
            let df = (fr - fl) * inv;
            let c = CellRow { y, cx, x0, x1, ty, inv, fl, df };
            if !teeth {
                self.fill_photo_row(&c, n);
            } else {
                self.fill_teeth_row(&c, n, photo_ok, &mut row_guess);
            }
        }
    }

    /// A 2 × 2 quarter at (cx, cy), clipped to `(x0, x1, y0, y1)`: its corner
    /// node and three midpoints, without a row set-up each.
    fn fill_quarter(&mut self, cx: i32, cy: i32, (x0, x1, y0, y1): (i32, i32, i32, i32), n: &[Node; 4]) {
        let reduced = self.map.reduced;
        let mid = |a: (f32, f32), b: (f32, f32)| ((a.0 + b.0) * 0.5, (a.1 + b.1) * 0.5);
        let (m01, m02, m13) = (mid(n[0].s, n[1].s), mid(n[0].s, n[2].s), mid(n[1].s, n[3].s));
        let px = [
            (0, 0, n[0].s, n[0].fade),
            (1, 0, m01, (n[0].fade + n[1].fade) * 0.5),
            (0, 1, m02, (n[0].fade + n[2].fade) * 0.5),
            (1, 1, mid(m02, m13), (n[0].fade + n[1].fade + n[2].fade + n[3].fade) * 0.25),
        ];
        for (dx, dy, p, fade) in px {
            let (x, y) = (cx + dx, cy + dy);
            if x < x0 || x >= x1 || y < y0 || y >= y1 {
                continue;
            }
            let i = y as usize * self.ww + x as usize;
            if self.map.tag.get(i).is_none_or(|&t| t == 0) {
                continue;
            }
            let c = sample(&self.map.src.photo, p);
            self.store(i, c);
            if reduced {
                if let Some(f) = self.fade.get_mut(i) {
                    *f = fade;
                }
            }
            self.stats.interpolated += 1;
        }
    }

    /// One row of a cell away from the teeth: the photo position
    /// interpolated between the corners' (bilinearly), sampled per pixel.
    fn fill_photo_row(&mut self, c: &CellRow, n: &[Node; 4]) {
        let CellRow { y, cx, x0, x1, ty, inv, fl, df } = *c;
        let reduced = self.map.reduced;
        let row = y as usize * self.ww;
        let l = lerp2(n[0].s, n[2].s, ty);
        let rr = lerp2(n[1].s, n[3].s, ty);
        let (dx, dy) = ((rr.0 - l.0) * inv, (rr.1 - l.1) * inv);
        let photo = &self.map.src.photo;
        // The samples are convex combinations of the corners: when
        // those are inside the photo, no pixel needs clamping.
        let (pw, ph) = (photo.width as f32 - 1.001, photo.height as f32 - 1.001);
        let inner = n.iter().all(|c| c.s.0 >= 0.0 && c.s.1 >= 0.0 && c.s.0 < pw && c.s.1 < ph);
        let tags = &self.map.tag[row..row + self.ww];
        let vrow = &mut self.vbuf[row * 4..(row + self.ww) * 4];
        // The row's positions in 16.16 fixed point (inner cells).
        let (lx, ly, fdx, fdy) = (to_fixed(l.0), to_fixed(l.1), to_fixed(dx), to_fixed(dy));
        let (xa, xb) = (x0.max(0) as usize, x1.max(x0).max(0) as usize);
        let (tags, vrow) = (&tags[xa..xb], &mut vrow[xa * 4..xb * 4]);
        let mut written = 0;
        if inner {
            // Stepped along the row: the same sums as lx + fdx·t.
            let t0 = xa as i32 - cx;
            let (mut px, mut py) = (lx + fdx * t0, ly + fdy * t0);
            for (&tag, o) in tags.iter().zip(vrow.chunks_exact_mut(4)) {
                if tag != 0 {
                    o.copy_from_slice(&sample_fixed(photo.data, photo.width, px, py).to_le_bytes());
                    written += 1;
                }
                px += fdx;
                py += fdy;
            }
        } else {
            for ((x, &tag), o) in (xa..xb).zip(tags).zip(vrow.chunks_exact_mut(4)) {
                if tag != 0 {
                    let t = (x as i32 - cx) as f32;
                    o.copy_from_slice(&sample_bilinear_u8(photo, l.0 + dx * t, l.1 + dy * t));
                    written += 1;
                }
            }
        }
        if reduced {
            for (x, &tag) in (xa..xb).zip(tags) {
                if tag != 0 {
                    self.fade[row + x] = fl + df * (x as i32 - cx) as f32;
                }
            }
        }
        self.stats.interpolated += written;
    }

    /// One row of a cell near the teeth: V's point r interpolated, the rest
    /// exact per pixel (with `photo_ok`, pixels whose r is clear of the
    /// teeth box take the interpolated photo position). `row_guess` is the
    /// first lookup of the row above, where this row's lookups start.
    fn fill_teeth_row(&mut self, c: &CellRow, n: &[Node; 4], photo_ok: bool, row_guess: &mut LastHit) {
        let CellRow { y, cx, x0, x1, ty, inv, fl, df } = *c;
        let reduced = self.map.reduced;
        let row = y as usize * self.ww;
        let l = lerp2(n[0].r, n[2].r, ty);
        let rr = lerp2(n[1].r, n[3].r, ty);
        let (dx, dy) = ((rr.0 - l.0) * inv, (rr.1 - l.1) * inv);
        let (ls, rs) = (lerp2(n[0].s, n[2].s, ty), lerp2(n[1].s, n[3].s, ty));
        let (sdx, sdy) = ((rs.0 - ls.0) * inv, (rs.1 - ls.1) * inv);
        // The box r must be clear of to take the interpolated photo position.
        let clear = self.map.teeth_box.filter(|_| photo_ok);
        // Each row's first lookup starts from the row above's.
        let mut guess = *row_guess;
        let mut first = true;
        for x in x0..x1 {
            let i = row + x as usize;
            if self.map.tag[i] == 0 {
                continue;
            }
            let t = (x - cx) as f32;
            let (rx, ry) = (l.0 + dx * t, l.1 + dy * t);
            if clear.is_some_and(|b| rx < b.0 || rx > b.2 || ry < b.1 || ry > b.3) {
                let c = sample(&self.map.src.photo, (ls.0 + sdx * t, ls.1 + sdy * t));
                self.store(i, c);
                self.stats.interpolated += 1;
                if reduced {
                    self.fade[i] = fl + df * t;
                }
                continue;
            }
            let (hit, (s, f, w)) = self.map.src.at(rx, ry, guess);
            guess = hit;
            if first {
                *row_guess = hit;
                first = false;
            }
            let c = self.map.src.shade(s, f, w);
            self.store(i, c);
            self.stats.teeth += 1;
            if reduced {
                self.fade[i] = fl + df * t;
            }
        }
    }
}
