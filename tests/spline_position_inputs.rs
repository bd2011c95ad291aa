//! The position estimator refuses bad samples and configurations with a typed error that
//! names what and where, and changes nothing; σ estimated from encoder samples.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod spline_position_support;

use hodyn::spline::position::{Measured, PositionConfig, PositionError, PositionEstimator};
use spline_position_support::{Motion, encoder_positions, stamps_ns};

const RATE_HZ: f64 = 1000.0;

fn config(bits: u32, bandwidth_hz: f64, lag_samples: usize) -> PositionConfig {
    let mut config = PositionConfig::new(1, 1.0 / RATE_HZ);
    config.position_sigma = vec![hodyn::spline::position::revolute_encoder_sigma(bits)];
    config.bandwidth_hz = bandwidth_hz;
    config.lag_samples = lag_samples;
    config
}

fn two_sines_record(jitter: bool) -> (Vec<i64>, Vec<f64>) {
    let stamps = stamps_ns(Motion::TwoSines.duration_s(), RATE_HZ, jitter, 7);
    let positions = encoder_positions(Motion::TwoSines, &stamps, 20);
    (stamps, positions)
}

#[test]
fn bad_samples_are_rejected_and_change_nothing() {
    let (stamps, positions) = two_sines_record(true);
    let mut cfg = config(20, 16.0, 20);
    cfg.position_sigma = vec![cfg.position_sigma[0]; 2];
    cfg.velocity_sigma = vec![1e-3; 2];
    let mut clean = PositionEstimator::new(cfg.clone()).unwrap();
    let mut tested = PositionEstimator::new(cfg).unwrap();
    for k in 0..300 {
        let sample = [positions[k], -positions[k]];
        if k % 37 == 5 {
            let bad = [
                tested.push(stamps[k], &[positions[k], f64::NAN], &[]),
                tested.push(stamps[k], &[f64::INFINITY, 0.0], &[]),
                tested.push(stamps[k], &sample[..1], &[]),
                tested.push(stamps[k], &sample, &[0.0, 0.0]),
                tested.push(stamps[k - 1], &sample, &[]),
                tested.push(stamps[k - 1] - 5, &sample, &[]),
            ];
            assert!(matches!(
                bad[0],
                Err(PositionError::NonFiniteSample {
                    what: "positions",
                    joint: 1,
                    ..
                })
            ));
            assert!(matches!(
                bad[1],
                Err(PositionError::NonFiniteSample { joint: 0, .. })
            ));
            assert!(matches!(
                bad[2],
                Err(PositionError::WrongCount {
                    what: "positions",
                    expected: 2,
                    found: 1
                })
            ));
            assert!(matches!(
                bad[3],
                Err(PositionError::WrongCount {
                    what: "velocities",
                    expected: 0,
                    found: 2
                })
            ));
            assert!(matches!(
                bad[4],
                Err(PositionError::NonIncreasingStamp { .. })
            ));
            assert!(matches!(
                bad[5],
                Err(PositionError::NonIncreasingStamp { .. })
            ));
            let message = bad[0].as_ref().unwrap_err().to_string();
            assert!(
                message.contains("joint 1") && message.contains(&stamps[k].to_string()),
                "{message}"
            );
        }
        let a = clean.push(stamps[k], &sample, &[]).unwrap();
        let b = tested.push(stamps[k], &sample, &[]).unwrap();
        assert_eq!(a, b);
        assert_eq!(
            clean.lagged(),
            tested.lagged(),
            "identical after rejections (knot {k})"
        );
    }
}

