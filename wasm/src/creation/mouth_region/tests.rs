//! Alg. 4.3, Alg. 4.4 and the feather against plain reference implementations.

use super::*;

/// Alg. 4.3 with the plainest column scan: the state machine pixel by pixel.
fn ref_extract(b: &mut [u8], w: usize, h: usize, r2: Rect, side_start: usize, h_edge: usize, bprime: &mut Vec<u8>) {
    extract_by_columns(b, w, h, r2, side_start, bprime, |b, x, start, bprime| {
        let mut pre = BLACK;
        let mut run = 0usize;
        for y in start..h {
            let i = y * w + x;
            let c = if b[i] != 0 { WHITE } else { BLACK };
            bprime[i] = match (pre, c) {
                (BLUE, _) => WHITE,      // 3.3.6: below the contour
                (BLACK, BLACK) => BLACK, // 3.3.1
                (BLACK, _) => {
                    // 3.3.2
                    pre = WHITE;
                    run = 1;
                    BLUE
                }
                (_, WHITE) => {
                    // 3.3.5
                    run += 1;
                    BLUE
                }
                _ => {
                    // C_pre = white, C = black
                    if run > h_edge {
                        pre = BLUE; // 3.3.3: the contour is confirmed
                    } else {
                        pre = BLACK; // 3.3.4: noise
                        run = 0;
                    }
                    BLACK
                }
            };
        }
    });
}

/// Alg. 4.4 in its plainest form: every pixel looks at its k right neighbours.
fn ref_fill_and_smooth(bprime: &[u8], w: usize, h: usize, k: usize, keep: &mut Vec<u8>) {
    keep.clear();
    keep.extend(bprime.iter().take(w * h).map(|&c| (c != WHITE) as u8));
    keep.resize(w * h, 0);
    if k == 0 || w < 2 {
        return;
    }
    for y in 0..h {
        let row = &mut keep[y * w..(y + 1) * w];
        for x in 1..w {
            let right = &row[x + 1..(x + 1 + k).min(w)];
            if row[x] == 0 && row[x - 1] != 0 && right.iter().any(|&c| c != 0) {
                row[x] = 1; // red: fill the gap
            } else if row[x] != 0 && row[x - 1] == 0 && right.contains(&0) {
                row[x] = 0; // green: remove the spike
            }
        }
    }
}

/// The feather by brute force: the squared distance to the nearest removed
/// pixel (or pixel outside R1) within the cap, then the same alpha formula.
fn ref_feather(keep: &[u8], w: usize, h: usize, width: f32) -> Vec<f32> {
    let width = if width.is_finite() && width > 0.0 { width.min(64.0) } else { 1.0 };
    let cap = width.ceil() as i64 + 1;
    let kept = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && (x as usize) < w
            && (y as usize) < h
            && keep.get(y as usize * w + x as usize).is_some_and(|&k| k != 0)
    };
    let mut out = vec![0.0; w * h];
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            if !kept(x, y) {
                continue;
            }
            let mut best = cap * cap;
            for dy in 1 - cap..cap {
                for dx in 1 - cap..cap {
                    if !kept(x + dx, y + dy) {
                        best = best.min(dx * dx + dy * dy);
                    }
                }
            }
            out[y as usize * w + x as usize] =
                if best >= cap * cap { 1.0 } else { (((best as f32).sqrt() - 0.5) / width).clamp(0.0, 1.0) };
        }
    }
    out
}

/// xorshift64 with a fixed seed.
fn rng(mut seed: u64) -> impl FnMut(usize) -> usize {
    move |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        if n == 0 {
            0
        } else {
            (seed % n as u64) as usize
        }
    }
}

/// Sizes with the edge cases first: empty, one column, one row.
fn size(case: usize, rnd: &mut impl FnMut(usize) -> usize, max_w: usize, max_h: usize) -> (usize, usize) {
    match case {
        0 => (0, 5),
        1 => (5, 0),
        2 => (1, 1 + rnd(max_h)),
        3 => (1 + rnd(max_w), 1),
        4 => (2, 1 + rnd(max_h)),
        _ => (1 + rnd(max_w), 1 + rnd(max_h)),
    }
}

