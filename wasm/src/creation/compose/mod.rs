//! Creation of one talking frame (thesis §4.4, Fig. 4.14): the photo with its
//! mouth re-shaped after one frame of the video model.
//!
//! The thesis's chain is: warp the photo's 27 quads to the frame's mouth
//! shape, giving the virtual-mouth image V (§4.4.1; the teeth quads 5–8
//! take the frame's pixels); warp V back into the photo with the mouth box
//! scaled by the video's relative change (Alg. 4.2); extract the mouth
//! region (Alg. 4.3), fill its gaps and smooth its boundary (Alg. 4.4); paste
//! it (§4.4.5). We follow it with these choices (see also [`crate::scaling`]
//! and [`crate::quads`]; the alternatives weighed are in
//! `docs/decisions/001-composed-map.md`):
//!
//! * **One resampling.** The two warps are composed per destination pixel
//!   (`map`): a pixel q of the output lies in scaling quad k of the target
//!   division (Alg. 4.2 step 1.4) at (u, v); the same (u, v) in V's scaling
//!   quad k gives a point r of V; r lies in V's mouth quad j at (u′, v′); the
//!   same (u′, v′) in the photo's quad j (or, for teeth, the frame's quad j)
//!   is sampled bilinearly. V is never stored and the source is sampled
//!   once, so the result is as sharp as one warp. Label images of the
//!   target's and V's quads (`paint`, by row spans) give k and j.
//! * **Runs along rows** (`runs`, ours; the thesis warps pixel by pixel).
//!   In the full case the map is evaluated row by row in runs of pixels with
//!   the same target quad k and V quad j (j painted from V's quads moved
//!   into the target division, and checked at each run's ends), exactly at
//!   the runs' ends and at most `runs::RUN_STEP` px apart, quadratic in
//!   between.
//! * **An adaptive mesh** (`mesh`) for the reduced division, whose fade
//!   needs the target's (u, v) at every pixel. The map is smooth inside each
//!   pair of quads and continuous across their edges, so it is evaluated
//!   exactly only at nodes: a 16 px grid over R1, and in each cell the edge
//!   midpoints and the centre. When these five lie within [`MAP_TOL`] (¼ px;
//!   ½ px for 4 px cells, whose quarters' pixels all lie within a pixel of an
//!   exact node) of the bilinear interpolation of the cell's corners, each
//!   quarter is filled by interpolating its own four exact nodes; otherwise
//!   the cell is split, down to 2 px cells whose pixels are all nodes. In
//!   cells whose points of V come near V's teeth quads, r is interpolated
//!   and the choice between photo and frame, the frame's position and the
//!   lip fade are exact at each pixel. The cell test is a heuristic (a kink
//!   between check points could escape it); the tests compare both
//!   rasterisers with the exact map (`ComposeParams::exact_map`) on synthetic
//!   scenes (`tests/compose_mesh.rs`, `tests/compose_synthetic.rs`). Every
//!   path samples with the same four-channel fixed-point sampler (positions
//!   to 1/256 px, within one level of a float bilinear sample, whole pixels
//!   exact), so they differ from the exact map only in positions.
//! * **V in photo coordinates, relative to the first frame**
//!   ([`crate::scaling::relative_points`]): V's mouth is the photo's moved as
//!   the video's moved since its first frame (head drift removed), so at the
//!   first frame the output is the photo and a still video keeps it still.
//! * **No seam by construction.** V keeps the photo's nose line and cheek
//!   lines ([`crate::quads::mouth_quads_in_outline`]) and, like the scaling
//!   division, has an apron below the chin row down to a row of points that
//!   the photo, V and the target share ([`crate::quads::mouth_apron`],
//!   [`crate::quads::ScalingPoints::set_apron`]). The composed map is then
//!   the identity all along the edge of the pasted region, however far the
//!   mouth opens and the chin drops.
//! * **Teeth.** Quads 5–8 blend the frame's inner mouth over the photo's own
//!   (stretched) one with a weight that rises from 0 to 1 as the video's inner
//!   opening 2.3.y − 2.2.y grows past its first-frame value by
//!   `teeth_ramp` thesis pixels: a mouth at rest keeps the photo's lips, an
//!   open one shows the video's teeth and tongue. Within a pixel of the lips
//!   the video's pixels fade out, which anti-aliases the lip edge.
//! * **Region** (`region`). The target scaling division (reduced by
//!   Eq. 4.17 when the mouth is narrow) bounds what may be pasted; in the
//!   full case Alg. 4.3 cuts it at the face contour found in the edges
//!   (Alg. 3.3, threshold t) of the composed image, and Alg. 4.4 smooths that
//!   cut: below the moved jaw the photo's own neck and hair show, not a
//!   stretched copy.
//! * **Feathering.** §4.4.4 is about the seam along the region's boundary;
//!   we paste with an alpha that rises from 0 at the boundary to 1 at
//!   `feather_px` inside (6 thesis pixels, at least 3 px, by default). The
//!   division's own edge is seamless, so the feather only matters where
//!   Alg. 4.3 cut the region: it softens the cut at the contour and the steps
//!   between columns where the contour was and was not found. In the reduced
//!   case the skin quads around the box are also faded towards their outer
//!   edge (Alg. 4.2 step 1.6.2's alpha blending). Everything outside
//!   [`ComposeInfo::region`] is the photo, bit for bit.
//! * **Shape points** ([`Compositor::compose_shaped`]). The frame's points
//!   say where its inner mouth is sampled; separate shape points (the same
//!   26 points with the head's motion removed, in the reference frame's
//!   coordinates) may drive V's shape, the scaling and the teeth weight, so a
//!   head that turns or tilts in the video does not reshape the photo's mouth.
//!
//! The compositor works in a window around the photo's mouth fixed at
//! [`Compositor::new`] (the mouth division's bounding box grown by half a
//! mouth width, and 1.5 widths below for the moving chin) and allocates only
//! there, once; `compose` allocates nothing. Only R1, the target division's
//! bounding box, is composed; edges (Alg. 3.3) are found only from the first
//! row Alg. 4.3 scans, and the feather's distances are small integers.
//! [`Compositor::compose_to`] writes into a [`Canvas`] that keeps the last
//! frame and restores only the last region from the photo, instead of
//! copying the whole photo each frame.

