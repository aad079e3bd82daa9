#!/usr/bin/env bash
# How host time and memory grow with the scene and the resolution (BENCHMARKS.md, issue 16):
# Mach-RT (8 chips) frames at functional and contention fidelity, one after another, each
# under /usr/bin/time. Prints one table row per run: what, triangles, resolution, fidelity,
# instructions, simulation seconds, whole-run seconds (loading, BVH, layout and output
# included), peak resident MB.
#
#   tests/results/growth.sh MACHRT_BINARY [scenes|resolutions|all]
#
# Scene axis: kernels/scenes/spheres-10m.toml with its sphere count scaled (10 k to 10 M
# triangles) at 256x256. Resolution axis: the bunny (needs ../shared/scenes) at 256x256 to
# 2048x2048. Needs python3 for the JSON.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)
bin=$1 which=${2:-all}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

row() { # label scene res fidelity
  local label=$1 scene=$2 res=$3 fid=$4
  /usr/bin/time -o "$out/time" -f "%e %M" "$bin" render "$scene" --res "$res" --fidelity "$fid" -q -o "$out/run" >/dev/null 2>&1
  python3 - "$out/run/report.json" "$label" "$res" "$fid" $(cat "$out/time") <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
label, res, fid, wall, kb = sys.argv[2], sys.argv[3], sys.argv[4], float(sys.argv[5]), int(sys.argv[6])
print(f"| {label} | {res} | {fid} | {r['instructions']['total']:,} | {r['host']['wall_seconds']:.2f} | {wall:.2f} | {kb // 1024:,} |")
PY
}

echo "| scene | resolution | fidelity | instructions | simulation s | whole run s | peak MB |"
echo "|---|---|---|---|---|---|---|"
if [[ $which == scenes || $which == all ]]; then
  for count in 8 78 781 7813; do
    scene="$out/spheres-$count.toml"
    sed -e "s/^count = .*/count = $count/" "$top/kernels/scenes/spheres-10m.toml" >"$scene"
    tris=$(python3 -c "print(f'{$count * 1280 + 2:,}')")
    for fid in functional contention; do
      row "spheres, $tris triangles" "$scene" 256x256 $fid
    done
  done
fi
if [[ $which == resolutions || $which == all ]]; then
  for res in 256x256 512x512 1024x1024 2048x2048; do
    for fid in functional contention; do
      row "bunny, 69,453 triangles" "$top/kernels/scenes/bunny.toml" $res $fid
    done
  done
fi
