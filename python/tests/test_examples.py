"""The examples under python/examples/ run (shortened) and print what they say they print."""

import subprocess
import sys

import pytest

from conftest import REPO

EXAMPLES = REPO / "python" / "examples"


def run_example(name, *args):
    p = subprocess.run(
        [sys.executable, str(EXAMPLES / name), *args], capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_first_run():
    out = run_example("first_run.py", "--duration", "60")
    assert "lnmpc: 600 samples" in out and "vrp-pi: 600 samples" in out


def test_closed_loop():
    out = run_example("closed_loop.py", "--duration", "20")
    assert out.startswith("200 guidance steps")


def test_campaign_dask():
    pytest.importorskip("distributed")
    out = run_example("campaign_dask.py", "--duration", "20", "--seeds", "1")
    assert "9 runs" in out and "lnmpc" in out
