#!/usr/bin/env python3
"""Time the same LNMPC OCP in CasADi/IPOPT and in the Rust solver, and print the ratios.

States come from a closed-loop run of paper-constant-current with `[guidance.lnmpc] formulation = "paper"` (Eq. 39;
the presets' default is the smooth formulation: scripts/bench/lnmpc_all.sh makes that run), so both solvers see the states the
loop sees. Two comparisons:
  cold : a sample of states, each solved from the auxiliary-law rollout; Rust via `vrpg ocp` (same JSON
         problem), IPOPT via CasADi (tol 1e-8 here, a fair "converged" setting, not the 1e-10 of the fixture).
  warm : consecutive closed-loop states; IPOPT warm-started from its previous solution shifted by one stage
         (primal and multipliers); Rust times are the ones recorded in the run's CSV (warm, in the loop).
acados (PyPI comma-deps-acados) is compared by scripts/bench/ocp_compare_acados.py (see BENCHMARKS.md).

Usage:
  cargo build --release -p vrpg
  target/release/vrpg run paper-constant-current --out /tmp/runs --force
  python3 scripts/bench/ocp_compare.py /tmp/runs/paper-constant-current [--vrpg target/release/vrpg]
"""
import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reference"))
import ocp_ipopt as ref  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--vrpg", default="target/release/vrpg")
    ap.add_argument("--cold", type=int, default=40)
    ap.add_argument("--warm", type=int, default=300)
    a = ap.parse_args()
    rows = list(csv.DictReader(open(os.path.join(a.run_dir, "timeseries.csv"))))
    chi = np.array([[float(r["x_e"]), float(r["y_e"]), float(r["psi_e"])] for r in rows])
    # Wall-clock solve times live beside the time series (they are not deterministic).
    timing = list(csv.DictReader(open(os.path.join(a.run_dir, "solver_timing.csv"))))
    rust_t = np.array([float(r["solve_time_us"]) for r in timing])
    s = dict(ref.BASE)
    psid = s["ud"] / 30.0
    ocp = ref.Ocp(s, "paper", "first", psid)
    ocp.opti.solver("ipopt", {"print_time": False}, {"tol": 1e-8, "print_level": 0, "sb": "yes", "max_iter": 3000})
    # cold
    idx = np.linspace(0, len(chi) - 1, a.cold).astype(int)
    t_ip = []
    for i in idx:
        st = ocp.starts(chi[i].tolist(), np.random.default_rng(0))
        r = ocp.solve(chi[i].tolist(), st[0][1])
        t_ip.append(r["time_s"] * 1e6)
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump({"settings": {"formulation": "paper", "cost_form": "paper", "clf": "first"}, "psid_dot": psid,
                   "states": chi[idx].tolist()}, f)
        name = f.name
    out = json.loads(subprocess.run([a.vrpg, "ocp", "--input", name], check=True, capture_output=True,
                                    text=True).stdout)
    t_rs = [x["solve_time_us"] for x in out["solutions"]]
    print(f"cold  ({len(idx)} states): IPOPT median {np.median(t_ip):9.1f} us, Rust median {np.median(t_rs):8.1f} us,"
          f" ratio {np.median(t_ip) / np.median(t_rs):6.1f}x")
    # warm
    opti = ocp.opti
    n = min(a.warm, len(chi))
    t_w = []
    prev = None
    for i in range(n):
        opti.set_value(ocp.x0, chi[i])
        if prev is None:
            st = ocp.starts(chi[i].tolist(), np.random.default_rng(0))[0][1]
            opti.set_initial(ocp.U, np.array(st).T)
            opti.set_initial(ocp.X, ocp.rollout(chi[i], st))
        else:
            U, X, lam = prev
            Us = np.hstack([U[:, 1:], U[:, -1:]])
            opti.set_initial(ocp.U, Us)
            opti.set_initial(ocp.X, ocp.rollout(chi[i], Us.T))
            opti.set_initial(opti.lam_g, lam)
        t0 = time.perf_counter()
        sol = opti.solve()
        t_w.append((time.perf_counter() - t0) * 1e6)
        prev = (np.array(sol.value(ocp.U)).reshape(2, -1), None, sol.value(opti.lam_g))
    rt = rust_t[:n]
    print(f"warm  (first {n} closed-loop steps): IPOPT median {np.median(t_w):9.1f} us, Rust median {np.median(rt):8.1f} us,"
          f" ratio {np.median(t_w) / np.median(rt):6.1f}x")


if __name__ == "__main__":
    main()
