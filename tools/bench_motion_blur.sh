#!/usr/bin/env bash
# What motion blur costs: `rfpt render` of a rigidly animated scene at equal spp, still (posed at
# the shutter's middle) against --shutter, interleaved round by round so that a busy machine
# slows both alike. Prints per round the wall seconds of each (the Renderer's set-up included: the
# GpuScene build and the trace shader's compilation, about the same for both) and the frame
# loop's share (wall minus the same command at 1 spp), and the ratios of the medians. Images are
# not compared (they differ: one is blurred).
#   tools/bench_motion_blur.sh [--rounds N] [--size WxH] [--spp N] [--shutter OPEN,CLOSE] [SCENE]
# Default scene: assets/motion_blur.gltf (a sliding and a turning box), shutter 0,1.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
rounds=5 size=128x128 spp=256 shutter=0,1 scene="$root/assets/motion_blur.gltf"
while [ $# -gt 0 ]; do
  case "$1" in
    --rounds) rounds="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --spp) spp="$2"; shift 2 ;;
    --shutter) shutter="$2"; shift 2 ;;
    -h|--help) sed -n 2,10p "$0"; exit 0 ;;
    *) scene="$1"; shift ;;
  esac
done
bin="$root/build/rfpt"
[ -x "$bin" ] || { echo "bench_motion_blur: $bin not built (cmake --build build)" >&2; exit 2; }
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
mid="$(python3 -c "o,c=map(float,'$shutter'.split(',')); print(0.5*(o+c))")"
wall() {  # wall seconds of one render: wall SPP EXTRA...
  local n="$1"; shift
  "$bin" render "$scene" --out "$tmp/x.exr" --size "$size" --spp "$n" --seed 1 --quiet --stats "$tmp/s.json" "$@"
  python3 -c "import json; print(json.load(open('$tmp/s.json'))['wall_seconds'])"
}
echo "scene $scene, $size, $spp spp, shutter $shutter (still at t=$mid), $rounds rounds"
printf "%-6s %10s %10s %10s %10s %8s %8s\n" round still_s blur_s still_1s blur_1s wall_x loop_x
rows=()
for ((r = 1; r <= rounds; r++)); do
  s=$(wall "$spp" --time "$mid"); b=$(wall "$spp" --shutter "$shutter")
  s1=$(wall 1 --time "$mid"); b1=$(wall 1 --shutter "$shutter")
  rows+=("$s $b $s1 $b1")
  python3 -c "s,b,s1,b1=$s,$b,$s1,$b1; print('%-6d %10.3f %10.3f %10.3f %10.3f %8.3f %8.3f' % ($r, s, b, s1, b1, b / s, (b - b1) / (s - s1)))"
done
printf "%s\n" "${rows[@]}" | python3 -c "
import sys, statistics as st
rows = [list(map(float, l.split())) for l in sys.stdin if l.strip()]
med = [st.median(c) for c in zip(*rows)]
s, b, s1, b1 = med
print('median %10.3f %10.3f %10.3f %10.3f %8.3f %8.3f' % (s, b, s1, b1, b / s, (b - b1) / (s - s1)))
print('motion blur / still at equal spp: %.3fx wall, %.3fx the frame loop' % (b / s, (b - b1) / (s - s1)))
"
