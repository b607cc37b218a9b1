#!/bin/bash
# The C arrays in firmware/weights are the export of the committed model files: `cfn export` of
# firmware/weights/trained/perception.cfnm with its calibration frames, and of
# firmware/weights/models/cfn.cfnm with its calibration inputs, writes them byte for byte. A
# model file, a calibration file or the arrays changed alone (or a weights file written over)
# fails here, naming the file.
# Usage: shipped_weights_test.sh CFN SOURCE_DIR
set -u
source "$(dirname "$0")/test_setup.sh" shipped-weights "$1" "$2"
export_into() {  # export_into NET MODEL CALIB: cfn export into $dir/NET
  mkdir -p "$dir/$1"
  out=$("$cfn" export --net "$1" --model "$2" --calib "$3" --out "$dir/$1" 2>&1) || fail "cfn export --net $1: $out"
}
export_into perception firmware/weights/trained/perception.cfnm firmware/weights/trained/perception_calib.frames
export_into cfn firmware/weights/models/cfn.cfnm firmware/weights/models/cfn_calib.txt
for f in perception/perception_weights.h perception/perception_weights.cpp cfn/cfn_weights.h cfn/cfn_weights.cpp; do
  cmp -s "$dir/$f" "firmware/weights/$(basename "$f")" ||
    fail "firmware/weights/$(basename "$f") is not the export of the committed model and calibration files (make train's export line; docs/training.md)"
done
echo "shipped weights: ok"
