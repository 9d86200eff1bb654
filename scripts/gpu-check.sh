#!/usr/bin/env bash
# A short (under 5 minutes), self-contained check of rfpt on a GPU machine: prints the device and
# what it offers, runs the device tests, and runs the scene-complexity benchmark suite at 1024²
# for path tracing and radiance filtering, with both backends where the device has them. Writes
# one summary file.
#
# On a machine without this project's dependencies (the lent NVIDIA machines), make the bundle
# here first (scripts/gpu-bundle.sh: binaries, their libraries, the Vulkan loader and the
# validation layer, in .gpu-bundle/), carry it, and run this script from the repository root
# there. On a machine with a build (lavapipe here) it uses build/ directly.
#
# usage: scripts/gpu-check.sh [--out FILE] [--size N] [--spp N] [--filter GTEST_FILTER]
#                             [--test-timeout S] [--bench-timeout S] [--tests-only | --bench-only]
# Defaults: 1024x1024, 8 spp, every test but the viewer's (which need an X server), 180 s for the
# tests and 60 s per backend for the suite. On lavapipe use e.g. --size 128 --spp 2 --filter 'Backends.*'.
set -uo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
out="$root/gpu-check-summary.txt"
size=1024
spp=8
do_tests=1
do_bench=1
filter='-Viewer*:ViewerCli*:Methods/ViewerScreenshot*:Overlay*:ViewerBackend*'
test_timeout=180
bench_timeout=60
while [[ $# -gt 0 ]]; do
  case "$1" in
    --out) out="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --spp) spp="$2"; shift 2 ;;
    --filter) filter="$2"; shift 2 ;;
    --test-timeout) test_timeout="$2"; shift 2 ;;
    --bench-timeout) bench_timeout="$2"; shift 2 ;;
    --tests-only) do_bench=0; shift ;;
    --bench-only) do_tests=0; shift ;;
    -h|--help) sed -n 2,16p "$0"; exit 0 ;;
    *) echo "gpu-check: unknown option $1 (see --help)" >&2; exit 2 ;;
  esac
done

bundle="$root/.gpu-bundle"
if [[ -d "$bundle/bin" ]]; then
  bin="$bundle/bin"
  tests_bin="$bundle/bin/rfpt_tests"
  export LD_LIBRARY_PATH="$bundle/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  [[ -d "$bundle/layers" ]] && export VK_ADD_LAYER_PATH="$bundle/layers${VK_ADD_LAYER_PATH:+:$VK_ADD_LAYER_PATH}"
  # NVIDIA's driver on the lent machines registers its ICD outside the loader's search path.
  nv_icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  if [[ -z "${VK_DRIVER_FILES:-}${VK_ICD_FILENAMES:-}" && -f "$nv_icd" ]] &&
     ! ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json >/dev/null 2>&1; then
    export VK_DRIVER_FILES="$nv_icd"
  fi
  # The tests find sources, the rfpt binary and the test layers by the absolute paths of the
  # build that made the bundle: point those paths at this copy.
  src="$(cat "$bundle/source_dir")"
  bld="$(cat "$bundle/build_dir")"
  if [[ "$src" != "$root" && ! -e "$src" ]]; then mkdir -p "$(dirname "$src")" && ln -s "$root" "$src"; fi
  mkdir -p "$bld/test_output" 2>/dev/null
  [[ -e "$bld/rfpt" ]] || ln -s "$bundle/bin/rfpt" "$bld/rfpt"
  [[ -e "$bld/test_layers" ]] || ln -s "$bundle/test_layers" "$bld/test_layers"
else
  bin="$root/build"
  tests_bin="$root/build/tests/rfpt_tests"
fi
[[ -x "$bin/rfpt" ]] || { echo "gpu-check: no rfpt binary: build first, or make .gpu-bundle with scripts/gpu-bundle.sh" >&2; exit 2; }

: >"$out"
say() { echo "$*" | tee -a "$out"; }
section() { say ""; say "## $*"; }
start=$(date +%s)
say "# rfpt gpu-check, $(date -u '+%Y-%m-%d %H:%M UTC'), $(uname -n)"

section "device"
"$bin/rfpt" devices 2>&1 | tee -a "$out"
command -v nvidia-smi >/dev/null && nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader 2>&1 | tee -a "$out"

status=0
if [[ $do_tests == 1 ]]; then
  section "device tests (rfpt_tests, validation layers on)"
  log="$(mktemp)"
  (cd "$(dirname "$tests_bin")" && timeout "$test_timeout" "$tests_bin" --gtest_filter="$filter" --gtest_brief=1) >"$log" 2>&1
  rc=$?
  grep -E '^\[  (PASSED|FAILED) |^\[  FAILED  \]|tests? ran' "$log" | tee -a "$out"
  [[ $rc == 124 ]] && say "device tests: stopped after $test_timeout s"
  say "device tests: exit $rc"
  [[ $rc == 0 ]] || status=1
  cp "$log" "${out%.txt}-tests.log"
fi

if [[ $do_bench == 1 ]]; then
  section "scene-complexity suite, ${size}x${size}, $spp spp, PT and RF"
  # The suite's own scenes are written here (tools/make_bench_scenes.py); the external assets
  # (engine, sponza) join them where RFPT_EXT_ASSETS points at a copy.
  scenes="$(mktemp -d)/bench_scenes"
  if python3 tools/make_bench_scenes.py --out "$scenes" ${RFPT_EXT_ASSETS:+--assets "$RFPT_EXT_ASSETS"} >/dev/null 2>"$scenes.err"; then
    for backend in query pipeline; do
      if ! "$bin/rfpt" devices --backend "$backend" >/dev/null 2>&1; then
        say "suite ($backend backend): skipped, the device has no $backend backend (rfpt devices)"
        continue
      fi
      timeout "$bench_timeout" "$bin/rfpt_bench" --suite "$scenes" --size "${size}x${size}" --spp "$spp" --backend "$backend" --rf 2>&1 | tee -a "$out"
      rc=${PIPESTATUS[0]}
      [[ $rc == 124 ]] && say "suite ($backend backend): stopped after $bench_timeout s"
      say "suite ($backend backend): exit $rc"
      [[ $rc == 0 ]] || status=1
    done
  else
    say "suite: tools/make_bench_scenes.py failed: $(tail -1 "$scenes.err")"
    status=1
  fi
fi

section "done in $(( $(date +%s) - start )) s; summary in $out"
exit $status
