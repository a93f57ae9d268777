#!/usr/bin/env bash
# Times the README's first command as a fresh machine runs it: an empty
# target directory and an empty cargo registry (a private CARGO_HOME), so
# every crate is downloaded and built. The apt packages are whatever this
# machine has: on a machine that lacks them, tools/setup-debian.sh installs
# them inside the timed span, as on a fresh one. Prints the total, and
# leaves cargo's per-crate report under DIR/target/cargo-timings/.
# With --tests it then times the README's second command in the same
# directories (what it rebuilds after the first, and the test run), with
# that build's per-crate report beside the first's.
#   tools/first-build.sh [--tests] [DIR]   (default: a new temporary directory)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
tests=0
if [ "${1:-}" = "--tests" ]; then
  tests=1
  shift
fi
dir="${1:-$(mktemp -d)}"
mkdir -p "$dir"
export CARGO_HOME="$dir/cargo-home" CARGO_TARGET_DIR="$dir/target"
[ ! -e "$CARGO_TARGET_DIR" ] || { echo "first-build: $CARGO_TARGET_DIR exists; give an empty DIR" >&2; exit 2; }
cd "$root"
start=$(date +%s)
./tools/setup-debian.sh
setup_done=$(date +%s)
cargo run -p cobble-cli --timings -- render --out "$dir/sidewalk.png"
end=$(date +%s)
echo "first-build: setup $((setup_done - start)) s, build and render $((end - setup_done)) s, total $((end - start)) s"
echo "first-build: per-crate report in $CARGO_TARGET_DIR/cargo-timings/cargo-timing.html"
if [ "$tests" = 1 ]; then
  start=$(date +%s)
  ./tools/setup-debian.sh
  cargo test --workspace --no-run --timings
  built=$(date +%s)
  cargo test --workspace
  end=$(date +%s)
  echo "first-build: tests: build $((built - start)) s, run $((end - built)) s, total $((end - start)) s"
fi
