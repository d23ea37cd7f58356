//! `Compositor::compose` allocates nothing once the compositor is built:
//! a counting global allocator (armed only around the calls, on this thread) checks it.

mod compose_support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use compose_support::*;
use talkface::compose::{ComposeParams, Compositor};
use talkface::points::fit_to_box;
use talkface::{RgbaView, P};

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if ARMED.with(|a| a.get()) {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn compose_does_not_allocate_per_frame() {
    let (pw, ph, vw, vh) = (320, 320, 400, 360);
    let pp = fit_to_box(120.0, 200.0, 200.0, 226.0).unwrap();
    let first = fit_to_box(150.0, 150.0, 270.0, 182.0).unwrap();
    let photo = draw_face(pw, ph, &pp, &PHOTO_STYLE);
    let view = RgbaView::new("photo", &photo, pw, ph).unwrap();
    let mut comp = Compositor::new(view, &pp, &first, ComposeParams::default()).unwrap();
    let mut narrow = first;
    narrow[P::P8_4].x += 20.0;
    narrow[P::P8_3].x -= 20.0;
    let frames: Vec<_> =
        [jaw_drop(&first, 0.0), jaw_drop(&first, 30.0), narrow, jaw_drop(&first, 12.0), first.translated(300.0, 0.0)]
            .iter()
            .map(|m| (*m, draw_face(vw, vh, m, &VIDEO_STYLE)))
            .collect();
    let mut out = vec![0u8; pw * ph * 4];
    // The counter sees allocations while armed.
    ARMED.with(|a| a.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    let probe = std::hint::black_box(vec![1u8; 64]);
    let seen = ALLOCS.load(Ordering::Relaxed) - before;
    ARMED.with(|a| a.set(false));
    drop(probe);
    assert_eq!(seen, 1);
    let mut pasted = 0;
    for round in 0..3 {
        for (m, img) in frames.iter() {
            let fview = RgbaView::new("frame", img, vw, vh).unwrap();
            ARMED.with(|a| a.set(true));
            let before = ALLOCS.load(Ordering::Relaxed);
            let r = comp.compose(fview, m, &mut out);
            let after = ALLOCS.load(Ordering::Relaxed);
            ARMED.with(|a| a.set(false));
            let info = r.unwrap();
            pasted += info.pasted;
            assert_eq!(after - before, 0, "round {round}: compose allocated {} times", after - before);
        }
    }
    assert!(pasted > 10_000);
}
