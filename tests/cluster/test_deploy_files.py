#!/usr/bin/env python3
"""The deployment files say what the README promises: the Kubernetes manifest parses (YAML) and
is an Indexed Job with parallelism, backoffLimitPerIndex, one nvidia.com/gpu per pod and a
shared ReadWriteMany volume, its shard count matching its completions; the container file is
Debian 12, builds with tools/bootstrap.sh, carries the Vulkan loader, the NVIDIA capabilities
and an ICD manifest for libGLX_nvidia; the Slurm script asks for an array, one GPU, per-task
logs and requeue, and runs batch with --resume. Exit 77 (skipped) without python3-yaml."""
import json
import os
import re
import subprocess
import sys

root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
try:
    import yaml
except ImportError:
    print("SKIP: python3-yaml is not installed (tools/deps.txt)")
    sys.exit(77)

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what)
    if not ok:
        failures.append(what)


def read(rel):
    with open(os.path.join(root, rel), encoding="utf-8") as f:
        return f.read()


# Kubernetes
docs = [d for d in yaml.safe_load_all(read("deploy/kubernetes/text2scene-indexed-job.yaml")) if d]
jobs = [d for d in docs if d.get("kind") == "Job"]
check(len(jobs) == 1, "manifest: exactly one Job")
job = jobs[0] if jobs else {}
spec = job.get("spec", {})
check(job.get("apiVersion") == "batch/v1", "Job: apiVersion batch/v1")
check(spec.get("completionMode") == "Indexed", "Job: completionMode Indexed")
for key in ("completions", "parallelism", "backoffLimitPerIndex"):
    check(isinstance(spec.get(key), int) and spec[key] >= 1, f"Job: {key} is a positive integer")
pod = spec.get("template", {}).get("spec", {})
check(pod.get("restartPolicy") == "Never", "pod: restartPolicy Never (backoffLimitPerIndex needs it)")
containers = pod.get("containers", [])
check(len(containers) == 1, "pod: one container")
c = containers[0] if containers else {}
check(str(c.get("resources", {}).get("limits", {}).get("nvidia.com/gpu")) == "1", "container: limits nvidia.com/gpu 1")
argv = c.get("command", []) + c.get("args", [])
check("batch" in argv and "--resume" in argv, "container: runs text2scene batch --resume")
env = {e["name"]: e.get("value") for e in c.get("env", [])}
shards = env.get("T2S_SHARDS")
if "--shards" in argv:
    shards = argv[argv.index("--shards") + 1]
check(shards is not None and str(shards) == str(spec.get("completions")), "shard count (T2S_SHARDS or --shards) equals completions")
check("JOB_COMPLETION_INDEX" not in env, "JOB_COMPLETION_INDEX is left to Kubernetes")
claims = {v["name"]: v["persistentVolumeClaim"]["claimName"] for v in pod.get("volumes", []) if "persistentVolumeClaim" in v}
mounted = [m for m in c.get("volumeMounts", []) if m.get("name") in claims]
check(len(mounted) >= 1, "container: mounts a persistent volume claim")
pvcs = {d["metadata"]["name"]: d for d in docs if d.get("kind") == "PersistentVolumeClaim"}
for name in claims.values():
    check(name in pvcs and "ReadWriteMany" in pvcs[name]["spec"].get("accessModes", []),
          f"volume claim {name}: in the manifest, ReadWriteMany (shared by every pod)")
jobs_arg = next((a for a in argv if a.endswith(".json")), "")
check(any(jobs_arg.startswith(m["mountPath"].rstrip("/") + "/") for m in mounted), "JOBS.json is on the shared volume")

# container file
dockerfile = read("deploy/container/Dockerfile")
lines = [l.strip() for l in dockerfile.splitlines() if l.strip() and not l.strip().startswith("#")]
froms = [l for l in lines if l.upper().startswith("FROM ")]
check(bool(froms) and re.match(r"FROM\s+debian:(12|bookworm)\b", froms[0], re.I) is not None, "Dockerfile: FROM debian:12")
runs = " ".join(l for l in lines if l.upper().startswith("RUN ") or not re.match(r"^[A-Z]+\s", l))
check("tools/bootstrap.sh" in runs, "Dockerfile: builds with tools/bootstrap.sh")
check(re.search(r"\blibvulkan1\b", runs) is not None, "Dockerfile: installs the Vulkan loader (libvulkan1)")
caps = re.search(r"NVIDIA_DRIVER_CAPABILITIES=(\S+)", dockerfile)
check(caps is not None and {"graphics", "compute"} <= set(caps.group(1).split(",")),
      "Dockerfile: NVIDIA_DRIVER_CAPABILITIES has graphics (Vulkan) and compute")
