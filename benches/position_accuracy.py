#!/usr/bin/env python3
"""Jerk and snap from encoder positions: hodyn's position estimator (streaming at a lag, and
the full smoother) side by side with what users do today, finite differences (np.gradient
three and four times) and Savitzky-Golay (scipy savgol_filter, order 5, centred window 2L+1:
the same lag L), all on the same records in the same run.

Records: the septic 0 -> pi in 1.7 s and two sines (0.7 + 1.9 Hz), 1 kHz, 20- and 16-bit
encoders, uniform and +-20 % jittered stamps (examples/position_accuracy.rs writes them, with
the estimator's output). Error: rms over the interior (more than 0.2 s from either end),
relative to the motion's peak. Prints Markdown tables (docs/position-accuracy.md).

    tests/interop/setup.sh      # the venv with numpy and scipy
    tests/interop/.venv/bin/python benches/position_accuracy.py > table.md
    ... --guidance              # also the cutoff x lag sweep behind the guidance table
"""

import argparse
import io
import subprocess
import sys
from pathlib import Path

import numpy as np
from scipy.signal import savgol_filter

REPO = Path(__file__).resolve().parent.parent
EDGE_S = 0.2
MOTIONS = [("septic", "septic 0→π in 1.7 s"), ("two-sines", "two sines 0.7 + 1.9 Hz")]
BITS = [20, 16]
STAMPS = [("uniform", "uniform"), ("jitter", "±20 % jitter")]


def build():
    subprocess.run(
        ["cargo", "build", "--release", "--quiet", "--example", "position_accuracy"],
        cwd=REPO,
        check=True,
    )
    target = Path(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1", "--no-deps"],
            cwd=REPO,
            check=True,
            capture_output=True,
            text=True,
        ).stdout.split('"target_directory":"')[1].split('"')[0]
    )
    return target / "release" / "examples" / "position_accuracy"


def record(binary, motion, bits, stamps, bandwidths, lags_ms):
    """The record's columns (name -> array) and the peaks (jerk, snap)."""
    out = subprocess.run(
        [
            str(binary),
            motion,
            str(bits),
            stamps,
            "bandwidths=" + ",".join(str(b) for b in bandwidths),
            "lags=" + ",".join(str(l) for l in lags_ms),
        ],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    first, rest = out.split("\n", 1)
    words = first.split()
    peaks = (float(words[3]), float(words[5]))
    data = np.genfromtxt(io.StringIO(rest), delimiter=",", names=True)
    return data, peaks


def rms(estimate, truth, interior, peak):
    err = estimate[interior] - truth[interior]
    if np.isnan(err).any():
        raise SystemExit("an estimate is missing inside the interior")
    return float(np.sqrt(np.mean(err**2)) / peak)


def baselines(data, lag_samples):
    """Finite differences (any stamps) and Savitzky-Golay (uniform spacing assumed, as scipy does)."""
    t = data["t_ns"] * 1e-9
    q = data["q_measured"]
    d = [q]
    for _ in range(4):
        d.append(np.gradient(d[-1], t))
    dt = float(np.mean(np.diff(t)))
    window = 2 * lag_samples + 1
    sg = [savgol_filter(q, window, 5, deriv=k, delta=dt) for k in (3, 4)]
    return (d[3], d[4]), tuple(sg)


def pct(pair):
    return f"{100 * pair[0]:.3g} %, {100 * pair[1]:.3g} %"


def side_by_side(binary):
    bandwidths, lags_ms = [8.0, 16.0], [40, 80, 160]
    print("rms error over the interior / peak (jerk, snap), 1 kHz:\n")
    print(
        "| motion | encoder | stamps | lag | f_c | hodyn streaming | hodyn full smoother "
        "| Savitzky–Golay (2L+1) | finite differences |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for motion, motion_name in MOTIONS:
        for bits in BITS:
            for stamps, stamps_name in STAMPS:
                data, (pj, ps) = record(binary, motion, bits, stamps, bandwidths, lags_ms)
                t = data["t_ns"] * 1e-9
                interior = (t >= EDGE_S) & (t <= t[-1] - EDGE_S)
                truth = (data["jerk_true"], data["snap_true"])

                def err(pair):
                    return (rms(pair[0], truth[0], interior, pj), rms(pair[1], truth[1], interior, ps))

                for lag in lags_ms:
                    lag_samples = round(lag * 1e-3 / float(np.mean(np.diff(t))))
                    fd, sg = baselines(data, lag_samples)
                    for fc in bandwidths:
                        name = f"lag{lag}_fc{fc:g}"
                        stream = err((data[name + "_jerk"], data[name + "_snap"]))
                        full = err((data[f"full_fc{fc:g}_jerk"], data[f"full_fc{fc:g}_snap"]))
                        print(
                            f"| {motion_name} | {bits} bit | {stamps_name} | {lag} ms | {fc:g} Hz "
                            f"| {pct(stream)} | {pct(full)} | {pct(err(sg))} | {pct(err(fd))} |"
                        )
    print()


def guidance(binary):
    """Streaming jerk/snap error over a cutoff x lag grid, jittered stamps. The interior starts
    and ends 0.35 s from the ends (a 320 ms lag leaves the last 320 knots unemitted)."""
    bandwidths, lags_ms = [4.0, 6.0, 8.0, 12.0, 16.0, 24.0], [80, 160, 320]
    edge_s = 0.35
    print(
        "streaming estimate, ±20 % jittered stamps, rms error over the interior (0.35 s from "
        "either end) / peak (jerk, snap):\n"
    )
    print("| motion | encoder | lag | " + " | ".join(f"f_c {b:g} Hz" for b in bandwidths) + " |")
    print("|---|---|---|" + "---|" * len(bandwidths))
    for motion, motion_name in MOTIONS:
        for bits in [20, 18, 16, 14]:
            data, (pj, ps) = record(binary, motion, bits, "jitter", bandwidths, lags_ms)
            t = data["t_ns"] * 1e-9
            interior = (t >= edge_s) & (t <= t[-1] - edge_s)
            for lag in lags_ms:
                cells = []
                for fc in bandwidths:
                    name = f"lag{lag}_fc{fc:g}"
                    cells.append(
                        pct(
                            (
                                rms(data[name + "_jerk"], data["jerk_true"], interior, pj),
                                rms(data[name + "_snap"], data["snap_true"], interior, ps),
                            )
                        )
                    )
                print(f"| {motion_name} | {bits} bit | {lag} ms | " + " | ".join(cells) + " |")
    print()


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--guidance", action="store_true", help="also the cutoff x lag sweep")
    args = parser.parse_args()
    binary = build()
    side_by_side(binary)
    if args.guidance:
        guidance(binary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
