#!/bin/bash
# cfn train --loss-weights: weighted L2 with one weight per output, or for perception one per
# waypoint (given to its x, y and z). A wrong count, or a weight that is not positive, is refused
# before any training and writes no model file. Five weights train, and the weights used are
# printed: each waypoint's weight three times.
# Usage: train_loss_weights_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" train-loss-weights "$1" "$2"
oval_dataset 30 3
train() { "$cfn" train --net perception --epochs 1 --batch 4 --data "$dir/a.ds" --out "$dir/m.cfnm" "$@" 2>&1; }
refused train "--loss-weights: 2 weights, the perception network has 15 outputs (or give one per waypoint: 5)" \
  --loss-weights 1,2
refused train "--loss-weights: weight 4 is 0.000000; each must be positive and finite" --loss-weights 1,2,3,0,1
refused train "--loss-weights: weight 2 is -1.000000" --loss-weights 1,-1,1,1,1
out=$(train --loss-weights 2,1.5,1,0.5,0.25) || fail "five weights: $out"
[ -s "$dir/m.cfnm" ] || fail "five weights: no model written"
printf '%s\n' "$out" | grep -qxF "loss: weighted L2, weights 2 2 2 1.5 1.5 1.5 1 1 1 0.5 0.5 0.5 0.25 0.25 0.25" ||
  fail "five weights: the weights used are not each waypoint's three times: $out"
echo "train loss weights: ok"
