"""A closed loop with a plant written in numpy around vrp_guidance's guidance system and inner loop.

The plant is Fossen's 3-DOF model with a current (Fossen 2021, Sect. 6.7 and 10.3), typed here from its
equations, not taken from the Rust code:

    eta_dot  = R(psi) nu,          nu = nu_r + R(psi)^T V_c      (V_c: current, NED)
    M nu_r_dot = tau - C(nu_r) nu_r - D(nu_r) nu_r               (constant current)

with C(nu_r) nu_r = [c13 r, c23 r, -c13 u_r - c23 v_r], c13 = -(m22 v_r + m23 r), c23 = m11 u_r, and
D(nu_r) nu_r = [d11 u_r + X|u|u |u_r| u_r, d22 v_r + d23 r + Y|v|v |v_r| v_r, d32 v_r + d33 r + N|r|r |r| r];
the actuators saturate tau into [-F_rev, F_max] x [-N_max, N_max]; RK4 over each plant step; psi wrapped
into [-pi, pi). The loop is stepped as the simulator steps (docs/guidance-system.md): at each plant step
the guidance system runs every guidance period with the true pose and ground velocity, the inner loop
every inner period, then the plant integrates. A vehicle's own loop would do the same with its sensors.

Run:  python python/examples/closed_loop.py [--duration 60]
"""

import argparse
import math

import numpy as np

import vrp_guidance as vg


def ssa(a: float) -> float:
    """Smallest signed angle: wrap into [-pi, pi)."""
    w = (a + math.pi) % (2.0 * math.pi) - math.pi
    return w - 2.0 * math.pi if w >= math.pi else w


class NumpyPlant:
    """Fossen 3-DOF surge-sway-yaw plant with a constant current, integrated by RK4."""

    def __init__(self, p: dict, current_speed: float, current_direction_deg: float):
        self.p = p
        self.M = np.array([[p["m11"], 0.0, 0.0], [0.0, p["m22"], p["m23"]], [0.0, p["m23"], p["m33"]]])
        self.M_inv = np.linalg.inv(self.M)
        d = math.radians(current_direction_deg)
        # Direction the water flows toward, from North (Fossen's convention).
        self.vc = np.array([current_speed * math.cos(d), current_speed * math.sin(d)])

    def current_body(self, psi: float) -> np.ndarray:
        c, s = math.cos(psi), math.sin(psi)
        return np.array([c * self.vc[0] + s * self.vc[1], -s * self.vc[0] + c * self.vc[1]])

    def ground_velocity(self, x: np.ndarray) -> np.ndarray:
        cb = self.current_body(x[2])
        return np.array([x[3] + cb[0], x[4] + cb[1], x[5]])

    def saturate(self, tau_x: float, tau_n: float):
        p = self.p
        return (
            min(max(tau_x, -p["surge_force_reverse_max"]), p["surge_force_max"]),
            min(max(tau_n, -p["yaw_torque_max"]), p["yaw_torque_max"]),
        )

    def derivative(self, x: np.ndarray, tau) -> np.ndarray:
        p = self.p
        psi, ur, vr, r = x[2], x[3], x[4], x[5]
        cb = self.current_body(psi)
        u, v = ur + cb[0], vr + cb[1]
        c, s = math.cos(psi), math.sin(psi)
        eta_dot = [c * u - s * v, s * u + c * v, r]
        c13 = -(p["m22"] * vr + p["m23"] * r)
        c23 = p["m11"] * ur
        coriolis = np.array([c13 * r, c23 * r, -c13 * ur - c23 * vr])
        damping = np.array(
            [
                p["d11"] * ur + p["x_uu"] * abs(ur) * ur,
                p["d22"] * vr + p["d23"] * r + p["y_vv"] * abs(vr) * vr,
                p["d32"] * vr + p["d33"] * r + p["n_rr"] * abs(r) * r,
            ]
        )
        nu_r_dot = self.M_inv @ (np.array([tau[0], 0.0, tau[1]]) - coriolis - damping)
        return np.array([*eta_dot, *nu_r_dot])

    def step(self, x: np.ndarray, tau, h: float) -> np.ndarray:
        k1 = self.derivative(x, tau)
        k2 = self.derivative(x + 0.5 * h * k1, tau)
        k3 = self.derivative(x + 0.5 * h * k2, tau)
        k4 = self.derivative(x + h * k3, tau)
        x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        x[2] = ssa(x[2])
        return x


def closed_loop(scenario: vg.Scenario, duration: float, vehicle: dict = None):
    """Run the numpy plant in closed loop with the scenario's guidance system and inner loop.

    ``vehicle``: the plant coefficients (default: the scenario's). Returns a dict of arrays at every
    guidance instant: t, x, y, psi (m, m, rad), u_ref (m/s), r_ref (rad/s), y_e (m).
    """
    d = scenario.to_dict()
    cur = d["current"]
    assert cur["type"] == "constant", "this example's plant models a constant current"
    rates, init = d["rates"], d["initial"]
    plant = NumpyPlant(vehicle or scenario.vehicle_params(), cur["speed"], cur["direction_deg"])
    gs = vg.GuidanceSystem(scenario)
    inner = vg.InnerLoop(scenario)
    h = rates["plant_dt"]
    per_inner = round(rates["inner_dt"] / h)
    per_guidance = per_inner * round(rates["guidance_dt"] / rates["inner_dt"])
    # The initial velocity is given over ground; the plant integrates it relative to the water.
    psi0 = math.radians(init["psi_deg"])
    cb = plant.current_body(psi0)
    x = np.array([init["x"], init["y"], ssa(psi0), init["u"] - cb[0], init["v"] - cb[1], init["r"]])
    out = {k: [] for k in ("t", "x", "y", "psi", "u_ref", "r_ref", "y_e")}
    u_ref = r_ref = 0.0
    tau = (0.0, 0.0)
    for k in range(round(duration / h)):
        t = k * h
        nu = plant.ground_velocity(x)
        if k % per_guidance == 0:
            u_ref, r_ref, report = gs.step(t, (x[0], x[1], x[2]), velocity=(nu[0], nu[1]), yaw_rate=nu[2])
            for key, val in (("t", t), ("x", x[0]), ("y", x[1]), ("psi", x[2]), ("u_ref", u_ref), ("r_ref", r_ref), ("y_e", report["y_e"])):
                out[key].append(val)
        if k % per_inner == 0:
            tau = plant.saturate(*inner.step(t, (nu[0], nu[1], nu[2]), u_ref, r_ref))
        x = plant.step(x, tau, h)
    return {k: np.array(v) for k, v in out.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=60.0, help="simulated time (s)")
    ap.add_argument("--scenario", default="paper-constant-current", help="a preset with a constant current")
    a = ap.parse_args()
    traj = closed_loop(vg.Scenario.preset(a.scenario), a.duration)
    ye = traj["y_e"]
    print(f"{len(ye)} guidance steps; final cross-track error y_e = {ye[-1]:+.4f} m, "
          f"max |y_e| over the last half = {np.max(np.abs(ye[len(ye) // 2:])):.4f} m")


if __name__ == "__main__":
    main()