use crate::bilinear::Coeffs;
use crate::edges::{Rect, DEFAULT_EDGE_THRESHOLD};
use crate::error::CoreError;
use crate::frame::RgbaView;
use crate::mouth_region::DEFAULT_H_EDGE;
use crate::points::{pixel_scale, MouthPoints, Pt, P};
use crate::quads::{mouth_outline, mouth_quads, well_formed, ScalingPoints, N_MOUTH_APRON, N_MOUTH_QUADS, TEETH};
use crate::scaling::{MouthScale, REDUCE_BELOW};

mod map;
mod mesh;
mod one_frame;
mod paint;
mod region;
mod runs;

use map::Node;
pub use mesh::MAP_TOL;
use mesh::{shared_width, MAP_CELL};

/// V's quads: the 27 of §4.1.1 and the apron below them.
const N_V: usize = N_MOUTH_QUADS + N_MOUTH_APRON;

/// How far below 2.1 (in photo mouth widths) the divisions' chin row is moved,
/// on top of §4.4.1's 5 px.
pub const CHIN_MARGIN: f32 = 0.1;

/// Smallest mouth width (8.3.x − 8.4.x) accepted in the photo and the first frame, in pixels.
pub const MIN_MOUTH_PX: f32 = 8.0;

/// A frame whose mouth is narrower than this fraction of the first frame's is refused.
pub const MIN_FRAME_MOUTH_FRACTION: f32 = 0.2;

/// Tunable parameters of the composition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComposeParams {
    /// Threshold `t` of Alg. 3.3 for the edge image B of Alg. 4.3 (§3.5.2: 100; §5.1 also 190).
    pub edge_threshold: f32,
    /// `H_edge` of Alg. 4.3 (§5.1: 2 and 5).
    pub h_edge: usize,
    /// `k` of Alg. 4.4 in pixels; 0 = 3 thesis pixels scaled to the photo.
    pub smooth_k: usize,
    /// Width of the feathered boundary in photo pixels; 0 or less = 6 thesis pixels (at least 3).
    pub feather_px: f32,
    /// Alg. 4.2 step 1.6: below this ratio of mouth widths the reduced division is used (0.85).
    pub reduce_below: f32,
    /// Cut the region at the face contour (Alg. 4.3–4.4) in the full case.
    pub extract: bool,
    /// Thesis pixels of extra inner opening over which the teeth fade from the photo's to the video's.
    pub teeth_ramp: f32,
    /// Evaluate the composed map exactly at every pixel (the reference the
    /// runs and the adaptive mesh are tested against; several times slower).
    pub exact_map: bool,
}

