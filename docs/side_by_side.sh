#!/usr/bin/env bash
# Samples/s of this checkout against an earlier commit, measured side by side: the two binaries
# take turns, round after round, on cornell_spheres at 256², max depth 8, and the medians and
# their ratio are printed per algorithm. Interleaving is the point: on a shared 2-core machine
# the same binary's speed drifts by a third between quarter hours, so numbers from separate runs
# do not compare. Run from anywhere in the repository:
#
#   docs/side_by_side.sh 5624b52                # the commit before issue 14's work, 5 rounds
#   ROUNDS=3 ALGOS="pt" docs/side_by_side.sh HEAD~3
#
# The earlier commit is built once in a temporary git worktree with a target folder of its own
# (target/side-by-side/, kept between runs, about 7 minutes the first time).
set -euo pipefail
cd "$(dirname "$0")/.."
base=${1:?usage: docs/side_by_side.sh COMMIT}
ROUNDS=${ROUNDS:-5}
ALGOS=${ALGOS:-pt bpt}
SCENE=${SCENE:-assets/cornell_spheres/scene.gltf}
rev=$(git rev-parse --short "$base")
work=target/side-by-side
mkdir -p "$work"
if [ ! -x "$work/bidir-$rev" ]; then
  # Outside the repository: a commit whose Cargo.toml has no [workspace] table would otherwise
  # count as a member of this checkout's workspace, and cargo refuses to build it.
  tree=$(mktemp -d)/tree-$rev
  git worktree add --quiet --detach "$tree" "$rev"
  (target_base="$PWD/$work/target-base" && cd "$tree" && CARGO_TARGET_DIR="$target_base" cargo build --release --quiet)
  cp "$work/target-base/release/bidir" "$work/bidir-$rev"
  git worktree remove --force "$tree"
fi
cargo build --release --quiet
cp target/release/bidir "$work/bidir-head"

# spp per algorithm: about 10 s per run for the earlier binary on 2 cores.
spp_of() { case $1 in pt) echo 32 ;; bpt) echo 8 ;; *) echo 16 ;; esac; }
samples_per_second() { # binary, algorithm
  "$1" render "$SCENE" --algo "$2" --spp "$(spp_of "$2")" --width 256 --height 256 --max-depth 8 \
    -o "$work/image.png" --stats "$work/stats.json" --quiet > /dev/null 2>&1
  sed -n 's/^ *"samples_per_second": \([0-9.e+-]*\).*/\1/p' "$work/stats.json"
}
median() { sort -g | awk '{ v[NR] = $1 } END { print (NR % 2) ? v[(NR + 1) / 2] : (v[NR / 2] + v[NR / 2 + 1]) / 2 }'; }

for algo in $ALGOS; do
  : > "$work/base.txt"
  : > "$work/head.txt"
  for _ in $(seq "$ROUNDS"); do
    samples_per_second "$work/bidir-$rev" "$algo" >> "$work/base.txt"
    samples_per_second "$work/bidir-head" "$algo" >> "$work/head.txt"
  done
  b=$(median < "$work/base.txt")
  h=$(median < "$work/head.txt")
  awk -v a="$algo" -v r="$rev" -v b="$b" -v h="$h" -v n="$ROUNDS" 'BEGIN {
    printf "%-4s %s %.1fk samples/s, this checkout %.1fk: %.2fx (medians of %d interleaved runs)\n",
      a, r, b / 1000, h / 1000, h / b, n }'
done
# The ratio depends on the driver as well as on the code (on Mesa 25's lavapipe the commit
# before issue 14 gains more than this checkout does), so say which one measured it.
echo "driver: $(sed -n 's/^ *"driver": "\(.*\)",*$/\1/p' "$work/stats.json")"
