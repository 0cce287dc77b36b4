#!/usr/bin/env bash
# Load of the MQTT bridge (docs/bridge.md, "Load"): scenario (i) with 100 Hz navigation (rates.guidance_dt =
# 0.01 s) for 10 min of simulated time, bridge and simulated vehicle across Debian's mosquitto on
# 127.0.0.1:PORT (started here, stopped on exit), release build. Reports the bridge's peak RSS (VmHWM) for a
# 60 s and the 600 s run (bounded memory: the two agree), the measurement -> reference round trip seen by the
# vehicle (publish of the navigation burst to the last reference topic received) and the bridge's own
# processing per tick, p50/p99, and the achieved rate (guidance instants per wall-clock second; >= 100 keeps
# up with 100 Hz). A script, not a timed test: the numbers depend on the machine.
# Usage: bash scripts/bench/bridge_load.sh [PORT]   (default 18884)
set -euo pipefail
root="$(cd "$(dirname "$0")/../.." && pwd)"
PORT="${1:-18884}"
work="${CARGO_TARGET_DIR:-$root/target}/bridge-load"
rm -rf "$work" && mkdir -p "$work"
(cd "$root" && cargo build --release -p vrpg --locked)
VRPG="${CARGO_TARGET_DIR:-$root/target}/release/vrpg"
printf 'listener %s 127.0.0.1\nallow_anonymous true\nset_tcp_nodelay true\npersistence false\n' "$PORT" > "$work/mosquitto.conf"
mosquitto -c "$work/mosquitto.conf" > "$work/mosquitto.log" 2>&1 &
broker=$!
trap 'kill $broker 2>/dev/null || true' EXIT
sleep 0.5
"$VRPG" show paper-constant-current \
    | sed -e 's/^name = .*/name = "load-100hz"/' -e 's/^guidance_dt = .*/guidance_dt = 0.01/' \
          -e 's/^record_every = .*/record_every = 10/' > "$work/load.toml"
for dur in 60 600; do
    "$VRPG" bridge mqtt "$work/load.toml" --broker "127.0.0.1:$PORT" --duration "$dur" \
        --stats "$work/bridge-$dur.json" > "$work/bridge-$dur.log" 2>&1 &
    bp=$!
    start=$(date +%s.%N)
    "$VRPG" sim-vehicle mqtt "$work/load.toml" --broker "127.0.0.1:$PORT" --duration "$dur" \
        --out "$work/run-$dur" > "$work/vehicle-$dur.log" 2>&1
    wait $bp
    end=$(date +%s.%N)
    python3 - "$work" "$dur" "$start" "$end" <<'PY'
import json, sys
work, dur, t0, t1 = sys.argv[1], sys.argv[2], float(sys.argv[3]), float(sys.argv[4])
b = json.load(open(f"{work}/bridge-{dur}.json"))
v = json.load(open(f"{work}/run-{dur}/load-100hz/summary.json"))["bus"]
ticks = b["counters"]["ticks"]
print(f"{dur:>4} s simulated at 100 Hz: {ticks} ticks in {t1 - t0:.1f} s wall = {ticks / (t1 - t0):.0f} instants/s; "
      f"bridge peak RSS {b['peak_rss_kb'] / 1024:.1f} MB; round trip p50 {v['round_trip_us']['p50'] / 1000:.2f} ms, "
      f"p99 {v['round_trip_us']['p99'] / 1000:.2f} ms, max {v['round_trip_us']['max'] / 1000:.2f} ms; bridge tick "
      f"p50 {b['tick_processing_us']['p50'] / 1000:.3f} ms, p99 {b['tick_processing_us']['p99'] / 1000:.3f} ms; "
      f"reply timeouts {v['link']['timeouts']}, accepted {b['counters']['accepted']}, safe ticks {b['counters']['safe_command']}")
PY
done | tee "$work/report.txt"
