#!/usr/bin/env python3
"""Benchmarks of the Python package (docs/python.md). Not a test: timing belongs in benchmarks.

overhead  Python's cost per run against the CLI: `vrp_guidance.run(PRESET)` in a warm interpreter (the
          call, the arrays, the summary) and in a fresh interpreter per run (`python -c`, import
          included) against `vrpg run PRESET` as a process (release build, start-up and CSV writing
          included), taken in turn; prints the medians and the medians of the pair-by-pair ratios. Also
          the one-time cost of `import vrp_guidance` in a fresh interpreter.
dask      Campaign throughput on a Dask LocalCluster with 2 worker processes against 1 (one thread
          each, processes=True): the same grid of >= 40 runs, cluster start-up excluded, one warm-up
          campaign per cluster; prints runs per second (median) and the ratio 2 vs 1, and as a reference
          the same grid in-process on 1 and 2 threads (what the machine gives two CPU-bound threads).

Usage (after `pip install "./python[test]"` and `cargo build --release -p vrpg`):
    python3 scripts/bench/python_package.py overhead [--repeats 9] [--preset paper-constant-current]
    python3 scripts/bench/python_package.py dask [--repeats 3] [--duration 370]
The machine is shared: quote medians, and the load average printed with them.
"""

import argparse
import os
import pathlib
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

REPO = pathlib.Path(__file__).resolve().parents[2]


def load():
    return " ".join(f"{x:.2f}" for x in os.getloadavg())


def overhead(a):
    import vrp_guidance as vg

    vrpg = a.vrpg or str(REPO / "target" / "release" / "vrpg")
    if not pathlib.Path(vrpg).exists():
        sys.exit(f"{vrpg} not found: cargo build --release -p vrpg (or --vrpg PATH)")
    tmp = pathlib.Path(tempfile.mkdtemp())
    try:
        def cli_once():
            out = tmp / "cli"
            t0 = time.perf_counter()
            subprocess.run([vrpg, "run", a.preset, "--out", str(out), "--force"], check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            return time.perf_counter() - t0

        def py_once():
            t0 = time.perf_counter()
            r = vg.run(a.preset)
            dt = time.perf_counter() - t0
            assert len(r) > 0
            return dt

        def cold_once():
            # A fresh interpreter per run, as a shell script would call the CLI: import included.
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", f"import vrp_guidance as vg; vg.run({a.preset!r})"], check=True)
            return time.perf_counter() - t0

        cli_once(), py_once(), cold_once()  # warm-up (page cache, CPU frequency)
        cli_t, py_t, ratios, cold_t, cold_ratios = [], [], [], [], []
        for _ in range(a.repeats):
            c = cli_once()
            p = py_once()
            k = cold_once()
            cli_t.append(c)
            py_t.append(p)
            cold_t.append(k)
            ratios.append(p / c)
            cold_ratios.append(k / c)
        imp = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "import vrp_guidance"], check=True)
            imp.append(time.perf_counter() - t0)
        base = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-c", "pass"], check=True)
            base.append(time.perf_counter() - t0)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    med = statistics.median
    print(f"preset {a.preset}, {a.repeats} pairs; load average {load()}")
    print(f"  vrpg run (process, release):       median {med(cli_t):.3f} s  (min {min(cli_t):.3f}, max {max(cli_t):.3f})")
    print(f"  vrp_guidance.run (warm, in-proc):  median {med(py_t):.3f} s  (min {min(py_t):.3f}, max {max(py_t):.3f})")
    print(f"  ratio Python / CLI, pair by pair:  median {med(ratios):.3f}  (min {min(ratios):.3f}, max {max(ratios):.3f})"
          f"  -> overhead {100 * (med(ratios) - 1):+.1f} %")
    print(f"  python -c 'vg.run(...)' (process): median {med(cold_t):.3f} s; ratio to the CLI, pair by pair:"
          f" median {med(cold_ratios):.3f} (min {min(cold_ratios):.3f}, max {max(cold_ratios):.3f})")
    print(f"  one-time `import vrp_guidance` in a fresh interpreter: median {med(imp) - med(base):.3f} s"
          f" beyond the bare interpreter's {med(base):.3f} s")


def dask_bench(a):
    import vrp_guidance as vg
    from dask.distributed import Client, LocalCluster

    base = vg.Scenario.preset(a.preset).with_field("duration", a.duration)
    jobs = vg.grid(base, {"current.speed": [0.1, 0.2, 0.3, 0.4, 0.5], "seed": list(range(1, a.seeds + 1))})
    assert len(jobs) >= 40, len(jobs)
    times = {}
    tables = {}
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
            with Client(cluster) as client:
                vg.campaign(jobs[: 2 * n], client.get_executor())  # warm-up: import in every worker
                ts = []
                for _ in range(a.repeats):
                    t0 = time.perf_counter()
                    tables[n] = vg.campaign(jobs, client.get_executor())
                    ts.append(time.perf_counter() - t0)
                times[n] = ts
    assert tables[1].equals(tables[2]), "the rows differ between 1 and 2 workers"
    # What the machine gives two CPU-bound threads right now (the same grid in-process, rayon, no Dask):
    # on a shared machine the 2-vs-1 ratio cannot exceed this one.
    local = {}
    for n in (1, 2):
        ts = []
        for _ in range(a.repeats):
            t0 = time.perf_counter()
            vg.campaign(jobs, threads=n)
            ts.append(time.perf_counter() - t0)
        local[n] = ts
    med = statistics.median
    print(f"grid of {len(jobs)} runs of {a.preset} ({a.duration} s each), {a.repeats} campaigns per cluster;"
          f" load average {load()}; {os.cpu_count()} CPUs")
    for n in (1, 2):
        print(f"  {n} worker(s): median {med(times[n]):.2f} s per campaign"
              f" ({' '.join(f'{t:.2f}' for t in times[n])}) = {len(jobs) / med(times[n]):.2f} runs/s")
    print(f"  throughput 2 workers vs 1: {med(times[1]) / med(times[2]):.2f}x (rows identical)")
    for n in (1, 2):
        print(f"  reference, in-process threads={n}: median {med(local[n]):.2f} s ({' '.join(f'{t:.2f}' for t in local[n])})")
    print(f"  reference ratio threads 2 vs 1: {med(local[1]) / med(local[2]):.2f}x;"
          f" Dask 1 worker vs in-process 1 thread: {med(times[1]) / med(local[1]):.3f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="what", required=True)
    o = sub.add_parser("overhead", help="vrp_guidance.run vs vrpg run")
    o.add_argument("--repeats", type=int, default=9)
    o.add_argument("--preset", default="paper-constant-current")
    o.add_argument("--vrpg", default=None, help="the CLI binary (default target/release/vrpg)")
    d = sub.add_parser("dask", help="campaign throughput, 2 Dask workers vs 1")
    d.add_argument("--repeats", type=int, default=3)
    d.add_argument("--preset", default="paper-varying-current")
    d.add_argument("--duration", type=float, default=370.0)
    d.add_argument("--seeds", type=int, default=8, help="seeds per current speed (5 speeds)")
    a = ap.parse_args()
    overhead(a) if a.what == "overhead" else dask_bench(a)


if __name__ == "__main__":
    main()
