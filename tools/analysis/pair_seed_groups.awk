# Pairs seed groups seed by seed across `cfn eval ... --seed-groups` tables, where the two groups
# were flown as separate grids (within one grid, `cfn eval merge --seed-pair` does this):
# a markdown table, its header first, then one row per pair:
#   | A − B | seeds | score difference per seed (points) | mean | sd | paired t | ahead · tied · behind | resets difference per seed | mean |
# Both groups must cover the same seeds, in the same order; a pair naming a group that no table
# holds, or two groups of other seeds, is an error (exit 1). sd is the sample sd, t the mean
# over sd / sqrt(n). The differences are taken from the tables' per-seed scores as printed (one
# decimal), so a difference can be 0.1 off the one `--seed-pair` computes within a grid.
# Usage: awk -v pairs=cfn-a:cfn-b[,cfn-c:cfn-d] -f tools/analysis/pair_seed_groups.awk T1.md T2.md ...
BEGIN { FS = "|" }
function trim(s) { gsub(/^ +| +$/, "", s); return s }
$2 ~ /^ cfn-[a-z0-9-]+ $/ && $3 ~ /^ [0-9]+(, [0-9]+)+ $/ {
  g = trim($2)
  if (g in seeds) { printf "pair_seed_groups: seed group %s is in two tables\n", g > "/dev/stderr"; bad = 1; exit 1 }
  seeds[g] = trim($3); scores[g] = $4; resets[g] = $10
}
function values(list, out,   n, i, x) {
  n = split(list, out, ",")
  for (i = 1; i <= n; ++i) { x = out[i]; gsub(/[ %+]/, "", x); out[i] = x + 0 }
  return n
}
END {
  if (bad) exit 1
  np = split(pairs, pl, ",")
  if (np == 0) { print "pair_seed_groups: give -v pairs=A:B[,C:D]" > "/dev/stderr"; exit 1 }
  print "| paired across grids: A − B | seeds | score difference per seed (points) | mean | sd | paired t | ahead · tied · behind | resets difference per seed | mean |"
  print "|---|---|---|---|---|---|---|---|---|"
  for (p = 1; p <= np; ++p) {
    if (split(pl[p], ab, ":") != 2) { printf "pair_seed_groups: '%s' is not A:B\n", pl[p] > "/dev/stderr"; exit 1 }
    a = ab[1]; b = ab[2]
    for (k = 1; k <= 2; ++k) if (!(ab[k] in seeds)) { printf "pair_seed_groups: no table has seed group %s\n", ab[k] > "/dev/stderr"; exit 1 }
    if (seeds[a] != seeds[b]) { printf "pair_seed_groups: %s has seeds %s, %s has %s\n", a, seeds[a], b, seeds[b] > "/dev/stderr"; exit 1 }
    n = values(scores[a], sa); values(scores[b], sb); values(resets[a], ra); values(resets[b], rb)
    s = 0; up = 0; down = 0; rs = 0; d = ""; rd = ""
    for (i = 1; i <= n; ++i) {
      x = sa[i] - sb[i]; diff[i] = x; s += x; if (x > 0) ++up; if (x < 0) ++down
      d = d (i > 1 ? ", " : "") sprintf("%+.1f", x)
      y = ra[i] - rb[i]; rs += y; rd = rd (i > 1 ? ", " : "") sprintf("%+d", y)
    }
    m = s / n; ss = 0
    for (i = 1; i <= n; ++i) ss += (diff[i] - m) ^ 2
    sd = n > 1 ? sqrt(ss / (n - 1)) : 0
    t = sd > 0 ? sprintf("%.2f", m / (sd / sqrt(n))) : ""
    printf "| %s − %s | %s | %s | %+.1f | %.1f | %s | %d · %d · %d | %s | %+.1f |\n", a, b, seeds[a], d, m, sd, t, up, n - up - down, down, rd, rs / n
  }
}
