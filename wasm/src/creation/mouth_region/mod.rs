//! Extraction of the mouth region from a scaled-mouth image (thesis §4.4.3,
//! Alg. 4.3), gap filling and boundary smoothing (§4.4.4, Alg. 4.4), and the
//! feathered boundary we paste with.
//!
//! All images here cover the region R1 (`w × h`, row-major) of Fig. 4.12.
//!
//! ## Alg. 4.3
//! The binary edge image B (Alg. 3.3) is scanned column by column, top to
//! bottom: black (face), a run of more than `H_edge` white pixels (the face
//! contour: jaw and chin), then black (neck). Everything from the top through
//! the contour is the mouth region; what lies below is not. Shorter white runs
//! are noise and are kept. The mouth rectangle R2 is blanked first (step 2).
//! B′ holds [`BLACK`] (kept skin), [`BLUE`] (kept edge) and [`WHITE`] (removed).
//!
//! Our choices where the text is unclear: the scan of a column starts at the
//! mouth-corner level, and below R2 in the columns that cross R2, so that the
//! nose, the nasolabial folds and the lip edges (which lie above) cannot be
//! taken for the face contour; pixels above the start are kept. The scan
//! starts in the black state (the thesis's initial `white` would take an edge
//! touching the top of R1 for the contour).
//!
//! ## Alg. 4.4
//! As printed, steps 1.2.2–1.2.3 recolour a removed pixel green (removed) and
//! a kept pixel red (kept), which changes nothing. Fig. 4.13's intent is that
//! gaps are filled and the boundary is smoothed, so we read them as:
//! a removed pixel whose left neighbour is kept and with a kept pixel among
//! its k right neighbours is filled (red); a kept pixel whose left neighbour
//! is removed and with a removed pixel among its k right neighbours is removed
//! (green). Scanning left to right this closes horizontal gaps and removes
//! kept spikes up to k pixels wide: the columns where the contour was missed
//! or found too high. k is the caller's (the compositor uses 3 thesis pixels,
//! scaled to the photo).
//!
//! ## Feathering (§4.4.4's seams)
//! [`feather`] turns the kept mask into an alpha that rises from 0 at the
//! region's boundary to 1 a few pixels inside (by the Euclidean distance to
//! the boundary), so that the pasted region blends into the photo without a seam.

use crate::edges::Rect;

/// B′ colours (Alg. 4.3).
pub const BLACK: u8 = 0;
/// B′ colour of a removed pixel.
pub const WHITE: u8 = 1;
/// B′ colour of a kept edge pixel.
pub const BLUE: u8 = 2;

/// §5.1 uses H_edge = 2 (and 5 for other photos).
pub const DEFAULT_H_EDGE: usize = 2;

/// Alg. 4.3 over R1. `b` is the binary edge image of R1 (1 = edge, modified:
/// R2 is blanked); `r2` is the mouth rectangle in R1's coordinates;
/// `side_start` is the first row scanned in columns that do not cross R2.
/// Writes B′ into `bprime` (resized, allocation reused).
pub fn extract(b: &mut [u8], w: usize, h: usize, r2: Rect, side_start: usize, h_edge: usize, bprime: &mut Vec<u8>) {
    extract_by_columns(b, w, h, r2, side_start, bprime, |b, x, start, bprime| {
        extract_column(b, w, h, x, start, h_edge, bprime)
    });
}

