#!/usr/bin/env bash
# Installs rfpt's build and runtime dependencies on Debian 12 (bookworm). Idempotent.
# lavapipe gains VK_KHR_ray_query only in Mesa >= 24.1, so mesa-vulkan-drivers comes from
# bookworm-backports (bookworm's own Mesa 22.3 has no ray queries).
set -euo pipefail

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive

PKGS=(libvulkan-dev vulkan-validationlayers vulkan-tools glslang-tools libglm-dev libglfw3-dev
      libtinygltf-dev libopenexr-dev libstb-dev googletest cmake ninja-build g++ pkg-config
      xvfb xauth python3 python3-numpy python3-venv
      clang-14 libclang-rt-14-dev nlohmann-json3-dev)  # the last three: the fuzz target (tests/fuzz/)

have_backports() {
  grep -rqs "bookworm-backports" /etc/apt/sources.list /etc/apt/sources.list.d/ 2>/dev/null
}

mesa_ok() {
  local v
  v=$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null || true)
  [ -n "$v" ] && dpkg --compare-versions "$v" ge 24.1
}

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -gt 0 ] || ! mesa_ok; then
  if ! have_backports; then
    echo "install-deps: adding bookworm-backports (Mesa >= 24.1 for lavapipe ray queries)"
    echo "deb http://deb.debian.org/debian bookworm-backports main" | \
      $SUDO tee /etc/apt/sources.list.d/bookworm-backports.list >/dev/null
  fi
  $SUDO apt-get update -qq
  if [ ${#missing[@]} -gt 0 ]; then
    echo "install-deps: installing ${missing[*]}"
    $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
  fi
  if ! mesa_ok; then
    echo "install-deps: installing mesa-vulkan-drivers from bookworm-backports"
    $SUDO apt-get install -y -qq --no-install-recommends -t bookworm-backports mesa-vulkan-drivers
  fi
fi

# Python packages of `rfpt compare` (tools/rfpt_compare.py), for the python3 on PATH (the one
# `rfpt compare` runs). Skipped when they import already; pip falls back to
# --break-system-packages only when the interpreter is externally managed (PEP 668, Debian's own).
REQS="$(cd "$(dirname "$0")/.." && pwd)/tools/requirements.txt"
py_reqs_ok() {
  python3 - <<'PY' 2>/dev/null
import importlib.metadata as md, sys
import numpy, OpenEXR, matplotlib, pyoidn, flip_evaluator
pins = {"pyoidn": "2.5.1.0", "flip-evaluator": "1.7"}
sys.exit(0 if all(md.version(k) == v for k, v in pins.items()) else 1)
PY
}
if ! py_reqs_ok; then
  if ! python3 -m pip --version >/dev/null 2>&1; then
    echo "install-deps: installing python3-pip"
    $SUDO apt-get update -qq
    $SUDO apt-get install -y -qq --no-install-recommends python3-pip
  fi
  echo "install-deps: installing the Python requirements ($REQS)"
  pip_log=$(mktemp)
  if ! python3 -m pip install -q -r "$REQS" 2>"$pip_log"; then
    if grep -q "externally-managed-environment" "$pip_log"; then
      python3 -m pip install -q --break-system-packages -r "$REQS"
    else
      cat "$pip_log" >&2
      rm -f "$pip_log"
      echo "install-deps: error: pip could not install $REQS" >&2
      exit 1
    fi
  fi
  rm -f "$pip_log"
  if ! py_reqs_ok; then
    echo "install-deps: error: the Python requirements still do not import in $(command -v python3)" >&2
    exit 1
  fi
fi
echo "install-deps: Python requirements present ($(command -v python3))"

if ! mesa_ok; then
  echo "install-deps: error: mesa-vulkan-drivers >= 24.1 is not installed; lavapipe has no VK_KHR_ray_query" >&2
  exit 1
fi
echo "install-deps: dependencies present (mesa-vulkan-drivers $(dpkg-query -W -f='${Version}' mesa-vulkan-drivers))"

# lavapipe (or a GPU driver) must expose VK_KHR_ray_query or VK_KHR_ray_tracing_pipeline (rfpt
# traces with either: --backend query|pipeline); say what is wrong if not.
if ! command -v vulkaninfo >/dev/null 2>&1; then
  echo "install-deps: error: vulkaninfo missing (package vulkan-tools)" >&2
  exit 1
fi
info=$(vulkaninfo 2>/dev/null || true)
if ! grep -q "VK_KHR_ray_query\|VK_KHR_ray_tracing_pipeline" <<<"$info"; then
  echo "install-deps: error: no Vulkan device exposes VK_KHR_ray_query or VK_KHR_ray_tracing_pipeline." >&2
  echo "  devices: $(vulkaninfo --summary 2>/dev/null | grep deviceName | sed 's/.*= //' | paste -sd ';')" >&2
  echo "  lavapipe needs Mesa >= 24.1 (mesa-vulkan-drivers from bookworm-backports); a GPU driver must support ray queries or ray-tracing pipelines." >&2
  exit 1
fi
echo "install-deps: Vulkan device with $(grep -o -m1 'VK_KHR_ray_query\|VK_KHR_ray_tracing_pipeline' <<<"$info") present: $(grep -m1 deviceName <<<"$info" | sed 's/.*= //')"
