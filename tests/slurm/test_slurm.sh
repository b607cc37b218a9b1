#!/bin/bash
# make test-slurm (docs/cluster.md): a one-node Slurm cluster on this machine runs the project's
# job-array scripts, and their merged outputs must equal single-process runs byte for byte.
#   1. cfn eval: a grid of 8 cells (2 short tracks × pid1, pid2 × 2 seeds) as a 3-task array
#      (tools/slurm/eval.sbatch); merged, cells.tsv and the table equal one `cfn eval` run.
#   2. Resuming: one shard file removed, `cfn eval merge` refuses and names it, `--missing`
#      gives the --array list, that task alone re-submitted, the merge equal again.
#   3. cfn learn: a sweep of 2 configurations as a 2-task array (tools/slurm/learn_sweep.sbatch);
#      merged, jobs.tsv equals one `cfn learn --sweep` run.
# Run inside a private network namespace (tests/transport/netns_run.sh): the daemons talk over
# loopback only. Usage: test_slurm.sh <cfn binary>
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
cfn=$(realpath "${1:?usage: $0 <cfn binary>}")
work=$(mktemp -d /tmp/cfn-slurm.XXXXXX)
cluster="$root/tests/slurm/one_node_cluster.sh"
trap '"$cluster" stop "$work/cluster"' EXIT
cd "$root"

step() { echo "test-slurm: $*"; }
fail() { echo "test-slurm: FAILED: $*" >&2; exit 1; }

step "starting a one-node cluster in $work/cluster"
"$cluster" start "$work/cluster"
export SLURM_CONF="$work/cluster/slurm.conf"
sinfo

submit() {  # submit <logs dir> <array> <script> <args...>: waits; fails when a task failed
  local logs=$1 array=$2
  shift 2
  local job
  mkdir -p "$logs"
  job=$(sbatch --wait --parsable --array="$array" --output="$logs/%x-%A_%a.log" --chdir="$root" \
    --export=ALL,CFN="$cfn" "$@") || { tail -n 20 "$logs"/*.log >&2; fail "the array $* did not succeed"; }
  step "job $job (array $array) done"
}

# 1. The eval grid.
eval_args=(--tracks tests/tools/cfn/tracks --policy pid1,pid2 --seeds 1,2)
step "single-process cfn eval (the reference)"
"$cfn" eval "${eval_args[@]}" --out "$work/eval-single" > "$work/eval-single.md"
cells=$("$cfn" eval "${eval_args[@]}" --plan | grep -vc -e '^#' -e '^job')
[ "$cells" -eq 8 ] || fail "the plan lists $cells cells, expected 8"
step "cfn eval as a 3-task job array"
submit "$work/eval/logs" 0-2 tools/slurm/eval.sbatch 3 "${eval_args[@]}" --out "$work/eval"
logs=$(ls "$work/eval/logs" | wc -l)
[ "$logs" -eq 3 ] || fail "expected a log per task (3), found $logs"
"$cfn" eval merge "$work/eval" > "$work/eval.md"
cmp "$work/eval-single/cells.tsv" "$work/eval/cells.tsv" || fail "merged cells.tsv differs from the single run's"
diff <(grep -v -e '^Cells:' -e '^All of them' "$work/eval-single.md") <(grep -v -e '^Cells:' -e '^All of them' "$work/eval.md") \
  || fail "the merged table differs from the single run's"
cmp "$work/eval-single/trajectories.png" "$work/eval/trajectories.png" || fail "the merged trajectory sheet differs"
step "merged: $cells cells, cells.tsv and the table equal the single run's"

# 2. A failed task, found and re-run.
rm "$work/eval/cells-1-of-3.tsv"
if "$cfn" eval merge "$work/eval" > /dev/null 2> "$work/merge.err"; then fail "merge accepted a missing shard"; fi
grep -q "re-run shard(s) 1 of 3" "$work/merge.err" || { cat "$work/merge.err" >&2; fail "merge did not name shard 1"; }
missing=$("$cfn" eval merge "$work/eval" --missing)
[ "$missing" = 1 ] || fail "--missing printed '$missing', expected 1"
step "shard 1 removed: merge refuses it, re-submitting --array=$missing"
submit "$work/eval/logs" "$missing" tools/slurm/eval.sbatch 3 "${eval_args[@]}" --out "$work/eval"
"$cfn" eval merge "$work/eval" > "$work/eval.md"
cmp "$work/eval-single/cells.tsv" "$work/eval/cells.tsv" || fail "after the re-run, cells.tsv differs"

# 3. A learn sweep.
learn_args=(--tracks tests/tools/cfn/tracks --waypoints ground-truth --episodes 3 --explore-episodes 1
            --explore-time 3 --episode-time-limit 8 --vary k1=1,30 --seeds 1)
step "single-process cfn learn sweep (the reference)"
"$cfn" learn "${learn_args[@]}" --sweep "$work/sweep-single" > "$work/sweep-single.log"
step "cfn learn sweep as a 2-task job array"
submit "$work/sweep/logs" 0-1 tools/slurm/learn_sweep.sbatch 2 "${learn_args[@]}" --sweep "$work/sweep"
"$cfn" learn merge "$work/sweep" --markdown "$work/sweep/summary.md"
cmp "$work/sweep-single/jobs.tsv" "$work/sweep/jobs.tsv" || fail "merged jobs.tsv differs from the single run's"
for m in k1-1/seed-1/cfn.cfnm k1-30/seed-1/cfn.cfnm; do
  cmp "$work/sweep-single/$m" "$work/sweep/$m" || fail "$m differs from the single run's"
done
step "sweep merged: jobs.tsv and both models equal the single run's"
rm -rf "$work/eval" "$work/eval-single" "$work/sweep" "$work/sweep-single"
step "passed"
