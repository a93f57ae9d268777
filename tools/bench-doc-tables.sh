#!/usr/bin/env bash
# Writes the tables of docs/speed-vs-error.md that are generated from the
# committed bench CSVs, each between its two marker lines
#   <!-- begin NAME (tools/bench-doc-tables.sh) -->
#   <!-- end NAME -->
# NAME `accuracy`: the per-method summary of docs/bench/accuracy/results.csv
# (every hard case at 128²) and minify-256.csv (`minify` at 256²: at 128²
# none of its pixels is inside the LOD band; rows without a measured pixel
# are left out); NAME `quick`: every row of
# docs/bench/quick/results.csv (`cobble bench --quick`).
# crates/cobble-cli/tests/accuracy.rs checks both against their CSVs.
# Usage: tools/bench-doc-tables.sh [BENCH_DIR]   (default docs/bench)
set -euo pipefail
cd "$(dirname "$0")/.."
bench=${1:-docs/bench}
doc=docs/speed-vs-error.md
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# Per (method, q), in the CSV's order: mean and worst wrong layer over the
# cases, mean texel p99, mean visibility error, and the visibility error on
# light-1, light-3 and light-5.
awk -F, '
FNR == 1 { for (i = 1; i <= NF; i++) c[$i] = i; next }
$c["pixels"] == 0 { next }
{
  k = $c["method"] SUBSEP $c["samples"]
  if (!(k in n)) { order[++keys] = k; worst[k] = -1 }
  n[k]++
  wl = $c["wrong_layer"]; wls[k] += wl
  if (wl + 0 > worst[k] + 0) { worst[k] = wl; worstcase[k] = $c["scene"] }
  p99[k] += $c["texel_p99"]
  vis[k] += $c["visibility_mean"]
  light[k, $c["scene"]] = $c["visibility_mean"]
}
END {
  print "| method | q | mean wrong layer | worst wrong layer | mean p99 (texels) | mean visibility error | visibility error light-1 · light-3 · light-5 |"
  print "|---|---|---|---|---|---|---|"
  for (i = 1; i <= keys; i++) {
    k = order[i]; split(k, mq, SUBSEP)
    q = mq[2] == 1 ? "–" : mq[2]
    printf "| %s | %s | %.2f%% | %.2f%% (%s) | %.2f | %.3f | %.3f · %.3f · %.3f |\n", \
      mq[1], q, 100 * wls[k] / n[k], 100 * worst[k], worstcase[k], p99[k] / n[k], \
      vis[k] / n[k], light[k, "light-1"], light[k, "light-3"], light[k, "light-5"]
  }
}' "$bench/accuracy/results.csv" "$bench/accuracy/minify-256.csv" >"$tmp/accuracy"

awk -F, '
NR == 1 { for (i = 1; i <= NF; i++) c[$i] = i
  print "| scene | method | q | texel p99 | wrong layer | visibility error | FLIP |"
  print "|---|---|---|---|---|---|---|"
  next }
{
  q = $c["samples"] == 1 ? "–" : $c["samples"]
  printf "| %s | %s | %s | %s | %.3f%% | %s | %s |\n", $c["scene"], $c["method"], q, \
    $c["texel_p99"], 100 * $c["wrong_layer"], $c["visibility_mean"], $c["flip_mean"]
}' "$bench/quick/results.csv" >"$tmp/quick"

for name in accuracy quick; do
  grep -q "^<!-- begin $name " "$doc" || { echo "$doc: no marker for $name" >&2; exit 1; }
  awk -v name="$name" -v table="$tmp/$name" '
    $0 ~ "^<!-- begin " name " " { print; while ((getline l < table) > 0) print l; skip = 1; next }
    $0 ~ "^<!-- end " name " " { skip = 0 }
    !skip { print }' "$doc" >"$tmp/doc"
  cp "$tmp/doc" "$doc"
done
echo "wrote the accuracy and quick tables of $doc"
