//! The thin wasm-bindgen layer: converts JS values to the engine's types and
//! errors to JS exceptions. No algorithm lives here.

use wasm_bindgen::prelude::*;

use crate::compose::{Canvas, ComposeParams, Compositor};
use crate::error::CoreError;
use crate::frame::RgbaView;
use crate::guide::{GuideParams, GuideUse};
use crate::head_motion::Similarity;
use crate::mouth_state::MouthState;
use crate::points::{self, MouthPoints, Pt, P};
use crate::tracker::{TrackMode, TrackedFrame, Tracker, TrackerParams};

fn js_err(e: CoreError) -> JsError {
    JsError::new(&e.to_string())
}

/// Installs a panic hook that logs to the console. No user input reaches a
/// panic; this is for engine bugs only.
#[wasm_bindgen(start)]
pub fn start() {
    std::panic::set_hook(Box::new(|info| {
        web_sys::console::error_1(&format!("talkface engine bug: {info}").into());
    }));
}

/// The point model as JSON: names (index order), left/right partners,
/// mid-line points, groups and the template, for the UI.
#[wasm_bindgen(js_name = pointModel)]
pub fn point_model() -> String {
    let q = |s: &str| format!("\"{s}\"");
    let names: Vec<String> = points::NAMES.iter().map(|n| q(n)).collect();
    let partners: Vec<String> =
        points::PARTNERS.iter().map(|(l, r)| format!("[{},{}]", q(l.name()), q(r.name()))).collect();
    let midline: Vec<String> = points::MIDLINE.iter().map(|p| q(p.name())).collect();
    let groups: Vec<String> = points::ALL.iter().map(|p| q(&format!("{:?}", p.group()))).collect();
    let template: Vec<String> = points::TEMPLATE.iter().map(|(x, y)| format!("[{x},{y}]")).collect();
    format!(
        "{{\"names\":[{}],\"partners\":[{}],\"midline\":[{}],\"groups\":[{}],\"template\":[{}]}}",
        names.join(","),
        partners.join(","),
        midline.join(","),
        groups.join(","),
        template.join(",")
    )
}

/// The template fitted to a box drawn around the lips; 52 numbers (x, y per point).
#[wasm_bindgen(js_name = fitTemplateToBox)]
pub fn fit_template_to_box(x0: f32, y0: f32, x1: f32, y1: f32) -> Result<Vec<f32>, JsError> {
    points::fit_to_box(x0, y0, x1, y1).map(|m| m.to_flat()).map_err(js_err)
}

/// Completes a partial point set. `names` and `xy` are parallel: name i has
/// coordinates xy[2i], xy[2i+1]. Unknown names are an error.
#[wasm_bindgen(js_name = fillPoints)]
pub fn fill_points(names: Vec<String>, xy: &[f32]) -> Result<Vec<f32>, JsError> {
    if xy.len() != names.len() * 2 {
        return Err(JsError::new("fillPoints: need two coordinates per name"));
    }
    let mut given = Vec::with_capacity(names.len());
    for (i, n) in names.iter().enumerate() {
        let p = P::from_name(n).ok_or_else(|| JsError::new(&format!("unknown point name \"{n}\"")))?;
        given.push((p, Pt::new(xy[2 * i], xy[2 * i + 1])));
    }
    points::fill_from_partial(&given).map(|m| m.to_flat()).map_err(js_err)
}

/// The symmetry adjustment (§4.2.2): x mirrored about the mid-line, y kept.
#[wasm_bindgen]
pub fn symmetrize(xy: &[f32]) -> Result<Vec<f32>, JsError> {
    MouthPoints::from_flat(xy).map(|m| m.symmetrized().to_flat()).map_err(js_err)
}

/// Warnings about points dragged into nonsense, one per line (empty string when fine).
#[wasm_bindgen(js_name = pointProblems)]
pub fn point_problems(xy: &[f32], width: u32, height: u32) -> Result<String, JsError> {
    let m = MouthPoints::from_flat(xy).map_err(js_err)?;
    Ok(m.problems(width as usize, height as usize).join("\n"))
}

/// Parses the tracking mode names used by the UI.
fn track_mode(mode: &str) -> Result<TrackMode, JsError> {
    match mode {
        "robust" | "" => Ok(TrackMode::Robust),
        "thesis" => Ok(TrackMode::Thesis),
        "fixed" => Ok(TrackMode::FixedWindow),
        "stabilized" => Ok(TrackMode::Stabilized),
        other => Err(JsError::new(&format!("unknown tracking mode \"{other}\" (robust, stabilized, thesis or fixed)"))),
    }
}

