#!/bin/bash
# tools/analysis/pair_seed_groups.awk: two seed groups from two tables paired seed by seed (mean,
# sd, paired t, ahead · tied · behind, resets), and the errors it names.
# Usage: pair_seed_groups_test.sh SOURCE_DIR
set -u
awk_file="$1/tools/analysis/pair_seed_groups.awk"
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

# Two tables as cfn eval merge --seed-groups writes them (only the rows the tool reads matter).
cat > "$dir/a.md" <<'T'
| seed group | seeds | average score per seed | mean score | sd | min | max | mean time (s) | resets per seed | mean resets |
|---|---|---|---|---|---|---|---|---|---|
| cfn-x | 1, 2, 3 | 90.0, 80.0, 70.5 % | 80.2 % | 9.8 | 70.5 % | 90.0 % | 100.00 | 5, 10, 20 | 11.7 |
| cfn-odd | 1, 2 | 90.0, 80.0 % | 85.0 % | 7.1 | 80.0 % | 90.0 % | 100.00 | 5, 10 | 7.5 |
T
cat > "$dir/b.md" <<'T'
| seed group | seeds | average score per seed | mean score | sd | min | max | mean time (s) | resets per seed | mean resets |
|---|---|---|---|---|---|---|---|---|---|
| cfn-y | 1, 2, 3 | 88.0, 80.0, 66.5 % | 78.2 % | 10.9 | 66.5 % | 88.0 % | 101.00 | 7, 10, 14 | 10.3 |
T

out=$(awk -v pairs=cfn-x:cfn-y -f "$awk_file" "$dir/a.md" "$dir/b.md") || fail "a good pair failed"
# x - y per seed: +2.0, 0.0, +4.0; mean 2.0, sd 2.0, t = 2 / (2 / sqrt 3) = 1.73; resets -2, 0, +6.
row=$(printf '%s\n' "$out" | grep '^| cfn-x − cfn-y ')
[ "$row" = "| cfn-x − cfn-y | 1, 2, 3 | +2.0, +0.0, +4.0 | +2.0 | 2.0 | 1.73 | 2 · 1 · 0 | -2, +0, +6 | +1.3 |" ] ||
  fail "paired row: $row"
printf '%s\n' "$out" | head -1 | grep -q '^| paired across grids: A − B |' || fail "no header: $out"

expect_error() {  # expect_error WHAT PAIRS FILES...: exit 1 and WHAT on stderr
  local what="$1" pairs="$2"; shift 2
  local err
  if err=$(awk -v pairs="$pairs" -f "$awk_file" "$@" 2>&1 >/dev/null); then fail "pairs=$pairs: no error"; fi
  printf '%s' "$err" | grep -q "$what" || fail "pairs=$pairs: expected '$what', got '$err'"
}
expect_error "no table has seed group cfn-z" cfn-x:cfn-z "$dir/a.md" "$dir/b.md"
expect_error "cfn-x has seeds 1, 2, 3, cfn-odd has 1, 2" cfn-x:cfn-odd "$dir/a.md"
expect_error "seed group cfn-x is in two tables" cfn-x:cfn-y "$dir/a.md" "$dir/a.md"
expect_error "is not A:B" cfn-x "$dir/a.md"
echo "pair_seed_groups: ok"
