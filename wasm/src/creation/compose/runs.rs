//! The composed map of [`super`] evaluated along rows, in runs of pixels
//! that share their target scaling quad k and their quad j of V (the
//! compositor's way in the full case; the reduced division keeps the mesh).
//!
//! Thesis §4.4.2 warps V into the target division (Alg. 4.2) after §4.4.1
//! warped the photo into V; both are bilinear per quad, so within one pair
//! (k, j) the composed map is smooth and its only kinks are where k or j
//! changes. k is known at every pixel (the target quads are painted). j is
//! where the pixel's point r of V falls; we paint it too, from Q′j: V's quad
//! j with each vertex moved through the scaling division (its (u, v) in V's
//! scaling quad, the same (u, v) in the target's). Q′j's edges are straight
//! while the true images of V's edges bend where they cross a scaling edge,
//! so a pixel may carry a neighbour's j: a run's end pixels are checked (is
//! the solved (u′, v′) in [0, 1]²?) and taken exactly until one passes,
//! which moves the run's ends onto the true kink.
//!
//! Along a run the map is exact at both ends and at most [`RUN_STEP`] px
//! apart, and between those points quadratic through the segment's
//! midpoint (a line is not close enough on the noise scene of
//! `tests/compose_mesh.rs`). Teeth runs interpolate V's (u′, v′) every [`TEETH_STEP`] px and take the choice between photo and
//! frame and the lip fade per pixel, as the mesh does. Every Newton step
//! starts from a neighbour's solution: the run to the left when it touches
//! this one, the same (k, j) run's end in the row above, or the
//! interpolation of the segment's ends.

use super::map::{lerp2, sample, to_fixed, LastHit, Map, Node};
use super::{MapStats, N_V};
use crate::bilinear::Quad;
use crate::edges::Rect;
use crate::points::Pt;
use crate::quads::{N_SCALING_QUADS, TEETH};
use crate::warp::{sample_span_fixed, DstQuad};

/// Largest distance in pixels between exact points along a run of photo pixels.
pub const RUN_STEP: usize = 16;

/// Largest distance between exact points along a run of teeth pixels.
const TEETH_STEP: usize = 4;

/// Segments at least this long are interpolated through their midpoint too.
const QUAD_MIN: usize = 4;

/// How far outside [0, 1]² (in u′, v′) a run's pixel may solve in its quad
/// of V and still belong to it (the quads meet continuously: on an edge both sides agree).
const IN_EPS: f32 = 0.01;

/// Residual (px) accepted after one Newton step from a warm start.
const ONE_TOL: f32 = 1.0 / 64.0;

/// A solved point: (u, v) in the target quad, (u′, v′) in V's quad (NaN
/// outside V's division), what the pixels interpolate (the photo position,
/// or (u′, v′) in a teeth run) and whether the pixel really lies in the
/// run's quad of V.
#[derive(Clone, Copy)]
struct Solved {
    tk: (f32, f32),
    vj: (f32, f32),
    at: (f32, f32),
    ok: bool,
}

const NAN2: (f32, f32) = (f32::NAN, f32::NAN);

/// A run's (u, v) in the target quad and (u′, v′) in V's quad at its start and its end.
type Ends = ((f32, f32), (f32, f32), (f32, f32), (f32, f32));

/// Where the raster writes, what it counts, and the last exact node (the
/// next exact pixel's Newton start).
struct Out<'v> {
    vbuf: &'v mut [u8],
    stats: &'v mut MapStats,
    near: Node,
}

/// What a run's pixels share: the row (photo y), the target quad k, V's quad j and whether j is a teeth quad.
#[derive(Clone, Copy)]
struct Run {
    gy: f32,
    k: usize,
    j: Option<usize>,
    teeth: bool,
}

