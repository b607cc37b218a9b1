#!/bin/bash
# cfn train refuses a dataset named twice in --data (or in --val-data), under the same or
# another spelling of its path, before any training and without writing a model file: its
# samples would silently count twice. The same file named once trains.
# Usage: train_data_twice_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" train-data-twice "$1" "$2"
oval_dataset 30 3
train() { "$cfn" train --net perception --epochs 1 --batch 4 --out "$dir/m.cfnm" "$@" 2>&1; }
refused train "--data names $dir/a.ds twice: its samples would count twice" --data "$dir/a.ds,$dir/a.ds"
refused train "--data names $dir/a.ds twice (also as $dir/log/../a.ds)" --data "$dir/a.ds,$dir/log/../a.ds"
refused train "--val-data names $dir/a.ds twice" --data "$dir/a.ds" --val-data "$dir/a.ds,$dir/a.ds"
out=$(train --data "$dir/a.ds" --val-data "$dir/a.ds") || fail "one dataset, named once: $out"
[ -s "$dir/m.cfnm" ] || fail "one dataset, named once: no model written"
echo "train data twice: ok"
