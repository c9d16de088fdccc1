#!/usr/bin/env bash
# Set up (tools/bootstrap.sh) and run the main job on the built-in demo scene.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
tools/bootstrap.sh
build/text2scene info
build/text2scene bench --quick
