#!/usr/bin/env bash
# Set up (tools/bootstrap.sh), then stylize the built-in demo bedroom with the demo target image
# and a style text at the fast preset. CLIP weights are used when present: --clip DIR among the
# extra arguments, else T2S_CLIP, else the folder tools/get-clip.sh downloads into
# (${XDG_DATA_HOME:-~/.local/share}/text2scene/clip-vit-base-patch32). Without them the run is
# colour-guided only, and the script ends with the one command that turns text guidance on.
# Extra arguments go to `text2scene stylize`.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
tools/bootstrap.sh
build/text2scene info
out=${T2S_DEMO_OUT:-out/demo}
build/text2scene stylize assets/demo/scene.json --target assets/demo/target.png \
  --style "mid-century" --preset fast --out "$out" "$@"
echo "report: $root/$out/report.html"
if ! grep -Eq '^[[:space:]]*"clip":[[:space:]]*true' "$out/summary.json"; then
  echo "text guidance was off (no CLIP weights); to turn it on, run: tools/get-clip.sh   (then tools/demo.sh again)"
fi
