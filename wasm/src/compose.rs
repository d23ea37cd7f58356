//! Creation of one talking frame (thesis §4.4, Fig. 4.14): the photo with its
//! mouth re-shaped after one frame of the video model.
//!
//! The thesis's chain is: warp the photo's 27 quads to the frame's mouth
//! shape, giving the virtual-mouth image V (§4.4.1; the teeth quads 5–8
//! take the frame's pixels); warp V back into the photo with the mouth box
//! scaled by the video's relative change (Alg. 4.2); extract the mouth
//! region (Alg. 4.3), fill its gaps and smooth its boundary (Alg. 4.4); paste
//! it (§4.4.5). We follow it with these choices (see also [`crate::scaling`]
//! and [`crate::quads`]):
//!
//! * **One resampling.** The two warps are composed per destination pixel:
//!   a pixel q of the output lies in scaling quad k of the target division
//!   (Alg. 4.2 step 1.4) at (u, v); the same (u, v) in V's scaling quad k
//!   gives a point r of V; r lies in V's mouth quad j at (u′, v′); the same
//!   (u′, v′) in the photo's quad j (or, for teeth, the frame's quad j) is
//!   sampled bilinearly. V is never stored and the source is sampled once,
//!   so the result is as sharp as one warp. Label images of the target's and
//!   V's quads (painted each frame by row spans) give k and j.
//! * **Runs along rows** ([`runs`], ours; the thesis warps pixel by pixel).
//!   In the full case the map is evaluated row by row in runs of pixels with
//!   the same target quad k and V quad j (j painted from V's quads moved
//!   into the target division, and checked at each run's ends), exactly at
//!   the runs' ends and at most 16 px apart, quadratic in between. On the
//!   bench's inputs (below) 46.7 dB worst, 55.8 dB mean against the exact
//!   map, and 0.90–0.91 against 1.13–1.15 ms a frame for the mesh (wasm
//!   SIMD in Node, interleaved; issue 5, session 8; with the faster region
//!   and feather of [`mouth_region`] and the SIMD span sampler
//!   [`crate::warp::sample_span_fixed`], 0.68–0.69 ms). The synthetic scenes:
//!   50.9–77.7 dB on the drawn face, 30–57 dB on noise, whose low end is Alg. 4.3
//!   finding another contour on noise (without it: 36–56 dB; the mesh 39–85).
//! * **An adaptive mesh** for the reduced division (whose fade needs the
//!   target's (u, v) at every pixel), and the default before the runs.
//!   The map q → source position is smooth inside each pair
//!   of quads and continuous across their edges, so it is evaluated exactly
//!   only at nodes: a 16 px grid over R1, and in each cell the edge
//!   midpoints and the centre. When these five lie within [`MAP_TOL`]
//!   (¼ px; ½ px for 4 px cells, whose quarters' pixels all lie within a
//!   pixel of an exact node) of the bilinear interpolation of the cell's corners, each
//!   quarter of the cell is filled by interpolating its own four exact
//!   nodes; otherwise the cell is split, down to 2 px cells whose pixels are
//!   all nodes. Only what must be per pixel stays per pixel: in cells whose
//!   points of V come near V's teeth quads, r is interpolated (the checks
//!   then apply to r) and the choice between photo and frame, the
//!   frame's position and the lip fade are exact at each pixel (where the
//!   photo position passes the check as well, pixels whose r is clear of
//!   the teeth quads' box take it interpolated: 2,737 → 2,547 exact teeth
//!   pixels a frame on the bench's inputs, ≈ 2 % faster in wasm). The cell test
//!   is a heuristic (a kink between check points could escape it); the
//!   tests compare the mesh with the exact map (`ComposeParams::exact_map`)
//!   on the synthetic scenes: 54–88 dB on a drawn face (≥ 45 asserted) and
//!   30–84 dB on pure noise (≥ 30), where every 0.1 px shows; on the bench's
//!   inputs (woman-frontal driven by 59 frames of d10,
//!   `examples/compose_real.rs`) 47.6 dB on the worst frame, 58 dB on
//!   average. Every path samples with the same four-channel fixed-point
//!   sampler (positions to 1/256 px, within one level of a float bilinear
//!   sample, whole pixels exact), so the mesh differs from the exact map
//!   only in positions. The nodes' Newton steps start from the mean of
//!   their neighbours' solutions. Where the time goes (native, those
//!   inputs, about 0.94 ms a frame): three quarters in the map, mostly exact
//!   nodes; V's 31 quads cut R1 into pieces of about 20 px, so most 16 px
//!   cells straddle a kink of the map and split down to 4 or 2 px. Tried
//!   on those inputs and slower (issue 5, session 4; native probe):
//!   filling such cells pair of quads by pair, each pair's map extended
//!   past its quads' edges (V's quads are far from parallelograms, so the
//!   extensions bend by more than ¼ px within 2–4 px and few cells pass:
//!   1.27 against 1.09 ms); an exact scan along rows that follows both
//!   Newton solutions from pixel to pixel (87 dB, but about 90 ns a pixel:
//!   1.75 ms); exact every 4 px along rows, interpolated between (2.2 ms,
//!   46 dB); interpolating the photo position in the cells near the teeth
//!   where r is clear of the teeth quads (about 150 pixels a frame, no gain);
//!   a forward raster (each of V's quads cut into a 2×2–4×4 grid in its own
//!   (u′, v′), mapped forwards through V's scaling division to the output,
//!   cells split on a centre check and cut along the scaling quads' edges,
//!   drawn as triangles; fold cells of non-convex quads and uncovered pixels
//!   exact): 59.5 dB worst without Alg. 4.3 against the mesh's 54.4, but
//!   1.05–1.15 against 1.08 ms: the kinks and the quads' curvature keep the
//!   triangles at about 8 px each (≈ 1,900 a frame, ≈ 4,700 nodes), and a
//!   triangle's set-up costs as much as the pixels it fills. Tried in
//!   session 5, all slower or no faster: a table of V's source positions at
//!   every pixel of V's division, read bilinearly at r, with the mesh on r
//!   alone (V's division with its apron is ≈ 50,000 pixels: 0.5 ms to fill
//!   by per-pixel Newton; 1.42 ms, 35 dB worst); the ½ px rule for 8 px
//!   cells too (36.5 dB worst: a thin quad hides between nodes 4 px apart);
//!   a per-quad warm start for V's lookups; filling teeth cells that lie in
//!   one quad from interpolated photo and frame positions and weights (no
//!   such cell on these inputs: the teeth quads are thin); a colour
//!   tolerance (¼ px where the photo is steep, up to 1 px where its largest
//!   gradient near a cell's nodes is small: 15 % fewer nodes, 2 % faster);
//!   an 8-lane 16-bit sampler written for auto-vectorisation (bit-exact, 7 %
//!   slower natively and in wasm than the packed 32-bit one). The floor of
//!   this design on those inputs: with every cell interpolated (323 nodes,
//!   35 dB) a frame takes 0.68 ms, of which ≈ 0.29 ms are the labels, the
//!   region, the feather and the paste, ≈ 0.19 ms the ≈ 2,700 pixels near
//!   the teeth (exact per pixel) and ≈ 0.2 ms the ≈ 13,000 interpolated ones.
//!   Measured in session 6 (wasm SIMD in Node, function names kept): the
//!   interpolated pixels' samples are only ≈ 0.05 of the 1.2 ms (the fills'
//!   cost is their set-up: most are 2 × 2 quarters of 4 px cells); per
//!   frame 300–460 cells of 4 px pass and 70–100 fail (12 nodes each),
//!   100–140 of 8 px and ≈ 55 of 16 px fail. Teeth boxes per quad instead
//!   of their union: 2,737 → 2,693 teeth pixels (not kept). A per-pixel
//!   closed-form inverse of both stages (no mesh): ≈ 9 ns per inverse but
//!   ≥ 30 ns a pixel natively for the two stages, no faster than the mesh.
//!   Session 7 (bench/results/issue5-compose7.md): one bilinear warp per
//!   quad of V mapped forwards through the scaling division, 29.9 dB worst
//!   (1.55 ms natively when cut finely enough for 45 dB); those quads as run
//!   labels for the exact map, 44 dB, 0.85 ms wasm, but 26 dB on noise.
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
//! * **Region.** The target scaling division (reduced by Eq. 4.17 when the
//!   mouth is narrow) bounds what may be pasted; in the full case Alg. 4.3
//!   cuts it at the face contour found in the edges (Alg. 3.3, threshold t)
//!   of the composed image, and Alg. 4.4 smooths that cut: below the moved
//!   jaw the photo's own neck and hair show, not a stretched copy.
//! * **Feathering.** §4.4.4 is about the seam along the region's boundary;
//!   we paste with an alpha that rises from 0 at the boundary to 1 at
//!   `feather_px` inside (6 thesis pixels, at least 3 px, by default). The
//!   division's own edge is seamless, so the feather only matters where
//!   Alg. 4.3 cut the region: it softens the cut at the contour and the
//!   steps between columns where the contour was and was not found. In the reduced case the skin quads
//!   around the box are also faded towards their outer edge (Alg. 4.2 step
//!   1.6.2's alpha blending). Everything outside [`ComposeInfo::region`] is
//!   the photo, bit for bit.
//!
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

