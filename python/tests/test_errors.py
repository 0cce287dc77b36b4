"""Bad input raises ValueError with the command line's one-line message (field, value, allowed range
with its unit), checked against `vrpg check-config` / `vrpg run` on the same input."""

import pytest

import vrp_guidance as vg
from conftest import cli, cli_error

BAD_FILES = {
    "out_of_range": '[current]\ntype = "constant"\nspeed = -1.0\ndirection_deg = 0.0\n',
    "unknown_key": '[current]\ntype = "constant"\nspede = 0.2\ndirection_deg = 0.0\n',
    "unknown_law": '[guidance]\nlaw = "nope"\n',
    "bad_type": 'duration = "long"\n',
    "syntax": "duration = \n",
    "bad_rates": "[rates]\nplant_dt = 0.01\ninner_dt = 0.015\n",
}


@pytest.mark.parametrize("case", sorted(BAD_FILES))
def test_bad_scenario_file_is_the_cli_message(vrpg, tmp_path, case):
    path = tmp_path / f"{case}.toml"
    path.write_text(BAD_FILES[case])
    msg = cli_error(vrpg, "check-config", str(path))
    with pytest.raises(ValueError) as by_text:
        vg.Scenario.from_toml(BAD_FILES[case], origin=str(path))
    assert str(by_text.value) == msg
    with pytest.raises(ValueError) as by_path:
        vg.run(str(path))
    assert str(by_path.value) == msg


def test_bad_dict_names_the_field_as_the_cli_does(vrpg, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(BAD_FILES["out_of_range"])
    msg = cli_error(vrpg, "check-config", str(path))
    d = {"current": {"type": "constant", "speed": -1.0, "direction_deg": 0.0}}
    with pytest.raises(ValueError) as e:
        vg.Scenario.from_dict(d, origin=str(path))
    assert str(e.value) == msg
    assert "current.speed = -1" in msg and "m/s" in msg


@pytest.mark.parametrize(
    "flags, kwargs",
    [
        (["--duration", "-5"], dict(duration=-5.0)),
        (["--duration", "0"], dict(duration=0.0)),
    ],
)
def test_bad_run_override_is_the_cli_message(vrpg, tmp_path, flags, kwargs):
    msg = cli_error(vrpg, "run", "paper-constant-current", *flags, "--out", str(tmp_path / "o"))
    with pytest.raises(ValueError) as e:
        vg.run("paper-constant-current", **kwargs)
    assert str(e.value) == msg


def test_unknown_names_list_what_exists(vrpg, tmp_path):
    path = tmp_path / "law.toml"
    path.write_text(BAD_FILES["unknown_law"])
    cli_msg = cli_error(vrpg, "check-config", str(path))
    with pytest.raises(ValueError) as e:
        vg.run("paper-constant-current", guidance="nope")
    # The CLI's message for the file, without its origin prefix.
    assert cli_msg == f"{path}: {e.value}"
    with pytest.raises(ValueError) as e:
        vg.Scenario.preset("nope")
    assert "paper-constant-current" in str(e.value)
    with pytest.raises(ValueError) as e:
        vg.run("no-such-preset-or-file")
    assert str(e.value) == cli_error(vrpg, "run", "no-such-preset-or-file", "--out", str(tmp_path / "o"))


def test_bad_grid_values_name_the_field():
    with pytest.raises(ValueError) as e:
        vg.grid("paper-constant-current", {"current.speed": [0.1, -2.0]})
    assert str(e.value).startswith("current.speed = -2.0: current.speed = -2 is out of range: [0, 10] m/s")
    with pytest.raises(ValueError) as e:
        vg.grid("paper-constant-current", {"current.sped": [0.1]})
    assert "sped" in str(e.value)
    with pytest.raises(ValueError) as e:
        vg.grid("paper-constant-current", {"nosuch.x": [1]})
    assert "no section 'nosuch'" in str(e.value)
    with pytest.raises(ValueError) as e:
        vg.grid("paper-constant-current", {"seed": []})
    assert "seed" in str(e.value) and "empty" in str(e.value)
    with pytest.raises(ValueError) as e:
        vg.grid("paper-constant-current", {"duration": [None]})
    assert "duration" in str(e.value)
    with pytest.raises(TypeError):
        vg.grid("paper-constant-current", {"duration": [object()]})


def test_refused_before_work():
    # 10^7 s: about 10^8 samples in memory; refused at once, naming how to lift it.
    with pytest.raises(ValueError) as e:
        vg.run("paper-constant-current", duration=1e7)
    assert "in memory" in str(e.value) and "allow_large=True" in str(e.value)


def test_wrong_types_raise_type_error():
    with pytest.raises(TypeError):
        vg.run(42)
    with pytest.raises(TypeError):
        vg.Scenario.from_dict([1, 2])
    with pytest.raises(TypeError):
        vg.campaign(["paper-constant-current"])
    with pytest.raises(ValueError):
        vg.campaign([], threads=0)
