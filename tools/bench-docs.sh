#!/usr/bin/env bash
# Reproduces the figures of docs/speed-vs-error.md into the committed
# paths under docs/bench: the full sweep over the hard cases (and with the
# penumbra-matched reference), the exact tier's table, the scaling runs
# (resolution, depth scale, texture size), the perf scenes and the cost of
# lights (two runs each), the 128² accuracy table and the `--quick` CSV
# (and `minify` at 256²) that crates/cobble-cli/tests/accuracy.rs asserts, and the doc tables
# generated from those two (tools/bench-doc-tables.sh).
# Usage: tools/bench-docs.sh [OUT_DIR [STEP...]]   (default docs/bench, every step)
# Steps: hardcases soft-ref exact scaling perf goals compression lights accuracy quick docs
# (`docs` rewrites docs/speed-vs-error.md's generated tables from OUT_DIR).
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-docs/bench}
shift || true
steps=${*:-hardcases soft-ref exact scaling perf goals compression lights accuracy quick docs}
cargo build -q -p cobble-cli
cobble=${CARGO_TARGET_DIR:-target}/debug/cobble
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
# Runs `cobble bench ARGS` into a scratch directory and copies its
# results.csv to the committed path $1.
csv_to() {
  local dest=$1 dir
  shift
  dir=$(mktemp -d -p "$tmp")
  $cobble bench --validation "$@" --out "$dir/run"
  mkdir -p "$(dirname "$dest")"
  cp "$dir/run/results.csv" "$dest"
}
for step in $steps; do
  case $step in
  hardcases)
    # Every hard case × every method (the default `--methods` is all)
    # × q 8,16,32,64. FLIP is against the default `--reference exact-4x`.
    $cobble bench --validation --out "$out/hardcases" ;;
  soft-ref)
    # The same with the penumbra-matched image reference (only FLIP changes).
    $cobble bench --validation --reference exact-soft-4x --out "$out/hardcases-soft-ref" ;;
  exact)
    # The exact tier's table: six hard cases, q up to 256.
    sc="$tmp/exact-scenes"
    mkdir -p "$sc"
    cp data/hardcases/{grazing-60,grazing-85,grazing-88,grazing-89,thin-walls,steps}.toml data/hardcases/*.png "$sc/"
    $cobble bench --validation --scenes "$sc" --methods pom-dxsdk,relief,pom-secant,exact,exact-soft \
      --samples 16,64,256 --out "$out/exact" ;;
  scaling)
    for size in 256 512 1024; do
      csv_to "$out/scaling/resolution-$size.csv" --scenes data/hardcases/grazing-60.toml \
        --methods pom,pom-dxsdk,pom-secant --samples 32 --size "$size"
    done
    csv_to "$out/scaling/results.csv" --scenes data/scaling --methods pom,pom-dxsdk,pom-secant --samples 32 ;;
  perf)
    mkdir -p "$out/perf"
    for run in 1 2; do
      $cobble bench --validation --scenes data/perf --methods bump,pom,pom-secant,exact \
        --samples 4,32 --size 512 --frames 5 --out "$tmp/perf-$run"
      cp "$tmp/perf-$run/results.csv" "$out/perf/results-run$run.csv"
    done
    cp "$tmp/perf-1/results.md" "$out/perf/results-run1.md"
    cp "$tmp"/perf-1/pareto-*.svg "$out/perf/" ;;
  goals)
    # The command of docs/speed-vs-error.md's "Speed and memory goals" (no
    # --frames: the bench's default), two runs.
    mkdir -p "$out/goals"
    for run in 1 2; do
      $cobble bench --validation --scenes data/perf --methods bump,pom-dxsdk,pom-secant,exact \
        --samples 8,32 --size 512 --out "$tmp/goals-$run"
      cp "$tmp/goals-$run/results.csv" "$out/goals/results-run$run.csv"
    done ;;
  compression)
    # Block compression: `typical` with and without `compression = "bc"`.
    sc="$tmp/compression-scenes"
    mkdir -p "$sc" "$out/compression"
    cp data/perf/typical.toml data/perf/typical-bc.toml "$sc/"
    for run in 1 2; do
      $cobble bench --validation --scenes "$sc" --methods bump,pom-dxsdk,pom-secant,exact \
        --samples 8,32 --size 512 --frames 5 --out "$tmp/compression-$run"
      cp "$tmp/compression-$run/results.csv" "$out/compression/results-run$run.csv"
    done ;;
  lights)
    mkdir -p "$out/perf"
    for run in 1 2; do
      $cobble bench --lights --validation --size 512 --frames 5 --out "$tmp/lights-$run"
      cp "$tmp/lights-$run/lights.csv" "$out/perf/lights-run$run.csv"
    done ;;
  accuracy)
    # What tests/accuracy.rs asserts: every case, method and sample count
    # at 128² (one timed frame: the timings are not asserted).
    csv_to "$out/accuracy/results.csv" --size 128 --frames 1
    # At 128² no pixel of `minify` is inside its LOD band: it is measured at 256².
    csv_to "$out/accuracy/minify-256.csv" --scenes data/hardcases/minify.toml --size 256 --frames 1 ;;
  quick)
    csv_to "$out/quick/results.csv" --quick ;;
  docs)
    tools/bench-doc-tables.sh "$out" ;;
  *)
    echo "unknown step $step" >&2
    exit 2 ;;
  esac
done
