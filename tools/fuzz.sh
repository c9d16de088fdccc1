#!/usr/bin/env bash
# libFuzzer runs of the parser harnesses (tests/fuzz/fuzz_<name>.c) under ASan + UBSan.
#   tools/fuzz.sh NAME SECONDS   fuzz one harness for SECONDS
#   tools/fuzz.sh all SECONDS    every harness for SECONDS each ($T2S_JOBS at a time, default 2)
#   tools/fuzz.sh list           the harness names
# Builds (incrementally) into build-fuzz/ with clang; seeds are generated into build-fuzz/seeds/,
# new inputs libFuzzer finds are kept in build-fuzz/corpus/<name>/ for the next run, and
# crashes / leaks / timeouts (> 5 s per input) are written to build-fuzz/artifacts/<name>/.
# Exit status 1 when any harness found a problem. The regression inputs tests/fuzz/regressions/
# <name>/ are part of every run (and of every ctest run, through fuzz_regress_<name>).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${T2S_FUZZ_BUILD_DIR:-$root/build-fuzz}
cd "$root"

harnesses=$(cd tests/fuzz && ls fuzz_*.c | sed 's/^fuzz_//; s/\.c$//')
if [ "${1:-}" = list ]; then echo "$harnesses"; exit 0; fi
if [ $# -ne 2 ] || ! [[ "$2" =~ ^[0-9]+$ ]]; then
  echo "usage: tools/fuzz.sh NAME|all SECONDS   (names: $(echo $harnesses))" >&2
  exit 2
fi
name=$1 seconds=$2
if [ "$name" != all ] && ! grep -qx "$name" <<<"$harnesses"; then
  echo "tools/fuzz.sh: no harness '$name' (names: $(echo $harnesses))" >&2
  exit 2
fi

# -O1 -g keeps asserts (no NDEBUG) and readable stacks while staying fast enough to fuzz.
if [ ! -f "$build/build.ninja" ]; then
  CC=clang CXX=clang++ cmake -S "$root" -B "$build" -G Ninja -DT2S_FUZZ=ON -DCMAKE_BUILD_TYPE=FuzzO1 \
    -DCMAKE_C_FLAGS_FUZZO1="-O1 -g" -DCMAKE_CXX_FLAGS_FUZZO1="-O1 -g" >/dev/null
fi
if [ "$name" = all ]; then targets=fuzz_all; else targets="fuzz_$name make_fuzz_seeds"; fi
ninja -C "$build" ${T2S_JOBS:+-j$T2S_JOBS} $targets >/dev/null
rm -rf "$build/seeds"
"$build/tests/fuzz/make_fuzz_seeds" "$build/seeds"

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=1
export LSAN_OPTIONS=suppressions=$root/tests/fuzz/lsan-fuzz.supp
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1

dict_of() {
  case $1 in
    gltf|scene_glb) echo "$root/tests/fuzz/dict/gltf.dict" ;;
    scene_manifest|clip_config|settings|safetensors|tokenizer_files) echo "$root/tests/fuzz/dict/json.dict" ;;
    checkpoint|image) echo "$root/tests/fuzz/dict/$1.dict" ;;
  esac
}

# One harness: libFuzzer writes its log to build-fuzz/logs/<name>.log; prints one summary line.
run_one() {
  local n=$1 dict corpus="$build/corpus/$1" art="$build/artifacts/$1/" log="$build/logs/$1.log"
  mkdir -p "$corpus" "$art" "$build/logs"
  local inputs=("$corpus" "$build/seeds/$n")
  [ -d "tests/fuzz/regressions/$n" ] && inputs+=("tests/fuzz/regressions/$n")
  dict=$(dict_of "$n")
  local rc=0
  "$build/tests/fuzz/fuzz_$n" -max_total_time="$seconds" -timeout=5 -rss_limit_mb=2048 -print_final_stats=1 \
    ${dict:+-dict="$dict"} -artifact_prefix="$art" "${inputs[@]}" >"$log" 2>&1 || rc=$?
  local execs cov
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | sed 's/cov: //')
  if [ $rc -eq 0 ]; then
    printf '%-16s ok      %9s execs  %6s edges  corpus %s\n' "$n" "${execs:-?}" "${cov:-?}" "$(ls "$corpus" | wc -l)"
  else
    printf '%-16s FAILED  %9s execs  %6s edges  (see %s, input in %s)\n' "$n" "${execs:-?}" "${cov:-?}" "$log" "$art"
    grep -m1 -E 'ERROR: |runtime error|SUMMARY' "$log" | sed 's/^/    /' || true
    return 1
  fi
}

if [ "$name" != all ]; then
  run_one "$name"
  exit
fi
jobs=${T2S_JOBS:-2}
status=0
pids=()
for n in $harnesses; do
  run_one "$n" &
  pids+=($!)
  if [ ${#pids[@]} -ge "$jobs" ]; then wait "${pids[0]}" || status=1; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
