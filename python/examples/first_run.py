"""A first run: the paper's scenario (i) (constant current, LNMPC + AEKF, NASMC inner loop) and a
baseline, their indices side by side, and the cross-track error as a pandas frame.

Run:  python python/examples/first_run.py [--duration 370]
"""

import argparse

import vrp_guidance as vg


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=None, help="simulated time (s); default the preset's 370 s")
    a = ap.parse_args()

    print("presets:", ", ".join(vg.presets()))
    for law in ("lnmpc", "vrp-pi"):
        r = vg.run("paper-constant-current", guidance=law, duration=a.duration)
        m = r.metrics
        print(
            f"{law:>7}: {len(r)} samples, IAE(y_e) = {m['iae_y']:.3f} m s, "
            f"steady-state RMS y_e = {m['ss_rms_y_e']:.4f} m, surge effort = {m['effort_surge']:.0f}"
        )
    try:
        df = r.to_pandas()
    except ImportError:
        return
    print(df[["t", "x", "y", "y_e", "u_ref", "r_ref"]].describe().loc[["mean", "max"]])


if __name__ == "__main__":
    main()
