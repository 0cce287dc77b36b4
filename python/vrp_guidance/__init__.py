"""vrp_guidance: virtual-reference-point guidance of underactuated marine vehicles, from Python.

The same Rust core and the same study layer as the ``vrpg`` command line: a scenario validates with the
same field-level messages, :func:`run` gives the numbers ``vrpg run`` writes, :func:`solve_ocp` is
``vrpg ocp``, and :func:`campaign` runs a :func:`grid` of dotted-field overrides in-process or on any
``concurrent.futures.Executor`` (a process pool, ``dask.distributed.Client.get_executor()``).

Units are SI (m, s, rad, N, N·m), angles in radians except where a scenario key says ``_deg``; the
frame is NED (x North, y East, ψ from North, clockwise positive). The guide is ``docs/python.md``.
"""

from __future__ import annotations

import os
from typing import Any, Dict, Iterable, List, Mapping, Optional, Sequence, Union

import numpy as np

from . import _core
from ._core import (
    CSV_COLUMNS,
    GuidanceSystem,
    HeadingFilter,
    InnerLoop,
    Job,
    PositionFilter,
    Scenario,
)

__version__: str = _core.__version__

HORIZON_COLUMNS = ["t", "stage", "x", "y", "psi"]
"""The columns of ``horizon.csv`` and :attr:`Run.horizon`."""

__all__ = [
    "CSV_COLUMNS",
    "HORIZON_COLUMNS",
    "GuidanceSystem",
    "HeadingFilter",
    "InnerLoop",
    "Job",
    "PositionFilter",
    "Run",
    "Scenario",
    "campaign",
    "components",
    "grid",
    "presets",
    "run",
    "solve_ocp",
]

ScenarioLike = Union[Scenario, str, "os.PathLike[str]", Mapping[str, Any]]


def presets() -> List[str]:
    """The built-in scenario presets, in ``vrpg presets`` order."""
    return list(_core.presets())


def components() -> Dict[str, Dict[str, str]]:
    """The registries by kind (``guidance``, ``inner_loop``, ``observer``, ``vehicle``): name → description."""
    return _core.components()


def _scenario(scenario: ScenarioLike) -> Scenario:
    """A :class:`Scenario` from a Scenario, a preset name, a TOML file path or a dict."""
    if isinstance(scenario, Scenario):
        return scenario
    if isinstance(scenario, Mapping):
        return Scenario.from_dict(dict(scenario))
    if isinstance(scenario, (str, os.PathLike)):
        return Scenario.load(os.fspath(scenario))
    raise TypeError(
        f"scenario: expected a Scenario, a preset name, a TOML file path or a dict, not {type(scenario).__name__}"
    )


class Run:
    """One finished run: the time series, the indices and the summary of ``vrpg run``.

    Attributes:
        scenario: the scenario that ran (overrides applied).
        timeseries: column name → ``numpy.ndarray`` of float64, one entry per recorded guidance step; the
            columns and units of ``timeseries.csv`` (``docs/outputs.md``); NaN where the CSV cell is empty.
        summary: the ``summary.json`` document (counters, final errors, metrics, vehicle, resolved config).
        metrics: ``summary["metrics"]``: the core's indices (IAE, ISE, steady-state errors, effort,
            saturation, …; solve times excluded), or ``{"not_computed": reason}``.
        horizon: the LNMPC's predicted trajectories every 5th guidance step, the columns of
            ``horizon.csv``: ``t`` (s), ``stage`` (k = 0 … N), ``x``, ``y`` (m), ``psi`` (rad); empty arrays for a
            law that predicts nothing.
    """

    __slots__ = ("scenario", "timeseries", "summary", "metrics", "horizon")

    def __init__(
        self,
        scenario: Scenario,
        timeseries: Dict[str, np.ndarray],
        summary: Dict[str, Any],
        horizon: Optional[Dict[str, np.ndarray]] = None,
    ):
        self.scenario = scenario
        self.timeseries = timeseries
        self.summary = summary
        self.metrics: Dict[str, Any] = summary["metrics"]
        self.horizon: Dict[str, np.ndarray] = horizon or {
            c: np.empty(0) for c in HORIZON_COLUMNS
        }

    @property
    def columns(self) -> List[str]:
        """The time-series column names, in CSV order."""
        return list(self.timeseries)

    def to_pandas(self):
        """The time series as a ``pandas.DataFrame`` (pandas is optional: ``pip install pandas``)."""
        try:
            import pandas as pd
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("Run.to_pandas needs pandas: pip install pandas") from e
        return pd.DataFrame(self.timeseries, columns=self.columns)

    def __len__(self) -> int:
        return len(self.timeseries["t"])

    def __repr__(self) -> str:
        return f"Run({self.scenario.name!r}, {len(self)} samples, duration_s={self.summary['duration_s']})"


