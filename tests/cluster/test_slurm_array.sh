#!/usr/bin/env bash
# A real one-node Slurm cluster on localhost runs deploy/slurm/text2scene-array.sbatch: munged,
# slurmctld and slurmd in the foreground with a generated configuration (own ports, state,
# spool, logs and munge socket under a temporary folder; a fake 2-GPU GRES so the script's
# --gres=gpu:1 is scheduled as written), an array of 2 tasks over 4 tiny jobs, then: every task
# COMPLETED with exit 0, a log per task naming its shard, all 4 jobs done (`batch --collect`).
# The daemons are stopped and the folder removed on every exit. Skips (exit 77) where slurm-wlm
# or munge is absent (tools/deps.txt installs them) or when not root (slurmd launches tasks).
# T2S_TOOL may be a bundle's launcher (test_deploy_slurm_array_bundle): the script is then given the
# bundle's folder as T2S_BIN, as a cluster user without root would.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
tool=${T2S_TOOL:?run under ctest (T2S_TOOL)}
for cmd in munged mungekey slurmctld slurmd sbatch scontrol squeue; do
  command -v "$cmd" >/dev/null 2>&1 || { echo "SKIP: $cmd not found (Debian packages slurm-wlm and munge, tools/deps.txt)"; exit 77; }
done
[ "$(id -u)" -eq 0 ] || { echo "SKIP: needs root (slurmd starts the tasks; CI runs as root)"; exit 77; }

