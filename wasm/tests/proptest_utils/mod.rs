//! Hostile inputs for the engine's public API, and one fuzz case run through
//! it as the wasm binding calls it. Shared by `tests/prop_engine.rs` (natively,
//! each case under `catch_unwind`) and `examples/fuzz_engine.rs` (the same
//! cases in the wasm build, where a panic is a trap).
//!
//! A case is a function of its seed alone: images of 16–256 px with random
//! content, the template's 26 points fitted to a random box and then scaled,
//! moved, jittered by ±30 px, thrown anywhere in or off the image, collapsed,
//! transposed, crossed, or with one coordinate NaN, ±∞ or huge; a random head
//! similarity (degenerate and non-finite ones too).
#![allow(dead_code)]

use talkface::compose::{Canvas, ComposeInfo, ComposeParams, Compositor};
use talkface::guide::GuideParams;
use talkface::head_motion::Similarity;
use talkface::points::{self, MouthPoints, Pt, N_POINTS, P, PARTNERS};
use talkface::tracker::{TrackMode, TrackedFrame, Tracker, TrackerParams};
use talkface::RgbaView;

/// The number of cases from `TALKFACE_FUZZ_CASES`, or `default`.
#[cfg(not(target_arch = "wasm32"))]
pub fn case_count(default: u64) -> u64 {
    std::env::var("TALKFACE_FUZZ_CASES").ok().and_then(|s| s.trim().parse().ok()).unwrap_or(default)
}

/// SplitMix64: small, seedable, the same on every target.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        let mut r = Rng(seed ^ 0x5EED_F0CA_CC1A_0001);
        r.next_u64();
        r
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.unit()
    }

    /// Uniform in 0..n.
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }

    /// Uniform in lo..=hi.
    pub fn between(&mut self, lo: usize, hi: usize) -> usize {
        lo + self.below(hi - lo + 1)
    }

    pub fn chance(&mut self, p: f32) -> bool {
        self.unit() < p
    }

    pub fn pick<T: Copy>(&mut self, xs: &[T]) -> T {
        xs[self.below(xs.len())]
    }
}

/// Values no coordinate should carry, and some that are merely extreme.
pub const POISON: [f32; 8] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, f32::MAX, -f32::MAX, 1e20, -1e9, 1e-30];

/// An image side in 16..=256 px, biased towards the small end.
pub fn side(rng: &mut Rng) -> usize {
    if rng.chance(0.3) {
        rng.between(16, 40)
    } else {
        rng.between(16, 256)
    }
}

/// RGBA content: flat, noise, gradient, blocks, or a face-like picture (skin,
/// dark lips around `pts` when they are finite) with noise.
pub fn image(rng: &mut Rng, w: usize, h: usize, pts: Option<&MouthPoints>) -> Vec<u8> {
    let mut d = vec![255u8; w * h * 4];
    let style = rng.below(5);
    let base = [rng.below(256) as u8, rng.below(256) as u8, rng.below(256) as u8];
    let noise = if rng.chance(0.5) { rng.between(0, 60) as i32 } else { 0 };
    let block = rng.between(2, 16);
    let mut hash = rng.next_u64() | 1;
    for y in 0..h {
        for x in 0..w {
            hash ^= hash << 13;
            hash ^= hash >> 7;
            hash ^= hash << 17;
            let i = (y * w + x) * 4;
            let c: [i32; 3] = match style {
                0 => base.map(|v| v as i32),
                1 => [(hash & 255) as i32, (hash >> 8 & 255) as i32, (hash >> 16 & 255) as i32],
                2 => {
                    let g = ((x * 255) / w.max(1) + (y * 128) / h.max(1)) as i32;
                    [g, 255 - g, (g / 2) + 40]
                }
                3 => {
                    let v = (((x / block) * 7919 + (y / block) * 104_729) % 256) as i32;
                    [v, (v * 3) % 256, (v * 7) % 256]
                }
                _ => [205, 150, 125],
            };
            let n = if noise > 0 { (hash >> 24) as i32 % (2 * noise + 1) - noise } else { 0 };
            for k in 0..3 {
                d[i + k] = (c[k] + n).clamp(0, 255) as u8;
            }
        }
    }
    if let Some(m) = pts.filter(|m| style == 4 && m.0.iter().all(|p| p.is_finite())) {
        lips(&mut d, w, h, m);
    }
    d
}

