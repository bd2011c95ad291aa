//! `hodyn fit`'s input path: the samples CSV reader (`hodyn::samples_csv`, the very code the
//! binary runs), then the fits the CLI makes with its defaults — exact interpolation
//! (jerk=0 / not-a-knot) and, with enough samples, `--smoothing auto`.
//!
//! Must hold: no panic; what the reader accepts is well formed (one acceleration per joint per
//! sample, finite values, strictly increasing times); a fit has one segment per interval.

#![no_main]

use hodyn::samples_csv;
use hodyn::spline::boundary::min_intervals;
use hodyn::spline::smoothing::{Smoothing, smooth_joints};
use hodyn::spline::{Basis, BatchConfig, QuinticSpline};
use libfuzzer_sys::fuzz_target;

/// As in src/cli/fit.rs: `auto` needs this many samples to estimate the noise.
const SMOOTHING_MIN_SAMPLES: usize = 10;

fuzz_target!(|data: &[u8]| {
    let Ok(samples) = samples_csv::parse(data, "fuzz.csv") else {
        return;
    };
    let n = samples.times.len();
    assert!(!samples.names.is_empty());
    assert_eq!(samples.accelerations.len(), samples.names.len());
    for column in &samples.accelerations {
        assert_eq!(column.len(), n);
        assert!(column.iter().all(|a| a.is_finite()));
    }
    assert!(samples.times.iter().all(|t| t.is_finite()));
    assert!(samples.times.windows(2).all(|w| w[0] < w[1]));

    let config = BatchConfig::new(samples.names.len());
    if n > min_intervals(config.start, config.end)
        && let Ok(fit) = QuinticSpline::fit(&samples.times, &samples.accelerations, &config)
    {
        assert_eq!(fit.segment_count(), n - 1);
        for joint in 0..samples.names.len() {
            for basis in [Basis::Local, Basis::Global] {
                assert_eq!(fit.segments(joint, basis).count(), n - 1);
            }
        }
    }
    if n >= SMOOTHING_MIN_SAMPLES
        && let Ok(smoothed) = smooth_joints(&samples.times, &samples.accelerations, Smoothing::Auto)
    {
        let _ = QuinticSpline::from_smoothed(
            &smoothed,
            &config.initial_position,
            &config.initial_velocity,
            None,
        );
    }
});
