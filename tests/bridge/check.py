#!/usr/bin/env python3
"""Checks of the MQTT end-to-end runs (tests/bridge/e2e_mqtt.sh; docs/bridge.md). Python 3 stdlib only.

  check.py compare  IN_PROCESS_RUN_DIR BUS_RUN_DIR TOLERANCE   last-100 s mean |y_e| within TOLERANCE (relative)
  check.py faults   CLEAN_BUS_RUN_DIR FAULT_RUN_DIR BRIDGE_STATS.json BLACKOUT_START BLACKOUT_LEN
Each prints one line of numbers (the report) and exits 1 with the reason on a failed check.
"""
import csv
import json
import math
import sys


def rows(run_dir):
    with open(f"{run_dir}/timeseries.csv", newline="") as f:
        return list(csv.DictReader(f))


def tail_mean_abs_ye(rs, last=100.0):
    t_end = float(rs[-1]["t"])
    v = [abs(float(r["y_e"])) for r in rs if float(r["t"]) > t_end - last]
    return sum(v) / len(v)


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def compare(a_dir, b_dir, tol):
    a, b = rows(a_dir), rows(b_dir)
    if len(a) != len(b):
        fail(f"{len(a)} rows in process, {len(b)} over the bus")
    ma, mb = tail_mean_abs_ye(a), tail_mean_abs_ye(b)
    rel = abs(mb - ma) / ma
    print(f"last-100 s mean |y_e|: in process {ma:.6f} m, over the bus {mb:.6f} m, relative difference {rel:.2e} (limit {tol})")
    if not rel <= tol:
        fail(f"relative difference {rel:.3e} above {tol}")


def faults(clean_dir, fault_dir, stats_path, b0, blen):
    clean, bad = rows(clean_dir), rows(fault_dir)
    if len(bad) != len(clean):
        fail(f"the run with faults has {len(bad)} rows, the clean one {len(clean)}: it did not go on to the end")
    for r in bad:
        for k in ("x", "y", "y_e", "u_ref", "r_ref"):
            if not math.isfinite(float(r[k])):
                fail(f"non-finite {k} at t = {r['t']}")
    # The safe command (u_r, r_r) = (0, 0) inside the blackout, and nowhere in the clean run.
    in_blackout = [r for r in bad if b0 <= float(r["t"]) < b0 + blen]
    safe = [r for r in in_blackout if float(r["u_ref"]) == 0.0 and float(r["r_ref"]) == 0.0]
    clean_safe = [r for r in clean if float(r["t"]) > 1.0 and float(r["u_ref"]) == 0.0 and float(r["r_ref"]) == 0.0]
    with open(stats_path) as f:
        st = json.load(f)
    c = st["counters"]
    with open(f"{fault_dir}/summary.json") as f:
        bus = json.load(f)["bus"]
    ye_clean, ye_bad = tail_mean_abs_ye(clean), tail_mean_abs_ye(bad)
    print(
        f"faults: last-100 s mean |y_e| {ye_bad:.4f} m (clean {ye_clean:.4f} m); safe command at "
        f"{len(safe)} of {len(in_blackout)} instants of the blackout (t = {safe[0]['t'] if safe else '-'} .. "
        f"{safe[-1]['t'] if safe else '-'} s); bridge: {c['accepted']} accepted, {c['payload_errors']} garbage payloads, "
        f"{c['rejected_invalid']} non-finite rejected, {c['rejected_backwards']} backwards and "
        f"{c['rejected_duplicate']} duplicate stamps rejected, {c['held']} held ticks, {c['safe_command']} safe ticks, "
        f"{c['incomplete_dropped']} incomplete bursts, {st['link']['connections']} connections; vehicle: "
        f"{bus['link']['timeouts']} reply timeouts, {bus['connection']['connections']} connections, faults {bus['faults']}"
    )
    if not safe:
        fail("no safe command during the blackout")
    if clean_safe:
        fail(f"the clean run has the safe command at t = {clean_safe[0]['t']}")
    for key in ("payload_errors", "rejected_invalid", "rejected_backwards"):
        if c[key] == 0:
            fail(f"bridge counter {key} is 0: the fault did not reach the bridge")
    if st["link"]["connections"] < 2 or bus["connection"]["connections"] < 2:
        fail("no reconnect after the broker restart")
    if st["end"] != "MissionOver":
        fail(f"bridge ended with {st['end']}")


if __name__ == "__main__":
    cmd = sys.argv[1]
    if cmd == "compare":
        compare(sys.argv[2], sys.argv[3], float(sys.argv[4]))
    elif cmd == "faults":
        faults(sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5]), float(sys.argv[6]))
    else:
        fail(f"unknown command {cmd}")