/// A mask of random rectangles of 1 and 0 over noise of density `p`/8.
fn blobs(w: usize, h: usize, rnd: &mut impl FnMut(usize) -> usize) -> Vec<u8> {
    let p = rnd(9);
    let mut m: Vec<u8> = (0..w * h).map(|_| (rnd(8) < p) as u8).collect();
    for k in 0..rnd(7) {
        let (x0, y0) = (rnd(w), rnd(h));
        let (x1, y1) = ((x0 + 1 + rnd(w)).min(w), (y0 + 1 + rnd(h)).min(h));
        for y in y0..y1 {
            m[y * w + x0..y * w + x1].fill((k % 3 != 2) as u8);
        }
    }
    m
}

/// Rows wider than u16 (where the row pass keeps no runs or spans).
#[test]
fn feather_of_very_wide_rows_matches_the_brute_force() {
    let mut rnd = rng(0x7777_0000_1234_5678);
    let (w, h) = (65_600, 4);
    let keep: Vec<u8> = (0..w * h).map(|i| (i % w > 20 && rnd(50) != 0) as u8).collect();
    let (mut d, mut a) = (Vec::new(), Vec::new());
    for width in [1.0, 2.0] {
        feather(&keep, w, h, width, &mut d, &mut a);
        assert!(a.iter().zip(&ref_feather(&keep, w, h, width)).all(|(g, r)| g.to_bits() == r.to_bits()));
    }
}

#[test]
fn extract_matches_the_pixel_by_pixel_scan() {
    let mut rnd = rng(0x9e37_79b9_7f4a_7c15);
    let (mut got, mut want) = (Vec::new(), Vec::new());
    for case in 0..600 {
        let (w, h) = size(case % 40, &mut rnd, 70, 60);
        let mut b = blobs(w, h, &mut rnd);
        if case % 53 == 7 {
            b.truncate(w * h / 2); // too short: all black
        }
        let r2 = Rect { x0: rnd(w + 3), y0: rnd(h + 3), x1: rnd(w + 6), y1: rnd(h + 6) };
        let side_start = rnd(h + 4);
        let h_edge = rnd(6);
        let mut b2 = b.clone();
        extract(&mut b, w, h, r2, side_start, h_edge, &mut got);
        ref_extract(&mut b2, w, h, r2, side_start, h_edge, &mut want);
        assert_eq!(got, want, "case {case}: {w}×{h}, {r2:?}, start {side_start}, H_edge {h_edge}");
        assert_eq!(b, b2, "case {case}: R2 blanked alike");
    }
}

/// Columns taller than u16.
#[test]
fn extract_of_very_tall_columns_matches_the_pixel_by_pixel_scan() {
    let mut rnd = rng(0x1357_9bdf_2468_ace0);
    let (w, h) = (3, 70_000);
    let b: Vec<u8> = (0..w * h).map(|i| (i / w > 69_990 || rnd(4) == 0) as u8).collect();
    let (mut got, mut want) = (Vec::new(), Vec::new());
    let r2 = Rect { x0: 1, y0: 0, x1: 2, y1: 10 };
    extract(&mut b.clone(), w, h, r2, 5, 2, &mut got);
    ref_extract(&mut b.clone(), w, h, r2, 5, 2, &mut want);
    assert_eq!(got, want);
}

#[test]
fn fill_and_smooth_matches_the_pixel_by_pixel_scan() {
    let mut rnd = rng(0x2545_f491_4f6c_dd1d);
    let (mut got, mut want) = (Vec::new(), Vec::new());
    for case in 0..600 {
        let (w, h) = size(case % 40, &mut rnd, 70, 30);
        let mut bp: Vec<u8> =
            blobs(w, h, &mut rnd).iter().map(|&c| [BLACK, WHITE, BLUE][(c as usize + rnd(2)) % 3]).collect();
        if case % 53 == 7 {
            bp.truncate(w * h / 2);
        }
        let k = [0, 1, 2, 3, 5, 8, 70][rnd(7)];
        fill_and_smooth(&bp, w, h, k, &mut got);
        ref_fill_and_smooth(&bp, w, h, k, &mut want);
        assert_eq!(got, want, "case {case}: {w}×{h}, k {k}");
    }
}