/// Dark lips (an ellipse through the corners and 8.9 / 8.2) with a darker
/// inner mouth between 2.2 and 2.3.
fn lips(d: &mut [u8], w: usize, h: usize, m: &MouthPoints) {
    let cx = (m[P::P8_4].x + m[P::P8_3].x) * 0.5;
    let rx = ((m[P::P8_3].x - m[P::P8_4].x) * 0.5).abs().max(1.0);
    let (top, bottom) = (m[P::P8_9].y.min(m[P::P8_2].y), m[P::P8_9].y.max(m[P::P8_2].y));
    let cy = (top + bottom) * 0.5;
    let ry = ((bottom - top) * 0.5).max(1.0);
    let (itop, ibot) = (m[P::P2_2].y.min(m[P::P2_3].y), m[P::P2_2].y.max(m[P::P2_3].y));
    let x0 = (cx - rx).floor().clamp(0.0, w as f32) as usize;
    let x1 = (cx + rx).ceil().clamp(0.0, w as f32) as usize;
    let y0 = (cy - ry).floor().clamp(0.0, h as f32) as usize;
    let y1 = (cy + ry).ceil().clamp(0.0, h as f32) as usize;
    for y in y0..y1 {
        for x in x0..x1 {
            let (u, v) = ((x as f32 - cx) / rx, (y as f32 - cy) / ry);
            if u * u + v * v <= 1.0 {
                let i = (y * w + x) * 4;
                let inner = (y as f32) >= itop && (y as f32) <= ibot + 1.0;
                d[i..i + 3].copy_from_slice(if inner { &[40, 10, 15] } else { &[150, 50, 60] });
            }
        }
    }
}

/// The template fitted to a random box: mostly inside a `w` × `h` image, sometimes anywhere.
pub fn template_points(rng: &mut Rng, w: usize, h: usize) -> MouthPoints {
    let (w, h) = (w as f32, h as f32);
    let (cx, cy) = if rng.chance(0.85) {
        (rng.range(0.2, 0.8) * w, rng.range(0.2, 0.7) * h)
    } else {
        (rng.range(-1.0, 2.0) * w, rng.range(-1.0, 2.0) * h)
    };
    let bw = if rng.chance(0.8) { rng.range(0.15, 0.7) * w } else { rng.range(4.0, 3.0 * w) };
    let bh = bw * rng.range(0.2, 0.8);
    match points::fit_to_box(cx - bw / 2.0, cy - bh / 2.0, cx + bw / 2.0, cy + bh / 2.0) {
        Ok(m) => m,
        Err(_) => MouthPoints(points::TEMPLATE.map(|(x, y)| Pt::new(cx + x * bw / 2.0, cy + y * bw / 2.0))),
    }
}

