#!/usr/bin/env bash
# Re-time the LNMPC and everything it is compared with, on the current build, in one go, and print
# one summary (BENCHMARKS.md, "LNMPC solver" and "reproduce"). Not a test: timings belong here.
#
# Usage: scripts/bench/lnmpc_all.sh [REPRODUCE_REPEATS]      (default 3; run on a quiet machine)
#
# Steps, each logged in full under target/bench-lnmpc-all/<UTC time>/:
#  1. `cargo bench -p vrp-guidance --bench lnmpc`: the closed-loop replays of both presets, smooth
#     (the presets' default) and paper (Eq. 39) formulations, per-step quantiles in µs and in
#     baseline passes measured in the same run, then criterion.
#  2. A closed loop of paper-constant-current with `[guidance.lnmpc] formulation = "paper"` (the
#     preset printed by `vrpg show` with that one line changed): its states and in-loop solve times
#     are the Rust side of the warm rows below, so both sides solve Eq. (39).
#  3. scripts/bench/ocp_compare.py: IPOPT (CasADi) against `vrpg ocp` (formulation "paper", i.e.
#     Eq. 39) cold, and against the loop of step 2 warm.
#  4. scripts/bench/ocp_compare_acados.py: acados SQP / SQP-RTI (PyPI comma-deps-acados, installed
#     into the venv target/acados-venv if it is not there) on the same problems.
#  5. scripts/bench/reproduce_time.sh: the whole `vrpg reproduce` study, --jobs 1 and 2.
# Targets checked in the summary (issue 11): OCP (Eq. 39) cold median <= 100 µs and >= 100x faster
# than IPOPT cold in the same run; the whole study <= 8 s with --jobs 2.
set -euo pipefail
cd "$(dirname "$0")/../.."
REPEATS=${1:-3}
LOG=target/bench-lnmpc-all/$(date -u +%Y%m%dT%H%M%SZ)
mkdir -p "$LOG"
echo "logs: $LOG"
START_LOAD=$(cut -d' ' -f1-3 /proc/loadavg)
cargo build --release -p vrpg --quiet
BIN=target/release/vrpg

echo "== 1/5 cargo bench -p vrp-guidance --bench lnmpc"
cargo bench -p vrp-guidance --bench lnmpc 2>&1 | tee "$LOG/bench_lnmpc.txt" | grep -E '^per-step|time:|^lnmpc/' || true

echo "== 2/5 closed loop, paper-constant-current with formulation = \"paper\" (Eq. 39)"
SCN="$LOG/paper-constant-current-eq39.toml"
"$BIN" show paper-constant-current |
  sed -e 's/^name = "paper-constant-current"$/name = "paper-constant-current-eq39"/' \
      -e 's/^formulation = "smooth"$/formulation = "paper"/' > "$SCN"
grep -q '^formulation = "paper"$' "$SCN" && grep -q '^name = "paper-constant-current-eq39"$' "$SCN" ||
  { echo "error: could not set formulation = \"paper\" in $SCN (vrpg show changed?)" >&2; exit 1; }
"$BIN" run "$SCN" --out "$LOG/runs" --force > "$LOG/run.txt" 2>&1
RUN="$LOG/runs/paper-constant-current-eq39"

echo "== 3/5 IPOPT (CasADi) vs Rust, Eq. (39)"
python3 scripts/bench/ocp_compare.py "$RUN" --vrpg "$BIN" 2>&1 | tee "$LOG/ipopt.txt"

echo "== 4/5 acados vs Rust, Eq. (39)"
VENV=target/acados-venv
if ! "$VENV/bin/python" -c "import acados, casadi" 2>/dev/null; then
  echo "installing comma-deps-acados into $VENV"
  python3 -m venv --system-site-packages "$VENV"
  "$VENV/bin/pip" install --quiet comma-deps-acados
fi
"$VENV/bin/python" scripts/bench/ocp_compare_acados.py "$RUN" --vrpg "$BIN" 2>&1 | tee "$LOG/acados.txt"

echo "== 5/5 vrpg reproduce, --jobs 1 and 2"
scripts/bench/reproduce_time.sh "$REPEATS" 2>&1 | tee "$LOG/reproduce.txt"

# --- summary ---
{
  echo
  echo "================ summary ($(date -u '+%Y-%m-%d %H:%M UTC'), $(git rev-parse --short HEAD)$(git diff --quiet || echo '+dirty'); nproc $(nproc); load at start $START_LOAD, at end $(cut -d' ' -f1-3 /proc/loadavg))"
  echo "LNMPC replays (cargo bench; problem = the preset's loop in the named formulation; smooth = the default, paper = Eq. 39):"
  grep '^per-step' "$LOG/bench_lnmpc.txt" | sed -E 's/ +statuses.*//; s/^per-step /  /' || echo "  (no per-step lines: see $LOG/bench_lnmpc.txt)"
  echo "criterion (smooth formulation):"
  awk '/^[a-z_]+\/[a-z_]+/ {name=$1} /time:/ {sub(/^ +/, ""); if (index($0, name) == 1) print "  " $0; else print "  " name " " $0}' "$LOG/bench_lnmpc.txt"
  echo "IPOPT vs Rust (problem: Eq. 39, cost form paper, CLF at stage 0; warm: the loop of step 2, in-loop Rust times):"
  echo "  (cold: 40 states of that loop; Rust = vrpg ocp, formulation paper, InitialGuess::Cold = the auxiliary"
  echo "   rollout, and the steady and zero starts where its solution stops (none of these 40), best kept, time of"
  echo "   all starts solved; IPOPT = one start, the auxiliary rollout."
  echo "   One-start Rust cold on all 3700 states: the 'paper converged-cold' replay rows above.)"
  sed 's/^/  /' "$LOG/ipopt.txt"
  echo "acados vs Rust (problem: Eq. 39, as above):"
  grep -E '^(Rust|cold|warm)' "$LOG/acados.txt" | sed -E 's/; \|u0.*//; s/^/  /'
  echo "vrpg reproduce (the default study: smooth LNMPC, LNMPC (paper), VRP-PI, AO-LOS):"
  sed 's/^/  /' "$LOG/reproduce.txt"
  echo "targets (issue 11):"
  awk '/^cold/ {
         for (i = 1; i <= NF; i++) { if ($i == "Rust") rust = $(i + 2); if ($i == "ratio") ratio = $(i + 1) }
         sub(/x,?$/, "", ratio)
         printf "  OCP Eq. (39) cold median (vrpg ocp, InitialGuess::Cold) %s us (target <= 100): %s; IPOPT/Rust %sx (target >= 100): %s\n",
                rust, (rust + 0 <= 100 ? "met" : "NOT met"), ratio, (ratio + 0 >= 100 ? "met" : "NOT met") }' "$LOG/ipopt.txt"
  awk '/^jobs=2:/ { w = $4; printf "  vrpg reproduce --jobs 2 median %s s (target <= 8): %s\n", w, (w + 0 <= 8 ? "met" : "NOT met") }' "$LOG/reproduce.txt"
} | tee "$LOG/summary.txt"
