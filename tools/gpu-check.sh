#!/usr/bin/env bash
# One short check on a machine with a real GPU (the project's CI has none): the device, the GPU
# tests against their C references, the quick benchmarks, the demo at the fast preset and at the
# paper-shaped settings (tools/gpu-check-paper.json: the paper preset's sizes, poses and
# resolutions with the counts cut, as test_e2e_stylize_paper_shaped runs it), one tiny stylize
# on the device and on lavapipe compared (the final L_hist within 2 %, the overview render's mean
# absolute difference printed: "same result" as well as "how fast"), then one summary table.
# Meant to finish in under 8 minutes. docs/gpu-check.md says which command to run where.
#
#   tools/gpu-check.sh                  from a checkout: set up (tools/bootstrap.sh), build, check
#   tools/gpu-check.sh --bundle DIR     from a relocatable bundle (tools/bundle.sh): nothing is
#   DIR/gpu-check.sh                    installed or built; the same when no build tools are here
# Options:
#   --out DIR        results (default out/gpu-check in a checkout, ./t2s-gpu-check from a bundle;
#                    or $T2S_GPU_CHECK_OUT): info.json, tests/, bench.json, demo/, demo-paper/,
#                    same/{device,lavapipe}/, same.json, figures.tsv (this run's figures), summary.txt
#   --compare FILE   another run's figures.tsv for the table's last column (default: from a bundle,
#                    its lavapipe figures, share/text2scene/lavapipe-figures.tsv, when it has them)
#   --clip DIR       CLIP weights for the demos (else what the tool finds: T2S_CLIP, the default folder)
# Environment: T2S_DEVICE=NAME|INDEX (else the device the tool picks: discrete > integrated >
# virtual > CPU); T2S_GPU_CHECK_ALLOW_CPU=1 rehearses on a CPU device (lavapipe): every step, but
# from a bundle not the tests labelled slow (tests/slow.txt: minutes each on lavapipe) and the
# bench only `ops render` (its clip and style suites alone take 6 minutes on 2 cores), and
# the comparison is then lavapipe against lavapipe; T2S_GPU_CHECK_ALLOW_CPU=full runs those too
# (to record a bundle's lavapipe figures, about 12 minutes); T2S_GPU_CHECK_ONLY=compare: only the
# device-against-lavapipe comparison. Where lavapipe is not installed (a CUDA container), a
# bundle compares with the lavapipe run recorded into it (tools/bundle.sh --rehearsal).
# Exit 0 when everything passed, 1 otherwise.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
bundle="" out=${T2S_GPU_CHECK_OUT:-} compare="" clip=()
while [ $# -gt 0 ]; do
  case "$1" in
    --bundle) bundle=$(cd "$2" 2>/dev/null && pwd) || { echo "gpu-check: no folder $2" >&2; exit 2; }; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --compare) compare=$2; shift 2 ;;
    --clip) clip=(--clip "$2"); shift 2 ;;
    -h|--help) awk 'NR > 1 && !/^#/ {exit} NR > 1' "${BASH_SOURCE[0]}"; exit 0 ;;
    *) echo "gpu-check: unknown argument '$1' (--help)" >&2; exit 2 ;;
  esac
done
is_bundle() { [ -x "$1/bin/text2scene" ] && [ -f "$1/env.sh" ]; }
# run from inside a bundle, or from a checkout on a machine that cannot build: use a bundle
[ -z "$bundle" ] && is_bundle "$here" && bundle=$here
if [ -z "$bundle" ] && ! { command -v cmake && command -v ninja && command -v cc; } >/dev/null 2>&1; then
  for d in "$here"/../out/bundle/text2scene-*/; do is_bundle "$d" && bundle=$(cd "$d" && pwd); done
  [ -n "$bundle" ] || { echo "gpu-check: no build tools here (cmake, ninja, a C compiler) and no bundle: make one with" \
    "tools/bundle.sh on a build machine, carry it here and run DIR/gpu-check.sh (docs/gpu-check.md)" >&2; exit 1; }
  echo "gpu-check: no build tools here: checking the bundle $bundle"
