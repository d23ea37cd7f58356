//! The thin wasm-bindgen layer: converts JS values to the engine's types and
//! errors to JS exceptions. No algorithm lives here.
//!
//! Numbers and point lists cross as typed arrays; anything with named parts
//! (the point model, a tracked frame) crosses as a plain JS object built by
//! serde-wasm-bindgen, whose TypeScript type is declared in [`TYPES`] below;
//! the engine's enums cross as their names (string-literal unions in TypeScript),
//! checked against the core's variants at compile time (`serde(remote)`).

use serde::{Deserialize, Serialize};
use wasm_bindgen::prelude::*;

use crate::compose::{Canvas, ComposeParams, Compositor};
use crate::frame::RgbaView;
use crate::guide::{GuideParams, GuideUse};
use crate::head_motion::Similarity;
use crate::mouth_state::MouthState;
use crate::points::{self, Group, MouthPoints, Pt, P};
use crate::tracker::{TrackMode, TrackedFrame, Tracker, TrackerParams};

#[wasm_bindgen(typescript_custom_section)]
const TYPES: &'static str = r#"
/** The tracking modes (the engine's `TrackMode`, wasm/src/tracker.rs). */
export type TrackMode = "robust" | "stabilized" | "guided" | "thesis" | "fixed";
/** The mouth states of Alg. 3.1. */
export type MouthState = "opening" | "closing";
/**
 * What guided tracking did with a frame's detection: none; rejected (no plausible mouth, or a
 * one-frame jump of the detector); used (fused with NCC); reacquired (NCC had drifted: the
 * detection replaced the tracked points and tracking restarts from it).
 */
export type GuideUse = "missing" | "rejected" | "used" | "reacquired";
export type PointGroup = "OuterUpper" | "OuterLower" | "InnerUpper" | "InnerLower" | "Face";
/** A difference of two points' coordinates: `to` − `from` (point names). */
export interface PointSpan { from: string; to: string }
/** The 26-point model (wasm/src/points.rs). */
export interface PointModel {
  /** The names in index order: point i is x, y = xy[2i], xy[2i + 1]. */
  names: string[];
  /** Left/right partners, mirrored by the symmetry adjustment. */
  partners: [string, string][];
  /** The points symmetry puts on the mid-line. */
  midline: string[];
  /** The mid-line's x is Σ midlineWeights[i] · x of point i (what `symmetrize` mirrors about). */
  midlineWeights: number[];
  /** Each point's group, in index order. */
  groups: PointGroup[];
  /** The template (unit mouth width, centred), in index order. */
  template: [number, number][];
  /** MW0 = x of `mw0.to` − x of `mw0.from`; MH0 = y of `mh0.to` − y of `mh0.from` (Alg. 3.1 step 1.2). */
  mw0: PointSpan;
  mh0: PointSpan;
}
/** One tracked frame. */
export interface TrackStep {
  /** x, y of the 26 points, in `PointModel.names` order. */
  points: Float32Array;
  /** The points with the head's motion removed (equal to `points` without a head estimate). */
  shapePoints: Float32Array;
  /** The head's similarity [a, b, tx, ty], reference frame → this frame: x' = a·x − b·y + tx, y' = b·x + a·y + ty. */
  head: Float32Array;
  /** Head patches that agree with `head` ("stabilized"; 0 otherwise). */
  headInliers: number;
  /** False when this frame's head estimate was rejected and the previous one kept. */
  headOk: boolean;
  state: MouthState;
  /** Whether the mouth size changed from the previous frame (a changed frame, §3.2). */
  changed: boolean;
  /** The closed-mouth shapes [S1, S2, S3] of Alg. 3.2. */
  closed: [boolean, boolean, boolean];
  /** MW0 and MH0 of the shape points. */
  mw0: number;
  mh0: number;
  guide: GuideUse;
  /** How much to trust the points, 0–1; below `lowConfidence()` (0.5) the frame is doubtful (wasm/src/beyond/confidence.rs). */
  confidence: number;
}
/** What `safeTrack` composes on each frame. */
export interface SafeTrack {
  /** The points to compose, 52 numbers a frame. */
  points: Float32Array;
  /** Per frame: 0 its own points, 1 held or interpolated from confident frames, 2 eased towards the neutral shape. */
  held: Uint8Array;
  /** Per frame: the confident frame nearest to it (itself when unchanged), whose image to compose from. */
  source: Uint32Array;
  /** Runs of changed frames, [start, end) in frames. */
  ranges: [number, number][];
}
"#;

