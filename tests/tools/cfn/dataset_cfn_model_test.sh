#!/bin/bash
# cfn dataset --cfn-model: pilot cfn flies the given run-time CFN weights file, exactly the
# flight cfn race flies with the same file (every logged step equal), not the compiled-in CFN;
# the option without pilot cfn is refused by name. Usage: dataset_cfn_model_test.sh <cfn> <source dir>
set -euo pipefail
cfn=$1
cd "$2"
work=$(mktemp -d /tmp/cfn-dataset-model.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "dataset_cfn_model_test: FAILED: $*" >&2; exit 1; }

M=firmware/weights/models
track=tests/tools/cfn/tracks/short-a.json
"$cfn" export --net cfn --model $M/cfn_flown.cfnm --calib $M/cfn_flown_calib.txt --blob-out "$work/flown.qmodel" --blob-only > /dev/null
"$cfn" dataset --tracks $track --pilot cfn --cfn-model "$work/flown.qmodel" --conditions grass --time-limit 4 \
  --out "$work/flown.ds" --log-dir "$work/dataset" > /dev/null
# cfn race reports a race cut by its time limit as an error (status 1, the reason on stderr).
if "$cfn" race --track $track --pilot cfn --cfn-model "$work/flown.qmodel" --time-limit 4 --out "$work/race" \
  > /dev/null 2> "$work/race.err"; then :; fi
grep -q "time limit of 4.000000 s reached" "$work/race.err" || { cat "$work/race.err" >&2; fail "cfn race failed"; }
"$cfn" dataset --tracks $track --pilot cfn --conditions grass --time-limit 4 --out "$work/shipped.ds" \
  --log-dir "$work/compiled" > /dev/null
steps() { grep -v '^#' "$1"; }  # the rows, without the closing "# incomplete: ..." line
[ "$(steps "$work/dataset/short-a-cfn-grass.csv" | wc -l)" -gt 1000 ] || fail "the dataset's flight log is short"
cmp <(steps "$work/dataset/short-a-cfn-grass.csv") <(steps "$work/race/short-a-cfn.csv") ||
  fail "the dataset's cfn flight differs from cfn race --cfn-model with the same file"
if cmp -s <(steps "$work/dataset/short-a-cfn-grass.csv") <(steps "$work/compiled/short-a-cfn-grass.csv"); then
  fail "--cfn-model flew the compiled-in CFN"
fi
if "$cfn" dataset --tracks $track --pilot pid1 --cfn-model "$work/flown.qmodel" --conditions grass --time-limit 1 \
  --out "$work/x.ds" --log-dir "$work/x" > /dev/null 2> "$work/err"; then
  fail "--cfn-model without pilot cfn was accepted"
fi
grep -q "flown by pilot cfn" "$work/err" || { cat "$work/err" >&2; fail "no error naming pilot cfn"; }
echo "dataset_cfn_model_test: passed"