fn view<'a>(what: &'static str, rgba: &'a [u8], width: u32, height: u32) -> Result<RgbaView<'a>, JsError> {
    RgbaView::new(what, rgba, width as usize, height as usize).map_err(js_err)
}

/// One tracked frame: points (52 numbers), the same points with the head's
/// motion removed, the head's similarity, mouth state, closed-mouth flags, MW0, MH0.
#[wasm_bindgen]
pub struct TrackResult {
    points: Vec<f32>,
    shape_points: Vec<f32>,
    head: [f32; 4],
    head_inliers: u32,
    head_ok: bool,
    state: u8,
    changed: bool,
    closed: u8,
    mw0: f32,
    mh0: f32,
    guide: u8,
}

impl From<&TrackedFrame> for TrackResult {
    fn from(t: &TrackedFrame) -> Self {
        TrackResult {
            points: t.points.to_flat(),
            shape_points: t.shape_points.to_flat(),
            head: [t.head.a, t.head.b, t.head.tx, t.head.ty],
            head_inliers: t.head_inliers,
            head_ok: t.head_ok,
            state: match t.state {
                MouthState::Opening => 0,
                MouthState::Closing => 1,
            },
            changed: t.changed,
            closed: t.closed.iter().enumerate().map(|(i, &c)| (c as u8) << i).sum(),
            mw0: t.mw0,
            mh0: t.mh0,
            guide: match t.guide {
                GuideUse::Missing => 0,
                GuideUse::Rejected => 1,
                GuideUse::Used => 2,
            },
        }
    }
}

#[wasm_bindgen]
impl TrackResult {
    /// x, y of the 26 points in `pointModel().names` order.
    #[wasm_bindgen(getter)]
    pub fn points(&self) -> Vec<f32> {
        self.points.clone()
    }
    /// The points with the head's motion removed, in the reference frame's
    /// head coordinates (52 numbers; equal to `points` except in "stabilized" mode).
    #[wasm_bindgen(getter, js_name = shapePoints)]
    pub fn shape_points(&self) -> Vec<f32> {
        self.shape_points.clone()
    }
    /// The head's similarity [a, b, tx, ty], reference frame → this frame:
    /// x' = a·x − b·y + tx, y' = b·x + a·y + ty ([1, 0, 0, 0] except in "stabilized" mode).
    #[wasm_bindgen(getter)]
    pub fn head(&self) -> Vec<f32> {
        self.head.to_vec()
    }
    /// Head patches that agree with `head` ("stabilized" mode; 0 otherwise).
    #[wasm_bindgen(getter, js_name = headInliers)]
    pub fn head_inliers(&self) -> u32 {
        self.head_inliers
    }
    /// False when this frame's head estimate was rejected and the previous one kept.
    #[wasm_bindgen(getter, js_name = headOk)]
    pub fn head_ok(&self) -> bool {
        self.head_ok
    }
    /// 0 = opening, 1 = closing (Alg. 3.1).
    #[wasm_bindgen(getter)]
    pub fn state(&self) -> u8 {
        self.state
    }
    /// Whether the mouth size changed from the previous frame (a "changed frame", §3.2).
    #[wasm_bindgen(getter)]
    pub fn changed(&self) -> bool {
        self.changed
    }
    /// Closed-mouth shapes S1..S3 of Alg. 3.2 as bits 0..2.
    #[wasm_bindgen(getter)]
    pub fn closed(&self) -> u8 {
        self.closed
    }
    #[wasm_bindgen(getter)]
    pub fn mw0(&self) -> f32 {
        self.mw0
    }
    #[wasm_bindgen(getter)]
    pub fn mh0(&self) -> f32 {
        self.mh0
    }
    /// The detector's points for this frame (`trackInputGuided`): 0 = none,
    /// 1 = too far from the tracked points (ignored), 2 = used.
    #[wasm_bindgen(getter)]
    pub fn guide(&self) -> u8 {
        self.guide
    }
}

/// A detector's 26 points for one frame: 52 finite numbers, or none (an
/// empty array or any non-finite number means the detector found no face).
fn detection(xy: &[f32]) -> Result<Option<MouthPoints>, JsError> {
    if xy.is_empty() || !xy.iter().all(|v| v.is_finite()) {
        return Ok(None);
    }
    MouthPoints::from_flat(xy).map(Some).map_err(js_err)
}

