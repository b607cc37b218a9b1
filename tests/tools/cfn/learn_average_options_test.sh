#!/bin/bash
# cfn learn's --average-decay and --average-out: one without the other, or a decay outside
# (0, 1), is refused with an error that names the option, before any learning and without
# writing a model file.
# Usage: learn_average_options_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" learn-average "$1" "$2"
learn() { "$cfn" learn --waypoints ground-truth --out "$dir/m.cfnm" "$@"; }
refused learn "--average-decay and --average-out go together" --average-decay 0.99
refused learn "--average-decay and --average-out go together" --average-out "$dir/a.cfnm"
refused learn "decay must be in (0, 1)" --average-decay 1 --average-out "$dir/a.cfnm"
refused learn "average-decay" --average-decay -0.5 --average-out "$dir/a.cfnm"
echo "learn average options: ok"
