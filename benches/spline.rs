//! Spline benchmarks: streaming per-sample cost at several ring sizes, the naive
//! per-sample batch refit of a 256-sample window, and the interpolation paper's dense
//! formulation solved by LU (faer) at n = 51, beside hodyn's O(n) batch fit of the same problem.
//!
//! Run: `cargo bench --features dense-reference --bench spline`.
//! The dense system here is bench-only reference code: the product never builds it.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use faer::Mat;
use faer::linalg::solvers::Solve;
use hodyn::spline::{BatchConfig, EndCondition, QuinticSpline, QuinticStream, StreamConfig};

const JOINTS: usize = 7;
const PERIOD_NS: i64 = 33_333_333; // 30 Hz

/// Smooth, joint-dependent accelerations at sample `k` (cycled from a table).
fn sample_table(samples: usize) -> Vec<[f64; JOINTS]> {
    (0..samples)
        .map(|k| {
            let t = k as f64 / 30.0;
            std::array::from_fn(|j| (1.3 * t + j as f64).sin() * (1.0 + 0.1 * j as f64))
        })
        .collect()
}

fn streaming(c: &mut Criterion) {
    let table = sample_table(4096);
    let mut group = c.benchmark_group("streaming push, 7 joints");
    for window in [64usize, 1024, 16384] {
        let mut config = StreamConfig::new(JOINTS);
        config.window = window;
        let mut stream = QuinticStream::new(JOINTS, config).expect("stream");
        // Warm up past a full ring so every measured push also drops a segment.
        let mut k = 0i64;
        while (k as usize) < window + 2000 {
            stream
                .push(k * PERIOD_NS, &table[k as usize % table.len()])
                .expect("push");
            k += 1;
        }
        group.bench_function(format!("window {window}"), |b| {
            b.iter(|| {
                let outcome = stream.push(k * PERIOD_NS, &table[k as usize % table.len()]);
                k += 1;
                black_box((outcome, stream.lagged().map(|(s, d)| (s, d[0][4]))))
            })
        });
    }
    group.finish();
}

fn batch_refit(c: &mut Criterion) {
    const WINDOW: usize = 256;
    let table = sample_table(8192);
    let times: Vec<f64> = (0..table.len()).map(|k| k as f64 / 30.0).collect();
    let columns: Vec<Vec<f64>> = (0..JOINTS)
        .map(|j| table.iter().map(|r| r[j]).collect())
        .collect();
    let config = BatchConfig::new(JOINTS);
    let mut k = 0usize;
    c.bench_function(
        "per-sample batch refit of the last 256 samples, 7 joints",
        |b| {
            b.iter(|| {
                let start = k % (table.len() - WINDOW);
                k += 1;
                let window: Vec<&[f64]> =
                    columns.iter().map(|c| &c[start..start + WINDOW]).collect();
                let fit = QuinticSpline::fit(&times[start..start + WINDOW], &window, &config)
                    .expect("fit");
                // The lag-1 output a per-sample refit would publish.
                black_box(
                    fit.evaluate(0, times[start + WINDOW - 2])
                        .expect("evaluate"),
                )
            })
        },
    );
}

/// The formulation of the interpolation paper (eqs. (24)–(50), the system of eq. (32)): per
/// segment the four integration constants and the knot snaps as unknowns of one dense linear
/// system — here in each segment's local variable (the paper uses global τ powers; the cost is
/// the same). Unknowns:
/// c0..c3 of each of the n segments and M_0..M_(n−1) (M_n = 0: natural end), 5n in all; the
/// paper's count 5n−1 also takes M_0 as known. Equations: q, q', q'', q''' at t_0; q'' = a at
/// both ends of every segment; q, q', q''' continuous at interior knots.
struct Dense {
    matrix: Mat<f64>,
    rhs: Mat<f64>,
}

