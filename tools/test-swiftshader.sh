#!/usr/bin/env bash
# The CI subset on a second Vulkan implementation: SwiftShader, the CPU Vulkan driver Debian's
# chromium package ships (tools/deps.txt). It differs from lavapipe where drivers differ: 4-lane
# subgroups, no shaderInt64 or 64-bit atomics, no fp16 or 16-bit storage, no push descriptors,
# its own rounding. Runs, with the system's Khronos validation layer (never the copy in
# chromium's folder):
#   - the op tests against their C references, the rasterizer and its backward pass, the
#     augmentation and the histogram loss, CLIP parity on a small random model (ctest, SUBSET);
#   - test_e2e_stylize_second_device: a tiny-preset stylize of the small scene with a tiny random
#     CLIP and displacement (every stage; T2S_TEST_SECOND_DEVICE_DEMO=1 adds the demo colour-only),
#     on lavapipe and on SwiftShader at once: final L_hist within 2 %, the overview within the mean
#     absolute difference that test states.
# Left out (time: SwiftShader runs these kernels several times slower than lavapipe): the full-size
# CLIP parity (test_nn_clip_gpu_full), the other stylize tests (kills, resume, textures, viewer,
# batches), the LNSF tests and every *_lanes16 / *_noi64 entry (they exercise lavapipe's settings).
# Prints the chromium / SwiftShader versions it used. Exit 77 when the ICD is absent (1 under
# CI=true). Usage: tools/test-swiftshader.sh [build dir]  (T2S_SWIFTSHADER_ICD: another manifest)
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
build=${1:-${T2S_BUILD_DIR:-$root/build}}
jobs=${T2S_JOBS:-$(nproc)}
icd=${T2S_SWIFTSHADER_ICD:-/usr/lib/chromium/vk_swiftshader_icd.json}
system_layers=/usr/share/vulkan/explicit_layer.d
SUBSET='test_gpu_runtime|test_gpu_validation|test_gpu_int64_fallback|test_nn_ops|test_nn_ops_matmul|test_nn_ops_attention|test_nn_ops_embed_adam|test_render_raster|test_render_grad|test_render_augment|test_style_hist|test_nn_clip_gpu'

skip() {
  echo "SKIP: $*"
  if [ "${CI:-}" = true ]; then
    echo "CI=true: the SwiftShader subset is part of CI (install chromium, tools/deps.txt)" >&2
    exit 1
  fi
  exit 77
}
fail() { echo "test-swiftshader: $*" >&2; exit 1; }

[ -r "$icd" ] || skip "no SwiftShader ICD manifest at $icd (Debian package chromium)"
lib=$(sed -n 's/.*"library_path" *: *"\([^"]*\)".*/\1/p' "$icd")
case "$lib" in /*) ;; *) lib=$(realpath -m "$(dirname "$icd")/$lib") ;; esac
[ -r "$lib" ] || skip "the SwiftShader ICD names $lib, which is absent"
[ -x "$build/text2scene" ] || fail "no $build/text2scene: build first (tools/bootstrap.sh)"

# Only the system's layers: chromium's folder carries its own libVkLayer_khronos_validation.so,
# which an inherited VK_LAYER_PATH / VK_ADD_LAYER_PATH could put in front.
[ -r "$system_layers/VkLayer_khronos_validation.json" ] ||
  fail "the system validation layer is not installed ($system_layers/VkLayer_khronos_validation.json; Debian package vulkan-validationlayers)"
export VK_LAYER_PATH=$system_layers
unset VK_ADD_LAYER_PATH VK_INSTANCE_LAYERS VK_LOADER_LAYERS_ENABLE 2>/dev/null || true
export VK_ICD_FILENAMES=$icd VK_DRIVER_FILES=$icd

chromium_version=$(dpkg-query -W -f '${Version}' chromium 2>/dev/null || echo "unknown (not from a Debian package)")
layer_version=$(dpkg-query -W -f '${Version}' vulkan-validationlayers 2>/dev/null || echo unknown)
echo "== SwiftShader ($lib) from chromium $chromium_version; validation layer vulkan-validationlayers $layer_version"
info_err=$(mktemp)
trap 'rm -f "$info_err"' EXIT
# which validation library the loader really opens (the dynamic linker's own record)
loaded=$(T2S_VALIDATE=1 LD_DEBUG=libs "$build/text2scene" info 2>&1 >/dev/null |
         sed -n 's/.*calling init: \(.*libVkLayer_khronos_validation[^ ]*\).*/\1/p' | head -n 1 || true)
if T2S_VALIDATE=1 "$build/text2scene" info >"$info_err.out" 2>"$info_err"; then
  sed -n '1,40p' "$info_err.out" | grep -i -E 'swiftshader|device|driver|subgroup|int64|fp16|push' | sed 's/^/   /' || true
else
  cat "$info_err.out" "$info_err" | sed 's/^/   /'
  rm -f "$info_err.out"
  if grep -q 'VK_KHR_push_descriptor' "$info_err"; then
    fail "SwiftShader needs descriptor sets (VK_KHR_push_descriptor absent): the descriptor-set binding path (issue 23 section 1) is not in this build, so nothing can run there yet"
  fi
  fail "text2scene info fails on SwiftShader"
fi
rm -f "$info_err.out"
[ -n "$loaded" ] || fail "could not see the validation layer being loaded (LD_DEBUG=libs)"
case "$loaded" in
  /usr/lib/chromium/*) fail "the loader opened chromium's validation layer ($loaded), not the system's" ;;
esac
echo "   validation layer: $loaded"

start=$SECONDS
echo "== op, render, histogram and CLIP tests on SwiftShader"
rm -rf "$build/test-cache"
ctest --test-dir "$build" --output-on-failure -j "$jobs" --timeout 900 -R "^($SUBSET)\$"
ops_s=$((SECONDS - start))
echo "== tiny stylize on lavapipe and on SwiftShader (test_e2e_stylize_second_device)"
log=$(mktemp)
rc=0
T2S_SECOND_ICD=$icd ctest --test-dir "$build" --output-on-failure --timeout 1200 -L swiftshader -V >"$log" 2>&1 || rc=$?
grep -E '(demo|clip): L_hist|SKIP' "$log" | sed 's/^[0-9]*: /   /' || true
grep -E 'tests passed|tests failed' "$log" || true
if [ "$rc" -ne 0 ]; then
  tail -n 80 "$log"
  rm -f "$log"
  fail "test_e2e_stylize_second_device failed"
fi
rm -f "$log"
echo "SwiftShader subset: ops $ops_s s, stylize $((SECONDS - start - ops_s)) s"
