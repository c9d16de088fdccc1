#!/usr/bin/env bash
# ctest fixture of the bundle tests: makes the bundle with tools/bundle.sh (its own build folder
# under the test build, so a developer's build-bundle/ is left alone), or takes the one named by
# T2S_TEST_BUNDLE (a bundle folder or its .tar.zst), and points OUT/current at it.
#   tests/bundle/make_bundle.sh OUT
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
out=$1
mkdir -p "$out"
rm -f "$out/current"
if [ -n "${T2S_TEST_BUNDLE:-}" ]; then
  given=$(readlink -f "$T2S_TEST_BUNDLE")
  case "$given" in
    *.tar.zst)
      rm -rf "$out/given" && mkdir -p "$out/given"
      zstd -dc "$given" | tar -x -C "$out/given"
      ln -s "$(ls -d "$out"/given/*/ | head -1)" "$out/current" ;;
    *) ln -s "$given" "$out/current" ;;
  esac
  echo "bundle: $given (T2S_TEST_BUNDLE)"
else
  start=$SECONDS
  "$root/tools/bundle.sh" --out "$out" --build "$out/build"
  ln -s "$(ls -d "$out"/text2scene-*/ | head -1)" "$out/current"
  echo "tools/bundle.sh: $((SECONDS - start)) s"
fi
