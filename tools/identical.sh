#!/usr/bin/env bash
# Byte-identity of pictures and AOVs across two builds of cobble.
#
#   tools/identical.sh render COBBLE_BINARY OUT_DIR   # render the set, write OUT_DIR/sums
#   tools/identical.sh compare DIR_A DIR_B            # exit 1 when any file differs
#
# The set: every scene in data/scenes and data/perf with the default method
# (PNG and the float AOV EXR, at t = 0 and t = 1.5), and
# data/perf/typical.toml with every method, 256x256; and `cobble bench` over
# data/hardcases at 128x128 with its timing columns (gpu_ms, ns_per_pixel,
# update_ms) cut, so every error column is compared. Under a minute on
# lavapipe. The EXR writer compresses blocks on a thread pool
# and writes them as they finish (line order unspecified), so the renders
# run with one pool thread: the same pixels then give the same bytes. A refactor that must not change behaviour renders
# the set with the build before it and the build after it and compares.
set -euo pipefail
cd "$(dirname "$0")/.."

render_one() { # bin out name scene-args...
  local bin=$1 out=$2 name=$3
  shift 3
  RAYON_NUM_THREADS=1 "$bin" render "$@" --width 256 --height 256 --out "$out/$name.png" --aov "$out/$name.exr" >/dev/null
}

case "${1:-}" in
render)
  bin=$(realpath "$2")
  out=$3
  mkdir -p "$out"
  for scene in data/scenes/*.toml data/perf/*.toml; do
    name=$(basename "$(dirname "$scene")")-$(basename "$scene" .toml)
    render_one "$bin" "$out" "$name" "$scene"
    render_one "$bin" "$out" "$name-t1.5" "$scene" --time 1.5
  done
  for method in bump pom parallax steep relief pom-dxsdk pom-secant exact exact-soft; do
    render_one "$bin" "$out" "typical-$method" data/perf/typical.toml --method "$method"
  done
  render_one "$bin" "$out" "builtin-sidewalk" --builtin sidewalk
  render_one "$bin" "$out" "builtin-plane" --builtin plane
  RAYON_NUM_THREADS=1 "$bin" bench --scenes data/hardcases --size 128 --frames 1 --out "$out/bench" >/dev/null
  python3 - "$out/bench/results.csv" "$out/bench-errors.csv" <<'PY'
import csv, sys
rows = list(csv.DictReader(open(sys.argv[1])))
keep = [c for c in rows[0] if c not in ("gpu_ms", "ns_per_pixel", "update_ms")]
with open(sys.argv[2], "w", newline="") as f:
    w = csv.DictWriter(f, keep, extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
PY
  rm -r "$out/bench"
  (cd "$out" && sha256sum -- *.png *.exr bench-errors.csv >sums)
  echo "$(wc -l <"$out/sums") files in $out"
  ;;
compare)
  if diff "$2/sums" "$3/sums"; then
    echo "identical: $(wc -l <"$2/sums") files"
  else
    echo "pictures or AOVs differ (lines above)" >&2
    exit 1
  fi
  ;;
*)
  echo "usage: $0 render COBBLE_BINARY OUT_DIR | compare DIR_A DIR_B" >&2
  exit 2
  ;;
esac
