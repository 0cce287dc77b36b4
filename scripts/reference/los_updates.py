#!/usr/bin/env python3
"""Independent reference for the ILOS and ALOS update laws (pure Python, does not call the Rust code).

Iterates the published discrete-time laws over 1000 steps of a generated (seeded) cross-track error
sequence and path-tangential angle sequence, and writes the inputs and the expected outputs/states to
crates/vrp-guidance/tests/fixtures/los_updates.json, which tests/los_updates.rs compares with
guidance::los::{IlosCore, AlosCore} to 1e-12.

Laws (MSS GNC/ILOSpsi.m, GNC/ALOSpsi.m; Fossen 2023; Fossen & Aguiar 2024 for the projection):
  ILOS: psi_d[k] = ssa(pi_h[k] - atan((y_e[k] + kappa*y_int[k]) / Delta))
        y_int[k+1] = y_int[k] + h*Delta*y_e[k] / (Delta^2 + (y_e[k] + kappa*y_int[k])^2)
  ALOS: psi_d[k] = ssa(pi_h[k] - beta_hat[k] - atan(y_e[k] / Delta))
        beta_hat[k+1] = clip(beta_hat[k] + h*gamma*Delta*y_e[k]/sqrt(Delta^2 + y_e[k]^2), -bmax, bmax)
ssa wraps to [-pi, pi) (Fossen 2021 Eq. 12.1).

Run: python3 scripts/reference/los_updates.py
"""
import json
import math
import os
import random

N = 1000
H = 0.1


def ssa(a):
    r = math.fmod(a + math.pi, 2.0 * math.pi)
    if r < 0.0:
        r += 2.0 * math.pi
    r -= math.pi
    if r >= math.pi:
        r -= 2.0 * math.pi
    return r


def sequence(seed):
    """A cross-track error record: a decaying transient, a slow drift (as from a current), noise;
    pi_h sweeps through +-pi so the output wrap is exercised."""
    rng = random.Random(seed)
    ye, pih = [], []
    for k in range(N):
        t = k * H
        ye.append(8.0 * math.exp(-t / 15.0) * math.cos(0.3 * t) + 1.5 * math.sin(0.02 * t)
                  + 0.2 * rng.gauss(0.0, 1.0))
        pih.append(ssa(2.9 + 0.01 * t))  # crosses +pi at t ~ 24 s
    return ye, pih


def ilos(ye, pih, delta, kappa):
    y_int, out, states = 0.0, [], []
    for e, p in zip(ye, pih):
        s = e + kappa * y_int
        out.append(ssa(p - math.atan(s / delta)))
        y_int = y_int + H * delta * e / (delta * delta + s * s)
        states.append(y_int)
    return out, states


def alos(ye, pih, delta, gamma, bmax):
    b, out, states = 0.0, [], []
    for e, p in zip(ye, pih):
        out.append(ssa(p - b - math.atan(e / delta)))
        b = b + H * gamma * delta * e / math.sqrt(delta * delta + e * e)
        b = min(max(b, -bmax), bmax)
        states.append(b)
    return out, states


def main():
    ye, pih = sequence(20261213)
    cases = []
    for delta, kappa in [(10.0, 0.1), (3.0, 2.0)]:
        o, s = ilos(ye, pih, delta, kappa)
        cases.append({"law": "ilos", "delta": delta, "kappa": kappa, "psi_d": o, "state": s})
    # gamma = 0.001 (MSS typical; projection inactive) and a case where the projection bites.
    for delta, gamma, bmax in [(10.0, 0.001, math.radians(60.0)), (5.0, 0.05, 0.1)]:
        o, s = alos(ye, pih, delta, gamma, bmax)
        cases.append({"law": "alos", "delta": delta, "gamma": gamma, "beta_max": bmax,
                      "psi_d": o, "state": s})
    clipped = sum(1 for v in cases[-1]["state"] if abs(v) == 0.1)
    assert clipped > 50, "the projection case must actually clip"
    here = os.path.dirname(os.path.abspath(__file__))
    out = os.path.join(here, "..", "..", "crates", "vrp-guidance", "tests", "fixtures", "los_updates.json")
    with open(out, "w") as f:
        json.dump({"generator": "scripts/reference/los_updates.py", "h": H, "y_e": ye, "pi_h": pih,
                   "cases": cases}, f)
    print(f"wrote {os.path.normpath(out)} ({N} steps, {len(cases)} cases, projection clipped {clipped} steps)")


if __name__ == "__main__":
    main()
