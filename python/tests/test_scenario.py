"""Scenarios from Python are the CLI's scenarios: the presets and registries `vrpg presets` lists, and a
scenario written out by `to_toml` is one the CLI reads back as the same (`vrpg show` prints the same
template for the file as for the preset)."""

import pickle

import pytest

import vrp_guidance as vg
from conftest import cli


def cli_sections(vrpg):
    sections, cur = {}, None
    for line in cli(vrpg, "presets").stdout.splitlines():
        if not line.startswith(" "):
            cur = line.rstrip(":")
            sections[cur] = []
        elif line.strip():
            sections[cur].append(line.split()[0])
    return sections


def test_presets_and_components_are_the_cli_lists(vrpg):
    s = cli_sections(vrpg)
    assert vg.presets() == s["Scenario presets"]
    c = vg.components()
    assert list(c["guidance"]) == s["Guidance laws (--guidance)"]
    assert list(c["inner_loop"]) == s["Inner loops (--inner-loop)"]
    assert list(c["observer"]) == s["Observers (--observer)"]
    assert list(c["vehicle"]) == s["Vehicles (--vehicle)"]


@pytest.mark.parametrize("name", vg.presets())
def test_to_toml_is_read_back_by_the_cli_as_the_same_scenario(vrpg, tmp_path, name):
    s = vg.Scenario.preset(name)
    path = tmp_path / f"{name}.toml"
    path.write_text(s.to_toml())
    assert cli(vrpg, "check-config", str(path)).returncode == 0
    assert cli(vrpg, "show", str(path)).stdout == cli(vrpg, "show", name).stdout
    # Round trips within Python.
    assert vg.Scenario.from_toml(s.to_toml()) == s
    assert vg.Scenario.from_dict(s.to_dict()) == s
    assert vg.Scenario(s.to_toml()) == s
    assert pickle.loads(pickle.dumps(s)) == s
    assert vg.Scenario.load(str(path)) == s == vg.Scenario.load(name)


def test_with_field_is_the_edited_file(vrpg, tmp_path):
    s = vg.Scenario.preset("paper-constant-current")
    t = s.with_field("guidance.lnmpc.horizon_steps", 20).with_field("current.speed", 0.2)
    assert t != s
    d = s.to_dict()
    d["guidance"]["lnmpc"]["horizon_steps"] = 20
    d["current"]["speed"] = 0.2
    assert vg.Scenario.from_dict(d) == t
    path = tmp_path / "t.toml"
    path.write_text(t.to_toml())
    shown = cli(vrpg, "show", str(path)).stdout
    assert "horizon_steps = 20" in shown and "speed = 0.2" in shown


def test_vehicle_params_are_the_cli_summary_vehicle(vrpg, tmp_path):
    import json

    out = tmp_path / "o"
    cli(vrpg, "run", "paper-constant-current", "--duration", "1", "--out", str(out))
    summary = json.loads((out / "paper-constant-current" / "summary.json").read_text())
    assert vg.Scenario.preset("paper-constant-current").vehicle_params() == summary["vehicle"]
