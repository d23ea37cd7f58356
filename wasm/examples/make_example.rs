//! Renders the built-in example's video model: a `talkface::synth` face whose mouth opening
//! follows the loudness of a speech recording. Used by `scripts/make-example.sh`.
//!
//! ```text
//! cargo run --release --example make_example -- --pcm speech.s16 --rate 16000 \
//!     --fps 25 --size 480 --seed 3 --points model.face.json --tracks model.tracks.json > frames.rgba
//! ```
//!
//! Input: raw mono signed 16-bit little-endian PCM. Output on stdout: `size × size` RGBA frames,
//! one per video frame, as many as the audio lasts (rounded up). `--points` gets the exact 26
//! points of frame 0 as a `.face.json`; `--tracks` the exact points of every frame in the page's
//! tracks format (ground truth for tests).
//!
//! `make_example --photo-points HAND.json OUT.face.json` instead applies the symmetry adjustment
//! of points.rs (`MouthPoints::symmetrized`) to hand-placed photo points, keeping the chin (2.1)
//! where it was placed: the example photo's face is turned a little, so its chin is not on the
//! lips' mid-line.
//!
//! The opening schedule (our choice; the thesis records real people):
//! loudness is the RMS of a 1.5-frame window around each frame, in dB; the 30 dB below the loud
//! end of the recording (its 98th percentile) map onto 0..1, raised to the power 1.6 (so that only
//! loud vowels open wide), then onto an opening of 0..0.45·MW0, smoothed with a fast attack and a
//! slower release, and led by one frame (lips move a little before the sound comes). Hissing
//! sounds (many zero crossings) widen the mouth a little, loud open vowels narrow it, and the head
//! sways by at most 1.5 px.

use std::io::{self, BufWriter, Read, Write};
use std::process::ExitCode;

use talkface::points::{MouthPoints, NAMES, P};
use talkface::synth::{MouthPose, SynthFace};

struct Args {
    pcm: String,
    rate: f32,
    fps: f32,
    size: usize,
    seed: u64,
    points: Option<String>,
    tracks: Option<String>,
    still: bool,
}

fn parse() -> Result<Args, String> {
    let mut a = Args {
        pcm: String::new(),
        rate: 16000.0,
        fps: 25.0,
        size: 480,
        seed: 3,
        points: None,
        tracks: None,
        still: false,
    };
    let mut it = std::env::args().skip(1);
    while let Some(k) = it.next() {
        if k == "--still" {
            a.still = true;
            continue;
        }
        let v = it.next().ok_or_else(|| format!("{k} needs a value"))?;
        let num = |v: &str| v.parse::<f32>().map_err(|_| format!("{k}: not a number: {v}"));
        match k.as_str() {
            "--pcm" => a.pcm = v,
            "--rate" => a.rate = num(&v)?,
            "--fps" => a.fps = num(&v)?,
            "--size" => a.size = num(&v)? as usize,
            "--seed" => a.seed = num(&v)? as u64,
            "--points" => a.points = Some(v),
            "--tracks" => a.tracks = Some(v),
            _ => return Err(format!("unknown argument {k}")),
        }
    }
    if a.pcm.is_empty() {
        return Err("--pcm FILE is required".into());
    }
    if !(a.rate > 0.0 && a.fps > 0.0 && a.size >= 64) {
        return Err("--rate and --fps must be positive, --size at least 64".into());
    }
    Ok(a)
}

/// Per-frame loudness (dB) and zero-crossing rate (crossings per sample).
fn features(samples: &[f32], rate: f32, fps: f32) -> (Vec<f32>, Vec<f32>) {
    let hop = rate / fps;
    let n = (samples.len() as f32 / hop).ceil() as usize;
    let half = (0.75 * hop) as isize;
    let mut db = Vec::with_capacity(n);
    let mut zcr = Vec::with_capacity(n);
    for i in 0..n {
        let c = ((i as f32 + 0.5) * hop) as isize;
        let lo = (c - half).max(0) as usize;
        let hi = ((c + half) as usize).min(samples.len());
        let w = &samples[lo.min(hi)..hi];
        let e = w.iter().map(|s| s * s).sum::<f32>() / w.len().max(1) as f32;
        db.push(10.0 * (e + 1e-10).log10());
        let z = w.windows(2).filter(|p| (p[0] >= 0.0) != (p[1] >= 0.0)).count();
        zcr.push(z as f32 / w.len().max(1) as f32);
    }
    (db, zcr)
}

