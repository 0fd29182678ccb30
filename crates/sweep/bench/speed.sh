#!/usr/bin/env bash
# Sweep speed and memory, with the release binary:
#   1. scenarios/sweeps/bench-2000.toml (2000 runs of at most 10 s, no traces) on 1 and on 2
#      worker threads: runs/s of each, the ratio, and the CPU time per run;
#   2. memory: the maximum RSS of short-run sweeps of 2 000, 20 000 and 100 000 runs (the rows
#      are streamed to Parquet parts of 1024 rows, so the RSS must not grow with the run count).
# Usage: crates/sweep/bench/speed.sh [--no-memory]   (from the repository root)
set -euo pipefail
cargo build --release -q -p absbench
bin=target/release/absbench
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
echo "load before: $(cut -d' ' -f1-3 /proc/loadavg)"
for threads in 1 2; do
  /usr/bin/time -f "threads=$threads user=%U s sys=%S s wall=%e s maxrss=%M kB" \
    "$bin" sweep run scenarios/sweeps/bench-2000.toml --out "$tmp/t$threads" --quiet --threads "$threads"
done 2>&1 | grep -E "runs/s|threads="
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
[[ "${1:-}" == "--no-memory" ]] && exit 0
cp scenarios/sweeps/bench-base.toml "$tmp/base.toml"
sed -i 's/^duration_s = 10.0/duration_s = 0.02/' "$tmp/base.toml"
for n in 2000 20000 100000; do
  printf 'scenario = "base.toml"\n[[axis]]\npath = "seed"\nfrom = 1\nto = %d\nstep = 1\n' "$n" > "$tmp/mem$n.toml"
  /usr/bin/time -f "runs=$n maxrss=%M kB wall=%e s" \
    "$bin" sweep run "$tmp/mem$n.toml" --out "$tmp/m$n" --quiet 2>&1 | grep -E "maxrss"
done
