#!/usr/bin/env bash
# The perception network's training recipe (docs/training.md, "The shipped perception network"):
# record the pilots' clean flights with perturbed views and train on them (the epoch with the
# lowest validation loss is kept). Then DAgger rounds: fly the pilots on the network's own
# waypoints, record what that vehicle sees (labels stay ground truth, frames only inside the
# corridor), retrain on everything so far for EPOCHS epochs and keep the last one (the last
# epoch flew best on the training tracks; the validation loss on the clean views chose the
# first, which flew worse), repeat. Then the round on the generated tracks (host_sim/tracks/
# gen-train): their clean flights with perturbed views and the network's own flights there,
# retrained on everything for GEN_EPOCHS epochs, the last kept (chosen by flights on the
# held-out gen-val tracks, docs/training.md). Last, the seeds' mean: the pilots flown on that
# network's waypoints on the training and the generated tracks, then MEAN_SEEDS fine-tunes of
# one epoch each from it on the pilots' clean flights and these, one per seed, and the uniform
# mean of their weights (`cfn average`, chosen by flights on the held-out tracks,
# docs/training.md "The four seeds' mean"). Those fine-tunes train on an L2 loss weighted
# towards the near waypoints (MEAN_LOSS_WEIGHTS, docs/training.md "The loss weighted towards
# the near waypoints"). Then, with DEBIAS=1, the output layer's mean
# signed error on the validation frames (gen-val) is removed (`cfn debias`, docs/training.md
# "The mean without its offset"). The shipped network is the defaults' output: red frames, one
# DAgger round, one generated-tracks round, the mean of four seeds on the weighted loss, without
# its offset.
#
# Usage: tools/train_perception.sh CFN DATA OUT_MODEL OUT_CALIB
#   env: EPOCHS0 (first training), ROUNDS (DAgger rounds), EPOCHS (per round), GEN_EPOCHS
#        (the generated-tracks round; 0 skips it), MEAN_SEEDS (the seeds' mean; 0 skips it,
#        1 keeps seed 1's epoch alone), DEBIAS (1: remove the offset on gen-val, the
#        default; 0: keep it), MEAN_LOSS_WEIGHTS (the seeds' five per-waypoint loss
#        weights, wp1 first; empty: the plain L2), DROPOUT, CAMERA_INPUT (the frame's channel
#        the network sees: luma | red), CAMERA_SUPERSAMPLE (the camera's internal resolution
#        factor, 3 = the shipped network's, the default; docs/performance.md), PHYSICS (the
#        flights' physics step, `--physics`: rk2-1ms, the default here, with which the shipped
#        network's recordings were flown, or rk3-2ms, the races' default since 2026-12-25;
#        docs/physics.md),
#        WAYPOINT_FILTER (the own flights' waypoint filter gain, 0 = off, the default).
# Every step is seeded; the files of one machine and build are the same on every run.
set -euo pipefail
cfn=$1 data=$2 model=$3 calib=$4
EPOCHS0=${EPOCHS0:-8} ROUNDS=${ROUNDS:-1} EPOCHS=${EPOCHS:-3} GEN_EPOCHS=${GEN_EPOCHS:-2} MEAN_SEEDS=${MEAN_SEEDS:-4}
DEBIAS=${DEBIAS:-1} DROPOUT=${DROPOUT:-0.1}
# w_i proportional to 1 / e_i^2, e_i the generated round's network's mean error on gen-val's
# frames for waypoint i, scaled to a mean of 1.
MEAN_LOSS_WEIGHTS=${MEAN_LOSS_WEIGHTS-2.11,1.23,0.79,0.53,0.34}
CAMERA_INPUT=${CAMERA_INPUT:-red}
CAMERA_SUPERSAMPLE=${CAMERA_SUPERSAMPLE:-3}
# The shipped network's recordings were flown on rk2-1ms, the races' step until 2026-12-25
# (docs/results.md, "The races' physics step since 2026-12-25"): the recipe keeps it so that it
# gives that network's bytes. The poses of its frames differ from rk3-2ms's by under a millimetre.
PHYSICS=${PHYSICS:-rk2-1ms}
mkdir -p "$data" "$(dirname "$model")"