check(re.search(r"NVIDIA_VISIBLE_DEVICES=\S+", dockerfile) is not None, "Dockerfile: NVIDIA_VISIBLE_DEVICES")
copies = [l.split()[1:] for l in lines if l.upper().startswith("COPY ")]
check(any(src == ["deploy/container/nvidia_icd.json"] or src[0] == "deploy/container/nvidia_icd.json" for src in copies),
      "Dockerfile: carries the NVIDIA ICD manifest")
icd = json.loads(read("deploy/container/nvidia_icd.json"))
check(icd.get("ICD", {}).get("library_path") == "libGLX_nvidia.so.0" and "file_format_version" in icd,
      "nvidia_icd.json: a loader manifest for libGLX_nvidia.so.0")
entry = read("deploy/container/entrypoint.sh")
check("VK_ADD_DRIVER_FILES" in entry and "/opt/text2scene/vulkan/nvidia_icd.json" in entry, "entrypoint: adds the manifest to the loader")
check(any("entrypoint" in l for l in lines if l.upper().startswith("ENTRYPOINT")), "Dockerfile: ENTRYPOINT is the entrypoint script")
check(subprocess.run(["sh", "-n", os.path.join(root, "deploy/container/entrypoint.sh")]).returncode == 0, "entrypoint.sh: valid sh")
# the entrypoint passes its arguments through, and adds nothing on a machine without the NVIDIA driver
r = subprocess.run(["sh", os.path.join(root, "deploy/container/entrypoint.sh"), "sh", "-c", "echo ran:${VK_ADD_DRIVER_FILES:-none}"],
                   capture_output=True, text=True, env={**os.environ, "XDG_CACHE_HOME": os.environ.get("TMPDIR", "/tmp")})
nvidia_here = subprocess.run("ldconfig -p | grep -q libGLX_nvidia", shell=True).returncode == 0
if not nvidia_here:
    check(r.stdout.strip() == "ran:none", f"entrypoint: runs its arguments, no extra ICD without the driver (got {r.stdout.strip()!r})")

# Slurm
sbatch = read("deploy/slurm/text2scene-array.sbatch")
directives = re.findall(r"^#SBATCH\s+(\S+)", sbatch, re.M)
check(any(d.startswith("--array=") for d in directives), "sbatch: --array")
check("--gres=gpu:1" in directives, "sbatch: one GPU per task (--gres=gpu:1)")
check("--requeue" in directives, "sbatch: --requeue")
check(any(d.startswith("--output=") and "%a" in d for d in directives), "sbatch: a log per array task (--output with %a)")
check(re.search(r"batch\s+\"\$jobs\"\s+--resume", sbatch) is not None, "sbatch: runs batch --resume")
check(subprocess.run(["bash", "-n", os.path.join(root, "deploy/slurm/text2scene-array.sbatch")]).returncode == 0, "sbatch: valid bash")
check(re.search(r'\[ -d "\$bin" \] && bin=\$bin/text2scene', sbatch) is not None,
      "sbatch: T2S_BIN may name a bundle's folder (its launcher runs)")

# the bundle (tools/bundle.sh): its launcher and environment are valid sh, and its ICD manifest is the container's
for rel in ("tools/bundle/text2scene", "tools/bundle/env.sh"):
    check(subprocess.run(["sh", "-n", os.path.join(root, rel)]).returncode == 0, f"{rel}: valid sh")
check("deploy/container/nvidia_icd.json" in read("tools/bundle.sh"), "bundle.sh: carries the NVIDIA ICD manifest")

# the README points at all of them
readme = read("README.md")
for rel in ("deploy/slurm/text2scene-array.sbatch", "deploy/kubernetes/text2scene-indexed-job.yaml", "deploy/container/Dockerfile"):
    check(rel in readme, f"README names {rel}")

if failures:
    print(f"{len(failures)} check(s) failed")
    sys.exit(1)
print("all deployment checks passed")
