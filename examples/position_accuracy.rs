//! The position estimator on synthetic encoder data, as CSV for benches/position_accuracy.py:
//! one record (motion, encoder bits, stamps uniform or ±20 % jittered, 1 kHz by default), the
//! quantised positions, the true jerk and snap, and the jerk and snap that the streaming
//! estimator emits at each lag × cutoff and that the full smoother gives at each cutoff. The
//! script adds finite differences and Savitzky–Golay on the same positions.
//!
//!     cargo run --release --example position_accuracy -- septic 20 jitter > record.csv
//!
//! Arguments: motion (`septic` | `two-sines`), encoder bits, `uniform` | `jitter`, then
//! optionally `rate=HZ` (default 1000), `bandwidths=8,16` (Hz) and `lags=40,80,160` (ms). The
//! data are those of tests/spline_position_accuracy.rs (same motions, stamps, quantisation and
//! seed). The first line, a comment, gives the motion's peak jerk and snap over its record.
#![allow(clippy::unwrap_used, clippy::expect_used)]

#[path = "../tests/spline_position_support/mod.rs"]
mod spline_position_support;

use std::collections::BTreeMap;
use std::io::Write;

use anyhow::{Context, bail};
use hodyn::spline::position::{PositionConfig, StartKind, revolute_encoder_sigma, smooth_joint};
use spline_position_support::{
    Motion, encoder_positions, knot_derivatives, peak, run_stream, stamps_ns,
};

/// The stamps' seed of tests/spline_position_accuracy.rs.
const SEED: u64 = 21;

fn config(bits: u32, bandwidth_hz: f64, lag_samples: usize, rate_hz: f64) -> PositionConfig {
    let mut config = PositionConfig::new(1, 1.0 / rate_hz);
    config.position_sigma = vec![revolute_encoder_sigma(bits)];
    config.bandwidth_hz = bandwidth_hz;
    config.lag_samples = lag_samples;
    config.window = 1 << 16;
    config
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [motion, bits, stamps, rest @ ..] = args.as_slice() else {
        bail!("usage: position_accuracy septic|two-sines BITS uniform|jitter [RATE_HZ]");
    };
    let motion = match motion.as_str() {
        "septic" => Motion::Septic,
        "two-sines" => Motion::TwoSines,
        other => bail!("motion {other:?}: expected septic or two-sines"),
    };
    let bits: u32 = bits.parse().context("encoder bits")?;
    let jitter = match stamps.as_str() {
        "uniform" => false,
        "jitter" => true,
        other => bail!("stamps {other:?}: expected uniform or jitter"),
    };
    let (mut rate_hz, mut bandwidths_hz, mut lags_ms) =
        (1000.0, vec![8.0, 16.0], vec![40, 80, 160]);
    for option in rest {
        let list = |v: &str| -> anyhow::Result<Vec<f64>> {
            v.split(',')
                .map(|x| x.parse().with_context(|| format!("{option}: {x:?}")))
                .collect()
        };
        match option.split_once('=') {
            Some(("rate", v)) => rate_hz = v.parse().with_context(|| option.clone())?,
            Some(("bandwidths", v)) => bandwidths_hz = list(v)?,
            Some(("lags", v)) => lags_ms = list(v)?.into_iter().map(|l| l as u32).collect(),
            _ => bail!("option {option:?}: expected rate=, bandwidths= or lags="),
        }
    }

    let stamps = stamps_ns(motion.duration_s(), rate_hz, jitter, SEED);
    let positions = encoder_positions(motion, &stamps, bits);
    // Column name → (stamp → (jerk, snap)).
    let mut columns: Vec<(String, BTreeMap<i64, [f64; 2]>)> = Vec::new();
    for &bandwidth_hz in &bandwidths_hz {
        for &lag_ms in &lags_ms {
            let lag_samples = (f64::from(lag_ms) * 1e-3 * rate_hz).round() as usize;
            let config = config(bits, bandwidth_hz, lag_samples, rate_hz);
            let (_, emitted) = run_stream(config, &stamps, &positions, &[], false);
            let values = emitted
                .iter()
                .map(|e| (e.end_ns, [e.at_end[3], e.at_end[4]]))
                .collect();
            columns.push((format!("lag{lag_ms}_fc{bandwidth_hz}"), values));
        }
        let model = config(bits, bandwidth_hz, 1, rate_hz).model(0);
        let states = smooth_joint(&model, StartKind::Diffuse, &stamps, &positions, &[])
            .context("full smoother")?;
        let values = stamps
            .iter()
            .copied()
            .zip(knot_derivatives(&stamps, &states))
            .map(|(t, d)| (t, [d[3], d[4]]))
            .collect();
        columns.push((format!("full_fc{bandwidth_hz}"), values));
    }

    let mut out = std::io::BufWriter::new(std::io::stdout().lock());
    writeln!(
        out,
        "# peak jerk {:e} snap {:e}",
        peak(motion, 3),
        peak(motion, 4)
    )?;
    write!(out, "t_ns,q_measured,jerk_true,snap_true")?;
    for (name, _) in &columns {
        write!(out, ",{name}_jerk,{name}_snap")?;
    }
    writeln!(out)?;
    for (&t, &q) in stamps.iter().zip(&positions) {
        let truth = motion.derivatives(t as f64 * 1e-9);
        write!(out, "{t},{q:e},{:e},{:e}", truth[3], truth[4])?;
        for (_, values) in &columns {
            match values.get(&t) {
                Some([jerk, snap]) => write!(out, ",{jerk:e},{snap:e}")?,
                // Not emitted (the last `lag` knots of a stream that is not finished).
                None => write!(out, ",,")?,
            }
        }
        writeln!(out)?;
    }
    out.flush()?;
    Ok(())
}
