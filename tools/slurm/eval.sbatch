#!/bin/bash
# `cfn eval` as a Slurm job array (docs/cluster.md): array task K flies shard K/N of the grid
# and writes <out>/cells-K-of-N.tsv; `cfn eval merge <out>` then joins them into the table.
#
#   cfn eval --plan <eval options>          # the job list: how many cells, so how many shards
#   mkdir -p results/eval/logs
#   sbatch --array=0-7 --output=results/eval/logs/%x-%A_%a.log \
#     tools/slurm/eval.sbatch 8 --out results/eval --tracks host_sim/tracks/test --policy pid1,pid2
#   build/host/tools/cfn eval merge results/eval --markdown results/eval/table.md
#
# The first argument is N, the number of shards; the rest go to `cfn eval` unchanged (every task
# must get the same ones: the merge refuses shards of different grids). N is not taken from the
# array's size, so that re-submitting only the failed tasks (--array=3,5) keeps their shares.
# A task whose shard file is already whole does nothing (--resume). CFN names the cfn binary
# (default build/host/tools/cfn, relative to the folder sbatch was run in).
#
# One race is single-threaded and needs well under 1 GB; a cell takes about its simulated time
# divided by the real-time factor (docs/performance.md), minutes with the camera.
#SBATCH --job-name=cfn-eval
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=02:00:00
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
shards=${1:?usage: sbatch --array=0-(N-1) eval.sbatch N <cfn eval options>}
shift
task=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-$((shards - 1))}
if [ "$task" -ge "$shards" ]; then
  echo "eval.sbatch: array task $task is outside the $shards shards" >&2
  exit 2
fi
cfn=${CFN:-build/host/tools/cfn}
echo "eval.sbatch: job ${SLURM_ARRAY_JOB_ID:-?} task $task: shard $task/$shards on $(hostname)"
exec "$cfn" eval --shard "$task/$shards" --resume "$@"
