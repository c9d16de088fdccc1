#!/bin/bash
# One text2scene batch shard per Slurm array task, one GPU each.
#
#   mkdir -p logs
#   sbatch --array=0-N --export=ALL,T2S_JOBS_FILE=/shared/rooms/jobs.json deploy/slurm/text2scene-array.sbatch
#
# Task i of an array of n tasks runs the jobs k of JOBS.json with k mod n = i (text2scene reads
# SLURM_ARRAY_TASK_ID, _MIN and _COUNT itself; `batch --print-shard` below logs what it took).
# Inputs and outputs live on a file system every node sees; the output folders coordinate the
# tasks: a finished job is skipped, an unfinished one resumes from its checkpoint, a job another
# live task holds is waited for. A task that fails (exit 1: some job failed) or whose node dies
# is requeued (--requeue) and finishes exactly the missing work. When done:
#   text2scene batch /shared/rooms/jobs.json --collect       (a table and batch_summary.json)
#
# Settings (environment, passed with --export):
#   T2S_JOBS_FILE   the JOBS.json (required)
#   T2S_BIN         the text2scene binary (default: text2scene on PATH), or the launcher or folder
#                   of a bundle unpacked on the shared file system (tools/bundle.sh: no root, no
#                   packages needed on the nodes; docs/cluster.md)
#   T2S_BATCH_ARGS  more batch options, e.g. "--clip /shared/clip --preset fast"
#   T2S_CLIP        CLIP weights folder (or --clip in T2S_BATCH_ARGS)
# Vulkan and the GPU: Slurm gives the task one GPU through --gres; with ConstrainDevices=yes in
# cgroup.conf (usual on GPU clusters) the task sees only that one, which text2scene then picks.
# Without device constraints every GPU is visible to Vulkan (CUDA_VISIBLE_DEVICES does not
# apply to it): set T2S_DEVICE to the Vulkan index or name of the one to use.
#SBATCH --job-name=text2scene
#SBATCH --array=0-3
#SBATCH --gres=gpu:1
#SBATCH --cpus-per-task=4
#SBATCH --mem=16G
#SBATCH --time=24:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=logs/%x-%A_%a.out
#SBATCH --error=logs/%x-%A_%a.err
set -euo pipefail

jobs=${T2S_JOBS_FILE:?set T2S_JOBS_FILE to the JOBS.json (sbatch --export=ALL,T2S_JOBS_FILE=...)}
bin=${T2S_BIN:-text2scene}
[ -d "$bin" ] && bin=$bin/text2scene # a bundle's folder: its launcher
echo "text2scene array task ${SLURM_ARRAY_TASK_ID} of job ${SLURM_ARRAY_JOB_ID} on $(hostname), restart ${SLURM_RESTART_COUNT:-0}"
"$bin" batch "$jobs" --print-shard
# --resume: after a requeue (node failure, preemption) finished jobs are skipped and the one that
# was cut off continues from its checkpoint; the first run finds nothing to resume and runs all.
# shellcheck disable=SC2086  # T2S_BATCH_ARGS is a list of options
exec "$bin" batch "$jobs" --resume ${T2S_BATCH_ARGS:-}
