#!/usr/bin/env bash
# PT speed of this build against an earlier commit's, on the same machine, renders interleaved.
# The scene-complexity bar "the engine asset: >= 3x the baseline's PT rays/s" is against the code
# before that work (a54e8cc, the default here) on its scene, the engine joined into one mesh
# (tools/flatten_gltf.py), so this builds that commit in a worktree and renders each scene with
# both binaries in turn (same size, spp, seed and ray count), printing GPU ms per frame and the
# ratio per round and of the medians. GPU ms are the trace pass's timestamps; the wall seconds
# also hold the Renderer's set-up (BVH preparation and build, the trace shader's compilation by
# lavapipe: ~0.45 s here against the old build's ~0.2 s), which a 16-spp render does not amortise. Images are compared with `rfpt diff` (same image: relmse at
# float-rounding level when the BVH order does not change the sampling).
#   tools/bench_vs_commit.sh [--commit REV] [--rounds N] [--size WxH] [--spp N] SCENE...
# Default scenes: build/bench_scenes/engine_flat.gltf (written here from engine.gltf if absent).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
commit=a54e8cc rounds=3 size=256x256 spp=16
scenes=()
while [ $# -gt 0 ]; do
  case "$1" in
    --commit) commit="$2"; shift 2 ;;
    --rounds) rounds="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --spp) spp="$2"; shift 2 ;;
    -h|--help) sed -n 2,11p "$0"; exit 0 ;;
    *) scenes+=("$1"); shift ;;
  esac
done
new="$root/build/rfpt"
[ -x "$new" ] || { echo "bench_vs_commit: $new not built (cmake --build build)" >&2; exit 2; }
if [ ${#scenes[@]} -eq 0 ]; then
  src="$root/build/bench_scenes/engine.gltf"
  [ -f "$src" ] || { echo "bench_vs_commit: $src absent (tools/make_bench_scenes.py --assets DIR writes it)" >&2; exit 2; }
  flat="$root/build/bench_scenes/engine_flat.gltf"
  [ -f "$flat" ] || python3 "$root/tools/flatten_gltf.py" "$src" "$flat" --keep suite_light
  scenes=("$flat")
fi
rev="$(git -C "$root" rev-parse --short "$commit")"
old_tree="$root/build/old-$rev"
if [ ! -x "$old_tree/build/rfpt" ]; then
  [ -d "$old_tree" ] || git -C "$root" worktree add -f --detach "$old_tree" "$rev" >/dev/null
  cmake -S "$old_tree" -B "$old_tree/build" -G Ninja -DCMAKE_BUILD_TYPE=Release >/dev/null
  cmake --build "$old_tree/build" --target rfpt >/dev/null
fi
old="$old_tree/build/rfpt"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
# GPU ms per frame of the trace pass, rays, wall seconds.
stats() { python3 -c "import json,sys; d=json.load(open(sys.argv[1])); print('%.1f %d %.2f' % (d['gpu_ms_per_frame']['path_trace'], d['rays'], d['wall_seconds']))" "$1"; }
echo "PT, $size, $spp spp; old = $rev, new = $(git -C "$root" rev-parse --short HEAD) (working tree as built)"
for scene in "${scenes[@]}"; do
  olds=() news=()
  for r in $(seq 1 "$rounds"); do
    for which in old new; do
      bin=$old; [ $which = new ] && bin=$new
      "$bin" render "$scene" --method pt --size "$size" --spp "$spp" --out "$tmp/$which.exr" --stats "$tmp/$which.json" >/dev/null 2>"$tmp/log" ||
        { cat "$tmp/log" >&2; exit 2; }
    done
    read -r o orays ow < <(stats "$tmp/old.json")
    read -r n nrays nw < <(stats "$tmp/new.json")
    olds+=("$o") news+=("$n")
    echo "$(basename "$scene") round $r: old $o ms/frame ($orays rays, $ow s wall), new $n ms/frame ($nrays rays, $nw s wall), new/old rays/s of GPU time $(python3 -c "print('%.2f' % (($nrays/$n)/($orays/$o)))")x"
  done
  python3 - "$(basename "$scene")" "${olds[*]}" "${news[*]}" <<'PY'
import statistics, sys
o = [float(v) for v in sys.argv[2].split()]; n = [float(v) for v in sys.argv[3].split()]
print(f"{sys.argv[1]}: medians old {statistics.median(o):.1f}, new {statistics.median(n):.1f} ms/frame: {statistics.median(o)/statistics.median(n):.2f}x (ray counts as printed)")
PY
  "$new" diff "$tmp/new.exr" "$tmp/old.exr" | head -1 | sed "s|^|$(basename "$scene") last round, new against old: |"
done
