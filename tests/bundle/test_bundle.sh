#!/usr/bin/env bash
# The bundle (tools/bundle.sh) as a stranger runs it: its .tar.zst fits 60 MiB, is unpacked into
# a fresh folder and run in a sandbox that hides this system (tools/bundle-sandbox.sh: only the
# bundle, glibc and Mesa's lavapipe with its own libraries): every program and library of the
# bundle resolves its libraries inside the bundle or to glibc (the dynamic linker's list, inside
# the sandbox); the launcher works by its path and through a symlink; `info` finds lavapipe;
# the bundled GPU tests pass against their C references; `bench --quick ops` runs (OpenBLAS, linked
# in); a tiny stylize of the demo writes the scene, the report and its 3D viewer; a TIFF is
# refused with one line naming the format. Skips (77) where bubblewrap cannot make namespaces.
#   tests/bundle/test_bundle.sh OUT      (OUT/current: the bundle made by make_bundle.sh)
set -euo pipefail
. "$(dirname "${BASH_SOURCE[0]}")/common.sh" "$1"
start=$SECONDS

work=$(mktemp -d "${TMPDIR:-/tmp}/t2s-bundle-test-XXXXXX")
trap 'rm -rf "$work"' EXIT
if [ -f "$src.tar.zst" ]; then
  bytes=$(stat -c %s "$src.tar.zst")
  echo "archive: $src.tar.zst, $(awk -v b="$bytes" 'BEGIN {printf "%.1f", b / 1048576}') MiB; folder $(du -sb "$src" | awk '{printf "%.1f", $1 / 1048576}') MiB"
  [ "$bytes" -le $((60 * 1048576)) ] || { echo "FAIL: the archive is over 60 MiB"; exit 1; }
  mkdir "$work/unpacked"
  zstd -dc "$src.tar.zst" | tar -x -C "$work/unpacked"
  bundle=$work/unpacked/$name
else
  echo "(no $src.tar.zst: testing the folder)"
  bundle=$src
fi
mkdir "$work/out"

cat >"$work/out/inside.sh" <<'EOF'
set -u
B=$T2S_BUNDLE
failed=0
bad() { echo "FAIL: $*"; failed=1; }
t0=$(date +%s)

echo "== libraries (the dynamic linker's list, with the launcher's environment)"
. "$B/env.sh"
# what a bundle may take from the system (tools/bundle/host-libs.txt, carried in the bundle)
glibc=" $(grep -v '^#' "$B/share/text2scene/host-libs.txt" | tr '\n' ' ') "
n=0
for f in "$B"/bin/* "$B"/tests/test_* "$B"/lib/*.so* "$B"/lib/vulkan/*.so*; do
  list=$(/lib64/ld-linux-x86-64.so.2 --list "$f" 2>&1) || { bad "$f: $list"; continue; }
  n=$((n + 1))
  outside=$(echo "$list" | awk -v b="$B/" -v g="$glibc" '
    /not found/ { print "  " $0; next }
    $2 == "=>" { lib = $3; base = lib; sub(/.*\//, "", base)
                 if (index(lib, b) != 1 && index(g, " " base " ") == 0) print "  " $1 " => " lib }')
  [ -z "$outside" ] || bad "${f#$B/} takes libraries from outside the bundle:
$outside"
done
echo "$n programs and libraries checked"
ls "$B/lib" "$B/lib/vulkan" | tr '\n' ' '; echo

echo "== the launcher, by its path and through a symlink"
v=$("$B/text2scene" --version) || bad "--version"
ln -s "$B/text2scene" /tmp/t2s
[ "$(cd /tmp && ./t2s --version)" = "$v" ] || bad "the launcher through a symlink"
echo "$v"

echo "== info"
"$B/text2scene" info >info.txt 2>&1 || bad "info: $(cat info.txt)"
cat info.txt
grep -q llvmpipe info.txt || bad "info does not show lavapipe"

echo "== the quick ones of the bundled GPU tests (tests/list.txt: NAME PROGRAM [VAR=value ...])"
# the minutes-long ones on lavapipe are left to gpu-check.sh --bundle (test_deploy_bundle_gpu_check)
slow=" test_nn_ops_matmul test_nn_clip_gpu test_nn_clip_gpu_full test_nn_ops_attention test_style_lnsf_visible test_style_materials "
while read -r t prog vars; do
  case "$slow" in *" $t "*) continue ;; esac
  ts=$(date +%s)
  # shellcheck disable=SC2086 # the entry's variables: words without spaces
  env T2S_VALIDATE=0 T2S_TOOL="$B/text2scene" $vars timeout 600 "$B/tests/$prog" >"$t.log" 2>&1
  rc=$?
  case $rc in
    0) echo "  passed  $t ($(( $(date +%s) - ts )) s)" ;;
    77) echo "  skipped $t: $(grep -m1 '^SKIP' "$t.log")" ;;
    *) bad "$t exit $rc"; tail -20 "$t.log" ;;
  esac
done <"$B/tests/list.txt"

echo "== bench --quick ops, one matmul shape"
ts=$(date +%s)
T2S_BENCH_ONLY="clip qkv/out" "$B/text2scene" bench --quick ops >bench.txt 2>bench.err || { bad "bench ops"; tail -5 bench.err; }
grep 'matmul clip qkv/out ' bench.txt || bad "bench ops: no matmul row"
echo "($(( $(date +%s) - ts )) s)"

echo "== a tiny stylize of the demo"
ts=$(date +%s)
d=$B/share/text2scene/assets/demo
"$B/text2scene" stylize "$d/scene.json" --target "$d/target.png" --style "a calm bedroom" --preset tiny --out tiny \
  >tiny.log 2>&1 || { bad "stylize"; tail -20 tiny.log; }
for f in summary.json scene.glb report.html viewer/t2s-viewer.js viewer/scene.glb.js renders/overview.png; do
  [ -s "tiny/$f" ] || bad "stylize wrote no $f"
done
grep -q "3D view not available" tiny/report.html && bad "the report has no 3D view (viewer bundle not found)"
echo "($(( $(date +%s) - ts )) s)"

echo "== a TIFF is refused by name"
printf 'II*\000\010\000\000\000' >x.tif
"$B/text2scene" hist x.tif "$d/target.png" >hist.out 2>hist.err
rc=$?
[ $rc = 1 ] && grep -q "x.tif: TIFF images are not read by this build" hist.err || bad "hist x.tif: exit $rc, $(cat hist.err)"
cat hist.err

echo "inside the sandbox: $(( $(date +%s) - t0 )) s"
exit $failed
EOF

rc=0
"$root/tools/bundle-sandbox.sh" "$bundle" "$work/out" bash /out/inside.sh || rc=$?
if [ $rc = 77 ]; then
  # under CI=true a missing package is a failure; a machine that cannot make namespaces is not
  if [ "${CI:-}" = true ] && { ! command -v bwrap >/dev/null || bwrap --unshare-all --ro-bind / / true 2>/dev/null; }; then
    echo "FAIL: CI=true, and the sandbox could run here (tools/deps.txt: bubblewrap, busybox-static, bash-static)"
    exit 1
  fi
  exit 77
fi
echo "test_deploy_bundle: $((SECONDS - start)) s"
[ $rc = 0 ] && echo "PASS: the bundle runs with nothing from this system but glibc and a Vulkan driver"
exit $rc