/// What was done to the points (for the failure report).
pub fn hostile_points(rng: &mut Rng, base: &MouthPoints, w: usize, h: usize, log: &mut String) -> MouthPoints {
    let mut m = *base;
    let (wf, hf) = (w as f32, h as f32);
    let c = centroid(&m);
    // Each change with its own probability; often none, so that valid points get far.
    if rng.chance(0.25) {
        let (sx, sy) = if rng.chance(0.2) {
            (rng.pick(&[0.0, -1.0, 1e-3, 50.0, 1e4]), rng.pick(&[0.0, -1.0, 1e-3, 50.0, 1e4]))
        } else {
            let s = rng.range(0.3, 3.0);
            (s, s * rng.range(0.7, 1.4))
        };
        log.push_str(&format!("scale({sx},{sy}) "));
        for p in m.0.iter_mut() {
            *p = Pt::new(c.x + (p.x - c.x) * sx, c.y + (p.y - c.y) * sy);
        }
    }
    if rng.chance(0.2) {
        let (dx, dy) = if rng.chance(0.7) {
            (rng.range(-0.5, 0.5) * wf, rng.range(-0.5, 0.5) * hf)
        } else {
            (rng.range(-3.0, 3.0) * wf + rng.pick(&[0.0, 1e6, -1e7]), rng.range(-3.0, 3.0) * hf)
        };
        log.push_str(&format!("move({dx},{dy}) "));
        m = m.translated(dx, dy);
    }
    if rng.chance(0.3) {
        let amp = rng.range(0.0, 30.0);
        log.push_str(&format!("jitter({amp}) "));
        for p in m.0.iter_mut() {
            p.x += rng.range(-amp, amp);
            p.y += rng.range(-amp, amp);
        }
    }
    if rng.chance(0.15) {
        let k = rng.between(1, N_POINTS);
        log.push_str(&format!("throw({k}) "));
        for _ in 0..k {
            let i = rng.below(N_POINTS);
            m.0[i] = Pt::new(rng.range(-1.0, 2.0) * wf, rng.range(-1.0, 2.0) * hf);
        }
    }
    if rng.chance(0.08) {
        let to = if rng.chance(0.5) { c } else { m.0[rng.below(N_POINTS)] };
        let all = rng.chance(0.5);
        log.push_str(&format!("collapse(all={all}) "));
        for (i, p) in m.0.iter_mut().enumerate() {
            if all || i % 2 == 0 {
                *p = to;
            }
        }
        if rng.chance(0.5) {
            // Only x or only y collapsed: a flat or a thin mouth.
            let flat_y = rng.chance(0.5);
            for p in m.0.iter_mut() {
                if flat_y {
                    p.y = c.y;
                } else {
                    p.x = c.x;
                }
            }
        }
    }
    if rng.chance(0.06) {
        log.push_str("transpose ");
        for p in m.0.iter_mut() {
            *p = Pt::new(p.y, p.x);
        }
    }
    if rng.chance(0.08) {
        log.push_str("cross ");
        if rng.chance(0.5) {
            for &(l, r) in PARTNERS.iter() {
                let t = m[l];
                m[l] = m[r];
                m[r] = t;
            }
        } else {
            // Upside down: lips above the nose.
            for p in m.0.iter_mut() {
                p.y = 2.0 * c.y - p.y;
            }
        }
    }
    if rng.chance(0.05) {
        let (i, j) = (rng.below(N_POINTS), rng.below(N_POINTS));
        log.push_str(&format!("swap({i},{j}) "));
        m.0.swap(i, j);
    }
    if rng.chance(0.07) {
        let i = rng.below(N_POINTS);
        let v = rng.pick(&POISON);
        log.push_str(&format!("poison({i},{v}) "));
        if rng.chance(0.5) {
            m.0[i].x = v;
        } else {
            m.0[i].y = v;
        }
    }
    m
}

fn centroid(m: &MouthPoints) -> Pt {
    let n = N_POINTS as f32;
    Pt::new(m.0.iter().map(|p| p.x).sum::<f32>() / n, m.0.iter().map(|p| p.y).sum::<f32>() / n)
}

/// A head similarity [a, b, tx, ty]: mostly plausible, sometimes degenerate or non-finite.
pub fn head(rng: &mut Rng, about: Pt) -> Similarity {
    match rng.below(10) {
        0 => Similarity::IDENTITY,
        1 => Similarity { a: 0.0, b: 0.0, tx: rng.range(-50.0, 50.0), ty: 0.0 },
        2 => {
            let mut s = Similarity::about(about, 1.0, 0.1, 2.0, -3.0);
            match rng.below(4) {
                0 => s.a = rng.pick(&POISON),
                1 => s.b = rng.pick(&POISON),
                2 => s.tx = rng.pick(&POISON),
                _ => s.ty = rng.pick(&POISON),
            }
            s
        }
        3 => Similarity::about(about, rng.pick(&[0.05, 0.1, 9.9, 12.0, 1e6]), rng.range(-3.2, 3.2), 0.0, 0.0),
        4 => Similarity {
            a: rng.range(-12.0, 12.0),
            b: rng.range(-12.0, 12.0),
            tx: rng.range(-1e4, 1e4),
            ty: rng.range(-1e4, 1e4),
        },
        _ => Similarity::about(
            about,
            rng.range(0.8, 1.25),
            rng.range(-0.3, 0.3),
            rng.range(-20.0, 20.0),
            rng.range(-20.0, 20.0),
        ),
    }
}