/// Alg. 4.3 around its column scan: B′ reset, R2 (clamped to the image)
/// blanked in `b`, then `column(b, x, start, bprime)` for each column from
/// its first scanned row, column by column.
fn extract_by_columns(
    b: &mut [u8],
    w: usize,
    h: usize,
    r2: Rect,
    side_start: usize,
    bprime: &mut Vec<u8>,
    mut column: impl FnMut(&[u8], usize, usize, &mut [u8]),
) {
    bprime.clear();
    bprime.resize(w * h, BLACK);
    if b.len() < w * h {
        return;
    }
    // Step 2: blank R2.
    let r2 = Rect { x0: r2.x0.min(w), y0: r2.y0.min(h), x1: r2.x1.min(w), y1: r2.y1.min(h) };
    for y in r2.y0..r2.y1 {
        b[y * w + r2.x0..y * w + r2.x1.max(r2.x0)].fill(0);
    }
    // Step 3: the vertical scans.
    for x in 0..w {
        let start = if x >= r2.x0 && x < r2.x1 && r2.height() > 0 { r2.y1 } else { side_start.min(h) };
        column(b, x, start, bprime);
    }
}

/// Alg. 4.3 step 3 in one column from row `start`, run by run of white:
/// black pixels stay black; each white run is blue (3.3.2, 3.3.5); a run
/// longer than `h_edge` followed by black confirms the contour (3.3.3) and
/// the rest of the column is white (3.3.6); a shorter one is noise (3.3.4).
fn extract_column(b: &[u8], w: usize, h: usize, x: usize, start: usize, h_edge: usize, bprime: &mut [u8]) {
    let mut y = start;
    while y < h {
        while y < h && b[y * w + x] == 0 {
            y += 1;
        }
        let s = y;
        while y < h && b[y * w + x] != 0 {
            bprime[y * w + x] = BLUE;
            y += 1;
        }
        if y < h && y - s > h_edge {
            for i in (y + 1..h).map(|yy| yy * w + x) {
                bprime[i] = WHITE;
            }
            break;
        }
        y += 1;
    }
}

/// Alg. 4.4 (our reading, see the module doc): from B′ to the kept mask
/// (`keep[i] = 1` for the mouth region), with gaps and spikes up to `k`
/// pixels wide closed and removed along each row.
pub fn fill_and_smooth(bprime: &[u8], w: usize, h: usize, k: usize, keep: &mut Vec<u8>) {
    keep.clear();
    keep.resize(w * h, 0);
    for (k, &c) in keep.iter_mut().zip(bprime) {
        *k = (c != WHITE) as u8;
    }
    if k == 0 || w < 2 {
        return;
    }
    // Only the transitions matter: scanning left to right with `v` the last
    // (new) value, a run of the other value [s, e) is recoloured `v` when it
    // is at most k wide and `v` follows it in the row (its first pixel then
    // sees `v` among its k right neighbours, and so do the others), and is
    // kept otherwise (its first pixel sees no `v` on its right; the others
    // then match their left neighbour).
    for row in keep.chunks_exact_mut(w).take(h) {
        let mut v = row[0];
        let mut x = 1;
        while x < w {
            // (`keep` is 0 or 1: the next 1 is the next kept, the next 0 the next removed.)
            let (s, e) = if v == 0 {
                let Some(s) = next_kept(row, x) else {
                    break;
                };
                (s, next_removed(row, s))
            } else {
                let s = next_removed(row, x);
                if s >= w {
                    break;
                }
                (s, next_kept(row, s).unwrap_or(w))
            };
            if e < w && e - s <= k {
                row[s..e].fill(v);
            } else {
                v = 1 - v;
            }
            x = e;
        }
    }
}

