#!/usr/bin/env bash
# Builds the glTF loader's libFuzzer target (clang, ASan + UBSan) in build-fuzz/ and runs it.
#   tests/fuzz/build_and_run.sh [run] [SECONDS]   fuzz for SECONDS (default 600) on one core; new inputs
#                                                 go to build-fuzz/new/, findings to build-fuzz/artifacts/
#   tests/fuzz/build_and_run.sh seed              regenerate the seeds (make_seeds.py) and merge them
#                                                 into tests/fuzz/corpus/ (-merge=1 keeps what adds coverage)
#   tests/fuzz/build_and_run.sh merge             minimise tests/fuzz/corpus/ + build-fuzz/new/ into
#                                                 tests/fuzz/corpus/ (-merge=1 into an empty directory)
#   tests/fuzz/build_and_run.sh build             only build
# RFPT_FUZZ_BUILD overrides the build directory. The CTest suite runs its own short run (ctest -R fuzz).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
build="${RFPT_FUZZ_BUILD:-$root/build-fuzz}"
mode="${1:-run}"
secs="${2:-600}"
cxx="$(command -v clang++-14 || command -v clang++ || true)"
if [ -z "$cxx" ]; then
  echo "build_and_run: clang++ not found (bash scripts/install-deps.sh installs clang-14 and libclang-rt-14-dev)" >&2
  exit 1
fi
cmake -S "$here" -B "$build" -G Ninja -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build"
fuzzer="$build/fuzz_gltf_loader"
corpus="$here/corpus"
mkdir -p "$corpus" "$build/new" "$build/artifacts"
opts=(-dict="$here/gltf.dict" -timeout=10 -rss_limit_mb=2048 -max_len=65536 -artifact_prefix="$build/artifacts/" -print_final_stats=1)
case "$mode" in
  build) ;;
  seed)
    rm -rf "$build/seeds"
    python3 "$here/make_seeds.py" "$build/seeds"
    "$fuzzer" -merge=1 "${opts[@]}" "$corpus" "$build/seeds"
    # The regression inputs of fixed findings stay whether or not they add coverage.
    cp "$build/seeds"/regress_* "$corpus/"
    ;;
  merge)
    # Minimise afresh: the smallest set of corpus + new inputs with all their features, plus the
    # named regression inputs.
    rm -rf "$build/min" && mkdir -p "$build/min"
    "$fuzzer" -merge=1 "${opts[@]}" "$build/min" "$corpus" "$build/new"
    cp "$corpus"/regress_* "$build/min/"
    rm -rf "$corpus" && mv "$build/min" "$corpus"
    echo "build_and_run: corpus $(ls "$corpus" | wc -l) files, $(du -sh "$corpus" | cut -f1)"
    ;;
  run)
    # New inputs go to the first directory (build-fuzz/new), never into the repository's corpus.
    "$fuzzer" "${opts[@]}" -max_total_time="$secs" "$build/new" "$corpus" 2>&1 | tee "$build/run.log"
    ;;
  *) echo "build_and_run: unknown mode '$mode' (run, seed, merge, build)" >&2; exit 2 ;;
esac