/// Frame-to-frame tracker of the 26 points through a video model (thesis ch. 3).
#[wasm_bindgen(js_name = Tracker)]
pub struct JsTracker {
    inner: Tracker,
    width: u32,
    height: u32,
    input: Vec<u8>,
    /// Rigid landmarks of the current call (reused).
    landmarks: Vec<Pt>,
}

#[wasm_bindgen(js_class = Tracker)]
impl JsTracker {
    /// Starts from the reference frame's RGBA and its 26 points.
    #[wasm_bindgen(constructor)]
    pub fn new(
        rgba: &[u8],
        width: u32,
        height: u32,
        points: &[f32],
        mode: &str,
        edge_threshold: f32,
    ) -> Result<JsTracker, JsError> {
        let first = view("reference frame", rgba, width, height)?;
        let pts = MouthPoints::from_flat(points).map_err(js_err)?;
        let params = TrackerParams { edge_threshold, mode: track_mode(mode)?, ..TrackerParams::default() };
        let inner = Tracker::new(first, &pts, params).map_err(js_err)?;
        Ok(JsTracker { inner, width, height, input: vec![0; rgba.len()], landmarks: Vec::new() })
    }

    /// Tracks the next frame (RGBA of the reference frame's size).
    pub fn track(&mut self, rgba: &[u8]) -> Result<TrackResult, JsError> {
        let frame = view("video frame", rgba, self.width, self.height)?;
        self.inner.track(frame).map(|t| TrackResult::from(&t)).map_err(js_err)
    }

    /// A view of the tracker's own input buffer in wasm memory: copy a frame
    /// into it and call `trackInput()` to avoid a second copy. Invalid after
    /// wasm memory grows; fetch it again for each frame.
    #[wasm_bindgen(js_name = inputView)]
    pub fn input_view(&mut self) -> js_sys::Uint8Array {
        // SAFETY: the view aliases `self.input`, which lives as long as the
        // tracker; JS must not keep it across calls that may grow memory.
        unsafe { js_sys::Uint8Array::view_mut_raw(self.input.as_mut_ptr(), self.input.len()) }
    }

    /// Tracks the frame previously written into `inputView()`.
    #[wasm_bindgen(js_name = trackInput)]
    pub fn track_input(&mut self) -> Result<TrackResult, JsError> {
        let frame = view("video frame", &self.input, self.width, self.height)?;
        self.inner.track(frame).map(|t| TrackResult::from(&t)).map_err(js_err)
    }

    /// Detector-guided tracking from now on: `detected` is a face
    /// detector's 26 points on the reference frame (empty when it found no
    /// face there), `gain` in [0, 1] how strongly each frame's detection
    /// pulls (see the engine's `guide` module; NaN: its default). Not in
    /// "stabilized" mode.
    #[wasm_bindgen(js_name = setGuide)]
    pub fn set_guide(&mut self, detected: &[f32], gain: f32) -> Result<(), JsError> {
        let d = detection(detected)?;
        let params = GuideParams { gain, ..GuideParams::default() };
        self.inner.set_guide(params, d.as_ref()).map_err(js_err)
    }

    /// `trackInput` with the detector's 26 points on this frame (empty or
    /// non-finite when it found no face).
    #[wasm_bindgen(js_name = trackInputGuided)]
    pub fn track_input_guided(&mut self, detected: &[f32]) -> Result<TrackResult, JsError> {
        let d = detection(detected)?;
        let frame = view("video frame", &self.input, self.width, self.height)?;
        self.inner.track_guided(frame, d.as_ref()).map(|t| TrackResult::from(&t)).map_err(js_err)
    }

    /// Head-motion compensation for guided tracking: `landmarks` are the
    /// detector's rigid landmarks (x, y pairs, any fixed set; NaN where
    /// missing) on the reference frame. From now on `trackInputGuidedHead`
    /// gives each frame's head similarity in `TrackResult.head`. False when
    /// they are unusable (then the head is not compensated).
    #[wasm_bindgen(js_name = setGuideHead)]
    pub fn set_guide_head(&mut self, landmarks: &[f32]) -> Result<bool, JsError> {
        pairs_into(landmarks, &mut self.landmarks);
        self.inner.set_guide_head(&self.landmarks).map_err(js_err)
    }

    /// `trackInputGuided` with this frame's rigid landmarks (as for
    /// `setGuideHead`; empty when the detector found no face).
    #[wasm_bindgen(js_name = trackInputGuidedHead)]
    pub fn track_input_guided_head(&mut self, detected: &[f32], landmarks: &[f32]) -> Result<TrackResult, JsError> {
        let d = detection(detected)?;
        // An empty or short list is no face: the engine keeps the last head.
        pairs_into(landmarks, &mut self.landmarks);
        let frame = view("video frame", &self.input, self.width, self.height)?;
        self.inner
            .track_guided_head(frame, d.as_ref(), Some(&self.landmarks))
            .map(|t| TrackResult::from(&t))
            .map_err(js_err)
    }
}

