#!/usr/bin/env bash
# Wall time of the whole study, `vrpg reproduce` (release build), with --jobs 1 and --jobs 2.
#
# Usage: scripts/bench/reproduce_time.sh [REPEATS] [extra reproduce flags...]
#   REPEATS (default 3): runs per --jobs value; the median is reported.
#   CONTROLLER_SET (env, default auto): paper | auto | dev (auto = the paper's set if built in, else stand-ins).
# Prints, per --jobs value, the median wall time, the simulated time, wall time per simulated second, the
# median of each phase the study records in timing.csv (rows `study:simulations`, `study:phase:<name>`),
# and the speed-up of --jobs 2 over --jobs 1. Not a test: timing belongs in benchmarks, not in `cargo test`.
set -euo pipefail
cd "$(dirname "$0")/../.."
REPEATS=${1:-3}
shift || true
SET=${CONTROLLER_SET:-auto}
cargo build --release -p vrpg --quiet
BIN=target/release/vrpg
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT

median() { sort -g | awk '{a[NR]=$1} END {print (NR%2==1) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }

declare -A MED
for j in 1 2; do
  : > "$OUT/times_$j"
  : > "$OUT/phases_$j"
  for i in $(seq "$REPEATS"); do
    s=$(date +%s.%N)
    "$BIN" reproduce --controller-set "$SET" --jobs "$j" --out "$OUT/run_$j" --force --quiet "$@"
    e=$(date +%s.%N)
    awk -v a="$s" -v b="$e" 'BEGIN {print b - a}' >> "$OUT/times_$j"
    # The study's own phase rows: name (without the thread count) and wall time.
    awk -F, '$1 ~ /^study:/ {n = $1; sub(/^study:(phase:)?/, "", n); sub(/:[0-9]+-threads$/, "", n); print n, $3}' \
      "$OUT/run_$j/timing.csv" >> "$OUT/phases_$j"
  done
  MED[$j]=$(median < "$OUT/times_$j")
  # Per-run rows only (the `study:` and `ablation:` rows are totals).
  SIM=$(awk -F, 'NR>1 && $1 !~ /^(study|ablation):/ {s+=$2} END {print s}' "$OUT/run_$j/timing.csv")
  RUNS=$(awk -F, 'NR>1 && $1 !~ /^(study|ablation):/ {n++} END {print n}' "$OUT/run_$j/timing.csv")
  printf 'jobs=%s: median wall %.3f s over %s repeats (%s); %s runs, %s s simulated; %.3f ms wall per simulated second\n' \
    "$j" "${MED[$j]}" "$REPEATS" "$(paste -sd' ' "$OUT/times_$j" | awk '{for(i=1;i<=NF;i++) printf "%.2f ", $i}')" \
    "$RUNS" "$SIM" "$(awk -v w="${MED[$j]}" -v s="$SIM" 'BEGIN {print 1000 * w / s}')"
  printf '  phases (median s):'
  for p in $(awk '!seen[$1]++ {print $1}' "$OUT/phases_$j"); do
    printf ' %s %.3f' "$p" "$(awk -v p="$p" '$1 == p {print $2}' "$OUT/phases_$j" | median)"
  done
  echo
done
if grep -q "Development controller set" "$OUT/run_1/report.md"; then echo "controller set: dev (stand-ins)"; else echo "controller set: paper"; fi
printf 'speed-up jobs 2 vs 1: %.2fx\n' "$(awk -v a="${MED[1]}" -v b="${MED[2]}" 'BEGIN {print a / b}')"
printf 'nproc: %s; load average: %s\n' "$(nproc)" "$(cut -d' ' -f1-3 /proc/loadavg)"