/// The binding's check of a head from JS (`wasm_api::head_similarity`):
/// finite, scale in [0.1, 10]; then the shape points are the points with it undone.
pub fn binding_shape(h: &Similarity, pts: &MouthPoints) -> Option<MouthPoints> {
    (h.is_finite() && (0.1..=10.0).contains(&h.scale())).then(|| h.inverse().apply_points(pts))
}

/// Rigid landmarks for guided head tracking: a few points around `about`, some NaN, any count.
pub fn landmarks(rng: &mut Rng, about: Pt, spread: f32) -> Vec<Pt> {
    let n = rng.pick(&[0, 1, 2, 3, 5, 6, 12]);
    let collapse = rng.chance(0.1);
    (0..n)
        .map(|_| {
            if rng.chance(0.1) {
                Pt::new(rng.pick(&POISON), rng.range(0.0, 100.0))
            } else if collapse {
                about
            } else {
                Pt::new(about.x + rng.range(-spread, spread), about.y + rng.range(-spread, spread))
            }
        })
        .collect()
}

/// The binding's reading of a detection (`wasm_api::detection`): any
/// non-finite number means no face.
pub fn binding_detection(m: MouthPoints) -> Option<MouthPoints> {
    m.0.iter().all(|p| p.is_finite()).then_some(m)
}

/// What one case found that it should not have: non-finite or malformed output.
#[derive(Default, Debug)]
pub struct Findings {
    pub bad: Vec<String>,
    /// Calls that returned `Ok` (to see that cases get past validation).
    pub ok_calls: u32,
}

impl Findings {
    fn check(&mut self, ok: bool, what: impl FnOnce() -> String) {
        if !ok {
            self.bad.push(what());
        }
    }

    fn tracked(&mut self, t: &TrackedFrame, call: &str) {
        self.ok_calls += 1;
        let h = t.head;
        self.check(finite(&t.points), || format!("{call}: non-finite points {:?}", t.points.to_flat()));
        self.check(finite(&t.shape_points), || format!("{call}: non-finite shape points"));
        self.check(h.is_finite(), || format!("{call}: non-finite head {h:?}"));
        self.check(t.mw0.is_finite() && t.mh0.is_finite(), || format!("{call}: mw0 {} mh0 {}", t.mw0, t.mh0));
        let c = t.confidence;
        self.check((0.0..=1.0).contains(&c), || format!("{call}: confidence {c}"));
    }

    fn composed(&mut self, info: &ComposeInfo, len: usize, expected: usize, call: &str) {
        self.ok_calls += 1;
        self.check(len == expected, || format!("{call}: output {len} bytes, expected {expected}"));
        let s = info.scale;
        self.check([s.rx, s.ry, s.mx, s.my, info.teeth_weight].iter().all(|v| v.is_finite()), || {
            format!("{call}: non-finite info {info:?}")
        });
    }
}

pub fn finite(m: &MouthPoints) -> bool {
    m.0.iter().all(|p| p.is_finite())
}

/// One case: the point functions, then the compositor or the tracker, called
/// with this seed's hostile inputs. `log` describes the inputs as they are made.
pub fn run_case(seed: u64, log: &mut String) -> Findings {
    let mut rng = Rng::new(seed);
    let mut f = Findings::default();
    point_functions(&mut rng, &mut f, log);
    safe_track_case(&mut rng, &mut f, log);
    if rng.chance(0.5) {
        compositor_case(&mut rng, &mut f, log);
    } else {
        tracker_case(&mut rng, &mut f, log);
    }
    f
}