#[test]
fn feather_matches_the_brute_force_distance_bit_for_bit() {
    let mut rnd = rng(0x0123_4567_89ab_cdef);
    let (mut d, mut a) = (Vec::new(), Vec::new());
    for case in 0..300 {
        let widths = [1.0, 2.5, 3.0, 6.0, 7.3, 0.0, -2.0, f32::NAN, 13.0, 64.0, 100.0, 0.2];
        let width = widths[case % widths.len()];
        let big = width.is_finite() && width > 13.0;
        let (w, h) = size(case % 30, &mut rnd, if big { 150 } else { 64 }, if big { 140 } else { 50 });
        let mut keep = blobs(w, h, &mut rnd);
        if case % 37 == 5 {
            keep.truncate(w * h * 2 / 3); // missing pixels count as removed
        }
        feather(&keep, w, h, width, &mut d, &mut a);
        let want = ref_feather(&keep, w, h, width);
        assert_eq!(a.len(), want.len());
        for (i, (g, r)) in a.iter().zip(&want).enumerate() {
            assert_eq!(g.to_bits(), r.to_bits(), "case {case}: {w}×{h}, width {width}, pixel ({}, {})", i % w, i / w);
        }
    }
}

#[test]
fn scan_removes_below_a_thick_edge_and_keeps_noise() {
    // 3 columns × 12 rows. Column 0: edge of 3 px at rows 4–6 → removed from row 8.
    // Column 1: a 2 px run (noise at H_edge = 2) → all kept. Column 2: no edge.
    let (w, h) = (3, 12);
    let mut b = vec![0u8; w * h];
    for y in 4..7 {
        b[y * w] = 1;
    }
    for y in 5..7 {
        b[y * w + 1] = 1;
    }
    let mut bp = Vec::new();
    extract(&mut b, w, h, Rect { x0: 0, y0: 0, x1: 0, y1: 0 }, 0, 2, &mut bp);
    let col = |x: usize| (0..h).map(|y| bp[y * w + x]).collect::<Vec<_>>();
    assert_eq!(col(0), vec![0, 0, 0, 0, 2, 2, 2, 0, 1, 1, 1, 1]);
    assert_eq!(col(1), vec![0, 0, 0, 0, 0, 2, 2, 0, 0, 0, 0, 0]);
    assert_eq!(col(2), vec![0; 12]);
    // With H_edge = 3 the 3 px edge is noise too.
    let mut b2 = vec![0u8; w * h];
    for y in 4..7 {
        b2[y * w] = 1;
    }
    extract(&mut b2, w, h, Rect { x0: 0, y0: 0, x1: 0, y1: 0 }, 0, 3, &mut bp);
    assert!(bp.iter().all(|&c| c != WHITE));
}

#[test]
fn r2_is_blanked_and_the_scan_starts_below_it() {
    let (w, h) = (4, 10);
    let mut b = vec![1u8; w * h]; // all edges
    let mut bp = Vec::new();
    // R2 covers columns 1–2, rows 0–4; sides start at row 6.
    extract(&mut b, w, h, Rect { x0: 1, y0: 0, x1: 3, y1: 5 }, 6, 2, &mut bp);
    assert!((0..5).all(|y| b[y * w + 1] == 0 && b[y * w + 2] == 0));
    // Side columns: rows < 6 kept black, rows 6.. are one long white run: blue (never confirmed).
    assert_eq!(bp[0], BLACK);
    assert_eq!(bp[7 * w], BLUE);
    assert!(bp.iter().all(|&c| c != WHITE));
}