/// Every error the engine reports, as a JS exception with its message.
pub(crate) fn into_error(e: impl std::fmt::Display) -> JsError {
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

#[derive(Serialize)]
#[serde(remote = "Group")]
enum GroupName {
    OuterUpper,
    OuterLower,
    InnerUpper,
    InnerLower,
    Face,
}

#[derive(Serialize)]
struct GroupOf(#[serde(with = "GroupName")] Group);

#[derive(Serialize)]
struct PointSpan {
    from: &'static str,
    to: &'static str,
}

impl PointSpan {
    fn of((from, to): (P, P)) -> PointSpan {
        PointSpan { from: from.name(), to: to.name() }
    }
}

#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct PointModel {
    names: [&'static str; points::N_POINTS],
    partners: Vec<[&'static str; 2]>,
    midline: Vec<&'static str>,
    midline_weights: [f32; points::N_POINTS],
    groups: Vec<GroupOf>,
    template: Vec<[f32; 2]>,
    mw0: PointSpan,
    mh0: PointSpan,
}

/// The point model for the UI (see `PointModel` in TypeScript).
#[wasm_bindgen(js_name = pointModel, unchecked_return_type = "PointModel")]
pub fn point_model() -> Result<JsValue, JsError> {
    let model = PointModel {
        names: points::NAMES,
        partners: points::PARTNERS.iter().map(|(l, r)| [l.name(), r.name()]).collect(),
        midline: points::MIDLINE.iter().map(|p| p.name()).collect(),
        midline_weights: MouthPoints::midline_weights(),
        groups: points::ALL.iter().map(|p| GroupOf(p.group())).collect(),
        template: points::TEMPLATE.iter().map(|&(x, y)| [x, y]).collect(),
        mw0: PointSpan::of(points::MW0_POINTS),
        mh0: PointSpan::of(points::MH0_POINTS),
    };
    serde_wasm_bindgen::to_value(&model).map_err(into_error)
}

/// The template fitted to a box drawn around the lips; 52 numbers (x, y per point).
#[wasm_bindgen(js_name = fitTemplateToBox)]
pub fn fit_template_to_box(x0: f32, y0: f32, x1: f32, y1: f32) -> Result<Vec<f32>, JsError> {
    points::fit_to_box(x0, y0, x1, y1).map(|m| m.to_flat()).map_err(into_error)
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
    points::fill_from_partial(&given).map(|m| m.to_flat()).map_err(into_error)
}

/// The symmetry adjustment (§4.2.2): x mirrored about the mid-line, y kept.
#[wasm_bindgen]
pub fn symmetrize(xy: &[f32]) -> Result<Vec<f32>, JsError> {
    MouthPoints::from_flat(xy).map(|m| m.symmetrized().to_flat()).map_err(into_error)
}

/// Warnings about points dragged into nonsense, one per line (empty string when fine).
#[wasm_bindgen(js_name = pointProblems)]
pub fn point_problems(xy: &[f32], width: u32, height: u32) -> Result<String, JsError> {
    let m = MouthPoints::from_flat(xy).map_err(into_error)?;
    Ok(m.problems(width as usize, height as usize).join("\n"))
}

#[derive(Deserialize)]
#[serde(remote = "TrackMode", rename_all = "lowercase")]
enum TrackModeName {
    #[serde(rename = "fixed")]
    FixedWindow,
    Thesis,
    Robust,
    Stabilized,
    Guided,
}

#[derive(Deserialize)]
struct ModeOf(#[serde(with = "TrackModeName")] TrackMode);

#[derive(Serialize)]
#[serde(remote = "MouthState", rename_all = "lowercase")]
enum MouthStateName {
    Opening,
    Closing,
}

#[derive(Serialize)]
#[serde(remote = "GuideUse", rename_all = "lowercase")]
enum GuideUseName {
    Missing,
    Rejected,
    Used,
    Reacquired,
}

/// One tracked frame as JS sees it (`TrackStep` in TypeScript).
#[derive(Serialize)]
#[serde(rename_all = "camelCase")]
struct TrackStep {
    #[serde(with = "serde_wasm_bindgen::preserve")]
    points: js_sys::Float32Array,
    #[serde(with = "serde_wasm_bindgen::preserve")]
    shape_points: js_sys::Float32Array,
    #[serde(with = "serde_wasm_bindgen::preserve")]
    head: js_sys::Float32Array,
    head_inliers: u32,
    head_ok: bool,
    #[serde(with = "MouthStateName")]
    state: MouthState,
    changed: bool,
    closed: [bool; 3],
    mw0: f32,
    mh0: f32,
    #[serde(with = "GuideUseName")]
    guide: GuideUse,
    confidence: f32,
}

fn track_step(t: &TrackedFrame) -> Result<JsValue, JsError> {
    let step = TrackStep {
        points: t.points.to_flat()[..].into(),
        shape_points: t.shape_points.to_flat()[..].into(),
        head: t.head.to_array()[..].into(),
        head_inliers: t.head_inliers,
        head_ok: t.head_ok,
        state: t.state,
        changed: t.changed,
        closed: t.closed,
        mw0: t.mw0,
        mh0: t.mh0,
        guide: t.guide,
        confidence: t.confidence,
    };
    serde_wasm_bindgen::to_value(&step).map_err(into_error)
}

/// A detector's 26 points for one frame: 52 finite numbers, or none (absent,
/// empty or with any non-finite number: the detector found no face).
fn detection(xy: Option<&[f32]>) -> Result<Option<MouthPoints>, JsError> {
    match xy {
        Some(xy) if !xy.is_empty() && xy.iter().all(|v| v.is_finite()) => {
            MouthPoints::from_flat(xy).map(Some).map_err(into_error)
        }
        _ => Ok(None),
    }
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
        #[wasm_bindgen(unchecked_param_type = "TrackMode")] mode: JsValue,
        edge_threshold: f32,
    ) -> Result<JsTracker, JsError> {
        let first = RgbaView::new("reference frame", rgba, width as usize, height as usize).map_err(into_error)?;
        let pts = MouthPoints::from_flat(points).map_err(into_error)?;
        let ModeOf(mode) =
            serde_wasm_bindgen::from_value(mode).map_err(|e| into_error(format!("tracking mode: {e}")))?;
        let params = TrackerParams { edge_threshold, mode, ..TrackerParams::default() };
        let inner = Tracker::new(first, &pts, params).map_err(into_error)?;
        Ok(JsTracker { inner, width, height, input: vec![0; rgba.len()], landmarks: Vec::new() })
    }

    /// A view of the tracker's own input buffer in wasm memory: copy a frame
    /// into it and call `trackInput()`. Invalid after wasm memory grows;
    /// fetch it again for each frame.
    #[wasm_bindgen(js_name = inputView)]
    pub fn input_view(&mut self) -> js_sys::Uint8Array {
        // SAFETY: the view aliases `self.input`, which lives as long as the
        // tracker; JS must not keep it across calls that may grow memory.
        unsafe { js_sys::Uint8Array::view_mut_raw(self.input.as_mut_ptr(), self.input.len()) }
    }

    /// Tracks the frame previously written into `inputView()`. In "guided"
    /// mode (or after `setGuide`) `detected` is the detector's 26 points on
    /// this frame (absent, empty or non-finite: no face), and after a
    /// successful `setGuideHead` `landmarks` its rigid landmarks (as there;
    /// absent or empty: no face, the last head is kept); otherwise both are ignored.
    #[wasm_bindgen(js_name = trackInput, unchecked_return_type = "TrackStep")]
    pub fn track_input(
        &mut self,
        detected: Option<Box<[f32]>>,
        landmarks: Option<Box<[f32]>>,
    ) -> Result<JsValue, JsError> {
        let d = detection(detected.as_deref())?;
        pairs_into(landmarks.as_deref().unwrap_or_default(), &mut self.landmarks);
        let frame =
            RgbaView::new("video frame", &self.input, self.width as usize, self.height as usize).map_err(into_error)?;
        let t = self.inner.track_guided_head(frame, d.as_ref(), Some(&self.landmarks)).map_err(into_error)?;
        track_step(&t)
    }

    /// The guide for "guided" mode: `detected` is a face detector's 26 points
    /// on the reference frame (empty when it found no face there), `gain` in
    /// [0, 1] how strongly each frame's detection pulls (see the engine's
    /// `guide` module; NaN: its default). Not in "stabilized" mode.
    #[wasm_bindgen(js_name = setGuide)]
    pub fn set_guide(&mut self, detected: &[f32], gain: f32) -> Result<(), JsError> {
        let d = detection(Some(detected))?;
        let params = GuideParams { gain, ..GuideParams::default() };
        self.inner.set_guide(params, d.as_ref()).map_err(into_error)
    }

    /// Head-motion compensation for guided tracking: `landmarks` are the
    /// detector's rigid landmarks (x, y pairs, any fixed set; NaN where
    /// missing) on the reference frame. From now on `trackInput` gives each
    /// frame's head similarity from its `landmarks` in `TrackStep.head`.
    /// False when they are unusable (then the head is not compensated).
    #[wasm_bindgen(js_name = setGuideHead)]
    pub fn set_guide_head(&mut self, landmarks: &[f32]) -> Result<bool, JsError> {
        pairs_into(landmarks, &mut self.landmarks);
        self.inner.set_guide_head(&self.landmarks).map_err(into_error)
    }
}

/// The confidence below which a frame is doubtful (`TrackStep.confidence`).
#[wasm_bindgen(js_name = lowConfidence)]
pub fn low_confidence() -> f32 {
    crate::confidence::LOW
}

#[derive(Serialize)]
struct SafeTrack {
    #[serde(with = "serde_wasm_bindgen::preserve")]
    points: js_sys::Float32Array,
    #[serde(with = "serde_wasm_bindgen::preserve")]
    held: js_sys::Uint8Array,
    #[serde(with = "serde_wasm_bindgen::preserve")]
    source: js_sys::Uint32Array,
    ranges: Vec<[u32; 2]>,
}

/// Composing safely from a whole track (the engine's `hold` module): `points` 52 numbers a
/// frame, `confidence` one a frame (`TrackStep.confidence`), `found` one a frame (non-zero: the
/// detector found the face), `neutral` the reference frame's 52 numbers. With `head` (4 numbers
/// a frame, `TrackStep.head`) the rules apply to the shapes with the head's motion undone and the
/// result follows each frame's head (`hold::safe_track`).
#[wasm_bindgen(js_name = safeTrack, unchecked_return_type = "SafeTrack")]
pub fn safe_track(
    points: &[f32],
    confidence: &[f32],
    found: &[u8],
    fps: f32,
    neutral: &[f32],
    head: Option<Box<[f32]>>,
) -> Result<JsValue, JsError> {
    let t = crate::hold::safe_track(points, head.as_deref(), confidence, found, fps, neutral).map_err(into_error)?;
    let out = SafeTrack {
        points: t.points[..].into(),
        held: t.held[..].into(),
        source: t.source[..].into(),
        ranges: t.ranges.iter().map(|&(a, b)| [a as u32, b as u32]).collect(),
    };
    serde_wasm_bindgen::to_value(&out).map_err(into_error)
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
        let img = RgbaView::new("photo", photo, width as usize, height as usize).map_err(into_error)?;
        let pp = MouthPoints::from_flat(photo_points).map_err(into_error)?;
        let fp = MouthPoints::from_flat(first_frame_points).map_err(into_error)?;
        let params = ComposeParams { edge_threshold, h_edge: h_edge as usize, ..ComposeParams::default() };
        let inner = Compositor::new(img, &pp, &fp, params).map_err(into_error)?;
        let canvas = inner.canvas();
        Ok(JsCompositor { inner, canvas, input: Vec::new() })
    }

    /// A view of an input buffer for `width` × `height` RGBA in wasm memory
    /// (valid until the next call that resizes it or grows memory).
    #[wasm_bindgen(js_name = inputView)]
    pub fn input_view(&mut self, width: u32, height: u32) -> js_sys::Uint8Array {
        self.input.resize(width as usize * height as usize * 4, 0);
        // SAFETY: aliases `self.input` until the next call that resizes it or grows memory.
        unsafe { js_sys::Uint8Array::view_mut_raw(self.input.as_mut_ptr(), self.input.len()) }
    }

    /// The rows `[y0, y1]` (y1 excluded) of a `height`-row video frame that composing with
    /// `frame_points` reads (empty for points compose would refuse): a caller that fills
    /// `inputView()` need only copy those rows, e.g.
    /// `view.set(frame.subarray(y0 * w * 4, y1 * w * 4), y0 * w * 4)`. Call it before `inputView()`.
    #[wasm_bindgen(js_name = inputRows)]
    pub fn input_rows(&self, height: u32, frame_points: &[f32]) -> Vec<u32> {
        let Ok(pts) = MouthPoints::from_flat(frame_points) else { return vec![0, 0] };
        let (y0, y1) = self.inner.frame_rows(&pts, (height as usize).min(crate::frame::MAX_SIDE));
        vec![y0 as u32, y1 as u32]
    }

    /// Composes from the frame written into `inputView()`; the result is in `outputView()`.
    /// `head` (a `TrackStep.head`): the mouth's shape comes from the points with the head's
    /// motion undone, the inner mouth is sampled at the frame's points.
    #[wasm_bindgen(js_name = composeInput)]
    pub fn compose_input(
        &mut self,
        width: u32,
        height: u32,
        frame_points: &[f32],
        head: Option<Box<[f32]>>,
    ) -> Result<(), JsError> {
        let pts = MouthPoints::from_flat(frame_points).map_err(into_error)?;
        let shape = match head.as_deref() {
            Some(h) => Similarity::from_slice(h).map_err(into_error)?.inverse().apply_points(&pts),
            None => pts,
        };
        let img = RgbaView::new("video frame", &self.input, width as usize, height as usize).map_err(into_error)?;
        self.inner.compose_to(img, &pts, &shape, &mut self.canvas).map(|_| ()).map_err(into_error)
    }

    /// A view of the last composed frame in wasm memory (valid until the next call).
    #[wasm_bindgen(js_name = outputView)]
    pub fn output_view(&self) -> js_sys::Uint8Array {
        // SAFETY: aliases the canvas, never resized after construction.
        unsafe { js_sys::Uint8Array::view(self.canvas.data()) }
    }
}
