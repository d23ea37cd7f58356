//! Times the compositor on the bench's real inputs, natively: the woman-frontal
//! photo driven by the first frames of d10 (MediaPipe reference points, where the
//! bench tracks them), composed into a canvas as the wasm Compositor does.
//!
//! `cargo run --release -p talkface --example compose_real [rounds] [frames]`
//!
//! Prints the thread-CPU time per frame, how the map was evaluated, the mesh
//! against the exact map (PSNR over each frame's region, worst and mean), and a
//! hash of all outputs. With `TALKFACE_RAW=path` the composed frames are
//! written there (raw RGBA, one after the other) to compare two builds.
//! Skips when `../shared/fixtures` (or `$TALKFACE_FIXTURES`) is absent.
use std::io::{Read, Write};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Instant;

use talkface::compose::{Canvas, ComposeParams, Compositor, MapStats};
use talkface::points::{fill_from_partial, MouthPoints};
use talkface::{Pt, RgbaView, P};

fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn filled(named: &[(String, f32, f32)]) -> Option<MouthPoints> {
    let given: Vec<(P, Pt)> =
        named.iter().filter_map(|(n, x, y)| P::from_name(n).map(|p| (p, Pt::new(*x, *y)))).collect();
    fill_from_partial(&given).ok()
}

fn psnr(a: &[u8], b: &[u8], w: usize, r: talkface::edges::Rect) -> f64 {
    let (mut se, mut n) = (0.0f64, 0usize);
    for y in r.y0..r.y1 {
        for x in r.x0..r.x1 {
            for c in 0..3 {
                let k = (y * w + x) * 4 + c;
                let d = a[k] as f64 - b[k] as f64;
                se += d * d;
                n += 1;
            }
        }
    }
    if se == 0.0 || n == 0 {
        return f64::INFINITY;
    }
    10.0 * (255.0f64 * 255.0 / (se / n as f64)).log10()
}

/// The bench's inputs: the photo and its points, the clip's decoded frames and
/// the frames with points (index, points).
struct Inputs {
    photo: Vec<u8>,
    pw: usize,
    ph: usize,
    pp: MouthPoints,
    first: MouthPoints,
    frames: Vec<Vec<u8>>,
    vw: usize,
    vh: usize,
    used: Vec<(usize, MouthPoints)>,
}

/// The reference's points of a clip, frame by frame (`None` without a face).
fn clip_points(clip: &serde_json::Value) -> Vec<Option<MouthPoints>> {
    let names: Vec<String> =
        clip["points"].as_array().unwrap().iter().map(|v| v.as_str().unwrap().to_string()).collect();
    clip["frames"]
        .as_array()
        .unwrap()
        .iter()
        .zip(clip["face"].as_array().unwrap())
        .map(|(f, face)| {
            if face.as_i64() != Some(1) {
                return None;
            }
            let named: Vec<(String, f32, f32)> = names
                .iter()
                .zip(f.as_array()?)
                .map(|(n, p)| {
                    (n.clone(), p[0].as_f64().unwrap_or(f64::NAN) as f32, p[1].as_f64().unwrap_or(f64::NAN) as f32)
                })
                .collect();
            filled(&named)
        })
        .collect()
}

