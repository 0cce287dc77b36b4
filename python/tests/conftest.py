"""Shared helpers: the `vrpg` binary (the reference every test compares with) and its outputs.

The command line is found through the environment variable VRPG (.ci/run sets it), else as
target/release/vrpg or target/debug/vrpg of this repository (build it with `cargo build -p vrpg`).
"""

import csv
import json
import math
import os
import pathlib
import subprocess

import numpy as np
import pytest

REPO = pathlib.Path(__file__).resolve().parents[2]


def _find_vrpg() -> str:
    env = os.environ.get("VRPG")
    if env:
        return env
    for profile in ("release", "debug"):
        p = REPO / "target" / profile / "vrpg"
        if p.exists():
            return str(p)
    pytest.fail(
        "the tests compare with the vrpg command line: build it (cargo build -p vrpg) or set VRPG=/path/to/vrpg",
        pytrace=False,
    )


@pytest.fixture(scope="session")
def vrpg() -> str:
    return _find_vrpg()


def cli(vrpg: str, *args: str, check: bool = True, cwd=None) -> subprocess.CompletedProcess:
    """Run `vrpg ARGS…`, capturing output."""
    p = subprocess.run([vrpg, *args], capture_output=True, text=True, cwd=cwd)
    if check and p.returncode != 0:
        raise AssertionError(f"vrpg {' '.join(args)} failed ({p.returncode}): {p.stderr}")
    return p


def cli_error(vrpg: str, *args: str, cwd=None) -> str:
    """The one-line message of a failing `vrpg ARGS…` (stderr without its `error: ` prefix)."""
    p = cli(vrpg, *args, check=False, cwd=cwd)
    assert p.returncode != 0, f"vrpg {' '.join(args)} unexpectedly succeeded"
    lines = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
    assert len(lines) == 1, p.stderr
    return lines[0][len("error: ") :]


def cli_run(vrpg: str, tmp_path: pathlib.Path, scenario: str, *flags: str):
    """`vrpg run SCENARIO FLAGS… --out TMP`: (summary.json as a dict, timeseries.csv as columns)."""
    out = tmp_path / "cli"
    cli(vrpg, "run", scenario, *flags, "--out", str(out))
    (run_dir,) = [d for d in out.iterdir() if d.is_dir() and not d.name.startswith(".")]
    summary = json.loads((run_dir / "summary.json").read_text())
    return summary, read_csv(run_dir / "timeseries.csv")


def read_csv(path: pathlib.Path):
    """A CSV of numbers as {column: float64 array}, NaN for an empty cell (as pandas reads it)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    cols = {}
    for i, name in enumerate(header):
        cols[name] = np.array([float(r[i]) if r[i] != "" else math.nan for r in body])
    return header, cols
