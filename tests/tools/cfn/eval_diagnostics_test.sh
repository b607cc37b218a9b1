#!/bin/bash
# cfn eval's diagnostics of a pilot's tolerance to waypoint error: --waypoint-noise (with
# --waypoint-gain, --waypoint-offset) distorts the ground-truth waypoints, seeded and in the
# grid's fingerprint; --truth-when flies chosen frames of a perception flight on ground truth
# and counts them in the flight log; `cfn eval attempts` reads the gate attempts back from the
# flight logs; --physics chooses the physics step (also of race, dataset and learn); wrong
# values and wrong combinations are refused by name.
# Usage: eval_diagnostics_test.sh <cfn> <source dir>
set -uo pipefail
source "$(dirname "$0")/test_setup.sh" eval_diagnostics_test "$1" "$2"

track=tests/tools/cfn/tracks/short-a.json
ev() { "$cfn" eval --tracks $track --policy pid1 "$@"; }
refused ev "cannot be combined with --perception" --perception --waypoint-noise 0.2 --out "$dir/x"
refused ev "cannot be combined with --perception" --perception --waypoint-offset 0,0,-0.2 --out "$dir/x"
refused ev "--waypoint-noise" --waypoint-noise -1 --out "$dir/x"
refused ev "--waypoint-gain" --waypoint-gain 1,2 --out "$dir/x"
refused ev "it needs --perception" --truth-when out-of-view --out "$dir/x"
refused ev "random:P needs a share P in [0, 1]" --perception --truth-when random:1.5 --out "$dir/x"
refused ev "expected never, out-of-view, out-of-view:N" --perception --truth-when out-of-view:7 --out "$dir/x"
refused ev "after-reset:S needs a time S > 0" --perception --truth-when after-reset:0 --out "$dir/x"
refused ev "after-reset:S needs a time S > 0" --perception --truth-when after-reset:1s --out "$dir/x"

steps() { grep -v '^#' "$dir/$1/short-a-pid1.csv"; }
grid() { grep '^# grid' "$dir/$1/cells.tsv"; }
ev --out "$dir/plain" > /dev/null || fail "eval without noise failed"
mkdir -p "$dir/broken" && cp "$dir/plain/cells.tsv" "$dir/broken/" && printf 'time_s,x_m\n0,1\n' > "$dir/broken/short-a-pid1.csv"
ev --out "$dir/noisy" --waypoint-noise 0.3 --waypoint-noise-time 1 > /dev/null || fail "eval noisy failed"
ev --out "$dir/noisy2" --waypoint-noise 0.3 --waypoint-noise-time 1 > /dev/null || fail "eval noisy2 failed"
ev --out "$dir/gain" --waypoint-gain 1,0.8,1 > /dev/null || fail "eval gain failed"
[ "$(grid plain)" != "$(grid noisy)" ] || fail "the noise is not in the grid's fingerprint"
[ "$(grid gain)" != "$(grid plain)" ] && [ "$(grid gain)" != "$(grid noisy)" ] || fail "the gain is not in the grid's fingerprint"
cmp -s <(steps plain) <(steps noisy) && fail "--waypoint-noise did not change the flight"
cmp -s <(steps plain) <(steps gain) && fail "--waypoint-gain did not change the flight"
cmp -s <(steps noisy) <(steps noisy2) || fail "the same noise flown twice gave two flights"

# cfn eval attempts: PID2 on the hairpin misses gates and restarts; its attempts' passes, of
# every kind, add up to the cell's gates passed, and every attempt is a gate of the race.
"$cfn" eval --tracks host_sim/tracks/train/train-04-hairpin.json --policy pid2 --out "$dir/hairpin" > /dev/null ||
  fail "eval on the hairpin failed"
"$cfn" eval attempts "$dir/hairpin" --markdown "$dir/attempts.md" > "$dir/attempts.txt" || fail "eval attempts failed"
cmp -s "$dir/attempts.txt" "$dir/attempts.md" || fail "eval attempts: --markdown differs from the printed table"
row=$(grep '^| pid2 | train | 1 |' "$dir/attempts.txt") || fail "eval attempts: no pid2 row: $(cat "$dir/attempts.txt")"
printf '%s\n' "$row" | awk -F'|' '{split($7, r, ", "); t = 0; for (i = 5; i <= 7; ++i) {split($i, v, ", "); t += v[1]}
  exit !(r[1] > 0 && t == 12)}' || fail "eval attempts: expected restarts and 12 attempts in all (the hairpin's gates): $row"
