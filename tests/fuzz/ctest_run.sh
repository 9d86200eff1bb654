#!/usr/bin/env bash
# The fuzz target's short run in the CTest suite: every input of tests/fuzz/corpus/, then new inputs
# mutated from them with a fixed seed, up to RUNS executions or SECONDS seconds. Any crash, sanitizer
# report (ASan, UBSan), leak, hang (10 s) or allocation beyond 2 GB makes libFuzzer exit non-zero,
# which fails the test; the input that did it is written to FUZZ_BUILD/artifacts/.
#   ctest_run.sh FUZZER CORPUS FUZZ_BUILD [RUNS] [SECONDS]
set -euo pipefail
fuzzer="$1" corpus="$2" build="$3" runs="${4:-100000}" secs="${5:-60}"
here="$(cd "$(dirname "$0")" && pwd)"
new="$build/ctest_new"
rm -rf "$new"
mkdir -p "$new" "$build/artifacts"
# New inputs go to the first directory (a scratch one), never into the repository's corpus.
exec "$fuzzer" -seed=1 -runs="$runs" -max_total_time="$secs" -dict="$here/gltf.dict" -timeout=10 -rss_limit_mb=2048 \
  -max_len=65536 -artifact_prefix="$build/artifacts/" -print_final_stats=1 "$new" "$corpus"
