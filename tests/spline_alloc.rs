//! A push allocates nothing after construction (counting global allocator; its own test
//! binary, and counting only the measuring thread so the test harness's threads do not
//! interfere).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use hodyn::spline::{QuinticStream, StreamConfig};

struct Counting;

thread_local! {
    /// Allocations made by this thread (const-initialised: no allocation to access it).
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn push_evaluate_and_drop_allocate_nothing() {
    let joints = 7;
    let mut config = StreamConfig::new(joints);
    config.window = 16; // small: the ring fills and drops segments during the run
    let mut stream = QuinticStream::new(joints, config).unwrap();
    let mut sample = vec![0.0; joints];
    let mut out = vec![[0.0; 6]; joints];
    let before = allocations();
    let mut dropped = 0usize;
    for k in 0..5000i64 {
        for (j, a) in sample.iter_mut().enumerate() {
            *a = ((k as f64) * 0.01 + j as f64).sin();
        }
        let outcome = stream
            .push(1_000_000_000 + k * 33_333_333, &sample)
            .unwrap();
        dropped += stream
            .dropped_segments()
            .map(|s| s.coefficients.len())
            .sum::<usize>()
            / joints;
        assert_eq!(outcome.dropped, stream.dropped_segments().len());
        if let Some((stamp, _)) = stream.lagged() {
            stream.evaluate(stamp, &mut out).unwrap();
        }
    }
    let after = allocations();
    assert!(dropped > 4000, "the ring dropped segments: {dropped}");
    assert_eq!(after - before, 0, "allocations during 5000 pushes");
    // The counter does count this thread's allocations.
    let probe = black_box(vec![1u8; 16]);
    assert!(
        allocations() > after,
        "probe allocation not counted ({})",
        probe.len()
    );
}