use crate::bilinear::{Coeffs, Quad};
use crate::edges::{edge_binary_from, Rect, DEFAULT_EDGE_THRESHOLD};
use crate::error::CoreError;
use crate::frame::RgbaView;
use crate::mouth_region::{self, DEFAULT_H_EDGE};
use crate::points::{pixel_scale, MouthPoints, Pt, P};
use crate::quads::{
    self, mouth_apron, mouth_outline, mouth_quads, mouth_quads_in_outline, well_formed, ScalingPoints, N_MOUTH_APRON,
    N_MOUTH_QUADS, N_SCALING_QUADS, TEETH,
};
use crate::scaling::{clamp_scale, inner_gap, mouth_scale, relative_points, target_points, MouthScale, REDUCE_BELOW};
use crate::warp::{sample_bilinear_u8, DstQuad};

mod runs;

/// V's quads: the 27 of §4.1.1 and the apron below them.
const N_V: usize = N_MOUTH_QUADS + N_MOUTH_APRON;

/// Width in photo pixels of the fade between the video's inner mouth and the lips.
const TEETH_EDGE_PX: f32 = 1.0;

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
    /// adaptive mesh is tested against; about 5× slower).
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
    /// The coarsest nodes of the composed map over R1 (see [`Raster`]).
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

/// How the last frame's composed map was evaluated (see [`Raster`]).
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

    /// The last frame's B′ of Alg. 4.3 ([`mouth_region::BLACK`], `WHITE`,
    /// `BLUE`) over R1, when the extraction ran (full division only).
    pub fn last_extraction(&self) -> Option<(Rect, &[u8])> {
        let r = self.last_rect()?;
        (self.extracted && self.bprime.len() == r.width() * r.height()).then_some((r, &self.bprime[..]))
    }

    /// Writes the talking frame for `frame` (with its 26 points) into `out`,
    /// a photo-sized RGBA buffer. On `Err` for bad points `out` holds the photo.
    /// The same as [`Compositor::compose_shaped`] with the frame's points as shape points.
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

    /// The work of one frame; `out` is the photo wherever this frame pastes
    /// nothing, and only pixels of the returned region are written.
    fn compose_region(
        &mut self,
        frame: RgbaView,
        frame_points: &MouthPoints,
        shape_points: &MouthPoints,
        out: &mut [u8],
    ) -> Result<ComposeInfo, CoreError> {
        check_view("video frame", &frame)?;
        let min = (MIN_FRAME_MOUTH_FRACTION * self.first_pts.mw0()).max(2.0);
        check_points("video frame", frame_points, min)?;
        if !std::ptr::eq(frame_points, shape_points) {
            check_points("video frame (shape points)", shape_points, min)?;
        }

        let p = self.photo_pts;
        // Where the frame's inner mouth is (sampling) and what shape the mouth has.
        let f = well_formed(frame_points);
        let sh = if std::ptr::eq(frame_points, shape_points) { f } else { well_formed(shape_points) };
        let vt = relative_points(&p, &self.first_pts, &sh);
        let raw = mouth_scale(&p, &self.first_pts, &sh, self.params.reduce_below);
        let photo_sp = if raw.reduced { self.photo_sp.reduced(&p) } else { self.photo_sp };
        let scale = clamp_scale(raw, &photo_sp);
        let mut tgt = target_points(&photo_sp, &scale);
        // V's scaling division: the photo's ring (V keeps the photo's nose
        // line and cheek lines) around V's mouth box and chin row.
        let mut src_sp = ScalingPoints::from_points(&vt).with_ring_of(&self.photo_sp);
        if scale.reduced {
            src_sp = src_sp.reduced(&vt);
        }
        // The aprons' bottom row: one photo position for the target, V and
        // the photo, below every chin row (see `quads`).
        let mw = p.mw0();
        let apron_y = (self.photo_sp.chin_row_bottom() + 0.5 * mw)
            .max(tgt.chin_row_bottom() + 0.25 * mw)
            .max(src_sp.chin_row_bottom() + 0.25 * mw)
            .min(self.win.y1 as f32 - 1.0);
        if !scale.reduced {
            tgt.set_apron(apron_y);
            src_sp.set_apron(apron_y);
        }
        // Teeth weight from the growth of the video's inner opening, in photo pixels.
        let s_photo = p.mw0() / self.first_pts.mw0();
        let grow = s_photo * (inner_gap(&sh) - inner_gap(&self.first_pts));
        let ramp = self.params.teeth_ramp * self.ps;
        let teeth_weight = if ramp > 0.0 {
            (grow / ramp).clamp(0.0, 1.0)
        } else if grow > 0.0 {
            1.0
        } else {
            0.0
        };
        let teeth_weight = if teeth_weight.is_finite() { teeth_weight } else { 0.0 };

        // V's division (photo coordinates) and its label image.
        let mut vq = [Quad::default(); N_V];
        vq[..N_MOUTH_QUADS].copy_from_slice(&mouth_quads_in_outline(&vt, &p));
        vq[N_MOUTH_QUADS..].copy_from_slice(&mouth_apron(&vt, &p, apron_y));
        let vdst: [DstQuad; N_V] = vq.map(|q| DstQuad::new(&q));
        let mut photo_quads = [Coeffs::default(); N_V];
        photo_quads[..N_MOUTH_QUADS].copy_from_slice(&self.photo_quads);
        for (c, q) in photo_quads[N_MOUTH_QUADS..].iter_mut().zip(mouth_apron(&p, &p, apron_y).iter()) {
            *c = q.coeffs();
        }
        let mut frame_quads = [Coeffs::default(); N_V];
        frame_quads[..N_MOUTH_QUADS].copy_from_slice(&mouth_quads(&f).map(|q| q.coeffs()));
        let (ww, wh) = (self.win.width(), self.win.height());
        // The run raster (see `runs`) finds V's quads without this image.
        let use_runs = !self.params.exact_map && !scale.reduced;
        if !use_runs {
            self.label.fill(0);
            for (j, q) in vq.iter().enumerate() {
                if let Some(r) = local_rect(q, &self.win) {
                    paint(&mut self.label, ww, self.win, &vdst[j], r, j as u8 + 1, false);
                }
            }
        }

        // The target division and R1 (window coordinates).
        let tq = tgt.quads();
        let sq = src_sp.quads();
        let mut r1: Option<Rect> = None;
        for (k, q) in tq.iter().enumerate() {
            if tgt.is_active(k) {
                if let Some(r) = local_rect(q, &self.win) {
                    r1 = Some(match r1 {
                        None => r,
                        Some(a) => {
                            Rect { x0: a.x0.min(r.x0), y0: a.y0.min(r.y0), x1: a.x1.max(r.x1), y1: a.y1.max(r.y1) }
                        }
                    });
                }
            }
        }
        let info0 = ComposeInfo { region: EMPTY, pasted: 0, scale, teeth_weight };
        // Restore V″ from the photo where the previous frame wrote.
        if let Some(last) = self.last_r1.take() {
            self.restore(last);
        }
        let Some(r1) = r1 else {
            self.extracted = false;
            return Ok(info0);
        };
        self.last_r1 = Some(r1);

        // Which target quad covers each pixel of R1 (the first one wins).
        let tdst: [DstQuad; N_SCALING_QUADS] = tq.map(|q| DstQuad::new(&q));
        let scoef: [Coeffs; N_SCALING_QUADS] = sq.map(|q| q.coeffs());
        for y in r1.y0..r1.y1 {
            self.inside[y * ww + r1.x0..y * ww + r1.x1].fill(0);
        }
        for k in 0..N_SCALING_QUADS {
            if tgt.is_active(k) {
                if let Some(r) = local_rect(&tq[k], &self.win) {
                    paint(&mut self.inside, ww, self.win, &tdst[k], r, k as u8 + 1, true);
                }
            }
        }

        // Compose V″ over R1 (see `Raster`).
        // (The mesh's: the runs know which of their pixels are teeth.)
        let teeth_box = (teeth_weight > 0.0 && !use_runs).then(|| {
            let mut b = (f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
            for q in &vq[TEETH] {
                let (x0, y0, x1, y1) = q.bounds();
                b = (b.0.min(x0), b.1.min(y0), b.2.max(x1), b.3.max(y1));
            }
            let m = TEETH_BOX_MARGIN;
            (b.0 - m, b.1 - m, b.2 + m, b.3 + m)
        });
        {
            let Compositor {
                ref photo,
                pw,
                ph,
                win,
                ref mut vbuf,
                ref mut fade,
                ref inside,
                ref mut qlabel,
                ref label,
                ref mut grid,
                ref mut shared,
                ref mut stamp,
                params,
                ..
            } = *self;
            let map = Map {
                win,
                tag: inside,
                tdst: &tdst,
                scoef: &scoef,
                reduced: scale.reduced,
                teeth_box,
                src: Sources {
                    photo: RgbaView { data: photo, width: pw, height: ph },
                    frame,
                    label: if use_runs { &[] } else { label },
                    win,
                    vdst: &vdst,
                    photo_quads: &photo_quads,
                    frame_quads: &frame_quads,
                    teeth_weight,
                },
            };
            *stamp = stamp.wrapping_add(1);
            if *stamp == 0 {
                shared.iter_mut().for_each(|e| e.0 = 0);
                *stamp = 1;
            }
            let mut stats = MapStats::default();
            if use_runs {
                // Q′: V's quads moved into the target division (see `runs`).
                let active: [bool; N_SCALING_QUADS] = std::array::from_fn(|k| tgt.is_active(k));
                let sdst: [DstQuad; N_SCALING_QUADS] = sq.map(|q| DstQuad::new(&q));
                let q = runs::target_images(&vq, &sdst, &tq, &active);
                for y in r1.y0..r1.y1 {
                    qlabel[y * ww + r1.x0..y * ww + r1.x1].fill(0);
                }
                for (j, q) in q.iter().enumerate() {
                    if let Some(r) = local_rect(q, &win) {
                        let r =
                            Rect { x0: r.x0.max(r1.x0), y0: r.y0.max(r1.y0), x1: r.x1.min(r1.x1), y1: r.y1.min(r1.y1) };
                        if r.x0 < r.x1 && r.y0 < r.y1 {
                            paint(qlabel, ww, win, &DstQuad::new(q), r, j as u8 + 1, false);
                        }
                    }
                }
                let runs = runs::Runs { map: &map, qlabel, r1 };
                runs.raster(vbuf, &mut stats);
            } else {
                let mut ras =
                    Raster { map: &map, shared, stamp: *stamp, sw: shared_width(win), stats, vbuf, fade, ww, r1 };
                ras.mesh(params.exact_map, grid);
                stats = ras.stats;
            }
            self.stats = stats;
        }
        // The region: Alg. 4.3–4.4 in the full case, the division itself otherwise.
        let (w1, h1) = (r1.width(), r1.height());
        let extract = self.params.extract && !scale.reduced;
        self.extracted = extract;
        if extract {
            let view = RgbaView { data: &self.vbuf, width: ww, height: wh };
            let margin = 2.0 * self.ps;
            let (bx0, by0, bx1, by1) = box_bounds(&tq);
            let ox = (self.win.x0 + r1.x0) as f32;
            let oy = (self.win.y0 + r1.y0) as f32;
            let r2 = Rect::from_corners_clipped(bx0 - ox, by0 - oy, bx1 - ox, by1 - oy, margin, w1, h1);
            let corner_y = (p[P::P8_4].y + p[P::P8_3].y) * 0.5 - oy;
            let side_start = if corner_y.is_finite() { corner_y.clamp(0.0, h1 as f32) as usize } else { 0 };
            // Alg. 4.3's scans start below R2 and at the corners' row: no edges are needed above.
            let first_row = if r2.height() > 0 && r2.width() > 0 { side_start.min(r2.y1) } else { side_start };
            edge_binary_from(&view, r1, self.params.edge_threshold, r1.y0 + first_row, &mut self.edges);
            mouth_region::extract(&mut self.edges, w1, h1, r2, side_start, self.params.h_edge, &mut self.bprime);
            let k =
                if self.params.smooth_k > 0 { self.params.smooth_k } else { (3.0 * self.ps).round().max(1.0) as usize };
            mouth_region::fill_and_smooth(&self.bprime, w1, h1, k, &mut self.keep);
            for (y, krow) in self.keep.chunks_exact_mut(w1.max(1)).take(h1).enumerate() {
                let row = (y + r1.y0) * ww + r1.x0;
                for (k, &t) in krow.iter_mut().zip(&self.inside[row..row + w1]) {
                    *k &= (t != 0) as u8;
                }
            }
        } else {
            self.keep.clear();
            for y in 0..h1 {
                let row = (y + r1.y0) * ww + r1.x0;
                self.keep.extend(self.inside[row..row + w1].iter().map(|&t| (t != 0) as u8));
            }
        }
        let fw = if self.params.feather_px > 0.0 { self.params.feather_px } else { (6.0 * self.ps).max(3.0) };
        mouth_region::feather(&self.keep, w1, h1, fw, &mut self.dist, &mut self.alpha);

        // Paste.
        let mut region = Rect { x0: usize::MAX, y0: usize::MAX, x1: 0, y1: 0 };
        let mut pasted = 0;
        for y in 0..h1 {
            let wy = y + r1.y0;
            let gy = wy + self.win.y0;
            let gx0 = r1.x0 + self.win.x0;
            let orow = &mut out[(gy * self.pw + gx0) * 4..(gy * self.pw + gx0 + w1) * 4];
            let vrow = &self.vbuf[(wy * ww + r1.x0) * 4..(wy * ww + r1.x0 + w1) * 4];
            let arow = &self.alpha[y * w1..(y + 1) * w1];
            let frow = &self.fade[wy * ww + r1.x0..wy * ww + r1.x0 + w1];
            let (mut first, mut last) = (usize::MAX, 0);
            let alpha_at = |x: usize| arow[x] * if scale.reduced { frow[x] } else { 1.0 };
            let mut x = 0;
            while x < w1 {
                let a = alpha_at(x);
                if a.is_nan() || a <= 0.0 {
                    x += 1;
                    continue;
                }
                first = first.min(x);
                if a >= 1.0 {
                    // A run of opaque pixels: one copy.
                    let start = x;
                    x += 1;
                    while x < w1 && alpha_at(x) >= 1.0 {
                        x += 1;
                    }
                    orow[start * 4..x * 4].copy_from_slice(&vrow[start * 4..x * 4]);
                    pasted += x - start;
                    last = x - 1;
                    continue;
                }
                let (o, n) = (&mut orow[x * 4..x * 4 + 4], &vrow[x * 4..x * 4 + 4]);
                for ch in 0..4 {
                    let old = o[ch] as f32;
                    o[ch] = (old + (n[ch] as f32 - old) * a + 0.5).clamp(0.0, 255.0) as u8;
                }
                pasted += 1;
                last = x;
                x += 1;
            }
            if first != usize::MAX {
                region.x0 = region.x0.min(gx0 + first);
                region.x1 = region.x1.max(gx0 + last + 1);
                region.y0 = region.y0.min(gy);
                region.y1 = region.y1.max(gy + 1);
            }
        }
        if pasted == 0 {
            region = info0.region;
        }
        Ok(ComposeInfo { region, pasted, ..info0 })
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

/// The quad (+ 1, 0 for none) and (u, v) of the previous lookup in V, the
/// starting point of the next one's Newton step.
#[derive(Clone, Copy, Default, Debug)]
struct LastHit {
    quad: u8,
    uv: (f32, f32),
}

/// The composed map at one pixel centre, exactly: the target quad, the
/// point r of V, the photo position `s`, and for the teeth the frame
/// position `f` and the frame's weight `w` (0 elsewhere).
#[derive(Clone, Copy, Debug, Default)]
struct Node {
    /// Target scaling quad + 1 (0: outside the division; then r = s = the pixel).
    k: u8,
    /// Whether r lies in one of V's teeth quads.
    teeth: bool,
    r: (f32, f32),
    s: (f32, f32),
    f: (f32, f32),
    w: f32,
    fade: f32,
    /// (u, v) in the target quad and V's lookup, the start of a neighbour's Newton step.
    uv: (f32, f32),
    hit: LastHit,
}

/// What V's point r takes its colour from: (quad, (u, v)) or nothing (the photo at r).
type Place = ((f32, f32), (f32, f32), f32);

/// Where the colour of a point r of V comes from.
struct Sources<'a> {
    photo: RgbaView<'a>,
    frame: RgbaView<'a>,
    /// V's label image; empty when not painted (then [`Sources::locate`] tests the quads).
    label: &'a [u8],
    win: Rect,
    vdst: &'a [DstQuad; N_V],
    photo_quads: &'a [Coeffs; N_V],
    frame_quads: &'a [Coeffs; N_V],
    teeth_weight: f32,
}

impl Sources<'_> {
    /// The label of the window pixel nearest (x, y): `label_at(x.round(), y.round())`
    /// without `round` (a library call in wasm and on baseline x86-64).
    #[inline]
    fn label_near(&self, x: f32, y: f32) -> usize {
        self.label_at(x + 0.5, y + 0.5)
    }

    #[inline]
    fn label_at(&self, x: f32, y: f32) -> usize {
        let (lx, ly) = (x - self.win.x0 as f32, y - self.win.y0 as f32);
        if !(lx >= 0.0 && ly >= 0.0) {
            return 0;
        }
        // Truncation is the floor here.
        let (lx, ly) = (lx as usize, ly as usize);
        if lx >= self.win.width() || ly >= self.win.height() {
            return 0;
        }
        self.label[ly * self.win.width() + lx] as usize
    }

    /// V's quad and (u, v) at (x, y), `None` outside V's division. `guess`
    /// is a nearby lookup's result (the start of the Newton step).
    #[inline]
    fn locate(&self, x: f32, y: f32, guess: LastHit, predicted: bool) -> Option<(usize, (f32, f32))> {
        if self.label.is_empty() {
            // No label image: the guess's quad, then every quad.
            let g = (guess.quad as usize).checked_sub(1).filter(|&j| j < N_V);
            return g
                .into_iter()
                .chain((0..N_V).filter(|&j| Some(j) != g))
                .find_map(|j| self.vdst[j].hit(x, y).map(|uv| (j, uv)));
        }
        let mut found = None;
        let l = self.label_near(x, y);
        if l > 0 {
            let guess = (guess.quad as usize == l).then_some(guess.uv);
            found = self.vdst[l - 1].hit_near_from(x, y, guess, predicted).map(|uv| (l - 1, uv));
        }
        if found.is_none() {
            let mut first = if l > 0 { Some(l - 1) } else { None };
            for (dx, dy) in [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)] {
                let m = self.label_at(x.floor() + dx, y.floor() + dy);
                if m == 0 || m == l {
                    continue;
                }
                first.get_or_insert(m - 1);
                if let Some(uv) = self.vdst[m - 1].hit(x, y) {
                    found = Some((m - 1, uv));
                    break;
                }
            }
            if found.is_none() {
                if let Some(j) = first {
                    let (u, v) = self.vdst[j].inv.map(x, y);
                    found = Some((j, (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0))));
                }
            }
        }
        found
    }

    /// §4.4.1 at V's point (x, y): the photo position, the frame position and
    /// the frame's weight (the warp of the photo's quad j, the frame's for
    /// teeth, onto V's quad j; the photo itself outside V's division), and
    /// this lookup's result for the next one's guess.
    #[inline]
    fn at(&self, x: f32, y: f32, guess: LastHit) -> (LastHit, Place) {
        self.at_from(x, y, guess, false)
    }

    /// [`Sources::at`]; `predicted`: the guess is an interpolation of nearby lookups.
    #[inline]
    fn at_from(&self, x: f32, y: f32, guess: LastHit, predicted: bool) -> (LastHit, Place) {
        if !(x.is_finite() && y.is_finite()) {
            return (LastHit::default(), ((0.0, 0.0), (0.0, 0.0), 0.0));
        }
        let Some((j, (u, v))) = self.locate(x, y, guess, predicted) else {
            return (LastHit::default(), ((x, y), (x, y), 0.0));
        };
        let hit = LastHit { quad: j as u8 + 1, uv: (u, v) };
        (hit, self.place(j, u as f64, v as f64))
    }

    /// §4.4.1 at (u, v) of V's quad j: the photo position, the frame position and the frame's weight.
    #[inline]
    fn place(&self, j: usize, u: f64, v: f64) -> Place {
        let Some(pq) = self.photo_quads.get(j) else {
            return ((0.0, 0.0), (0.0, 0.0), 0.0);
        };
        let (sx, sy) = pq.eval(u, v);
        let s = (sx as f32, sy as f32);
        if TEETH.contains(&j) && self.teeth_weight > 0.0 {
            // Teeth quads run from the upper lip (v = 0) to the lower lip
            // (v = 1); within a pixel of either the video's inner mouth fades
            // into the photo's, which anti-aliases the lip edge.
            let k = self.vdst[j].inv.coeffs();
            let (tvx, tvy) = (k.a * u + k.c, k.e * u + k.g);
            // min(v, 1 − v), at least 0 (0 for NaN), by comparisons: `f64::min` is a library call in wasm.
            let m = if v < 1.0 - v { v } else { 1.0 - v };
            let edge_px = if m > 0.0 { m } else { 0.0 } * (tvx * tvx + tvy * tvy).sqrt();
            let w = self.teeth_weight * (edge_px as f32 / TEETH_EDGE_PX).clamp(0.0, 1.0);
            let (fx, fy) = self.frame_quads[j].eval(u, v);
            return (s, (fx as f32, fy as f32), w);
        }
        (s, s, 0.0)
    }

    /// The colour for photo position `s`, frame position `f` and frame weight `w`.
    #[inline]
    fn shade(&self, s: (f32, f32), f: (f32, f32), w: f32) -> [u8; 4] {
        if !(w > 0.0) {
            return sample(&self.photo, s);
        }
        let fc = sample(&self.frame, f);
        if w >= 1.0 {
            return fc;
        }
        let pc = sample(&self.photo, s);
        [0, 1, 2, 3].map(|c| {
            let (p, q) = (pc[c] as f32, fc[c] as f32);
            (p + (q - p) * w + 0.5).clamp(0.0, 255.0) as u8
        })
    }
}

