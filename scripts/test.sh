#!/usr/bin/env bash
# Runs the whole test suite on lavapipe (validation layers on in every GPU test). Installs and
# builds first when needed, so it works on a fresh machine; .ci/run calls exactly this.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
bash scripts/setup.sh --venv-only  # the farm's tests run in .venv
start=$(date +%s)
ctest --test-dir build --output-on-failure -j2 --timeout 900
echo "test: suite took $(( $(date +%s) - start )) s"
