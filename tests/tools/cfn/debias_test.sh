#!/bin/bash
# cfn debias: on the frames it was given, the debiased perception model's mean signed error is
# zero for every waypoint and axis (it was not before), and its median error is no larger.
# With --unit-gain the mean signed errors are zero and all 15 gains (the slope of prediction
# on truth that perception-error --detail prints) are 1 (they were not before).
# It refuses a dataset named twice, a model of another network, and --unit-gain on frames where
# a coordinate hardly varies, writing nothing.
# Usage: debias_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" debias "$1" "$2"
P=firmware/weights/trained
debias() { "$cfn" debias --out "$dir/db.cfnm" "$@" 2>&1; }
# The first 8 s fly straight: waypoint 1 hardly moves sideways, so no gain can be measured.
oval_dataset 20 8
refused debias "wp1 y hardly varies" --unit-gain --model $P/perception.cfnm --data "$dir/a.ds"
oval_dataset 10 20
refused debias "--data names $dir/a.ds twice" --model $P/perception.cfnm --data "$dir/a.ds,$dir/a.ds"
refused debias "name mismatch" --model firmware/weights/models/cfn.cfnm --data "$dir/a.ds"
out=$(debias --model $P/perception.cfnm --data "$dir/a.ds") || fail "debias: $out"
# detail MODEL: the 15 mean signed errors, one per line, then the 5 medians after "median:",
# then the 15 gains, one per line after "gain:" (from the first of --detail's two blocks).
detail() {
  "$cfn" perception-error --model "$1" --calib $P/perception_calib.frames --data "$dir/a.ds" --detail |
    awk -F'|' '/bearing/ { view = 1 }  # the block after the errors: bearings and what is in view
               !view && /^  wp[1-5] \|/ { n = split($2, v, " "); for (i = 1; i <= n; ++i) print v[i]; m = m " " $3
                                 n = split($5, v, " "); for (i = 1; i <= n; ++i) g = g "\ngain:" v[i] }
               END { print "median:" m g }'
}
before=$(detail $P/perception.cfnm) after=$(detail "$dir/db.cfnm")
[ "$(printf '%s\n' "$after" | grep -cE '^[+-]0\.000$')" = 15 ] || fail "debiased mean signed errors are not all 0: $after"
[ "$(printf '%s\n' "$before" | grep -cE '^[+-]0\.000$')" -lt 15 ] || fail "the shipped model had no offset on these frames to remove"
python3 - "$(printf '%s\n' "$before" | grep median:)" "$(printf '%s\n' "$after" | grep median:)" <<'PY' || fail "a median error grew"
import sys
b = [float(x) for x in sys.argv[1].split(':')[1].split()]
a = [float(x) for x in sys.argv[2].split(':')[1].split()]
sys.exit(0 if len(a) == len(b) == 5 and all(x <= y + 0.01 for x, y in zip(a, b)) else 1)
PY
gains() { printf '%s\n' "$1" | grep -c '^gain:1\.000$'; }
[ "$(gains "$before")" -lt 15 ] || fail "the shipped model's gains were all 1 already on these frames"
out=$(debias --unit-gain --model $P/perception.cfnm --data "$dir/a.ds") || fail "debias --unit-gain: $out"
ug=$(detail "$dir/db.cfnm")
[ "$(printf '%s\n' "$ug" | grep -cE '^[+-]0\.000$')" = 15 ] || fail "--unit-gain: mean signed errors are not all 0: $ug"
[ "$(gains "$ug")" = 15 ] || fail "--unit-gain: the gains are not all 1: $ug"
echo "debias: ok"
