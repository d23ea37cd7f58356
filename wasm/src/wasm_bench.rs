//! Thin wasm exports for the browser bench (`bench/`, `npm run bench`), only in
//! the build with the `bench` feature (`scripts/build-wasm.sh --bench`): NCC
//! matching of many points timed on its own, and the windows the engine
//! uses, so that the bench can give OpenCV.js exactly the same work. No
//! algorithm lives here: everything calls the public functions of
//! [`crate::ncc`], [`crate::windows`] and [`crate::compose`].

use wasm_bindgen::prelude::*;

use crate::compose::{ComposeParams, Compositor};
use crate::edges::Rect;
use crate::frame::{Plane, RgbaView};
use crate::ncc::{Content, Integral, Matcher, Offsets, Template};
use crate::points::MouthPoints;
use crate::wasm_api::into_error;
use crate::windows::{robust_windows, scaled_sizes};

/// Numbers per window in the flat arrays: content (s_start, s_end, t_start,
/// t_end), then offsets (dx_min, dx_max, dy_min, dy_max).
const WIN: usize = 8;

/// The green planes of a clip's frames and integer anchors of their points;
/// `run(i)` matches every point of frame `i` in frame `i + 1`.
#[wasm_bindgen(js_name = NccBench)]
pub struct NccBench {
    width: usize,
    height: usize,
    planes: Vec<Plane>,
    anchors: Vec<Vec<i32>>,
    windows: Vec<(Content, Offsets)>,
    integ: Integral,
    tpl: Template,
    matcher: Matcher,
    /// dx, dy (sub-pixel included), γ per point of the last run.
    out: Vec<f32>,
}

#[wasm_bindgen(js_class = NccBench)]
impl NccBench {
    #[wasm_bindgen(constructor)]
    pub fn new(width: u32, height: u32) -> NccBench {
        NccBench {
            width: width as usize,
            height: height as usize,
            planes: Vec::new(),
            anchors: Vec::new(),
            windows: Vec::new(),
            integ: Integral::new(),
            tpl: Template::new(),
            matcher: Matcher::new(),
            out: Vec::new(),
        }
    }

    /// Adds a frame (RGBA) and the integer pixels of its points (x, y pairs).
    #[wasm_bindgen(js_name = addFrame)]
    pub fn add_frame(&mut self, rgba: &[u8], anchors: &[i32]) -> Result<(), JsError> {
        let view = RgbaView::new("bench frame", rgba, self.width, self.height).map_err(into_error)?;
        let mut plane = Plane::new(self.width, self.height);
        view.channel_into(1, &mut plane);
        self.planes.push(plane);
        self.anchors.push(anchors.to_vec());
        Ok(())
    }

    /// Sets the windows, `WIN` numbers per point (see the constant).
    #[wasm_bindgen(js_name = setWindows)]
    pub fn set_windows(&mut self, flat: &[i32]) {
        self.windows = flat
            .chunks_exact(WIN)
            .map(|w| {
                let c = Content { s_start: w[0], s_end: w[1], t_start: w[2], t_end: w[3] };
                (c, Offsets { dx_min: w[4], dx_max: w[5], dy_min: w[6], dy_max: w[7] })
            })
            .collect();
        let n = self.windows.len();
        let px = self.windows.iter().map(|(c, _)| (c.width() * c.height()).max(0) as usize).max().unwrap_or(0);
        let offs = self.windows.iter().map(|(_, o)| o.cols() * o.rows()).max().unwrap_or(0);
        self.tpl.reserve(px);
        self.matcher.reserve(offs);
        self.integ.reserve(self.width, self.height);
        self.out.resize(3 * n, 0.0);
    }

    /// Matches the points of frame `i` (templates cut there) in frame
    /// `i + 1`: the integral images over the area every search reaches, then
    /// one template and one search per point. Returns how many matched.
    pub fn run(&mut self, i: usize, subpixel: bool) -> Result<u32, JsError> {
        let (Some(src), Some(cur), Some(anchors)) = (self.planes.get(i), self.planes.get(i + 1), self.anchors.get(i))
        else {
            return Err(JsError::new("NccBench.run: no such frame pair"));
        };
        // The area all searches reach (clipped by Integral::build).
        let (mut x0, mut y0, mut x1, mut y1) = (i64::MAX, i64::MAX, i64::MIN, i64::MIN);
        for (a, (c, o)) in anchors.chunks_exact(2).zip(&self.windows) {
            x0 = x0.min(a[0] as i64 + o.dx_min as i64 - c.s_start as i64);
            x1 = x1.max(a[0] as i64 + o.dx_max as i64 + c.s_end as i64 + 1);
            y0 = y0.min(a[1] as i64 + o.dy_min as i64 - c.t_start as i64);
            y1 = y1.max(a[1] as i64 + o.dy_max as i64 + c.t_end as i64 + 1);
        }
        let clamp = |v: i64| v.clamp(0, 1 << 20) as usize;
        self.integ.build(cur, Rect { x0: clamp(x0), y0: clamp(y0), x1: clamp(x1), y1: clamp(y1) });
        let mut found = 0;
        for (k, (a, (c, o))) in anchors.chunks_exact(2).zip(&self.windows).enumerate() {
            let (dx, dy, g) = if self.tpl.extract(src, (a[0] as i64, a[1] as i64), *c) {
                let m = self.matcher.search(cur, &self.integ, &self.tpl, *o, subpixel);
                found += m.valid as u32;
                let (dx, dy) = m.offset();
                (dx, dy, m.gamma)
            } else {
                (0.0, 0.0, -1.0)
            };
            if let Some(r) = self.out.get_mut(3 * k..3 * k + 3) {
                r.copy_from_slice(&[dx, dy, g]);
            }
        }
        Ok(found)
    }

    /// dx, dy, γ per point of the last `run`.
    pub fn results(&self) -> Vec<f32> {
        self.out.clone()
    }

    #[wasm_bindgen(getter)]
    pub fn frames(&self) -> usize {
        self.planes.len()
    }
}

/// The Robust tracker's per-point windows for these first-frame points
/// (`windows::robust_windows` at the clip's scale), `WIN` numbers per point.
#[wasm_bindgen(js_name = robustWindows)]
pub fn robust_windows_flat(points: &[f32]) -> Result<Vec<i32>, JsError> {
    let m = MouthPoints::from_flat(points).map_err(into_error)?;
    let (half, margin) = scaled_sizes(&m);
    let mut out = Vec::with_capacity(26 * WIN);
    for w in robust_windows(&m, half, margin) {
        let (c, o) = (w.content, w.offsets());
        out.extend_from_slice(&[c.s_start, c.s_end, c.t_start, c.t_end, o.dx_min, o.dx_max, o.dy_min, o.dy_max]);
    }
    Ok(out)
}

/// The compositor's working window (x0, y0, x1, y1, photo pixels) for this
/// photo and these points: the area one frame's compositing works in.
#[wasm_bindgen(js_name = composeWindow)]
pub fn compose_window(
    photo: &[u8],
    width: u32,
    height: u32,
    photo_points: &[f32],
    first_frame_points: &[f32],
) -> Result<Vec<u32>, JsError> {
    let img = RgbaView::new("photo", photo, width as usize, height as usize).map_err(into_error)?;
    let pp = MouthPoints::from_flat(photo_points).map_err(into_error)?;
    let fp = MouthPoints::from_flat(first_frame_points).map_err(into_error)?;
    let c = Compositor::new(img, &pp, &fp, ComposeParams::default()).map_err(into_error)?;
    let w = c.window();
    Ok([w.x0, w.y0, w.x1, w.y1].iter().map(|&v| v as u32).collect())
}