fn dense_system(knots: &[f64], columns: &[Vec<f64>]) -> Dense {
    let n = knots.len() - 1;
    let size = 5 * n;
    let mut a = Mat::<f64>::zeros(size, size);
    let mut b = Mat::<f64>::zeros(size, columns.len());
    let c = |i: usize, k: usize| 4 * i + k; // c_k of segment i
    let m = |i: usize| 4 * n + i; // M_i, i < n
    let mut row = 0;
    // Rows of derivative `order` of segment i at local s, as (column, coefficient) terms.
    let terms = |i: usize, s: f64, h: f64, order: usize| -> Vec<(Option<usize>, f64)> {
        // q = c0 + c1 s + c2 s² + c3 s³ + M_i s⁴/24 + (M_(i+1) − M_i) s⁵/(120 h)
        let poly = [1.0, s, s * s, s * s * s, s.powi(4), s.powi(5)];
        let falling = |p: usize| -> f64 {
            if p < order {
                0.0
            } else {
                (0..order).map(|d| (p - d) as f64).product::<f64>()
                    * if p - order < 6 { poly[p - order] } else { 0.0 }
            }
        };
        let mut out = Vec::new();
        for k in 0..4 {
            out.push((Some(c(i, k)), falling(k)));
        }
        let (s4, s5) = (falling(4) / 24.0, falling(5) / (120.0 * h));
        out.push((if i < n { Some(m(i)) } else { None }, s4 - s5));
        out.push((if i + 1 < n { Some(m(i + 1)) } else { None }, s5));
        out
    };
    let h = |i: usize| knots[i + 1] - knots[i];
    // Start: q = 0, q' = 0, q'' = a_0, q''' = 0.
    for order in 0..4 {
        for (col, v) in terms(0, 0.0, h(0), order) {
            if let Some(col) = col {
                a[(row, col)] += v;
            }
        }
        if order == 2 {
            for (j, col) in columns.iter().enumerate() {
                b[(row, j)] = col[0];
            }
        }
        row += 1;
    }
    for i in 0..n {
        // q'' = a at the segment end (and at its start for i > 0).
        for (s, knot) in [(h(i), i + 1), (0.0, i)] {
            if s == 0.0 && i == 0 {
                continue;
            }
            for (col, v) in terms(i, s, h(i), 2) {
                if let Some(col) = col {
                    a[(row, col)] += v;
                }
            }
            for (j, column) in columns.iter().enumerate() {
                b[(row, j)] = column[knot];
            }
            row += 1;
        }
        if i + 1 < n {
            for order in [0usize, 1, 3] {
                for (col, v) in terms(i, h(i), h(i), order) {
                    if let Some(col) = col {
                        a[(row, col)] += v;
                    }
                }
                for (col, v) in terms(i + 1, 0.0, h(i + 1), order) {
                    if let Some(col) = col {
                        a[(row, col)] -= v;
                    }
                }
                row += 1;
            }
        }
    }
    assert_eq!(row, size, "square system");
    Dense { matrix: a, rhs: b }
}

fn dense_versus_tridiagonal(c: &mut Criterion) {
    let knots: Vec<f64> = (0..=51).map(|i| i as f64 * 1.7 / 51.0).collect();
    let table = sample_table(52);
    let columns: Vec<Vec<f64>> = (0..JOINTS)
        .map(|j| table.iter().map(|r| r[j]).collect())
        .collect();
    let config = BatchConfig {
        start: EndCondition::Jerk(0.0),
        end: EndCondition::Snap(0.0),
        ..BatchConfig::new(JOINTS)
    };
    // Check once that the dense reference solves the same problem.
    let fit = QuinticSpline::fit(&knots, &columns, &config).expect("fit");
    let dense = dense_system(&knots, &columns);
    let x = dense.matrix.partial_piv_lu().solve(&dense.rhs);
    for j in 0..JOINTS {
        for i in 0..51 {
            let local = fit.local_coefficients(j, i);
            for k in 0..4 {
                let (ours, theirs) = (local[k], x[(4 * i + k, j)]);
                assert!(
                    (ours - theirs).abs() <= 1e-8 * (1.0 + ours.abs()),
                    "segment {i} c{k}: {ours} vs dense {theirs}"
                );
            }
        }
    }
    let mut group = c.benchmark_group("n = 51, 7 joints");
    group.bench_function("dense 5n system: build + LU (faer)", |b| {
        b.iter(|| {
            let dense = dense_system(black_box(&knots), &columns);
            black_box(dense.matrix.partial_piv_lu().solve(&dense.rhs))
        })
    });
    group.bench_function("hodyn batch fit (tridiagonal)", |b| {
        b.iter(|| black_box(QuinticSpline::fit(black_box(&knots), &columns, &config).expect("fit")))
    });
    group.finish();
}

criterion_group!(benches, streaming, batch_refit, dense_versus_tridiagonal);
criterion_main!(benches);
