#!/bin/bash
# cfn average writes the mean of two CFN model files (the same bytes in either order, and not
# either input), and refuses, naming the problem and writing nothing: one file, a file named
# twice under another spelling, a network other than --net names, and an unknown --net.
# Usage: average_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" average "$1" "$2"
M=firmware/weights/models
average() { "$cfn" average --out "$dir/mean.cfnm" "$@" 2>&1; }
refused average "name at least two model files" --net cfn --models $M/cfn.cfnm
refused average "--models names $M/cfn.cfnm twice (also as $M/../models/cfn.cfnm): its network would count twice" \
  --net cfn --models $M/cfn.cfnm,$M/cfn_s1.cfnm,$M/../models/cfn.cfnm
refused average "name mismatch" --net cfn --models $M/cfn.cfnm,firmware/weights/trained/perception.cfnm
refused average "--net must be perception or cfn" --net end2end --models $M/cfn.cfnm,$M/cfn_s1.cfnm
out=$(average --net cfn --models $M/cfn.cfnm,$M/cfn_s1.cfnm) || fail "two CFNs: $out"
mv "$dir/mean.cfnm" "$dir/ab.cfnm"
out=$(average --net cfn --models $M/cfn_s1.cfnm,$M/cfn.cfnm) || fail "two CFNs, the other order: $out"
cmp -s "$dir/ab.cfnm" "$dir/mean.cfnm" || fail "the mean depends on the order of two models"
cmp -s "$dir/ab.cfnm" $M/cfn.cfnm && fail "the mean is the first model"
cmp -s "$dir/ab.cfnm" $M/cfn_s1.cfnm && fail "the mean is the second model"
rm "$dir/mean.cfnm"
out=$(average --net cfn --models "$dir/ab.cfnm",$M/cfn.cfnm) || fail "the written mean does not load again: $out"
echo "average: ok"
