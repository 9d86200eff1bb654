#!/usr/bin/env bash
# Packs what scripts/gpu-check.sh needs on a machine that has a GPU but none of this project's
# build dependencies (the lent NVIDIA machines: Ubuntu, CUDA, no Vulkan loader, no package
# registry): the built binaries, the shared libraries they load that are not part of glibc
# (the Vulkan loader included), and Khronos' validation layer, into one folder that travels with
# the working tree (git-ignored).
#
# usage: scripts/gpu-bundle.sh [BUILD_DIR [BUNDLE_DIR]]    (defaults: build, .gpu-bundle)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
bundle="${2:-$root/.gpu-bundle}"
for exe in rfpt rfpt_bench rfpt_bench_passes tests/rfpt_tests; do
  [[ -x "$build/$exe" ]] || { echo "gpu-bundle: $build/$exe is missing: build first (cmake --build $build)" >&2; exit 2; }
done

rm -rf "$bundle"
mkdir -p "$bundle/bin" "$bundle/lib" "$bundle/layers"
cp "$build/rfpt" "$build/rfpt_bench" "$build/rfpt_bench_passes" "$build/tests/rfpt_tests" "$bundle/bin/"
cp -r "$build/test_layers" "$bundle/test_layers"
# The tests find the sources, the rfpt binary and the test layers by the absolute paths they
# were built with; gpu-check.sh links those paths to the copy it runs in.
sed -n 's/^CMAKE_HOME_DIRECTORY:INTERNAL=//p' "$build/CMakeCache.txt" >"$bundle/source_dir"
(cd "$build" && pwd) >"$bundle/build_dir"

# Every library the binaries load except glibc's own (the target's newer glibc and libstdc++
# run binaries built against Debian 12's).
skip='^(linux-vdso|ld-linux|libc\.so|libm\.so|libdl\.so|libpthread\.so|librt\.so|libgcc_s\.so|libstdc\+\+\.so)'
for exe in "$bundle"/bin/* "$build"/test_layers/*.so; do
  ldd "$exe" | awk '$3 ~ /^\// {print $1, $3}' | while read -r name path; do
    [[ "$name" =~ $skip ]] || cp -nL "$path" "$bundle/lib/$name"
  done
done

# The validation layer, so the device tests there fail on a validation message as they do here.
layer_json=/usr/share/vulkan/explicit_layer.d/VkLayer_khronos_validation.json
if [[ -f "$layer_json" ]]; then
  lib="$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["layer"]["library_path"])' "$layer_json")"
  [[ "$lib" == /* ]] || lib="$(dirname "$layer_json")/$lib"
  [[ -f "$lib" ]] || lib="/usr/lib/x86_64-linux-gnu/$(basename "$lib")"
  cp -L "$lib" "$bundle/layers/"
  python3 - "$layer_json" "$bundle/layers/VkLayer_khronos_validation.json" "$(basename "$lib")" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
d["layer"]["library_path"] = "./" + sys.argv[3]
json.dump(d, open(sys.argv[2], "w"), indent=1)
EOF
else
  echo "gpu-bundle: warning: no validation layer here ($layer_json); the device tests will refuse to run without it" >&2
fi
du -sh "$bundle" | awk '{print "gpu-bundle: " $2 " holds " $1}'
