#!/usr/bin/env bash
# Bakes every entry of tests/reference/posed/manifest.txt with tools/gltf_pose.py, so that
# tests/test_posed_files.cpp compares rfpt's own posing against the spec's without Python.
# Run from anywhere; rewrites tests/reference/posed/*.gltf (and removes stale ones).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
dir="$root/tests/reference/posed"
cd "$root"
python3 tools/test_gltf_pose.py 2>&1 | tail -1  # the reference's own checks first; set -e stops on a failure
find "$dir" -maxdepth 1 -name '*.gltf' -delete
n=0
while read -r name source time; do
  [[ -z "$name" || "$name" == \#* ]] && continue
  python3 tools/gltf_pose.py "$source" --animation all --time "$time" --out "$dir/$name.gltf"
  n=$((n + 1))
done < "$dir/manifest.txt"
echo "baked $n posed references into tests/reference/posed/"
