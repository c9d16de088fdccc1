#!/usr/bin/env bash
# A relocatable text2scene for machines where nothing can be installed or built (an offline GPU
# node in a CUDA or PyTorch container, a cluster without root): one folder, and the same as a
# .tar.zst, that runs wherever it is unpacked on x86-64 Linux with glibc 2.34 or later and a
# Vulkan driver. It holds the binary (a second CMake configuration, build-bundle/: T2S_BUNDLE
# with static archives, T2S_IMAGE_IO=minimal), the shared libraries that have no archive, the
# Vulkan loader (used when the host has none), the report's 3D viewer, the demo scene, the GPU
# tests that check kernels against their C references, tools/gpu-check.sh, and a launcher.
#
#   tools/bundle.sh [--out DIR] [--build DIR] [--no-tar] [--rehearsal DIR]
#     --out DIR        where the folder and its .tar.zst go (default out/bundle)
#     --build DIR      the bundle's build folder (default build-bundle)
#     --no-tar         the folder only
#     --rehearsal DIR  a rehearsal of gpu-check.sh on lavapipe with this bundle (docs/gpu-check.md):
#                      its figures.tsv and tiny same-result run are carried, so gpu-check.sh on the
#                      GPU node prints them beside its own and compares with them where the node
#                      has no lavapipe
# Prints the folder, the archive and their sizes. Needs patchelf and zstd (tools/deps.txt).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=$root/out/bundle build=$root/build-bundle tar=1 rehearsal=""
while [ $# -gt 0 ]; do
  case "$1" in
    --out) out=$2; shift 2 ;;
    --build) build=$2; shift 2 ;;
    --no-tar) tar=0; shift ;;
    --rehearsal) rehearsal=$(cd "$2" && pwd) || exit 1; shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ {exit} NR > 1' "$0"; exit 0 ;;
    *) echo "bundle.sh: unknown argument '$1' (--help)" >&2; exit 2 ;;
  esac
done
if [ -n "$rehearsal" ]; then
  for f in figures.tsv same/device/summary.json same/device/renders/overview.png; do
    [ -s "$rehearsal/$f" ] || { echo "bundle.sh: $rehearsal has no $f (a finished gpu-check.sh run?)" >&2; exit 1; }
  done
fi
for cmd in cmake ninja patchelf strip zstd python3; do
  command -v "$cmd" >/dev/null || { echo "bundle.sh: $cmd not found (tools/deps.txt)" >&2; exit 1; }
done
mkdir -p "$out"
out=$(cd "$out" && pwd)

# 1. build: the tool, the viewer and the bundled tests (ctest label bundle)
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DT2S_BUNDLE=ON -DT2S_IMAGE_IO=minimal >/dev/null
targets=(text2scene t2s_bundle_tests)
grep -q '^build t2s_viewer:' "$build/build.ninja" && targets+=(t2s_viewer)
ninja -C "$build" ${T2S_JOBS:+-j$T2S_JOBS} "${targets[@]}"
# the entries as "NAME PROGRAM [VAR=value ...]", test programs only (ctest names a program once it
# is built): an entry's own variables (test_nn_ops' op groups), not the environment every ctest
# entry has (validation, folders of this build)
ctest --test-dir "$build" --show-only=json-v1 -L '^bundle$' >"$build/bundle-tests.json"
python3 - "$build/bundle-tests.json" "$build/bundle-tests-slow.txt" >"$build/bundle-tests.txt" <<'PY'
import json, os, sys
tests_dir = os.path.join(os.path.dirname(os.path.abspath(sys.argv[1])), "tests") + "/"
common = ("T2S_VALIDATE", "T2S_SHARED_DATA", "T2S_BUILD_DIR", "T2S_TOOL", "XDG_", "VK_LAYER_ENABLES")
slow = open(sys.argv[2], "w")  # the entries labelled slow: minutes on lavapipe (a CPU rehearsal leaves them out)
for t in json.load(open(sys.argv[1]))["tests"]:
    if not t.get("command") or not t["command"][0].startswith(tests_dir):
        continue  # the fixtures those tests require (the cache folder's clean-up)
    env = next((p["value"] for p in t.get("properties", []) if p["name"] == "ENVIRONMENT"), [])
    own = [v for v in env if not v.startswith(common)]
    assert all(" " not in v for v in own), (t["name"], own)
    print(" ".join([t["name"], os.path.basename(t["command"][0])] + own))
    if "slow" in next((p["value"] for p in t.get("properties", []) if p["name"] == "LABELS"), []):
        print(t["name"], file=slow)
