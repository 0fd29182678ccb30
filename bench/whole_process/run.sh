#!/usr/bin/env bash
# Whole-process speed of `absbench run`: process start to exit, best of N runs, on a 10-s scenario
# (wet asphalt, then snow from 2 s, paper controller), with --no-plots and trace + summary written.
# Prints simulated seconds to standstill per wall second against the target of 1000x real time.
#
# Usage: bench/whole_process/run.sh [RUNS] [-- EXTRA absbench run ARGS]
# Env:   ABSBENCH_BIN=path  use this binary instead of building target/release/absbench
#        NO_HYPERFINE=1     time with a shell loop even if hyperfine is installed
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
runs="${1:-20}"
shift || true
if [[ "${1:-}" == "--" ]]; then shift; fi
extra=("$@")
scenario="$here/wet-snow-10s.toml"
target_x=1000

if [[ -n "${ABSBENCH_BIN:-}" ]]; then
  bin="$ABSBENCH_BIN"
else
  (cd "$root" && cargo build --release -p absbench --quiet)
  bin="$root/target/release/absbench"
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
out="$work/out"
cmd=("$bin" run "$scenario" --out "$out" --no-plots "${extra[@]}")

# One run to check it works and to read the stopping time.
"${cmd[@]}" > "$work/first.txt"
summary="$out/summary.json"
[[ -f "$summary" ]] || { echo "no $summary written" >&2; exit 1; }
ls "$out" | grep -q '^trace\.' || { echo "no trace written in $out" >&2; exit 1; }
stop_s="$(python3 -c 'import json,sys; v=json.load(open(sys.argv[1])).get("stopping_time_s"); print("" if v is None else v)' "$summary")"
if [[ -z "$stop_s" ]]; then
  echo "the scenario did not reach standstill (stopping_time_s is null)" >&2
  exit 1
fi

if command -v hyperfine > /dev/null && [[ -z "${NO_HYPERFINE:-}" ]]; then
  how="hyperfine, best of $runs"
  # -N: no shell in between, so only absbench's own process is timed.
  hyperfine -N --warmup 3 --runs "$runs" --style none --export-json "$work/h.json" \
    "$(printf '%q ' "${cmd[@]}")" > /dev/null
  best_s="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["results"][0]["min"])' "$work/h.json")"
  median_s="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["results"][0]["median"])' "$work/h.json")"
  # User + system CPU time (mean): less sensitive than wall time to other load on the machine.
  cpu_s="$(python3 -c 'import json,sys; r=json.load(open(sys.argv[1]))["results"][0]; print(r["user"] + r["system"])' "$work/h.json")"
else
  how="shell loop with date +%s%N (includes fork/exec), best of $runs"
  cpu_s=""
  best_ns=""
  all=()
  for _ in $(seq 3); do "${cmd[@]}" > /dev/null; done
  for _ in $(seq "$runs"); do
    t0=$(date +%s%N)
    "${cmd[@]}" > /dev/null
    t1=$(date +%s%N)
    d=$((t1 - t0))
    all+=("$d")
    if [[ -z "$best_ns" || "$d" -lt "$best_ns" ]]; then best_ns="$d"; fi
  done
  best_s="$(python3 -c "print($best_ns / 1e9)")"
  median_s="$(printf '%s\n' "${all[@]}" | sort -n | awk '{a[NR]=$1} END {print a[int((NR+1)/2)] / 1e9}')"
fi

python3 - "$stop_s" "$best_s" "$median_s" "$target_x" "$how" "$(nproc)" "$(cut -d' ' -f1 /proc/loadavg)" "$cpu_s" <<'PY'
import sys
stop, best, median, target = float(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3]), float(sys.argv[4])
how, cores, load, cpu = sys.argv[5], sys.argv[6], sys.argv[7], sys.argv[8]
x = stop / best
print(f"absbench run, whole process ({how}; {cores} cores, load {load})")
print(f"  wall time: best {best * 1e3:.2f} ms, median {median * 1e3:.2f} ms")
if cpu:
    print(f"  CPU time (user + system, mean): {float(cpu) * 1e3:.2f} ms")
print(f"  simulated time to standstill: {stop:.3f} s")
print(f"  simulated seconds to standstill per wall second: {x:.0f}x real time "
      f"(median {stop / median:.0f}x); target >= {target:.0f}x: {'met' if x >= target else 'NOT met'}")
PY