/// `fitTemplateToBox`, `fillPoints`, `symmetrize`, `pointProblems`.
fn point_functions(rng: &mut Rng, f: &mut Findings, log: &mut String) {
    let (w, h) = (side(rng), side(rng));
    let mut b = [rng.range(-50.0, 300.0), rng.range(-50.0, 300.0), rng.range(-50.0, 300.0), rng.range(-50.0, 300.0)];
    if rng.chance(0.1) {
        b[rng.below(4)] = rng.pick(&POISON);
    }
    if let Ok(m) = points::fit_to_box(b[0], b[1], b[2], b[3]) {
        f.ok_calls += 1;
        f.check(finite(&m), || format!("fit_to_box({b:?}): non-finite"));
    }
    let base = template_points(rng, w, h);
    let m = hostile_points(rng, &base, w, h, log);
    // The binding's MouthPoints::from_flat refuses non-finite points before these.
    if finite(&m) {
        let s = m.symmetrized();
        f.ok_calls += 1;
        f.check(finite(&s) || !bounded(&m), || format!("symmetrized: non-finite from {:?}", m.to_flat()));
        let _ = m.problems(w, h);
    }
    let k = rng.between(0, N_POINTS);
    let mut given: Vec<(P, Pt)> = (0..k)
        .map(|_| {
            let i = rng.below(N_POINTS);
            (points::ALL[i], m.0[i])
        })
        .collect();
    for p in points::REQUIRED_FOR_FILL {
        if rng.chance(0.9) {
            given.push((p, m[p]));
        }
    }
    if let Ok(filled) = points::fill_from_partial(&given) {
        f.ok_calls += 1;
        f.check(finite(&filled) || !given.iter().all(|(_, v)| v.x.abs() < 1e15 && v.y.abs() < 1e15), || {
            format!("fill_from_partial: non-finite from {given:?}")
        });
    }
}

/// `safeTrack`: a track of 0–40 frames of hostile points, confidences and face flags (lengths
/// sometimes wrong), any frame rate, a hostile neutral shape. Every `Ok` is of the right size,
/// with flags 0–2, sources and ranges inside the clip, and finite points when the inputs are.
fn safe_track_case(rng: &mut Rng, f: &mut Findings, log: &mut String) {
    let n = rng.between(0, 40);
    let (w, h) = (side(rng), side(rng));
    let base = template_points(rng, w, h);
    let mut pts = Vec::with_capacity(n * 52);
    for _ in 0..n {
        let m = if rng.chance(0.2) { hostile_points(rng, &base, w, h, log) } else { base };
        pts.extend(m.to_flat());
    }
    let conf: Vec<f32> =
        (0..n).map(|_| if rng.chance(0.05) { rng.pick(&POISON) } else { rng.range(-0.2, 1.2) }).collect();
    let mut found: Vec<u8> = (0..n).map(|_| if rng.chance(0.3) { 0 } else { rng.below(256) as u8 }).collect();
    if rng.chance(0.05) {
        found.push(1);
    }
    if rng.chance(0.05) {
        pts.pop();
    }
    let fps = if rng.chance(0.1) { rng.pick(&POISON) } else { rng.range(0.5, 120.0) };
    let neutral = if rng.chance(0.1) { hostile_points(rng, &base, w, h, log) } else { base }.to_flat();
    let heads: Option<Vec<f32>> = rng.chance(0.5).then(|| {
        (0..4 * n + usize::from(rng.chance(0.05)))
            .map(|k| {
                if rng.chance(0.05) {
                    rng.pick(&POISON)
                } else if k % 4 == 0 {
                    rng.range(-3.0, 3.0)
                } else {
                    rng.range(-400.0, 400.0)
                }
            })
            .collect()
    });
    log.push_str(&format!("safe_track(n {n}, fps {fps}, head {}) ", heads.is_some()));
    let Ok(t) = talkface::hold::safe_track(&pts, heads.as_deref(), &conf, &found, fps, &neutral) else {
        return;
    };
    f.ok_calls += 1;
    f.check(t.points.len() == n * 52 && t.held.len() == n && t.source.len() == n, || {
        format!("safe_track: sizes {} {} {} for {n} frames", t.points.len(), t.held.len(), t.source.len())
    });
    f.check(t.held.iter().all(|&v| v <= 2), || "safe_track: a flag above 2".into());
    f.check(t.source.iter().all(|&s| (s as usize) < n.max(1)), || "safe_track: a source outside the clip".into());
    f.check(t.ranges.iter().all(|&(a, b)| a < b && b <= n), || format!("safe_track: ranges {:?}", t.ranges));
    let tame = |v: &f32| v.is_finite() && v.abs() < 1e30;
    if pts.iter().all(tame) && neutral.iter().all(tame) && heads.is_none() {
        f.check(t.points.iter().all(|v| v.is_finite()), || "safe_track: non-finite points".into());
    }
}

