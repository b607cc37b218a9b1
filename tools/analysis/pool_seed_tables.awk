# Pools the seed groups and seed pairs of several `cfn eval ... --seed-groups --seed-pair A:B`
# tables (e.g. seeds 1-5 and seeds 6-10 flown as two grids) into one row per group and pair:
#   | name | seeds | mean | sd | t (pairs) | ahead · tied · behind (pairs) |
# plus the same for the resets ("<name>-resets"). Scores in %, differences in points; sd is the
# sample sd, t = mean / (sd / sqrt(n)) of the paired differences.
# Usage: awk -f tools/analysis/pool_seed_tables.awk DIR1/table.md DIR2/table.md | sort
BEGIN { FS = "|" }
function add(list, key,   n, parts, i, x) {
  n = split(list, parts, ",")
  for (i = 1; i <= n; ++i) { x = parts[i]; gsub(/[ %+]/, "", x); vals[key, ++count[key]] = x + 0 }
}
$2 ~ /^ cfn-[a-z0-9-]+ $/ && $3 ~ /^ [0-9]+(, [0-9]+)+ $/ { g = $2; gsub(/ /, "", g); add($4, g); add($10, g "-resets") }
$2 ~ / − / && $3 ~ /^ [0-9]+(, [0-9]+)+ $/ { p = $2; gsub(/^ | $/, "", p); add($4, p); add($8, p "-resets") }
END {
  for (k in count) {
    n = count[k]; s = 0; ss = 0; up = 0; down = 0
    for (j = 1; j <= n; ++j) { x = vals[k, j]; s += x; if (x > 0) ++up; if (x < 0) ++down }
    m = s / n
    for (j = 1; j <= n; ++j) ss += (vals[k, j] - m) ^ 2
    sd = n > 1 ? sqrt(ss / (n - 1)) : 0
    line = sprintf("| %s | %d | %.1f | %.1f |", k, n, m, sd)
    if (k ~ / − / && k !~ /-resets$/ && sd > 0) line = line sprintf(" %.2f | %d · %d · %d |", m / (sd / sqrt(n)), up, n - up - down, down)
    else line = line " | |"
    print line
  }
}