/// Q′j for each of V's quads: its vertices moved through the scaling
/// division, from V's scaling quads `src` to the target's `tgt` (only the
/// `active` ones). A vertex outside every active quad moves as the nearest
/// one's extension moves it.
pub(super) fn target_images(
    vq: &[Quad; N_V],
    src: &[DstQuad; N_SCALING_QUADS],
    tgt: &[Quad; N_SCALING_QUADS],
    active: &[bool; N_SCALING_QUADS],
) -> [Quad; N_V] {
    // V's quads share their vertices: each is moved once.
    let mut seen = [(Pt::default(), Pt::default()); 4 * N_V];
    let mut n_seen = 0;
    let mut last_k = 0;
    let mut moved = |p: Pt| -> Pt {
        if let Some(e) = seen[..n_seen].iter().find(|e| e.0 == p) {
            return e.1;
        }
        let inside = std::iter::once(last_k)
            .chain(0..N_SCALING_QUADS)
            .filter(|&k| active[k])
            .find_map(|k| src[k].hit(p.x, p.y).map(|uv| (k, uv)));
        let t = match inside {
            Some((k, (u, v))) => {
                last_k = k;
                tgt[k].forward(u, v)
            }
            None => {
                // The least extrapolated quad.
                let mut best: Option<(f32, usize, (f32, f32))> = None;
                for k in (0..N_SCALING_QUADS).filter(|&k| active[k]) {
                    let (u, v) = src[k].inv.map(p.x, p.y);
                    let out = (-u).max(u - 1.0).max(-v).max(v - 1.0);
                    if out.is_finite() && best.is_none_or(|b| out < b.0) {
                        best = Some((out, k, (u, v)));
                    }
                }
                best.map_or(p, |(_, k, (u, v))| tgt[k].forward(u, v))
            }
        };
        if n_seen < seen.len() {
            seen[n_seen] = (p, t);
            n_seen += 1;
        }
        t
    };
    vq.map(|q| Quad::new(moved(q.0[0]), moved(q.0[1]), moved(q.0[2]), moved(q.0[3])))
}

/// The run raster of one frame over R1 (window coordinates).
pub(super) struct Runs<'m, 'a> {
    pub map: &'m Map<'a>,
    /// V's quad j + 1 per window pixel, painted from Q′j (0: none).
    pub qlabel: &'m [u8],
    pub r1: Rect,
}

impl Runs<'_, '_> {
    /// Solves the map at window pixel `x` of run `run`, from the guesses `gk`
    /// (in the target quad) and `gj` (in V's quad).
    #[inline]
    fn solve(&self, x: usize, run: &Run, gk: (f32, f32), gj: (f32, f32)) -> Solved {
        let Run { gy, k, j, teeth } = *run;
        let m = self.map;
        let gx = (x + m.win.x0) as f32;
        let d = &m.tdst[k].inv;
        let tk = d
            .refine1_within(gk.0, gk.1, gx, gy, ONE_TOL)
            .or_else(|| d.refine(gk.0, gk.1, gx, gy))
            .unwrap_or_else(|| d.map(gx, gy));
        let (rx, ry) = m.scoef[k].eval(tk.0 as f64, tk.1 as f64);
        let (rx, ry) = (rx as f32, ry as f32);
        let Some(j) = j else {
            // Outside V's division the photo shows at r.
            let ok = m.src.locate(rx, ry, LastHit::default(), false).is_none();
            return Solved { tk, vj: NAN2, at: (rx, ry), ok };
        };
        let dv = &m.src.vdst[j].inv;
        let vj = dv
            .refine1_within(gj.0, gj.1, rx, ry, ONE_TOL)
            .or_else(|| dv.refine(gj.0, gj.1, rx, ry))
            .unwrap_or_else(|| dv.map(rx, ry));
        let (u, v) = vj;
        let ok = (-IN_EPS..=1.0 + IN_EPS).contains(&u) && (-IN_EPS..=1.0 + IN_EPS).contains(&v);
        let uv = (u.clamp(-0.5, 1.5), v.clamp(-0.5, 1.5));
        let at = if teeth {
            uv
        } else {
            let (sx, sy) = m.src.photo_quads[j].eval(uv.0 as f64, uv.1 as f64);
            (sx as f32, sy as f32)
        };
        Solved { tk, vj, at, ok }
    }

