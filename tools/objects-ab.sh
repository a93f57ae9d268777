#!/usr/bin/env bash
# Compares `cobble bench --objects` of the working tree with an earlier
# revision on this machine: builds REV in a scratch worktree (its own
# target directory), then runs the two builds' benches alternately RUNS
# times each and prints, per N, the median of the new build's steady
# scene pass, shadow-map pass and record time over the old one's (on
# lavapipe only such ratios within one run mean anything;
# docs/speed-vs-error.md, "Many objects").
# Usage: tools/objects-ab.sh REV [COUNTS [RUNS]]   (default 1000,4000,10000 and 3)
# OBJECTS_AB_TARGET: the old build's target directory (kept; default a
# scratch one, a full build).
set -euo pipefail
cd "$(dirname "$0")/.."
rev=${1:?usage: tools/objects-ab.sh REV [COUNTS [RUNS]]}
counts=${2:-1000,4000,10000}
runs=${3:-3}
tmp=$(mktemp -d)
trap 'git worktree remove --force "$tmp/old" >/dev/null 2>&1 || true; rm -rf "$tmp"' EXIT
cargo build -q -p cobble-cli
new=$(pwd)/${CARGO_TARGET_DIR:-target}/debug/cobble
git worktree add --detach "$tmp/old" "$rev" >/dev/null
old_target=${OBJECTS_AB_TARGET:-$tmp/target}
(cd "$tmp/old" && CARGO_TARGET_DIR="$old_target" cargo build -q -p cobble-cli)
old=$old_target/debug/cobble
for k in $(seq "$runs"); do
  for b in old new; do
    exe=$old
    [ "$b" = new ] && exe=$new
    "$exe" bench --objects "$counts" --frames 9 --out "$tmp/$b-$k" >/dev/null
  done
done
python3 - "$tmp" "$runs" <<'EOF'
import csv, statistics, sys
tmp, runs = sys.argv[1], int(sys.argv[2])
fields = ["scene_ms", "shadow_ms", "record_ms"]
med = {}
for b in ["old", "new"]:
    got = {}
    for k in range(1, runs + 1):
        for r in csv.DictReader(open(f"{tmp}/{b}-{k}/objects.csv")):
            for f in fields:
                got.setdefault((r["objects"], f), []).append(float(r[f]))
    med[b] = {key: statistics.median(v) for key, v in got.items()}
print("objects | " + " | ".join(f"{f} new/old" for f in fields))
for n in sorted({n for n, _ in med["new"]}, key=int):
    print(n + " | " + " | ".join(f"{med['new'][(n, f)] / med['old'][(n, f)]:.2f}x" for f in fields))
EOF
