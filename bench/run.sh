#!/usr/bin/env bash
# Runs every benchmark program in BUILD/bin (*_bench), one thread each, JSON into
# BUILD/bench-results/<name>.json, and prints a short table.
set -euo pipefail
build=${1:-build}
out="$build/bench-results"
mkdir -p "$out"
shopt -s nullglob
for bench in "$build"/bin/*_bench; do
  name=$(basename "$bench")
  echo "== $name"
  "$bench" --benchmark_out="$out/$name.json" --benchmark_out_format=json \
    --benchmark_counters_tabular=true
done
echo "bench: results in $out/"
