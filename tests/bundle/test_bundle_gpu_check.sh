#!/usr/bin/env bash
# The GPU check's rehearsal: the bundle's gpu-check.sh (tools/gpu-check.sh, as carried) run end to
# end in the sandbox that hides this system (tools/bundle-sandbox.sh), on lavapipe
# (T2S_GPU_CHECK_ALLOW_CPU=1): the bundled GPU tests, bench ops render, the demo at the fast
# preset and at the paper-shaped settings, the tiny same-result run, one table. It must pass and
# finish within 8 minutes, the budget a GPU node gives it. Its results stay in OUT/rehearsal, the
# folder tools/bundle.sh --rehearsal takes to record a bundle's lavapipe figures.
#   tests/bundle/test_bundle_gpu_check.sh OUT      (OUT/current: the bundle made by make_bundle.sh)
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh" "$1"
rm -rf "$out/rehearsal"
mkdir -p "$out/rehearsal"
start=$SECONDS
rc=0
T2S_SANDBOX_ENV="T2S_GPU_CHECK_ALLOW_CPU=1" "$root/tools/bundle-sandbox.sh" "$src" "$out/rehearsal" \
  bash "/opt/$name/gpu-check.sh" --out /out || rc=$?
took=$((SECONDS - start))
[ $rc = 77 ] && exit 77
echo "gpu-check.sh --bundle on lavapipe in the sandbox: exit $rc in $took s"
failed=0
[ $rc = 0 ] || { echo "FAIL: gpu-check.sh exit $rc"; failed=1; }
[ $took -le 480 ] || { echo "FAIL: over 8 minutes ($took s)"; failed=1; }
sum=$out/rehearsal/summary.txt
for row in "tests .* 0 failed" "demo, L_hist .* -> " "demo-paper, L_hist .* -> " "same result (vs lavapipe) *ok: " "total, s"; do
  grep -q "^$row" "$sum" 2>/dev/null || { echo "FAIL: summary.txt has no row '$row'"; failed=1; }
done
[ $failed = 0 ] && echo "PASS: the GPU check runs from the bundle, on nothing but glibc and lavapipe, in $took s"
exit $failed
