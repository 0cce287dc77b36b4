"""A closed loop with a plant written in numpy (python/examples/closed_loop.py: Fossen's 3-DOF equations typed
in numpy) around `GuidanceSystem` and `InnerLoop`, stepped as the simulator steps, follows the core's
trajectory — the `vrpg run` timeseries.csv of the same scenario — to <= 1e-6 m over 60 s."""

import importlib.util
import json

import numpy as np
import pytest

import vrp_guidance as vg
from conftest import REPO, cli_run


def load_example(name):
    path = REPO / "python" / "examples" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize(
    "flags",
    [
        [],  # the paper's LNMPC + AEKF + NASMC, Blucy
        ["--vehicle", "otter", "--guidance", "vrp-pi"],  # another vehicle (sway-yaw coupled inertia), a baseline
    ],
)
def test_numpy_plant_follows_the_core(vrpg, tmp_path, flags):
    ex = load_example("closed_loop")
    summary, (_, cols) = cli_run(vrpg, tmp_path, "paper-constant-current", "--duration", "60", *flags)
    scn = vg.Scenario.from_dict(summary["config"])
    # The plant's coefficients as the CLI wrote them (summary.json "vehicle").
    traj = ex.closed_loop(scn, 60.0, vehicle=summary["vehicle"])
    assert len(traj["t"]) == len(cols["t"]) == 600
    assert np.array_equal(traj["t"], cols["t"])
    dist = np.hypot(traj["x"] - cols["x"], traj["y"] - cols["y"])
    assert dist.max() <= 1e-6, dist.max()
    assert np.max(np.abs(traj["u_ref"] - cols["u_ref"])) <= 1e-6
    # Not a vacuous comparison: the vehicle moved and turned along the circle.
    assert np.ptp(cols["x"]) > 10 and np.ptp(cols["y"]) > 10


def test_guidance_system_reports_bad_data_and_holds():
    gs = vg.GuidanceSystem(vg.Scenario.preset("paper-constant-current"))
    u1, r1, rep = gs.step(0.0, (20.0, 0.0, 0.0), velocity=(0.0, 0.0), yaw_rate=0.0)
    assert rep["measurement"] == "accepted" and rep["law_ran"]
    # The same stamp again: rejected (docs/guidance-system.md), the command held.
    u2, r2, rep = gs.step(0.0, (20.5, 0.1, 0.0))
    assert rep["measurement"] == "rejected" and rep["rejection"] == "duplicate time stamp"
    assert (u2, r2) == (u1, r1) and not rep["law_ran"]
    # A NaN field is rejected by name, not raised.
    _, _, rep = gs.step(0.1, (float("nan"), 0.0, 0.0))
    assert rep["measurement"] == "rejected" and "x" in rep["rejection"]
    # Nothing for longer than stale_after (2 s): the safe command (0, 0).
    u, r, rep = gs.hold(5.0)
    assert rep["measurement"] == "missing" and rep["safe_command"] and (u, r) == (0.0, 0.0)
