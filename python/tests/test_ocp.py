"""`vrp_guidance.solve_ocp` against `vrpg ocp` on the committed IPOPT fixture (an independent solver,
CasADi/IPOPT, scripts/reference/ocp_ipopt.py): the same document as the CLI (solve times aside), and
the IPOPT costs and first inputs to the tolerances of the Rust test (crates/vrpg/tests/ocp_command.rs)."""

import json
import re

import numpy as np
import pytest

import vrp_guidance as vg
from conftest import REPO, cli, cli_error

FIXTURE = REPO / "crates" / "vrp-guidance" / "tests" / "fixtures" / "lnmpc_ipopt.json"


def paper_case():
    fx = json.loads(FIXTURE.read_text())
    (case,) = [
        c
        for c in fx["cases"]
        if c["cost_form"] == "paper"
        and c["clf"] == "first"
        and c["terminal_diag"] is None
        and abs(c["psid_dot"] - 0.5 / 30.0) < 1e-12
    ]
    return case


def strip_times(doc):
    for s in doc["solutions"]:
        s.pop("solve_time_us")
    return doc


def test_solve_ocp_equals_vrpg_ocp_and_ipopt(vrpg, tmp_path):
    case = paper_case()
    sols = case["solutions"][:6]
    settings = {"cost_form": "paper", "clf": "first", "tolerance": 1e-9, "max_iterations": 20000}
    states = [s["state"] for s in sols]
    inp = tmp_path / "in.json"
    inp.write_text(json.dumps({"settings": settings, "psid_dot": case["psid_dot"], "states": states}))
    ref = json.loads(cli(vrpg, "ocp", "--input", str(inp)).stdout)

    got = vg.solve_ocp(settings, np.array(states), psid_dot=case["psid_dot"])
    assert all(isinstance(s["solve_time_us"], float) for s in got["solutions"])
    assert strip_times(got) == strip_times(ref)

    for g, r in zip(got["solutions"], sols):
        assert len(g["inputs"]) == 50
        assert abs(g["cost"] - r["cost"]) <= 1e-6 * max(abs(r["cost"]), 1e-12)
        assert np.max(np.abs(np.subtract(g["first_input"], r["first_input"]))) <= 1e-4


def test_defaults_and_per_stage_psid(vrpg, tmp_path):
    inp = tmp_path / "in.json"
    psid = [0.01] * 50
    inp.write_text(json.dumps({"psid_dot": psid, "states": [[1.0, -2.0, 0.3]]}))
    ref = strip_times(json.loads(cli(vrpg, "ocp", "--input", str(inp)).stdout))
    assert strip_times(vg.solve_ocp(None, [[1.0, -2.0, 0.3]], psid_dot=np.array(psid))) == ref


@pytest.mark.parametrize(
    "settings, states, psid",
    [
        ({"bogus": 1}, [[0, 0, 0]], None),
        ({"horizon_steps": 0}, [[0, 0, 0]], None),
        ({"u_min": 2.0, "u_max": 1.0}, [[0, 0, 0]], None),
        ({}, [[0, 0, 0]], [0.1, 0.2]),
    ],
)
def test_bad_input_is_the_cli_message(vrpg, tmp_path, settings, states, psid):
    inp = tmp_path / "in.json"
    doc = {"settings": settings, "states": states}
    if psid is not None:
        doc["psid_dot"] = psid
    inp.write_text(json.dumps(doc))
    msg = cli_error(vrpg, "ocp", "--input", str(inp))
    with pytest.raises(ValueError) as e:
        vg.solve_ocp(settings, states, psid_dot=psid)
    got = str(e.value)
    if msg.startswith("parsing the OCP input JSON: "):
        # A malformed document: serde's message, which for the CLI's file also gives the position.
        msg = re.sub(r" at line \d+ column \d+$", "", msg[len("parsing the OCP input JSON: ") :])
        assert got.startswith("OCP input: ")
        got = got[len("OCP input: ") :]
    assert got == msg