passed=$(printf '%s\n' "$row" | awk -F'|' '{t = 0; for (i = 5; i <= 7; ++i) {split($i, v, ", "); t += v[1] * v[2] / 100}
  printf "%.0f", t}')
cells=$(awk -F'\t' '!/^#/ && $1 != "job" {print $7}' "$dir/hairpin/cells.tsv")
[ "$passed" = "$cells" ] || fail "eval attempts: $passed gates passed in the attempts, $cells in the cells ($row)"
refused "$cfn" "no 'event' column" eval attempts "$dir/broken"
ev --out "$dir/truth" --perception --truth-when random:0.5 > /dev/null || fail "eval truth failed"
line=$(tail -n 1 "$dir/truth/short-a-pid1.csv")
read -r k n < <(printf '%s\n' "$line" | awk '/^# truth frames: [0-9]+ of [0-9]+ camera frames$/ {print $4, $6}')
[ -n "${n:-}" ] || fail "the flight log does not end with the truth-frame count (got: $line)"
awk -v k="$k" -v n="$n" 'BEGIN {exit !(n > 100 && k > 0.35 * n && k < 0.65 * n)}' ||
  fail "random:0.5 flew $k of $n frames on ground truth"
# perception-error --detail's bearing bins: each waypoint's four shares sum to 100 %; PID1 points
# at waypoint 1, so most of its frames see it within 5 degrees, and waypoint 5 less often so.
oval_dataset 6 30
P=firmware/weights/trained
"$cfn" perception-error --model $P/perception.cfnm --calib $P/perception_calib.frames --data "$dir/a.ds" --detail \
  > "$dir/detail.txt" || fail "perception-error --detail failed"
awk -F'|' '/by \|bearing\|/ {on = 1; next} on && /^  wp[1-5] \|/ {
    t = 0; for (i = 2; i <= 5; ++i) {split($i, v, " "); t += v[1]; if (i == 2) first[NR] = v[1]}
    if (t < 99.8 || t > 100.2) {print "shares of " $1 " sum to " t; bad = 1}
    f[++w] = first[NR]}
  END {if (w != 5) {print "expected 5 waypoint lines, got " w; exit 1}
       if (!(f[1] > 50 && f[5] < f[1])) {print "wp1 within 5 deg in " f[1] " %, wp5 in " f[5] " %"; exit 1}
       exit bad}' "$dir/detail.txt" || fail "the bearing bins of --detail: $(grep -A5 'by |bearing|' "$dir/detail.txt")"
# --arch: the trainer's other perception architecture, whose file the firmware's tools refuse
# (by its network's name or its shape); --host-perception flies it in float on the host, in the fingerprint.
"$cfn" train --net perception --arch wide-trunk --data "$dir/a.ds" --val-fraction 0.2 --epochs 1 --out "$dir/wide.cfnm" \
  > "$dir/wide.log" 2>&1 || fail "train --arch wide-trunk: $(cat "$dir/wide.log")"
refused "$cfn" "shape mismatch" export --net perception --model "$dir/wide.cfnm" --calib $P/perception_calib.frames \
  --blob-out "$dir/wide.qmodel" --blob-only
refused "$cfn" "name mismatch" perception-error --model "$dir/wide.cfnm" --calib $P/perception_calib.frames --data "$dir/a.ds"
refused "$cfn" "no int8 rows" perception-error --arch wide-trunk --model "$dir/wide.cfnm" --calib $P/perception_calib.frames \
  --data "$dir/a.ds"
"$cfn" perception-error --arch wide-trunk --model "$dir/wide.cfnm" --data "$dir/a.ds" > "$dir/wide-error.txt" ||
  fail "perception-error --arch wide-trunk failed"
grep -q '^| a | [0-9]* | float |' "$dir/wide-error.txt" && ! grep -q int8 "$dir/wide-error.txt" ||
  fail "perception-error --arch wide-trunk: expected a float row and no int8 row: $(cat "$dir/wide-error.txt")"