/// Loads the photo, the reference points and the first `count` frames of d10.
fn load(fx: &Path, count: usize) -> Inputs {
    let json =
        |p: &str| -> serde_json::Value { serde_json::from_str(&std::fs::read_to_string(fx.join(p)).unwrap()).unwrap() };
    let img = image::open(fx.join("photos/woman-frontal.jpg")).unwrap().to_rgba8();
    let (pw, ph) = (img.width() as usize, img.height() as usize);
    let photo = img.into_raw();
    let wf = json("reference/woman-frontal.json");
    let named: Vec<(String, f32, f32)> = wf["points"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v[0].as_f64().unwrap() as f32, v[1].as_f64().unwrap() as f32))
        .collect();
    let pp = filled(&named).unwrap();
    let clip = json("reference/d10.json");
    let (vw, vh) = (clip["width"].as_u64().unwrap() as usize, clip["height"].as_u64().unwrap() as usize);
    let pts = clip_points(&clip);
    let first = pts.iter().flatten().next().copied().unwrap();
    let mut child = Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(fx.join("video-models/d10.mp4"))
        .args(["-frames:v", &count.to_string(), "-f", "rawvideo", "-pix_fmt", "rgba", "-"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut stdout = child.stdout.take().unwrap();
    let mut frames = Vec::new();
    loop {
        let mut f = vec![0u8; vw * vh * 4];
        if stdout.read_exact(&mut f).is_err() {
            break;
        }
        frames.push(f);
    }
    let _ = child.wait();
    let used: Vec<(usize, MouthPoints)> =
        (1..frames.len()).filter_map(|i| pts.get(i).copied().flatten().map(|p| (i, p))).collect();
    Inputs { photo, pw, ph, pp, first, frames, vw, vh, used }
}

/// Composes every used frame once into `canvas` and prints the map's
/// statistics, the PSNR against the exact map (and against `TALKFACE_CMP`)
/// and the hash of all outputs.
fn quality(inp: &Inputs, fast: &mut Compositor, canvas: &mut Canvas) {
    let Inputs { pw, ph, vw, vh, .. } = *inp;
    let view = RgbaView::new("photo", &inp.photo, pw, ph).unwrap();
    let mut exact =
        Compositor::new(view, &inp.pp, &inp.first, ComposeParams { exact_map: true, ..ComposeParams::default() })
            .unwrap();
    let mut out_e = vec![0u8; pw * ph * 4];
    let (mut worst, mut sum, mut n) = (f64::INFINITY, 0.0, 0);
    let mut st = MapStats::default();
    let mut hash = 0xcbf2_9ce4_8422_2325u64;
    let mut raw = std::env::var("TALKFACE_RAW").ok().map(|p| std::fs::File::create(p).unwrap());
    let mut cmp = std::env::var("TALKFACE_CMP").ok().map(|p| std::fs::File::open(p).unwrap());
    let mut reference = vec![0u8; pw * ph * 4];
    let (mut cworst, mut csum, mut cn) = (f64::INFINITY, 0.0, 0);
    for &(i, p) in &inp.used {
        let fv = RgbaView::new("frame", &inp.frames[i], vw, vh).unwrap();
        let info = fast.compose_to(fv, &p, &p, canvas).unwrap();
        let s = fast.last_map_stats();
        if std::env::var("TALKFACE_VERBOSE").is_ok() {
            println!("frame {i}: region {:?} teeth weight {:.2}: {s:?}", info.region, info.teeth_weight);
        }
        st.nodes += s.nodes;
        st.exact += s.exact;
        st.interpolated += s.interpolated;
        st.teeth += s.teeth;
        exact.compose(fv, &p, &mut out_e).unwrap();
        let q = psnr(canvas.data(), &out_e, pw, info.region);
        worst = worst.min(q);
        if q.is_finite() {
            sum += q;
            n += 1;
        }
        hash = canvas.data().iter().fold(hash, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
        if let Some(f) = raw.as_mut() {
            f.write_all(canvas.data()).unwrap();
        }
        if let Some(f) = cmp.as_mut() {
            f.read_exact(&mut reference).unwrap();
            let q = psnr(canvas.data(), &reference, pw, info.region);
            cworst = cworst.min(q);
            if q.is_finite() {
                csum += q;
                cn += 1;
            }
        }
    }
    let k = inp.used.len().max(1);
    let rows: usize = inp
        .used
        .iter()
        .map(|(_, p)| {
            let (a, b) = fast.frame_rows(p, vh);
            b - a
        })
        .sum();
    println!("frame rows read (Compositor::frame_rows): {:.1} of {vh} on average", rows as f64 / k as f64);
    println!(
        "{} frames: mesh vs exact {worst:.1} dB worst, {:.1} mean; per frame: {} nodes, {} exact, {} interpolated (photo position), {} teeth; hash {hash:016x}",
        inp.used.len(),
        sum / n.max(1) as f64,
        st.nodes / k,
        st.exact / k,
        st.interpolated / k,
        st.teeth / k
    );
    if cmp.is_some() {
        println!(
            "against TALKFACE_CMP: {cworst:.1} dB worst, {:.1} mean over the finite ones",
            csum / cn.max(1) as f64
        );
    }
}

/// Times `rounds` passes over the used frames, as the wasm Compositor
/// composes (into a canvas), and prints the thread-CPU ms a frame.
fn timing(inp: &Inputs, fast: &mut Compositor, canvas: &mut Canvas, rounds: usize) {
    let k = inp.used.len().max(1);
    let mut best = f64::INFINITY;
    let mut all = Vec::new();
    for _ in 0..rounds {
        let t0 = Instant::now();
        let c0 = cpu_ns();
        for &(i, p) in &inp.used {
            let fv = RgbaView::new("frame", &inp.frames[i], inp.vw, inp.vh).unwrap();
            fast.compose_to(fv, &p, &p, canvas).unwrap();
        }
        let wall = t0.elapsed().as_secs_f64() * 1e3 / k as f64;
        let cpu = match (c0, cpu_ns()) {
            (Some(a), Some(b)) => (b - a) as f64 / 1e6 / k as f64,
            _ => wall,
        };
        best = best.min(cpu);
        all.push(cpu);
    }
    all.sort_by(|a, b| a.partial_cmp(b).unwrap());
    println!("cpu ms/frame: min {best:.3}, median {:.3}, max {:.3}", all[all.len() / 2], all[all.len() - 1]);
}

fn main() {
    let rounds: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(20);
    let count: usize = std::env::args().nth(2).and_then(|a| a.parse().ok()).unwrap_or(60);
    let fx = std::env::var_os("TALKFACE_FIXTURES")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures"));
    if !fx.is_dir() {
        println!("skipping: ../shared/fixtures is absent");
        return;
    }
    let inp = load(&fx, count);
    let view = RgbaView::new("photo", &inp.photo, inp.pw, inp.ph).unwrap();
    let mut fast = Compositor::new(view, &inp.pp, &inp.first, ComposeParams::default()).unwrap();
    let mut canvas = fast.canvas();
    quality(&inp, &mut fast, &mut canvas);
    timing(&inp, &mut fast, &mut canvas, rounds);
}