fn percentile(v: &[f32], q: f32) -> f32 {
    let mut s: Vec<f32> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if s.is_empty() {
        return 0.0;
    }
    s.sort_by(|a, b| a.total_cmp(b));
    s[((s.len() - 1) as f32 * q).round() as usize]
}

/// The per-frame poses for a face with neutral mouth width `mw` (see the module docs).
fn schedule(db: &[f32], zcr: &[f32], fps: f32, mw: f32, still: bool) -> Vec<MouthPose> {
    let loud = percentile(db, 0.98);
    let quiet = loud - 30.0;
    let n = db.len();
    let level: Vec<f32> = db.iter().map(|d| ((d - quiet) / (loud - quiet)).clamp(0.0, 1.0).powf(1.6)).collect();
    // Lead by one frame, then attack/release smoothing.
    let mut open = vec![0f32; n];
    let mut o = 0f32;
    for (i, out) in open.iter_mut().enumerate() {
        let target = level.get(i + 1).copied().unwrap_or(0.0);
        let k = if target > o { 0.7 } else { 0.5 };
        o += (target - o) * k;
        *out = if o < 0.03 { 0.0 } else { o };
    }
    open[0] = 0.0; // frame 0 is the reference: closed mouth
    let voiced: Vec<f32> = zcr.iter().zip(&level).filter(|(_, l)| **l > 0.3).map(|(z, _)| *z).collect();
    let z_lo = percentile(&voiced, 0.1);
    let z_hi = percentile(&voiced, 0.9).max(z_lo + 1e-3);
    let tau = std::f32::consts::TAU;
    (0..n)
        .map(|i| {
            let t = i as f32 / fps;
            let zn = ((zcr[i] - z_lo) / (z_hi - z_lo)).clamp(0.0, 1.0);
            let width_scale =
                (1.0 - 0.08 * open[i] + 0.06 * (zn - 0.4) * level[i].min(open[i] * 3.0)).clamp(0.85, 1.08);
            let offset = if still { (0.0, 0.0) } else { (1.5 * (tau * t / 3.1).sin(), 1.0 * (tau * t / 2.3).sin()) };
            MouthPose { open: open[i] * 0.45 * mw, width_scale: if i == 0 { 1.0 } else { width_scale }, offset }
        })
        .collect()
}

fn r2(v: f32) -> f64 {
    (v as f64 * 100.0).round() / 100.0
}

fn face_json(m: &MouthPoints, w: usize, h: usize) -> String {
    let pts: Vec<String> =
        NAMES.iter().zip(m.0.iter()).map(|(n, p)| format!("    \"{n}\": [{}, {}]", r2(p.x), r2(p.y))).collect();
    format!("{{\n  \"format\": \"talkface.face/1\",\n  \"width\": {w},\n  \"height\": {h},\n  \"points\": {{\n{}\n  }}\n}}\n", pts.join(",\n"))
}

fn tracks_json(all: &[MouthPoints], fps: f32, poses: &[MouthPose]) -> String {
    let names: Vec<String> = NAMES.iter().map(|n| format!("\"{n}\"")).collect();
    let frames: Vec<String> = all
        .iter()
        .map(|m| {
            format!("[{}]", m.0.iter().map(|p| format!("[{},{}]", r2(p.x), r2(p.y))).collect::<Vec<_>>().join(","))
        })
        .collect();
    let open: Vec<String> = poses.iter().map(|p| format!("{}", r2(p.open))).collect();
    format!(
        "{{\"source\":\"talkface::synth ground truth of public/example/model.webm\",\"points\":[{}],\"fps\":{},\"open\":[{}],\"frames\":[\n{}\n]}}\n",
        names.join(","),
        fps,
        open.join(","),
        frames.join(",\n")
    )
}

