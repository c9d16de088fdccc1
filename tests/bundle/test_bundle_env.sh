#!/usr/bin/env bash
# The bundle's environment (tools/bundle/env.sh) on the machines it is meant for, each faked in a
# bubblewrap sandbox with static busybox as the only program: which Vulkan loader it takes (the
# system's when there is one, else the bundle's) and how it finds NVIDIA's driver (a manifest in
# the loader's folders: nothing to do; NVIDIA's container runtime layout under /usr/local/nvidia,
# with its manifest or only its library; VK_DRIVER_FILES set by the caller; an old system loader
# that only reads VK_ICD_FILENAMES), and that sourcing it twice adds nothing twice. Skips (77)
# without bubblewrap, busybox-static, or namespaces.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
command -v bwrap >/dev/null && [ -x /bin/busybox ] ||
  { echo "SKIP: bwrap or /bin/busybox not found (bubblewrap, busybox-static: tools/deps.txt)"; exit 77; }
bwrap --unshare-all --ro-bind / / true 2>/dev/null || { echo "SKIP: bubblewrap cannot create namespaces here"; exit 77; }
t=$(mktemp -d /tmp/t2s-bundle-env-XXXXXX)
trap 'rm -rf "$t"' EXIT
mkdir -p "$t/bin" "$t/bundle/lib/vulkan" "$t/bundle/share/vulkan/icd.d"
cp /bin/busybox "$t/bin/busybox"
for a in $(/bin/busybox --list); do [ -e "$t/bin/$a" ] || ln -s busybox "$t/bin/$a"; done
cp "$root/tools/bundle/env.sh" "$t/bundle/env.sh"
: >"$t/bundle/lib/vulkan/libvulkan.so.1"
: >"$t/bundle/share/vulkan/icd.d/nvidia_icd.json"
failed=0

# case NAME "FILE..." "ENV..." CHECK...: FILE is a path made (empty) in the fake system (a
# ".json" gets a manifest naming libGLX_nvidia; PATH@TARGET is a symlink), CHECK a line of the
# output (grep -x): what env.sh said, then the variables as a program it starts sees them
case_() {
  local name=$1 files=$2 envs=$3; shift 3
  local sys=$t/sys-$name args=() f
  mkdir -p "$sys"
  for f in $files; do
    mkdir -p "$sys$(dirname "${f%@*}")"
    case "$f" in
      *@*) ln -s "${f#*@}" "$sys${f%@*}" ;;
      *.json) echo '{"ICD": {"library_path": "libGLX_nvidia.so.0"}}' >"$sys$f" ;;
      *) : >"$sys$f" ;;
    esac
  done
  for d in "$sys"/*; do [ -e "$d" ] && args+=(--ro-bind "$d" "/${d#"$sys"/}"); done
  for kv in $envs; do args+=(--setenv "${kv%%=*}" "${kv#*=}"); done
  local got
  got=$(bwrap --unshare-all --die-with-parent --clearenv --proc /proc --dev /dev --tmpfs /tmp \
    --ro-bind "$t/bin" /bin --ro-bind "$t/bundle" /b "${args[@]}" --setenv PATH /bin --setenv HOME /tmp \
    --setenv T2S_BUNDLE /b /bin/sh -c '. /b/env.sh; exec sh -c ". /b/env.sh
      echo LD_LIBRARY_PATH=\${LD_LIBRARY_PATH:-}; echo VK_ADD_DRIVER_FILES=\${VK_ADD_DRIVER_FILES:-}
      echo VK_ICD_FILENAMES=\${VK_ICD_FILENAMES:-}; echo VK_DRIVER_FILES=\${VK_DRIVER_FILES:-}"' 2>&1) || true
  local ok=1 c
  for c in "$@"; do grep -qx -- "$c" <<<"$got" || { ok=0; echo "FAIL $name: no line '$c' in:"; sed 's/^/    /' <<<"$got"; }; done
  [ $ok = 1 ] && echo "ok   $name" || failed=1
}
# (each case sources env.sh, then once more in a program started from there, as the launcher
# run by gpu-check.sh does: a value added twice would show)

case_ bare "" "T2S_BUNDLE_VERBOSE=1" \
  "bundle: Vulkan loader: the bundle's (the host has none), /b/lib/vulkan/libvulkan.so.1" \
  "bundle: NVIDIA driver: none here (no manifest names it, no libGLX_nvidia.so.0)" \
  "LD_LIBRARY_PATH=/b/lib/vulkan" "VK_ADD_DRIVER_FILES="
case_ system-loader "/usr/lib/x86_64-linux-gnu/libvulkan.so.1" "T2S_BUNDLE_VERBOSE=1" \
  "bundle: Vulkan loader: the host's, /usr/lib/x86_64-linux-gnu/libvulkan.so.1" "LD_LIBRARY_PATH="
case_ forced-bundle-loader "/usr/lib/x86_64-linux-gnu/libvulkan.so.1" "T2S_BUNDLE_LOADER=bundle" \
  "LD_LIBRARY_PATH=/b/lib/vulkan"
case_ manifest-in-etc "/etc/vulkan/icd.d/nvidia_icd.json /usr/lib/x86_64-linux-gnu/libGLX_nvidia.so.0" \
  "T2S_BUNDLE_VERBOSE=1" "bundle: NVIDIA driver: /etc/vulkan/icd.d/nvidia_icd.json (in the loader's own folders)" \
  "VK_ADD_DRIVER_FILES=" "VK_ICD_FILENAMES="
case_ container-runtime-manifest "/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json /usr/local/nvidia/lib64/libGLX_nvidia.so.0" "" \
  "VK_ADD_DRIVER_FILES=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json" \
  "LD_LIBRARY_PATH=/usr/local/nvidia/lib64:/b/lib/vulkan"
case_ container-runtime-library-only "/usr/local/nvidia/lib64/libGLX_nvidia.so.0" "" \
  "VK_ADD_DRIVER_FILES=/b/share/vulkan/icd.d/nvidia_icd.json" "LD_LIBRARY_PATH=/usr/local/nvidia/lib64:/b/lib/vulkan"
case_ library-in-system-folder "/usr/lib/x86_64-linux-gnu/libGLX_nvidia.so.0" "" \
  "VK_ADD_DRIVER_FILES=/b/share/vulkan/icd.d/nvidia_icd.json" "LD_LIBRARY_PATH=/b/lib/vulkan"
case_ old-system-loader "/usr/lib/x86_64-linux-gnu/libvulkan.so.1.2.131 /usr/lib/x86_64-linux-gnu/libvulkan.so.1@libvulkan.so.1.2.131 /usr/lib/x86_64-linux-gnu/libGLX_nvidia.so.0" "" \
  "VK_ICD_FILENAMES=/b/share/vulkan/icd.d/nvidia_icd.json" "VK_ADD_DRIVER_FILES="
case_ caller-says "/usr/local/nvidia/lib64/libGLX_nvidia.so.0" "VK_DRIVER_FILES=/x/my_icd.json" \
  "VK_DRIVER_FILES=/x/my_icd.json" "VK_ADD_DRIVER_FILES=" "LD_LIBRARY_PATH=/b/lib/vulkan"
[ $failed = 0 ] && echo "PASS: env.sh chose the loader and found the driver in every layout"
exit $failed
