# Sourced by the cfn command tests: `source test_setup.sh NAME CFN SOURCE_DIR` sets $cfn, works
# in the source tree, gives a scratch folder $dir removed at exit, fail() that names the test,
# refused() for the options a command must refuse, and oval_dataset for a small dataset.
cfn="$2"
cd "$3" || exit 1
dir=$(mktemp -d "/tmp/cfn-$1.XXXXXX")
trap 'rm -rf "$dir"' EXIT
fail() { echo "$(basename "$0" .sh): FAILED: $*" >&2; exit 1; }
# refused RUN WHAT ARGS...: `RUN ARGS...` (a command or a function of the test) exits non-zero
# with WHAT (a fixed string) in its output, and writes no model file (.cfnm) into $dir.
refused() {
  local run=$1 what=$2; shift 2
  local before out
  before=$(ls "$dir"/*.cfnm 2>/dev/null)
  if out=$("$run" "$@" 2>&1); then fail "$*: accepted"; fi
  printf '%s' "$out" | grep -qF -- "$what" || fail "$*: expected '$what', got: $out"
  [ "$(ls "$dir"/*.cfnm 2>/dev/null)" = "$before" ] || fail "$*: a model file was written"
}
# oval_dataset STRIDE SECONDS: PID1's first SECONDS on test-01-oval, every STRIDE-th frame, into
# $dir/a.ds (flight logs in $dir/log).
oval_dataset() {
  "$cfn" dataset --tracks host_sim/tracks/test/test-01-oval.json --pilot pid1 --conditions grass --frame-stride "$1" \
    --time-limit "$2" --out "$dir/a.ds" --log-dir "$dir/log" > "$dir/dataset.log" 2>&1 || fail "dataset: $(cat "$dir/dataset.log")"
}
