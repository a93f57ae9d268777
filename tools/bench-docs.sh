#!/usr/bin/env bash
# Reproduces the figures of docs/speed-vs-error.md: the full sweep over the
# hard cases, and the scaling runs (resolution, depth scale, texture size).
# Usage: tools/bench-docs.sh [OUT_DIR]   (default bench/docs)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-bench/docs}
cargo build -q -p cobble-cli
cobble=./target/debug/cobble
# Every hard case × every method (bump, parallax, steep, relief, pom,
# pom-dxsdk, pom-secant, exact, exact-soft: the default `--methods` is all)
# × q 8,16,32,64. FLIP is against the default `--reference exact-4x`.
$cobble bench --validation --out "$out/hardcases"
# The same with the penumbra-matched image reference (only FLIP changes).
$cobble bench --validation --reference exact-soft-4x --out "$out/hardcases-soft-ref"
# The exact tier's table: six hard cases, q up to 256.
sc="$out/exact-scenes"
rm -rf "$sc" && mkdir -p "$sc"
cp data/hardcases/{grazing-60,grazing-85,grazing-88,grazing-89,thin-walls,steps}.toml data/hardcases/*.png "$sc/"
$cobble bench --validation --scenes "$sc" --methods pom-dxsdk,relief,pom-secant,exact,exact-soft \
  --samples 16,64,256 --out "$out/exact"
for size in 256 512 1024; do
  $cobble bench --validation --scenes data/hardcases/grazing-60.toml \
    --methods pom,pom-dxsdk,pom-secant --samples 32 --size "$size" --out "$out/resolution-$size"
done
$cobble bench --validation --scenes data/scaling --methods pom,pom-dxsdk,pom-secant \
  --samples 32 --out "$out/scaling"
