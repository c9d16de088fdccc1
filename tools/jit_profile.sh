#!/bin/bash
# Where a lavapipe kernel spends its time, at the instruction level: runs a `text2scene bench`
# command, samples it with perf, dumps the executable mapping that holds the hottest JIT code
# (llvmpipe's compiled shaders have no symbols and Debian's Mesa honours no GALLIVM_DEBUG=asm),
# disassembles it, and prints the share of samples per JIT function and the instruction mix of
# the longest loops of the hottest one (FP ops, stack loads / stores = spills, shuffles, calls).
#
#   tools/jit_profile.sh OUTDIR [bench args...]      (default args: --quick ops)
#   e.g. T2S_BENCH_ONLY="clip mlp up" tools/jit_profile.sh /tmp/jit ops
# Env: T2S_BIN (default build/text2scene), WARM seconds before sampling (default 3: past the
# shader compiles), DUR seconds sampled (default 2). Needs perf (linux-perf), gdb, objdump, python3.
set -euo pipefail
out=${1:?usage: tools/jit_profile.sh OUTDIR [bench args...]}
shift
args=("$@")
[ ${#args[@]} -gt 0 ] || args=(--quick ops)
bin=${T2S_BIN:-build/text2scene}
for t in perf gdb objdump python3; do
    command -v "$t" >/dev/null || { echo "jit_profile: $t is not installed" >&2; exit 1; }
done
[ -x "$bin" ] || { echo "jit_profile: $bin is not built" >&2; exit 1; }
mkdir -p "$out"
"$bin" bench "${args[@]}" >"$out/bench.txt" 2>&1 &
pid=$!
trap 'kill $pid 2>/dev/null || true' EXIT
sleep "${WARM:-3}"
kill -0 $pid 2>/dev/null || { echo "jit_profile: the bench ended before sampling (lower WARM)" >&2; exit 1; }
perf record -q -e cpu-clock -F 4000 -p $pid -o "$out/perf.data" -- sleep "${DUR:-2}" >/dev/null 2>&1
cp /proc/$pid/maps "$out/maps.txt"
perf script -i "$out/perf.data" -F ip,dso 2>/dev/null | awk '{print $1, $2}' | sort | uniq -c | sort -rn >"$out/ips.txt"
python3 - "$out" <<'PY'
import sys
out = sys.argv[1]
maps = []
for l in open(out + '/maps.txt'):
    f = l.split()
    lo, hi = (int(x, 16) for x in f[0].split('-'))
    if 'x' in f[1] and len(f) < 6:  # anonymous executable mapping: JIT code
        maps.append((lo, hi))
best = {}
for l in open(out + '/ips.txt'):
    c, ip = l.split()[:2]
    a = int(ip, 16)
    for m in maps:
        if m[0] <= a < m[1]:
            best[m] = best.get(m, 0) + int(c)
if not best:
    sys.exit('jit_profile: no samples in JIT code (raise WARM or DUR)')
lo, hi = max(best, key=best.get)
open(out + '/range.txt', 'w').write('0x%x 0x%x\n' % (lo, hi))
PY
read -r lo hi <"$out/range.txt"
gdb -p $pid -batch -ex "dump binary memory $out/code.bin $lo $hi" >/dev/null 2>&1
kill $pid 2>/dev/null || true
objdump -D -b binary -m i386:x86-64 --adjust-vma="$lo" "$out/code.bin" >"$out/code.s"
python3 - "$out" <<'PY'
import bisect, collections, re, sys
out = sys.argv[1]
lo, hi = (int(x, 16) for x in open(out + '/range.txt').read().split())
samples, total = collections.Counter(), 0
for l in open(out + '/ips.txt'):
    c, ip = l.split()[:2]
    total += int(c)
    samples[int(ip, 16)] += int(c)
ins = []  # (address, text)
for l in open(out + '/code.s'):
    m = re.match(r'\s*([0-9a-f]+):\s+(?:[0-9a-f]{2} )+\s*(.*)', l)
    if m and m.group(2):
        ins.append((int(m.group(1), 16), m.group(2)))
addrs = [a for a, _ in ins]
rets = [a for a, t in ins if t.startswith('ret')]
fn = collections.Counter()
for a, c in samples.items():
    if lo <= a < hi:
        i = bisect.bisect_left(rets, a)
        fn[(rets[i - 1] if i else lo, rets[i] if i < len(rets) else hi)] += c
insum = sum(fn.values())
print('samples: %d, in the hottest JIT mapping: %d (%.0f%%)' % (total, insum, 100.0 * insum / max(total, 1)))
print('functions (between rets) by samples:')
for (a, b), c in fn.most_common(6):
    print('  0x%x..0x%x %6d bytes %5.1f%%' % (a, b, b - a, 100.0 * c / insum))
(flo, fhi), _ = fn.most_common(1)[0]
loops = []
for a, t in ins:
    m = re.match(r'j\w+\s+0x([0-9a-f]+)', t)
    if m and flo <= a <= fhi and int(m.group(1), 16) < a:
        loops.append((a - int(m.group(1), 16), int(m.group(1), 16), a))
for size, a, b in sorted(loops, reverse=True)[:2]:
    mix, n, s = collections.Counter(), 0, 0
    for x, t in ins[bisect.bisect_left(addrs, a):bisect.bisect_right(addrs, b)]:
        op = t.split()[0]
        n += 1
        s += samples[x]
        opnds = t.split(None, 1)[1] if ' ' in t else ''
        if re.search(r'\(%r[sb]p[^)]*\)$', opnds):
            mix['stack stores'] += 1
        elif '(%rsp' in opnds or '(%rbp' in opnds:
            mix['stack loads (incl. memory operands)'] += 1
        if op.startswith(('vfmadd', 'vfmsub', 'vfnmadd')):
            mix['fma'] += 1
        elif op in ('vmulps', 'vaddps', 'vsubps'):
            mix[op] += 1
        elif op.startswith(('vperm', 'vshuf', 'vbroadcast', 'vmovshdup', 'vmovsldup', 'vunpck', 'vpunpck')):
            mix['shuffles / broadcasts'] += 1
        elif op.startswith(('vblendv', 'vpblendv')):
            mix['mask blends'] += 1
        elif op.startswith('call'):
            mix['calls'] += 1
    print('loop 0x%x..0x%x: %d instructions, %.1f%% of the samples' % (a, b, n, 100.0 * s / insum))
    for k, v in sorted(mix.items()):
        print('  %-38s %d' % (k, v))
PY
