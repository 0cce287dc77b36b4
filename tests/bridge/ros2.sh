#!/usr/bin/env bash
# ROS 2 over DDS without a ROS installation (docs/bridge.md): `vrpg bridge ros2` (rustdds) against a Python
# peer on Eclipse Cyclone DDS (the `cyclonedds` wheel from PyPI, in a venv), which checks the answers by hand
# (tests/bridge/ros2_peer.py); then the closed loop `vrpg bridge ros2` + `vrpg sim-vehicle ros2` on scenario (i)
# against the in-process run (last-100 s mean |y_e| within 10 %).
# Loopback only: both sides use 127.0.0.1 alone and no multicast (rustdds --interface 127.0.0.1 and its
# same-host unicast discovery; Cyclone: AllowMulticast false, peer 127.0.0.1).
# Usage: bash tests/bridge/ros2.sh [DOMAIN]   (default 42)
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
DOMAIN="${1:-42}"
work="${CARGO_TARGET_DIR:-$root/target}/bridge-ros2"
rm -rf "$work" && mkdir -p "$work"
echo "== building vrpg (debug)"
(cd "$root" && cargo build -p vrpg --locked)
VRPG="${VRPG:-${CARGO_TARGET_DIR:-$root/target}/debug/vrpg}"
venv="${CARGO_TARGET_DIR:-$root/target}/ros2-venv"
if [ ! -x "$venv/bin/python" ]; then
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --quiet --upgrade pip
fi
"$venv/bin/python" -m pip install --quiet "cyclonedds==11.0.1"
cat > "$work/cyclonedds.xml" <<'XML'
<CycloneDDS><Domain Id="any"><General><Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery></Domain></CycloneDDS>
XML
export CYCLONEDDS_URI="file://$work/cyclonedds.xml"
pids=()
trap 'for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done' EXIT

echo "== vrpg bridge ros2 against the Cyclone DDS peer (hand-computed answers)"
"$VRPG" bridge ros2 "$here/ros2_check.toml" --domain "$DOMAIN" --interface 127.0.0.1 \
    --stats "$work/peer.bridge.json" > "$work/peer.bridge.log" 2>&1 &
bp=$!
pids+=("$bp")
"$venv/bin/python" "$here/ros2_peer.py" "$DOMAIN" | tee "$work/report.txt"
wait "$bp" || { cat "$work/peer.bridge.log" >&2; exit 1; }

echo "== scenario (i) closed loop over ROS 2: bridge ros2 + sim-vehicle ros2 vs in process"
scn=paper-constant-current
"$VRPG" run "$scn" --out "$work/inproc" > "$work/inproc.log" 2>&1
"$VRPG" bridge ros2 "$scn" --domain "$DOMAIN" --interface 127.0.0.1 --stats "$work/loop.bridge.json" \
    > "$work/loop.bridge.log" 2>&1 &
bp=$!
pids+=("$bp")
"$VRPG" sim-vehicle ros2 "$scn" --domain "$DOMAIN" --interface 127.0.0.1 --out "$work/bus" \
    > "$work/loop.vehicle.log" 2>&1 || { cat "$work/loop.vehicle.log" >&2; exit 1; }
wait "$bp" || { cat "$work/loop.bridge.log" >&2; exit 1; }
if grep -l panicked "$work"/*.log; then echo "ERROR: a process panicked" >&2; exit 1; fi
line=$(python3 "$here/check.py" compare "$work/inproc/$scn" "$work/bus/$scn" 0.10)
echo "$scn over ROS 2: $line" | tee -a "$work/report.txt"
echo "== ROS 2: all checks passed (report: $work/report.txt)"
