//! Times the compositor on the bench's scenes and prints how the map was
//! evaluated: `cargo run --release -p talkface --example compose_probe [rounds]`.
use std::time::Instant;
use talkface::compose::{ComposeParams, Compositor};
use talkface::points::fit_to_box;
use talkface::{RgbaView, P};

#[path = "../benches/scene/mod.rs"]
mod scene;
use scene::{face, open};

/// This thread's time on a CPU in ns (Linux), so that other processes' load does not count.
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

fn main() {
    let rounds: usize = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(200);
    let only = std::env::args().nth(2).unwrap_or_default();
    let modes: &[bool] = if std::env::args().nth(3).is_some() { &[false] } else { &[false, true] };
    let (w, h) = (512, 512);
    let first = fit_to_box(196.0, 320.0, 316.0, 356.0).unwrap();
    let frame_pts = open(&first, 30.0);
    let frame = face(w, h, &frame_pts, 2);
    let fview = RgbaView::new("frame", &frame, w, h).unwrap();
    let mut narrow = first;
    for p in [P::P8_4, P::P2_4, P::P84_88] {
        narrow[p].x += 15.0;
    }
    for p in [P::P8_3, P::P2_5, P::P87_83] {
        narrow[p].x -= 15.0;
    }
    let big = fit_to_box(206.0, 330.0, 306.0, 362.0).unwrap();
    let small = fit_to_box(221.0, 360.0, 291.0, 386.0).unwrap();
    let mut out = vec![0u8; w * h * 4];
    for (name, pp, fp) in [
        ("open MW0 100", big, frame_pts),
        ("narrow MW0 100", big, narrow),
        ("still MW0 100", big, first),
        ("open MW0 70", small, frame_pts),
    ] {
        if !name.contains(only.as_str()) {
            continue;
        }
        let photo = face(w, h, &pp, 1);
        let view = RgbaView::new("photo", &photo, w, h).unwrap();
        for &exact in modes {
            let params = ComposeParams { exact_map: exact, ..ComposeParams::default() };
            let mut c = Compositor::new(view, &pp, &first, params).unwrap();
            let mut canvas = c.canvas();
            let info = c.compose(fview, &fp, &mut out).unwrap();
            let t0 = Instant::now();
            let c0 = cpu_ns();
            for _ in 0..rounds {
                c.compose_to(fview, &fp, &fp, &mut canvas).unwrap();
            }
            let ms = t0.elapsed().as_secs_f64() * 1e3 / rounds as f64;
            let cpu = match (c0, cpu_ns()) {
                (Some(a), Some(b)) => (b - a) as f64 / 1e6 / rounds as f64,
                _ => f64::NAN,
            };
            let hash = out.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| (h ^ b as u64).wrapping_mul(0x100_0000_01b3));
            println!(
                "{name}{}: {cpu:.3} ms/frame on the CPU ({ms:.3} wall); output {hash:016x}; region {:?}, {:?}",
                if exact { " (exact map)" } else { "" },
                info.region,
                c.last_map_stats()
            );
        }
    }
}