"$cfn" debias --arch wide-trunk --model "$dir/wide.cfnm" --data "$dir/a.ds" --out "$dir/wide-db.cfnm" > /dev/null ||
  fail "debias --arch wide-trunk failed"
"$cfn" perception-error --arch wide-trunk --model "$dir/wide-db.cfnm" --data "$dir/a.ds" --detail |
  awk -F'|' '!/bearing/ && /^  wp1 \|/ {split($2, v, " "); exit !(v[1] + 0 == 0 && v[2] + 0 == 0 && v[3] + 0 == 0)}' ||
  fail "debias --arch wide-trunk: wp1's mean signed error on its own frames is not 0"
refused "$cfn" "name mismatch" debias --model "$dir/wide.cfnm" --data "$dir/a.ds" --out "$dir/x.cfnm"
refused ev "cannot be combined with --perception" --perception --host-perception "$dir/wide.cfnm" \
  --host-perception-arch wide-trunk --out "$dir/x"
refused ev "belongs to --host-perception" --host-perception-arch wide-trunk --out "$dir/x"
refused ev "expected spec, wide-trunk or attitude" --host-perception "$dir/wide.cfnm" --host-perception-arch resnet --out "$dir/x"
refused ev "name mismatch" --host-perception "$dir/wide.cfnm" --out "$dir/x"
ev --out "$dir/host" --host-perception "$dir/wide.cfnm" --host-perception-arch wide-trunk > /dev/null ||
  fail "eval --host-perception failed"
[ "$(grid host)" != "$(grid plain)" ] || fail "--host-perception is not in the grid's fingerprint"
cmp -s <(steps plain) <(steps host) && fail "--host-perception did not change the flight"
# --arch attitude: its data are the same recording with the attitude's 3 bytes after each frame
# (cfn dataset --attitude-input); it trains, measures and flies on them and refuses plain frames.
"$cfn" dataset --tracks host_sim/tracks/test/test-01-oval.json --pilot pid1 --conditions grass --frame-stride 6 \
  --time-limit 30 --attitude-input --out "$dir/att.ds" --log-dir "$dir/log-att" > "$dir/att-dataset.log" 2>&1 ||
  fail "dataset --attitude-input: $(cat "$dir/att-dataset.log")"
grep -q "wrote $dir/att.ds ([0-9]* perception samples: 3075 inputs" "$dir/att-dataset.log" ||
  fail "dataset --attitude-input: expected 3075 inputs a sample: $(tail -n 1 "$dir/att-dataset.log")"
[ $(( $(stat -c %s "$dir/att.ds") - $(stat -c %s "$dir/a.ds") )) = $(( 3 * $(grep -o '([0-9]* perception' "$dir/att-dataset.log" | tr -dc 0-9) )) ] ||
  fail "dataset --attitude-input: not 3 more bytes a sample than the same recording without it"
refused "$cfn" "--attitude-input records the attitude architecture's inputs" dataset --tracks $track --pilot pid1 \
  --attitude-input --calib-out "$dir/x.frames" --out "$dir/x.ds" --log-dir "$dir/log-x"
"$cfn" train --net perception --arch attitude --data "$dir/att.ds" --val-fraction 0.2 --epochs 1 --out "$dir/att.cfnm" \
  > "$dir/att.log" 2>&1 || fail "train --arch attitude: $(cat "$dir/att.log")"
refused "$cfn" "the perception network takes 3075" train --net perception --arch attitude --data "$dir/a.ds" --epochs 1 \
  --out "$dir/x.cfnm"
refused "$cfn" "with 3 side inputs" perception-error --arch attitude --model "$dir/att.cfnm" --data "$dir/a.ds"
refused "$cfn" "name mismatch" perception-error --arch wide-trunk --model "$dir/att.cfnm" --data "$dir/att.ds"
"$cfn" perception-error --arch attitude --model "$dir/att.cfnm" --data "$dir/att.ds" > "$dir/att-error.txt" ||
  fail "perception-error --arch attitude failed"