    /// Writes V″ over R1 into `vbuf` (window RGBA).
    pub fn raster(&self, vbuf: &mut [u8], stats: &mut MapStats) {
        let m = self.map;
        let r1 = self.r1;
        let ww = m.win.width();
        // The solutions at the start and the end of each (k, j + 1) run of the row above.
        let mut above = [[(NAN2, NAN2, NAN2, NAN2); N_V + 1]; N_SCALING_QUADS];
        let mut o = Out { vbuf, stats, near: Node::default() };
        for y in r1.y0..r1.y1 {
            let row = y * ww;
            let (Some(tags), Some(labels)) = (m.tag.get(row..row + ww), self.qlabel.get(row..row + ww)) else {
                return;
            };
            self.row(&mut o, &mut above, y, tags, labels);
        }
    }

    /// The exact map at window pixel (x, y), from the last exact pixel's node.
    fn exact(&self, o: &mut Out, x: usize, y: usize) {
        let m = self.map;
        let row = y * m.win.width();
        o.near = m.node(x as i32, y as i32, &o.near);
        let c = m.src.shade(o.near.s, o.near.f, o.near.w);
        if let Some(px) = o.vbuf.get_mut((row + x) * 4..(row + x) * 4 + 4) {
            px.copy_from_slice(&c);
        }
        o.stats.exact += 1;
    }

    /// Window row `y` of R1, run by run; `tags` and `labels` are the row's
    /// target quads and quads of V, `above` the row above's run ends.
    fn row(&self, o: &mut Out, above: &mut [[Ends; N_V + 1]; N_SCALING_QUADS], y: usize, tags: &[u8], labels: &[u8]) {
        let m = self.map;
        let r1 = self.r1;
        let gy = (y + m.win.y0) as f32;
        let teeth_on = m.src.teeth_weight > 0.0;
        // The run just left of this one: its last pixel, k, j + 1 and solution.
        let mut left: Option<(usize, usize, usize, Solved)> = None;
        let mut x = r1.x0;
        while x < r1.x1 {
            let k1 = tags[x] as usize;
            if k1 == 0 || k1 > N_SCALING_QUADS {
                x += 1;
                left = None;
                continue;
            }
            let l = labels[x];
            let mut end = x + 1;
            while end < r1.x1 && tags[end] as usize == k1 && labels[end] == l {
                end += 1;
            }
            let k = k1 - 1;
            let jl = (l as usize).min(N_V);
            let j = jl.checked_sub(1);
            let teeth = teeth_on && j.is_some_and(|j| TEETH.contains(&j));
            let run = Run { gy, k, j, teeth };
            let prev = above[k][jl];
            let touching = left.filter(|l| l.0 + 1 == x);
            // The run's ends, moved inwards past pixels that are not in quad j.
            let gk = touching.filter(|l| l.1 == k).map_or(prev.0, |l| l.3.tk);
            let gj = touching.filter(|l| l.2 == jl).map_or(prev.1, |l| l.3.vj);
            let (mut first, mut last) = (x, end - 1);
            let mut a = None;
            while first <= last {
                let s = self.solve(first, &run, gk, gj);
                o.stats.nodes += 1;
                if s.ok {
                    a = Some(s);
                    break;
                }
                self.exact(o, first, y);
                first += 1;
            }
            let Some(a) = a else {
                left = None;
                x = end;
                continue;
            };
            let (gk, gj) = if prev.2 .0.is_nan() { (a.tk, a.vj) } else { (prev.2, prev.3) };
            let mut b = a;
            while last > first {
                let s = self.solve(last, &run, gk, gj);
                o.stats.nodes += 1;
                if s.ok {
                    b = s;
                    break;
                }
                self.exact(o, last, y);
                last -= 1;
            }
            above[k][jl] = (a.tk, a.vj, b.tk, b.vj);
            left = Some((end - 1, k, jl, b));
            self.segments(o, y, &run, (first, last), a, b);
            x = end;
        }
    }

