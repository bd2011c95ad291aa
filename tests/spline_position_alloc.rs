//! The position estimator's per-sample path allocates nothing after construction (counting
//! global allocator; its own test binary, counting only the measuring thread).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use hodyn::spline::position::{Measured, PositionConfig, PositionEstimator, Start};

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
fn push_restart_and_queries_allocate_nothing() {
    let joints = 7;
    for measured in [
        Measured::Position,
        Measured::Velocity,
        Measured::PositionVelocity,
    ] {
        let mut config = PositionConfig::new(joints, 1e-3);
        config.measured = measured;
        config.lag_samples = 160;
        config.window = 64; // small: the window wraps during the run
        let mut estimator = PositionEstimator::new(config).unwrap();
        let mut positions = vec![0.0; if measured.position() { joints } else { 0 }];
        let mut velocities = vec![0.0; if measured.velocity() { joints } else { 0 }];
        let known = vec![[0.1, 0.0, 0.0]; joints];
        let before = allocations();
        let mut emitted = 0usize;
        let mut stamp = 1_000_000_000i64;
        for k in 0..3000i64 {
            let t = k as f64 * 1e-3;
            for (j, p) in positions.iter_mut().enumerate() {
                *p = (t + j as f64).sin();
            }
            for (j, v) in velocities.iter_mut().enumerate() {
                *v = (t + j as f64).cos();
            }
            stamp += 1_000_000 + (k % 7 - 3) * 150_000;
            if k == 1500 {
                estimator.restart(Start::Diffuse).unwrap();
            }
            if k == 2200 {
                estimator.restart(Start::Known(&known)).unwrap();
            }
            let outcome = estimator.push(stamp, &positions, &velocities).unwrap();
            emitted += estimator.newly_emitted().count();
            assert_eq!(outcome.emitted, estimator.newly_emitted().count());
            if let Some((_, derivatives)) = estimator.lagged() {
                black_box(derivatives[0][3]);
            }
            black_box(estimator.segments().next().map(|s| s.segment(0)));
        }
        let after = allocations();
        assert!(emitted > 2000, "{measured:?}: emitted {emitted}");
        assert_eq!(
            after - before,
            0,
            "{measured:?}: allocations during 3000 pushes"
        );
    }
    // The counter does count this thread's allocations.
    let before = allocations();
    let probe = black_box(vec![1u8; 16]);
    assert!(
        allocations() > before,
        "probe not counted ({})",
        probe.len()
    );
}
