//! The work of one frame (thesis §4.4, Fig. 4.14): the frame's divisions,
//! their label images, the composed map over R1, then the region and the
//! paste ([`super::region`]).

use super::map::{Map, Sources};
use super::mesh::{shared_width, Raster, TEETH_BOX_MARGIN};
use super::paint::{local_rect, paint};
use super::{check_points, check_view, runs, ComposeInfo, Compositor, MapStats, EMPTY, MIN_FRAME_MOUTH_FRACTION, N_V};
use crate::bilinear::{Coeffs, Quad};
use crate::edges::Rect;
use crate::error::CoreError;
use crate::frame::RgbaView;
use crate::points::MouthPoints;
use crate::quads::{
    mouth_apron, mouth_quads, mouth_quads_in_outline, well_formed, ScalingPoints, N_MOUTH_QUADS, N_SCALING_QUADS, TEETH,
};
use crate::scaling::{clamp_scale, inner_gap, mouth_scale, relative_points, target_points, MouthScale};
use crate::warp::DstQuad;

/// One frame's divisions in photo coordinates: the target scaling division
/// (Alg. 4.2), V's scaling division and V's quads (§4.4.1), with the sources
/// of V's quads in the photo and the frame.
pub(super) struct Divisions {
    /// The scaling of this frame (Eq. 4.18–4.21), clamped.
    pub(super) scale: MouthScale,
    /// The target scaling division.
    pub(super) tgt: ScalingPoints,
    /// V's scaling division.
    pub(super) src_sp: ScalingPoints,
    /// Weight of the video's pixels in the teeth quads, 0–1.
    pub(super) teeth_weight: f32,
    /// V's quads: the 27 of §4.1.1 and the apron below them.
    pub(super) vq: [Quad; N_V],
    pub(super) vdst: [DstQuad; N_V],
    /// The photo's quads (the sources of V's non-teeth quads).
    pub(super) photo_quads: [Coeffs; N_V],
    /// The frame's quads (the sources of V's teeth quads).
    pub(super) frame_quads: [Coeffs; N_V],
}

impl Compositor {
    /// The work of one frame; `out` is the photo wherever this frame pastes
    /// nothing, and only pixels of the returned region are written.
    pub(super) fn compose_region(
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

        // Where the frame's inner mouth is (sampling) and what shape the mouth has.
        let f = well_formed(frame_points);
        let sh = if std::ptr::eq(frame_points, shape_points) { f } else { well_formed(shape_points) };
        let d = self.divisions(&f, &sh);
        let ww = self.win.width();
        // The run raster (see `runs`) finds V's quads without this image.
        let use_runs = !self.params.exact_map && !d.scale.reduced;
        if !use_runs {
            self.label.fill(0);
            for (j, q) in d.vq.iter().enumerate() {
                if let Some(r) = local_rect(q, &self.win) {
                    paint(&mut self.label, ww, self.win, &d.vdst[j], r, j as u8 + 1, false);
                }
            }
        }

        // The target division and R1 (window coordinates).
        let tq = d.tgt.quads();
        let r1 = self.r1_of(&d.tgt, &tq);
        let info0 = ComposeInfo { region: EMPTY, pasted: 0, scale: d.scale, teeth_weight: d.teeth_weight };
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
        for y in r1.y0..r1.y1 {
            self.inside[y * ww + r1.x0..y * ww + r1.x1].fill(0);
        }
        for k in 0..N_SCALING_QUADS {
            if d.tgt.is_active(k) {
                if let Some(r) = local_rect(&tq[k], &self.win) {
                    paint(&mut self.inside, ww, self.win, &tdst[k], r, k as u8 + 1, true);
                }
            }
        }
        self.stats = self.compose_map(frame, &d, &tq, &tdst, r1, use_runs);
        self.region_alpha(r1, &tq, d.scale.reduced);
        let (region, pasted) = self.paste(out, r1, d.scale.reduced);
        let region = if pasted == 0 { info0.region } else { region };
        Ok(ComposeInfo { region, pasted, ..info0 })
    }

