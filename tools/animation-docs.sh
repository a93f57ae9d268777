#!/usr/bin/env bash
# Renders the image strip of docs/animation.md: five instants of the
# animated sidewalk (0, 0.8, 1.6, 2.4 and 3.2 s), joined left to right.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cargo run -q -p cobble-cli -- render data/scenes/animated-sidewalk.toml \
  --frames 0..4 --fps 1.25 --width 320 --height 200 --out "$tmp/f_#.png"
python3 tools/strip.py docs/images/animation-strip.png "$tmp"/f_{0..4}.png
echo "wrote docs/images/animation-strip.png"
