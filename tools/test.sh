#!/usr/bin/env bash
# Set up (tools/bootstrap.sh), build, and run every test with ctest on the default Vulkan device
# (lavapipe on a machine without a GPU) with the Khronos validation layer on, and a subset on
# SwiftShader (tools/test-swiftshader.sh); then build host
# code with AddressSanitizer + UBSan in build-asan/ and run the host tests there (with the fuzz
# regression inputs); last, fuzz every parser harness with libFuzzer for $T2S_FUZZ_SECONDS
# (default 15) each in build-fuzz/ (tools/fuzz.sh; T2S_FUZZ_SECONDS=0 skips that step).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
jobs=${T2S_JOBS:-$(nproc)}

tools/bootstrap.sh
echo "== tests (build/, validation layer on)"
# every run starts from empty caches (pipelines, segmentations, eigenfunctions), so no test
# passes on what an earlier run or an older build left there
rm -rf build/test-cache build-asan/test-cache
ctest --test-dir build --output-on-failure -j "$jobs" --timeout 900 -LE 'swiftshader|deploy_bundle'
# the relocatable bundle made and run as a stranger would (tools/bundle.sh: a second build of
# the tool, then the sandbox, the GPU check's rehearsal and Slurm through it, about 15 minutes on
# 2 cores): only on request, CI's 30 minutes do not hold it
if [ "${T2S_TEST_DEPLOY_BUNDLE:-}" = 1 ]; then
  echo "== the bundle (tools/bundle.sh, label deploy_bundle)"
  T2S_JOBS=$jobs ctest --test-dir build --output-on-failure -L deploy_bundle
else
  echo "== the bundle: SKIPPED (T2S_TEST_DEPLOY_BUNDLE=1 runs the label deploy_bundle)"
fi

# the CI subset again on a second Vulkan implementation, SwiftShader (77: its ICD is absent
# here, which fails under CI=true)
echo "== tests on SwiftShader (tools/test-swiftshader.sh)"
rc=0
T2S_JOBS=$jobs tools/test-swiftshader.sh build || rc=$?
if [ "$rc" -eq 77 ]; then echo "== SwiftShader: SKIPPED"; elif [ "$rc" -ne 0 ]; then exit "$rc"; fi

echo "== host tests under AddressSanitizer + UBSan (build-asan/)"
host_tests="text2scene make_demo_scene $(cd tests && ls test_host_*.c | sed 's/\.c$//' | tr '\n' ' ')"
host_tests+=" make_fuzz_seeds $(cd tests/fuzz && ls fuzz_*.c | sed 's/^fuzz_/fuzz_replay_/; s/\.c$//' | tr '\n' ' ')"
T2S_BUILD_DIR="$root/build-asan" T2S_TARGETS="$host_tests" tools/bootstrap.sh -DT2S_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug
# Leak checking stays on for our code; the Vulkan loader is not loaded by host tests. Full
# (slow) unwinding on malloc so suppressions see the library frames behind libstdc++.
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:fast_unwind_on_malloc=0 LSAN_OPTIONS=suppressions=$root/tools/lsan.supp UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -L host --timeout 900

fuzz_seconds=${T2S_FUZZ_SECONDS:-15}
if [ "$fuzz_seconds" -gt 0 ]; then
  echo "== fuzzing the parsers with libFuzzer, ${fuzz_seconds} s per harness (build-fuzz/)"
  start=$SECONDS
  T2S_JOBS=$jobs tools/fuzz.sh all "$fuzz_seconds"
  echo "fuzzing: $((SECONDS - start)) s including the build"
else
  echo "== fuzzing: SKIPPED (T2S_FUZZ_SECONDS=0)"
fi
