# Sourced by the cfn command tests: `source test_setup.sh NAME CFN SOURCE_DIR` sets $cfn, works
# in the source tree, gives a scratch folder $dir removed at exit, fail() that names the test, and
# refused() for the options a command must refuse.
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
