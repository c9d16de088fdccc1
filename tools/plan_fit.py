#!/usr/bin/env python3
"""Fits the cost model of `stylize --plan` (src/style/plan/plan_model.def) to finished runs, or
checks the built model against them.

usage: tools/plan_fit.py [--check] [--stages] [--hold-out RUN_DIR]... [--clip DIR] TOOL RUN_DIR...

For each RUN_DIR (a finished `stylize` run: summary.json and log.jsonl) it asks TOOL for the plan
of the same job (`stylize SCENE --target T --style S --config <the run's settings> --plan --json`,
in the run's working directory) and takes its work counts per stage; the run's summary.json gives
what was measured (peak_device_bytes_by_stage, seconds per stage).
  fit:     per stage, the non-negative coefficients that minimise the squared relative error
           over all runs (every subset of the terms is tried; the best non-negative one wins), for
           memory and for time; printed as the rows of plan_model.def, the calibration of this
           machine as T2S_PLAN_CALIB_REF, then each run's predicted against measured figures
  --check: no fit: the built model's predictions (as `--plan` prints them for an idle machine:
           times the share of the CPUs it measured) against the runs
  --hold-out RUN_DIR: the run is checked but not fitted on (its row is a prediction; marked "held out")
  --stages: also each run's seconds per stage, predicted / measured (where the model is off)
  --clip DIR: the CLIP model the runs with CLIP used, where their log.jsonl does not name it
           (runs before the start event recorded clip_dir); a run with CLIP is refused without one
The fit is of an idle machine: make the runs one after another on a quiet one (nothing else busy),
and calibrate there first (`stylize ... --plan --recalibrate`): T2S_PLAN_CALIB_REF is that
calibration (docs/plan.md)."""
import itertools
import json
import os
import pathlib
import subprocess
import sys
import tempfile

STAGES = ["structure", "parts", "base", "detail", "output"]
MIB = 1048576.0