/// Points of magnitude where sums of a few coordinates cannot overflow `f32`.
fn bounded(m: &MouthPoints) -> bool {
    m.0.iter().all(|p| p.x.abs() < 1e30 && p.y.abs() < 1e30)
}

fn compositor_case(rng: &mut Rng, f: &mut Findings, log: &mut String) {
    let (pw, ph) = (side(rng), side(rng));
    let base = template_points(rng, pw, ph);
    let photo_pts = hostile_points(rng, &base, pw, ph, log);
    let photo = image(rng, pw, ph, Some(&photo_pts));
    let (mut fw, mut fh) = (side(rng), side(rng));
    let fbase = template_points(rng, fw, fh);
    log.push_str("| first: ");
    let first_pts = hostile_points(rng, &fbase, fw, fh, log);
    let mut params = ComposeParams::default();
    if rng.chance(0.2) {
        params.h_edge = rng.pick(&[0, 1, 5, 40, 1000]);
        params.edge_threshold = rng.pick(&[0.0, 1.0, 100.0, 255.0, 1e6]);
        params.feather_px = rng.pick(&[-1.0, 0.0, 0.5, 3.0, 40.0]);
        params.smooth_k = rng.pick(&[0, 1, 3, 50]);
        params.extract = rng.chance(0.7);
        params.exact_map = rng.chance(0.2);
    }
    log.push_str(&format!("| photo {pw}x{ph} frame {fw}x{fh} {params:?}"));
    log.push_str(&format!(" photo_pts {:?} first_pts {:?}", photo_pts.to_flat(), first_pts.to_flat()));
    let view = RgbaView::new("photo", &photo, pw, ph).expect("generated photo");
    let Ok(mut comp) = Compositor::new(view, &photo_pts, &first_pts, params) else { return };
    f.ok_calls += 1;
    let mut canvas: Canvas = comp.canvas();
    let expected = pw * ph * 4;
    let n_frames = rng.between(1, 3);
    let mut prev = first_pts;
    for k in 0..n_frames {
        if rng.chance(0.1) {
            (fw, fh) = (side(rng), side(rng));
        }
        log.push_str(&format!("| frame {k} {fw}x{fh}: "));
        let pts = if rng.chance(0.7) {
            let mut l = String::new();
            let mut p = prev;
            for q in p.0.iter_mut() {
                q.x += rng.range(-3.0, 3.0);
                q.y += rng.range(-3.0, 3.0);
            }
            let p = if rng.chance(0.4) { hostile_points(rng, &p, fw, fh, &mut l) } else { p };
            log.push_str(&l);
            p
        } else {
            let b = template_points(rng, fw, fh);
            hostile_points(rng, &b, fw, fh, log)
        };
        prev = pts;
        let frame = image(rng, fw, fh, Some(&pts));
        let hd = head(rng, centroid(&base));
        log.push_str(&format!("head {hd:?} "));
        // `inputRows`.
        let (y0, y1) = comp.frame_rows(&pts, fh);
        f.check(y0 <= y1 && y1 <= fh, || format!("frame_rows: ({y0}, {y1}) for height {fh}"));
        let shape = if rng.chance(0.7) { binding_shape(&hd, &pts) } else { Some(pts) };
        let Some(shape) = shape else { continue };

        let img = RgbaView::new("video frame", &frame, fw, fh).expect("generated frame");
        if rng.chance(0.8) {
            log.push_str(&format!(" compose_to pts {:?} shape {:?}", pts.to_flat(), shape.to_flat()));
            if let Ok(info) = comp.compose_to(img, &pts, &shape, &mut canvas) {
                f.composed(&info, canvas.data().len(), expected, "compose_to");
            }
            f.check(canvas.data().len() == expected, || "compose_to: canvas resized".into());
        } else {
            let mut out = vec![0u8; if rng.chance(0.9) { expected } else { expected + 4 }];
            let r = if rng.chance(0.5) {
                log.push_str(&format!(" compose_shaped pts {:?} shape {:?}", pts.to_flat(), shape.to_flat()));
                comp.compose_shaped(img, &pts, &shape, &mut out)
            } else {
                log.push_str(&format!(" compose pts {:?}", pts.to_flat()));
                comp.compose(img, &pts, &mut out)
            };
            if let Ok(info) = r {
                f.composed(&info, out.len(), expected, "compose_shaped");
            }
        }
    }
}

