#!/bin/bash
# cfn learn's --average-decay and --average-out: one without the other, or a decay outside
# (0, 1), is refused with an error that names the option, before any learning and without
# writing a model file.
# Usage: learn_average_options_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" learn-average "$1" "$2"
refused() {  # refused WHAT ARGS...: exit status non-zero, WHAT in the output, no model written
  local what="$1"; shift
  local out
  if out=$("$cfn" learn --waypoints ground-truth --out "$dir/m.cfnm" "$@" 2>&1); then fail "$*: accepted"; fi
  printf '%s' "$out" | grep -q -- "$what" || fail "$*: expected '$what', got: $out"
  [ ! -e "$dir/m.cfnm" ] && [ ! -e "$dir/a.cfnm" ] || fail "$*: a model file was written"
}
refused "--average-decay and --average-out go together" --average-decay 0.99
refused "--average-decay and --average-out go together" --average-out "$dir/a.cfnm"
refused "decay must be in (0, 1)" --average-decay 1 --average-out "$dir/a.cfnm"
refused "average-decay" --average-decay -0.5 --average-out "$dir/a.cfnm"
echo "learn average options: ok"