/// Bilinear sample at `p`: the four-channel fixed-point sampler where the
/// 2×2 block lies inside `img` (as in the interpolated cells), the clamping one elsewhere.
#[inline(always)]
fn sample(img: &RgbaView, p: (f32, f32)) -> [u8; 4] {
    let (pw, ph) = (img.width as f32 - 1.0, img.height as f32 - 1.0);
    if p.0 >= 0.0 && p.1 >= 0.0 && p.0 < pw && p.1 < ph {
        crate::warp::sample_inner_u32(img.data, img.width, p.0, p.1).to_le_bytes()
    } else {
        sample_bilinear_u8(img, p.0, p.1)
    }
}

/// Spacing in pixels of the coarsest nodes of the composed map.
const MAP_CELL: usize = 16;

/// Largest deviation (px, in either coordinate) of an exact node from the
/// interpolation of its cell's corners for the cell to be interpolated.
pub const MAP_TOL: f32 = 0.25;

/// Margin (px) around V's teeth quads within which cells take the per-pixel
/// teeth path.
const TEETH_BOX_MARGIN: f32 = 1.5;

/// The geometry of one frame's composed map (target → V → photo or frame).
struct Map<'a> {
    win: Rect,
    /// Target quad + 1 per window pixel.
    tag: &'a [u8],
    tdst: &'a [DstQuad; N_SCALING_QUADS],
    scoef: &'a [Coeffs; N_SCALING_QUADS],
    reduced: bool,
    /// V's teeth quads' bounds, grown; `None` when the frame's pixels are not used.
    teeth_box: Option<(f32, f32, f32, f32)>,
    src: Sources<'a>,
}

