#!/usr/bin/env bash
# Installs what text2scene needs on Debian 12 (idempotent: only missing packages, one
# apt-get update), then configures and builds into build/ (or $T2S_BUILD_DIR).
# Extra CMake arguments can be passed: tools/bootstrap.sh -DT2S_SANITIZE=ON
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${T2S_BUILD_DIR:-$root/build}

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null 2>&1 && sudo="sudo" || { echo "bootstrap: run as root or install sudo" >&2; exit 1; }
fi

mapfile -t wanted < <(grep -v '^\s*#' "$root/tools/deps.txt" | sed 's/\s*#.*//' | grep -v '^\s*$')
missing=()
for p in "${wanted[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# The glTF validator runs on Node.js; take Debian's nodejs/npm only when no node is installed.
command -v node >/dev/null 2>&1 || missing+=(nodejs npm)
if [ ${#missing[@]} -gt 0 ]; then
  echo "bootstrap: installing ${missing[*]}"
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi

# Khronos glTF Validator (npm gltf-validator), used by the tests on every exported file.
if [ ! -f "$root/build/node/node_modules/gltf-validator/package.json" ] && command -v npm >/dev/null 2>&1; then
  mkdir -p "$root/build/node"
  npm install --silent --no-audit --no-fund --prefix "$root/build/node" gltf-validator@2.0.0-dev.3.10 >/dev/null 2>&1 ||
    echo "bootstrap: warning: could not install npm gltf-validator (offline?); glTF validation tests will skip" >&2
fi

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
# T2S_TARGETS: build only these targets (the ASan pass needs only the host tests)
ninja -C "$build" ${T2S_JOBS:+-j$T2S_JOBS} ${T2S_TARGETS:-}