fi
if [ -n "$bundle" ]; then
  is_bundle "$bundle" || { echo "gpu-check: $bundle is not a text2scene bundle (no bin/text2scene, env.sh)" >&2; exit 2; }
  tool=$bundle/text2scene data=$bundle/share/text2scene out=${out:-$PWD/t2s-gpu-check}
  [ -z "$compare" ] && [ -f "$data/lavapipe-figures.tsv" ] && compare=$data/lavapipe-figures.tsv
else
  root=$(cd "$here/.." && pwd)
  tool=$root/build/text2scene data=$root out=${out:-$root/out/gpu-check}
fi
mkdir -p "$out" && out=$(cd "$out" && pwd) || exit 1
rm -rf "$out/tests" "$out/demo" "$out/demo-paper" "$out/same" "$out/same.json" "$out/cache"
mkdir -p "$out/tests"
# a fresh cache: every run, here or on lavapipe, compiles its pipelines the same way
export XDG_CACHE_HOME=$out/cache
t0=$(date +%s)
status=0
step() { echo "== $*"; }
since() { echo $(( $(date +%s) - $1 )); }
fig() { printf '%s\t%s\n' "$1" "$2" >>"$out/figures.tsv"; } # one figure of this run
: >"$out/figures.tsv"

# 1. set up
step "set-up"
if [ -n "$bundle" ]; then
  T2S_BUNDLE=$bundle T2S_BUNDLE_VERBOSE=1 . "$bundle/env.sh" 2>"$out/env.txt"
  cat "$out/env.txt"
  echo "bundle: $bundle ($(head -1 "$bundle/MANIFEST.txt" 2>/dev/null))"