fn tracker_case(rng: &mut Rng, f: &mut Findings, log: &mut String) {
    let (w, h) = (side(rng), side(rng));
    let base = template_points(rng, w, h);
    let pts = hostile_points(rng, &base, w, h, log);
    let first = image(rng, w, h, Some(&pts));
    let mode = rng.pick(&[TrackMode::Robust, TrackMode::Thesis, TrackMode::FixedWindow, TrackMode::Stabilized]);
    let mut params = TrackerParams { mode, ..TrackerParams::default() };
    if rng.chance(0.15) {
        params.edge_threshold = rng.pick(&[0.0, 1.0, 255.0, 1e9, f32::NAN, -1.0]);
    }
    log.push_str(&format!("| {w}x{h} {mode:?} t={}", params.edge_threshold));
    let view = RgbaView::new("reference frame", &first, w, h).expect("generated frame");
    let Ok(mut tr) = Tracker::new(view, &pts, params) else { return };
    f.ok_calls += 1;
    let c = centroid(&base);
    let spread = (pts[P::P8_3].x - pts[P::P8_4].x).abs().clamp(2.0, 1e4);
    let guided = mode != TrackMode::Stabilized && rng.chance(0.5);
    let with_head = guided && rng.chance(0.6);
    if guided {
        let gain = rng.pick(&[0.0, 0.5, 0.85, 1.0, f32::NAN, -3.0, 7.0]);
        let mut l = String::new();
        let det = if rng.chance(0.8) { binding_detection(hostile_points(rng, &pts, w, h, &mut l)) } else { None };
        log.push_str(&format!("| guide gain {gain} det {l}"));
        let r = tr.set_guide(GuideParams { gain, ..GuideParams::default() }, det.as_ref());
        f.check(r.is_ok(), || format!("set_guide refused: {r:?}"));
    }
    let reference = landmarks(rng, c, spread);
    if with_head {
        log.push_str(&format!("| head landmarks {}", reference.len()));
        let r = tr.set_guide_head(&reference);
        f.check(r.is_ok(), || format!("set_guide_head refused: {r:?}"));
    }
    let n_frames = rng.between(1, 3);
    let mut prev = pts;
    for k in 0..n_frames {
        let (fw, fh) = if rng.chance(0.05) { (side(rng), side(rng)) } else { (w, h) };
        // The frame shows the mouth moved a little, or elsewhere.
        let mut moved = prev;
        let (dx, dy) = (rng.range(-6.0, 6.0), rng.range(-6.0, 6.0));
        for q in moved.0.iter_mut() {
            q.x += dx;
            q.y += dy;
        }
        let frame = image(rng, fw, fh, Some(&moved));
        let img = RgbaView::new("video frame", &frame, fw, fh).expect("generated frame");
        log.push_str(&format!("| frame {k} {fw}x{fh} "));
        let r = if guided {
            let mut l = String::new();
            let det =
                if rng.chance(0.7) { binding_detection(hostile_points(rng, &moved, fw, fh, &mut l)) } else { None };
            log.push_str(&l);
            if with_head {
                let lm: Vec<Pt> = if rng.chance(0.8) {
                    let s = head(rng, c);
                    reference.iter().map(|&p| s.apply(p)).collect()
                } else {
                    landmarks(rng, c, spread)
                };
                tr.track_guided_head(img, det.as_ref(), Some(&lm))
            } else {
                tr.track_guided(img, det.as_ref())
            }
        } else {
            tr.track(img)
        };
        if let Ok(t) = r {
            f.tracked(&t, "track");
            prev = t.points;
        }
    }
}