    /// The frame's divisions from its points `f` (where the inner mouth is
    /// sampled) and its shape points `sh` (what shape the mouth has).
    fn divisions(&self, f: &MouthPoints, sh: &MouthPoints) -> Divisions {
        let p = self.photo_pts;
        let vt = relative_points(&p, &self.first_pts, sh);
        let raw = mouth_scale(&p, &self.first_pts, sh, self.params.reduce_below);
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
        let grow = s_photo * (inner_gap(sh) - inner_gap(&self.first_pts));
        let ramp = self.params.teeth_ramp * self.ps;
        let teeth_weight = if ramp > 0.0 {
            (grow / ramp).clamp(0.0, 1.0)
        } else if grow > 0.0 {
            1.0
        } else {
            0.0
        };
        let teeth_weight = if teeth_weight.is_finite() { teeth_weight } else { 0.0 };

        // V's division (photo coordinates).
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
        frame_quads[..N_MOUTH_QUADS].copy_from_slice(&mouth_quads(f).map(|q| q.coeffs()));
        Divisions { scale, tgt, src_sp, teeth_weight, vq, vdst, photo_quads, frame_quads }
    }

    /// R1 (window coordinates): the bounding box of the target division's
    /// active quads within the window; `None` when none reaches into it.
    fn r1_of(&self, tgt: &ScalingPoints, tq: &[Quad; N_SCALING_QUADS]) -> Option<Rect> {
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
        r1
    }

    /// Composes V″ over R1 into `vbuf` (and the reduced division's fade into
    /// `fade`): by the runs ([`runs`]) in the full case, by the mesh
    /// ([`Raster`]) otherwise. `tq` and `tdst` are the target division's quads.
    fn compose_map(
        &mut self,
        frame: RgbaView,
        d: &Divisions,
        tq: &[Quad; N_SCALING_QUADS],
        tdst: &[DstQuad; N_SCALING_QUADS],
        r1: Rect,
        use_runs: bool,
    ) -> MapStats {
        let ww = self.win.width();
        let sq = d.src_sp.quads();
        let scoef: [Coeffs; N_SCALING_QUADS] = sq.map(|q| q.coeffs());
        // (The mesh's: the runs know which of their pixels are teeth.)
        let teeth_box = (d.teeth_weight > 0.0 && !use_runs).then(|| {
            let mut b = (f32::INFINITY, f32::INFINITY, f32::NEG_INFINITY, f32::NEG_INFINITY);
            for q in &d.vq[TEETH] {
                let (x0, y0, x1, y1) = q.bounds();
                b = (b.0.min(x0), b.1.min(y0), b.2.max(x1), b.3.max(y1));
            }
            let m = TEETH_BOX_MARGIN;
            (b.0 - m, b.1 - m, b.2 + m, b.3 + m)
        });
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
            tdst,
            scoef: &scoef,
            reduced: d.scale.reduced,
            teeth_box,
            src: Sources {
                photo: RgbaView { data: photo, width: pw, height: ph },
                frame,
                label: if use_runs { &[] } else { label },
                win,
                vdst: &d.vdst,
                photo_quads: &d.photo_quads,
                frame_quads: &d.frame_quads,
                teeth_weight: d.teeth_weight,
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
            let active: [bool; N_SCALING_QUADS] = std::array::from_fn(|k| d.tgt.is_active(k));
            let sdst: [DstQuad; N_SCALING_QUADS] = sq.map(|q| DstQuad::new(&q));
            let q = runs::target_images(&d.vq, &sdst, tq, &active);
            for y in r1.y0..r1.y1 {
                qlabel[y * ww + r1.x0..y * ww + r1.x1].fill(0);
            }
            for (j, q) in q.iter().enumerate() {
                if let Some(r) = local_rect(q, &win) {
                    let r = Rect { x0: r.x0.max(r1.x0), y0: r.y0.max(r1.y0), x1: r.x1.min(r1.x1), y1: r.y1.min(r1.y1) };
                    if r.x0 < r.x1 && r.y0 < r.y1 {
                        paint(qlabel, ww, win, &DstQuad::new(q), r, j as u8 + 1, false);
                    }
                }
            }
            let runs = runs::Runs { map: &map, qlabel, r1 };
            runs.raster(vbuf, &mut stats);
        } else {
            let mut ras = Raster { map: &map, shared, stamp: *stamp, sw: shared_width(win), stats, vbuf, fade, ww, r1 };
            ras.mesh(params.exact_map, grid);
            stats = ras.stats;
        }
        stats
    }
}
