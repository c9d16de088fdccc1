#!/usr/bin/env bash
# Run one ctest entry's command directly, with the environment ctest would give it (the tool's
# path, the shared data, validation on, the build's own cache and data folders: what
# tests/CMakeLists.txt sets), so it can run under a debugger or show its output as it goes.
#   tools/run-test.sh NAME [CASE]     e.g. tools/run-test.sh test_e2e_stylize 'test_bad_inputs*'
#   tools/run-test.sh NAME --list     the names of its cases (cmocka test binaries)
# CASE sets T2S_TEST_CASE (the case filter of every test binary, docs/testing.md). Environment:
#   T2S_BUILD_DIR  the build folder (default build/)
#   T2S_WRAP       a command to run the test under, e.g. T2S_WRAP="gdb --args"
# As ctest does, it first empties the build's test cache folder (T2S_KEEP_CACHE=1 keeps it).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=${T2S_BUILD_DIR:-$root/build}
if [ $# -lt 1 ] || [ $# -gt 2 ] || [ "$1" = "-h" ] || [ "$1" = "--help" ]; then
  sed -n '2,10p' "$0" | sed 's/^# \{0,1\}//' >&2
  exit 2
fi
name=$1
if [ ! -f "$build/CTestTestfile.cmake" ]; then
  echo "run-test: $build is not a configured build (tools/bootstrap.sh)" >&2
  exit 1
fi

# ctest's own description of the entry: its command, environment and working folder
# (by default ctest runs a test in the build folder of the CMakeLists.txt that added it)
spec=$(ctest --test-dir "$build" --show-only=json-v1 -R "^${name}\$" | python3 -c '
import json, os, sys
doc = json.load(sys.stdin)
tests = [t for t in doc["tests"] if t["name"] == sys.argv[1]]
if not tests:
    sys.exit(1)
t = tests[0]
props = {p["name"]: p["value"] for p in t.get("properties", [])}
for e in props.get("ENVIRONMENT", []):
    print("env\0" + e)
graph = doc["backtraceGraph"]
added_in = os.path.dirname(graph["files"][graph["nodes"][t["backtrace"]]["file"]])
default = os.path.join(sys.argv[3], os.path.relpath(added_in, sys.argv[2]))
print("dir\0" + props.get("WORKING_DIRECTORY", default))
for a in t.get("command", []):
    print("arg\0" + a)
' "$name" "$root" "$build" | tr '\0' '\t') || {
  echo "run-test: no test named $name (ctest --test-dir $build -N lists them)" >&2
  exit 1
}

cmd=() envs=() dir=""
while IFS=$'\t' read -r kind value; do
  case $kind in
    env) envs+=("$value") ;;
    dir) dir=$value ;;
    arg) cmd+=("$value") ;;
  esac
done <<< "$spec"
[ ${#cmd[@]} -gt 0 ] || { echo "run-test: $name has no command (not built?)" >&2; exit 1; }
if [ "${2:-}" = --list ]; then
  # a filter that leaves no case makes the binary list its cases (support/testutil.c)
  cd "$dir"
  env "${envs[@]}" T2S_TEST_CASE='-*' "${cmd[@]}" 2>&1 >/dev/null | sed -n 's/^  //p'
  exit 0
fi
[ $# -eq 2 ] && envs+=("T2S_TEST_CASE=$2")
[ "${T2S_KEEP_CACHE:-0}" = 1 ] || rm -rf "$build/test-cache"
cd "$dir"
# shellcheck disable=SC2086 # T2S_WRAP is words on purpose
exec env "${envs[@]}" ${T2S_WRAP:-} "${cmd[@]}"
