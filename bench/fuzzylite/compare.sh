#!/usr/bin/env bash
# Side-by-side speed of absbench-fuzzy and fuzzylite 6.0 (C++, Debian libfuzzylite-dev) on the
# same .fis file, same machine, one thread each, in one run. Interleaves ROUNDS runs of each and
# reports the best (least disturbed) rate of each and their ratio.
#
#   bench/fuzzylite/compare.sh [FILE.fis] [N] [ROUNDS]
#
# Default FILE: fixtures/fis/conformance/bench_35rules.fis (2 inputs, 35 rules, Mamdani,
# min/max/min/max/centroid), evaluated at 101 output points by both engines.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
fis=${1:-$root/fixtures/fis/conformance/bench_35rules.fis}
n=${2:-2000000}
rounds=${3:-5}
target=${CARGO_TARGET_DIR:-$root/target}
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
g++ -O2 -std=c++11 "$root/bench/fuzzylite/fl_bench.cpp" -o "$work/fl_bench" -lfuzzylite
cargo build --quiet --release -p absbench-fuzzy --example eval_loop
ours="$target/release/examples/eval_loop"
fl_n=$(( n / 20 ))
best_ours=0; best_fl=0
for r in $(seq "$rounds"); do
  o=$("$ours" "$fis" "$n" | sed -E 's/.*= ([0-9]+) evals\/s.*/\1/')
  f=$("$work/fl_bench" "$fis" "$fl_n" 101 | sed -E 's/.*= ([0-9]+) evals\/s.*/\1/')
  echo "round $r: absbench-fuzzy $o evals/s, fuzzylite $f evals/s"
  (( o > best_ours )) && best_ours=$o
  (( f > best_fl )) && best_fl=$f
done
echo "machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg)"
echo "file: ${fis#$root/}"
echo "best absbench-fuzzy: $best_ours evals/s"
echo "best fuzzylite 6.0:  $best_fl evals/s"
awk -v a="$best_ours" -v b="$best_fl" 'BEGIN { printf "ratio: %.1fx\n", a / b }'