def run(
    scenario: ScenarioLike,
    *,
    guidance: Optional[str] = None,
    inner_loop: Optional[str] = None,
    observer: Optional[str] = None,
    vehicle: Optional[str] = None,
    duration: Optional[float] = None,
    seed: Optional[int] = None,
    allow_large: bool = False,
) -> Run:
    """Simulate ``scenario`` as ``vrpg run`` does, keeping the samples in memory.

    Args:
        scenario: a :class:`Scenario`, a preset name, a TOML file path or a dict of the file's sections.
        guidance: override ``guidance.law`` (``components()["guidance"]``).
        inner_loop: override ``inner_loop.kind``.
        observer: override ``observer.kind``.
        vehicle: override ``vehicle.preset``.
        duration: override the duration (s).
        seed: override the seed.
        allow_large: hold more than 2 GB of samples (refused otherwise, before the run starts).

    The GIL is released while the run computes. Bad input raises ``ValueError`` with the CLI's message.
    """
    s = _scenario(scenario)
    ran, columns, buffers, summary, horizon = _core.run(
        s, guidance, inner_loop, observer, vehicle, duration, seed, allow_large
    )
    ts = {c: np.frombuffer(b, dtype=np.float64) for c, b in zip(columns, buffers)}
    hz = {c: np.frombuffer(b, dtype=np.float64) for c, b in zip(HORIZON_COLUMNS, horizon)}
    return Run(ran, ts, summary, hz)


def solve_ocp(
    settings: Optional[Mapping[str, Any]],
    states: Union[Sequence[Sequence[float]], np.ndarray],
    psid_dot: Union[None, float, Sequence[float], np.ndarray] = None,
) -> Dict[str, Any]:
    """Solve the LNMPC optimal control problem (paper Eq. 39) at each state, as ``vrpg ocp`` does.

    Args:
        settings: the keys of ``docs/ocp-json.md`` (``horizon_steps``, ``dt`` (s), ``q_diag``, ``r_diag``,
            ``u_min``/``u_max`` (m/s), ``r_min``/``r_max`` (rad/s), ``k1``, ``k2``, ``ud`` (m/s), ``ex`` (m), …);
            every key optional, defaults as in the paper preset. ``None`` for all defaults.
        states: ``[[x_e (m), y_e (m), psi_e (rad)], …]``, each solved from a cold start.
        psid_dot: ψ̇_d (rad/s): one number for every stage or one per stage; default 0.

    Returns:
        ``{"settings": every key resolved, "solutions": [{"state", "first_input", "cost", "inputs",
        "status", "iterations", "solve_time_us", "clf_active", "residual", "predicted_states"}, …]}``.
    """
    doc: Dict[str, Any] = {"settings": dict(settings or {}), "states": states}
    if psid_dot is not None:
        doc["psid_dot"] = psid_dot
    return _core.solve_ocp_document(doc)


def grid(scenario: ScenarioLike, axes: Mapping[str, Iterable[Any]]) -> List[Job]:
    """Expand dotted-field overrides into jobs: the Cartesian product of ``axes`` over ``scenario``.

    ``axes`` maps a dotted field of the scenario file (``"current.speed"``, ``"guidance.law"``,
    ``"guidance.lnmpc.horizon_steps"``, ``"seed"``) to its values; the last axis varies fastest (the order
    of ``itertools.product``). Every job is validated here, so a bad value fails before anything runs, with
    a ``ValueError`` naming the field and the value.
    """
    return _core.grid(_scenario(scenario), [(f, list(v)) for f, v in axes.items()])


def _run_job(job: Job) -> Dict[str, Any]:
    # Module-level, so that executors pickle it by reference (vrp_guidance._run_job).
    return _core.run_job(job)


def campaign(jobs: Iterable[Job], executor: Any = None, *, threads: Optional[int] = None):
    """Run every job; one row of metrics per job, in job order, identical whatever the executor.

    Args:
        jobs: :class:`Job` objects (usually from :func:`grid`).
        executor: anything with the ``concurrent.futures.Executor`` interface (its ``map`` is used):
            ``dask.distributed.Client(...).get_executor()``, a ``ProcessPoolExecutor``; ``None`` runs
            in this process on ``threads`` threads (default: the CPUs), without the GIL.
        threads: worker threads for ``executor=None``.

    Returns:
        a ``pandas.DataFrame`` when pandas is installed, else a list of dicts: the override columns
        (by field), then the core's indices (sorted by name; solve times excluded).
    """
    jobs = list(jobs)
    for i, j in enumerate(jobs):
        if not isinstance(j, Job):
            raise TypeError(f"jobs[{i}]: expected a vrp_guidance.Job, not {type(j).__name__}")
    if executor is None:
        n = threads if threads is not None else (os.cpu_count() or 1)
        if not isinstance(n, int) or n < 1:
            raise ValueError(f"threads = {threads!r}: must be an integer >= 1")
        rows = _core.run_jobs(jobs, n)
    else:
        rows = list(executor.map(_run_job, jobs))
    try:
        import pandas as pd
    except ImportError:
        return rows
    return pd.DataFrame(rows)
