#!/usr/bin/env bash
# One short check on a machine with a real GPU (the project's CI has none): set up, build, show
# the device, run every GPU test on it with the validation layer, the quick benchmarks and the demo
# at the fast preset, one tiny stylize on the device and on lavapipe compared (the final L_hist
# within 2 %, the overview render's mean absolute difference printed: "same result" as well as
# "how fast"), then one summary table. Meant to finish in under 8 minutes.
#   tools/gpu-check.sh            # the first non-CPU Vulkan device
#   T2S_DEVICE=NAME tools/gpu-check.sh
#   T2S_GPU_CHECK_ALLOW_CPU=1 tools/gpu-check.sh   # rehearse on lavapipe (no GPU; the comparison
#                                                  # is then lavapipe against lavapipe)
#   T2S_GPU_CHECK_ONLY=compare tools/gpu-check.sh  # only the device-against-lavapipe comparison
# Results go to ${T2S_GPU_CHECK_OUT:-out/gpu-check}: info.json, ctest.log, bench.json, demo/,
# same/{device,lavapipe}/, same.json, summary.txt. Exit 0 when everything passed, 1 otherwise.
set -uo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
out=${T2S_GPU_CHECK_OUT:-out/gpu-check}
mkdir -p "$out"
t0=$(date +%s)
status=0
step() { echo "== $*"; }
elapsed() { echo $(( $(date +%s) - t0 )); }

# 1. set up: the packages and build when apt can reach Debian, else build with what is installed
step "set-up"
if ! tools/bootstrap.sh >"$out/bootstrap.log" 2>&1; then
  echo "gpu-check: tools/bootstrap.sh failed (offline?); building with the installed packages" >&2
  { cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo && ninja -C build; } >>"$out/bootstrap.log" 2>&1 ||
    { echo "gpu-check: the build failed; see $out/bootstrap.log" >&2; tail -20 "$out/bootstrap.log" >&2; exit 1; }
fi
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader >"$out/nvidia-smi.txt" 2>/dev/null || true

