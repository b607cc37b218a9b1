#!/bin/bash
# cfn dataset --pid2-gains: pilot pid2 flies the gain file's gains (here the 8 m/s PID2 of
# host_sim/pilots), not the firmware's; a file that restates the firmware's gains flies the
# firmware's flight step for step; a broken file is refused by name.
# Usage: dataset_pilot_gains_test.sh <cfn> <source dir>
set -euo pipefail
source "$(dirname "$0")/test_setup.sh" dataset_pilot_gains_test "$1" "$2"

track=tests/tools/cfn/tracks/short-a.json
record() {  # record NAME [options...]: a 5 s pid2 recording, flight log in $dir/NAME
  local name=$1; shift
  "$cfn" dataset --tracks $track --pilot pid2 --conditions grass --time-limit 5 --out "$dir/$name.ds" \
    --log-dir "$dir/$name" "$@" > /dev/null
}
record firmware
record slow --pid2-gains host_sim/pilots/pid2-8.gains
printf '# the firmware PID2 cruise speed, restated\ncruise_speed_m_s 12\n' > "$dir/same.gains"
record same --pid2-gains "$dir/same.gains"
steps() { grep -v '^#' "$1"; }
log() { echo "$dir/$1/short-a-pid2-grass.csv"; }
max_speed() { steps "$1" | awk -F, 'NR > 1 && $12 > m {m = $12} END {printf "%.2f", m}'; }
fast=$(max_speed "$(log firmware)") slow=$(max_speed "$(log slow)")
awk -v f="$fast" -v s="$slow" 'BEGIN {exit !(f > 12 && s < 10)}' ||
  fail "top speeds $fast m/s (firmware PID2) and $slow m/s (--pid2-gains pid2-8.gains): expected above 12 and below 10"
cmp -s <(steps "$(log firmware)") <(steps "$(log same)") || fail "a gain file with the firmware's gains changed the flight"
printf 'cruise_speed_m_s fast\n' > "$dir/broken.gains"
if record broken --pid2-gains "$dir/broken.gains" 2> "$dir/err"; then fail "a broken gain file was accepted"; fi
grep -q "broken.gains" "$dir/err" || { cat "$dir/err" >&2; fail "the error does not name the gain file"; }
echo "dataset_pilot_gains_test: passed (top speed $fast m/s, $slow m/s with pid2-8.gains)"
