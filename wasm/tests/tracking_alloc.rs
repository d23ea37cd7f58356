//! Tracking allocates nothing after the first tracked frame (a counting
//! global allocator, counting only on the test's own thread).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use talkface::frame::RgbaView;
use talkface::synth::{ScheduleKind, SynthFace};
use talkface::tracker::{TrackMode, Tracker, TrackerParams};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static ON: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        if ON.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if ON.with(|c| c.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static A: Counting = Counting;

#[test]
fn no_allocation_after_the_first_frame() {
    let (w, h) = (320, 320);
    let face = SynthFace::new(w, h, 9);
    let poses = face.schedule(ScheduleKind::OpenCloseMoving, 60);
    let mut frames = Vec::new();
    let mut first = None;
    for p in &poses {
        let mut b = vec![0u8; w * h * 4];
        let pts = face.render(p, &mut b);
        first.get_or_insert(pts);
        frames.push(b);
    }
    let first = first.unwrap();
    for mode in [TrackMode::FixedWindow, TrackMode::Thesis, TrackMode::Robust, TrackMode::Stabilized] {
        let params = TrackerParams { mode, ..TrackerParams::default() };
        let mut t = Tracker::new(RgbaView::new("f", &frames[0], w, h).unwrap(), &first, params).unwrap();
        t.track(RgbaView::new("f", &frames[1], w, h).unwrap()).unwrap();
        ALLOCS.store(0, Ordering::Relaxed);
        ON.with(|c| c.set(true));
        for f in &frames[2..] {
            let r = t.track(RgbaView::new("f", f, w, h).unwrap());
            assert!(r.is_ok());
        }
        ON.with(|c| c.set(false));
        let n = ALLOCS.load(Ordering::Relaxed);
        println!("{mode:?}: {n} allocations in {} frames after the first", frames.len() - 2);
        assert_eq!(n, 0, "{mode:?} allocated {n} times after the first frame");
    }
}
