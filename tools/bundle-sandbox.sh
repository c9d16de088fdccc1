#!/usr/bin/env bash
# Run a command the way a stranger's machine runs a bundle (tools/bundle.sh): in a bubblewrap
# sandbox that hides this system. Visible there: the bundle (read-only, at /opt/<its name>),
# glibc and libgcc_s (tools/bundle/host-libs.txt), Mesa's lavapipe Vulkan driver (its manifest
# and exactly the libraries it loads), static
# busybox and bash for the shell, an empty /tmp and one output folder; no network, none of the
# caller's environment, no ldconfig cache and no Vulkan loader but the bundle's.
#
#   tools/bundle-sandbox.sh BUNDLE OUT COMMAND [ARGS...]
# Inside: $T2S_BUNDLE is the bundle's path, OUT is /out (read-write, the working folder),
# PATH=/usr/bin (busybox's commands and bash). T2S_SANDBOX_ENV="NAME=VALUE ..." adds variables.
# Exit: the command's; 77 when bubblewrap is missing or cannot make namespaces on this machine.
set -euo pipefail
[ $# -ge 3 ] || { awk 'NR > 1 && !/^#/ {exit} NR > 1' "$0" >&2; exit 2; }
bundle=$(cd "$1" && pwd) out=$2
shift 2
command -v bwrap >/dev/null || { echo "SKIP: bwrap not found (Debian package bubblewrap, tools/deps.txt)"; exit 77; }
bwrap --unshare-all --ro-bind / / true 2>/dev/null ||
  { echo "SKIP: bubblewrap cannot create namespaces here ($(bwrap --unshare-all --ro-bind / / true 2>&1 | head -1))"; exit 77; }
for f in /bin/busybox /bin/bash-static; do
  [ -x "$f" ] || { echo "SKIP: $f not found (Debian packages busybox-static, bash-static: tools/deps.txt)"; exit 77; }
done
mkdir -p "$out"
out=$(cd "$out" && pwd)
name=$(basename "$bundle")
multiarch=/usr/lib/x86_64-linux-gnu

# the shell: busybox's commands as links to it, and bash
tmp=$(mktemp -d /tmp/t2s-sandbox-XXXXXX)
trap 'rm -rf "$tmp"' EXIT
mkdir "$tmp/bin"
cp /bin/busybox "$tmp/bin/busybox"
cp /bin/bash-static "$tmp/bin/bash"
for a in $(/bin/busybox --list); do [ -e "$tmp/bin/$a" ] || ln -s busybox "$tmp/bin/$a"; done

args=(--unshare-all --die-with-parent --new-session --clearenv
      --proc /proc --dev /dev --tmpfs /tmp
      --ro-bind "$tmp/bin" /usr/bin
      --symlink usr/bin /bin --symlink usr/lib /lib --symlink usr/lib64 /lib64
      --symlink ../lib/x86_64-linux-gnu/ld-linux-x86-64.so.2 /usr/lib64/ld-linux-x86-64.so.2)
bind() { args+=(--ro-bind "$(readlink -f "$1")" "$2"); }
# what a bundle takes from the system: glibc and libgcc_s
host_libs=" $(grep -v '^#' "$(dirname "$0")/bundle/host-libs.txt" | tr '\n' ' ') "
for lib in $host_libs; do
  [ -e "$multiarch/$lib" ] && bind "$multiarch/$lib" "$multiarch/$lib"
done
# lavapipe: its manifest and what it loads, each at the path the dynamic linker finds it under
icd=/usr/share/vulkan/icd.d/lvp_icd.x86_64.json
[ -f "$icd" ] || { echo "SKIP: no lavapipe here ($icd; Debian package mesa-vulkan-drivers)"; exit 77; }
lvp=$(sed -n 's/.*"library_path": *"\([^"]*\)".*/\1/p' "$icd")
bind "$icd" "$icd"
bind "$lvp" "$lvp"
while read -r soname path; do
  [[ $host_libs == *" $soname "* ]] && continue
  bind "$path" "$multiarch/$soname"
done < <(ldd "$lvp" | awk '$2 == "=>" && $3 ~ /^\// {print $1, $3}')
# the bundle and the output folder
args+=(--ro-bind "$bundle" "/opt/$name" --bind "$out" /out --chdir /out
       --setenv PATH /usr/bin --setenv HOME /tmp --setenv TMPDIR /tmp --setenv LANG C
       --setenv T2S_BUNDLE "/opt/$name")
for kv in ${T2S_SANDBOX_ENV:-}; do args+=(--setenv "${kv%%=*}" "${kv#*=}"); done
rc=0
bwrap "${args[@]}" "$@" || rc=$?
exit $rc
