"""`grid` and `campaign`: the grid is itertools.product of the axes; every row equals the metrics that
`vrpg run` writes for that job's scenario; the rows are identical in-process, on a process pool and on a
`dask.distributed.LocalCluster(n_workers=2, processes=True)`."""

import concurrent.futures
import itertools
import json
import multiprocessing

import pytest

import vrp_guidance as vg
from conftest import cli

AXES = {
    "current.speed": [0.1, 0.35],
    "seed": [1, 2],
    "guidance.law": ["lnmpc", "vrp-pi"],
}


@pytest.fixture(scope="module")
def jobs():
    base = vg.Scenario.preset("paper-varying-current").with_field("duration", 40.0)
    return vg.grid(base, AXES)


@pytest.fixture(scope="module")
def in_process(jobs):
    return vg.campaign(jobs)


def test_grid_is_the_product_of_the_axes(jobs):
    expect = list(itertools.product(*AXES.values()))
    assert [tuple(v for _, v in j.overrides) for j in jobs] == expect
    assert all([f for f, _ in j.overrides] == list(AXES) for j in jobs)
    j = jobs[5]  # (0.35, 1, "vrp-pi")
    d = j.scenario.to_dict()
    assert d["current"]["speed"] == 0.35 and d["seed"] == 1 and d["guidance"]["law"] == "vrp-pi"


def test_rows_equal_vrpg_run_of_each_job(vrpg, tmp_path, jobs, in_process):
    pd = pytest.importorskip("pandas")
    assert isinstance(in_process, pd.DataFrame) and len(in_process) == len(jobs)
    assert list(in_process.columns[:3]) == list(AXES)
    for i in (0, 3, 6):  # LNMPC and VRP-PI jobs, both speeds and seeds
        path = tmp_path / f"job{i}.toml"
        path.write_text(jobs[i].scenario.to_toml())
        out = tmp_path / f"out{i}"
        cli(vrpg, "run", str(path), "--out", str(out))
        (summary,) = [json.loads(p.read_text()) for p in out.glob("*/summary.json")]
        row = in_process.iloc[i].to_dict()
        metrics = dict(summary["metrics"])
        assert metrics.pop("solve_times") is None  # wall clock: in neither
        assert set(metrics) <= set(row)
        for k, v in metrics.items():
            assert row[k] == v, (i, k)
        for f, v in jobs[i].overrides:
            assert row[f] == v


def test_process_pool_gives_the_same_rows(jobs, in_process):
    ctx = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=2, mp_context=ctx) as ex:
        rows = vg.campaign(jobs, ex)
    assert rows.equals(in_process)


def test_dask_local_cluster_gives_the_same_rows(jobs, in_process):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        rows = vg.campaign(jobs, client.get_executor())
        workers = client.run(lambda: __import__("os").getpid())
    assert len(set(workers.values())) == 2  # two worker processes
    assert rows.equals(in_process)


def test_threads_do_not_change_the_rows(jobs, in_process):
    assert vg.campaign(jobs, threads=1).equals(in_process)


def test_without_pandas_rows_are_dicts(jobs, monkeypatch):
    import builtins

    real = builtins.__import__

    def no_pandas(name, *a, **k):
        if name == "pandas":
            raise ImportError("no pandas")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_pandas)
    rows = vg.campaign(jobs[:2])
    assert isinstance(rows, list) and rows[1]["guidance.law"] == "vrp-pi" and "iae_y" in rows[1]