t=$(mktemp -d /tmp/t2s-slurm-XXXXXX)
pids=()
cleanup() {
  set +e
  [ -f "$t/slurm.conf" ] && SLURM_CONF=$t/slurm.conf timeout 10 scontrol shutdown >/dev/null 2>&1
  for p in "${pids[@]}"; do
    for _ in $(seq 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.2; done
    kill -0 "$p" 2>/dev/null && { kill "$p"; sleep 1; kill -9 "$p" 2>/dev/null; }
    wait "$p" 2>/dev/null
  done
  if [ "${keep:-0}" = 1 ]; then echo "kept $t for a look"; else rm -rf "$t"; fi
}
trap cleanup EXIT
fail() {
  echo "FAIL: $*"
  for f in "$t"/log/*.log "$t"/work/logs/*; do [ -f "$f" ] && { echo "== $f"; tail -n 30 "$f"; }; done
  keep=1
  exit 1
}
mkdir -p "$t/munge" "$t/log" "$t/state" "$t/spool" "$t/work/logs"
chmod 700 "$t/munge"

# munge: its own key and socket
mungekey --create --keyfile="$t/munge/munge.key"
munged --foreground --force --socket="$t/munge/sock" --key-file="$t/munge/munge.key" --pid-file="$t/munge/pid" \
  --seed-file="$t/munge/seed" --log-file="$t/log/munged.log" 2>"$t/log/munged.out" &
pids+=($!)
for _ in $(seq 50); do [ -S "$t/munge/sock" ] && break; sleep 0.2; done
munge -n -S "$t/munge/sock" | unmunge -S "$t/munge/sock" >/dev/null || fail "munge does not answer on its socket"

# slurm: ports from the pid, so two runs on one machine do not meet
host=$(hostname -s)
port=$((20000 + ($$ % 20000)))
cpus=$(nproc)
cat >"$t/slurm.conf" <<CONF
ClusterName=t2stest
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket=$t/munge/sock
StateSaveLocation=$t/state
SlurmdSpoolDir=$t/spool
SlurmctldPidFile=$t/slurmctld.pid
SlurmdPidFile=$t/slurmd.pid
SlurmctldLogFile=$t/log/slurmctld.log
SlurmdLogFile=$t/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/builtin
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
ReturnToService=2
MpiDefault=none
MinJobAge=600
GresTypes=gpu
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=4000 Gres=gpu:2 State=UNKNOWN
PartitionName=t2s Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
# two stand-in GPUs (character devices every machine has): the scheduler hands them out; the
# tasks run on lavapipe
printf 'NodeName=%s Name=gpu File=/dev/null\nNodeName=%s Name=gpu File=/dev/zero\n' "$host" "$host" >"$t/gres.conf"
export SLURM_CONF=$t/slurm.conf
slurmctld -D -c -f "$SLURM_CONF" >"$t/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$host" >"$t/log/slurmd.out" 2>&1 &
pids+=($!)
up=0
for _ in $(seq 60); do
  state=$(scontrol -o show node "$host" 2>/dev/null | sed -n 's/.*State=\([A-Z+_]*\).*/\1/p')
  case "$state" in IDLE*) up=1; break ;; esac
  sleep 0.5
done
[ "$up" = 1 ] || fail "the node did not come up (state '${state:-none}')"
echo "slurm up: node $host, ports $port/$((port + 1))"

# 4 tiny jobs (one-object scene, tiny preset, CLIP off) on the shared file system, i.e. $t/work
w=$t/work
cat >"$w/lamp.json" <<JSON
{"name": "lamp", "objects": [{"id": "lamp", "mesh": "$root/assets/demo/lamp.obj", "class": "lamp"}]}
JSON
{
  echo "["
  for k in 0 1 2 3; do
    sep=","; [ $k = 3 ] && sep=""
    echo "{\"scene\": \"lamp.json\", \"target\": \"$root/assets/demo/target.png\", \"style\": \"s$k\", \"seed\": $k, \"out\": \"out/job$k\"}$sep"
  done
  echo "]"
} >"$w/jobs.json"

cd "$w"
# the script's own directives, but small: 1 CPU and 600 MB per task on the 2-core machine
bin=$tool
[ -f "$(dirname "$tool")/env.sh" ] && bin=$(dirname "$tool") && echo "through the bundle $bin"
id=$(sbatch --parsable --array=0-1 --cpus-per-task=1 --mem=600M \
  --export=ALL,T2S_JOBS_FILE="$w/jobs.json",T2S_BIN="$bin",T2S_BATCH_ARGS="--preset tiny" \
  "$root/deploy/slurm/text2scene-array.sbatch") || fail "sbatch refused the array script"
echo "submitted array job $id"
done_=0
for _ in $(seq 480); do
  if [ -z "$(squeue -h -j "$id" 2>/dev/null)" ]; then done_=1; break; fi
  sleep 0.5
done
[ "$done_" = 1 ] || { squeue -j "$id"; fail "the array did not finish in 240 s"; }

for i in 0 1; do
  info=$(scontrol -o show job "${id}_$i") || fail "no record of task $i"
  st=$(sed -n 's/.*JobState=\([A-Z_]*\).*/\1/p' <<<"$info")
  ec=$(sed -n 's/.* ExitCode=\([0-9:]*\).*/\1/p' <<<"$info")
  gres=$(grep -o 'TresPerNode=[^ ]*' <<<"$info" || true)
  echo "task $i: $st, exit $ec, $gres"
  [ "$st" = COMPLETED ] && [ "$ec" = 0:0 ] || fail "task $i: $st, exit $ec"
  grep -q 'gpu' <<<"$gres" || fail "task $i was not given a GPU (gres): $gres"
  log=logs/text2scene-${id}_$i.out
  [ -s "$log" ] || fail "no log $log"
  grep -q "shard $i/2 (SLURM_ARRAY_TASK_ID=$i, SLURM_ARRAY_TASK_MIN=0, SLURM_ARRAY_TASK_COUNT=2" "$log" || fail "$log does not name shard $i/2"
  grep -q "2 of 2 jobs succeeded (shard $i/2 of 4 jobs)" "$log" || fail "$log: the shard's jobs did not all succeed"
  [ -f logs/text2scene-${id}_$i.err ] || fail "no per-task error log"
done
for k in 0 1 2 3; do
  [ -s "out/job$k/summary.json" ] && [ -s "out/job$k/scene.glb" ] || fail "job $k has no summary.json / scene.glb"
done
out=$("$tool" batch jobs.json --collect) || fail "collect says not every job is done: $out"
grep -q "4 jobs: 4 done, 0 failed, 0 running, 0 unfinished, 0 missing" <<<"$out" || fail "collect: $out"
echo "$out"
echo "PASS: Slurm ran the array (2 tasks, 4 jobs)"
