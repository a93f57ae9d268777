#!/usr/bin/env bash
# The cost of many objects: a grid of N small cobbled spheres (built-in
# `sphere`, one material, scale 0.5, none overlapping) on no floor, under
# one sun with shadow maps, rendered at 512² with `cobble render --timings`.
# Prints, per N: the scene pass and shadow-map GPU times (timestamps) as
# ratios to the first N's (on lavapipe only ratios within one run mean
# anything), the chunks drawn, the peak resident memory and the wall time
# of the whole command (load, prepare, first frame, write) as a ratio too.
# Usage: tools/scale-objects.sh [N ...]   (default 1 100 1000 4000)
set -euo pipefail
cd "$(dirname "$0")/.."
counts=("$@")
[ ${#counts[@]} -gt 0 ] || counts=(1 100 1000 4000)
target=${CARGO_TARGET_DIR:-target}
cargo build -q -p cobble-cli
cobble=$target/debug/cobble
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
printf '| N | scene pass | shadow maps | chunks | peak RSS | wall |\n|---|---|---|---|---|---|\n'
base=""
for n in "${counts[@]}"; do
  python3 - "$n" "$dir/spheres-$n.toml" <<'PY'
import math, sys
n, path = int(sys.argv[1]), sys.argv[2]
side = math.ceil(math.sqrt(n))
out = ["[camera]", "position = [0.0, 60.0, 80.0]", "target = [0.0, 0.0, 0.0]", "far = 500",
       "[[lights]]", "direction = [0.3, 1.0, 0.2]",
       "[materials.m]", 'height = "builtin:cobblestone"', "depth_scale = 0.05", ""]
for k in range(n):
    x, z = (k % side - side / 2) * 2.0, (k // side - side / 2) * 2.0
    out += ["[[objects]]", 'mesh = "sphere"', 'material = "m"',
            f"translate = [{x}, 0.5, {z}]", "scale = 0.5", ""]
open(path, "w").write("\n".join(out))
PY
  line=$( { /usr/bin/time -f 'rss %M wall %e' "$cobble" render "$dir/spheres-$n.toml" --timings \
      --out "$dir/spheres-$n.png" --width 512 --height 512; } 2>&1 | grep -E '^timings|^rss' | tr '\n' ' ')
  scene=$(sed -E 's/.*scene pass ([0-9.]+) ms.*/\1/' <<<"$line")
  shadow=$(sed -E 's/.*shadow maps ([0-9.]+) ms.*/\1/' <<<"$line")
  chunks=$(sed -E 's/.*chunks ([0-9]+).*/\1/' <<<"$line")
  rss=$(sed -E 's/.*rss ([0-9]+).*/\1/' <<<"$line")
  wall=$(sed -E 's/.*wall ([0-9.]+).*/\1/' <<<"$line")
  [ -n "$base" ] || base="$scene $shadow $wall"
  read -r s0 h0 w0 <<<"$base"
  ratio() { python3 -c "print(f'{$1 / $2:.2f}×')"; }
  printf '| %s | %s | %s | %s | %s MB | %s |\n' "$n" "$(ratio "$scene" "$s0")" \
    "$(ratio "$shadow" "$h0")" "$chunks" "$((rss / 1024))" "$(ratio "$wall" "$w0")"
done
