"""`vrp_guidance.run` against `vrpg run` for the same scenario and seed: the summary (every index of
the core's metrics among it) is equal number for number, and the time series equals the CLI's
timeseries.csv, column for column, to the CSV's printed precision (shortest round-trip: exact)."""

import numpy as np
import pytest

import vrp_guidance as vg
from conftest import cli, cli_run, read_csv


def assert_same_timeseries(run: vg.Run, header, cols):
    assert run.columns == header == vg.CSV_COLUMNS
    for c in header:
        a, b = run.timeseries[c], cols[c]
        assert a.dtype == np.float64 and a.shape == b.shape, c
        # Empty CSV cells are NaN on both sides; everything else is the same double.
        assert np.array_equal(a, b, equal_nan=True), (c, np.nanmax(np.abs(a - b)))


@pytest.mark.parametrize(
    "preset, flags, kwargs",
    [
        # The paper's preset as it is: LNMPC + AEKF, NASMC inner loop, constant current, 370 s.
        ("paper-constant-current", [], dict()),
        # Another law, observer and seed over the time-varying current (Eq. 78).
        (
            "paper-varying-current",
            ["--duration", "40", "--guidance", "ao-los", "--observer", "none", "--seed", "3"],
            dict(duration=40, guidance="ao-los", observer="none", seed=3),
        ),
        # Realistic sensors: the measured columns are filled, the seed draws the noise.
        ("paper-varying-current-noisy", ["--duration", "30", "--seed", "5"], dict(duration=30, seed=5)),
    ],
)
def test_run_equals_cli(vrpg, tmp_path, preset, flags, kwargs):
    summary, (header, cols) = cli_run(vrpg, tmp_path, preset, *flags)
    r = vg.run(preset, **kwargs)
    assert r.metrics == summary["metrics"]
    assert "iae_y" in r.metrics and "not_computed" not in r.metrics
    assert r.summary == summary
    assert_same_timeseries(r, header, cols)
    assert len(r) == summary["rows"]


def test_horizon_equals_the_cli_horizon_csv(vrpg, tmp_path):
    cli_run(vrpg, tmp_path, "paper-constant-current", "--duration", "20")
    header, cols = read_csv(tmp_path / "cli" / "paper-constant-current" / "horizon.csv")
    r = vg.run("paper-constant-current", duration=20)
    assert header == vg.HORIZON_COLUMNS == list(r.horizon)
    assert len(cols["t"]) > 0
    for c in header:
        assert np.array_equal(r.horizon[c], cols[c]), c
    # A law that predicts nothing: no predictions (and the CLI writes no horizon.csv).
    assert len(vg.run("paper-constant-current", duration=5, guidance="vrp-pi").horizon["t"]) == 0


def test_a_baseline_over_the_whole_preset(vrpg, tmp_path):
    # The VRP-PI baseline over the whole 370 s of paper Sect. 6.1 (i).
    summary, (header, cols) = cli_run(vrpg, tmp_path, "paper-constant-current", "--guidance", "vrp-pi")
    r = vg.run("paper-constant-current", guidance="vrp-pi")
    assert r.summary["duration_s"] == pytest.approx(370.0)
    assert r.metrics == summary["metrics"]
    assert_same_timeseries(r, header, cols)


def test_toml_path_dict_and_scenario_run_alike(vrpg, tmp_path):
    # The file is what `vrpg show` prints (the CLI's own template), edited by text.
    text = cli(vrpg, "show", "paper-constant-current").stdout
    text = text.replace("duration = 370", "duration = 25")
    assert "duration = 25" in text
    path = tmp_path / "mine.toml"
    path.write_text(text)
    summary, (header, cols) = cli_run(vrpg, tmp_path, str(path))
    by_path = vg.run(str(path))
    assert by_path.summary == summary
    assert_same_timeseries(by_path, header, cols)
    by_scn = vg.run(vg.Scenario.from_toml(text))
    by_dict = vg.run(vg.Scenario.from_toml(text).to_dict())
    for r in (by_scn, by_dict):
        assert r.summary == summary


def test_to_pandas_has_the_csv_columns(vrpg, tmp_path):
    pd = pytest.importorskip("pandas")
    summary, (header, cols) = cli_run(vrpg, tmp_path, "paper-constant-current", "--duration", "5")
    df = vg.run("paper-constant-current", duration=5).to_pandas()
    assert list(df.columns) == header
    assert len(df) == summary["rows"]
    # pandas reads the CLI's file the same way (empty cells NaN).
    ref = pd.read_csv(tmp_path / "cli" / "paper-constant-current" / "timeseries.csv")
    pd.testing.assert_frame_equal(df, ref.astype("float64"), check_exact=True)
