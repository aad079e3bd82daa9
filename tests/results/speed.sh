#!/usr/bin/env bash
# Speed must not move across a refactor: run `machrt bench` and the contention frame of
# BENCHMARKS.md (the conventional kernel on the bunny, 8 chips, 512x512) with two machrt
# binaries, alternated, ROUNDS times, and print each run's simulated MIPS.
#
#   tests/results/speed.sh BINARY_A BINARY_B [ROUNDS]
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
a=$1 b=$2 rounds=${3:-3}
out=$(mktemp -d)
for r in $(seq "$rounds"); do
  for bin in "$a" "$b"; do
    name=$(basename "$bin")
    bench=$("$bin" bench 2>&1 | awk '/ 4096 /{printf "%s/%sw %s  ", $1$2, $(NF-4), $(NF-1)}')
    "$bin" render "$top/kernels/scenes/bunny.toml" --arch conventional --chips 8 --res 512x512 \
      --fidelity contention -o "$out/$name" >/dev/null 2>&1
    mips=$(python3 -c 'import json,sys; print(round(json.load(open(sys.argv[1]))["host"]["simulated_mips"],2))' "$out/$name/report.json")
    echo "round $r $name: bench, 4096 threads (MIPS by workers) $bench contention-frame MIPS $mips"
  done
done
rm -rf "$out"
