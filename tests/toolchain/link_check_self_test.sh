#!/usr/bin/env bash
# Self-test of link_check.sh: it must accept a clean integer object and reject the deliberately
# bad objects, naming each forbidden symbol and the FPU code. The standing proof that the link
# check can fail.
# Usage: link_check_self_test.sh LINK_CHECK CLEAN_LIB BAD_FLOAT_NEW_LIB BAD_FPU_LIB [TOOL OPTIONS...]
set -u -o pipefail
link_check="$1" clean="$2" bad_float_new="$3" bad_fpu="$4"
shift 4
failures=0

expect() {  # expect DESCRIPTION EXPECTED_STATUS "PATTERN..." -- FILES...
  local description="$1" expected_status="$2"
  shift 2
  local patterns=()
  while [[ "$1" != "--" ]]; do patterns+=("$1"); shift; done
  shift
  local output status
  output=$(bash "$link_check" "$@" 2>&1)
  status=$?
  echo "--- $description (exit $status) ---"
  echo "$output"
  if [[ $status -ne $expected_status ]]; then
    echo "SELF-TEST FAILURE: $description: exit status $status, expected $expected_status"
    failures=$((failures + 1))
  fi
  for pattern in "${patterns[@]+"${patterns[@]}"}"; do
    if ! grep -qE -- "$pattern" <<<"$output"; then
      echo "SELF-TEST FAILURE: $description: output lacks /$pattern/"
      failures=$((failures + 1))
    fi
  done
}

expect "clean integer object is accepted" 0 "link_check: OK" -- "$@" "$clean"
expect "float multiply and new are rejected" 1 \
  "link_check_bad_float_new.* references __aeabi_fmul" \
  "link_check_bad_float_new.* references _Znwj" "link_check: FAILED" -- "$@" "$bad_float_new"
expect "FPU instructions are rejected" 1 \
  "FPU instructions:" "link_check_bad_fpu.*FPU instruction\\(s\\), first: vmul" -- "$@" "$bad_fpu"
expect "a missing input is an error, not a pass" 2 "does not exist" -- "$@" "$clean.missing"

if [[ $failures -ne 0 ]]; then
  echo "link_check self-test: $failures failure(s)"
  exit 1
fi
echo "link_check self-test: all cases behaved"