#[test]
fn bad_configurations_are_rejected_with_the_parameter_named() {
    let base = config(20, 16.0, 160);
    let cases: Vec<(PositionConfig, &str)> = vec![
        (
            PositionConfig {
                bandwidth_hz: 0.0,
                ..base.clone()
            },
            "bandwidth_hz",
        ),
        (
            PositionConfig {
                bandwidth_hz: 600.0,
                ..base.clone()
            },
            "bandwidth_hz",
        ),
        (
            PositionConfig {
                interval_s: f64::NAN,
                ..base.clone()
            },
            "interval_s",
        ),
        (
            PositionConfig {
                position_sigma: vec![-1.0],
                ..base.clone()
            },
            "position σ",
        ),
        (
            PositionConfig {
                position_sigma: vec![],
                velocity_sigma: vec![],
                ..base.clone()
            },
            "position σ",
        ),
        (
            PositionConfig {
                velocity_sigma: vec![1.0, 2.0],
                ..base.clone()
            },
            "velocity σ",
        ),
        (
            PositionConfig {
                window: 0,
                ..base.clone()
            },
            "window",
        ),
        (
            PositionConfig {
                lag_samples: 1 << 20,
                ..base.clone()
            },
            "lag_samples",
        ),
        (
            PositionConfig {
                measured: Measured::Velocity,
                velocity_sigma: vec![0.0],
                ..base.clone()
            },
            "velocity σ",
        ),
    ];
    for (cfg, name) in cases {
        let error = PositionEstimator::new(cfg).unwrap_err();
        assert!(error.to_string().contains(name), "{name}: {error}");
    }
    // A velocity σ that is not used does not matter.
    let unused = PositionConfig {
        velocity_sigma: vec![f64::NAN],
        ..base
    };
    assert!(PositionEstimator::new(unused).is_ok());
}

#[test]
fn noise_estimated_from_encoder_samples_is_the_quantisation_noise() {
    for bits in [16u32, 20] {
        let stamps = stamps_ns(Motion::TwoSines.duration_s(), RATE_HZ, true, 5);
        let positions = encoder_positions(Motion::TwoSines, &stamps, bits);
        let sigma = hodyn::spline::position::estimate_sigma(&stamps, &positions).unwrap();
        let expected = hodyn::spline::position::revolute_encoder_sigma(bits);
        println!("{bits} bit: estimated σ {sigma:e}, Δ/√12 = {expected:e}");
        assert!(
            (sigma / expected - 1.0).abs() < 0.1,
            "{bits} bit: σ {sigma:e} vs Δ/√12 {expected:e}"
        );
    }
    assert!(hodyn::spline::position::estimate_sigma(&[0, 1, 2], &[0.0, 1.0, 2.0]).is_err());
}

/// A joint that barely moves while σ is estimated (here 2 mrad/s: one 20-bit step every 3 ms):
/// its rounding error is a slow ramp that high-order differences do not see; the estimate is
/// still the encoder's Δ/√12, from the resolution the samples show.
#[test]
fn noise_estimated_on_a_joint_at_rest_is_not_below_the_rounding() {
    let step = 2.0 * std::f64::consts::PI / f64::from(1u32 << 20);
    let stamps: Vec<i64> = (0..64).map(|k| k * 1_000_000).collect();
    let positions: Vec<f64> = stamps
        .iter()
        .map(|&t| ((0.3 + 2e-3 * t as f64 * 1e-9) / step).round() * step)
        .collect();
    let resolution = hodyn::spline::position::resolution_of(&positions).unwrap();
    assert!(
        (resolution / step - 1.0).abs() < 1e-6,
        "{resolution:e} vs {step:e}"
    );
    let sigma = hodyn::spline::position::estimate_sigma(&stamps, &positions).unwrap();
    let expected = hodyn::spline::position::revolute_encoder_sigma(20);
    assert!(
        (sigma / expected - 1.0).abs() < 1e-6,
        "σ {sigma:e} vs Δ/√12 {expected:e}"
    );
    // Unquantised values have no resolution worth the name: far below any σ.
    let smooth: Vec<f64> = stamps.iter().map(|&t| (t as f64 * 1e-9).sin()).collect();
    assert!(hodyn::spline::position::resolution_of(&smooth).is_none_or(|r| r < 1e-9));
}