#[test]
fn gaps_are_filled_and_spikes_removed() {
    let w = 12;
    let b: Vec<u8> = [0, 0, 0, 1, 0, 0, 0, 1, 1, 0, 0, 0].iter().map(|&c| if c == 1 { WHITE } else { BLACK }).collect();
    let mut keep = Vec::new();
    fill_and_smooth(&b, w, 1, 2, &mut keep);
    assert_eq!(keep, vec![1; 12], "gaps of 1 and 2 px are filled");
    let b: Vec<u8> = [1, 1, 0, 1, 1, 1, 0, 0, 1, 1, 1, 1].iter().map(|&c| if c == 1 { WHITE } else { BLACK }).collect();
    fill_and_smooth(&b, w, 1, 2, &mut keep);
    assert_eq!(keep, vec![0; 12], "spikes of 1 and 2 px are removed");
    let b: Vec<u8> = [0, 0, 0, 1, 1, 1, 1, 0, 0, 0, 0, 0].iter().map(|&c| if c == 1 { WHITE } else { BLACK }).collect();
    fill_and_smooth(&b, w, 1, 2, &mut keep);
    assert_eq!(keep, vec![1, 1, 1, 0, 0, 0, 0, 1, 1, 1, 1, 1], "a 4 px gap stays");
}

#[test]
fn feather_rises_from_the_boundary() {
    let (w, h) = (9, 9);
    let keep = vec![1u8; w * h];
    let (mut d, mut a) = (Vec::new(), Vec::new());
    feather(&keep, w, h, 3.0, &mut d, &mut a);
    assert!((a[0] - 0.5 / 3.0).abs() < 1e-6);
    assert_eq!(a[4 * w + 4], 1.0);
    assert!(a[4 * w + 1] > a[4 * w] && a[4 * w + 2] > a[4 * w + 1]);
    let mut keep2 = keep.clone();
    keep2[4 * w + 4] = 0;
    feather(&keep2, w, h, 3.0, &mut d, &mut a);
    assert_eq!(a[4 * w + 4], 0.0);
    assert!(a[4 * w + 5] < 0.2);
}

/// The feather's alpha against the Euclidean distance to the nearest
/// removed pixel (or the ring just outside R1), found by brute force, on
/// random masks of blobs and holes (fixed seed).
#[test]
fn feather_is_the_capped_euclidean_distance() {
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut rnd = |n: usize| {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed % n as u64) as usize
    };
    let (mut d, mut a) = (Vec::new(), Vec::new());
    for case in 0..40 {
        let (w, h) = (5 + rnd(60), 3 + rnd(40));
        let mut keep = vec![0u8; w * h];
        for k in 0..1 + rnd(6) {
            let (x0, y0) = (rnd(w), rnd(h));
            let (x1, y1) = ((x0 + 1 + rnd(w)).min(w), (y0 + 1 + rnd(h)).min(h));
            for y in y0..y1 {
                for x in x0..x1 {
                    keep[y * w + x] = (k % 3 != 2) as u8;
                }
            }
        }
        let width = [1.0, 3.0, 5.5, 9.0][case % 4];
        feather(&keep, w, h, width, &mut d, &mut a);
        let cap = width.ceil() + 1.0;
        for y in 0..h {
            for x in 0..w {
                let want = if keep[y * w + x] == 0 {
                    0.0
                } else {
                    let (xi, yi) = (x as i64, y as i64);
                    let mut best =
                        [xi + 1, w as i64 - xi, yi + 1, h as i64 - yi].iter().map(|v| v * v).min().unwrap_or(0);
                    for yy in 0..h {
                        for xx in 0..w {
                            if keep[yy * w + xx] == 0 {
                                let (dx, dy) = (xx as i64 - xi, yy as i64 - yi);
                                best = best.min(dx * dx + dy * dy);
                            }
                        }
                    }
                    let dist = (best as f32).sqrt();
                    if dist >= cap {
                        1.0
                    } else {
                        ((dist - 0.5) / width).clamp(0.0, 1.0)
                    }
                };
                let got = a[y * w + x];
                assert!(
                    (got - want).abs() < 1e-6,
                    "case {case} ({w}×{h}, width {width}) at ({x}, {y}): {got} vs {want}"
                );
            }
        }
    }
}
