#!/usr/bin/env bash
# Regenerates the CI golden images in tests/golden/ from the current renderer. Run it only when a
# change to the sampling is intended, and say so in the commit message.
set -euo pipefail
cd "$(dirname "$0")/.."
for scene in assets/*.gltf; do
  name=$(basename "$scene" .gltf)
  ./build/rfpt render "$scene" --out "tests/golden/${name}_64.exr" --size 64x64 --spp 16 --seed 1 --aov variance --quiet
  echo "tests/golden/${name}_64.exr"
done
