"""Every shell block of README.md is either run here, as written, or excluded with its reason.

Markers: the line before a fenced ```sh / ```bash / ```shell / ```console block must be one of
    <!-- runnable -->                    run it (time bound 180 s; 600 s if it runs cargo)
    <!-- runnable: timeout=N -->         run it, time bound N s
    <!-- not-runnable: REASON -->        do not run it (e.g. needs a ROS 2 install, runs 10 min)
An unmarked shell block fails the test, so a new command cannot slip in untested by accident.

How the runnable blocks run: in README order, each with `bash -euo pipefail` (any failing command
fails the test) from the repository root, with `hodyn` installed by the README's own install
block (`cargo install --locked --path .`, CARGO_INSTALL_ROOT pointing into the scratch space).
Isolation: each block runs in a private mount namespace where the checkout is an overlay (reads
see the checkout, writes land in a scratch upper directory shared by the blocks and discarded at
the end) and /tmp is a scratch directory, so the commands can write where README says without
touching the checkout or the machine's /tmp. The interop suite runs in its loopback-only network
namespace, so the DDS commands (demo, serve, the rclpy example) cannot reach beyond loopback.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

from conftest import REPO_ROOT

SHELL_LANGUAGES = {"sh", "bash", "shell", "console"}
DEFAULT_TIMEOUT_S = 180
CARGO_TIMEOUT_S = 600
MARKER = re.compile(r"^<!--\s*(runnable|not-runnable)\s*(?::\s*(.*?))?\s*-->$")


@dataclass
class Block:
    line: int  # 1-based line of the opening fence
    code: str
    runnable: bool
    note: str  # timeout=N, or the reason for not running


def readme_blocks(text: str) -> tuple[list[Block], list[str]]:
    """The shell blocks with their markers, and the problems (unmarked or malformed)."""
    lines = text.splitlines()
    blocks, problems = [], []
    i = 0
    while i < len(lines):
        fence = re.match(r"^(```+|~~~+)\s*([\w-]*)", lines[i])
        if not fence:
            i += 1
            continue
        opener, language = fence.group(1), fence.group(2).lower()
        end = i + 1
        while end < len(lines) and not lines[end].startswith(opener[:3]):
            end += 1
        if language in SHELL_LANGUAGES:
            previous = next((lines[k].strip() for k in range(i - 1, -1, -1) if lines[k].strip()), "")
            marker = MARKER.match(previous)
            code = "\n".join(lines[i + 1 : end]) + "\n"
            if not marker:
                problems.append(f"README.md:{i + 1}: shell block without a <!-- runnable --> or <!-- not-runnable: reason --> marker")
            elif marker.group(1) == "not-runnable" and not (marker.group(2) or "").strip():
                problems.append(f"README.md:{i + 1}: <!-- not-runnable --> needs a reason")
            else:
                blocks.append(Block(i + 1, code, marker.group(1) == "runnable", (marker.group(2) or "").strip()))
        i = end + 1
    return blocks, problems


def timeout_of(block: Block) -> int:
    match = re.fullmatch(r"timeout=(\d+)", block.note)
    if block.note and not match:
        raise AssertionError(f"README.md:{block.line}: unknown runnable option {block.note!r} (use timeout=N)")
    if match:
        return int(match.group(1))
    # A block that runs cargo (directly or through a regenerate script) is a no-op build right
    # after run.sh's, unless another checkout sharing CARGO_TARGET_DIR rebuilt in between.
    runs_cargo = "cargo " in block.code or "regenerate.sh" in block.code
    return CARGO_TIMEOUT_S if runs_cargo else DEFAULT_TIMEOUT_S


def namespace_command(unprivileged: bool) -> list[str]:
    return ["unshare", "-m", "--propagation", "private"] + (["-r"] if unprivileged else [])


def isolation_prefix(scratch: Path) -> tuple[list[str], str]:
    """The command prefix that gives a block its private mounts, checked once; fails loudly
    when the machine allows no mount namespace (the test never falls back to the real checkout)."""
    probe_script = 'mount -t overlay overlay -o "lowerdir=$1,upperdir=$2,workdir=$3" "$1" && mount --bind "$4" /tmp'
    for unprivileged in (False, True):
        if unprivileged is False and os.geteuid() != 0:
            continue
        probe = scratch / "probe"
        for d in ("upper", "work", "tmp"):
            (probe / d).mkdir(parents=True, exist_ok=True)
        done = subprocess.run(
            namespace_command(unprivileged)
            + ["sh", "-c", probe_script, "sh", str(REPO_ROOT), str(probe / "upper"), str(probe / "work"), str(probe / "tmp")],
            capture_output=True,
            text=True,
        )
        shutil.rmtree(probe, ignore_errors=True)
        if done.returncode == 0:
            return namespace_command(unprivileged), ("as root" if not unprivileged else "in a user namespace")
    raise AssertionError(
        "README commands need a private mount namespace (root, or unprivileged user namespaces) to run "
        "without touching the checkout; none is available here"
    )


def test_readme_shell_blocks(tmp_path, capsys):
    blocks, problems = readme_blocks((REPO_ROOT / "README.md").read_text())
    assert not problems, "\n".join(problems)
    # HODYN_README_CARGO=0 (for a development machine whose shared CARGO_TARGET_DIR makes every
    # cargo call wait for the lock or rebuild): `cargo` is a shim — `cargo run --release -- ARGS`
    # runs the suite's binary, `cargo install`/`cargo build` do nothing — and `hodyn` is the
    # suite's binary. The report says so. CI leaves it unset and runs the real cargo.
    without_cargo = os.environ.get("HODYN_README_CARGO") == "0"
    runnable = [b for b in blocks if b.runnable]
    excluded = [b for b in blocks if not b.runnable]
    assert runnable, "no runnable block in README.md"
    assert any("cargo run --release -- demo" in b.code for b in runnable), "the quick start's demo must run"

    scratch = tmp_path
    upper, work, private_tmp = scratch / "upper", scratch / "work", scratch / "tmp"
    for d in (upper, work, private_tmp):
        d.mkdir()
    prefix, how = isolation_prefix(scratch)
    install_root = REPO_ROOT / ".readme-install"  # inside the overlay: vanishes with it
    env = dict(os.environ)
    env.update(
        CARGO_INSTALL_ROOT=str(install_root),
        PATH=f"{install_root / 'bin'}:{env['PATH']}",
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        # The namespace has no network: cargo (install, run, build) works from its local cache.
        CARGO_NET_OFFLINE="true",
        TMPDIR="/tmp",
    )
    # A block sees the mounts, then runs from the repository root.
    # A checkout under /tmp (e.g. a CI clone in /tmp) would vanish under the scratch /tmp: it is
    # bound into the scratch directory first, and the scratch directory goes over /tmp
    # recursively, so the overlaid checkout stays at its path.
    wrapper = (
        'mount -t overlay overlay -o "lowerdir=$1,upperdir=$2,workdir=$3" "$1" && '
        'case "$1" in /tmp/*) mkdir -p "$4/${1#/tmp/}" && mount --bind "$1" "$4/${1#/tmp/}" ;; esac && '
        'mount --rbind "$4" /tmp && '
        'cd "$1" && exec bash -euo pipefail -c "$5"'
    )
    if without_cargo:
        shim = (
            '#!/bin/sh\nif [ "$1 $2 $3" = "run --release --" ]; then shift 3; exec hodyn "$@"; fi\n'
            'case "$1" in install|build) exit 0;; esac\necho "cargo shim: $*" >&2; exit 2\n'
        )
        bin_dir = install_root / "bin"
        link = (
            f'mkdir -p "{bin_dir}" && ln -sf "{os.environ["HODYN_BIN"]}" "{bin_dir}/hodyn" && '
            f"printf '%s' '{shim}' > \"{bin_dir}/cargo\" && chmod +x \"{bin_dir}/cargo\" && "
        )
        wrapper = wrapper.replace('cd "$1" && exec', 'cd "$1" && ' + link + "exec")
    timings = []
    started = time.monotonic()
    for block in runnable:
        block_started = time.monotonic()
        try:
            done = subprocess.run(
                prefix + ["sh", "-c", wrapper, "sh", str(REPO_ROOT), str(upper), str(work), str(private_tmp), block.code],
                capture_output=True,
                text=True,
                timeout=timeout_of(block),
                env=env,
                stdin=subprocess.DEVNULL,
            )
        except subprocess.TimeoutExpired as err:
            raise AssertionError(
                f"README.md:{block.line}: did not finish within {timeout_of(block)} s:\n{block.code}\n"
                f"stdout: {(err.stdout or b'')[-2000:]!r}\nstderr: {(err.stderr or b'')[-2000:]!r}"
            ) from None
        timings.append((block, time.monotonic() - block_started))
        assert done.returncode == 0, (
            f"README.md:{block.line}: exit {done.returncode}:\n{block.code}\n"
            f"--- stdout\n{done.stdout[-3000:]}\n--- stderr\n{done.stderr[-3000:]}"
        )

    # The report, past pytest's capture.
    lines = [
        f"README commands ({how}{', cargo shimmed: HODYN_README_CARGO=0' if without_cargo else ''}): {len(runnable)} blocks ran in {time.monotonic() - started:.1f} s, "
        f"{len(excluded)} excluded"
    ]
    for block, seconds in timings:
        first = block.code.strip().splitlines()[0]
        lines.append(f"  ran      README.md:{block.line:<4} {seconds:6.1f} s  {first[:70]}")
    for block in excluded:
        lines.append(f"  excluded README.md:{block.line:<4} {block.note}")
    with capsys.disabled():
        print("\n" + "\n".join(lines))


def test_marker_parser_rejects_unmarked_blocks():
    text = "x\n\n```sh\necho hi\n```\n<!-- not-runnable -->\n```bash\nls\n```\n<!-- runnable -->\n```sh\ntrue\n```\n```text\nout\n```\n"
    blocks, problems = readme_blocks(text)
    assert [b.line for b in blocks] == [11]
    assert len(problems) == 2 and "README.md:3" in problems[0] and "needs a reason" in problems[1]
