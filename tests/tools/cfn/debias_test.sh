#!/bin/bash
# cfn debias: on the frames it was given, the debiased perception model's mean signed error is
# zero for every waypoint and axis (it was not before), and its median error is no larger.
# It refuses a dataset named twice and a model of another network, writing nothing.
# Usage: debias_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" debias "$1" "$2"
P=firmware/weights/trained
oval_dataset 20 8
debias() { "$cfn" debias --out "$dir/db.cfnm" "$@" 2>&1; }
refused debias "--data names $dir/a.ds twice" --model $P/perception.cfnm --data "$dir/a.ds,$dir/a.ds"
refused debias "name mismatch" --model firmware/weights/models/cfn.cfnm --data "$dir/a.ds"
out=$(debias --model $P/perception.cfnm --data "$dir/a.ds") || fail "debias: $out"
# detail MODEL: the 15 mean signed errors, one per line, then the 5 medians after "median:".
detail() {
  "$cfn" perception-error --model "$1" --calib $P/perception_calib.frames --data "$dir/a.ds" --detail |
    awk -F'|' '/^  wp[1-5] \|/ { n = split($2, v, " "); for (i = 1; i <= n; ++i) print v[i]; m = m " " $3 }
               END { print "median:" m }'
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
echo "debias: ok"
