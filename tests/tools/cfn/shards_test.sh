#!/bin/bash
# cfn eval --shard / merge and cfn learn --sweep --shard / merge without a cluster: the shards'
# merged files equal a single run's byte for byte, --plan lists the shares, --resume skips a
# whole shard, and merges refuse shards of another grid. (make test-slurm runs the same through
# Slurm's job arrays.) Usage: shards_test.sh <cfn binary> <source dir>
set -euo pipefail
cfn=$1
cd "$2"
work=$(mktemp -d /tmp/cfn-shards.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "shards_test: FAILED: $*" >&2; exit 1; }

grid=(--tracks tests/tools/cfn/tracks --policy pid1,pid2,cfn=/nonexistent/cfn.cfnm)
"$cfn" eval "${grid[@]}" --out "$work/single" > "$work/single.md" 2>/dev/null
for k in 0 1 2; do "$cfn" eval "${grid[@]}" --out "$work/sharded" --shard "$k/3" > /dev/null 2>&1; done
[ "$("$cfn" eval "${grid[@]}" --plan --shard 2/3 | grep -vc -e '^#' -e '^job')" -eq 2 ] || fail "--plan --shard 2/3 lists other than 2 of 6 cells"
"$cfn" eval merge "$work/sharded" > "$work/sharded.md"
cmp "$work/single/cells.tsv" "$work/sharded/cells.tsv" || fail "merged cells.tsv differs from the single run's"
diff <(grep -v -e '^Cells:' -e '^All of them' "$work/single.md") <(grep -v -e '^Cells:' -e '^All of them' "$work/sharded.md") || fail "merged table differs"
grep -q "not flown: policy cfn: model file /nonexistent/cfn.cfnm is absent" "$work/sharded.md" || fail "the unloadable policy's row lost its reason"
cmp "$work/single/trajectories.png" "$work/sharded/trajectories.png" || fail "the merged trajectory sheet differs"

out=$("$cfn" eval "${grid[@]}" --out "$work/sharded" --shard 1/3 --resume 2>/dev/null)
grep -q "is whole for this grid already" <<<"$out" || fail "--resume flew a whole shard again: $out"
# A shard of another grid (another seed) in the folder: refused, naming both files.
"$cfn" eval "${grid[@]}" --seed 2 --out "$work/other" --shard 1/3 > /dev/null 2>&1
cp "$work/other/cells-1-of-3.tsv" "$work/sharded/cells-1-of-3.tsv"
if "$cfn" eval merge "$work/sharded" > /dev/null 2> "$work/err"; then fail "merged shards of two grids"; fi
grep -q "are of different grids" "$work/err" || { cat "$work/err" >&2; fail "no 'different grids' error"; }
out=$("$cfn" eval "${grid[@]}" --out "$work/sharded" --shard 1/3 --resume 2>/dev/null)
grep -q "shard 1/3: wrote" <<<"$out" || fail "--resume kept another grid's shard file: $out"
"$cfn" eval merge "$work/sharded" > /dev/null
cmp "$work/single/cells.tsv" "$work/sharded/cells.tsv" || fail "after re-running shard 1, cells.tsv differs"

sweep=(--tracks tests/tools/cfn/tracks/short-a.json --waypoints ground-truth --episodes 2 --explore-episodes 1
       --explore-time 2 --episode-time-limit 6 --vary k1=1,30 --seeds 1)
"$cfn" learn "${sweep[@]}" --sweep "$work/sweep-single" > /dev/null
for k in 0 1; do "$cfn" learn "${sweep[@]}" --sweep "$work/sweep" --shard "$k/2" > /dev/null; done
"$cfn" learn merge "$work/sweep" > "$work/summary.md"
cmp "$work/sweep-single/jobs.tsv" "$work/sweep/jobs.tsv" || fail "merged jobs.tsv differs from the single sweep's"
grep -q '^| k1=30 | 1 |' "$work/summary.md" || fail "the summary has no k1=30 row"
echo "shards_test: passed"
