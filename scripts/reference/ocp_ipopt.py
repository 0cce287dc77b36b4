#!/usr/bin/env python3
"""Independent reference for the LNMPC optimal control problem (paper Eq. 39 with dynamics Eq. 36).

Solves the OCP with CasADi + IPOPT (multiple shooting, exact Hessian, tol 1e-10) at a seeded set of states,
for every cost form x CLF option, with psi_d_dot = U_d/30 and 0, and writes
crates/vrp-guidance/tests/fixtures/lnmpc_ipopt.json.  The Rust code is not used here: the problem is written
again from paper Eqs. (36), (39), (43) and docs/design/ocp.md, docs/solver.md.

Problem (per stage k = 0..N-1, inputs piecewise constant, one RK4 step per delta):
  chi = [x_e, y_e, psi_e], v = [u, r]
  x_e' = r y_e + U_d cos psi_e - u
  y_e' = -r x_e + U_d sin psi_e - E_x r
  psi_e' = w_k - r                      (w_k = psi_d_dot on stage k)
  J = sum_k delta (chi_k' Q chi_k + (v_k - vref_k)' R (v_k - vref_k)) + chi_N' P chi_N
      [+ sum_{k>=1} delta rho s_k^2 for clf = "all"]
  vref = 0 ("paper") or [U_d, w_k] ("deviation")
  box u in [u_min, u_max], r in [r_min, r_max]
  CLF (docs/design/ocp.md): g(chi, v) = x (u_h - u) + y E_x (r_h - r) <= 0 with (u_h, r_h) = clip(Eq. 43),
    "first": hard at k = 0; "all": hard at k = 0 and softened g_k <= s_k, s_k >= 0 for k >= 1; "off": none.

Several starts per state (auxiliary-law rollout, steady input, zeros; two more seeded random
sequences for clf = all); the best
objective is kept and every local minimum found is listed, so the Rust test compares against the better one.

Usage (the committed fixtures):
  python3 scripts/reference/ocp_ipopt.py --clf first off
  python3 scripts/reference/ocp_ipopt.py --clf all --max-iter 500 \
      --out crates/vrp-guidance/tests/fixtures/lnmpc_ipopt_clf_all.json
  python3 scripts/reference/ocp_ipopt.py --far 1000 \
      --out crates/vrp-guidance/tests/fixtures/lnmpc_ipopt_far.json
  python3 scripts/reference/ocp_ipopt.py --far 200 --seed 12 \
      --out crates/vrp-guidance/tests/fixtures/lnmpc_ipopt_far_holdout.json

--far N: N seeded states far from the path (x_e, y_e uniform in [-10, 10] m, psi_e in [-pi/2, pi/2]),
both cost forms, clf = first, psi_d_dot = U_d/30, three starts per state (auxiliary-law rollout, steady
input, zeros); only the best cost, its first input and the distinct local
minima are written (a compact fixture for the Rust far-state test).
"""
import argparse
import json
import math
import os
import sys
import time

import casadi as ca
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.abspath(os.path.join(HERE, "..", ".."))
DEFAULT_OUT = os.path.join(ROOT, "crates", "vrp-guidance", "tests", "fixtures", "lnmpc_ipopt.json")

BASE = dict(
    horizon_steps=50, dt=0.1, q_diag=[5.0, 5.0, 8.0], r_diag=[1.2, 1.2], terminal_diag=None,
    u_min=0.0, u_max=1.0, r_min=-0.2, r_max=0.2, k1=0.8, k2=1.0, ud=0.5, ex=0.8,
    clf_soft_weight=1000.0,
)


def clip(x, lo, hi):
    return ca.fmin(ca.fmax(x, lo), hi)


def aux_law(chi, s):
    """Eq. (43) clipped into the box."""
    u = s["ud"] * ca.cos(chi[2]) + s["k1"] * chi[0]
    r = (s["ud"] * ca.sin(chi[2]) + s["k2"] * chi[1]) / s["ex"]
    return clip(u, s["u_min"], s["u_max"]), clip(r, s["r_min"], s["r_max"])