else
  if ! "$root/tools/bootstrap.sh" >"$out/bootstrap.log" 2>&1; then
    echo "gpu-check: tools/bootstrap.sh failed (offline?); building with the installed packages" >&2
    { cmake -S "$root" -B "$root/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo && ninja -C "$root/build"; } >>"$out/bootstrap.log" 2>&1 ||
      { echo "gpu-check: the build failed; see $out/bootstrap.log" >&2; tail -20 "$out/bootstrap.log" >&2; exit 1; }
  fi
fi
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >"$out/nvidia-smi.txt" 2>/dev/null || true

# 2. the device: the one the tool picks (a GPU before a CPU), unless T2S_DEVICE says otherwise
step "device"
"$tool" info --json >"$out/info.json" 2>"$out/info.err" || { cat "$out/info.err" >&2; exit 1; }
chosen=$(sed 's/.*"chosen":{//' "$out/info.json")
field() { grep -o "\"$1\":\"[^\"]*\"" <<<"$chosen" | head -1 | cut -d'"' -f4; }
if grep -q '"is_cpu":true' <<<"$chosen" && [ -z "${T2S_GPU_CHECK_ALLOW_CPU:-}" ]; then
  echo "gpu-check: Vulkan sees no GPU, only: $(grep -o '"name":"[^"]*"' "$out/info.json" | sed 1d | cut -d'"' -f4 | sort -u | paste -sd, -)" >&2
  echo "gpu-check: with an NVIDIA GPU the driver's Vulkan ICD must be there: nvidia_icd.json in /usr/share/vulkan/icd.d or" \
    "/etc/vulkan/icd.d (or VK_DRIVER_FILES naming it) and libGLX_nvidia.so.0; in a container, NVIDIA_DRIVER_CAPABILITIES" \
    "must include graphics (docs/gpu-check.md)" >&2
  exit 1
fi
export T2S_DEVICE=${T2S_DEVICE:-$(grep -o '^"index":[0-9]*' <<<"$chosen" | cut -d: -f2)}
"$tool" info | tee "$out/info.txt"
device=$(field name)
fig device "$device"
fig driver "$(field driver) $(field driver_info)"
fig kernels "$(field kernels)"
fig host "$(sed -n 's/^model name[[:space:]]*: *//p' /proc/cpuinfo | head -1), $(nproc) cores, $(date -u +%Y-%m-%d)"
[ -s "$out/nvidia-smi.txt" ] && fig nvidia-smi "$(head -1 "$out/nvidia-smi.txt")"
# the validation layer where it is installed (a bundle does not carry it)
if T2S_VALIDATE=1 "$tool" info >/dev/null 2>&1; then validate=1; else validate=0; fi

only=${T2S_GPU_CHECK_ONLY:-}
if [ "$only" != compare ]; then
# 3. every GPU test on that device
step "tests on $device"
ts=$(date +%s)
if [ -n "$bundle" ]; then
  [ $validate = 1 ] || echo "(no Khronos validation layer here: the tests run without it)"
  # a GPU runs several at once (their C references keep the host's cores busy); a CPU device
  # already spreads each over every core
  par=1
  grep -q '"is_cpu":true' <<<"$chosen" || { par=$(( $(nproc) / 2 )); [ $par -gt 4 ] && par=4; [ $par -lt 1 ] && par=1; }
  # tests/list.txt: one ctest entry a line, "NAME PROGRAM [VAR=value ...]" (its own variables, such
  # as test_nn_ops' op group)
  one_test() { # name program variables...
    local name=$1 prog=$2; shift 2
    ( cd "$out/tests" && env T2S_VALIDATE=$validate T2S_TOOL="$tool" "$@" timeout 300 "$bundle/tests/$prog" ) \
      >"$out/tests/$name.log" 2>&1
    echo $? >"$out/tests/$name.rc"
  }
  cut=" "
  if grep -q '"is_cpu":true' <<<"$chosen" && [ "${T2S_GPU_CHECK_ALLOW_CPU:-}" != full ] && [ -f "$bundle/tests/slow.txt" ]; then
    cut=" $(tr '\n' ' ' <"$bundle/tests/slow.txt")"
    echo "(a CPU rehearsal: not the slow ones,${cut% }; T2S_GPU_CHECK_ALLOW_CPU=full runs them)"
  fi
  while read -r t prog vars; do
    [ -n "$t" ] || continue
    case "$cut" in *" $t "*) echo 77 >"$out/tests/$t.rc"; echo "SKIP: slow on a CPU device" >"$out/tests/$t.log"; continue ;; esac
    # shellcheck disable=SC2086 # the variables are words without spaces (tools/bundle.sh)
    one_test "$t" "$prog" $vars &
    while [ "$(jobs -rp | wc -l)" -ge $par ]; do wait -n; done
  done <"$bundle/tests/list.txt"
  wait
  pass=0 failed=() skipped=()
  while read -r t _; do
    [ -n "$t" ] || continue
    rc=$(cat "$out/tests/$t.rc")
    case $rc in
      0) pass=$((pass + 1)); echo "  passed  $t" ;;
      77) skipped+=("$t"); echo "  skipped $t ($(grep -m1 '^SKIP' "$out/tests/$t.log"))" ;;
      *) failed+=("$t"); echo "  FAILED  $t (exit $rc; $out/tests/$t.log)"; tail -5 "$out/tests/$t.log" ;;
    esac
  done <"$bundle/tests/list.txt"
  tests_line="$pass passed, ${#failed[@]} failed, ${#skipped[@]} skipped"
  [ ${#failed[@]} = 0 ] || { tests_line+=": ${failed[*]}"; status=1; }
  [ $validate = 1 ] && tests_line+=", validation layer on" || tests_line+=", no validation layer"
else
  ctest --test-dir "$root/build" -L gpu -j 2 --timeout 300 --output-on-failure >"$out/tests/ctest.log" 2>&1 || status=1
  tests_line=$(grep -E "tests passed|tests failed" "$out/tests/ctest.log" | tail -1)
fi
tests_s=$(since "$ts")
echo "$tests_line ($tests_s s)"
fig tests "$tests_line"
fig "tests, s" "$tests_s"

# 4. quick benchmarks
suites=(ops clip render style) limit=480
if grep -q '"is_cpu":true' <<<"$chosen"; then
  [ "${T2S_GPU_CHECK_ALLOW_CPU:-}" = full ] && limit=1800 || suites=(ops render)
fi
step "bench ${suites[*]}"
ts=$(date +%s)
if timeout $limit "$tool" bench --quick --json "${suites[@]}" >"$out/bench.json" 2>"$out/bench.err"; then bench=ok
else bench=FAILED; status=1; tail -5 "$out/bench.err" >&2; fi
fig "bench ${suites[*]}, s" "$(since "$ts")"
# the headline rows: name, ms per call, rate
awk '{
  n = split($0, rows, /[{]"suite":/) # one object per result (the JSON is one line)
  for (i = 2; i <= n; i++) {
    r = rows[i]; name = ""; ms = ""; rate = ""; unit = ""
    if (match(r, /"name":"[^"]*"/)) name = substr(r, RSTART + 8, RLENGTH - 9)
    if (match(r, /"gpu_ms":[-0-9.eE+]+/)) ms = substr(r, RSTART + 9, RLENGTH - 9)
    if (match(r, /"gpu_rate":[-0-9.eE+]+/)) rate = substr(r, RSTART + 11, RLENGTH - 11)
    if (match(r, /"unit":"[^"]*"/)) unit = substr(r, RSTART + 8, RLENGTH - 9)
    if (name ~ /^(matmul clip mlp up|matmul lnsf layer|attention fwd|image fwd b8|image fwd[+]bwd b8|hist fwd[+]bwd|lnsf fwd[+]bwd|detail step)$/ ||
        name ~ /render [(]vis [+] shade[)]$/)
      printf "bench %s\t%.2f ms%s\n", name, ms, rate != "" ? sprintf(" (%.1f %s)", rate, unit) : ""
  }
}' "$out/bench.json" >>"$out/figures.tsv"
[ $bench = ok ] || fig bench FAILED

# 5. the demo at the fast preset, and at the paper preset's sizes with its counts cut
demo() { # name, stylize options...
  local name=$1 ts=$(date +%s); shift
  step "demo ($name)"
  if timeout 420 "$tool" stylize "$data/assets/demo/scene.json" --target "$data/assets/demo/target.png" \
       --style mid-century "${clip[@]}" --out "$out/$name" "$@" >"$out/$name.log" 2>&1; then
    local s; s=$(tr -d ' \t\n' <"$out/$name/summary.json")
    fig "$name, s" "$(sed -n 's/.*"seconds":{[^}]*"total":\([-0-9.eE+]*\).*/\1/p' <<<"$s" | awk '{printf "%.1f", $1}')"
    fig "$name, L_hist" "$(sed -n 's/.*"losses":{"hist_before":\([^,]*\),"hist_after":\([^,}]*\).*/\1 \2/p' <<<"$s" |
      awk '{printf "%.3f -> %.3f", $1, $2}')"
  else
    status=1; tail -5 "$out/$name.log" >&2
    fig "$name, s" "FAILED after $(since "$ts") s ($out/$name.log)"
  fi
}
demo demo --preset fast
demo demo-paper --preset paper --config "$data/tools/gpu-check-paper.json"
fi

# 6. same result: one tiny stylize (colour-only, the same command and seed) on the device and on
# lavapipe. Different devices sum in different orders and use different kernels (shared-memory
# tiles vs register tiles), so bytes differ; the final L_hist must agree within 2 % and the
# overview render's mean absolute difference (0..1 per channel) is printed for the record. Where
# lavapipe is not installed, a bundle's recorded lavapipe run (tools/bundle.sh --rehearsal) is
# the reference.
same_result() {
  local ts=$(date +%s) ref="" ref_name="" hd hl rel mad ok
  rm -rf "$out/same" "$out/same.json"
  mkdir -p "$out/same"
  local tiny=(stylize "$data/assets/demo/scene.json" --target "$data/assets/demo/target.png" --style mid-century
              --preset tiny --seed 5)
  if grep -q '"name":"llvmpipe' "$out/info.json"; then ref=$out/same/lavapipe ref_name="lavapipe here"
  elif [ -f "$data/lavapipe-same/summary.json" ]; then ref=$data/lavapipe-same ref_name="lavapipe, recorded in the bundle"
  fi
  step "same result: $device against ${ref_name:-lavapipe}"
  if [ -z "$ref" ]; then
    echo "gpu-check: no lavapipe here and none recorded in the bundle: no comparison" >&2
    fig "same result (vs lavapipe)" "not run: no lavapipe here, none recorded (tools/bundle.sh --rehearsal)"
    status=1; return
  fi
  if ! "$tool" "${tiny[@]}" --out "$out/same/device" >"$out/same/device.log" 2>&1; then
    tail -5 "$out/same/device.log" >&2
    fig "same result (vs lavapipe)" "FAILED: the stylize on $device ($out/same/device.log)"; status=1; return
  fi
  if [ "$ref" = "$out/same/lavapipe" ] &&
     ! T2S_DEVICE=llvmpipe "$tool" "${tiny[@]}" --out "$ref" >"$out/same/lavapipe.log" 2>&1; then
    tail -5 "$out/same/lavapipe.log" >&2
    fig "same result (vs lavapipe)" "FAILED: the stylize on lavapipe ($out/same/lavapipe.log)"; status=1; return
  fi
  hist_after() { tr -d ' \t\n' <"$1/summary.json" | sed -n 's/.*"losses":{[^}]*"hist_after":\([-0-9.eE+]*\).*/\1/p'; }
  hd=$(hist_after "$out/same/device") hl=$(hist_after "$ref")
  rel=$(awk -v a="$hd" -v b="$hl" 'BEGIN {d = a - b; if (d < 0) d = -d; m = b < 0 ? -b : b; if (m < 1e-12) m = 1e-12
                                          printf "%.6f", d / m}')
  ok=$(awk -v r="$rel" 'BEGIN {print (r <= 0.02) ? "ok" : "FAILED"}')
  # the overview's mean absolute difference wants a PNG decoder: python3's zlib where there is one
  mad=$(python3 - "$out/same/device/renders/overview.png" "$ref/renders/overview.png" 2>/dev/null <<'PY'
import struct, sys, zlib
def png_rgb(path):  # 8-bit RGB(A) PNG, no interlace (what text2scene writes)
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat = 8, b""
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            assert depth == 8 and ctype in (2, 6), (path, depth, ctype)
            ch = 3 if ctype == 2 else 4
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw, stride, prev, rows = zlib.decompress(idat), w * ch, bytearray(w * ch), []
    for y in range(h):
        f, line = raw[y * (stride + 1)], bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - ch] if i >= ch else 0
            b, c = prev[i], prev[i - ch] if i >= ch else 0
            if f == 1: line[i] = (line[i] + a) & 255
            elif f == 2: line[i] = (line[i] + b) & 255
            elif f == 3: line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c; pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(x for i, x in enumerate(line) if i % ch < 3))
        prev = line
    return w, h, b"".join(rows)
wa, ha, a = png_rgb(sys.argv[1])
wb, hb, b = png_rgb(sys.argv[2])
assert (wa, ha) == (wb, hb), "overview sizes differ"
print("%.4f" % (sum(abs(x - y) for x, y in zip(a, b)) / (len(a) * 255.0)))
PY
  ) || mad=""
  printf '{"reference": "%s", "hist_after_device": %s, "hist_after_lavapipe": %s, "relative_difference": %s, "overview_mean_abs_difference": %s, "within_2_percent": %s}\n' \
    "$ref_name" "${hd:-null}" "${hl:-null}" "$rel" "${mad:-null}" "$([ "$ok" = ok ] && echo true || echo false)" >"$out/same.json"
  [ "$ok" = ok ] || status=1
  fig "same result (vs lavapipe)" "$ok: L_hist $(awk -v a="$hd" -v b="$hl" 'BEGIN {printf "%.4f vs %.4f", a, b}') ($(awk -v r="$rel" 'BEGIN {printf "%.2f", 100 * r}') %), overview mean abs diff ${mad:-n/a (no python3)}; $ref_name ($(since "$ts") s)"
}
same_result
fig "total, s" "$(since "$t0")"

# 6. one table: this run, and the figures compared against
{
  if [ -n "$compare" ] && [ -f "$compare" ]; then
    printf '%-40s %-44s %s\n' "" "this run" "compared: $(awk -F'\t' '$1 == "device" {print $2}' "$compare")"
  fi
  while IFS=$'\t' read -r key value; do
    other=""
    [ -n "$compare" ] && [ -f "$compare" ] && other=$(awk -F'\t' -v k="$key" '$1 == k {print $2; exit}' "$compare")
    printf '%-40s %-44s %s\n' "$key" "$value" "$other"
  done <"$out/figures.tsv"
} | tee "$out/summary.txt"
exit $status