impl Map<'_> {
    #[inline]
    fn tag_at(&self, x: i32, y: i32) -> usize {
        let (ww, wh) = (self.win.width() as i32, self.win.height() as i32);
        if x < 0 || y < 0 || x >= ww || y >= wh {
            return 0;
        }
        self.tag[(y * ww + x) as usize] as usize
    }

    /// The exact composed map at window pixel (x, y); `near` is a nearby
    /// node, whose solutions start the Newton steps.
    fn node(&self, x: i32, y: i32, near: &Node) -> Node {
        self.node_from(x, y, near, false)
    }

    /// [`Map::node`]; `predicted`: `near` holds an interpolation of nearby
    /// nodes' solutions (see [`predict`]), from which one Newton step is tried first.
    fn node_from(&self, x: i32, y: i32, near: &Node, predicted: bool) -> Node {
        let gx = (x + self.win.x0 as i32) as f32;
        let gy = (y + self.win.y0 as i32) as f32;
        let k = self.tag_at(x, y);
        if k == 0 {
            return Node { r: (gx, gy), s: (gx, gy), f: (gx, gy), ..Node::default() };
        }
        let d = &self.tdst[k - 1];
        let (u, v) = if near.k as usize == k && d.inv.is_regular() {
            let (u0, v0) = near.uv;
            predicted
                .then(|| d.inv.refine1(u0, v0, gx, gy))
                .flatten()
                .or_else(|| d.inv.refine(u0, v0, gx, gy))
                .unwrap_or_else(|| d.inv.map(gx, gy))
        } else {
            d.inv.map(gx, gy)
        };
        let (rx, ry) = self.scoef[k - 1].eval(u as f64, v as f64);
        let (rx, ry) = (rx as f32, ry as f32);
        let fade = if self.reduced { smoothstep(quads::scaling_fade(k - 1, u, v)) } else { 1.0 };
        let (hit, (s, f, w)) = self.src.at_from(rx, ry, near.hit, predicted);
        Node {
            uv: (u, v),
            hit,
            k: k as u8,
            teeth: hit.quad > 0 && TEETH.contains(&(hit.quad as usize - 1)),
            r: (rx, ry),
            s,
            f,
            w,
            fade,
        }
    }
}

