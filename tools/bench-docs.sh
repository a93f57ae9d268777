#!/usr/bin/env bash
# Reproduces the figures of docs/speed-vs-error.md: the full sweep over the
# hard cases, and the scaling runs (resolution, depth scale, texture size).
# Usage: tools/bench-docs.sh [OUT_DIR]   (default bench/docs)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench/docs}
cargo build -q -p cobble-cli
cobble=./target/debug/cobble
$cobble bench --validation --out "$out/hardcases"
for size in 256 512 1024; do
  $cobble bench --validation --scenes data/hardcases/grazing-60.toml \
    --methods pom,pom-dxsdk,pom-secant --samples 32 --size "$size" --out "$out/resolution-$size"
done
$cobble bench --validation --scenes data/scaling --methods pom,pom-dxsdk,pom-secant \
  --samples 32 --out "$out/scaling"