    /// The pixels `first..=last` of `run` in row `y`, whose ends solved to
    /// `a` and `b`: segments between exact points at most [`RUN_STEP`] px
    /// apart ([`TEETH_STEP`] for teeth), each interpolated (quadratically
    /// through its midpoint when long enough); when a segment's end or
    /// midpoint is not in the run's quad of V, the rest is exact.
    fn segments(&self, o: &mut Out, y: usize, run: &Run, (first, last): (usize, usize), a: Solved, b: Solved) {
        let m = self.map;
        let row = y * m.win.width();
        let photo = &m.src.photo;
        let (pw, ph) = (photo.width as f32 - 1.001, photo.height as f32 - 1.001);
        let (j, teeth) = (run.j, run.teeth);
        // Segments [x0, x1] between exact points, the last one inclusive.
        let step = if teeth { TEETH_STEP } else { RUN_STEP };
        let n_seg = (last - first).div_ceil(step).max(1);
        let mut x0 = first;
        let mut s0 = a;
        for seg in 0..n_seg {
            let x1 = if seg + 1 == n_seg { last } else { first + (last - first) * (seg + 1) / n_seg };
            let s1 = if x1 == last {
                b
            } else {
                let t = (x1 - x0) as f32 / (last - x0) as f32;
                o.stats.nodes += 1;
                self.solve(x1, run, lerp2(s0.tk, b.tk, t), lerp2(s0.vj, b.vj, t))
            };
            let n = x1 - x0;
            let mid = (!teeth && n >= QUAD_MIN && s1.ok).then(|| {
                o.stats.nodes += 1;
                self.solve(x0 + n / 2, run, lerp2(s0.tk, s1.tk, 0.5), lerp2(s0.vj, s1.vj, 0.5))
            });
            if !s1.ok || mid.is_some_and(|s| !s.ok) {
                // Quad j does not hold the whole run: the rest exactly.
                for xx in x0..=last {
                    self.exact(o, xx, y);
                }
                return;
            }
            let stop = if x1 == last { x1 + 1 } else { x1 };
            let Some(out) = o.vbuf.get_mut((row + x0) * 4..(row + stop) * 4) else {
                return;
            };
            let (p, q) = (s0.at, s1.at);
            let inv = 1.0 / n.max(1) as f32;
            if teeth {
                let jq = j.unwrap_or(0);
                let d = ((q.0 - p.0) * inv, (q.1 - p.1) * inv);
                for (t, o) in out.chunks_exact_mut(4).enumerate() {
                    let t = t as f32;
                    let (s, f, w) = m.src.place(jq, (p.0 + d.0 * t) as f64, (p.1 + d.1 * t) as f64);
                    o.copy_from_slice(&m.src.shade(s, f, w));
                }
                o.stats.teeth += stop - x0;
            } else {
                // p + d1·t + d2·t² through the midpoint (a line without one).
                let (d1, d2) = match mid {
                    Some(ms) => {
                        let (h, nf) = ((n / 2) as f32, n as f32);
                        let c2 = |a: f32, m: f32, b: f32| ((m - a) / h - (b - a) / nf) / (h - nf);
                        let c2 = (c2(p.0, ms.at.0, q.0), c2(p.1, ms.at.1, q.1));
                        (((q.0 - p.0) * inv - c2.0 * nf, (q.1 - p.1) * inv - c2.1 * nf), c2)
                    }
                    None => (((q.0 - p.0) * inv, (q.1 - p.1) * inv), (0.0, 0.0)),
                };
                // The curve strays from its chord by at most |c2|·n²/4.
                let bow = (d2.0.abs() + d2.1.abs()) * (n * n) as f32 * 0.25 + 0.01;
                let inner = |s: (f32, f32)| s.0 >= bow && s.1 >= bow && s.0 < pw - bow && s.1 < ph - bow;
                if inner(p) && inner(q) {
                    // 16.16 fixed point, stepped by forward differences.
                    let at = (to_fixed(p.0), to_fixed(p.1));
                    let step = (to_fixed(d1.0 + d2.0), to_fixed(d1.1 + d2.1));
                    let step2 = (to_fixed(2.0 * d2.0), to_fixed(2.0 * d2.1));
                    sample_span_fixed(photo.data, photo.width, at, step, step2, out);
                } else {
                    for (t, o) in out.chunks_exact_mut(4).enumerate() {
                        let t = t as f32;
                        let s = (p.0 + (d1.0 + d2.0 * t) * t, p.1 + (d1.1 + d2.1 * t) * t);
                        o.copy_from_slice(&sample(photo, s));
                    }
                }
                o.stats.interpolated += stop - x0;
            }
            x0 = x1;
            s0 = s1;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 × 4 grid of 25 px quads from (10, 20), each corner moved by `warp`.
    fn grid(warp: impl Fn(Pt) -> Pt) -> [Quad; N_SCALING_QUADS] {
        let p = |i: usize, j: usize| warp(Pt::new(10.0 + 25.0 * i as f32, 20.0 + 25.0 * j as f32));
        std::array::from_fn(|k| {
            let (i, j) = (k % 4, k / 4);
            Quad::new(p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1))
        })
    }

    /// Quads of V scattered over the grid, sharing vertices, a few reaching past it.
    fn v_quads() -> [Quad; N_V] {
        let p = |i: usize, j: usize| {
            Pt::new(4.0 + 17.3 * i as f32 + 2.1 * j as f32, 12.0 + 13.7 * j as f32 - 1.3 * i as f32)
        };
        std::array::from_fn(|q| {
            let (i, j) = (q % 6, q / 6);
            Quad::new(p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1))
        })
    }

