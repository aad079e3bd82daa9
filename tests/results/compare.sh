#!/usr/bin/env bash
# Results must not move across a refactor: render a fixed set of frames with one machrt binary
# into a folder, then compare two such folders byte for byte (the image, stats.txt, and
# report.json without its `host` section, which holds wall time).
#
#   tests/results/compare.sh run  MACHRT_BINARY OUTDIR    # render the set
#   tests/results/compare.sh diff OUTDIR_A OUTDIR_B       # exit 0 iff identical
#
# The set: the embedded Cornell box at 64x64 on the three architectures at the three
# fidelities; the bunny at 256x256 on mach-rt at contention; the dragon box at 128x128 on
# dual-streaming at contention (both need ../shared/scenes). Needs python3 for the JSON.
set -euo pipefail
top=$(cd "$(dirname "$0")/../.." && pwd)

run() {
  local bin=$1 out=$2
  mkdir -p "$out"
  for arch in mach-rt dual-streaming conventional; do
    for fid in functional latency contention; do
      "$bin" render --arch "$arch" --fidelity "$fid" --res 64x64 -o "$out/cornell-$arch-$fid" >/dev/null
    done
  done
  "$bin" render "$top/kernels/scenes/bunny.toml" --arch mach-rt --fidelity contention --res 256x256 \
    -o "$out/bunny-mach-rt-contention" >/dev/null
  "$bin" render "$top/kernels/scenes/dragon-box.toml" --arch dual-streaming --fidelity contention \
    --res 128x128 -o "$out/dragonbox-dual-streaming-contention" >/dev/null
}

# Exit 0 iff two reports are equal without their `host` sections.
same_report() {
  python3 -c 'import json,sys
r=[json.load(open(p)) for p in sys.argv[1:]]
[x.pop("host",None) for x in r]
sys.exit(0 if r[0]==r[1] else 1)' "$1" "$2"
}

diff_dirs() {
  local a=$1 b=$2 bad=0 n=0
  for d in "$a"/*/; do
    local name; name=$(basename "$d")
    for f in image.png image.exr stats.txt; do
      [ -e "$a/$name/$f" ] || continue
      n=$((n + 1))
      cmp -s "$a/$name/$f" "$b/$name/$f" || { echo "differs: $name/$f"; bad=1; }
    done
    n=$((n + 1))
    same_report "$a/$name/report.json" "$b/$name/report.json" || { echo "differs: $name/report.json"; bad=1; }
  done
  echo "$n files compared"
  [ "$bad" = 0 ] && echo "identical"
  return "$bad"
}

case "${1:-}" in
  run) run "$2" "$3" ;;
  diff) diff_dirs "$2" "$3" ;;
  *) echo "usage: $0 run MACHRT OUTDIR | diff DIR_A DIR_B" >&2; exit 2 ;;
esac