/// A start for the Newton steps of the node midway between `a` and `b`:
/// `a` with the mean of their (u, v) where both lie in the same quads.
#[inline]
fn predict(a: &Node, b: &Node) -> Node {
    let mid = |p: (f32, f32), q: (f32, f32)| ((p.0 + q.0) * 0.5, (p.1 + q.1) * 0.5);
    let mut p = *a;
    if a.k == b.k {
        p.uv = mid(a.uv, b.uv);
    }
    if a.hit.quad == b.hit.quad {
        p.hit.uv = mid(a.hit.uv, b.hit.uv);
    }
    p
}

/// Rasterises the composed map into V″ by an adaptive mesh (see the module
/// doc): a cell whose five new nodes (edge midpoints and centre, exact) lie
/// within [`MAP_TOL`] of the interpolation of its corners is filled by
/// interpolating its four quarters; near V's teeth only r is interpolated and
/// the rest is exact per pixel; other cells are split.
struct Raster<'m, 'a> {
    map: &'m Map<'a>,
    stats: MapStats,
    vbuf: &'m mut [u8],
    fade: &'m mut [f32],
    ww: usize,
    r1: Rect,
    shared: &'m mut [(u32, Node)],
    stamp: u32,
    /// Row length of `shared`.
    sw: usize,
}