    fn close(a: &Quad, b: &Quad, tol: f32) -> bool {
        a.0.iter().zip(&b.0).all(|(p, q)| (p.x - q.x).abs() <= tol && (p.y - q.y).abs() <= tol)
    }

    #[test]
    fn the_same_division_moves_nothing() {
        let g = grid(|p| p);
        let src = g.map(|q| DstQuad::new(&q));
        let v = v_quads();
        let moved = target_images(&v, &src, &g, &[true; N_SCALING_QUADS]);
        for (a, b) in moved.iter().zip(&v) {
            assert!(close(a, b, 1e-3), "{a:?} vs {b:?}");
        }
    }

    #[test]
    fn an_affine_division_moves_every_vertex_affinely_even_outside_it() {
        let f = |p: Pt| Pt::new(1.1 * p.x + 0.2 * p.y + 5.0, -0.1 * p.x + 0.9 * p.y - 3.0);
        let src = grid(|p| p).map(|q| DstQuad::new(&q));
        let v = v_quads();
        // Some of V's vertices lie outside the grid (x < 10 or y < 20): the nearest quad's extension moves them.
        assert!(v.iter().any(|q| q.0.iter().any(|p| p.x < 10.0 || p.y < 20.0)));
        let moved = target_images(&v, &src, &grid(f), &[true; N_SCALING_QUADS]);
        for (a, b) in moved.iter().zip(&v) {
            let want = Quad::new(f(b.0[0]), f(b.0[1]), f(b.0[2]), f(b.0[3]));
            assert!(close(a, &want, 1e-2), "{a:?} vs {want:?}");
        }
    }

    #[test]
    fn inactive_quads_are_not_used() {
        // Quad 0 is inactive and its target is far away: the vertices over it move with their neighbours (not at all).
        let mut active = [true; N_SCALING_QUADS];
        active[0] = false;
        let g = grid(|p| p);
        let src = g.map(|q| DstQuad::new(&q));
        let mut tgt = g;
        tgt[0] = Quad(g[0].0.map(|p| Pt::new(p.x + 500.0, p.y + 500.0)));
        let v = v_quads();
        assert!(v.iter().any(|q| q.0.iter().any(|p| src[0].hit(p.x, p.y).is_some())));
        let moved = target_images(&v, &src, &tgt, &active);
        for (a, b) in moved.iter().zip(&v) {
            assert!(close(a, b, 1e-2), "{a:?} vs {b:?}");
        }
    }
}
