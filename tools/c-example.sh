#!/usr/bin/env bash
# tools/c-example.sh OUT.png [SCENE]: builds cobble's C API (the cobble-c
# crate: libcobble_c.so and include/cobble.h), compiles the C host
# examples/c/host.c with the system C compiler against them, and runs it on
# SCENE (default data/scenes/sidewalk.toml), writing OUT.png. With
# COBBLE_VALIDATION=1 the host prints "validation: N errors, M warnings"
# and exits 1 on any. COBBLE_C_LIB_DIR names a directory holding an
# already built libcobble_c.so (the C API's test passes its own).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ]; then
  echo "usage: tools/c-example.sh OUT.png [SCENE]" >&2
  exit 2
fi
out=$1
scene=${2:-data/scenes/sidewalk.toml}
target=${CARGO_TARGET_DIR:-target}
lib=${COBBLE_C_LIB_DIR:-}
if [ -z "$lib" ]; then
  cargo build -q -p cobble-c
  lib=$target/debug
fi
lib=$(cd "$lib" && pwd)
mkdir -p "$target/c-example"
cc -std=c11 -Wall -Wextra -Werror -O1 -I crates/cobble-c/include examples/c/host.c \
   -o "$target/c-example/host" -L "$lib" -lcobble_c -lvulkan -lm -Wl,-rpath,"$lib"
"$target/c-example/host" "$scene" "$out"