def clf_g(chi, v, s):
    uh, rh = aux_law(chi, s)
    return chi[0] * (uh - v[0]) + chi[1] * s["ex"] * (rh - v[1])


def rk4_step(chi, v, w, s):
    def f(c):
        return ca.vertcat(v[1] * c[1] + s["ud"] * ca.cos(c[2]) - v[0],
                          -v[1] * c[0] + s["ud"] * ca.sin(c[2]) - s["ex"] * v[1],
                          w - v[1])
    h = s["dt"]
    k1 = f(chi)
    k2 = f(chi + 0.5 * h * k1)
    k3 = f(chi + 0.5 * h * k2)
    k4 = f(chi + h * k3)
    return chi + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def rk4_np(chi, v, w, s):
    def f(c):
        return np.array([v[1] * c[1] + s["ud"] * math.cos(c[2]) - v[0],
                         -v[1] * c[0] + s["ud"] * math.sin(c[2]) - s["ex"] * v[1],
                         w - v[1]])
    h = s["dt"]
    k1 = f(chi); k2 = f(chi + 0.5 * h * k1); k3 = f(chi + 0.5 * h * k2); k4 = f(chi + h * k3)
    return chi + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def aux_np(chi, s):
    u = s["ud"] * math.cos(chi[2]) + s["k1"] * chi[0]
    r = (s["ud"] * math.sin(chi[2]) + s["k2"] * chi[1]) / s["ex"]
    return [min(max(u, s["u_min"]), s["u_max"]), min(max(r, s["r_min"]), s["r_max"])]


class Ocp:
    def __init__(self, s, cost_form, clf, psid, max_iter=3000):
        self.s, self.cost_form, self.clf, self.psid = s, cost_form, clf, psid
        N = s["horizon_steps"]
        opti = ca.Opti()
        X = opti.variable(3, N + 1)
        U = opti.variable(2, N)
        x0 = opti.parameter(3)
        Q = np.diag(s["q_diag"]); R = np.diag(s["r_diag"])
        J = 0
        S = None
        if clf == "all":
            S = opti.variable(1, N - 1)
            opti.subject_to(S >= 0)
        opti.subject_to(X[:, 0] == x0)
        for k in range(N):
            w = psid
            vref = np.zeros(2) if cost_form == "paper" else np.array([s["ud"], w])
            dv = U[:, k] - vref
            J += s["dt"] * (ca.mtimes([X[:, k].T, Q, X[:, k]]) + ca.mtimes([dv.T, R, dv]))
            opti.subject_to(X[:, k + 1] == rk4_step(X[:, k], U[:, k], w, s))
            opti.subject_to(opti.bounded(s["u_min"], U[0, k], s["u_max"]))
            opti.subject_to(opti.bounded(s["r_min"], U[1, k], s["r_max"]))
            if k == 0 and clf in ("first", "all"):
                opti.subject_to(clf_g(X[:, 0], U[:, 0], s) <= 0)
            if k >= 1 and clf == "all":
                opti.subject_to(clf_g(X[:, k], U[:, k], s) <= S[0, k - 1])
                J += s["dt"] * s["clf_soft_weight"] * S[0, k - 1] ** 2
        if s["terminal_diag"] is not None:
            P = np.diag(s["terminal_diag"])
            J += ca.mtimes([X[:, N].T, P, X[:, N]])
        opti.minimize(J)
        opti.solver("ipopt", {"print_time": False},
                    {"tol": 1e-10, "acceptable_tol": 1e-10, "acceptable_iter": 0, "max_iter": max_iter,
                     "print_level": 0, "sb": "yes", "mu_strategy": "adaptive", "bound_relax_factor": 0.0,
                     "constr_viol_tol": 1e-12})
        self.opti, self.X, self.U, self.S, self.x0, self.J = opti, X, U, S, x0, J

    def rollout(self, chi0, useq):
        s = self.s
        xs = [np.array(chi0, float)]
        for u in useq:
            xs.append(rk4_np(xs[-1], u, self.psid, s))
        return np.array(xs).T

    def starts(self, chi0, rng):
        s = self.s
        N = s["horizon_steps"]
        # 1. auxiliary law in closed loop over the horizon (the Rust solver's cold start)
        xs = [np.array(chi0, float)]; us = []
        for _ in range(N):
            u = aux_np(xs[-1], s); us.append(u); xs.append(rk4_np(xs[-1], u, self.psid, s))
        out = [("aux", np.array(us))]
        out.append(("steady", np.tile([s["ud"], self.psid], (N, 1))))
        out.append(("zeros", np.tile([0.0, 0.0], (N, 1))))
        # Random starts only where several local minima are expected (CLF at every stage, docs/design/ocp.md).
        for i in range(2 if self.clf == "all" else 0):
            out.append((f"random{i}", np.column_stack([rng.uniform(s["u_min"], s["u_max"], N),
                                                       rng.uniform(s["r_min"], s["r_max"], N)])))
        return out

    def solve(self, chi0, useq):
        opti = self.opti
        opti.set_value(self.x0, chi0)
        opti.set_initial(self.U, np.array(useq).T)
        opti.set_initial(self.X, self.rollout(chi0, useq))
        if self.S is not None:
            opti.set_initial(self.S, 0.0)
        t0 = time.perf_counter()
        try:
            sol = opti.solve()
            stats = sol.stats(); ok = stats["return_status"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
            U = np.array(sol.value(self.U)).reshape(2, -1).T; J = float(sol.value(self.J))
            X = np.array(sol.value(self.X))
        except RuntimeError:
            stats = opti.stats(); ok = False
            U = np.array(opti.debug.value(self.U)).reshape(2, -1).T; J = float(opti.debug.value(self.J))
            X = np.array(opti.debug.value(self.X))
        dt = time.perf_counter() - t0
        return dict(ok=ok, status=stats["return_status"], iters=int(stats["iter_count"]), U=U, J=J, X=X,
                    time_s=dt)


def states(seed=2026, n_random=30, n_near=6):
    rng = np.random.default_rng(seed)
    out = [[0.0, 0.0, 0.0]]
    for _ in range(n_random):
        out.append([float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)),
                    float(rng.uniform(-math.pi / 2, math.pi / 2))])
    for _ in range(n_near):
        out.append([float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.2, 0.2))])
    return out


