#!/bin/bash
# A `cfn learn` sweep as a Slurm job array (docs/cluster.md): array task K learns shard K/N of
# the sweep's jobs (configurations × seeds), each into <sweep>/<configuration>/seed-<s>/, and
# writes <sweep>/jobs-K-of-N.tsv; `cfn learn merge <sweep>` then prints the summary table.
#
#   cfn learn --sweep results/k2 --vary k2=25,50,100 --seeds 1,2,3 --plan   # 9 jobs
#   mkdir -p results/k2/logs
#   sbatch --array=0-8 --output=results/k2/logs/%x-%A_%a.log \
#     tools/slurm/learn_sweep.sbatch 9 --sweep results/k2 --vary k2=25,50,100 --seeds 1,2,3
#   build/host/tools/cfn learn merge results/k2 --markdown results/k2/summary.md
#
# The first argument is N, the number of shards (N = the number of jobs gives one job per task);
# the rest go to `cfn learn` unchanged, the same for every task. A task whose shard file is
# already whole does nothing (--resume). CFN names the cfn binary (default build/host/tools/cfn).
#
# Learning is single-threaded (the default build; docs/training.md) and holds the database D in
# memory: a few hundred MB for the paper's 35 episodes, hours of CPU with perception waypoints.
#SBATCH --job-name=cfn-learn-sweep
#SBATCH --cpus-per-task=1
#SBATCH --mem=4G
#SBATCH --time=12:00:00
#SBATCH --output=%x-%A_%a.log
set -euo pipefail
shards=${1:?usage: sbatch --array=0-(N-1) learn_sweep.sbatch N <cfn learn --sweep options>}
shift
task=${SLURM_ARRAY_TASK_ID:?not an array task: submit with sbatch --array=0-$((shards - 1))}
if [ "$task" -ge "$shards" ]; then
  echo "learn_sweep.sbatch: array task $task is outside the $shards shards" >&2
  exit 2
fi
cfn=${CFN:-build/host/tools/cfn}
echo "learn_sweep.sbatch: job ${SLURM_ARRAY_JOB_ID:-?} task $task: shard $task/$shards on $(hostname)"
exec "$cfn" learn --shard "$task/$shards" --resume "$@"
