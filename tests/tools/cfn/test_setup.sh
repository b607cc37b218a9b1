# Sourced by the cfn command tests: `source test_setup.sh NAME CFN SOURCE_DIR` sets $cfn, works
# in the source tree, gives a scratch folder $dir removed at exit, and fail() that names the test.
cfn="$2"
cd "$3" || exit 1
dir=$(mktemp -d "/tmp/cfn-$1.XXXXXX")
trap 'rm -rf "$dir"' EXIT
fail() { echo "$(basename "$0" .sh): FAILED: $*" >&2; exit 1; }