/// Alpha for pasting: 0 outside the mask, rising linearly over `width`
/// pixels inside it, 1 deeper in. The distance of a kept pixel to the
/// nearest pixel outside the mask (or outside R1) is Euclidean, computed
/// exactly up to `width + 1` px by a row pass and a column pass in small
/// integers (squared distances); farther pixels only need to know they are
/// far. `dist` (squared row distances and each row's far run) and `alpha` are
/// resized and reused.
pub fn feather(keep: &[u8], w: usize, h: usize, width: f32, dist: &mut Vec<u16>, alpha: &mut Vec<f32>) {
    let width = if width.is_finite() && width > 0.0 { width.min(64.0) } else { 1.0 };
    let cap = width.ceil() as u16 + 1;
    let cap2 = cap * cap;
    // Row pass: horizontal distance to the nearest removed pixel, capped, then squared.
    // Each row also keeps its longest run of far pixels (row distance ≥ cap)
    // as [a, b) and its kept span [ks, ke): runs[4y..4y + 4] = a, b, ks, ke.
    dist.clear();
    dist.resize(w * h + 4 * h, 0);
    let (rows, runs) = dist.split_at_mut(w * h);
    let small = w <= u16::MAX as usize;
    for y in 0..h {
        let row = &mut rows[y * w..(y + 1) * w];
        // Pixels beyond `keep` count as removed (`rows` starts at 0).
        let krow = keep.get(y * w..).unwrap_or(&[]);
        let n = krow.len().min(w);
        let krow = &krow[..n];
        // Run by run of kept pixels [s, e): the distance to the nearer removed
        // pixel (or the row's end) is min(x − s + 1, e − x), capped.
        let c = cap as usize;
        let mut best = (0usize, 0usize);
        let mut span = (0usize, 0usize);
        let mut x = 0;
        while let Some(s) = next_kept(krow, x) {
            let e = next_removed(krow, s);
            if span.1 == 0 {
                span.0 = s;
            }
            span.1 = e;
            let run = &mut row[s..e];
            if run.len() >= 2 * c - 1 {
                // Rising over c − 1 pixels, far in the middle, falling over c − 1.
                let (rise, rest) = run.split_at_mut(c - 1);
                let (mid, fall) = rest.split_at_mut(rest.len() - (c - 1));
                for (i, r) in rise.iter_mut().enumerate() {
                    *r = ((i + 1) * (i + 1)) as u16;
                }
                mid.fill(cap2);
                for (i, r) in fall.iter_mut().rev().enumerate() {
                    *r = ((i + 1) * (i + 1)) as u16;
                }
            } else {
                let l = run.len();
                for (i, r) in run.iter_mut().enumerate() {
                    let d = (i + 1).min(l - i).min(c) as u16;
                    *r = d * d;
                }
            }
            // Its far pixels (distance = cap): [s + cap − 1, e − cap + 1).
            if e - s + 1 >= 2 * c && e + 1 - c - (s + c - 1) > best.1 - best.0 {
                best = (s + c - 1, e + 1 - c);
            }
            x = e;
        }
        // (Runs are kept where rows fit in u16; wider rows are computed whole.)
        if small {
            runs[4 * y..4 * y + 4].copy_from_slice(&[best.0 as u16, best.1 as u16, span.0 as u16, span.1 as u16]);
        }
    }
    // Column pass: d²(x, y) = min over |dy| < cap of dy² + row²(x, y+dy);
    // rows beyond R1 count as removed (row distance 0). Removed pixels have
    // alpha 0, so only each row's kept span is computed, and where every row
    // of the window is far, the pixel is far: only the rest is computed.
    // The alpha of d² < cap² comes from a table (`alpha`'s tail while we work).
    let n = w * h;
    alpha.clear();
    alpha.resize(n + cap2 as usize + 1, 0.0);
    let (alpha_img, lut) = alpha.split_at_mut(n);
    for (s, l) in lut.iter_mut().enumerate() {
        *l = if s >= cap2 as usize { 1.0 } else { (((s as f32).sqrt() - 0.5) / width).clamp(0.0, 1.0) };
    }
    let reach = cap as usize - 1;
    for y in 0..h {
        // The kept span [ks, ke) (found again where the row pass could not keep it).
        let (ks, ke) = if small {
            (runs[4 * y + 2] as usize, runs[4 * y + 3] as usize)
        } else {
            let krow = keep.get(y * w..).unwrap_or(&[]);
            let krow = &krow[..krow.len().min(w)];
            let ks = krow.iter().position(|&k| k != 0).unwrap_or(0);
            (ks, krow.iter().rposition(|&k| k != 0).map_or(ks, |e| e + 1))
        };
        if ks >= ke {
            continue;
        }
        let (mut a, mut b) = (ks, ks);
        if y >= reach && y + reach < h {
            a = 0;
            b = w;
            for yy in y - reach..=y + reach {
                a = a.max(runs[4 * yy] as usize);
                b = b.min(runs[4 * yy + 1] as usize);
            }
            if a >= b {
                (a, b) = (ks, ks);
            }
        }
        let arow = &mut alpha_img[y * w..(y + 1) * w];
        arow[a..b].fill(1.0);
        for (x0, x1) in [(ks, a), (b, ke)] {
            // Blocks of `FB` columns covering [x0, x1), the last one moved
            // left to end inside the row (any pixel of R1 may be computed).
            let mut x = x0;
            while x < x1 {
                if w >= FB {
                    let bx = x.min(w - FB);
                    let d2 = column_min::<FB>(rows, w, h, y, bx, cap as usize);
                    for (a, &s) in arow[bx..bx + FB].iter_mut().zip(&d2) {
                        *a = lut[(s as usize).min(cap2 as usize)];
                    }
                    x = bx + FB;
                } else {
                    let [s] = column_min::<1>(rows, w, h, y, x, cap as usize);
                    arow[x] = lut[(s as usize).min(cap2 as usize)];
                    x += 1;
                }
            }
        }
    }
    alpha.truncate(n);
}