impl Default for ComposeParams {
    fn default() -> Self {
        ComposeParams {
            edge_threshold: DEFAULT_EDGE_THRESHOLD,
            h_edge: DEFAULT_H_EDGE,
            smooth_k: 0,
            feather_px: 0.0,
            reduce_below: REDUCE_BELOW,
            extract: true,
            teeth_ramp: 3.0,
            exact_map: false,
        }
    }
}

impl ComposeParams {
    fn check(&self) -> Result<(), CoreError> {
        let bad = |m: &str| Err(CoreError::Parameter(m.to_string()));
        if !(self.edge_threshold.is_finite() && self.edge_threshold >= 0.0) {
            return bad("the edge threshold t must be a number ≥ 0");
        }
        if self.h_edge > 1000 || self.smooth_k > 1000 {
            return bad("H_edge and k must be at most 1000 pixels");
        }
        if !self.feather_px.is_finite() || self.feather_px > 1000.0 {
            return bad("the feather width must be a number of pixels ≤ 1000");
        }
        if !(self.reduce_below.is_finite() && (0.0..=2.0).contains(&self.reduce_below)) {
            return bad("the reduced-division ratio must lie in [0, 2]");
        }
        if !(self.teeth_ramp.is_finite() && self.teeth_ramp >= 0.0) {
            return bad("the teeth ramp must be a number ≥ 0");
        }
        Ok(())
    }
}

/// What one composition did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComposeInfo {
    /// Bounding box (photo pixels, end exclusive) of the pixels that were
    /// pasted; outside it the output is the photo. Empty when nothing was pasted.
    pub region: Rect,
    /// Number of pixels written with a non-zero alpha.
    pub pasted: usize,
    /// The scaling of this frame (Eq. 4.18–4.21), clamped, in photo pixels.
    pub scale: MouthScale,
    /// Weight of the video's pixels in the teeth quads, 0–1.
    pub teeth_weight: f32,
}

const EMPTY: Rect = Rect { x0: 0, y0: 0, x1: 0, y1: 0 };

static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(1);

/// A photo-sized RGBA talking frame kept between frames by
/// [`Compositor::compose_to`]: outside the last frame's region it is the photo.
#[derive(Clone, Debug)]
pub struct Canvas {
    data: Vec<u8>,
    dirty: Rect,
    owner: u64,
}

impl Canvas {
    /// The frame's RGBA.
    pub fn data(&self) -> &[u8] {
        &self.data
    }

    /// The rectangle (photo pixels) outside which the canvas is the photo.
    pub fn dirty(&self) -> Rect {
        self.dirty
    }
}

/// Composes talking frames for one photo and one video model.
pub struct Compositor {
    photo: Vec<u8>,
    pw: usize,
    ph: usize,
    photo_pts: MouthPoints,
    first_pts: MouthPoints,
    params: ComposeParams,
    /// Photo pixels per thesis pixel.
    ps: f32,
    /// Sources of the non-teeth quads: the photo's 27 quads.
    photo_quads: [Coeffs; N_MOUTH_QUADS],
    photo_sp: ScalingPoints,
    /// Working window in photo coordinates.
    win: Rect,
    /// V″ over the window (RGBA), the photo where nothing was composed.
    vbuf: Vec<u8>,
    /// Quad j + 1 of V's division at each window pixel, 0 for none (painted for the mesh only).
    label: Vec<u8>,
    /// The target scaling quad k + 1 that covers the window pixel (0: none).
    inside: Vec<u8>,
    /// V's quad j + 1 whose image Q′j covers the window pixel (see [`runs`]).
    qlabel: Vec<u8>,
    /// The coarsest nodes of the composed map over R1 (see [`mesh`]).
    grid: Vec<Node>,
    /// Edge-midpoint nodes at even window pixels, shared by neighbouring
    /// cells: (frame stamp, node); an entry is valid when its stamp is `stamp`.
    shared: Vec<(u32, Node)>,
    stamp: u32,
    /// Identifies this compositor's canvases.
    id: u64,
    /// Fade of the reduced division per window pixel.
    fade: Vec<f32>,
    edges: Vec<u8>,
    bprime: Vec<u8>,
    keep: Vec<u8>,
    dist: Vec<u16>,
    alpha: Vec<f32>,
    /// R1 of the previous frame (window coordinates), to restore `vbuf`.
    last_r1: Option<Rect>,
    /// Whether `bprime` holds the last frame's Alg. 4.3 result.
    extracted: bool,
    stats: MapStats,
}