def far_states(n, seed=11):
    """The far-from-path states: x_e, y_e uniform in [-10, 10] m, psi_e uniform in [-pi/2, pi/2]."""
    rng = np.random.default_rng(seed)
    return [[float(rng.uniform(-10, 10)), float(rng.uniform(-10, 10)),
             float(rng.uniform(-math.pi / 2, math.pi / 2))] for _ in range(n)]


def main_far(a):
    """Both cost forms state by state (so a partial run covers both), written every 50 states."""
    sts = far_states(a.far, a.seed)
    s = dict(BASE)
    psid = s["ud"] / 30.0
    forms = ("paper", "deviation")
    result = dict(generator="scripts/reference/ocp_ipopt.py --far", casadi=ca.__version__, ipopt_tol=1e-10,
                  seed=a.seed, base_settings=BASE, clf="first", psid_dot=psid, starts=["aux", "steady", "zeros"],
                  cases=[dict(cost_form=c, solutions=[]) for c in forms])
    ocps = [Ocp(s, c, "first", psid, a.max_iter) for c in forms]
    rng = np.random.default_rng(13)
    t0 = time.perf_counter()
    for i, chi0 in enumerate(sts):
        for ocp, case in zip(ocps, result["cases"]):
            runs = [(name, ocp.solve(chi0, useq)) for name, useq in ocp.starts(chi0, rng)]
            good = [(n, r) for n, r in runs if r["ok"]] or runs
            best_name, best = min(good, key=lambda nr: nr[1]["J"])
            minima = sorted({round(r["J"], 9) for _, r in good})
            distinct = [m for j, m in enumerate(minima) if j == 0 or abs(m - minima[j - 1]) > 1e-6 * max(1.0, abs(m))]
            case["solutions"].append(dict(state=chi0, cost=best["J"], first_input=best["U"][0].tolist(),
                                          ok=best["ok"], best_start=best_name, local_minima=distinct,
                                          aux_start_cost=runs[0][1]["J"],
                                          ipopt_ms_aux_start=1e3 * runs[0][1]["time_s"]))
        if (i + 1) % 50 == 0 or i + 1 == len(sts):
            with open(a.out, "w") as f:
                json.dump(result, f, separators=(",", ":"))
            print(f"{i + 1}/{len(sts)} states, {time.perf_counter() - t0:.0f} s", flush=True)
    for case in result["cases"]:
        sols = case["solutions"]
        print(f"{case['cost_form']}: {sum(1 for x in sols if x['ok'])}/{len(sols)} ok, "
              f"{sum(1 for x in sols if len(x['local_minima']) > 1)} with several local minima")
    print("wrote", a.out)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default=DEFAULT_OUT)
    ap.add_argument("--quick", action="store_true", help="5 states only (smoke test)")
    ap.add_argument("--clf", nargs="+", default=["first", "all", "off"], help="CLF options to run")
    ap.add_argument("--max-iter", type=int, default=3000, help="IPOPT iteration limit")
    ap.add_argument("--far", type=int, default=0, help="N far-from-path states (see the module docs)")
    ap.add_argument("--seed", type=int, default=11, help="seed of the --far states (11: the committed fixture)")
    a = ap.parse_args()
    if a.far:
        return main_far(a)
    sts = states()
    if a.quick:
        sts = sts[:5]
    ud = BASE["ud"]
    cases = []
    for cost_form in ("paper", "deviation"):
        for clf in a.clf:
            for psid in (ud / 30.0, 0.0):
                cases.append(dict(cost_form=cost_form, clf=clf, psid_dot=psid, terminal_diag=None))
    if "first" in a.clf:
        cases.append(dict(cost_form="paper", clf="first", psid_dot=ud / 30.0, terminal_diag=[10.0, 10.0, 10.0]))
    result = dict(generator="scripts/reference/ocp_ipopt.py", casadi=ca.__version__, ipopt_tol=1e-10,
                  base_settings=BASE, states=sts, cases=[])
    rng = np.random.default_rng(7)
    for c in cases:
        s = dict(BASE); s["terminal_diag"] = c["terminal_diag"]
        ocp = Ocp(s, c["cost_form"], c["clf"], c["psid_dot"], a.max_iter)
        sols = []
        n_multi = 0
        for chi0 in sts:
            runs = []
            for name, useq in ocp.starts(chi0, rng):
                r = ocp.solve(chi0, useq)
                runs.append((name, r))
            good = [(n, r) for n, r in runs if r["ok"]]
            if not good:
                good = runs
            best_name, best = min(good, key=lambda nr: nr[1]["J"])
            minima = sorted({round(r["J"], 9) for _, r in good})
            distinct = [m for i, m in enumerate(minima) if i == 0 or abs(m - minima[i - 1]) > 1e-6 * max(1.0, abs(m))]
            if len(distinct) > 1:
                n_multi += 1
            g0 = float(clf_g(np.array(chi0), best["U"][0], s)) if c["clf"] != "off" else None
            sols.append(dict(state=chi0, first_input=best["U"][0].tolist(), cost=best["J"],
                             inputs=best["U"].tolist(), status=best["status"], ok=best["ok"], best_start=best_name,
                             iterations=best["iters"], local_minima=distinct,
                             start_costs={n: r["J"] for n, r in runs}, start_ok={n: r["ok"] for n, r in runs},
                             aux_start_cost=runs[0][1]["J"], clf_g0=g0,
                             solve_time_ms_aux_start=1e3 * runs[0][1]["time_s"]))
        result["cases"].append(dict(c, solutions=sols))
        with open(a.out, "w") as f:  # written after every case so a partial run is usable
            json.dump(result, f, indent=1)
        print(f"{c['cost_form']:9s} clf={c['clf']:5s} psid={c['psid_dot']:.4f} term={c['terminal_diag']}: "
              f"{sum(1 for x in sols if x['ok'])}/{len(sols)} ok, {n_multi} states with several local minima",
              flush=True)
    with open(a.out, "w") as f:
        json.dump(result, f, indent=1)
    print("wrote", a.out)


if __name__ == "__main__":
    sys.exit(main())
