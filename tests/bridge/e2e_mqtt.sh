#!/usr/bin/env bash
# End to end over a real MQTT broker (docs/bridge.md): `vrpg bridge mqtt` and `vrpg sim-vehicle mqtt`
# as two processes across Debian's mosquitto, against the in-process `vrpg run` of the same scenario.
#   1. scenario (i) (paper-constant-current: LNMPC + AEKF, NASMC), blucy map, ideal sensors:
#      last-100 s mean |y_e| within 10 % of the in-process run;
#   2. the noisy preset (paper-varying-current-noisy), the same check;
#   3. scenario (i) with faults: 20 % of the navigation messages dropped, a 2 s blackout, garbage and
#      non-finite payloads, bursts repeated out of order, and the broker restarted mid-run: the run goes
#      on to the end, the safe command appears in the blackout, nothing panics.
# Usage: bash tests/bridge/e2e_mqtt.sh [--install] [PORT]   (default port 18883, loopback only)
# It starts its own broker on 127.0.0.1:PORT and stops it on exit (trap). With --install it installs
# Debian's mosquitto with apt-get when missing. Needs python3 (stdlib). Report: target/bridge-e2e/report.txt.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
install=0
if [ "${1:-}" = "--install" ]; then install=1; shift; fi
PORT="${1:-18883}"
if [ "$install" = 1 ] && ! command -v mosquitto >/dev/null; then
    echo "== installing Debian's mosquitto (apt-get)"
    sudo=""
    if [ "$(id -u)" != 0 ]; then sudo="sudo"; fi
    if ! { $sudo apt-get update -q && DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -q mosquitto; }; then
        echo "ERROR: Debian's mosquitto could not be installed: the bridge tests cannot run." >&2
        exit 1
    fi
fi
MOSQUITTO="$(command -v mosquitto || echo /usr/sbin/mosquitto)"
if [ ! -x "$MOSQUITTO" ]; then
    echo "ERROR: no mosquitto (install Debian's mosquitto): the bridge tests cannot run." >&2
    exit 1
fi
echo "== building vrpg (debug)"
(cd "$root" && cargo build -p vrpg --locked)
VRPG="${VRPG:-${CARGO_TARGET_DIR:-$root/target}/debug/vrpg}"
work="${CARGO_TARGET_DIR:-$root/target}/bridge-e2e"
rm -rf "$work" && mkdir -p "$work"
conf="$work/mosquitto.conf"
printf 'listener %s 127.0.0.1\nallow_anonymous true\nset_tcp_nodelay true\npersistence false\n' "$PORT" > "$conf"
broker_pid=""
start_broker() {
    "$MOSQUITTO" -c "$conf" >> "$work/mosquitto.log" 2>&1 &
    broker_pid=$!
    for _ in $(seq 50); do
        if (exec 3<>"/dev/tcp/127.0.0.1/$PORT") 2>/dev/null; then return 0; fi
        sleep 0.1
    done
    echo "ERROR: mosquitto did not listen on 127.0.0.1:$PORT (see $work/mosquitto.log)" >&2
    return 1
}
stop_broker() {
    if [ -n "$broker_pid" ]; then kill "$broker_pid" 2>/dev/null || true; wait "$broker_pid" 2>/dev/null || true; broker_pid=""; fi
}
pids=()
cleanup() {
    for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
    stop_broker
}
trap cleanup EXIT
start_broker
B="127.0.0.1:$PORT"
report="$work/report.txt"
: > "$report"

# One run over the broker: bridge in the background, vehicle in the foreground. $1 label, $2 scenario,
# then extra bridge args until "--", then extra vehicle args.
bus_run() {
    local label="$1" scn="$2"; shift 2
    local bargs=() vargs=()
    while [ $# -gt 0 ] && [ "$1" != "--" ]; do bargs+=("$1"); shift; done
    [ $# -gt 0 ] && shift
    vargs=("$@")
    "$VRPG" bridge mqtt "$scn" --broker "$B" --stats "$work/$label.bridge.json" "${bargs[@]}" \
        > "$work/$label.bridge.log" 2>&1 &
    local bp=$!
    pids+=("$bp")
    "$VRPG" sim-vehicle mqtt "$scn" --broker "$B" --out "$work/$label" "${vargs[@]}" \
        > "$work/$label.vehicle.log" 2>&1 || { cat "$work/$label.vehicle.log" >&2; return 1; }
    wait "$bp" || { cat "$work/$label.bridge.log" >&2; return 1; }
    if grep -l "panicked" "$work/$label".*.log; then echo "ERROR: a process panicked" >&2; return 1; fi
}

for scn in paper-constant-current paper-varying-current-noisy; do
    echo "== $scn: in process, then over the broker"
    "$VRPG" run "$scn" --out "$work/inproc" > "$work/$scn.inproc.log" 2>&1
    bus_run "$scn" "$scn"
    line=$(python3 "$here/check.py" compare "$work/inproc/$scn" "$work/$scn/$scn" 0.10)
    echo "$scn: $line" | tee -a "$report"
done

echo "== paper-constant-current with faults, the broker restarted mid-run"
scn=paper-constant-current
# Paced at 50x real time (370 s in ~7 s) so that the broker restart falls mid-run.
bus_run faults "$scn" --stale-after 1 --clock-timeout 1 -- \
    --realtime-factor 50 --reply-timeout 0.2 \
    --faults "drop=0.2,blackout=150+2,garbage=97,nonfinite=89,reorder=53,seed=7" &
run_pid=$!
sleep 3
echo "   restarting the broker"
stop_broker
sleep 1
start_broker
wait "$run_pid"
line=$(python3 "$here/check.py" faults "$work/$scn/$scn" "$work/faults/$scn" "$work/faults.bridge.json" 150 2)
echo "$line" | tee -a "$report"
echo "== bridge end to end: all checks passed (report: $report)"
