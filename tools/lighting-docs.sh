#!/usr/bin/env bash
# Renders the pictures of docs/lighting.md (the default scene with and
# without shadow maps, the night scene lit by point and spot lights) and
# the default scene's pictures of the README and docs/material.md.
# Usage: tools/lighting-docs.sh   (writes docs/images/lighting-*.png, sidewalk*.png)
set -euo pipefail
cd "$(dirname "$0")/.."
cargo build -q -p cobble-cli
cobble=./target/debug/cobble
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
$cobble render --validation --width 512 --height 384 --out "$tmp/maps.png"
$cobble render --validation --width 512 --height 384 --no-shadow-maps --out "$tmp/nomaps.png"
python3 tools/strip.py docs/images/lighting-shadow-maps.png "$tmp/maps.png" "$tmp/nomaps.png"
$cobble render data/scenes/lamps.toml --validation --width 640 --height 480 \
  --out docs/images/lighting-lamps.png
$cobble render --validation --width 512 --height 384 --debug-view 4 \
  --out "$tmp/vis.png"
$cobble render data/scenes/lamps.toml --validation --width 512 --height 384 --debug-view 4 \
  --out "$tmp/lampvis.png"
python3 tools/strip.py docs/images/lighting-visibility.png "$tmp/vis.png" "$tmp/lampvis.png"
# The default scene's pictures of the README and docs/material.md.
$cobble render --validation --width 960 --height 540 --out docs/images/sidewalk.png
$cobble render --validation --width 640 --height 360 --out docs/images/sidewalk-shadow.png
$cobble render --validation --width 640 --height 360 --method bump --out docs/images/sidewalk-bump.png
sed 's/^depth_scale = \(.*\)$/depth_scale = \1\nshadows = false/' data/scenes/sidewalk.toml > "$tmp/noshadow.toml"
$cobble render "$tmp/noshadow.toml" --validation --width 640 --height 360 --no-shadow-maps \
  --out docs/images/sidewalk-noshadow.png
