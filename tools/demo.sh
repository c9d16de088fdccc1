#!/usr/bin/env bash
# Set up (tools/bootstrap.sh), then stylize the built-in demo bedroom with the demo target image
# and a style text at the fast preset. CLIP weights are used when T2S_CLIP points at a Hugging
# Face openai/clip-vit-base-patch32 folder (tools/get-clip.sh fetches one); without them the run
# is colour-guided only and says so. Extra arguments go to `text2scene stylize`.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
tools/bootstrap.sh
build/text2scene info
out=${T2S_DEMO_OUT:-out/demo}
build/text2scene stylize assets/demo/scene.json --target assets/demo/target.png \
  --style "mid-century" --preset fast --out "$out" "$@"
echo "report: $root/$out/report.html"
