#!/usr/bin/env bash
# One short check on a machine with a real GPU (the project's CI has none): set up, build, show
# the device, run every GPU test on it with the validation layer, the quick benchmarks and the demo
# at the fast preset, then one summary table. Meant to finish in under 8 minutes.
#   tools/gpu-check.sh            # the first non-CPU Vulkan device
#   T2S_DEVICE=NAME tools/gpu-check.sh
#   T2S_GPU_CHECK_ALLOW_CPU=1 tools/gpu-check.sh   # rehearse on lavapipe (no GPU)
# Results go to ${T2S_GPU_CHECK_OUT:-out/gpu-check}: info.json, ctest.log, bench.json, demo/,
# summary.txt. Exit 0 when everything passed, 1 otherwise.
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

# 6. one table
python3 - "$out" "$T2S_DEVICE" "$tests" "$tests_line" "$tests_s" "$bench" "$bench_s" "$demo" "$demo_s" "$(elapsed)" <<'PY' | tee "$out/summary.txt"
import json, os, sys
out, dev, tests, tests_line, tests_s, bench, bench_s, demo, demo_s, total = sys.argv[1:]
def rows():
    yield "device", dev
    p = os.path.join(out, "nvidia-smi.txt")
    if os.path.exists(p) and os.path.getsize(p):
        yield "nvidia-smi", open(p).read().strip()
    info = json.load(open(os.path.join(out, "info.json")))
    ch = info.get("chosen", {})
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
    yield "total", total + " s"
for k, v in rows():
    print("%-28s %s" % (k, v))
PY
exit $status