# 2. the device: the first one that is not a CPU, unless T2S_DEVICE says otherwise
step "device"
build/text2scene info --json >"$out/info.json" 2>"$out/info.err" || { cat "$out/info.err" >&2; exit 1; }
if [ -z "${T2S_DEVICE:-}" ]; then
  T2S_DEVICE=$(python3 -c 'import json,sys
d=json.load(open(sys.argv[1]))["devices"]
g=[x for x in d if x["type"]!="cpu"]
print(g[0]["name"] if g else "")' "$out/info.json")
  if [ -z "$T2S_DEVICE" ]; then
    if [ -z "${T2S_GPU_CHECK_ALLOW_CPU:-}" ]; then
      echo "gpu-check: Vulkan sees no GPU, only: $(python3 -c 'import json,sys;print(", ".join(x["name"] for x in json.load(open(sys.argv[1]))["devices"]))' "$out/info.json")" >&2
      echo "gpu-check: with an NVIDIA GPU the driver's Vulkan ICD must be installed (nvidia_icd.json in /usr/share/vulkan/icd.d or /etc/vulkan/icd.d, and libGLX_nvidia.so.0); see docs/cluster.md" >&2
      exit 1
    fi
    T2S_DEVICE=$(python3 -c 'import json,sys;print(json.load(open(sys.argv[1]))["devices"][0]["name"])' "$out/info.json")
  fi
fi
export T2S_DEVICE
T2S_DEVICE="$T2S_DEVICE" build/text2scene info | tee "$out/info.txt"

only=${T2S_GPU_CHECK_ONLY:-}
tests="not run"; tests_line=""; tests_s=0; bench="not run"; bench_s=0; demo="not run"; demo_s=0
if [ "$only" != compare ]; then
# 3. every GPU test on that device, validation layer on (ctest sets T2S_VALIDATE=1)
step "tests on $T2S_DEVICE"
ts=$(date +%s)
if ctest --test-dir build -L gpu -j 2 --timeout 300 --output-on-failure >"$out/ctest.log" 2>&1; then tests="passed"
else tests="FAILED"; status=1; fi
tests_s=$(( $(date +%s) - ts ))
tests_line=$(grep -E "tests passed|tests failed" "$out/ctest.log" | tail -1)
echo "$tests_line ($tests_s s)"

# 4. quick benchmarks
step "bench"
ts=$(date +%s)
if build/text2scene bench --quick --json ops clip render style >"$out/bench.json" 2>"$out/bench.err"; then bench="ok"
else bench="FAILED"; status=1; tail -5 "$out/bench.err" >&2; fi
bench_s=$(( $(date +%s) - ts ))

# 5. the demo at the fast preset
step "demo (fast preset)"
ts=$(date +%s)
if build/text2scene stylize assets/demo/scene.json --target assets/demo/target.png --style mid-century \
     --preset fast --out "$out/demo" >"$out/demo.log" 2>&1; then demo="ok"
else demo="FAILED"; status=1; tail -5 "$out/demo.log" >&2; fi
demo_s=$(( $(date +%s) - ts ))
fi

# 6. same result: one tiny stylize (colour-only, the same command and seed) on the device and on
# lavapipe. Different devices sum in different orders and use different kernels (shared-memory
# tiles vs register tiles), so bytes differ; the final L_hist must agree within 2 % and the
# overview render's mean absolute difference (0..1 per channel) is printed for the record.
step "same result: $T2S_DEVICE against lavapipe"
ts=$(date +%s)
rm -rf "$out/same"
mkdir -p "$out/same"
same="FAILED"
tiny=(stylize assets/demo/scene.json --target assets/demo/target.png --style mid-century --preset tiny --seed 5)
if T2S_DEVICE="$T2S_DEVICE" build/text2scene "${tiny[@]}" --out "$out/same/device" >"$out/same/device.log" 2>&1 &&
   T2S_DEVICE=llvmpipe build/text2scene "${tiny[@]}" --out "$out/same/lavapipe" >"$out/same/lavapipe.log" 2>&1; then
  if python3 - "$out/same" <<'PY' >"$out/same.json"; then same="ok"; else status=1; fi
import json, sys, zlib, struct
d = sys.argv[1]
def png_rgb(path):  # 8-bit RGB(A) PNG, no interlace (what text2scene writes)
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", path
    pos, idat, w = 8, b"", 0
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
hd = json.load(open(d + "/device/summary.json"))["losses"]["hist_after"]
hl = json.load(open(d + "/lavapipe/summary.json"))["losses"]["hist_after"]
wa, ha, a = png_rgb(d + "/device/renders/overview.png")
wb, hb, b = png_rgb(d + "/lavapipe/renders/overview.png")
assert (wa, ha) == (wb, hb), "overview sizes differ"
mad = sum(abs(x - y) for x, y in zip(a, b)) / (len(a) * 255.0)
rel = abs(hd - hl) / max(abs(hl), 1e-12)
print(json.dumps({"hist_after_device": hd, "hist_after_lavapipe": hl, "relative_difference": rel,
                  "overview_mean_abs_difference": mad, "within_2_percent": rel <= 0.02}))
sys.exit(0 if rel <= 0.02 else 1)
PY
else
  status=1
  tail -5 "$out/same/device.log" "$out/same/lavapipe.log" >&2
fi
same_s=$(( $(date +%s) - ts ))

# 7. one table
python3 - "$out" "$T2S_DEVICE" "$tests" "$tests_line" "$tests_s" "$bench" "$bench_s" "$demo" "$demo_s" "$same" "$same_s" "$(elapsed)" <<'PY' | tee "$out/summary.txt"
import json, os, sys
out, dev, tests, tests_line, tests_s, bench, bench_s, demo, demo_s, same, same_s, total = sys.argv[1:]
def rows():
    yield "device", dev
    p = os.path.join(out, "nvidia-smi.txt")
    if os.path.exists(p) and os.path.getsize(p):
        yield "nvidia-smi", open(p).read().strip()
    info = json.load(open(os.path.join(out, "info.json")))
    ch = info.get("chosen") or {}
    yield "driver", "%s %s" % (ch.get("driver", "?"), ch.get("driver_info", ""))
    yield "kernels", ch.get("kernels", "?")
    yield "tests", "%s: %s (%s s)" % (tests, tests_line, tests_s)
    try:
        b = json.load(open(os.path.join(out, "bench.json")))
        for r in b["results"]:
            if r["suite"] == "clip" and "fwd+bwd" in r["name"]:
                yield "clip " + r["name"], "%.1f ms (%s)" % (r["gpu_ms"], r["shape"])
        yield "bench", "%s, %d results (%s s)" % (bench, len(b["results"]), bench_s)
    except Exception as e:
        yield "bench", "%s (%s)" % (bench, e)
    try:
        s = json.load(open(os.path.join(out, "demo", "summary.json")))
        yield "demo", "%s: %.1f s, L_hist %.3f -> %.3f" % (demo, s["seconds"], s["losses"]["hist_before"], s["losses"]["hist_after"])
    except Exception as e:
        yield "demo", "%s (%s s; %s)" % (demo, demo_s, e)
    try:
        c = json.load(open(os.path.join(out, "same.json")))
        yield "same result (vs lavapipe)", "%s: L_hist %.4f vs %.4f (%.2f %%), overview mean abs diff %.4f (%s s)" % (
            same, c["hist_after_device"], c["hist_after_lavapipe"], 100 * c["relative_difference"],
            c["overview_mean_abs_difference"], same_s)
    except Exception as e:
        yield "same result (vs lavapipe)", "%s (%s s; %s)" % (same, same_s, e)
    yield "total", total + " s"
for k, v in rows():
    print("%-28s %s" % (k, v))
PY
exit $status