/// How the last frame's composed map was evaluated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct MapStats {
    /// Exact evaluations at nodes.
    pub nodes: usize,
    /// Pixels written from an exact node.
    pub exact: usize,
    /// Pixels whose photo position was interpolated.
    pub interpolated: usize,
    /// Pixels near V's teeth: r interpolated, the rest exact.
    pub teeth: usize,
}

fn check_view(what: &'static str, v: &RgbaView) -> Result<(), CoreError> {
    RgbaView::new(what, v.data, v.width, v.height).map(|_| ())
}

fn check_points(what: &str, m: &MouthPoints, min_mw0: f32) -> Result<(), CoreError> {
    if let Some(i) = m.0.iter().position(|p| !p.is_finite()) {
        return Err(CoreError::Points(format!("{what}: point {} is not a finite number", crate::points::NAMES[i])));
    }
    let mw0 = m.mw0();
    if mw0 < min_mw0 {
        return Err(CoreError::Points(format!(
            "{what}: the mouth is {mw0:.1} px wide (8.4 to 8.3); at least {min_mw0:.1} px are needed, with 8.4 left of 8.3"
        )));
    }
    Ok(())
}

impl Compositor {
    /// Copies the photo once and sizes every buffer. `photo_points` are the
    /// photo's 26 points, `first_frame_points` those of the video's first frame.
    ///
    /// # Errors
    /// [`CoreError::BufferSize`] or [`CoreError::ImageSize`] for a bad photo,
    /// [`CoreError::Parameter`] for parameters out of range, [`CoreError::Points`] for points that
    /// are not finite, a mouth narrower than [`MIN_MOUTH_PX`] or mouth points outside the photo.
    pub fn new(
        photo: RgbaView,
        photo_points: &MouthPoints,
        first_frame_points: &MouthPoints,
        params: ComposeParams,
    ) -> Result<Compositor, CoreError> {
        check_view("photo", &photo)?;
        params.check()?;
        check_points("photo", photo_points, MIN_MOUTH_PX)?;
        check_points("first video frame", first_frame_points, MIN_MOUTH_PX)?;
        let mut p = well_formed(photo_points);
        // The divisions' chin row sits below the chin's contour and the shadow
        // under it, so that they move down together with the chin (Alg. 4.2);
        // the apron below absorbs the motion. 2.1 is only used for that row.
        p[P::P2_1].y += CHIN_MARGIN * p.mw0();
        let f0 = well_formed(first_frame_points);
        let (pw, ph) = (photo.width, photo.height);
        let mw = p.mw0();
        let photo_sp = ScalingPoints::from_points(&p);
        // The window: the divisions' bounding box, grown for the moving box and chin.
        let mut b = (f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
        let mut add = |q: Pt| {
            b = (b.0.min(q.x), b.1.min(q.y), b.2.max(q.x), b.3.max(q.y));
        };
        mouth_outline(&p).iter().for_each(|&q| add(q));
        photo_sp.quads().iter().flat_map(|q| q.0).for_each(&mut add);
        let clip = |v: f32, hi: usize| {
            if v.is_nan() {
                0
            } else {
                v.clamp(0.0, hi as f32) as usize
            }
        };
        let win = Rect {
            x0: clip((b.0 - 0.5 * mw).floor(), pw),
            y0: clip((b.1 - 0.5 * mw).floor(), ph),
            x1: clip((b.2 + 0.5 * mw).ceil() + 1.0, pw),
            y1: clip((b.3 + 1.5 * mw).ceil() + 1.0, ph),
        };
        if win.width() < 2 || win.height() < 2 {
            return Err(CoreError::Points("photo: the mouth points lie outside the photo".into()));
        }
        let n = win.width() * win.height();
        let mut vbuf = vec![0u8; n * 4];
        for y in 0..win.height() {
            let src = ((win.y0 + y) * pw + win.x0) * 4;
            vbuf[y * win.width() * 4..(y + 1) * win.width() * 4]
                .copy_from_slice(&photo.data[src..src + win.width() * 4]);
        }
        let pq = mouth_quads(&p);
        Ok(Compositor {
            photo: photo.data.to_vec(),
            pw,
            ph,
            photo_pts: p,
            first_pts: f0,
            params,
            ps: pixel_scale(&p),
            photo_quads: pq.map(|q| q.coeffs()),
            photo_sp,
            win,
            vbuf,
            label: vec![0; n],
            inside: vec![0; n],
            qlabel: vec![0; n],
            grid: Vec::with_capacity((win.width() / MAP_CELL + 2) * (win.height() / MAP_CELL + 2)),
            shared: vec![(0, Node::default()); shared_width(win) * (win.height() / 2 + MAP_CELL)],
            stamp: 0,
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            fade: vec![1.0; n],
            edges: Vec::with_capacity(n),
            bprime: Vec::with_capacity(n),
            keep: Vec::with_capacity(n),
            dist: Vec::with_capacity(n),
            alpha: Vec::with_capacity(n),
            last_r1: None,
            extracted: false,
            stats: MapStats::default(),
        })
    }

    /// Width and height of the photo in pixels.
    pub fn photo_size(&self) -> (usize, usize) {
        (self.pw, self.ph)
    }

    /// The working window (photo coordinates) outside which nothing is ever pasted.
    pub fn window(&self) -> Rect {
        self.win
    }

    /// How the last frame's composed map was evaluated.
    pub fn last_map_stats(&self) -> MapStats {
        self.stats
    }

    /// The parameters given to [`Compositor::new`].
    pub fn params(&self) -> &ComposeParams {
        &self.params
    }

    /// R1 of the last composed frame in photo coordinates.
    fn last_rect(&self) -> Option<Rect> {
        self.last_r1.map(|r| Rect {
            x0: r.x0 + self.win.x0,
            y0: r.y0 + self.win.y0,
            x1: r.x1 + self.win.x0,
            y1: r.y1 + self.win.y0,
        })
    }

    /// The last frame's pasting alpha over R1 (photo coordinates, row-major
    /// over the returned rectangle), for display and tests.
    pub fn last_alpha(&self) -> Option<(Rect, &[f32])> {
        let r = self.last_rect()?;
        (self.alpha.len() == r.width() * r.height()).then_some((r, &self.alpha[..]))
    }

    /// The last frame's B′ of Alg. 4.3 ([`crate::mouth_region::BLACK`], `WHITE`,
    /// `BLUE`) over R1, when the extraction ran (full division only).
    pub fn last_extraction(&self) -> Option<(Rect, &[u8])> {
        let r = self.last_rect()?;
        (self.extracted && self.bprime.len() == r.width() * r.height()).then_some((r, &self.bprime[..]))
    }

    /// Writes the talking frame for `frame` (with its 26 points) into `out`,
    /// a photo-sized RGBA buffer. On `Err` for bad points `out` holds the photo.
    /// The same as [`Compositor::compose_shaped`] with the frame's points as shape points.
    ///
    /// # Errors
    /// As [`Compositor::compose_shaped`].
    pub fn compose(
        &mut self,
        frame: RgbaView,
        frame_points: &MouthPoints,
        out: &mut [u8],
    ) -> Result<ComposeInfo, CoreError> {
        self.compose_shaped(frame, frame_points, frame_points, out)
    }

    /// Writes the talking frame into `out` (photo-sized RGBA; the whole
    /// photo is copied in first). `frame_points` (image coordinates) say
    /// where the teeth and inner mouth are sampled in `frame`;
    /// `shape_points` drive V's mouth shape (§4.4.1), the scaling (Alg. 4.2)
    /// and the teeth weight. With a tracker that removes the head's motion,
    /// `shape_points` are the frame's points in the reference frame's head
    /// coordinates, so a head that turns or tilts does not reshape the mouth.
    ///
    /// # Errors
    /// [`CoreError::BufferSize`] when `out` is not photo-sized; [`CoreError::BufferSize`] or
    /// [`CoreError::ImageSize`] for a bad frame; [`CoreError::Points`] for points that are not
    /// finite or a mouth narrower than [`MIN_FRAME_MOUTH_FRACTION`] of the first frame's. `out`
    /// then holds the photo.
    pub fn compose_shaped(
        &mut self,
        frame: RgbaView,
        frame_points: &MouthPoints,
        shape_points: &MouthPoints,
        out: &mut [u8],
    ) -> Result<ComposeInfo, CoreError> {
        let expected = self.pw * self.ph * 4;
        if out.len() != expected {
            return Err(CoreError::BufferSize { what: "output frame", expected, actual: out.len() });
        }
        out.copy_from_slice(&self.photo);
        self.compose_region(frame, frame_points, shape_points, out)
    }

    /// The rows `[y0, y1)` of a video frame `frame_height` rows high that
    /// composing with `frame_points` may read: the frame is sampled only in
    /// its teeth quads (the inner mouth, §4.4.1), so a caller that copies
    /// frames into a reused buffer need only copy these rows (the others are
    /// never looked at; the result is the same whatever they hold). Empty
    /// for points that compose would refuse.
    pub fn frame_rows(&self, frame_points: &MouthPoints, frame_height: usize) -> (usize, usize) {
        if frame_points.0.iter().any(|p| !p.is_finite()) {
            return (0, 0);
        }
        let q = mouth_quads(&well_formed(frame_points));
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for q in &q[TEETH] {
            let (_, y0, _, y1) = q.bounds();
            lo = lo.min(y0);
            hi = hi.max(y1);
        }
        if !(lo.is_finite() && hi.is_finite()) {
            return (0, 0);
        }
        // A bilinear sample at y reads rows ⌊y⌋ and ⌊y⌋ + 1; a row of margin each side.
        let y0 = (lo.floor() - 1.0).clamp(0.0, frame_height as f32) as usize;
        let y1 = (hi.floor() + 3.0).clamp(0.0, frame_height as f32) as usize;
        (y0.min(y1), y1)
    }

    /// A photo-sized canvas holding the photo, for [`Compositor::compose_to`].
    pub fn canvas(&self) -> Canvas {
        Canvas { data: self.photo.clone(), dirty: EMPTY, owner: self.id }
    }

    /// [`Compositor::compose_shaped`] into a canvas that keeps the last
    /// frame: only the last frame's region is restored from the photo before
    /// the new region is written, instead of copying the whole photo. A canvas
    /// of another compositor is first reset to this photo. Outside
    /// [`ComposeInfo::region`] the canvas is the photo, bit for bit; on `Err`
    /// it is the photo.
    ///
    /// # Errors
    /// As [`Compositor::compose_shaped`] (except for `out`'s size); the canvas then holds the
    /// photo.
    pub fn compose_to(
        &mut self,
        frame: RgbaView,
        frame_points: &MouthPoints,
        shape_points: &MouthPoints,
        canvas: &mut Canvas,
    ) -> Result<ComposeInfo, CoreError> {
        if canvas.owner != self.id || canvas.data.len() != self.photo.len() {
            canvas.data.clear();
            canvas.data.extend_from_slice(&self.photo);
            canvas.owner = self.id;
        } else {
            let r = canvas.dirty;
            for y in r.y0..r.y1.min(self.ph) {
                let a = (y * self.pw + r.x0) * 4;
                let b = (y * self.pw + r.x1.min(self.pw)) * 4;
                if a < b {
                    canvas.data[a..b].copy_from_slice(&self.photo[a..b]);
                }
            }
        }
        canvas.dirty = EMPTY;
        let info = self.compose_region(frame, frame_points, shape_points, &mut canvas.data)?;
        canvas.dirty = info.region;
        Ok(info)
    }

    /// Copies the photo back into `vbuf` over `r` (window coordinates).
    fn restore(&mut self, r: Rect) {
        let ww = self.win.width();
        for y in r.y0..r.y1 {
            let src = ((self.win.y0 + y) * self.pw + self.win.x0 + r.x0) * 4;
            let dst = (y * ww + r.x0) * 4;
            let n = r.width() * 4;
            self.vbuf[dst..dst + n].copy_from_slice(&self.photo[src..src + n]);
        }
    }
}
