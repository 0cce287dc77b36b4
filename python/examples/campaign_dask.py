"""A campaign on a local Dask cluster: current speed x guidance law x Monte Carlo seed, one row of
indices per run, then the mean steady-state cross-track error per law and speed.

The same code runs on a SLURM or PBS cluster: replace LocalCluster by dask_jobqueue's SLURMCluster
(docs/python.md, "On a cluster").

Run:  python python/examples/campaign_dask.py [--workers 2] [--duration 370]
"""

import argparse

import vrp_guidance as vg


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2, help="Dask worker processes")
    ap.add_argument("--duration", type=float, default=370.0, help="simulated time per run (s)")
    ap.add_argument("--seeds", type=int, default=3, help="Monte Carlo seeds per combination")
    a = ap.parse_args()

    from dask.distributed import Client, LocalCluster

    base = vg.Scenario.preset("paper-varying-current").with_field("duration", a.duration)
    jobs = vg.grid(
        base,
        {
            "current.speed": [0.1, 0.3, 0.5],
            "guidance.law": ["lnmpc", "vrp-pi", "ao-los"],
            "seed": list(range(1, a.seeds + 1)),
        },
    )
    with LocalCluster(n_workers=a.workers, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with Client(cluster) as client:
            table = vg.campaign(jobs, client.get_executor())
    print(f"{len(table)} runs")
    print(table.groupby(["guidance.law", "current.speed"])["ss_rms_y_e"].mean().unstack())


if __name__ == "__main__":
    main()
