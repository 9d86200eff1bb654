#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a first image: installs what is missing
# (scripts/install-deps.sh), builds build/rfpt, and renders the built-in Cornell box to
# out/cornell.exr and out/cornell.png.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build
mkdir -p out
./build/rfpt render builtin:cornell --out out/cornell.exr --png out/cornell.png --size 512x512 --spp 64 --stats out/cornell.json
echo "setup: wrote out/cornell.exr and out/cornell.png"