/// x, y pairs as points, into a reused buffer (an odd last number is dropped).
fn pairs_into(xy: &[f32], out: &mut Vec<Pt>) {
    out.clear();
    out.extend(xy.chunks_exact(2).map(|c| Pt::new(c[0], c[1])));
}

/// Creates the talking photo's frames (thesis ch. 4).
#[wasm_bindgen(js_name = Compositor)]
pub struct JsCompositor {
    inner: Compositor,
    /// The last talking frame; only the last region is restored each frame.
    canvas: Canvas,
    input: Vec<u8>,
}

#[wasm_bindgen(js_class = Compositor)]
impl JsCompositor {
    /// The photo's RGBA and 26 points, and the 26 points of the video model's reference frame.
    #[wasm_bindgen(constructor)]
    pub fn new(
        photo: &[u8],
        width: u32,
        height: u32,
        photo_points: &[f32],
        first_frame_points: &[f32],
        edge_threshold: f32,
        h_edge: u32,
    ) -> Result<JsCompositor, JsError> {
        let img = view("photo", photo, width, height)?;
        let pp = MouthPoints::from_flat(photo_points).map_err(js_err)?;
        let fp = MouthPoints::from_flat(first_frame_points).map_err(js_err)?;
        let params = ComposeParams { edge_threshold, h_edge: h_edge as usize, ..ComposeParams::default() };
        let inner = Compositor::new(img, &pp, &fp, params).map_err(js_err)?;
        let canvas = inner.canvas();
        Ok(JsCompositor { inner, canvas, input: Vec::new() })
    }

    /// Composes one talking frame from a video frame and its points; returns the photo-sized RGBA.
    /// `head` (optional, `TrackResult.head`: [a, b, tx, ty], reference frame → this frame): the
    /// mouth's shape then comes from the points with the head's motion undone (the tracker's
    /// shape points), while `frame_points` still say where the inner mouth is sampled.
    pub fn compose(
        &mut self,
        frame: &[u8],
        width: u32,
        height: u32,
        frame_points: &[f32],
        head: Option<Box<[f32]>>,
    ) -> Result<Vec<u8>, JsError> {
        self.compose_into_out(Some(frame), width, height, frame_points, head.as_deref())?;
        Ok(self.canvas.data().to_vec())
    }

    /// A view of an input buffer for `width` × `height` RGBA in wasm memory (see `Tracker.inputView`).
    #[wasm_bindgen(js_name = inputView)]
    pub fn input_view(&mut self, width: u32, height: u32) -> js_sys::Uint8Array {
        self.input.resize(width as usize * height as usize * 4, 0);
        // SAFETY: aliases `self.input` until the next call that resizes it or grows memory.
        unsafe { js_sys::Uint8Array::view_mut_raw(self.input.as_mut_ptr(), self.input.len()) }
    }

    /// The rows of a `height`-row video frame that composing with `frame_points` reads, as
    /// `y0 * 65536 + y1` (rows `[y0, y1)`; 0 for points compose would refuse): a caller that
    /// fills `inputView()` need only copy those rows, e.g.
    /// `view.set(frame.subarray(y0 * w * 4, y1 * w * 4), y0 * w * 4)`. Call it before `inputView()`.
    #[wasm_bindgen(js_name = inputRows)]
    pub fn input_rows(&self, height: u32, frame_points: &[f32]) -> u32 {
        let Ok(pts) = MouthPoints::from_flat(frame_points) else { return 0 };
        let (y0, y1) = self.inner.frame_rows(&pts, (height as usize).min(crate::frame::MAX_SIDE));
        (y0 as u32) << 16 | y1 as u32
    }

    /// Composes from the frame written into `inputView()`; the result is in `outputView()`.
    /// `head` as in `compose`.
    #[wasm_bindgen(js_name = composeInput)]
    pub fn compose_input(
        &mut self,
        width: u32,
        height: u32,
        frame_points: &[f32],
        head: Option<Box<[f32]>>,
    ) -> Result<(), JsError> {
        self.compose_into_out(None, width, height, frame_points, head.as_deref())
    }

    /// A view of the last composed frame in wasm memory (valid until the next call).
    #[wasm_bindgen(js_name = outputView)]
    pub fn output_view(&self) -> js_sys::Uint8Array {
        // SAFETY: aliases the canvas, never resized after construction.
        unsafe { js_sys::Uint8Array::view(self.canvas.data()) }
    }
}