grep -q '^| att | [0-9]* | float |' "$dir/att-error.txt" || fail "perception-error --arch attitude: $(cat "$dir/att-error.txt")"
"$cfn" debias --arch attitude --model "$dir/att.cfnm" --data "$dir/att.ds" --out "$dir/att-db.cfnm" > /dev/null ||
  fail "debias --arch attitude failed"
"$cfn" perception-error --arch attitude --model "$dir/att-db.cfnm" --data "$dir/att.ds" --detail |
  awk -F'|' '!/bearing/ && /^  wp1 \|/ {split($2, v, " "); exit !(v[1] + 0 == 0 && v[2] + 0 == 0 && v[3] + 0 == 0)}' ||
  fail "debias --arch attitude: wp1's mean signed error on its own frames is not 0"
ev --out "$dir/host-att" --host-perception "$dir/att.cfnm" --host-perception-arch attitude > /dev/null ||
  fail "eval --host-perception --host-perception-arch attitude failed"
[ "$(grid host-att)" != "$(grid host)" ] || fail "the attitude network's flight has the wide-trunk one's fingerprint"
# --camera-uptilt: the camera's tilt in the flight (dataset, eval) and in --detail's in-view
# shares; --record-camera-uptilt stores another camera's frames of the same flight. PID1 flies on
# ground truth, so its flight does not depend on the camera.
oval() { "$cfn" dataset --tracks host_sim/tracks/test/test-01-oval.json --pilot pid1 --conditions grass --frame-stride 6 \
  --perturbed-views 1 --time-limit 10 --log-dir "$dir/log-tilt" "$@" > "$dir/tilt-dataset.log" 2>&1 ||
  fail "dataset $*: $(cat "$dir/tilt-dataset.log")"; }
oval --out "$dir/t25.ds"; oval --record-camera-uptilt 25 --out "$dir/r25.ds"
oval --camera-uptilt 40 --out "$dir/t40.ds"; oval --record-camera-uptilt 40 --out "$dir/r40.ds"
cmp -s "$dir/t25.ds" "$dir/r25.ds" || fail "--record-camera-uptilt 25: not the plain recording byte for byte"
cmp -s "$dir/t40.ds" "$dir/r40.ds" || fail "--record-camera-uptilt 40: not the frames of a flight with --camera-uptilt 40"
cmp -s "$dir/t25.ds" "$dir/t40.ds" && fail "--camera-uptilt 40 did not change the frames"
refused "$cfn" "--camera-uptilt" dataset --tracks $track --pilot pid1 --camera-uptilt 90 --out "$dir/x.ds" --log-dir "$dir/log-x"
refused "$cfn" "--record-camera-uptilt" dataset --tracks $track --pilot pid1 --record-camera-uptilt -70 --out "$dir/x.ds" \
  --log-dir "$dir/log-x"
wp1_hidden() { "$cfn" perception-error --model $P/perception.cfnm --calib $P/perception_calib.frames --data "$dir/a.ds" \
  --detail "$@" | awk -F'|' '/outside the camera/ {on = 1; next} on && /^  wp1 \|/ {print $3 + 0; exit}'; }
h25=$(wp1_hidden) h70=$(wp1_hidden --camera-uptilt 70)
awk -v a="$h25" -v b="$h70" 'BEGIN {exit !(a != "" && b > a + 50)}' ||
  fail "--detail --camera-uptilt 70: PID1's waypoint 1 outside the image in $h70 % of its frames, $h25 % at 25 degrees"
ev --out "$dir/p25" --perception > /dev/null && ev --out "$dir/p25b" --perception --camera-uptilt 25 > /dev/null &&
  ev --out "$dir/p40" --perception --camera-uptilt 40 > /dev/null || fail "eval --perception --camera-uptilt failed"
[ "$(grid p25)" = "$(grid p25b)" ] || fail "--camera-uptilt 25 (the default) changed the grid's fingerprint"
[ "$(grid p40)" != "$(grid p25)" ] || fail "--camera-uptilt is not in the grid's fingerprint"
cmp -s <(steps p25) <(steps p40) && fail "--camera-uptilt 40 did not change the perception flight"
# --physics: the race's physics step, on every command that flies (eval, race, dataset, learn).
# The default's name changes nothing; rk2-1ms (the step before it) changes the flight and the
# grid's fingerprint, and race flies what eval flies.
refused ev "expected rk3-2ms (the default) or rk2-1ms" --physics rk4 --out "$dir/x"
ev --out "$dir/rk3" --physics rk3-2ms > /dev/null && ev --out "$dir/rk2" --physics rk2-1ms > /dev/null ||
  fail "eval --physics failed"