#[inline]
fn dev(a: (f32, f32), b: (f32, f32), c: (f32, f32)) -> f32 {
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

/// The larger of `a` and `b`, keeping `a` when `b` is NaN (a comparison:
/// `f32::max` is a library call in wasm).
#[inline(always)]
fn fmax(a: f32, b: f32) -> f32 {
    if b > a {
        b
    } else {
        a
    }
}

/// The smaller of `a` and `b`, keeping `a` when `b` is NaN.
#[inline(always)]
fn fmin(a: f32, b: f32) -> f32 {
    if b < a {
        b
    } else {
        a
    }
}

#[inline]
fn lerp2(a: (f32, f32), b: (f32, f32), t: f32) -> (f32, f32) {
    (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t)
}

/// `v` in 16.16 fixed point, rounded half away from zero (as `round`, which
/// is a library call in wasm).
#[inline(always)]
fn to_fixed(v: f32) -> i32 {
    let t = v as f64 * 65536.0;
    (t + 0.5f64.copysign(t)) as i32
}

/// [`crate::warp::sample_inner_u32`] at a position in 16.16 fixed point (rounded to
/// 1/256 px as there); 0 outside `data`.
#[inline(always)]
fn sample_fixed(data: &[u8], w: usize, x: i32, y: i32) -> u32 {
    let (xi, yi) = ((x >> 16) as usize, (y >> 16) as usize);
    let fx = (((x & 0xFFFF) + 128) >> 8) as u32;
    let fy = (((y & 0xFFFF) + 128) >> 8) as u32;
    crate::warp::sample_u32_at(data, w, xi, yi, fx, fy)
}

/// Row length of [`Compositor::shared`] for the window `win`.
fn shared_width(win: Rect) -> usize {
    win.width() / 2 + MAP_CELL
}

impl Raster<'_, '_> {
    /// V″ over R1: exactly at every pixel with `exact`, else by the adaptive
    /// mesh from a [`MAP_CELL`] grid of nodes (kept in `grid`).
    fn mesh(&mut self, exact: bool, grid: &mut Vec<Node>) {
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
    fn shared_node(&mut self, x: i32, y: i32, near: &Node) -> Node {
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
    fn store(&mut self, i: usize, c: [u8; 4]) {
        if let Some(o) = self.vbuf.get_mut(i * 4..i * 4 + 4) {
            o.copy_from_slice(&c);
        }
    }

    /// Writes the exact node `n` at window pixel (x, y).
    #[inline]
    fn put(&mut self, x: i32, y: i32, n: &Node) {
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
    fn any_inside(&self, cx: i32, cy: i32, g: i32) -> bool {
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
    fn cell(&mut self, cx: i32, cy: i32, g: i32, c: &[Node; 4]) {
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
        // apart a thin quad can hide, as relaxing them showed: 36.5 dB.)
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
    fn fill(&mut self, cx: i32, cy: i32, h: i32, n: &[Node; 4], teeth: bool, photo_ok: bool) {
        let r = self.r1;
        let (x0, x1) = (cx.max(r.x0 as i32), (cx + h).min(r.x1 as i32));
        let (y0, y1) = (cy.max(r.y0 as i32), (cy + h).min(r.y1 as i32));
        // A quarter of the grid's last column or row can lie wholly past R1
        // (and past the window's last pixel): nothing to fill.
        if x0 >= x1 || y0 >= y1 {
            return;
        }
        let inv = 1.0 / h as f32;
        let reduced = self.map.reduced;
        if h == 2 && !teeth {
            // A 2 × 2 quarter: its corner node and three midpoints, without a row set-up each.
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
            return;
        }
        let mut row_guess = n[0].hit;
        for y in y0..y1 {
            let ty = (y - cy) as f32 * inv;
            let row = y as usize * self.ww;
            let (fl, fr) = (n[0].fade + (n[2].fade - n[0].fade) * ty, n[1].fade + (n[3].fade - n[1].fade) * ty);
            let df = (fr - fl) * inv;
            if !teeth {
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
            } else {
                let l = lerp2(n[0].r, n[2].r, ty);
                let rr = lerp2(n[1].r, n[3].r, ty);
                let (dx, dy) = ((rr.0 - l.0) * inv, (rr.1 - l.1) * inv);
                let (ls, rs) = (lerp2(n[0].s, n[2].s, ty), lerp2(n[1].s, n[3].s, ty));
                let (sdx, sdy) = ((rs.0 - ls.0) * inv, (rs.1 - ls.1) * inv);
                // The box r must be clear of to take the interpolated photo position.
                let clear = self.map.teeth_box.filter(|_| photo_ok);
                // Each row's first lookup starts from the row above's.
                let mut guess = row_guess;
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
                        row_guess = hit;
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
    }
}

/// Paints `tag` over the window pixels of `r` that lie in `d` (the first
/// tag painted wins with `first_wins`, the last otherwise). A regular quad's
/// rows are its edge test's spans, untested; a convex one's are tested at
/// the two pixels at each end; other quads pixel by pixel.
fn paint(img: &mut [u8], ww: usize, win: Rect, d: &DstQuad, r: Rect, tag: u8, first_wins: bool) {
    let sure = d.inv.is_regular();
    // A collapsed quad (a triangle) or another convex polygon: rows are spans too.
    let convex = !sure && weakly_convex(&d.quad);
    for y in r.y0..r.y1 {
        let gy = (y + win.y0) as f32;
        let (x0, x1) = if convex {
            let (lo, hi) = convex_row_span(&d.quad, gy);
            span_of(lo, hi, 1.0, win.x0, r)
        } else if sure {
            // The edge test's own span (`DstQuad::row_span`, the same
            // inequalities solved for x): no pixel of it needs a test.
            match d.row_span(gy) {
                Some((lo, hi)) => span_of(lo, hi, 0.0, win.x0, r),
                None => (r.x0, r.x0),
            }
        } else {
            (r.x0, r.x1)
        };
        let row = &mut img[y * ww..(y + 1) * ww];
        // Inner pixels of a span need no test: set them by slices.
        let (m0, m1) = if sure {
            (x0, x1)
        } else if convex {
            ((x0 + 2).min(x1), x1.saturating_sub(2).max(x0 + 2).min(x1))
        } else {
            (x1, x1)
        };
        for x in (x0..m0).chain(m1..x1) {
            if !d.covers((x + win.x0) as f32, gy) {
                continue;
            }
            if first_wins && row[x] != 0 {
                continue;
            }
            row[x] = tag;
        }
        if let Some(mid) = row.get_mut(m0..m1) {
            if first_wins {
                for c in mid.iter_mut() {
                    *c = if *c != 0 { *c } else { tag };
                }
            } else {
                mid.fill(tag);
            }
        }
    }
}

/// Whether every vertex of `q` lies on the inner side of every edge of
/// non-zero length (a convex quad, possibly with repeated vertices), with a
/// clear area.
fn weakly_convex(q: &Quad) -> bool {
    let area = q.signed_area2();
    if !(area.abs() > 1e-3) {
        return false;
    }
    let sign = area.signum();
    let p = &q.0;
    (0..4).all(|i| {
        let (a, b) = (p[i], p[(i + 1) % 4]);
        let (ex, ey) = (b.x - a.x, b.y - a.y);
        ex.abs() + ey.abs() < 1e-6 || p.iter().all(|v| sign * (ex * (v.y - a.y) - ey * (v.x - a.x)) >= -1e-3)
    })
}

/// The x-interval of row `y` inside the convex polygon `q` (empty when lo > hi).
fn convex_row_span(q: &Quad, y: f32) -> (f32, f32) {
    let sign = q.signed_area2().signum();
    let p = &q.0;
    let (mut lo, mut hi) = (f32::NEG_INFINITY, f32::INFINITY);
    for i in 0..4 {
        let (a, b) = (p[i], p[(i + 1) % 4]);
        let (ex, ey) = (b.x - a.x, b.y - a.y);
        if ex.abs() + ey.abs() < 1e-6 {
            continue;
        }
        // Inside: sign·(ex·(y − a.y) − ey·(x − a.x)) ≥ 0, i.e. c − dd·x ≥ 0.
        let dd = sign * ey;
        let c = sign * (ex * (y - a.y) + ey * a.x);
        if dd > 1e-9 {
            hi = fmin(hi, c / dd);
        } else if dd < -1e-9 {
            lo = fmax(lo, c / dd);
        } else if c < 0.0 {
            return (1.0, 0.0);
        }
    }
    (lo, hi)
}

/// Window columns of `r` whose centres lie in the photo x-interval [lo, hi]
/// grown by `margin` pixels on each side.
fn span_of(lo: f32, hi: f32, margin: f32, win_x0: usize, r: Rect) -> (usize, usize) {
    if lo.is_nan() || hi.is_nan() || lo > hi {
        return (r.x0, r.x0);
    }
    let lo = (lo - win_x0 as f32 - margin).ceil();
    let hi = (hi - win_x0 as f32 + margin).floor() + 1.0;
    let clip = |v: f32| {
        if v.is_nan() {
            r.x0
        } else {
            fmin(fmax(v, r.x0 as f32), r.x1 as f32) as usize
        }
    };
    let (a, b) = (clip(lo), clip(hi));
    (a, b.max(a))
}

#[inline]
fn smoothstep(t: f32) -> f32 {
    let t = t.clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The pixels of `q` within the window, in window coordinates.
fn local_rect(q: &Quad, win: &Rect) -> Option<Rect> {
    let (x0, y0, x1, y1) = q.bounds();
    if !(x0.is_finite() && y0.is_finite() && x1.is_finite() && y1.is_finite()) {
        return None;
    }
    let clip = |v: f32, lo: usize, hi: usize| (v.clamp(lo as f32, hi as f32) as usize).clamp(lo, hi) - lo;
    let r = Rect {
        x0: clip((x0 - 1e-3).ceil(), win.x0, win.x1),
        y0: clip((y0 - 1e-3).ceil(), win.y0, win.y1),
        x1: clip((x1 + 1e-3).floor() + 1.0, win.x0, win.x1),
        y1: clip((y1 + 1e-3).floor() + 1.0, win.y0, win.y1),
    };
    (r.width() > 0 && r.height() > 0).then_some(r)
}

/// Bounds of the mouth box DEBA ∪ EFCB of a scaling division.
fn box_bounds(q: &[Quad; N_SCALING_QUADS]) -> (f32, f32, f32, f32) {
    let (a, b) = (q[quads::DEBA].bounds(), q[quads::EFCB].bounds());
    (a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3))
}