def run_job(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    start = None
    with open(run_dir / "log.jsonl") as f:
        for line in f:
            e = json.loads(line)
            if e.get("event") == "start" or e.get("type") == "start" or "settings" in e.get("data", e):
                start = e.get("data", e)
                break
    if start is None or "scene" not in start:
        sys.exit(f"plan_fit: {run_dir}/log.jsonl: no start event with the job")
    return summary, start


def plan_of(tool, run_dir, start, clip):
    if start.get("clip") and not clip:
        clip = start.get("clip_dir")  # recorded by runs since log.jsonl names the folder
        if clip and not os.path.isabs(clip):
            clip = os.path.join(start.get("cwd") or os.getcwd(), clip)
    if start.get("clip") and not (clip and os.path.isdir(clip)):
        sys.exit(f"plan_fit: {run_dir}: the run had CLIP weights ({clip or 'its log does not name the folder'}): "
                 "name the model with --clip DIR")
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as cfg:
        json.dump(start["settings"], cfg)
    try:
        cmd = [tool, "stylize", start["scene"], "--target", start["target"], "--style", start["style"],
               "--config", cfg.name, "--plan", "--json"]
        env = dict(os.environ, T2S_CLIP="")  # a colour-only run is planned colour-only
        if start.get("clip"):
            cmd += ["--clip", clip]
            if start.get("clip_fp16"):
                cmd.append("--clip-fp16")
        r = subprocess.run(cmd, cwd=start.get("cwd") or os.getcwd(), capture_output=True, text=True, env=env)
        if r.returncode != 0:
            sys.exit(f"plan_fit: {run_dir}: {' '.join(cmd)}: {r.stderr.strip()}")
        return json.loads(r.stdout)
    finally:
        os.unlink(cfg.name)


def solve(rows, ys):
    """Least squares of rows·c ≈ ys (small dense normal equations); None when singular."""
    n = len(rows[0])
    a = [[sum(r[i] * r[j] for r in rows) for j in range(n)] for i in range(n)]
    b = [sum(r[i] * y for r, y in zip(rows, ys)) for i in range(n)]
    for i in range(n):
        p = max(range(i, n), key=lambda k: abs(a[k][i]))
        if abs(a[p][i]) < 1e-300:
            return None
        a[i], a[p], b[i], b[p] = a[p], a[i], b[p], b[i]
        for k in range(i + 1, n):
            f = a[k][i] / a[i][i]
            for j in range(i, n):
                a[k][j] -= f * a[i][j]
            b[k] -= f * b[i]
    c = [0.0] * n
    for i in reversed(range(n)):
        c[i] = (b[i] - sum(a[i][j] * c[j] for j in range(i + 1, n))) / a[i][i]
    return c


def fit_nonneg(feats, ys):
    """Non-negative c minimising Σ ((f·c - y) / y)²: the best of the unconstrained fits over every
    subset of the terms whose coefficients all come out non-negative."""
    n = len(feats[0])
    best, best_err = [0.0] * n, float("inf")
    pts = [(f, y) for f, y in zip(feats, ys) if y > 0]
    if not pts:
        return best
    for k in range(1, n + 1):
        for sub in itertools.combinations(range(n), k):
            rows = [[f[i] / y for i in sub] for f, y in pts]
            if all(all(v == 0 for v in r) for r in rows):
                continue
            c = solve(rows, [1.0] * len(pts))
            if c is None or any(v < 0 for v in c):
                continue
            full = [0.0] * n
            for i, v in zip(sub, c):
                full[i] = v
            err = sum((sum(fi * ci for fi, ci in zip(f, full)) / y - 1) ** 2 for f, y in pts)
            if err < best_err - 1e-12:
                best, best_err = full, err
    return best


def main(argv):
    check, per_stage, held, clip, args = False, False, set(), None, []
    it = iter(argv)
    for a in it:
        if a == "--clip":
            clip = os.path.abspath(next(it, ""))
        elif a == "--check":
            check = True
        elif a == "--stages":
            per_stage = True
        elif a == "--hold-out":
            held.add(os.path.realpath(next(it, "")))
        else:
            args.append(a)
    if len(args) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    tool, runs = os.path.abspath(args[0]), [pathlib.Path(a) for a in args[1:]]
    runs += [pathlib.Path(h) for h in sorted(held) if h not in {os.path.realpath(r) for r in runs}]
    data = []
    for rd in runs:
        summary, start = run_job(rd)
        plan = plan_of(tool, rd, start, clip)
        data.append((rd, summary, plan))
    fitted = [d for d in data if os.path.realpath(d[0]) not in held]
    calib = data[0][2].get("calibration", {})
    resident = lambda p: p.get("resident_bytes", 0.0)
    mem_rows, time_rows = {}, {}
    for si, st in enumerate(STAGES):
        feats_m, ys_m, feats_t, ys_t = [], [], [], []
        for rd, summary, plan in fitted:
            ps = plan["stages"][si]
            if not ps["runs"]:
                continue
            peak = summary.get("peak_device_bytes_by_stage", {}).get(st, 0)
            if peak > 0:
                feats_m.append(ps["mem_terms"])
                ys_m.append(peak - resident(plan))
            feats_t.append(ps["device_terms"] + [ps["host_term"]])
            ys_t.append(summary["seconds"][st])
        mem_rows[st] = fit_nonneg(feats_m, ys_m) if feats_m else [0.0] * 5
        time_rows[st] = fit_nonneg(feats_t, ys_t) if feats_t else [0.0] * 6
    if not check:
        for st in STAGES:
            print(f"T2S_PLAN_MEM({st.upper()}, {', '.join(f'{v:.6g}' for v in mem_rows[st])})")
        for st in STAGES:
            print(f"T2S_PLAN_TIME({st.upper()}, {', '.join(f'{v:.6g}' for v in time_rows[st])})")
        print(f"T2S_PLAN_CALIB_REF({calib.get('device_seconds', 1.0):.6g}, {calib.get('host_seconds', 1.0):.6g})")
        print()
    print("| run | objects | faces | peak MiB predicted | measured | error | seconds predicted | measured | ratio |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    stage_rows = []
    for rd, summary, plan in data:
        runs_here = [(i, st) for i, st in enumerate(STAGES) if plan["stages"][i]["runs"]]
        if check:
            # the plan divides its times by the share of the CPUs it measured now; the runs were made
            # on a quiet machine, so compare them with the plan's times for an idle one
            share = plan.get("calibration", {}).get("cpu_share", 1.0)
            peak_p, sec_p = plan["peak_bytes"], plan["seconds"] * share
            secs = {st: plan["stages"][i]["seconds"] * share for i, st in runs_here}
        else:
            peak_p = resident(plan) + max(
                [sum(c * m for c, m in zip(mem_rows[st], plan["stages"][i]["mem_terms"])) for i, st in runs_here] + [0])
            secs = {st: sum(c * t for c, t in zip(time_rows[st], plan["stages"][i]["device_terms"] +
                                                  [plan["stages"][i]["host_term"]])) for i, st in runs_here}
            sec_p = sum(secs.values())
        peak_m, sec_m = summary["peak_device_bytes"], summary["seconds"]["total"]
        name = rd.name + (" (held out)" if os.path.realpath(rd) in held else "")
        print(f"| {name} | {plan['objects']} | {plan['faces']} | {peak_p / MIB:.1f} | {peak_m / MIB:.1f} | "
              f"{(peak_p / peak_m - 1) * 100:+.1f} % | {sec_p:.1f} | {sec_m:.1f} | {sec_p / sec_m:.2f} |")
        stage_rows.append((name, [f"{secs[st]:.1f} / {summary['seconds'][st]:.1f}" if st in secs else "-" for st in STAGES]))
    if per_stage:
        print()
        print("| run | " + " | ".join(f"{st} s" for st in STAGES) + " |")
        print("|---|" + "---:|" * len(STAGES))
        for name, cells in stage_rows:
            print(f"| {name} | " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
