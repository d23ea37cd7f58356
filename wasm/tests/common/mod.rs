//! Shared helpers of the tracking tests: fixtures, streaming ffmpeg decoding,
//! reference points, error statistics.
#![allow(dead_code)]

use std::io::Read;
use std::path::PathBuf;
use std::process::{Child, Command, Stdio};

use talkface::head_motion::Similarity;
use talkface::points::{fill_from_partial, MouthPoints, Pt, P};

/// A moving head for synthetic clips: the similarity of frame `i` (identity at 0) about
/// `centre`, a nod-like rotation of up to `degrees`, a step towards and away from the camera
/// (scale 1 ± `scale`), a sway of up to `shift` px.
pub fn swaying_head(i: usize, centre: Pt, degrees: f32, scale: f32, shift: (f32, f32)) -> Similarity {
    let t = i as f32;
    let tau = std::f32::consts::TAU;
    let angle = degrees.to_radians() * (tau * t / 40.0).sin();
    let k = 1.0 + scale * (tau * t / 56.0).sin();
    let (dx, dy) = (shift.0 * (tau * t / 48.0).sin(), shift.1 * (tau * t / 36.0).sin());
    Similarity::about(centre, k, angle, dx, dy)
}

/// The fixtures folder (`$TALKFACE_FIXTURES`, else `<repo>/../shared/fixtures`), with ffmpeg to
/// decode its clips. Panics when either is missing: the tests that call it are `#[ignore]`d unless
/// asked for (`--include-ignored`; scripts/test.sh asks when the folder exists).
pub fn fixtures() -> PathBuf {
    let dir = std::env::var_os("TALKFACE_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures"));
    assert!(dir.is_dir(), "no fixtures folder at {}", dir.display());
    let ffmpeg = Command::new("ffmpeg")
        .arg("-version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    assert!(ffmpeg, "ffmpeg is not installed");
    dir
}

/// Frames of a video, decoded to RGBA by an ffmpeg child process and read
/// one at a time from its stdout.
pub struct Frames {
    child: Child,
    pub width: usize,
    pub height: usize,
    buf: Vec<u8>,
}

impl Frames {
    pub fn open(path: &std::path::Path, width: usize, height: usize) -> std::io::Result<Frames> {
        let child = Command::new("ffmpeg")
            .args(["-v", "error", "-i"])
            .arg(path)
            .args(["-f", "rawvideo", "-pix_fmt", "rgba", "-"])
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()?;
        Ok(Frames { child, width, height, buf: vec![0; width * height * 4] })
    }

    /// The next frame, or `None` at the end.
    pub fn next_frame(&mut self) -> Option<&[u8]> {
        let out = self.child.stdout.as_mut()?;
        out.read_exact(&mut self.buf).ok()?;
        Some(&self.buf)
    }
}

impl Drop for Frames {
    fn drop(&mut self) {
        // Our own child only, by its handle.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A clip's reference landmarks (`reference/{clip}.json`).
pub struct Reference {
    pub width: usize,
    pub height: usize,
    pub names: Vec<P>,
    /// Per frame: `None` when there is no face, else the named points.
    pub frames: Vec<Option<Vec<Pt>>>,
}

pub fn load_reference(path: &std::path::Path) -> Reference {
    let text = std::fs::read_to_string(path).expect("reference json");
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid json");
    let names: Vec<P> = v["points"]
        .as_array()
        .expect("points")
        .iter()
        .map(|n| P::from_name(n.as_str().expect("name")).expect("known point name"))
        .collect();
    let face = v["face"].as_array().expect("face");
    let frames = v["frames"]
        .as_array()
        .expect("frames")
        .iter()
        .enumerate()
        .map(|(i, f)| {
            if face.get(i).and_then(|x| x.as_f64()).unwrap_or(0.0) == 0.0 {
                return None;
            }
            let pts = f.as_array()?;
            Some(
                pts.iter()
                    .map(|p| {
                        Pt::new(p[0].as_f64().unwrap_or(f64::NAN) as f32, p[1].as_f64().unwrap_or(f64::NAN) as f32)
                    })
                    .collect(),
            )
        })
        .collect();
    Reference {
        width: v["width"].as_u64().expect("width") as usize,
        height: v["height"].as_u64().expect("height") as usize,
        names,
        frames,
    }
}

impl Reference {
    /// The 26 points of frame `i` filled from its named points.
    pub fn filled(&self, i: usize) -> Option<MouthPoints> {
        let f = self.frames.get(i)?.as_ref()?;
        let given: Vec<(P, Pt)> = self.names.iter().copied().zip(f.iter().copied()).collect();
        fill_from_partial(&given).ok()
    }
}

/// Mean, 95th percentile and max of a list of errors.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stats {
    pub mean: f32,
    pub p95: f32,
    pub max: f32,
    pub n: usize,
}

pub fn stats(errs: &mut [f32]) -> Stats {
    if errs.is_empty() {
        return Stats::default();
    }
    errs.sort_by(|a, b| a.partial_cmp(b).unwrap_or(std::cmp::Ordering::Equal));
    let n = errs.len();
    let mean = errs.iter().sum::<f32>() / n as f32;
    let p95 = errs[((n as f32 * 0.95).ceil() as usize).clamp(1, n) - 1];
    Stats { mean, p95, max: errs[n - 1], n }
}

/// A clip's rigid anchors per frame (`anchors` of the reference: nose tip and
/// the outer eye corners), `None` for frames without a face.
pub fn load_anchors(path: &std::path::Path) -> Vec<Option<Vec<Pt>>> {
    let text = std::fs::read_to_string(path).expect("reference file");
    let v: serde_json::Value = serde_json::from_str(&text).expect("valid json");
    let Some(frames) = v.get("anchors").and_then(|a| a.as_array()) else { return Vec::new() };
    frames
        .iter()
        .map(|f| {
            let pts: Option<Vec<Pt>> = f
                .as_array()?
                .iter()
                .map(|p| {
                    let p = p.as_array()?;
                    Some(Pt::new(p.first()?.as_f64()? as f32, p.get(1)?.as_f64()? as f32))
                })
                .collect();
            pts.filter(|p| !p.is_empty())
        })
        .collect()
}

/// A small xorshift: fixed-seed noise in [−1, 1].
pub struct Noise(pub u64);
impl Noise {
    /// The next value, uniform in [−1, 1].
    pub fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 40) as f32 / (1u64 << 24) as f32) * 2.0 - 1.0
    }
}
