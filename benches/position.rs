//! Per-sample cost of the position/velocity estimator: 7 joints, lag 160 samples, 1 kHz with
//! ±20 % stamp jitter, exact (every gain recomputed from the actual stamps).
//!
//! Run: `cargo bench --bench position`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use hodyn::spline::position::{Measured, PositionConfig, PositionEstimator};

const JOINTS: usize = 7;
const LAG: usize = 160;
const TABLE: usize = 4096;

/// Jittered intervals (ns) and encoder-like positions, cycled.
fn tables() -> (Vec<i64>, Vec<[f64; JOINTS]>) {
    // A small LCG keeps the bench free of extra dependencies; the jitter is ±20 % of 1 ms.
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let intervals = (0..TABLE)
        .map(|_| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1);
            let unit = (state >> 11) as f64 / (1u64 << 53) as f64;
            (1_000_000.0 * (0.8 + 0.4 * unit)) as i64
        })
        .collect();
    let quantum = std::f64::consts::TAU / f64::from(1u32 << 20);
    let positions = (0..TABLE)
        .map(|k| {
            let t = k as f64 * 1e-3;
            std::array::from_fn(|j| ((1.3 * t + j as f64).sin() / quantum).round() * quantum)
        })
        .collect();
    (intervals, positions)
}

fn push(c: &mut Criterion) {
    let (intervals, positions) = tables();
    let mut group = c.benchmark_group("position estimator push, 7 joints, lag 160, jittered");
    for measured in [Measured::Position, Measured::PositionVelocity] {
        let mut config = PositionConfig::new(JOINTS, 1e-3);
        config.measured = measured;
        config.lag_samples = LAG;
        let mut estimator = PositionEstimator::new(config).expect("estimator");
        let velocities = [0.1; JOINTS];
        let v: &[f64] = if measured.velocity() {
            &velocities
        } else {
            &[]
        };
        let mut stamp = 0i64;
        let mut k = 0usize;
        // Warm up past the lag so every measured push emits a segment.
        for _ in 0..2 * LAG {
            stamp += intervals[k % TABLE];
            estimator
                .push(stamp, &positions[k % TABLE], v)
                .expect("push");
            k += 1;
        }
        group.bench_function(format!("{measured:?}"), |b| {
            b.iter(|| {
                stamp += intervals[k % TABLE];
                let outcome = estimator
                    .push(stamp, black_box(&positions[k % TABLE]), v)
                    .expect("push");
                k += 1;
                black_box(outcome)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, push);
criterion_main!(benches);