# The pilots' clean flights with perturbed views on TRACKS, into OUT (more dataset flags after).
clean_flights() {
  local tracks=$1 out=$2 log=$3; shift 3
  "$cfn" dataset --tracks "$tracks" --pilot pid1,pid2 --conditions grass \
    --frame-stride 4 --perturbed-views 2 --camera-input "$CAMERA_INPUT" --camera-supersample "$CAMERA_SUPERSAMPLE" \
    --physics "$PHYSICS" --out "$out" "$@" --log-dir "$log"
}
# The pilots flown on the current network's waypoints on TRACKS (labels stay ground truth,
# frames only inside the corridor), into OUT; the network's run-time weights go to BLOB.
# WAYPOINT_FILTER: the firmware's waypoint filter in these flights. 0 (off) is how the shipped
# network's rounds were flown (the filter came after it, docs/training.md).
WAYPOINT_FILTER=${WAYPOINT_FILTER:-0}
own_flights() {
  local tracks=$1 blob=$2 out=$3 log=$4
  "$cfn" export --net perception --model "$model" --calib "$calib" --blob-out "$blob" --blob-only
  "$cfn" dataset --tracks "$tracks" --pilot pid1,pid2 --conditions grass --frame-stride 3 \
    --perception --perception-model "$blob" --frames-on-track --camera-input "$CAMERA_INPUT" \
    --camera-supersample "$CAMERA_SUPERSAMPLE" --physics "$PHYSICS" --waypoint-filter "$WAYPOINT_FILTER" --out "$out" --log-dir "$log"
}
# Fine-tunes the current network on SETS for EPOCHS epochs, keeping the last, into OUT (the
# current network's file unless given; more train flags after).
retrain() {
  local sets=$1 epochs=$2 out=$model
  shift 2
  if (($# > 0)); then out=$1; shift; fi
  "$cfn" train --net perception --data "$sets" --val-data "$data/grass-val.ds" --init "$model" \
    --dropout "$DROPOUT" --epochs "$epochs" --batch 32 --keep-last --out "$out" "$@"
}

clean_flights host_sim/tracks/train "$data/grass-train.ds" out/dataset-train --calib-out "$calib"
# The validation set: PID1's clean flights on the held-out generated tracks (gen-val). Never
# the test tracks: the first training keeps its best-validation epoch, so this set chooses.
"$cfn" dataset --tracks host_sim/tracks/gen-val --pilot pid1 --conditions grass --frame-stride 6 \
  --camera-input "$CAMERA_INPUT" --camera-supersample "$CAMERA_SUPERSAMPLE" --physics "$PHYSICS" --out "$data/grass-val.ds" \
  --log-dir out/dataset-val
train_sets="$data/grass-train.ds"
"$cfn" train --net perception --data "$train_sets" --val-data "$data/grass-val.ds" \
  --dropout "$DROPOUT" --epochs "$EPOCHS0" --batch 32 --out "$model"
for ((r = 0; r < ROUNDS; r++)); do
  own_flights host_sim/tracks/train "$data/perception-round$r.qmodel" "$data/dagger$r.ds" "out/dagger$r"
  train_sets="$train_sets,$data/dagger$r.ds"
  retrain "$train_sets" "$EPOCHS"
done
if ((GEN_EPOCHS > 0)); then
  clean_flights host_sim/tracks/gen-train "$data/gen-train.ds" out/dataset-gen-train
  own_flights host_sim/tracks/gen-train "$data/perception-gen.qmodel" "$data/gen-dagger.ds" out/dagger-gen
  retrain "$train_sets,$data/gen-train.ds,$data/gen-dagger.ds" "$GEN_EPOCHS"
fi
if ((MEAN_SEEDS > 0)); then
  (( GEN_EPOCHS > 0 )) || { echo "train_perception.sh: MEAN_SEEDS needs the generated-tracks round (GEN_EPOCHS > 0); with GEN_EPOCHS=0 set MEAN_SEEDS=0" >&2; exit 2; }
  own_flights host_sim/tracks/train,host_sim/tracks/gen-train "$data/perception-mean.qmodel" "$data/mean-dagger.ds" out/dagger-mean
  weights=()
  [[ -z $MEAN_LOSS_WEIGHTS ]] || weights=(--loss-weights "$MEAN_LOSS_WEIGHTS")
  seeds=()
  for ((s = 1; s <= MEAN_SEEDS; s++)); do
    retrain "$data/grass-train.ds,$data/gen-train.ds,$data/mean-dagger.ds" 1 "$data/mean-seed$s.cfnm" --seed "$s" "${weights[@]}"
    seeds+=("$data/mean-seed$s.cfnm")
  done
  if ((MEAN_SEEDS == 1)); then cp "${seeds[0]}" "$model"
  else "$cfn" average --net perception --models "$(IFS=,; echo "${seeds[*]}")" --out "$model"; fi
fi
if ((DEBIAS)); then
  "$cfn" debias --model "$model" --data "$data/grass-val.ds" --out "$model"
fi
