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

# npm packages, pinned, into build/node: the Khronos glTF Validator (the tests check every
# exported file with it), and three.js + esbuild, which the build bundles into the report's 3D
# viewer (web/CMakeLists.txt). Installed again only when a pinned version is missing.
npm_pkgs=(gltf-validator@2.0.0-dev.3.10 three@0.187.0 esbuild@0.28.2)
npm_missing=0
for p in "${npm_pkgs[@]}"; do
  name=${p%@*} version=${p##*@}
  grep -qs "\"version\": \"$version\"" "$root/build/node/node_modules/$name/package.json" || npm_missing=1
done
if [ $npm_missing = 1 ] && command -v npm >/dev/null 2>&1; then
  mkdir -p "$root/build/node"
  echo "bootstrap: npm install ${npm_pkgs[*]}"
  npm install --silent --no-audit --no-fund --save-exact --prefix "$root/build/node" "${npm_pkgs[@]}" >/dev/null 2>&1 ||
    echo "bootstrap: warning: could not install the npm packages (offline?); glTF validation tests will skip and reports will have no 3D view" >&2
fi

cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo "$@" >/dev/null
# T2S_TARGETS: build only these targets (the ASan pass needs only the host tests)
ninja -C "$build" ${T2S_JOBS:+-j$T2S_JOBS} ${T2S_TARGETS:-}
