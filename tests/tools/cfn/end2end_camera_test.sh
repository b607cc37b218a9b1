#!/bin/bash
# cfn end2end record sees the camera channel the End2End policy will fly with: by default the
# shipped perception input (red), the same bytes as --camera-input red, and other bytes with
# --camera-input luma; an unknown channel is refused by name. Usage: end2end_camera_test.sh <cfn> <source dir>
set -euo pipefail
cfn=$1
cd "$2"
work=$(mktemp -d /tmp/cfn-e2e-camera.XXXXXX)
trap 'rm -rf "$work"' EXIT
fail() { echo "end2end_camera_test: FAILED: $*" >&2; exit 1; }

record() {  # name, extra options...
  local name=$1; shift
  "$cfn" end2end record --tracks tests/tools/cfn/tracks/short-a.json --pilot pid1 --time-limit 2 \
    --frame-stride 30 --perturbed 0 --out "$work/$name.ds" --calib-out "$work/$name-calib.ds" \
    --log-dir "$work/log-$name" "$@" > /dev/null
}
record default
record red --camera-input red
record luma --camera-input luma
cmp -s "$work/default.ds" "$work/red.ds" || fail "the default recording is not the red one"
if cmp -s "$work/red.ds" "$work/luma.ds"; then fail "--camera-input luma recorded the red frames"; fi
if "$cfn" end2end record --camera-input blue --out "$work/x.ds" > /dev/null 2> "$work/err"; then
  fail "--camera-input blue was accepted"
fi
grep -q "blue" "$work/err" || { cat "$work/err" >&2; fail "the refusal does not name the channel"; }
echo "end2end_camera_test: passed"