impl JsCompositor {
    fn compose_into_out(
        &mut self,
        frame: Option<&[u8]>,
        width: u32,
        height: u32,
        frame_points: &[f32],
        head: Option<&[f32]>,
    ) -> Result<(), JsError> {
        let pts = MouthPoints::from_flat(frame_points).map_err(js_err)?;
        let shape = match head {
            Some(h) => head_similarity(h)?.inverse().apply_points(&pts),
            None => pts,
        };
        let data = frame.unwrap_or(&self.input);
        let img = RgbaView::new("video frame", data, width as usize, height as usize).map_err(js_err)?;
        self.inner.compose_to(img, &pts, &shape, &mut self.canvas).map(|_| ()).map_err(js_err)
    }
}

/// A head transform from JS ([a, b, tx, ty]); refused unless finite with a plausible scale.
fn head_similarity(h: &[f32]) -> Result<Similarity, JsError> {
    let [a, b, tx, ty] = <[f32; 4]>::try_from(h)
        .map_err(|_| JsError::new(&format!("the head transform needs 4 numbers [a, b, tx, ty], got {}", h.len())))?;
    let sim = Similarity { a, b, tx, ty };
    if !sim.is_finite() || !(0.1..=10.0).contains(&sim.scale()) {
        return Err(JsError::new("the head transform is not finite or scales by less than 0.1 or more than 10"));
    }
    Ok(sim)
}

/// Tracking and composition in one: the photo and its points, the reference
/// frame and its points; then one call per frame returns the tracked points
/// and leaves the talking frame in `output`.
#[wasm_bindgen]
pub struct Session {
    tracker: JsTracker,
    compositor: JsCompositor,
}

#[wasm_bindgen]
impl Session {
    #[wasm_bindgen(constructor)]
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        photo: &[u8],
        photo_width: u32,
        photo_height: u32,
        photo_points: &[f32],
        frame: &[u8],
        frame_width: u32,
        frame_height: u32,
        frame_points: &[f32],
        mode: &str,
        edge_threshold: f32,
        h_edge: u32,
    ) -> Result<Session, JsError> {
        let compositor =
            JsCompositor::new(photo, photo_width, photo_height, photo_points, frame_points, edge_threshold, h_edge)?;
        let tracker = JsTracker::new(frame, frame_width, frame_height, frame_points, mode, edge_threshold)?;
        Ok(Session { tracker, compositor })
    }

    /// Tracks a frame and composes its talking frame (read it with `output`/`outputView`).
    /// The mouth's shape comes from the shape points (in "stabilized" mode the
    /// points with the head's motion removed, so only the mouth's own movement
    /// reaches the photo); the inner mouth is sampled at the frame's points.
    pub fn process(&mut self, rgba: &[u8]) -> Result<TrackResult, JsError> {
        let (w, h) = (self.tracker.width, self.tracker.height);
        let result = self.tracker.track(rgba)?;
        self.compositor.compose_into_out(Some(rgba), w, h, &result.points, Some(&result.head[..]))?;
        Ok(result)
    }

    /// The input buffer view (see `Tracker.inputView`); then call `processInput()`.
    #[wasm_bindgen(js_name = inputView)]
    pub fn input_view(&mut self) -> js_sys::Uint8Array {
        self.tracker.input_view()
    }

    /// Tracks and composes the frame written into `inputView()`.
    #[wasm_bindgen(js_name = processInput)]
    pub fn process_input(&mut self) -> Result<TrackResult, JsError> {
        let (w, h) = (self.tracker.width, self.tracker.height);
        let result = self.tracker.track_input()?;
        let pts = MouthPoints::from_flat(&result.points).map_err(js_err)?;
        let shape = MouthPoints::from_flat(&result.shape_points).map_err(js_err)?;
        let img = view("video frame", &self.tracker.input, w, h)?;
        self.compositor.inner.compose_to(img, &pts, &shape, &mut self.compositor.canvas).map_err(js_err)?;
        Ok(result)
    }

    /// A copy of the last talking frame (photo-sized RGBA).
    #[wasm_bindgen(getter)]
    pub fn output(&self) -> Vec<u8> {
        self.compositor.canvas.data().to_vec()
    }

    /// A view of the last talking frame in wasm memory (valid until the next call).
    #[wasm_bindgen(js_name = outputView)]
    pub fn output_view(&self) -> js_sys::Uint8Array {
        self.compositor.output_view()
    }
}
