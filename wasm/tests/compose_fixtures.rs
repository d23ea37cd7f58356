//! The compositor on real data: the woman-frontal photo driven by the d18
//! video model (a man opening his mouth wide), with the MediaPipe reference
//! points of each, completed by `points::fill_from_partial`. Frames are
//! streamed from ffmpeg, never all decoded at once. Ignored unless asked
//! for (`--include-ignored`): it needs ../../shared/fixtures and ffmpeg. PNGs
//! of a few frames go to `$TALKFACE_DUMP` or a temp directory.

mod compose_support;

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use compose_support::psnr;
use talkface::compose::{ComposeParams, Compositor};
use talkface::points::{fill_from_partial, MouthPoints};
use talkface::{Pt, RgbaView, P};

/// `$TALKFACE_FIXTURES`, else `<repo>/../shared/fixtures`.
fn fixtures() -> PathBuf {
    let dir = std::env::var_os("TALKFACE_FIXTURES")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/fixtures"));
    assert!(dir.is_dir(), "no fixtures folder at {}", dir.display());
    dir
}

fn load_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn filled(named: &[(&str, f32, f32)]) -> MouthPoints {
    let given: Vec<(P, Pt)> =
        named.iter().filter_map(|&(n, x, y)| P::from_name(n).map(|p| (p, Pt::new(x, y)))).collect();
    fill_from_partial(&given).unwrap()
}

fn photo_points(json: &serde_json::Value) -> MouthPoints {
    let obj = json["points"].as_object().unwrap();
    let named: Vec<(&str, f32, f32)> =
        obj.iter().map(|(k, v)| (k.as_str(), v[0].as_f64().unwrap() as f32, v[1].as_f64().unwrap() as f32)).collect();
    filled(&named)
}

/// The filled points of every frame of a clip reference (None where no face was found).
fn clip_points(json: &serde_json::Value) -> Vec<Option<MouthPoints>> {
    let names: Vec<&str> = json["points"].as_array().unwrap().iter().map(|v| v.as_str().unwrap()).collect();
    let faces = json["face"].as_array().unwrap();
    json["frames"]
        .as_array()
        .unwrap()
        .iter()
        .zip(faces)
        .map(|(f, face)| {
            if face.as_i64() != Some(1) {
                return None;
            }
            let pts = f.as_array()?;
            let named: Vec<(&str, f32, f32)> = names
                .iter()
                .zip(pts)
                .map(|(n, p)| (*n, p[0].as_f64().unwrap_or(f64::NAN) as f32, p[1].as_f64().unwrap_or(f64::NAN) as f32))
                .collect();
            let given: Vec<(P, Pt)> =
                named.iter().filter_map(|&(n, x, y)| P::from_name(n).map(|p| (p, Pt::new(x, y)))).collect();
            fill_from_partial(&given).ok()
        })
        .collect()
}

fn dump_dir() -> PathBuf {
    let dir = std::env::var("TALKFACE_DUMP")
        .map(PathBuf::from)
        .unwrap_or_else(|_| std::env::temp_dir().join("talkface-compose"));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn save(dir: &Path, name: &str, img: &[u8], w: usize, h: usize) {
    image::RgbaImage::from_raw(w as u32, h as u32, img.to_vec()).unwrap().save(dir.join(name)).unwrap();
}

#[test]
#[ignore = "needs ../../shared/fixtures and ffmpeg"]
fn woman_frontal_driven_by_d18() {
    let fx = fixtures();
    let photo_img = image::open(fx.join("photos/woman-frontal.jpg")).unwrap().to_rgba8();
    let (pw, ph) = (photo_img.width() as usize, photo_img.height() as usize);
    let photo = photo_img.into_raw();
    let pp = photo_points(&load_json(&fx.join("reference/woman-frontal.json")));
    let clip = load_json(&fx.join("reference/d18.json"));
    let (vw, vh) = (clip["width"].as_u64().unwrap() as usize, clip["height"].as_u64().unwrap() as usize);
    let frames = clip_points(&clip);
    let first = frames.iter().flatten().next().copied().unwrap();

    let view = RgbaView::new("photo", &photo, pw, ph).unwrap();
    let params = ComposeParams { extract: std::env::var("TALKFACE_NO_EXTRACT").is_err(), ..ComposeParams::default() };
    let mut comp = Compositor::new(view, &pp, &first, params).unwrap();

    let mut child = match Command::new("ffmpeg")
        .args(["-v", "error", "-i"])
        .arg(fx.join("video-models/d18.mp4"))
        .args(["-f", "rawvideo", "-pix_fmt", "rgba", "-"])
        .stdout(Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => panic!("cannot run ffmpeg ({e})"),
    };
    let mut stdout = child.stdout.take().unwrap();
    let mut frame = vec![0u8; vw * vh * 4];
    let mut out = vec![0u8; pw * ph * 4];
    let dir = dump_dir();
    let keep = [0usize, 20, 45, 75, 120, 134, 150, 185];
    let every: usize = std::env::var("TALKFACE_DUMP_EVERY").ok().and_then(|v| v.parse().ok()).unwrap_or(0);
    let mut n = 0;
    let mut worst_still = f64::INFINITY;
    let (mut composed, mut refused) = (0, 0);
    while stdout.read_exact(&mut frame).is_ok() {
        let i = n;
        n += 1;
        let Some(Some(fp)) = frames.get(i) else { continue };
        let fview = RgbaView::new("frame", &frame, vw, vh).unwrap();
        match comp.compose(fview, fp, &mut out) {
            Ok(info) => {
                composed += 1;
                let r = info.region;
                for y in 0..ph {
                    for x in 0..pw {
                        if x >= r.x0 && x < r.x1 && y >= r.y0 && y < r.y1 {
                            continue;
                        }
                        let k = (y * pw + x) * 4;
                        assert_eq!(out[k..k + 4], photo[k..k + 4], "frame {i}: ({x},{y}) outside {r:?}");
                    }
                }
                if i == 0 {
                    worst_still = psnr(&out, &photo, pw, Some(r));
                }
                if keep.contains(&i) || (every > 0 && i % every == 0) {
                    eprintln!("frame {i}: {info:?}");
                    save(&dir, &format!("d18_{i:03}.png"), &out, pw, ph);
                    save(&dir, &format!("d18_{i:03}_video.png"), &frame, vw, vh);
                    if let Some((r, bp)) = comp.last_extraction() {
                        let (w, h) = (r.width(), r.height());
                        let mut img = vec![0u8; w * h * 4];
                        let alpha = comp.last_alpha().map(|(_, a)| a);
                        for k in 0..w * h {
                            let c = match bp[k] {
                                0 => [0, 0, 0],
                                1 => [255, 255, 255],
                                _ => [0, 0, 255],
                            };
                            let a = alpha.map_or(0.0, |a| a[k]);
                            img[k * 4..k * 4 + 4].copy_from_slice(&[c[0].max((a * 120.0) as u8), c[1], c[2], 255]);
                        }
                        save(&dir, &format!("d18_{i:03}_bprime.png"), &img, w, h);
                    }
                }
            }
            Err(e) => {
                refused += 1;
                eprintln!("frame {i}: refused: {e}");
                assert_eq!(out, photo);
            }
        }
    }
    let _ = child.wait();
    eprintln!("{composed} frames composed, {refused} refused; first frame PSNR over the region {worst_still:.1} dB; PNGs in {}", dir.display());
    assert!(n >= 200, "decoded only {n} frames");
    assert!(composed >= 200 && refused == 0);
    assert!(worst_still >= 40.0, "{worst_still}");
}