/// Reads hand-placed points (all 26, `.face.json`), symmetrizes all but 2.1, writes `out`.
fn photo_points(input: &str, out: &str) -> Result<(), String> {
    let text = std::fs::read_to_string(input).map_err(|e| format!("{input}: {e}"))?;
    let doc: serde_json::Value = serde_json::from_str(&text).map_err(|e| format!("{input}: {e}"))?;
    let num = |v: &serde_json::Value| v.as_u64().map(|n| n as usize);
    let (w, h) = match (num(&doc["width"]), num(&doc["height"])) {
        (Some(w), Some(h)) => (w, h),
        _ => return Err(format!("{input}: no width/height")),
    };
    let mut flat = Vec::with_capacity(52);
    for n in NAMES {
        let p = &doc["points"][n];
        match (p[0].as_f64(), p[1].as_f64()) {
            (Some(x), Some(y)) => flat.extend([x as f32, y as f32]),
            _ => return Err(format!("{input}: point {n} is missing")),
        }
    }
    let hand = MouthPoints::from_flat(&flat).map_err(|e| format!("{input}: {e:?}"))?;
    let mut sym = hand.symmetrized();
    sym[P::P2_1] = hand[P::P2_1];
    let moved = hand.0.iter().zip(sym.0.iter()).map(|(a, b)| a.dist(*b)).fold(0f32, f32::max);
    let problems = sym.problems(w, h);
    if !problems.is_empty() {
        return Err(format!("{input}: {}", problems.join("; ")));
    }
    std::fs::write(out, face_json(&sym, w, h)).map_err(|e| format!("{out}: {e}"))?;
    eprintln!("make_example: {out}: symmetry axis x = {:.2}, points moved by at most {moved:.2} px", hand.midline_x());
    Ok(())
}

fn run() -> Result<(), String> {
    let argv: Vec<String> = std::env::args().collect();
    if argv.get(1).map(String::as_str) == Some("--photo-points") {
        return match (argv.get(2), argv.get(3)) {
            (Some(i), Some(o)) => photo_points(i, o),
            _ => Err("--photo-points HAND.json OUT.face.json".into()),
        };
    }
    let a = parse()?;
    let mut raw = Vec::new();
    std::fs::File::open(&a.pcm).and_then(|mut f| f.read_to_end(&mut raw)).map_err(|e| format!("{}: {e}", a.pcm))?;
    let samples: Vec<f32> = raw.chunks_exact(2).map(|b| i16::from_le_bytes([b[0], b[1]]) as f32 / 32768.0).collect();
    if samples.is_empty() {
        return Err(format!("{}: no samples", a.pcm));
    }
    let face = SynthFace::new(a.size, a.size, a.seed);
    let (db, zcr) = features(&samples, a.rate, a.fps);
    let poses = schedule(&db, &zcr, a.fps, face.mouth_width(), a.still);
    let mut frame = vec![0u8; a.size * a.size * 4];
    let mut all = Vec::with_capacity(poses.len());
    let stdout = io::stdout();
    let mut out = BufWriter::with_capacity(1 << 20, stdout.lock());
    for pose in &poses {
        let m = face.render(pose, &mut frame);
        all.push(m);
        out.write_all(&frame).map_err(|e| format!("stdout: {e}"))?;
    }
    out.flush().map_err(|e| format!("stdout: {e}"))?;
    if let (Some(path), Some(m0)) = (&a.points, all.first()) {
        std::fs::write(path, face_json(m0, a.size, a.size)).map_err(|e| format!("{path}: {e}"))?;
    }
    if let Some(path) = &a.tracks {
        std::fs::write(path, tracks_json(&all, a.fps, &poses)).map_err(|e| format!("{path}: {e}"))?;
    }
    let peak = poses.iter().map(|p| p.open).fold(0f32, f32::max);
    let moving = poses.iter().filter(|p| p.open > 1.0).count();
    eprintln!(
        "make_example: {} frames at {} fps ({:.2} s), {}×{}, MW0 {:.1} px, peak opening {:.1} px, mouth open in {} frames",
        poses.len(),
        a.fps,
        poses.len() as f32 / a.fps,
        a.size,
        a.size,
        face.mouth_width(),
        peak,
        moving
    );
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("make_example: {e}");
            ExitCode::FAILURE
        }
    }
}
