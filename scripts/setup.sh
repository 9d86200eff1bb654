#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a first image: installs what is missing
# (scripts/install-deps.sh), makes the project's Python environment .venv (the render farm's,
# scripts/farm/requirements.txt with Ray pinned), builds build/rfpt, and renders the built-in
# Cornell box to out/cornell.exr and out/cornell.png.
#   scripts/setup.sh --venv-only   only (re)makes .venv, when it is missing or its requirements
#                                  changed (scripts/test.sh calls this before the tests)
set -euo pipefail
cd "$(dirname "$0")/.."

make_venv() {
  local reqs=scripts/farm/requirements.txt stamp=.venv/.requirements.sha256 want
  want=$(sha256sum "$reqs" | cut -d' ' -f1)
  if [ -x .venv/bin/python ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
    return
  fi
  echo "setup: making .venv ($reqs)"
  python3 -m venv .venv
  .venv/bin/python -m pip install -q --disable-pip-version-check -r "$reqs"
  echo "$want" > "$stamp"
}

if [ "${1:-}" = "--venv-only" ]; then
  make_venv
  exit 0
fi
bash scripts/install-deps.sh
make_venv
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
mkdir -p out
./build/rfpt render builtin:cornell --out out/cornell.exr --png out/cornell.png --size 512x512 --spp 64 --stats out/cornell.json
echo "setup: wrote out/cornell.exr and out/cornell.png"