PY
mapfile -t tests < <(awk '{print $2}' "$build/bundle-tests.txt" | sort -u)
[ ${#tests[@]} -gt 0 ] || { echo "bundle.sh: no test carries the label bundle (tests/CMakeLists.txt)" >&2; exit 1; }
version=$("$build/text2scene" --version 2>/dev/null | awk '{print $NF; exit}')
[ -n "$version" ] || version=0

# 2. the folder
name=text2scene-$version-linux-$(uname -m)
b=$out/$name
rm -rf "$b" "$b.tar.zst"
mkdir -p "$b/bin" "$b/lib/vulkan" "$b/tests" "$b/share/text2scene/tools" "$b/share/text2scene/assets" \
  "$b/share/vulkan/icd.d" "$b/share/doc"
install -m 0755 "$build/text2scene" "$b/bin/text2scene"
for t in "${tests[@]}"; do install -m 0755 "$build/tests/$t" "$b/tests/$t"; done
install -m 0644 "$build/bundle-tests.txt" "$b/tests/list.txt"
install -m 0644 "$build/bundle-tests-slow.txt" "$b/tests/slow.txt"
install -m 0755 "$root/tools/bundle/text2scene" "$b/text2scene"
install -m 0644 "$root/tools/bundle/env.sh" "$b/env.sh"
install -m 0755 "$root/tools/gpu-check.sh" "$b/gpu-check.sh"
install -m 0755 "$root/tools/get-clip.sh" "$b/get-clip.sh"
install -m 0644 "$root/tools/bundle/README.txt" "$b/README.txt"
install -m 0644 "$root/tools/bundle/host-libs.txt" "$b/share/text2scene/host-libs.txt"
cp -r "$root/assets/demo" "$b/share/text2scene/assets/demo"
install -m 0644 "$root/tools/torch_baseline.py" "$root/tools/gpu-check-paper.json" "$b/share/text2scene/tools/"
install -m 0644 "$root/deploy/container/nvidia_icd.json" "$b/share/vulkan/icd.d/nvidia_icd.json"
if [ -f "$build/viewer/t2s-viewer.js" ]; then
  mkdir -p "$b/share/text2scene/viewer"
  install -m 0644 "$build/viewer/t2s-viewer.js" "$b/share/text2scene/viewer/"
else
  echo "bundle.sh: warning: no 3D viewer (three.js / esbuild missing: tools/bootstrap.sh); reports will show stills" >&2
fi
if [ -n "$rehearsal" ]; then
  install -m 0644 "$rehearsal/figures.tsv" "$b/share/text2scene/lavapipe-figures.tsv"
  install -D -m 0644 "$rehearsal/same/device/summary.json" "$b/share/text2scene/lavapipe-same/summary.json"
  install -D -m 0644 "$rehearsal/same/device/renders/overview.png" "$b/share/text2scene/lavapipe-same/renders/overview.png"
fi

# 3. the shared libraries the binaries need beyond what the system gives (tools/bundle/host-libs.txt),
#    the Vulkan loader in lib/vulkan: env.sh uses it only where the host has none
host_libs=" $(grep -v '^#' "$root/tools/bundle/host-libs.txt" | tr '\n' ' ') "
is_host_lib() { [[ $host_libs == *" $1 "* ]]; }
libs=$( { ldd "$b/bin/text2scene"; for t in "${tests[@]}"; do ldd "$b/tests/$t"; done; } |
  awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}' | sort -u)
if ldd "$b/bin/text2scene" "${tests[@]/#/$b/tests/}" | grep -q 'not found'; then
  echo "bundle.sh: a library is missing here:" >&2; ldd "$b/bin/text2scene" | grep 'not found' >&2; exit 1
fi
declare -A from # bundled file -> where it came from
while read -r soname path; do
  is_host_lib "$soname" && continue
  dest=$b/lib
  [ "$soname" = libvulkan.so.1 ] && dest=$b/lib/vulkan
  install -m 0644 "$(readlink -f "$path")" "$dest/$soname"
  from[$dest/$soname]=$(readlink -f "$path")
done <<<"$libs"
# their own dependencies, until nothing new turns up
while :; do
  new=0
  for f in "$b"/lib/*.so* "$b"/lib/vulkan/*.so*; do
    while read -r soname path; do
      is_host_lib "$soname" && continue
      [ -e "$b/lib/$soname" ] || [ -e "$b/lib/vulkan/$soname" ] && continue
      install -m 0644 "$(readlink -f "$path")" "$b/lib/$soname"; new=1
      from[$b/lib/$soname]=$(readlink -f "$path")
    done < <(ldd "$f" | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}')
  done
  [ $new = 0 ] && break
done
# relocatable: every ELF finds its libraries relative to itself, and carries no symbols
patchelf --set-rpath '$ORIGIN/../lib' "$b/bin/text2scene" "${tests[@]/#/$b/tests/}"
for f in "$b"/lib/*.so* "$b"/lib/vulkan/*.so*; do patchelf --set-rpath '$ORIGIN' "$f"; done
strip --strip-all "$b/bin/text2scene" "${tests[@]/#/$b/tests/}"
strip --strip-unneeded "$b"/lib/*.so* "$b"/lib/vulkan/*.so*

# the oldest glibc it runs on: the newest symbol version any of it asks for
glibc_needed=$(objdump -T "$b/bin/text2scene" "${tests[@]/#/$b/tests/}" "$b"/lib/*.so* "$b"/lib/vulkan/*.so* |
  grep -o 'GLIBC_[0-9][0-9.]*' | sed 's/GLIBC_//' | sort -V | tail -1)
if [ "$(printf '%s\n2.34\n' "$glibc_needed" | sort -V | tail -1)" != 2.34 ]; then
  echo "bundle.sh: the bundle needs glibc $glibc_needed, more than 2.34 (RHEL 9); these ask for it:" >&2
  objdump -T "$b/bin/text2scene" "${tests[@]/#/$b/tests/}" "$b"/lib/*.so* | grep -E "GLIBC_2\.(3[5-9]|[4-9][0-9])" >&2
  exit 1
fi

# 4. where every bundled or statically linked library comes from, with its copyright file
declare -A pkgs
origin() { # file -> $got = "package version" of the Debian package that installed it
  local pkg
  pkg=$(dpkg -S "$(readlink -f "$1")" 2>/dev/null | head -1 | cut -d: -f1)
  got="?"
  [ -n "$pkg" ] && pkgs[$pkg]=1 && got="$pkg $(dpkg-query -W -f='${Version}' "$pkg")"
}
{
  echo "text2scene $version ($(git -C "$root" describe --always --dirty 2>/dev/null || echo unknown)), built $(date -u +%Y-%m-%d) on $(. /etc/os-release; echo "$PRETTY_NAME")"
  echo "configuration: T2S_BUNDLE=ON, T2S_IMAGE_IO=minimal (PNG and JPEG), RelWithDebInfo, stripped"
  echo "needs: x86-64 Linux, glibc $glibc_needed or later with libgcc_s.so.1 (share/text2scene/host-libs.txt), a Vulkan 1.2 driver"
  echo
  echo "shared libraries (lib/; lib/vulkan/ only where the host has no Vulkan loader):"
  for f in "$b"/lib/*.so* "$b"/lib/vulkan/*.so*; do
    origin "${from[$f]}"
    printf '  %-30s %6s KiB  %s\n' "${f#"$b"/}" $(( $(stat -c %s "$f") / 1024 )) "$got"
  done
  echo
  echo "linked statically into bin/text2scene and tests/:"
  while read -r a; do
    [ -n "$a" ] || continue
    origin "$a"
    printf '  %-30s %s\n' "$(basename "$a")" "$got"
  done <"$build/bundle-archives.txt"
} >"$b/MANIFEST.txt"
for pkg in "${!pkgs[@]}"; do
  [ -f "/usr/share/doc/$pkg/copyright" ] && install -D -m 0644 "/usr/share/doc/$pkg/copyright" "$b/share/doc/$pkg/copyright"
done

# 5. nothing in it may name this machine's folders
leaks=$(grep -rlF -e "$root" -e "$build" "$b" || true)
[ -z "$leaks" ] || { echo "bundle.sh: these files name a build path ($root): $leaks" >&2; exit 1; }

size() { du -sb "$1" | awk '{printf "%.1f MiB", $1 / 1048576}'; }
echo "bundle: $b ($(size "$b"))"
if [ $tar = 1 ]; then
  tar -C "$out" -cf - "$name" | zstd -q -19 -T0 -o "$b.tar.zst"
  echo "archive: $b.tar.zst ($(size "$b.tar.zst"))"
fi
