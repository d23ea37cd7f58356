//! Property test of the engine's public API under hostile inputs (see
//! `proptest_utils`): no call panics, every `Ok` output is finite and of the
//! right size. `TALKFACE_FUZZ_CASES` sets the number of cases (2000, or 100
//! in a debug build), `TALKFACE_FUZZ_SEED` the first seed and
//! `TALKFACE_FUZZ_THREADS` the threads. A failure names its seed; the
//! ignored `show_case` prints that case's inputs
//! (`TALKFACE_FUZZ_SEED=<seed> cargo test --release --test prop_engine show_case -- --ignored --nocapture`).

mod proptest_utils;

use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Mutex;

use proptest_utils::{case_count, run_case};

thread_local! {
    static LAST_PANIC: RefCell<String> = const { RefCell::new(String::new()) };
}

/// Distinct failures kept for the report (the totals cover all of them).
const KEEP: usize = 20;

/// A progress line every this many cases (long runs).
const PROGRESS: u64 = 100_000;

/// Counts a failure under `key` (its panic place or failing call), keeping the first example of each.
fn keep(report: &Mutex<Vec<(String, u64, String)>>, key: String, example: String) {
    let mut r = report.lock().unwrap();
    if let Some(e) = r.iter_mut().find(|e| e.0 == key) {
        e.1 += 1;
    } else if r.len() < KEEP {
        r.push((key, 1, example));
    }
}

#[test]
fn engine_survives_hostile_inputs() {
    // A few seconds either way: an unoptimized build is about 20× slower.
    let cases = case_count(if cfg!(debug_assertions) { 100 } else { 2000 });
    let start: u64 = std::env::var("TALKFACE_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let threads: u64 = std::env::var("TALKFACE_FUZZ_THREADS").ok().and_then(|s| s.parse().ok()).unwrap_or(1).max(1);
    // Quiet panics: the message and place are kept for the report.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|info| LAST_PANIC.with(|m| *m.borrow_mut() = info.to_string())));
    let next = AtomicU64::new(start);
    let (panics, nonfinite, ok_calls) = (AtomicU64::new(0), AtomicU64::new(0), AtomicU64::new(0));
    let report = Mutex::new(Vec::<(String, u64, String)>::new());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| loop {
                let seed = next.fetch_add(1, Ordering::Relaxed);
                if seed >= start + cases {
                    break;
                }
                if seed > start && (seed - start).is_multiple_of(PROGRESS) {
                    let (p, n) = (panics.load(Ordering::Relaxed), nonfinite.load(Ordering::Relaxed));
                    println!("fuzz native: {} cases started, {p} panics, {n} non-finite so far", seed - start);
                }
                let mut log = String::new();
                match catch_unwind(AssertUnwindSafe(|| run_case(seed, &mut log))) {
                    Ok(f) => {
                        ok_calls.fetch_add(f.ok_calls as u64, Ordering::Relaxed);
                        if !f.bad.is_empty() {
                            nonfinite.fetch_add(1, Ordering::Relaxed);
                            let first = f.bad[0].split(':').next().unwrap_or("").to_string();
                            keep(&report, first, format!("seed {seed}: {} [{log}]", f.bad.join("; ")));
                        }
                    }
                    Err(_) => {
                        panics.fetch_add(1, Ordering::Relaxed);
                        let msg = LAST_PANIC.with(|m| m.borrow().clone());
                        let place = msg.lines().next().unwrap_or("").to_string();
                        keep(&report, place, format!("seed {seed}: PANIC {msg} [{log}]"));
                    }
                }
            });
        }
    });
    std::panic::set_hook(default_hook);
    let (p, n, ok) = (panics.into_inner(), nonfinite.into_inner(), ok_calls.into_inner());
    for (key, n, example) in report.into_inner().unwrap() {
        println!("{n} × {key}\n  first: {example}");
    }
    println!("fuzz native: {cases} cases, {p} panics, {n} non-finite outputs ({ok} calls returned Ok)");
    assert_eq!((p, n), (0, 0), "{p} panics and {n} cases with non-finite or malformed output of {cases}");
    // The generator must get past validation often, or the test proves little.
    assert!(ok >= cases, "only {ok} calls returned Ok in {cases} cases");
}

/// Prints what case `TALKFACE_FUZZ_SEED` does (its inputs), to turn a failing seed into a fixed test.
#[test]
#[ignore]
fn show_case() {
    let seed: u64 = std::env::var("TALKFACE_FUZZ_SEED").ok().and_then(|s| s.parse().ok()).unwrap_or(0);
    let mut log = String::new();
    let f = run_case(seed, &mut log);
    println!("seed {seed}: {f:?}\n{log}");
}
