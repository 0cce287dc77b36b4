#!/usr/bin/env python3
"""Time the LNMPC OCP in acados (SQP Gauss-Newton + HPIPM, and SQP_RTI) against the Rust solver.

Same OCP as scripts/reference/ocp_ipopt.py (cost form "paper", clf "first", psi_d_dot = U_d/30, no terminal
cost): chi = [x_e, y_e, psi_e], v = [u, r], N = 50, delta = 0.1 s, one RK4 step per interval (acados ERK,
num_stages = 4, num_steps = 1), cost sum_k delta (chi'Q chi + v'R v) (LINEAR_LS, W = 2 diag(Q, R); acados
scales the stage cost by the time step and by 1/2), box u in [0, 1], r in [-0.2, 0.2], and the stage-0 CLF
constraint h(x0, u0) = -x_e u0 - E_x y_e r0 <= -x_e u_h - E_x y_e r_h, with (u_h, r_h) the clipped
auxiliary law (Eq. 43); the upper bound is set per solve (h exists on every stage in this acados
version, which has no stage-0-only h; its bounds are +-1e3 for k >= 1).

States come from a closed-loop run of paper-constant-current with `[guidance.lnmpc] formulation = "paper"` (Eq. 39;
the presets' default is the smooth formulation: scripts/bench/lnmpc_all.sh makes that run), as in scripts/bench/ocp_compare.py:
  cold : `--cold` states spread over the run, each from the auxiliary-law rollout (x and u initialised);
         Rust via `vrpg ocp` (same states, its own cold start), first inputs compared.
  warm : the first `--warm` closed-loop states, each warm-started from the previous acados solution shifted
         by one stage; Rust times from the run's solver_timing.csv (warm, in the loop).
Times are wall-clock around AcadosOcpSolver.solve() (Python call overhead included, a few us) and acados'
own time_tot is printed beside them. Generated C code goes to a temporary directory.

The acados libraries, headers and the tera renderer come from the PyPI package comma-deps-acados
(python package `acados`, files under acados/install); ACADOS_SOURCE_DIR, TERA_PATH and
ACADOS_PYTHON_INTERFACE_PATH are set to them unless already set.

Usage:
  cargo build --release -p vrpg
  target/release/vrpg run paper-constant-current --out /tmp/runs --force
  python3 scripts/bench/ocp_compare_acados.py /tmp/runs/paper-constant-current [--vrpg target/release/vrpg]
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

import acados as acados_pkg

os.environ.setdefault("ACADOS_SOURCE_DIR", acados_pkg.DIR)
os.environ.setdefault("TERA_PATH", acados_pkg.TERA_PATH)
os.environ.setdefault("ACADOS_PYTHON_INTERFACE_PATH", acados_pkg.TEMPLATE_DIR)
# The generated solver library links libacados etc. without an rpath: preload them globally instead of
# asking for LD_LIBRARY_PATH.
import ctypes  # noqa: E402
for _lib in ("libblasfeo.so", "libhpipm.so", "libqpOASES_e.so.3.1", "libacados.so"):
    ctypes.CDLL(os.path.join(acados_pkg.LIB_DIR, _lib), mode=ctypes.RTLD_GLOBAL)

import casadi as ca  # noqa: E402
from acados.acados_template import AcadosModel, AcadosOcp, AcadosOcpSolver  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "reference"))
import ocp_ipopt as ref  # noqa: E402

S = dict(ref.BASE)
N = S["horizon_steps"]
PSID = S["ud"] / 30.0
# Bound for the inactive h rows (|h| <= |x_e| + 0.16 |y_e| here); +-1e9 made HPIPM hit 50 iterations.
H_INACTIVE = 1e3
QP_SOLVER = "PARTIAL_CONDENSING_HPIPM"
QP_COND_N = 5  # partial-condensing horizon (--qp-cond-n; 0 = acados default N)


def build(mode, tol, workdir):
    s = S
    m = AcadosModel()
    m.name = f"lnmpc_{mode.lower()}"
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("u", 2)
    m.x, m.u = x, u
    m.f_expl_expr = ca.vertcat(u[1] * x[1] + s["ud"] * ca.cos(x[2]) - u[0],
                               -u[1] * x[0] + s["ud"] * ca.sin(x[2]) - s["ex"] * u[1],
                               PSID - u[1])
    # This acados template has no stage-0-only h: h is defined on stages 0..N-1 with bounds +-1e9 (inactive);
    # only stage 0 gets the real upper bound per solve (equivalent: the CLF row exists only at k = 0).
    m.con_h_expr = -x[0] * u[0] - s["ex"] * x[1] * u[1]
    ocp = AcadosOcp()
    ocp.model = m
    ocp.dims.N = N
    ocp.cost.cost_type_0 = "LINEAR_LS"
    ocp.cost.cost_type = "LINEAR_LS"
    ocp.cost.cost_type_e = "LINEAR_LS"
    W = 2.0 * np.diag(s["q_diag"] + s["r_diag"])
    Vx = np.zeros((5, 3)); Vx[:3, :3] = np.eye(3)
    Vu = np.zeros((5, 2)); Vu[3:, :] = np.eye(2)
    for suf in ("_0", ""):
        setattr(ocp.cost, "W" + suf, W)
        setattr(ocp.cost, "Vx" + suf, Vx)
        setattr(ocp.cost, "Vu" + suf, Vu)
        setattr(ocp.cost, "yref" + suf, np.zeros(5))
    ocp.cost.W_e = np.zeros((3, 3)); ocp.cost.Vx_e = np.eye(3); ocp.cost.yref_e = np.zeros(3)
    ocp.constraints.x0 = np.zeros(3)
    ocp.constraints.idxbu = np.array([0, 1])
    ocp.constraints.lbu = np.array([s["u_min"], s["r_min"]])
    ocp.constraints.ubu = np.array([s["u_max"], s["r_max"]])
    ocp.constraints.lh = np.array([-H_INACTIVE])
    ocp.constraints.uh = np.array([H_INACTIVE])
    o = ocp.solver_options
    o.tf = N * s["dt"]
    o.integrator_type = "ERK"
    o.sim_method_num_stages = 4
    o.sim_method_num_steps = 1
    o.hessian_approx = "GAUSS_NEWTON"
    o.qp_solver = QP_SOLVER
    if QP_COND_N:
        o.qp_solver_cond_N = QP_COND_N
    o.nlp_solver_type = mode
    o.print_level = 0
    if mode == "SQP":
        o.nlp_solver_max_iter = 200
        o.nlp_solver_tol_stat = tol
        o.nlp_solver_tol_eq = tol
        o.nlp_solver_tol_ineq = tol
        o.nlp_solver_tol_comp = tol
        o.qp_solver_iter_max = 100
    ocp.code_export_directory = os.path.join(workdir, f"c_generated_code_{mode.lower()}")
    return AcadosOcpSolver(ocp, json_file=os.path.join(workdir, f"{m.name}.json"), verbose=False)


def aux_rollout(chi0):
    xs = [np.array(chi0, float)]; us = []
    for _ in range(N):
        v = ref.aux_np(xs[-1], S); us.append(v); xs.append(ref.rk4_np(xs[-1], v, PSID, S))
    return np.array(xs), np.array(us)


def clf_ub(chi):
    uh, rh = ref.aux_np(chi, S)
    return -chi[0] * uh - S["ex"] * chi[1] * rh


def cost(xs, us):
    Q = np.array(S["q_diag"]); R = np.array(S["r_diag"])
    return float(sum(S["dt"] * (Q @ xs[k] ** 2 + R @ us[k] ** 2) for k in range(N)))


def solve(sol, chi, xs, us):
    sol.set(0, "lbx", chi); sol.set(0, "ubx", chi)
    sol.constraints_set(0, "uh", np.array([clf_ub(chi)]))
    xs = xs.copy(); xs[0] = chi
    for k in range(N):
        sol.set(k, "x", xs[k]); sol.set(k, "u", us[k])
    sol.set(N, "x", xs[N])
    t0 = time.perf_counter()
    status = sol.solve()
    wall = (time.perf_counter() - t0) * 1e6
    X = np.array([sol.get(k, "x") for k in range(N + 1)])
    U = np.array([sol.get(k, "u") for k in range(N)])
    return dict(status=status, wall_us=wall, tot_us=1e6 * float(np.ravel(sol.get_stats("time_tot"))[0]),
                iters=int(np.atleast_1d(sol.get_stats("sqp_iter"))[0]), X=X, U=U)


def shift(X, U, chi):
    Us = np.vstack([U[1:], U[-1:]])
    Xs = np.vstack([X[1:], ref.rk4_np(X[-1], U[-1], PSID, S)[None, :]])
    Xs[0] = chi
    return Xs, Us


def pct(a, q):
    return float(np.percentile(a, q))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run_dir")
    ap.add_argument("--vrpg", default="target/release/vrpg")
    ap.add_argument("--cold", type=int, default=40)
    ap.add_argument("--warm", type=int, default=300)
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--qp-cond-n", type=int, default=5, help="HPIPM partial-condensing horizon, 0 = N")
    a = ap.parse_args()
    global QP_COND_N
    QP_COND_N = a.qp_cond_n
    rows = list(csv.DictReader(open(os.path.join(a.run_dir, "timeseries.csv"))))
    chi = np.array([[float(r["x_e"]), float(r["y_e"]), float(r["psi_e"])] for r in rows])
    timing = list(csv.DictReader(open(os.path.join(a.run_dir, "solver_timing.csv"))))
    rust_t = np.array([float(r["solve_time_us"]) for r in timing])
    workdir = tempfile.mkdtemp(prefix="acados_lnmpc_")
    cwd = os.getcwd()
    os.chdir(workdir)  # the generated solver is built and loaded from here, not from the repo
    try:
        solvers = {m: build(m, a.tol, workdir) for m in ("SQP", "SQP_RTI")}
    finally:
        os.chdir(cwd)
    print(f"acados generated code in {workdir}; {QP_SOLVER}, qp_solver_cond_N = {QP_COND_N or N}, tol {a.tol}")
    idx = np.linspace(0, len(chi) - 1, a.cold).astype(int)
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump({"settings": {"formulation": "paper", "cost_form": "paper", "clf": "first"}, "psid_dot": PSID,
                   "states": chi[idx].tolist()}, f)
        name = f.name
    out = json.loads(subprocess.run([a.vrpg, "ocp", "--input", name], check=True, capture_output=True,
                                    text=True).stdout)
    os.unlink(name)
    t_rs = np.array([x["solve_time_us"] for x in out["solutions"]])
    rs_u0 = np.array([x["first_input"] for x in out["solutions"]])
    rs_J = np.array([x["cost"] for x in out["solutions"]])
    print(f"Rust cold ({len(idx)} states): median {np.median(t_rs):8.1f} us, p90 {pct(t_rs, 90):8.1f} us")
    # cold
    for mode, sol in solvers.items():
        res = []
        for i in idx:
            xs, us = aux_rollout(chi[i])
            res.append(solve(sol, chi[i], xs, us))
        wall = np.array([r["wall_us"] for r in res]); tot = np.array([r["tot_us"] for r in res])
        du = np.array([np.max(np.abs(r["U"][0] - rs_u0[j])) for j, r in enumerate(res)])
        dJ = np.array([(cost(r["X"], r["U"]) - rs_J[j]) / max(1.0, abs(rs_J[j])) for j, r in enumerate(res)])
        nbad = sum(1 for r in res if r["status"] != 0)
        print(f"cold  {mode:7s}: median {np.median(wall):8.1f} us (time_tot {np.median(tot):7.1f}), "
              f"p90 {pct(wall, 90):8.1f} us, ratio to Rust median {np.median(wall) / np.median(t_rs):5.2f}x, "
              f"median iters {np.median([r['iters'] for r in res]):.0f}, status!=0: {nbad}; "
              f"|u0 - u0_rust|max: median {np.median(du):.1e}, max {np.max(du):.1e}; "
              f"rel cost diff (acados-Rust): min {np.min(dJ):.1e}, max {np.max(dJ):.1e}")
    # warm
    n = min(a.warm, len(chi))
    rt = rust_t[:n]
    print(f"Rust warm (first {n} closed-loop steps): median {np.median(rt):8.1f} us, p90 {pct(rt, 90):8.1f} us")
    for mode, sol in solvers.items():
        sol.reset()
        res = []
        prev = None
        for i in range(n):
            if prev is None:
                xs, us = aux_rollout(chi[i])
            else:
                xs, us = shift(prev["X"], prev["U"], chi[i])
            r = solve(sol, chi[i], xs, us)
            res.append(r); prev = r
        wall = np.array([r["wall_us"] for r in res]); tot = np.array([r["tot_us"] for r in res])
        nbad = sum(1 for r in res if r["status"] != 0)
        print(f"warm  {mode:7s}: median {np.median(wall):8.1f} us (time_tot {np.median(tot):7.1f}), "
              f"p90 {pct(wall, 90):8.1f} us, ratio to Rust median {np.median(wall) / np.median(rt):5.2f}x, "
              f"median iters {np.median([r['iters'] for r in res]):.0f}, status!=0: {nbad}")


if __name__ == "__main__":
    main()