/// The first `i ≥ from` with `k[i] != 0`, eight bytes at a time.
#[inline]
fn next_kept(k: &[u8], from: usize) -> Option<usize> {
    let mut i = from;
    while let Some(c) = k.get(i..i + 8) {
        let v = u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
        if v != 0 {
            return Some(i + (v.trailing_zeros() / 8) as usize);
        }
        i += 8;
    }
    k.get(i..)?.iter().position(|&c| c != 0).map(|p| i + p)
}

/// The first `i ≥ from` with `k[i] == 0`, or `k.len()`, eight bytes at a
/// time (the lowest flagged byte of the zero-byte test is exact).
#[inline]
fn next_removed(k: &[u8], from: usize) -> usize {
    const LO: u64 = 0x0101_0101_0101_0101;
    const HI: u64 = 0x8080_8080_8080_8080;
    let mut i = from;
    while let Some(c) = k.get(i..i + 8) {
        let v = u64::from_le_bytes([c[0], c[1], c[2], c[3], c[4], c[5], c[6], c[7]]);
        let z = v.wrapping_sub(LO) & !v & HI;
        if z != 0 {
            return i + (z.trailing_zeros() / 8) as usize;
        }
        i += 8;
    }
    let rest = k.get(i..).unwrap_or(&[]);
    i + rest.iter().position(|&c| c == 0).unwrap_or(rest.len())
}

/// Columns per block of [`feather`]'s column pass.
const FB: usize = 16;

/// The column pass at `N` pixels from (x, y): min over |dy| < cap of
/// dy² + row²(·, y + dy), rows beyond R1 counting 0.
#[inline(always)]
fn column_min<const N: usize>(rows: &[u16], w: usize, h: usize, y: usize, x: usize, cap: usize) -> [u16; N] {
    let mut acc = [0u16; N];
    acc.copy_from_slice(&rows[y * w + x..y * w + x + N]);
    for dy in 1..cap {
        let dy2 = (dy * dy) as u16;
        for yy in [y.checked_sub(dy), (y + dy < h).then_some(y + dy)] {
            match yy {
                Some(yy) => {
                    for (o, &r) in acc.iter_mut().zip(&rows[yy * w + x..yy * w + x + N]) {
                        *o = (*o).min(dy2 + r);
                    }
                }
                None => {
                    for o in acc.iter_mut() {
                        *o = (*o).min(dy2);
                    }
                }
            }
        }
    }
    acc
}

#[cfg(test)]
mod tests;