cmp -s <(steps plain) <(steps rk3) || fail "--physics rk3-2ms (the default) changed the flight"
[ "$(grid rk3)" = "$(grid plain)" ] || fail "--physics rk3-2ms (the default) changed the grid's fingerprint"
[ "$(grid rk2)" != "$(grid plain)" ] || fail "--physics is not in the grid's fingerprint"
cmp -s <(steps plain) <(steps rk2) && fail "--physics rk2-1ms did not change the flight"
"$cfn" race --track $track --pilot pid1 --physics rk2-1ms --out "$dir/race-rk2" > /dev/null || fail "race --physics failed"
cmp -s <(grep -v '^#' "$dir/race-rk2/short-a-pid1.csv") <(steps rk2) || fail "race --physics rk2-1ms: not eval's flight"
short_ds() { "$cfn" dataset --tracks $track --pilot pid1 --conditions grass --frame-stride 6 --time-limit 5 \
  --log-dir "$dir/log-phys" "$@" > /dev/null 2>&1 || fail "dataset $*"; }
short_ds --out "$dir/rk3.ds"; short_ds --physics rk2-1ms --out "$dir/rk2.ds"
cmp -s "$dir/rk2.ds" "$dir/rk3.ds" && fail "dataset --physics rk2-1ms recorded the default's flight"
short_learn() { "$cfn" learn --tracks $track --episodes 2 --explore-episodes 1 --explore-time 2 --episode-time-limit 5 \
  "$@" > /dev/null 2>&1 || fail "learn $*"; }
short_learn --out "$dir/rk3.cfnm"; short_learn --physics rk2-1ms --out "$dir/rk2.cfnm"
cmp -s "$dir/rk2.cfnm" "$dir/rk3.cfnm" && fail "learn --physics rk2-1ms learned from the default's flights"
# --camera-supersample: the camera's internal resolution, on eval and race. The default's value
# changes nothing; 2 draws other pixels, so a perception flight changes, and race flies what eval
# flies. Out of range is refused.
refused ev "--camera-supersample" --camera-supersample 0 --out "$dir/x"
refused ev "--camera-supersample" --camera-supersample 9 --out "$dir/x"
pe() { ev --perception "$@" > /dev/null || fail "eval --perception $*"; }
pe --out "$dir/ss-default"; pe --camera-supersample 3 --out "$dir/ss3"; pe --camera-supersample 2 --out "$dir/ss2"
cmp -s <(steps ss-default) <(steps ss3) || fail "--camera-supersample 3 (the default) changed the flight"
cmp -s <(steps ss-default) <(steps ss2) && fail "--camera-supersample 2 did not change the perception flight"
"$cfn" race --track $track --pilot pid1 --perception --camera-supersample 2 --out "$dir/race-ss2" \
  > /dev/null 2>&1
cmp -s <(grep -v '^#' "$dir/race-ss2/short-a-pid1.csv") <(steps ss2) || fail "race --camera-supersample 2: not eval's flight"
# A dataset at 2x: the same flight (pid1 on ground truth), other pixels, in the frames and in the
# perturbed views rendered beside them.
short_ds --camera-supersample 3 --out "$dir/ss3.ds"
cmp -s "$dir/rk3.ds" "$dir/ss3.ds" || fail "dataset --camera-supersample 3 (the default) changed the frames"
short_ds --camera-supersample 2 --perturbed-views 1 --out "$dir/ss2v.ds"
short_ds --perturbed-views 1 --out "$dir/ss3v.ds"
cmp -s "$dir/ss3v.ds" "$dir/ss2v.ds" && fail "dataset --camera-supersample 2 recorded the default's frames"
echo "eval_diagnostics_test: passed (random:0.5 flew $k of $n frames on ground truth)"
